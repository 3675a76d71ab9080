//! # gins-paper
//!
//! The main job: the paper's Tables 7 to 11 reproduced on simulated drives.
//!
//! [`recorded`] runs the same tables on a recording with a MEMS IMU's errors injected into its IMU stream
//! (`gins paper --recorded`: the Kingston drive as a SiIMU01 would have recorded it, over seeds), with both
//! drift references, and measures the double differences' own residuals on the data.
//!
//! Six drives are simulated with ins-sim, as in the paper: four medium-dynamics (MD, turns every 30 s) and two
//! low-dynamics (LD, turns every 2 minutes), each from a fixed seed, shortened (see [`PaperConfig`]) so that the
//! whole job runs in a few seconds. Each drive goes through exactly the code a recording does
//! ([`crate::sim::recording`], [`gins_eval::sweep::sweep`], [`gins_eval::report::run_full`]) and is judged against the
//! simulation's truth (at the IMU). The tables are printed next to the paper's figures, each with a note on
//! what differs from the paper and why.
//!
//! Definitions used throughout:
//! - *End error*: the protocol's `p_nav(t_k + 10 s) - p_ref(t_k + 10 s)`, north/east/up
//!   (`docs/sweep-protocol.md` in the repository); T0 is the first fix (a whole second), first outage at T0 + 120 s,
//!   one outage per second, only outages that start with the full state set in.
//! - *HptoP* (the paper's "horizontal error peak to peak", not defined there): `max - min` over a run's
//!   outages of the horizontal end-error magnitude `sqrt(eN^2 + eE^2)`. The other reading, the larger of the
//!   north and east signed errors' `max - min` ("N/E p-p"), is printed beside it.
//! - *All* rows: RMS over all outages of all runs pooled. The paper's own "All" row is the arithmetic mean
//!   of its per-run rows (0.483 = mean of 0.648, 0.473, 0.633, 0.549, 0.294, 0.299 in Table 7; its HptoP
//!   3.712 likewise), so the mean of the runs is printed too.
//! - *TTSS*: [`gins_eval::report::RunOutput::ttss_s`], the paper's: from first motion to the first of 10
//!   consecutive epochs with the INS heading within 2 deg of the GNSS track (speeds >= 3 m/s).
//!
//! The job takes a while (tens of seconds on two cores); [`run_with_progress`] reports how far it is
//! through a [`Progress`] (the `gins` command draws a progress bar from it). The library itself never
//! writes to a terminal.

#![deny(missing_docs)]

pub mod recorded;
pub mod sim;

use std::fmt::Write as _;

use ins_kf::StateSet;
use ins_sim::{DriveConfig, SimulatedDrive};
use rayon::prelude::*;

use gins_eval::metrics::AttitudeComparison;
use gins_eval::report;
use gins_eval::stats::{ErrorKind, OutageResult, SweepSummary};
use gins_eval::suite::{self, SuiteRow};
use gins_eval::sweep::{self, SweepConfig, Variant};
use gins_nav::{AlignmentMode, HeadingInit, NavConfig, Navigator};
use gins_nav::{Policy, Recording};

/// The partial-coverage variants of the paper's Table 9, in its order.
pub const TABLE9_VARIANTS: [Variant; 6] =
    [Variant::Sv0, Variant::Sv2, Variant::Sv3, Variant::Wp, Variant::Sv2Wp, Variant::Sv3Wp];

/// The TTSS tolerance, rad (the paper: 2 deg).
const TTSS_TOLERANCE_RAD: f64 = 2.0 * std::f64::consts::PI / 180.0;
/// Standard gravity, m/s^2 (a tilt of `b / g` hides a horizontal accelerometer bias `b`).
const STANDARD_GRAVITY_MPS2: f64 = 9.806_65;
/// Slowest speed at which the GNSS track counts for TTSS, m/s.
const TTSS_MIN_SPEED_MPS: f64 = 3.0;

/// Progress of the main job, in work units: one unit is one outage of one variant (`L` seconds of
/// navigation), a full run counts as its length over `L`. Called from any of the job's threads; the
/// methods have no-op defaults and `()` reports nothing.
pub trait Progress: Sync {
    /// `units` more work is known (called once, before any is done, with the whole job).
    fn add_total(&self, units: u64) {
        let _ = units;
    }
    /// `units` of work are done.
    fn advance(&self, units: u64) {
        let _ = units;
    }
}

impl Progress for () {}

/// One drive of the job: dynamics, seed, the initial heading error of the pull-in alignments.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveSpec {
    /// The paper's run label ("1:MD", ...).
    pub label: &'static str,
    /// Medium or low dynamics.
    pub dynamics: Dynamics,
    /// Simulation seed.
    pub seed: u64,
    /// Initial heading error of the Table 11 alignments (`HeadingInit::Given`), rad.
    pub heading_error_rad: f64,
}

/// The paper's two kinds of drive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dynamics {
    /// Turns every 30 s or so (runs 1-4).
    Medium,
    /// Turns every 2 minutes or so (runs 5-6).
    Low,
}

