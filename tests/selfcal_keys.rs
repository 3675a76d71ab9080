//! Each `[estimate]` key of the run configuration reaches the navigator: read from TOML, turned into the
//! navigator's settings, and on a simulated drive its block is a filter state whose estimate and sigma come
//! out in the solution (a key that is accepted changes the run). Absurd priors and parameters nothing
//! observes are refused with the key named.

use gins::eval::config::RunConfig;
use gins::eval::load;
use gins::nav::{Navigator, Policy, Session};
use ins_sim::{DriveConfig, SimulatedDrive};

const BASE: &str = r#"
[inputs]
gps_week = 2200
imu = { path = "imu.txt", format = "kf-gins" }
gnss = { path = "gnss.txt", format = "kf-gins", heights = "ellipsoid" }
wheel_speed = { path = "wheel.txt", format = "kingston-obd" }
[imu]
sensor_to_body = { roll_deg = 0.0, pitch_deg = 0.0, yaw_deg = 0.0 }
[imu.noise]
gyro_arw_deg_per_sqrt_h = 0.2
accel_vrw_mps_per_sqrt_h = 0.1
gyro_bias_instability_deg_per_h = 1.0
gyro_bias_tau_s = 3600.0
accel_bias_instability_mg = 0.1
accel_bias_tau_s = 3600.0
initial_gyro_bias_sigma_deg_per_h = 10.0
initial_accel_bias_sigma_mg = 1.0
[gnss]
antenna_lever_arm_m = [0.1, 0.0, -1.0]
[wheel]
lever_arm_m = [-1.0, 0.0, 0.3]
speed_sigma_mps = 0.05
[filter]
states = 15
[measurements]
position = true
wheel_speed = WHEEL
nhc = NHC
[alignment]
mode = "nine-first"
[output]
solution = "out/solution.csv"
"#;

