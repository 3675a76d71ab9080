//! State blocks: the pluggable pieces of the error state, and the layout they form.

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

use ins_core::{ImuCompensation, NavState};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::{BlockId, Error};

/// How a block's states enter the INS error equations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coupling {
    /// Not at all (lever arm, odometer scale, time offset, clones, most user blocks): the block only has
    /// its own dynamics and appears in measurements.
    None,
    /// Through the error of the compensated gyro output `dw` (rad/s, body): `dpsi' += C_b^e dw`.
    Gyro,
    /// Through the error of the compensated accelerometer output `df` (m/s^2, body): `dv' += C_b^e df`.
    Accel,
}

/// The shape of a coupled block's sensor Jacobian, so the filter can skip the per-step
/// [`StateBlock::sensor_jacobian`] call for the common cases.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SensorStructure {
    /// Anything: the filter calls [`StateBlock::sensor_jacobian`] at every IMU step.
    General,
    /// A bias triad: state `j` is the bias of axis `j` (`d(dw)/dx_j = e_j`), `dim() == 3`.
    Bias,
    /// Elements of the error matrix: state `j` is `M(i, k)` for the `j`-th pair `(i, k)`
    /// (`d(dw)/dx_j = e_i * input_k`).
    Elements(Vec<(usize, usize)>),
}

/// The estimated parameters a closed-loop correction may change besides the INS state and the IMU
/// compensation. Every value here is an *estimate*; its error state is *estimate minus truth*, so a
/// correction subtracts (for the mounting rotation: composes the inverse small rotation).
///
/// The default is the nominal installation: no scale error, zero lever arms, no time offset or latency,
/// vehicle frame = IMU body frame. The measurement models of gnss-obs read every value here (they predict
/// with it whether or not its block is a filter state), except the two lever arms, which they take from
/// here only when the [`BlockId::LeverArm`] / [`BlockId::WheelLeverArm`] block is in the layout.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AuxParams {
    /// Odometer scale-factor error estimate `k_hat` (measured speed = `(1 + k)` true speed).
    pub odometer_scale: f64,
    /// GNSS antenna lever arm estimate, body frame, m.
    pub lever_arm_b_m: Vector3<f64>,
    /// IMU-to-GNSS time offset estimate, s: the GNSS time tag of an event is its IMU time plus
    /// `time_offset_s`, so a fix tagged `t` describes the antenna at IMU time `t - time_offset_s`.
    pub time_offset_s: f64,
    /// IMU-to-vehicle mounting estimate `C_v^b`, the rotation taking vehicle-frame components to body
    /// components: the roll, pitch and yaw of the vehicle frame (forward along the track, right, down,
    /// where "no lateral or vertical speed" and the odometer's along-track speed hold) against the IMU
    /// body frame, `C_v^b = Rz(yaw) Ry(pitch) Rx(roll)` (`Euler::to_quaternion` gives it). Identity when
    /// the IMU is mounted square.
    pub mounting_vb: UnitQuaternion<f64>,
    /// Wheel (odometer) lever arm estimate, body frame, from the IMU to the wheel contact point, m.
    pub wheel_lever_arm_b_m: Vector3<f64>,
    /// Wheel-speed latency estimate, s: the speed output at time `t` is the vehicle's speed at
    /// `t - wheel_latency_s`.
    pub wheel_latency_s: f64,
    /// Values of user blocks, by the block's name (the `&'static str` of [`BlockId::User`]).
    pub user: BTreeMap<&'static str, Vec<f64>>,
}

/// What a closed-loop correction acts on.
#[derive(Debug)]
pub struct CorrectionTarget<'a> {
    /// The INS navigation solution.
    pub nav: &'a mut NavState,
    /// The IMU compensation (biases, scale, misalignment).
    pub imu: &'a mut ImuCompensation,
    /// Other estimated parameters.
    pub aux: &'a mut AuxParams,
}

