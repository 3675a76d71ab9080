//! The integrated navigator: the paper's INS task (IMU rate) and Kalman filter task (GNSS rate), closed
//! loop, with the alignment procedure.
//!
//! [`Navigator`] consumes events in time order: IMU samples ([`Navigator::imu`]) and measurements at the
//! current INS time ([`Navigator::gnss_position`], [`Navigator::gnss_velocity`], [`Navigator::wheel_speed`],
//! [`Navigator::carrier_epoch`]). [`crate::run::Session`] merges recorded streams and splits IMU samples at
//! measurement epochs, so that every measurement is applied at its exact time.
//!
//! ## Alignment (no gyrocompassing)
//! 1. *Initializing*: IMU samples are averaged while the vehicle is at rest (levelling: roll and pitch from
//!    the mean specific force). The first GNSS fix gives the position.
//! 2. *Heading*: with [`HeadingInit::GnssVelocity`] the heading is taken from the GNSS velocity direction as
//!    soon as the speed exceeds the threshold (the practical fast path); with [`HeadingInit::Given`] the
//!    filter starts from a given heading with a given (possibly large) sigma and pulls it in from motion, as
//!    the paper does.
//! 3. *Aligning* ([`AlignmentMode::NineFirst`], the paper's procedure): only the 9 navigation states are
//!    estimated until the heading is validated: the last `validation_epochs` position updates were all
//!    accepted with a mean NIS per degree of freedom below 3, and the median of |INS heading - GNSS velocity
//!    direction| over the last `validation_epochs` epochs with speed is within `heading_tolerance_rad`.
//!    During this phase the attitude and velocity process noise also cover the unestimated turn-on biases.
//!    Then the bias and extra blocks join with their priors (*Navigating*).
//!    [`AlignmentMode::AllStates`] estimates every state from the start (the paper's Table 11 comparison).

use std::sync::Arc;

use gnss_obs::tdcp::{self, ObsEpoch, PhaseSign, SatStateEpoch, TdcpConfig};
use gnss_obs::{FixPosition, GnssPosition, GnssVelocity, GyroBlocks, Nhc, OdometerScaleBlock, WheelSpeed, Zupt};
use ins_core::attitude::wrap_pi;
use ins_core::{Euler, Geodetic, GpsTime, ImuCompensation, ImuSample, Mechanizer, NavState, earth};
use ins_kf::{
    AuxParams, BlockId, ErrorModel, ErrorStateFilter, FilterConfig, Gate, LayoutConfig, ParamBlock, StateBlock,
    StateLayout, StateSet,
};
use nalgebra::{Matrix3, Vector3};

use crate::io::{GnssFix, WheelSpeed as WheelObs};

/// The largest GNSS velocity component the navigator accepts, m/s.
pub const MAX_GNSS_SPEED_MPS: f64 = 2000.0;

/// The largest innovation (m) a GNSS fix may have to be applied without the gate (while initialising, or
/// after repeated rejections).
pub const MAX_UNGATED_INNOVATION_M: f64 = 1.0e4;

/// The position-clone tag reserved for the drift reference ([`Navigator::start_drift_clone`]); double
/// differences use the tags below it.
pub const DRIFT_CLONE_TAG: u32 = u32::MAX;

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
    /// A data gap longer than the navigator bridges.
    #[error(
        "IMU gap of {gap_s:.3} s before the sample ending at {t_end} is longer than the {max_s} s the navigator bridges"
    )]
    ImuGap {
        /// Gap length, s.
        gap_s: f64,
        /// The sample after the gap.
        t_end: GpsTime,
        /// The configured limit, s.
        max_s: f64,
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

/// IMU noise and error model, in SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuNoise {
    /// Gyro angle random walk, rad/sqrt(s).
    pub gyro_arw_rad_per_sqrt_s: f64,
    /// Accelerometer velocity random walk, (m/s)/sqrt(s).
    pub accel_vrw_mps_per_sqrt_s: f64,
    /// Gyro bias model (rad/s): turn-on sigma as prior, instability as Gauss-Markov.
    pub gyro_bias: ErrorModel,
    /// Accelerometer bias model (m/s^2).
    pub accel_bias: ErrorModel,
    /// Gyro z-column (z scale, x/y into z) model, dimensionless.
    pub gyro_z_column: ErrorModel,
}

impl ImuNoise {
    /// The SiIMU01 from the one preset, [`ins_core::ImuSpec::siimu01`] (the paper's Tables 2, 5 and 6;
    /// ARW 0.3 deg/sqrt(h) as measured for Table 5). The turn-on biases are the constants' prior; the
    /// instability makes them wander: a random walk with the PSD of the Gauss-Markov instability,
    /// [`ins_core::GyroSpec::bias_psd_rad2ps3`], keeps the turn-on variance instead of letting a decaying
    /// Gauss-Markov model forget it. The filter's noise is the same on the three axes: per-axis values
    /// enter as their largest. z-column: the 1500 ppm scale factor (the larger of it and the 1 mrad
    /// misalignment).
    pub fn siimu01() -> Self {
        let s = ins_core::ImuSpec::siimu01();
        let (g, a) = (&s.gyro, &s.accel);
        Self {
            gyro_arw_rad_per_sqrt_s: g.arw_rad_per_rts.max(),
            accel_vrw_mps_per_sqrt_s: a.vrw_mps_per_rts.max(),
            gyro_bias: ErrorModel::random_walk(g.turn_on_bias_radps, g.bias_psd_rad2ps3().max()),
            accel_bias: ErrorModel::random_walk(a.turn_on_bias_mps2, a.bias_psd_m2ps5().max()),
            gyro_z_column: ErrorModel::random_constant(g.scale_factor.max(g.misalignment_rad)),
        }
    }
}

