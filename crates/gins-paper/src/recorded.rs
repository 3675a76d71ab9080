//! The paper's Tables 7-11 on a recording with a MEMS IMU's errors injected: "a SiIMU01 on the Kingston
//! drive" (`configs/kingston_siimu01.toml` in the repository), the real trajectory, carrier phases and
//! multipath with a MEMS-grade IMU.
//!
//! Per seed of the injection ([`RecordedConfig::seeds`], seeds in parallel): the outage sweep of the
//! protocol (10 s outages, 1 s step, first at T0 + 120 s) for every variant of Table 9 and both state sets
//! (15 and 18), the drift (error growth over the outage) measured against two references:
//! - the antenna displacement from the time-differenced carrier phases of *all* satellites
//!   ([`DriftReference::CarrierPhase`]): centimetre-level where five or more satellites are tracked;
//! - INSPVA's velocity integrated over the outage ([`DriftReference::Velocity`]): the SPAN's own
//!   GNSS/INS solution, smooth but not independent of the drive's IMU.
//!
//! The second costs no second sweep: for the same outage, drift against the velocity = drift against the
//! carrier phase + (carrier-phase displacement - velocity displacement), because both drifts subtract
//! their reference displacement from the same navigated displacement. That identity needs the navigated
//! point of both to be the same, i.e. a zero antenna lever arm (Kingston's); with a lever arm the sweep is
//! run a second time against the velocity. The carrier-phase displacement per window is computed once,
//! from the reference position (the sweep linearises about the navigator's: metres apart, which moves a
//! 10 s displacement by micrometres, see gnss-obs `displacement`). The difference of the two references
//! is reported for itself ([`ReferenceCheck`]): it bounds how much of a drift figure is the reference's.
//!
//! Every comparison is on the outages that every variant, state set and reference has (per seed).
//! Table 10 is the full-GNSS 18-state run's attitude against INSPVA from steady state (mounting offset
//! removed); Table 11 the time to steady state with 15 states from the start and 9 states first, heading
//! from motion, as the configuration aligns.
//!
//! [`dd_residuals`] measures the double differences' own error on the recording: each pair's residual
//! against the displacement solved from the *other* satellites (leave the pair out), binned by elevation
//! and C/N0, next to the sigma the navigator gives it; it says whether the weighting and the phase sigma
//! floor fit the data.

use std::collections::BTreeSet;
use std::fmt::Write as _;

use gnss_obs::displacement::{DisplacementOptions, displacement_with};
use gnss_obs::tdcp::{self, ObsEpoch, TdcpConfig};
use gnss_obs::{SvId, elevation_rad, geometric_range};
use ins_core::{GpsTime, NavState, earth};
use ins_kf::StateSet;
use ins_sim::inject::InjectionReport;
use nalgebra::Vector3;
use rayon::prelude::*;

use gins_eval::config::RunConfig;
use gins_eval::load::{self, LoadedRun};
use gins_eval::metrics::AttitudeComparison;
use gins_eval::report;
use gins_eval::stats::{ErrorKind, OutageResult, SweepSummary, mean_std, percentile_sorted, rms};
use gins_eval::sweep::{self, DriftReference, SweepConfig, Variant};
use gins_nav::{AlignmentMode, NavConfig, Navigator, Recording};

use crate::{Progress, TABLE9_VARIANTS};

/// What the recorded job runs.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedConfig {
    /// Injection seeds (each a realisation of the configuration's `[imu.inject]` preset).
    pub seeds: Vec<u64>,
    /// The sweep (its `drift_reference` is ignored: both references are reported).
    pub sweep: SweepConfig,
    /// The variants (Table 9's by default; the first is the baseline of the reductions).
    pub variants: Vec<Variant>,
    /// The state sets swept (15 and 18 by default).
    pub state_sets: Vec<StateSet>,
}

impl Default for RecordedConfig {
    /// Seeds 1 to 10, the protocol's sweep, Table 9's variants, 15 and 18 states.
    fn default() -> Self {
        Self {
            seeds: (1..=10).collect(),
            sweep: SweepConfig::default(),
            variants: TABLE9_VARIANTS.to_vec(),
            state_sets: vec![StateSet::Bias15, StateSet::ZColumn18],
        }
    }
}

