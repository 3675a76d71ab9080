//! "A SiIMU01 on the Kingston drive": the paper's partial-coverage claim (a MEMS IMU bridging a 10 s outage
//! with the time-differenced carrier phase of 2 or 3 satellites cuts the horizontal error by 36 % and 60 %)
//! tested on real satellites. Kingston's own IMU is tactical grade (0.5 m drift in 10 s), which hides the
//! gain; `configs/kingston_siimu01.toml` injects a SiIMU01's errors into the recorded increments
//! (`[imu.inject]`, ins-sim's `inject`) and runs the navigator with the SiIMU01 noise preset. The sweep is
//! the one of `kingston_outage_sweep_drift` in `recordings.rs` (10 s outages every 1 s, the protocol's step, drift against the
//! all-satellite carrier-phase displacement), once per seed, seeds in parallel.
//!
//! The 2 and 3 SV variants are run twice: with the sweep's satellites (highest C/N0) and with the
//! geometry-aware choice of `gnss_obs::select_satellites_geometry` (the subset whose double differences leave
//! the least horizontal variance, given the navigator's predicted 0 SV drift covariance of the outage).
//!
//! The ignored tests measure the README's figures and findings: the recorded paper tables over 10 seeds
//! (`gins paper --recorded`), the injected error budget term by term, the double differences' sigma floor
//! from the data, the drift from the corrected outage start, the outliers among the satellites of highest
//! C/N0.
//!
//! `GINS_DATA=<data dir> cargo test --test injected_kingston -- --nocapture` runs 3 seeds (the CI test);
//! `... -- --ignored --nocapture` runs the 10-seed figure of the README. Skipped, saying so, without
//! `GINS_DATA`.

use std::collections::BTreeSet;
use std::path::PathBuf;

use gins::eval::config::RunConfig;
use gins::eval::load::{self, LoadOptions, LoadedRun};
use gins::eval::stats::{ErrorKind, OutageResult, SweepSummary};
use gins::eval::sweep::{self, DriftReference, SweepConfig, Variant};
use gins::gnss_obs::{self, SvId};
use gins::ins_core::{GpsTime, earth};
use gins::ins_sim;
use gins::nav::{Navigator, Policy, Recording, Session};
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

fn data_dir() -> Option<PathBuf> {
    let v = std::env::var_os("GINS_DATA")?;
    let p = PathBuf::from(v);
    let p = if p.is_relative() { PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(p) } else { p };
    p.is_dir().then_some(p)
}

/// The configuration and the recording *without* injection (each seed injects into a copy).
fn load_clean() -> Option<(RunConfig, LoadedRun)> {
    let Some(data) = data_dir() else {
        eprintln!("skipped: GINS_DATA not set");
        return None;
    };
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("configs/kingston_siimu01.toml");
    let cfg = RunConfig::from_file_with_data_dir(&path, Some(data)).expect("config loads");
    let mut clean = cfg.clone();
    assert!(clean.imu.inject.is_some(), "the config injects");
    clean.imu.inject = None;
    let run = load::load(&clean, LoadOptions::all()).expect("inputs load");
    Some((cfg, run))
}

/// One seed's sweep: the per-variant outages (by label) and the injection's turn-on gyro bias.
struct SeedResult {
    seed: u64,
    variants: Vec<(String, Vec<OutageResult>)>,
    gyro_bias_deg_per_h: [f64; 3],
}

fn sweep_config() -> SweepConfig {
    SweepConfig { drift_reference: DriftReference::CarrierPhase, ..SweepConfig::default() }
}

/// How a partial-coverage outage picks its satellites.
#[derive(Clone, Copy, PartialEq)]
enum Choice {
    /// The sweep's: highest C/N0 (`gnss_obs::select_satellites`).
    Cn0,
    /// `gnss_obs::select_satellites_geometry`, with the navigator's predicted 0 SV drift covariance.
    Geometry,
}

