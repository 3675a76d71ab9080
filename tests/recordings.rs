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
    // state (README): 0.013 / 0.011 / 0.092 deg; measured 0.0128 / 0.0109 / 0.0917 deg, standard errors over
    // the eight blocks 0.0004 / 0.0006 / 0.0081 deg.
    near("Kingston roll std, deg", att(0), 0.0128, 0.0013);
    near("Kingston pitch std, deg", att(1), 0.0109, 0.0019);
    near("Kingston heading std, deg", att(2), 0.0917, 0.025);
    // Position against INSPVA with GPS-only fixes (median sigma 3 m), README 0.96 / 0.81 / 1.09 m; standard
    // errors 0.12 / 0.14 / 0.12 m.
    for (i, (want, margin)) in [(0.958, 0.38), (0.812, 0.42), (1.095, 0.37)].into_iter().enumerate() {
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
    // Residual to the RTK fixes at the antenna from steady state, as `gins run` gives it (README): 3.9 / 5.6 /
    // 1.2 cm; measured 3.90 / 5.55 / 1.21 cm, standard errors over the eight blocks 0.46 / 0.93 / 0.17 cm
    // (from 39 s; 3.74 / 5.54 / 1.18 cm from 34 s before the gyro bias was measured at rest).
    for (i, (want, margin)) in [(0.0390, 0.0138), (0.0555, 0.028), (0.0121, 0.0051)].into_iter().enumerate() {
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
    // TTSS (README): 39 s (38.75); margin one validation window (a time has no spread to take). The gyro bias
    // measured at rest holds the heading through the first turn, but it leaves it 2-3.5 deg off the track
    // on the straight after it (as without the velocity updates): a heading the straight does not observe.
    near("drive_0708 TTSS, s", ttss, 38.75, 10.0);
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
    // README (the protocol's reference, 15 states, 2974 outages): 1.00 m RMS horizontal drift (N 0.75,
    // E 0.67, U 0.47), 55 / 66 / 44 % within 1 sigma; standard errors over the eight blocks 0.072 m (0.062 /
    // 0.097 / 0.042 m), 4.4 / 4.2 / 3.0 points.
    assert_eq!(s.count, 2974, "outages");
    near("Kingston 0 SV drift RMS horizontal, m", s.rms_horizontal_m, 1.004, 0.22);
    for (i, (want, margin)) in [(0.748, 0.19), (0.671, 0.30), (0.471, 0.125)].into_iter().enumerate() {
        near(&format!("Kingston 0 SV drift RMS {}, m", ["N", "E", "U"][i]), s.rms_neu_m[i], want, margin);
    }
    for (i, (want, margin)) in [(0.545, 0.131), (0.658, 0.126), (0.439, 0.091)].into_iter().enumerate() {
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
    // README table (15 states, drift against the all-satellite carrier-phase displacement, from the start
    // as the navigator re-estimates it, on the 2064 outages where at least 5 satellites hold): 0 / 2 / 3 SV
    // / WP 0.461 / 0.356 / 0.229 / 0.593 m RMS horizontal (standard errors over the eight blocks 0.046 /
    // 0.031 / 0.025 / 0.060 m); the double differences cut the drift by 22.7 % (2 SV) and 50.4 % (3 SV),
    // standard errors 2.9 and 5.5 points (the paper: 36 and 60 %); within 1 sigma N / E 84 / 89, 83 / 89,
    // 89 / 92 % (standard errors 2.6 / 3.0, 2.7 / 2.7, 2.7 / 2.2 points). Before the zero-velocity update
    // stopped holding a creeping car at rest (GNSS speed under 0.3 m/s, now 0.1): 0.571 / 0.433 / 0.324 m.
    assert!(o.iter().all(|x| x.len() == 2064), "outages {:?}", o.iter().map(Vec::len).collect::<Vec<_>>());
    for (i, (want, margin)) in [(0.461, 0.14), (0.356, 0.093), (0.229, 0.077), (0.593, 0.181)].into_iter().enumerate() {
        let what = format!("Kingston carrier {} RMS horizontal, m", variants[i].label());
        near(&what, sum[i].rms_horizontal_m, want, margin);
    }
    near("Kingston carrier 2 SV reduction", red[0], 0.227, 0.086);
    near("Kingston carrier 3 SV reduction", red[1], 0.504, 0.164);
    assert!(red[1] > red[0], "3 SV cut the drift more than 2 SV: {red:?}");
    let shares = [([0.840, 0.890], [0.077, 0.091]), ([0.830, 0.889], [0.080, 0.082]), ([0.895, 0.916], [0.081, 0.065])];
    for (i, (want, margin)) in shares.into_iter().enumerate() {
        for k in 0..2 {
            let what = format!("Kingston carrier {} within 1 sigma {}", variants[i].label(), ["N", "E"][k]);
            near(&what, sum[i].within_sigma[k], want[k], margin[k]);
        }
    }
}

/// Diagnostic of the double-difference update over outages while moving (every third start, 1 s or
/// `DIAG_LEN` s long; all satellites or the `DIAG_SV` of highest C/N0): the error of the INS position change
/// against the all-satellite carrier-phase displacement without the update, the error the first double
/// differences themselves imply (their weighted least squares on the rows' line-of-sight differences; it
/// matches the 0 SV error, so the model reproduces the phases), and with the updates, measured from the
/// start as it was and as the navigator re-estimates it; the absolute error against INSPVA. Measured (1 s,
/// all satellites, 629 outages): 0 SV 0.059 m, implied minus 0 SV 0.027 m, updated 0.205 m from the start
/// as it was but 0.038 m from the re-estimated start, and against INSPVA 1.291 m without and 1.260 m with
/// the update: the update corrects the start, correctly. Run by hand.
#[test]
#[ignore = "diagnostic of the double-difference update on the Kingston drive: run by hand"]
fn kingston_dd_epoch_diagnostic() {
    use gins::gnss_obs::tdcp;
    use gins::ins_core::earth;
    use gins::ins_kf::BlockId;
    use gins::nav::{Policy, Session};
    use rayon::prelude::*;
    let Some(run) = load_run("kingston.toml", LoadOptions::all()) else { return };
    let mut navcfg = run.nav.clone();
    navcfg.state_set = ins_kf::StateSet::Bias15;
    let rec = &run.recording;
    let len: f64 = std::env::var("DIAG_LEN").ok().and_then(|v| v.parse().ok()).unwrap_or(1.0);
    let k: usize = std::env::var("DIAG_SV").ok().and_then(|v| v.parse().ok()).unwrap_or(0);
    let sc = SweepConfig { outage_s: len, drift_reference: DriftReference::CarrierPhase, ..SweepConfig::default() };
    let fixes = rec.fixes_at_whole_seconds();
    let starts: Vec<_> =
        sweep::outage_starts(t0(&run), rec.imu.last().unwrap().t_end, &sc).unwrap().into_iter().step_by(3).collect();
    let base = Policy { positions: true, carrier: None, wheel: false, ..run.policy.clone() };
    let cps = sweep::checkpoints(rec, Navigator::new(navcfg).unwrap(), &fixes, &starts, &base, &sc).unwrap();
    let dd = run.nav.dd.clone();
    let rows: Vec<[f64; 16]> = cps
        .par_iter()
        .zip(starts.par_iter())
        .filter_map(|(cp, &t)| {
            let cp: &Session = cp.as_ref()?;
            let t1 = t.add_seconds(len);
            let r0 = rec.reference_at(t)?;
            if r0.vel_ned_mps.xy().norm() < 3.0 {
                return None;
            }
            let p0 = cp.nav.antenna_position_e_m()?;
            let disp = sweep::carrier_displacement_e(rec, t, t1, &p0, &dd)?;
            let c_en = earth::c_ne(r0.position.lat_rad, r0.position.lon_rad).transpose();
            let e1 = rec.carrier.iter().find(|c| c.time == t)?.clone();
            let e2 = rec.carrier.iter().find(|c| c.time == t.add_seconds(1.0))?.clone();
            let sel = (k > 0).then(|| sweep::outage_satellites(rec, t, t1, k, dd.lock_tolerance_s));
            if sel.as_ref().is_some_and(|s| s.len() < k) {
                return None;
            }
            let off = Policy { positions: false, velocities: false, carrier: None, wheel: false, nhc: false };
            // 0 SV
            let mut s0 = cp.clone();
            s0.run_until(rec, t1, &off, &fixes, &mut |_, _| {}).ok()?;
            let nav1 = *cp.nav.state()?;
            let mut s0a = cp.clone();
            s0a.run_until(rec, t.add_seconds(1.0), &off, &fixes, &mut |_, _| {}).ok()?;
            let nav2 = *s0a.nav.state()?;
            let err0 = c_en * (s0.nav.antenna_position_e_m()? - p0 - disp);
            // what the double differences say about the error of the INS position change
            let d = tdcp::double_differences(&e1, &e2, &nav1, &nav2, &nalgebra::Vector3::zeros(), &dd).ok()?;
            let m = &d.measurement;
            let h = &m.jacobian.iter().find(|b| b.0 == BlockId::Position)?.1;
            let ri = m.noise_cov.clone().try_inverse()?;
            let n = h.transpose() * &ri * h;
            let x = n.try_inverse()? * h.transpose() * &ri * &m.innovation;
            let implied = c_en * nalgebra::Vector3::new(x[0], x[1], x[2]);
            // all satellites through the navigator
            let mut s1 = cp.clone();
            s1.nav.start_drift_clone().ok()?;
            s1.nav.carrier_epoch(e1.clone(), sel.as_deref()).ok()?;
            let on = Policy { carrier: Some(sel.clone()), ..off.clone() };
            s1.run_until(rec, t1, &on, &fixes, &mut |_, _| {}).ok()?;
            let used = s1.nav.last_report().used(MeasurementKind::DoubleDifference);
            let p1 = s1.nav.antenna_position_e_m()?;
            let err1 = c_en * (p1 - p0 - disp);
            let err1c = c_en * (p1 - s1.nav.drift_start_position_e_m()? - disp);
            let truth1 = earth::geodetic_to_ecef(&rec.reference_at(t1)?.position);
            let abs0 = c_en * (s0.nav.antenna_position_e_m()? - truth1);
            let abs1 = c_en * (p1 - truth1);
            let w = match s1.nav.last_report().outcome(MeasurementKind::DoubleDifference) {
                Some(gins::nav::Outcome::Applied { weight, .. }) => *weight,
                _ => f64::NAN,
            };
            let sig0 = s0.nav.filter()?.block_sigma(BlockId::Velocity).ok()?;
            Some([
                err0.x,
                err0.y,
                implied.x,
                implied.y,
                err1.x,
                err1.y,
                err1c.x,
                err1c.y,
                if used { 1.0 } else { 0.0 },
                d.rows.len() as f64,
                r0.vel_ned_mps.x,
                r0.vel_ned_mps.y,
                abs0.xy().norm_squared(),
                abs1.xy().norm_squared(),
                w,
                sig0[0].hypot(sig0[1]).hypot(sig0[2]),
            ])
        })
        .collect();
    let rms =
        |i: usize| (rows.iter().map(|r| r[i] * r[i] + r[i + 1] * r[i + 1]).sum::<f64>() / rows.len() as f64).sqrt();
    println!(
        "{} moving 1 s outages ({} with the update used): RMS horizontal error of the position change \
         0 SV {:.3} m, 0 SV minus the DD-implied error {:.3} m, after the all-satellite update {:.3} m \
         (from the corrected start {:.3} m)",
        rows.len(),
        rows.iter().filter(|r| r[8] > 0.5).count(),
        rms(0),
        (rows.iter().map(|r| (r[0] - r[2]).powi(2) + (r[1] - r[3]).powi(2)).sum::<f64>() / rows.len() as f64).sqrt(),
        rms(4),
        rms(6)
    );
    let mean = |i: usize| rows.iter().map(|r| r[i]).sum::<f64>() / rows.len() as f64;
    println!(
        "RMS horizontal error against the reference at the end: 0 SV {:.3} m, all-satellite update {:.3} m; \
         mean update weight {:.3}, mean velocity sigma {:.3} m/s",
        mean(12).sqrt(),
        mean(13).sqrt(),
        mean(14),
        mean(15)
    );
    for r in rows.iter().take(40) {
        println!(
            "err0 {:7.3} {:7.3} implied {:7.3} {:7.3} after {:7.3} {:7.3} corr-start {:7.3} {:7.3} used {} rows {} v {:6.2} {:6.2}",
            r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9], r[10], r[11]
        );
    }
}

/// Diagnostic of the double-difference chain over 10 s outages while moving (all satellites, or the `k`
/// of highest C/N0 with `DIAG_SV=k`; the phase sigma floor `DIAG_FLOOR` m): per second, the error of the
/// INS position change over that second before the update (against the carrier-phase displacement of that
/// second), after it, and the all-satellite least squares minus what the double differences imply; and
/// their sums over the ten seconds. An outage whose double differences are refused is left out (that is
/// how one refused outage, 3 m off, was found to carry most of an RMS). Run by hand.
#[test]
#[ignore = "diagnostic of the double-difference chain on the Kingston drive: run by hand"]
fn kingston_dd_chain_diagnostic() {
    use gins::ins_core::earth;
    use gins::nav::{Policy, Session};
    use rayon::prelude::*;
    let Some(run) = load_run("kingston.toml", LoadOptions::all()) else { return };
    let mut navcfg = run.nav.clone();
    navcfg.state_set = ins_kf::StateSet::Bias15;
    let k: usize = std::env::var("DIAG_SV").ok().and_then(|v| v.parse().ok()).unwrap_or(0);
    if let Some(f) = std::env::var("DIAG_FLOOR").ok().and_then(|v| v.parse().ok()) {
        navcfg.dd.sigma_floor_zenith_m = f;
    }
    let rec = &run.recording;
    let sc = SweepConfig { drift_reference: DriftReference::CarrierPhase, ..SweepConfig::default() };
    let fixes = rec.fixes_at_whole_seconds();
    let starts: Vec<_> =
        sweep::outage_starts(t0(&run), rec.imu.last().unwrap().t_end, &sc).unwrap().into_iter().step_by(5).collect();
    let base = Policy { positions: true, carrier: None, wheel: false, ..run.policy.clone() };
    let cps = sweep::checkpoints(rec, Navigator::new(navcfg).unwrap(), &fixes, &starts, &base, &sc).unwrap();
    let dd = run.nav.dd.clone();
    // per outage, per second: [before N, before E, after N, after E]
    let rows: Vec<Vec<[f64; 6]>> = cps
        .par_iter()
        .zip(starts.par_iter())
        .filter_map(|(cp, &t)| {
            let cp: &Session = cp.as_ref()?;
            let r0 = rec.reference_at(t)?;
            if r0.vel_ned_mps.xy().norm() < 3.0 {
                return None;
            }
            let c_en = earth::c_ne(r0.position.lat_rad, r0.position.lon_rad).transpose();
            let sel = (k > 0).then(|| sweep::outage_satellites(rec, t, t.add_seconds(10.0), k, dd.lock_tolerance_s));
            if sel.as_ref().is_some_and(|s| s.len() < k) {
                return None;
            }
            let off = Policy { positions: false, velocities: false, carrier: None, wheel: false, nhc: false };
            let on = Policy { carrier: Some(sel.clone()), ..off.clone() };
            let mut s = cp.clone();
            s.nav.carrier_epoch(rec.carrier.iter().find(|c| c.time == t)?.clone(), sel.as_deref()).ok()?;
            let mut out = Vec::new();
            for i in 1..=10 {
                let (ta, tb) = (t.add_seconds(i as f64 - 1.0), t.add_seconds(i as f64));
                let pa = s.nav.antenna_position_e_m()?;
                let disp = sweep::carrier_displacement_e(rec, ta, tb, &pa, &dd)?;
                let mut free = s.clone();
                free.run_until(rec, tb, &off, &fixes, &mut |_, _| {}).ok()?;
                let before = c_en * (free.nav.antenna_position_e_m()? - pa - disp);
                let (ea, eb) = (
                    rec.carrier.iter().find(|c| c.time == ta)?.clone(),
                    rec.carrier.iter().find(|c| c.time == tb)?.clone(),
                );
                let mut cfg = dd.clone();
                cfg.selected = sel.clone();
                let d = gins::gnss_obs::tdcp::double_differences(
                    &ea,
                    &eb,
                    s.nav.state()?,
                    free.nav.state()?,
                    &nalgebra::Vector3::zeros(),
                    &cfg,
                )
                .ok()?;
                let m = &d.measurement;
                let h = &m.jacobian.iter().find(|b| b.0 == gins::ins_kf::BlockId::Position)?.1;
                let ri = m.noise_cov.clone().try_inverse()?;
                let x = (h.transpose() * &ri * h).try_inverse()? * h.transpose() * &ri * &m.innovation;
                let implied = c_en * nalgebra::Vector3::new(x[0], x[1], x[2]);
                let gap = before - implied;
                s.nav.start_drift_clone().ok()?;
                s.run_until(rec, tb, &on, &fixes, &mut |_, _| {}).ok()?;
                let after = c_en * (s.nav.antenna_position_e_m()? - s.nav.drift_start_position_e_m()? - disp);
                out.push([before.x, before.y, after.x, after.y, gap.x, gap.y]);
            }
            Some(out)
        })
        .collect();
    for i in 0..10 {
        let rms = |j: usize| {
            (rows.iter().map(|r| r[i][j] * r[i][j] + r[i][j + 1] * r[i][j + 1]).sum::<f64>() / rows.len() as f64).sqrt()
        };
        println!(
            "second {}: {} outages, change error before {:.3} m, after {:.3} m, LSQ minus DD-implied {:.3} m",
            i + 1,
            rows.len(),
            rms(0),
            rms(2),
            rms(4)
        );
    }
    let total: Vec<[f64; 2]> =
        rows.iter().map(|r| [r.iter().map(|x| x[2]).sum(), r.iter().map(|x| x[3]).sum()]).collect();
    let rms = (total.iter().map(|x| x[0] * x[0] + x[1] * x[1]).sum::<f64>() / total.len() as f64).sqrt();
    println!("the sum of the ten seconds' change errors: {rms:.3} m RMS horizontal");
    let total: Vec<[f64; 2]> =
        rows.iter().map(|r| [r.iter().map(|x| x[4]).sum(), r.iter().map(|x| x[5]).sum()]).collect();
    let rms = (total.iter().map(|x| x[0] * x[0] + x[1] * x[1]).sum::<f64>() / total.len() as f64).sqrt();
    println!("the sum of the ten seconds' LSQ minus DD-implied: {rms:.3} m RMS horizontal");
}

/// Diagnostic: what became of the double differences (outcome, NIS, robust weight) in the 10 s outages
/// starting at the seconds of week `DIAG_T` (comma-separated; default: the ones of largest 3 SV drift),
/// 3 SV of highest C/N0, with the navigator's velocity sigma at the start. Run by hand.
#[test]
#[ignore = "diagnostic of the double-difference outcomes on the Kingston drive: run by hand"]
fn kingston_dd_outcomes_diagnostic() {
    use gins::nav::Policy;
    let Some(run) = load_run("kingston.toml", LoadOptions::all()) else { return };
    let mut navcfg = run.nav.clone();
    navcfg.state_set = ins_kf::StateSet::Bias15;
    let rec = &run.recording;
    let sc = SweepConfig { drift_reference: DriftReference::CarrierPhase, ..SweepConfig::default() };
    let fixes = rec.fixes_at_whole_seconds();
    let list = std::env::var("DIAG_T").unwrap_or("153690,153694,153698,153702,155449,155451,152693".into());
    let starts: Vec<_> =
        list.split(',').map(|s| ins_core::GpsTime::from_week_sow(1485, s.parse().unwrap()).unwrap()).collect();
    let base = Policy { positions: true, carrier: None, wheel: false, ..run.policy.clone() };
    let cps = sweep::checkpoints(rec, Navigator::new(navcfg).unwrap(), &fixes, &starts, &base, &sc).unwrap();
    for (cp, &t) in cps.iter().zip(&starts) {
        let Some(cp) = cp else { continue };
        let t1 = t.add_seconds(10.0);
        let sel = sweep::outage_satellites(rec, t, t1, 3, run.nav.dd.lock_tolerance_s);
        let mut s = cp.clone();
        let on =
            Policy { positions: false, velocities: false, carrier: Some(Some(sel.clone())), wheel: false, nhc: false };
        s.nav.carrier_epoch(rec.carrier.iter().find(|c| c.time == t).unwrap().clone(), Some(&sel)).unwrap();
        let vs = cp.nav.filter().unwrap().block_sigma(ins_kf::BlockId::Velocity).unwrap();
        let mut outcomes = Vec::new();
        for i in 1..=10 {
            s.run_until(rec, t.add_seconds(i as f64), &on, &fixes, &mut |_, _| {}).unwrap();
            outcomes.push(format!("{:?}", s.nav.last_report().outcome(MeasurementKind::DoubleDifference)));
        }
        println!("{:.0} velocity sigma {:.3?} {:?}: {}", t.sow_s(), vs, sel, outcomes.join(" | "));
        for n in s.log.first_messages.iter().take(5) {
            println!("   {n}");
        }
    }
}
