//! Online self-calibration on a simulated drive: a closed-loop filter (ins-core's `Mechanizer`, ins-kf's
//! `ErrorStateFilter`, gnss-obs's models through `MeasurementModel`) that starts with wrong installation and
//! sensor parameters, and the truth to judge how far it recovered them.
//!
//! The simulation contains every parameter it estimates:
//! - the IMU is mounted askew to the vehicle ([`Installation::mounting_vb`]): the route gives the vehicle's
//!   motion, the IMU senses the rotated body's ([`Mounted`]); the non-holonomic constraints and the odometer
//!   hold in the vehicle frame;
//! - GNSS fixes are of the antenna at the lever arm, and each fix tagged `t` is the antenna at IMU time
//!   `t - dt` ([`Installation::time_offset_s`]);
//! - the odometer reads `(1 + s)` times the along-track speed of the wheel point, `tau` late: the mean speed
//!   over the interval whose middle is `t - tau` is output with middle time `t`
//!   ([`Installation::wheel_scale`], [`Installation::wheel_latency_s`]);
//! - the IMU's scale factors are [`SelfCalConfig::gyro_scale`] / [`SelfCalConfig::accel_scale`] on top of its
//!   other errors (biases, noise, bias instability of the [`crate::ImuSpec`]).
//!
//! The filter is a plain closed loop, not the navigator: it starts at the true navigation state (the
//! question here is the parameters, not alignment), applies at 1 Hz a GNSS position and a GNSS velocity,
//! at the odometer rate a wheel speed and an NHC (the IMU point is the vehicle's non-holonomic point in
//! [`crate::trajectory::LandVehicle`]), each followed by the closed-loop correction.
//!
//! ## Measured (`cargo test -p ins-sim --test selfcal -- --nocapture`)
//! Four 20-minute medium-dynamics drives with 8 % grades, 30 states (21 + time offset, lever arm, mounting,
//! odometer scale and latency), all parameters started wrong (0.1 s, 0.5 m per axis, 2 deg, 2 %, 0.3 s,
//! 1000 ppm), worst final error of the four / mean final sigma:
//!
//! | parameter | SiIMU01 | HG1700-class |
//! |---|---|---|
//! | time offset | 1.0 ms / 0.73 ms | 0.25 ms / 0.25 ms |
//! | lever arm x, y | 0.7, 0.2 cm / 0.44, 0.26 cm | 0.3, 0.2 cm / 0.20, 0.16 cm |
//! | lever arm z | 4.8 cm / 4.1 cm | 5.7 cm / 3.3 cm |
//! | mounting pitch, yaw | 0.004, 0.022 deg / 0.004, 0.027 deg | 0.001, 0.008 deg / 0.002, 0.005 deg |
//! | odometer scale | 0.005 % / 0.004 % | 0.006 % / 0.004 % |
//! | odometer latency | 1.2 ms / 0.78 ms | 0.57 ms / 0.40 ms |
//! | gyro z scale | 126 ppm / 47 ppm | 41 ppm / 22 ppm |
//! | accelerometer x, y scale | 1844, 1019 ppm / 583, 706 ppm | 195, 245 ppm / 98, 113 ppm |
//!
//! Not observable on a land vehicle, and the filter says so (sigma near the prior): the mounting roll (a
//! rotation about the direction of travel changes no constraint), the gyro x and y scale factors (no roll
//! or pitch rates to speak of) and the accelerometer z scale factor (gravity never changes on z). The
//! vertical lever arm needs pitch changes: its sigma is 10 cm on flat roads, 3 to 4 cm with 8 % grades and
//! about 2 cm with 15 % (measured, one seed).

use std::sync::Arc;

use gnss_obs::{FixPosition, GnssPosition, GnssVelocity, MeasurementModel, ModelContext, Nhc, WheelSpeed};
use ins_core::truth::{Trajectory, TruthPoint};
use ins_core::{GpsTime, ImuCompensation, ImuSample, Mechanizer, NavState};
use ins_kf::{AuxParams, BlockId, ErrorStateFilter, FilterConfig, Gate, StateBlock, StateLayout};
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};

use crate::Error;
use crate::gnss::{self, FixConfig, WheelConfig};
use crate::imu::{ImuErrorModel, ImuSpec};
use crate::trajectory::DriveSpec;