/// One outage of `k` satellites from a checkpoint, the way the sweep runs one (its run function is private;
/// this one is checked against it in the test: `Choice::Cn0` gives the sweep's numbers), drift against the
/// carrier-phase displacement.
fn outage(
    cp: &Session,
    rec: &Recording,
    fixes: &[gins::io::GnssFix],
    t: GpsTime,
    k: usize,
    choice: Choice,
    start: Start,
) -> Option<OutageResult> {
    let cfg = sweep_config();
    let t_end = t.add_seconds(cfg.outage_s);
    let dd = cp.nav.config().dd.clone();
    let i0 = rec.carrier.partition_point(|c| c.time < t);
    let i1 = rec.carrier.partition_point(|c| c.time <= t_end);
    let epochs: Vec<gnss_obs::ObsEpoch> = rec.carrier[i0..i1].iter().map(|e| (**e).clone()).collect();
    let p0 = cp.nav.antenna_position_e_m()?;
    let run = |sel: Option<Vec<SvId>>| -> Option<(Vector3<f64>, Vector3<f64>, Vector3<f64>)> {
        let mut s = cp.clone();
        s.nav.start_drift_clone().ok()?;
        let policy =
            Policy { positions: false, velocities: false, carrier: sel.clone().map(Some), wheel: false, nhc: false };
        if let Some(sel) = &sel
            && let Some(c) = rec.carrier.iter().find(|c| c.time == t)
        {
            s.nav.carrier_epoch(c.clone(), Some(sel)).ok()?;
        }
        s.run_until(rec, t_end, &policy, fixes, &mut |_, _| {}).ok()?;
        let _ = s.nav.end_carrier();
        Some((s.nav.antenna_position_e_m()?, s.nav.drift_sigma_ned_m()?, s.nav.drift_start_position_e_m()?))
    };
    let sel = match choice {
        Choice::Cn0 => gnss_obs::select_satellites(&epochs, k, dd.lock_tolerance_s),
        Choice::Geometry => {
            // The INS-only covariance of the position change over the outage (what the double differences
            // constrain), from a 0 SV run of the same outage: diagonal, NED.
            let (_, sig0, _) = run(None)?;
            let p = Matrix3::from_diagonal(&sig0.map(|x| x * x));
            gnss_obs::select_satellites_geometry(&epochs, k, dd.lock_tolerance_s, &p0, &p, dd.sigma_floor_zenith_m)
        }
    };
    if sel.len() < k {
        return None;
    }
    let (p1, dsig, p0_corrected) = run(Some(sel))?;
    // The displacement is linearised at the start as it was, as the sweep does.
    let disp = sweep::carrier_displacement_e(rec, t, t_end, &p0, &dd)?;
    let p0 = if start == Start::Corrected { p0_corrected } else { p0 };
    let r0 = rec.reference_at(t)?;
    let c_en = earth::c_ne(r0.position.lat_rad, r0.position.lon_rad).transpose();
    let d = c_en * (p1 - p0 - disp);
    let drift = [d.x, d.y, -d.z];
    Some(OutageResult {
        start_sow_s: t.sow_s(),
        end_error_neu_m: [f64::NAN; 3],
        drift_neu_m: drift,
        sigma_neu_m: [f64::NAN; 3],
        drift_sigma_neu_m: [dsig.x, dsig.y, dsig.z],
    })
}

/// Where the drift is measured from.
#[derive(Clone, Copy, PartialEq)]
enum Start {
    /// The antenna position at the outage start as the navigator had it then.
    AsThen,
    /// The sweep's: as the navigator estimates it at the outage end (`Navigator::drift_start_position_e_m`).
    Corrected,
}

/// The outages of `k` satellites chosen by `choice`, over the sweep's checkpoints.
fn by_hand(rec: &Recording, nav: &Navigator, policy: &Policy, k: usize, choice: Choice) -> Vec<OutageResult> {
    by_hand_from(rec, nav, policy, k, choice, Start::Corrected)
}

fn by_hand_from(
    rec: &Recording,
    nav: &Navigator,
    policy: &Policy,
    k: usize,
    choice: Choice,
    start: Start,
) -> Vec<OutageResult> {
    let cfg = sweep_config();
    let fixes = rec.fixes_at_whole_seconds();
    let t0 = rec.sweep_t0().unwrap();
    let end = rec.imu.last().unwrap().t_end;
    let starts = sweep::outage_starts(t0, end, &cfg).expect("outage starts");
    let base = Policy { positions: true, carrier: None, wheel: false, ..policy.clone() };
    let cps = sweep::checkpoints(rec, nav.clone(), &fixes, &starts, &base, &cfg).expect("checkpoints");
    cps.par_iter()
        .zip(starts.par_iter())
        .filter_map(|(cp, &t)| cp.as_ref().and_then(|cp| outage(cp, rec, &fixes, t, k, choice, start)))
        .collect()
}

fn sweep_seed(cfg: &RunConfig, clean: &LoadedRun, seed: u64, variants: &[Variant], geometry: bool) -> SeedResult {
    let mut c = cfg.clone();
    c.imu.inject.as_mut().expect("inject").seed = seed;
    let (imu, report) = load::inject_imu(&c, clean.recording.imu.clone()).expect("injection");
    let report = report.expect("a report");
    let mut rec = clean.recording.clone();
    rec.imu = imu;
    let nav = Navigator::new(clean.nav.clone()).unwrap();
    let t0 = rec.sweep_t0().unwrap();
    let res = sweep::sweep_with_policy(&rec, nav.clone(), t0, variants, &sweep_config(), &clean.policy).expect("sweep");
    let mut out: Vec<(String, Vec<OutageResult>)> =
        res.into_iter().map(|r| (r.variant.label().to_string(), r.outages)).collect();
    if geometry {
        for k in [2, 3] {
            out.push((format!("{k} SV geometry"), by_hand(&rec, &nav, &clean.policy, k, Choice::Geometry)));
        }
    }
    let b = report.errors.gyro_bias_radps / ins_sim::imu::DEG_PER_H;
    SeedResult { seed, variants: out, gyro_bias_deg_per_h: [b.x, b.y, b.z] }
}

