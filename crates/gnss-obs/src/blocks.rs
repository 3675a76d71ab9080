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

/// The Jacobian blocks of one measurement as a model evaluated in a [`crate::ModelContext`] builds them:
/// columns only for blocks in the layout, contributions to the same block summed, in first-added order.
pub(crate) struct Columns<'a> {
    layout: &'a ins_kf::StateLayout,
    rows: usize,
    out: Vec<(ins_kf::BlockId, DMatrix<f64>)>,
}

impl<'a> Columns<'a> {
    pub(crate) fn new(layout: &'a ins_kf::StateLayout, rows: usize) -> Self {
        Self { layout, rows, out: Vec::with_capacity(6) }
    }

    /// Add `m` (rows x the block's dimension) to the block's columns, if the block is in the layout.
    pub(crate) fn add(&mut self, id: ins_kf::BlockId, m: DMatrix<f64>) {
        if !self.layout.contains(id) {
            return;
        }
        debug_assert_eq!(m.nrows(), self.rows);
        match self.out.iter_mut().find(|(b, _)| *b == id) {
            Some((_, acc)) => *acc += m,
            None => self.out.push((id, m)),
        }
    }

    /// Columns of every layout block coupled to this sensor, from `dh/d(input)` (rows x 3) and the
    /// compensated input (rate or specific force) through the block's own
    /// [`ins_kf::StateBlock::sensor_jacobian`]: biases, the z column, scale factors, matrix elements and
    /// user blocks alike, so a model never lists the sensor blocks it supports.
    pub(crate) fn sensors(&mut self, coupling: ins_kf::Coupling, dh_dinput: &DMatrix<f64>, input: &Vector3<f64>) {
        let mut scratch = Vec::new();
        for slot in self.layout.slots() {
            let b = &slot.block;
            if b.coupling() != coupling {
                continue;
            }
            scratch.resize(b.dim(), Vector3::zeros());
            b.sensor_jacobian(input, &mut scratch);
            let s = DMatrix::from_fn(3, b.dim(), |i, j| scratch[j][i]);
            self.add(b.id(), dh_dinput * s);
        }
    }

    pub(crate) fn finish(self) -> Vec<(ins_kf::BlockId, DMatrix<f64>)> {
        self.out
    }
}
