//! The run configuration: paths, units, unknown keys and missing files named, and the shipped configurations
//! loading the real recordings when `GINS_DATA` is set. (The reader tests are in `crates/gins-io/tests/`.)

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use approx::assert_relative_eq;
use gins::eval::config::{AlignmentMode, ImuFormat, RunConfig, StateSet};
use gins::io::Error;
use nalgebra::Vector3;

// ---------------------------------------------------------------------------------------------------------
// helpers

static COUNTER: AtomicUsize = AtomicUsize::new(0);

/// A fresh directory for one test.
fn scratch() -> PathBuf {
    let n = COUNTER.fetch_add(1, Ordering::SeqCst);
    let d = std::env::temp_dir().join(format!("gins-readers-{}-{n}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The data directory, or `None` (and a note) when `GINS_DATA` is not set.
fn data_dir() -> Option<PathBuf> {
    match std::env::var_os("GINS_DATA") {
        Some(d) => {
            let d = PathBuf::from(d);
            Some(if d.is_absolute() { d } else { Path::new(env!("CARGO_MANIFEST_DIR")).join(d) })
        }
        None => {
            eprintln!("skipped: GINS_DATA not set");
            None
        }
    }
}

// ---------------------------------------------------------------------------------------------------------
// run configuration

const MINIMAL: &str = r#"
[inputs]
gps_week = 1485
geoid_undulation_m = -34.1
imu = { path = "imu.csv", format = "kingston-csv" }
gnss = { path = "${GINS_DATA}/pos.csv", format = "kingston-bestgpspos", heights = "msl" }
[imu]
sensor_to_body = { roll_deg = 180.0, pitch_deg = 0.0, yaw_deg = 90.0 }
[imu.noise]
gyro_arw_deg_per_sqrt_h = 0.2
accel_vrw_mps_per_sqrt_h = 0.06
gyro_bias_instability_deg_per_h = 1.0
gyro_bias_tau_s = 3600.0
accel_bias_instability_mg = 0.3
accel_bias_tau_s = 3600.0
initial_gyro_bias_sigma_deg_per_h = 5.0
initial_accel_bias_sigma_mg = 3.0
[gnss]
antenna_lever_arm_m = [0.0, 0.0, -1.0]
[filter]
states = 18
[measurements]
position = true
[alignment]
mode = "nine-first"
[output]
solution = "out/sol.csv"
"#;

fn config_dirs() -> (PathBuf, PathBuf, PathBuf) {
    let dir = scratch();
    let data = scratch();
    write(&dir, "imu.csv", "");
    write(&data, "pos.csv", "");
    let cfg = write(&dir, "run.toml", MINIMAL);
    (dir, data, cfg)
}

#[test]
fn config_resolves_paths_and_converts_units() {
    let (dir, data, cfg) = config_dirs();
    let c = RunConfig::from_file_with_data_dir(&cfg, Some(data.clone())).unwrap();
    assert_eq!(c.inputs.imu.path, dir.join("imu.csv"));
    assert_eq!(c.inputs.gnss.path, data.join("pos.csv"));
    assert_eq!(c.output.solution, dir.join("out/sol.csv"));
    assert_eq!(c.inputs.imu.format, ImuFormat::KingstonCsv);
    assert_eq!(c.filter.states, StateSet::Eighteen);
    assert_eq!(c.alignment.mode, AlignmentMode::NineFirst);
    let si = c.imu.noise.to_si(c.imu.preset).unwrap();
    // 0.2 deg/sqrt(h) = 0.2 * (pi/180) / 60 rad/sqrt(s)
    assert_relative_eq!(si.gyro_arw_rad_per_sqrt_s, Vector3::repeat(0.2f64.to_radians() / 60.0));
    assert_relative_eq!(si.accel_bias_sigma_mps2, Vector3::repeat(0.3 * 9.80665e-3));
    // RFU -> FRD: sensor up is body -down, sensor forward (y) is body x
    let c_sb = c.imu.sensor_to_body.to_c_sb();
    assert_relative_eq!(c_sb * Vector3::z(), -Vector3::z(), epsilon = 1e-12);
    assert_relative_eq!(c_sb * Vector3::y(), Vector3::x(), epsilon = 1e-12);
    assert_relative_eq!(c_sb * Vector3::x(), Vector3::y(), epsilon = 1e-12);
}

#[test]
fn config_unknown_keys_are_named() {
    let (dir, data, _) = config_dirs();
    for (from, to, key) in [
        ("states = 18", "states = 18\nstate_count = 3", "state_count"),
        ("[output]", "[outptu]", "outptu"),
        ("gyro_bias_tau_s = 3600.0", "gyro_bias_tau_hours = 1.0", "gyro_bias_tau_hours"),
        ("format = \"kingston-csv\" }", "format = \"kingston-csv\", delay = 1 }", "delay"),
        ("yaw_deg = 90.0 }", "yaw_deg = 90.0, heading_deg = 1.0 }", "heading_deg"),
    ] {
        let cfg = write(&dir, "bad.toml", &MINIMAL.replace(from, to));
        let e = RunConfig::from_file_with_data_dir(&cfg, Some(data.clone())).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains(key) && msg.contains("bad.toml") && msg.contains("line "), "{key}: {msg}");
    }
    // a wrong enum value or state count names what is allowed
    let cfg = write(&dir, "bad.toml", &MINIMAL.replace("states = 18", "states = 12"));
    let msg = RunConfig::from_file_with_data_dir(&cfg, Some(data.clone())).unwrap_err().to_string();
    assert!(msg.contains("9, 15, 18 or 21"), "{msg}");
    let cfg = write(&dir, "bad.toml", &MINIMAL.replace("nine-first", "nine-last"));
    let msg = RunConfig::from_file_with_data_dir(&cfg, Some(data)).unwrap_err().to_string();
    assert!(msg.contains("nine-last"), "{msg}");
}

#[test]
fn config_missing_files_and_env_are_named() {
    let (dir, data, cfg) = config_dirs();
    std::fs::remove_file(dir.join("imu.csv")).unwrap();
    let e = RunConfig::from_file_with_data_dir(&cfg, Some(data.clone())).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("inputs.imu.path") && msg.contains(&dir.join("imu.csv").display().to_string()), "{msg}");
    write(&dir, "imu.csv", "");
    let e = RunConfig::from_file_with_data_dir(&cfg, None).unwrap_err();
    assert!(matches!(e, Error::MissingEnv { .. }) && e.to_string().contains("inputs.gnss.path"), "{e}");
    // MSL heights without an undulation
    let cfg2 = write(&dir, "nou.toml", &MINIMAL.replace("geoid_undulation_m = -34.1", ""));
    let msg = RunConfig::from_file_with_data_dir(&cfg2, Some(data.clone())).unwrap_err().to_string();
    assert!(msg.contains("geoid_undulation_m"), "{msg}");
    // a negative noise value
    let cfg3 =
        write(&dir, "neg.toml", &MINIMAL.replace("gyro_arw_deg_per_sqrt_h = 0.2", "gyro_arw_deg_per_sqrt_h = -0.2"));
    let msg = RunConfig::from_file_with_data_dir(&cfg3, Some(data)).unwrap_err().to_string();
    assert!(msg.contains("gyro_arw_deg_per_sqrt_h"), "{msg}");
}

// ---------------------------------------------------------------------------------------------------------
// ---------------------------------------------------------------------------------------------------------
// real data (GINS_DATA)

fn mean3(v: impl Iterator<Item = Vector3<f64>>) -> Vector3<f64> {
    let mut n = 0.0;
    let mut s = Vector3::zeros();
    for x in v {
        s += x;
        n += 1.0;
    }
    s / n
}

// kingston_files and drive0708_files: in crates/gins-io/tests/real_data.rs

#[test]
fn shipped_configs_load_and_read() {
    let Some(data) = data_dir() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (name, n_imu) in [("kingston.toml", 35_305), ("drive_0708.toml", 54_858)] {
        let c = RunConfig::from_file_with_data_dir(&root.join("configs").join(name), Some(data.clone()))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let imu = c.read_imu().unwrap();
        assert_eq!(imu.samples.len(), n_imu, "{name}");
        let gnss = c.read_gnss().unwrap();
        assert!(!gnss.is_empty());
        // both rotations give about -g on body z at rest
        let f = mean3(imu.samples[..500].iter().map(|s| s.dv_mps / s.dt_s));
        assert!(f.z < -9.6 && f.x.abs() < 0.3 && f.y.abs() < 0.3, "{name}: {f}");
        // both height datums give ellipsoidal heights: Kingston ~40 m, drive_0708 ~1584 m
        let h = gnss[0].position.height_m;
        assert!(
            if name.starts_with("kingston") { (h - 39.6).abs() < 3.0 } else { (h - 1584.5).abs() < 3.0 },
            "{name}: {h}"
        );
        assert!(c.read_reference().unwrap().is_some_and(|r| r.len() > 2000), "{name}");
        if name.starts_with("kingston") {
            assert_eq!(c.read_raw_obs().unwrap().map(|o| o.len()), Some(3523));
            assert_eq!(c.read_wheel_speed().unwrap().map(|w| w.len()), Some(3532));
            assert_eq!(c.read_gnss_velocity().unwrap().map(|v| v.len()), Some(3533));
        } else {
            // RTK fixes report 1 cm; the configured floor is 2 cm
            let s = c.gnss.effective_sigma_ned_m(&gnss[0].sigma_ned_m);
            assert_relative_eq!(s, Vector3::repeat(0.02));
        }
    }
}