/// Keep the outages every variant has (the 2 and 3 SV variants skip outages with too few satellites; the
/// comparison is on the same outages).
fn common(variants: &[(String, Vec<OutageResult>)]) -> Vec<(String, Vec<OutageResult>)> {
    let key = |o: &OutageResult| (o.start_sow_s * 1e3).round() as i64;
    let mut keep: Option<BTreeSet<i64>> = None;
    for (_, o) in variants {
        let s: BTreeSet<i64> = o.iter().map(key).collect();
        keep = Some(match keep {
            None => s,
            Some(k) => k.intersection(&s).copied().collect(),
        });
    }
    let keep = keep.unwrap_or_default();
    variants.iter().map(|(v, o)| (v.clone(), o.iter().filter(|x| keep.contains(&key(x))).copied().collect())).collect()
}

fn horizontal_within(s: &SweepSummary) -> f64 {
    0.5 * (s.within_sigma[0] + s.within_sigma[1])
}

/// Per variant over all seeds: (pooled summary, per-seed RMS horizontal).
struct Pooled {
    variant: String,
    pooled: SweepSummary,
    per_seed_rms_m: Vec<f64>,
    /// Per seed, the share of outages within 1 sigma (mean of north and east).
    per_seed_within: Vec<f64>,
}

impl Pooled {
    /// Per seed, the reduction of the RMS horizontal drift against `base`'s (the same seeds).
    fn per_seed_reduction(&self, base: &Pooled) -> Vec<f64> {
        self.per_seed_rms_m.iter().zip(&base.per_seed_rms_m).map(|(x, b)| 1.0 - x / b).collect()
    }

    /// The pooled reduction against `base`.
    fn reduction(&self, base: &Pooled) -> f64 {
        1.0 - self.pooled.rms_horizontal_m / base.pooled.rms_horizontal_m
    }
}

/// Sample standard deviation of per-seed figures.
fn seed_sd(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
}

/// Assert `value` within `want +- margin`.
#[track_caller]
fn near(what: &str, value: f64, want: f64, margin: f64) {
    assert!((value - want).abs() <= margin, "{what}: {value:.4} is outside {want} +- {margin}");
}

fn report(results: &[SeedResult]) -> Vec<Pooled> {
    let mut out: Vec<Pooled> = Vec::new();
    eprintln!("seed | gyro turn-on bias deg/h | variant: outages, RMS horizontal drift m, within 1 sigma (N/E mean)");
    for r in results {
        let c = common(&r.variants);
        let mut line = format!(
            "{:4} | [{:6.1} {:6.1} {:6.1}] |",
            r.seed, r.gyro_bias_deg_per_h[0], r.gyro_bias_deg_per_h[1], r.gyro_bias_deg_per_h[2]
        );
        for (i, (v, o)) in c.iter().enumerate() {
            let s = SweepSummary::from_outages(o, 0, ErrorKind::Drift);
            line += &format!(" {}: {} {:.3} {:.2} |", v, s.count, s.rms_horizontal_m, horizontal_within(&s));
            if out.len() <= i {
                out.push(Pooled {
                    variant: v.clone(),
                    pooled: SweepSummary::from_outages(&[], 0, ErrorKind::Drift),
                    per_seed_rms_m: Vec::new(),
                    per_seed_within: Vec::new(),
                });
            }
            out[i].per_seed_rms_m.push(s.rms_horizontal_m);
            out[i].per_seed_within.push(horizontal_within(&s));
        }
        eprintln!("{line}");
    }
    for p in &mut out {
        let all: Vec<OutageResult> = results
            .iter()
            .flat_map(|r| common(&r.variants).into_iter().filter(|(v, _)| *v == p.variant).flat_map(|(_, o)| o))
            .collect();
        p.pooled = SweepSummary::from_outages(&all, 0, ErrorKind::Drift);
    }
    let base = out[0].pooled.rms_horizontal_m;
    for p in &out {
        let red: Vec<String> = p
            .per_seed_rms_m
            .iter()
            .zip(&out[0].per_seed_rms_m)
            .map(|(x, b)| format!("{:.0} %", 100.0 * (1.0 - x / b)))
            .collect();
        eprintln!(
            "pooled {}: {} outages, RMS horizontal {:.3} m (N {:.3} E {:.3}), p95 {:.3} m, within 1 sigma N {:.2} E {:.2}; \
             reduction vs 0 SV {:.1} % (per seed {}; sd over the seeds: reduction {:.1} points, RMS {:.3} m, \
             within 1 sigma {:.3})",
            p.variant,
            p.pooled.count,
            p.pooled.rms_horizontal_m,
            p.pooled.rms_neu_m[0],
            p.pooled.rms_neu_m[1],
            p.pooled.p95_horizontal_m,
            p.pooled.within_sigma[0],
            p.pooled.within_sigma[1],
            100.0 * (1.0 - p.pooled.rms_horizontal_m / base),
            red.join(", "),
            100.0 * seed_sd(&p.per_seed_reduction(&out[0])),
            seed_sd(&p.per_seed_rms_m),
            seed_sd(&p.per_seed_within),
        );
    }
    out
}

