//! The navigator's settings, in SI units.

use gnss_obs::tdcp::{PhaseSign, SatStateEpoch, TdcpConfig};
use ins_kf::{ErrorModel, FilterConfig, Gate, StateSet, TriadModel};
use nalgebra::Vector3;

use crate::NavError;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// IMU noise and error model, in SI units, per body axis (FRD) where a triad's axes differ: the filter
/// resolves the white noise of each sensor axis in ECEF with the attitude (`C_b^e diag(q) C_e^b`), and its
/// bias states are body-resolved, one per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuNoise {
    /// Gyro angle random walk per body axis x, y, z, rad/sqrt(s).
    pub gyro_arw_rad_per_sqrt_s: Vector3<f64>,
    /// Accelerometer velocity random walk per body axis, (m/s)/sqrt(s).
    pub accel_vrw_mps_per_sqrt_s: Vector3<f64>,
    /// Gyro bias model per body axis (rad/s): turn-on sigma as prior, instability as its driving noise.
    pub gyro_bias: TriadModel,
    /// Accelerometer bias model per body axis (m/s^2).
    pub accel_bias: TriadModel,
    /// Gyro z-column (z scale, x/y into z) model, dimensionless.
    pub gyro_z_column: ErrorModel,
    /// Gyro scale-factor model per axis (the 21-state set), dimensionless.
    pub gyro_scale: ErrorModel,
    /// Accelerometer scale-factor model per axis (the 21-state set), dimensionless.
    pub accel_scale: ErrorModel,
}

impl ImuNoise {
    /// The SiIMU01 from the workspace's one preset, [`ins_core::ImuSpec::siimu01`] (the paper's Tables 2, 5
    /// and 6), through [`ImuNoise::from_spec`].
    pub fn siimu01() -> Self {
        Self::from_spec(&ins_core::ImuSpec::siimu01())
    }

    /// The filter's noise model of an IMU specification: white noise and bias instability per axis as the
    /// specification gives them; the turn-on biases are the prior of a random walk with the PSD of the
    /// Gauss-Markov instability (`2 sigma^2 / tau`, per axis), which keeps the turn-on variance instead of
    /// letting a decaying model forget it; the z column and the scale factors get the scale-factor figure
    /// (the z column: the larger of it and the misalignment).
    pub fn from_spec(s: &ins_core::ImuSpec) -> Self {
        let (g, a) = (&s.gyro, &s.accel);
        Self {
            gyro_arw_rad_per_sqrt_s: g.arw_rad_per_rts,
            accel_vrw_mps_per_sqrt_s: a.vrw_mps_per_rts,
            gyro_bias: TriadModel::random_walk(Vector3::repeat(g.turn_on_bias_radps), g.bias_psd_rad2ps3()),
            accel_bias: TriadModel::random_walk(Vector3::repeat(a.turn_on_bias_mps2), a.bias_psd_m2ps5()),
            gyro_z_column: ErrorModel::random_constant(g.scale_factor.max(g.misalignment_rad)),
            gyro_scale: ErrorModel::random_constant(g.scale_factor),
            accel_scale: ErrorModel::random_constant(a.scale_factor),
        }
    }
}

/// How the heading is first obtained.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HeadingInit {
    /// From the GNSS track once the horizontal speed exceeds `min_speed_mps`: the GNSS velocity where the
    /// receiver gives one, else the velocity between successive position fixes. Heading sigma after
    /// initialisation: `sigma_rad`.
    GnssVelocity {
        /// Speed threshold, m/s.
        min_speed_mps: f64,
        /// Heading sigma at initialisation, rad.
        sigma_rad: f64,
    },
    /// A given heading with a given sigma (the filter pulls it in from motion; while aligning, a heading
    /// that the GNSS track contradicts for the whole validation window is re-seeded from the track, so even
    /// a heading 180 deg off is recovered).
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

