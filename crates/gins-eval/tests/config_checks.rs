//! The configuration defects a fault-injection review found, each refused now with the key it names, and
//! every accepted setting wired into the navigator's configuration.

use std::path::{Path, PathBuf};

use gins_eval::config::RunConfig;
use gins_eval::load;

const BASE: &str = r#"
[inputs]
gps_week = 2200
imu = { path = "imu.txt", format = "kf-gins" }
gnss = { path = "gnss.txt", format = "kf-gins", heights = "ellipsoid" }
[imu]
preset = "siimu01"
sensor_to_body = { roll_deg = 0.0, pitch_deg = 0.0, yaw_deg = 0.0 }
[gnss]
antenna_lever_arm_m = [0.1, 0.0, -1.0]
[filter]
states = 15
[measurements]
position = true
[alignment]
mode = "nine-first"
[output]
solution = "out/solution.csv"
"#;

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gins-config-checks-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    for f in ["imu.txt", "gnss.txt"] {
        std::fs::write(d.join(f), "").unwrap();
    }
    d
}

fn parse(d: &Path, text: &str) -> Result<RunConfig, String> {
    // One file per call: the tests run in parallel threads.
    static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let path = d.join(format!("run-{n}.toml"));
    std::fs::write(&path, text).unwrap();
    RunConfig::from_file_with_data_dir(&path, None).map_err(|e| e.to_string())
}

fn refused(text: &str, key: &str) {
    let d = dir("refused");
    let msg = parse(&d, text).expect_err(&format!("`{key}` should be refused"));
    assert!(msg.contains(key), "message should name `{key}`: {msg}");
}

#[test]
fn the_base_configuration_is_accepted_and_the_preset_fills_the_noise() {
    let d = dir("base");
    let c = parse(&d, BASE).unwrap();
    let n = load::nav_config(&c).unwrap();
    // The SiIMU01 preset: 0.3 deg/sqrt(h) ARW.
    assert!((n.imu.gyro_arw_rad_per_sqrt_s.add_scalar(-0.3f64.to_radians() / 60.0)).amax() < 1e-12);
}

#[test]
fn absurd_values_are_refused_with_their_key() {
    refused(&BASE.replace("[0.1, 0.0, -1.0]", "[1e300, 0.0, -1.0]"), "gnss.antenna_lever_arm_m");
    refused(&BASE.replace("[0.1, 0.0, -1.0]", "[1e6, 0.0, -1.0]"), "gnss.antenna_lever_arm_m");
    refused(&BASE.replace("gps_week = 2200", "gps_week = 2200\ngeoid_undulation_m = 1e9"), "inputs.geoid_undulation_m");
    refused(
        &BASE.replace("preset = \"siimu01\"", "preset = \"siimu01\"\nnoise = { gyro_arw_deg_per_sqrt_h = 1e300 }"),
        "imu.noise.gyro_arw_deg_per_sqrt_h",
    );
    refused(
        &BASE.replace("preset = \"siimu01\"", "preset = \"siimu01\"\nnoise = { gyro_bias_tau_s = 1e-300 }"),
        "imu.noise.gyro_bias_tau_s",
    );
}

#[test]
fn a_lever_arm_of_four_numbers_is_refused_not_truncated() {
    let d = dir("four");
    let msg = parse(&d, &BASE.replace("[0.1, 0.0, -1.0]", "[0.1, 0.0, -1.0, 7.0]")).unwrap_err();
    assert!(msg.contains("exactly 3") && msg.contains("antenna_lever_arm_m"), "{msg}");
}

#[test]
fn a_chi_square_value_where_a_probability_was_meant_cannot_be_given_any_more() {
    // `filter.gate_chi2` held a probability; 11.0 passed the check and then every update failed. The key
    // is gone (robust weighting in `filter.robust`), so it is an unknown key, named.
    refused(&BASE.replace("states = 15", "states = 15\ngate_chi2 = 11.0"), "gate_chi2");
    refused(
        &BASE.replace("states = 15", "states = 15\nrobust = { reject_from_sigma = -1.0 }"),
        "filter.robust.reject_from_sigma",
    );
}

#[test]
fn an_alignment_mode_that_silently_became_another_is_refused() {
    refused(&BASE.replace("mode = \"nine-first\"", "mode = \"gnss-velocity-heading\""), "gnss-velocity-heading");
}