/// The installation parameters a recording does not come with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Installation {
    /// IMU-to-GNSS time offset, s: a GNSS time tag is the IMU time of the event plus this.
    pub time_offset_s: f64,
    /// IMU-to-antenna lever arm, body frame, m.
    pub lever_arm_b_m: Vector3<f64>,
    /// Vehicle-to-body rotation `C_v^b` (roll, pitch, yaw of the vehicle frame against the IMU body frame).
    pub mounting_vb: UnitQuaternion<f64>,
    /// IMU-to-wheel-contact-point lever arm, body frame, m.
    pub wheel_lever_arm_b_m: Vector3<f64>,
    /// Odometer scale-factor error (reads `1 + s` times the true speed).
    pub wheel_scale: f64,
    /// Odometer latency, s (the speed output at `t` is the vehicle's at `t - latency`).
    pub wheel_latency_s: f64,
}

impl Installation {
    /// The parameters as the filter's estimates.
    pub fn to_aux(&self) -> AuxParams {
        AuxParams {
            odometer_scale: self.wheel_scale,
            lever_arm_b_m: self.lever_arm_b_m,
            time_offset_s: self.time_offset_s,
            mounting_vb: self.mounting_vb,
            wheel_lever_arm_b_m: self.wheel_lever_arm_b_m,
            wheel_latency_s: self.wheel_latency_s,
            ..AuxParams::default()
        }
    }
}

/// A trajectory seen by an IMU mounted with a constant rotation `C_v^b` on the vehicle whose motion `inner`
/// describes: same point, attitude `C_b^e = C_v^e (C_v^b)^T`, body rate `w_eb^b = C_v^b w_ev^v`.
#[derive(Clone, Debug)]
pub struct Mounted<T> {
    /// The vehicle's trajectory (vehicle frame attitude).
    pub inner: T,
    /// `C_v^b`.
    pub mounting_vb: UnitQuaternion<f64>,
}

impl<T: Trajectory> Trajectory for Mounted<T> {
    fn at(&self, t_s: f64) -> TruthPoint {
        let p = self.inner.at(t_s);
        TruthPoint {
            att_be: p.att_be * self.mounting_vb.inverse(),
            omega_eb_b_radps: self.mounting_vb * p.omega_eb_b_radps,
            ..p
        }
    }
}

/// One self-calibration experiment.
#[derive(Clone, Debug)]
pub struct SelfCalConfig {
    /// The route (the vehicle's motion).
    pub route: DriveSpec,
    /// GPS time of trajectory time 0 (a whole second).
    pub start: GpsTime,
    /// The IMU's error specification (its scale-factor and misalignment entries are the spread of the
    /// drawn errors; [`SelfCalConfig::gyro_scale`] and [`SelfCalConfig::accel_scale`] override the
    /// diagonals).
    pub imu: ImuSpec,
    /// IMU sample rate, Hz.
    pub imu_rate_hz: f64,
    /// True gyro scale factors (diagonal of `M_g`), if fixed rather than drawn.
    pub gyro_scale: Option<Vector3<f64>>,
    /// True accelerometer scale factors (diagonal of `M_a`), if fixed rather than drawn.
    pub accel_scale: Option<Vector3<f64>>,
    /// GNSS fixes (rate, noise).
    pub fixes: FixConfig,
    /// The odometer (rate, ticks, noise; its scale and lever arm come from [`SelfCalConfig::truth`]).
    pub wheel: WheelConfig,
    /// NHC sigmas, lateral and vertical, m/s.
    pub nhc_sigma_mps: (f64, f64),
    /// The true installation.
    pub truth: Installation,
    /// The filter's initial estimates (and the fixed values of the parameters whose block is not in the
    /// layout: a lever arm is then the models' constructor value, taken from here too).
    pub initial: Installation,
    /// The filter's blocks (the first three position, velocity, attitude).
    pub blocks: Vec<Arc<dyn StateBlock>>,
    /// Filter settings.
    pub filter: FilterConfig,
    /// Length of the window, centred on each measurement epoch, over which the raw rate and specific force
    /// handed to the models are averaged, s (0: the sample that contains the epoch). The time-offset and
    /// latency columns are the acceleration, and a single 10 ms sample of a MEMS accelerometer is noisy
    /// enough to bias them towards zero (measured: -12 ms of a 60 ms offset with the SiIMU01 and no
    /// window); a replay can look ahead by half the window.
    pub context_window_s: f64,
}

