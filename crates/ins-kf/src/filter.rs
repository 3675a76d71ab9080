//! The error-state filter: transition accumulation, covariance propagation, update, layout changes, closed
//! loop.

use std::sync::Arc;

use ins_core::{ImuCompensation, ImuSample, NavState, earth, skew};
use nalgebra::{Cholesky, DMatrix, DVector, Matrix3, SVector, Vector3};

use crate::blocks::{
    AuxParams, CloneBlock, CorrectionTarget, Coupling, NAV_STATES, NoiseFrame, SensorStructure, StateBlock, StateLayout,
};
use crate::chi2::chi_square_quantile;
use crate::{BlockId, Error, Measurement};

/// When [`ErrorStateFilter::accumulate`] propagates the covariance by itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PropagationInterval {
    /// After every IMU step (most accurate, most expensive).
    EveryStep,
    /// Once at least this many seconds have been accumulated.
    Seconds(f64),
    /// Only when asked ([`ErrorStateFilter::propagate_covariance`]) or before an update / layout change.
    Manual,
}

/// Filter settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterConfig {
    /// When the covariance is propagated (default: every 1 s; an update always propagates first).
    pub propagation: PropagationInterval,
    /// Length of the sub-steps, s, over which the IMU-rate dynamics are averaged before they are applied to
    /// the transition with a fourth-order Runge-Kutta step (default 0.5 s: a worst relative error of the
    /// transition of 2.9e-4 against 1.8e-4 at every step, measured, see the crate docs; 0 = every IMU step).
    pub dynamics_substep_s: f64,
}

impl Default for FilterConfig {
    fn default() -> Self {
        Self { propagation: PropagationInterval::Seconds(1.0), dynamics_substep_s: 0.5 }
    }
}

impl FilterConfig {
    fn validate(&self) -> Result<(), Error> {
        let s = self.dynamics_substep_s;
        if !s.is_finite() {
            return Err(Error::NonFinite { quantity: "dynamics sub-step [s]", value: s });
        }
        if s < 0.0 {
            return Err(Error::NonPositive { quantity: "dynamics sub-step [s]", value: s });
        }
        if let PropagationInterval::Seconds(t) = self.propagation {
            if !t.is_finite() {
                return Err(Error::NonFinite { quantity: "propagation interval [s]", value: t });
            }
            if t <= 0.0 {
                return Err(Error::NonPositive { quantity: "propagation interval [s]", value: t });
            }
        }
        Ok(())
    }
}

/// Chi-square innovation gate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Gate {
    /// Accept every measurement.
    None,
    /// Reject when the NIS exceeds the chi-square quantile of this probability (e.g. 0.999) with as many
    /// degrees of freedom as the measurement has rows.
    ChiSquare(f64),
    /// IGG-III robust weighting (Yang, Song and Xu 2002, "Robust estimator for correlated observations
    /// based on bifactor equivalent weights", J. Geodesy 76) on the normalised innovation per degree of
    /// freedom `t = sqrt(NIS / m)`: full weight for `t <= downweight_from`, the noise covariance inflated by
    /// `1 / w` with `w = (k0 / t) ((k1 - t) / (k1 - k0))^2` for `k0 < t <= k1`, rejected above
    /// `reject_from`. A measurement a little off is used with less weight instead of being thrown away, so
    /// an optimistic noise model does not starve the filter, while a gross fault is still refused.
    Robust {
        /// `k0`: normalised innovation (sigmas per degree of freedom) below which the weight is 1.
        downweight_from: f64,
        /// `k1`: normalised innovation above which the measurement is rejected (`k1 > k0 > 0`).
        reject_from: f64,
    },
}

impl Gate {
    /// The IGG-III weight of a normalised innovation `t` (sigmas per degree of freedom): 1 up to `k0`,
    /// decreasing to 0 at `k1`, `None` beyond (reject). For the other gates: 1.
    pub fn weight(&self, t: f64) -> Option<f64> {
        match *self {
            Gate::Robust { downweight_from: k0, reject_from: k1 } => {
                if t <= k0 {
                    Some(1.0)
                } else if t < k1 {
                    Some((k0 / t) * ((k1 - t) / (k1 - k0)).powi(2))
                } else {
                    None
                }
            }
            _ => Some(1.0),
        }
    }

    fn check(&self) -> Result<(), Error> {
        if let Gate::Robust { downweight_from: k0, reject_from: k1 } = *self {
            if !(k0.is_finite() && k0 > 0.0) {
                return Err(Error::NonPositive { quantity: "robust gate: downweight_from", value: k0 });
            }
            if !(k1.is_finite() && k1 > k0) {
                return Err(Error::NonPositive {
                    quantity: "robust gate: reject_from - downweight_from",
                    value: k1 - k0,
                });
            }
        }
        Ok(())
    }
}

/// What one update did.
#[derive(Clone, Debug, PartialEq)]
pub struct UpdateReport {
    /// The measurement's label.
    pub label: &'static str,
    /// Innovation used, `dz - H dx` (predicted minus measured, less what the filter already predicted).
    pub innovation: DVector<f64>,
    /// Innovation covariance `S = H P H^T + R`.
    #[doc(alias = "S")]
    pub innovation_cov: DMatrix<f64>,
    /// Normalised innovation squared, `r^T S^-1 r`.
    pub nis: f64,
    /// The gate's threshold (infinite without a gate).
    pub threshold: f64,
    /// Whether the gate rejected the measurement (then nothing changed).
    pub rejected: bool,
    /// The weight the measurement was applied with (1: full; below 1: its noise covariance was divided by
    /// it, [`Gate::Robust`]; 0 when rejected).
    pub weight: f64,
    /// The change of the error-state estimate, `K r` (zeros if rejected).
    pub dx: DVector<f64>,
}

/// One coupled sensor state of the transition's dynamic core.
#[derive(Clone, Debug)]
struct SensorState {
    /// Index in the full state.
    index: usize,
    coupling: Coupling,
    decay_per_s: f64,
    jac: Jac,
}

/// How one coupled state's body-frame Jacobian is formed at each step.
#[derive(Clone, Copy, Debug)]
enum Jac {
    /// `e_i`.
    Axis(usize),
    /// `e_i * input_k`.
    Element(usize, usize),
    /// Through the block's `sensor_jacobian`.
    General,
}

