//! The outage sweep of `docs/sweep-protocol.md` in the repository: remove GNSS positions for `L` seconds,
//! record the error at the end, slide the outage across the data one step at a time, summarise.
//!
//! The continuous full-GNSS solution is computed once and checkpointed (a [`Session`] clone) at every
//! outage start; each outage then re-runs only its own window from its checkpoint, and outages run in
//! parallel on all cores (rayon). Checkpoints are kept for one batch of outages at a time, so memory does
//! not grow with the number of outages. The naive way, re-running from the start for each outage, is
//! [`sweep_naive`], kept for the benchmark and as a test oracle: both give identical results.
//!
//! Settings are checked ([`SweepConfig::validate`]) before anything runs: a step below
//! [`MIN_STEP_S`], an outage length outside (0, [`MAX_OUTAGE_S`]] or more than [`MAX_OUTAGES`] outages
//! are refused with the setting and its value, and a sweep that cannot have a single outage fails with the
//! reason ([`SweepError::NoOutages`]) instead of summarising nothing.
//!
//! ```
//! use gins_eval::sweep::{SweepConfig, SweepError};
//! let cfg = SweepConfig { step_s: 1e-10, ..SweepConfig::default() };
//! assert!(matches!(cfg.validate(), Err(SweepError::Setting { setting: "step_s", .. })));
//! assert!(SweepConfig::default().validate().is_ok());
//! ```

use std::collections::HashMap;
use std::sync::Arc;

use gnss_obs::SvId;
use gnss_obs::tdcp::{self, ObsEpoch};
use ins_core::{GpsTime, earth};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::stats::{ErrorKind, OutageResult, SweepSummary};
use gins_io::GnssFix;
use gins_nav::{NavError, Navigator};
use gins_nav::{Policy, Recording, ReferencePointKind, Session};

/// What stays available during an outage.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Variant {
    /// Nothing.
    Sv0,
    /// Double differences from the 2 satellites of highest C/N0 tracked through the outage.
    Sv2,
    /// ... from 3 satellites.
    Sv3,
    /// Wheel pickoff speed.
    Wp,
    /// 2 satellites and wheel speed.
    Sv2Wp,
    /// 3 satellites and wheel speed.
    Sv3Wp,
    /// Non-holonomic constraints alone.
    Nhc,
    /// Non-holonomic constraints and wheel speed.
    NhcWp,
}

impl Variant {
    /// All variants, in table order.
    pub const ALL: [Variant; 8] = [
        Variant::Sv0,
        Variant::Sv2,
        Variant::Sv3,
        Variant::Wp,
        Variant::Sv2Wp,
        Variant::Sv3Wp,
        Variant::Nhc,
        Variant::NhcWp,
    ];

    /// The table label.
    pub fn label(self) -> &'static str {
        match self {
            Variant::Sv0 => "0 SV",
            Variant::Sv2 => "2 SV",
            Variant::Sv3 => "3 SV",
            Variant::Wp => "WP",
            Variant::Sv2Wp => "2 SV + WP",
            Variant::Sv3Wp => "3 SV + WP",
            Variant::Nhc => "NHC",
            Variant::NhcWp => "NHC + WP",
        }
    }

    /// A file-name-safe name.
    pub fn slug(self) -> &'static str {
        match self {
            Variant::Sv0 => "0sv",
            Variant::Sv2 => "2sv",
            Variant::Sv3 => "3sv",
            Variant::Wp => "wp",
            Variant::Sv2Wp => "2sv_wp",
            Variant::Sv3Wp => "3sv_wp",
            Variant::Nhc => "nhc",
            Variant::NhcWp => "nhc_wp",
        }
    }

    /// Parse a label or slug ("0sv", "2 SV + WP", ...).
    pub fn parse(s: &str) -> Option<Variant> {
        let k: String = s.chars().filter(|c| !c.is_whitespace()).collect::<String>().to_ascii_lowercase();
        Variant::ALL.into_iter().find(|v| {
            v.slug().replace('_', "+") == k.replace('_', "+") || v.label().replace(' ', "").to_ascii_lowercase() == k
        })
    }

    /// Satellites for double differences.
    pub fn satellites(self) -> usize {
        match self {
            Variant::Sv2 | Variant::Sv2Wp => 2,
            Variant::Sv3 | Variant::Sv3Wp => 3,
            _ => 0,
        }
    }

    /// Whether wheel speed is used.
    pub fn wheel(self) -> bool {
        matches!(self, Variant::Wp | Variant::Sv2Wp | Variant::Sv3Wp | Variant::NhcWp)
    }

    /// Whether the non-holonomic constraint is used.
    pub fn nhc(self) -> bool {
        matches!(self, Variant::Nhc | Variant::NhcWp)
    }

    /// What the variant needs from a recording.
    pub fn available(self, rec: &Recording) -> bool {
        (self.satellites() == 0 || !rec.carrier.is_empty()) && (!self.wheel() || !rec.wheel.is_empty())
    }
}

/// Shortest step between outage starts, s: below it the outages of a recording number in the millions per
/// hour of data and each is 10 s of navigation.
pub const MIN_STEP_S: f64 = 1e-3;
/// Longest outage, s (an hour: beyond it a MEMS INS alone is kilometres off and the protocol says nothing).
pub const MAX_OUTAGE_S: f64 = 3600.0;
/// Longest warm-up and largest step, s (one GPS week).
pub const MAX_WARMUP_S: f64 = 604_800.0;
/// Most outages one sweep runs (per variant); more is refused with the count.
pub const MAX_OUTAGES: u64 = 1_000_000;
/// Outages whose checkpoints are held at once: bounds memory whatever the number of outages.
const BATCH: usize = 256;