/// The two drift references.
pub const REFERENCES: [DriftReference; 2] = [DriftReference::CarrierPhase, DriftReference::Velocity];

/// One seed's results.
#[derive(Clone, Debug)]
pub struct SeedRun {
    /// The injection seed.
    pub seed: u64,
    /// What was injected.
    pub injection: Option<InjectionReport>,
    /// Per state set (in [`RecordedConfig::state_sets`] order), per reference ([`REFERENCES`] order), per
    /// variant: the outages, restricted to those every variant, state set and reference has.
    pub outages: Vec<[Vec<Vec<OutageResult>>; 2]>,
    /// Full GNSS, 18 states, attitude against the reference from steady state, mounting offset removed.
    pub attitude: Option<AttitudeComparison>,
    /// Time to steady state, 15 states from the start, s from first motion (`None`: not reached).
    pub ttss_all_states_s: Option<f64>,
    /// Time to steady state, 9 states first, s from first motion.
    pub ttss_nine_first_s: Option<f64>,
}

/// The carrier-phase displacement against the reference's velocity over the sweep's windows.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceCheck {
    /// Windows where both exist.
    pub count: usize,
    /// RMS of (carrier-phase minus velocity displacement), north/east/up, m.
    pub rms_neu_m: [f64; 3],
    /// Its RMS horizontal, m.
    pub rms_horizontal_m: f64,
    /// 95th percentile horizontal, m.
    pub p95_horizontal_m: f64,
}

/// Per window start (ms of GPS week, rounded): the carrier-phase minus velocity displacement, NEU, m.
type RefDiff = std::collections::HashMap<i64, [f64; 3]>;

fn key(sow_s: f64) -> i64 {
    (sow_s * 1e3).round() as i64
}

/// The two references' displacements over each window (`None` where either is missing).
fn reference_differences(rec: &Recording, starts: &[GpsTime], outage_s: f64, dd: &TdcpConfig) -> RefDiff {
    starts
        .par_iter()
        .filter_map(|&t| {
            let t1 = t.add_seconds(outage_s);
            let r0 = rec.reference_at(t)?;
            let p0 = earth::geodetic_to_ecef(&r0.position);
            let cp = sweep::carrier_displacement_e(rec, t, t1, &p0, dd)?;
            let vel = sweep::reference_displacement_ned(rec, t, t1)?;
            let c_ne = earth::c_ne(r0.position.lat_rad, r0.position.lon_rad);
            let d = c_ne.transpose() * cp - vel;
            Some((key(t.sow_s()), [d.x, d.y, -d.z]))
        })
        .collect()
}

fn check_of(diffs: &RefDiff) -> ReferenceCheck {
    let mut h: Vec<f64> = diffs.values().map(|d| d[0].hypot(d[1])).collect();
    h.sort_by(f64::total_cmp);
    let axis = |i: usize| rms(&diffs.values().map(|d| d[i]).collect::<Vec<_>>());
    ReferenceCheck {
        count: h.len(),
        rms_neu_m: [axis(0), axis(1), axis(2)],
        rms_horizontal_m: rms(&h),
        p95_horizontal_m: if h.is_empty() { f64::NAN } else { percentile_sorted(&h, 0.95) },
    }
}

/// The carrier-phase displacement against INSPVA's velocity integral over the sweep's windows of a
/// recording (independent of the IMU: the data's own reference error).
pub fn reference_check(rec: &Recording, nav: &NavConfig, cfg: &SweepConfig) -> Result<ReferenceCheck, String> {
    let starts = starts(rec, cfg)?;
    Ok(check_of(&reference_differences(rec, &starts, cfg.outage_s, &nav.dd)))
}

fn starts(rec: &Recording, cfg: &SweepConfig) -> Result<Vec<GpsTime>, String> {
    let t0 = rec.sweep_t0().ok_or_else(|| format!("{}: no T0 for the sweep", rec.name))?;
    let end = rec.imu.last().map(|s| s.t_end).ok_or_else(|| format!("{}: no IMU samples", rec.name))?;
    sweep::outage_starts(t0, end, cfg).map_err(|e| format!("{}: {e}", rec.name))
}