/// The transition of the dynamic core (9 navigation states + the coupled sensor states) accumulated since
/// the last covariance propagation, plus the running sums of the current sub-step.
#[derive(Clone, Debug)]
struct Accumulator {
    sensors: Vec<SensorState>,
    /// The full-state index of each core column (the nine navigation states, then the sensor states).
    core: Vec<usize>,
    /// Which (block slot, first core sensor column) pairs are coupled, to call `sensor_jacobian`.
    coupled_blocks: Vec<(Arc<dyn StateBlock>, usize)>,
    /// Columns of Phi's nine navigation rows over the core columns (9 nav + sensors).
    nav_rows: Vec<SVector<f64, 9>>,
    /// Diagonal of Phi over the sensor states.
    sensor_diag: Vec<f64>,
    elapsed_s: f64,
    // Current sub-step sums.
    sub_dt: f64,
    sub_fe: Vector3<f64>,
    sub_b: Vec<Vector3<f64>>,
    // First moments about the sub-step start (integral of x(t) t dt), for the linear trend within it.
    sub_fe_t: Vector3<f64>,
    sub_b_t: Vec<Vector3<f64>>,
    sub_pos: Vector3<f64>,
    scratch: Vec<Vector3<f64>>,
    /// The blocks with anisotropic body-axis noise ([`NoiseFrame::Body`], PSDs not all equal): their first
    /// state, their body PSDs `q`, and `integral of C_b^e diag(q) C_e^b dt` since the last propagation.
    body_noise: Vec<(usize, Vector3<f64>, Matrix3<f64>)>,
}

/// The blocks whose body-axis noise is anisotropic: `(first state, PSDs along body x, y, z)`. Equal PSDs
/// give `C q I C^T = q I` for every attitude, so those stay on the diagonal path (bit-identical numbers).
fn anisotropic_body_noise(layout: &StateLayout) -> Vec<(usize, Vector3<f64>)> {
    layout
        .slots()
        .iter()
        .filter(|s| s.block.noise_frame() == NoiseFrame::Body)
        .filter_map(|s| {
            let q = s.block.noise_psd();
            (q.len() == 3 && !(q[0] == q[1] && q[1] == q[2])).then(|| (s.offset, Vector3::new(q[0], q[1], q[2])))
        })
        .collect()
}

/// White noise of PSD `q` (per body axis x, y, z) resolved in ECEF: `C_b^e diag(q) C_e^b` (`c_be` = `C_b^e`),
/// the continuous process-noise block of the attitude (gyro angle random walk) or velocity (accelerometer
/// velocity random walk) error for a sensor triad with a different noise density per axis (Groves 2nd ed.
/// §14.2.6, eq. 14.82 with per-axis densities). Equal PSDs give `q I` whatever the attitude.
pub fn body_noise_ecef(c_be: &Matrix3<f64>, psd_b: &Vector3<f64>) -> Matrix3<f64> {
    c_be * Matrix3::from_diagonal(psd_b) * c_be.transpose()
}

impl Accumulator {
    fn new(layout: &StateLayout) -> Self {
        let mut sensors = Vec::new();
        let mut coupled_blocks = Vec::new();
        let mut maxd = 0;
        for s in layout.slots() {
            let c = s.block.coupling();
            if c == Coupling::None {
                continue;
            }
            let decay = s.block.correlation_time_s().map_or(0.0, |t| 1.0 / t);
            let d = s.block.dim();
            let structure = s.block.sensor_structure();
            let jacs: Vec<Jac> = match structure {
                SensorStructure::Bias if d == 3 => (0..3).map(Jac::Axis).collect(),
                SensorStructure::Elements(e) if e.len() == d && e.iter().all(|&(i, k)| i < 3 && k < 3) => {
                    e.iter().map(|&(i, k)| Jac::Element(i, k)).collect()
                }
                _ => {
                    coupled_blocks.push((s.block.clone(), sensors.len()));
                    maxd = maxd.max(d);
                    vec![Jac::General; d]
                }
            };
            for (k, jac) in jacs.into_iter().enumerate() {
                sensors.push(SensorState { index: s.offset + k, coupling: c, decay_per_s: decay, jac });
            }
        }
        let m = sensors.len();
        let core = (0..NAV_STATES).chain(sensors.iter().map(|s| s.index)).collect();
        let mut a = Self {
            sensors,
            core,
            coupled_blocks,
            nav_rows: vec![SVector::zeros(); NAV_STATES + m],
            sensor_diag: vec![1.0; m],
            elapsed_s: 0.0,
            sub_dt: 0.0,
            sub_fe: Vector3::zeros(),
            sub_b: vec![Vector3::zeros(); m],
            sub_fe_t: Vector3::zeros(),
            sub_b_t: vec![Vector3::zeros(); m],
            sub_pos: Vector3::zeros(),
            scratch: vec![Vector3::zeros(); maxd],
            body_noise: anisotropic_body_noise(layout).into_iter().map(|(o, q)| (o, q, Matrix3::zeros())).collect(),
        };
        a.restart();
        a
    }

    fn restart(&mut self) {
        for (k, c) in self.nav_rows.iter_mut().enumerate() {
            *c = SVector::zeros();
            if k < NAV_STATES {
                c[k] = 1.0;
            }
        }
        self.sensor_diag.iter_mut().for_each(|d| *d = 1.0);
        self.body_noise.iter_mut().for_each(|b| b.2 = Matrix3::zeros());
        self.elapsed_s = 0.0;
    }

    fn add(&mut self, nav: &NavState, s: &ImuSample) {
        let dt = s.dt_s;
        // The attitude at the middle of the step, C_b^e (I + [dtheta x] / 2): the mechanization rotates the
        // delta-v with the start attitude plus the rotation term dtheta x dv / 2, and a gyro error enters the
        // attitude update through the same half-step rotation (0.5 % of the psi-to-velocity response in a
        // 0.25 rad/s turn at 100 Hz if left out, measured).
        let c_start = nav.att_be.to_rotation_matrix().into_inner();
        let c = c_start * (Matrix3::identity() + skew(&(0.5 * s.dtheta_rad)));
        if self.sub_dt == 0.0 {
            self.sub_pos = nav.pos_e_m;
        }
        let t_mid = self.sub_dt + 0.5 * dt;
        self.sub_dt += dt;
        // f^e dt = C_b^e dv (the increment is already the integral of f over the step).
        let fe = c * s.dv_mps;
        self.sub_fe += fe;
        self.sub_fe_t += fe * t_mid;
        // Anisotropic sensor noise turns with the vehicle: integrate C diag(q) C^T over the step, with the
        // step's start attitude (orthonormal, so equal densities give exactly q I dt; the mid-step matrix
        // above is orthonormal only to |dtheta|^2 / 4, which shows as 2e-9 relative at 0.01 rad/s).
        for (_, q, m) in &mut self.body_noise {
            *m += body_noise_ecef(&c_start, &(*q * dt));
        }
        // Built-in shapes: C e_i dt (bias), C e_i (input_k dt) (matrix element), with input dt = dtheta or dv.
        for (j, st) in self.sensors.iter().enumerate() {
            let input = if st.coupling == Coupling::Gyro { &s.dtheta_rad } else { &s.dv_mps };
            let b = match st.jac {
                Jac::Axis(i) => c.column(i) * dt,
                Jac::Element(i, k) => c.column(i) * input[k],
                Jac::General => continue,
            };
            self.sub_b[j] += b;
            self.sub_b_t[j] += b * t_mid;
        }
        if !self.coupled_blocks.is_empty() {
            let w = s.dtheta_rad / dt;
            let f = s.dv_mps / dt;
            for (blk, first) in &self.coupled_blocks {
                let d = blk.dim();
                let input = if blk.coupling() == Coupling::Gyro { &w } else { &f };
                blk.sensor_jacobian(input, &mut self.scratch[..d]);
                for k in 0..d {
                    let b = c * (self.scratch[k] * dt);
                    self.sub_b[first + k] += b;
                    self.sub_b_t[first + k] += b * t_mid;
                }
            }
        }
    }