/// A known initial state: what a user knows at the start of a recording (each part optional, each with its
/// sigma). Position always comes from the first GNSS fix.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct InitialState {
    /// Initial velocity of the IMU, NED, m/s, and its 1-sigma per axis, m/s.
    pub velocity_ned_mps: Option<(Vector3<f64>, f64)>,
    /// Initial attitude (roll, pitch, heading of the body frame, rad) and its 1-sigma (roll, pitch, heading),
    /// rad. With it the heading is known from the start.
    pub attitude: Option<(ins_core::Euler, Vector3<f64>)>,
    /// Initial gyro bias estimate, body, rad/s (compensated from the first sample).
    pub gyro_bias_radps: Vector3<f64>,
    /// Initial accelerometer bias estimate, body, m/s^2.
    pub accel_bias_mps2: Vector3<f64>,
}

/// How measurements that disagree with the prediction are treated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobustConfig {
    /// IGG-III weighting of every update ([`Gate::Robust`]): full weight up to `downweight_from` sigmas per
    /// degree of freedom, less weight up to `reject_from`, rejected beyond.
    pub downweight_from: f64,
    /// See `downweight_from`.
    pub reject_from: f64,
    /// The fault window, s. A run of rejected position fixes that begins with a jump against the INS (the
    /// innovation minus the post-fit residual of the last fix used, beyond 5 sigma of two fixes' noise plus
    /// the INS's growth since, and at least 1 m) is a fix fault: bridged by the change between its fixes (a
    /// constant fault cancels in it), with every fix nearer the fault's offset than the INS rejected
    /// whatever the gate says, over when the fixes come back to the INS. A fault whose last 5 s show one
    /// offset once it has lasted this long is a real change of the GNSS solution (a receiver
    /// re-converging): the position is re-anchored to the fixes; past twice this long it is re-anchored
    /// anyway (the INS has coasted too long to judge the fixes).
    pub fault_window_s: f64,
    /// Adapt to the data, on the fixes the fault detector accepts only: estimate a scale of the fixes'
    /// reported variances (never below 1: receivers' sigmas are rarely calibrated) from the innovation minus
    /// the previous fix's post-fit residual (the two fixes' noise: the INS error cancels, so an optimistic
    /// IMU model is not taken for noisy fixes), and scale the covariance up when the median NIS of the last
    /// fixes is twice a consistent filter's (fading memory: an IMU noise model that is too optimistic). An
    /// open fix fault neither fades nor adapts. Off: the noise model is taken as it is.
    pub adapt_noise: bool,
}

impl Default for RobustConfig {
    fn default() -> Self {
        Self { downweight_from: 2.5, reject_from: 8.0, fault_window_s: 30.0, adapt_noise: false }
    }
}

impl RobustConfig {
    /// The filter gate these settings make.
    pub fn gate(&self) -> Gate {
        Gate::Robust { downweight_from: self.downweight_from, reject_from: self.reject_from }
    }
}

