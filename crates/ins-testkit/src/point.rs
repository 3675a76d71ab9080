//! A linearisation point that owns everything a [`ModelContext`] borrows, moved by error-state vectors
//! through the blocks' own corrections, and the reverse: the error of an estimate against a truth, read
//! through the same corrections.

use gnss_obs::ModelContext;
use ins_core::{ImuCompensation, NavState};
use ins_kf::{AuxParams, CorrectionTarget, StateLayout};
use nalgebra::{DMatrix, DVector, Vector3};

use crate::Error;

/// Everything a measurement model sees at one epoch, owned: the INS state, the IMU compensation, the raw
/// sensor output, the parameter estimates and the filter layout.
#[derive(Clone, Debug)]
pub struct CheckPoint {
    /// The INS state (IMU point; ECEF, `C_b^e`).
    pub nav: NavState,
    /// The IMU compensation in force.
    pub compensation: ImuCompensation,
    /// Raw (uncompensated) body angular rate, rad/s, body FRD.
    pub raw_omega_ib_b_radps: Vector3<f64>,
    /// Raw (uncompensated) body specific force, m/s^2, body FRD.
    pub raw_f_ib_b_mps2: Vector3<f64>,
    /// Parameter estimates (lever arm, odometer scale, time offset, user blocks).
    pub aux: AuxParams,
    /// The filter layout: the states the checks perturb and the columns a model may emit.
    pub layout: StateLayout,
}

impl CheckPoint {
    /// A point at a navigation state with no compensation, zero raw rates and specific force, and default
    /// parameters.
    pub fn new(nav: NavState, layout: StateLayout) -> Self {
        Self {
            nav,
            compensation: ImuCompensation::default(),
            raw_omega_ib_b_radps: Vector3::zeros(),
            raw_f_ib_b_mps2: Vector3::zeros(),
            aux: AuxParams::default(),
            layout,
        }
    }

    /// The context a model is evaluated in.
    pub fn context(&self) -> ModelContext<'_> {
        ModelContext {
            nav: &self.nav,
            compensation: &self.compensation,
            raw_omega_ib_b_radps: self.raw_omega_ib_b_radps,
            raw_f_ib_b_mps2: self.raw_f_ib_b_mps2,
            aux: &self.aux,
            layout: &self.layout,
        }
    }

    /// Apply a closed-loop correction `dx` (length `layout.dim()`) through the layout's blocks, exactly as
    /// the filter does ([`StateLayout::apply_correction`], then the compensation refreshed and the attitude
    /// renormalised).
    pub fn correct(&mut self, dx: &[f64]) -> Result<(), Error> {
        let mut t = CorrectionTarget { nav: &mut self.nav, imu: &mut self.compensation, aux: &mut self.aux };
        self.layout.apply_correction(dx, &mut t)?;
        self.compensation.refresh()?;
        self.nav.att_be.renormalize();
        Ok(())
    }

    /// The point whose error is larger by `d`: `x_hat + d`, obtained by *correcting with `-d`* (errors are
    /// estimate minus truth and corrections subtract them, so this is the definition, not an assumption).
    pub fn perturbed(&self, d: &[f64]) -> Result<Self, Error> {
        let mut p = self.clone();
        let neg: Vec<f64> = d.iter().map(|v| -v).collect();
        p.correct(&neg)?;
        Ok(p)
    }
}

/// Every number a correction can change, flattened: position and velocity (relative to the reference),
/// attitude (as the rotation vector of
/// `C_hat C_ref^T`, so the reference attitude gives zero), gyro and accelerometer biases and matrices,
/// odometer scale, lever arm, time offset, the user blocks' values (keys in `keys` order).
fn flatten(p: &CheckPoint, reference: &NavState, keys: &[&'static str]) -> Vec<f64> {
    let mut v = Vec::with_capacity(48);
    // Relative to the reference: differences of ECEF coordinates (6.4e6 m) would round at 1e-9 m.
    v.extend((p.nav.pos_e_m - reference.pos_e_m).iter());
    v.extend((p.nav.vel_e_mps - reference.vel_e_mps).iter());
    v.extend((p.nav.att_be * reference.att_be.inverse()).scaled_axis().iter());
    let c = &p.compensation;
    v.extend(c.gyro_bias_radps.iter());
    v.extend(c.accel_bias_mps2.iter());
    v.extend(c.gyro_matrix.iter());
    v.extend(c.accel_matrix.iter());
    v.push(p.aux.odometer_scale);
    v.extend(p.aux.lever_arm_b_m.iter());
    v.push(p.aux.time_offset_s);
    for k in keys {
        if let Some(u) = p.aux.user.get(k) {
            v.extend(u.iter());
        }
    }
    v
}

fn user_keys(a: &CheckPoint, b: &CheckPoint) -> Vec<&'static str> {
    let mut k: Vec<&'static str> = a.aux.user.keys().chain(b.aux.user.keys()).copied().collect();
    k.sort_unstable();
    k.dedup();
    k
}