    /// Apply the averaged dynamics of the current sub-step to the accumulated transition with the classical
    /// Runge-Kutta step (for this linear system, the Taylor series of `exp(F h)` to fourth order: the gyro
    /// error reaches position through three integrations, so a second-order step would lose the
    /// `F^3 h^3 / 6` term, 1 % of that response at h = 0.1 s, measured). F per Groves 2nd ed.
    /// §14.2.4 in our sign convention:
    /// `dpsi' = -Omega_ie psi + C_b^e dw`, `dv' = -[f^e x] psi - 2 Omega_ie dv + G dr + C_b^e df`, `dr' = dv`.
    fn flush_substep(&mut self) {
        let h = self.sub_dt;
        if h <= 0.0 {
            return;
        }
        // Mean and linear trend over the sub-step (least squares: integral of x (t - h/2) dt = x' h^3 / 12),
        // evaluated at its start, middle and end for the Runge-Kutta stages.
        let trend = |sum: &Vector3<f64>, moment: &Vector3<f64>| {
            let mean = sum / h;
            let half = (moment - sum * (0.5 * h)) * (6.0 / (h * h));
            [mean - half, mean, mean + half]
        };
        let fe = trend(&self.sub_fe, &self.sub_fe_t);
        let g = gravity_gradient(&self.sub_pos);
        let w = earth::OMEGA_IE_RADPS;
        let om = |v: &Vector3<f64>| Vector3::new(-w * v.y, w * v.x, 0.0);
        let deriv = |x: &SVector<f64, 9>, fe: &Vector3<f64>, forcing: (Coupling, Vector3<f64>)| -> SVector<f64, 9> {
            let dr = x.fixed_rows::<3>(0).into_owned();
            let dv = x.fixed_rows::<3>(3).into_owned();
            let psi = x.fixed_rows::<3>(6).into_owned();
            let mut ddv = psi.cross(fe) - 2.0 * om(&dv) + g * dr;
            let mut dpsi = -om(&psi);
            match forcing.0 {
                Coupling::Gyro => dpsi += forcing.1,
                Coupling::Accel => ddv += forcing.1,
                Coupling::None => {}
            }
            let mut out = SVector::<f64, 9>::zeros();
            out.fixed_rows_mut::<3>(0).copy_from(&dv);
            out.fixed_rows_mut::<3>(3).copy_from(&ddv);
            out.fixed_rows_mut::<3>(6).copy_from(&dpsi);
            out
        };
        let none = (Coupling::None, Vector3::zeros());
        for col in 0..self.nav_rows.len() {
            let x = self.nav_rows[col];
            // Forcing of a sensor column at the start, middle and end of the sub-step: b * s(t), with the
            // sensor's own exponential decay s(t) = s0 exp(-t / tau).
            let (f0, fm, f1) = if col < NAV_STATES {
                (none, none, none)
            } else {
                let j = col - NAV_STATES;
                let st = &self.sensors[j];
                let b = trend(&self.sub_b[j], &self.sub_b_t[j]);
                let s0 = self.sensor_diag[j];
                let em = (-0.5 * h * st.decay_per_s).exp();
                ((st.coupling, b[0] * s0), (st.coupling, b[1] * (s0 * em)), (st.coupling, b[2] * (s0 * em * em)))
            };
            let k1 = deriv(&x, &fe[0], f0);
            let k2 = deriv(&(x + k1 * (0.5 * h)), &fe[1], fm);
            let k3 = deriv(&(x + k2 * (0.5 * h)), &fe[1], fm);
            let k4 = deriv(&(x + k3 * h), &fe[2], f1);
            self.nav_rows[col] = x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        }
        for (d, st) in self.sensor_diag.iter_mut().zip(&self.sensors) {
            *d *= (-h * st.decay_per_s).exp();
        }
        self.elapsed_s += h;
        self.sub_dt = 0.0;
        self.sub_fe = Vector3::zeros();
        self.sub_fe_t = Vector3::zeros();
        self.sub_b.iter_mut().for_each(|b| *b = Vector3::zeros());
        self.sub_b_t.iter_mut().for_each(|b| *b = Vector3::zeros());
    }
}

/// Gravity gradient `G = d g / d r` in ECEF, by central differences (+-10 m) of ins-core's
/// [`earth::gravity_ecef`] (J2 plus centrifugal), so the error model matches the mechanization exactly.
/// (The point-mass form `-GM/r^3 (I - 3 u u^T)` misses the J2 part, a few 1e-3 relative.) Truncation error
/// ~(10 m / 6400 km)^2 relative, rounding ~1e-9 relative.
pub fn gravity_gradient(r_e_m: &Vector3<f64>) -> Matrix3<f64> {
    const H_M: f64 = 10.0;
    let mut g = Matrix3::zeros();
    for j in 0..3 {
        let mut e = Vector3::zeros();
        e[j] = H_M;
        let d = earth::gravity_ecef(&(r_e_m + e)) - earth::gravity_ecef(&(r_e_m - e));
        g.set_column(j, &(d / (2.0 * H_M)));
    }
    g
}

