//! The navigator on the recordings (`GINS_DATA`): full-GNSS runs and outage sweeps, each asserting the
//! figure the README gives for it. Skipped, saying so, without `GINS_DATA`.
//!
//! Every bound is the measured figure plus or minus a margin stated beside it, derived from how much the
//! figure moves over parts of the same data: the compared epochs or the outages are cut into eight
//! consecutive blocks in time (6-7 minutes of Kingston, 52 outages of drive_0708), the figure is computed
//! on each block, and the standard error of the whole-data figure is taken as the spread (sample standard
//! deviation) of the block figures over sqrt(8). Bounds are the measured value +- 3 standard errors
//! (rounded out): a change of the code that moves a figure by more than resampling the drive would is
//! caught, one within it is not. Counts (outages) are asserted exactly: they follow from the protocol.
//! `cargo test --release --test recordings -- --nocapture` prints each figure with its block spread.

use std::path::PathBuf;

use gins::eval::config::RunConfig;
use gins::eval::load::{self, LoadOptions, LoadedRun};
use gins::eval::report::{self, RunOutput};
use gins::eval::stats::{ErrorKind, OutageResult, SweepSummary};
use gins::eval::sweep::{self, DriftReference, SweepConfig, Variant};
use gins::io::SolutionRow;
use gins::nav::{MeasurementKind, Navigator};

fn data_dir() -> Option<PathBuf> {
    let v = std::env::var_os("GINS_DATA")?;
    let p = PathBuf::from(v);
    let p = if p.is_relative() { PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(p) } else { p };
    p.is_dir().then_some(p)
}

fn load_run(name: &str, what: LoadOptions) -> Option<LoadedRun> {
    let Some(data) = data_dir() else {
        eprintln!("skipped: GINS_DATA not set");
        return None;
    };
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("configs").join(name);
    let cfg = RunConfig::from_file_with_data_dir(&path, Some(data)).expect("config loads");
    Some(load::load(&cfg, what).expect("inputs load"))
}

fn t0(run: &LoadedRun) -> ins_core::GpsTime {
    run.recording.sweep_t0().unwrap()
}

const BLOCKS: usize = 8;

/// The standard error of a whole-data figure from its per-block values: their spread / sqrt(n).
fn standard_error(block_values: &[f64]) -> f64 {
    let n = block_values.len() as f64;
    let mean = block_values.iter().sum::<f64>() / n;
    let var = block_values.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (var / n).sqrt()
}

/// `items` cut into `BLOCKS` consecutive blocks of (nearly) equal length.
fn blocks<T>(items: &[T]) -> impl Iterator<Item = &[T]> {
    let n = items.len().div_ceil(BLOCKS);
    items.chunks(n.max(1))
}

/// Assert `value` within `want +- margin`, saying what it is.
#[track_caller]
fn near(what: &str, value: f64, want: f64, margin: f64) {
    assert!(
        (value - want).abs() <= margin,
        "{what}: {value:.4} is outside {want} +- {margin} (measured value +- 3 standard errors)"
    );
}

/// A figure of the whole data and its standard error from the blocks, printed.
fn figure(what: &str, whole: f64, per_block: impl IntoIterator<Item = f64>) -> f64 {
    let b: Vec<f64> = per_block.into_iter().collect();
    let se = standard_error(&b);
    eprintln!("{what}: {whole:.4} (blocks {b:.4?}, standard error {se:.4})");
    whole
}

/// Outages whose start is in every variant, per variant (same order as `results`).
fn common(results: &[Vec<OutageResult>]) -> Vec<Vec<OutageResult>> {
    let key = |o: &OutageResult| (o.start_sow_s * 1e3).round() as i64;
    let mut keep: std::collections::BTreeSet<i64> = results[0].iter().map(key).collect();
    for r in &results[1..] {
        let k: std::collections::BTreeSet<i64> = r.iter().map(key).collect();
        keep = keep.intersection(&k).copied().collect();
    }
    results.iter().map(|r| r.iter().filter(|o| keep.contains(&key(o))).copied().collect()).collect()
}