/// Sweep settings (the protocol's defaults: L = 10 s, step 1 s, first outage at T0 + 120 s). Check them with
/// [`SweepConfig::validate`]; every sweep function does before it runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepConfig {
    /// Outage length `L`, s, in (0, [`MAX_OUTAGE_S`]].
    pub outage_s: f64,
    /// Step between outage starts, s, in [[`MIN_STEP_S`], [`MAX_WARMUP_S`]].
    pub step_s: f64,
    /// Delay of the first outage after T0, s, in [0, [`MAX_WARMUP_S`]].
    pub warmup_s: f64,
    /// The first outage start as a time, instead of T0 + `warmup_s` (it must not be before T0).
    pub first_outage: Option<GpsTime>,
    /// Only outages that start while the navigator is in its full state set are counted (others skipped).
    pub require_navigating: bool,
    /// What the drift is measured against.
    pub drift_reference: DriftReference,
}

/// The reference displacement over an outage that the drift is measured against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DriftReference {
    /// The protocol's: `p_ref(t_k + L) - p_ref(t_k)`.
    Position,
    /// The reference velocity integrated over the outage (composite Simpson / trapezoid at the reference
    /// rate). For references whose positions step at their own GNSS updates (NovAtel INSPVA in Kingston:
    /// 0.34 m RMS over 10 s even at rest) while their velocity is smooth. Beyond the protocol; reported as
    /// such.
    Velocity,
    /// The antenna displacement from time-differenced carrier phases of *all* tracked satellites (least
    /// squares per second, chained over the outage; gnss-obs `chained_displacement`), with the reference
    /// trajectory only as the linearisation point: centimetre-level where at least 5 satellites are
    /// tracked. Outages where the chain breaks are skipped and counted. Beyond the protocol.
    ///
    /// The drift is the error of the navigator's *displacement*: the antenna position at the outage end
    /// minus the start position as the navigator estimates it at the end
    /// ([`gins_nav::Navigator::drift_start_position_e_m`]), minus the carrier-phase displacement. A
    /// measurement of the position change (a double difference, a wheel speed) also corrects where the
    /// change started, through the filter's position-velocity correlation; this reference cannot see that
    /// correction (it has no absolute position), and the drift sigma the sweep compares with is that of the
    /// change. Measured from the start as it was, one double-difference epoch on the Kingston drive (1 s
    /// outages, 3 satellites) looks worse than none (0.127 against 0.054 m RMS, 34 % east within 1 sigma)
    /// while its displacement is better (0.045 m, 83 %) and its absolute error against INSPVA smaller.
    CarrierPhase,
}

impl Default for SweepConfig {
    fn default() -> Self {
        Self {
            outage_s: 10.0,
            step_s: 1.0,
            warmup_s: 120.0,
            first_outage: None,
            require_navigating: true,
            drift_reference: DriftReference::Position,
        }
    }
}

impl SweepConfig {
    /// Check the settings: each must be finite and in its range (see the fields).
    pub fn validate(&self) -> Result<(), SweepError> {
        let bad = |setting, value, reason| Err(SweepError::Setting { setting, value, reason });
        if !(self.outage_s.is_finite() && self.outage_s > 0.0 && self.outage_s <= MAX_OUTAGE_S) {
            return bad("outage_s", self.outage_s, "the outage length must be more than 0 s and at most 3600 s");
        }
        if !(self.step_s.is_finite() && self.step_s >= MIN_STEP_S && self.step_s <= MAX_WARMUP_S) {
            return bad("step_s", self.step_s, "the step must be at least 1 ms (0.001 s) and at most one week");
        }
        if !(self.warmup_s.is_finite() && self.warmup_s >= 0.0 && self.warmup_s <= MAX_WARMUP_S) {
            return bad("warmup_s", self.warmup_s, "the warm-up must be at least 0 s and at most one week");
        }
        Ok(())
    }
}

/// Why a sweep could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// A setting out of its range.
    #[error("sweep setting {setting} = {value}: {reason}")]
    Setting {
        /// The [`SweepConfig`] field.
        setting: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
    /// More outages than [`MAX_OUTAGES`].
    #[error(
        "{count} outages ({span_s:.0} s of data at a {step_s} s step) is more than the limit of {limit}: use a longer step"
    )]
    TooManyOutages {
        /// Outages the settings ask for.
        count: u64,
        /// The limit.
        limit: u64,
        /// Time from the first outage start to the last, s.
        span_s: f64,
        /// The step, s.
        step_s: f64,
    },
    /// Not a single outage can be run.
    #[error("no outage to run: {reason}")]
    NoOutages {
        /// Why (names the times and lengths involved).
        reason: String,
    },
    /// The navigator refused its configuration or failed in the continuous run.
    #[error("navigator: {0}")]
    Nav(#[from] NavError),
}

/// Why one outage was not counted, per cause.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SkipCounts {
    /// The navigator was not at the outage start, or not yet in its full state set.
    pub not_navigating: usize,
    /// No reference epoch within 20 ms of the outage start or end.
    pub no_reference: usize,
    /// Fewer satellites tracked through the whole outage than the variant uses.
    pub too_few_satellites: usize,
    /// The drift reference (reference velocity or carrier-phase displacement) could not be formed.
    pub no_drift_reference: usize,
    /// The navigator failed during the outage.
    pub navigator_error: usize,
}

impl SkipCounts {
    /// All skipped outages.
    pub fn total(&self) -> usize {
        self.not_navigating
            + self.no_reference
            + self.too_few_satellites
            + self.no_drift_reference
            + self.navigator_error
    }

    /// The non-zero causes in words ("12 with no reference at the start or end, 3 ...").
    pub fn describe(&self) -> String {
        let parts: Vec<String> = [
            (self.not_navigating, "with the navigator not yet navigating with its full state set at the start"),
            (self.no_reference, "with no reference epoch within 20 ms of the start or end"),
            (self.too_few_satellites, "with too few satellites tracked through the outage"),
            (self.no_drift_reference, "where the drift reference could not be formed"),
            (self.navigator_error, "where the navigator failed"),
        ]
        .into_iter()
        .filter(|(n, _)| *n > 0)
        .map(|(n, what)| format!("{n} {what}"))
        .collect();
        if parts.is_empty() { "none skipped".into() } else { parts.join(", ") }
    }

