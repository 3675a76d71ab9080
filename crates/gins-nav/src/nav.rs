//! The integrated navigator: the paper's INS task (IMU rate) and Kalman filter task (GNSS rate), closed
//! loop, with the alignment procedure.
//!
//! ## Feeding it
//! [`Navigator`] consumes IMU samples ([`Navigator::imu`]) and observations at the current INS time
//! ([`Navigator::push`]). The observations of one epoch are applied together by [`Navigator::end_epoch`] (or
//! by the next IMU sample, which ends the epoch first), in a fixed order: position, velocity, carrier phase,
//! wheel, user models, NHC (then ZUPT while at rest). So the result does not depend on the order in which a
//! caller pushes the observations of an epoch. A live stream is fed sample by sample: bring the INS to the
//! observation time (split the IMU sample that spans it with [`ImuSample::split_at`]), push what arrived for
//! that time, end the epoch, read [`Navigator::solution`]. [`crate::Session`] does exactly that for a recorded
//! [`crate::Recording`].
//!
//! Every measurement goes through one path ([`MeasurementModel`] in a [`ModelContext`], then the filter update
//! with the robust gate, the counters and the closed-loop reset); a user model joins with
//! [`Observation::Model`].
//!
//! ## Alignment (no gyrocompassing)
//! 1. *Initializing*: IMU samples are averaged while the vehicle is at rest (levelling: roll and pitch from
//!    the mean specific force). The first GNSS fix gives the position (a configured initial velocity,
//!    attitude and biases are used as given). A rest (confirmed by a GNSS speed under 0.1 m/s) also
//!    measures the gyro bias: the mean rate less the Earth's rotation along the levelled vertical, its
//!    horizontal part (unknown with the heading) in the variance; it is fused with the bias prior at the
//!    heading seed ([`Navigator::rest_gyro_bias`]).
//! 2. *Heading*: with [`HeadingInit::GnssVelocity`] the heading is taken from the GNSS track as soon as the
//!    speed exceeds the threshold: the receiver's velocity where there is one, else the velocity between
//!    successive position fixes. With [`HeadingInit::Given`] the filter starts from a given heading.
//! 3. *Aligning* ([`AlignmentMode::NineFirst`], the paper's procedure): only the 9 navigation states are
//!    estimated until the heading is validated: the last `validation_epochs` position updates were all
//!    accepted with a mean NIS per degree of freedom below 3, and the median of |INS heading - GNSS track|
//!    over the last `validation_epochs` moving epochs is within `heading_tolerance_rad`. A heading the track
//!    contradicts for the whole window (median beyond `reseed_heading_rad`) is re-seeded from the track,
//!    whatever its first source, so any initial heading error, up to 180 deg, is recovered; the velocity is
//!    re-seeded with it and the horizontal position variance opened by what the wrong velocity can have
//!    moved the position, so that the fixes pull the position back in. During this phase
//!    the attitude and velocity process noise also cover the unestimated turn-on biases. Then the bias and
//!    extra blocks join with their priors (*Navigating*). [`AlignmentMode::AllStates`] estimates every state
//!    from the start (the paper's Table 11 comparison).
//!
//! ## Faults
//! Every update is weighted robustly (IGG-III, [`RobustConfig`]). A position fix whose innovation jumped
//! against the INS just anchored to the last fix used (the innovation minus that fix's post-fit residual,
//! beyond 5 sigma of two fixes' noise and the growth of the position covariance since, and at least 1 m), and
//! which the gate would down-weight or reject, opens a fix fault: it is bridged by the change between
//! consecutive rejected fixes (a constant fault cancels in it), every later fix nearer the fault's offset
//! than the INS is rejected whatever the gate says, and the fault is over when the fixes come back to the
//! INS. A fault whose last seconds show one offset after `fault_window_s` is taken as a real change (a
//! receiver re-converging): the position is re-anchored. A run of rejections that starts without a jump is
//! the INS drifting off the fixes (an overconfident filter): the position covariance is opened to the offset,
//! the velocity covariance by the drift rate, and the fix applied once three fixes in a row agree on the
//! offset. The noise adaptation (`adapt_noise`) sees only what the fault detector accepts. Each decision is
//! counted ([`NavCounters`]: rejected, down-weighted, ungated, re-anchors, faults detected and over, fadings,
//! noise adaptations). An IMU gap longer than `max_gap_s` is coasted (the mean of the rates on both sides)
//! and the filter restarts at the next fix from the coasted attitude and velocity, with the IMU calibration
//! and its sigmas; a heading still known to `reseed_heading_rad` is kept with the full state set at once.
//! Nothing before the gap is lost.

use std::collections::VecDeque;

/// The GNSS horizontal speed, m/s, under which a rest the IMU detects is taken as one (a zero-velocity
/// update, and the gyro bias measured at rest). The IMU detector alone cannot tell rest from creeping or a
/// smooth constant acceleration. Measured on the Kingston drive: the receiver's speed (BESTGPSVEL) while
/// INSPVA says the car stands (under 1 cm/s, 814 epochs) has median 0.018, 99th percentile 0.088, largest
/// 0.119 m/s; a car creeping at 0.1-0.3 m/s in traffic passed the former 0.3 m/s (a walking pace), and the
/// update held it at rest with a 2 cm/s sigma: 37 outages started from a 0.3 m/s velocity error.
const REST_GNSS_SPEED_MPS: f64 = 0.1;
use std::sync::Arc;

use gnss_obs::tdcp::{self, ObsEpoch};
use gnss_obs::{FixPosition, GnssPosition, GnssVelocity, MeasurementModel, ModelContext, Nhc, SvId, WheelSpeed, Zupt};
use ins_core::attitude::wrap_pi;
use ins_core::{Euler, Geodetic, GpsTime, ImuCompensation, ImuSample, Mechanizer, NavState, earth};
use ins_kf::{
    AuxParams, BlockId, ErrorStateFilter, Gate, LayoutConfig, MatrixBlock, Measurement, ParamBlock, Sensor, StateBlock,
    StateLayout, StateSet,
};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::config::{AlignmentMode, HeadingInit, NavConfig};
use crate::counters::{MeasurementKind, NavCounters};
use crate::input::{GnssFix, OdometerSpeed};

/// The largest GNSS velocity component the navigator accepts, m/s.
pub const MAX_GNSS_SPEED_MPS: f64 = 2000.0;

/// The largest innovation (m) a GNSS fix may have to be applied without the gate (while initialising, or
/// when re-anchoring after a persistent offset): a fix further off is refused whatever the filter thinks.
pub const MAX_UNGATED_INNOVATION_M: f64 = 1.0e4;

/// The position-clone tag reserved for the drift reference ([`Navigator::start_drift_clone`]).
pub const DRIFT_CLONE_TAG: u32 = u32::MAX;

/// The position-clone tag reserved for the fix-displacement bridge over rejected fixes.
pub const FIX_CLONE_TAG: u32 = u32::MAX - 1;

/// The heading sigma a re-seed from the GNSS track gets when the heading was given, rad (5 deg: the track
/// of a car at speed, sideslip and the lever-arm rotation term included).
const TRACK_HEADING_SIGMA_RAD: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// Median of NIS per degree of freedom of a consistent 3-row measurement (chi-square with 3 dof, divided by
/// 3): the target of the fix-sigma scale estimate.
const MEDIAN_NIS_PER_DOF_3: f64 = 0.7887;

/// The longest interval between two fixes whose noise is estimated from their difference, s (the INS
/// error grown over it must stay small against the fix noise).
const FIX_NOISE_MAX_INTERVAL_S: f64 = 2.5;

/// The least change of the innovation between two fixes that is a jump of the fixes (a fault's onset)
/// rather than the INS drifting off them, m.
const MIN_JUMP_M: f64 = 1.0;

/// The last seconds of a fix fault whose innovations must agree for the fixes to be taken as real, s.
const FAULT_TAIL_S: f64 = 5.0;

/// Fixes in the fading test's window.
const FADING_WINDOW: usize = 10;

/// The fading test fires when the median NIS per degree of freedom of the window is this many times a
/// consistent filter's: for a consistent filter each fix exceeds 2 x 0.79 with probability 0.19, so the
/// median of 10 does about once in a hundred windows, and then fades by barely more than 1. With 3 (the
/// earlier value) an optimistic IMU model sat up to 3x overconfident between fadings: 1.22x the tuned
/// residual on drive_0708 instead of 0.62x. (The consumer-MEMS preset runs of drive_0708 swing widely
/// with this value, 2.5 worst of 2, 2.5 and 3: that filter is fragile; the value is not tuned on it.)
const FADING_RATIO: f64 = 2.0;

/// A gate that rejects every measurement: the fault detector's verdict on a fix of an open fault, through
/// the one update path (which still reports the fix's NIS and counts it).
const REJECT_ALL: Gate = Gate::Robust { downweight_from: 1e-12, reject_from: 2e-12 };

/// Errors of the navigator.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NavError {
    /// An IMU sample whose end time is not after the previous one (duplicate or backwards).
    #[error(
        "IMU sample ending at {t_end} does not follow the previous sample ending at {previous} (duplicate or backwards time stamp)"
    )]
    ImuTimeOrder {
        /// The offending sample's end time.
        t_end: GpsTime,
        /// The previous sample's end time.
        previous: GpsTime,
    },
    /// A measurement whose time is not the INS time (the caller must bring the INS to the epoch first).
    #[error("{what} at {time} arrives while the INS is at {ins_time} ({late_s:+.3} s late); rejected")]
    NotAtEpoch {
        /// Which measurement.
        what: &'static str,
        /// Its time.
        time: GpsTime,
        /// The INS time.
        ins_time: GpsTime,
        /// How late it is, s.
        late_s: f64,
    },
    /// A measurement value that cannot be used (non-finite, or a sigma that is not positive).
    #[error("{what} at {time}: {field} = {value}: {reason}")]
    BadMeasurement {
        /// Which measurement.
        what: &'static str,
        /// Its time.
        time: GpsTime,
        /// The field.
        field: &'static str,
        /// The value.
        value: f64,
        /// Why it was refused.
        reason: &'static str,
    },
    /// A configuration value that cannot be used.
    #[error("configuration: {field} = {value}: {reason}")]
    Config {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// Why not.
        reason: &'static str,
    },
    /// From the mechanization.
    #[error(transparent)]
    Core(#[from] ins_core::Error),
    /// From the filter.
    #[error(transparent)]
    Filter(#[from] ins_kf::Error),
    /// From a measurement model.
    #[error(transparent)]
    Model(#[from] gnss_obs::Error),
}

/// One observation for the current epoch ([`Navigator::push`]).
#[derive(Clone, Debug)]
pub enum Observation {
    /// A GNSS position fix (antenna).
    Position(GnssFix),
    /// A GNSS antenna velocity, NED, with its 1-sigma per axis, m/s.
    Velocity {
        /// Epoch.
        time: GpsTime,
        /// Velocity north, east, down, m/s.
        vel_ned_mps: Vector3<f64>,
        /// Its 1-sigma, m/s.
        sigma_ned_mps: Vector3<f64>,
    },
    /// A carrier-phase epoch: double differences against the previous epoch's clone. `select` limits the
    /// satellites (the best 2 or 3 of an outage); `None` uses all.
    Carrier {
        /// The observations.
        obs: Arc<ObsEpoch>,
        /// Satellites to use.
        select: Option<Vec<SvId>>,
    },
    /// A wheel (odometer) speed.
    Wheel(OdometerSpeed),
    /// A user-defined measurement model, applied through the same path as the built-in ones.
    Model {
        /// Epoch.
        time: GpsTime,
        /// The model.
        model: Arc<dyn MeasurementModel>,
    },
    /// The non-holonomic constraint at this epoch (applied when moving faster than 1 m/s).
    Nhc {
        /// Epoch.
        time: GpsTime,
    },
}

impl Observation {
    /// Its epoch.
    pub fn time(&self) -> GpsTime {
        match self {
            Observation::Position(f) => f.time,
            Observation::Velocity { time, .. } | Observation::Model { time, .. } | Observation::Nhc { time } => *time,
            Observation::Carrier { obs, .. } => obs.time,
            Observation::Wheel(w) => w.time,
        }
    }

    /// Which kind of measurement it is.
    pub fn kind(&self) -> MeasurementKind {
        match self {
            Observation::Position(_) => MeasurementKind::Position,
            Observation::Velocity { .. } => MeasurementKind::Velocity,
            Observation::Carrier { .. } => MeasurementKind::DoubleDifference,
            Observation::Wheel(_) => MeasurementKind::Wheel,
            Observation::Model { model, .. } => MeasurementKind::User(model.label()),
            Observation::Nhc { .. } => MeasurementKind::Nhc,
        }
    }

    fn rank(&self) -> u8 {
        match self {
            Observation::Position(_) => 0,
            Observation::Velocity { .. } => 1,
            Observation::Carrier { .. } => 2,
            Observation::Wheel(_) => 3,
            Observation::Model { .. } => 4,
            Observation::Nhc { .. } => 5,
        }
    }
}

/// What became of one observation.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Outcome {
    /// Applied with this weight (1 full, below 1 down-weighted) and normalised innovation squared.
    Applied {
        /// IGG-III weight.
        weight: f64,
        /// NIS.
        nis: f64,
    },
    /// Applied without the gate (initialisation, re-anchoring).
    Ungated,
    /// Rejected by the gate (too far from the prediction).
    Rejected {
        /// NIS.
        nis: f64,
    },
    /// Not used because of the navigator's state (not initialised, heading unknown, standing still for NHC).
    NotUsed,
    /// The model could not be formed: why.
    Refused(String),
}

impl Outcome {
    /// Whether the observation changed the estimate.
    pub fn used(&self) -> bool {
        matches!(self, Outcome::Applied { .. } | Outcome::Ungated)
    }
}

/// What one epoch's observations did, in the order they were applied.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EpochReport {
    /// Each observation's kind and outcome.
    pub outcomes: Vec<(MeasurementKind, Outcome)>,
}

impl EpochReport {
    /// Whether an observation of this kind was used.
    pub fn used(&self, kind: MeasurementKind) -> bool {
        self.outcomes.iter().any(|(k, o)| *k == kind && o.used())
    }

    /// The first outcome of this kind.
    pub fn outcome(&self, kind: MeasurementKind) -> Option<&Outcome> {
        self.outcomes.iter().find(|(k, _)| *k == kind).map(|(_, o)| o)
    }
}

/// Where the navigator is in its alignment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Status {
    /// No position yet, or no heading yet (after a long IMU gap too, until the next fix).
    Initializing,
    /// Nine states, heading not yet validated.
    Aligning,
    /// Full state set.
    Navigating,
}

impl Status {
    /// Short name for files.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Initializing => "initializing",
            Status::Aligning => "aligning",
            Status::Navigating => "navigating",
        }
    }
}

fn median(v: &VecDeque<f64>) -> f64 {
    let mut x: Vec<f64> = v.iter().copied().collect();
    x.sort_by(f64::total_cmp);
    x.get(x.len() / 2).copied().unwrap_or(f64::NAN)
}

/// One epoch of the navigator's output.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Solution {
    /// The INS state (IMU point) at GNSS time ([`Navigator::state_at_gnss_time`]).
    pub nav: NavState,
    /// 1-sigma position north/east/down, m.
    pub sigma_pos_ned_m: Vector3<f64>,
    /// 1-sigma velocity north/east/down, m/s.
    pub sigma_vel_ned_mps: Vector3<f64>,
    /// 1-sigma attitude error about north/east/down, rad (tilts about N and E, heading about D).
    pub sigma_att_ned_rad: Vector3<f64>,
    /// Filter status.
    pub status: Status,
    /// Gyro bias estimate, rad/s.
    pub gyro_bias_radps: Vector3<f64>,
    /// Accelerometer bias estimate, m/s^2.
    pub accel_bias_mps2: Vector3<f64>,
    /// Gyro z-column estimate `[M(0,2), M(1,2), M(2,2)]`.
    pub gyro_z_column: Vector3<f64>,
    /// The other estimated parameters (lever arm, odometer scale, time offset).
    pub aux: AuxSummary,
    /// The self-calibration estimates with their sigmas, for the blocks in the filter's layout.
    pub calibration: CalibrationEstimates,
}