fn run_seeds(seeds: &[u64], variants: &[Variant], geometry: bool) -> Option<Vec<Pooled>> {
    let (cfg, clean) = load_clean()?;
    // The config key is wired: loading with `[imu.inject]` gives what injecting by hand gives.
    let loaded = load::load(&cfg, LoadOptions { carrier: false, wheel: false }).expect("inputs load");
    let (injected, rep) = load::inject_imu(&cfg, clean.recording.imu.clone()).unwrap();
    assert_eq!(loaded.recording.imu, injected);
    assert_eq!(loaded.injection, rep);
    assert_ne!(loaded.recording.imu, clean.recording.imu);
    if geometry {
        // The by-hand outage runner is the sweep's: with the C/N0 choice it gives the sweep's 2 SV drifts.
        let mut rec = clean.recording.clone();
        rec.imu = by_hand_imu(&cfg, &clean, seeds[0]);
        let nav = Navigator::new(clean.nav.clone()).unwrap();
        let t0 = rec.sweep_t0().unwrap();
        let sw =
            sweep::sweep_with_policy(&rec, nav.clone(), t0, &[Variant::Sv2], &sweep_config(), &clean.policy).unwrap();
        let mine = by_hand(&rec, &nav, &clean.policy, 2, Choice::Cn0);
        assert_eq!(sw[0].outages.len(), mine.len());
        for (a, b) in sw[0].outages.iter().zip(&mine) {
            assert_eq!(a.start_sow_s, b.start_sow_s);
            // Same computation, same order of operations: equal to rounding (1 nm).
            assert!((0..3).all(|i| (a.drift_neu_m[i] - b.drift_neu_m[i]).abs() < 1e-9), "{a:?} vs {b:?}");
        }
    }
    let results: Vec<SeedResult> = seeds.par_iter().map(|&s| sweep_seed(&cfg, &clean, s, variants, geometry)).collect();
    Some(report(&results))
}

fn by_hand_imu(cfg: &RunConfig, clean: &LoadedRun, seed: u64) -> Vec<gins::ins_core::ImuSample> {
    let mut c = cfg.clone();
    c.imu.inject.as_mut().expect("inject").seed = seed;
    load::inject_imu(&c, clean.recording.imu.clone()).expect("injection").0
}

// The margins: the seed-to-seed spread (sample standard deviation over the ten seeds of the README run) of
// each figure, divided by sqrt(3) for the 3-seed test and by sqrt(10) for the 10-seed one, times 3. The
// ten seeds (per-seed standard deviations): 0 SV RMS 0.064 m; reductions 2 SV 1.9, 3 SV 3.6, WP 5.6,
// 2 SV geometry 1.8, 3 SV geometry 1.9 points; geometry minus C/N0 1.5 (2 SV) and 3.4 (3 SV) points; the
// 1-sigma shares 1.3-1.9 points.

#[test]
fn injected_siimu01_kingston_partial_coverage() {
    let variants = [Variant::Sv0, Variant::Sv2, Variant::Sv3];
    let Some(p) = run_seeds(&[1, 2, 3], &variants, true) else { return };
    // Measured (seeds 1-3, 6113 common outages; README): 0 / 2 / 3 SV pooled RMS horizontal drift 1.134 /
    // 0.866 / 0.582 m, reductions 23.7 % and 48.7 % (per seed 21-27 % and 44-52 %); the geometry-aware
    // choice 29.7 % and 75.8 %. Bounds: +- 3 standard errors of a 3-seed mean, sqrt(3) times the
    // seed-to-seed standard deviation of the 10 seeds (0.046 m; 2.0, 2.5, 1.1, 2.2 points). The paper
    // claims 36 % and 60 % on its simulation; the geometric choice of 3 satellites reaches it. (Before the
    // zero-velocity update stopped holding a creeping car at rest: 1.290 m, 23.7 / 48.2 / 28.8 / 62.7 %.)
    assert!(p[0].pooled.count > 5000, "outages {}", p[0].pooled.count);
    assert_eq!(p.len(), 5, "0 / 2 / 3 SV and the two geometric choices");
    // The injection shows: the recording's own IMU drifts 0.57 m (recordings.rs); a SiIMU01 about twice that.
    near("0 SV RMS horizontal drift, m", p[0].pooled.rms_horizontal_m, 1.134, 0.09);
    near("2 SV reduction", p[1].reduction(&p[0]), 0.236, 0.035);
    near("3 SV reduction", p[2].reduction(&p[0]), 0.484, 0.044);
    near("2 SV geometry reduction", p[3].reduction(&p[0]), 0.295, 0.02);
    near("3 SV geometry reduction", p[4].reduction(&p[0]), 0.755, 0.038);
    // The geometry-aware choice spends the double differences on the axis C/N0 leaves: 2 SV north 0.755 m
    // against 0.898 m, east 0.679 against 0.451 (README: it balances north and east).
    let (geo2, cn2) = (&p[3].pooled, &p[1].pooled);
    assert!(
        geo2.rms_neu_m[0] < 0.95 * cn2.rms_neu_m[0],
        "2 SV north: geometry {:?} vs C/N0 {:?}",
        geo2.rms_neu_m,
        cn2.rms_neu_m
    );
    assert!(
        geo2.rms_neu_m[1] > cn2.rms_neu_m[1],
        "2 SV east: geometry {:?} vs C/N0 {:?}",
        geo2.rms_neu_m,
        cn2.rms_neu_m
    );
    // In total it is better than C/N0: +5.9 and +27.1 points (2 and 3 SV); the per-seed differences
    // spread by 2.1 and 3.5 points over the 10 seeds, so +- 3 standard errors of a 3-seed mean are 3.6 and 6.1.
    near("2 SV geometry minus C/N0 reduction", p[3].reduction(&p[0]) - p[1].reduction(&p[0]), 0.059, 0.036);
    near("3 SV geometry minus C/N0 reduction", p[4].reduction(&p[0]) - p[2].reduction(&p[0]), 0.271, 0.061);
    // The navigator's drift sigma from the SiIMU01 preset: 1-sigma shares (N/E mean) 0.715 / 0.704 /
    // 0.758 / 0.735 / 0.883 for 0 / 2 / 3 SV / geometry 2 / 3 SV (the Gaussian 0.683; the geometric 3 SV
    // over-bounds: its low satellites have the elevation-scaled sigma and little multipath left).
    for (x, want) in p.iter().zip([0.715, 0.704, 0.758, 0.735, 0.883]) {
        near(&format!("{}: within 1 sigma", x.variant), horizontal_within(&x.pooled), want, 0.033);
    }
}