/// How the heading is first obtained.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HeadingInit {
    /// From the GNSS velocity direction once the horizontal speed exceeds `min_speed_mps` (plus the known
    /// mounting yaw already in the sensor-to-body rotation). Heading sigma after initialisation:
    /// `sigma_rad`.
    GnssVelocity {
        /// Speed threshold, m/s.
        min_speed_mps: f64,
        /// Heading sigma at initialisation, rad.
        sigma_rad: f64,
    },
    /// A given heading with a given sigma (the filter pulls it in from motion).
    Given {
        /// Initial heading, rad.
        heading_rad: f64,
        /// Its sigma, rad.
        sigma_rad: f64,
    },
}

/// Which states are estimated during alignment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AlignmentMode {
    /// The paper's procedure: 9 states until the heading is validated, then the full set.
    NineFirst,
    /// Every state of the full set from the start.
    AllStates,
}

/// Navigator settings.
#[derive(Clone, Debug, PartialEq)]
pub struct NavConfig {
    /// IMU error model.
    pub imu: ImuNoise,
    /// The state set once navigating.
    pub state_set: StateSet,
    /// Estimate an odometer scale-factor state (with wheel speed): its model.
    pub odometer_scale: Option<ErrorModel>,
    /// Estimate the antenna lever arm: its model (m).
    pub lever_arm_state: Option<ErrorModel>,
    /// Alignment procedure.
    pub alignment: AlignmentMode,
    /// How heading is first obtained.
    pub heading: HeadingInit,
    /// GNSS antenna lever arm, body FRD, IMU to antenna phase centre, m.
    pub antenna_lever_b_m: Vector3<f64>,
    /// Wheel contact point lever arm, body FRD, m.
    pub wheel_lever_b_m: Vector3<f64>,
    /// Chi-square gate probability for GNSS position updates (e.g. 0.9999); `None` = no gate.
    pub gate_probability: Option<f64>,
    /// Floor on each GNSS position sigma, m.
    pub position_sigma_floor_m: f64,
    /// Scale applied to the fixes' reported sigmas (receivers' sigmas are rarely calibrated).
    pub position_sigma_scale: f64,
    /// Use GNSS velocity as a measurement too (not only for heading).
    pub use_gnss_velocity: bool,
    /// GNSS velocity sigma floor, m/s.
    pub velocity_sigma_floor_mps: f64,
    /// Non-holonomic constraint sigma, m/s (lateral and vertical; used where the run's policy says so).
    pub nhc_sigma_mps: f64,
    /// Zero-velocity update sigma (m/s) if used while the IMU says the vehicle is at rest.
    pub zupt_sigma_mps: Option<f64>,
    /// Wheel speed sigma, m/s.
    pub wheel_sigma_mps: f64,
    /// Carrier-phase double-difference settings (`clone_id` and `selected` are set per interval).
    pub dd: TdcpConfig,
    /// Longest interval a double difference spans, s.
    pub dd_max_interval_s: f64,
    /// Heading agreement for validation and time to steady state, rad (paper: 2 deg).
    pub heading_tolerance_rad: f64,
    /// Consecutive epochs for validation (paper: 10).
    pub validation_epochs: usize,
    /// While aligning with a heading from the track: re-seed the heading from the track when the median
    /// disagreement over the validation window exceeds this, rad.
    pub reseed_heading_rad: f64,
    /// Minimum speed for a GNSS track to be compared with the heading, m/s.
    pub track_min_speed_mps: f64,
    /// Longest IMU gap bridged by holding the last rates, s.
    pub max_gap_s: f64,
    /// After this many consecutive gate rejections of GNSS positions the next fix is applied without the
    /// gate (and counted): a filter that has drifted off is pulled back instead of locking itself out.
    pub max_consecutive_rejections: u32,
    /// Filter settings.
    pub filter: FilterConfig,
    /// At-rest detector: gyro magnitude (bias removed) below this, rad/s, over the detection window.
    pub static_gyro_radps: f64,
    /// At-rest detector: specific-force standard deviation below this, m/s^2.
    pub static_accel_std_mps2: f64,
    /// At-rest detector window, s.
    pub static_window_s: f64,
}

impl NavConfig {
    /// Defaults for the SiIMU01 with RTK fixes.
    pub fn siimu01() -> Self {
        let d = std::f64::consts::PI / 180.0;
        Self {
            imu: ImuNoise::siimu01(),
            state_set: StateSet::ZColumn18,
            odometer_scale: None,
            lever_arm_state: None,
            alignment: AlignmentMode::NineFirst,
            heading: HeadingInit::GnssVelocity { min_speed_mps: 3.0, sigma_rad: 5.0 * d },
            antenna_lever_b_m: Vector3::zeros(),
            wheel_lever_b_m: Vector3::zeros(),
            gate_probability: Some(0.9999),
            position_sigma_floor_m: 0.01,
            position_sigma_scale: 1.0,
            use_gnss_velocity: false,
            velocity_sigma_floor_mps: 0.03,
            nhc_sigma_mps: 0.1,
            zupt_sigma_mps: Some(0.02),
            wheel_sigma_mps: 0.05,
            dd: TdcpConfig::new(PhaseSign::SameAsRange, SatStateEpoch::TransmitTimeTransmitFrame),
            dd_max_interval_s: 2.5,
            heading_tolerance_rad: 2.0 * d,
            validation_epochs: 10,
            reseed_heading_rad: 6.0 * d,
            track_min_speed_mps: 3.0,
            max_gap_s: 0.5,
            max_consecutive_rejections: 5,
            filter: FilterConfig::default(),
            static_gyro_radps: 3.0 * d,
            static_accel_std_mps2: 0.3,
            static_window_s: 1.0,
        }
    }