    fn count(&mut self, skip: &Skip) {
        match skip {
            Skip::NotNavigating => self.not_navigating += 1,
            Skip::NoReference => self.no_reference += 1,
            Skip::TooFewSatellites => self.too_few_satellites += 1,
            Skip::NoDriftReference => self.no_drift_reference += 1,
            Skip::Nav(_) => self.navigator_error += 1,
        }
    }
}

/// Why one outage was not counted.
#[derive(Debug)]
enum Skip {
    NotNavigating,
    NoReference,
    TooFewSatellites,
    NoDriftReference,
    Nav(NavError),
}

impl From<NavError> for Skip {
    fn from(e: NavError) -> Self {
        Skip::Nav(e)
    }
}

/// One variant's outcome.
#[derive(Clone, Debug)]
pub struct VariantResult {
    /// The variant.
    pub variant: Variant,
    /// The outage length, s.
    pub outage_s: f64,
    /// Per outage (in start order).
    pub outages: Vec<OutageResult>,
    /// Outages skipped (no reference at an end, navigator not ready, a run error): `skip_reasons.total()`.
    pub skipped: usize,
    /// The skipped outages by cause.
    pub skip_reasons: SkipCounts,
    /// The first navigator error of an outage, if any failed.
    pub first_error: Option<String>,
}

impl VariantResult {
    fn collect(variant: Variant, outage_s: f64, rows: impl IntoIterator<Item = Result<OutageResult, Skip>>) -> Self {
        let mut r = Self {
            variant,
            outage_s,
            outages: Vec::new(),
            skipped: 0,
            skip_reasons: SkipCounts::default(),
            first_error: None,
        };
        for row in rows {
            r.push(row);
        }
        r
    }

    fn push(&mut self, row: Result<OutageResult, Skip>) {
        match row {
            Ok(o) => self.outages.push(o),
            Err(skip) => {
                self.skip_reasons.count(&skip);
                self.skipped += 1;
                if let (Skip::Nav(e), None) = (&skip, &self.first_error) {
                    self.first_error = Some(e.to_string());
                }
            }
        }
    }

    /// The protocol's summary.
    pub fn summary(&self, kind: ErrorKind) -> SweepSummary {
        SweepSummary::from_outages(&self.outages, self.skipped, kind)
    }
}

/// Progress of a sweep: outage windows done (every variant run for them) out of all.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SweepProgress {
    /// Outage windows done.
    pub done: usize,
    /// All outage windows of the sweep.
    pub total: usize,
}

/// Where each outage starts, given T0 and the end of data (checked settings; an error if no outage fits or
/// more than [`MAX_OUTAGES`] would).
pub fn outage_starts(t0: GpsTime, end: GpsTime, cfg: &SweepConfig) -> Result<Vec<GpsTime>, SweepError> {
    cfg.validate()?;
    let first = match cfg.first_outage {
        Some(f) if f < t0 => {
            return Err(SweepError::NoOutages {
                reason: format!(
                    "the first outage start ({:.3} s of week) is before T0 ({:.3} s of week), the first epoch the navigator runs from",
                    f.sow_s(),
                    t0.sow_s()
                ),
            });
        }
        Some(f) => f,
        None => t0.add_seconds(cfg.warmup_s),
    };
    let step_ns = (cfg.step_s * 1e9).round() as i64;
    let last_start = end.add_seconds(-cfg.outage_s);
    if first > last_start {
        let why = match cfg.first_outage {
            Some(_) => format!("the first outage start given ({:.3} s of week)", first.sow_s()),
            None => format!("T0 ({:.3} s of week) plus the warm-up of {} s", t0.sow_s(), cfg.warmup_s),
        };
        return Err(SweepError::NoOutages {
            reason: format!(
                "the data end at {:.3} s of week, {:.1} s after T0: too short for {why} and one {} s outage",
                end.sow_s(),
                end.seconds_since(t0),
                cfg.outage_s
            ),
        });
    }
    let span_ns = (last_start.as_nanos() as i128 - first.as_nanos() as i128).max(0);
    let count = span_ns / step_ns as i128 + 1;
    if count > MAX_OUTAGES as i128 {
        return Err(SweepError::TooManyOutages {
            count: count as u64,
            limit: MAX_OUTAGES,
            span_s: span_ns as f64 * 1e-9,
            step_s: cfg.step_s,
        });
    }
    Ok((0..count as i64).map(|k| first.add_nanos(k * step_ns)).collect())
}

/// The navigator's position at the reference's point (antenna or IMU), ECEF m, at GNSS time (the time
/// offset estimate applied: [`Navigator::state_at_gnss_time`]).
fn nav_point(nav: &Navigator, kind: ReferencePointKind) -> Option<nalgebra::Vector3<f64>> {
    match kind {
        ReferencePointKind::Antenna => nav.antenna_position_e_m(),
        ReferencePointKind::Imu => nav.state_at_gnss_time().map(|s| s.pos_e_m),
    }
}

/// `p_nav - p_ref`, north/east/up at the reference, m.
fn error_neu(nav: &Navigator, rec: &Recording, t: GpsTime) -> Option<[f64; 3]> {
    let r = rec.reference_at(t)?;
    let p = nav_point(nav, rec.reference_point)?;
    let d = earth::ned_offset_m(&r.position, &p);
    Some([d.x, d.y, -d.z])
}

/// The carrier epochs in `[t_start, t_end]`, shared (no copy).
fn carrier_window(rec: &Recording, t_start: GpsTime, t_end: GpsTime) -> &[Arc<ObsEpoch>] {
    let i0 = rec.carrier.partition_point(|c| c.time < t_start);
    let i1 = rec.carrier.partition_point(|c| c.time <= t_end);
    &rec.carrier[i0..i1.max(i0)]
}