fn summary(o: &[OutageResult], kind: ErrorKind) -> SweepSummary {
    SweepSummary::from_outages(o, 0, kind)
}

fn compared_rows(out: &RunOutput, from: ins_core::GpsTime) -> Vec<SolutionRow> {
    out.rows.iter().filter(|r| r.time >= from).cloned().collect()
}

/// Print the whole-data figure `i` (N, E, U) of a comparison with its block spread.
fn rms_figure(what: &str, c: &report::Comparison, parts: &[report::Comparison], i: usize) -> f64 {
    figure(&format!("{what} RMS {}, m", ["N", "E", "U"][i]), c.rms_neu_m[i], parts.iter().map(|p| p.rms_neu_m[i]))
}

#[test]
fn kingston_full_gnss_attitude_and_position_against_inspva() {
    // The full-GNSS run uses neither the raw observations nor the OBD speed.
    let Some(run) = load_run("kingston.toml", LoadOptions { carrier: false, wheel: false }) else { return };
    let out = report::run_full(&run.recording, Navigator::new(run.nav.clone()).unwrap(), &run.policy).unwrap();
    out.check().expect("a trustworthy run");
    let (tol, v_min) = (run.nav.heading_tolerance_rad, run.nav.track_min_speed_mps);
    let from = out.steady_from(tol, v_min).expect("steady state");
    let lever = run.nav.antenna_lever_b_m;
    let c = report::compare(&out.rows, &lever, &run.recording, from).unwrap();
    let rows = compared_rows(&out, from);
    let parts: Vec<report::Comparison> =
        blocks(&rows).map(|b| report::compare(b, &lever, &run.recording, from).unwrap()).collect();
    eprintln!("Kingston: {} epochs compared from steady state; counters\n{}", c.count, out.counters);
    let a = c.attitude.as_ref().expect("INSPVA has attitude");
    let att = |i: usize| {
        let name = ["roll", "pitch", "heading"][i];
        figure(
            &format!("Kingston attitude std {name}, deg"),
            a.std_rad[i].to_degrees(),
            parts.iter().map(|p| p.attitude.as_ref().unwrap().std_rad[i].to_degrees()),
        )
    };
    // Attitude against INSPVA (the SPAN solution of the same IMU class), mounting offset removed, from steady
    // state (README): 0.013 / 0.013 / 0.103 deg; measured 0.0129 / 0.0132 / 0.1029 deg, standard errors over
    // the eight blocks 0.0004 / 0.0015 / 0.0102 deg.
    near("Kingston roll std, deg", att(0), 0.0129, 0.0013);
    near("Kingston pitch std, deg", att(1), 0.0132, 0.0045);
    near("Kingston heading std, deg", att(2), 0.103, 0.031);
    // Position against INSPVA with GPS-only fixes (median sigma 3 m), README 0.92 / 0.84 / 1.10 m; standard
    // errors 0.10 / 0.12 / 0.12 m.
    for (i, (want, margin)) in [(0.92, 0.31), (0.84, 0.37), (1.10, 0.37)].into_iter().enumerate() {
        near(
            &format!("Kingston position RMS {}, m", ["N", "E", "U"][i]),
            rms_figure("Kingston position", &c, &parts, i),
            want,
            margin,
        );
    }
    // Time to steady state, both definitions (README): 58 s from first motion, most of it slow city turning
    // where the antenna's track leaves the heading by more than 2 degrees. A time has no blocks: the margin
    // is one validation window (10 epochs of 1 s), the granularity of the definition.
    let ttss = out.ttss_s(tol, v_min).expect("steady state");
    let ttss_imu = out.ttss_imu_track_s(tol, v_min).expect("steady state");
    let p = out.counters.kind(MeasurementKind::Position);
    eprintln!(
        "Kingston TTSS {ttss} s (IMU track {ttss_imu} s); fixes offered {} used {} rejected {}",
        p.offered,
        p.used(),
        p.rejected
    );
    near("Kingston TTSS, s", ttss, 58.0, 10.0);
    near("Kingston TTSS against the IMU track, s", ttss_imu, 58.0, 10.0);
    // Multipath outliers gated, the filter never locked out: 5 of 3531 fixes rejected; bound: the count plus
    // 3 sqrt(count) (a Poisson count's 3 sigma).
    assert!(p.rejected <= 12, "{}", out.counters);
}

