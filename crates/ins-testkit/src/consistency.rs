//! The consistency harness: Monte Carlo runs of a filter layout and a user's measurement models over a
//! simulated trajectory, through the real mechanization and the closed loop, with NEES and NIS against
//! their chi-square intervals.

use std::fmt;
use std::sync::Arc;

use gnss_obs::MeasurementModel;
use ins_core::truth::{Trajectory, TurnTrajectory};
use ins_core::{Geodetic, GpsTime, ImuCompensation, ImuSample, Mechanizer, NavState};
use ins_kf::{
    AuxParams, Coupling, ErrorStateFilter, FilterConfig, Gate, StateLayout, UpdateReport, chi_square_quantile,
};
use ins_sim::{ImuErrorModel, ImuSpec};
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::{CheckPoint, Error, estimate_error};

/// Builds a model for a measured value `z` (as many rows as the model's innovation).
pub type MakeModel = dyn Fn(&DVector<f64>) -> Result<Box<dyn MeasurementModel>, gnss_obs::Error> + Send + Sync;

/// A simulated sensor: a model built from a measured value, the epochs it fires at.
///
/// The harness simulates the measured value with the model itself: `make(0)` evaluated at the *truth* gives
/// `dz = h(x) - 0`, so `z = h(x) + v` with `v ~ N(0, R)` drawn from the model's own `R`; then `make(z)` is
/// evaluated at the estimate and handed to the filter. No second copy of the measurement function.
pub struct Sensor {
    label: &'static str,
    rows: usize,
    every: usize,
    window_s: (f64, f64),
    make: Box<MakeModel>,
    truth: Option<Box<SimulateTruth>>,
}

/// Simulates a measured value from the truth (the point's navigation state, compensation, raw rates and
/// parameters are the true ones) with its own noise: an independent physics model to judge the
/// measurement model's `h` and `R` against.
pub type SimulateTruth = dyn Fn(&CheckPoint, &mut ChaCha8Rng) -> DVector<f64> + Send + Sync;

impl fmt::Debug for Sensor {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Sensor")
            .field("label", &self.label)
            .field("rows", &self.rows)
            .field("every", &self.every)
            .field("window_s", &self.window_s)
            .field("simulated_by_truth", &self.truth.is_some())
            .finish()
    }
}

impl Sensor {
    /// A sensor of `rows` rows firing at every epoch.
    pub fn new(
        label: &'static str,
        rows: usize,
        make: impl Fn(&DVector<f64>) -> Result<Box<dyn MeasurementModel>, gnss_obs::Error> + Send + Sync + 'static,
    ) -> Self {
        Self { label, rows, every: 1, window_s: (f64::NEG_INFINITY, f64::INFINITY), make: Box::new(make), truth: None }
    }

    /// Simulate the measured values with this function of the truth instead of the model's own `h` and `R`
    /// (then a wrong `h` or `R`, not only a wrong `H`, makes the filter inconsistent).
    pub fn simulated_by(
        mut self,
        simulate: impl Fn(&CheckPoint, &mut ChaCha8Rng) -> DVector<f64> + Send + Sync + 'static,
    ) -> Self {
        self.truth = Some(Box::new(simulate));
        self
    }

    /// Fire at every `n`-th epoch only.
    pub fn every(mut self, n: usize) -> Self {
        self.every = n.max(1);
        self
    }

    /// Fire only at epochs with `start_s <= t <= end_s` (seconds since the scenario's start): an outage
    /// before or after.
    pub fn during(mut self, start_s: f64, end_s: f64) -> Self {
        self.window_s = (start_s, end_s);
        self
    }

    /// The label given.
    pub fn label(&self) -> &'static str {
        self.label
    }
}

/// A simulated trajectory with its IMU and the true parameters.
#[derive(Clone)]
pub struct Scenario {
    /// The truth, in seconds since the start.
    pub trajectory: Arc<dyn Trajectory + Send + Sync>,
    /// GPS time of trajectory time 0.
    pub start: GpsTime,
    /// Length, s.
    pub duration_s: f64,
    /// IMU rate, Hz.
    pub imu_rate_hz: f64,
    /// Simpson sub-steps per IMU sample for the exact increments.
    pub sub_steps: usize,
    /// The IMU's errors (ins-sim's model: `measured = (I + M) true + bias dt + noise`).
    pub imu: ImuSpec,
    /// The true parameters (lever arm, odometer scale, user blocks' values) at the start.
    pub truth_aux: AuxParams,
}