/// The two drift references and the double differences on the recording itself (no IMU): what the README
/// says about them, held. Seconds.
#[test]
fn the_references_and_the_double_differences_measured() {
    use gins::paper::recorded;
    let Some((_, clean)) = load_clean() else { return };
    let check = recorded::reference_check(&clean.recording, &clean.nav, &sweep_config()).expect("reference check");
    // Measured: 2491 windows, carrier-phase minus INSPVA-velocity displacement 0.465 m RMS horizontal over
    // 10 s (INSPVA's: see the README); bounds +-25 %, a change of either reference's computation shows.
    assert!(check.count > 2000, "{check:?}");
    assert!((0.35..0.58).contains(&check.rms_horizontal_m), "{check:?}");
    let res = recorded::dd_residuals(&clean.recording, &clean.nav.dd);
    let z: Vec<f64> = res.iter().map(|x| x.residual_m / x.model_sigma_m.hypot(x.prediction_sigma_m)).collect();
    let zrms = (z.iter().map(|x| x * x).sum::<f64>() / z.len() as f64).sqrt();
    // Measured: 14 007 pairs, normalised RMS 0.298 with the 1 cm floor (the data support 3 mm). Bounds: the
    // navigator's sigma over-bounds the phases by 2-5x; 1 would mean the floor fits the phases.
    assert!(res.len() > 10_000, "{} pairs", res.len());
    assert!((0.2..0.5).contains(&zrms), "normalised RMS {zrms}");
    // Every residual is finite and the sigmas positive (a pair the model cannot form is left out, not NaN).
    assert!(res.iter().all(|x| x.residual_m.is_finite() && x.model_sigma_m > 0.0 && x.prediction_sigma_m >= 0.0));
}

/// The README figure: 10 seeds, with the wheel pickoff variant.
#[test]
#[ignore = "10 seeds of the Kingston sweep: run by hand for the README figure"]
fn injected_siimu01_kingston_ten_seeds() {
    let variants = [Variant::Sv0, Variant::Sv2, Variant::Sv3, Variant::Wp];
    let seeds: Vec<u64> = (1..=10).collect();
    let Some(p) = run_seeds(&seeds, &variants, true) else { return };
    assert_eq!(p.len(), 6, "0 / 2 / 3 SV, WP and the two geometric choices");
    // The README table (20 186 outages pooled): 0 SV 1.083 m; 2 SV -24.5 %, 3 SV -46.7 %, WP +3.0 %, the
    // geometry-aware choice -29.8 % and -75.5 %. Bounds: +- 3 standard errors of a 10-seed mean, 0.95 times
    // the seed-to-seed standard deviation (0.046 m; 2.0, 2.5, 4.4, 1.1, 2.2 points).
    near("0 SV RMS horizontal drift, m", p[0].pooled.rms_horizontal_m, 1.083, 0.05);
    for (i, want, margin) in
        [(1, 0.245, 0.019), (2, 0.467, 0.029), (3, -0.030, 0.047), (4, 0.298, 0.013), (5, 0.755, 0.022)]
    {
        near(&format!("{} reduction", p[i].variant), p[i].reduction(&p[0]), want, margin);
        eprintln!("{}: per-seed sd of the reduction {:.4}", p[i].variant, seed_sd(&p[i].per_seed_reduction(&p[0])));
    }
    // Geometry minus C/N0: +5.1 and +29.1 points, per-seed differences spread 2.1 and 3.5 points: 3 standard
    // errors 2.0 and 3.3 points. The geometric choice is significantly better.
    near("2 SV geometry minus C/N0", p[4].reduction(&p[0]) - p[1].reduction(&p[0]), 0.051, 0.02);
    near("3 SV geometry minus C/N0", p[5].reduction(&p[0]) - p[2].reduction(&p[0]), 0.291, 0.033);
    // Within 1 sigma (N/E mean; README 68/74, 68/73, 73/79, 62/57, 74/75, 86/90 %).
    for (x, want) in p.iter().zip([0.711, 0.707, 0.757, 0.592, 0.743, 0.881]) {
        near(&format!("{}: within 1 sigma", x.variant), horizontal_within(&x.pooled), want, 0.018);
    }
}