/// One block of the error state. Implement it to add a block from outside this crate (use
/// [`BlockId::User`] for its id).
///
/// Dynamics of each element `x_i`: `x_i' = -x_i / tau + w_i` with white noise of PSD `q_i`
/// ([`StateBlock::noise_psd`]); `tau = None` makes it a random constant (`q = 0`) or a random walk.
/// A block with [`Coupling::Gyro`] or [`Coupling::Accel`] feeds the INS error equations through
/// [`StateBlock::sensor_jacobian`].
pub trait StateBlock: fmt::Debug + Send + Sync {
    /// The block's identity (unique in a layout).
    fn id(&self) -> BlockId;
    /// Number of states.
    fn dim(&self) -> usize;
    /// Prior standard deviations, one per state, in the state's unit; all finite and positive.
    fn prior_sigma(&self) -> Vec<f64>;
    /// First-order Gauss-Markov correlation time, s (`None`: no decay).
    fn correlation_time_s(&self) -> Option<f64> {
        None
    }
    /// Driving white-noise power spectral density per state (unit^2 / s); zeros by default. With
    /// [`NoiseFrame::Body`] the three values are along the body axes instead (see there).
    fn noise_psd(&self) -> Vec<f64> {
        vec![0.0; self.dim()]
    }
    /// The axes [`StateBlock::noise_psd`] refers to (default [`NoiseFrame::State`]: each state's own).
    fn noise_frame(&self) -> NoiseFrame {
        NoiseFrame::State
    }
    /// How the block enters the INS error equations.
    fn coupling(&self) -> Coupling {
        Coupling::None
    }
    /// For coupled blocks: column `j` of `out` is `d(dw)/d(x_j)` (gyro) or `d(df)/d(x_j)` (accel) in body
    /// axes, given the compensated body rate (`input` = `w_ib^b`, rad/s) or specific force (`f^b`, m/s^2).
    /// `out.len() == dim()`. Called at IMU rate: keep it cheap.
    fn sensor_jacobian(&self, input: &Vector3<f64>, out: &mut [Vector3<f64>]) {
        let _ = input;
        out.iter_mut().for_each(|c| *c = Vector3::zeros());
    }
    /// The shape of [`StateBlock::sensor_jacobian`], if it is one of the common ones (default
    /// [`SensorStructure::General`]). Must agree with `sensor_jacobian`.
    fn sensor_structure(&self) -> SensorStructure {
        SensorStructure::General
    }
    /// Subtract the estimated error `dx` (length `dim()`) from whatever the block estimates (for sensor
    /// blocks: let the compensation absorb it). Do not call `imu.refresh()`; the filter does.
    fn apply_correction(&self, dx: &[f64], target: &mut CorrectionTarget<'_>) -> Result<(), Error>;
}

fn check_sigmas(what: &'static str, s: &[f64]) -> Result<(), Error> {
    for &v in s {
        if !v.is_finite() {
            return Err(Error::NonFinite { quantity: what, value: v });
        }
        if v <= 0.0 {
            return Err(Error::NonPositive { quantity: what, value: v });
        }
    }
    Ok(())
}

fn check_psd(what: &'static str, s: &[f64]) -> Result<(), Error> {
    for &v in s {
        if !v.is_finite() {
            return Err(Error::NonFinite { quantity: what, value: v });
        }
        if v < 0.0 {
            return Err(Error::NonPositive { quantity: what, value: v });
        }
    }
    Ok(())
}

fn check_tau(tau: Option<f64>) -> Result<(), Error> {
    if let Some(t) = tau {
        if !t.is_finite() {
            return Err(Error::NonFinite { quantity: "correlation time [s]", value: t });
        }
        if t <= 0.0 {
            return Err(Error::NonPositive { quantity: "correlation time [s]", value: t });
        }
    }
    Ok(())
}

/// The stochastic model of one error source: prior sigma, correlation time and driving-noise PSD.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorModel {
    /// Prior (initial) standard deviation per element, in the state's unit.
    pub sigma: f64,
    /// Gauss-Markov correlation time, s; `None` for a random constant / random walk.
    pub tau_s: Option<f64>,
    /// Driving white-noise PSD per element, unit^2/s (0 for a random constant).
    pub psd: f64,
}

impl ErrorModel {
    /// A random constant: `x' = 0`.
    pub fn random_constant(sigma: f64) -> Self {
        Self { sigma, tau_s: None, psd: 0.0 }
    }
    /// A first-order Gauss-Markov process with steady-state standard deviation `sigma` and correlation time
    /// `tau_s`: driving PSD `2 sigma^2 / tau` (Maybeck vol. 1 §4.11). The prior is `sigma`.
    pub fn gauss_markov(sigma: f64, tau_s: f64) -> Self {
        Self { sigma, tau_s: Some(tau_s), psd: 2.0 * sigma * sigma / tau_s }
    }
    /// A random walk with the given PSD and prior sigma.
    pub fn random_walk(sigma: f64, psd: f64) -> Self {
        Self { sigma, tau_s: None, psd }
    }
    fn validate(&self) -> Result<(), Error> {
        check_sigmas("prior sigma", &[self.sigma])?;
        check_tau(self.tau_s)?;
        check_psd("noise PSD", &[self.psd])
    }
}

/// The axes in which a block's driving white noise ([`StateBlock::noise_psd`]) is uncorrelated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoiseFrame {
    /// Each state has its own independent driving noise: `Q_c` is diagonal over the block.
    State,
    /// The three PSDs `q` are along the body FRD axes, and the block's three states are an ECEF-resolved
    /// vector driven by that noise through `C_b^e`: `Q_c = C_b^e diag(q) C_e^b`, a full 3x3 block that turns
    /// with the attitude. This is how the gyro and accelerometer white noise (angle and velocity random walk,
    /// per sensor axis) drive the attitude and velocity errors (Groves 2nd ed. §14.2.6). Only the velocity
    /// and attitude blocks may use it. When the three PSDs are equal the block is `q I` for every attitude
    /// and the filter uses the diagonal path.
    Body,
}

/// The stochastic model of a sensor triad's error states, per body axis (a bias triad): prior sigma and
/// driving-noise PSD per axis, one correlation time. [`ErrorModel`] converts into the isotropic case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriadModel {
    /// Prior standard deviation per body axis (x, y, z), in the state's unit.
    pub sigma: Vector3<f64>,
    /// Gauss-Markov correlation time of all three axes, s; `None` for a random constant / random walk.
    pub tau_s: Option<f64>,
    /// Driving white-noise PSD per body axis, unit^2/s.
    pub psd: Vector3<f64>,
}