/// An estimate and its 1-sigma, in the same unit.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Estimate<T> {
    /// The estimate.
    pub value: T,
    /// Its 1-sigma from the filter covariance.
    pub sigma: T,
}

/// The self-calibration parameters the filter estimates at an epoch, each with its 1-sigma; `None` for a
/// block not in the layout (not configured, or before the full state set comes in).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CalibrationEstimates {
    /// IMU-to-GNSS time offset, s ([`AuxParams::time_offset_s`]).
    pub time_offset_s: Option<Estimate<f64>>,
    /// GNSS antenna lever arm, body FRD, m.
    pub antenna_lever_arm_b_m: Option<Estimate<Vector3<f64>>>,
    /// IMU-to-vehicle mounting roll, pitch, yaw, rad (the sigmas are those of the small rotation about the
    /// vehicle axes, equal to the angles' to first order).
    pub mounting_rpy_rad: Option<Estimate<Vector3<f64>>>,
    /// Wheel scale-factor error, dimensionless (measured = `(1 + k)` true).
    pub wheel_scale: Option<Estimate<f64>>,
    /// Wheel-speed latency, s.
    pub wheel_latency_s: Option<Estimate<f64>>,
    /// Wheel lever arm, body FRD, m.
    pub wheel_lever_arm_b_m: Option<Estimate<Vector3<f64>>>,
}

/// The scalar and vector parameter estimates of [`AuxParams`], copyable for solution rows.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct AuxSummary {
    /// Antenna lever arm estimate, body, m.
    pub lever_arm_b_m: Vector3<f64>,
    /// Odometer scale-factor estimate (dimensionless).
    pub odometer_scale: f64,
    /// IMU time offset estimate, s.
    pub time_offset_s: f64,
}

/// Running statistics of the IMU for the at-rest detector and levelling.
#[derive(Clone, Debug, Default)]
struct RestDetector {
    window: VecDeque<(f64, Vector3<f64>, Vector3<f64>)>,
    span_s: f64,
}

impl RestDetector {
    fn push(&mut self, dt_s: f64, w: Vector3<f64>, f: Vector3<f64>, window_s: f64) {
        self.window.push_back((dt_s, w, f));
        self.span_s += dt_s;
        while self.span_s > window_s && self.window.len() > 1 {
            if let Some((d, _, _)) = self.window.pop_front() {
                self.span_s -= d;
            }
        }
    }

    fn mean_f(&self) -> Option<Vector3<f64>> {
        let n = self.window.len();
        (n > 0).then(|| self.window.iter().map(|x| x.2).sum::<Vector3<f64>>() / n as f64)
    }

    /// At rest: over a full window, the mean compensated rate and the spread of the specific force are
    /// below the configured thresholds.
    fn at_rest(&self, cfg: &NavConfig) -> bool {
        if self.span_s < 0.8 * cfg.static_window_s {
            return false;
        }
        let n = self.window.len() as f64;
        let mw = self.window.iter().map(|x| x.1).sum::<Vector3<f64>>() / n;
        let mf = self.mean_f().unwrap_or_default();
        let var_f = self.window.iter().map(|x| (x.2 - mf).norm_squared()).sum::<f64>() / n;
        mw.norm() < cfg.static_gyro_radps && var_f.sqrt() < cfg.static_accel_std_mps2
    }
}

/// Sums of the raw (uncompensated) IMU rates and specific forces over the current rest, for the gyro bias
/// measured at rest ([`Navigator`]'s alignment: the turn-on bias of a MEMS gyro is hundreds of deg/h, and
/// at rest it is simply the mean rate less the Earth's rotation).
#[derive(Clone, Copy, Debug, Default)]
struct RestSums {
    /// Time at rest, s.
    span_s: f64,
    /// Samples.
    n: usize,
    /// Sum of the rates, rad/s.
    w: Vector3<f64>,
    /// Sum of the squared rates, per axis, rad^2/s^2.
    w2: Vector3<f64>,
    /// Sum of the specific forces, m/s^2.
    f: Vector3<f64>,
}

impl RestSums {
    fn push(&mut self, dt_s: f64, w: &Vector3<f64>, f: &Vector3<f64>) {
        self.span_s += dt_s;
        self.n += 1;
        self.w += w;
        self.w2 += w.component_mul(w);
        self.f += f;
    }

    /// The gyro bias this rest measures, body rad/s, and its variance per axis, rad^2/s^2, at latitude
    /// `lat_rad`. At rest the mean raw rate is the bias plus the Earth's rotation: its vertical part
    /// `W sin(lat)` along the levelled up axis (the mean specific force) is known; its horizontal part
    /// `W cos(lat)` points along the unknown heading, so it stays in the variance: `(W cos lat)^2 (1 - u_k^2)
    /// / 2` on body axis `k` (`u` the up axis), its mean square over a uniformly unknown heading. The noise
    /// of the mean is the larger of the rates' own scatter over `n` samples (vibration included) and the
    /// angle random walk over the span (`arw^2 / T`). `None` with fewer than two samples or no specific force.
    /// (The caller asks for a rest of at least the detector's window and 30 samples.)
    fn gyro_bias(&self, lat_rad: f64, arw_rad_per_sqrt_s: &Vector3<f64>) -> Option<(Vector3<f64>, Vector3<f64>)> {
        if self.n < 2 || self.span_s <= 0.0 {
            return None;
        }
        let n = self.n as f64;
        let mean = self.w / n;
        let up = (self.f / n).try_normalize(1e-6)?;
        let scatter = (self.w2 / n - mean.component_mul(&mean)).map(|v| v.max(0.0) / (n - 1.0));
        let arw = arw_rad_per_sqrt_s.component_mul(arw_rad_per_sqrt_s) / self.span_s;
        let (sl, cl) = lat_rad.sin_cos();
        let wh2 = (earth::OMEGA_IE_RADPS * cl).powi(2);
        let var = scatter.sup(&arw) + up.map(|u| wh2 * (1.0 - u * u) / 2.0);
        let bias = mean - up * (earth::OMEGA_IE_RADPS * sl);
        (bias.iter().chain(var.iter()).all(|x| x.is_finite())).then_some((bias, var))
    }
}

/// A pending double-difference interval: the clone and the carrier observations at its start.
#[derive(Clone, Debug)]
struct DdStart {
    tag: u32,
    nav: NavState,
    obs: Arc<ObsEpoch>,
}

/// The state of the fix-fault handling: rejected fixes in a row, and the clone at the last rejected fix.
#[derive(Clone, Debug, Default)]
struct FaultState {
    /// First rejected fix of the current run.
    since: Option<GpsTime>,
    /// Whether the run began with a jump of the fixes (the fix moved against the INS by far more than the
    /// INS can drift in one interval): then the fixes are suspect and the run is bridged. Otherwise the INS
    /// drifted off the fixes (an overconfident filter) and it is re-anchored after a few rejections.
    jump: bool,
    /// Rejected fixes in the current run.
    count: u32,
    /// Innovations (NED, m) of the rejected fixes of the current run.
    innovations: Vec<Vector3<f64>>,
    /// Their times.
    times: Vec<GpsTime>,
    /// The previous rejected fix: its antenna position (ECEF) and NED sigmas, with the IMU position estimate
    /// and attitude at that epoch (kept corrected like the clone).
    clone: Option<(Vector3<f64>, Vector3<f64>, NavState)>,
}

/// How the navigator starts (or restarts) the filter.
#[derive(Clone, Copy, Debug)]
struct StartPoint {
    euler: Euler,
    /// 1-sigma of roll, pitch, heading, rad.
    sigma_rph: Vector3<f64>,
    vel_ned: Vector3<f64>,
    vel_sigma_mps: f64,
    /// Start with the full state set at once (a heading kept across an IMU gap is as good as validated).
    full_set: bool,
}

/// How to restart the filter at the next fix after an IMU gap too long to bridge (the INS coasted across
/// it and goes on).
#[derive(Clone, Copy, Debug)]
struct Resume {
    /// 1-sigma of the tilts about north and east and of the heading, rad: the filter's before the gap and
    /// the coast's error bound in quadrature.
    sigma_att_ned_rad: Vector3<f64>,
    /// 1-sigma of the velocity, m/s, likewise.
    vel_sigma_mps: f64,
    /// Whether the full state set was in before the gap.
    navigating: bool,
}

/// The navigator.
#[derive(Clone, Debug)]
pub struct Navigator {
    cfg: NavConfig,
    status: Status,
    mech: Option<Mechanizer>,
    kf: Option<ErrorStateFilter>,
    comp: ImuCompensation,
    aux: AuxParams,
    last_raw: Option<ImuSample>,
    /// The raw rate and specific force the models read: means over the last `context_window_s`.
    raw_w_b: Vector3<f64>,
    raw_f_b: Vector3<f64>,
    /// The raw samples of that window.
    raw_window: VecDeque<ImuSample>,
    rest: RestDetector,
    heading_known: bool,
    /// |INS heading - GNSS track| of the latest moving epochs (the validation window).
    track_diff: VecDeque<f64>,
    nis_hist: VecDeque<f64>,
    dd_start: Option<DdStart>,
    /// The antenna position at [`Navigator::start_drift_clone`], ECEF m, with the filter's later corrections
    /// of the drift clone applied.
    drift_start_e_m: Option<Vector3<f64>>,
    dd_tag: u32,
    fault: FaultState,
    /// The previous fix (time, antenna ECEF, NED sigmas) for the track between fixes.
    prev_fix: Option<(GpsTime, Vector3<f64>, Vector3<f64>)>,
    /// Estimated scale of the fixes' variances (>= 1).
    fix_variance_scale: f64,
    /// The restart after an IMU gap too long to bridge.
    resume: Option<Resume>,
    /// The innovation (NED, m) of the last fix used.
    last_innovation_ned: Option<Vector3<f64>>,
    /// The post-fit residual (NED, m) of the last fix used, with its time and the fix's sigmas before the
    /// adapted scale: the fix-noise estimate differences the next innovation against it.
    last_residual_ned: Option<(GpsTime, Vector3<f64>, Vector3<f64>)>,
    /// After the last fix used: its post-fit residual and sigmas (NED, m) and the position covariance
    /// (NED, m^2), for the jump test.
    last_post_fit: Option<(Vector3<f64>, Vector3<f64>, Matrix3<f64>)>,
    /// The latest GNSS horizontal speed (receiver or between fixes), m/s: a ZUPT needs it slow too.
    last_gnss_speed_mps: Option<f64>,
    /// NIS per degree of freedom of the latest fixes (used and rejected), for the fading test.
    fix_nis_window: VecDeque<f64>,
    pending: Vec<Observation>,
    last_report: EpochReport,
    counters: NavCounters,
    first_motion: Option<GpsTime>,
    /// The last heading re-seed, if any.
    reseeded_at: Option<GpsTime>,
    /// Raw IMU sums over the latest rest, while the biases are not estimated yet.
    rest_sums: RestSums,
    /// Whether the latest IMU sample was at rest (extending `rest_sums`).
    rest_sums_open: bool,
    /// The gyro bias the latest used rest measured, with its sigma.
    rest_gyro_bias: Option<Estimate<Vector3<f64>>>,
    /// The gyro bias prior, 1-sigma per body axis, rad/s: the IMU model's turn-on sigma, narrowed by what a
    /// rest measured ([`RestSums::gyro_bias`]); after a re-initialising gap, the filter's sigma before it.
    gyro_bias_sigma_radps: Vector3<f64>,
    /// The accelerometer bias prior, 1-sigma per body axis, m/s^2 (the model's, or the filter's before a
    /// re-initialising gap).
    accel_bias_sigma_mps2: Vector3<f64>,
}

