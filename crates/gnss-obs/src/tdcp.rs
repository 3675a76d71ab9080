//! Time-differenced carrier-phase double differences: a constraint on the receiver's position change.
//!
//! For satellite `j` tracked without a slip over `t1 < t2`, the carrier range `Phi = s * lambda * phase`
//! (with `s = +1` or `-1` from [`PhaseSign`]) is `rho + c (dt_r - dt_s) + N lambda - I + T + noise`.
//! Differencing in time removes the ambiguity `N`, differencing the time differences against a reference
//! satellite `r` removes the receiver clock change `c (dt_r(t2) - dt_r(t1))`:
//!
//! ```text
//! measured:  z_j = dPhi_j - dPhi_r,                                  dPhi = Phi(t2) - Phi(t1)
//! predicted: h_j = dq_j - dq_r,    dq = [rho(t2) - c dt_s(t2)] - [rho(t1) - c dt_s(t1)]
//! ```
//!
//! `rho(t) = |R3(w_ie tau) s(t - tau) - r_a(t)|`, the range from the satellite at transmit time (Earth
//! rotation during the light time `tau` applied, "Sagnac") to the antenna `r_a = r + C_b^e l` at receive
//! time, solved by fixed-point iteration on `tau` to 1e-14 s. The satellite position is given according to
//! [`SatStateEpoch`]. Ionosphere and troposphere change by millimetres over seconds and are neglected.
//! `r(t1)` is the delayed-state clone ([`BlockId::PositionClone`]); `r(t2)` the current position.
//!
//! Jacobians: `d rho / d r_a = -u^T / (1 - u^T s'/c)` with `u` the unit line of sight and `s' = d s / d tau`
//! (the light-time dependence on the receiver position, a 1e-5 relative term). The rows on
//! [`BlockId::Position`] and [`BlockId::PositionClone`] follow, and through the lever arm
//! `d r_a / d psi = -[(C l) x]` rows on [`BlockId::Attitude`] (the attitude error at `t1` is taken equal
//! to that at `t2`: it changes by far less than itself over a differencing interval) and, optionally,
//! [`BlockId::LeverArm`].
//!
//! Noise: each phase has `sigma = max(reported sigma * lambda, floor / sin(elevation))`; a time difference
//! has variance `q_j = sigma_j(t1)^2 + sigma_j(t2)^2`; the double differences `D q` with
//! `D = [I | -1]` (the reference column) have covariance `D diag(q) D^T = diag(q_j) + q_r 1 1^T`: every
//! pair of rows is correlated through the common reference.
//!
//! Cycle slips: a satellite whose lock time did not grow by the interval (a lock reset) is excluded; then
//! the single time differences are compared with the INS prediction: their residuals share the receiver
//! clock change, which the median removes; the satellite farthest from the median (relative to its
//! threshold) is excluded while it is farther than its threshold (with two satellites left, a disagreement
//! cannot be attributed and both go). The threshold is the fixed [`TdcpConfig::slip_threshold_m`], grown
//! by the INS's uncertainty of the position change along the line of sight when the caller gives it
//! ([`TdcpConfig::change_cov_e_m2`]).
//! Every exclusion is recorded with its reason ([`Exclusion`]).
//!
//! ## Use with a filter
//! At `t1` the filter clones the position block (`PositionClone(id)`) and the navigator keeps the state at
//! `t1`, applying to its position every correction the filter later makes to the clone. At `t2`, call
//! [`double_differences`] with both states and apply the returned [`Measurement`]; then drop the clone (or
//! keep it for the next interval of a longer outage).
//!
//! ## Example
//! A receiver that moved 1 m east in a second, three satellites (positions already at transmit time in the
//! receive frame), NovAtel ADR sign:
//! ```
//! use gnss_obs::tdcp::{geometric_range, double_differences, ObsEpoch, SatObs, TdcpConfig};
//! use gnss_obs::{PhaseSign, SatStateEpoch, SvId};
//! use ins_core::{earth, Euler, Geodetic, GpsTime, NavState};
//! use nalgebra::Vector3;
//!
//! let g = Geodetic::from_degrees(44.23, -76.47, 80.0);
//! let t1 = GpsTime::from_week_sow(1485, 152143.0)?;
//! let nav1 = NavState::from_geodetic(t1, &g, &Vector3::zeros(), &Euler::default());
//! let east = earth::c_ne(g.lat_rad, g.lon_rad).column(1).into_owned();
//! let nav2 = NavState { time: t1.add_seconds(1.0), pos_e_m: nav1.pos_e_m + east, ..nav1 };
//! let up = nav1.pos_e_m.normalize();
//! let sats = [up * 2.6e7, (up + east).normalize() * 2.6e7, (up - east * 0.5 + Vector3::z()).normalize() * 2.6e7];
//! let lambda_m = gnss_obs::SPEED_OF_LIGHT_MPS / 1575.42e6;
//! let epoch = |nav: &NavState, clock_m: f64| ObsEpoch {
//!     time: nav.time,
//!     sats: sats.iter().enumerate().map(|(i, s)| {
//!         let rho = geometric_range(s, &Vector3::zeros(), &nav.pos_e_m, SatStateEpoch::TransmitTimeReceiveFrame).range_m;
//!         SatObs { sv: SvId::gps(i as u8 + 1).expect("PRN 1 to 3"), phase_cycles: -(rho + clock_m) / lambda_m, phase_sigma_cycles: 0.01,
//!                  wavelength_m: lambda_m, cn0_dbhz: 45.0 + i as f64, lock_time_s: 100.0 + nav.time.sow_s() - 152143.0,
//!                  sat_pos_e_m: *s, sat_vel_e_mps: Vector3::zeros(), sat_clock_s: 0.0 }
//!     }).collect(),
//! };
//! // the receiver clock drifts by 30 m in the second: the double differences do not see it
//! let (e1, e2) = (epoch(&nav1, 0.0), epoch(&nav2, 30.0));
//! let cfg = TdcpConfig::new(PhaseSign::OppositeToRange, SatStateEpoch::TransmitTimeReceiveFrame);
//! let dd = double_differences(&e1, &e2, &nav1, &nav2, &Vector3::zeros(), &cfg)?;
//! assert_eq!(dd.reference, SvId::gps(3)?); // highest C/N0
//! assert_eq!(dd.measurement.innovation.len(), 2);
//! assert!(dd.measurement.innovation.amax() < 1e-6);
//! // an INS that missed the motion (still at the t1 position) is 1 m off along the geometry
//! let stuck = NavState { pos_e_m: nav1.pos_e_m, ..nav2 };
//! let dd = double_differences(&e1, &e2, &nav1, &stuck, &Vector3::zeros(), &TdcpConfig { slip_threshold_m: 2.0, ..cfg })?;
//! assert!(dd.measurement.innovation.amax() > 0.3);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use ins_core::{GpsTime, NavState, skew};
use ins_kf::{BlockId, Measurement};
use nalgebra::{DMatrix, DVector, Matrix3, RowVector3, Vector3};