/// Online self-calibration: installation parameters the filter estimates, each a block of the error state
/// (once the full state set is in, like the other extra blocks) with its prior, and each with the value the
/// navigator starts from. A parameter without a model is not estimated; its starting value is still used,
/// as a fixed value, by the measurement models (they read every [`ins_kf::AuxParams`] value).
///
/// The GNSS antenna lever arm ([`NavConfig::lever_arm_state`], starting at [`NavConfig::antenna_lever_b_m`])
/// and the wheel scale factor ([`NavConfig::odometer_scale`]) have their own fields; the wheel lever arm starts
/// at [`NavConfig::wheel_lever_b_m`].
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SelfCalibration {
    /// IMU-to-GNSS time offset to start from, s: the GNSS time tag of an event is its IMU time tag plus this
    /// ([`ins_kf::AuxParams::time_offset_s`]).
    pub time_offset_s: f64,
    /// Estimate the time offset: its model, s ([`ins_kf::BlockId::TimeOffset`]).
    pub time_offset: Option<ErrorModel>,
    /// IMU-to-vehicle mounting to start from: roll, pitch, yaw of the vehicle frame against the body frame,
    /// rad (`C_v^b = Rz(yaw) Ry(pitch) Rx(roll)`, [`ins_kf::AuxParams::mounting_vb`]). Used by NHC and the
    /// wheel speed.
    pub mounting_rpy_rad: Vector3<f64>,
    /// Estimate the mounting: its model, rad per vehicle axis ([`ins_kf::BlockId::Mounting`]).
    pub mounting: Option<ErrorModel>,
    /// Wheel-speed latency to start from, s: the speed output at `t` is the speed at `t - latency`.
    pub wheel_latency_s: f64,
    /// Estimate the wheel latency: its model, s ([`ins_kf::BlockId::WheelLatency`]).
    pub wheel_latency: Option<ErrorModel>,
    /// Estimate the wheel lever arm: its model, m per body axis ([`ins_kf::BlockId::WheelLeverArm`]).
    pub wheel_lever_arm: Option<ErrorModel>,
    /// Wheel scale-factor error to start from, dimensionless ([`ins_kf::AuxParams::odometer_scale`]; it is
    /// estimated with [`NavConfig::odometer_scale`]).
    pub wheel_scale: f64,
}

/// The largest time offset or latency accepted, s.
pub const MAX_TIME_OFFSET_S: f64 = 10.0;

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
    /// Estimate the full gyro scale-factor and misalignment matrix (9 elements): its model (dimensionless).
    pub gyro_matrix_state: Option<ErrorModel>,
    /// Estimate the full accelerometer scale-factor and misalignment matrix (9 elements).
    pub accel_matrix_state: Option<ErrorModel>,
    /// Time offset, mounting and wheel latency and lever arm: their starting values and which are estimated.
    pub calibration: SelfCalibration,
    /// Alignment procedure.
    pub alignment: AlignmentMode,
    /// How heading is first obtained.
    pub heading: HeadingInit,
    /// What is known at the start besides the first fix.
    pub initial: InitialState,
    /// GNSS antenna lever arm, body FRD, IMU to antenna phase centre, m.
    pub antenna_lever_b_m: Vector3<f64>,
    /// Wheel contact point lever arm, body FRD, m.
    pub wheel_lever_b_m: Vector3<f64>,
    /// Robust weighting and fault handling.
    pub robust: RobustConfig,
    /// Floor on each GNSS position sigma, m.
    pub position_sigma_floor_m: f64,
    /// Scale applied to the fixes' reported sigmas.
    pub position_sigma_scale: f64,
    /// Use GNSS velocity as a measurement too (not only for heading).
    pub use_gnss_velocity: bool,
    /// GNSS velocity sigma floor, m/s.
    pub velocity_sigma_floor_mps: f64,
    /// The receiver's velocity latency against its positions, s: a velocity tagged `t` is the antenna's at
    /// GNSS time `t - velocity_latency_s` ([`gnss_obs::GnssVelocity::with_latency_s`]). 0: none.
    pub velocity_latency_s: f64,
    /// Non-holonomic constraint sigma, m/s (lateral, and vertical unless `nhc_vertical_sigma_mps`).
    pub nhc_sigma_mps: f64,
    /// The vertical NHC sigma where it differs from the lateral, m/s.
    pub nhc_vertical_sigma_mps: Option<f64>,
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
    /// While aligning: re-seed the heading from the track when the median disagreement over the
    /// validation window exceeds this, rad.
    pub reseed_heading_rad: f64,
    /// Minimum speed for a GNSS track to be compared with the heading, m/s.
    pub track_min_speed_mps: f64,
    /// Longest IMU gap bridged by holding the last rates, s. Longer gaps are coasted and re-initialise the
    /// filter at the next fix (keeping the attitude, a heading still known and the IMU calibration), counted
    /// and marked in the solution.
    pub max_gap_s: f64,
    /// Filter settings.
    pub filter: FilterConfig,
    /// The window over which the rate and specific force that measurement models read at an epoch are
    /// averaged, s (the latest sample alone where it is longer). Default 0.1 s: its first null at 10 Hz
    /// removes the engine and road vibration of a car-mounted IMU (tens of Hz) and passes the vehicle's
    /// motion (under 2 Hz); 0 reads the latest sample.
    pub context_window_s: f64,
    /// At-rest detector: gyro magnitude (bias removed) below this, rad/s, over the detection window.
    pub static_gyro_radps: f64,
    /// At-rest detector: specific-force standard deviation below this, m/s^2.
    pub static_accel_std_mps2: f64,
    /// At-rest detector window, s.
    pub static_window_s: f64,
}

