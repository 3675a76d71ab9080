//! The `gins` command as a user meets it: help and version, exit statuses (2 for usage errors, found before
//! any file is read; 1 for failures, with the reason), on small synthetic KF-GINS recordings written to a
//! temporary directory.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gins(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gins")).args(args).env_remove("GINS_DATA").output().expect("gins runs")
}

/// `gins sweep CONFIG --variants 0sv --states 15 --out OUT`.
fn sweep_0sv_15(config: &Path, out: &Path) -> Output {
    gins(&["sweep", config.to_str().unwrap(), "--variants", "0sv", "--states", "15", "--out", out.to_str().unwrap()])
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
        ("run", &["--out", "--format", "--rate", "--every"][..]),
        ("compare", &["--solution"]),
        ("sweep", &["--variants", "--states", "--length", "--step", "--warm-up", "--first-outage", "--drift", "--out"]),
        ("budget", &["--at"]),
        ("suite", &["--data", "--no-simulated", "GINS_DATA"]),
        ("paper", &["--no-progress", "--recorded", "--seeds", "--config"]),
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
    let o = sweep_0sv_15(&config, &out);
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
    let o = sweep_0sv_15(&config, &out);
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

#[test]
fn suite_needs_a_data_directory() {
    // No --data and no GINS_DATA: a usage error, before anything is read.
    let o = gins(&["suite"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--data") && err.contains("GINS_DATA"), "{err}");
    // A directory that is not there: the work failed, naming it.
    let o = gins(&["suite", "--data", "/nonexistent/gins-recordings", "--no-simulated"]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("/nonexistent/gins-recordings"), "{err}");
    assert!(out.is_empty(), "{out}");
    // A directory without the recordings: the minimal configuration names the missing file.
    let dir = temp_dir("suite-empty");
    let o = gins(&["suite", "--data", dir.to_str().unwrap(), "--no-simulated"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("inputs.imu.path") && err.contains(dir.to_str().unwrap()), "{err}");
}

#[test]
fn bad_output_options_exit_2_before_any_file_is_read() {
    for args in [
        &["run", "x.toml", "--format", "xml"][..],
        &["run", "x.toml", "--format", "csv,gpx"],
        &["run", "x.toml", "--rate", "0"],
        &["run", "x.toml", "--rate", "-5"],
        &["run", "x.toml", "--rate", "2000"],
        &["run", "x.toml", "--rate", "fast"],
        &["run", "x.toml", "--rate", "nan"],
        &["run", "x.toml", "--every", "0"],
        &["run", "x.toml", "--every", "-1"],
        &["run", "x.toml", "--rate", "imu", "--rate", "fix"],
        // Two decimations at once.
        &["run", "x.toml", "--rate", "10", "--every", "2"],
        // An --out naming one format's file with another format asked for.
        &["run", "x.toml", "--out", "a.csv", "--format", "kml"],
        &["run", "x.toml", "--out", "a.kml", "--format", "csv,kml"],
    ] {
        let o = gins(args);
        let err = text(&o).1;
        assert_eq!(o.status.code(), Some(2), "gins {args:?}: {err}");
        assert!(!err.contains("x.toml:"), "gins {args:?} read the configuration: {err}");
    }
}

/// Every format at 10 Hz from the IMU-rate solution of a minute at rest (heading given, all states from
/// the start, so the run navigates without motion).
#[test]
fn run_writes_every_format_at_the_rate_asked() {
    let dir = temp_dir("formats");
    let config = stationary_recording(&dir, 60);
    let text_cfg = std::fs::read_to_string(&config)
        .unwrap()
        .replace("mode = \"nine-first\"", "mode = \"all-states\"\ninitial_heading_deg = 0.0");
    std::fs::write(&config, text_cfg).unwrap();
    let out = dir.join("out").join("run");
    let o = gins(&[
        "run",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--format",
        "csv,pos",
        "--format",
        "kml,geojson,nmea,csv",
        "--rate",
        "10",
    ]);
    let (stdout, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{stdout}\n{err}");
    let csv = std::fs::read_to_string(out.with_extension("csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    // 60 s at 10 Hz from the first fix on (the navigator starts at the first fix, 1 s in).
    assert!((585..=600).contains(&rows.len()), "{} rows", rows.len());
    for r in &rows {
        let sow: f64 = r.split(',').nth(1).unwrap().parse().unwrap();
        // On the 0.1 s grid: the IMU samples end on 10 ms ticks and the grid's nodes are among them.
        assert!((sow * 10.0 - (sow * 10.0).round()).abs() < 1e-6, "row at {sow} s off the 10 Hz grid");
    }
    let pos = std::fs::read_to_string(out.with_extension("pos")).unwrap();
    assert_eq!(pos.lines().filter(|l| !l.starts_with('%')).count(), rows.len(), "one .pos line per row");
    let nmea = std::fs::read_to_string(out.with_extension("nmea")).unwrap();
    assert_eq!(nmea.lines().filter(|l| l.starts_with("$GPGGA")).count(), rows.len());
    assert_eq!(nmea.lines().filter(|l| l.starts_with("$GPRMC")).count(), rows.len());
    let kml = std::fs::read_to_string(out.with_extension("kml")).unwrap();
    assert_eq!(kml.matches("<Point>").count(), rows.len());
    let geojson = std::fs::read_to_string(out.with_extension("geojson")).unwrap();
    assert!(geojson.contains(&format!("\"epochs\":{}", rows.len())), "{geojson:.300}");
    // Each format once, though csv was asked twice.
    assert_eq!(stdout.matches("solution (csv)").count(), 1, "{stdout}");
    // --every 5 at the IMU rate: every 5th 100 Hz epoch, a 20 Hz solution.
    let o = gins(&["run", config.to_str().unwrap(), "--out", out.to_str().unwrap(), "--rate", "imu", "--every", "5"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o).1);
    let n = std::fs::read_to_string(&out).unwrap().lines().count() - 1;
    assert!((1_170..=1_200).contains(&n), "{n} rows at every 5th IMU epoch");
}
/// `gins paper --recorded` reads the Kingston recording through GINS_DATA: without it (or with a directory
/// that does not hold the recording) it refuses, saying what is missing, and prints no table; its options
/// alone are usage errors. The default `gins paper` reads no file at all (the main job).
#[test]
fn paper_recorded_refuses_without_the_recordings() {
    let o = gins(&["paper", "--recorded", "--no-progress"]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("GINS_DATA is not set"), "{err}");
    assert!(out.is_empty(), "{out}");

    let missing = temp_dir("no-data").join("absent");
    let o = Command::new(env!("CARGO_BIN_EXE_gins"))
        .args(["paper", "--recorded", "--no-progress"])
        .env("GINS_DATA", &missing)
        .output()
        .unwrap();
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("not a directory") && err.contains("absent"), "{err}");
    assert!(out.is_empty(), "{out}");

    // A directory without the drive: the built-in configuration's first input is named with its path.
    let empty = temp_dir("empty-data");
    let o = Command::new(env!("CARGO_BIN_EXE_gins"))
        .args(["paper", "--recorded", "--no-progress", "--seeds", "1"])
        .env("GINS_DATA", &empty)
        .output()
        .unwrap();
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("navinst-kingston2008"), "{err}");
    assert!(out.is_empty(), "{out}");

    for args in
        [&["paper", "--seeds", "3"][..], &["paper", "--recorded", "--seeds", "0"], &["paper", "--config", "x.toml"]]
    {
        let o = gins(args);
        assert_eq!(o.status.code(), Some(2), "gins {args:?}: {}", text(&o).1);
    }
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

#[test]
fn sweep_states_beyond_the_config_need_their_priors_in_it() {
    // The config names 15 states and gives no prior for the gyro z column or the scale factors: a sweep of 18
    // or 21 states must not make one up (it took a 1e-3 placeholder). The recording is too short for any
    // outage, so an error that is not about the prior means the prior was not checked first.
    let dir = temp_dir("states-priors");
    let config = stationary_recording(&dir, 60);
    for (n, key) in [("18", "initial_gyro_z_column_sigma_ppm"), ("21", "initial_gyro_scale_sigma_ppm")] {
        let o = gins(&["sweep", config.to_str().unwrap(), "--variants", "0sv", "--states", n]);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(1), "--states {n}: {err}");
        assert!(err.contains(&format!("--states {n}")) && err.contains(key), "--states {n}: {err}");
    }
}