/// The error-state Kalman filter.
#[derive(Clone, Debug)]
pub struct ErrorStateFilter {
    layout: StateLayout,
    config: FilterConfig,
    p: DMatrix<f64>,
    dx: DVector<f64>,
    acc: Accumulator,
    /// Continuous process-noise PSD per state (diagonal of `Q_c`), cached from the layout.
    qc: Vec<f64>,
    /// `(index, 1 / tau)` of the decoupled Gauss-Markov states, cached from the layout.
    decoupled_decay: Vec<(usize, f64)>,
    /// `(p, dof, threshold)` of the chi-square gates used so far (the quantile costs microseconds).
    gates: Vec<(f64, usize, f64)>,
    // Work buffers for the propagation.
    phi: DMatrix<f64>,
    tmp: DMatrix<f64>,
    /// The diagonal of `phi`.
    diag: Vec<f64>,
}

fn check_finite_slice(what: &'static str, v: &[f64]) -> Result<(), Error> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(&x) => Err(Error::NonFinite { quantity: what, value: x }),
        None => Ok(()),
    }
}

impl ErrorStateFilter {
    /// A filter on this layout, with the blocks' priors as a diagonal covariance and a zero error estimate.
    pub fn new(layout: StateLayout, config: FilterConfig) -> Result<Self, Error> {
        config.validate()?;
        let n = layout.dim();
        let mut p = DMatrix::zeros(n, n);
        for s in layout.slots() {
            for (k, sig) in s.block.prior_sigma().into_iter().enumerate() {
                p[(s.offset + k, s.offset + k)] = sig * sig;
            }
        }
        let acc = Accumulator::new(&layout);
        Ok(Self {
            qc: noise_psds(&layout),
            decoupled_decay: decoupled_decay(&layout),
            gates: Vec::new(),
            layout,
            config,
            p,
            dx: DVector::zeros(n),
            acc,
            phi: DMatrix::zeros(n, n),
            tmp: DMatrix::zeros(n, n),
            diag: vec![0.0; n],
        })
    }

    /// The layout.
    pub fn layout(&self) -> &StateLayout {
        &self.layout
    }

    /// The settings.
    pub fn config(&self) -> &FilterConfig {
        &self.config
    }

    /// The error covariance (as of the last propagation; see [`ErrorStateFilter::pending_s`]).
    #[doc(alias = "P")]
    pub fn covariance(&self) -> &DMatrix<f64> {
        &self.p
    }

    /// The error-state estimate (zero after every closed-loop reset).
    #[doc(alias = "dx")]
    pub fn error_state(&self) -> &DVector<f64> {
        &self.dx
    }

    /// Number of states.
    pub fn dim(&self) -> usize {
        self.layout.dim()
    }

    /// The covariance block of one layout block.
    pub fn block_covariance(&self, id: BlockId) -> Result<DMatrix<f64>, Error> {
        let (o, d) = self.layout.range(id).ok_or(Error::UnknownBlock { block: id })?;
        Ok(self.p.view((o, o), (d, d)).into_owned())
    }

    /// The standard deviations of one block's states.
    pub fn block_sigma(&self, id: BlockId) -> Result<Vec<f64>, Error> {
        let (o, d) = self.layout.range(id).ok_or(Error::UnknownBlock { block: id })?;
        Ok((o..o + d).map(|i| self.p[(i, i)].max(0.0).sqrt()).collect())
    }

    /// Seconds of dynamics accumulated but not yet applied to the covariance.
    pub fn pending_s(&self) -> f64 {
        self.acc.elapsed_s + self.acc.sub_dt
    }

    /// Replace the covariance (e.g. after an alignment), which must be `dim x dim`, finite and symmetric;
    /// it is symmetrised exactly. Positive semi-definiteness is the caller's responsibility.
    pub fn set_covariance(&mut self, p: DMatrix<f64>) -> Result<(), Error> {
        let n = self.dim();
        if p.nrows() != n || p.ncols() != n {
            return Err(Error::Dimension { quantity: "covariance size", expected: n, found: p.nrows() });
        }
        check_finite_slice("covariance", p.as_slice())?;
        self.p = (&p + p.transpose()) * 0.5;
        Ok(())
    }

    /// Accumulate one IMU step into the transition: `nav` is the navigation state at the *start* of the step
    /// and `sample` the *compensated* increments over it (what the mechanizer integrates). Cheap (about
    /// 60 ns CPU time a step at 18 states, sub-steps included); the covariance is propagated per
    /// [`FilterConfig::propagation`]. The sample and the state pass the same checks as in the mechanizer
    /// ([`ImuSample::validate`]: finite, a valid interval, rates and specific forces in range;
    /// [`NavState::validate`]: finite, in range, a unit quaternion), so a sample the mechanizer refuses is
    /// refused here too; on error nothing changes.
    pub fn accumulate(&mut self, nav: &NavState, sample: &ImuSample) -> Result<(), Error> {
        // Finite is not enough: dv = 1e300 m/s over dt = 5e-324 s is finite and turns the covariance NaN.
        sample.validate()?;
        nav.validate()?;
        self.acc.add(nav, sample);
        if self.acc.sub_dt >= self.config.dynamics_substep_s - 1e-9 {
            self.acc.flush_substep();
        }
        match self.config.propagation {
            PropagationInterval::EveryStep => self.propagate_covariance(),
            PropagationInterval::Seconds(t) if self.pending_s() >= t - 1e-9 => self.propagate_covariance(),
            _ => {}
        }
        Ok(())
    }

    /// The transition accumulated since the last covariance propagation, `Phi(now, last)` (`dim x dim`),
    /// without applying it (finishes the current sub-step). For tests and linear covariance analysis.
    #[doc(alias = "Phi")]
    pub fn transition(&mut self) -> DMatrix<f64> {
        self.acc.flush_substep();
        self.build_phi(self.acc.elapsed_s);
        self.phi.clone()
    }

    fn build_phi(&mut self, t: f64) {
        self.phi.fill(0.0);
        self.phi.fill_diagonal(1.0);
        // Decoupled Gauss-Markov states: exp(-T / tau) on the diagonal.
        for &(i, rate) in &self.decoupled_decay {
            self.phi[(i, i)] = (-t * rate).exp();
        }
        // The dynamic core.
        for (col, v) in self.acc.nav_rows.iter().enumerate() {
            let j = if col < NAV_STATES { col } else { self.acc.sensors[col - NAV_STATES].index };
            for r in 0..NAV_STATES {
                self.phi[(r, j)] = v[r];
            }
        }
        for (st, d) in self.acc.sensors.iter().zip(&self.acc.sensor_diag) {
            self.phi[(st.index, st.index)] = *d;
        }
    }