impl NavConfig {
    /// The SiIMU01 ([`ImuNoise::siimu01`]) with the algorithm defaults of [`NavConfig::new`].
    pub fn siimu01() -> Self {
        Self::new(ImuNoise::siimu01())
    }

    /// An IMU's noise model with the navigator's algorithm defaults: 18 states, the paper's alignment (9
    /// states until the heading is validated over 10 epochs within 2 deg), heading from the GNSS track above
    /// 3 m/s, robust weighting, ZUPT at rest, zero lever arms. Set the lever arms and the measurement sigmas
    /// of your sensors.
    pub fn new(imu: ImuNoise) -> Self {
        Self {
            imu,
            state_set: StateSet::ZColumn18,
            odometer_scale: None,
            lever_arm_state: None,
            gyro_matrix_state: None,
            accel_matrix_state: None,
            calibration: SelfCalibration::default(),
            alignment: AlignmentMode::NineFirst,
            heading: HeadingInit::GnssVelocity { min_speed_mps: 3.0, sigma_rad: 5.0 * DEG },
            initial: InitialState::default(),
            antenna_lever_b_m: Vector3::zeros(),
            wheel_lever_b_m: Vector3::zeros(),
            robust: RobustConfig::default(),
            position_sigma_floor_m: 0.01,
            position_sigma_scale: 1.0,
            use_gnss_velocity: false,
            velocity_sigma_floor_mps: 0.03,
            velocity_latency_s: 0.0,
            nhc_sigma_mps: 0.1,
            nhc_vertical_sigma_mps: None,
            zupt_sigma_mps: Some(0.02),
            wheel_sigma_mps: 0.05,
            dd: TdcpConfig::new(PhaseSign::SameAsRange, SatStateEpoch::TransmitTimeTransmitFrame),
            dd_max_interval_s: 2.5,
            heading_tolerance_rad: 2.0 * DEG,
            validation_epochs: 10,
            reseed_heading_rad: 6.0 * DEG,
            track_min_speed_mps: 3.0,
            max_gap_s: 0.5,
            filter: FilterConfig::default(),
            context_window_s: 0.1,
            static_gyro_radps: 3.0 * DEG,
            static_accel_std_mps2: 0.3,
            static_window_s: 1.0,
        }
    }

