//! # ins-kf: error-state Kalman filter for the ECEF strapdown INS
//!
//! The paper's INS Kalman filter task: an error-state filter for the ECEF mechanization of ins-core, whose
//! state set is assembled from blocks ([`StateBlock`]) and can change while it runs.
//!
//! ## Conventions (identical in every gins crate; see ins-core)
//! - SI units; ECEF (`e`), NED (`n`), body FRD (`b`); `att_be` = `C_b^e`.
//! - **Errors are estimate minus truth.** `dr = r_hat - r`, `dv = v_hat - v` (ECEF); attitude
//!   `C_hat_b^e = (I + [psi x]) C_b^e` with `psi` resolved in ECEF (Groves 2nd ed. §14.2). Sensor states are
//!   the errors left in the *compensated* IMU output: `w_hat - w = db_g + dM_g w`, `f_hat - f = db_a + dM_a f`.
//! - **Corrections are subtracted** (`r = r_hat - dr`, `C = (I - [psi x]) C_hat`), and the IMU compensation
//!   absorbs sensor errors (`b_g += db_g`, `M_g += dM_g`). Parameters (lever arms, odometer scale and
//!   latency, time offset, mounting) are estimates in [`AuxParams`]; their errors are estimate minus truth
//!   and are subtracted (the mounting rotation `C_hat_b^v = (I + [mu x]) C_b^v`: `C_b^v <- exp(-[mu x])
//!   C_hat_b^v`, like the attitude).
//! - **State sets** ([`StateSet`], built by [`LayoutConfig::blocks`]): 9 (position, velocity, attitude),
//!   15 (+ biases), 18 (+ the gyro z column, the paper's), 21 (+ gyro and accelerometer scale factors,
//!   KF-GINS's).
//! - **Measurements** ([`Measurement`]): innovation `dz = h(x_hat) - z` (predicted minus measured),
//!   `H = dh/d(dx)`, so `dz = H dx - v`; the filter estimates `dx_hat = K dz`.
//!
//! ## The error dynamics (Groves 2nd ed. §14.2.4, in this sign convention)
//! ```text
//! dpsi' = -Omega_ie psi                              + C_b^e dw
//! dv'   = -[(C_b^e f) x] psi - 2 Omega_ie dv + G dr  + C_b^e df
//! dr'   = dv
//! ```
//! `dw`, `df` are the sensor errors of the enabled coupled blocks ([`Coupling`]): bias (`db`), gyro z column
//! (`[M_g(0,2) M_g(1,2) M_g(2,2)] w_z`), matrix elements (`dM_ij w_j`), user blocks through
//! [`StateBlock::sensor_jacobian`]. `G` is the gravity gradient ([`gravity_gradient`]). Every state also has
//! its own first-order Gauss-Markov / random-constant / random-walk dynamics.
//!
//! ## How the filter runs
//! - [`ErrorStateFilter::accumulate`] at every IMU step, with the navigation state at the step's *start* and
//!   the *compensated* sample. It only sums (about 60 ns CPU time a step at 18 states): the mid-step attitude
//!   `C_b^e (I + [dtheta x] / 2)` (the mechanization's rotation term), `f^e dt` and the sensor-coupling
//!   columns `C_b^e dw/dx dt`, with their first moments in time. Every [`FilterConfig::dynamics_substep_s`]
//!   (default 0.5 s) the mean and linear trend of `F` over the sub-step advance the transition of the
//!   dynamic core (9 navigation states + the coupled sensor states; the other states are diagonal) with one
//!   fourth-order Runge-Kutta step.
//! - [`ErrorStateFilter::propagate_covariance`] (automatically per [`FilterConfig::propagation`], default
//!   every 1 s, and always before an update, a layout change or a correction) applies
//!   `P <- Phi P Phi^T + Q_d`, `dx <- Phi dx`, with `Q_d = (Phi Q_c Phi^T + Q_c) T / 2` (trapezoid on the
//!   accumulated transition, not `Q_c T`). `Q_c` holds each block's driving noise (`2 sigma^2 / tau` for a
//!   Gauss-Markov process of steady-state `sigma`) on its diagonal, and the angle / velocity random walk on
//!   the attitude / velocity error per body axis ([`NoiseFrame::Body`]): the ECEF block
//!   `C_b^e diag(q_x, q_y, q_z) C_e^b` ([`body_noise_ecef`]), integrated over the interval at IMU rate
//!   because it turns with the vehicle, so `Q_c T` becomes that integral `M` and the trapezoid
//!   `(Phi M Phi^T + M) / 2`. With three equal densities it is `q I` and stays on the diagonal path
//!   (the same numbers as a filter that never heard of axes).
//! - [`ErrorStateFilter::update`]: all rows at once, Joseph form (through its low-rank factors), Cholesky of
//!   `S`, NIS, an optional chi-square [`Gate`] (own quantile function, [`chi_square_quantile`]); returns an
//!   [`UpdateReport`]. [`ErrorStateFilter::update_sequential`]: row by row after decorrelating with
//!   `chol(R)`, each row gated on its own.
//! - [`ErrorStateFilter::expand`] / [`ErrorStateFilter::reduce`] / [`ErrorStateFilter::clone_position`] /
//!   [`ErrorStateFilter::drop_block`] change the layout, keeping the covariance of the states that stay
//!   exactly; new blocks come with their priors, clones with the position's covariance and
//!   cross-covariances.
//! - [`ErrorStateFilter::apply_correction`]: closed loop (`r -= dr`, `v -= dv`, `C <- exp(-[psi x]) C`,
//!   `b += db`, `M += dM`, parameters `-= d`), then reset: `dx = 0` and `P <- J P J^T` with
//!   `J = I - [psi_hat x] / 2` on the attitude block (second-order composition of the correction with the
//!   remaining error) and identity elsewhere (those states are additive, so the reset is exact).
//!
//! Bad input (non-finite numbers, non-positive sigmas, unknown blocks, sizes, non-positive-definite `R` or
//! `S`) gives an [`Error`] and leaves the filter untouched (an update or correction may have applied the
//! pending propagation first; that is a propagation the filter owed anyway).
//!
//! ## Example: 15 states, one second of IMU data at rest, a position fix, closed loop
//! ```
//! use ins_core::{truth::{self, Static, Trajectory}, Euler, Geodetic, GpsTime, ImuCompensation, ImuSample,
//!                Mechanizer, NavState};
//! use ins_kf::{AuxParams, BlockId, ErrorModel, ErrorStateFilter, FilterConfig, Gate, LayoutConfig,
//!              Measurement, StateLayout, StateSet};
//! use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};
//!
//! let here = Geodetic::from_degrees(51.0, -114.0, 1100.0);
//! let truth_path = Static { position: here, att_bn: UnitQuaternion::identity() };
//! let t0 = GpsTime::from_week_sow(1485, 152143.0)?;
//! // The INS starts 2 m off (ECEF x).
//! let mut start = NavState::from_geodetic(t0, &here, &Vector3::zeros(), &Euler::default());
//! start.pos_e_m.x += 2.0;
//! let mut ins = Mechanizer::new(start)?;
//! let mut imu = ImuCompensation::default();
//! let mut aux = AuxParams::default();
//!
//! let deg = std::f64::consts::PI / 180.0;
//! // Position 10 m, velocity 1 m/s, attitude 1/1/5 deg; ARW 0.3 deg/sqrt(h), VRW 0.05 m/s/sqrt(h).
//! let cfg = LayoutConfig::new(10.0, 1.0, Vector3::new(1.0, 1.0, 5.0) * deg, (0.3 * deg / 60.0).powi(2), (0.05 / 60.0f64).powi(2))?
//!     // Per body axis where the datasheet says so: 0.3 deg/sqrt(h) on x and y, 0.5 on z.
//!     .with_white_noise_per_axis(
//!         Vector3::new(0.3, 0.3, 0.5).map(|a: f64| (a * deg / 60.0).powi(2)),
//!         Vector3::repeat((0.05 / 60.0f64).powi(2)),
//!     )?
//!     // Gyro bias 100 deg/h over 1 h, accelerometer bias 1 mg.
//!     .with_biases(ErrorModel::gauss_markov(100.0 * deg / 3600.0, 3600.0), ErrorModel::random_constant(0.01))
//!     .with_gyro_z_column(ErrorModel::random_constant(1e-3))
//!     // 1500 ppm, 2000 ppm.
//!     .with_scale_factors(ErrorModel::random_constant(1.5e-3), ErrorModel::random_constant(2e-3));
//! let layout = StateLayout::standard(StateSet::Bias15, &cfg)?;
//! let mut kf = ErrorStateFilter::new(layout, FilterConfig::default())?;
//!
//! for k in 0..100 {
//!     let (dth, dv) = truth::exact_increments(&truth_path, k as f64 * 0.01, 0.01, 2);
//!     let raw = ImuSample::new(t0.add_nanos((k + 1) * 10_000_000), 0.01, dth, dv)?;
//!     let sample = imu.apply(&raw);
//!     kf.accumulate(ins.state(), &sample)?;   // state at the step's start
//!     ins.step(&sample)?;
//! }
//! // A GNSS position fix (here: the truth). Innovation dz = h(x_hat) - z = r_ins - r_gnss, about 2 m in x.
//! let r_gnss = truth_path.at(1.0).pos_e_m;
//! let fix = Measurement {
//!     label: "gnss-pos",
//!     innovation: DVector::from_column_slice((ins.state().pos_e_m - r_gnss).as_slice()),
//!     jacobian: vec![(BlockId::Position, DMatrix::identity(3, 3))],
//!     noise_cov: DMatrix::identity(3, 3) * 0.02f64.powi(2),
//! };
//! let report = kf.update(&fix, Gate::ChiSquare(0.999))?;
//! assert!(!report.rejected && (report.innovation[0] - 2.0).abs() < 0.01);
//! let mut nav = *ins.state();
//! kf.apply_correction(&mut nav, &mut imu, &mut aux)?;
//! ins.correct(nav)?;
//! assert!((ins.state().pos_e_m - r_gnss).norm() < 0.05);
//! assert!(kf.error_state().iter().all(|x| *x == 0.0));
//! // Later: 18 states (the z column of the gyro matrix joins with its prior), then back to 15.
//! kf.expand(cfg.blocks(StateSet::ZColumn18)?.split_off(5))?;
//! assert_eq!(kf.dim(), 18);
//! kf.reduce(&[BlockId::GyroZColumn])?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Choices, and what they cost (measured)
//!
//! **Transition accuracy** (`tests/dynamics.rs`, the model's proof): the accumulated `Phi` against central
//! differences of ins-core's `Mechanizer` (perturb the nominal state per the error convention and the
//! sensor errors, mechanize 1 s at 100 Hz, difference), 36 states (biases, z column, 6 gyro and 9
//! accelerometer matrix elements, a Gauss-Markov lever arm), proptest over random places and turning,
//! accelerating trajectories. Worst relative error of `Phi - I` per 3-vector response, on a 0.2 rad/s turn:
//!
//! | sub-step | every IMU step | 0.1 s | 0.25 s | 0.5 s (default) | 1 s |
//! |---|---|---|---|---|---|
//! | worst relative error | 1.8e-4 | 1.8e-4 | 1.8e-4 | 2.9e-4 | 2.9e-3 |
//!
//! The default was 0.25 s; 0.5 s halves the Runge-Kutta steps of a 10 Hz IMU (sub-steps of 0.5 s instead of
//! 0.3, 0.3, 0.3 and 0.1 s per 1 s interval: 6 % of a whole Kingston run's instructions) for a transition
//! error that stays a tenth of the proptest bound. On the Kingston recording 25 of 3 531 solution rows moved,
//! each in its last printed digit (1e-10 deg, 0.1 mm, 1e-5 deg); every reported figure is unchanged. At
//! 100 Hz with 4 Hz fixes (drive_0708) each propagation already ends the sub-step: no change.
//!
//! The proptest bound is 2e-3. Without the mid-step attitude the psi-to-velocity response was 0.8 % off in
//! a 0.25 rad/s turn; a second-order sub-step lost 1.2 % of the gyro-to-position response; a
//! sub-step mean without its linear trend lost 15 % at 1 s (all measured on the way, now fixed).
//!
//! **Covariance propagation interval** (`tests/nees.rs`): 20 Monte Carlo runs of a turning, accelerating car
//! (SiIMU01-like noise, 10 deg/h gyro and 5 mg accelerometer biases, 1 Hz fixes of 0.5 m for 30 s, then a
//! 30 s outage), 15 states:
//!
//! | propagation | worst sigma deviation vs every step | RMS position error | after the outage | mean NEES (15) |
//! |---|---|---|---|---|
//! | every IMU step (sub-step 0) | reference | 6.7732 m | 18.869 m | 16.08 |
//! | every 0.1 s | 1.8e-7 | 6.7732 m | 18.869 m | 16.08 |
//! | every 1 s (default) | 1.7e-5 | 6.7732 m | 18.869 m | 16.07 |
//!
//! So 1 s (the filter rate) is the default: the trapezoidal `Q_d` is exact in its `Q_c T` and
//! `(F Q_c + Q_c F^T) T^2 / 2` terms and overstates the `F Q_c F^T T^3` term (`1/2` for `1/3`, e.g. the
//! velocity-random-walk part of the position variance), which at these noise levels changes the predicted
//! sigmas by 2e-5 relative.
//!
//! **Consistency** (`tests/nees.rs`, 50 runs, 60 epochs, closed loop): average NEES 15.28 inside its 95 %
//! bounds [13.52, 16.56] at 60 of 60 epochs; NIS of the fixes 2.99 in [2.36, 3.72] (59 of 60 epochs). Both
//! tables come from ins-testkit's consistency harness (initial errors drawn from the priors, IMU noise and
//! fixes simulated, the true error read back through the blocks' corrections).
//!
//! **Speed** (`benches/cycle.rs`, `cargo bench -p ins-kf --bench cycle -- --measurement-time 3`; the machine
//! is a shared 2-core box at load 4-6, so the `cpu-*` groups measure thread CPU time from
//! `/proc/thread-self/schedstat`, the plain groups wall time):
//!
//! | one 1-Hz cycle | CPU time | wall time |
//! |---|---|---|
//! | 18 states: 100 `accumulate` + propagation + 3-row position update | 14 us | 16-25 us |
//! | the same + `apply_correction` | 13 us | 13-21 us |
//! | 15 states | 11 us | 13-18 us |
//! | parts (18): 100 `accumulate` / one propagation / one update | 6.1 / 4.7 / - us | 8.6 / 7.6 / 6.2 us |
//!
//! Target was under 20 us: met in CPU time, and in wall time when the machine is not saturated.
//!
//! **nalgebra or faer** for the run-time-sized matrices: the dense kernel `P' = Phi P Phi^T + Q`,
//! buffers preallocated, faer sequential (`Par::Seq`), thread CPU time:
//!
//! | states | nalgebra 0.35 | faer 0.24 |
//! |---|---|---|
//! | 9 | 0.53 us | 0.23 us |
//! | 18 | 1.34 us | 0.93 us |
//! | 30 | 3.7 us | 2.5 us |
//!
//! faer's kernel is 1.4-2.3x faster. The filter keeps **nalgebra**: it does not run the dense kernel at all
//! but uses the structure of `Phi` (dense only in the nine navigation rows over the core columns:
//! `2 * 9 k n` multiply-adds instead of `2 n^3`, half at 18 states, a fifth at 30 with 18 in the core) and
//! the block sparsity of `H`, which saves more than switching libraries would; at 18 states faer would save
//! about 0.4 us of a 14 us cycle (3 %); the contract types ([`Measurement`]) and all 3-D geometry are
//! nalgebra, so faer would add conversions both ways and a large dependency for that 3 %.
#![deny(missing_docs)]

