//! The Jacobian checker: a model's analytic columns against central differences of its innovation, the
//! estimate moved through the real closed-loop correction.

use std::collections::BTreeMap;
use std::fmt;

use gnss_obs::MeasurementModel;
use ins_kf::{BlockId, Measurement, StateLayout};
use nalgebra::{DMatrix, DVector};

use crate::{CheckPoint, Error};

/// `cbrt(f64::EPSILON)`: the central-difference step, relative to the scale of the perturbed quantity,
/// that balances truncation (`~h^2`) against rounding (`~eps / h`) when the computed values are of that
/// scale too (the block dynamics check: compensated rates and specific forces).
pub const CBRT_EPS: f64 = 6.055_454_452_393_343e-6;

/// The default finite-difference step for state `index` of block `id`, in the state's unit.
///
/// The central difference `(dz(+h) - dz(-h)) / 2h` has truncation error `h^2 |dz'''| / 6` and rounding error
/// `eps |z| / h`, where `|z|` is the size of the *values* the model computes and `1/|dz'''|` is set by the
/// length `L` over which the model bends. Any state may reach a row whose values are ECEF coordinates (a
/// position fix reaches the gyro bias through its time-offset term), so the steps are chosen for
/// `|z|` = 7.4e6 m (1000 km height: `eps |z|` = 1.6e-9 m). The best step is then `h ~ cbrt(3 eps |z| L^2)`:
/// about 1e-3 times the state's scale for a state whose model bends over its own unit (the `cbrt(eps)` rule
/// with the ECEF magnitude folded in). Per state kind:
///
/// | state | step | rounding (abs.) | truncation (rel.) | reasoning |
/// |---|---|---|---|---|
/// | position, clones | 0.1 m | 1.6e-8 | 1e-8 | nothing a navigator measures bends over less than `L` = 1 km |
/// | velocity | 1e-3 m/s | 1.6e-6 | 1e-6 | heading-like models bend over 1 m/s |
/// | attitude | 1e-3 rad | 1.6e-6 | 1e-6 | rotations bend over 1 rad |
/// | lever arm | 1e-3 m | 1.6e-6 | 1e-6 | models may bend over `|l|` ~ 1 m |
/// | time offset | 1e-3 s | 1.6e-6 | 1e-6 | motion bends over 1 s |
/// | gyro bias | 1e-3 rad/s | 1.6e-6 | 1e-6 | rate terms bend over 1 rad/s |
/// | accelerometer bias | 1e-2 m/s^2 | 1.6e-7 | 1e-6 | specific-force terms bend over `g` |
/// | gyro z column, scale factors, matrices, odometer scale | 1e-3 | 1.6e-6 | 1e-6 | dimensionless, bend over 1 |
/// | user blocks | 1e-3 * prior sigma | | | the block's own declared scale |
///
/// The default [`Tolerance`] (1e-5 absolute plus 1e-5 relative) is five times the worst of these, for every
/// state kind; give a block its own with [`JacobianChecker::with_block_tolerance`]. Override a step with
/// [`JacobianChecker::with_step`] when your model bends faster (a range to a beacon 10 m away).
pub fn default_step(layout: &StateLayout, id: BlockId, index: usize) -> f64 {
    match id {
        BlockId::Position | BlockId::PositionClone(_) => 0.1,
        BlockId::AccelBias => 1e-2,
        BlockId::Velocity
        | BlockId::Attitude
        | BlockId::LeverArm
        | BlockId::TimeOffset
        | BlockId::GyroBias
        | BlockId::GyroZColumn
        | BlockId::GyroMatrix
        | BlockId::AccelMatrix
        | BlockId::OdometerScale => 1e-3,
        _ => {
            let sigma = layout.slot(id).and_then(|s| s.block.prior_sigma().get(index).copied()).unwrap_or(1.0);
            1e-3 * sigma
        }
    }
}

/// Element-wise pass criterion `|numeric - analytic| <= abs + rel * |analytic|`, in the units of the
/// Jacobian entry (row unit per state unit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Absolute part.
    pub abs: f64,
    /// Relative part.
    pub rel: f64,
}

impl Default for Tolerance {
    /// 1e-5 absolute and relative: five times the worst finite-difference error of the default steps.
    fn default() -> Self {
        Self { abs: 1e-5, rel: 1e-5 }
    }
}