use crate::SPEED_OF_LIGHT_MPS as C;
use crate::blocks::LeverArmBlock;
use crate::error::{Error, check_nav, finite, finite3, positive};
// The satellite types and geometry live in `sat`; these names keep `gnss_obs::tdcp::SvId` and the other
// paths users already have working.
pub use crate::sat::{
    Exclusion, ExclusionReason, GnssSystem, Range, SatStateEpoch, SvId, elevation_rad, geometric_range, lock_continuous,
};

/// Sign convention of a receiver's carrier-phase output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum PhaseSign {
    /// The phase grows with the range (RINEX `L` observables).
    SameAsRange,
    /// The phase shrinks as the range grows: NovAtel ADR (accumulated Doppler range) = minus carrier phase.
    OppositeToRange,
}

impl PhaseSign {
    pub(crate) fn factor(self) -> f64 {
        match self {
            PhaseSign::SameAsRange => 1.0,
            PhaseSign::OppositeToRange => -1.0,
        }
    }
}

/// One satellite's observation at one epoch.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SatObs {
    /// The satellite.
    pub sv: SvId,
    /// Carrier phase, cycles, in the receiver's sign convention ([`TdcpConfig::phase_sign`]).
    pub phase_cycles: f64,
    /// Reported phase standard deviation, cycles (positive).
    pub phase_sigma_cycles: f64,
    /// Carrier wavelength, m (GPS L1: c / 1575.42 MHz = 0.1903 m).
    pub wavelength_m: f64,
    /// Carrier-to-noise density, dB-Hz.
    pub cn0_dbhz: f64,
    /// Time since the receiver locked on the carrier, s (a reset signals a slip).
    pub lock_time_s: f64,
    /// Satellite position, ECEF, m, at the epoch and in the frame [`TdcpConfig::sat_state_epoch`] says.
    pub sat_pos_e_m: Vector3<f64>,
    /// Satellite velocity, ECEF, m/s (used with [`SatStateEpoch::ReceiveTime`]).
    pub sat_vel_e_mps: Vector3<f64>,
    /// Satellite clock offset (satellite clock minus GPS time, relativistic term included), s, so that the
    /// pseudorange is `rho + c (dt_r - dt_s)`.
    pub sat_clock_s: f64,
}

/// The observations of one epoch.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ObsEpoch {
    /// Receive time (GPS time).
    pub time: GpsTime,
    /// Satellites, any order, each once.
    pub sats: Vec<SatObs>,
}

/// Whether satellites of different systems are differenced together.
///
/// Each satellite's carrier range is converted to metres with its own wavelength before anything is
/// differenced, and its ambiguity cancels in its own time difference; the receiver clock offset differs
/// between systems by an inter-system bias (system time offsets and per-signal receiver delays; for GLONASS
/// also inter-frequency biases), which is constant over seconds and cancels in the time difference too. So
/// mixed double differences are valid in metres, *if* the receiver does not steer or jump its clock per
/// system. That is a receiver property this crate cannot check, hence the default.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SystemMixing {
    /// Use one system only: the one with the most satellites that passed the screening (ties: the first in
    /// [`GnssSystem`] order, GPS first). Every satellite of another system is excluded with
    /// [`ExclusionReason::OtherSystem`].
    #[default]
    SingleSystem,
    /// Difference satellites of all systems against one reference, in metres (see above).
    AllSystems,
}

/// Settings of the double-difference model.
#[derive(Clone, Debug, PartialEq)]
pub struct TdcpConfig {
    /// The receiver's carrier-phase sign convention.
    pub phase_sign: PhaseSign,
    /// Where the satellite positions are given.
    pub sat_state_epoch: SatStateEpoch,
    /// Elevation mask, rad (default 10 deg): lower satellites are excluded.
    pub elevation_mask_rad: f64,
    /// Phase sigma floor at the zenith, m, scaled by `1 / sin(elevation)` (default 3 mm: receiver-reported
    /// phase sigmas of 1-2 mm leave out multipath).
    pub sigma_floor_zenith_m: f64,
    /// Residual threshold for the cycle-slip test, m (default 0.08 m, below half an L1 cycle, so a one-cycle
    /// slip of 0.19 m is caught as long as the INS predicts the position change to better than 0.1 m).
    /// The INS's own error in the position change projected on the lines of sight must be covered too:
    /// give [`TdcpConfig::change_cov_e_m2`] and the threshold grows by it, satellite by satellite.
    pub slip_threshold_m: f64,
    /// Tolerance on the lock-time growth, s (default 0.1 s; NovAtel lock times jitter by 1/32 s).
    pub lock_tolerance_s: f64,
    /// The identifier of the clone block holding the position error at t1.
    pub clone_id: u32,
    /// Emit lever-arm columns or not.
    pub lever_arm_block: LeverArmBlock,
    /// If set, only these satellites are used (a partial-coverage scenario, see [`select_satellites`]).
    pub selected: Option<Vec<SvId>>,
    /// Whether satellites of different systems are differenced together (default: one system).
    pub systems: SystemMixing,
    /// Covariance of the error of the predicted position change `r(t2) - r(t1)`, ECEF, m^2 (a filter's
    /// `P_rr + P_cc - P_rc - P_cr` for the position and its clone), or `None` (default). Given, the
    /// residual test tolerates the INS's own error: satellite `j`'s threshold grows to
    /// `sqrt(slip_threshold_m^2 + 9 (s_j^2 + s_max^2))`, with `s_j^2 = g_j P g_j^T` the variance of the
    /// predicted range change along its line of sight (`g_j = d rho / d r`) and `s_max` the largest of
    /// them (the median it is compared with belongs to another satellite): three sigma of the difference of
    /// two lines of sight, bounded by the sum. Without it an INS whose change is a decimetre off (a velocity
    /// error of 0.1 m/s over 1 s) makes good satellites look slipped, and the double differences are
    /// refused exactly when they are needed. A slip smaller than the grown threshold goes unseen by this
    /// test (the lock time still catches a loss of lock).
    pub change_cov_e_m2: Option<Matrix3<f64>>,
}

