//! "A SiIMU01 on the Kingston drive": the paper's partial-coverage claim (a MEMS IMU bridging a 10 s outage
//! with the time-differenced carrier phase of 2 or 3 satellites cuts the horizontal error by 36 % and 60 %)
//! tested on real satellites. Kingston's own IMU is tactical grade (0.5 m drift in 10 s), which hides the
//! gain; `configs/kingston_siimu01.toml` injects a SiIMU01's errors into the recorded increments
//! (`[imu.inject]`, ins-sim's `inject`) and runs the navigator with the SiIMU01 noise preset. The sweep is
//! the one of `kingston_outage_sweep_drift` in `recordings.rs` (10 s outages every 1 s, the protocol's step, drift against the
//! all-satellite carrier-phase displacement), once per seed, seeds in parallel.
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
use gins::nav::Navigator;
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

/// One seed's sweep: the per-variant outages and the injection's turn-on gyro bias (for the report).
struct SeedResult {
    seed: u64,
    variants: Vec<(Variant, Vec<OutageResult>)>,
    gyro_bias_deg_per_h: [f64; 3],
}

fn sweep_seed(cfg: &RunConfig, clean: &LoadedRun, seed: u64, variants: &[Variant]) -> SeedResult {
    let mut c = cfg.clone();
    c.imu.inject.as_mut().expect("inject").seed = seed;
    let (imu, report) = load::inject_imu(&c, clean.recording.imu.clone()).expect("injection");
    let report = report.expect("a report");
    let mut rec = clean.recording.clone();
    rec.imu = imu;
    let nav = Navigator::new(clean.nav.clone()).unwrap();
    let t0 = rec.sweep_t0().unwrap();
    let sc = SweepConfig { drift_reference: DriftReference::CarrierPhase, ..SweepConfig::default() };
    let res = sweep::sweep_with_policy(&rec, nav, t0, variants, &sc, &clean.policy).expect("sweep");
    let b = report.errors.gyro_bias_radps / ins_sim::imu::DEG_PER_H;
    SeedResult {
        seed,
        variants: res.into_iter().map(|r| (r.variant, r.outages)).collect(),
        gyro_bias_deg_per_h: [b.x, b.y, b.z],
    }
}

/// Keep the outages every variant has (the 2 and 3 SV variants skip outages with too few satellites; the
/// comparison is on the same outages).
fn common(variants: &[(Variant, Vec<OutageResult>)]) -> Vec<(Variant, Vec<OutageResult>)> {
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
    variants.iter().map(|(v, o)| (*v, o.iter().filter(|x| keep.contains(&key(x))).copied().collect())).collect()
}

fn horizontal_within(s: &SweepSummary) -> f64 {
    0.5 * (s.within_sigma[0] + s.within_sigma[1])
}

/// Per variant over all seeds: (pooled summary, per-seed RMS horizontal).
struct Pooled {
    variant: Variant,
    pooled: SweepSummary,
    per_seed_rms_m: Vec<f64>,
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
            line += &format!(" {}: {} {:.3} {:.2} |", v.label(), s.count, s.rms_horizontal_m, horizontal_within(&s));
            if out.len() <= i {
                out.push(Pooled { variant: *v, pooled: SweepSummary::default(), per_seed_rms_m: Vec::new() });
            }
            out[i].per_seed_rms_m.push(s.rms_horizontal_m);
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
             reduction vs 0 SV {:.1} % (per seed {})",
            p.variant.label(),
            p.pooled.count,
            p.pooled.rms_horizontal_m,
            p.pooled.rms_neu_m[0],
            p.pooled.rms_neu_m[1],
            p.pooled.p95_horizontal_m,
            p.pooled.within_sigma[0],
            p.pooled.within_sigma[1],
            100.0 * (1.0 - p.pooled.rms_horizontal_m / base),
            red.join(", ")
        );
    }
    out
}

fn run_seeds(seeds: &[u64], variants: &[Variant]) -> Option<Vec<Pooled>> {
    let (cfg, clean) = load_clean()?;
    // The config key is wired: loading with `[imu.inject]` gives what injecting by hand gives.
    let loaded = load::load(&cfg, LoadOptions { carrier: false, wheel: false }).expect("inputs load");
    let (by_hand, rep) = load::inject_imu(&cfg, clean.recording.imu.clone()).unwrap();
    assert_eq!(loaded.recording.imu, by_hand);
    assert_eq!(loaded.injection, rep);
    assert_ne!(loaded.recording.imu, clean.recording.imu);
    let results: Vec<SeedResult> = seeds.par_iter().map(|&s| sweep_seed(&cfg, &clean, s, variants)).collect();
    Some(report(&results))
}

#[test]
fn injected_siimu01_kingston_partial_coverage() {
    let variants = [Variant::Sv0, Variant::Sv2, Variant::Sv3];
    let Some(p) = run_seeds(&[1, 2, 3], &variants) else { return };
    let rms: Vec<f64> = p.iter().map(|x| x.pooled.rms_horizontal_m).collect();
    let red2 = 1.0 - rms[1] / rms[0];
    let red3 = 1.0 - rms[2] / rms[0];
    // Measured (seeds 1-3, 6148 common outages): 0 / 2 / 3 SV pooled RMS horizontal drift 1.271 / 0.977 /
    // 0.722 m, reductions 23.1 % and 43.2 % (per seed 22-24 % and 41-46 %); within 1 sigma (N/E mean) 0.66 /
    // 0.63 / 0.64. Ten seeds (the ignored test): 22.0 % and 40.4 %, per seed 18-25 % and 36-48 %. The paper
    // claims 36 % and 60 % on its simulation; what carries over is the ordering and about two thirds of the
    // size. Bounds: the 10-seed per-seed range widened by the spread of a 3-seed mean.
    assert!(p[0].pooled.count > 5000, "outages {}", p[0].pooled.count);
    // The injection shows: the recording's own IMU drifts 0.50 m (recordings.rs); a SiIMU01 about 2.5 times that.
    assert!((0.9..1.8).contains(&rms[0]), "0 SV drift {} m", rms[0]);
    assert!((0.15..0.32).contains(&red2), "2 SV reduction {red2}");
    assert!((0.33..0.52).contains(&red3), "3 SV reduction {red3}");
    // The navigator's drift sigma from the SiIMU01 preset is honest: 1-sigma shares near the Gaussian 68 %.
    for x in &p {
        let w = horizontal_within(&x.pooled);
        assert!((0.5..0.85).contains(&w), "{}: within 1 sigma {w}", x.variant.label());
    }
}

/// The README figure: 10 seeds, with the wheel pickoff variant.
#[test]
#[ignore = "10 seeds of the Kingston sweep: run by hand for the README figure"]
fn injected_siimu01_kingston_ten_seeds() {
    let variants = [Variant::Sv0, Variant::Sv2, Variant::Sv3, Variant::Wp];
    let seeds: Vec<u64> = (1..=10).collect();
    let _ = run_seeds(&seeds, &variants);
}
