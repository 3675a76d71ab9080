//! # ins-kf: error-state Kalman filter for the ECEF strapdown INS (skeleton: the API contract)
//!
//! The types here are the contract gnss-obs and gins build against; the ins-kf issue fills in the filter.
#![deny(missing_docs)]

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
    /// IMU time offset against GNSS time, s (1).
    TimeOffset,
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