/// How one parameter block ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// The block.
    pub block: BlockId,
    /// Initial error (estimate minus truth), per state, in the state's unit.
    pub initial_error: DVector<f64>,
    /// Final error (estimate minus truth), per state.
    pub final_error: DVector<f64>,
    /// Final filter sigma, per state.
    pub final_sigma: DVector<f64>,
    /// Final covariance of the block.
    pub covariance: DMatrix<f64>,
}

impl Outcome {
    /// Normalised estimation error squared of the whole block, `e^T P^-1 e` (`None` if `P` is not positive
    /// definite).
    pub fn nees(&self) -> Option<f64> {
        let c = self.covariance.clone().cholesky()?;
        Some(self.final_error.dot(&c.solve(&self.final_error)))
    }

    /// NEES of a subset of the block's states (`None` if an index is out of range or the covariance of the
    /// subset is not positive definite).
    pub fn nees_of(&self, states: &[usize]) -> Option<f64> {
        if states.iter().any(|&i| i >= self.final_error.len()) {
            return None;
        }
        let p = DMatrix::from_fn(states.len(), states.len(), |i, j| self.covariance[(states[i], states[j])]);
        let e = DVector::from_fn(states.len(), |i, _| self.final_error[states[i]]);
        let c = p.cholesky()?;
        Some(e.dot(&c.solve(&e)))
    }
}

/// The result of one run.
#[derive(Clone, Debug)]
pub struct SelfCalRun {
    /// Every parameter block of the layout (not position, velocity, attitude).
    pub outcomes: Vec<Outcome>,
    /// Final position error norm of the IMU, m.
    pub position_error_m: f64,
    /// Updates applied.
    pub updates: usize,
}

impl SelfCalRun {
    /// The outcome of one block.
    pub fn outcome(&self, id: BlockId) -> Option<&Outcome> {
        self.outcomes.iter().find(|o| o.block == id)
    }
}

fn filter_err(e: impl std::fmt::Display) -> Error {
    Error::Filter { reason: e.to_string() }
}