fn state_set_label(s: StateSet) -> &'static str {
    match s {
        StateSet::Nav9 => "9",
        StateSet::Bias15 => "15",
        StateSet::ZColumn18 => "18",
        _ => "21",
    }
}

/// Run the recorded job: `cfg` with its `[imu.inject]`, `clean` the same configuration loaded without it
/// (all inputs: carrier phases and wheel speeds). Seeds run in parallel; the result is in seed order.
pub fn run_recorded(
    cfg: &RunConfig,
    clean: &LoadedRun,
    rc: &RecordedConfig,
    progress: &dyn Progress,
) -> Result<Vec<SeedRun>, String> {
    if cfg.imu.inject.is_none() {
        return Err(format!("{}: no [imu.inject] table: nothing to inject per seed", cfg.source.display()));
    }
    if rc.variants.is_empty() || rc.state_sets.is_empty() || rc.seeds.is_empty() {
        return Err("the recorded job needs at least one seed, variant and state set".to_string());
    }
    let rec = &clean.recording;
    if let Some(v) = rc.variants.iter().find(|v| !v.available(rec)) {
        return Err(format!("{}: variant {} needs data the recording does not have", rec.name, v.slug()));
    }
    let mut sweep_cfg = rc.sweep;
    sweep_cfg.drift_reference = DriftReference::CarrierPhase;
    let starts = starts(rec, &sweep_cfg)?;
    let diffs = reference_differences(rec, &starts, sweep_cfg.outage_s, &clean.nav.dd);
    let identity = clean.nav.antenna_lever_b_m.norm() == 0.0;
    let sweeps_per_seed = (rc.state_sets.len() * if identity { 1 } else { 2 }) as u64;
    progress.add_total(rc.seeds.len() as u64 * (sweeps_per_seed * (starts.len() * rc.variants.len()) as u64 + 3));
    rc.seeds.par_iter().map(|&seed| run_seed(cfg, clean, rc, &sweep_cfg, seed, &diffs, identity, progress)).collect()
}