impl TdcpConfig {
    /// The defaults above for a receiver's phase sign and satellite-state convention.
    pub fn new(phase_sign: PhaseSign, sat_state_epoch: SatStateEpoch) -> Self {
        Self {
            phase_sign,
            sat_state_epoch,
            elevation_mask_rad: 10f64.to_radians(),
            sigma_floor_zenith_m: 0.003,
            slip_threshold_m: 0.08,
            lock_tolerance_s: 0.1,
            clone_id: 0,
            lever_arm_block: LeverArmBlock::Fixed,
            selected: None,
            systems: SystemMixing::SingleSystem,
            change_cov_e_m2: None,
        }
    }

    pub(crate) fn validate(&self) -> Result<(), Error> {
        let m = finite("elevation mask", self.elevation_mask_rad)?;
        if !(0.0..core::f64::consts::FRAC_PI_2).contains(&m) {
            return Err(Error::OutOfRange { quantity: "elevation mask", value: m, reason: "0 <= mask < pi/2" });
        }
        positive("phase sigma floor", self.sigma_floor_zenith_m)?;
        positive("slip threshold", self.slip_threshold_m)?;
        positive("lock tolerance", self.lock_tolerance_s)?;
        if let Some(p) = &self.change_cov_e_m2 {
            for v in p.iter() {
                finite("position-change covariance", *v)?;
            }
            for i in 0..3 {
                if p[(i, i)] < 0.0 {
                    return Err(Error::OutOfRange {
                        quantity: "position-change covariance diagonal (m^2)",
                        value: p[(i, i)],
                        reason: "a variance must be >= 0",
                    });
                }
            }
        }
        Ok(())
    }
}

/// The double differences of one interval, with what went into them.
#[derive(Clone, Debug, PartialEq)]
pub struct DoubleDifferences {
    /// The filter measurement (`n - 1` rows).
    pub measurement: Measurement,
    /// The reference satellite (highest C/N0 at t2).
    pub reference: SvId,
    /// The satellite of each row (row `i` is `rows[i]` minus the reference).
    pub rows: Vec<SvId>,
    /// Measured double differences, m.
    pub measured_m: DVector<f64>,
    /// Predicted double differences, m.
    pub predicted_m: DVector<f64>,
    /// Satellites left out, with reasons.
    pub excluded: Vec<Exclusion>,
}

/// Satellite selection for partial-coverage scenarios: the `k` satellites of highest mean C/N0 that are
/// present at every epoch of `epochs` with the lock time growing continuously (no slip), best first
/// (ties broken by the lower identifier). Fewer are returned when fewer qualify.
pub fn select_satellites(epochs: &[ObsEpoch], k: usize, lock_tolerance_s: f64) -> Vec<SvId> {
    let mut cand = tracked_throughout(epochs, lock_tolerance_s);
    cand.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    cand.into_iter().take(k).map(|c| c.0).collect()
}

/// Geometry-aware satellite selection for partial coverage: of the satellites [`select_satellites`] would
/// consider (present at every epoch, no slip), the `k` whose double differences leave the smallest
/// horizontal position-change variance, best first by C/N0 (so the first is the double differences'
/// reference). Fewer are returned when fewer qualify.
///
/// For each subset (at most `C(n, k)`, 220 for 12 satellites and `k = 3`) the reference is its highest-C/N0
/// satellite, as in [`double_differences`]; the rows are `u_ref - u_j` (unit lines of sight from
/// `receiver_e_m` at the first epoch, in NED), the covariance `diag(s_j^2) + s_ref^2 1 1^T` with
/// `s = sigma_floor_zenith_m / sin(elevation)`, and the score is the north + east trace of
/// `(P0^-1 + H^T R^-1 H)^-1`, `P0 = prior_cov_ned_m2` (the INS's covariance of what the double differences
/// constrain, NED m^2; it must be positive definite, else the C/N0 choice is returned). Ties go to the
/// higher C/N0 sum. A greedy choice would miss pairs that are only good together (k = 2 is one row).
pub fn select_satellites_geometry(
    epochs: &[ObsEpoch],
    k: usize,
    lock_tolerance_s: f64,
    receiver_e_m: &Vector3<f64>,
    prior_cov_ned_m2: &nalgebra::Matrix3<f64>,
    sigma_floor_zenith_m: f64,
) -> Vec<SvId> {
    let mut cand = tracked_throughout(epochs, lock_tolerance_s);
    cand.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let Some(first) = epochs.first() else { return Vec::new() };
    let fallback = || cand.iter().take(k).map(|c| c.0).collect::<Vec<_>>();
    let Some(p0_inv) = prior_cov_ned_m2.try_inverse() else { return fallback() };
    if k < 2
        || cand.len() <= k
        || !receiver_e_m.iter().all(|x| x.is_finite())
        || sigma_floor_zenith_m.is_nan()
        || sigma_floor_zenith_m <= 0.0
    {
        return fallback();
    }
    let geo = ins_core::earth::ecef_to_geodetic(receiver_e_m);
    let c_en = ins_core::earth::c_ne(geo.lat_rad, geo.lon_rad).transpose();
    // Unit line of sight (NED) and the sigma of one satellite's time-differenced phase.
    let los: Vec<Option<(Vector3<f64>, f64)>> = cand
        .iter()
        .map(|(sv, _)| {
            let o = first.sats.iter().find(|o| o.sv == *sv)?;
            let d = o.sat_pos_e_m - receiver_e_m;
            let n = d.norm();
            let el = crate::sat::elevation_rad(receiver_e_m, &o.sat_pos_e_m);
            (n > 0.0 && el > 0.0).then(|| (c_en * d / n, sigma_floor_zenith_m / el.sin()))
        })
        .collect();
    let mut best: Option<(f64, f64, Vec<usize>)> = None;
    let mut idx: Vec<usize> = (0..k).collect();
    loop {
        if let Some(score) = horizontal_score(&idx, &los, &p0_inv) {
            let cn0: f64 = idx.iter().map(|&i| cand[i].1).sum();
            let better = match &best {
                None => true,
                Some((s, c, _)) => score < *s - 1e-12 * s.abs() || ((score - s).abs() <= 1e-12 * s.abs() && cn0 > *c),
            };
            if better {
                best = Some((score, cn0, idx.clone()));
            }
        }
        // Next k-combination of 0..n in lexicographic order.
        let n = cand.len();
        let Some(i) = (0..k).rev().find(|&i| idx[i] < n - k + i) else { break };
        idx[i] += 1;
        for j in i + 1..k {
            idx[j] = idx[j - 1] + 1;
        }
    }
    match best {
        // `idx` is increasing, and `cand` is sorted by C/N0: best first.
        Some((_, _, idx)) => idx.into_iter().map(|i| cand[i].0).collect(),
        None => fallback(),
    }
}