/// One state's column: the analytic Jacobian column against the central difference.
#[derive(Clone, Debug, PartialEq)]
pub struct ColumnCheck {
    /// The block the state belongs to.
    pub block: BlockId,
    /// The state's index inside its block.
    pub index: usize,
    /// The state's index in the layout.
    pub state: usize,
    /// The finite-difference step used, in the state's unit.
    pub step: f64,
    /// The model's column (zeros if it emitted none for this block).
    pub analytic: DVector<f64>,
    /// The central difference of the innovation.
    pub numeric: DVector<f64>,
    /// `max |numeric - analytic|`.
    pub abs_error: f64,
    /// `abs_error / max(|analytic|)` (infinite if the analytic column is zero and the numeric one is not).
    pub rel_error: f64,
    /// Whether every element met the tolerance.
    pub passed: bool,
}

/// The result of checking one model at one point.
#[derive(Clone, Debug, PartialEq)]
pub struct JacobianReport {
    /// The model's label.
    pub label: &'static str,
    /// The tolerance used (blocks may have their own, [`JacobianChecker::with_block_tolerance`]).
    pub tolerance: Tolerance,
    /// One entry per state of the layout, in layout order.
    pub columns: Vec<ColumnCheck>,
}

impl JacobianReport {
    /// Whether every column passed.
    pub fn passed(&self) -> bool {
        self.columns.iter().all(|c| c.passed)
    }

    /// The columns that failed.
    pub fn failures(&self) -> impl Iterator<Item = &ColumnCheck> {
        self.columns.iter().filter(|c| !c.passed)
    }

    /// The column with the largest absolute error.
    pub fn worst(&self) -> Option<&ColumnCheck> {
        self.columns.iter().max_by(|a, b| a.abs_error.total_cmp(&b.abs_error))
    }

    /// `Ok` if every column passed, else the report as the error text (for `?` in tests and proptest).
    pub fn ensure(&self) -> Result<(), String> {
        if self.passed() { Ok(()) } else { Err(self.to_string()) }
    }
}

impl fmt::Display for JacobianReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let bad = self.failures().count();
        writeln!(
            f,
            "Jacobian of `{}`: {} of {} columns fail (tolerance {:e} abs + {:e} rel)",
            self.label,
            bad,
            self.columns.len(),
            self.tolerance.abs,
            self.tolerance.rel
        )?;
        for c in &self.columns {
            let mark = if c.passed { "ok  " } else { "FAIL" };
            writeln!(
                f,
                "  {mark} {:?}[{}] (state {}, step {:.1e}): abs {:.2e} rel {:.2e}  analytic {:?}  numeric {:?}",
                c.block,
                c.index,
                c.state,
                c.step,
                c.abs_error,
                c.rel_error,
                c.analytic.as_slice().iter().map(|v| (v * 1e9).round() / 1e9).collect::<Vec<_>>(),
                c.numeric.as_slice().iter().map(|v| (v * 1e9).round() / 1e9).collect::<Vec<_>>(),
            )?;
        }
        Ok(())
    }
}

/// Checks any [`MeasurementModel`]'s analytic Jacobian against central differences of its innovation.
///
/// For every state `j` of the point's layout the estimate is moved to `x_hat +- h e_j` by correcting with
/// `-+h e_j` through the layout's blocks ([`CheckPoint::perturbed`]: the blocks' own `apply_correction`, the
/// path the filter's closed loop takes), the model is evaluated there, and `(dz(+h) - dz(-h)) / 2h` is
/// compared with the model's column. A wrong sign, a wrong frame or a missing term shows as a failing column;
/// so does a model that reads a state from somewhere the correction does not reach (a lever arm kept in the
/// model instead of read from [`ins_kf::AuxParams`]).
#[derive(Clone, Debug, Default)]
pub struct JacobianChecker {
    tolerance: Tolerance,
    block_tolerance: BTreeMap<BlockId, Tolerance>,
    steps: BTreeMap<BlockId, f64>,
}

impl JacobianChecker {
    /// Default steps ([`default_step`]) and tolerance.
    pub fn new() -> Self {
        Self::default()
    }

    /// Use this tolerance.
    pub fn with_tolerance(mut self, tolerance: Tolerance) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// Use this tolerance for the columns of one block (say a block whose rows are tiny, like ZARU's
    /// rates of 1e-3 rad/s, wants a smaller absolute part).
    pub fn with_block_tolerance(mut self, block: BlockId, tolerance: Tolerance) -> Self {
        self.block_tolerance.insert(block, tolerance);
        self
    }

    /// The tolerance for a block's columns.
    pub fn tolerance(&self, block: BlockId) -> Tolerance {
        self.block_tolerance.get(&block).copied().unwrap_or(self.tolerance)
    }