#[allow(clippy::too_many_arguments)]
fn run_seed(
    cfg: &RunConfig,
    clean: &LoadedRun,
    rc: &RecordedConfig,
    sweep_cfg: &SweepConfig,
    seed: u64,
    diffs: &RefDiff,
    identity: bool,
    progress: &dyn Progress,
) -> Result<SeedRun, String> {
    let mut c = cfg.clone();
    if let Some(inj) = c.imu.inject.as_mut() {
        inj.seed = seed;
    }
    let (imu, injection) = load::inject_imu(&c, clean.recording.imu.clone()).map_err(|e| e.to_string())?;
    let mut rec = clean.recording.clone();
    rec.imu = imu;
    let rec = &rec;
    let t0 = rec.sweep_t0().ok_or("no T0")?;
    let nav_with = |set: StateSet, alignment: Option<AlignmentMode>| {
        let mut n = NavConfig { state_set: set, ..clean.nav.clone() };
        if let Some(a) = alignment {
            n.alignment = a;
        }
        Navigator::new(n).map_err(|e| e.to_string())
    };
    let mut per_set = Vec::new();
    for &set in &rc.state_sets {
        let run = |reference: DriftReference| -> Result<Vec<sweep::VariantResult>, String> {
            let sc = SweepConfig { drift_reference: reference, ..*sweep_cfg };
            let mut last = 0;
            let n = rc.variants.len();
            let mut on_progress = |p: sweep::SweepProgress| {
                progress.advance(((p.done - last) * n) as u64);
                last = p.done;
            };
            sweep::sweep_with_progress(
                rec,
                nav_with(set, None)?,
                t0,
                &rc.variants,
                &sc,
                &clean.policy,
                &mut on_progress,
            )
            .map_err(|e| format!("seed {seed}, {} states: {e}", state_set_label(set)))
        };
        let cp: Vec<Vec<OutageResult>> = run(DriftReference::CarrierPhase)?.into_iter().map(|r| r.outages).collect();
        let vel: Vec<Vec<OutageResult>> = if identity {
            cp.iter()
                .map(|o| {
                    o.iter()
                        .filter_map(|x| {
                            let d = diffs.get(&key(x.start_sow_s))?;
                            let mut y = *x;
                            for i in 0..3 {
                                y.drift_neu_m[i] += d[i];
                            }
                            Some(y)
                        })
                        .collect()
                })
                .collect()
        } else {
            run(DriftReference::Velocity)?.into_iter().map(|r| r.outages).collect()
        };
        per_set.push([cp, vel]);
    }
    // The outages every variant, state set and reference has.
    let mut keep: Option<BTreeSet<i64>> = None;
    for refs in &per_set {
        for vs in refs {
            for o in vs {
                let s: BTreeSet<i64> = o.iter().map(|x| key(x.start_sow_s)).collect();
                keep = Some(match keep {
                    None => s,
                    Some(k) => k.intersection(&s).copied().collect(),
                });
            }
        }
    }
    let keep = keep.unwrap_or_default();
    for refs in &mut per_set {
        for vs in refs.iter_mut() {
            for o in vs.iter_mut() {
                o.retain(|x| keep.contains(&key(x.start_sow_s)));
            }
        }
    }
    // Table 10: full GNSS, 18 states, from steady state (the paper's "both systems had reached steady state").
    let tol = clean.nav.heading_tolerance_rad;
    let vmin = clean.nav.track_min_speed_mps;
    let full = |set, alignment| {
        let out = report::run_full(rec, nav_with(set, alignment)?, &clean.policy).map_err(|e| e.to_string());
        progress.advance(1);
        out
    };
    let out18 = full(StateSet::ZColumn18, None)?;
    let attitude = out18.steady_from(tol, vmin).and_then(|from| {
        report::compare(&out18.rows, &clean.nav.antenna_lever_b_m, rec, from).and_then(|c| c.attitude)
    });
    let ttss_all_states_s = full(StateSet::Bias15, Some(AlignmentMode::AllStates))?.ttss_s(tol, vmin);
    let ttss_nine_first_s = full(StateSet::Bias15, Some(AlignmentMode::NineFirst))?.ttss_s(tol, vmin);
    Ok(SeedRun { seed, injection, outages: per_set, attitude, ttss_all_states_s, ttss_nine_first_s })
}

// ---------------------------------------------------------------------------------------------------------
// The double differences' own error on the data.

/// One double difference's residual against the displacement of the other satellites.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DdResidual {
    /// The epoch (t2), s of GPS week.
    pub sow_s: f64,
    /// The row satellite's elevation at t2, rad.
    pub elevation_rad: f64,
    /// The row satellite's C/N0 at t2, dB-Hz.
    pub cn0_dbhz: f64,
    /// The reference satellite's elevation, rad.
    pub reference_elevation_rad: f64,
    /// Predicted minus measured double difference, m (the displacement from the other satellites).
    pub residual_m: f64,
    /// The navigator's 1-sigma of the double difference (both satellites' phase sigmas), m.
    pub model_sigma_m: f64,
    /// The 1-sigma of the prediction (the other satellites' displacement covariance projected), m.
    pub prediction_sigma_m: f64,
}

/// For each pair of consecutive carrier epochs (1 s) and each satellite `j` besides the reference (the
/// highest C/N0, as the navigator's), the double difference `j - ref` predicted from the displacement solved
/// from all *other* satellites (at least 5 after leaving the pair out) minus the measured one. The
/// displacement is independent of the pair's phases, so the residual's spread is the pair's own error
/// (noise and multipath) plus the prediction's small error (reported per residual).
pub fn dd_residuals(rec: &Recording, dd: &TdcpConfig) -> Vec<DdResidual> {
    let opts = DisplacementOptions::default();
    (1..rec.carrier.len())
        .into_par_iter()
        .flat_map_iter(|k| {
            let (e1, e2) = (&*rec.carrier[k - 1], &*rec.carrier[k]);
            pair_residuals(rec, e1, e2, dd, &opts).unwrap_or_default()
        })
        .collect()
}