/// What the job simulates and how.
#[derive(Clone, Debug, PartialEq)]
pub struct PaperConfig {
    /// The drives (the paper: 4 MD, 2 LD).
    pub drives: Vec<DriveSpec>,
    /// Length of an MD drive, s (the preset: 1200).
    pub md_duration_s: f64,
    /// Length of an LD drive, s (the preset: 1800).
    pub ld_duration_s: f64,
    /// The outage sweep.
    pub sweep: SweepConfig,
    /// Heading sigma given with the wrong initial heading of Table 11, rad.
    pub heading_sigma_rad: f64,
    /// Initial heading errors of the pull-in scan (each drive starts from each, with the sign alternating
    /// from drive to drive), rad; empty for no scan.
    pub pull_in_errors_rad: Vec<f64>,
}

impl Default for PaperConfig {
    /// The six drives, MD 600 s and LD 900 s (half the presets, so the job takes seconds), 1-s sweep steps,
    /// initial heading errors of 60 deg, alternating in sign, with a 180 deg sigma (60 deg is about the
    /// largest error the 9-state alignment pulls in on every drive but one: see [`PullIn`]), and a pull-in
    /// scan over 30, 60, 90 and 180 deg.
    fn default() -> Self {
        let d = std::f64::consts::PI / 180.0;
        let spec =
            |label, dynamics, seed, err_deg: f64| DriveSpec { label, dynamics, seed, heading_error_rad: err_deg * d };
        Self {
            drives: vec![
                spec("1:MD", Dynamics::Medium, 101, 60.0),
                spec("2:MD", Dynamics::Medium, 102, -60.0),
                spec("3:MD", Dynamics::Medium, 103, 60.0),
                spec("4:MD", Dynamics::Medium, 104, -60.0),
                spec("5:LD", Dynamics::Low, 105, 60.0),
                spec("6:LD", Dynamics::Low, 106, -60.0),
            ],
            md_duration_s: 600.0,
            ld_duration_s: 900.0,
            sweep: SweepConfig::default(),
            heading_sigma_rad: 180.0 * d,
            pull_in_errors_rad: vec![30.0 * d, 60.0 * d, 90.0 * d, 180.0 * d],
        }
    }
}

impl PaperConfig {
    /// The drive configuration (shortened preset) of one drive.
    pub fn drive_config(&self, spec: &DriveSpec) -> DriveConfig {
        let mut c = match spec.dynamics {
            Dynamics::Medium => DriveConfig::medium_dynamics(),
            Dynamics::Low => DriveConfig::low_dynamics(),
        };
        c.route.duration_s = match spec.dynamics {
            Dynamics::Medium => self.md_duration_s,
            Dynamics::Low => self.ld_duration_s,
        };
        c
    }
}

/// Time to steady state of one drive under the three alignments of Table 11, s from first motion (`None`:
/// not reached before the end of the drive).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ttss {
    /// All 15 states from the start, heading pulled in from the wrong initial heading.
    pub all_states_s: Option<f64>,
    /// 9 states first (the paper's procedure), same wrong initial heading.
    pub nine_first_s: Option<f64>,
    /// 9 states first with the heading from the GNSS velocity direction (the fast path).
    pub fast_path_s: Option<f64>,
}

/// Everything the tables need from one drive.
#[derive(Clone, Debug)]
pub struct DriveResult {
    /// The run label.
    pub label: &'static str,
    /// Length of the drive after first motion, s (the bound on a TTSS that is not reached).
    pub moving_s: f64,
    /// First motion (the truth's), seconds of GPS week.
    pub first_motion_sow_s: f64,
    /// 0 SV sweep with 15 states (Table 7).
    pub sv0_15: sweep::VariantResult,
    /// The Table 9 variants with 18 states (its 0 SV is Table 8).
    pub states18: Vec<sweep::VariantResult>,
    /// Full-GNSS attitude against the truth, mounting offset removed (Table 10).
    pub attitude: Option<AttitudeComparison>,
    /// The simulated turn-on accelerometer bias, body x/y/z, m/s^2 (a lateral bias is absorbed as roll
    /// between turns).
    pub true_accel_bias_mps2: [f64; 3],
    /// Table 11.
    pub ttss: Ttss,
    /// The pull-in scan, one per entry of [`PaperConfig::pull_in_errors_rad`].
    pub pull_in: Vec<PullIn>,
}

/// TTSS of both pull-in alignments from one wrong initial heading, s from first motion (`None`: not
/// reached).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PullIn {
    /// All 15 states from the start.
    pub all_states_s: Option<f64>,
    /// 9 states first.
    pub nine_first_s: Option<f64>,
}

impl DriveResult {
    /// The 18-state result of a variant.
    pub fn variant18(&self, v: Variant) -> Option<&sweep::VariantResult> {
        self.states18.iter().find(|r| r.variant == v)
    }
}

/// Simulate the drives in parallel (deterministic: each from its own seed).
pub fn simulate(cfg: &PaperConfig) -> Result<Vec<SimulatedDrive>, String> {
    cfg.drives
        .par_iter()
        .map(|s| SimulatedDrive::simulate(&cfg.drive_config(s), s.seed).map_err(|e| format!("{}: {e}", s.label)))
        .collect()
}

/// The sweep's T0 on a simulated drive: the first fix, on a whole second.
fn t0(rec: &Recording) -> Result<ins_core::GpsTime, String> {
    rec.fixes.first().map(|f| f.time.floor_second()).ok_or_else(|| format!("{}: no fixes", rec.name))
}

fn navigator(cfg: NavConfig) -> Result<Navigator, String> {
    Navigator::new(cfg).map_err(|e| e.to_string())
}