    /// Use this step (state unit) for every state of a block.
    pub fn with_step(mut self, block: BlockId, step: f64) -> Self {
        self.steps.insert(block, step);
        self
    }

    /// The step for a state.
    pub fn step(&self, layout: &StateLayout, block: BlockId, index: usize) -> f64 {
        self.steps.get(&block).copied().unwrap_or_else(|| default_step(layout, block, index))
    }

    /// Check the model at the point. `Err` if the check cannot be made: the model fails to evaluate, or its
    /// measurement breaks the contract (sizes, columns for a block not in the layout, non-finite values).
    pub fn check(&self, model: &dyn MeasurementModel, point: &CheckPoint) -> Result<JacobianReport, Error> {
        let label = model.label();
        let m0 = model.measurement(&point.context())?;
        let h = dense_jacobian(label, &m0, &point.layout)?;
        let rows = m0.innovation.len();
        let n = point.layout.dim();
        let mut columns = Vec::with_capacity(n);
        let mut d = vec![0.0; n];
        for slot in point.layout.slots() {
            let id = slot.block.id();
            for k in 0..slot.block.dim() {
                let j = slot.offset + k;
                let step = self.step(&point.layout, id, k);
                if !(step.is_finite() && step > 0.0) {
                    return Err(Error::Setting { quantity: "finite-difference step", value: step });
                }
                d[j] = step;
                let zp = innovation(model, &point.perturbed(&d)?, rows)?;
                d[j] = -step;
                let zm = innovation(model, &point.perturbed(&d)?, rows)?;
                d[j] = 0.0;
                let numeric = (zp - zm) / (2.0 * step);
                let analytic = h.column(j).into_owned();
                columns.push(compare(id, k, j, step, analytic, numeric, self.tolerance(id)));
            }
        }
        Ok(JacobianReport { label, tolerance: self.tolerance, columns })
    }
}

pub(crate) fn compare(
    block: BlockId,
    index: usize,
    state: usize,
    step: f64,
    analytic: DVector<f64>,
    numeric: DVector<f64>,
    tol: Tolerance,
) -> ColumnCheck {
    let diff = &numeric - &analytic;
    let abs_error = diff.amax();
    let scale = analytic.amax();
    let rel_error = if scale > 0.0 {
        abs_error / scale
    } else if abs_error == 0.0 {
        0.0
    } else {
        f64::INFINITY
    };
    let passed = diff.iter().zip(analytic.iter()).all(|(e, a)| e.abs() <= tol.abs + tol.rel * a.abs());
    ColumnCheck { block, index, state, step, analytic, numeric, abs_error, rel_error, passed }
}

fn innovation(model: &dyn MeasurementModel, p: &CheckPoint, rows: usize) -> Result<DVector<f64>, Error> {
    let m = model.measurement(&p.context())?;
    if m.innovation.len() != rows {
        return Err(Error::Contract {
            model: model.label(),
            what: format!("the innovation has {} rows at a perturbed point, {rows} at the point", m.innovation.len()),
        });
    }
    Ok(m.innovation)
}

/// The dense `H` of a measurement over a layout, with the contract checked.
pub(crate) fn dense_jacobian(
    label: &'static str,
    m: &Measurement,
    layout: &StateLayout,
) -> Result<DMatrix<f64>, Error> {
    let rows = m.innovation.len();
    let bad = |what: String| Error::Contract { model: label, what };
    if rows == 0 {
        return Err(bad("no rows".into()));
    }
    if m.noise_cov.shape() != (rows, rows) {
        return Err(bad(format!("noise covariance is {:?} for {rows} rows", m.noise_cov.shape())));
    }
    if m.innovation.iter().chain(m.noise_cov.iter()).any(|v| !v.is_finite()) {
        return Err(bad("non-finite innovation or noise covariance".into()));
    }
    let mut h = DMatrix::zeros(rows, layout.dim());
    for (id, blk) in &m.jacobian {
        let (o, d) = layout.range(*id).ok_or_else(|| bad(format!("columns for {id:?}, which is not in the layout")))?;
        if blk.shape() != (rows, d) {
            return Err(bad(format!("{id:?} block is {:?}, expected ({rows}, {d})", blk.shape())));
        }
        if blk.iter().any(|v| !v.is_finite()) {
            return Err(bad(format!("non-finite entry in the {id:?} columns")));
        }
        let mut v = h.view_mut((0, o), (rows, d));
        v += blk;
    }
    Ok(h)
}