fn pair_residuals(
    rec: &Recording,
    e1: &ObsEpoch,
    e2: &ObsEpoch,
    dd: &TdcpConfig,
    opts: &DisplacementOptions,
) -> Option<Vec<DdResidual>> {
    let dt = e2.time.seconds_since(e1.time);
    if (dt - 1.0).abs() > 0.05 {
        return None;
    }
    let (g1, g2) = (rec.reference_at(e1.time)?, rec.reference_at(e2.time)?);
    let r1 = earth::geodetic_to_ecef(&g1.position);
    let guess = earth::geodetic_to_ecef(&g2.position);
    let mut base = dd.clone();
    base.selected = None;
    // The satellites the all-satellite solve keeps (slips and outliers already out).
    let all = displacement_with(e1, e2, &r1, &guess, &base, opts).ok()?;
    let used = all.used.clone();
    if used.len() < 7 {
        return None;
    }
    let cn0 = |sv: SvId| e2.sats.iter().find(|s| s.sv == sv).map(|s| s.cn0_dbhz);
    let reference = *used.iter().max_by(|a, b| cn0(**a).unwrap_or(0.0).total_cmp(&cn0(**b).unwrap_or(0.0)))?;
    let el = |sv: SvId, r: &Vector3<f64>| {
        let o = e2.sats.iter().find(|s| s.sv == sv)?;
        let g = geometric_range(&o.sat_pos_e_m, &o.sat_vel_e_mps, r, dd.sat_state_epoch);
        Some(elevation_rad(r, &g.sat_e_m))
    };
    let nav = |t: GpsTime, p: Vector3<f64>| NavState {
        time: t,
        pos_e_m: p,
        vel_e_mps: Vector3::zeros(),
        att_be: nalgebra::UnitQuaternion::identity(),
    };
    let mut out = Vec::new();
    for &j in used.iter().filter(|&&s| s != reference) {
        let mut others = base.clone();
        others.selected = Some(used.iter().copied().filter(|&s| s != j && s != reference).collect());
        let Ok(d) = displacement_with(e1, e2, &r1, &guess, &others, opts) else { continue };
        let r2 = r1 + d.dr_e_m;
        let mut pair = base.clone();
        pair.selected = Some(vec![j, reference]);
        // The cycle-slip screen is the all-satellite solve's; here every residual is kept.
        pair.slip_threshold_m = 1.0;
        let Ok(x) = tdcp::double_differences(e1, e2, &nav(e1.time, r1), &nav(e2.time, r2), &Vector3::zeros(), &pair)
        else {
            continue;
        };
        if x.rows.len() != 1 {
            continue;
        }
        // The prediction's error: the displacement's covariance through the row's position columns.
        let hp = x.measurement.jacobian.iter().find(|(b, _)| *b == ins_kf::BlockId::Position)?.1.clone();
        let var_pred =
            (&hp * nalgebra::DMatrix::from_iterator(3, 3, d.cov_e_m2.iter().copied()) * hp.transpose())[(0, 0)];
        out.push(DdResidual {
            sow_s: e2.time.sow_s(),
            elevation_rad: el(j, &r2)?,
            cn0_dbhz: cn0(j)?,
            reference_elevation_rad: el(reference, &r2)?,
            residual_m: x.predicted_m[0] - x.measured_m[0],
            model_sigma_m: x.measurement.noise_cov[(0, 0)].sqrt(),
            prediction_sigma_m: var_pred.max(0.0).sqrt(),
        });
    }
    Some(out)
}

/// Robust standard deviation: 1.4826 times the median absolute deviation from the median.
fn robust_std(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let med = percentile_sorted(&v, 0.5);
    let mut d: Vec<f64> = v.iter().map(|y| (y - med).abs()).collect();
    d.sort_by(f64::total_cmp);
    1.4826 * percentile_sorted(&d, 0.5)
}