/// Sweep `variants` with a state set (each window done advances `progress` by one unit per variant).
fn sweep_with(
    rec: &Recording,
    base: &NavConfig,
    set: StateSet,
    variants: &[Variant],
    cfg: &SweepConfig,
    progress: &dyn Progress,
) -> Result<Vec<sweep::VariantResult>, String> {
    let nav = navigator(NavConfig { state_set: set, ..base.clone() })?;
    let mut last = 0;
    let mut on_progress = |p: sweep::SweepProgress| {
        progress.advance(((p.done - last) * variants.len()) as u64);
        last = p.done;
    };
    sweep::sweep_with_progress(rec, nav, t0(rec)?, variants, cfg, &Policy::gnss_only(), &mut on_progress)
        .map_err(|e| format!("{}: sweep: {e}", rec.name))
}

/// The work units of one drive's evaluation (see [`Progress`]): the outages of its two sweeps (1 and
/// [`TABLE9_VARIANTS`] variants) and its full runs.
fn work_units(rec: &Recording, spec: &DriveSpec, cfg: &PaperConfig) -> Result<(u64, u64), String> {
    let end = rec.imu.last().map(|s| s.t_end).ok_or_else(|| format!("{}: no IMU samples", rec.name))?;
    let windows = sweep::outage_starts(t0(rec)?, end, &cfg.sweep).map_err(|e| format!("{}: {e}", rec.name))?.len();
    let start = rec.imu.first().map(|s| s.t_start()).unwrap_or(end);
    let full_run = (end.seconds_since(start) / cfg.sweep.outage_s).ceil() as u64;
    // Attitude, the fast path, Table 11's pair and a pair per other pull-in error (as `evaluate` runs them).
    let sign = spec.heading_error_rad.signum();
    let others = cfg.pull_in_errors_rad.iter().filter(|&&e| sign * e != spec.heading_error_rad).count() as u64;
    let runs = 4 + 2 * others;
    Ok((windows as u64 * (1 + TABLE9_VARIANTS.len() as u64) + runs * full_run, full_run))
}

/// TTSS of one full-GNSS run with an alignment procedure and heading initialisation (15 states, as the
/// paper's Table 11).
fn ttss_with(
    rec: &Recording,
    base: &NavConfig,
    alignment: AlignmentMode,
    heading: HeadingInit,
) -> Result<Option<f64>, String> {
    let nav = navigator(NavConfig { state_set: StateSet::Bias15, alignment, heading, ..base.clone() })?;
    let out = report::run_full(rec, nav, &Policy::gnss_only()).map_err(|e| format!("{}: run: {e}", rec.name))?;
    Ok(out.ttss_s(TTSS_TOLERANCE_RAD, TTSS_MIN_SPEED_MPS))
}

/// Table 10: the full-GNSS 18-state run against the truth, from the first outage start on (T0 + warm-up,
/// and not before the full state set is in), when both "had reached steady state" as the paper asks.
fn attitude(rec: &Recording, base: &NavConfig, warmup_s: f64) -> Result<Option<AttitudeComparison>, String> {
    let out = report::run_full(rec, navigator(base.clone())?, &Policy::gnss_only())
        .map_err(|e| format!("{}: run: {e}", rec.name))?;
    let from = t0(rec)?.add_seconds(warmup_s);
    let from = out.full_from.map_or(from, |f| f.max(from));
    Ok(report::compare(&out.rows, &base.antenna_lever_b_m, rec, from).and_then(|c| c.attitude))
}

/// The recording of a simulated drive, named after its run.
fn drive_recording(drive: &SimulatedDrive, spec: &DriveSpec) -> Recording {
    let mut rec = crate::sim::recording(drive);
    rec.name = spec.label.to_string();
    rec
}

/// Run every test of the paper on one simulated drive.
pub fn evaluate(drive: &SimulatedDrive, spec: &DriveSpec, cfg: &PaperConfig) -> Result<DriveResult, String> {
    evaluate_with_progress(drive, spec, cfg, &())
}

/// [`evaluate`], reporting the work done to `progress` (it does not add the total: [`run_with_progress`]
/// does, for all drives at once).
pub fn evaluate_with_progress(
    drive: &SimulatedDrive,
    spec: &DriveSpec,
    cfg: &PaperConfig,
    progress: &dyn Progress,
) -> Result<DriveResult, String> {
    let rec = drive_recording(drive, spec);
    let (_, full_run) = work_units(&rec, spec, cfg)?;
    let base = crate::sim::nav_config(drive);
    let sv0_15 = sweep_with(&rec, &base, StateSet::Bias15, &[Variant::Sv0], &cfg.sweep, progress)?.remove(0);
    let states18 = sweep_with(&rec, &base, StateSet::ZColumn18, &TABLE9_VARIANTS, &cfg.sweep, progress)?;
    let attitude = attitude(&rec, &base, cfg.sweep.warmup_s)?;
    progress.advance(full_run);
    let ttss_with = |alignment, heading| {
        let t = ttss_with(&rec, &base, alignment, heading);
        progress.advance(full_run);
        t
    };
    let t_first = rec.fixes.first().map(|f| f.time).ok_or("no fixes")?;
    // Both alignments from the same wrong heading, given at the first fix.
    let pull_in = |error_rad: f64| -> Result<PullIn, String> {
        let given = HeadingInit::Given {
            heading_rad: drive.truth_euler(t_first).heading_rad + error_rad,
            sigma_rad: cfg.heading_sigma_rad,
        };
        Ok(PullIn {
            all_states_s: ttss_with(AlignmentMode::AllStates, given)?,
            nine_first_s: ttss_with(AlignmentMode::NineFirst, given)?,
        })
    };
    let table11 = pull_in(spec.heading_error_rad)?;
    let PullIn { all_states_s, nine_first_s } = table11;
    let ttss = Ttss { all_states_s, nine_first_s, fast_path_s: ttss_with(AlignmentMode::NineFirst, base.heading)? };
    let sign = spec.heading_error_rad.signum();
    let pull_in = cfg
        .pull_in_errors_rad
        .iter()
        .map(|e| if sign * e == spec.heading_error_rad { Ok(table11) } else { pull_in(sign * e) })
        .collect::<Result<Vec<_>, _>>()?;
    let end = drive.imu.last().map(|s| s.t_end).unwrap_or(t_first);
    Ok(DriveResult {
        label: spec.label,
        moving_s: end.seconds_since(drive.first_motion()),
        first_motion_sow_s: drive.first_motion().sow_s(),
        sv0_15,
        states18,
        attitude,
        true_accel_bias_mps2: drive.imu_errors.accel_bias_mps2.into(),
        ttss,
        pull_in,
    })
}