/// The recorded paper tables (`gins paper --recorded`, the README's tables): 10 seeds, Table 9's variants,
/// 15 and 18 states, both drift references, Tables 10 and 11, the double-difference residuals.
#[test]
#[ignore = "the recorded paper tables over 10 seeds: run by hand for the README figures"]
fn recorded_paper_tables_ten_seeds() {
    use gins::paper::recorded;
    let Some((cfg, clean)) = load_clean() else { return };
    let seeds: u64 = std::env::var("GINS_SEEDS").ok().and_then(|s| s.parse().ok()).unwrap_or(10);
    let rc = recorded::RecordedConfig { seeds: (1..=seeds).collect(), ..Default::default() };
    let t = std::time::Instant::now();
    let runs = recorded::run_recorded(&cfg, &clean, &rc, &()).expect("recorded job");
    let check = recorded::reference_check(&clean.recording, &clean.nav, &rc.sweep).expect("reference check");
    let res = recorded::dd_residuals(&clean.recording, &clean.nav.dd);
    println!("{}", recorded::recorded_report(&clean.recording.name, &runs, &rc, &check));
    println!("{}", recorded::dd_residual_table(&res, clean.nav.dd.sigma_floor_zenith_m));
    eprintln!("{:.0} s", t.elapsed().as_secs_f64());
}

/// Which injected SiIMU01 error dominates the 0 SV drift: each term of the preset injected alone (seeds
/// 1-3, 15 states, drift against the carrier-phase displacement), beside the recording's own IMU and the
/// full preset. The navigator keeps the SiIMU01 noise model throughout (the truth changes, not the filter).
#[test]
#[ignore = "the injected error budget of the 0 SV drift: run by hand (README)"]
fn injected_error_budget_zero_sv() {
    use gins::ins_core::ImuSpec;
    let Some((_, clean)) = load_clean() else { return };
    let full = ImuSpec::siimu01();
    let mut none = full;
    none.gyro.turn_on_bias_radps = 0.0;
    none.gyro.bias_instability_radps = Vector3::zeros();
    none.gyro.arw_rad_per_rts = Vector3::zeros();
    none.gyro.scale_factor = 0.0;
    none.gyro.misalignment_rad = 0.0;
    none.gyro.g_sensitivity_radps_per_mps2 = 0.0;
    none.accel.turn_on_bias_mps2 = 0.0;
    none.accel.bias_instability_mps2 = Vector3::zeros();
    none.accel.vrw_mps_per_rts = Vector3::zeros();
    none.accel.scale_factor = 0.0;
    none.accel.misalignment_rad = 0.0;
    let only = |f: &dyn Fn(&mut ImuSpec)| {
        let mut s = none;
        f(&mut s);
        s
    };
    let cases: Vec<(&str, Option<ImuSpec>)> = vec![
        ("the recording's own IMU (nothing injected)", None),
        ("the full SiIMU01 preset", Some(full)),
        ("gyro turn-on bias 100 deg/h", Some(only(&|s| s.gyro.turn_on_bias_radps = full.gyro.turn_on_bias_radps))),
        (
            "gyro bias instability 5 deg/h",
            Some(only(&|s| s.gyro.bias_instability_radps = full.gyro.bias_instability_radps)),
        ),
        ("gyro ARW 0.3 deg/rt-h", Some(only(&|s| s.gyro.arw_rad_per_rts = full.gyro.arw_rad_per_rts))),
        ("gyro scale factor 1500 ppm", Some(only(&|s| s.gyro.scale_factor = full.gyro.scale_factor))),
        ("gyro misalignment 1 mrad", Some(only(&|s| s.gyro.misalignment_rad = full.gyro.misalignment_rad))),
        (
            "gyro g-sensitivity 1 deg/h/g",
            Some(only(&|s| s.gyro.g_sensitivity_radps_per_mps2 = full.gyro.g_sensitivity_radps_per_mps2)),
        ),
        ("accel turn-on bias 10 mg", Some(only(&|s| s.accel.turn_on_bias_mps2 = full.accel.turn_on_bias_mps2))),
        (
            "accel bias instability 0.5 mg",
            Some(only(&|s| s.accel.bias_instability_mps2 = full.accel.bias_instability_mps2)),
        ),
        ("accel VRW 1 m/s/rt-h", Some(only(&|s| s.accel.vrw_mps_per_rts = full.accel.vrw_mps_per_rts))),
        ("accel scale factor 2000 ppm", Some(only(&|s| s.accel.scale_factor = full.accel.scale_factor))),
        ("accel misalignment 1 mrad", Some(only(&|s| s.accel.misalignment_rad = full.accel.misalignment_rad))),
    ];
    let seeds = [1u64, 2, 3];
    let nav = Navigator::new(clean.nav.clone()).unwrap();
    let t0 = clean.recording.sweep_t0().unwrap();
    let jobs: Vec<(usize, u64)> =
        (0..cases.len()).flat_map(|c| seeds.iter().map(move |&s| (c, s))).filter(|&(c, s)| c > 0 || s == 1).collect();
    let results: Vec<(usize, Vec<OutageResult>)> = jobs
        .par_iter()
        .map(|&(c, seed)| {
            let mut rec = clean.recording.clone();
            if let Some(spec) = &cases[c].1 {
                rec.imu = ins_sim::inject::inject(&clean.recording.imu, spec, seed).expect("inject").samples;
            }
            let r = sweep::sweep_with_policy(&rec, nav.clone(), t0, &[Variant::Sv0], &sweep_config(), &clean.policy)
                .expect("sweep");
            (c, r.into_iter().next().unwrap().outages)
        })
        .collect();
    println!(
        "| injected | 0 SV RMS horizontal drift, m (N / E) | above the recording's own, m (root of the difference of squares) |"
    );
    println!("|---|---|---|");
    let own = {
        let o: Vec<OutageResult> = results.iter().filter(|r| r.0 == 0).flat_map(|r| r.1.clone()).collect();
        SweepSummary::from_outages(&o, 0, ErrorKind::Drift).rms_horizontal_m
    };
    for (c, (name, _)) in cases.iter().enumerate() {
        let o: Vec<OutageResult> = results.iter().filter(|r| r.0 == c).flat_map(|r| r.1.clone()).collect();
        let s = SweepSummary::from_outages(&o, 0, ErrorKind::Drift);
        let above = (s.rms_horizontal_m.powi(2) - own.powi(2)).max(0.0).sqrt();
        println!("| {name} | {:.3} ({:.3} / {:.3}) | {above:.3} |", s.rms_horizontal_m, s.rms_neu_m[0], s.rms_neu_m[1]);
    }
}