/// The satellites a partial-coverage outage uses: the `k` of highest C/N0 tracked without a slip over the
/// whole window `[t_start, t_end]`, best first (the selection of [`tdcp::select_satellites`], read from the
/// recording's shared epochs in place).
pub fn outage_satellites(rec: &Recording, t_start: GpsTime, t_end: GpsTime, k: usize, lock_tol_s: f64) -> Vec<SvId> {
    select_satellites_shared(carrier_window(rec, t_start, t_end), k, lock_tol_s)
}

/// [`tdcp::select_satellites`] over epochs held behind `Arc` (gnss-obs takes a slice of owned epochs, which
/// would mean a copy of every epoch of the window). Same rule: present at every epoch with the lock time
/// growing by the interval, ranked by mean C/N0, ties by the lower identifier; a test holds the two equal.
fn select_satellites_shared<E: AsRef<ObsEpoch>>(epochs: &[E], k: usize, lock_tolerance_s: f64) -> Vec<SvId> {
    let Some(first) = epochs.first().map(AsRef::as_ref) else { return Vec::new() };
    let mut cand: Vec<(SvId, f64)> = Vec::new();
    'sv: for o in &first.sats {
        let mut sum = o.cn0_dbhz;
        let mut prev = (first.time, o.lock_time_s);
        for e in epochs[1..].iter().map(AsRef::as_ref) {
            let Some(p) = e.sats.iter().find(|p| p.sv == o.sv) else { continue 'sv };
            if !p.cn0_dbhz.is_finite()
                || !tdcp::lock_continuous(prev.1, p.lock_time_s, e.time - prev.0, lock_tolerance_s)
            {
                continue 'sv;
            }
            sum += p.cn0_dbhz;
            prev = (e.time, p.lock_time_s);
        }
        if sum.is_finite() {
            cand.push((o.sv, sum / epochs.len() as f64));
        }
    }
    cand.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    cand.into_iter().take(k).map(|c| c.0).collect()
}