/// The generality suite's simulated part ([`gins_eval::suite`]): the paper's Table 11 pull-in, 9 states
/// first, from the initial heading `error_rad` wrong (given at the first fix with
/// [`PaperConfig::heading_sigma_rad`]) on every drive of `cfg`, one row per drive and error, in the drives'
/// order. Bounds: steady state (the paper's definition) within 30 s of first motion, the suite's bound for a
/// wrong initial heading on the recordings, and at least 90 % of the fixes used (the suite's bound against
/// starvation).
pub fn suite_pull_in(cfg: &PaperConfig, errors_rad: &[f64]) -> Result<Vec<SuiteRow>, String> {
    let drives = simulate(cfg)?;
    let jobs: Vec<(usize, f64)> = (0..drives.len()).flat_map(|i| errors_rad.iter().map(move |&e| (i, e))).collect();
    jobs.par_iter()
        .map(|&(i, error_rad)| {
            let (drive, spec) = (&drives[i], &cfg.drives[i]);
            let rec = drive_recording(drive, spec);
            let base = crate::sim::nav_config(drive);
            let t_first = rec.fixes.first().map(|f| f.time).ok_or_else(|| format!("{}: no fixes", spec.label))?;
            let given = HeadingInit::Given {
                heading_rad: drive.truth_euler(t_first).heading_rad + error_rad,
                sigma_rad: cfg.heading_sigma_rad,
            };
            let nav = navigator(NavConfig { state_set: StateSet::Bias15, heading: given, ..base.clone() })?;
            let out =
                report::run_full(&rec, nav, &Policy::gnss_only()).map_err(|e| format!("{}: run: {e}", rec.name))?;
            let mut row = SuiteRow::new(
                "simulated",
                format!("{}: pull-in from {:+.0} deg, 9 states first", spec.label, error_rad.to_degrees()),
            );
            row.ttss_s = out.ttss_s(TTSS_TOLERANCE_RAD, TTSS_MIN_SPEED_MPS);
            row.aligned_s = suite::aligned_s(&out, t_first);
            row.fixes_used = suite::fixes_used(&out);
            row.check_at_most("TTSS", row.ttss_s.unwrap_or(f64::INFINITY), 30.0, "s");
            // A heading that agrees with the track is not enough: the position must be back on the fixes
            // (a run that rejects most of them afterwards is not a solution).
            row.check_at_least("fixes used", 100.0 * row.fixes_used.unwrap_or(0.0), 90.0, "%");
            Ok(row)
        })
        .collect()
}

/// Simulate and evaluate every drive (in parallel; the result is in the drives' order and deterministic).
pub fn run(cfg: &PaperConfig) -> Result<Vec<DriveResult>, String> {
    run_with_progress(cfg, &())
}

/// [`run`], reporting progress: the whole job's work units once the drives are simulated, then the work
/// done as it is done.
pub fn run_with_progress(cfg: &PaperConfig, progress: &dyn Progress) -> Result<Vec<DriveResult>, String> {
    let drives = simulate(cfg)?;
    let mut total = 0;
    for (d, s) in drives.iter().zip(&cfg.drives) {
        total += work_units(&drive_recording(d, s), s, cfg)?.0;
    }
    progress.add_total(total);
    drives.par_iter().zip(cfg.drives.par_iter()).map(|(d, s)| evaluate_with_progress(d, s, cfg, progress)).collect()
}

/// One table row of outage statistics.
#[derive(Clone, Debug, PartialEq)]
pub struct OutageRow {
    /// The protocol's summary (RMS N/E/U and horizontal, 1-sigma shares, ...).
    pub summary: SweepSummary,
    /// Horizontal end error peak to peak (max - min of its magnitude), m: the HptoP printed.
    pub hptop_m: f64,
    /// The other reading of "peak to peak": the larger of the north and east signed errors' `max - min`, m.
    pub hptop_signed_m: f64,
}