fn seed_of(seed: u64, part: u64) -> u64 {
    // SplitMix64 finaliser: independent streams per part of the simulation.
    let mut z = seed ^ part.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[derive(Clone, Copy, Debug)]
enum Event {
    Fix(usize),
    Wheel(usize),
}

/// The error (estimate minus truth) of every parameter block, in the block's error-state convention.
fn errors(
    layout: &StateLayout,
    aux: &AuxParams,
    comp: &ImuCompensation,
    truth: &Installation,
    imu_true: &crate::ImuErrors,
) -> Vec<(BlockId, DVector<f64>)> {
    let v = |x: Vector3<f64>| DVector::from_column_slice(x.as_slice());
    let s = |x: f64| DVector::from_element(1, x);
    let diag = |m: &nalgebra::Matrix3<f64>| m.diagonal();
    layout
        .slots()
        .iter()
        .filter_map(|slot| {
            let id = slot.block.id();
            let e = match id {
                BlockId::Position | BlockId::Velocity | BlockId::Attitude => return None,
                BlockId::TimeOffset => s(aux.time_offset_s - truth.time_offset_s),
                BlockId::LeverArm => v(aux.lever_arm_b_m - truth.lever_arm_b_m),
                // C_hat_b^v = exp([mu x]) C_b^v, so exp([mu x]) = (C_hat_v^b)^T C_v^b.
                BlockId::Mounting => v((aux.mounting_vb.inverse() * truth.mounting_vb).scaled_axis()),
                BlockId::WheelLeverArm => v(aux.wheel_lever_arm_b_m - truth.wheel_lever_arm_b_m),
                BlockId::OdometerScale => s(aux.odometer_scale - truth.wheel_scale),
                BlockId::WheelLatency => s(aux.wheel_latency_s - truth.wheel_latency_s),
                // The sensor states are the errors left in the compensated output (true minus compensated
                // sensor error); reported here as estimate minus truth of the compensation itself.
                BlockId::GyroBias => v(comp.gyro_bias_radps - imu_true.gyro_bias_radps),
                BlockId::AccelBias => v(comp.accel_bias_mps2 - imu_true.accel_bias_mps2),
                BlockId::GyroScale => v(diag(&comp.gyro_matrix) - diag(&imu_true.gyro_matrix)),
                BlockId::AccelScale => v(diag(&comp.accel_matrix) - diag(&imu_true.accel_matrix)),
                _ => return None,
            };
            Some((id, e))
        })
        .collect()
}

/// Simulate the drive and run the closed loop, deterministic for `seed`.
pub fn run(cfg: &SelfCalConfig, seed: u64) -> Result<SelfCalRun, Error> {
    crate::error::check("context window [s]", cfg.context_window_s, 0.0, 10.0)?;
    crate::error::check("true time offset [s]", cfg.truth.time_offset_s, -1.0, 1.0)?;
    crate::error::check("true wheel latency [s]", cfg.truth.wheel_latency_s, 0.0, 1.0)?;
    let route = cfg.route.generate(seed_of(seed, 1))?;
    let body = Mounted { inner: route.clone(), mounting_vb: cfg.truth.mounting_vb };
    let mut model = ImuErrorModel::new(&cfg.imu, seed_of(seed, 2))?;
    let mut imu_true = *model.errors();
    if let Some(sf) = cfg.gyro_scale {
        imu_true.gyro_matrix.set_diagonal(&sf);
    }
    if let Some(sf) = cfg.accel_scale {
        imu_true.accel_matrix.set_diagonal(&sf);
    }
    model = ImuErrorModel::with_errors(&cfg.imu, imu_true, seed_of(seed, 2))?;
    let n = (cfg.route.duration_s * cfg.imu_rate_hz).floor() as usize;
    let ideal = crate::imu::ideal_samples(&body, cfg.start, 0.0, cfg.imu_rate_hz, n, 4)?;
    let imu: Vec<ImuSample> = ideal.iter().map(|s| model.corrupt(s)).collect();
    drop(ideal);

    // GNSS: tagged on whole seconds, describing the antenna `dt` earlier in IMU time.
    let secs = (cfg.route.duration_s.floor() as i64 - 1).max(0);
    let tags: Vec<GpsTime> = (1..=secs).map(|k| cfg.start.add_nanos(k * 1_000_000_000)).collect();
    let valid: Vec<GpsTime> = tags.iter().map(|t| t.add_seconds(-cfg.truth.time_offset_s)).collect();
    let mut fixes =
        gnss::simulate_fixes(&body, cfg.start, &valid, &cfg.truth.lever_arm_b_m, &cfg.fixes, seed_of(seed, 3))?;
    for (f, t) in fixes.iter_mut().zip(&tags) {
        f.time = *t;
    }
    // Odometer: in the vehicle frame, its lever arm resolved there, output `tau` late.
    let wheel_cfg = WheelConfig {
        scale_factor: cfg.truth.wheel_scale,
        lever_arm_b_m: cfg.truth.mounting_vb.inverse() * cfg.truth.wheel_lever_arm_b_m,
        ..cfg.wheel
    };
    let late = cfg.start.add_seconds(cfg.truth.wheel_latency_s);
    let wheel_len = cfg.route.duration_s - 1.0 - cfg.truth.wheel_latency_s.max(0.0);
    let wheel = gnss::simulate_wheel(&route, late, wheel_len, &wheel_cfg, seed_of(seed, 4))?;

    let mut events: Vec<(GpsTime, Event)> = fixes.iter().enumerate().map(|(i, f)| (f.time, Event::Fix(i))).collect();
    events.extend(wheel.iter().enumerate().map(|(i, w)| (w.mid_time(), Event::Wheel(i))));
    events.sort_by_key(|e| e.0);

    let p0 = body.at(0.0);
    let start = NavState { time: cfg.start, pos_e_m: p0.pos_e_m, vel_e_mps: p0.vel_e_mps, att_be: p0.att_be };
    let mut ins = Mechanizer::new(start)?;
    let layout = StateLayout::new(cfg.blocks.clone()).map_err(filter_err)?;
    let mut kf = ErrorStateFilter::new(layout, cfg.filter).map_err(filter_err)?;
    let mut comp = ImuCompensation::default();
    let mut aux = cfg.initial.to_aux();
    let nhc =
        Nhc::new(cfg.nhc_sigma_mps.0, cfg.nhc_sigma_mps.1, Vector3::zeros(), Vector3::zeros()).map_err(filter_err)?;
    let mut updates = 0;
    let mut next = 0;

    let half = ((0.5 * cfg.context_window_s * cfg.imu_rate_hz).round() as usize).max(1);
    // The mean raw rate and specific force over the centred window [k + 1 - half, k + half] of samples
    // around the end of sample k.
    let window_mean = |k: usize| {
        let window = &imu[(k + 1).saturating_sub(half)..(k + half).min(imu.len())];
        let span_s: f64 = window.iter().map(|s| s.dt_s).sum();
        let w = window.iter().map(|s| s.dtheta_rad).sum::<Vector3<f64>>() / span_s;
        let f = window.iter().map(|s| s.dv_mps).sum::<Vector3<f64>>() / span_s;
        (w, f)
    };
    for (k, raw) in imu.iter().enumerate() {
        let mut piece = *raw;
        loop {
            let inside = events.get(next).is_some_and(|e| e.0 > piece.t_start() && e.0 < piece.t_end);
            let (now, rest) = if inside {
                let (a, b) = piece.split_at(events[next].0)?;
                (a, Some(b))
            } else {
                (piece, None)
            };
            let c = comp.apply(&now);
            kf.accumulate(ins.state(), &c).map_err(filter_err)?;
            ins.step(&c)?;
            let t = ins.state().time;
            let due = next < events.len() && events[next].0 <= t;
            let (raw_w, raw_f) = if due { window_mean(k) } else { (Vector3::zeros(), Vector3::zeros()) };
            while next < events.len() && events[next].0 <= t {
                let models: Vec<Box<dyn MeasurementModel>> = match events[next].1 {
                    Event::Fix(i) => {
                        let f = &fixes[i];
                        let l = cfg.initial.lever_arm_b_m;
                        vec![
                            Box::new(
                                GnssPosition::new(FixPosition::Ecef(f.pos_e_m), f.pos_sigma_ned_m, l)
                                    .map_err(filter_err)?,
                            ),
                            Box::new(
                                GnssVelocity::new(f.vel_e_mps, f.vel_sigma_ned_mps, l, Vector3::zeros())
                                    .map_err(filter_err)?,
                            ),
                        ]
                    }
                    Event::Wheel(i) => {
                        let w = &wheel[i];
                        let l = cfg.initial.wheel_lever_arm_b_m;
                        vec![
                            Box::new(
                                WheelSpeed::new(w.speed_mps, w.sigma_mps, l, Vector3::zeros()).map_err(filter_err)?,
                            ),
                            Box::new(nhc.clone()),
                        ]
                    }
                };
                next += 1;
                for m in &models {
                    let meas = {
                        let ctx = ModelContext {
                            nav: ins.state(),
                            compensation: &comp,
                            raw_omega_ib_b_radps: raw_w,
                            raw_f_ib_b_mps2: raw_f,
                            aux: &aux,
                            layout: kf.layout(),
                        };
                        m.measurement(&ctx).map_err(filter_err)?
                    };
                    kf.update(&meas, Gate::None).map_err(filter_err)?;
                    let mut nav = *ins.state();
                    kf.apply_correction(&mut nav, &mut comp, &mut aux).map_err(filter_err)?;
                    ins.correct(nav)?;
                    updates += 1;
                }
            }
            match rest {
                Some(b) => piece = b,
                None => break,
            }
        }
    }

    kf.propagate_covariance();
    // The biases the filter tracks are the turn-on biases plus the Gauss-Markov instability as it stands now.
    let initial_truth = imu_true;
    let (gyro_bias_now, accel_bias_now) = model.total_bias();
    imu_true.gyro_bias_radps = gyro_bias_now;
    imu_true.accel_bias_mps2 = accel_bias_now;
    let truth_now = body.at(ins.state().time.seconds_since(cfg.start));
    let initial = errors(kf.layout(), &cfg.initial.to_aux(), &ImuCompensation::default(), &cfg.truth, &initial_truth);
    let outcomes = errors(kf.layout(), &aux, &comp, &cfg.truth, &imu_true)
        .into_iter()
        .zip(initial)
        .map(|((id, e), (_, e0))| {
            let covariance = kf.block_covariance(id).map_err(filter_err)?;
            let final_sigma = covariance.diagonal().map(|v| v.max(0.0).sqrt());
            Ok(Outcome { block: id, initial_error: e0, final_error: e, final_sigma, covariance })
        })
        .collect::<Result<Vec<_>, Error>>()?;
    Ok(SelfCalRun { outcomes, position_error_m: (ins.state().pos_e_m - truth_now.pos_e_m).norm(), updates })
}