/// The reference's displacement over `[t0, t1]` from its velocity (NED at the start), by composite Simpson
/// over equally spaced reference epochs (trapezoid if their number is odd); `None` if an epoch is missing.
pub fn reference_displacement_ned(rec: &Recording, t0: GpsTime, t1: GpsTime) -> Option<nalgebra::Vector3<f64>> {
    let i0 = rec.reference.partition_point(|r| r.time < t0.add_seconds(-0.02));
    let i1 = rec.reference.partition_point(|r| r.time <= t1.add_seconds(0.02));
    let pts = rec.reference.get(i0..i1)?;
    if pts.len() < 2
        || pts[0].time.seconds_since(t0).abs() > 0.02
        || pts[pts.len() - 1].time.seconds_since(t1).abs() > 0.02
    {
        return None;
    }
    let n = pts.len() - 1;
    let h = t1.seconds_since(t0) / n as f64;
    for w in pts.windows(2) {
        if (w[1].time.seconds_since(w[0].time) - h).abs() > 0.02 {
            return None;
        }
    }
    let v = |i: usize| pts[i].vel_ned_mps;
    if n % 2 == 0 {
        let mut acc = v(0) + v(n);
        for i in 1..n {
            acc += v(i) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        Some(acc * (h / 3.0))
    } else {
        Some((1..=n).map(|i| (v(i - 1) + v(i)) * (0.5 * h)).sum())
    }
}

/// The antenna displacement over `[t0, t1]` from the carrier phases of all satellites, ECEF m (None if an
/// epoch or the reference is missing, or a second of the chain cannot be solved).
pub fn carrier_displacement_e(
    rec: &Recording,
    t0: GpsTime,
    t1: GpsTime,
    r_start_e_m: &nalgebra::Vector3<f64>,
    cfg: &tdcp::TdcpConfig,
) -> Option<nalgebra::Vector3<f64>> {
    let window = carrier_window(rec, t0, t1);
    if window.len() < 2 || window[0].time != t0 || window[window.len() - 1].time != t1 {
        return None;
    }
    let guesses: Option<Vec<_>> =
        window.iter().map(|e| rec.reference_at(e.time).map(|r| earth::geodetic_to_ecef(&r.position))).collect();
    let guesses = guesses?;
    // gnss-obs's chain takes owned epochs: this (non-default) drift reference copies the window once.
    let epochs: Vec<ObsEpoch> = window.iter().map(|e| (**e).clone()).collect();
    let mut c = cfg.clone();
    c.selected = None;
    gnss_obs::chained_displacement(&epochs, r_start_e_m, &guesses, &c).ok().map(|(d, _)| d)
}

/// Run one outage from its checkpoint (the session at `t_start`, all GNSS used up to and including it).
/// `satellites` are the window's best-first satellites (at least as many as the variant uses, or it is
/// skipped).
fn run_outage(
    checkpoint: &Session,
    rec: &Recording,
    fixes: &[GnssFix],
    variant: Variant,
    t_start: GpsTime,
    satellites: &[SvId],
    cfg: &SweepConfig,
) -> Result<OutageResult, Skip> {
    let t_end = t_start.add_seconds(cfg.outage_s);
    let e0 = error_neu(&checkpoint.nav, rec, t_start).ok_or(Skip::NoReference)?;
    let sats = variant.satellites();
    let carrier = match sats {
        0 => None,
        k if satellites.len() < k => return Err(Skip::TooFewSatellites),
        k => Some(Some(satellites[..k].to_vec())),
    };
    let mut s = checkpoint.clone();
    s.nav.start_drift_clone()?;
    let policy = Policy { positions: false, velocities: false, carrier, wheel: variant.wheel(), nhc: variant.nhc() };
    // The double-difference chain starts at the outage start: the carrier epoch at t_start opens it.
    if let Some(Some(sel)) = &policy.carrier {
        let i = rec.carrier.partition_point(|c| c.time < t_start);
        if let Some(c) = rec.carrier.get(i).filter(|c| c.time == t_start) {
            s.nav.carrier_epoch(c.clone(), Some(sel))?;
        }
    }
    s.run_until(rec, t_end, &policy, fixes, &mut |_, _| {})?;
    let _ = s.nav.end_carrier();
    let e = error_neu(&s.nav, rec, t_end).ok_or(Skip::NoReference)?;
    let sig = s.nav.position_sigma_ned_m().unwrap_or_default();
    let dsig = s.nav.drift_sigma_ned_m().unwrap_or_default();
    let drift = match cfg.drift_reference {
        DriftReference::Position => [e[0] - e0[0], e[1] - e0[1], e[2] - e0[2]],
        DriftReference::CarrierPhase => {
            let (Some(p0), Some(p0_now), Some(p1), Some(r0)) = (
                checkpoint.nav.antenna_position_e_m(),
                s.nav.drift_start_position_e_m(),
                s.nav.antenna_position_e_m(),
                rec.reference_at(t_start),
            ) else {
                return Err(Skip::NoDriftReference);
            };
            let disp = carrier_displacement_e(rec, t_start, t_end, &p0, &checkpoint.nav.config().dd)
                .ok_or(Skip::NoDriftReference)?;
            let c_en = earth::c_ne(r0.position.lat_rad, r0.position.lon_rad).transpose();
            // The displacement is all this reference sees, so the drift is the error of the navigator's
            // displacement, from the start as the navigator now estimates it (see the variant's docs).
            let d = c_en * (p1 - p0_now - disp);
            [d.x, d.y, -d.z]
        }
        DriftReference::Velocity => {
            let kind = rec.reference_point;
            let (Some(p0), Some(p1), Some(r0), Some(disp)) = (
                nav_point(&checkpoint.nav, kind),
                nav_point(&s.nav, kind),
                rec.reference_at(t_start),
                reference_displacement_ned(rec, t_start, t_end),
            ) else {
                return Err(Skip::NoDriftReference);
            };
            let c_en = earth::c_ne(r0.position.lat_rad, r0.position.lon_rad).transpose();
            let d = c_en * (p1 - p0) - disp;
            [d.x, d.y, -d.z]
        }
    };
    Ok(OutageResult {
        start_sow_s: t_start.sow_s(),
        end_error_neu_m: e,
        drift_neu_m: drift,
        sigma_neu_m: [sig.x, sig.y, sig.z],
        drift_sigma_neu_m: [dsig.x, dsig.y, dsig.z],
    })
}

/// Continue a continuous run through `starts`, taking a checkpoint at each (`None` where the navigator is
/// not ready then).
fn advance_checkpoints(
    s: &mut Session,
    rec: &Recording,
    fixes: &[GnssFix],
    starts: &[GpsTime],
    policy: &Policy,
    cfg: &SweepConfig,
) -> Result<Vec<Option<Session>>, NavError> {
    let mut out = Vec::with_capacity(starts.len());
    for &t in starts {
        s.run_until(rec, t, policy, fixes, &mut |_, _| {})?;
        let ready = s.nav.state().is_some_and(|st| st.time == t)
            && (!cfg.require_navigating || s.nav.status() == gins_nav::Status::Navigating);
        out.push(ready.then(|| s.clone()));
    }
    Ok(out)
}

/// The continuous full-GNSS run with a checkpoint at each outage start (`None` where the navigator is
/// not ready then). All checkpoints are held at once; the sweep itself takes them a batch at a time.
pub fn checkpoints(
    rec: &Recording,
    nav: Navigator,
    fixes: &[GnssFix],
    starts: &[GpsTime],
    base_policy: &Policy,
    cfg: &SweepConfig,
) -> Result<Vec<Option<Session>>, NavError> {
    advance_checkpoints(&mut Session::new(nav), rec, fixes, starts, base_policy, cfg)
}

/// The checks every sweep makes before running: settings, a reference, IMU data, the outage starts.
fn plan(rec: &Recording, t0: GpsTime, cfg: &SweepConfig) -> Result<Vec<GpsTime>, SweepError> {
    cfg.validate()?;
    if rec.reference.is_empty() {
        return Err(SweepError::NoOutages {
            reason: format!("`{}` has no reference trajectory to measure the outage errors against", rec.name),
        });
    }
    let end = rec
        .imu
        .last()
        .map(|s| s.t_end)
        .ok_or_else(|| SweepError::NoOutages { reason: format!("`{}` has no IMU samples", rec.name) })?;
    outage_starts(t0, end, cfg)
}

/// The sweep over all requested variants, checkpointed and parallel, with GNSS positions and velocities in
/// the continuous run ([`sweep_with_policy`] chooses).
pub fn sweep(
    rec: &Recording,
    nav: Navigator,
    t0: GpsTime,
    variants: &[Variant],
    cfg: &SweepConfig,
) -> Result<Vec<VariantResult>, SweepError> {
    sweep_with_policy(rec, nav, t0, variants, cfg, &Policy::gnss_only())
}

/// The sweep over all requested variants, checkpointed and parallel. `base` is the continuous run's
/// policy (GNSS positions and velocities, and NHC if the run uses it; carrier phase and wheel speed are the
/// variants' business and are taken out of it).
pub fn sweep_with_policy(
    rec: &Recording,
    nav: Navigator,
    t0: GpsTime,
    variants: &[Variant],
    cfg: &SweepConfig,
    base: &Policy,
) -> Result<Vec<VariantResult>, SweepError> {
    sweep_with_progress(rec, nav, t0, variants, cfg, base, &mut |_| {})
}

/// [`sweep_with_policy`] that reports its progress after each batch of outages (from the calling thread).
pub fn sweep_with_progress(
    rec: &Recording,
    nav: Navigator,
    t0: GpsTime,
    variants: &[Variant],
    cfg: &SweepConfig,
    base: &Policy,
    on_progress: &mut dyn FnMut(SweepProgress),
) -> Result<Vec<VariantResult>, SweepError> {
    let starts = plan(rec, t0, cfg)?;
    let fixes = rec.fixes_at_whole_seconds();
    let base = Policy { positions: true, carrier: None, wheel: false, ..base.clone() };
    let lock_tol_s = nav.config().dd.lock_tolerance_s;
    let mut main = Session::new(nav.clone());
    // Wheel variants start from a continuous run that used the wheel too, so that the odometer scale factor
    // is estimated before the outage (a 0.4 % scale error is 6 cm/s at 15 m/s).
    let wheel_policy = Policy { wheel: true, ..base.clone() };
    let mut wheel = if variants.iter().any(|v| v.wheel()) && !rec.wheel.is_empty() {
        let mut c = nav.config().clone();
        c.odometer_scale.get_or_insert(ins_kf::ErrorModel::random_walk(0.01, 1e-9));
        Some(Session::new(Navigator::new(c)?))
    } else {
        None
    };
    // The satellites of each window are ranked once, for the variant that uses the most.
    let max_sats = if rec.carrier.is_empty() { 0 } else { variants.iter().map(|v| v.satellites()).max().unwrap_or(0) };
    let mut results: Vec<VariantResult> =
        variants.iter().map(|&v| VariantResult::collect(v, cfg.outage_s, [])).collect();
    // The checkpoints of one batch, from the continuous run(s) carried on from the previous batch.
    type Batch = (Vec<Option<Session>>, Option<Vec<Option<Session>>>);
    let mut checkpoint = |chunk: &[GpsTime]| -> Result<Batch, NavError> {
        let cps = advance_checkpoints(&mut main, rec, &fixes, chunk, &base, cfg)?;
        let wheel_cps = match &mut wheel {
            Some(w) => Some(advance_checkpoints(w, rec, &fixes, chunk, &wheel_policy, cfg)?),
            None => None,
        };
        Ok((cps, wheel_cps))
    };
    let chunks: Vec<&[GpsTime]> = starts.chunks(BATCH).collect();
    let mut done = 0;
    on_progress(SweepProgress { done, total: starts.len() });
    let mut next = chunks.first().map(|c| checkpoint(c));
    for (b, chunk) in chunks.iter().enumerate() {
        let (cps, wheel_cps) = next.take().transpose()?.unwrap_or_default();
        let n = chunk.len();
        // The outages of this batch run in parallel while the continuous run goes on to the next batch's
        // checkpoints (the one sequential part of the sweep, about a tenth of its work, is hidden).
        let (rows, following) = rayon::join(
            || {
                let sats: Vec<Vec<SvId>> = if max_sats > 0 {
                    chunk
                        .par_iter()
                        .map(|&t| outage_satellites(rec, t, t.add_seconds(cfg.outage_s), max_sats, lock_tol_s))
                        .collect()
                } else {
                    vec![Vec::new(); n]
                };
                (0..variants.len() * n)
                    .into_par_iter()
                    .map(|i| {
                        let (v, j) = (variants[i / n], i % n);
                        let cp = match (&wheel_cps, v.wheel()) {
                            (Some(w), true) => &w[j],
                            _ => &cps[j],
                        };
                        let cp = cp.as_ref().ok_or(Skip::NotNavigating)?;
                        run_outage(cp, rec, &fixes, v, chunk[j], &sats[j], cfg)
                    })
                    .collect::<Vec<Result<OutageResult, Skip>>>()
            },
            || chunks.get(b + 1).map(|c| checkpoint(c)),
        );
        next = following;
        for (i, row) in rows.into_iter().enumerate() {
            results[i / n].push(row);
        }
        done += n;
        on_progress(SweepProgress { done, total: starts.len() });
    }
    Ok(results)
}

/// The naive sweep: for each outage, run the navigator from the start of the data. Same results as
/// [`sweep`], for the benchmark and as its oracle.
pub fn sweep_naive(
    rec: &Recording,
    nav: Navigator,
    t0: GpsTime,
    variant: Variant,
    cfg: &SweepConfig,
    base: &Policy,
) -> Result<VariantResult, SweepError> {
    let starts = plan(rec, t0, cfg)?;
    let fixes = rec.fixes_at_whole_seconds();
    let base = Policy { positions: true, carrier: None, wheel: false, ..base.clone() };
    let lock_tol_s = nav.config().dd.lock_tolerance_s;
    let mut rows = Vec::with_capacity(starts.len());
    for &t in &starts {
        let mut s = Session::new(nav.clone());
        s.run_until(rec, t, &base, &fixes, &mut |_, _| {})?;
        let ready = s.nav.state().is_some_and(|st| st.time == t)
            && (!cfg.require_navigating || s.nav.status() == gins_nav::Status::Navigating);
        rows.push(if ready {
            let sats = outage_satellites(rec, t, t.add_seconds(cfg.outage_s), variant.satellites(), lock_tol_s);
            run_outage(&s, rec, &fixes, variant, t, &sats, cfg)
        } else {
            Err(Skip::NotNavigating)
        });
    }
    Ok(VariantResult::collect(variant, cfg.outage_s, rows))
}

/// Per-outage CSV rows (the protocol's columns).
pub fn outages_csv(r: &VariantResult) -> String {
    let mut s = String::from(
        "t_k_sow_s,eN_m,eE_m,eU_m,dN_m,dE_m,dU_m,sigmaN_m,sigmaE_m,sigmaU_m,drift_sigmaN_m,drift_sigmaE_m,drift_sigmaU_m\n",
    );
    for o in &r.outages {
        let e = o.end_error_neu_m;
        let d = o.drift_neu_m;
        let g = o.sigma_neu_m;
        let h = o.drift_sigma_neu_m;
        s.push_str(&format!(
            "{:.3},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}\n",
            o.start_sow_s, e[0], e[1], e[2], d[0], d[1], d[2], g[0], g[1], g[2], h[0], h[1], h[2]
        ));
    }
    s
}

/// The summary table (markdown) of several variants; a row without outages has dashes for figures.
pub fn summary_markdown(title: &str, results: &[(String, VariantResult)], kind: ErrorKind) -> String {
    let what = match kind {
        ErrorKind::EndError => "end error",
        ErrorKind::Drift => "drift over the outage",
    };
    let mut s = format!(
        "### {title}\n\n{what}, m | within 1 sigma N/E/U\n\n| run | N | E | U | horiz RMS | p95 | max | n | skipped | within 1 sigma N/E/U |\n|---|---|---|---|---|---|---|---|---|---|\n"
    );
    let m3 = |x: f64| if x.is_finite() { format!("{x:.3}") } else { "-".into() };
    let pct = |x: f64| if x.is_finite() { format!("{:.0}", 100.0 * x) } else { "-".into() };
    for (name, r) in results {
        let m = r.summary(kind);
        s.push_str(&format!(
            "| {name} | {} | {} | {} | {} | {} | {} | {} | {} | {} / {} / {} % |\n",
            m3(m.rms_neu_m[0]),
            m3(m.rms_neu_m[1]),
            m3(m.rms_neu_m[2]),
            m3(m.rms_horizontal_m),
            m3(m.p95_horizontal_m),
            m3(m.max_horizontal_m),
            m.count,
            m.skipped,
            pct(m.within_sigma[0]),
            pct(m.within_sigma[1]),
            pct(m.within_sigma[2])
        ));
    }
    s
}

/// One row of `summary.json`: a summary with `None` (JSON `null`) for every figure a sweep without
/// outages does not have. Lengths in metres, shares between 0 and 1.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SummaryRecord {
    /// The run's name (data set, state set, variant).
    pub run: String,
    /// The variant's label ("2 SV + WP").
    pub variant: &'static str,
    /// `"end error"` or `"drift"`.
    pub error: &'static str,
    /// Outage length, s.
    pub outage_s: f64,
    /// Outages used.
    pub count: usize,
    /// Outages skipped.
    pub skipped: usize,
    /// The skipped outages by cause.
    pub skip_reasons: SkipCounts,
    /// RMS north, m.
    pub rms_n_m: Option<f64>,
    /// RMS east, m.
    pub rms_e_m: Option<f64>,
    /// RMS up, m.
    pub rms_u_m: Option<f64>,
    /// RMS horizontal, m.
    pub rms_h_m: Option<f64>,
    /// 95th percentile of the horizontal error, m.
    pub p95_h_m: Option<f64>,
    /// Largest horizontal error, m.
    pub max_h_m: Option<f64>,
    /// Share of outages within the navigator's 1 sigma, north/east/up.
    pub within_sigma: Option<[f64; 3]>,
}