/// nalgebra, as every public signature uses it (re-exported from ins-core).
pub use ins_core::nalgebra;

mod blocks;
mod chi2;
mod error;
mod filter;

pub use blocks::{
    AuxParams, BiasBlock, CorrectionTarget, Coupling, ErrorModel, LayoutConfig, MatrixBlock, NAV_STATES, NavBlock,
    NoiseFrame, ParamBlock, Sensor, SensorStructure, Slot, StateBlock, StateLayout, StateSet, TriadModel,
};
pub use chi2::{chi_square_cdf, chi_square_quantile};
pub use error::Error;
pub use filter::{
    ErrorStateFilter, FilterConfig, Gate, PropagationInterval, UpdateReport, body_noise_ecef, gravity_gradient,
};

use nalgebra::{DMatrix, DVector};

/// Identifies one block of the error state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[non_exhaustive]
pub enum BlockId {
    /// Position error in ECEF, m (3).
    Position,
    /// Velocity error in ECEF, m/s (3).
    Velocity,
    /// Attitude error psi, rad, ECEF-resolved small rotation, left-multiplying (3).
    Attitude,
    /// Residual gyro bias, rad/s, body (3).
    GyroBias,
    /// Residual accelerometer bias, m/s^2, body (3).
    AccelBias,
    /// The z column of the gyro error matrix: x-gyro and y-gyro sensitivity to rotation about z, and the
    /// z-gyro scale factor (dimensionless, 3): `[M_g(0,2), M_g(1,2), M_g(2,2)]`.
    GyroZColumn,
    /// Selected elements of the full gyro scale/misalignment matrix.
    GyroMatrix,
    /// Selected elements of the full accelerometer scale/misalignment matrix.
    AccelMatrix,
    /// Odometer scale factor error (dimensionless, 1).
    OdometerScale,
    /// GNSS antenna lever arm error, body, m (3).
    LeverArm,
    /// IMU-to-GNSS time offset error, s (1): `d(dt) = dt_hat - dt` with the GNSS time tag of an event =
    /// its IMU time + `dt` ([`AuxParams::time_offset_s`]).
    TimeOffset,
    /// IMU-to-vehicle mounting error, rad (3): the small rotation `mu`, resolved in the vehicle frame and
    /// multiplying on the left, `C_hat_b^v = (I + [mu x]) C_b^v` ([`AuxParams::mounting_vb`]).
    Mounting,
    /// Wheel (odometer) lever arm error, body, m (3): `dl_w = l_w_hat - l_w`
    /// ([`AuxParams::wheel_lever_arm_b_m`]).
    WheelLeverArm,
    /// Wheel-speed latency error, s (1): `d(tau) = tau_hat - tau` ([`AuxParams::wheel_latency_s`]).
    WheelLatency,
    /// The gyro scale factors, the diagonal of the gyro error matrix (dimensionless, 3):
    /// `[M_g(0,0), M_g(1,1), M_g(2,2)]`.
    GyroScale,
    /// The accelerometer scale factors, the diagonal of the accelerometer error matrix (dimensionless, 3):
    /// `[M_a(0,0), M_a(1,1), M_a(2,2)]`.
    AccelScale,
    /// A delayed-state clone of the position error at an earlier epoch, m (3); the number tells clones apart.
    PositionClone(u32),
    /// A block defined outside this crate.
    User(&'static str),
}

/// A linearised measurement, as the measurement models of gnss-obs produce it.
///
/// Sign convention (follows from errors being *estimate minus truth*): the innovation is **predicted minus
/// measured**, `dz = h(x_hat) - z`, and the Jacobian is `H = d h / d(dx)` evaluated by perturbing the
/// estimate (`x_hat = x + dx`), so that `dz = H dx - v` with `v ~ N(0, R)`. The filter estimates
/// `dx_hat = K dz` and the closed loop subtracts it. The Jacobian is given block by block (each matrix has
/// `innovation.len()` rows and the block's dimension as columns); blocks not listed have zero columns.
#[derive(Clone, Debug, PartialEq)]
pub struct Measurement {
    /// What this is, for reports ("gnss-pos", "dd", "wheel" ...).
    pub label: &'static str,
    /// Innovation, predicted minus measured: `h(x_hat) - z`.
    pub innovation: DVector<f64>,
    /// Jacobian blocks.
    pub jacobian: Vec<(BlockId, DMatrix<f64>)>,
    /// Measurement noise covariance `R`.
    pub noise_cov: DMatrix<f64>,
}