impl TriadModel {
    /// The same model on the three axes.
    pub fn isotropic(m: ErrorModel) -> Self {
        Self { sigma: Vector3::repeat(m.sigma), tau_s: m.tau_s, psd: Vector3::repeat(m.psd) }
    }
    /// A random walk per axis: prior sigma and PSD per axis (the turn-on bias as prior, the instability as
    /// the PSD).
    pub fn random_walk(sigma: Vector3<f64>, psd: Vector3<f64>) -> Self {
        Self { sigma, tau_s: None, psd }
    }
    fn validate(&self) -> Result<(), Error> {
        check_sigmas("prior sigma", self.sigma.as_slice())?;
        check_tau(self.tau_s)?;
        check_psd("noise PSD", self.psd.as_slice())
    }
}

impl From<ErrorModel> for TriadModel {
    fn from(m: ErrorModel) -> Self {
        Self::isotropic(m)
    }
}

/// Which navigation block.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum NavKind {
    Position,
    Velocity,
    Attitude,
}

/// Position, velocity or attitude error (3 states each). Their dynamics are the INS error equations,
/// built into the filter; velocity and attitude carry the accelerometer and gyro white noise, given per
/// body axis ([`NoiseFrame::Body`]: the filter resolves it in ECEF with the attitude).
#[derive(Clone, Debug, PartialEq)]
pub struct NavBlock {
    kind: NavKind,
    sigma: Vector3<f64>,
    /// Per body axis for velocity and attitude; zero for position.
    psd: Vector3<f64>,
}

impl NavBlock {
    /// Position error block, prior sigma per ECEF axis (m). No process noise.
    pub fn position(sigma_m: Vector3<f64>) -> Result<Self, Error> {
        check_sigmas("position prior sigma [m]", sigma_m.as_slice())?;
        Ok(Self { kind: NavKind::Position, sigma: sigma_m, psd: Vector3::zeros() })
    }
    /// Velocity error block: prior sigma per ECEF axis (m/s) and the accelerometer velocity random walk PSD
    /// (m^2/s^3), the same on the three body axes ([`NavBlock::velocity_per_axis`] with three equal values).
    pub fn velocity(sigma_mps: Vector3<f64>, vrw_psd_m2ps3: f64) -> Result<Self, Error> {
        Self::velocity_per_axis(sigma_mps, Vector3::repeat(vrw_psd_m2ps3))
    }
    /// Velocity error block: prior sigma per ECEF axis (m/s) and the accelerometer velocity random walk PSD
    /// per body axis x, y, z (m^2/s^3); the filter adds `C_b^e diag(q) C_e^b` to the velocity error's
    /// process noise.
    pub fn velocity_per_axis(sigma_mps: Vector3<f64>, vrw_psd_b_m2ps3: Vector3<f64>) -> Result<Self, Error> {
        check_sigmas("velocity prior sigma [m/s]", sigma_mps.as_slice())?;
        check_psd("velocity random walk PSD [m^2/s^3]", vrw_psd_b_m2ps3.as_slice())?;
        Ok(Self { kind: NavKind::Velocity, sigma: sigma_mps, psd: vrw_psd_b_m2ps3 })
    }
    /// Attitude error block: prior sigma per ECEF axis (rad) and the gyro angle random walk PSD (rad^2/s),
    /// the same on the three body axes.
    pub fn attitude(sigma_rad: Vector3<f64>, arw_psd_rad2ps: f64) -> Result<Self, Error> {
        Self::attitude_per_axis(sigma_rad, Vector3::repeat(arw_psd_rad2ps))
    }
    /// Attitude error block: prior sigma per ECEF axis (rad) and the gyro angle random walk PSD per body
    /// axis x, y, z (rad^2/s); the filter adds `C_b^e diag(q) C_e^b` to the attitude error's process noise.
    pub fn attitude_per_axis(sigma_rad: Vector3<f64>, arw_psd_b_rad2ps: Vector3<f64>) -> Result<Self, Error> {
        check_sigmas("attitude prior sigma [rad]", sigma_rad.as_slice())?;
        check_psd("angle random walk PSD [rad^2/s]", arw_psd_b_rad2ps.as_slice())?;
        Ok(Self { kind: NavKind::Attitude, sigma: sigma_rad, psd: arw_psd_b_rad2ps })
    }
}