impl OutageRow {
    /// The row of a set of outages.
    pub fn new(outages: &[OutageResult], skipped: usize) -> Self {
        let h = outages.iter().map(|o| o.end_error_neu_m[0].hypot(o.end_error_neu_m[1]));
        let (lo, hi) = h.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)));
        let span = |i: usize| {
            let (lo, hi) = outages
                .iter()
                .map(|o| o.end_error_neu_m[i])
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)));
            hi - lo
        };
        let empty = outages.is_empty();
        Self {
            summary: SweepSummary::from_outages(outages, skipped, ErrorKind::EndError),
            hptop_m: if empty { f64::NAN } else { hi - lo },
            hptop_signed_m: if empty { f64::NAN } else { span(0).max(span(1)) },
        }
    }

    /// All runs' outages pooled.
    pub fn pooled<'a>(results: impl IntoIterator<Item = &'a sweep::VariantResult>) -> Self {
        let mut all = Vec::new();
        let mut skipped = 0;
        for r in results {
            all.extend_from_slice(&r.outages);
            skipped += r.skipped;
        }
        Self::new(&all, skipped)
    }
}

/// The pooled 18-state row of a variant over all drives.
pub fn pooled18(results: &[DriveResult], v: Variant) -> OutageRow {
    OutageRow::pooled(results.iter().filter_map(|r| r.variant18(v)))
}

/// The pooled 15-state 0 SV row over all drives.
pub fn pooled15(results: &[DriveResult]) -> OutageRow {
    OutageRow::pooled(results.iter().map(|r| &r.sv0_15))
}

/// The mean of TTSS values over drives, some of which may not have reached steady state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TtssMean {
    /// Mean over the drives that reached steady state, s (NaN if none did).
    pub reached_mean_s: f64,
    /// Drives that did not.
    pub not_reached: usize,
    /// Mean with each drive that did not counted as the length of its drive after first motion: a lower
    /// bound on the true mean, s.
    pub lower_bound_s: f64,
}

impl TtssMean {
    /// The mean of `(ttss, moving_s)` pairs.
    pub fn new(values: impl IntoIterator<Item = (Option<f64>, f64)>) -> Self {
        let (mut reached, mut bound, mut n) = (Vec::new(), 0.0, 0usize);
        for (t, moving_s) in values {
            reached.extend(t);
            bound += t.unwrap_or(moving_s);
            n += 1;
        }
        Self {
            reached_mean_s: gins_eval::stats::mean_std(&reached).0,
            not_reached: n - reached.len(),
            lower_bound_s: bound / n.max(1) as f64,
        }
    }

    fn cell(&self) -> String {
        match self.not_reached {
            0 => format!("{:.0}", self.reached_mean_s),
            k => format!(
                "{:.0} ({k} not reached; >= {:.0} counting them as their drive length)",
                self.reached_mean_s, self.lower_bound_s
            ),
        }
    }
}

/// Mean TTSS of one column of Table 11.
pub fn mean_ttss(results: &[DriveResult], column: impl Fn(&Ttss) -> Option<f64>) -> TtssMean {
    TtssMean::new(results.iter().map(|r| (column(&r.ttss), r.moving_s)))
}

// ---------------------------------------------------------------------------------------------------------
// The tables.

/// The paper's Table 7 (rows 1-6 and All: N, E, U, HptoP, m).
const PAPER_T7: [(&str, [f64; 4]); 7] = [
    ("1:MD", [0.648, 0.431, 0.209, 4.499]),
    ("2:MD", [0.473, 0.437, 0.267, 3.250]),
    ("3:MD", [0.633, 0.342, 0.195, 4.988]),
    ("4:MD", [0.549, 0.464, 0.248, 3.910]),
    ("5:LD", [0.294, 0.283, 0.160, 2.772]),
    ("6:LD", [0.299, 0.296, 0.153, 2.851]),
    ("All", [0.483, 0.376, 0.205, 3.712]),
];
/// The paper's Table 8.
const PAPER_T8: [(&str, [f64; 4]); 7] = [
    ("1:MD", [0.470, 0.333, 0.224, 3.898]),
    ("2:MD", [0.362, 0.404, 0.248, 2.027]),
    ("3:MD", [0.603, 0.333, 0.242, 4.706]),
    ("4:MD", [0.468, 0.435, 0.233, 3.443]),
    ("5:LD", [0.294, 0.296, 0.154, 2.623]),
    ("6:LD", [0.279, 0.282, 0.154, 2.840]),
    ("All", [0.428, 0.351, 0.213, 3.256]),
];
/// The paper's Table 9 (N, E, U, HptoP, m), in [`TABLE9_VARIANTS`] order.
const PAPER_T9: [[f64; 4]; 6] = [
    [0.466, 0.373, 0.296, 3.256],
    [0.317, 0.208, 0.190, 2.750],
    [0.204, 0.121, 0.153, 1.5715],
    [0.309, 0.263, 0.211, 2.446],
    [0.185, 0.123, 0.167, 1.7105],
    [0.139, 0.098, 0.145, 1.305],
];
/// The paper's Table 10 (roll, pitch, yaw std, deg).
const PAPER_T10: [(&str, [f64; 3]); 7] = [
    ("1:MD", [0.070, 0.088, 0.116]),
    ("2:MD", [0.093, 0.089, 0.156]),
    ("3:MD", [0.110, 0.054, 0.218]),
    ("4:MD", [0.060, 0.044, 0.112]),
    ("5:LD", [0.037, 0.046, 0.253]),
    ("6:LD", [0.039, 0.040, 0.161]),
    ("All", [0.073, 0.064, 0.177]),
];
/// The paper's Table 11 (15 states, 9 states first; s).
const PAPER_T11: [(&str, [f64; 2]); 7] = [
    ("1:MD", [537.0, 157.0]),
    ("2:MD", [460.0, 181.0]),
    ("3:MD", [443.0, 47.0]),
    ("4:MD", [30.0, 30.0]),
    ("5:LD", [846.0, 351.0]),
    ("6:LD", [885.0, 346.0]),
    ("All", [533.0, 183.0]),
];