#[test]
fn extra_states_reach_the_navigator() {
    let d = dir("extra");
    let base = load::nav_config(&parse(&d, BASE).unwrap()).unwrap();
    assert!(base.lever_arm_state.is_none() && base.gyro_matrix_state.is_none() && base.accel_matrix_state.is_none());
    let with = |s: &str| {
        load::nav_config(
            &parse(&d, &BASE.replace("states = 15", &format!("states = 15\nextra_states = [{s}]"))).unwrap(),
        )
    };
    assert!(with("\"antenna-lever-arm\"").unwrap().lever_arm_state.is_some());
    assert!(with("\"gyro-scale-misalignment\"").unwrap().gyro_matrix_state.is_some());
    assert!(with("\"accel-scale-misalignment\"").unwrap().accel_matrix_state.is_some());
    // The full gyro matrix contains the 18-state z column: refused together.
    let msg = parse(&d, &BASE.replace("states = 15", "states = 18\nextra_states = [\"gyro-scale-misalignment\"]"))
        .unwrap_err();
    assert!(msg.contains("gyro-scale-misalignment"), "{msg}");
}

#[test]
fn the_21_state_set_and_an_initial_state_are_wired() {
    let d = dir("21");
    let n = load::nav_config(&parse(&d, &BASE.replace("states = 15", "states = 21")).unwrap()).unwrap();
    assert_eq!(n.state_set, ins_kf::StateSet::Scale21);
    let text = format!(
        "{BASE}\n[initial]\nvelocity_ned_mps = [5.0, 0.0, 0.0]\nattitude_deg = [0.0, 1.0, 90.0]\nattitude_sigma_deg = [1.0, 1.0, 5.0]\ngyro_bias_deg_per_h = [10.0, 0.0, 0.0]\n"
    );
    let n = load::nav_config(&parse(&d, &text).unwrap()).unwrap();
    let (e, s) = n.initial.attitude.unwrap();
    assert!((e.heading_rad - 90f64.to_radians()).abs() < 1e-12 && (s.z - 5f64.to_radians()).abs() < 1e-12);
    assert_eq!(n.initial.velocity_ned_mps.unwrap().0.x, 5.0);
    assert!((n.initial.gyro_bias_radps.x - 10f64.to_radians() / 3600.0).abs() < 1e-15);
    // Attitude without its sigma is refused.
    let bad = format!("{BASE}\n[initial]\nattitude_deg = [0.0, 1.0, 90.0]\n");
    assert!(parse(&d, &bad).unwrap_err().contains("attitude_sigma_deg"));
}

#[test]
fn without_a_preset_every_noise_key_is_needed_and_named() {
    let d = dir("nopreset");
    let msg = parse(&d, &BASE.replace("preset = \"siimu01\"\n", "")).unwrap_err();
    assert!(msg.contains("imu.noise.gyro_arw_deg_per_sqrt_h") && msg.contains("preset"), "{msg}");
}

#[test]
fn the_wheel_time_offset_is_applied_once() {
    // It was applied by the reader call and again by the loader: 0.5 s moved the speeds by 1.0 s.
    let Some(data) = std::env::var_os("GINS_DATA").map(PathBuf::from) else {
        eprintln!("skipped: GINS_DATA not set");
        return;
    };
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let data = if data.is_relative() { root.join(data) } else { data };
    let text = std::fs::read_to_string(root.join("configs/kingston.toml")).unwrap();
    let d = dir("wheel");
    let load_with = |offset: &str| {
        let path = d.join(format!("kingston-{offset}.toml"));
        std::fs::write(
            &path,
            text.replace(
                "time_offset_s = 0.0\n# SOURCE.md: OBD",
                &format!("time_offset_s = {offset}\n# SOURCE.md: OBD"),
            ),
        )
        .unwrap();
        let c = RunConfig::from_file_with_data_dir(&path, Some(data.clone())).unwrap();
        load::load(&c, load::LoadOptions { carrier: false, wheel: true }).unwrap().recording.wheel
    };
    let (a, b) = (load_with("0.0"), load_with("0.5"));
    assert_eq!(a.len(), b.len());
    assert!(!a.is_empty());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(y.time.seconds_since(x.time), 0.5);
    }
}