impl StateBlock for NavBlock {
    fn id(&self) -> BlockId {
        match self.kind {
            NavKind::Position => BlockId::Position,
            NavKind::Velocity => BlockId::Velocity,
            NavKind::Attitude => BlockId::Attitude,
        }
    }
    fn dim(&self) -> usize {
        3
    }
    fn prior_sigma(&self) -> Vec<f64> {
        self.sigma.as_slice().to_vec()
    }
    fn noise_psd(&self) -> Vec<f64> {
        self.psd.as_slice().to_vec()
    }
    fn noise_frame(&self) -> NoiseFrame {
        match self.kind {
            NavKind::Position => NoiseFrame::State,
            NavKind::Velocity | NavKind::Attitude => NoiseFrame::Body,
        }
    }
    fn apply_correction(&self, dx: &[f64], t: &mut CorrectionTarget<'_>) -> Result<(), Error> {
        let d = Vector3::new(dx[0], dx[1], dx[2]);
        match self.kind {
            NavKind::Position => t.nav.pos_e_m -= d,
            NavKind::Velocity => t.nav.vel_e_mps -= d,
            // C = (I - [psi x]) C_hat, done as an exact rotation so the quaternion stays unit.
            NavKind::Attitude => t.nav.att_be = ins_core::attitude::rotation_from_vector(&(-d)) * t.nav.att_be,
        }
        Ok(())
    }
}

/// Which sensor triad a block models.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sensor {
    /// The gyros.
    Gyro,
    /// The accelerometers.
    Accel,
}

/// Residual bias of a sensor triad (3 states, rad/s or m/s^2, body): `dw = db_g` or `df = db_a`.
/// The states are body-resolved, one per sensor axis, each with its own prior and driving noise
/// ([`TriadModel`]). The closed loop adds the estimate to the compensation's bias (`b_g += db_g`).
#[derive(Clone, Debug, PartialEq)]
pub struct BiasBlock {
    sensor: Sensor,
    model: TriadModel,
}

impl BiasBlock {
    /// A bias block with the same model on the three axes.
    pub fn new(sensor: Sensor, model: ErrorModel) -> Result<Self, Error> {
        Self::per_axis(sensor, TriadModel::isotropic(model))
    }
    /// A bias block with a prior and a driving-noise PSD per body axis.
    pub fn per_axis(sensor: Sensor, model: TriadModel) -> Result<Self, Error> {
        model.validate()?;
        Ok(Self { sensor, model })
    }
}

impl StateBlock for BiasBlock {
    fn id(&self) -> BlockId {
        match self.sensor {
            Sensor::Gyro => BlockId::GyroBias,
            Sensor::Accel => BlockId::AccelBias,
        }
    }
    fn dim(&self) -> usize {
        3
    }
    fn prior_sigma(&self) -> Vec<f64> {
        self.model.sigma.as_slice().to_vec()
    }
    fn correlation_time_s(&self) -> Option<f64> {
        self.model.tau_s
    }
    fn noise_psd(&self) -> Vec<f64> {
        self.model.psd.as_slice().to_vec()
    }
    fn coupling(&self) -> Coupling {
        match self.sensor {
            Sensor::Gyro => Coupling::Gyro,
            Sensor::Accel => Coupling::Accel,
        }
    }
    fn sensor_structure(&self) -> SensorStructure {
        SensorStructure::Bias
    }
    fn sensor_jacobian(&self, _input: &Vector3<f64>, out: &mut [Vector3<f64>]) {
        out[0] = Vector3::x();
        out[1] = Vector3::y();
        out[2] = Vector3::z();
    }
    fn apply_correction(&self, dx: &[f64], t: &mut CorrectionTarget<'_>) -> Result<(), Error> {
        let d = Vector3::new(dx[0], dx[1], dx[2]);
        match self.sensor {
            Sensor::Gyro => t.imu.gyro_bias_radps += d,
            Sensor::Accel => t.imu.accel_bias_mps2 += d,
        }
        Ok(())
    }
}

const DIAGONAL: [[bool; 3]; 3] = [[true, false, false], [false, true, false], [false, false, true]];

/// Selected elements of a sensor's scale/misalignment matrix `M` (dimensionless): `dw = dM_g w` or
/// `df = dM_a f`. Element `(i, j)` is axis `i`'s sensitivity to motion about (along) axis `j`. The states are
/// the selected elements in row-major order. The closed loop adds the estimate to the compensation's matrix
/// (`M += dM`), first-order exact (the residual is `(I + M_hat)^-1 dM w`, and `M_hat` is small).
#[derive(Clone, Debug, PartialEq)]
pub struct MatrixBlock {
    id: BlockId,
    sensor: Sensor,
    elements: Vec<(usize, usize)>,
    model: ErrorModel,
}