/// Make both points hold the same user keys with the same lengths (missing entries as zeros), so their
/// flattened forms line up.
fn align_user(a: &mut CheckPoint, b: &mut CheckPoint) {
    for k in user_keys(a, b) {
        let n = a.aux.user.get(k).map_or(0, Vec::len).max(b.aux.user.get(k).map_or(0, Vec::len));
        for p in [&mut *a, &mut *b] {
            p.aux.user.entry(k).or_default().resize(n, 0.0);
        }
    }
}

/// The error state of an estimate against the truth, `estimate - truth` in the layout's coordinates, read
/// through the blocks' own corrections: find `e` such that correcting the estimate with `e` gives the truth.
///
/// Each block's correction is probed by central differences at the estimate (exact for the additive
/// blocks; for the attitude the rotation vector of `C_hat C^T` is the error exactly), which gives the linear
/// map `B` from a correction to the change of every number the correction target holds; `e` is the least-
/// squares solution of `B e = flat(estimate) - flat(truth)`. Numbers no block corrects (an IMU scale factor
/// the layout does not estimate) have zero rows in `B` and do not disturb `e`.
///
/// `steps` are the probing steps per state ([`probe_steps`]).
/// Errors: a state whose correction changes nothing ([`Error::NotIdentifiable`], e.g. a position clone) or
/// a correction the blocks refuse.
pub fn estimate_error(estimate: &CheckPoint, truth: &CheckPoint, steps: &[f64]) -> Result<DVector<f64>, Error> {
    let layout = &estimate.layout;
    let n = layout.dim();
    if steps.len() != n {
        return Err(Error::Filter(ins_kf::Error::Dimension {
            quantity: "probing steps",
            expected: n,
            found: steps.len(),
        }));
    }
    let (mut est, mut tru) = (estimate.clone(), truth.clone());
    align_user(&mut est, &mut tru);
    let keys = user_keys(&est, &tru);
    let reference = tru.nav;
    let fe = flatten(&est, &reference, &keys);
    let ft = flatten(&tru, &reference, &keys);
    let m = fe.len();
    let mut b = DMatrix::zeros(m, n);
    let mut dx = vec![0.0; n];
    for j in 0..n {
        dx[j] = steps[j];
        let mut plus = est.clone();
        plus.correct(&dx)?;
        dx[j] = -steps[j];
        let mut minus = est.clone();
        minus.correct(&dx)?;
        dx[j] = 0.0;
        let (fp, fm) = (flatten(&plus, &reference, &keys), flatten(&minus, &reference, &keys));
        if fp.len() != m || fm.len() != m {
            // A user block created an entry under a new key: not comparable with the truth.
            let (block, index) = locate(layout, j);
            return Err(Error::NotIdentifiable { block, index });
        }
        // A correction by +d moves the estimate by -d: the column is minus the change.
        for i in 0..m {
            b[(i, j)] = -(fp[i] - fm[i]) / (2.0 * steps[j]);
        }
        if b.column(j).norm() == 0.0 {
            let (block, index) = locate(layout, j);
            return Err(Error::NotIdentifiable { block, index });
        }
    }
    let diff = DVector::from_fn(m, |i, _| fe[i] - ft[i]);
    let svd = b.clone().svd(true, true);
    let smax = svd.singular_values.max();
    if let Some(j) = svd.singular_values.iter().position(|s| *s <= 1e-10 * smax) {
        let (block, index) = locate(layout, j.min(n - 1));
        return Err(Error::NotIdentifiable { block, index });
    }
    svd.solve(&diff, 0.0).map_err(|_| Error::NotPositiveDefinite { quantity: "correction probe matrix" })
}

/// Probing steps for [`estimate_error`]: one prior sigma for every state (the corrections of additive
/// blocks are exact at any step, and a step much smaller than the ECEF coordinates' rounding, 1e-9 m,
/// would not be), a thousandth of a sigma for the attitude (its correction composes rotations, so the
/// central difference has an `h^2` truncation error).
pub fn probe_steps(layout: &StateLayout) -> Vec<f64> {
    let mut out = Vec::with_capacity(layout.dim());
    for s in layout.slots() {
        let k = if s.block.id() == ins_kf::BlockId::Attitude { 1e-3 } else { 1.0 };
        out.extend(s.block.prior_sigma().iter().map(|v| v * k));
    }
    out
}

/// Block and index of state `j`.
pub(crate) fn locate(layout: &StateLayout, j: usize) -> (ins_kf::BlockId, usize) {
    for s in layout.slots() {
        if j >= s.offset && j < s.offset + s.block.dim() {
            return (s.block.id(), j - s.offset);
        }
    }
    (ins_kf::BlockId::Position, 0)
}