impl fmt::Debug for Scenario {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Scenario")
            .field("start", &self.start)
            .field("duration_s", &self.duration_s)
            .field("imu_rate_hz", &self.imu_rate_hz)
            .field("imu", &self.imu.name)
            .finish()
    }
}

impl Scenario {
    /// A car turning at 0.1 rad/s while accelerating at 0.3 m/s^2 from 5 m/s (Calgary, 1100 m), 100 Hz,
    /// with the given IMU and duration.
    pub fn turning_car(imu: ImuSpec, duration_s: f64) -> Self {
        let traj = TurnTrajectory {
            origin: Geodetic::from_degrees(51.08, -114.13, 1100.0),
            speed0_mps: 5.0,
            accel_mps2: 0.3,
            heading0_rad: 0.5,
            turn_rate_radps: 0.1,
        };
        Self {
            trajectory: Arc::new(traj),
            start: GpsTime::from_nanos(2000 * ins_core::NS_PER_WEEK + 3_000_000_000_000),
            duration_s,
            imu_rate_hz: 100.0,
            sub_steps: 4,
            imu,
            truth_aux: AuxParams::default(),
        }
    }

    /// The route of one of ins-sim's drives (the paper's medium or low dynamics, say), its IMU and its
    /// lever arm, cut to `duration_s` from `from_s` into the route (after the stationary start, for motion).
    pub fn from_drive(config: &ins_sim::DriveConfig, seed: u64, from_s: f64, duration_s: f64) -> Result<Self, Error> {
        let route = config.route.generate(seed)?;
        let truth_aux = AuxParams { lever_arm_b_m: config.lever_arm_b_m, ..AuxParams::default() };
        Ok(Self {
            trajectory: Arc::new(Shifted { inner: route, from_s }),
            start: config.start,
            duration_s,
            imu_rate_hz: config.imu_rate_hz,
            sub_steps: config.increments_sub_steps,
            imu: config.imu,
            truth_aux,
        })
    }
}

/// A trajectory started later.
struct Shifted<T> {
    inner: T,
    from_s: f64,
}

impl<T: Trajectory> Trajectory for Shifted<T> {
    fn at(&self, t_s: f64) -> ins_core::truth::TruthPoint {
        self.inner.at(t_s + self.from_s)
    }
}

/// An IMU with only white noise: the angle and velocity random walks a layout's navigation blocks declare
/// (PSDs per body axis x, y, z in rad^2/s and m^2/s^3, as [`ins_kf::LayoutConfig`] has them), so the truth
/// follows the filter's model.
pub fn white_noise_imu(arw_psd_rad2ps: nalgebra::Vector3<f64>, vrw_psd_m2ps3: nalgebra::Vector3<f64>) -> ImuSpec {
    let mut s = ImuSpec::perfect();
    s.name = "white noise";
    s.gyro.arw_rad_per_rts = arw_psd_rad2ps.map(f64::sqrt);
    s.accel.vrw_mps_per_rts = vrw_psd_m2ps3.map(f64::sqrt);
    s
}

/// What one run recorded, epoch by epoch.
#[derive(Clone, Debug, PartialEq)]
pub struct RunTrace {
    /// Epoch times, s since the start.
    pub epochs_s: Vec<f64>,
    /// True error state after the epoch's updates and correction (estimate minus truth).
    pub error: Vec<DVector<f64>>,
    /// NEES of that error with the filter's covariance.
    pub nees: Vec<f64>,
    /// The filter's standard deviations just before the epoch's updates.
    pub sigma_before: Vec<DVector<f64>>,
    /// `(epoch index, sensor index, report)` of every update (sensors in the order they were added).
    pub updates: Vec<(usize, usize, UpdateReport)>,
}

/// An averaged normalised statistic (NEES or one sensor's NIS) against its chi-square interval.
#[derive(Clone, Debug, PartialEq)]
pub struct AverageTest {
    /// "NEES" or the sensor label.
    pub name: String,
    /// Epoch times, s.
    pub epochs_s: Vec<f64>,
    /// Average over the runs at each epoch.
    pub per_epoch: Vec<f64>,
    /// Degrees of freedom per run at each epoch.
    pub dof: Vec<usize>,
    /// Two-sided interval of the average at each epoch: `chi2_q(a/2, R n) / R`, `chi2_q(1 - a/2, R n) / R`.
    pub bounds: Vec<(f64, f64)>,
    /// Average of `per_epoch`.
    pub grand_mean: f64,
    /// Average of the bounds (the interval the grand mean is judged against: the epochs are correlated in
    /// time, so it is not tighter than one epoch's).
    pub grand_bounds: (f64, f64),
    /// Epochs inside their interval.
    pub inside: usize,
}