/// A configuration with `estimate` as its `[estimate]` table, in a scratch directory of its own.
fn config(tag: &str, estimate: &str, wheel: bool, nhc: bool) -> Result<RunConfig, String> {
    let dir = std::env::temp_dir().join(format!("gins-selfcal-keys-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    for f in ["imu.txt", "gnss.txt", "wheel.txt"] {
        std::fs::write(dir.join(f), "").map_err(|e| e.to_string())?;
    }
    let text = BASE.replace("WHEEL", &wheel.to_string()).replace("NHC", &nhc.to_string()) + "[estimate]\n" + estimate;
    RunConfig::from_toml_str(&text, &dir.join("run.toml"), None).map_err(|e| e.to_string())
}

#[test]
fn each_key_sets_its_block_and_prior_in_si() {
    let c = config(
        "all",
        "time_offset = { initial_s = -0.2, sigma_s = 0.1 }\nantenna_lever_arm = { sigma_m = 0.5 }\n\
         mounting = { initial_deg = [0.0, 1.0, -2.0], sigma_deg = 2.0 }\nwheel_scale = { initial_ppm = 1000.0, sigma_ppm = 20000.0 }\n\
         wheel_latency = { initial_s = 0.1, sigma_s = 0.3 }\nwheel_lever_arm = { sigma_m = 0.4 }\n",
        true,
        true,
    )
    .unwrap();
    let n = load::nav_config(&c).unwrap();
    let cal = &n.calibration;
    let d = 1f64.to_radians();
    assert_eq!(cal.time_offset_s, -0.2);
    assert_eq!(cal.time_offset.map(|m| m.sigma), Some(0.1));
    assert_eq!(n.lever_arm_state.map(|m| m.sigma), Some(0.5));
    assert!((cal.mounting_rpy_rad - nalgebra::Vector3::new(0.0, d, -2.0 * d)).amax() < 1e-15);
    assert!((cal.mounting.unwrap().sigma - 2.0 * d).abs() < 1e-15);
    assert!((cal.wheel_scale - 1e-3).abs() < 1e-15);
    assert!((n.odometer_scale.unwrap().sigma - 0.02).abs() < 1e-15);
    assert_eq!((cal.wheel_latency_s, cal.wheel_latency.map(|m| m.sigma)), (0.1, Some(0.3)));
    assert_eq!(cal.wheel_lever_arm.map(|m| m.sigma), Some(0.4));
    // The lever arms start at the configured ones.
    assert_eq!(n.antenna_lever_b_m, nalgebra::Vector3::new(0.1, 0.0, -1.0));
    assert_eq!(n.wheel_lever_b_m, nalgebra::Vector3::new(-1.0, 0.0, 0.3));
}

#[test]
fn absurd_priors_and_unobserved_parameters_are_refused_by_key() {
    for (est, wheel, nhc, key) in [
        ("time_offset = { sigma_s = 0.0 }", false, false, "estimate.time_offset.sigma_s"),
        ("time_offset = { sigma_s = 100.0 }", false, false, "estimate.time_offset.sigma_s"),
        ("time_offset = { initial_s = 20.0, sigma_s = 0.1 }", false, false, "estimate.time_offset.initial_s"),
        ("antenna_lever_arm = { sigma_m = -1.0 }", false, false, "estimate.antenna_lever_arm.sigma_m"),
        ("mounting = { sigma_deg = 90.0 }", false, true, "estimate.mounting.sigma_deg"),
        ("mounting = { sigma_deg = 2.0 }", false, false, "estimate.mounting"),
        ("wheel_scale = { sigma_ppm = 1e9 }", true, false, "estimate.wheel_scale.sigma_ppm"),
        ("wheel_latency = { sigma_s = 0.3 }", false, false, "estimate.wheel_latency"),
        ("wheel_lever_arm = { sigma_m = 0.5 }", false, false, "estimate.wheel_lever_arm"),
        ("wheel_lever_arm = { sigma_m = nan }", true, false, "estimate.wheel_lever_arm.sigma_m"),
        ("time_offset = { sigma_s = 0.1, sigma_ms = 1.0 }", false, false, "sigma_ms"),
    ] {
        let e = config("bad", &format!("{est}\n"), wheel, nhc).unwrap_err();
        assert!(e.contains(key), "{est}: {e}");
    }
}

/// Run a simulated drive with the navigator settings of the drive and the calibration of `c`.
fn run_with(c: &RunConfig, policy: &Policy) -> gins::nav::Solution {
    let mut dc = DriveConfig::medium_dynamics();
    dc.route.duration_s = 240.0;
    let drive = SimulatedDrive::simulate(&dc, 11).unwrap();
    let rec = gins::paper::sim::recording(&drive);
    let from_config = load::nav_config(c).unwrap();
    let mut n = gins::paper::sim::nav_config(&drive);
    n.calibration = from_config.calibration;
    n.lever_arm_state = from_config.lever_arm_state;
    n.odometer_scale = from_config.odometer_scale;
    let mut s = Session::new(Navigator::new(n).unwrap());
    let fixes = rec.fixes.clone();
    s.run_until(&rec, drive.config.start.add_seconds(240.0), policy, &fixes, &mut |_, _| {}).unwrap();
    s.nav.solution().expect("navigating")
}

#[test]
fn an_accepted_key_is_a_state_of_the_run_with_its_estimate_in_the_solution() {
    let policy = Policy { wheel: true, nhc: true, ..Policy::gnss_only() };
    let none = config("none", "", true, true).unwrap();
    let sol = run_with(&none, &policy);
    assert_eq!(sol.calibration, gins::nav::CalibrationEstimates::default(), "no key, no calibration state");
    let c = config(
        "run",
        "time_offset = { sigma_s = 0.1 }\nantenna_lever_arm = { sigma_m = 0.5 }\nmounting = { sigma_deg = 2.0 }\n\
         wheel_scale = { sigma_ppm = 20000.0 }\nwheel_latency = { sigma_s = 0.3 }\nwheel_lever_arm = { sigma_m = 0.5 }\n",
        true,
        true,
    )
    .unwrap();
    let sol = run_with(&c, &policy);
    let k = sol.calibration;
    // Each block is in: its sigma comes out, and the 240 s drive shrinks the observable ones below their
    // priors (time offset, the horizontal antenna lever arm, mounting pitch and yaw, wheel scale, latency).
    let t = k.time_offset_s.expect("time offset state");
    assert!(t.sigma < 0.5 * 0.1, "time offset sigma {}", t.sigma);
    let l = k.antenna_lever_arm_b_m.expect("lever arm state");
    assert!(l.sigma.x < 0.5 && l.sigma.y < 0.5, "lever arm sigma {:?}", l.sigma);
    let m = k.mounting_rpy_rad.expect("mounting state");
    assert!(m.sigma.y < 2f64.to_radians() && m.sigma.z < 2f64.to_radians(), "mounting sigma {:?}", m.sigma);
    let w = k.wheel_scale.expect("wheel scale state");
    assert!(w.sigma < 0.02, "wheel scale sigma {}", w.sigma);
    let w = k.wheel_latency_s.expect("wheel latency state");
    assert!(w.sigma < 0.3, "wheel latency sigma {}", w.sigma);
    assert!(k.wheel_lever_arm_b_m.is_some(), "wheel lever arm state");
}

#[test]
fn a_time_offset_is_found_and_the_solution_is_given_at_gnss_time() {
    // A simulated drive whose GNSS time tags run 0.1 s ahead of the IMU's: a fix tagged t + 0.1 describes the
    // antenna at IMU time t, so the true offset is +0.1 s; the navigator starts at 0 with a 0.1 s prior.
    let mut dc = DriveConfig::medium_dynamics();
    dc.route.duration_s = 300.0;
    let drive = SimulatedDrive::simulate(&dc, 5).unwrap();
    let mut rec = gins::paper::sim::recording(&drive);
    let dt_true = 0.1;
    for f in &mut rec.fixes {
        f.time = f.time.add_seconds(dt_true);
    }
    let mut n = gins::paper::sim::nav_config(&drive);
    n.calibration.time_offset = Some(ins_kf::ErrorModel::random_constant(0.1));
    let mut s = Session::new(Navigator::new(n).unwrap());
    let fixes = rec.fixes.clone();
    let end = drive.config.start.add_seconds(290.0);
    s.run_until(&rec, end, &Policy { velocities: false, ..Policy::gnss_only() }, &fixes, &mut |_, _| {}).unwrap();
    let sol = s.nav.solution().unwrap();
    let e = sol.calibration.time_offset_s.expect("time offset state");
    // The issue's simulation bound: 0.1 s off at the start, within 5 ms after the drive (RTK fixes of 1-2 cm at
    // 10-20 m/s resolve a millisecond; measured 0.3 ms, sigma 2.1 ms); the sigma honest to 3 sigma.
    assert!((e.value - dt_true).abs() < 0.005, "offset {} s (sigma {})", e.value, e.sigma);
    assert!((e.value - dt_true).abs() < 3.0 * e.sigma + 1e-3, "offset {} s, sigma {}", e.value, e.sigma);
    // The state at GNSS time is the truth at IMU time t - dt (a few cm, the RTK level), the raw INS state is
    // v dt away from it (measured 4 cm and 1.09 m at 10.9 m/s).
    let t = s.nav.state().unwrap().time;
    let truth = drive.truth_state(t.add_seconds(-dt_true));
    let at_gnss = s.nav.state_at_gnss_time().unwrap();
    let raw = s.nav.state().unwrap();
    let d_gnss = (at_gnss.pos_e_m - truth.pos_e_m).norm();
    let d_raw = (raw.pos_e_m - truth.pos_e_m).norm();
    let v = truth.vel_e_mps.norm();
    eprintln!(
        "time offset {:.5} s (sigma {:.5}); state at GNSS time {d_gnss:.3} m, raw {d_raw:.3} m at {v:.1} m/s",
        e.value, e.sigma
    );
    assert!(d_gnss < 0.10, "state at GNSS time {d_gnss} m from the truth at IMU time t - dt");
    assert!(d_raw > 0.5 * v * dt_true, "raw state {d_raw} m off at {v} m/s");
}
