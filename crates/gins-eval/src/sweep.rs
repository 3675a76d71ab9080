//! The outage sweep of `../shared/bench/SWEEP-PROTOCOL.md`: remove GNSS positions for `L` seconds, record
//! the error at the end, slide the outage across the data one step at a time, summarise.
//!
//! The continuous full-GNSS solution is computed once and checkpointed (a [`Session`] clone) at every
//! outage start; each outage then re-runs only its own window from its checkpoint, and outages run in
//! parallel on all cores (rayon). The naive way, re-running from the start for each outage, is
//! [`sweep_naive`], kept for the benchmark and as a test oracle: both give identical results.

use std::collections::HashMap;

use gnss_obs::tdcp::{self, ObsEpoch};
use ins_core::{GpsTime, earth};
use rayon::prelude::*;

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

/// Sweep settings (the protocol's defaults: L = 10 s, step 1 s, first outage at T0 + 120 s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepConfig {
    /// Outage length, s.
    pub outage_s: f64,
    /// Step between outage starts, s.
    pub step_s: f64,
    /// Delay of the first outage after T0, s.
    pub warmup_s: f64,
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
    CarrierPhase,
}

impl Default for SweepConfig {
    fn default() -> Self {
        Self {
            outage_s: 10.0,
            step_s: 1.0,
            warmup_s: 120.0,
            require_navigating: true,
            drift_reference: DriftReference::Position,
        }
    }
}

/// One variant's outcome.
#[derive(Clone, Debug)]
pub struct VariantResult {
    /// The variant.
    pub variant: Variant,
    /// Per outage (in start order).
    pub outages: Vec<OutageResult>,
    /// Outages skipped (no reference at an end, navigator not ready, a run error).
    pub skipped: usize,
}

impl VariantResult {
    /// The protocol's summary.
    pub fn summary(&self, kind: ErrorKind) -> SweepSummary {
        SweepSummary::from_outages(&self.outages, self.skipped, kind)
    }
}

/// Where each outage starts, given T0 and the end of data.
pub fn outage_starts(t0: GpsTime, end: GpsTime, cfg: &SweepConfig) -> Vec<GpsTime> {
    let mut v = Vec::new();
    let mut k = 0i64;
    let step_ns = (cfg.step_s * 1e9).round() as i64;
    let first = t0.add_seconds(cfg.warmup_s);
    loop {
        let t = first.add_nanos(k * step_ns);
        if t.add_seconds(cfg.outage_s) > end {
            break;
        }
        v.push(t);
        k += 1;
    }
    v
}

/// The navigator's position at the reference's point (antenna or IMU), ECEF m.
fn nav_point(nav: &Navigator, kind: ReferencePointKind) -> Option<nalgebra::Vector3<f64>> {
    match kind {
        ReferencePointKind::Antenna => nav.antenna_position_e_m(),
        ReferencePointKind::Imu => nav.state().map(|s| s.pos_e_m),
    }
}

/// `p_nav - p_ref`, north/east/up at the reference, m.
fn error_neu(nav: &Navigator, rec: &Recording, t: GpsTime) -> Option<[f64; 3]> {
    let r = rec.reference_at(t)?;
    let p = nav_point(nav, rec.reference_point)?;
    let d = earth::ned_offset_m(&r.position, &p);
    Some([d.x, d.y, -d.z])
}

/// The satellites a partial-coverage outage uses: the `k` of highest C/N0 tracked without a slip over the
/// whole window `[t_start, t_end]`.
pub fn outage_satellites(
    rec: &Recording,
    t_start: GpsTime,
    t_end: GpsTime,
    k: usize,
    lock_tol_s: f64,
) -> Vec<gnss_obs::SvId> {
    let i0 = rec.carrier.partition_point(|c| c.time < t_start);
    let i1 = rec.carrier.partition_point(|c| c.time <= t_end);
    let epochs: Vec<ObsEpoch> = rec.carrier[i0..i1].iter().map(|e| (**e).clone()).collect();
    tdcp::select_satellites(&epochs, k, lock_tol_s)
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
    let i0 = rec.carrier.partition_point(|c| c.time < t0);
    let i1 = rec.carrier.partition_point(|c| c.time <= t1);
    let epochs: Vec<ObsEpoch> = rec.carrier.get(i0..i1)?.iter().map(|e| (**e).clone()).collect();
    if epochs.len() < 2 || epochs[0].time != t0 || epochs[epochs.len() - 1].time != t1 {
        return None;
    }
    let guesses: Option<Vec<_>> =
        epochs.iter().map(|e| rec.reference_at(e.time).map(|r| earth::geodetic_to_ecef(&r.position))).collect();
    let mut c = cfg.clone();
    c.selected = None;
    gnss_obs::chained_displacement(&epochs, r_start_e_m, &guesses?, &c).ok().map(|(d, _)| d)
}