/// The double differences' phase sigma floor as the data gives it (the spread of each pair's residual
/// against the other satellites' displacement, `recorded::dd_residuals`, normalised by the navigator's
/// sigmas, times the configured floor), against the configuration's 1 cm: 2 and 3 SV reductions, seeds 1-3.
#[test]
#[ignore = "the double differences' sigma floor from the data against the configured one: run by hand (README)"]
fn dd_sigma_floor_from_the_data() {
    use gins::paper::recorded;
    let Some((cfg, clean)) = load_clean() else { return };
    let res = recorded::dd_residuals(&clean.recording, &clean.nav.dd);
    let z: Vec<f64> = res.iter().map(|x| x.residual_m / x.model_sigma_m.hypot(x.prediction_sigma_m)).collect();
    let zsd = (z.iter().map(|x| x * x).sum::<f64>() / z.len() as f64).sqrt();
    let floor_cfg = clean.nav.dd.sigma_floor_zenith_m;
    let floor_data = floor_cfg * zsd;
    println!(
        "{} pairs: normalised RMS {zsd:.3}; floor {:.1} mm configured, {:.1} mm from the data",
        z.len(),
        1e3 * floor_cfg,
        1e3 * floor_data
    );
    for floor in [floor_cfg, floor_data] {
        let mut c = clean.clone();
        c.nav.dd.sigma_floor_zenith_m = floor;
        let results: Vec<SeedResult> = [1u64, 2, 3]
            .par_iter()
            .map(|&s| sweep_seed(&cfg, &c, s, &[Variant::Sv0, Variant::Sv2, Variant::Sv3], false))
            .collect();
        println!("floor {:.1} mm:", 1e3 * floor);
        let _ = report(&results);
    }
}

/// A double difference measures the position change, and the filter corrects the start of the change too
/// (the start position is correlated with the velocity and attitude); the sweep's drift against the carrier
/// phase is measured from the start as the navigator re-estimates it; measured from the start as the
/// navigator had it then, that correction counts as drift. Here the 2 and 3 SV drifts of seeds 1-3 are
/// measured both ways (the navigator's drift sigma is the sigma of the change
/// from the corrected start, so the 1-sigma shares say which one it describes).
#[test]
#[ignore = "the drift from the outage start as it was: run by hand (README)"]
fn drift_from_the_corrected_start() {
    let Some((cfg, clean)) = load_clean() else { return };
    let results: Vec<SeedResult> = [1u64, 2, 3]
        .par_iter()
        .map(|&seed| {
            let mut r = sweep_seed(&cfg, &clean, seed, &[Variant::Sv0, Variant::Sv2, Variant::Sv3], false);
            let mut rec = clean.recording.clone();
            rec.imu = by_hand_imu(&cfg, &clean, seed);
            let nav = Navigator::new(clean.nav.clone()).unwrap();
            for k in [2, 3] {
                let o = by_hand_from(&rec, &nav, &clean.policy, k, Choice::Cn0, Start::AsThen);
                r.variants.push((format!("{k} SV from the start as it was"), o));
            }
            r
        })
        .collect();
    let _ = report(&results);
}