/// The paper's row for a label, if it has one.
fn paper<const N: usize>(table: &[(&str, [f64; N])], label: &str) -> Option<[f64; N]> {
    table.iter().find(|(l, _)| *l == label).map(|(_, v)| *v)
}

fn fmt_opt(x: Option<f64>, decimals: usize) -> String {
    x.map_or_else(|| "-".to_string(), |v| format!("{v:.decimals$}"))
}

/// `ours (paper)` for each of N, E, U, HptoP, then the 1-sigma shares.
fn outage_cells(row: &OutageRow, paper: Option<[f64; 4]>) -> String {
    let s = &row.summary;
    let ours = [s.rms_neu_m[0], s.rms_neu_m[1], s.rms_neu_m[2], row.hptop_m];
    let cells: Vec<String> = (0..4).map(|i| format!("{:.3} ({})", ours[i], fmt_opt(paper.map(|p| p[i]), 3))).collect();
    format!(
        "{} | {:.3} | {:.3} | {:.0} / {:.0} / {:.0} % | {}",
        cells.join(" | "),
        row.hptop_signed_m,
        s.rms_horizontal_m,
        100.0 * s.within_sigma[0],
        100.0 * s.within_sigma[1],
        100.0 * s.within_sigma[2],
        s.count
    )
}

/// Mean of per-run rows (the paper's "All"): RMS N/E/U and HptoP.
fn mean_of_rows(rows: &[OutageRow]) -> [f64; 4] {
    let mut m = [0.0; 4];
    for r in rows {
        let s = &r.summary;
        for (i, x) in [s.rms_neu_m[0], s.rms_neu_m[1], s.rms_neu_m[2], r.hptop_m].into_iter().enumerate() {
            m[i] += x / rows.len() as f64;
        }
    }
    m
}

/// Tables 7 and 8: per-run 0 SV outage statistics, the pooled All row and the mean of the runs.
fn table_0sv<'a>(
    title: &str,
    per_run: impl Iterator<Item = (&'a DriveResult, &'a sweep::VariantResult)> + Clone,
    paper_table: &[(&str, [f64; 4])],
    note: &str,
) -> String {
    let mut s = format!(
        "## {title}\n\n10-s outage end error, RMS, m: ours (paper)\n\n| run | N | E | U | HptoP | N/E p-p | horiz | within 1 sigma N/E/U | outages |\n|---|---|---|---|---|---|---|---|---|\n"
    );
    let mut rows = Vec::new();
    let mut all = Vec::new();
    for (d, r) in per_run.clone() {
        let row = OutageRow::new(&r.outages, r.skipped);
        let _ = writeln!(s, "| {} | {} |", d.label, outage_cells(&row, paper(paper_table, d.label)));
        rows.push(row);
        all.push(r);
    }
    let _ = writeln!(s, "| All (pooled) | {} |", outage_cells(&OutageRow::pooled(all), paper(paper_table, "All")));
    let m = mean_of_rows(&rows);
    let _ = writeln!(s, "| mean of runs | {:.3} | {:.3} | {:.3} | {:.3} | | | | |", m[0], m[1], m[2], m[3]);
    let _ = write!(s, "\n{note}");
    if let Some((label, t, h)) = worst_outage(per_run) {
        let _ = write!(
            s,
            " Largest horizontal end error: {h:.2} m, run {label}, outage starting {t:.0} s after first motion (in the \
             default drives, 5:LD's first turn: an outage through a turn while a lateral accelerometer bias, unobservable on the straight before it and \
             so still held as a tilt, decouples from the tilt: the paper's HptoP of 2.6 to 5 m shows such outliers \
             too, smaller on its longer drives)."
        );
    }
    s.push_str("\n\n");
    s
}

fn table7(results: &[DriveResult]) -> String {
    table_0sv(
        "Table 7: complete outage, 0 SV, 15 states (no misalignment or scale states)",
        results.iter().map(|r| (r, &r.sv0_15)),
        &PAPER_T7,
        "Note: simulated drives of half the paper's length against the exact truth (the paper: RTK control); \
         the simulated SiIMU01 errors are the ins-sim preset, not the paper's units, so run-to-run figures differ; \
         the paper's \"All\" is the mean of its runs, ours the pooled RMS (both shown).",
    )
}

fn table8(results: &[DriveResult]) -> String {
    table_0sv(
        "Table 8: complete outage, 0 SV, 18 states (gyro x/y-into-z misalignments and z scale estimated)",
        results.iter().filter_map(|r| r.variant18(Variant::Sv0).map(|v| (r, v))),
        &PAPER_T8,
        "Note: as Table 7; the gain of the 3 extra states depends on the simulated z-column errors (ins-sim's \
         draw per seed), so its size need not match the paper's per run.",
    )
}