/// Run one outage from its checkpoint (the session at `t_start`, all GNSS used up to and including it).
fn run_outage(
    checkpoint: &Session,
    rec: &Recording,
    fixes: &[GnssFix],
    variant: Variant,
    t_start: GpsTime,
    cfg: &SweepConfig,
) -> Result<Option<OutageResult>, NavError> {
    let t_end = t_start.add_seconds(cfg.outage_s);
    let Some(e0) = error_neu(&checkpoint.nav, rec, t_start) else { return Ok(None) };
    let mut s = checkpoint.clone();
    s.nav.start_drift_clone()?;
    let sats = variant.satellites();
    let carrier = if sats > 0 {
        let sel = outage_satellites(rec, t_start, t_end, sats, checkpoint.nav.config().dd.lock_tolerance_s);
        if sel.len() < sats {
            return Ok(None);
        }
        Some(Some(sel))
    } else {
        None
    };
    let policy = Policy { positions: false, velocities: false, carrier, wheel: variant.wheel(), nhc: variant.nhc() };
    // The double-difference chain starts at the outage start: the carrier epoch at t_start opens it.
    if let Some(Some(sel)) = &policy.carrier {
        if let Some(c) = rec.carrier.iter().find(|c| c.time == t_start) {
            s.nav.carrier_epoch(c.clone(), Some(sel))?;
        }
    }
    s.run_until(rec, t_end, &policy, fixes, &mut |_, _| {})?;
    let _ = s.nav.end_carrier();
    let Some(e) = error_neu(&s.nav, rec, t_end) else { return Ok(None) };
    let sig = s.nav.position_sigma_ned_m().unwrap_or_default();
    let dsig = s.nav.drift_sigma_ned_m().unwrap_or_default();
    let drift = match cfg.drift_reference {
        DriftReference::Position => [e[0] - e0[0], e[1] - e0[1], e[2] - e0[2]],
        DriftReference::CarrierPhase => {
            let (Some(p0), Some(p1), Some(r0)) =
                (checkpoint.nav.antenna_position_e_m(), s.nav.antenna_position_e_m(), rec.reference_at(t_start))
            else {
                return Ok(None);
            };
            let Some(disp) = carrier_displacement_e(rec, t_start, t_end, &p0, &checkpoint.nav.config().dd) else {
                return Ok(None);
            };
            let c_en = earth::c_ne(r0.position.lat_rad, r0.position.lon_rad).transpose();
            let d = c_en * (p1 - p0 - disp);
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
                return Ok(None);
            };
            let c_en = earth::c_ne(r0.position.lat_rad, r0.position.lon_rad).transpose();
            let d = c_en * (p1 - p0) - disp;
            [d.x, d.y, -d.z]
        }
    };
    Ok(Some(OutageResult {
        start_sow_s: t_start.sow_s(),
        end_error_neu_m: e,
        drift_neu_m: drift,
        sigma_neu_m: [sig.x, sig.y, sig.z],
        drift_sigma_neu_m: [dsig.x, dsig.y, dsig.z],
    }))
}

/// The continuous full-GNSS run with a checkpoint at each outage start (`None` where the navigator is
/// not ready then).
pub fn checkpoints(
    rec: &Recording,
    nav: Navigator,
    fixes: &[GnssFix],
    starts: &[GpsTime],
    base_policy: &Policy,
    cfg: &SweepConfig,
) -> Result<Vec<Option<Session>>, NavError> {
    let mut s = Session::new(nav);
    let mut out = Vec::with_capacity(starts.len());
    for &t in starts {
        s.run_until(rec, t, base_policy, fixes, &mut |_, _| {})?;
        let ready = s.nav.state().is_some_and(|st| st.time == t)
            && (!cfg.require_navigating || s.nav.status() == gins_nav::Status::Navigating);
        out.push(ready.then(|| s.clone()));
    }
    Ok(out)
}