    /// Apply the accumulated transition to the covariance and the error estimate:
    /// `P <- Phi P Phi^T + Q_d`, `dx <- Phi dx`, with the discrete process noise by the trapezoidal rule
    /// `Q_d = (Phi Q_c Phi^T + Q_c) T / 2` (Groves 2nd ed. §3.2.4; exact in its `Q_c T` and `F Q_c T^2` terms,
    /// see the crate docs for what the interval costs).
    pub fn propagate_covariance(&mut self) {
        self.acc.flush_substep();
        let t = self.acc.elapsed_s;
        if t <= 0.0 {
            return;
        }
        self.build_phi(t);
        let n = self.dim();
        // P <- Phi P Phi^T, using Phi's structure: dense only in the nine navigation rows over the k core
        // columns (navigation + coupled sensor states), diagonal elsewhere. 2 * 9 k n multiply-adds instead
        // of 2 n^3 (18 states: 5.8k instead of 11.7k; 30 states with 18 in the core: 9.7k instead of 54k).
        // Plain loops over the column-major storage: at these sizes a general matrix product spends more
        // time packing its operands than multiplying (measured: a third of a whole run went there), and the
        // gathers of the core rows and columns need no copies.
        let core = &self.acc.core;
        let phic = &self.acc.nav_rows;
        for (i, d) in self.diag.iter_mut().enumerate() {
            *d = self.phi[(i, i)];
        }
        {
            // A = Phi P (in `tmp`): the navigation rows are Phi_c P_core, the others scaled rows of P.
            let p = self.p.as_slice();
            let a = self.tmp.as_mut_slice();
            for j in 0..n {
                let pj = &p[j * n..(j + 1) * n];
                let aj = &mut a[j * n..(j + 1) * n];
                let mut acc = SVector::<f64, NAV_STATES>::zeros();
                for (c, phi_c) in core.iter().zip(phic) {
                    acc += phi_c * pj[*c];
                }
                aj[..NAV_STATES].copy_from_slice(acc.as_slice());
                for i in NAV_STATES..n {
                    aj[i] = self.diag[i] * pj[i];
                }
            }
        }
        {
            // P' = A Phi^T: the navigation columns are A_core Phi_c^T, the others scaled columns of A.
            let a = self.tmp.as_slice();
            let p = self.p.as_mut_slice();
            for j in NAV_STATES..n {
                let d = self.diag[j];
                for (x, y) in p[j * n..(j + 1) * n].iter_mut().zip(&a[j * n..(j + 1) * n]) {
                    *x = d * y;
                }
            }
            p[..NAV_STATES * n].fill(0.0);
            for (c, phi_c) in core.iter().zip(phic) {
                let ac = &a[c * n..(c + 1) * n];
                for (j, f) in phi_c.iter().enumerate() {
                    if *f == 0.0 {
                        continue;
                    }
                    for (x, y) in p[j * n..(j + 1) * n].iter_mut().zip(ac) {
                        *x += y * f;
                    }
                }
            }
        }
        // + (Phi Q_c Phi^T + Q_c) T/2, Q_c diagonal: a rank-one term per noisy state, over the non-zero
        // entries of its column of Phi (at most the nine navigation rows and itself).
        // Column k of Phi is contiguous in the column-major storage, and so are the nine navigation rows of
        // each column of P: the rank-one term runs as slice loops (the same products, each element receiving
        // them in the same k order as an indexed double loop, so the same numbers, at a third of the
        // instructions).
        let p = self.p.as_mut_slice();
        let phi = self.phi.as_slice();
        for k in 0..n {
            let q = self.qc[k];
            if q == 0.0 {
                continue;
            }
            let w = 0.5 * t * q;
            let c = &phi[k * n..(k + 1) * n];
            let c_nav = &c[..NAV_STATES];
            let own = k >= NAV_STATES;
            for j in 0..NAV_STATES {
                let cj = c[j] * w;
                for (x, ci) in p[j * n..j * n + NAV_STATES].iter_mut().zip(c_nav) {
                    *x += ci * cj;
                }
                if own {
                    p[j * n + k] += c[k] * cj;
                }
            }
            if own {
                let cj = c[k] * w;
                for (x, ci) in p[k * n..k * n + NAV_STATES].iter_mut().zip(c_nav) {
                    *x += ci * cj;
                }
                p[k * n + k] += c[k] * cj;
            }
            p[k * n + k] += w;
        }
        // Body-axis noise of the velocity / attitude errors: with M = integral of C_b^e diag(q) C_e^b dt over
        // the interval (the time-varying Q_c T), the same trapezoid: (Phi_col M Phi_col^T + M) / 2, where
        // Phi_col is the block's three columns of Phi (non-zero in the navigation rows only). Equal to the
        // diagonal path above when the three PSDs are equal.
        for (o, _, m) in &self.acc.body_noise {
            let g = self.phi.view((0, *o), (NAV_STATES, 3));
            let gm = g * (0.5 * m);
            let add = &gm * g.transpose();
            let mut nav = self.p.view_mut((0, 0), (NAV_STATES, NAV_STATES));
            nav += add;
            let mut own = self.p.view_mut((*o, *o), (3, 3));
            own += 0.5 * m;
        }
        symmetrize(&mut self.p);
        // dx <- Phi dx, with the same structure.
        let mut nav_dx = SVector::<f64, NAV_STATES>::zeros();
        for (c, phi_c) in self.acc.core.iter().zip(&self.acc.nav_rows) {
            nav_dx += phi_c * self.dx[*c];
        }
        for i in NAV_STATES..n {
            self.dx[i] *= self.diag[i];
        }
        self.dx.rows_mut(0, NAV_STATES).copy_from(&nav_dx);
        self.acc.restart();
    }

    fn gate_threshold(&mut self, p: f64, dof: usize) -> Result<f64, Error> {
        if let Some(g) = self.gates.iter().find(|g| g.0 == p && g.1 == dof) {
            return Ok(g.2);
        }
        let x = chi_square_quantile(p, dof)?;
        if self.gates.len() < 64 {
            self.gates.push((p, dof, x));
        }
        Ok(x)
    }