#[test]
fn drive_0708_full_rtk_fits_the_fixes() {
    let Some(run) = load_run("drive_0708.toml", LoadOptions { carrier: false, wheel: false }) else { return };
    let out = report::run_full(&run.recording, Navigator::new(run.nav.clone()).unwrap(), &run.policy).unwrap();
    out.check().expect("a trustworthy run");
    let (tol, v_min) = (run.nav.heading_tolerance_rad, run.nav.track_min_speed_mps);
    let from = out.steady_from(tol, v_min).expect("steady state");
    let lever = run.nav.antenna_lever_b_m;
    let c = report::compare(&out.rows, &lever, &run.recording, from).unwrap();
    let rows = compared_rows(&out, from);
    let parts: Vec<report::Comparison> =
        blocks(&rows).map(|b| report::compare(b, &lever, &run.recording, from).unwrap()).collect();
    // Residual to the RTK fixes at the antenna from steady state, as `gins run` gives it (README): 3.9 / 5.8 /
    // 1.2 cm; measured 3.86 / 5.84 / 1.19 cm, standard errors over the eight blocks 0.35 / 1.01 / 0.16 cm
    // (from 62 s; 3.74 / 5.54 / 1.18 cm from 34 s before the gyro bias was measured at rest).
    for (i, (want, margin)) in [(0.0386, 0.0105), (0.0584, 0.030), (0.0119, 0.0048)].into_iter().enumerate() {
        let x = rms_figure("drive_0708 residual", &c, &parts, i);
        near(&format!("drive_0708 residual RMS {}, m", ["N", "E", "U"][i]), x, want, margin);
    }
    let p = out.counters.kind(MeasurementKind::Position);
    let ttss = out.ttss_s(tol, v_min).expect("steady state");
    eprintln!(
        "drive_0708: TTSS {ttss} s (IMU track {:?} s); fixes offered {} used {} rejected {}\n{}",
        out.ttss_imu_track_s(tol, v_min),
        p.offered,
        p.used(),
        p.rejected,
        out.counters
    );
    // TTSS (README): 62 s; margin one validation window (a time has no spread to take). The gyro bias
    // measured at rest holds the heading through the first turn, but it leaves it 2-3.5 deg off the track
    // on the straight after it (as without the velocity updates): a heading the straight does not observe.
    near("drive_0708 TTSS, s", ttss, 62.0, 10.0);
    // 12 of 2184 fixes rejected (the robust gate); bound: the count + 3 sqrt(count).
    assert!(p.rejected <= 23, "{}", out.counters);
}

/// The summary of a variant, printing its figures with their block spreads.
fn print_variant(what: &str, o: &[OutageResult], kind: ErrorKind) -> SweepSummary {
    let s = summary(o, kind);
    let bl: Vec<SweepSummary> = blocks(o).map(|b| summary(b, kind)).collect();
    figure(
        &format!("{what}: {} outages, RMS horizontal, m", s.count),
        s.rms_horizontal_m,
        bl.iter().map(|b| b.rms_horizontal_m),
    );
    for i in 0..3 {
        figure(&format!("{what}: RMS {}, m", ["N", "E", "U"][i]), s.rms_neu_m[i], bl.iter().map(|b| b.rms_neu_m[i]));
        let what = format!("{what}: within 1 sigma {}", ["N", "E", "U"][i]);
        figure(&what, s.within_sigma[i], bl.iter().map(|b| b.within_sigma[i]));
    }
    s
}