/// North + east trace of the posterior covariance with the double differences of `idx` (the first, the
/// highest C/N0, as reference); `None` if a line of sight is missing or a matrix is singular.
fn horizontal_score(
    idx: &[usize],
    los: &[Option<(Vector3<f64>, f64)>],
    p0_inv: &nalgebra::Matrix3<f64>,
) -> Option<f64> {
    let (u_ref, s_ref) = los[idx[0]]?;
    let m = idx.len() - 1;
    let mut h = DMatrix::<f64>::zeros(m, 3);
    let mut r = DMatrix::<f64>::from_element(m, m, s_ref * s_ref);
    for (row, &i) in idx[1..].iter().enumerate() {
        let (u, s) = los[i]?;
        h.set_row(row, &(u_ref - u).transpose());
        r[(row, row)] += s * s;
    }
    let r_inv_h = r.cholesky()?.solve(&h);
    let info = h.transpose() * r_inv_h;
    let post = (nalgebra::Matrix3::<f64>::from_iterator(info.iter().copied()) + p0_inv).try_inverse()?;
    Some(post[(0, 0)] + post[(1, 1)])
}

/// The satellites present at every epoch with continuous lock, with their mean C/N0 (unsorted).
fn tracked_throughout(epochs: &[ObsEpoch], lock_tolerance_s: f64) -> Vec<(SvId, f64)> {
    let Some(first) = epochs.first() else { return Vec::new() };
    let mut cand: Vec<(SvId, f64)> = Vec::new();
    'sv: for o in &first.sats {
        let mut sum = o.cn0_dbhz;
        let mut prev = (first.time, o.lock_time_s);
        for e in &epochs[1..] {
            let Some(p) = e.sats.iter().find(|p| p.sv == o.sv) else { continue 'sv };
            if !p.cn0_dbhz.is_finite() || !lock_continuous(prev.1, p.lock_time_s, e.time - prev.0, lock_tolerance_s) {
                continue 'sv;
            }
            sum += p.cn0_dbhz;
            prev = (e.time, p.lock_time_s);
        }
        if sum.is_finite() {
            cand.push((o.sv, sum / epochs.len() as f64));
        }
    }
    cand
}

fn check_obs(o: &SatObs) -> Result<(), Error> {
    finite("carrier phase", o.phase_cycles)?;
    positive("phase sigma", o.phase_sigma_cycles)?;
    positive("wavelength", o.wavelength_m)?;
    finite("C/N0", o.cn0_dbhz)?;
    finite("lock time", o.lock_time_s)?;
    finite3("satellite position", &o.sat_pos_e_m)?;
    finite3("satellite velocity", &o.sat_vel_e_mps)?;
    finite("satellite clock", o.sat_clock_s)?;
    Ok(())
}

pub(crate) fn check_epoch(e: &ObsEpoch) -> Result<(), Error> {
    for (i, o) in e.sats.iter().enumerate() {
        check_obs(o)?;
        if e.sats[..i].iter().any(|p| p.sv == o.sv) {
            return Err(Error::DuplicateSatellite { sv: o.sv });
        }
    }
    Ok(())
}

fn check_time(nav: &NavState, e: &ObsEpoch) -> Result<(), Error> {
    if (nav.time - e.time).abs() > 1e-6 {
        return Err(Error::TimeMismatch { nav_sow_s: nav.time.sow_s(), obs_sow_s: e.time.sow_s() });
    }
    Ok(())
}

/// One satellite's part of the model.
struct Term {
    sv: SvId,
    cn0_dbhz: f64,
    measured_m: f64,
    predicted_m: f64,
    var_m2: f64,
    g1: RowVector3<f64>,
    g2: RowVector3<f64>,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

/// One satellite seen at both epochs that passed the screening the double differences and the displacement
/// share: in both epochs, selected, same wavelength, lock continuous, a real satellite range, above the mask,
/// of the system used ([`SystemMixing`]).
pub(crate) struct Pair<'a> {
    pub(crate) o1: &'a SatObs,
    pub(crate) o2: &'a SatObs,
    /// Ranges from the receiver positions at t1 and t2.
    pub(crate) g1: Range,
    pub(crate) g2: Range,
    /// The single time difference of the carrier range, `s lambda (phase(t2) - phase(t1))`, m.
    pub(crate) d_phi_m: f64,
    /// Its variance: each phase `max(reported sigma * lambda, floor / sin(elevation))`, m^2.
    pub(crate) var_m2: f64,
}