impl AverageTest {
    fn new(name: String, runs: usize, confidence: f64, rows: Vec<(f64, f64, usize)>) -> Result<Self, Error> {
        let lo_p = (1.0 - confidence) / 2.0;
        let r = runs as f64;
        let mut t = Self {
            name,
            epochs_s: Vec::new(),
            per_epoch: Vec::new(),
            dof: Vec::new(),
            bounds: Vec::new(),
            grand_mean: 0.0,
            grand_bounds: (0.0, 0.0),
            inside: 0,
        };
        for (time, sum, dof) in rows {
            let lo = chi_square_quantile(lo_p, runs * dof)? / r;
            let hi = chi_square_quantile(1.0 - lo_p, runs * dof)? / r;
            let avg = sum / r;
            t.inside += usize::from(avg >= lo && avg <= hi);
            t.epochs_s.push(time);
            t.per_epoch.push(avg);
            t.dof.push(dof);
            t.bounds.push((lo, hi));
        }
        let k = t.per_epoch.len().max(1) as f64;
        t.grand_mean = t.per_epoch.iter().sum::<f64>() / k;
        t.grand_bounds = (t.bounds.iter().map(|b| b.0).sum::<f64>() / k, t.bounds.iter().map(|b| b.1).sum::<f64>() / k);
        Ok(t)
    }

    /// Whether the grand mean lies inside its interval and at least `min_fraction` of the epochs inside
    /// theirs (with a 95 % interval, 95 % are expected; ask for somewhat fewer, the epochs are correlated).
    pub fn passed(&self, min_fraction: f64) -> bool {
        let (lo, hi) = self.grand_bounds;
        let n = self.per_epoch.len();
        n > 0 && self.grand_mean >= lo && self.grand_mean <= hi && self.inside as f64 >= min_fraction * n as f64
    }
}

impl fmt::Display for AverageTest {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: grand mean {:.2} in [{:.2}, {:.2}]? {}; {}/{} epochs inside",
            self.name,
            self.grand_mean,
            self.grand_bounds.0,
            self.grand_bounds.1,
            self.grand_mean >= self.grand_bounds.0 && self.grand_mean <= self.grand_bounds.1,
            self.inside,
            self.per_epoch.len()
        )
    }
}

/// The result of a Monte Carlo.
#[derive(Clone, Debug, PartialEq)]
pub struct ConsistencyReport {
    /// Number of runs.
    pub runs: usize,
    /// The confidence of the intervals.
    pub confidence: f64,
    /// NEES of the whole error state.
    pub nees: AverageTest,
    /// NIS of each sensor (in the order they were added).
    pub nis: Vec<AverageTest>,
    /// Every run's trace.
    pub traces: Vec<RunTrace>,
}

impl ConsistencyReport {
    /// Whether NEES and every NIS pass [`AverageTest::passed`].
    pub fn passed(&self, min_fraction: f64) -> bool {
        self.nees.passed(min_fraction) && self.nis.iter().all(|t| t.passed(min_fraction))
    }

    /// The NIS test of a sensor.
    pub fn nis(&self, label: &str) -> Option<&AverageTest> {
        self.nis.iter().find(|t| t.name == label)
    }
}

impl fmt::Display for ConsistencyReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{} runs, {:.0} % intervals", self.runs, self.confidence * 100.0)?;
        writeln!(f, "  {}", self.nees)?;
        for t in &self.nis {
            writeln!(f, "  NIS {t}")?;
        }
        Ok(())
    }
}