/// How often the all-satellite displacement's outlier screen (5 sigma and 2 cm, gnss-obs `displacement`)
/// takes out one of the 3 satellites of highest C/N0, which the 2 and 3 SV variants use, and the size of
/// the post-fit residual it took them out for (a half L1 cycle is 95 mm).
#[test]
#[ignore = "the outliers among the satellites of highest C/N0: run by hand (README)"]
fn outliers_among_the_highest_cn0_satellites() {
    use gins::gnss_obs::ExclusionReason;
    use gins::gnss_obs::displacement::{DisplacementOptions, displacement_with};
    let Some((_, clean)) = load_clean() else { return };
    let rec = &clean.recording;
    let mut cfg = clean.nav.dd.clone();
    cfg.selected = None;
    let (mut pairs, mut hit, mut hist) = (0usize, 0usize, [0usize; 8]);
    for k in 1..rec.carrier.len() {
        let (e1, e2) = (&*rec.carrier[k - 1], &*rec.carrier[k]);
        if (e2.time.seconds_since(e1.time) - 1.0).abs() > 0.05 {
            continue;
        }
        let (Some(g1), Some(g2)) = (rec.reference_at(e1.time), rec.reference_at(e2.time)) else { continue };
        let r1 = earth::geodetic_to_ecef(&g1.position);
        let r2 = earth::geodetic_to_ecef(&g2.position);
        let Ok(d) = displacement_with(e1, e2, &r1, &r2, &cfg, &DisplacementOptions::default()) else { continue };
        pairs += 1;
        let mut top: Vec<_> = e2.sats.iter().map(|s| (s.sv, s.cn0_dbhz)).collect();
        top.sort_by(|a, b| b.1.total_cmp(&a.1));
        let top: Vec<SvId> = top.into_iter().take(3).map(|x| x.0).collect();
        let mut any = false;
        for x in &d.excluded {
            if let ExclusionReason::Residual { residual_m, .. } = x.reason
                && top.contains(&x.sv)
            {
                any = true;
                hist[((residual_m.abs() / 0.025) as usize).min(7)] += 1;
            }
        }
        hit += usize::from(any);
    }
    println!(
        "{pairs} epoch pairs; one of the 3 highest-C/N0 satellites an outlier in {hit} ({:.1} %); \
         their |residual| in 25 mm bins from 0: {hist:?}",
        100.0 * hit as f64 / pairs.max(1) as f64
    );
}

/// One double-difference epoch: 1 s outages from the sweep's checkpoints (seed 1), the drift against the
/// carrier-phase displacement (from the start as the navigator re-estimates it) with nothing, with the 3
/// satellites of highest C/N0 and with all satellites.
/// With all satellites the navigator's position change should approach the reference's own (centimetres).
#[test]
#[ignore = "one double-difference epoch with 3 and all satellites: run by hand (README)"]
fn one_double_difference_epoch() {
    let Some((cfg, clean)) = load_clean() else { return };
    let mut rec = clean.recording.clone();
    rec.imu = by_hand_imu(&cfg, &clean, 1);
    let nav = Navigator::new(clean.nav.clone()).unwrap();
    let sc = SweepConfig { outage_s: 1.0, ..sweep_config() };
    let fixes = rec.fixes_at_whole_seconds();
    let t0 = rec.sweep_t0().unwrap();
    let starts = sweep::outage_starts(t0, rec.imu.last().unwrap().t_end, &sc).unwrap();
    let base = Policy { positions: true, carrier: None, wheel: false, ..clean.policy.clone() };
    let cps = sweep::checkpoints(&rec, nav, &fixes, &starts, &base, &sc).unwrap();
    let dd = clean.nav.dd.clone();
    let rows: Vec<[f64; 6]> = cps
        .par_iter()
        .zip(starts.par_iter())
        .filter_map(|(cp, &t)| {
            let cp = cp.as_ref()?;
            let t1 = t.add_seconds(1.0);
            let p0 = cp.nav.antenna_position_e_m()?;
            let disp = sweep::carrier_displacement_e(&rec, t, t1, &p0, &dd)?;
            let r0 = rec.reference_at(t)?;
            let c_en = earth::c_ne(r0.position.lat_rad, r0.position.lon_rad).transpose();
            let sats = sweep::outage_satellites(&rec, t, t1, 3, dd.lock_tolerance_s);
            if sats.len() < 3 {
                return None;
            }
            let run = |carrier: Option<Option<Vec<SvId>>>| -> Option<(f64, f64)> {
                let mut s = cp.clone();
                s.nav.start_drift_clone().ok()?;
                let policy =
                    Policy { positions: false, velocities: false, carrier: carrier.clone(), wheel: false, nhc: false };
                if let Some(sel) = &carrier
                    && let Some(c) = rec.carrier.iter().find(|c| c.time == t)
                {
                    s.nav.carrier_epoch(c.clone(), sel.as_deref()).ok()?;
                }
                s.run_until(&rec, t1, &policy, &fixes, &mut |_, _| {}).ok()?;
                // From the start as the navigator re-estimates it, as the sweep measures.
                let d = c_en * (s.nav.antenna_position_e_m()? - s.nav.drift_start_position_e_m()? - disp);
                Some((d.x, d.y))
            };
            let (a, b, c) = (run(None)?, run(Some(Some(sats)))?, run(Some(None))?);
            Some([a.0, a.1, b.0, b.1, c.0, c.1])
        })
        .collect();
    let rms =
        |i: usize| (rows.iter().map(|r| r[i] * r[i] + r[i + 1] * r[i + 1]).sum::<f64>() / rows.len() as f64).sqrt();
    println!(
        "{} 1 s outages: RMS horizontal drift 0 SV {:.3} m, 3 SV {:.3} m, all satellites {:.3} m",
        rows.len(),
        rms(0),
        rms(2),
        rms(4)
    );
}
