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
    // The shipped example: IMU shift 0, position fixes only, the offset estimated from the start measured
    // on the turns (0.1 s prior).
    let Some(shipped) = run("drive_0708_time_offset.toml", &[]) else { return };
    let turns = shipped.turn_time_offset.expect("the start is measured from the turns");
    let (dt, sigma) = final_offset(&shipped);
    // From 0 instead.
    let zero = run(
        "drive_0708_time_offset.toml",
        &[(
            "time_offset = { initial_from_turns = true, sigma_s = 0.1 }",
            "time_offset = { initial_s = 0.0, sigma_s = 0.1 }",
        )],
    )
    .unwrap();
    assert!(zero.turn_time_offset.is_none());
    let (dt0, _) = final_offset(&zero);
    eprintln!(
        "drive_0708 time offset: from the turns {:.4} s (+- {:.4}), estimated from there {dt:.4} s (sigma \
         {sigma:.4}), from 0 {dt0:.4} s",
        turns.offset_s, turns.sigma_s
    );
    // Measured: -0.196 s +- 2.5 ms from the turns; the along-track accelerometer against the positions' speed
    // change gives -0.20 s (an independent check, not in the code): the turn measurement within 3 of its
    // standard errors of -0.196 s, and that standard error under 5 ms.
    assert!((turns.offset_s + 0.196).abs() < 3.0 * turns.sigma_s.max(0.0025), "{turns:?}");
    assert!(turns.sigma_s < 0.005, "{turns:?}");
    // The filter from there: -0.183 s (sigma 1.8 ms); from 0 the same. Bounds: both within 30 ms of the turn
    // measurement (13 ms measured), the sigma under 5 % of the prior.
    assert!((dt - turns.offset_s).abs() < 0.03, "estimated {dt} s against the turns' {}", turns.offset_s);
    assert!((dt0 - turns.offset_s).abs() < 0.03, "from 0: {dt0} s");
    assert!(sigma < 0.005, "sigma {sigma}");
    // The 0 SV sweep (15 states) is within 5 % of the run with the scanned shift (configs/drive_0708.toml,
    // velocities on). Measured: 3.79 m against 3.95 m (4 % better).
    let Some(fixed) = run("drive_0708.toml", &[]) else { return };
    let (a, b) = (sweep_rms(&shipped), sweep_rms(&fixed));
    eprintln!("drive_0708 0 SV RMS horizontal: offset estimated {a:.3} m, scanned -0.25 s fixed {b:.3} m");
    assert!(a < 1.05 * b, "estimated {a} m vs scanned {b} m");
}

#[test]
fn drive_0708_velocity_latency_from_the_positions() {
    // The NAV-PVT velocities against the central differences of the RTK positions. Measured: 0.1274 s
    // +- 0.8 ms, residual 0.027 m/s RMS. Bound: within 3 standard errors of 0.1274 s; physically half
    // the 0.25 s epoch interval (a velocity from the last interval), which that bound contains.
    let Some(r) = run("drive_0708_nhc.toml", &[]) else { return };
    let m = r.velocity_latency.expect("measured");
    eprintln!(
        "drive_0708 velocity latency {:.4} s +- {:.4} s, residual {:.3} m/s",
        m.latency_s, m.sigma_s, m.residual_rms_mps
    );
    assert!((m.latency_s - 0.1274).abs() < 3.0 * m.sigma_s.max(0.0008), "{m:?}");
    assert!((r.nav.velocity_latency_s - m.latency_s).abs() < 1e-12);
    // NHC all along with the mounting estimated, the measured IMU shift, this latency and the measured NHC
    // sigmas: NHC during the outages 1.69 m RMS horizontal (15 states), against 1.87 m with the scanned
    // -0.25 s and no latency on the same outages. The standard error of such a figure over eight blocks is 0.29 m (tests/recordings.rs,
    // NHC): the +- 3 standard errors bound is wide, so the test also asserts the paired comparison (the same
    // 416 outages), which the 0.18 m gain passes by a margin of 0.12 m.
    let nhc = |r: &LoadedRun| {
        let nav = Navigator::new(r.nav.clone()).unwrap();
        let t0 = r.recording.sweep_t0().unwrap();
        let cfg = SweepConfig::default();
        let out = sweep::sweep_with_policy(&r.recording, nav, t0, &[Variant::Nhc], &cfg, &r.policy).unwrap();
        out[0].summary(ErrorKind::EndError).rms_horizontal_m
    };
    let before = run(
        "drive_0708_nhc.toml",
        &[("time_offset_s = -0.196", "time_offset_s = -0.25"), ("velocity_latency_from_positions = true", "")],
    )
    .unwrap();
    let (now, then) = (nhc(&r), nhc(&before));
    eprintln!("drive_0708 NHC, mounting estimated: measured shift and latency {now:.3} m, scanned shift {then:.3} m");
    assert!((now - 1.69).abs() < 0.88, "{now} m");
    assert!(now < then - 0.06, "{now} m against {then} m");
}
