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
) -> Option<OutageResult> {
    let cfg = sweep_config();
    let t_end = t.add_seconds(cfg.outage_s);
    let dd = cp.nav.config().dd.clone();
    let i0 = rec.carrier.partition_point(|c| c.time < t);
    let i1 = rec.carrier.partition_point(|c| c.time <= t_end);
    let epochs: Vec<gnss_obs::ObsEpoch> = rec.carrier[i0..i1].iter().map(|e| (**e).clone()).collect();
    let p0 = cp.nav.antenna_position_e_m()?;
    let run = |sel: Option<Vec<SvId>>| -> Option<(Vector3<f64>, Vector3<f64>)> {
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
        Some((s.nav.antenna_position_e_m()?, s.nav.drift_sigma_ned_m()?))
    };
    let sel = match choice {
        Choice::Cn0 => gnss_obs::select_satellites(&epochs, k, dd.lock_tolerance_s),
        Choice::Geometry => {
            // The INS-only covariance of the position change over the outage (what the double differences
            // constrain), from a 0 SV run of the same outage: diagonal, NED.
            let (_, sig0) = run(None)?;
            let p = Matrix3::from_diagonal(&sig0.map(|x| x * x));
            gnss_obs::select_satellites_geometry(&epochs, k, dd.lock_tolerance_s, &p0, &p, dd.sigma_floor_zenith_m)
        }
    };
    if sel.len() < k {
        return None;
    }
    let (p1, dsig) = run(Some(sel))?;
    let r0 = rec.reference_at(t)?;
    let disp = sweep::carrier_displacement_e(rec, t, t_end, &p0, &dd)?;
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

/// The outages of `k` satellites chosen by `choice`, over the sweep's checkpoints.
fn by_hand(rec: &Recording, nav: &Navigator, policy: &Policy, k: usize, choice: Choice) -> Vec<OutageResult> {
    let cfg = sweep_config();
    let fixes = rec.fixes_at_whole_seconds();
    let t0 = rec.sweep_t0().unwrap();
    let end = rec.imu.last().unwrap().t_end;
    let starts = sweep::outage_starts(t0, end, &cfg).expect("outage starts");
    let base = Policy { positions: true, carrier: None, wheel: false, ..policy.clone() };
    let cps = sweep::checkpoints(rec, nav.clone(), &fixes, &starts, &base, &cfg).expect("checkpoints");
    cps.par_iter()
        .zip(starts.par_iter())
        .filter_map(|(cp, &t)| cp.as_ref().and_then(|cp| outage(cp, rec, &fixes, t, k, choice)))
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
    // Measured (seeds 1-3, 6148 common outages; README): 0 / 2 / 3 SV pooled RMS horizontal drift 1.290 /
    // 1.005 / 0.745 m, reductions 22.1 % and 42.3 % (per seed 21-23 % and 40-45 %); the geometry-aware
    // choice 21.3 % and 39.4 %. Bounds: +- 3 standard errors of a 3-seed mean (above). The paper claims
    // 36 % and 60 % on its simulation; what carries over is the ordering and about two thirds of the size.
    assert!(p[0].pooled.count > 5000, "outages {}", p[0].pooled.count);
    assert_eq!(p.len(), 5, "0 / 2 / 3 SV and the two geometric choices");
    // The injection shows: the recording's own IMU drifts 0.57 m (recordings.rs); a SiIMU01 about twice that.
    near("0 SV RMS horizontal drift, m", p[0].pooled.rms_horizontal_m, 1.290, 0.11);
    near("2 SV reduction", p[1].reduction(&p[0]), 0.221, 0.033);
    near("3 SV reduction", p[2].reduction(&p[0]), 0.423, 0.062);
    near("2 SV geometry reduction", p[3].reduction(&p[0]), 0.213, 0.032);
    near("3 SV geometry reduction", p[4].reduction(&p[0]), 0.394, 0.034);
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
    // In total it is no better than C/N0 here: -0.8 and -2.9 points (2 and 3 SV).
    near("2 SV geometry minus C/N0 reduction", p[3].reduction(&p[0]) - p[1].reduction(&p[0]), -0.008, 0.026);
    near("3 SV geometry minus C/N0 reduction", p[4].reduction(&p[0]) - p[2].reduction(&p[0]), -0.029, 0.058);
    // The navigator's drift sigma from the SiIMU01 preset is honest: 1-sigma shares (N/E mean) 0.695 / 0.66 /
    // 0.655 / 0.69 / 0.67 for 0 / 2 / 3 SV / geometry 2 / 3 SV, near the Gaussian 0.683.
    for (x, want) in p.iter().zip([0.695, 0.66, 0.655, 0.69, 0.67]) {
        near(&format!("{}: within 1 sigma", x.variant), horizontal_within(&x.pooled), want, 0.032);
    }
}

/// The README figure: 10 seeds, with the wheel pickoff variant.
#[test]
#[ignore = "10 seeds of the Kingston sweep: run by hand for the README figure"]
fn injected_siimu01_kingston_ten_seeds() {
    let variants = [Variant::Sv0, Variant::Sv2, Variant::Sv3, Variant::Wp];
    let seeds: Vec<u64> = (1..=10).collect();
    let Some(p) = run_seeds(&seeds, &variants, true) else { return };
    assert_eq!(p.len(), 6, "0 / 2 / 3 SV, WP and the two geometric choices");
    // The README table (20 269 outages pooled): 0 SV 1.200 m; 2 SV -21.2 %, 3 SV -39.1 %, WP +0.2 %, the
    // geometry-aware choice -21.9 % and -41.0 %. Bounds: +- 3 standard errors of a 10-seed mean (above).
    near("0 SV RMS horizontal drift, m", p[0].pooled.rms_horizontal_m, 1.200, 0.061);
    for (i, want, margin) in
        [(1, 0.212, 0.018), (2, 0.391, 0.034), (3, -0.002, 0.054), (4, 0.219, 0.018), (5, 0.410, 0.019)]
    {
        near(&format!("{} reduction", p[i].variant), p[i].reduction(&p[0]), want, margin);
        eprintln!("{}: per-seed sd of the reduction {:.4}", p[i].variant, seed_sd(&p[i].per_seed_reduction(&p[0])));
    }
    // Geometry minus C/N0: +0.7 and +1.9 points, within the seed-to-seed noise (3 standard errors 1.4 and
    // 3.2 points): no significant gain.
    near("2 SV geometry minus C/N0", p[4].reduction(&p[0]) - p[1].reduction(&p[0]), 0.007, 0.014);
    near("3 SV geometry minus C/N0", p[5].reduction(&p[0]) - p[2].reduction(&p[0]), 0.019, 0.032);
    // Within 1 sigma (N/E mean; README 66/72, 66/68, 68/64, 60/55, 70/67, 72/63 %).
    for (x, want) in p.iter().zip([0.69, 0.67, 0.66, 0.575, 0.685, 0.675]) {
        near(&format!("{}: within 1 sigma", x.variant), horizontal_within(&x.pooled), want, 0.018);
    }
}