/// The residuals binned by the row satellite's elevation and C/N0 (markdown). `floor_m` is the navigator's
/// phase sigma floor at the zenith: where it sets the sigmas (it does on Kingston: the receiver reports 1-2 mm),
/// the navigator's and the prediction's sigmas both scale with it, so the normalised residual's spread times
/// the floor is the floor the data supports.
pub fn dd_residual_table(res: &[DdResidual], floor_m: f64) -> String {
    let mut s = String::from(
        "| bin | pairs | residual std, mm | robust std, mm | navigator's sigma, mm | prediction sigma, mm | normalised: std / robust std | floor the data supports: std / robust, mm | beyond 3 robust std |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut row = |label: String, sel: Vec<&DdResidual>| {
        if sel.is_empty() {
            return;
        }
        let r: Vec<f64> = sel.iter().map(|x| x.residual_m).collect();
        let z: Vec<f64> = sel.iter().map(|x| x.residual_m / x.model_sigma_m.hypot(x.prediction_sigma_m)).collect();
        let (_, sd) = mean_std(&r);
        let (_, zsd) = mean_std(&z);
        let (rs, zrs) = (robust_std(&r), robust_std(&z));
        let model = rms(&sel.iter().map(|x| x.model_sigma_m).collect::<Vec<_>>());
        let pred = rms(&sel.iter().map(|x| x.prediction_sigma_m).collect::<Vec<_>>());
        let tail = z.iter().filter(|x| x.abs() > 3.0 * zrs).count();
        let _ = writeln!(
            s,
            "| {label} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.2} / {:.2} | {:.1} / {:.1} | {:.1} % |",
            sel.len(),
            1e3 * sd,
            1e3 * rs,
            1e3 * model,
            1e3 * pred,
            zsd,
            zrs,
            1e3 * floor_m * zsd,
            1e3 * floor_m * zrs,
            100.0 * tail as f64 / sel.len() as f64,
        );
    };
    for (lo, hi) in [(10.0, 20.0), (20.0, 30.0), (30.0, 45.0), (45.0, 60.0), (60.0, 90.1)] {
        let sel = res.iter().filter(|x| (lo..hi).contains(&x.elevation_rad.to_degrees())).collect();
        row(format!("elevation {lo:.0}-{hi:.0} deg"), sel);
    }
    for (lo, hi) in [(0.0, 40.0), (40.0, 45.0), (45.0, 50.0), (50.0, 99.0)] {
        let sel = res.iter().filter(|x| (lo..hi).contains(&x.cn0_dbhz)).collect();
        row(format!("C/N0 {lo:.0}-{hi:.0} dB-Hz"), sel);
    }
    row("all".to_string(), res.iter().collect());
    s
}

// ---------------------------------------------------------------------------------------------------------
// The tables.

/// RMS N/E/U, horizontal, HptoP of the horizontal drift magnitude, 1-sigma shares, of a set of outages.
fn drift_cells(o: &[OutageResult]) -> (SweepSummary, f64) {
    let s = SweepSummary::from_outages(o, 0, ErrorKind::Drift);
    let h = o.iter().map(|x| x.drift_neu_m[0].hypot(x.drift_neu_m[1]));
    let (lo, hi) = h.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)));
    (s, if o.is_empty() { f64::NAN } else { hi - lo })
}

fn pooled(runs: &[SeedRun], set: usize, reference: usize, variant: usize) -> Vec<OutageResult> {
    runs.iter().flat_map(|r| r.outages[set][reference][variant].iter().copied()).collect()
}

fn reference_label(r: usize) -> &'static str {
    if r == 0 { "all-satellite carrier-phase displacement" } else { "INSPVA velocity integral" }
}