impl Navigator {
    /// A navigator waiting for its first IMU samples and GNSS fix. The configuration is checked
    /// ([`NavConfig::validate`]).
    pub fn new(cfg: NavConfig) -> Result<Self, NavError> {
        cfg.validate()?;
        if cfg.gyro_matrix_state.is_some() && cfg.state_set == StateSet::ZColumn18 {
            return Err(NavError::Config {
                field: "gyro_matrix_state",
                value: 18.0,
                reason: "the full gyro matrix includes the 18-state z column: use the 15-state set with it",
            });
        }
        let mut comp = ImuCompensation::default();
        comp.gyro_bias_radps = cfg.initial.gyro_bias_radps;
        comp.accel_bias_mps2 = cfg.initial.accel_bias_mps2;
        comp.refresh()?;
        let cal = &cfg.calibration;
        let m = cal.mounting_rpy_rad;
        let aux = AuxParams {
            lever_arm_b_m: cfg.antenna_lever_b_m,
            time_offset_s: cal.time_offset_s,
            mounting_vb: Euler::new(m.x, m.y, m.z).to_quaternion(),
            wheel_lever_arm_b_m: cfg.wheel_lever_b_m,
            wheel_latency_s: cal.wheel_latency_s,
            odometer_scale: cal.wheel_scale,
            ..AuxParams::default()
        };
        let (gyro_bias_sigma_radps, accel_bias_sigma_mps2) = (cfg.imu.gyro_bias.sigma, cfg.imu.accel_bias.sigma);
        Ok(Self {
            cfg,
            status: Status::Initializing,
            mech: None,
            kf: None,
            comp,
            aux,
            last_raw: None,
            raw_w_b: Vector3::zeros(),
            raw_f_b: Vector3::zeros(),
            raw_window: VecDeque::new(),
            rest: RestDetector::default(),
            heading_known: false,
            track_diff: VecDeque::new(),
            nis_hist: VecDeque::new(),
            dd_start: None,
            drift_start_e_m: None,
            dd_tag: 0,
            fault: FaultState::default(),
            prev_fix: None,
            fix_variance_scale: 1.0,
            resume: None,
            last_innovation_ned: None,
            last_residual_ned: None,
            last_post_fit: None,
            last_gnss_speed_mps: None,
            fix_nis_window: VecDeque::new(),
            pending: Vec::new(),
            last_report: EpochReport::default(),
            counters: NavCounters::default(),
            first_motion: None,
            reseeded_at: None,
            rest_sums: RestSums::default(),
            rest_sums_open: false,
            rest_gyro_bias: None,
            gyro_bias_sigma_radps,
            accel_bias_sigma_mps2,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &NavConfig {
        &self.cfg
    }

    /// Alignment status.
    pub fn status(&self) -> Status {
        self.status
    }

    /// Counters.
    pub fn counters(&self) -> &NavCounters {
        &self.counters
    }

    /// The report of the last epoch ended.
    pub fn last_report(&self) -> &EpochReport {
        &self.last_report
    }

    /// The first epoch the navigator saw the vehicle move (GNSS speed above the track threshold).
    pub fn first_motion(&self) -> Option<GpsTime> {
        self.first_motion
    }

    /// The gyro bias measured at rest before the heading seed (or before the biases joined), body FRD,
    /// rad/s, with its 1-sigma (the Earth-rate ambiguity of an unknown heading and the noise of the mean):
    /// what the navigator fused into its compensation and bias prior. `None` if the vehicle was never seen at
    /// rest before then.
    pub fn rest_gyro_bias(&self) -> Option<Estimate<Vector3<f64>>> {
        self.rest_gyro_bias
    }

    /// The INS state, once initialised.
    pub fn state(&self) -> Option<&NavState> {
        self.mech.as_ref().map(|m| m.state())
    }

    /// The filter, once initialised.
    pub fn filter(&self) -> Option<&ErrorStateFilter> {
        self.kf.as_ref()
    }

    /// The IMU compensation currently applied.
    pub fn compensation(&self) -> &ImuCompensation {
        &self.comp
    }

    /// The other estimated parameters (antenna lever arm, odometer scale, time offset, user blocks).
    pub fn aux(&self) -> &AuxParams {
        &self.aux
    }

    /// The scale the navigator applies to the fixes' reported variances, estimated from the innovations
    /// (1 when the sigmas are honest or the estimate is off).
    pub fn fix_variance_scale(&self) -> f64 {
        self.fix_variance_scale
    }

    /// The compensated body angular rate of the latest IMU sample, rad/s (body FRD).
    pub fn body_rate_radps(&self) -> Vector3<f64> {
        self.comp.rate_radps(&self.raw_w_b)
    }

    /// Time of the latest IMU sample seen.
    pub fn imu_time(&self) -> Option<GpsTime> {
        self.last_raw.map(|s| s.t_end)
    }

    /// The INS state (IMU point) at GNSS time: the current state, whose time is the IMU time tag `t`,
    /// moved to the event that GNSS time-tags `t`, which happened at IMU time `t - dt` with `dt` the time
    /// offset estimate ([`AuxParams::time_offset_s`]). Second order in `dt`, as the GNSS position model
    /// predicts a fix: `r - v dt + a dt^2 / 2`, `v - a dt`, attitude turned back by the body rate
    /// `C (I - [w dt x])`. The state itself when the offset is zero. Its `time` stays `t`: it is the state
    /// at GNSS time `t`.
    pub fn state_at_gnss_time(&self) -> Option<NavState> {
        let s = *self.state()?;
        let dt = self.aux.time_offset_s;
        if dt == 0.0 {
            return Some(s);
        }
        let w = self.comp.rate_radps(&self.raw_w_b);
        let f = self.comp.specific_force_mps2(&self.raw_f_b);
        let a = s.acceleration_e_mps2(&f);
        let mut out = s;
        out.pos_e_m = s.pos_e_m - s.vel_e_mps * dt + a * (0.5 * dt * dt);
        out.vel_e_mps = s.vel_e_mps - a * dt;
        out.att_be = s.att_be * ins_core::attitude::rotation_from_vector(&(-w * dt));
        Some(out)
    }

    /// Where the antenna is according to the INS at GNSS time ([`Navigator::state_at_gnss_time`]), ECEF m.
    pub fn antenna_position_e_m(&self) -> Option<Vector3<f64>> {
        self.state_at_gnss_time().map(|s| s.pos_e_m + s.att_be * self.aux.lever_arm_b_m)
    }

    /// Integrate one raw IMU sample (body frame, before compensation). Observations pushed for the current
    /// epoch are applied first ([`Navigator::end_epoch`]). Duplicate and backwards time stamps are errors
    /// naming the sample; gaps up to `max_gap_s` are bridged by holding the previous rates; a longer gap is
    /// coasted on the mean of the rates on both sides and the filter restarts at the next fix (counted; the
    /// attitude, a heading still known, and the IMU calibration are kept: module docs).
    pub fn imu(&mut self, raw: &ImuSample) -> Result<(), NavError> {
        raw.validate()?;
        // The previous sample's compensated rates, for a coast across a gap.
        let (w_prev, f_prev) = (self.comp.rate_radps(&self.raw_w_b), self.comp.specific_force_mps2(&self.raw_f_b));
        if let Some(prev) = self.last_raw
            && raw.t_end <= prev.t_end
        {
            return Err(NavError::ImuTimeOrder { t_end: raw.t_end, previous: prev.t_end });
        }
        if !self.pending.is_empty() {
            self.end_epoch()?;
        }
        let comp = self.comp.apply(raw);
        self.push_raw_window(raw);
        let w_b = comp.dtheta_rad / raw.dt_s;
        self.rest.push(raw.dt_s, w_b, comp.dv_mps / raw.dt_s, self.cfg.static_window_s);
        // Before the biases are estimated, a rest measures the gyro bias (raw rates). The latest rest is kept
        // until it is used (at the heading seed or when the biases join); a new rest starts the sums again.
        if self.status != Status::Navigating {
            // The IMU alone cannot tell rest from a steady turn at constant acceleration: a GNSS speed must
            // say so too (as for a ZUPT).
            let at_rest =
                self.rest.at_rest(&self.cfg) && self.last_gnss_speed_mps.is_some_and(|v| v <= REST_GNSS_SPEED_MPS);
            if at_rest {
                if !self.rest_sums_open {
                    self.rest_sums = RestSums::default();
                }
                self.rest_sums.push(raw.dt_s, &(raw.dtheta_rad / raw.dt_s), &(raw.dv_mps / raw.dt_s));
            }
            self.rest_sums_open = at_rest;
        }
        let gap_s = self.mech.as_ref().map(|m| raw.t_start().seconds_since(m.state().time));
        if let Some(gap_s) = gap_s
            && gap_s > ins_core::continuity_tolerance_s(raw.dt_s)
        {
            if gap_s > self.cfg.max_gap_s {
                let (w_next, f_next) = (w_b, comp.dv_mps / raw.dt_s);
                self.reinitialise_after_gap(raw.t_start(), gap_s, [w_prev, w_next], [f_prev, f_next])?;
            } else if let (Some(mech), kf) = (self.mech.as_mut(), self.kf.as_mut()) {
                // Bridge: hold the current sample's rates over the gap.
                let bridge = ImuSample::from_rates(raw.t_start(), gap_s, w_b, comp.dv_mps / raw.dt_s)?;
                if let Some(kf) = kf {
                    kf.accumulate(mech.state(), &bridge)?;
                }
                mech.step(&bridge)?;
                self.counters.imu_gaps_bridged += 1;
            }
        }
        if let Some(mech) = self.mech.as_mut() {
            if let Some(kf) = self.kf.as_mut() {
                kf.accumulate(mech.state(), &comp)?;
            }
            mech.step(&comp)?;
            self.counters.imu_samples += 1;
        }
        self.last_raw = Some(*raw);
        Ok(())
    }

    /// The rate and specific force the measurement models read at an epoch: the means of the raw samples
    /// of the last [`NavConfig::context_window_s`] (at least the latest sample). A single sample of a
    /// vibrating consumer IMU (drive_0708 in motion: 0.5 m/s^2 and 6 deg/s rms per 100 Hz sample about a
    /// 0.25 s mean) makes the acceleration a model reads, the time offset's regressor `-a`, noisy, which
    /// pulls the offset estimate towards zero (errors in the regressor). The mean lags by half the window
    /// (the compensation is linear, so compensating the mean is the mean of the compensated samples).
    fn push_raw_window(&mut self, raw: &ImuSample) {
        if self.raw_window.back().is_some_and(|p| raw.t_start().seconds_since(p.t_end) > self.cfg.max_gap_s) {
            self.raw_window.clear();
        }
        self.raw_window.push_back(*raw);
        while self.raw_window.len() > 1
            && self.raw_window.front().is_some_and(|p| raw.t_end.seconds_since(p.t_end) >= self.cfg.context_window_s)
        {
            self.raw_window.pop_front();
        }
        let (mut dth, mut dv, mut dt) = (Vector3::zeros(), Vector3::zeros(), 0.0);
        for s in &self.raw_window {
            dth += s.dtheta_rad;
            dv += s.dv_mps;
            dt += s.dt_s;
        }
        self.raw_w_b = dth / dt;
        self.raw_f_b = dv / dt;
    }

    /// Drop the filter after a gap too long to bridge; the INS coasts across the gap and goes on with the
    /// samples after it, and the next fix restarts the filter from the INS attitude and velocity then. The
    /// coast integrates the mean of the rates on both sides of the gap (exact for a rate that changes
    /// linearly); a rate that changes monotonically is off that by at most `|x1 - x0| T / 2`,
    /// which goes into the restart's attitude and velocity sigmas in quadrature with the filter's own
    /// before the gap (`rates`, `forces`: compensated body rad/s and m/s^2 before and after). The bias
    /// priors of the restart are the filter's sigmas before the gap: the calibration is kept with what it
    /// was known to.
    fn reinitialise_after_gap(
        &mut self,
        t_end: GpsTime,
        gap_s: f64,
        rates: [Vector3<f64>; 2],
        forces: [Vector3<f64>; 2],
    ) -> Result<(), NavError> {
        let before = self.solution();
        if let Some(kf) = self.kf.as_ref() {
            if let Ok(s) = kf.block_sigma(BlockId::GyroBias) {
                self.gyro_bias_sigma_radps = Vector3::new(s[0], s[1], s[2]);
            }
            if let Ok(s) = kf.block_sigma(BlockId::AccelBias) {
                self.accel_bias_sigma_mps2 = Vector3::new(s[0], s[1], s[2]);
            }
        }
        if let Some(m) = self.mech.as_mut() {
            // In steps of at most 0.1 s (a sample is at most 1 s; the steps keep the coning of a turn small).
            let steps = (gap_s / 0.1).ceil().max(1.0);
            let dt = gap_s / steps;
            let (w, f) = ((rates[0] + rates[1]) / 2.0, (forces[0] + forces[1]) / 2.0);
            let t_start = t_end.add_seconds(-gap_s);
            let coasted = (1..=steps as i64).all(|k| {
                ImuSample::from_rates(t_start.add_seconds(k as f64 * dt), dt, w, f).is_ok_and(|c| m.step(&c).is_ok())
            });
            self.resume = match before {
                Some(sol) if coasted && self.heading_known => {
                    let nav = *m.state();
                    let g = nav.geodetic();
                    // The coast's bound, turned into NED (tilts about N and E, heading about D).
                    let dw_n = earth::c_ne(g.lat_rad, g.lon_rad).transpose()
                        * (nav.att_be * ((rates[1] - rates[0]).abs() * (gap_s / 2.0)));
                    let dv = (forces[1] - forces[0]).abs().norm() * gap_s / 2.0;
                    let quad = |a: f64, b: f64| a.hypot(b);
                    Some(Resume {
                        sigma_att_ned_rad: sol.sigma_att_ned_rad.zip_map(&dw_n.abs(), quad),
                        vel_sigma_mps: quad(sol.sigma_vel_ned_mps.max(), dv),
                        navigating: self.status == Status::Navigating,
                    })
                }
                _ => None,
            };
        }
        if self.resume.is_none() {
            // Nothing to coast on: the next fix starts afresh (levelling, heading from the track).
            self.heading_known = false;
            self.mech = None;
        }
        self.kf = None;
        self.dd_start = None;
        self.fault = FaultState::default();
        self.prev_fix = None;
        self.status = Status::Initializing;
        self.track_diff.clear();
        self.nis_hist.clear();
        self.rest = RestDetector::default();
        self.counters.imu_gaps_reinitialised += 1;
        Ok(())
    }

    /// Queue an observation for the current epoch. It must be at the INS time (the end of the last IMU
    /// sample); values are checked now (an error names the field), the update happens at
    /// [`Navigator::end_epoch`].
    pub fn push(&mut self, obs: Observation) -> Result<(), NavError> {
        let kind = obs.kind();
        self.counters.bump(kind).offered += 1;
        let checked = self.check_observation(&obs);
        if checked.is_err() {
            self.counters.bump(kind).refused += 1;
        }
        checked?;
        self.pending.push(obs);
        Ok(())
    }

    fn check_observation(&self, obs: &Observation) -> Result<(), NavError> {
        let time = obs.time();
        match obs {
            Observation::Position(fix) => check_fix(fix)?,
            Observation::Velocity { vel_ned_mps, sigma_ned_mps, .. } => {
                let bad = |field: &'static str, value: f64, reason: &'static str| NavError::BadMeasurement {
                    what: "GNSS velocity",
                    time,
                    field,
                    value,
                    reason,
                };
                for v in vel_ned_mps.iter() {
                    if !v.is_finite() || v.abs() > MAX_GNSS_SPEED_MPS {
                        return Err(bad("velocity", *v, "not finite or faster than 2 km/s"));
                    }
                }
                for v in sigma_ned_mps.iter() {
                    if !v.is_finite() || *v <= 0.0 {
                        return Err(bad("sigma", *v, "a velocity sigma must be finite and positive"));
                    }
                }
            }
            Observation::Wheel(w) => {
                if !w.speed_mps.is_finite() || w.speed_mps.abs() > 200.0 {
                    return Err(NavError::BadMeasurement {
                        what: "wheel speed",
                        time,
                        field: "speed",
                        value: w.speed_mps,
                        reason: "not finite or beyond 200 m/s",
                    });
                }
            }
            Observation::Carrier { .. } | Observation::Model { .. } | Observation::Nhc { .. } => {}
        }
        // Before the first fix only a fix at the end of an IMU sample can start the navigator; anything else
        // is not used (not an error).
        let ins_time = match &self.mech {
            Some(m) => m.state().time,
            None => return Ok(()),
        };
        if ins_time != time {
            return Err(NavError::NotAtEpoch {
                what: obs.kind().as_str(),
                time,
                ins_time,
                late_s: ins_time.seconds_since(time),
            });
        }
        Ok(())
    }

    /// Apply the observations pushed for this epoch, in the canonical order (position, velocity, carrier,
    /// wheel, user models, NHC; ZUPT after a position while at rest), and say what became of each.
    pub fn end_epoch(&mut self) -> Result<EpochReport, NavError> {
        let mut obs = std::mem::take(&mut self.pending);
        obs.sort_by_key(Observation::rank);
        let mut report = EpochReport::default();
        let has_velocity = obs.iter().any(|o| matches!(o, Observation::Velocity { .. }));
        // The rest gate of the ZUPT (after the position) reads this epoch's receiver speed, not the last one.
        if let Some(Observation::Velocity { vel_ned_mps, .. }) =
            obs.iter().find(|o| matches!(o, Observation::Velocity { .. }))
        {
            self.last_gnss_speed_mps = Some(vel_ned_mps.xy().norm());
        }
        for o in obs {
            let kind = o.kind();
            let outcome = match o {
                Observation::Position(fix) => {
                    let prev = self.prev_fix;
                    let out = self.apply_position(&fix)?;
                    if out.used() && self.cfg.zupt_sigma_mps.is_some() {
                        let z = self.zupt_if_at_rest()?;
                        if let Some(z) = z {
                            report.outcomes.push((MeasurementKind::Zupt, z));
                        }
                    }
                    if !has_velocity {
                        self.track_from_fixes(&fix, prev)?;
                    }
                    out
                }
                Observation::Velocity { time, vel_ned_mps, sigma_ned_mps } => {
                    self.apply_velocity(time, &vel_ned_mps, &sigma_ned_mps, true, 0.0)?
                }
                Observation::Carrier { obs, select } => self.apply_carrier(obs, select.as_deref())?,
                Observation::Wheel(w) => self.apply_wheel(&w)?,
                Observation::Model { model, .. } => {
                    if self.moving_or_aligned() {
                        self.update(kind, model.as_ref(), self.cfg.robust.gate())?
                    } else {
                        Outcome::NotUsed
                    }
                }
                Observation::Nhc { .. } => self.apply_nhc()?,
            };
            if outcome == Outcome::NotUsed {
                self.counters.bump(kind).not_used += 1;
            }
            report.outcomes.push((kind, outcome));
        }
        self.maybe_validate()?;
        self.last_report = report.clone();
        Ok(report)
    }

    fn moving_or_aligned(&self) -> bool {
        matches!(self.status, Status::Aligning | Status::Navigating)
    }

    /// The context a model is evaluated in.
    fn measurement_of(&self, model: &dyn MeasurementModel) -> Option<Result<Measurement, gnss_obs::Error>> {
        let (kf, mech) = (self.kf.as_ref()?, self.mech.as_ref()?);
        let ctx = ModelContext {
            nav: mech.state(),
            compensation: &self.comp,
            raw_omega_ib_b_radps: self.raw_w_b,
            raw_f_ib_b_mps2: self.raw_f_b,
            aux: &self.aux,
            layout: kf.layout(),
        };
        Some(model.measurement(&ctx))
    }

    /// The one measurement path: form the model's measurement, update with the gate, count, close the loop.
    fn update(&mut self, kind: MeasurementKind, model: &dyn MeasurementModel, gate: Gate) -> Result<Outcome, NavError> {
        match self.measurement_of(model) {
            None => Ok(Outcome::NotUsed),
            Some(Err(e)) => {
                self.counters.bump(kind).refused += 1;
                Ok(Outcome::Refused(e.to_string()))
            }
            Some(Ok(m)) => self.apply_measurement(kind, &m, gate),
        }
    }

    /// Update with a formed measurement, count it, close the loop if it was used.
    fn apply_measurement(&mut self, kind: MeasurementKind, m: &Measurement, gate: Gate) -> Result<Outcome, NavError> {
        let Some(kf) = self.kf.as_mut() else { return Ok(Outcome::NotUsed) };
        let rep = kf.update(m, gate)?;
        let c = self.counters.bump(kind);
        let outcome = if rep.rejected {
            c.rejected += 1;
            Outcome::Rejected { nis: rep.nis }
        } else if gate == Gate::None {
            c.ungated += 1;
            Outcome::Ungated
        } else {
            if rep.weight < 1.0 {
                c.downweighted += 1;
            } else {
                c.applied += 1;
            }
            Outcome::Applied { weight: rep.weight, nis: rep.nis }
        };
        if outcome.used() {
            self.close_loop()?;
        }
        Ok(outcome)
    }

    /// Levelled roll and pitch from the mean specific force at rest, or level if the vehicle moves.
    fn levelled(&self) -> (f64, f64, bool) {
        if self.rest.at_rest(&self.cfg)
            && let Some(f) = self.rest.mean_f()
        {
            // f_b = -C_n^b g_n: roll = atan2(-f_y, -f_z), pitch = atan2(f_x, sqrt(f_y^2 + f_z^2)).
            return ((-f.y).atan2(-f.z), f.x.atan2((f.y * f.y + f.z * f.z).sqrt()), true);
        }
        (0.0, 0.0, false)
    }

    /// Use the latest rest's gyro bias ([`RestSums::gyro_bias`]): fused, per axis, with the compensation the
    /// navigator applies now and its prior sigma (inverse-variance weights), so that an IMU whose turn-on
    /// bias is already small (a tactical grade, against the Earth-rate ambiguity of about 11 deg/h at
    /// mid-latitudes) keeps its prior, and a MEMS gyro of hundreds of deg/h starts from what it measured at
    /// rest instead of from zero with that sigma. The sums are used once.
    fn use_rest_gyro_bias(&mut self) -> Result<(), NavError> {
        let sums = std::mem::take(&mut self.rest_sums);
        self.rest_sums_open = false;
        // A rest shorter than the detector's own window is a pause in motion, not a rest (a car creeping at
        // a junction gives a few samples of seemingly still rates); and the scatter of fewer than 30 samples
        // is no estimate of the noise of their mean.
        if sums.span_s < self.cfg.static_window_s || sums.n < 30 {
            return Ok(());
        }
        let Some(lat_rad) = self.state().map(|s| s.geodetic().lat_rad) else { return Ok(()) };
        let Some((m, var_m)) = sums.gyro_bias(lat_rad, &self.cfg.imu.gyro_arw_rad_per_sqrt_s) else { return Ok(()) };
        let (b0, var0) =
            (self.comp.gyro_bias_radps, self.gyro_bias_sigma_radps.component_mul(&self.gyro_bias_sigma_radps));
        let var = var0.zip_map(&var_m, |a, b| a * b / (a + b));
        let mut comp = self.comp;
        for k in 0..3 {
            comp.gyro_bias_radps[k] = b0[k] + (m[k] - b0[k]) * var0[k] / (var0[k] + var_m[k]);
        }
        comp.refresh()?;
        self.comp = comp;
        self.gyro_bias_sigma_radps = var.map(f64::sqrt);
        self.rest_gyro_bias = Some(Estimate { value: m, sigma: var_m.map(f64::sqrt) });
        Ok(())
    }

    /// The layout settings. With `consider_biases` (the 9-state phase, where the biases are not estimated)
    /// the attitude and velocity noise also cover the unestimated turn-on biases: a constant bias `b` grows
    /// the error by `b t`, which a random walk of PSD `b^2 * 1 s` matches over the 1 s filter interval.
    /// Without it a 10 mg accelerometer bias drives the 9-state filter off the fixes.
    fn layout_config(
        &self,
        pos_sigma_m: f64,
        vel_sigma_mps: f64,
        consider_biases: bool,
    ) -> Result<LayoutConfig, NavError> {
        let imu = &self.cfg.imu;
        let sq = |v: &Vector3<f64>| v.component_mul(v);
        // The bias priors: the model's turn-on sigmas, or what a rest or the filter before a gap left.
        let (mut gyro_bias, mut accel_bias) = (imu.gyro_bias, imu.accel_bias);
        gyro_bias.sigma = self.gyro_bias_sigma_radps;
        accel_bias.sigma = self.accel_bias_sigma_mps2;
        let (ga, va) = if consider_biases {
            (sq(&gyro_bias.sigma), sq(&accel_bias.sigma))
        } else {
            (Vector3::zeros(), Vector3::zeros())
        };
        Ok(LayoutConfig::new(pos_sigma_m, vel_sigma_mps, Vector3::repeat(0.01), 0.0, 0.0)?
            .with_white_noise_per_axis(sq(&imu.gyro_arw_rad_per_sqrt_s) + ga, sq(&imu.accel_vrw_mps_per_sqrt_s) + va)?
            .with_biases(gyro_bias, accel_bias)
            .with_gyro_z_column(imu.gyro_z_column)
            .with_scale_factors(imu.gyro_scale, imu.accel_scale))
    }

    fn extra_blocks(&self) -> Result<Vec<Arc<dyn StateBlock>>, NavError> {
        let mut v: Vec<Arc<dyn StateBlock>> = Vec::new();
        if let Some(m) = self.cfg.odometer_scale {
            v.push(Arc::new(ParamBlock::odometer_scale(m)?));
        }
        if let Some(m) = self.cfg.lever_arm_state {
            v.push(Arc::new(ParamBlock::lever_arm(m)?));
        }
        let cal = &self.cfg.calibration;
        if let Some(m) = cal.time_offset {
            v.push(Arc::new(ParamBlock::time_offset(m)?));
        }
        if let Some(m) = cal.mounting {
            v.push(Arc::new(ParamBlock::mounting(m)?));
        }
        if let Some(m) = cal.wheel_lever_arm {
            v.push(Arc::new(ParamBlock::wheel_lever_arm(m)?));
        }
        if let Some(m) = cal.wheel_latency {
            v.push(Arc::new(ParamBlock::wheel_latency(m)?));
        }
        let all = [[true; 3]; 3];
        if let Some(m) = self.cfg.gyro_matrix_state {
            v.push(Arc::new(MatrixBlock::new(BlockId::GyroMatrix, Sensor::Gyro, all, m)?));
        }
        if let Some(m) = self.cfg.accel_matrix_state {
            v.push(Arc::new(MatrixBlock::new(BlockId::AccelMatrix, Sensor::Accel, all, m)?));
        }
        Ok(v)
    }

    /// (Re)start the filter at an antenna fix with the given attitude and velocity.
    fn start(
        &mut self,
        time: GpsTime,
        antenna: &Geodetic,
        sigma_ned_m: &Vector3<f64>,
        sp: StartPoint,
    ) -> Result<(), NavError> {
        let mut nav = NavState::from_geodetic(time, antenna, &sp.vel_ned, &sp.euler);
        nav.pos_e_m -= nav.att_be * self.aux.lever_arm_b_m;
        // Attitude sigma in NED rotated to ECEF (correlated there: ECEF axes mix tilt and heading).
        let c_ne = earth::c_ne(antenna.lat_rad, antenna.lon_rad);
        let p_e = c_ne * Matrix3::from_diagonal(&sp.sigma_rph.component_mul(&sp.sigma_rph)) * c_ne.transpose();
        let pos_sigma = sigma_ned_m.max().max(self.cfg.position_sigma_floor_m) * self.cfg.position_sigma_scale.max(1.0);
        let set = match self.cfg.alignment {
            AlignmentMode::NineFirst if !sp.full_set => StateSet::Nav9,
            _ => self.cfg.state_set,
        };
        let lc = self.layout_config(pos_sigma, sp.vel_sigma_mps, set == StateSet::Nav9)?;
        let mut blocks = lc.blocks(set)?;
        if set != StateSet::Nav9 {
            blocks.extend(self.extra_blocks()?);
        }
        let mut kf = ErrorStateFilter::new(StateLayout::new(blocks)?, self.cfg.filter)?;
        let (o, _) =
            kf.layout().range(BlockId::Attitude).ok_or(ins_kf::Error::UnknownBlock { block: BlockId::Attitude })?;
        let mut p = kf.covariance().clone();
        p.view_mut((o, o), (3, 3)).copy_from(&p_e);
        kf.set_covariance(p)?;
        self.mech = Some(Mechanizer::new(nav)?);
        self.kf = Some(kf);
        self.correlate_time_offset()?;
        self.dd_start = None;
        self.fault = FaultState::default();
        self.last_residual_ned = None;
        self.last_post_fit = None;
        self.last_innovation_ned = None;
        self.fix_nis_window.clear();
        self.status = if !self.heading_known {
            // Without a heading the navigator holds position only; it still counts as initialising.
            Status::Initializing
        } else if set == StateSet::Nav9 {
            Status::Aligning
        } else {
            Status::Navigating
        };
        Ok(())
    }

    /// The start point at the first fix (or after a long IMU gap).
    fn first_start_point(&mut self) -> StartPoint {
        let d = std::f64::consts::PI / 180.0;
        if let Some((r, nav)) = self.resume.take().zip(self.state().copied()) {
            // After a gap too long to bridge: the attitude and velocity coasted across it, with the filter's
            // sigmas and the coast's bound. A heading still known to the re-seed threshold is kept, with the
            // full state set at once (it was validated before the gap, and the biases keep their estimates);
            // otherwise, moving, it is taken from the track again at the next GNSS velocity, and standing, it
            // is kept and validated again.
            let g = nav.geodetic();
            let vel_ned = earth::c_ne(g.lat_rad, g.lon_rad).transpose() * nav.vel_e_mps;
            let s = r.sigma_att_ned_rad;
            let kept = s.z <= self.cfg.reseed_heading_rad;
            self.heading_known = kept
                || self.last_gnss_speed_mps.is_none_or(|v| v < self.cfg.track_min_speed_mps)
                || !matches!(self.cfg.heading, HeadingInit::GnssVelocity { .. });
            return StartPoint {
                euler: nav.euler(),
                sigma_rph: Vector3::new(s.x, s.y, if kept { s.z } else { s.z.max(30.0 * d) }),
                vel_ned,
                vel_sigma_mps: r.vel_sigma_mps,
                full_set: kept && r.navigating,
            };
        }
        let (roll, pitch, levelled) = self.levelled();
        let tilt = if levelled { 0.5 * d } else { 5.0 * d };
        let (vel_ned, vel_sigma_mps) = self.cfg.initial.velocity_ned_mps.unwrap_or((Vector3::zeros(), 0.5));
        if let Some((e, s)) = self.cfg.initial.attitude {
            self.heading_known = true;
            return StartPoint { euler: e, sigma_rph: s, vel_ned, vel_sigma_mps, full_set: false };
        }
        let (heading, heading_sigma) = match self.cfg.heading {
            HeadingInit::Given { heading_rad, sigma_rad } => {
                self.heading_known = true;
                (heading_rad, sigma_rad)
            }
            HeadingInit::GnssVelocity { .. } => (0.0, std::f64::consts::PI),
        };
        StartPoint {
            euler: Euler::new(roll, pitch, heading),
            sigma_rph: Vector3::new(tilt, tilt, heading_sigma),
            vel_ned,
            vel_sigma_mps,
            full_set: false,
        }
    }

    /// A GNSS position fix: initialises the navigator at the first fix; afterwards a robustly weighted
    /// update, with the fault bridge and re-anchoring (module docs).
    fn apply_position(&mut self, fix: &GnssFix) -> Result<Outcome, NavError> {
        let kind = MeasurementKind::Position;
        // No filter: the first fix, or the first after an IMU gap too long to bridge (the INS may be coasting).
        if self.kf.is_none() {
            let Some(last) = self.last_raw else { return Ok(Outcome::NotUsed) };
            if last.t_end != fix.time {
                // The navigator starts at an IMU sample end; the fix must be at that time.
                self.counters.bump(kind).refused += 1;
                return Ok(Outcome::Refused(format!(
                    "first fix at {} is not at the end of an IMU sample ({})",
                    fix.time, last.t_end
                )));
            }
            let sp = self.first_start_point();
            self.start(fix.time, &fix.position, &fix.sigma_ned_m, sp)?;
            self.counters.bump(kind).ungated += 1;
            self.prev_fix = Some((fix.time, fix.position.to_ecef(), fix.sigma_ned_m));
            return Ok(Outcome::Ungated);
        }
        let base_sigma =
            (fix.sigma_ned_m * self.cfg.position_sigma_scale).map(|s| s.max(self.cfg.position_sigma_floor_m));
        let sigma = base_sigma * self.fix_variance_scale.sqrt();
        let model = GnssPosition::new(FixPosition::Geodetic(fix.position), sigma, self.aux.lever_arm_b_m)?;
        let m = match self.measurement_of(&model) {
            None => return Ok(Outcome::NotUsed),
            Some(Err(e)) => {
                self.counters.bump(kind).refused += 1;
                return Ok(Outcome::Refused(e.to_string()));
            }
            Some(Ok(m)) => m,
        };
        // While the heading is unknown, hold the solution to the fixes without a gate, within reach (10 km):
        // a wrong fix that far off is refused whatever the filter thinks.
        let within_reach = m.innovation.amax() < MAX_UNGATED_INNOVATION_M;
        let c_en = earth::c_ne(fix.position.lat_rad, fix.position.lon_rad).transpose();
        let dz_ned = c_en * Vector3::new(m.innovation[0], m.innovation[1], m.innovation[2]);
        // The fault detector judges the fix against the run it may belong to: while a fix fault is open (a
        // run that began with a jump), a fix nearer the run's offset than the INS prediction is one more fix
        // of the fault, whatever the gate would say of it (the covariance may have grown while coasting, or
        // have been opened by the adaptation, until a 30 m fault looks like a 5 sigma fix).
        let in_fault = self.fault.jump && self.fault.since.is_some();
        let fault_offset = (!self.fault.innovations.is_empty())
            .then(|| self.fault.innovations.iter().sum::<Vector3<f64>>() / self.fault.innovations.len() as f64);
        let belongs_to_fault = in_fault && fault_offset.is_some_and(|o| (dz_ned - o).norm() < dz_ned.norm());
        // Only once the heading is validated: while aligning the INS is the one that jumps (a heading
        // pulled in, re-seeded).
        let jump = self.status == Status::Navigating && self.is_jump(&dz_ned, &sigma, &c_en);
        // The onset of a fault where the fixes are noisy (metres): a fix the gate would down-weight whose
        // innovation jumped opens a fault run instead of pulling the solution.
        let onset = !in_fault
            && jump
            && self.position_covariance_ned(&c_en).is_some_and(|p| {
                let s = p + Matrix3::from_diagonal(&sigma.component_mul(&sigma));
                s.cholesky()
                    .is_some_and(|c| dz_ned.dot(&c.solve(&dz_ned)) / 3.0 > self.cfg.robust.downweight_from.powi(2))
            });
        let gate = if self.status == Status::Initializing && within_reach {
            Gate::None
        } else if belongs_to_fault || onset {
            REJECT_ALL
        } else {
            self.cfg.robust.gate()
        };
        // Adaptation only on what the fault detector lets through: an open fault does not fade the covariance.
        if self.cfg.robust.adapt_noise && gate != Gate::None && !in_fault {
            self.fade_if_overconfident()?;
        }
        let mut outcome = self.apply_measurement(kind, &m, gate)?;
        let r_fix = fix.position.to_ecef();
        if let Outcome::Rejected { .. } = outcome
            && in_fault
            && !belongs_to_fault
        {
            // The fixes came back to the INS: the fault is over. What is left between them is the INS's own
            // drift over the fault (its covariance did not cover it): a new run, judged as a drift.
            self.end_fault()?;
            self.counters.faults_ended += 1;
            self.last_innovation_ned = Some(dz_ned);
        }
        match &outcome {
            Outcome::Rejected { nis } => {
                self.push_nis(f64::INFINITY);
                self.last_residual_ned = None;
                // A jump is judged only against an INS just anchored to a fix it used: after a rejection the
                // INS may be the one that is off.
                self.last_post_fit = None;
                if self.fault.since.is_none() {
                    // The onset: a jump of the fixes (`is_jump`), or the INS drifting off them (an optimistic
                    // IMU model), which the fixes must pull back.
                    self.fault.jump = jump;
                    self.fault.since = Some(fix.time);
                    if self.fault.jump {
                        self.counters.faults_detected += 1;
                    }
                }
                // A fix of a fault says nothing of the noise; one the filter drifted off does (an
                // overconfident filter is what fading is for).
                if !self.fault.jump {
                    self.push_fix_nis(nis / 3.0);
                }
                self.fault.count += 1;
                self.fault.innovations.push(dz_ned);
                self.fault.times.push(fix.time);
                let since = self.fault.since.unwrap_or(fix.time);
                let reanchor = if self.fault.jump {
                    self.bridge_rejected_fix(r_fix, &sigma)?;
                    // After the fault window the fixes are taken as real once they agree among themselves:
                    // the run's last seconds show one offset (the whole run need not: the INS drifts while
                    // it coasts). Past twice the window the INS has coasted too long to be trusted against
                    // any fixes: re-anchored whatever the spread.
                    let elapsed_s = fix.time.seconds_since(since);
                    let tail = self.fault.times.iter().filter(|t| fix.time.seconds_since(**t) <= FAULT_TAIL_S).count();
                    let recent = &self.fault.innovations[self.fault.innovations.len() - tail..];
                    (elapsed_s >= self.cfg.robust.fault_window_s && consistent_offset(recent, &sigma))
                        || elapsed_s >= 2.0 * self.cfg.robust.fault_window_s
                } else {
                    // The INS drifted off (its covariance was too small): once three fixes in a row agree on
                    // the offset (multipath scatters, a drift does not), open the position covariance to it.
                    self.fault.count >= 3 && consistent_offset(&self.fault.innovations, &sigma)
                };
                if reanchor && within_reach {
                    outcome = self.reanchor(&m, &c_en.transpose(), &sigma)?;
                    self.last_innovation_ned = None;
                    self.last_residual_ned = None;
                }
            }
            Outcome::Applied { weight, nis } => {
                self.record_post_fit(&model, &sigma, &c_en);
                self.push_nis(nis / 3.0);
                self.push_fix_nis(nis / 3.0);
                if in_fault {
                    // The fixes came back to the INS within the gate: the fault is over.
                    self.counters.faults_ended += 1;
                }
                self.end_fault()?;
                self.last_innovation_ned = Some(dz_ned);
                if self.cfg.robust.adapt_noise && self.status != Status::Initializing && *weight > 0.0 {
                    self.adapt_fix_noise(fix, &model, &dz_ned, &base_sigma)?;
                }
            }
            Outcome::Ungated => {
                self.end_fault()?;
                self.record_post_fit(&model, &sigma, &c_en);
            }
            _ => {}
        }
        self.prev_fix = Some((fix.time, r_fix, fix.sigma_ned_m));
        Ok(outcome)
    }

    /// Fading memory when the filter is overconfident: if the median NIS per degree of freedom of the last
    /// fixes is more than three times what a consistent filter gives, the covariance is scaled up (by
    /// at most 2 per epoch) before the next update. An IMU noise model that is too optimistic makes the covariance
    /// collapse and the gate starve the filter; this lets the fixes back in. A consistent filter (median
    /// near 0.79) is left alone, so a tuned run is unchanged.
    fn fade_if_overconfident(&mut self) -> Result<(), NavError> {
        if self.fix_nis_window.len() < FADING_WINDOW / 2 {
            return Ok(());
        }
        let ratio = median(&self.fix_nis_window) / MEDIAN_NIS_PER_DOF_3;
        if ratio <= FADING_RATIO {
            return Ok(());
        }
        let Some(kf) = self.kf.as_mut() else { return Ok(()) };
        let lambda = (ratio / FADING_RATIO).min(2.0);
        let p = kf.covariance() * lambda;
        kf.set_covariance(p)?;
        self.counters.fadings += 1;
        // The window describes the old covariance: start it again.
        self.fix_nis_window.clear();
        Ok(())
    }

    /// A rejected fix: the change since the previous rejected fix (antenna, ECEF) measures the position
    /// change, since a constant fault cancels in it; then a clone for the next one.
    fn bridge_rejected_fix(&mut self, r_fix_e: Vector3<f64>, sigma_ned_m: &Vector3<f64>) -> Result<(), NavError> {
        let Some(nav) = self.state().copied() else { return Ok(()) };
        let lever = self.aux.lever_arm_b_m;
        if let Some((r_prev, sig_prev, nav_prev)) = self.fault.clone.take()
            && self.kf.as_ref().is_some_and(|k| k.layout().contains(BlockId::PositionClone(FIX_CLONE_TAG)))
        {
            let predicted = (nav.pos_e_m + nav.att_be * lever) - (nav_prev.pos_e_m + nav_prev.att_be * lever);
            let dz = predicted - (r_fix_e - r_prev);
            let g = nav.geodetic();
            let c = earth::c_ne(g.lat_rad, g.lon_rad);
            let var = sigma_ned_m.component_mul(sigma_ned_m) + sig_prev.component_mul(&sig_prev);
            let r = c * Matrix3::from_diagonal(&var) * c.transpose();
            let m = Measurement {
                label: "fix-displacement",
                innovation: DVector::from_column_slice(dz.as_slice()),
                jacobian: vec![
                    (BlockId::Position, DMatrix::identity(3, 3)),
                    (BlockId::PositionClone(FIX_CLONE_TAG), -DMatrix::identity(3, 3)),
                ],
                noise_cov: DMatrix::from_fn(3, 3, |i, j| r[(i, j)]),
            };
            // The clone's correction is fed back in close_loop, through `fault.clone` (restored first).
            self.fault.clone = Some((r_prev, sig_prev, nav_prev));
            self.counters.bump(MeasurementKind::FixDisplacement).offered += 1;
            self.apply_measurement(MeasurementKind::FixDisplacement, &m, self.cfg.robust.gate())?;
            self.fault.clone = None;
        }
        self.drop_clone(FIX_CLONE_TAG)?;
        if let Some(kf) = self.kf.as_mut() {
            kf.clone_position(FIX_CLONE_TAG)?;
        }
        let nav = self.state().copied().unwrap_or(nav);
        self.fault.clone = Some((r_fix_e, *sigma_ned_m, nav));
        Ok(())
    }

    fn end_fault(&mut self) -> Result<(), NavError> {
        if self.fault.since.is_some() || self.fault.clone.is_some() {
            self.fault = FaultState::default();
            self.drop_clone(FIX_CLONE_TAG)?;
        }
        Ok(())
    }

    /// A persistent, consistent offset: the fixes have moved for good (a receiver re-converging). The
    /// position covariance is opened to the offset and the fix applied without the gate.
    fn reanchor(
        &mut self,
        m: &Measurement,
        c_ne: &Matrix3<f64>,
        sigma_ned_m: &Vector3<f64>,
    ) -> Result<Outcome, NavError> {
        let Some(kf) = self.kf.as_mut() else { return Ok(Outcome::NotUsed) };
        let (o, _) =
            kf.layout().range(BlockId::Position).ok_or(ins_kf::Error::UnknownBlock { block: BlockId::Position })?;
        let dz_ned = c_ne.transpose() * Vector3::new(m.innovation[0], m.innovation[1], m.innovation[2]);
        let var = dz_ned.component_mul(&dz_ned) + sigma_ned_m.component_mul(sigma_ned_m);
        let pe = c_ne * Matrix3::from_diagonal(&var) * c_ne.transpose();
        // The rate at which the innovations of the run changed is the INS velocity error while it drifted
        // off the fixes (zero for a step of the fixes): the velocity variance is opened by its square too,
        // else a velocity the filter is sure of keeps the INS running away after the position is re-anchored.
        let f = &self.fault;
        let rate = match (f.innovations.first(), f.innovations.last(), f.times.first(), f.times.last()) {
            (Some(a), Some(b), Some(ta), Some(tb)) if tb.seconds_since(*ta) > 0.0 => (b - a) / tb.seconds_since(*ta),
            _ => Vector3::zeros(),
        };
        let mut p = kf.covariance().clone();
        for i in 0..p.nrows() {
            for k in o..o + 3 {
                p[(i, k)] = 0.0;
                p[(k, i)] = 0.0;
            }
        }
        p.view_mut((o, o), (3, 3)).copy_from(&pe);
        if let Some((ov, _)) = kf.layout().range(BlockId::Velocity) {
            let pv = c_ne * Matrix3::from_diagonal(&rate.component_mul(&rate)) * c_ne.transpose();
            let v = p.view((ov, ov), (3, 3)) + pv;
            p.view_mut((ov, ov), (3, 3)).copy_from(&v);
        }
        kf.set_covariance(p)?;
        self.end_fault()?;
        self.counters.reanchors += 1;
        self.apply_measurement(MeasurementKind::Position, m, Gate::None)
    }

    fn drop_clone(&mut self, tag: u32) -> Result<(), NavError> {
        if let Some(kf) = self.kf.as_mut() {
            let id = BlockId::PositionClone(tag);
            if kf.layout().contains(id) {
                kf.drop_block(id)?;
            }
        }
        Ok(())
    }

    /// Without a receiver velocity: the velocity between this fix and the previous one (antenna, NED, at the
    /// interval's midpoint) for first motion, heading initialisation and validation. Never an update: it
    /// comes from the same fixes.
    fn track_from_fixes(
        &mut self,
        fix: &GnssFix,
        prev: Option<(GpsTime, Vector3<f64>, Vector3<f64>)>,
    ) -> Result<(), NavError> {
        let Some((t0, r0, s0)) = prev else { return Ok(()) };
        let dt = fix.time.seconds_since(t0);
        if !(dt > 0.0 && dt <= 2.5) {
            return Ok(());
        }
        let c_en = earth::c_ne(fix.position.lat_rad, fix.position.lon_rad).transpose();
        let v = c_en * (fix.position.to_ecef() - r0) / dt;
        let s = (s0.component_mul(&s0) + fix.sigma_ned_m.component_mul(&fix.sigma_ned_m)).map(f64::sqrt) / dt;
        if v.iter().any(|x| !x.is_finite() || x.abs() > MAX_GNSS_SPEED_MPS) {
            return Ok(());
        }
        // The change between fixes is the velocity at the interval's midpoint, dt / 2 ago.
        self.apply_velocity(fix.time, &v, &s, false, dt / 2.0).map(|_| ())
    }

    /// The fixes' noise from the data (a variance-component estimate of the scale of their reported
    /// variances, never below 1). The innovation of a fix holds the fix's noise and the INS error; the
    /// post-fit residual of the previous fix holds the same INS error (corrected by that fix) and the
    /// previous fix's noise: their difference is the two fixes' noise plus the INS error grown over one
    /// interval (small: centimetres over a second). So the scale learns the fix noise, not an optimistic IMU
    /// model (which the fading memory answers): a slow multiplicative update towards the scale that makes
    /// the median of the normalised difference per degree of freedom that of a consistent 3-row measurement.
    fn adapt_fix_noise(
        &mut self,
        fix: &GnssFix,
        model: &GnssPosition,
        dz_ned: &Vector3<f64>,
        base_sigma: &Vector3<f64>,
    ) -> Result<(), NavError> {
        let c_en = earth::c_ne(fix.position.lat_rad, fix.position.lon_rad).transpose();
        let Some(residual) = self.post_fit_residual_ned(model, &c_en) else { return Ok(()) };
        if let Some((t_prev, r_prev, s_prev)) = self.last_residual_ned
            && fix.time.seconds_since(t_prev) <= FIX_NOISE_MAX_INTERVAL_S
        {
            let d = dz_ned - r_prev;
            let var = base_sigma.component_mul(base_sigma) + s_prev.component_mul(&s_prev);
            let q = (0..3).map(|k| d[k] * d[k] / var[k]).sum::<f64>() / 3.0;
            let ratio = (q / self.fix_variance_scale / MEDIAN_NIS_PER_DOF_3).clamp(0.5, 2.0);
            self.fix_variance_scale = (self.fix_variance_scale * ratio.powf(0.05)).clamp(1.0, 100.0);
            self.counters.noise_adaptations += 1;
        }
        self.last_residual_ned = Some((fix.time, residual, *base_sigma));
        Ok(())
    }

    /// A position fix's innovation against the state as it is now (after its update: the post-fit residual),
    /// NED, m; `c_en` turns ECEF into NED at the fix.
    fn post_fit_residual_ned(&self, model: &GnssPosition, c_en: &Matrix3<f64>) -> Option<Vector3<f64>> {
        let after = self.measurement_of(model)?.ok()?;
        Some(c_en * Vector3::new(after.innovation[0], after.innovation[1], after.innovation[2]))
    }

    /// After a fix was used: its post-fit residual (NED, m), its sigmas and the position covariance (NED).
    fn record_post_fit(&mut self, model: &GnssPosition, sigma: &Vector3<f64>, c_en: &Matrix3<f64>) {
        let Some(residual) = self.post_fit_residual_ned(model, c_en) else { return };
        if let Some(p) = self.position_covariance_ned(c_en) {
            self.last_post_fit = Some((residual, *sigma, p));
        }
    }

    /// Whether a fix jumped against the INS: its innovation minus the post-fit residual of the last fix
    /// used is the two fixes' noise plus what the INS drifted since (the INS error at the last fix cancels),
    /// so its covariance is the two fixes' plus the growth of the position covariance since, however large
    /// that covariance is. A jump is beyond 5 sigma of that, and at least [`MIN_JUMP_M`].
    fn is_jump(&mut self, dz_ned: &Vector3<f64>, sigma: &Vector3<f64>, c_en: &Matrix3<f64>) -> bool {
        let Some((r_prev, s_prev, p_prev)) = self.last_post_fit else { return false };
        let Some(p_now) = self.position_covariance_ned(c_en) else { return false };
        let d = dz_ned - r_prev;
        let growth = (p_now - p_prev).map_diagonal(|x| x.max(0.0));
        let var = sigma.component_mul(sigma) + s_prev.component_mul(&s_prev) + growth;
        let nis = (0..3).map(|k| d[k] * d[k] / var[k]).sum::<f64>();
        d.norm() > MIN_JUMP_M && nis > 25.0
    }

    /// The position covariance, NED, m^2, propagated to now.
    fn position_covariance_ned(&mut self, c_en: &Matrix3<f64>) -> Option<Matrix3<f64>> {
        let kf = self.kf.as_mut()?;
        kf.propagate_covariance();
        let (o, _) = kf.layout().range(BlockId::Position)?;
        let p: Matrix3<f64> = kf.covariance().fixed_view::<3, 3>(o, o).into_owned();
        Some(c_en * p * c_en.transpose())
    }

    /// The fading test's window of fix NIS per degree of freedom.
    fn push_fix_nis(&mut self, nis_per_dof: f64) {
        self.fix_nis_window.push_back(nis_per_dof);
        while self.fix_nis_window.len() > FADING_WINDOW {
            self.fix_nis_window.pop_front();
        }
    }

    fn push_nis(&mut self, nis_per_dof: f64) {
        self.nis_hist.push_back(nis_per_dof);
        while self.nis_hist.len() > self.cfg.validation_epochs.max(1) {
            self.nis_hist.pop_front();
        }
    }

    /// Subtract the estimated errors from the INS, the IMU compensation and the parameters; reset.
    fn close_loop(&mut self) -> Result<(), NavError> {
        let (Some(kf), Some(mech)) = (self.kf.as_mut(), self.mech.as_mut()) else { return Ok(()) };
        // Pending clones hold the INS position at their epochs: their estimated errors are fed back into the
        // stored positions before the reset zeroes them.
        let dx = kf.error_state();
        let clone_dx = |tag: u32| {
            kf.layout().range(BlockId::PositionClone(tag)).map(|(o, _)| Vector3::new(dx[o], dx[o + 1], dx[o + 2]))
        };
        if let Some(start) = self.dd_start.as_mut()
            && let Some(d) = clone_dx(start.tag)
        {
            start.nav.pos_e_m -= d;
        }
        if let Some(p) = self.drift_start_e_m.as_mut()
            && let Some(d) = clone_dx(DRIFT_CLONE_TAG)
        {
            *p -= d;
        }
        if let Some((_, _, nav_prev)) = self.fault.clone.as_mut()
            && let Some(d) = clone_dx(FIX_CLONE_TAG)
        {
            nav_prev.pos_e_m -= d;
        }
        let mut nav = *mech.state();
        kf.apply_correction(&mut nav, &mut self.comp, &mut self.aux)?;
        mech.correct(nav)?;
        Ok(())
    }

    fn zupt_if_at_rest(&mut self) -> Result<Option<Outcome>, NavError> {
        let Some(sigma) = self.cfg.zupt_sigma_mps else { return Ok(None) };
        // The IMU detector alone cannot tell rest from a smooth constant acceleration: the GNSS speed, where
        // there is one, must say slow too.
        if !self.rest.at_rest(&self.cfg) || self.last_gnss_speed_mps.is_some_and(|v| v > REST_GNSS_SPEED_MPS) {
            return Ok(None);
        }
        self.counters.bump(MeasurementKind::Zupt).offered += 1;
        let out = self.update(MeasurementKind::Zupt, &Zupt::new(sigma)?, self.cfg.robust.gate())?;
        Ok(Some(out))
    }

    fn track_heading_sigma(&self) -> f64 {
        match self.cfg.heading {
            HeadingInit::GnssVelocity { sigma_rad, .. } => sigma_rad,
            HeadingInit::Given { .. } => TRACK_HEADING_SIGMA_RAD,
        }
    }

    /// The IMU's heading that an antenna velocity (NED, m/s) `age_s` old implies. A vehicle does not slip
    /// sideways: its IMU point moves along body x at speed `u`, and the antenna, at the lever arm `l`, with
    /// `u x_b + w x l`, whose direction is turned from body x by `atan2((w x l)_y, u + (w x l)_x)` (body
    /// axes; the tilt is ignored in this angle), so the heading is the track less that angle. A velocity
    /// `age_s` old (the midpoint of two fixes) saw the heading of then: the yaw rate (the body rate about the
    /// local vertical) times the age is added.
    fn heading_from_track(&self, vel_ned_mps: &Vector3<f64>, age_s: f64) -> f64 {
        let track = vel_ned_mps.y.atan2(vel_ned_mps.x);
        let w = self.comp.rate_radps(&self.raw_w_b);
        let wl = w.cross(&self.aux.lever_arm_b_m);
        // The antenna's speed is the hypotenuse: |v_a|^2 = (u + (w x l)_x)^2 + (w x l)_y^2.
        let slip = wl.y.atan2((vel_ned_mps.xy().norm_squared() - wl.y * wl.y).max(0.0).sqrt());
        let yaw_rate = self.state().map_or(w.z, |s| (s.q_ne().inverse() * s.att_be * w).z);
        wrap_pi(track - slip + yaw_rate * age_s)
    }

    /// A GNSS velocity (`as_update`: the receiver's; otherwise derived from the fixes): first motion,
    /// heading initialisation and validation; an update too if `use_gnss_velocity` and from the receiver.
    fn apply_velocity(
        &mut self,
        time: GpsTime,
        vel_ned_mps: &Vector3<f64>,
        sigma_ned_mps: &Vector3<f64>,
        as_update: bool,
        age_s: f64,
    ) -> Result<Outcome, NavError> {
        if self.mech.is_none() {
            return Ok(Outcome::NotUsed);
        }
        let speed = vel_ned_mps.xy().norm();
        let track = self.heading_from_track(vel_ned_mps, age_s);
        self.last_gnss_speed_mps = Some(speed);
        if speed >= self.cfg.track_min_speed_mps && self.first_motion.is_none() {
            self.first_motion = Some(time);
        }
        if !self.heading_known {
            if let HeadingInit::GnssVelocity { min_speed_mps, sigma_rad } = self.cfg.heading
                && speed >= min_speed_mps
            {
                let Some(nav) = self.state().copied() else { return Ok(Outcome::NotUsed) };
                let antenna = earth::ecef_to_geodetic(&(nav.pos_e_m + nav.att_be * self.aux.lever_arm_b_m));
                let sig = self.kf.as_ref().and_then(|k| k.block_sigma(BlockId::Position).ok()).unwrap_or(vec![1.0; 3]);
                self.heading_known = true;
                self.use_rest_gyro_bias()?;
                // Roll and pitch: keep what the INS has (levelled at rest and held by ZUPTs).
                let e = nav.euler();
                self.rest = RestDetector::default();
                let d = std::f64::consts::PI / 180.0;
                let tilt = if self.levelled().2 { 0.5 * d } else { 5.0 * d };
                let sp = StartPoint {
                    euler: Euler::new(e.roll_rad, e.pitch_rad, track),
                    sigma_rph: Vector3::new(tilt, tilt, sigma_rad),
                    vel_ned: *vel_ned_mps,
                    vel_sigma_mps: 0.5,
                    full_set: false,
                };
                self.start(time, &antenna, &Vector3::new(sig[0], sig[1], sig[2]), sp)?;
                if as_update {
                    self.counters.bump(MeasurementKind::Velocity).ungated += 1;
                }
                return Ok(Outcome::Ungated);
            }
            return Ok(Outcome::NotUsed);
        }
        if speed >= self.cfg.track_min_speed_mps {
            let h = self.state().map(|s| s.euler().heading_rad).unwrap_or(0.0);
            self.track_diff.push_back(wrap_pi(h - track).abs());
            while self.track_diff.len() > self.cfg.validation_epochs.max(1) {
                self.track_diff.pop_front();
            }
            // Still aligning and the heading has wandered off the track for the whole window (an unestimated
            // gyro bias of hundreds of deg/h does that in seconds; a given heading may simply be wrong): seed
            // it again from the track.
            if self.status == Status::Aligning
                && self.track_diff.len() >= self.cfg.validation_epochs.max(1)
                && median(&self.track_diff) > self.cfg.reseed_heading_rad
            {
                self.reseed_heading(time, track, vel_ned_mps)?;
            }
        }
        if as_update && self.cfg.use_gnss_velocity && self.moving_or_aligned() {
            let Some(nav) = self.state().copied() else { return Ok(Outcome::NotUsed) };
            let sigma = sigma_ned_mps.map(|s| s.max(self.cfg.velocity_sigma_floor_mps));
            let model =
                GnssVelocity::from_ned(*vel_ned_mps, &nav.geodetic(), sigma, self.aux.lever_arm_b_m, Vector3::zeros())?
                    .with_latency_s(self.cfg.velocity_latency_s)?;
            return self.update(MeasurementKind::Velocity, &model, self.cfg.robust.gate());
        }
        Ok(Outcome::NotUsed)
    }

    /// Set the heading to `heading_rad` and the velocity to the track's `vel_ned_mps`, keeping roll, pitch and
    /// position, with the heading variance of a track-derived heading and its correlations cleared.
    ///
    /// The INS velocity was integrated with the wrong heading, and so was the position: neither error is in
    /// the covariance, and a filter that keeps them rejects the fixes from then on (measured on the
    /// simulated drives from a 180 deg error: 10-76 % of the fixes used). So the velocity takes the track's
    /// (0.5 m/s sigma: the antenna's velocity, or the change between fixes, against the IMU point's) and the
    /// horizontal position variance grows by `(|v_ins - v_track| T)^2`, `T` the time since first motion or
    /// the previous re-seed: the most the wrong velocity can have moved the position since.
    fn reseed_heading(&mut self, time: GpsTime, heading_rad: f64, vel_ned_mps: &Vector3<f64>) -> Result<(), NavError> {
        let sigma_rad = self.track_heading_sigma();
        let since_s = self.reseeded_at.or(self.first_motion).map_or(0.0, |t| time.seconds_since(t)).max(1.0);
        let (Some(mech), Some(kf)) = (self.mech.as_mut(), self.kf.as_mut()) else { return Ok(()) };
        let mut nav = *mech.state();
        let e = nav.euler();
        let q_ne = nav.q_ne();
        let c_ne = q_ne.to_rotation_matrix().into_inner();
        let dv_mps = (c_ne.transpose() * nav.vel_e_mps - vel_ned_mps).xy().norm();
        nav.att_be = q_ne * Euler::new(e.roll_rad, e.pitch_rad, heading_rad).to_quaternion();
        nav.vel_e_mps = c_ne * vel_ned_mps;
        mech.correct(nav)?;
        let range = |b: BlockId| kf.layout().range(b).map(|r| r.0).ok_or(ins_kf::Error::UnknownBlock { block: b });
        let (o, ov, op) = (range(BlockId::Attitude)?, range(BlockId::Velocity)?, range(BlockId::Position)?);
        let mut p = kf.covariance().clone();
        // Attitude covariance: the tilt part kept, heading (about local down) replaced.
        let pa = c_ne.transpose() * p.fixed_view::<3, 3>(o, o) * c_ne;
        let pn =
            Matrix3::new(pa[(0, 0)], pa[(0, 1)], 0.0, pa[(1, 0)], pa[(1, 1)], 0.0, 0.0, 0.0, sigma_rad * sigma_rad);
        // Attitude and velocity: their correlations with everything else cleared (a principal submatrix of
        // a PSD matrix with new PSD diagonal blocks stays PSD).
        for b in [o, ov] {
            for i in 0..p.nrows() {
                for k in 0..3 {
                    if !(b..b + 3).contains(&i) {
                        p[(i, b + k)] = 0.0;
                        p[(b + k, i)] = 0.0;
                    }
                }
            }
        }
        p.fixed_view_mut::<3, 3>(o, o).copy_from(&(c_ne * pn * c_ne.transpose()));
        p.fixed_view_mut::<3, 3>(ov, ov).copy_from(&(Matrix3::identity() * 0.25));
        // Position: a PSD term added, horizontal only.
        let grow = (dv_mps * since_s).powi(2);
        let add = c_ne * Matrix3::from_diagonal(&Vector3::new(grow, grow, 0.0)) * c_ne.transpose();
        let pp = p.fixed_view::<3, 3>(op, op) + add;
        p.fixed_view_mut::<3, 3>(op, op).copy_from(&pp);
        kf.set_covariance(p)?;
        self.track_diff.clear();
        self.reseeded_at = Some(time);
        self.counters.heading_reseeds += 1;
        Ok(())
    }

    /// When the time-offset block comes in: the position and velocity so far were fitted to the fixes with
    /// the offset at its starting value, so what the fixes determined is the combination they see,
    /// `dr - v_a ddt` (and `dv - a ddt`), not `dr` alone. Without this the offset is born uncorrelated with a
    /// centimetre-level position: an along-track `v ddt` then looks impossible and the offset can only be
    /// learnt from accelerations, slowly and overconfidently (drive_0708: stuck at -0.03 s of -0.25 s). With
    /// prior variance `s^2`: `P_rr += v v^T s^2`, `P_r,dt = v s^2`, likewise velocity with the acceleration.
    fn correlate_time_offset(&mut self) -> Result<(), NavError> {
        let Some(nav) = self.state().copied() else { return Ok(()) };
        let w = self.comp.rate_radps(&self.raw_w_b);
        let f = self.comp.specific_force_mps2(&self.raw_f_b);
        let a = nav.acceleration_e_mps2(&f);
        let v_a = nav.point_velocity_e_mps(&self.aux.lever_arm_b_m, &w);
        let Some(kf) = self.kf.as_mut() else { return Ok(()) };
        let lay = kf.layout();
        let (Some((t, _)), Some((r, _)), Some((v, _))) =
            (lay.range(BlockId::TimeOffset), lay.range(BlockId::Position), lay.range(BlockId::Velocity))
        else {
            return Ok(());
        };
        let mut p = kf.covariance().clone();
        let s2 = p[(t, t)];
        for (o, g) in [(r, v_a), (v, a)] {
            for i in 0..3 {
                for j in 0..3 {
                    p[(o + i, o + j)] += g[i] * g[j] * s2;
                }
                p[(o + i, t)] += g[i] * s2;
                p[(t, o + i)] += g[i] * s2;
            }
        }
        // The cross term between position and velocity: both see the same offset.
        for i in 0..3 {
            for j in 0..3 {
                let x = v_a[i] * a[j] * s2;
                p[(r + i, v + j)] += x;
                p[(v + j, r + i)] += x;
            }
        }
        kf.set_covariance(p)?;
        Ok(())
    }

    fn maybe_validate(&mut self) -> Result<(), NavError> {
        if self.status != Status::Aligning || self.cfg.alignment != AlignmentMode::NineFirst {
            return Ok(());
        }
        let n = self.cfg.validation_epochs.max(1);
        let consistent = self.nis_hist.len() >= n && self.nis_hist.iter().sum::<f64>() / (n as f64) < 3.0;
        // Heading agreement over the window: the median, so that the sideslip of a tight turn or a noisy
        // low-speed track does not hold validation back indefinitely.
        let agree = self.track_diff.len() >= n && median(&self.track_diff) <= self.cfg.heading_tolerance_rad;
        if consistent && agree {
            // The full layout with the ordinary noise (no bias consideration any more), the 9 states'
            // covariance kept and the new blocks' priors (the gyro's narrowed by a rest since the seed).
            self.use_rest_gyro_bias()?;
            let lc = self.layout_config(1.0, 1.0, false)?;
            let mut all = lc.blocks(self.cfg.state_set)?;
            all.extend(self.extra_blocks()?);
            if let Some(kf) = self.kf.as_mut() {
                let mut grown = kf.clone();
                grown.expand(all[3..].to_vec())?;
                // Clones (drift, double differences, fix bridge) stay where they are: rebuild the layout
                // with the new navigation noise, the clones after the new blocks.
                let mut blocks = all;
                for s in grown.layout().slots() {
                    if matches!(s.block.id(), BlockId::PositionClone(_)) {
                        blocks.push(s.block.clone());
                    }
                }
                let order: Vec<BlockId> = blocks.iter().map(|b| b.id()).collect();
                let p = reorder(&grown, &order)?;
                let mut full = ErrorStateFilter::new(StateLayout::new(blocks)?, self.cfg.filter)?;
                full.set_covariance(p)?;
                *kf = full;
            }
            self.correlate_time_offset()?;
            self.status = Status::Navigating;
        }
        Ok(())
    }

    fn apply_wheel(&mut self, w: &OdometerSpeed) -> Result<Outcome, NavError> {
        if !self.moving_or_aligned() {
            return Ok(Outcome::NotUsed);
        }
        let model = WheelSpeed::new(w.speed_mps, self.cfg.wheel_sigma_mps, self.cfg.wheel_lever_b_m, Vector3::zeros())?;
        self.update(MeasurementKind::Wheel, &model, self.cfg.robust.gate())
    }

    fn apply_nhc(&mut self) -> Result<Outcome, NavError> {
        if !self.moving_or_aligned() {
            return Ok(Outcome::NotUsed);
        }
        if self.state().is_none_or(|n| n.vel_e_mps.norm() < 1.0) {
            return Ok(Outcome::NotUsed);
        }
        let s = self.cfg.nhc_sigma_mps;
        let model =
            Nhc::new(s, self.cfg.nhc_vertical_sigma_mps.unwrap_or(s), self.cfg.wheel_lever_b_m, Vector3::zeros())?;
        self.update(MeasurementKind::Nhc, &model, self.cfg.robust.gate())
    }

    /// A carrier-phase epoch: a double-difference update against the previous epoch's clone (if any), then
    /// a new clone for the next interval.
    fn apply_carrier(&mut self, obs: Arc<ObsEpoch>, select: Option<&[SvId]>) -> Result<Outcome, NavError> {
        let kind = MeasurementKind::DoubleDifference;
        if !self.moving_or_aligned() {
            self.end_carrier()?;
            return Ok(Outcome::NotUsed);
        }
        let Some(nav) = self.state().copied() else { return Ok(Outcome::NotUsed) };
        let mut outcome = Outcome::NotUsed;
        if let Some(start) = self.dd_start.clone() {
            let dt = obs.time.seconds_since(start.nav.time);
            if dt > 0.0 && dt <= self.cfg.dd_max_interval_s {
                let mut cfg = self.cfg.dd.clone();
                cfg.clone_id = start.tag;
                cfg.selected = select.map(|s| s.to_vec());
                // The slip screen tolerates the filter's own uncertainty of the position change.
                cfg.change_cov_e_m2 = self.change_covariance_e_m2(start.tag);
                outcome =
                    match tdcp::double_differences(&start.obs, &obs, &start.nav, &nav, &self.aux.lever_arm_b_m, &cfg) {
                        Ok(dd) => self.apply_measurement(kind, &dd.measurement, self.cfg.robust.gate())?,
                        Err(e) => {
                            self.counters.bump(kind).refused += 1;
                            Outcome::Refused(e.to_string())
                        }
                    };
            }
        }
        self.end_carrier()?;
        self.dd_tag = (self.dd_tag + 1) % FIX_CLONE_TAG;
        let tag = self.dd_tag;
        if let Some(kf) = self.kf.as_mut() {
            kf.clone_position(tag)?;
        }
        let nav = self.state().copied().unwrap_or(nav);
        self.dd_start = Some(DdStart { tag, nav, obs });
        Ok(outcome)
    }

    /// Start measuring the position change from now: a position clone with the reserved tag
    /// [`DRIFT_CLONE_TAG`], so that [`Navigator::drift_sigma_ned_m`] can give the 1-sigma of
    /// `r(later) - r(now)` from the filter's own covariance (the outage sweep's drift sigma).
    pub fn start_drift_clone(&mut self) -> Result<(), NavError> {
        self.drop_clone(DRIFT_CLONE_TAG)?;
        if let Some(kf) = self.kf.as_mut() {
            kf.clone_position(DRIFT_CLONE_TAG)?;
        }
        self.drift_start_e_m = self.antenna_position_e_m();
        Ok(())
    }

    /// The antenna position at [`Navigator::start_drift_clone`] as the filter now estimates it, ECEF m: the
    /// position then, minus every correction the filter has since made to the drift clone (a measurement of
    /// the position change, such as a double difference, also corrects where the change started, through the
    /// correlation of the start position with the velocity and attitude). `None` before the first call.
    /// The lever-arm term is the one at the start (its attitude is not re-corrected).
    pub fn drift_start_position_e_m(&self) -> Option<Vector3<f64>> {
        self.drift_start_e_m
    }

    /// 1-sigma north/east/down of the position change since [`Navigator::start_drift_clone`], m:
    /// `sqrt(diag(C (P_rr + P_cc - P_rc - P_cr) C^T))` with the clone `c`.
    pub fn drift_sigma_ned_m(&self) -> Option<Vector3<f64>> {
        let kf = self.kf.as_ref()?;
        let (r, _) = kf.layout().range(BlockId::Position)?;
        let (c, _) = kf.layout().range(BlockId::PositionClone(DRIFT_CLONE_TAG))?;
        let p = kf.covariance();
        let d = p.fixed_view::<3, 3>(r, r) + p.fixed_view::<3, 3>(c, c)
            - p.fixed_view::<3, 3>(r, c)
            - p.fixed_view::<3, 3>(c, r);
        let g = self.state()?.geodetic();
        let c_en = earth::c_ne(g.lat_rad, g.lon_rad).transpose();
        let n = c_en * d * c_en.transpose();
        Some(Vector3::new(n[(0, 0)].max(0.0).sqrt(), n[(1, 1)].max(0.0).sqrt(), n[(2, 2)].max(0.0).sqrt()))
    }

    /// The filter's covariance of the position change since the clone `tag`, `P_rr + P_cc - P_rc - P_cr`
    /// (ECEF, m^2), propagated to now (`None` without the filter or the clone).
    fn change_covariance_e_m2(&mut self, tag: u32) -> Option<Matrix3<f64>> {
        let kf = self.kf.as_mut()?;
        kf.propagate_covariance();
        let (r, _) = kf.layout().range(BlockId::Position)?;
        let (c, _) = kf.layout().range(BlockId::PositionClone(tag))?;
        let p = kf.covariance();
        Some(
            p.fixed_view::<3, 3>(r, r) + p.fixed_view::<3, 3>(c, c)
                - p.fixed_view::<3, 3>(r, c)
                - p.fixed_view::<3, 3>(c, r),
        )
    }

    /// Forget any pending double-difference interval (its clone is dropped).
    pub fn end_carrier(&mut self) -> Result<(), NavError> {
        if let Some(start) = self.dd_start.take() {
            self.drop_clone(start.tag)?;
        }
        Ok(())
    }

    /// The current solution with its sigmas (None before initialisation). Observations pushed but not yet
    /// applied ([`Navigator::end_epoch`]) are not in it. The state is at GNSS time
    /// ([`Navigator::state_at_gnss_time`]: the INS state when the time offset is zero).
    pub fn solution(&self) -> Option<Solution> {
        let kf = self.kf.as_ref()?;
        let nav = self.state_at_gnss_time()?;
        let g = nav.geodetic();
        let c_en = earth::c_ne(g.lat_rad, g.lon_rad).transpose();
        let p = kf.covariance();
        let ned_sig = |id: BlockId| -> Vector3<f64> {
            kf.layout()
                .range(id)
                .map(|(o, _)| {
                    let b = p.fixed_view::<3, 3>(o, o).into_owned();
                    let n = c_en * b * c_en.transpose();
                    Vector3::new(n[(0, 0)].max(0.0).sqrt(), n[(1, 1)].max(0.0).sqrt(), n[(2, 2)].max(0.0).sqrt())
                })
                .unwrap_or_default()
        };
        let m = &self.comp.gyro_matrix;
        let sig = |id: BlockId| -> Option<Vec<f64>> { kf.block_sigma(id).ok() };
        let est1 = |id: BlockId, value: f64| sig(id).map(|s| Estimate { value, sigma: s[0] });
        let est3 = |id: BlockId, value: Vector3<f64>| {
            sig(id).filter(|s| s.len() == 3).map(|s| Estimate { value, sigma: Vector3::new(s[0], s[1], s[2]) })
        };
        let mount = Euler::from_quaternion(&self.aux.mounting_vb);
        let calibration = CalibrationEstimates {
            time_offset_s: est1(BlockId::TimeOffset, self.aux.time_offset_s),
            antenna_lever_arm_b_m: est3(BlockId::LeverArm, self.aux.lever_arm_b_m),
            mounting_rpy_rad: est3(BlockId::Mounting, Vector3::new(mount.roll_rad, mount.pitch_rad, mount.heading_rad)),
            wheel_scale: est1(BlockId::OdometerScale, self.aux.odometer_scale),
            wheel_latency_s: est1(BlockId::WheelLatency, self.aux.wheel_latency_s),
            wheel_lever_arm_b_m: est3(BlockId::WheelLeverArm, self.aux.wheel_lever_arm_b_m),
        };
        Some(Solution {
            nav,
            sigma_pos_ned_m: ned_sig(BlockId::Position),
            sigma_vel_ned_mps: ned_sig(BlockId::Velocity),
            sigma_att_ned_rad: ned_sig(BlockId::Attitude),
            status: self.status,
            gyro_bias_radps: self.comp.gyro_bias_radps,
            accel_bias_mps2: self.comp.accel_bias_mps2,
            gyro_z_column: Vector3::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
            aux: AuxSummary {
                lever_arm_b_m: self.aux.lever_arm_b_m,
                odometer_scale: self.aux.odometer_scale,
                time_offset_s: self.aux.time_offset_s,
            },
            calibration,
        })
    }

    /// 1-sigma north/east/down of the IMU position, m.
    pub fn position_sigma_ned_m(&self) -> Option<Vector3<f64>> {
        self.solution().map(|s| s.sigma_pos_ned_m)
    }

    /// Push one observation and end the epoch at once (for callers with one observation per epoch); returns
    /// whether it was used.
    fn push_alone(&mut self, obs: Observation) -> Result<bool, NavError> {
        let kind = obs.kind();
        self.push(obs)?;
        Ok(self.end_epoch()?.used(kind))
    }

    /// A GNSS position fix alone at this epoch ([`Navigator::push`] + [`Navigator::end_epoch`]).
    pub fn gnss_position(&mut self, fix: &GnssFix) -> Result<bool, NavError> {
        self.push_alone(Observation::Position(*fix))
    }

    /// A GNSS velocity alone at this epoch.
    pub fn gnss_velocity(
        &mut self,
        time: GpsTime,
        vel_ned_mps: &Vector3<f64>,
        sigma_ned_mps: &Vector3<f64>,
    ) -> Result<bool, NavError> {
        self.push_alone(Observation::Velocity { time, vel_ned_mps: *vel_ned_mps, sigma_ned_mps: *sigma_ned_mps })
    }

    /// A wheel speed alone at this epoch.
    pub fn wheel_speed(&mut self, w: &OdometerSpeed) -> Result<bool, NavError> {
        self.push_alone(Observation::Wheel(*w))
    }

    /// The non-holonomic constraint alone at this epoch.
    pub fn nhc(&mut self) -> Result<bool, NavError> {
        let Some(time) = self.state().map(|s| s.time) else { return Ok(false) };
        self.push_alone(Observation::Nhc { time })
    }

    /// A carrier-phase epoch alone at this epoch.
    pub fn carrier_epoch(&mut self, obs: Arc<ObsEpoch>, select: Option<&[SvId]>) -> Result<bool, NavError> {
        self.push_alone(Observation::Carrier { obs, select: select.map(<[SvId]>::to_vec) })
    }
}

/// Check a fix's values: finite, a latitude within +-90 deg, a height between -10 km and 10 000 km,
/// positive sigmas.
fn check_fix(fix: &GnssFix) -> Result<(), NavError> {
    let bad = |field: &'static str, value: f64, reason: &'static str| NavError::BadMeasurement {
        what: "GNSS position",
        time: fix.time,
        field,
        value,
        reason,
    };
    for (field, v) in
        [("latitude", fix.position.lat_rad), ("longitude", fix.position.lon_rad), ("height", fix.position.height_m)]
    {
        if !v.is_finite() {
            return Err(bad(field, v, "not finite"));
        }
    }
    if fix.position.lat_rad.abs() > std::f64::consts::FRAC_PI_2 {
        return Err(bad("latitude", fix.position.lat_rad, "beyond +-90 deg"));
    }
    if fix.position.lon_rad.abs() > 2.0 * std::f64::consts::PI {
        return Err(bad("longitude", fix.position.lon_rad, "beyond +-360 deg"));
    }
    if !(-1.0e4..=1.0e7).contains(&fix.position.height_m) {
        return Err(bad("height", fix.position.height_m, "not between -10 km and 10 000 km"));
    }
    for v in fix.sigma_ned_m.iter() {
        if !v.is_finite() || *v <= 0.0 {
            return Err(bad("sigma", *v, "a position sigma must be finite and positive"));
        }
    }
    Ok(())
}

/// Whether the innovations of a run of rejected fixes (NED, m) are one offset rather than noise: each
/// component's spread about the mean is within three sigmas of the fix, or a quarter of the offset.
fn consistent_offset(innovations: &[Vector3<f64>], sigma_ned_m: &Vector3<f64>) -> bool {
    let n = innovations.len();
    if n < 3 {
        return false;
    }
    let mean = innovations.iter().sum::<Vector3<f64>>() / n as f64;
    (0..3).all(|k| {
        let var = innovations.iter().map(|v| (v[k] - mean[k]).powi(2)).sum::<f64>() / (n - 1) as f64;
        var.sqrt() <= (3.0 * sigma_ned_m[k]).max(0.25 * mean.norm())
    })
}

/// The covariance of a filter with its blocks in a new order (every id of `order` must be in the layout).
fn reorder(kf: &ErrorStateFilter, order: &[BlockId]) -> Result<DMatrix<f64>, NavError> {
    let mut idx = Vec::with_capacity(kf.dim());
    for id in order {
        let (o, d) = kf.layout().range(*id).ok_or(ins_kf::Error::UnknownBlock { block: *id })?;
        idx.extend(o..o + d);
    }
    let p = kf.covariance();
    Ok(DMatrix::from_fn(idx.len(), idx.len(), |i, j| p[(idx[i], idx[j])]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ins_core::truth::{Trajectory, TurnTrajectory, exact_increments};

    /// A car on a gentle curve from 2 m/s, accelerating at 0.2 m/s^2 (3 m/s, the track threshold, after
    /// 5 s), error-free 100 Hz increments, fixes and velocities at whole seconds (sample ends), with a
    /// deterministic centimetre scatter on the fixes so that every update moves the state.
    struct Drive {
        truth: TurnTrajectory,
        t0: GpsTime,
    }

    const DT_S: f64 = 0.01;

    impl Drive {
        fn new() -> Self {
            let truth = TurnTrajectory {
                origin: Geodetic::from_degrees(44.23, -76.49, 90.0),
                speed0_mps: 2.0,
                accel_mps2: 0.2,
                heading0_rad: 0.3,
                turn_rate_radps: 0.01,
            };
            Self { truth, t0: GpsTime::from_week_sow(2200, 100_000.0).unwrap() }
        }

        fn sample(&self, k: i64) -> ImuSample {
            let (dth, dv) = exact_increments(&self.truth, k as f64 * DT_S, DT_S, 2);
            ImuSample::new(self.t0.add_nanos((k + 1) * 10_000_000), DT_S, dth, dv).unwrap()
        }

        fn time(&self, s: i64) -> GpsTime {
            self.t0.add_nanos(s * 1_000_000_000)
        }

        fn fix(&self, s: i64) -> GnssFix {
            let p = self.truth.at(s as f64);
            // 1-2 cm scatter, different on each axis and epoch.
            let k = s as f64;
            let off = Vector3::new(0.015 * (1.7 * k).sin(), 0.012 * (2.3 * k).cos(), 0.02 * (0.9 * k).sin());
            let g = earth::ecef_to_geodetic(&p.pos_e_m);
            let c_ne = earth::c_ne(g.lat_rad, g.lon_rad);
            GnssFix {
                time: self.time(s),
                position: earth::ecef_to_geodetic(&(p.pos_e_m + c_ne * off)),
                sigma_ned_m: Vector3::repeat(0.02),
                vel_ned_mps: None,
                sigma_vel_ned_mps: None,
                quality: None,
                num_sats: None,
            }
        }

        fn velocity(&self, s: i64) -> Observation {
            let p = self.truth.at(s as f64);
            let g = earth::ecef_to_geodetic(&p.pos_e_m);
            let v = earth::c_ne(g.lat_rad, g.lon_rad).transpose() * p.vel_e_mps;
            let k = s as f64;
            Observation::Velocity {
                time: self.time(s),
                vel_ned_mps: v + Vector3::new(0.01 * (1.1 * k).cos(), 0.01 * (0.7 * k).sin(), 0.0),
                sigma_ned_mps: Vector3::repeat(0.03),
            }
        }

        /// Integrate the first `seconds` of the drive, calling `epoch(nav, s)` at each whole second `s`.
        fn run(
            &self,
            nav: &mut Navigator,
            seconds: i64,
            epoch: impl FnMut(&mut Navigator, i64) -> Result<(), NavError>,
        ) -> Result<(), NavError> {
            self.run_span(nav, 0, seconds, epoch)
        }

        /// Integrate from second `from_s` to second `to_s`, calling `epoch(nav, s)` at each whole second.
        fn run_span(
            &self,
            nav: &mut Navigator,
            from_s: i64,
            to_s: i64,
            mut epoch: impl FnMut(&mut Navigator, i64) -> Result<(), NavError>,
        ) -> Result<(), NavError> {
            for k in from_s * 100..to_s * 100 {
                nav.imu(&self.sample(k))?;
                if (k + 1) % 100 == 0 {
                    epoch(nav, (k + 1) / 100)?;
                }
            }
            Ok(())
        }
    }

    fn with_velocity() -> NavConfig {
        NavConfig { use_gnss_velocity: true, ..NavConfig::siimu01() }
    }

    #[test]
    fn a_rest_measures_the_gyro_bias_to_the_earth_rate_it_cannot_see() {
        // At rest the raw rate is the bias plus the Earth's rotation in body axes. The vertical part is removed
        // with the levelled up axis; the horizontal part (W cos lat, along the unknown heading) is what is
        // left, and the sigma must cover it: on each body axis the residual is at most sqrt(2) sigma (the
        // sigma is its RMS over headings). Noise-free samples, so the ARW term over the span is the rest.
        let lat = 44.23f64.to_radians();
        let bias = Vector3::new(120.0, -240.0, 630.0) * (std::f64::consts::PI / 180.0 / 3600.0);
        let arw = Vector3::repeat(0.5f64.to_radians() / 60.0);
        for (roll, pitch, heading) in [(0.0, 0.0, 0.0), (0.05, -0.12, 1.0), (3.1, 0.1, -2.5), (0.2, 0.3, 2.2)] {
            let c_bn = Euler::new(roll, pitch, heading).to_quaternion().to_rotation_matrix().into_inner().transpose();
            let w_ie_n = Vector3::new(earth::OMEGA_IE_RADPS * lat.cos(), 0.0, -earth::OMEGA_IE_RADPS * lat.sin());
            let w = bias + c_bn * w_ie_n;
            let f = c_bn * Vector3::new(0.0, 0.0, -9.806);
            let mut sums = RestSums::default();
            for _ in 0..10_000 {
                sums.push(0.01, &w, &f);
            }
            let (b, var) = sums.gyro_bias(lat, &arw).unwrap();
            for k in 0..3 {
                let err = (b[k] - bias[k]).abs();
                assert!(err <= std::f64::consts::SQRT_2 * var[k].sqrt() + 1e-12, "axis {k}: {err} against {var}");
            }
            // The ambiguity is the Earth's horizontal rate, about 11 deg/h here, and the ARW over 100 s (3 deg/h):
            // not the 630 deg/h bias.
            assert!(var.iter().all(|v| v.sqrt() < 12.0 * std::f64::consts::PI / 180.0 / 3600.0), "{var}");
        }
        assert!(RestSums::default().gyro_bias(lat, &arw).is_none());
    }

    #[test]
    fn a_creeping_car_is_not_held_at_rest() {
        // A car creeping at 0.2 m/s on a straight looks still to the IMU (no rotation, no vibration): only
        // the GNSS speed tells it from rest. A zero-velocity update there would hold a 0.2 m/s error with a
        // 2 cm/s sigma (Kingston in traffic, before the gate was 0.1 m/s); standing, the update is applied.
        let zupts = |speed_mps: f64| {
            let d = Drive {
                truth: TurnTrajectory {
                    origin: Geodetic::from_degrees(44.23, -76.49, 90.0),
                    speed0_mps: speed_mps,
                    accel_mps2: 0.0,
                    heading0_rad: 0.3,
                    // A straight line (the trajectory needs a non-zero rate).
                    turn_rate_radps: 1e-6,
                },
                t0: GpsTime::from_week_sow(2200, 100_000.0).unwrap(),
            };
            let mut nav = Navigator::new(with_velocity()).unwrap();
            d.run(&mut nav, 20, |nav, s| {
                nav.push(Observation::Position(d.fix(s)))?;
                nav.push(d.velocity(s))?;
                nav.end_epoch().map(|_| ())
            })
            .unwrap();
            nav.counters().kind(MeasurementKind::Zupt).offered
        };
        assert_eq!(zupts(0.2), 0, "a zero-velocity update while creeping at 0.2 m/s");
        assert!(zupts(0.0) >= 10, "standing, the zero-velocity update holds the velocity");
    }

    #[test]
    fn the_heading_from_a_track_removes_the_lever_arm_swing_and_the_track_age() {
        // An antenna 1 m ahead of the IMU on a car turning at 0.5 rad/s at 3 m/s moves 9.5 deg off the car's
        // heading (w x l = 0.5 m/s sideways); a velocity between fixes is half an interval old.
        let t0 = GpsTime::from_week_sow(2200, 100_000.0).unwrap();
        let (heading, w) = (0.3f64, Vector3::new(0.0, 0.0, 0.5));
        for (lever, age_s) in
            [(Vector3::new(1.0, 0.0, 0.0), 0.0), (Vector3::zeros(), 0.5), (Vector3::new(-2.0, 0.3, 0.0), 0.5)]
        {
            let cfg = NavConfig { antenna_lever_b_m: lever, ..NavConfig::siimu01() };
            let mut nav = Navigator::new(cfg).unwrap();
            nav.imu(&ImuSample::from_rates(t0, 0.01, w, Vector3::new(0.0, 0.0, -9.8)).unwrap()).unwrap();
            // The antenna velocity of then (the heading `age_s` earlier), body to NED by that heading.
            let then = heading - w.z * age_s;
            let v_b = Vector3::new(3.0, 0.0, 0.0) + w.cross(&lever);
            let v_n = Euler::new(0.0, 0.0, then).to_quaternion() * v_b;
            let h = nav.heading_from_track(&v_n, age_s);
            // Exact for a level vehicle: 1e-12 rad of rounding.
            assert!(wrap_pi(h - heading).abs() < 1e-12, "{lever} {age_s}: {h} against {heading}");
        }
    }

    #[test]
    fn a_two_second_imu_gap_keeps_the_heading_and_the_full_state_set() {
        // Moving at 14 m/s on a steady curve: the attitude coasts across the gap on the mean of the rates on
        // both sides, exact for a constant turn; the restart at the next fix keeps the validated heading and
        // the full state set (before, the heading was taken from the track again and validated for 10 epochs).
        let d = Drive::new();
        let mut nav = Navigator::new(with_velocity()).unwrap();
        let epoch = |nav: &mut Navigator, s: i64| {
            nav.push(Observation::Position(d.fix(s)))?;
            nav.push(d.velocity(s))?;
            nav.end_epoch().map(|_| ())
        };
        d.run(&mut nav, 60, epoch).unwrap();
        assert_eq!(nav.status(), Status::Navigating);
        let heading_error =
            |nav: &Navigator, s: f64| wrap_pi(nav.state().unwrap().euler().heading_rad - 0.3 - 0.01 * s);
        let before = heading_error(&nav, 60.0);
        let sigma_before = nav.solution().unwrap().sigma_att_ned_rad.z;
        // Samples from 60 s to 62 s are missing; the first fix after it is at 63 s.
        d.run_span(&mut nav, 62, 63, epoch).unwrap();
        assert_eq!(nav.counters().imu_gaps_reinitialised, 1, "{}", nav.counters());
        assert_eq!(nav.status(), Status::Navigating);
        let sol = nav.solution().unwrap();
        let after = heading_error(&nav, 63.0);
        // The coast of a constant turn is exact: the heading error is the one before the gap, to 0.05 deg
        // (a second of filtering after it).
        assert!((after - before).abs() < 0.05f64.to_radians(), "heading error {before} -> {after} rad");
        // The heading sigma is the filter's before the gap (the coast's bound is zero for a constant turn).
        assert!(sol.sigma_att_ned_rad.z <= sigma_before * 1.01, "{sigma_before} -> {}", sol.sigma_att_ned_rad);
    }

    #[test]
    fn the_order_of_pushes_within_an_epoch_does_not_matter() {
        let d = Drive::new();
        let pushed = |order: [usize; 3]| {
            let mut nav = Navigator::new(with_velocity()).unwrap();
            d.run(&mut nav, 40, |nav, s| {
                let obs = [Observation::Position(d.fix(s)), d.velocity(s), Observation::Nhc { time: d.time(s) }];
                for i in order {
                    nav.push(obs[i].clone())?;
                }
                nav.end_epoch().map(|_| ())
            })
            .unwrap();
            nav
        };
        let a = pushed([0, 1, 2]);
        assert_eq!(a.status(), Status::Navigating, "the drive is long enough to align");
        for order in [[1, 0, 2], [2, 1, 0]] {
            let b = pushed(order);
            // Bit for bit: the same updates in the same (canonical) order.
            assert_eq!(a.state(), b.state(), "{order:?}");
            assert_eq!(a.filter().unwrap().covariance(), b.filter().unwrap().covariance(), "{order:?}");
            assert_eq!(a.counters(), b.counters(), "{order:?}");
            assert_eq!(a.last_report(), b.last_report(), "{order:?}");
        }
        // The order does matter physically: velocity and position applied as two epochs of their own, velocity
        // first, give a different state. So the equality above is the canonical order's doing.
        let mut c = Navigator::new(with_velocity()).unwrap();
        d.run(&mut c, 40, |nav, s| {
            if let Observation::Velocity { time, vel_ned_mps, sigma_ned_mps } = d.velocity(s) {
                nav.gnss_velocity(time, &vel_ned_mps, &sigma_ned_mps)?;
            }
            nav.gnss_position(&d.fix(s))?;
            nav.nhc().map(|_| ())
        })
        .unwrap();
        assert_ne!(a.state(), c.state());
        // The first report lists the outcomes in the canonical order whatever the push order.
        let kinds: Vec<MeasurementKind> = a.last_report().outcomes.iter().map(|(k, _)| *k).collect();
        assert_eq!(kinds, [MeasurementKind::Position, MeasurementKind::Velocity, MeasurementKind::Nhc]);
    }

    #[test]
    fn nine_first_goes_initializing_aligning_navigating_once_each() {
        let d = Drive::new();
        let mut nav = Navigator::new(NavConfig::siimu01()).unwrap();
        // (second, status, filter dimension) at each epoch, after the epoch's fix.
        let mut seen: Vec<(i64, Status, usize)> = Vec::new();
        d.run(&mut nav, 60, |nav, s| {
            nav.gnss_position(&d.fix(s))?;
            seen.push((s, nav.status(), nav.filter().map_or(0, |k| k.dim())));
            Ok(())
        })
        .unwrap();
        let mut phases: Vec<Status> = seen.iter().map(|x| x.1).collect();
        phases.dedup();
        assert_eq!(phases, [Status::Initializing, Status::Aligning, Status::Navigating], "{seen:?}");
        // The heading comes from the track between fixes once it reaches 3 m/s: the mean speed over the
        // second ending at s is 2 + 0.2 (s - 0.5), at least 3 from s = 5.5, so at the epoch of second 6.
        let first_aligning = seen.iter().find(|x| x.1 == Status::Aligning).unwrap().0;
        assert_eq!(first_aligning, 6, "{seen:?}");
        assert_eq!(nav.first_motion(), Some(d.time(6)));
        // Aligning is the 9-state filter; validation needs `validation_epochs` (10) consistent epochs.
        let aligning: Vec<_> = seen.iter().filter(|x| x.1 == Status::Aligning).collect();
        assert!(aligning.iter().all(|x| x.2 == 9), "{aligning:?}");
        assert!(aligning.len() >= nav.config().validation_epochs, "{} epochs aligning", aligning.len());
        // Navigating: the 18 states of the default set.
        assert!(seen.iter().filter(|x| x.1 == Status::Navigating).all(|x| x.2 == 18), "{seen:?}");
        assert_eq!(nav.counters().heading_reseeds, 0, "error-free increments need no re-seed");
    }

    #[test]
    fn all_states_skips_the_nine_state_phase() {
        let d = Drive::new();
        let cfg = NavConfig { alignment: AlignmentMode::AllStates, ..NavConfig::siimu01() };
        let mut nav = Navigator::new(cfg).unwrap();
        let mut phases: Vec<(Status, usize)> = Vec::new();
        d.run(&mut nav, 20, |nav, s| {
            nav.gnss_position(&d.fix(s))?;
            phases.push((nav.status(), nav.filter().map_or(0, |k| k.dim())));
            Ok(())
        })
        .unwrap();
        phases.dedup();
        assert_eq!(phases, [(Status::Initializing, 18), (Status::Navigating, 18)]);
    }

    #[test]
    fn a_run_of_fixes_30_m_off_is_a_fault_the_adaptation_does_not_learn() {
        // Fixes of 2 cm (the gate rejects the fault) and fixes reported at 3 m (the gate alone would only
        // down-weight a 30 m fix, about 6 sigma per degree of freedom): either way the run is detected as
        // a fault at its first fix, bridged, over when the fixes come back, and neither fades the
        // covariance nor raises the fixes' noise scale.
        for sigma_m in [0.02, 3.0] {
            let d = Drive::new();
            let mut cfg = NavConfig::siimu01();
            cfg.robust.adapt_noise = true;
            let mut nav = Navigator::new(cfg).unwrap();
            let fix = |s: i64| {
                let mut f = d.fix(s);
                f.sigma_ned_m = Vector3::repeat(sigma_m);
                if (41..61).contains(&s) {
                    f.position.lat_rad += 30.0 / earth::A_M;
                }
                f
            };
            d.run(&mut nav, 40, |nav, s| nav.gnss_position(&fix(s)).map(|_| ())).unwrap();
            assert_eq!(nav.status(), Status::Navigating);
            let (fadings, scale) = (nav.counters().fadings, nav.fix_variance_scale());
            let mut worst_m: f64 = 0.0;
            d.run_span(&mut nav, 40, 90, |nav, s| {
                nav.gnss_position(&fix(s))?;
                let truth = d.truth.at(s as f64).pos_e_m;
                worst_m = worst_m.max((nav.state().unwrap().pos_e_m - truth).norm());
                Ok(())
            })
            .unwrap();
            let c = nav.counters();
            assert_eq!((c.faults_detected, c.faults_ended, c.reanchors), (1, 1, 0), "sigma {sigma_m} m: {c}");
            assert_eq!(c.kind(MeasurementKind::Position).rejected, 20, "sigma {sigma_m} m: {c}");
            assert_eq!(c.fadings, fadings, "sigma {sigma_m} m: {c}");
            // The scale may move with the fixes' own scatter (centimetres), not by the fault.
            assert!(nav.fix_variance_scale() <= scale.max(1.0) * 1.5, "{} from {scale}", nav.fix_variance_scale());
            // Error-free increments: the INS coasts the 20 s on the velocity the fixes gave it, to
            // centimetres with 2 cm fixes (bound 0.5 m); with 3 m fixes 40 s give the velocity to about
            // 0.1 m/s, so metres over 20 s are physical: the bound is the issue's 2 m (measured 1.53 m).
            let bound_m = if sigma_m < 1.0 { 0.5 } else { 2.0 };
            assert!(worst_m < bound_m, "sigma {sigma_m} m: {worst_m} m from the truth");
        }
    }

    #[test]
    fn a_far_fix_is_rejected_counted_and_leaves_the_state_alone() {
        let d = Drive::new();
        let mut nav = Navigator::new(NavConfig::siimu01()).unwrap();
        d.run(&mut nav, 40, |nav, s| nav.gnss_position(&d.fix(s)).map(|_| ())).unwrap();
        assert_eq!(nav.status(), Status::Navigating);
        let before = nav.counters().kind(MeasurementKind::Position);
        let s = 41;
        d.run_span(&mut nav, 40, s, |_, _| Ok(())).unwrap();
        let pos0 = nav.state().unwrap().pos_e_m;
        // 50 m north: thousands of sigmas of a 2 cm fix.
        let mut far = d.fix(s);
        far.position.lat_rad += 50.0 / earth::A_M;
        nav.push(Observation::Position(far)).unwrap();
        let report = nav.end_epoch().unwrap();
        assert!(matches!(report.outcome(MeasurementKind::Position), Some(Outcome::Rejected { nis }) if *nis > 1e4));
        let after = nav.counters().kind(MeasurementKind::Position);
        assert_eq!(
            (after.offered, after.rejected, after.used()),
            (before.offered + 1, before.rejected + 1, before.used())
        );
        // Rejected means not applied: the INS is where it was (no correction at all, bit for bit).
        assert_eq!(nav.state().unwrap().pos_e_m, pos0);
    }

    #[test]
    fn refused_observations_are_counted_and_never_queued() {
        let d = Drive::new();
        let mut nav = Navigator::new(NavConfig::siimu01()).unwrap();
        // Before any IMU sample: an NHC cannot be used (nothing to constrain); counted as not used.
        nav.push(Observation::Nhc { time: d.time(0) }).unwrap();
        let r = nav.end_epoch().unwrap();
        assert_eq!(r.outcomes, [(MeasurementKind::Nhc, Outcome::NotUsed)]);
        let nhc = nav.counters().kind(MeasurementKind::Nhc);
        assert_eq!((nhc.offered, nhc.not_used), (1, 1));
        d.run(&mut nav, 10, |nav, s| nav.gnss_position(&d.fix(s)).map(|_| ())).unwrap();
        // A negative sigma: refused at push naming the field, counted, nothing left for the epoch.
        let mut bad = d.fix(10);
        bad.sigma_ned_m.y = -0.02;
        match nav.push(Observation::Position(bad)) {
            Err(NavError::BadMeasurement { field: "sigma", value, .. }) => assert_eq!(value, -0.02),
            other => panic!("expected a bad-sigma error, got {other:?}"),
        }
        // A fix a second old: not at the INS epoch, refused with how late it is.
        match nav.push(Observation::Position(d.fix(9))) {
            Err(NavError::NotAtEpoch { late_s, .. }) => approx::assert_relative_eq!(late_s, 1.0, epsilon = 1e-9),
            other => panic!("expected a not-at-epoch error, got {other:?}"),
        }
        let p = nav.counters().kind(MeasurementKind::Position);
        assert_eq!(p.refused, 2);
        assert!(nav.end_epoch().unwrap().outcomes.is_empty());
    }
}