/// Pair the satellites of two epochs and screen them, recording every exclusion with its reason. `ra1` and
/// `ra2` are the receiver (antenna) positions at t1 and t2 used for the ranges and elevations.
pub(crate) fn screened_pairs<'a>(
    epoch1: &'a ObsEpoch,
    epoch2: &'a ObsEpoch,
    ra1: &Vector3<f64>,
    ra2: &Vector3<f64>,
    dt_s: f64,
    cfg: &TdcpConfig,
    excluded: &mut Vec<Exclusion>,
) -> Result<Vec<Pair<'a>>, Error> {
    let sign = cfg.phase_sign.factor();
    for o in &epoch1.sats {
        if !epoch2.sats.iter().any(|p| p.sv == o.sv) {
            excluded.push(Exclusion { sv: o.sv, reason: ExclusionReason::NotInBothEpochs });
        }
    }
    let mut out = Vec::new();
    for o2 in &epoch2.sats {
        let Some(o1) = epoch1.sats.iter().find(|p| p.sv == o2.sv) else {
            excluded.push(Exclusion { sv: o2.sv, reason: ExclusionReason::NotInBothEpochs });
            continue;
        };
        if let Some(sel) = &cfg.selected
            && !sel.contains(&o2.sv)
        {
            excluded.push(Exclusion { sv: o2.sv, reason: ExclusionReason::NotSelected });
            continue;
        }
        if (o1.wavelength_m - o2.wavelength_m).abs() > 1e-12 * o2.wavelength_m {
            return Err(Error::OutOfRange {
                quantity: "wavelength change between epochs (m)",
                value: o2.wavelength_m - o1.wavelength_m,
                reason: "a satellite's wavelength must be the same at both epochs",
            });
        }
        if !lock_continuous(o1.lock_time_s, o2.lock_time_s, dt_s, cfg.lock_tolerance_s) {
            let reason = ExclusionReason::LockReset { lock1_s: o1.lock_time_s, lock2_s: o2.lock_time_s };
            excluded.push(Exclusion { sv: o2.sv, reason });
            continue;
        }
        let g1 = geometric_range(&o1.sat_pos_e_m, &o1.sat_vel_e_mps, ra1, cfg.sat_state_epoch);
        let g2 = geometric_range(&o2.sat_pos_e_m, &o2.sat_vel_e_mps, ra2, cfg.sat_state_epoch);
        for g in [&g1, &g2] {
            // GNSS satellites are 19 000 - 26 000 km away; anything under 1000 km is not a satellite state.
            if !(g.range_m.is_finite() && g.range_m > 1.0e6) {
                return Err(Error::OutOfRange {
                    quantity: "satellite range (m)",
                    value: g.range_m,
                    reason: "a satellite must be more than 1000 km from the receiver",
                });
            }
        }
        let el1 = elevation_rad(ra1, &g1.sat_e_m);
        let el2 = elevation_rad(ra2, &g2.sat_e_m);
        let el = el1.min(el2);
        if el < 0.0 {
            return Err(Error::BelowHorizon { sv: o2.sv, elevation_rad: el });
        }
        if el < cfg.elevation_mask_rad {
            excluded.push(Exclusion { sv: o2.sv, reason: ExclusionReason::BelowMask { elevation_rad: el } });
            continue;
        }
        let lam = o2.wavelength_m;
        let sig = |o: &SatObs, el: f64| (o.phase_sigma_cycles * lam).max(cfg.sigma_floor_zenith_m / el.sin());
        out.push(Pair {
            o1,
            o2,
            g1,
            g2,
            d_phi_m: sign * lam * (o2.phase_cycles - o1.phase_cycles),
            var_m2: sig(o1, el1).powi(2) + sig(o2, el2).powi(2),
        });
    }
    if cfg.systems == SystemMixing::SingleSystem {
        let count = |sys: GnssSystem| out.iter().filter(|p| p.o2.sv.system() == sys).count();
        // `max_by_key` keeps the last maximum; iterating in reverse makes ties go to the first system
        if let Some(used) = GnssSystem::ALL.into_iter().rev().max_by_key(|&sys| count(sys)) {
            out.retain(|p| {
                let system = p.o2.sv.system();
                if system != used {
                    excluded.push(Exclusion { sv: p.o2.sv, reason: ExclusionReason::OtherSystem { system, used } });
                }
                system == used
            });
        }
    }
    Ok(out)
}