impl MatrixBlock {
    /// A block of the elements where `mask[i][j]` is true (at least one), all with the same model.
    /// `id` is usually [`BlockId::GyroMatrix`] or [`BlockId::AccelMatrix`].
    pub fn new(id: BlockId, sensor: Sensor, mask: [[bool; 3]; 3], model: ErrorModel) -> Result<Self, Error> {
        model.validate()?;
        let elements: Vec<_> = (0..3).flat_map(|i| (0..3).map(move |j| (i, j))).filter(|&(i, j)| mask[i][j]).collect();
        if elements.is_empty() {
            return Err(Error::Dimension { quantity: "matrix block mask (selected elements)", expected: 1, found: 0 });
        }
        Ok(Self { id, sensor, elements, model })
    }
    /// The 18-state model's block: the z column of the gyro matrix, `[M_g(0,2), M_g(1,2), M_g(2,2)]`
    /// (x and y gyro sensitivity to rotation about z, z gyro scale factor), id [`BlockId::GyroZColumn`].
    pub fn gyro_z_column(model: ErrorModel) -> Result<Self, Error> {
        let mut mask = [[false; 3]; 3];
        for row in &mut mask {
            row[2] = true;
        }
        Self::new(BlockId::GyroZColumn, Sensor::Gyro, mask, model)
    }
    /// The gyro scale factors: the diagonal of the gyro matrix, `[M_g(0,0), M_g(1,1), M_g(2,2)]`, id
    /// [`BlockId::GyroScale`].
    pub fn gyro_scale(model: ErrorModel) -> Result<Self, Error> {
        Self::new(BlockId::GyroScale, Sensor::Gyro, DIAGONAL, model)
    }
    /// The accelerometer scale factors: the diagonal of the accelerometer matrix,
    /// `[M_a(0,0), M_a(1,1), M_a(2,2)]`, id [`BlockId::AccelScale`].
    pub fn accel_scale(model: ErrorModel) -> Result<Self, Error> {
        Self::new(BlockId::AccelScale, Sensor::Accel, DIAGONAL, model)
    }
    /// The selected `(row, column)` elements, in state order.
    pub fn elements(&self) -> &[(usize, usize)] {
        &self.elements
    }
}

impl StateBlock for MatrixBlock {
    fn id(&self) -> BlockId {
        self.id
    }
    fn dim(&self) -> usize {
        self.elements.len()
    }
    fn prior_sigma(&self) -> Vec<f64> {
        vec![self.model.sigma; self.elements.len()]
    }
    fn correlation_time_s(&self) -> Option<f64> {
        self.model.tau_s
    }
    fn noise_psd(&self) -> Vec<f64> {
        vec![self.model.psd; self.elements.len()]
    }
    fn coupling(&self) -> Coupling {
        match self.sensor {
            Sensor::Gyro => Coupling::Gyro,
            Sensor::Accel => Coupling::Accel,
        }
    }
    fn sensor_structure(&self) -> SensorStructure {
        SensorStructure::Elements(self.elements.clone())
    }
    fn sensor_jacobian(&self, input: &Vector3<f64>, out: &mut [Vector3<f64>]) {
        for (o, &(i, j)) in out.iter_mut().zip(&self.elements) {
            let mut c = Vector3::zeros();
            c[i] = input[j];
            *o = c;
        }
    }
    fn apply_correction(&self, dx: &[f64], t: &mut CorrectionTarget<'_>) -> Result<(), Error> {
        let m: &mut Matrix3<f64> = match self.sensor {
            Sensor::Gyro => &mut t.imu.gyro_matrix,
            Sensor::Accel => &mut t.imu.accel_matrix,
        };
        for (d, &(i, j)) in dx.iter().zip(&self.elements) {
            m[(i, j)] += d;
        }
        Ok(())
    }
}

/// Which parameter a [`ParamBlock`] estimates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ParamKind {
    Odometer,
    LeverArm,
    TimeOffset,
    Mounting,
    WheelLeverArm,
    WheelLatency,
}

/// A parameter that does not enter the INS error equations but appears in measurement models: the odometer
/// scale factor (1 state), the GNSS lever arm (3, body, m), the IMU-to-GNSS time offset (1, s), the
/// IMU-to-vehicle mounting angles (3, rad), the wheel lever arm (3, body, m) and the wheel-speed latency
/// (1, s). Error = estimate minus truth; the correction subtracts it from [`AuxParams`] (the mounting:
/// `C_b^v <- exp(-[mu x]) C_hat_b^v`, i.e. `C_v^b <- C_hat_v^b exp([mu x])`, exact rotations).
#[derive(Clone, Debug, PartialEq)]
pub struct ParamBlock {
    kind: ParamKind,
    model: ErrorModel,
}

impl ParamBlock {
    /// Odometer scale-factor error, [`BlockId::OdometerScale`].
    pub fn odometer_scale(model: ErrorModel) -> Result<Self, Error> {
        model.validate()?;
        Ok(Self { kind: ParamKind::Odometer, model })
    }
    /// GNSS antenna lever arm, [`BlockId::LeverArm`] (model in m, per axis).
    pub fn lever_arm(model: ErrorModel) -> Result<Self, Error> {
        model.validate()?;
        Ok(Self { kind: ParamKind::LeverArm, model })
    }
    /// IMU-to-GNSS time offset, [`BlockId::TimeOffset`] (model in s).
    pub fn time_offset(model: ErrorModel) -> Result<Self, Error> {
        model.validate()?;
        Ok(Self { kind: ParamKind::TimeOffset, model })
    }
    /// IMU-to-vehicle mounting angles, [`BlockId::Mounting`] (model in rad, per axis of the vehicle frame).
    pub fn mounting(model: ErrorModel) -> Result<Self, Error> {
        model.validate()?;
        Ok(Self { kind: ParamKind::Mounting, model })
    }
    /// Wheel lever arm, [`BlockId::WheelLeverArm`] (model in m, per body axis).
    pub fn wheel_lever_arm(model: ErrorModel) -> Result<Self, Error> {
        model.validate()?;
        Ok(Self { kind: ParamKind::WheelLeverArm, model })
    }
    /// Wheel-speed latency, [`BlockId::WheelLatency`] (model in s).
    pub fn wheel_latency(model: ErrorModel) -> Result<Self, Error> {
        model.validate()?;
        Ok(Self { kind: ParamKind::WheelLatency, model })
    }
}

