//! The state-block dynamics checker: a block's sensor Jacobian against finite differences of the
//! compensated sensor output through its own correction, and its declared structure against its Jacobian.

use std::fmt;
use std::sync::Arc;

use ins_kf::{CorrectionTarget, Coupling, SensorStructure, StateBlock};
use nalgebra::{DVector, Vector3};

use crate::jacobian::{CBRT_EPS, ColumnCheck, Tolerance, compare};
use crate::{CheckPoint, Error};

/// The result of checking one block's coupling into the INS error equations.
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicsReport {
    /// The block checked.
    pub block: ins_kf::BlockId,
    /// Its declared coupling.
    pub coupling: Coupling,
    /// The compensated sensor output at the point (rad/s for gyro blocks, m/s^2 for accelerometer blocks;
    /// the gyro rate for uncoupled blocks).
    pub input: Vector3<f64>,
    /// One entry per state: `sensor_jacobian` against the central difference of the compensated output of
    /// the coupled sensor. For an uncoupled block both gyro and accelerometer outputs must not move
    /// (`analytic` is then zero, `numeric` the larger of the two changes).
    pub columns: Vec<ColumnCheck>,
    /// Whether [`StateBlock::sensor_structure`] agrees with [`StateBlock::sensor_jacobian`] (always true for
    /// [`SensorStructure::General`]), and if not, why.
    pub structure: Result<(), String>,
}

impl DynamicsReport {
    /// Whether every column passed and the structure agrees.
    pub fn passed(&self) -> bool {
        self.structure.is_ok() && self.columns.iter().all(|c| c.passed)
    }

    /// `Ok` if passed, else the report as the error text.
    pub fn ensure(&self) -> Result<(), String> {
        if self.passed() { Ok(()) } else { Err(self.to_string()) }
    }
}

impl fmt::Display for DynamicsReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "dynamics of block {:?} ({:?}) at input {:?}:", self.block, self.coupling, self.input.as_slice())?;
        match &self.structure {
            Ok(()) => writeln!(f, "  ok   sensor_structure agrees with sensor_jacobian")?,
            Err(why) => writeln!(f, "  FAIL sensor_structure: {why}")?,
        }
        for c in &self.columns {
            let mark = if c.passed { "ok  " } else { "FAIL" };
            writeln!(
                f,
                "  {mark} state {} (step {:.1e}): abs {:.2e}  analytic {:?}  numeric {:?}",
                c.index,
                c.step,
                c.abs_error,
                c.analytic.as_slice(),
                c.numeric.as_slice()
            )?;
        }
        Ok(())
    }
}

/// The compensated gyro and accelerometer outputs of a point.
fn outputs(p: &CheckPoint) -> (Vector3<f64>, Vector3<f64>) {
    (p.compensation.rate_radps(&p.raw_omega_ib_b_radps), p.compensation.specific_force_mps2(&p.raw_f_ib_b_mps2))
}

/// Check a block's sensor coupling at a point (its raw sensor outputs and compensation; the block need not
/// be in the point's layout).
///
/// For state `j` the block alone corrects the point by `-+h e_j` (so its error grows by `+-h`), the
/// compensation is refreshed and the compensated output recomputed from the raw one; the central
/// difference is `d(dw)/dx_j` (gyro) or `d(df)/dx_j` (accelerometer) in the workspace's convention
/// `w_hat - w = db_g + dM_g w`, to be equal to column `j` of `sensor_jacobian(input)` with the compensated
/// output as input. Step `cbrt(eps)` in the state's unit (the compensation is affine in biases and bends over
/// a scale of 1 in matrix elements: rounding and truncation both ~4e-11). The point's compensation matrices
/// should be zero: the filter's model is first-order in them (the residual is `(I + M_hat)^-1 dM w`), so
/// with `|M_hat|` = 1e-3 the numeric column differs by 1e-3 relative and a 1e-5 tolerance fails.
pub fn check_block(block: &Arc<dyn StateBlock>, point: &CheckPoint, tol: Tolerance) -> Result<DynamicsReport, Error> {
    let d = block.dim();
    let coupling = block.coupling();
    let (w0, f0) = outputs(point);
    let input = if coupling == Coupling::Accel { f0 } else { w0 };
    let mut jac = vec![Vector3::zeros(); d];
    block.sensor_jacobian(&input, &mut jac);
    let mut columns = Vec::with_capacity(d);
    for j in 0..d {
        let step = CBRT_EPS;
        let mut out = [(Vector3::zeros(), Vector3::zeros()); 2];
        for (o, sign) in out.iter_mut().zip([1.0, -1.0]) {
            let mut p = point.clone();
            let mut dx = vec![0.0; d];
            dx[j] = -sign * step;
            let mut t = CorrectionTarget { nav: &mut p.nav, imu: &mut p.compensation, aux: &mut p.aux };
            block.apply_correction(&dx, &mut t)?;
            p.compensation.refresh()?;
            *o = outputs(&p);
        }
        let dw = (out[0].0 - out[1].0) / (2.0 * step);
        let df = (out[0].1 - out[1].1) / (2.0 * step);
        let (analytic, numeric) = match coupling {
            Coupling::Gyro => (jac[j], dw),
            Coupling::Accel => (jac[j], df),
            Coupling::None => (Vector3::zeros(), if dw.amax() >= df.amax() { dw } else { df }),
        };
        let a = DVector::from_column_slice(analytic.as_slice());
        let n = DVector::from_column_slice(numeric.as_slice());
        columns.push(compare(block.id(), j, j, step, a, n, tol));
    }
    let structure = check_structure(block.as_ref(), &input, &jac);
    Ok(DynamicsReport { block: block.id(), coupling, input, columns, structure })
}

/// Whether the declared structure gives the same columns as `sensor_jacobian` at this input (exactly: the
/// filter uses one or the other).
fn check_structure(block: &dyn StateBlock, input: &Vector3<f64>, jac: &[Vector3<f64>]) -> Result<(), String> {
    let d = block.dim();
    let expected: Vec<Vector3<f64>> = match block.sensor_structure() {
        SensorStructure::General => return Ok(()),
        SensorStructure::Bias => {
            if d != 3 {
                return Err(format!("declared Bias but dim() = {d}"));
            }
            (0..3).map(|i| Vector3::ith(i, 1.0)).collect()
        }
        SensorStructure::Elements(e) => {
            if e.len() != d {
                return Err(format!("declared {} elements but dim() = {d}", e.len()));
            }
            if let Some(&(i, k)) = e.iter().find(|&&(i, k)| i > 2 || k > 2) {
                return Err(format!("element ({i}, {k}) is outside the 3 x 3 matrix"));
            }
            e.iter().map(|&(i, k)| Vector3::ith(i, input[k])).collect()
        }
    };
    for (j, (a, b)) in jac.iter().zip(&expected).enumerate() {
        if a != b {
            return Err(format!(
                "state {j}: sensor_jacobian gives {:?}, the structure {:?}",
                a.as_slice(),
                b.as_slice()
            ));
        }
    }
    Ok(())
}