    /// Check every value: finite, positive where a sigma or a time, physical where a length.
    pub fn validate(&self) -> Result<(), NavError> {
        let bad =
            |field: &'static str, value: f64, reason: &'static str| Err(NavError::Config { field, value, reason });
        for (field, v) in [
            ("position_sigma_floor_m", self.position_sigma_floor_m),
            ("position_sigma_scale", self.position_sigma_scale),
            ("velocity_sigma_floor_mps", self.velocity_sigma_floor_mps),
            ("wheel_sigma_mps", self.wheel_sigma_mps),
            ("nhc_sigma_mps", self.nhc_sigma_mps),
            ("heading_tolerance_rad", self.heading_tolerance_rad),
            ("reseed_heading_rad", self.reseed_heading_rad),
            ("track_min_speed_mps", self.track_min_speed_mps),
            ("static_window_s", self.static_window_s),
            ("static_gyro_radps", self.static_gyro_radps),
            ("static_accel_std_mps2", self.static_accel_std_mps2),
            ("dd_max_interval_s", self.dd_max_interval_s),
            ("robust.fault_window_s", self.robust.fault_window_s),
        ] {
            if !v.is_finite() || v <= 0.0 {
                return bad(field, v, "must be finite and positive");
            }
        }
        if let Some(z) = self.nhc_vertical_sigma_mps
            && (!z.is_finite() || z <= 0.0)
        {
            return bad("nhc_vertical_sigma_mps", z, "must be finite and positive");
        }
        if let Some(z) = self.zupt_sigma_mps
            && (!z.is_finite() || z <= 0.0)
        {
            return bad("zupt_sigma_mps", z, "must be finite and positive");
        }
        if !self.context_window_s.is_finite() || !(0.0..=MAX_TIME_OFFSET_S).contains(&self.context_window_s) {
            return bad("context_window_s", self.context_window_s, "must be between 0 and 10 s");
        }
        if !self.max_gap_s.is_finite() || self.max_gap_s < 0.0 || self.max_gap_s > ins_core::MAX_SAMPLE_INTERVAL_S {
            return bad("max_gap_s", self.max_gap_s, "must be between 0 and 1 s (longer gaps re-initialise)");
        }
        for (field, l) in [("antenna_lever_b_m", self.antenna_lever_b_m), ("wheel_lever_b_m", self.wheel_lever_b_m)] {
            for v in l.iter() {
                if !v.is_finite() || v.abs() > MAX_LEVER_ARM_M {
                    return bad(field, *v, "a lever arm component must be finite and within 100 m");
                }
            }
        }
        let cal = &self.calibration;
        for (field, v) in [
            ("calibration.time_offset_s", cal.time_offset_s),
            ("calibration.wheel_latency_s", cal.wheel_latency_s),
            ("velocity_latency_s", self.velocity_latency_s),
        ] {
            if !v.is_finite() || v.abs() > MAX_TIME_OFFSET_S {
                return bad(field, v, "must be finite and within 10 s");
            }
        }
        if !cal.wheel_scale.is_finite() || cal.wheel_scale.abs() > 0.5 {
            return bad("calibration.wheel_scale", cal.wheel_scale, "must be finite and within 50 %");
        }
        for v in cal.mounting_rpy_rad.iter() {
            if !v.is_finite() || v.abs() > std::f64::consts::PI {
                return bad("calibration.mounting_rpy_rad", *v, "each angle must be finite and within 180 deg");
            }
        }
        // Priors: positive, and small enough for the linearised models (a time offset known to 10 s, a
        // mounting to 30 deg, a lever arm to 10 m, a scale factor to 50 %).
        for (field, m, max) in [
            ("calibration.time_offset", cal.time_offset, MAX_TIME_OFFSET_S),
            ("calibration.wheel_latency", cal.wheel_latency, MAX_TIME_OFFSET_S),
            ("calibration.mounting", cal.mounting, 30.0 * DEG),
            ("calibration.wheel_lever_arm", cal.wheel_lever_arm, 10.0),
            ("lever_arm_state", self.lever_arm_state, 10.0),
            ("odometer_scale", self.odometer_scale, 0.5),
        ] {
            if let Some(m) = m {
                if !(m.sigma.is_finite() && m.sigma > 0.0 && m.sigma <= max) {
                    return bad(field, m.sigma, "the prior sigma must be positive and not beyond a physical bound");
                }
                if !(m.psd.is_finite() && m.psd >= 0.0) {
                    return bad(field, m.psd, "the driving-noise PSD must be finite and >= 0");
                }
            }
        }
        let k = self.robust;
        if !(k.downweight_from.is_finite() && k.downweight_from > 0.0 && k.reject_from > k.downweight_from) {
            return bad("robust.reject_from", k.reject_from, "need 0 < downweight_from < reject_from");
        }
        let n = &self.imu;
        // (field per axis x, y, z; values; largest; reason)
        let per_axis: [([&'static str; 3], Vector3<f64>, f64, &'static str); 4] = [
            (
                ["imu.gyro_arw_rad_per_sqrt_s.x", "imu.gyro_arw_rad_per_sqrt_s.y", "imu.gyro_arw_rad_per_sqrt_s.z"],
                n.gyro_arw_rad_per_sqrt_s,
                MAX_ARW_RAD_PER_SQRT_S,
                "must be positive and below 100 deg/sqrt(h)",
            ),
            (
                ["imu.accel_vrw_mps_per_sqrt_s.x", "imu.accel_vrw_mps_per_sqrt_s.y", "imu.accel_vrw_mps_per_sqrt_s.z"],
                n.accel_vrw_mps_per_sqrt_s,
                MAX_VRW_MPS_PER_SQRT_S,
                "must be positive and below 60 (m/s)/sqrt(h)",
            ),
            (
                ["imu.gyro_bias.sigma.x", "imu.gyro_bias.sigma.y", "imu.gyro_bias.sigma.z"],
                n.gyro_bias.sigma,
                MAX_GYRO_BIAS_RADPS,
                "must be positive and at most 10 deg/s: no IMU class has more",
            ),
            (
                ["imu.accel_bias.sigma.x", "imu.accel_bias.sigma.y", "imu.accel_bias.sigma.z"],
                n.accel_bias.sigma,
                MAX_ACCEL_BIAS_MPS2,
                "must be positive and at most 0.2 g (1.96 m/s^2): no IMU class has more",
            ),
        ];
        for (fields, v, max, reason) in per_axis {
            for (field, x) in fields.into_iter().zip(v.iter()) {
                if !x.is_finite() || *x <= 0.0 || *x > max {
                    return bad(field, *x, reason);
                }
            }
        }
        let (value, sigma_rad) = match self.heading {
            HeadingInit::Given { heading_rad, sigma_rad } => (heading_rad, sigma_rad),
            HeadingInit::GnssVelocity { min_speed_mps, sigma_rad } => (min_speed_mps, sigma_rad),
        };
        if !(value.is_finite() && sigma_rad.is_finite() && sigma_rad > 0.0) {
            return bad(
                "heading",
                sigma_rad,
                "heading (or speed threshold) and its sigma must be finite, the sigma positive",
            );
        }
        if let HeadingInit::GnssVelocity { min_speed_mps, .. } = self.heading
            && min_speed_mps <= 0.0
        {
            return bad("heading.min_speed_mps", min_speed_mps, "must be positive");
        }
        let i = &self.initial;
        for v in i.gyro_bias_radps.iter() {
            if !v.is_finite() || v.abs() > MAX_GYRO_BIAS_RADPS {
                return bad("initial.gyro_bias_radps", *v, "must be finite and within 10 deg/s");
            }
        }
        for v in i.accel_bias_mps2.iter() {
            if !v.is_finite() || v.abs() > MAX_ACCEL_BIAS_MPS2 {
                return bad("initial.accel_bias_mps2", *v, "must be finite and within 0.2 g (1.96 m/s^2)");
            }
        }
        if let Some((v, s)) = i.velocity_ned_mps {
            for x in v.iter() {
                if !x.is_finite() || x.abs() > 2000.0 {
                    return bad("initial.velocity_ned_mps", *x, "must be finite and within 2 km/s");
                }
            }
            if !s.is_finite() || s <= 0.0 {
                return bad("initial.velocity_sigma_mps", s, "must be finite and positive");
            }
        }
        if let Some((e, s)) = i.attitude {
            for x in [e.roll_rad, e.pitch_rad, e.heading_rad] {
                if !x.is_finite() {
                    return bad("initial.attitude", x, "must be finite");
                }
            }
            for x in s.iter() {
                if !x.is_finite() || *x <= 0.0 {
                    return bad("initial.attitude_sigma_rad", *x, "must be finite and positive");
                }
            }
        }
        Ok(())
    }
}

// The physical limits below are the one source for every check of these quantities: the run-config checks
// (gins-eval) take theirs from here, in their keys' units.

/// The longest lever arm component accepted, m (a vehicle is not 100 m long).
pub const MAX_LEVER_ARM_M: f64 = 100.0;
/// The largest angle random walk accepted, rad/sqrt(s) (100 deg/sqrt(h): worse than any MEMS gyro sold).
pub const MAX_ARW_RAD_PER_SQRT_S: f64 = 100.0 * DEG / 60.0;
/// The largest velocity random walk accepted, (m/s)/sqrt(s) (60 (m/s)/sqrt(h)).
pub const MAX_VRW_MPS_PER_SQRT_S: f64 = 1.0;
/// The largest gyro bias sigma accepted, rad/s (10 deg/s).
pub const MAX_GYRO_BIAS_RADPS: f64 = 10.0 * DEG;
/// The largest accelerometer bias sigma accepted, m/s^2 (0.2 g, 200 mg).
pub const MAX_ACCEL_BIAS_MPS2: f64 = 0.2 * 9.806_65;

#[cfg(test)]
mod tests {
    use super::*;