/// Form the double differences over `epoch1 -> epoch2` and predict them from the navigation states at the
/// two epochs (`nav1` carries the clone's position `r_hat(t1)` and the attitude at t1).
///
/// `lever_arm_b_m` is the current antenna lever-arm estimate (body, IMU to antenna, m).
/// Errors (nothing applied): non-finite or non-positive inputs, a duplicated satellite, navigation times
/// that do not match the epochs, a tracked satellite below the horizon, fewer than two usable satellites.
pub fn double_differences(
    epoch1: &ObsEpoch,
    epoch2: &ObsEpoch,
    nav1: &NavState,
    nav2: &NavState,
    lever_arm_b_m: &Vector3<f64>,
    cfg: &TdcpConfig,
) -> Result<DoubleDifferences, Error> {
    cfg.validate()?;
    check_nav(nav1)?;
    check_nav(nav2)?;
    finite3("lever arm", lever_arm_b_m)?;
    check_epoch(epoch1)?;
    check_epoch(epoch2)?;
    check_time(nav1, epoch1)?;
    check_time(nav2, epoch2)?;
    let dt_s = epoch2.time - epoch1.time;
    if dt_s <= 0.0 {
        return Err(Error::OutOfRange { quantity: "interval t2 - t1 (s)", value: dt_s, reason: "must be positive" });
    }
    let c1 = nav1.att_be.to_rotation_matrix().into_inner();
    let c2 = nav2.att_be.to_rotation_matrix().into_inner();
    let ra1 = nav1.pos_e_m + c1 * lever_arm_b_m;
    let ra2 = nav2.pos_e_m + c2 * lever_arm_b_m;
    let mut excluded = Vec::new();
    let mut terms: Vec<Term> = screened_pairs(epoch1, epoch2, &ra1, &ra2, dt_s, cfg, &mut excluded)?
        .into_iter()
        .map(|p| Term {
            sv: p.o2.sv,
            cn0_dbhz: p.o2.cn0_dbhz,
            measured_m: p.d_phi_m,
            predicted_m: (p.g2.range_m - C * p.o2.sat_clock_s) - (p.g1.range_m - C * p.o1.sat_clock_s),
            var_m2: p.var_m2,
            g1: p.g1.d_range_d_rx,
            g2: p.g2.d_range_d_rx,
        })
        .collect();

    // Residual test against the INS prediction; the median holds the receiver clock change.
    loop {
        if terms.len() < 2 {
            break;
        }
        let mut res: Vec<f64> = terms.iter().map(|t| t.predicted_m - t.measured_m).collect();
        let med = median(&mut res.clone());
        for r in &mut res {
            *r -= med;
        }
        // Each satellite's threshold: the fixed one, grown by the INS's error along its line of sight.
        let s2: Vec<f64> = match &cfg.change_cov_e_m2 {
            Some(p) => terms.iter().map(|t| (t.g2 * p * t.g2.transpose())[(0, 0)].max(0.0)).collect(),
            None => vec![0.0; terms.len()],
        };
        let s2_max = s2.iter().copied().fold(0.0, f64::max);
        let thr: Vec<f64> = s2.iter().map(|v| (cfg.slip_threshold_m.powi(2) + 9.0 * (v + s2_max)).sqrt()).collect();
        // The worst satellite relative to its own threshold.
        let (worst, ratio) = res
            .iter()
            .zip(&thr)
            .enumerate()
            .map(|(i, (r, t))| (i, r.abs() / t))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0));
        if ratio <= 1.0 {
            break;
        }
        if terms.len() == 2 {
            for ((t, r), thr) in terms.drain(..).zip(res).zip(thr) {
                excluded.push(Exclusion {
                    sv: t.sv,
                    reason: ExclusionReason::Residual { residual_m: r, threshold_m: thr },
                });
            }
            break;
        }
        let t = terms.remove(worst);
        let reason = ExclusionReason::Residual { residual_m: res[worst], threshold_m: thr[worst] };
        excluded.push(Exclusion { sv: t.sv, reason });
    }
    if terms.len() < 2 {
        return Err(Error::TooFewSatellites { usable: terms.len(), excluded });
    }

    // Reference: highest C/N0 (ties: lower identifier); rows: the others by identifier.
    terms.sort_by_key(|t| t.sv);
    let iref = (0..terms.len())
        .max_by(|&a, &b| terms[a].cn0_dbhz.total_cmp(&terms[b].cn0_dbhz).then(terms[b].sv.cmp(&terms[a].sv)))
        .unwrap_or(0);
    let reference = terms.remove(iref);
    let n = terms.len();
    let mut z = DVector::zeros(n);
    let mut h = DVector::zeros(n);
    let mut r = DMatrix::from_element(n, n, reference.var_m2);
    let mut h_pos = DMatrix::zeros(n, 3);
    let mut h_clone = DMatrix::zeros(n, 3);
    let mut h_att = DMatrix::zeros(n, 3);
    let mut h_lever = DMatrix::zeros(n, 3);
    let (s1, s2) = (-skew(&(c1 * lever_arm_b_m)), -skew(&(c2 * lever_arm_b_m)));
    for (i, t) in terms.iter().enumerate() {
        z[i] = t.measured_m - reference.measured_m;
        h[i] = t.predicted_m - reference.predicted_m;
        r[(i, i)] += t.var_m2;
        let d2 = t.g2 - reference.g2;
        let d1 = t.g1 - reference.g1;
        h_pos.row_mut(i).copy_from(&d2);
        h_clone.row_mut(i).copy_from(&(-d1));
        h_att.row_mut(i).copy_from(&(d2 * s2 - d1 * s1));
        h_lever.row_mut(i).copy_from(&(d2 * c2 - d1 * c1));
    }
    let mut jacobian =
        vec![(BlockId::Position, h_pos), (BlockId::PositionClone(cfg.clone_id), h_clone), (BlockId::Attitude, h_att)];
    if cfg.lever_arm_block == LeverArmBlock::Estimated {
        jacobian.push((BlockId::LeverArm, h_lever));
    }
    let values = z.iter().chain(h.iter()).chain(r.iter()).chain(jacobian.iter().flat_map(|b| b.1.iter()));
    for v in values {
        finite("double difference (measured, predicted, covariance or Jacobian)", *v)?;
    }
    Ok(DoubleDifferences {
        measurement: Measurement { label: "dd", innovation: &h - &z, jacobian, noise_cov: r },
        reference: reference.sv,
        rows: terms.iter().map(|t| t.sv).collect(),
        measured_m: z,
        predicted_m: h,
        excluded,
    })
}

#[cfg(test)]
mod selection_tests {
    use super::*;
    use ins_core::earth::{Geodetic, c_ne, geodetic_to_ecef};

    fn rx() -> Vector3<f64> {
        geodetic_to_ecef(&Geodetic {
            lat_rad: 44.23_f64.to_radians(),
            lon_rad: (-76.49_f64).to_radians(),
            height_m: 100.0,
        })
    }

    /// Satellites at 20 000 km in the given (azimuth deg, elevation deg, C/N0) directions, two epochs 1 s
    /// apart with continuous lock.
    fn epochs(sats: &[(f64, f64, f64)]) -> Vec<ObsEpoch> {
        let r = rx();
        let g = ins_core::earth::ecef_to_geodetic(&r);
        let c = c_ne(g.lat_rad, g.lon_rad);
        let t0 = GpsTime::from_week_sow(1485, 0.0).unwrap();
        (0..2)
            .map(|k| ObsEpoch {
                time: t0.add_nanos(k * 1_000_000_000),
                sats: sats
                    .iter()
                    .enumerate()
                    .map(|(i, &(az, el, cn0))| {
                        let (az, el) = (f64::to_radians(az), f64::to_radians(el));
                        let u = Vector3::new(az.cos() * el.cos(), az.sin() * el.cos(), -el.sin());
                        SatObs {
                            sv: SvId::gps(i as u8 + 1).unwrap(),
                            phase_cycles: 0.0,
                            phase_sigma_cycles: 0.01,
                            wavelength_m: 0.19,
                            cn0_dbhz: cn0,
                            lock_time_s: 100.0 + k as f64,
                            sat_pos_e_m: r + c * u * 2.0e7,
                            sat_vel_e_mps: Vector3::zeros(),
                            sat_clock_s: 0.0,
                        }
                    })
                    .collect(),
            })
            .collect()
    }