    /// Build the full `H` and check the measurement. Returns `H`.
    fn jacobian(&self, m: &Measurement) -> Result<DMatrix<f64>, Error> {
        let rows = m.innovation.len();
        if rows == 0 {
            return Err(Error::Dimension { quantity: "measurement rows", expected: 1, found: 0 });
        }
        check_finite_slice("innovation", m.innovation.as_slice())?;
        if m.noise_cov.nrows() != rows || m.noise_cov.ncols() != rows {
            return Err(Error::Dimension {
                quantity: "measurement noise covariance size",
                expected: rows,
                found: m.noise_cov.nrows(),
            });
        }
        check_finite_slice("measurement noise covariance", m.noise_cov.as_slice())?;
        for i in 0..rows {
            let v = m.noise_cov[(i, i)];
            if v <= 0.0 {
                return Err(Error::NonPositive { quantity: "measurement noise variance", value: v });
            }
            for j in 0..i {
                let (a, b) = (m.noise_cov[(i, j)], m.noise_cov[(j, i)]);
                if (a - b).abs() > 1e-9 * (m.noise_cov[(i, i)] * m.noise_cov[(j, j)]).sqrt() {
                    return Err(Error::NotPositiveDefinite { quantity: "measurement noise covariance (asymmetric)" });
                }
            }
        }
        if Cholesky::new(m.noise_cov.clone()).is_none() {
            return Err(Error::NotPositiveDefinite { quantity: "measurement noise covariance" });
        }
        let mut h = DMatrix::zeros(rows, self.dim());
        for (id, blk) in &m.jacobian {
            let (o, d) = self.layout.range(*id).ok_or(Error::UnknownBlock { block: *id })?;
            if blk.nrows() != rows {
                return Err(Error::Dimension { quantity: "jacobian block rows", expected: rows, found: blk.nrows() });
            }
            if blk.ncols() != d {
                return Err(Error::Dimension { quantity: "jacobian block columns", expected: d, found: blk.ncols() });
            }
            check_finite_slice("jacobian", blk.as_slice())?;
            let mut v = h.view_mut((0, o), (rows, d));
            v += blk;
        }
        Ok(h)
    }

    /// Update with a measurement (all rows at once). The covariance is first propagated to now. Joseph form
    /// `P <- (I - K H) P (I - K H)^T + K R K^T` (evaluated through the low-rank factors, O(n^2 m)),
    /// symmetrised; `K = P H^T S^-1` through the Cholesky factor of `S`, never an explicit inverse.
    ///
    /// Errors (non-finite values, sizes, unknown blocks, `R` or `S` not positive definite, a bad gate
    /// probability) leave the filter untouched, except that the pending propagation has been applied.
    pub fn update(&mut self, m: &Measurement, gate: Gate) -> Result<UpdateReport, Error> {
        let h = self.jacobian(m)?;
        gate.check()?;
        let threshold = match gate {
            Gate::None | Gate::Robust { .. } => f64::INFINITY,
            Gate::ChiSquare(p) => self.gate_threshold(p, m.innovation.len())?,
        };
        self.propagate_covariance();
        self.update_dense(m.label, &m.innovation, &h, &m.noise_cov, threshold, gate)
    }

    /// Update row by row: the rows are first decorrelated with the Cholesky factor `L` of `R`
    /// (`dz' = L^-1 dz`, `H' = L^-1 H`, `R' = I`), then each row is a scalar update with its own gate
    /// (one degree of freedom) and its own report. Equivalent to [`ErrorStateFilter::update`] when nothing
    /// is rejected (to rounding); a rejected row leaves the others in. Checks as `update`; on an error in
    /// the measurement nothing changes.
    pub fn update_sequential(&mut self, m: &Measurement, gate: Gate) -> Result<Vec<UpdateReport>, Error> {
        let h = self.jacobian(m)?;
        gate.check()?;
        let threshold = match gate {
            Gate::None | Gate::Robust { .. } => f64::INFINITY,
            Gate::ChiSquare(p) => self.gate_threshold(p, 1)?,
        };
        let l = Cholesky::new(m.noise_cov.clone())
            .ok_or(Error::NotPositiveDefinite { quantity: "measurement noise covariance" })?
            .l();
        let dz = l
            .solve_lower_triangular(&m.innovation)
            .ok_or(Error::NotPositiveDefinite { quantity: "measurement noise covariance" })?;
        let hd = l
            .solve_lower_triangular(&h)
            .ok_or(Error::NotPositiveDefinite { quantity: "measurement noise covariance" })?;
        self.propagate_covariance();
        let one = DMatrix::identity(1, 1);
        let mut out = Vec::with_capacity(dz.len());
        for i in 0..dz.len() {
            let hi = hd.rows(i, 1).into_owned();
            let zi = DVector::from_element(1, dz[i]);
            out.push(self.update_dense(m.label, &zi, &hi, &one, threshold, gate)?);
        }
        Ok(out)
    }

    /// The update proper, on a checked measurement with the covariance already propagated.
    fn update_dense(
        &mut self,
        label: &'static str,
        innovation: &DVector<f64>,
        h: &DMatrix<f64>,
        noise_cov: &DMatrix<f64>,
        threshold: f64,
        gate: Gate,
    ) -> Result<UpdateReport, Error> {
        // Measurement Jacobians are block-sparse (a position fix touches 3 of 18 columns): every product
        // with H runs over its non-zero columns only. Plain loops over contiguous columns of the
        // column-major storage: at these sizes a general matrix product costs more in packing its operands
        // than in arithmetic (measured: the update and the propagation were a third of a whole run).
        let cols = nonzero_columns(h);
        let (m, n) = (h.nrows(), self.dim());
        // P H^T (n x m) = (H P)^T, P being exactly symmetric (every operation symmetrises it).
        let mut pht = DMatrix::<f64>::zeros(n, m);
        let mut hdx = DVector::<f64>::zeros(m);
        for &l in &cols {
            let pl = self.p.column(l);
            for a in 0..m {
                let hal = h[(a, l)];
                axpy(pht.column_mut(a).as_mut_slice(), hal, pl.as_slice());
                hdx[a] += hal * self.dx[l];
            }
        }
        let r = innovation - hdx;
        // S = H P H^T + R.
        let mut hph = DMatrix::<f64>::zeros(m, m);
        for b in 0..m {
            for a in 0..m {
                hph[(a, b)] = cols.iter().map(|&l| h[(a, l)] * pht[(l, b)]).sum();
            }
        }
        let mut s = &hph + noise_cov;
        symmetrize(&mut s);
        let mut chol =
            Cholesky::new(s.clone()).ok_or(Error::NotPositiveDefinite { quantity: "innovation covariance" })?;
        let nis = r.dot(&chol.solve(&r));
        if !nis.is_finite() {
            return Err(Error::NonFinite { quantity: "normalised innovation squared", value: nis });
        }
        let weight = gate.weight((nis / m as f64).sqrt());
        if nis > threshold || weight.is_none() {
            return Ok(UpdateReport {
                label,
                innovation: r,
                innovation_cov: s,
                nis,
                threshold,
                rejected: true,
                weight: 0.0,
                dx: DVector::zeros(n),
            });
        }
        let weight = weight.unwrap_or(1.0);
        // A down-weighted measurement: R / w in the gain and in the Joseph form (through S).
        if weight < 1.0 {
            s = &hph + noise_cov / weight;
            symmetrize(&mut s);
            chol = Cholesky::new(s.clone()).ok_or(Error::NotPositiveDefinite { quantity: "innovation covariance" })?;
        }
        // K^T = S^-1 H P.
        let k = if m <= SMALL_SOLVE_ROWS {
            gain_rows(chol.l_dirty(), &pht)
        } else {
            chol.solve(&pht.transpose()).transpose()
        };
        let ddx = &k * &r;
        // Joseph form, expanded: (I - K H) P (I - K H)^T + K R K^T = P - K H P - P H^T K^T + K S K^T with
        // S = H P H^T + R, which holds for any gain K (what makes Joseph's form robust to a gain off its
        // optimum); with W = K S - P H^T, P' = P - K (P H^T)^T + W K^T. It is symmetric term by term, so only
        // the lower triangle is formed and mirrored: m (n^2 + n m) multiply-adds instead of 3 n^2 m + 2 n m k
        // for Y = (I - K H) P, Y H^T and the two products with K^T.
        let mut w = -&pht;
        for b in 0..m {
            for a in 0..m {
                axpy(w.column_mut(b).as_mut_slice(), s[(a, b)], k.column(a).as_slice());
            }
        }
        let p = self.p.as_mut_slice();
        for j in 0..n {
            let pj = &mut p[j * n + j..(j + 1) * n];
            for a in 0..m {
                axpy(pj, -pht[(j, a)], &k.column(a).as_slice()[j..]);
                axpy(pj, k[(j, a)], &w.column(a).as_slice()[j..]);
            }
        }
        for j in 0..n {
            for i in j + 1..n {
                p[i * n + j] = p[j * n + i];
            }
        }
        self.dx += &ddx;
        Ok(UpdateReport { label, innovation: r, innovation_cov: s, nis, threshold, rejected: false, weight, dx: ddx })
    }