impl StateBlock for ParamBlock {
    fn id(&self) -> BlockId {
        match self.kind {
            ParamKind::Odometer => BlockId::OdometerScale,
            ParamKind::LeverArm => BlockId::LeverArm,
            ParamKind::TimeOffset => BlockId::TimeOffset,
            ParamKind::Mounting => BlockId::Mounting,
            ParamKind::WheelLeverArm => BlockId::WheelLeverArm,
            ParamKind::WheelLatency => BlockId::WheelLatency,
        }
    }
    fn dim(&self) -> usize {
        match self.kind {
            ParamKind::LeverArm | ParamKind::Mounting | ParamKind::WheelLeverArm => 3,
            ParamKind::Odometer | ParamKind::TimeOffset | ParamKind::WheelLatency => 1,
        }
    }
    fn prior_sigma(&self) -> Vec<f64> {
        vec![self.model.sigma; self.dim()]
    }
    fn correlation_time_s(&self) -> Option<f64> {
        self.model.tau_s
    }
    fn noise_psd(&self) -> Vec<f64> {
        vec![self.model.psd; self.dim()]
    }
    fn apply_correction(&self, dx: &[f64], t: &mut CorrectionTarget<'_>) -> Result<(), Error> {
        match self.kind {
            ParamKind::Odometer => t.aux.odometer_scale -= dx[0],
            ParamKind::TimeOffset => t.aux.time_offset_s -= dx[0],
            ParamKind::LeverArm => t.aux.lever_arm_b_m -= Vector3::new(dx[0], dx[1], dx[2]),
            ParamKind::WheelLeverArm => t.aux.wheel_lever_arm_b_m -= Vector3::new(dx[0], dx[1], dx[2]),
            ParamKind::WheelLatency => t.aux.wheel_latency_s -= dx[0],
            ParamKind::Mounting => {
                let mu = Vector3::new(dx[0], dx[1], dx[2]);
                let mut q = t.aux.mounting_vb * ins_core::attitude::rotation_from_vector(&mu);
                q.renormalize();
                t.aux.mounting_vb = q;
            }
        }
        Ok(())
    }
}

/// A delayed-state clone of the position error (3, m): constant between epochs, no noise; made by
/// [`crate::ErrorStateFilter::clone_position`]. Its correction does nothing (the epoch it copies is past);
/// the reset zeroes it like every other state.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct CloneBlock {
    pub(crate) tag: u32,
}

impl StateBlock for CloneBlock {
    fn id(&self) -> BlockId {
        BlockId::PositionClone(self.tag)
    }
    fn dim(&self) -> usize {
        3
    }
    fn prior_sigma(&self) -> Vec<f64> {
        vec![1.0; 3]
    }
    fn apply_correction(&self, _dx: &[f64], _t: &mut CorrectionTarget<'_>) -> Result<(), Error> {
        Ok(())
    }
}

/// The first nine states always: position (0..3), velocity (3..6), attitude (6..9).
pub const NAV_STATES: usize = 9;

/// The standard state sets: the paper's 9 / 15 / 18 and the 21 of KF-GINS.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateSet {
    /// Position, velocity, attitude.
    Nav9,
    /// Plus gyro and accelerometer biases.
    Bias15,
    /// Bias15 plus the z column of the gyro matrix (the paper's 18 states).
    ZColumn18,
    /// Bias15 plus the gyro and accelerometer scale factors, the diagonals of both error matrices
    /// (KF-GINS's 21 states).
    Scale21,
}

/// Configuration of the standard layouts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayoutConfig {
    /// Prior position sigma per ECEF axis, m.
    pub position_sigma_m: f64,
    /// Prior velocity sigma per ECEF axis, m/s.
    pub velocity_sigma_mps: f64,
    /// Prior attitude sigma per ECEF axis, rad.
    pub attitude_sigma_rad: Vector3<f64>,
    /// Gyro angle random walk PSD per body axis x, y, z, rad^2/s (e.g. `(0.3 deg/sqrt(h))^2 =
    /// (0.3 * PI/180 / 60)^2`; `Vector3::repeat` for one figure per triad).
    pub arw_psd_rad2ps: Vector3<f64>,
    /// Accelerometer velocity random walk PSD per body axis, m^2/s^3.
    pub vrw_psd_m2ps3: Vector3<f64>,
    /// Gyro bias model per body axis, rad/s (`ErrorModel::...into()` for the same on every axis).
    pub gyro_bias: TriadModel,
    /// Accelerometer bias model per body axis, m/s^2.
    pub accel_bias: TriadModel,
    /// Gyro z-column model (dimensionless).
    pub gyro_z_column: ErrorModel,
    /// Gyro scale-factor model (dimensionless, each axis), for [`StateSet::Scale21`].
    pub gyro_scale: ErrorModel,
    /// Accelerometer scale-factor model (dimensionless, each axis), for [`StateSet::Scale21`].
    pub accel_scale: ErrorModel,
}

