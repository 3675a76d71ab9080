//! Online self-calibration on the recordings (`GINS_DATA`): drive_0708 started with the IMU time offset at
//! 0 instead of the scanned -0.25 s. Bounds from what was measured, each with its margin. Skipped, saying so,
//! without `GINS_DATA`.

use std::path::PathBuf;

use gins::eval::config::RunConfig;
use gins::eval::load::{self, LoadOptions, LoadedRun};
use gins::eval::report;
use gins::eval::stats::ErrorKind;
use gins::eval::sweep::{self, SweepConfig, Variant};
use gins::nav::Navigator;

fn data_dir() -> Option<PathBuf> {
    let v = std::env::var_os("GINS_DATA")?;
    let p = PathBuf::from(v);
    let p = if p.is_relative() { PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(p) } else { p };
    p.is_dir().then_some(p)
}

/// `configs/NAME` with each `(from, to)` replaced once (the first occurrence).
fn run(name: &str, edits: &[(&str, &str)]) -> Option<LoadedRun> {
    let Some(data) = data_dir() else {
        eprintln!("skipped: GINS_DATA not set");
        return None;
    };
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("configs").join(name);
    let mut text = std::fs::read_to_string(&path).expect("config");
    for (from, to) in edits {
        assert!(text.contains(from), "{name} has no `{from}`");
        text = text.replacen(from, to, 1);
    }
    let cfg = RunConfig::from_toml_str(&text, &path, Some(&data)).expect("config loads");
    Some(load::load(&cfg, LoadOptions { carrier: false, wheel: false }).expect("inputs load"))
}

fn final_offset(run: &LoadedRun) -> (f64, f64) {
    let out = report::run_full(&run.recording, Navigator::new(run.nav.clone()).unwrap(), &run.policy).unwrap();
    let e = out.calibration.last().and_then(|c| c.time_offset_s).expect("time offset estimated");
    (e.value, e.sigma)
}

fn sweep_rms(run: &LoadedRun) -> f64 {
    let nav = Navigator::new(run.nav.clone()).unwrap();
    let t0 = run.recording.sweep_t0().unwrap();
    let cfg = SweepConfig::default();
    let r = sweep::sweep_with_policy(&run.recording, nav, t0, &[Variant::Sv0], &cfg, &run.policy).unwrap();
    r[0].summary(ErrorKind::EndError).rms_horizontal_m
}

#[test]
fn drive_0708_time_offset_found_from_zero() {
    // The shipped example: IMU shift 0, position fixes only, the offset estimated from 0 with a 0.1 s prior.
    let Some(zero) = run("drive_0708_time_offset.toml", &[]) else { return };
    let (dt, sigma) = final_offset(&zero);
    // From -0.25 s configured the residual the filter finds, for the same total.
    let scanned = run("drive_0708_time_offset.toml", &[("time_offset_s = 0.0", "time_offset_s = -0.25")]).unwrap();
    let (res, _) = final_offset(&scanned);
    eprintln!("drive_0708 time offset from 0: {dt:.4} s (sigma {sigma:.4}); from -0.25: -0.25 + {res:.4} s");
    // Measured: -0.175 s (sigma 1.7 ms) from 0, -0.213 s from -0.25: the data put the offset near -0.19 s,
    // not the scan's -0.25 s, and the filter's sigma is optimistic (the two starts differ by 38 ms).
    // Bounds: within 0.1 s of the scan (75 ms measured: 25 ms margin); the two starts within 60 ms of each
    // other (38 ms measured); the sigma shrunk to under 5 % of the 0.1 s prior (1.7 % measured).
    assert!((dt + 0.25).abs() < 0.1, "time offset {dt} s");
    assert!((dt - (-0.25 + res)).abs() < 0.06, "from 0: {dt}, from -0.25: {}", -0.25 + res);
    assert!(sigma < 0.005, "sigma {sigma}");
    // The 0 SV sweep (15 states) started at 0 is within 5 % of the run with the scanned shift fixed (same
    // measurements: position fixes only).
    // Measured: 3.81 m against 3.94 m (3 % better).
    let Some(fixed) = run("drive_0708.toml", &[("velocity = true", "velocity = false")]) else { return };
    let (a, b) = (sweep_rms(&zero), sweep_rms(&fixed));
    eprintln!("drive_0708 0 SV RMS horizontal: offset estimated from 0 {a:.3} m, scanned -0.25 s fixed {b:.3} m");
    assert!(a < 1.05 * b, "estimated {a} m vs scanned {b} m");
}