    /// The field a refused configuration names.
    fn refused_field(c: &NavConfig) -> &'static str {
        match c.validate() {
            Err(NavError::Config { field, .. }) => field,
            other => panic!("expected a configuration error, got {other:?}"),
        }
    }

    #[test]
    fn the_defaults_validate() {
        NavConfig::siimu01().validate().unwrap();
        NavConfig::new(ImuNoise::from_spec(&ins_core::ImuSpec::hg1700())).validate().unwrap();
    }

    /// A way to spoil a configuration.
    type Spoil = Box<dyn Fn(&mut NavConfig)>;

    #[test]
    fn each_bad_value_is_refused_naming_its_field() {
        let base = NavConfig::siimu01();
        let cases: Vec<(&str, Spoil)> = vec![
            ("position_sigma_floor_m", Box::new(|c| c.position_sigma_floor_m = 0.0)),
            ("position_sigma_scale", Box::new(|c| c.position_sigma_scale = f64::NAN)),
            ("wheel_sigma_mps", Box::new(|c| c.wheel_sigma_mps = -0.1)),
            ("static_window_s", Box::new(|c| c.static_window_s = f64::INFINITY)),
            ("robust.fault_window_s", Box::new(|c| c.robust.fault_window_s = 0.0)),
            ("zupt_sigma_mps", Box::new(|c| c.zupt_sigma_mps = Some(0.0))),
            ("max_gap_s", Box::new(|c| c.max_gap_s = 1.5)),
            ("antenna_lever_b_m", Box::new(|c| c.antenna_lever_b_m.y = 100.5)),
            ("wheel_lever_b_m", Box::new(|c| c.wheel_lever_b_m.z = f64::NAN)),
            ("robust.reject_from", Box::new(|c| c.robust.reject_from = c.robust.downweight_from)),
            ("imu.gyro_arw_rad_per_sqrt_s.y", Box::new(|c| c.imu.gyro_arw_rad_per_sqrt_s.y = 1e300)),
            ("imu.accel_vrw_mps_per_sqrt_s.z", Box::new(|c| c.imu.accel_vrw_mps_per_sqrt_s.z = 0.0)),
            ("imu.gyro_bias.sigma.x", Box::new(|c| c.imu.gyro_bias.sigma.x = 11.0 * DEG)),
            ("imu.accel_bias.sigma.y", Box::new(|c| c.imu.accel_bias.sigma.y = 2.5)),
            ("heading", Box::new(|c| c.heading = HeadingInit::Given { heading_rad: 0.0, sigma_rad: 0.0 })),
            (
                "heading.min_speed_mps",
                Box::new(|c| c.heading = HeadingInit::GnssVelocity { min_speed_mps: -1.0, sigma_rad: 0.1 }),
            ),
            ("initial.gyro_bias_radps", Box::new(|c| c.initial.gyro_bias_radps.x = 20.0 * DEG)),
            ("initial.accel_bias_mps2", Box::new(|c| c.initial.accel_bias_mps2.z = f64::NAN)),
            ("initial.velocity_sigma_mps", Box::new(|c| c.initial.velocity_ned_mps = Some((Vector3::zeros(), 0.0)))),
            (
                "initial.attitude_sigma_rad",
                Box::new(|c| {
                    c.initial.attitude = Some((ins_core::Euler::new(0.0, 0.0, 0.0), Vector3::new(0.1, -0.1, 0.1)))
                }),
            ),
        ];
        for (field, spoil) in cases {
            let mut c = base.clone();
            spoil(&mut c);
            assert_eq!(refused_field(&c), field);
        }
    }