impl LayoutConfig {
    /// The navigation priors (position and velocity sigma per ECEF axis, attitude sigma per axis) and the
    /// IMU white noise (angle and velocity random walk PSDs, the same on every body axis; per axis with
    /// [`LayoutConfig::with_white_noise_per_axis`]), checked: sigmas finite and positive, PSDs
    /// finite and non-negative; the error names the quantity. The sensor error models get no default (a
    /// default would be a tuning nobody chose): give them with [`LayoutConfig::with_biases`],
    /// [`LayoutConfig::with_gyro_z_column`] and [`LayoutConfig::with_scale_factors`] for the state sets
    /// that estimate them; a set that needs a model not given fails in [`LayoutConfig::blocks`] (its prior
    /// sigma is zero).
    pub fn new(
        position_sigma_m: f64,
        velocity_sigma_mps: f64,
        attitude_sigma_rad: Vector3<f64>,
        arw_psd_rad2ps: f64,
        vrw_psd_m2ps3: f64,
    ) -> Result<Self, Error> {
        check_sigmas("prior position sigma [m]", &[position_sigma_m])?;
        check_sigmas("prior velocity sigma [m/s]", &[velocity_sigma_mps])?;
        check_sigmas("prior attitude sigma [rad]", attitude_sigma_rad.as_slice())?;
        check_psd("angle random walk PSD [rad^2/s]", &[arw_psd_rad2ps])?;
        check_psd("velocity random walk PSD [m^2/s^3]", &[vrw_psd_m2ps3])?;
        let unset = ErrorModel { sigma: 0.0, tau_s: None, psd: 0.0 };
        Ok(Self {
            position_sigma_m,
            velocity_sigma_mps,
            attitude_sigma_rad,
            arw_psd_rad2ps: Vector3::repeat(arw_psd_rad2ps),
            vrw_psd_m2ps3: Vector3::repeat(vrw_psd_m2ps3),
            gyro_bias: unset.into(),
            accel_bias: unset.into(),
            gyro_z_column: unset,
            gyro_scale: unset,
            accel_scale: unset,
        })
    }

    /// With the angle (rad^2/s) and velocity (m^2/s^3) random walk PSDs per body axis x, y, z, checked
    /// finite and non-negative.
    pub fn with_white_noise_per_axis(
        mut self,
        arw_psd_rad2ps: Vector3<f64>,
        vrw_psd_m2ps3: Vector3<f64>,
    ) -> Result<Self, Error> {
        check_psd("angle random walk PSD [rad^2/s]", arw_psd_rad2ps.as_slice())?;
        check_psd("velocity random walk PSD [m^2/s^3]", vrw_psd_m2ps3.as_slice())?;
        self.arw_psd_rad2ps = arw_psd_rad2ps;
        self.vrw_psd_m2ps3 = vrw_psd_m2ps3;
        Ok(self)
    }

    /// With the gyro (rad/s) and accelerometer (m/s^2) bias models (the 15-state set and above): one
    /// [`ErrorModel`] for every axis, or a [`TriadModel`] per body axis.
    pub fn with_biases(mut self, gyro_bias: impl Into<TriadModel>, accel_bias: impl Into<TriadModel>) -> Self {
        self.gyro_bias = gyro_bias.into();
        self.accel_bias = accel_bias.into();
        self
    }

    /// With the gyro z-column model (dimensionless; the 18-state set).
    pub fn with_gyro_z_column(mut self, gyro_z_column: ErrorModel) -> Self {
        self.gyro_z_column = gyro_z_column;
        self
    }

    /// With the gyro and accelerometer scale-factor models (dimensionless, each axis; the 21-state set).
    pub fn with_scale_factors(mut self, gyro_scale: ErrorModel, accel_scale: ErrorModel) -> Self {
        self.gyro_scale = gyro_scale;
        self.accel_scale = accel_scale;
        self
    }

    /// The blocks of a standard set (use them to build a layout or to expand a running filter).
    pub fn blocks(&self, set: StateSet) -> Result<Vec<Arc<dyn StateBlock>>, Error> {
        let mut b: Vec<Arc<dyn StateBlock>> = vec![
            Arc::new(NavBlock::position(Vector3::repeat(self.position_sigma_m))?),
            Arc::new(NavBlock::velocity_per_axis(Vector3::repeat(self.velocity_sigma_mps), self.vrw_psd_m2ps3)?),
            Arc::new(NavBlock::attitude_per_axis(self.attitude_sigma_rad, self.arw_psd_rad2ps)?),
        ];
        if set != StateSet::Nav9 {
            b.push(Arc::new(BiasBlock::per_axis(Sensor::Gyro, self.gyro_bias)?));
            b.push(Arc::new(BiasBlock::per_axis(Sensor::Accel, self.accel_bias)?));
        }
        match set {
            StateSet::Nav9 | StateSet::Bias15 => {}
            StateSet::ZColumn18 => b.push(Arc::new(MatrixBlock::gyro_z_column(self.gyro_z_column)?)),
            StateSet::Scale21 => {
                b.push(Arc::new(MatrixBlock::gyro_scale(self.gyro_scale)?));
                b.push(Arc::new(MatrixBlock::accel_scale(self.accel_scale)?));
            }
        }
        Ok(b)
    }
}