/// The reduction of the RMS horizontal of `o` against `base` (same outages), printed with its block spread.
fn print_reduction(what: &str, o: &[OutageResult], base: &[OutageResult], kind: ErrorKind) -> f64 {
    let red = |o: &[OutageResult], b: &[OutageResult]| {
        1.0 - summary(o, kind).rms_horizontal_m / summary(b, kind).rms_horizontal_m
    };
    figure(what, red(o, base), blocks(o).zip(blocks(base)).map(|(a, b)| red(a, b)))
}

#[test]
fn drive_0708_outage_sweep_0sv_and_nhc() {
    let Some(run) = load_run("drive_0708.toml", LoadOptions { carrier: false, wheel: false }) else { return };
    let nav = Navigator::new(run.nav.clone()).unwrap();
    let variants = [Variant::Sv0, Variant::Nhc];
    let res = sweep::sweep_with_policy(&run.recording, nav, t0(&run), &variants, &SweepConfig::default(), &run.policy)
        .unwrap();
    let o: Vec<Vec<OutageResult>> = res.iter().map(|r| r.outages.clone()).collect();
    let s0 = print_variant("drive_0708 0 SV", &o[0], ErrorKind::EndError);
    let sn = print_variant("drive_0708 NHC", &o[1], ErrorKind::EndError);
    let red = print_reduction("drive_0708 NHC reduction vs 0 SV", &o[1], &o[0], ErrorKind::EndError);
    // README (15 states, 416 outages): 0 SV 3.95 m RMS horizontal end error (N 2.38, E 3.14, U 0.56),
    // 50 / 48 / 54 % within 1 sigma; standard errors over the eight blocks 0.45 m (0.28 / 0.48 / 0.074 m),
    // 4.8 / 5.8 points. The error changes a lot along the drive (blocks 2.2-5.7 m): the margins are wide.
    assert_eq!((s0.count, sn.count), (416, 416), "outages");
    near("drive_0708 0 SV RMS horizontal, m", s0.rms_horizontal_m, 3.95, 1.34);
    for (i, (want, margin)) in [(2.384, 0.85), (3.145, 1.43), (0.558, 0.23)].into_iter().enumerate() {
        near(&format!("drive_0708 0 SV RMS {}, m", ["N", "E", "U"][i]), s0.rms_neu_m[i], want, margin);
    }
    near("drive_0708 0 SV within 1 sigma N", s0.within_sigma[0], 0.498, 0.144);
    near("drive_0708 0 SV within 1 sigma E", s0.within_sigma[1], 0.476, 0.175);
    // NHC during the outage (README): 2.02 m, 62 / 59 % within 1 sigma (standard errors 0.29 m, 6.3 / 3.8
    // points); it halves the 0 SV error: reduction 48.9 % (standard error 4.9 points).
    near("drive_0708 NHC RMS horizontal, m", sn.rms_horizontal_m, 2.02, 0.88);
    near("drive_0708 NHC within 1 sigma N", sn.within_sigma[0], 0.615, 0.19);
    near("drive_0708 NHC within 1 sigma E", sn.within_sigma[1], 0.587, 0.115);
    near("drive_0708 NHC reduction against 0 SV", red, 0.489, 0.147);
}

#[test]
fn kingston_0sv_drift_against_inspva_positions() {
    let Some(run) = load_run("kingston.toml", LoadOptions { carrier: false, wheel: false }) else { return };
    let mut nav = run.nav.clone();
    nav.state_set = ins_kf::StateSet::Bias15;
    let cfg = SweepConfig { drift_reference: DriftReference::Position, ..SweepConfig::default() };
    let res = sweep::sweep_with_policy(
        &run.recording,
        Navigator::new(nav).unwrap(),
        t0(&run),
        &[Variant::Sv0],
        &cfg,
        &run.policy,
    )
    .unwrap();
    let s = print_variant("Kingston 0 SV drift vs INSPVA positions", &res[0].outages, ErrorKind::Drift);
    // README (the protocol's reference, 15 states, 2974 outages): 1.04 m RMS horizontal drift (N 0.77,
    // E 0.71, U 0.47), 53 / 64 / 44 % within 1 sigma; standard errors over the eight blocks 0.080 m (0.069 /
    // 0.083 / 0.041 m), 4.4 / 3.1 / 3.1 points.
    assert_eq!(s.count, 2974, "outages");
    near("Kingston 0 SV drift RMS horizontal, m", s.rms_horizontal_m, 1.04, 0.24);
    for (i, (want, margin)) in [(0.767, 0.21), (0.706, 0.25), (0.471, 0.125)].into_iter().enumerate() {
        near(&format!("Kingston 0 SV drift RMS {}, m", ["N", "E", "U"][i]), s.rms_neu_m[i], want, margin);
    }
    for (i, (want, margin)) in [(0.533, 0.133), (0.642, 0.093), (0.437, 0.092)].into_iter().enumerate() {
        near(&format!("Kingston 0 SV drift within 1 sigma {}", ["N", "E", "U"][i]), s.within_sigma[i], want, margin);
    }
}