impl SummaryRecord {
    /// The record of one variant's result.
    pub fn new(run: &str, r: &VariantResult, kind: ErrorKind) -> Self {
        let m = r.summary(kind);
        let f = |x: f64| x.is_finite().then_some(x);
        Self {
            run: run.to_string(),
            variant: r.variant.label(),
            error: match kind {
                ErrorKind::EndError => "end error",
                ErrorKind::Drift => "drift",
            },
            outage_s: r.outage_s,
            count: m.count,
            skipped: m.skipped,
            skip_reasons: r.skip_reasons,
            rms_n_m: f(m.rms_neu_m[0]),
            rms_e_m: f(m.rms_neu_m[1]),
            rms_u_m: f(m.rms_neu_m[2]),
            rms_h_m: f(m.rms_horizontal_m),
            p95_h_m: f(m.p95_horizontal_m),
            max_h_m: f(m.max_horizontal_m),
            within_sigma: m.within_sigma.iter().all(|x| x.is_finite()).then_some(m.within_sigma),
        }
    }
}

/// The summary as a JSON array of [`SummaryRecord`]s (pretty-printed, `null` where there is no figure).
pub fn summary_json(results: &[(String, VariantResult)], kind: ErrorKind) -> String {
    let rows: Vec<SummaryRecord> = results.iter().map(|(name, r)| SummaryRecord::new(name, r, kind)).collect();
    // Serialising plain structs of numbers and strings cannot fail; NaN never reaches it (Option above).
    let mut s = serde_json::to_string_pretty(&rows).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"));
    s.push('\n');
    s
}