fn table9(results: &[DriveResult]) -> String {
    let mut s = String::from(
        "## Table 9: partial coverage, 18 states, all runs pooled\n\nRMS end error, m: ours (paper)\n\n| SVs | N | E | U | HptoP | N/E p-p | horiz | within 1 sigma N/E/U | outages | horiz reduction vs 0 SV: ours (paper) | per-run reduction: median (min..max) |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let h = |p: &[f64; 4]| p[0].hypot(p[1]);
    let h0 = pooled18(results, Variant::Sv0).summary.rms_horizontal_m;
    for (v, p) in TABLE9_VARIANTS.iter().zip(PAPER_T9.iter()) {
        let row = pooled18(results, *v);
        let ours = 100.0 * (1.0 - row.summary.rms_horizontal_m / h0);
        let theirs = 100.0 * (1.0 - h(p) / h(&PAPER_T9[0]));
        let mut per_run = per_run_reduction_pct(results, *v);
        per_run.sort_by(f64::total_cmp);
        let spread = match (per_run.first(), per_run.last()) {
            (Some(lo), Some(hi)) => {
                format!("{:.0} % ({lo:.0}..{hi:.0})", gins_eval::stats::percentile_sorted(&per_run, 0.5))
            }
            _ => "-".to_string(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {ours:.0} % ({theirs:.0} %) | {spread} |",
            v.label(),
            outage_cells(&row, Some(*p))
        );
    }
    s.push_str(
        "\nNote: the pooled RMS is dominated by the few large outages of one run (Tables 7-8), which the double \
         differences do not cut (they are gated out when the filter's covariance does not cover the INS error), \
         so the per-run median is shown too; HptoP here is over all runs pooled (the paper's 0 SV HptoP is the \
         mean of its runs); the \
         double differences use the simulated constellation's 2 or 3 satellites of highest C/N0 tracked through \
         the outage, as the paper; the wheel is the simulated 10 Hz odometer with its scale factor estimated.\n\n",
    );
    s
}

/// Per run, the reduction of the 18-state horizontal RMS end error by a variant against 0 SV, %.
pub fn per_run_reduction_pct(results: &[DriveResult], v: Variant) -> Vec<f64> {
    let h = |r: &DriveResult, v| r.variant18(v).map(|x| x.summary(ErrorKind::EndError).rms_horizontal_m);
    results.iter().filter_map(|r| Some(100.0 * (1.0 - h(r, v)? / h(r, Variant::Sv0)?))).collect()
}

fn table10(results: &[DriveResult]) -> String {
    let mut s = String::from(
        "## Table 10: attitude, full GNSS, 18 states, std of the difference after the constant offset is removed\n\n\
         deg: ours against the simulation truth (paper against an HG1700); the simulated lateral (y) accelerometer bias / g, deg, beside it\n\n\
         | run | roll | pitch | heading | epochs | y accel bias / g |\n|---|---|---|---|---|---|\n",
    );
    let mut sq = [0.0; 3];
    let mut n = 0usize;
    for r in results {
        let p = paper(&PAPER_T10, r.label);
        let tilt_deg = (r.true_accel_bias_mps2[1] / STANDARD_GRAVITY_MPS2).to_degrees();
        match &r.attitude {
            Some(a) => {
                let cells: Vec<String> = (0..3)
                    .map(|i| format!("{:.3} ({})", a.std_rad[i].to_degrees(), fmt_opt(p.map(|p| p[i]), 3)))
                    .collect();
                let _ = writeln!(s, "| {} | {} | {} | {tilt_deg:+.2} |", r.label, cells.join(" | "), a.count);
                for i in 0..3 {
                    sq[i] += a.std_rad[i].powi(2) * a.count as f64;
                }
                n += a.count;
            }
            None => {
                let _ = writeln!(s, "| {} | - | - | - | 0 | {tilt_deg:+.2} |", r.label);
            }
        }
    }
    let p = paper(&PAPER_T10, "All");
    let cells: Vec<String> = (0..3)
        .map(|i| format!("{:.3} ({})", (sq[i] / n.max(1) as f64).sqrt().to_degrees(), fmt_opt(p.map(|p| p[i]), 3)))
        .collect();
    let _ = writeln!(s, "| All (pooled) | {} | {n} | |", cells.join(" | "));
    s.push_str(
        "\nNote: our reference is the exact truth, the paper's an HG1700/OEM4 solution good to 0.015/0.015/0.05 deg, \
         whose own errors are in its figures; the offset removed here is the navigator's residual mean error; All is \
         the RMS of the runs' stds weighted by epochs (the paper's All is their plain RMS); a lateral accelerometer \
         bias is absorbed as roll on straight roads and separated only in turns, so a large one (the LD runs turn \
         every 2 minutes) shows in the roll std.\n\n",
    );
    s
}

fn table11(results: &[DriveResult], cfg: &PaperConfig) -> String {
    let mut s = String::from(
        "## Table 11: time to steady state (heading within 2 deg of the GNSS track for 10 epochs), s from first motion\n\n\
         ours (paper); pull-in from a wrong initial heading (error given, sigma given) unless fast path\n\n\
         | run | initial heading error | 15 states from the start | 9 states first | 9 first, heading from GNSS velocity |\n|---|---|---|---|---|\n",
    );
    for (r, spec) in results.iter().zip(&cfg.drives) {
        let p = paper(&PAPER_T11, r.label);
        let cell = |x: Option<f64>, pi: Option<f64>| {
            let ours = x.map_or_else(|| format!("> {:.0}", r.moving_s), |v| format!("{v:.0}"));
            format!("{ours} ({})", fmt_opt(pi, 0))
        };
        let _ = writeln!(
            s,
            "| {} | {:+.0} deg | {} | {} | {} |",
            r.label,
            spec.heading_error_rad.to_degrees(),
            cell(r.ttss.all_states_s, p.map(|p| p[0])),
            cell(r.ttss.nine_first_s, p.map(|p| p[1])),
            fmt_opt(r.ttss.fast_path_s, 0),
        );
    }
    let p = paper(&PAPER_T11, "All").unwrap_or([f64::NAN; 2]);
    let _ = writeln!(
        s,
        "| All (mean) | | {} ({:.0}) | {} ({:.0}) | {} |",
        mean_ttss(results, |t| t.all_states_s).cell(),
        p[0],
        mean_ttss(results, |t| t.nine_first_s).cell(),
        p[1],
        mean_ttss(results, |t| t.fast_path_s).cell(),
    );
    let _ = writeln!(
        s,
        "\nNote: the paper starts from a random heading error of up to 180 deg; ours from the errors listed (the largest \
         of the scan below that our filter pulls in on (nearly) every drive), with a {:.0} deg sigma; a TTSS not reached \
         is bounded by our shorter drives (MD {:.0} s, LD {:.0} s); TTSS counts the first 10 agreeing epochs, as the \
         paper, even if the heading wanders off again afterwards; the fast path is 0 by construction (the heading \
         is the track at first motion).\n",
        cfg.heading_sigma_rad.to_degrees(),
        cfg.md_duration_s,
        cfg.ld_duration_s
    );
    s
}

/// What the filter pulls in: per initial heading error, how many drives reach steady state and their mean
/// TTSS, all states from the start against 9 states first.
fn table_pull_in(results: &[DriveResult], cfg: &PaperConfig) -> String {
    if cfg.pull_in_errors_rad.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "## Pull-in scan: initial heading error against time to steady state (15 states)\n\n\
         | heading error | all states: reached | all states: mean TTSS, s | 9 first: reached | 9 first: mean TTSS, s |\n|---|---|---|---|---|\n",
    );
    let n = results.len();
    for (k, e) in cfg.pull_in_errors_rad.iter().enumerate() {
        let col = |pick: fn(&PullIn) -> Option<f64>| {
            TtssMean::new(results.iter().filter_map(|r| r.pull_in.get(k).map(|p| (pick(p), r.moving_s))))
        };
        let (a, b) = (col(|p| p.all_states_s), col(|p| p.nine_first_s));
        let _ = writeln!(
            s,
            "| +-{:.0} deg | {}/{n} | {} | {}/{n} | {} |",
            e.to_degrees(),
            n - a.not_reached,
            fmt_opt(a.reached_mean_s.is_finite().then_some(a.reached_mean_s), 0),
            n - b.not_reached,
            fmt_opt(b.reached_mean_s.is_finite().then_some(b.reached_mean_s), 0),
        );
    }
    s.push_str(
        "\nNote: the sign alternates from drive to drive as in Table 11; the error-state filter linearises the \
         attitude error, so beyond a few tens of degrees the pull-in rests on the position updates' nonlinear \
         feedback; the paper pulls in from up to 180 deg (its filter's heading model is not described).\n\n",
    );
    s
}

/// The largest horizontal end error of a set of runs: (run, outage start after first motion s, metres).
fn worst_outage<'a>(
    per_run: impl Iterator<Item = (&'a DriveResult, &'a sweep::VariantResult)>,
) -> Option<(&'static str, f64, f64)> {
    per_run
        .flat_map(|(r, v)| {
            v.outages.iter().map(move |o| {
                (r.label, o.start_sow_s - r.first_motion_sow_s, o.end_error_neu_m[0].hypot(o.end_error_neu_m[1]))
            })
        })
        .max_by(|a, b| a.2.total_cmp(&b.2))
}