/// Monte Carlo consistency test of a layout and measurement models on a scenario.
///
/// Each run (seeded, reproducible):
/// 1. the truth starts at the trajectory, the true IMU compensation is ins-sim's drawn run constants (and
///    its Gauss-Markov biases as they evolve), the true parameters are [`Scenario::truth_aux`];
/// 2. the initial error `dx0 ~ N(0, P0)` is drawn from the filter's prior, and the estimate is the truth
///    moved by `dx0` through the blocks' corrections (correcting with `-dx0`);
/// 3. the INS mechanizes the corrupted IMU through the estimated compensation, the filter accumulates;
/// 4. at every epoch the sensors that fire are simulated from the truth ([`Sensor`]), updated (no gate),
///    then the closed loop corrects; the true error is read back through the corrections
///    ([`estimate_error`]) and its NEES taken with the filter's covariance.
///
/// The true value of each uncoupled parameter block (lever arm, odometer scale, user blocks) moves between
/// epochs so that its error follows the block's own model `x' = -x / tau + w` (exact discretisation): the
/// filter is tested against its own model. A random constant stays put. Sensor blocks (biases, scale) are
/// driven by the [`ImuSpec`]: give it the noise the layout models ([`white_noise_imu`]) for a test of
/// consistency rather than of the model's adequacy.
pub struct ConsistencyHarness {
    layout: StateLayout,
    filter: FilterConfig,
    scenario: Scenario,
    sensors: Vec<Sensor>,
    epoch_s: f64,
    confidence: f64,
    ideal: Vec<ImuSample>,
}

impl fmt::Debug for ConsistencyHarness {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ConsistencyHarness")
            .field("layout_dim", &self.layout.dim())
            .field("filter", &self.filter)
            .field("scenario", &self.scenario)
            .field("sensors", &self.sensors)
            .field("epoch_s", &self.epoch_s)
            .finish()
    }
}

impl ConsistencyHarness {
    /// A harness on this layout and scenario: default filter settings, 1 s epochs, 95 % intervals, no sensors
    /// yet. The scenario's ideal IMU increments are computed here once, for all runs.
    pub fn new(layout: StateLayout, scenario: Scenario) -> Result<Self, Error> {
        if !(scenario.duration_s.is_finite() && scenario.duration_s > 0.0) {
            return Err(Error::Setting { quantity: "scenario duration [s]", value: scenario.duration_s });
        }
        let n = (scenario.duration_s * scenario.imu_rate_hz).round() as usize;
        let ideal = ins_sim::imu::ideal_samples(
            scenario.trajectory.as_ref(),
            scenario.start,
            0.0,
            scenario.imu_rate_hz,
            n,
            scenario.sub_steps,
        )?;
        Ok(Self {
            layout,
            filter: FilterConfig::default(),
            scenario,
            sensors: Vec::new(),
            epoch_s: 1.0,
            confidence: 0.95,
            ideal,
        })
    }

    /// Use these filter settings.
    pub fn with_filter_config(mut self, config: FilterConfig) -> Self {
        self.filter = config;
        self
    }

    /// Add a sensor.
    pub fn with_sensor(mut self, sensor: Sensor) -> Self {
        self.sensors.push(sensor);
        self
    }

    /// Epoch interval, s (a whole number of IMU samples; default 1 s).
    pub fn with_epoch_s(mut self, epoch_s: f64) -> Result<Self, Error> {
        let k = epoch_s * self.scenario.imu_rate_hz;
        if !(k.is_finite() && k >= 1.0 && (k - k.round()).abs() < 1e-9) {
            return Err(Error::Setting { quantity: "epoch interval [s]", value: epoch_s });
        }
        self.epoch_s = epoch_s;
        Ok(self)
    }

    /// Confidence of the chi-square intervals (default 0.95).
    pub fn with_confidence(mut self, confidence: f64) -> Result<Self, Error> {
        if !(confidence > 0.0 && confidence < 1.0) {
            return Err(Error::Setting { quantity: "confidence", value: confidence });
        }
        self.confidence = confidence;
        Ok(self)
    }

    fn truth_point(&self, t_s: f64, time: GpsTime, comp: ImuCompensation, aux: &AuxParams) -> CheckPoint {
        let tp = self.scenario.trajectory.at(t_s);
        let nav = NavState { time, pos_e_m: tp.pos_e_m, vel_e_mps: tp.vel_e_mps, att_be: tp.att_be };
        let mut p = CheckPoint::new(nav, self.layout.clone());
        p.compensation = comp;
        p.aux = aux.clone();
        p
    }