    #[test]
    fn bounds_are_where_the_constants_say() {
        // Just inside every bound passes; a lever arm of exactly 100 m is a (long) vehicle.
        let mut c = NavConfig::siimu01();
        c.antenna_lever_b_m = Vector3::new(MAX_LEVER_ARM_M, -MAX_LEVER_ARM_M, 0.0);
        c.imu.gyro_arw_rad_per_sqrt_s = Vector3::repeat(MAX_ARW_RAD_PER_SQRT_S);
        c.imu.accel_vrw_mps_per_sqrt_s = Vector3::repeat(MAX_VRW_MPS_PER_SQRT_S);
        c.max_gap_s = 0.0;
        c.validate().unwrap();
        c.imu.gyro_arw_rad_per_sqrt_s.z = MAX_ARW_RAD_PER_SQRT_S * (1.0 + 1e-12);
        assert_eq!(refused_field(&c), "imu.gyro_arw_rad_per_sqrt_s.z");
    }

    #[test]
    fn the_noise_model_of_a_spec_keeps_the_turn_on_bias_and_the_instability_psd() {
        // SiIMU01: 100 deg/h turn-on, 5 deg/h instability over 100 s: random walk of PSD 2 sigma^2 / tau,
        // started at the turn-on sigma; the z column takes the larger of 1500 ppm scale and 1 mrad.
        let s = ins_core::ImuSpec::siimu01();
        let n = ImuNoise::from_spec(&s);
        let deg_h = DEG / 3600.0;
        let all = |v: Vector3<f64>, want: f64, rel: f64| {
            for x in v.iter() {
                approx::assert_relative_eq!(*x, want, max_relative = rel);
            }
        };
        all(n.gyro_bias.sigma, 100.0 * deg_h, 1e-12);
        all(n.gyro_bias.psd, 2.0 * (5.0 * deg_h).powi(2) / 100.0, 1e-12);
        assert_eq!(n.gyro_bias.tau_s, None);
        all(n.accel_bias.sigma, 10.0 * 9.80665e-3, 1e-4);
        all(n.gyro_arw_rad_per_sqrt_s, 0.3 * DEG / 60.0, 1e-12);
        approx::assert_relative_eq!(n.gyro_z_column.sigma, 1500e-6, max_relative = 1e-12);
        assert_eq!(n.gyro_z_column.psd, 0.0);
        // Per-axis figures stay on their axes.
        let mut s2 = s;
        s2.gyro.arw_rad_per_rts.y *= 3.0;
        let a = ImuNoise::from_spec(&s2).gyro_arw_rad_per_sqrt_s;
        approx::assert_relative_eq!(a.y, 0.9 * DEG / 60.0, max_relative = 1e-12);
        approx::assert_relative_eq!(a.x, 0.3 * DEG / 60.0, max_relative = 1e-12);
    }

    #[test]
    fn the_robust_gate_carries_the_thresholds() {
        let r = RobustConfig { downweight_from: 1.5, reject_from: 4.0, ..RobustConfig::default() };
        assert_eq!(r.gate(), Gate::Robust { downweight_from: 1.5, reject_from: 4.0 });
    }
}