/// Per-axis noise keys: one number or exactly three, each checked with the key and the axis named, and the
/// three values reach the navigator per body axis (the filter then resolves them in ECEF).
#[test]
fn per_axis_noise_keys_take_one_or_three_numbers() {
    let d = dir("per-axis");
    let with = |lines: &str| BASE.replace("[gnss]", &format!("[imu.noise]\n{lines}\n[gnss]"));
    let c = parse(&d, &with("gyro_arw_deg_per_sqrt_h = [2.6, 16.3, 0.59]\naccel_vrw_mps_per_sqrt_h = 0.3")).unwrap();
    let n = load::nav_config(&c).unwrap();
    let want = nalgebra::Vector3::new(2.6, 16.3, 0.59) * std::f64::consts::PI / 180.0 / 60.0;
    assert!((n.imu.gyro_arw_rad_per_sqrt_s - want).amax() < 1e-15);
    assert!((n.imu.accel_vrw_mps_per_sqrt_s.add_scalar(-0.3 / 60.0)).amax() < 1e-15);
    // Bias instability per axis: the random-walk PSD 2 sigma^2 / tau per axis (SiIMU01's 100 s).
    let c = parse(&d, &with("gyro_bias_instability_deg_per_h = [1, 2, 3]")).unwrap();
    let q = load::nav_config(&c).unwrap().imu.gyro_bias.psd;
    let s = |deg_h: f64| deg_h * std::f64::consts::PI / 180.0 / 3600.0;
    for (k, b) in [1.0, 2.0, 3.0].iter().enumerate() {
        assert!((q[k] / (2.0 * s(*b).powi(2) / 100.0) - 1.0).abs() < 1e-12, "{k}: {}", q[k]);
    }
    let msg = parse(&d, &with("gyro_arw_deg_per_sqrt_h = [2.6, 16.3]")).unwrap_err();
    assert!(msg.contains("exactly 3") && msg.contains("found 2"), "{msg}");
    let msg = parse(&d, &with("accel_vrw_mps_per_sqrt_h = [0.3, -0.1, 0.2]")).unwrap_err();
    assert!(msg.contains("imu.noise.accel_vrw_mps_per_sqrt_h") && msg.contains("body y"), "{msg}");
    let msg = parse(&d, &with("accel_bias_instability_mg = [0.1, 0.1, 1e9]")).unwrap_err();
    assert!(msg.contains("imu.noise.accel_bias_instability_mg") && msg.contains("body z"), "{msg}");
    // Three equal numbers are the scalar key exactly.
    let a = load::nav_config(&parse(&d, &with("gyro_arw_deg_per_sqrt_h = [0.4, 0.4, 0.4]")).unwrap()).unwrap();
    let b = load::nav_config(&parse(&d, &with("gyro_arw_deg_per_sqrt_h = 0.4")).unwrap()).unwrap();
    assert_eq!(a.imu, b.imu);
    // noise_from_data cannot be resolved without the recording.
    let c = parse(&d, &BASE.replace("[gnss]", "noise_from_data = true\n[gnss]")).unwrap();
    assert!(load::nav_config(&c).unwrap_err().to_string().contains("noise_from_data"));
}

#[test]
fn a_pos_file_that_is_gnss_and_reference_is_read_once_with_the_same_result() {
    // drive_0708 names one RTKLIB .pos file as both; read together, each must equal its own reading (the GNSS
    // time offset applied to the fixes only).
    let Some(data) = std::env::var_os("GINS_DATA").map(PathBuf::from) else {
        eprintln!("skipped: GINS_DATA not set");
        return;
    };
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let data = if data.is_relative() { root.join(data) } else { data };
    let text = std::fs::read_to_string(root.join("configs/drive_0708.toml")).unwrap();
    let d = dir("pos-once");
    let path = d.join("drive.toml");
    // A GNSS time offset, so that the shared reading must keep it off the reference.
    std::fs::write(&path, text.replace("real time).\ntime_offset_s = 0.0\n", "real time).\ntime_offset_s = 0.25\n"))
        .unwrap();
    let c = RunConfig::from_file_with_data_dir(&path, Some(data)).unwrap();
    assert_eq!(c.gnss.time_offset_s, 0.25);
    assert_eq!(c.inputs.gnss.path, c.inputs.reference.as_ref().unwrap().path);
    let (fixes, reference) = c.read_gnss_and_reference().unwrap();
    let (alone_fixes, alone_reference) = (c.read_gnss().unwrap(), c.read_reference().unwrap().unwrap());
    let reference = reference.unwrap();
    assert!(!fixes.is_empty());
    assert_eq!(fixes, alone_fixes);
    assert_eq!(reference.len(), alone_reference.len());
    for (a, b) in reference.iter().zip(&alone_reference) {
        // NaN Euler angles (no attitude in a .pos): compare the parts that are numbers.
        assert_eq!((a.time, a.position), (b.time, b.position));
        assert_eq!(a.vel_ned_mps, b.vel_ned_mps);
    }
    assert_eq!(fixes[0].time.seconds_since(reference[0].time), 0.25);
}