/// The sweep over all requested variants, checkpointed and parallel, with GNSS positions and velocities in
/// the continuous run ([`sweep_with_policy`] chooses).
pub fn sweep(
    rec: &Recording,
    nav: Navigator,
    t0: GpsTime,
    variants: &[Variant],
    cfg: &SweepConfig,
) -> Result<Vec<VariantResult>, NavError> {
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
) -> Result<Vec<VariantResult>, NavError> {
    let fixes = rec.fixes_at_whole_seconds();
    let end = rec.imu.last().map(|s| s.t_end).unwrap_or(t0);
    let starts = outage_starts(t0, end, cfg);
    let base = Policy { positions: true, carrier: None, wheel: false, ..base.clone() };
    let cps = checkpoints(rec, nav.clone(), &fixes, &starts, &base, cfg)?;
    let base = &base;
    // Wheel variants start from a continuous run that used the wheel too, so that the odometer scale factor
    // is estimated before the outage (a 0.4 % scale error is 6 cm/s at 15 m/s).
    let wheel_cps = if variants.iter().any(|v| v.wheel()) && !rec.wheel.is_empty() {
        let mut c = nav.config().clone();
        c.odometer_scale.get_or_insert(ins_kf::ErrorModel::random_walk(0.01, 1e-9));
        let policy = Policy { wheel: true, ..base.clone() };
        Some(checkpoints(rec, Navigator::new(c)?, &fixes, &starts, &policy, cfg)?)
    } else {
        None
    };
    let mut results = Vec::new();
    for &v in variants {
        let cps = match (&wheel_cps, v.wheel()) {
            (Some(w), true) => w,
            _ => &cps,
        };
        let rows: Vec<Option<OutageResult>> = cps
            .par_iter()
            .zip(starts.par_iter())
            .map(|(cp, &t)| cp.as_ref().and_then(|cp| run_outage(cp, rec, &fixes, v, t, cfg).ok().flatten()))
            .collect();
        let skipped = rows.iter().filter(|r| r.is_none()).count();
        results.push(VariantResult { variant: v, outages: rows.into_iter().flatten().collect(), skipped });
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
) -> Result<VariantResult, NavError> {
    let fixes = rec.fixes_at_whole_seconds();
    let end = rec.imu.last().map(|s| s.t_end).unwrap_or(t0);
    let starts = outage_starts(t0, end, cfg);
    let base = Policy { positions: true, carrier: None, wheel: false, ..base.clone() };
    let mut outages = Vec::new();
    let mut skipped = 0;
    for &t in &starts {
        let mut s = Session::new(nav.clone());
        s.run_until(rec, t, &base, &fixes, &mut |_, _| {})?;
        let ready = s.nav.state().is_some_and(|st| st.time == t)
            && (!cfg.require_navigating || s.nav.status() == gins_nav::Status::Navigating);
        match ready.then(|| run_outage(&s, rec, &fixes, variant, t, cfg).ok().flatten()).flatten() {
            Some(o) => outages.push(o),
            None => skipped += 1,
        }
    }
    Ok(VariantResult { variant, outages, skipped })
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

/// The summary table (markdown) of several variants.
pub fn summary_markdown(title: &str, results: &[(String, VariantResult)], kind: ErrorKind) -> String {
    let what = match kind {
        ErrorKind::EndError => "end error",
        ErrorKind::Drift => "drift over the outage",
    };
    let mut s = format!(
        "### {title}\n\n{what}, m | within 1 sigma N/E/U\n\n| run | N | E | U | horiz RMS | p95 | max | n | skipped | within 1 sigma N/E/U |\n|---|---|---|---|---|---|---|---|---|---|\n"
    );
    for (name, r) in results {
        let m = r.summary(kind);
        s.push_str(&format!(
            "| {name} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {} | {:.0} / {:.0} / {:.0} % |\n",
            m.rms_neu_m[0],
            m.rms_neu_m[1],
            m.rms_neu_m[2],
            m.rms_horizontal_m,
            m.p95_horizontal_m,
            m.max_horizontal_m,
            m.count,
            m.skipped,
            100.0 * m.within_sigma[0],
            100.0 * m.within_sigma[1],
            100.0 * m.within_sigma[2]
        ));
    }
    s
}

/// The summary as JSON (no dependency: the numbers only).
pub fn summary_json(results: &[(String, VariantResult)], kind: ErrorKind) -> String {
    let mut rows = Vec::new();
    for (name, r) in results {
        let m = r.summary(kind);
        rows.push(format!(
            "{{\"run\":\"{}\",\"variant\":\"{}\",\"rms_n_m\":{:.4},\"rms_e_m\":{:.4},\"rms_u_m\":{:.4},\"rms_h_m\":{:.4},\"p95_h_m\":{:.4},\"max_h_m\":{:.4},\"count\":{},\"skipped\":{},\"within_sigma\":[{:.3},{:.3},{:.3}]}}",
            name.replace('"', "'"),
            r.variant.label(),
            m.rms_neu_m[0],
            m.rms_neu_m[1],
            m.rms_neu_m[2],
            m.rms_horizontal_m,
            m.p95_horizontal_m,
            m.max_horizontal_m,
            m.count,
            m.skipped,
            m.within_sigma[0],
            m.within_sigma[1],
            m.within_sigma[2]
        ));
    }
    format!("[\n  {}\n]\n", rows.join(",\n  "))
}

/// SVG plots of one variant: end error (or drift) per outage over time with +-1 sigma, one per axis.
pub fn plots(title: &str, r: &VariantResult, kind: ErrorKind) -> HashMap<&'static str, String> {
    let mut out = HashMap::new();
    for (i, axis) in ["north", "east", "up"].into_iter().enumerate() {
        let pts =
            |f: &dyn Fn(&OutageResult) -> f64| r.outages.iter().map(|o| (o.start_sow_s, f(o))).collect::<Vec<_>>();
        let e = pts(&|o| match kind {
            ErrorKind::EndError => o.end_error_neu_m[i],
            ErrorKind::Drift => o.drift_neu_m[i],
        });
        let s = crate::plot::line_plot(
            &format!("{title}: {axis} position error, {} for {} s", r.variant.label(), 10),
            "outage start, GPS seconds of week",
            "m",
            &[
                crate::plot::Series { label: "error at outage end", colour: "#222", points: e },
                crate::plot::Series { label: "+1 sigma", colour: "#d22", points: pts(&|o| o.sigma_neu_m[i]) },
                crate::plot::Series { label: "-1 sigma", colour: "#d22", points: pts(&|o| -o.sigma_neu_m[i]) },
            ],
        );
        out.insert(axis, s);
    }
    out
}