    /// Add blocks at the end of the layout with their priors (from [`StateBlock::prior_sigma`], uncorrelated
    /// with the rest) and zero error estimates. The covariance of the existing states is kept exactly. The
    /// pending propagation is applied first. On error nothing changes.
    pub fn expand(&mut self, blocks: Vec<Arc<dyn StateBlock>>) -> Result<(), Error> {
        let mut layout = self.layout.clone();
        for b in &blocks {
            if matches!(b.id(), BlockId::Position | BlockId::Velocity | BlockId::Attitude) {
                return Err(Error::NavigationBlock { block: b.id() });
            }
            layout.push(b.clone())?;
        }
        self.propagate_covariance();
        let n0 = self.dim();
        let n = layout.dim();
        let mut p = DMatrix::zeros(n, n);
        p.view_mut((0, 0), (n0, n0)).copy_from(&self.p);
        for s in &layout.slots()[self.layout.slots().len()..] {
            for (k, sig) in s.block.prior_sigma().into_iter().enumerate() {
                p[(s.offset + k, s.offset + k)] = sig * sig;
            }
        }
        self.install(layout, p, self.dx.clone().resize_vertically(n, 0.0));
        Ok(())
    }

    /// Add one block with an explicit prior covariance (`dim x dim`, finite, symmetric positive definite;
    /// e.g. correlated lever-arm axes from a survey) instead of its diagonal [`StateBlock::prior_sigma`],
    /// uncorrelated with the existing states. Otherwise as [`ErrorStateFilter::expand`].
    pub fn expand_with_prior(&mut self, block: Arc<dyn StateBlock>, prior_cov: DMatrix<f64>) -> Result<(), Error> {
        let d = block.dim();
        if prior_cov.nrows() != d || prior_cov.ncols() != d {
            return Err(Error::Dimension { quantity: "prior covariance size", expected: d, found: prior_cov.nrows() });
        }
        check_finite_slice("prior covariance", prior_cov.as_slice())?;
        if (&prior_cov - prior_cov.transpose()).abs().max() > 1e-12 * prior_cov.abs().max()
            || Cholesky::new(prior_cov.clone()).is_none()
        {
            return Err(Error::NotPositiveDefinite { quantity: "prior covariance" });
        }
        self.expand(vec![block.clone()])?;
        let (o, _) = self.layout.range(block.id()).ok_or(Error::UnknownBlock { block: block.id() })?;
        let sym = (&prior_cov + prior_cov.transpose()) * 0.5;
        self.p.view_mut((o, o), (d, d)).copy_from(&sym);
        Ok(())
    }

    fn install(&mut self, layout: StateLayout, p: DMatrix<f64>, dx: DVector<f64>) {
        let n = layout.dim();
        self.acc = Accumulator::new(&layout);
        self.qc = noise_psds(&layout);
        self.decoupled_decay = decoupled_decay(&layout);
        self.layout = layout;
        self.p = p;
        self.dx = dx;
        self.phi = DMatrix::zeros(n, n);
        self.tmp = DMatrix::zeros(n, n);
        self.diag = vec![0.0; n];
    }

    /// Remove blocks (not the navigation blocks); the covariance among the remaining states is kept
    /// exactly. The pending propagation is applied first. On error nothing changes.
    pub fn reduce(&mut self, ids: &[BlockId]) -> Result<(), Error> {
        for id in ids {
            if matches!(id, BlockId::Position | BlockId::Velocity | BlockId::Attitude) {
                return Err(Error::NavigationBlock { block: *id });
            }
            if !self.layout.contains(*id) {
                return Err(Error::UnknownBlock { block: *id });
            }
        }
        self.propagate_covariance();
        let keep: Vec<usize> = self
            .layout
            .slots()
            .iter()
            .filter(|s| !ids.contains(&s.block.id()))
            .flat_map(|s| s.offset..s.offset + s.block.dim())
            .collect();
        let p = DMatrix::from_fn(keep.len(), keep.len(), |i, j| self.p[(keep[i], keep[j])]);
        let dx = DVector::from_fn(keep.len(), |i, _| self.dx[keep[i]]);
        let mut layout = self.layout.clone();
        layout.remove(ids);
        self.install(layout, p, dx);
        Ok(())
    }

    /// Remove one block (e.g. a position clone once used).
    pub fn drop_block(&mut self, id: BlockId) -> Result<(), Error> {
        self.reduce(&[id])
    }