    /// The score (north + east posterior variance) of a given choice, by the function under test's own kernel.
    fn score(e: &[ObsEpoch], svs: &[SvId], p0: &nalgebra::Matrix3<f64>) -> f64 {
        let r = rx();
        let g = ins_core::earth::ecef_to_geodetic(&r);
        let c_en = c_ne(g.lat_rad, g.lon_rad).transpose();
        let los: Vec<Option<(Vector3<f64>, f64)>> = svs
            .iter()
            .map(|sv| {
                let o = e[0].sats.iter().find(|o| o.sv == *sv).unwrap();
                let d = o.sat_pos_e_m - r;
                let el = crate::sat::elevation_rad(&r, &o.sat_pos_e_m);
                Some((c_en * d / d.norm(), 0.01 / el.sin()))
            })
            .collect();
        let idx: Vec<usize> = (0..svs.len()).collect();
        horizontal_score(&idx, &los, &p0.try_inverse().unwrap()).unwrap()
    }

    /// Downtown-like sky: the three strongest satellites are high and on one north-south line; two low
    /// ones east and west. The prior is 1 m north, 2 m east (a heading error grows cross-track). Double
    /// differences on the north-south line carry no east information: the C/N0 choice leaves the east
    /// variance at its prior, 4 m^2 (score >= 4). The geometric choice takes the east-west pair, whose
    /// double difference (1 cm / sin 20 deg phase sigma, 1.9 m per m of east change) pins east to
    /// millimetres: about 1 m^2 (north's prior) for k = 2. For k = 3 the second double difference (high
    /// reference against the sum of the low pair) sees north 0.35 against down 1.29 with a 2 m down prior,
    /// so north only drops to about 0.8 m^2: below 0.9.
    #[test]
    fn geometry_beats_cn0_when_the_strong_satellites_line_up() {
        let sky = [(0.0, 80.0, 50.0), (180.0, 75.0, 49.0), (0.0, 60.0, 48.0), (90.0, 20.0, 40.0), (270.0, 20.0, 39.0)];
        let e = epochs(&sky);
        let p0 = nalgebra::Matrix3::from_diagonal(&Vector3::new(1.0, 4.0, 4.0));
        for k in [2, 3] {
            let by_cn0 = select_satellites(&e, k, 0.5);
            let by_geo = select_satellites_geometry(&e, k, 0.5, &rx(), &p0, 0.01);
            assert_eq!(by_geo.len(), k);
            let (s_cn0, s_geo) = (score(&e, &by_cn0, &p0), score(&e, &by_geo, &p0));
            assert!(s_cn0 > 3.99, "k = {k}: C/N0 choice leaves {s_cn0} m^2 (east unconstrained)");
            let want = if k == 2 { 1.01 } else { 0.9 };
            assert!(s_geo < want, "k = {k}: geometry {s_geo} vs C/N0 {s_cn0}");
            assert!(by_geo.iter().any(|sv| *sv == SvId::gps(4).unwrap() || *sv == SvId::gps(5).unwrap()));
            // Best first by C/N0: the first is the double differences' reference.
            let cn0 = |sv: &SvId| sky[usize::from(sv.prn()) - 1].2;
            assert!(by_geo.windows(2).all(|w| cn0(&w[0]) >= cn0(&w[1])), "{by_geo:?}");
        }
    }

    /// The search is exhaustive, so it never does worse than the C/N0 choice (it is one of the subsets),
    /// on any sky; and it keeps to the satellites tracked throughout.
    #[test]
    fn never_worse_than_cn0() {
        let mut x = 12345u64;
        let mut rnd = || {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..200 {
            let n = 4 + (rnd() * 6.0) as usize;
            let sky: Vec<(f64, f64, f64)> =
                (0..n).map(|_| (rnd() * 360.0, 10.0 + rnd() * 80.0, 30.0 + rnd() * 20.0)).collect();
            let e = epochs(&sky);
            let p0 = nalgebra::Matrix3::from_diagonal(&Vector3::new(0.5 + rnd(), 0.5 + rnd(), 4.0));
            for k in [2, 3] {
                let a = select_satellites(&e, k, 0.5);
                let b = select_satellites_geometry(&e, k, 0.5, &rx(), &p0, 0.01);
                assert_eq!(a.len(), b.len());
                assert!(score(&e, &b, &p0) <= score(&e, &a, &p0) * (1.0 + 1e-9));
            }
        }
    }
}

#[cfg(test)]
mod slip_screen_tests {
    use super::*;
    use ins_core::Euler;
    use ins_core::earth::{Geodetic, c_ne};