/// Tables 7/8: the baseline variant per seed, pooled and the mean of the seeds.
fn table_seeds(runs: &[SeedRun], rc: &RecordedConfig, set: usize, reference: usize, paper: [f64; 4]) -> String {
    let mut s = format!(
        "### 0 SV, {} states, drift against the {}\n\n| seed | N | E | U | horiz | HptoP | within 1 sigma N/E/U | outages |\n|---|---|---|---|---|---|---|---|\n",
        state_set_label(rc.state_sets[set]),
        reference_label(reference)
    );
    let mut means = [0.0; 5];
    let line = |s: &mut String, label: String, o: &[OutageResult]| -> [f64; 5] {
        let (x, hp) = drift_cells(o);
        let _ = writeln!(
            s,
            "| {label} | {:.3} | {:.3} | {:.3} | {:.3} | {:.2} | {:.0} / {:.0} / {:.0} % | {} |",
            x.rms_neu_m[0],
            x.rms_neu_m[1],
            x.rms_neu_m[2],
            x.rms_horizontal_m,
            hp,
            100.0 * x.within_sigma[0],
            100.0 * x.within_sigma[1],
            100.0 * x.within_sigma[2],
            x.count
        );
        [x.rms_neu_m[0], x.rms_neu_m[1], x.rms_neu_m[2], x.rms_horizontal_m, hp]
    };
    for r in runs {
        let m = line(&mut s, r.seed.to_string(), &r.outages[set][reference][0]);
        for i in 0..5 {
            means[i] += m[i] / runs.len() as f64;
        }
    }
    line(&mut s, "all (pooled)".to_string(), &pooled(runs, set, reference, 0));
    let _ = writeln!(
        s,
        "| mean of seeds | {:.3} | {:.3} | {:.3} | {:.3} | {:.2} | | |",
        means[0], means[1], means[2], means[3], means[4]
    );
    let _ = writeln!(
        s,
        "| paper (All) | {:.3} | {:.3} | {:.3} | {:.3} | {:.2} | | |\n",
        paper[0],
        paper[1],
        paper[2],
        paper[0].hypot(paper[1]),
        paper[3]
    );
    s
}

/// Table 9: every variant pooled over the seeds, both references, with the reduction and its per-seed spread.
fn table_variants(runs: &[SeedRun], rc: &RecordedConfig, set: usize) -> String {
    let mut s = format!(
        "### Partial coverage, {} states: RMS drift over 10 s, m (pooled over {} seeds)\n\n\
         | variant | N | E | U | horiz | HptoP | within 1 sigma N/E | reduction vs {} | per seed (median, min..max) | horiz vs INSPVA velocity | reduction | per seed | paper: horiz (reduction) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        state_set_label(rc.state_sets[set]),
        runs.len(),
        rc.variants[0].label()
    );
    let base = |reference: usize| drift_cells(&pooled(runs, set, reference, 0)).0.rms_horizontal_m;
    let spread = |reference: usize, v: usize| -> String {
        let mut red: Vec<f64> = runs
            .iter()
            .map(|r| {
                let h = |i: usize| {
                    SweepSummary::from_outages(&r.outages[set][reference][i], 0, ErrorKind::Drift).rms_horizontal_m
                };
                100.0 * (1.0 - h(v) / h(0))
            })
            .collect();
        red.sort_by(f64::total_cmp);
        match (red.first(), red.last()) {
            (Some(lo), Some(hi)) => format!("{:.0} % ({lo:.0}..{hi:.0})", percentile_sorted(&red, 0.5)),
            _ => "-".to_string(),
        }
    };
    for (v, variant) in rc.variants.iter().enumerate() {
        let (a, hp) = drift_cells(&pooled(runs, set, 0, v));
        let (b, _) = drift_cells(&pooled(runs, set, 1, v));
        let paper = TABLE9_VARIANTS.iter().position(|x| x == variant).map(|i| crate::PAPER_T9[i]).map(|p| {
            let h0 = crate::PAPER_T9[0][0].hypot(crate::PAPER_T9[0][1]);
            let h = p[0].hypot(p[1]);
            format!("{h:.3} ({:.0} %)", 100.0 * (h / h0 - 1.0))
        });
        let _ = writeln!(
            s,
            "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.2} | {:.0} / {:.0} % | {:+.1} % | {} | {:.3} | {:+.1} % | {} | {} |",
            variant.label(),
            a.rms_neu_m[0],
            a.rms_neu_m[1],
            a.rms_neu_m[2],
            a.rms_horizontal_m,
            hp,
            100.0 * a.within_sigma[0],
            100.0 * a.within_sigma[1],
            100.0 * (a.rms_horizontal_m / base(0) - 1.0),
            spread(0, v),
            b.rms_horizontal_m,
            100.0 * (b.rms_horizontal_m / base(1) - 1.0),
            spread(1, v),
            paper.unwrap_or_default()
        );
    }
    s.push('\n');
    s
}

