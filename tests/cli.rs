//! The `gins` command as a user meets it: help and version, exit statuses (2 for usage errors, found before
//! any file is read; 1 for failures, with the reason), on small synthetic KF-GINS recordings written to a
//! temporary directory.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gins(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gins")).args(args).env_remove("GINS_DATA").output().expect("gins runs")
}

fn text(o: &Output) -> (String, String) {
    (String::from_utf8_lossy(&o.stdout).into_owned(), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// A fresh temporary directory for one test.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gins-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A stationary recording of `duration_s` in KF-GINS text (IMU at 100 Hz, fixes and reference at 1 Hz,
/// GPS week 2200 from 1000 s of week) and a run configuration for it; returns the configuration's path.
fn stationary_recording(dir: &Path, duration_s: u32) -> PathBuf {
    let (lat, lon, h) = (30.5, 114.3, 20.0);
    let mut imu = String::new();
    for k in 1..=duration_s * 100 {
        // At rest in FRD: the specific force points up, -g along z, over 10 ms.
        imu.push_str(&format!("{:.2} 0 0 0 0 0 {:.6}\n", 1000.0 + k as f64 * 0.01, -9.7936 * 0.01));
    }
    let mut gnss = String::new();
    let mut nav = String::new();
    for s in 0..=duration_s {
        let t = 1000 + s;
        gnss.push_str(&format!("{t}.000 {lat} {lon} {h} 0.02 0.02 0.04\n"));
        nav.push_str(&format!("2200 {t}.000 {lat} {lon} {h} 0 0 0 0 0 0\n"));
    }
    std::fs::write(dir.join("imu.txt"), imu).unwrap();
    std::fs::write(dir.join("gnss.txt"), gnss).unwrap();
    std::fs::write(dir.join("truth.nav"), nav).unwrap();
    let config = dir.join("run.toml");
    std::fs::write(&config, config_text("imu.txt")).unwrap();
    config
}

/// A complete run configuration (as in gins-eval's config example) reading `imu` and the files above.
fn config_text(imu: &str) -> String {
    format!(
        r#"
name = "still"
[inputs]
gps_week = 2200
imu = {{ path = "{imu}", format = "kf-gins" }}
gnss = {{ path = "gnss.txt", format = "kf-gins", heights = "ellipsoid" }}
reference = {{ path = "truth.nav", format = "kf-gins-nav", heights = "ellipsoid" }}
[imu]
sensor_to_body = {{ roll_deg = 0.0, pitch_deg = 0.0, yaw_deg = 0.0 }}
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
antenna_lever_arm_m = [0.0, 0.0, 0.0]
[filter]
states = 15
[measurements]
position = true
[alignment]
mode = "nine-first"
[output]
solution = "out/solution.csv"
"#
    )
}

#[test]
fn every_subcommand_has_help_naming_its_options() {
    for (sub, options) in [
        ("run", &["--out"][..]),
        ("compare", &["--solution"]),
        ("sweep", &["--variants", "--states", "--length", "--step", "--warm-up", "--first-outage", "--drift", "--out"]),
        ("budget", &["--at"]),
        ("paper", &["--no-progress"]),
        ("noise", &["<CONFIG>"]),
    ] {
        let o = gins(&[sub, "--help"]);
        let (out, err) = text(&o);
        assert_eq!(o.status.code(), Some(0), "gins {sub} --help: {err}");
        assert!(out.contains(&format!("gins {sub}")), "gins {sub} --help:\n{out}");
        for opt in options {
            assert!(out.contains(opt), "gins {sub} --help does not name {opt}:\n{out}");
        }
    }
    // The top-level help lists the subcommands.
    let (out, _) = text(&gins(&["--help"]));
    for sub in ["run", "compare", "sweep", "budget", "paper", "noise"] {
        assert!(out.contains(sub), "{out}");
    }
}

#[test]
fn version_is_the_package_version() {
    let o = gins(&["--version"]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(text(&o).0.trim(), format!("gins {}", env!("CARGO_PKG_VERSION")));
}

#[test]
fn unknown_options_and_repeated_options_are_usage_errors() {
    for args in [
        &["--bogus"][..],
        &["run", "x.toml", "--bogus"],
        &["sweep", "x.toml", "--drift-velocity"],
        &["budget", "--at"],
        &["run", "x.toml", "--out", "a.csv", "--out", "b.csv"],
        &["sweep", "x.toml", "--out", "a", "--out", "b"],
        &["frobnicate"],
    ] {
        let o = gins(args);
        assert_eq!(o.status.code(), Some(2), "gins {args:?}: {}", text(&o).1);
    }
}

#[test]
fn conflicting_drift_references_are_refused() {
    for args in [
        &["sweep", "x.toml", "--drift", "positions", "--drift", "velocity"][..],
        &["sweep", "x.toml", "--drift", "--drift-velocity"],
        &["sweep", "x.toml", "--drift", "nonsense"],
        &["sweep", "x.toml", "--warm-up", "60", "--first-outage", "1200"],
    ] {
        let o = gins(args);
        assert_eq!(o.status.code(), Some(2), "gins {args:?}: {}", text(&o).1);
    }
}

#[test]
fn bad_sweep_settings_exit_2_before_any_file_is_read() {
    // The configuration does not exist: a usage error must be found without opening it.
    let missing = temp_dir("missing").join("no-such-config.toml");
    let m = missing.to_str().unwrap();
    for (args, option) in [
        (vec!["--step", "1e-10"], "--step"),
        (vec!["--step", "0"], "--step"),
        (vec!["--step", "nan"], "--step"),
        (vec!["--length", "0"], "--length"),
        (vec!["--length", "3600.5"], "--length"),
        (vec!["--warm-up", "-1"], "--warm-up"),
        (vec!["--first-outage", "604800"], "--first-outage"),
        (vec!["--states", "12"], "--states"),
        (vec!["--variants", "4sv"], "--variants"),
    ] {
        let mut all = vec!["sweep", m];
        all.extend(&args);
        let o = gins(&all);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "gins {all:?}: {err}");
        assert!(err.contains(option), "gins {all:?} does not name {option}: {err}");
        assert!(!err.contains("no-such-config"), "gins {all:?} read the configuration: {err}");
    }
    // With good settings the missing configuration is the failure (exit 1), named.
    let o = gins(&["sweep", m]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).1.contains("no-such-config.toml"), "{}", text(&o).1);
}

#[test]
fn sweep_on_a_recording_too_short_for_the_warm_up_fails_with_the_reason() {
    let dir = temp_dir("short");
    // 60 s of data cannot hold the 120 s warm-up and one 10 s outage.
    let config = stationary_recording(&dir, 60);
    let out = dir.join("sweep");
    let o = gins(&[
        "sweep",
        config.to_str().unwrap(),
        "--variants",
        "0sv",
        "--states",
        "15",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (stdout, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "stdout: {stdout}\nstderr: {err}");
    assert!(err.contains("too short") && err.contains("warm-up"), "{err}");
    // No summary of nothing was written.
    assert!(!out.join("summary.json").exists());
    assert!(!stdout.contains("0.000"), "{stdout}");
}

#[test]
fn sweep_whose_outages_are_all_skipped_fails_and_writes_null() {
    let dir = temp_dir("still");
    // 150 s at rest: the outages fit (120 s warm-up + 10 s), but a stationary vehicle never validates its
    // heading, so the navigator never runs its full state set and every outage is skipped for that.
    let config = stationary_recording(&dir, 150);
    let out = dir.join("sweep");
    let o = gins(&[
        "sweep",
        config.to_str().unwrap(),
        "--variants",
        "0sv",
        "--states",
        "15",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (stdout, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "stdout: {stdout}\nstderr: {err}");
    assert!(err.contains("no outage used") && err.contains("not yet navigating"), "{err}");
    let json = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(json.contains("\"rms_h_m\": null") && json.contains("\"count\": 0"), "{json}");
}

#[test]
fn budget_prints_the_tables_at_the_lengths_asked() {
    let o = gins(&["budget", "--at", "10,30"]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(!out.is_empty());
    let o = gins(&["budget", "--at", "0"]);
    assert_eq!(o.status.code(), Some(2));
}

/// A recording at rest with white gyro noise of 3 / 1 / 0.5 deg/sqrt(h) on body x / y / z (seeded
/// Box-Muller normals) and 0.2 (m/s)/sqrt(h) on the accelerometers, 60 s at 100 Hz, written over the
/// stationary one.
fn noisy_stationary_recording(dir: &Path) -> PathBuf {
    let config = stationary_recording(dir, 60);
    let arw_rad_per_sqrt_s = [3.0, 1.0, 0.5].map(|a: f64| a.to_radians() / 60.0);
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut normal = move || {
        let (u, v) = (uniform().max(1e-300), uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    };
    let mut imu = String::new();
    for k in 1..=6000 {
        let g: Vec<String> = arw_rad_per_sqrt_s.iter().map(|a| format!("{:.12}", a * 0.1 * normal())).collect();
        // Accelerometers: 0.2 (m/s)/sqrt(h) on each axis.
        let a: Vec<f64> = (0..3).map(|_| 0.2 / 60.0 * 0.1 * normal()).collect();
        imu.push_str(&format!(
            "{:.2} {} {} {} {:.12} {:.12} {:.12}\n",
            1000.0 + k as f64 * 0.01,
            g[0],
            g[1],
            g[2],
            a[0],
            a[1],
            -9.7936 * 0.01 + a[2]
        ));
    }
    std::fs::write(dir.join("imu.txt"), imu).unwrap();
    config
}

#[test]
fn noise_reads_the_white_noise_per_axis_and_prints_the_config_lines() {
    let d = temp_dir("noise");
    let config = noisy_stationary_recording(&d);
    let o = gins(&["noise", config.to_str().unwrap()]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let line = out.lines().find(|l| l.starts_with("gyro_arw_deg_per_sqrt_h = [")).unwrap_or_else(|| panic!("{out}"));
    let v: Vec<f64> = line.split(['[', ']']).nth(1).unwrap().split(',').map(|x| x.trim().parse().unwrap()).collect();
    // 58 s at rest (the first and last 1 s window dropped): about 87 degrees of freedom at tau = 1 s, a
    // relative 1-sigma of 7.6 %; 25 % is 3.3 sigma.
    for (got, want) in v.iter().zip([3.0, 1.0, 0.5]) {
        assert!((got / want - 1.0).abs() < 0.25, "{got} against {want}:\n{out}");
    }
    assert!(out.contains("accel_vrw_mps_per_sqrt_h = ["), "{out}");
}

#[test]
fn noise_and_noise_from_data_fail_without_a_static_segment_long_enough() {
    let d = temp_dir("noise-short");
    // 8 s at rest: shorter than the 10 s minimum.
    let config = stationary_recording(&d, 8);
    let o = gins(&["noise", config.to_str().unwrap()]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("no static segment"), "{err}");
    // The same recording with `imu.noise_from_data`: the run refuses, naming the key.
    let t = config_text("imu.txt")
        .replace("gyro_arw_deg_per_sqrt_h = 0.2\naccel_vrw_mps_per_sqrt_h = 0.1\n", "")
        .replace("[imu.noise]", "noise_from_data = true\n[imu.noise]");
    std::fs::write(&config, t).unwrap();
    let o = gins(&["run", config.to_str().unwrap()]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("imu.noise_from_data") && err.contains("no static segment"), "{err}");
    // With a white-noise key as well, the configuration itself is refused: two sources for one value.
    let t = config_text("imu.txt").replace("[imu.noise]", "noise_from_data = true\n[imu.noise]");
    std::fs::write(&config, t).unwrap();
    let o = gins(&["run", config.to_str().unwrap()]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("gyro_arw_deg_per_sqrt_h") && err.contains("keep one"), "{err}");
}