/// The report text of all tables.
pub fn report(results: &[DriveResult], cfg: &PaperConfig) -> String {
    let mut s = format!(
        "# The paper's Tables 7-11 on simulated drives\n\n{} drives (ins-sim SiIMU01 preset, RTK fixes 1 Hz, carrier \
         phase, wheel), MD {:.0} s, LD {:.0} s, seeds {:?}; 10-s outages every {:.0} s from T0 + {:.0} s \
         (docs/sweep-protocol.md); HptoP = max - min of the horizontal end-error magnitude, N/E p-p = the larger of the north and east \
         signed errors' max - min.\n\n",
        results.len(),
        cfg.md_duration_s,
        cfg.ld_duration_s,
        cfg.drives.iter().map(|d| d.seed).collect::<Vec<_>>(),
        cfg.sweep.step_s,
        cfg.sweep.warmup_s,
    );
    s.push_str(&table7(results));
    s.push_str(&table8(results));
    s.push_str(&table9(results));
    s.push_str(&table10(results));
    s.push_str(&table11(results, cfg));
    s.push_str(&table_pull_in(results, cfg));
    s
}

/// Run everything and return the report text.
pub fn main_job() -> Result<String, String> {
    main_job_with_progress(&())
}

/// [`main_job`], reporting progress.
pub fn main_job_with_progress(progress: &dyn Progress) -> Result<String, String> {
    let cfg = PaperConfig::default();
    let t = std::time::Instant::now();
    let results = run_with_progress(&cfg, progress)?;
    // The time goes to stderr: the report itself is deterministic.
    eprintln!("gins: the paper's tables computed in {:.1} s", t.elapsed().as_secs_f64());
    Ok(report(&results, &cfg))
}