/// SVG plots of one variant: end error (or drift) per outage over time with the matching +-1 sigma, one
/// per axis.
pub fn plots(title: &str, r: &VariantResult, kind: ErrorKind) -> HashMap<&'static str, String> {
    let mut out = HashMap::new();
    for (i, axis) in ["north", "east", "up"].into_iter().enumerate() {
        let pts =
            |f: &dyn Fn(&OutageResult) -> f64| r.outages.iter().map(|o| (o.start_sow_s, f(o))).collect::<Vec<_>>();
        let (what, e, sig) = match kind {
            ErrorKind::EndError => ("error at outage end", pts(&|o| o.end_error_neu_m[i]), pts(&|o| o.sigma_neu_m[i])),
            ErrorKind::Drift => ("drift over the outage", pts(&|o| o.drift_neu_m[i]), pts(&|o| o.drift_sigma_neu_m[i])),
        };
        let minus: Vec<(f64, f64)> = sig.iter().map(|&(t, s)| (t, -s)).collect();
        let s = crate::plot::line_plot(
            &format!("{title}: {axis} position error, {} for {} s", r.variant.label(), r.outage_s),
            "outage start, GPS seconds of week",
            "m",
            &[
                crate::plot::Series { label: what, colour: "#222", points: e },
                crate::plot::Series { label: "+1 sigma", colour: "#d22", points: sig },
                crate::plot::Series { label: "-1 sigma", colour: "#d22", points: minus },
            ],
        );
        out.insert(axis, s);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use gnss_obs::tdcp::SatObs;
    use nalgebra::Vector3;
    use proptest::prelude::*;

    fn t(s: f64) -> GpsTime {
        GpsTime::from_week_sow(2200, s).unwrap()
    }

    #[test]
    fn settings_out_of_range_are_refused_by_name() {
        let d = SweepConfig::default();
        for (cfg, name) in [
            (SweepConfig { step_s: 1e-10, ..d }, "step_s"),
            (SweepConfig { step_s: 0.0, ..d }, "step_s"),
            (SweepConfig { step_s: f64::NAN, ..d }, "step_s"),
            (SweepConfig { step_s: -1.0, ..d }, "step_s"),
            (SweepConfig { outage_s: 0.0, ..d }, "outage_s"),
            (SweepConfig { outage_s: 3600.5, ..d }, "outage_s"),
            (SweepConfig { outage_s: f64::INFINITY, ..d }, "outage_s"),
            (SweepConfig { warmup_s: -1.0, ..d }, "warmup_s"),
            (SweepConfig { warmup_s: 1e12, ..d }, "warmup_s"),
        ] {
            match cfg.validate() {
                Err(SweepError::Setting { setting, .. }) => assert_eq!(setting, name, "{cfg:?}"),
                other => panic!("{cfg:?}: {other:?}"),
            }
        }
        // The edges themselves are allowed.
        assert!(SweepConfig { step_s: MIN_STEP_S, outage_s: MAX_OUTAGE_S, warmup_s: 0.0, ..d }.validate().is_ok());
    }

    #[test]
    fn outage_starts_follow_the_protocol() {
        // 120 s warm-up, 10 s outages, 1 s step over 200 s of data: starts at 120 ... 190 s (190 + 10 = end).
        let starts = outage_starts(t(1000.0), t(1200.0), &SweepConfig::default()).unwrap();
        assert_eq!(starts.len(), 71);
        assert_eq!(starts[0], t(1120.0));
        assert_eq!(*starts.last().unwrap(), t(1190.0));
        // A given first start replaces T0 + warm-up.
        let c = SweepConfig { first_outage: Some(t(1150.0)), step_s: 20.0, ..SweepConfig::default() };
        assert_eq!(outage_starts(t(1000.0), t(1200.0), &c).unwrap(), vec![t(1150.0), t(1170.0), t(1190.0)]);
    }

    #[test]
    fn no_outage_and_too_many_outages_are_errors_with_the_reason() {
        let d = SweepConfig::default();
        // 100 s of data cannot hold a 120 s warm-up and a 10 s outage.
        let e = outage_starts(t(1000.0), t(1100.0), &d).unwrap_err();
        assert!(matches!(e, SweepError::NoOutages { .. }) && e.to_string().contains("warm-up"), "{e}");
        let e = outage_starts(t(1000.0), t(1300.0), &SweepConfig { first_outage: Some(t(999.0)), ..d }).unwrap_err();
        assert!(e.to_string().contains("before T0"), "{e}");
        // A 1 ms step over 2 h of data: starts from 120 s to 7310 s, 7.19 million outages, refused with the count.
        let e = outage_starts(t(0.0), t(7320.0), &SweepConfig { step_s: 1e-3, ..d }).unwrap_err();
        match e {
            SweepError::TooManyOutages { count, limit, .. } => assert_eq!((count, limit), (7_190_001, MAX_OUTAGES)),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn empty_result_writes_null_not_zero() {
        let empty = VariantResult::collect(Variant::Sv2, 10.0, [Err(Skip::TooFewSatellites), Err(Skip::NoReference)]);
        let json = summary_json(&[("x \"quoted\"".into(), empty)], ErrorKind::EndError);
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        let row = &v[0];
        assert_eq!(row["run"], "x \"quoted\"");
        assert_eq!(row["count"], 0);
        assert_eq!(row["skipped"], 2);
        assert_eq!(row["skip_reasons"]["too_few_satellites"], 1);
        for k in ["rms_n_m", "rms_e_m", "rms_u_m", "rms_h_m", "p95_h_m", "max_h_m", "within_sigma"] {
            assert!(row[k].is_null(), "{k}: {}", row[k]);
        }
    }

    fn epoch(time: GpsTime, sats: &[(u16, f64, f64)]) -> ObsEpoch {
        ObsEpoch {
            time,
            sats: sats
                .iter()
                .map(|&(sv, cn0_dbhz, lock_time_s)| SatObs {
                    sv: SvId::gps(sv as u8).unwrap(),
                    phase_cycles: 0.0,
                    phase_sigma_cycles: 0.01,
                    wavelength_m: 0.19,
                    cn0_dbhz,
                    lock_time_s,
                    sat_pos_e_m: Vector3::new(2.0e7, 0.0, 0.0),
                    sat_vel_e_mps: Vector3::zeros(),
                    sat_clock_s: 0.0,
                })
                .collect(),
        }
    }

    proptest! {
        /// The in-place selection over shared epochs is the gnss-obs selection over copies.
        #[test]
        fn shared_selection_equals_gnss_obs(
            raw in prop::collection::vec(
                prop::collection::vec((1u16..8, 20.0f64..50.0, prop_oneof![Just(-1.0f64), 0.0f64..100.0]), 0..7),
                0..8,
            ),
            k in 0usize..5,
        ) {
            // Lock times: a running count per satellite, reset where the draw says -1.
            let mut lock = [0.0f64; 8];
            let epochs: Vec<ObsEpoch> = raw
                .iter()
                .enumerate()
                .map(|(i, sats)| {
                    let mut seen = Vec::new();
                    let s: Vec<(u16, f64, f64)> = sats
                        .iter()
                        .filter(|(sv, _, _)| { let new = !seen.contains(sv); seen.push(*sv); new })
                        .map(|&(sv, cn0, reset)| {
                            lock[sv as usize] = if reset < 0.0 { 0.0 } else { lock[sv as usize] + 1.0 };
                            (sv, cn0, lock[sv as usize])
                        })
                        .collect();
                    epoch(t(100.0 + i as f64), &s)
                })
                .collect();
            let shared: Vec<Arc<ObsEpoch>> = epochs.iter().cloned().map(Arc::new).collect();
            prop_assert_eq!(select_satellites_shared(&shared, k, 0.1), tdcp::select_satellites(&epochs, k, 0.1));
        }
    }
}