fn table10(runs: &[SeedRun]) -> String {
    let mut s = String::from(
        "### Table 10: attitude minus INSPVA, full GNSS, 18 states, from steady state, mounting offset removed: std, deg\n\n\
         | seed | roll | pitch | heading | epochs |\n|---|---|---|---|---|\n",
    );
    let mut sq = [0.0; 3];
    let mut n = 0;
    for r in runs {
        match &r.attitude {
            Some(a) => {
                let d = a.std_rad.map(f64::to_degrees);
                let _ = writeln!(s, "| {} | {:.3} | {:.3} | {:.3} | {} |", r.seed, d[0], d[1], d[2], a.count);
                for i in 0..3 {
                    sq[i] += a.std_rad[i].powi(2) * a.count as f64;
                }
                n += a.count;
            }
            None => {
                let _ = writeln!(s, "| {} | - | - | - | 0 |", r.seed);
            }
        }
    }
    let all = sq.map(|x| (x / n.max(1) as f64).sqrt().to_degrees());
    let _ = writeln!(s, "| all (pooled) | {:.3} | {:.3} | {:.3} | {n} |", all[0], all[1], all[2]);
    let p = crate::PAPER_T10[6].1;
    let _ = writeln!(s, "| paper (All) | {:.3} | {:.3} | {:.3} | |\n", p[0], p[1], p[2]);
    s
}

fn table11(runs: &[SeedRun]) -> String {
    let mut s = String::from(
        "### Table 11: time to steady state (heading within 2 deg of the GNSS track for 10 epochs), s from first motion, heading from motion\n\n\
         | seed | 15 states from the start | 9 states first |\n|---|---|---|\n",
    );
    let cell = |x: Option<f64>| x.map_or_else(|| "not reached".to_string(), |v| format!("{v:.0}"));
    for r in runs {
        let _ = writeln!(s, "| {} | {} | {} |", r.seed, cell(r.ttss_all_states_s), cell(r.ttss_nine_first_s));
    }
    let mean = |f: fn(&SeedRun) -> Option<f64>| {
        let v: Vec<f64> = runs.iter().filter_map(f).collect();
        format!("{:.0} ({} of {} reached)", mean_std(&v).0, v.len(), runs.len())
    };
    let _ = writeln!(s, "| mean | {} | {} |", mean(|r| r.ttss_all_states_s), mean(|r| r.ttss_nine_first_s));
    let p = crate::PAPER_T11[6].1;
    let _ = writeln!(s, "| paper (All) | {:.0} | {:.0} |\n", p[0], p[1]);
    s
}

/// The report of the recorded job (markdown): Tables 7-9 per state set, 10 and 11, the reference check.
pub fn recorded_report(name: &str, runs: &[SeedRun], rc: &RecordedConfig, check: &ReferenceCheck) -> String {
    let mut s = format!(
        "# The paper's Tables 7-11 on {name} with injected IMU errors\n\n{} seeds ({:?}); {} s outages every {} s \
         from T0 + {} s; drift = navigated minus reference displacement over the outage; every figure on the \
         outages every variant, state set and reference has ({} per seed on average).\n\n",
        runs.len(),
        rc.seeds,
        rc.sweep.outage_s,
        rc.sweep.step_s,
        rc.sweep.warmup_s,
        runs.iter().map(|r| r.outages[0][0][0].len()).sum::<usize>() / runs.len().max(1)
    );
    for (set, st) in rc.state_sets.iter().enumerate() {
        let paper = if *st == StateSet::ZColumn18 { crate::PAPER_T8[6].1 } else { crate::PAPER_T7[6].1 };
        for reference in 0..2 {
            s.push_str(&table_seeds(runs, rc, set, reference, paper));
        }
        s.push_str(&table_variants(runs, rc, set));
    }
    s.push_str(&table10(runs));
    s.push_str(&table11(runs));
    let _ = writeln!(
        s,
        "### The two references against each other\n\nCarrier-phase minus INSPVA-velocity displacement over the \
         same {} windows (no IMU involved): RMS N {:.3} E {:.3} U {:.3} m, horizontal {:.3} m, p95 {:.3} m.\n",
        check.count,
        check.rms_neu_m[0],
        check.rms_neu_m[1],
        check.rms_neu_m[2],
        check.rms_horizontal_m,
        check.p95_horizontal_m
    );
    s
}