/// One block placed in the layout.
#[derive(Clone, Debug)]
pub struct Slot {
    /// The block.
    pub block: Arc<dyn StateBlock>,
    /// Index of its first state.
    pub offset: usize,
}

/// The ordered blocks of the error state. Position, velocity, attitude come first (states 0..9).
#[derive(Clone, Debug)]
pub struct StateLayout {
    slots: Vec<Slot>,
    dim: usize,
}

impl StateLayout {
    /// A layout of these blocks, in this order; the first three must be position, velocity, attitude (each
    /// of dimension 3), no id may repeat, every prior sigma must be finite and positive, every PSD finite and
    /// non-negative, every correlation time finite and positive.
    pub fn new(blocks: Vec<Arc<dyn StateBlock>>) -> Result<Self, Error> {
        let mut l = Self { slots: Vec::new(), dim: 0 };
        for (k, want) in [BlockId::Position, BlockId::Velocity, BlockId::Attitude].into_iter().enumerate() {
            match blocks.get(k) {
                Some(b) if b.id() == want && b.dim() == 3 => {}
                Some(b) => return Err(Error::NavigationBlock { block: b.id() }),
                None => return Err(Error::NavigationBlock { block: want }),
            }
        }
        for b in blocks {
            l.push(b)?;
        }
        Ok(l)
    }

    /// A standard 9/15/18/21-state layout.
    pub fn standard(set: StateSet, cfg: &LayoutConfig) -> Result<Self, Error> {
        Self::new(cfg.blocks(set)?)
    }

    pub(crate) fn check_block(&self, b: &dyn StateBlock) -> Result<(), Error> {
        if self.slot(b.id()).is_some() {
            return Err(Error::DuplicateBlock { block: b.id() });
        }
        if b.dim() == 0 {
            return Err(Error::Dimension { quantity: "block dimension", expected: 1, found: 0 });
        }
        let s = b.prior_sigma();
        if s.len() != b.dim() {
            return Err(Error::Dimension { quantity: "prior sigma length", expected: b.dim(), found: s.len() });
        }
        check_sigmas("prior sigma", &s)?;
        let q = b.noise_psd();
        if q.len() != b.dim() {
            return Err(Error::Dimension { quantity: "noise PSD length", expected: b.dim(), found: q.len() });
        }
        check_psd("noise PSD", &q)?;
        if b.noise_frame() == NoiseFrame::Body && !matches!(b.id(), BlockId::Velocity | BlockId::Attitude) {
            return Err(Error::BodyNoise { block: b.id() });
        }
        check_tau(b.correlation_time_s())
    }

    pub(crate) fn push(&mut self, b: Arc<dyn StateBlock>) -> Result<(), Error> {
        self.check_block(b.as_ref())?;
        let d = b.dim();
        self.slots.push(Slot { block: b, offset: self.dim });
        self.dim += d;
        Ok(())
    }

    pub(crate) fn remove(&mut self, ids: &[BlockId]) {
        self.slots.retain(|s| !ids.contains(&s.block.id()));
        let mut o = 0;
        for s in &mut self.slots {
            s.offset = o;
            o += s.block.dim();
        }
        self.dim = o;
    }

    /// Total number of states.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The blocks with their offsets, in order.
    pub fn slots(&self) -> &[Slot] {
        &self.slots
    }

    /// The slot of a block, if present.
    pub fn slot(&self, id: BlockId) -> Option<&Slot> {
        self.slots.iter().find(|s| s.block.id() == id)
    }

    /// `(offset, dim)` of a block, if present.
    pub fn range(&self, id: BlockId) -> Option<(usize, usize)> {
        self.slot(id).map(|s| (s.offset, s.block.dim()))
    }

    /// Whether the layout holds this block.
    pub fn contains(&self, id: BlockId) -> bool {
        self.slot(id).is_some()
    }

    /// Feed an error-state vector back through every block's [`StateBlock::apply_correction`], in layout
    /// order: the closed-loop correction of [`crate::ErrorStateFilter::apply_correction`] (which calls this),
    /// available for any `dx` so tests can move an estimate by a chosen error (`x_hat + d` is obtained by
    /// correcting with `-d`). `dx.len()` must be [`StateLayout::dim`]. Does not refresh the compensation
    /// (`target.imu.refresh()`) nor renormalise the attitude; the caller does, once.
    pub fn apply_correction(&self, dx: &[f64], target: &mut CorrectionTarget<'_>) -> Result<(), Error> {
        if dx.len() != self.dim {
            return Err(Error::Dimension { quantity: "correction length", expected: self.dim, found: dx.len() });
        }
        for s in &self.slots {
            s.block.apply_correction(&dx[s.offset..s.offset + s.block.dim()], target)?;
        }
        Ok(())
    }
}