#[test]
fn kingston_partial_coverage_drift_against_the_carrier_phase() {
    let Some(run) = load_run("kingston.toml", LoadOptions::all()) else { return };
    let mut nav = run.nav.clone();
    nav.state_set = ins_kf::StateSet::Bias15;
    let variants = [Variant::Sv0, Variant::Sv2, Variant::Sv3, Variant::Wp];
    let cfg = SweepConfig { drift_reference: DriftReference::CarrierPhase, ..SweepConfig::default() };
    let res =
        sweep::sweep_with_policy(&run.recording, Navigator::new(nav).unwrap(), t0(&run), &variants, &cfg, &run.policy)
            .unwrap();
    let o = common(&res.iter().map(|r| r.outages.clone()).collect::<Vec<_>>());
    let sum: Vec<SweepSummary> = variants
        .iter()
        .zip(&o)
        .map(|(v, x)| print_variant(&format!("Kingston carrier {}", v.label()), x, ErrorKind::Drift))
        .collect();
    let red: Vec<f64> = (1..3)
        .map(|i| {
            let what = format!("Kingston carrier {} reduction vs 0 SV", variants[i].label());
            print_reduction(&what, &o[i], &o[0], ErrorKind::Drift)
        })
        .collect();
    // README table (15 states, drift against the all-satellite carrier-phase displacement, on the 2064
    // outages where at least 5 satellites hold): 0 / 2 / 3 SV / WP 0.571 / 0.449 / 0.369 / 0.712 m RMS
    // horizontal (standard errors over the eight blocks 0.082 / 0.058 / 0.062 / 0.079 m); the double
    // differences cut the drift by 21.4 % (2 SV) and 35.5 % (3 SV), standard errors 2.3 and 4.6 points (the
    // paper: 36 and 60 %); within 1 sigma N / E 82 / 85, 81 / 78, 83 / 65 % (standard errors 3.1 / 3.1,
    // 3.6 / 4.3, 2.5 / 3.3 points).
    assert!(o.iter().all(|x| x.len() == 2064), "outages {:?}", o.iter().map(Vec::len).collect::<Vec<_>>());
    for (i, (want, margin)) in [(0.571, 0.25), (0.449, 0.175), (0.369, 0.187), (0.712, 0.237)].into_iter().enumerate() {
        let what = format!("Kingston carrier {} RMS horizontal, m", variants[i].label());
        near(&what, sum[i].rms_horizontal_m, want, margin);
    }
    near("Kingston carrier 2 SV reduction", red[0], 0.214, 0.07);
    near("Kingston carrier 3 SV reduction", red[1], 0.355, 0.137);
    assert!(red[1] > red[0], "3 SV cut the drift more than 2 SV: {red:?}");
    let shares = [([0.820, 0.851], [0.092, 0.093]), ([0.806, 0.784], [0.107, 0.129]), ([0.829, 0.653], [0.075, 0.1])];
    for (i, (want, margin)) in shares.into_iter().enumerate() {
        for k in 0..2 {
            let what = format!("Kingston carrier {} within 1 sigma {}", variants[i].label(), ["N", "E"][k]);
            near(&what, sum[i].within_sigma[k], want[k], margin[k]);
        }
    }
}