    /// The filter's layout settings. With `consider_biases` (the 9-state phase, where the biases are not
    /// estimated) the attitude and velocity noise also cover the unestimated turn-on biases: a constant bias
    /// `b` grows the error by `b t`, which a random walk of PSD `b^2 * 1 s` matches over the 1 s filter
    /// interval. Without it a 10 mg accelerometer bias drives the 9-state filter off the fixes.
    fn layout_config(
        &self,
        pos_sigma_m: f64,
        vel_sigma_mps: f64,
        att_sigma_rad: Vector3<f64>,
        consider_biases: bool,
    ) -> LayoutConfig {
        let (ga, va) = if consider_biases {
            (self.imu.gyro_bias.sigma.powi(2), self.imu.accel_bias.sigma.powi(2))
        } else {
            (0.0, 0.0)
        };
        LayoutConfig {
            position_sigma_m: pos_sigma_m,
            velocity_sigma_mps: vel_sigma_mps,
            attitude_sigma_rad: att_sigma_rad,
            arw_psd_rad2ps: self.imu.gyro_arw_rad_per_sqrt_s.powi(2) + ga,
            vrw_psd_m2ps3: self.imu.accel_vrw_mps_per_sqrt_s.powi(2) + va,
            gyro_bias: self.imu.gyro_bias,
            accel_bias: self.imu.accel_bias,
            gyro_z_column: self.imu.gyro_z_column,
        }
    }

    fn gate(&self) -> Gate {
        self.gate_probability.map_or(Gate::None, Gate::ChiSquare)
    }

    fn gyro_blocks(&self, status: Status) -> GyroBlocks {
        match (status, self.state_set) {
            (Status::Navigating, StateSet::ZColumn18) => GyroBlocks::BiasAndZColumn,
            (Status::Navigating, StateSet::Bias15) => GyroBlocks::Bias,
            _ => GyroBlocks::None,
        }
    }
}

/// Where the navigator is in its alignment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Status {
    /// No position yet, or no heading yet.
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

/// Counters of what the navigator did with its input.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NavCounters {
    /// IMU samples mechanized.
    pub imu_samples: u64,
    /// IMU gaps bridged.
    pub imu_gaps_bridged: u64,
    /// GNSS position updates applied.
    pub position_updates: u64,
    /// GNSS position fixes rejected by the gate.
    pub position_rejected: u64,
    /// GNSS velocity updates applied.
    pub velocity_updates: u64,
    /// Double-difference updates applied.
    pub dd_updates: u64,
    /// Double-difference updates rejected (gate or too few satellites).
    pub dd_rejected: u64,
    /// Wheel speed updates applied.
    pub wheel_updates: u64,
    /// Wheel speed updates rejected by the gate.
    pub wheel_rejected: u64,
    /// Zero-velocity updates applied.
    pub zupt_updates: u64,
    /// Non-holonomic updates applied.
    pub nhc_updates: u64,
    /// Measurements rejected because they did not arrive at the INS epoch.
    pub late_rejected: u64,
    /// GNSS fixes applied without the gate after too many consecutive rejections.
    pub gate_overrides: u64,
    /// Heading re-seeded from the GNSS track while aligning.
    pub heading_reseeds: u64,
}

fn median(v: &std::collections::VecDeque<f64>) -> f64 {
    let mut x: Vec<f64> = v.iter().copied().collect();
    x.sort_by(f64::total_cmp);
    x.get(x.len() / 2).copied().unwrap_or(f64::NAN)
}

/// One epoch of the navigator's output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution {
    /// The INS state (IMU point).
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
}