    /// One run with this seed.
    pub fn run_one(&self, seed: u64) -> Result<RunTrace, Error> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut imu = ImuErrorModel::new(&self.scenario.imu, seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x5EED)?;
        let true_comp = |m: &ImuErrorModel| -> Result<ImuCompensation, Error> {
            let e = m.errors();
            let (bg, ba) = m.total_bias();
            Ok(ImuCompensation::new(bg, ba, e.gyro_matrix, e.accel_matrix)?)
        };
        let mut kf = ErrorStateFilter::new(self.layout.clone(), self.filter)?;
        let n = self.layout.dim();
        let steps = crate::point::probe_steps(&self.layout);
        // dx0 ~ N(0, P0).
        let l0 =
            kf.covariance().clone().cholesky().ok_or(Error::NotPositiveDefinite { quantity: "prior covariance" })?.l();
        let dx0 = &l0 * normal_vector(&mut rng, n);
        let mut truth_aux = self.scenario.truth_aux.clone();
        let truth0 = self.truth_point(0.0, self.scenario.start, true_comp(&imu)?, &truth_aux);
        let est0 = truth0.perturbed(dx0.as_slice())?;
        let mut ins = Mechanizer::new(est0.nav)?;
        let (mut comp, mut aux) = (est0.compensation, est0.aux);
        let per_epoch = (self.epoch_s * self.scenario.imu_rate_hz).round() as usize;
        let dt_imu = 1.0 / self.scenario.imu_rate_hz;
        let mut trace = RunTrace {
            epochs_s: Vec::new(),
            error: Vec::new(),
            nees: Vec::new(),
            sigma_before: Vec::new(),
            updates: Vec::new(),
        };
        let mut last_error = dx0;
        for (k, ideal) in self.ideal.iter().enumerate() {
            let raw = imu.corrupt(ideal);
            let s = comp.apply(&raw);
            kf.accumulate(ins.state(), &s)?;
            ins.step(&s)?;
            if (k + 1) % per_epoch != 0 {
                continue;
            }
            let epoch = trace.epochs_s.len();
            let t_s = (k + 1) as f64 * dt_imu;
            self.drive_parameters(&mut rng, &mut truth_aux, &last_error, &comp)?;
            let mut truth = self.truth_point(t_s, raw.t_end, true_comp(&imu)?, &truth_aux);
            truth.raw_omega_ib_b_radps = raw.dtheta_rad / raw.dt_s;
            truth.raw_f_ib_b_mps2 = raw.dv_mps / raw.dt_s;
            kf.propagate_covariance();
            trace.sigma_before.push(kf.covariance().diagonal().map(f64::sqrt));
            let mut est = CheckPoint {
                nav: *ins.state(),
                compensation: comp,
                raw_omega_ib_b_radps: truth.raw_omega_ib_b_radps,
                raw_f_ib_b_mps2: truth.raw_f_ib_b_mps2,
                aux: aux.clone(),
                layout: kf.layout().clone(),
            };
            let mut updated = false;
            for (si, sensor) in self.sensors.iter().enumerate() {
                let fires =
                    (epoch + 1).is_multiple_of(sensor.every) && t_s >= sensor.window_s.0 && t_s <= sensor.window_s.1;
                if !fires {
                    continue;
                }
                let z = match &sensor.truth {
                    Some(simulate) => simulate(&truth, &mut rng),
                    None => {
                        let m0 = (sensor.make)(&DVector::zeros(sensor.rows))?;
                        let at_truth = m0.measurement(&truth.context())?;
                        let lr = at_truth
                            .noise_cov
                            .clone()
                            .cholesky()
                            .ok_or(Error::NotPositiveDefinite { quantity: "measurement noise covariance" })?
                            .l();
                        at_truth.innovation + lr * normal_vector(&mut rng, sensor.rows)
                    }
                };
                if z.len() != sensor.rows {
                    return Err(Error::Contract {
                        model: sensor.label,
                        what: format!("{} rows simulated, the sensor says {}", z.len(), sensor.rows),
                    });
                }
                let model = (sensor.make)(&z)?;
                let m = model.measurement(&est.context())?;
                let report = kf.update(&m, Gate::None)?;
                trace.updates.push((epoch, si, report));
                updated = true;
            }
            if updated {
                let mut nav = *ins.state();
                kf.apply_correction(&mut nav, &mut comp, &mut aux)?;
                ins.correct(nav)?;
                est.nav = nav;
                est.compensation = comp;
                est.aux = aux.clone();
            }
            let e = estimate_error(&est, &truth, &steps)?;
            let p = kf.covariance();
            let chol = p.clone().cholesky().ok_or(Error::NotPositiveDefinite { quantity: "filter covariance" })?;
            trace.nees.push(e.dot(&chol.solve(&e)));
            trace.epochs_s.push(t_s);
            trace.error.push(e.clone());
            last_error = e;
        }
        Ok(trace)
    }

    /// Move the true uncoupled parameters so that their error follows the blocks' own models over one
    /// epoch: `e' = phi e + w`, `phi = exp(-T / tau)`, `var(w) = q tau / 2 (1 - phi^2)` (random walk:
    /// `phi = 1`, `var(w) = q T`). The change of the truth is `-(e' - e)`, applied through the block's
    /// correction on the truth (correcting by `e' - e`).
    fn drive_parameters(
        &self,
        rng: &mut ChaCha8Rng,
        truth_aux: &mut AuxParams,
        error: &DVector<f64>,
        comp: &ImuCompensation,
    ) -> Result<(), Error> {
        let t = self.epoch_s;
        for s in self.layout.slots() {
            let id = s.block.id();
            if s.block.coupling() != Coupling::None
                || matches!(
                    id,
                    ins_kf::BlockId::Position
                        | ins_kf::BlockId::Velocity
                        | ins_kf::BlockId::Attitude
                        | ins_kf::BlockId::PositionClone(_)
                )
            {
                continue;
            }
            let q = s.block.noise_psd();
            let tau = s.block.correlation_time_s();
            let mut de = vec![0.0; s.block.dim()];
            for (i, d) in de.iter_mut().enumerate() {
                let e = error[s.offset + i];
                let (phi, var) = match tau {
                    Some(tau) => {
                        let phi = (-t / tau).exp();
                        (phi, q[i] * tau / 2.0 * (1.0 - phi * phi))
                    }
                    None => (1.0, q[i] * t),
                };
                let w: f64 = rng.sample::<f64, _>(StandardNormal) * var.sqrt();
                *d = (phi - 1.0) * e + w;
            }
            if de.iter().all(|v| *v == 0.0) {
                continue;
            }
            // The error grows by de when the truth moves by -de: correct the truth by +de.
            let mut nav = NavState {
                time: self.scenario.start,
                pos_e_m: nalgebra::Vector3::zeros(),
                vel_e_mps: nalgebra::Vector3::zeros(),
                att_be: nalgebra::UnitQuaternion::identity(),
            };
            let mut c = *comp;
            let mut tt = ins_kf::CorrectionTarget { nav: &mut nav, imu: &mut c, aux: truth_aux };
            s.block.apply_correction(&de, &mut tt)?;
        }
        Ok(())
    }

    /// `runs` runs with seeds `first_seed..first_seed + runs`, and their statistics.
    pub fn run(&self, runs: usize, first_seed: u64) -> Result<ConsistencyReport, Error> {
        if runs == 0 {
            return Err(Error::Setting { quantity: "runs", value: 0.0 });
        }
        let traces: Vec<RunTrace> = (0..runs as u64).map(|i| self.run_one(first_seed + i)).collect::<Result<_, _>>()?;
        let n = self.layout.dim();
        let epochs = traces[0].epochs_s.len();
        let nees_rows =
            (0..epochs).map(|e| (traces[0].epochs_s[e], traces.iter().map(|t| t.nees[e]).sum::<f64>(), n)).collect();
        let nees = AverageTest::new("NEES".into(), runs, self.confidence, nees_rows)?;
        let mut nis = Vec::new();
        for (si, sensor) in self.sensors.iter().enumerate() {
            let mut rows = Vec::new();
            for e in 0..epochs {
                let mut sum = 0.0;
                let mut dof = 0;
                let mut count = 0;
                for t in &traces {
                    for (_, _, r) in t.updates.iter().filter(|(k, i, _)| *k == e && *i == si) {
                        sum += r.nis;
                        dof = r.innovation.len();
                        count += 1;
                    }
                }
                if count == runs {
                    rows.push((traces[0].epochs_s[e], sum, dof));
                }
            }
            nis.push(AverageTest::new(sensor.label.to_string(), runs, self.confidence, rows)?);
        }
        Ok(ConsistencyReport { runs, confidence: self.confidence, nees, nis, traces })
    }
}

/// `n` independent standard normal draws (for [`Sensor::simulated_by`] functions).
pub fn normal_vector(rng: &mut ChaCha8Rng, n: usize) -> DVector<f64> {
    DVector::from_fn(n, |_, _| rng.sample::<f64, _>(StandardNormal))
}