    /// Append a delayed-state clone of the position error, [`BlockId::PositionClone`]`(tag)`: its covariance
    /// and cross-covariances are copies of the position's, so it is fully correlated with the current
    /// position error and then stays constant while the position error evolves. The pending propagation is
    /// applied first (the clone is of *now*).
    pub fn clone_position(&mut self, tag: u32) -> Result<(), Error> {
        let id = BlockId::PositionClone(tag);
        if self.layout.contains(id) {
            return Err(Error::DuplicateBlock { block: id });
        }
        self.propagate_covariance();
        let mut layout = self.layout.clone();
        layout.push(Arc::new(CloneBlock { tag }))?;
        let n0 = self.dim();
        let n = n0 + 3;
        let src = |i: usize| if i >= n0 { i - n0 } else { i };
        let p = DMatrix::from_fn(n, n, |i, j| self.p[(src(i), src(j))]);
        let dx = DVector::from_fn(n, |i, _| self.dx[src(i)]);
        self.install(layout, p, dx);
        Ok(())
    }

    /// Closed loop: feed the error estimate back and reset it. The pending propagation is applied first (so
    /// the estimate refers to now); then every block subtracts its part of `dx` ([`StateBlock::apply_correction`]:
    /// `r -= dr`, `v -= dv`, `C <- exp(-[psi x]) C`, `b += db`, `M += dM`, parameters `-= d`), the IMU
    /// compensation is refreshed, `dx` is set to zero and the covariance transformed with the reset Jacobian:
    /// identity except `d psi_new / d psi = I - [psi_hat x] / 2` (the second-order term of composing the
    /// correction rotation with the remaining error). The other states are additive, so their reset Jacobian
    /// is exactly the identity. On error (a non-finite estimate, a correction ins-core refuses) nothing
    /// changes, except that a pending propagation has been applied.
    pub fn apply_correction(
        &mut self,
        nav: &mut NavState,
        imu: &mut ImuCompensation,
        aux: &mut AuxParams,
    ) -> Result<(), Error> {
        self.propagate_covariance();
        check_finite_slice("error estimate", self.dx.as_slice())?;
        let (mut n2, mut i2, mut a2) = (*nav, *imu, aux.clone());
        {
            let mut t = CorrectionTarget { nav: &mut n2, imu: &mut i2, aux: &mut a2 };
            self.layout.apply_correction(self.dx.as_slice(), &mut t)?;
        }
        i2.refresh()?;
        n2.att_be.renormalize();
        n2.validate()?;
        // Reset Jacobian on the attitude rows and columns (the navigation blocks lead: attitude is 6..9).
        let o = 6;
        let n = self.dim();
        let psi = Vector3::new(self.dx[o], self.dx[o + 1], self.dx[o + 2]);
        let j = Matrix3::identity() - 0.5 * skew(&psi);
        let rows = j * self.p.view((o, 0), (3, n));
        self.p.view_mut((o, 0), (3, n)).copy_from(&rows);
        let cols = self.p.view((0, o), (n, 3)) * j.transpose();
        self.p.view_mut((0, o), (n, 3)).copy_from(&cols);
        symmetrize(&mut self.p);
        self.dx.fill(0.0);
        *nav = n2;
        *imu = i2;
        *aux = a2;
        Ok(())
    }
}

/// The columns of `h` that have a non-zero entry.
fn nonzero_columns(h: &DMatrix<f64>) -> Vec<usize> {
    (0..h.ncols()).filter(|&j| h.column(j).iter().any(|v| *v != 0.0)).collect()
}

fn decoupled_decay(layout: &StateLayout) -> Vec<(usize, f64)> {
    let mut out = Vec::new();
    for s in layout.slots() {
        if s.block.coupling() == Coupling::None
            && let Some(tau) = s.block.correlation_time_s()
        {
            out.extend((0..s.block.dim()).map(|k| (s.offset + k, 1.0 / tau)));
        }
    }
    out
}

/// The diagonal of `Q_c`; the anisotropic body-noise blocks are left at zero (the accumulator integrates
/// their rotating full block).
fn noise_psds(layout: &StateLayout) -> Vec<f64> {
    let mut q = vec![0.0; layout.dim()];
    let body: Vec<usize> = anisotropic_body_noise(layout).into_iter().map(|(o, _)| o).collect();
    for s in layout.slots() {
        if body.contains(&s.offset) {
            continue;
        }
        for (k, v) in s.block.noise_psd().into_iter().enumerate() {
            q[s.offset + k] = v;
        }
    }
    q
}

/// Up to this many measurement rows the gain is solved by [`gain_rows`].
const SMALL_SOLVE_ROWS: usize = 8;

/// The gain `K = P H^T S^-1` (`n x m`) from `P H^T` and the lower Cholesky factor `L` of `S` (its lower
/// triangle; `m <=` [`SMALL_SOLVE_ROWS`]): row `j` of `K` solves `L L^T k = (P H^T)_j` by forward and back
/// substitution. The operations and their order are those of nalgebra's `Cholesky::solve` (an axpy per
/// forward column, a dot product from zero per back row, which is how nalgebra sums fewer than eight
/// terms), so the gain is the same to the bit; without its generic plumbing and the two transposed copies
/// (measured: the solve was a fifth of the update).
fn gain_rows(l: &DMatrix<f64>, pht: &DMatrix<f64>) -> DMatrix<f64> {
    let (n, m) = pht.shape();
    let ls = l.as_slice();
    let mut k = DMatrix::zeros(n, m);
    let mut b = [0.0f64; SMALL_SOLVE_ROWS];
    for j in 0..n {
        for a in 0..m {
            b[a] = pht[(j, a)];
        }
        for i in 0..m {
            let coeff = b[i] / ls[i * m + i];
            b[i] = coeff;
            for r in i + 1..m {
                b[r] += -coeff * ls[i * m + r];
            }
        }
        for i in (0..m).rev() {
            let mut dot = 0.0;
            for r in i + 1..m {
                dot += ls[i * m + r] * b[r];
            }
            b[i] = (b[i] - dot) / ls[i * m + i];
        }
        for a in 0..m {
            k[(j, a)] = b[a];
        }
    }
    k
}

/// `y += a x`.
fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += a * x;
    }
}

fn symmetrize(p: &mut DMatrix<f64>) {
    let n = p.nrows();
    let s = p.as_mut_slice();
    for j in 0..n {
        for i in j + 1..n {
            let v = 0.5 * (s[j * n + i] + s[i * n + j]);
            s[j * n + i] = v;
            s[i * n + j] = v;
        }
    }
}