    /// A receiver driving 15 m/s north-east for 1 s, six satellites 20 000 km away (azimuths all round,
    /// elevations 15-75 deg), noise-free phases, a receiver clock jump of 30 m; the INS predicts the move
    /// with a velocity `dv` off. Returns the two epochs and the states (the INS's at t2).
    fn scene(dv_e_mps: Vector3<f64>, slip_cycles: f64) -> (ObsEpoch, ObsEpoch, NavState, NavState) {
        let g = Geodetic::from_degrees(44.23, -76.49, 80.0);
        let t1 = GpsTime::from_week_sow(1485, 153_000.0).unwrap();
        let nav1 = NavState::from_geodetic(t1, &g, &Vector3::zeros(), &Euler::default());
        let c = c_ne(g.lat_rad, g.lon_rad);
        let v = c * Vector3::new(10.6, 10.6, 0.0);
        let r1 = nav1.pos_e_m;
        let r2 = r1 + v;
        let lam = crate::SPEED_OF_LIGHT_MPS / 1575.42e6;
        let dirs = [(0.0, 75.0), (60.0, 40.0), (130.0, 25.0), (190.0, 55.0), (250.0, 15.0), (310.0, 35.0)];
        let sats: Vec<Vector3<f64>> = dirs
            .iter()
            .map(|&(az, el): &(f64, f64)| {
                let (az, el) = (az.to_radians(), el.to_radians());
                r1 + c * Vector3::new(az.cos() * el.cos(), az.sin() * el.cos(), -el.sin()) * 2.0e7
            })
            .collect();
        let epoch = |t: GpsTime, r: &Vector3<f64>, clock_m: f64, k: f64| ObsEpoch {
            time: t,
            sats: sats
                .iter()
                .enumerate()
                .map(|(i, s)| {
                    let rho = geometric_range(s, &Vector3::zeros(), r, SatStateEpoch::TransmitTimeReceiveFrame).range_m;
                    let slip = if i == 2 { k * slip_cycles } else { 0.0 };
                    SatObs {
                        sv: SvId::gps(i as u8 + 1).unwrap(),
                        phase_cycles: -(rho + clock_m) / lam + slip,
                        phase_sigma_cycles: 0.01,
                        wavelength_m: lam,
                        cn0_dbhz: 45.0 + i as f64,
                        lock_time_s: 100.0 + k,
                        sat_pos_e_m: *s,
                        sat_vel_e_mps: Vector3::zeros(),
                        sat_clock_s: 0.0,
                    }
                })
                .collect(),
        };
        let t2 = t1.add_seconds(1.0);
        let nav2 = NavState { time: t2, pos_e_m: r1 + v + dv_e_mps, ..nav1 };
        (epoch(t1, &r1, 0.0, 0.0), epoch(t2, &r2, 30.0, 1.0), nav1, nav2)
    }

    /// The position-change error the double differences imply (weighted least squares of the innovation on
    /// the position rows), ECEF m.
    fn implied(dd: &DoubleDifferences) -> Vector3<f64> {
        let m = &dd.measurement;
        let h = &m.jacobian.iter().find(|b| b.0 == BlockId::Position).unwrap().1;
        let ri = m.noise_cov.clone().try_inverse().unwrap();
        let x = (h.transpose() * &ri * h).try_inverse().unwrap() * h.transpose() * &ri * &m.innovation;
        Vector3::new(x[0], x[1], x[2])
    }

    /// An INS 0.3 m/s off horizontally over 1 s (a code-fix-aided INS; the Kingston drive shows such
    /// errors after a zero-velocity update while creeping) whose covariance says so (0.3 m sigma per axis):
    /// with the fixed 8 cm screen the residuals (up to 0.3 m along the lines of sight, differing between
    /// satellites) exclude good satellites, down to a refusal; with the INS's covariance all six are kept
    /// and the double differences measure the 0.3 m error (noise-free: to a millimetre, the linearisation
    /// at a position 0.3 m off costs 0.3 m x 2e-4 rad of line-of-sight change).
    #[test]
    fn an_uncertain_ins_does_not_make_good_satellites_look_slipped() {
        let dv = Vector3::new(0.2, -0.15, 0.15);
        let (e1, e2, n1, n2) = scene(dv, 0.0);
        let fixed = TdcpConfig::new(PhaseSign::OppositeToRange, SatStateEpoch::TransmitTimeReceiveFrame);
        match double_differences(&e1, &e2, &n1, &n2, &Vector3::zeros(), &fixed) {
            Ok(dd) => assert!(dd.rows.len() < 5, "the fixed screen kept {} rows", dd.rows.len()),
            Err(Error::TooFewSatellites { .. }) => {}
            Err(e) => panic!("{e}"),
        }
        let cfg = TdcpConfig { change_cov_e_m2: Some(Matrix3::identity() * 0.09), ..fixed };
        let dd = double_differences(&e1, &e2, &n1, &n2, &Vector3::zeros(), &cfg).unwrap();
        assert_eq!(dd.rows.len(), 5, "excluded: {:?}", dd.excluded);
        assert!((implied(&dd) - dv).norm() < 1e-3, "implied {:?} against {dv:?}", implied(&dd));
    }

    /// The grown threshold still catches a slip of one cycle when the INS is good (1 cm sigma) and lets
    /// it through only when the INS cannot tell it from its own error (1 m sigma), as documented.
    #[test]
    fn a_one_cycle_slip_is_caught_while_the_ins_can_see_it() {
        let (e1, e2, n1, n2) = scene(Vector3::new(0.01, 0.0, 0.0), 1.0);
        let base = TdcpConfig::new(PhaseSign::OppositeToRange, SatStateEpoch::TransmitTimeReceiveFrame);
        let good = TdcpConfig { change_cov_e_m2: Some(Matrix3::identity() * 1e-4), ..base.clone() };
        let dd = double_differences(&e1, &e2, &n1, &n2, &Vector3::zeros(), &good).unwrap();
        assert!(!dd.rows.contains(&SvId::gps(3).unwrap()) && dd.reference != SvId::gps(3).unwrap());
        assert!(
            dd.excluded
                .iter()
                .any(|x| x.sv == SvId::gps(3).unwrap() && matches!(x.reason, ExclusionReason::Residual { .. }))
        );
        let blind = TdcpConfig { change_cov_e_m2: Some(Matrix3::identity()), ..base };
        let dd = double_differences(&e1, &e2, &n1, &n2, &Vector3::zeros(), &blind).unwrap();
        assert_eq!(dd.rows.len(), 5);
    }

    #[test]
    fn a_negative_variance_is_refused_by_name() {
        let (e1, e2, n1, n2) = scene(Vector3::zeros(), 0.0);
        let mut p = Matrix3::identity();
        p[(1, 1)] = -1.0;
        let cfg = TdcpConfig {
            change_cov_e_m2: Some(p),
            ..TdcpConfig::new(PhaseSign::OppositeToRange, SatStateEpoch::TransmitTimeReceiveFrame)
        };
        let e = double_differences(&e1, &e2, &n1, &n2, &Vector3::zeros(), &cfg).unwrap_err();
        assert!(e.to_string().contains("position-change covariance"), "{e}");
    }
}
