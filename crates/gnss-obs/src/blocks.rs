//! Which optional error-state blocks a model emits Jacobian columns for, and small matrix helpers.

use ins_core::earth;
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Whether the lever-arm error is a filter state (the [`ins_kf::BlockId::LeverArm`] block).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LeverArmBlock {
    /// The lever arm is a fixed, known parameter: no Jacobian columns.
    #[default]
    Fixed,
    /// The lever arm error `dl = l_hat - l` (body, m) is estimated: emit `LeverArm` columns.
    Estimated,
}

/// Which gyro-error blocks a model that uses the angular rate emits Jacobian columns for.
///
/// The gyro error convention is the workspace's: `w_hat - w = db_g + dM_g w` (compensated minus true).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum GyroBlocks {
    /// No gyro-error columns (the rate is taken as exact).
    #[default]
    None,
    /// The [`ins_kf::BlockId::GyroBias`] block.
    Bias,
    /// [`ins_kf::BlockId::GyroBias`] and [`ins_kf::BlockId::GyroZColumn`] (`[M_g(0,2), M_g(1,2), M_g(2,2)]`).
    BiasAndZColumn,
}

impl GyroBlocks {
    /// Push the gyro columns given `dh/d(omega_ib_b)` (rows x 3) and the z rate.
    pub(crate) fn push(self, out: &mut Vec<(ins_kf::BlockId, DMatrix<f64>)>, dh_domega: DMatrix<f64>, wz_radps: f64) {
        match self {
            GyroBlocks::None => {}
            GyroBlocks::Bias => out.push((ins_kf::BlockId::GyroBias, dh_domega)),
            GyroBlocks::BiasAndZColumn => {
                // d(omega) = dM_g(:,2) * w_z, so the z-column Jacobian is the rate Jacobian scaled by w_z.
                let zc = &dh_domega * wz_radps;
                out.push((ins_kf::BlockId::GyroBias, dh_domega));
                out.push((ins_kf::BlockId::GyroZColumn, zc));
            }
        }
    }
}

/// Any fixed-size nalgebra matrix to a `DMatrix`.
pub(crate) fn dyn_mat<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |i, j| m[(i, j)])
}

/// The covariance of per-axis NED sigmas, rotated to ECEF at a latitude and longitude:
/// `R_e = C_n^e diag(sigma^2) C_n^e^T`.
pub(crate) fn ned_sigmas_to_ecef(lat_rad: f64, lon_rad: f64, sigma_ned: &Vector3<f64>) -> Matrix3<f64> {
    let c = earth::c_ne(lat_rad, lon_rad);
    c * Matrix3::from_diagonal(&sigma_ned.component_mul(sigma_ned)) * c.transpose()
}