/// Running statistics of the IMU for the at-rest detector and levelling.
#[derive(Clone, Debug, Default)]
struct RestDetector {
    window: std::collections::VecDeque<(f64, Vector3<f64>, Vector3<f64>)>,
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

/// A pending double-difference interval: the clone and the carrier observations at its start.
#[derive(Clone, Debug)]
struct DdStart {
    tag: u32,
    nav: NavState,
    obs: Arc<ObsEpoch>,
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
    last_w_b: Vector3<f64>,
    rest: RestDetector,
    heading_known: bool,
    /// |INS heading - GNSS track| of the latest moving epochs (the validation window).
    track_diff: std::collections::VecDeque<f64>,
    nis_hist: std::collections::VecDeque<f64>,
    dd_start: Option<DdStart>,
    dd_tag: u32,
    consecutive_rejections: u32,
    consecutive_dd_rejections: u32,
    counters: NavCounters,
    first_motion: Option<GpsTime>,
}

impl Navigator {
    /// A navigator waiting for its first IMU samples and GNSS fix.
    pub fn new(cfg: NavConfig) -> Result<Self, NavError> {
        for (field, v) in [
            ("position_sigma_floor_m", cfg.position_sigma_floor_m),
            ("position_sigma_scale", cfg.position_sigma_scale),
            ("velocity_sigma_floor_mps", cfg.velocity_sigma_floor_mps),
            ("wheel_sigma_mps", cfg.wheel_sigma_mps),
            ("nhc_sigma_mps", cfg.nhc_sigma_mps),
            ("heading_tolerance_rad", cfg.heading_tolerance_rad),
            ("static_window_s", cfg.static_window_s),
        ] {
            if !v.is_finite() || v <= 0.0 {
                return Err(NavError::Config { field, value: v, reason: "must be finite and positive" });
            }
        }
        if !cfg.max_gap_s.is_finite() || cfg.max_gap_s < 0.0 {
            return Err(NavError::Config { field: "max_gap_s", value: cfg.max_gap_s, reason: "must be >= 0" });
        }
        Ok(Self {
            cfg,
            status: Status::Initializing,
            mech: None,
            kf: None,
            comp: ImuCompensation::default(),
            aux: AuxParams::default(),
            last_raw: None,
            last_w_b: Vector3::zeros(),
            rest: RestDetector::default(),
            heading_known: false,
            track_diff: Default::default(),
            nis_hist: Default::default(),
            dd_start: None,
            dd_tag: 0,
            consecutive_rejections: 0,
            consecutive_dd_rejections: 0,
            counters: NavCounters::default(),
            first_motion: None,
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

    /// The first epoch the navigator saw the vehicle move (GNSS speed above the track threshold).
    pub fn first_motion(&self) -> Option<GpsTime> {
        self.first_motion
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

    /// Time of the latest IMU sample seen.
    pub fn imu_time(&self) -> Option<GpsTime> {
        self.last_raw.map(|s| s.t_end)
    }

    /// Where the antenna is according to the INS, ECEF m.
    pub fn antenna_position_e_m(&self) -> Option<Vector3<f64>> {
        self.state().map(|s| s.pos_e_m + s.att_be * self.cfg.antenna_lever_b_m)
    }

    /// Integrate one raw IMU sample (body frame, before compensation). Duplicate and backwards time stamps
    /// are errors naming the sample; gaps up to `max_gap_s` are bridged by holding the previous rates.
    pub fn imu(&mut self, raw: &ImuSample) -> Result<(), NavError> {
        raw.validate()?;
        if let Some(prev) = self.last_raw {
            if raw.t_end <= prev.t_end {
                return Err(NavError::ImuTimeOrder { t_end: raw.t_end, previous: prev.t_end });
            }
        }
        let comp = self.comp.apply(raw);
        self.rest.push(raw.dt_s, comp.dtheta_rad / raw.dt_s, comp.dv_mps / raw.dt_s, self.cfg.static_window_s);
        self.last_w_b = comp.dtheta_rad / raw.dt_s;
        if let Some(mech) = self.mech.as_mut() {
            let gap_s = raw.t_start().seconds_since(mech.state().time);
            if gap_s > ins_core::continuity_tolerance_s(raw.dt_s) {
                if gap_s > self.cfg.max_gap_s {
                    return Err(NavError::ImuGap { gap_s, t_end: raw.t_end, max_s: self.cfg.max_gap_s });
                }
                // Bridge: hold the current sample's rates over the gap.
                let bridge = ImuSample::from_rates(raw.t_start(), gap_s, self.last_w_b, comp.dv_mps / raw.dt_s)?;
                if let Some(kf) = self.kf.as_mut() {
                    kf.accumulate(mech.state(), &bridge)?;
                }
                mech.step(&bridge)?;
                self.counters.imu_gaps_bridged += 1;
            }
            if let Some(kf) = self.kf.as_mut() {
                kf.accumulate(mech.state(), &comp)?;
            }
            mech.step(&comp)?;
            self.counters.imu_samples += 1;
        }
        self.last_raw = Some(*raw);
        Ok(())
    }

    fn check_epoch(&mut self, what: &'static str, time: GpsTime) -> Result<(), NavError> {
        if let Some(m) = &self.mech {
            let ins_time = m.state().time;
            if ins_time != time {
                self.counters.late_rejected += 1;
                return Err(NavError::NotAtEpoch { what, time, ins_time, late_s: ins_time.seconds_since(time) });
            }
        }
        Ok(())
    }

    /// Levelled roll and pitch from the mean specific force at rest, or level if the vehicle moves.
    fn levelled(&self) -> (f64, f64, bool) {
        if self.rest.at_rest(&self.cfg) {
            if let Some(f) = self.rest.mean_f() {
                // f_b = -C_n^b g_n: roll = atan2(-f_y, -f_z), pitch = atan2(f_x, sqrt(f_y^2 + f_z^2)).
                return ((-f.y).atan2(-f.z), f.x.atan2((f.y * f.y + f.z * f.z).sqrt()), true);
            }
        }
        (0.0, 0.0, false)
    }

    fn start(
        &mut self,
        time: GpsTime,
        antenna: &Geodetic,
        sigma_ned_m: &Vector3<f64>,
        vel_ned: Vector3<f64>,
        heading: Option<(f64, f64)>,
    ) -> Result<(), NavError> {
        let d = std::f64::consts::PI / 180.0;
        let (roll, pitch, levelled) = self.levelled();
        let (heading_rad, heading_sigma) = heading.unwrap_or((0.0, std::f64::consts::PI));
        let att = Euler::new(roll, pitch, heading_rad);
        let mut nav = NavState::from_geodetic(time, antenna, &vel_ned, &att);
        nav.pos_e_m -= nav.att_be * self.cfg.antenna_lever_b_m;
        let tilt = if levelled { 0.5 * d } else { 5.0 * d };
        // Attitude sigma in NED, rotated to ECEF as a diagonal bound (ECEF axes mix tilt and heading).
        let c_ne = earth::c_ne(antenna.lat_rad, antenna.lon_rad);
        let p_ned = Matrix3::from_diagonal(&Vector3::new(tilt * tilt, tilt * tilt, heading_sigma * heading_sigma));
        let p_e = c_ne * p_ned * c_ne.transpose();
        let att_sigma = Vector3::new(p_e[(0, 0)].sqrt(), p_e[(1, 1)].sqrt(), p_e[(2, 2)].sqrt());
        let pos_sigma = sigma_ned_m.max().max(self.cfg.position_sigma_floor_m) * self.cfg.position_sigma_scale.max(1.0);
        let set = match self.cfg.alignment {
            AlignmentMode::NineFirst if !matches!(self.status, Status::Navigating) => StateSet::Nav9,
            _ => self.cfg.state_set,
        };
        let lc = self.cfg.layout_config(pos_sigma, 0.5, att_sigma, set == StateSet::Nav9);
        let mut blocks = lc.blocks(set)?;
        if set != StateSet::Nav9 {
            blocks.extend(self.extra_blocks()?);
        }
        let mut kf = ErrorStateFilter::new(StateLayout::new(blocks)?, self.cfg.filter)?;
        // The attitude prior as the full rotated NED covariance (correlated in ECEF).
        let (o, _) =
            kf.layout().range(BlockId::Attitude).ok_or(ins_kf::Error::UnknownBlock { block: BlockId::Attitude })?;
        let mut p = kf.covariance().clone();
        p.view_mut((o, o), (3, 3)).copy_from(&p_e);
        kf.set_covariance(p)?;
        self.mech = Some(Mechanizer::new(nav)?);
        self.kf = Some(kf);
        self.dd_start = None;
        self.status = if set == StateSet::Nav9 { Status::Aligning } else { Status::Navigating };
        if !self.heading_known {
            // Without a heading the navigator holds position only; it still counts as initialising.
            self.status = Status::Initializing;
        }
        Ok(())
    }

    fn extra_blocks(&self) -> Result<Vec<Arc<dyn StateBlock>>, NavError> {
        let mut v: Vec<Arc<dyn StateBlock>> = Vec::new();
        if let Some(m) = self.cfg.odometer_scale {
            v.push(Arc::new(ParamBlock::odometer_scale(m)?));
        }
        if let Some(m) = self.cfg.lever_arm_state {
            v.push(Arc::new(ParamBlock::lever_arm(m)?));
        }
        Ok(v)
    }

    /// Apply a GNSS position fix at the current INS epoch (initialises the navigator at the first fix).
    /// Returns whether the fix was used (false: rejected by the gate, counted).
    pub fn gnss_position(&mut self, fix: &GnssFix) -> Result<bool, NavError> {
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
        if self.mech.is_none() {
            if self.last_raw.is_none() {
                return Ok(false);
            }
            let heading = match self.cfg.heading {
                HeadingInit::Given { heading_rad, sigma_rad } => {
                    self.heading_known = true;
                    Some((heading_rad, sigma_rad))
                }
                HeadingInit::GnssVelocity { .. } => None,
            };
            let t = self.last_raw.map(|s| s.t_end).unwrap_or(fix.time);
            if t != fix.time {
                // The navigator starts at an IMU sample end; the fix must be at that time.
                self.counters.late_rejected += 1;
                return Ok(false);
            }
            self.start(fix.time, &fix.position, &fix.sigma_ned_m, Vector3::zeros(), heading)?;
            return Ok(true);
        }
        self.check_epoch("GNSS position", fix.time)?;
        let sigma = (fix.sigma_ned_m * self.cfg.position_sigma_scale).map(|s| s.max(self.cfg.position_sigma_floor_m));
        let model = GnssPosition::new(FixPosition::Geodetic(fix.position), sigma, self.cfg.antenna_lever_b_m)?;
        let nav = *self.state().ok_or(NavError::Config { field: "state", value: 0.0, reason: "not initialised" })?;
        let m = model.measurement(&nav)?;
        // While the heading is unknown, hold the solution to the fixes with a wide gate.
        // The gate is overridden only for a fix within reach (10 km): a wrong fix that far off is refused
        // whatever the filter thinks, so that one absurd fix cannot blow up the covariance.
        let within_reach = m.innovation.amax() < MAX_UNGATED_INNOVATION_M;
        let override_gate = self.consecutive_rejections >= self.cfg.max_consecutive_rejections && within_reach;
        let gate = if (self.status == Status::Initializing && within_reach) || override_gate {
            Gate::None
        } else {
            self.cfg.gate()
        };
        let kf = self.kf.as_mut().ok_or(NavError::Config { field: "filter", value: 0.0, reason: "not initialised" })?;
        let rep = kf.update(&m, gate)?;
        if rep.rejected {
            self.counters.position_rejected += 1;
            self.consecutive_rejections += 1;
            self.push_nis(f64::INFINITY);
            return Ok(false);
        }
        if override_gate {
            self.counters.gate_overrides += 1;
        }
        self.consecutive_rejections = 0;
        self.counters.position_updates += 1;
        self.push_nis(rep.nis / 3.0);
        self.close_loop()?;
        if self.cfg.zupt_sigma_mps.is_some() {
            self.zupt_if_at_rest()?;
        }
        self.maybe_validate()?;
        Ok(true)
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
        // A pending double-difference start holds the INS position at its epoch: its clone's estimated
        // error is fed back into that stored position before the reset zeroes it.
        if let Some(start) = self.dd_start.as_mut() {
            if let Some((o, _)) = kf.layout().range(BlockId::PositionClone(start.tag)) {
                let dx = kf.error_state();
                start.nav.pos_e_m -= Vector3::new(dx[o], dx[o + 1], dx[o + 2]);
            }
        }
        let mut nav = *mech.state();
        kf.apply_correction(&mut nav, &mut self.comp, &mut self.aux)?;
        mech.correct(nav)?;
        Ok(())
    }

    fn zupt_if_at_rest(&mut self) -> Result<(), NavError> {
        let Some(sigma) = self.cfg.zupt_sigma_mps else { return Ok(()) };
        if !self.rest.at_rest(&self.cfg) {
            return Ok(());
        }
        let (Some(kf), Some(mech)) = (self.kf.as_mut(), self.mech.as_ref()) else { return Ok(()) };
        let m = Zupt::new(sigma)?.measurement(mech.state())?;
        let rep = kf.update(&m, Gate::ChiSquare(0.9999))?;
        if !rep.rejected {
            self.counters.zupt_updates += 1;
            self.close_loop()?;
        }
        Ok(())
    }

    /// Apply a GNSS velocity at the current INS epoch: first motion, heading initialisation and
    /// validation; a measurement update too if `use_gnss_velocity`.
    pub fn gnss_velocity(
        &mut self,
        time: GpsTime,
        vel_ned_mps: &Vector3<f64>,
        sigma_ned_mps: &Vector3<f64>,
    ) -> Result<(), NavError> {
        if self.mech.is_none() {
            return Ok(());
        }
        self.check_epoch("GNSS velocity", time)?;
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
        let speed = vel_ned_mps.xy().norm();
        let track = vel_ned_mps.y.atan2(vel_ned_mps.x);
        if speed >= self.cfg.track_min_speed_mps && self.first_motion.is_none() {
            self.first_motion = Some(time);
        }
        if !self.heading_known {
            if let HeadingInit::GnssVelocity { min_speed_mps, sigma_rad } = self.cfg.heading {
                if speed >= min_speed_mps {
                    let nav = *self.state().ok_or(NavError::Config {
                        field: "state",
                        value: 0.0,
                        reason: "not initialised",
                    })?;
                    let antenna = earth::ecef_to_geodetic(&(nav.pos_e_m + nav.att_be * self.cfg.antenna_lever_b_m));
                    let sig =
                        self.kf.as_ref().and_then(|k| k.block_sigma(BlockId::Position).ok()).unwrap_or(vec![1.0; 3]);
                    self.heading_known = true;
                    // Roll and pitch: keep what the INS has (levelled at rest and held by ZUPTs).
                    let e = nav.euler();
                    self.rest = RestDetector::default();
                    self.start_with_attitude(
                        time,
                        &antenna,
                        &Vector3::new(sig[0], sig[1], sig[2]),
                        *vel_ned_mps,
                        e.roll_rad,
                        e.pitch_rad,
                        track,
                        sigma_rad,
                    )?;
                    return Ok(());
                }
            }
            return Ok(());
        }
        if speed >= self.cfg.track_min_speed_mps {
            let h = self.state().map(|s| s.euler().heading_rad).unwrap_or(0.0);
            self.track_diff.push_back(wrap_pi(h - track).abs());
            while self.track_diff.len() > self.cfg.validation_epochs.max(1) {
                self.track_diff.pop_front();
            }
            // Still aligning with a heading seeded from the track, and the heading has wandered off it (an
            // unestimated gyro bias of hundreds of deg/h does that in seconds): seed it again.
            if self.status == Status::Aligning
                && matches!(self.cfg.heading, HeadingInit::GnssVelocity { .. })
                && self.track_diff.len() >= self.cfg.validation_epochs.max(1)
                && median(&self.track_diff) > self.cfg.reseed_heading_rad
            {
                self.reseed_heading(track)?;
            }
        }
        if self.cfg.use_gnss_velocity {
            let sigma = sigma_ned_mps.map(|s| s.max(self.cfg.velocity_sigma_floor_mps));
            let nav =
                *self.state().ok_or(NavError::Config { field: "state", value: 0.0, reason: "not initialised" })?;
            let model = GnssVelocity::from_ned(
                *vel_ned_mps,
                &nav.geodetic(),
                sigma,
                self.cfg.antenna_lever_b_m,
                self.last_w_b,
            )?
            .with_gyro_blocks(self.cfg.gyro_blocks(self.status));
            let m = model.measurement(&nav)?;
            if let Some(kf) = self.kf.as_mut() {
                let rep = kf.update(&m, self.cfg.gate())?;
                if !rep.rejected {
                    self.counters.velocity_updates += 1;
                    self.close_loop()?;
                }
            }
        }
        self.maybe_validate()
    }

    /// Set the heading to `heading_rad`, keeping roll, pitch, position and velocity, with the heading
    /// variance of the initialisation and its correlations cleared.
    fn reseed_heading(&mut self, heading_rad: f64) -> Result<(), NavError> {
        let HeadingInit::GnssVelocity { sigma_rad, .. } = self.cfg.heading else { return Ok(()) };
        let (Some(mech), Some(kf)) = (self.mech.as_mut(), self.kf.as_mut()) else { return Ok(()) };
        let mut nav = *mech.state();
        let e = nav.euler();
        let q_ne = nav.q_ne();
        nav.att_be = q_ne * Euler::new(e.roll_rad, e.pitch_rad, heading_rad).to_quaternion();
        mech.correct(nav)?;
        // Attitude covariance: the tilt part kept, heading (about local down) replaced.
        let (o, _) =
            kf.layout().range(BlockId::Attitude).ok_or(ins_kf::Error::UnknownBlock { block: BlockId::Attitude })?;
        let c_ne = q_ne.to_rotation_matrix().into_inner();
        let mut p = kf.covariance().clone();
        let pa = c_ne.transpose() * p.fixed_view::<3, 3>(o, o) * c_ne;
        let pn =
            Matrix3::new(pa[(0, 0)], pa[(0, 1)], 0.0, pa[(1, 0)], pa[(1, 1)], 0.0, 0.0, 0.0, sigma_rad * sigma_rad);
        for i in 0..p.nrows() {
            for k in 0..3 {
                if !(o..o + 3).contains(&i) {
                    p[(i, o + k)] = 0.0;
                    p[(o + k, i)] = 0.0;
                }
            }
        }
        p.fixed_view_mut::<3, 3>(o, o).copy_from(&(c_ne * pn * c_ne.transpose()));
        kf.set_covariance(p)?;
        self.track_diff.clear();
        self.counters.heading_reseeds += 1;
        Ok(())
    }

    fn start_with_attitude(
        &mut self,
        time: GpsTime,
        antenna: &Geodetic,
        sigma_ned_m: &Vector3<f64>,
        vel_ned: Vector3<f64>,
        roll: f64,
        pitch: f64,
        heading: f64,
        heading_sigma: f64,
    ) -> Result<(), NavError> {
        // Re-initialise with the heading from the track, keeping levelled roll and pitch.
        let keep = self.rest.clone();
        self.start(time, antenna, sigma_ned_m, vel_ned, Some((heading, heading_sigma)))?;
        self.rest = keep;
        if let Some(mech) = self.mech.as_mut() {
            let mut nav = *mech.state();
            let e = Euler::new(roll, pitch, heading);
            nav.att_be = nav.q_ne() * e.to_quaternion();
            nav.pos_e_m = earth::geodetic_to_ecef(antenna) - nav.att_be * self.cfg.antenna_lever_b_m;
            mech.correct(nav)?;
        }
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
            // covariance kept and the new blocks' priors.
            let lc = self.cfg.layout_config(1.0, 1.0, Vector3::repeat(0.01), false);
            let mut all = lc.blocks(self.cfg.state_set)?;
            all.extend(self.extra_blocks()?);
            if let Some(kf) = self.kf.as_mut() {
                let mut grown = kf.clone();
                grown.expand(all[3..].to_vec())?;
                let mut full = ErrorStateFilter::new(StateLayout::new(all)?, self.cfg.filter)?;
                full.set_covariance(grown.covariance().clone())?;
                *kf = full;
            }
            self.status = Status::Navigating;
        }
        Ok(())
    }

    /// Apply a wheel speed at the current INS epoch. Returns whether it was used.
    pub fn wheel_speed(&mut self, w: &WheelObs) -> Result<bool, NavError> {
        if !matches!(self.status, Status::Aligning | Status::Navigating) {
            return Ok(false);
        }
        self.check_epoch("wheel speed", w.time)?;
        let nav = *self.state().ok_or(NavError::Config { field: "state", value: 0.0, reason: "not initialised" })?;
        let has_scale = self.kf.as_ref().is_some_and(|k| k.layout().contains(BlockId::OdometerScale));
        let block = if has_scale { OdometerScaleBlock::Estimated } else { OdometerScaleBlock::Fixed };
        let model = WheelSpeed::new(w.speed_mps, self.cfg.wheel_sigma_mps, self.cfg.wheel_lever_b_m, self.last_w_b)?
            .with_odometer_scale(self.aux.odometer_scale, block)?
            .with_gyro_blocks(self.cfg.gyro_blocks(self.status));
        let m = model.measurement(&nav)?;
        let kf = self.kf.as_mut().ok_or(NavError::Config { field: "filter", value: 0.0, reason: "not initialised" })?;
        let rep = kf.update(&m, self.cfg.gate())?;
        if rep.rejected {
            self.counters.wheel_rejected += 1;
            return Ok(false);
        }
        self.counters.wheel_updates += 1;
        self.close_loop()?;
        Ok(true)
    }

    /// Apply the non-holonomic constraint at the current epoch (if configured and moving).
    pub fn nhc(&mut self) -> Result<bool, NavError> {
        let sigma = self.cfg.nhc_sigma_mps;
        if !matches!(self.status, Status::Aligning | Status::Navigating) {
            return Ok(false);
        }
        let nav = *self.state().ok_or(NavError::Config { field: "state", value: 0.0, reason: "not initialised" })?;
        if nav.vel_e_mps.norm() < 1.0 {
            return Ok(false);
        }
        let m = Nhc::new(sigma, sigma, self.cfg.wheel_lever_b_m, self.last_w_b)?
            .with_gyro_blocks(self.cfg.gyro_blocks(self.status))
            .measurement(&nav)?;
        let kf = self.kf.as_mut().ok_or(NavError::Config { field: "filter", value: 0.0, reason: "not initialised" })?;
        let rep = kf.update(&m, self.cfg.gate())?;
        if rep.rejected {
            return Ok(false);
        }
        self.counters.nhc_updates += 1;
        self.close_loop()?;
        Ok(true)
    }

    /// Apply a carrier-phase epoch at the current INS epoch: a double-difference update against the
    /// previous epoch's clone (if any), then a new clone for the next interval. `select` limits the
    /// satellites (e.g. the best 2 or 3 of an outage); `None` uses all. Returns whether an update was applied.
    pub fn carrier_epoch(&mut self, obs: Arc<ObsEpoch>, select: Option<&[gnss_obs::SvId]>) -> Result<bool, NavError> {
        if !matches!(self.status, Status::Aligning | Status::Navigating) {
            self.end_carrier()?;
            return Ok(false);
        }
        self.check_epoch("carrier phase", obs.time)?;
        let nav = *self.state().ok_or(NavError::Config { field: "state", value: 0.0, reason: "not initialised" })?;
        let mut used = false;
        if let Some(start) = self.dd_start.clone() {
            let dt = obs.time.seconds_since(start.nav.time);
            if dt > 0.0 && dt <= self.cfg.dd_max_interval_s {
                let mut cfg = self.cfg.dd.clone();
                cfg.clone_id = start.tag;
                cfg.selected = select.map(|s| s.to_vec());
                match tdcp::double_differences(&start.obs, &obs, &start.nav, &nav, &self.cfg.antenna_lever_b_m, &cfg) {
                    Ok(dd) => {
                        let kf = self.kf.as_mut().ok_or(NavError::Config {
                            field: "filter",
                            value: 0.0,
                            reason: "not initialised",
                        })?;
                        // As for the fixes: after too many consecutive gate rejections the next one is applied
                        // ungated (the model's own slip screening has already run), so that a drifted INS is
                        // pulled back instead of locking the carrier phase out exactly when it is needed.
                        let override_gate = self.consecutive_dd_rejections >= self.cfg.max_consecutive_rejections;
                        let gate = if override_gate { Gate::None } else { self.cfg.gate() };
                        let rep = kf.update(&dd.measurement, gate)?;
                        if rep.rejected {
                            self.counters.dd_rejected += 1;
                            self.consecutive_dd_rejections += 1;
                        } else {
                            self.counters.dd_updates += 1;
                            self.consecutive_dd_rejections = 0;
                            used = true;
                            self.close_loop()?;
                        }
                    }
                    Err(_) => self.counters.dd_rejected += 1,
                }
            }
        }
        self.end_carrier()?;
        self.dd_tag = (self.dd_tag + 1) % DRIFT_CLONE_TAG;
        let tag = self.dd_tag;
        if let Some(kf) = self.kf.as_mut() {
            kf.clone_position(tag)?;
        }
        let nav = *self.state().ok_or(NavError::Config { field: "state", value: 0.0, reason: "not initialised" })?;
        self.dd_start = Some(DdStart { tag, nav, obs });
        Ok(used)
    }

    /// Start measuring the position change from now: a position clone with the reserved tag
    /// [`DRIFT_CLONE_TAG`], so that [`Navigator::drift_sigma_ned_m`] can give the 1-sigma of
    /// `r(now later) - r(now)` from the filter's own covariance (the outage sweep's drift sigma).
    pub fn start_drift_clone(&mut self) -> Result<(), NavError> {
        if let Some(kf) = self.kf.as_mut() {
            if kf.layout().contains(BlockId::PositionClone(DRIFT_CLONE_TAG)) {
                kf.drop_block(BlockId::PositionClone(DRIFT_CLONE_TAG))?;
            }
            kf.clone_position(DRIFT_CLONE_TAG)?;
        }
        Ok(())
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

    /// Forget any pending double-difference interval (its clone is dropped).
    pub fn end_carrier(&mut self) -> Result<(), NavError> {
        if let Some(start) = self.dd_start.take() {
            if let Some(kf) = self.kf.as_mut() {
                let id = BlockId::PositionClone(start.tag);
                if kf.layout().contains(id) {
                    kf.drop_block(id)?;
                }
            }
        }
        Ok(())
    }

    /// The current solution with its sigmas (None before initialisation).
    pub fn solution(&self) -> Option<Solution> {
        let mech = self.mech.as_ref()?;
        let kf = self.kf.as_ref()?;
        let nav = *mech.state();
        let g = nav.geodetic();
        let c_en = earth::c_ne(g.lat_rad, g.lon_rad).transpose();
        let p = kf.covariance();
        let ned_sig = |id: BlockId| -> Vector3<f64> {
            kf.layout()
                .range(id)
                .map(|(o, _)| {
                    let b = p.fixed_view::<3, 3>(o, o).into_owned();
                    let n = c_en * b * c_en.transpose();
                    Vector3::new(n[(0, 0)].sqrt(), n[(1, 1)].sqrt(), n[(2, 2)].sqrt())
                })
                .unwrap_or_default()
        };
        let m = &self.comp.gyro_matrix;
        Some(Solution {
            nav,
            sigma_pos_ned_m: ned_sig(BlockId::Position),
            sigma_vel_ned_mps: ned_sig(BlockId::Velocity),
            sigma_att_ned_rad: ned_sig(BlockId::Attitude),
            status: self.status,
            gyro_bias_radps: self.comp.gyro_bias_radps,
            accel_bias_mps2: self.comp.accel_bias_mps2,
            gyro_z_column: Vector3::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
        })
    }

    /// 1-sigma north/east/down of the IMU position, m (the attitude's contribution at the antenna, through
    /// the lever arm, is below 1 mm for lever arms under a metre and left out).
    pub fn position_sigma_ned_m(&self) -> Option<Vector3<f64>> {
        self.solution().map(|s| s.sigma_pos_ned_m)
    }
}
