//! The error budget by simulation: each source alone injected into error-free increments of its manoeuvre,
//! mechanized free with `ins_core::Mechanizer`, the position error compared with the closed form.
//!
//! Manoeuvres (level vehicle, heading north at the start, 100 Hz):
//! - bias instability rows: at rest, a constant bias equal to the instability (as the paper assumes, the
//!   filter has left a residual of that size), gyro on the x axis, accelerometer on x;
//! - noise rows: at rest, only the random walk, Monte Carlo over `runs` seeds, RMS per horizontal axis;
//! - gyro scale factor (z gyro) and misalignment (x gyro sensing rotation about z): a 180-degree turn in place
//!   in the first half second, then (scale factor) `Acc` along the new track, or (misalignment) rest; the error is
//!   read `t` seconds after the turn's end;
//! - accelerometer scale factor (x): `Acc` for `T` seconds, then constant speed; the outage starts when the
//!   acceleration ends (the position error at that instant is taken as known, the velocity error is not), and
//!   the error is the growth over the following `t` seconds.
//!
//! Increments come from 8-point Gauss-Legendre quadrature of the sensed rate and specific force on each
//! smooth piece of the manoeuvre, so the steps in rate and acceleration (at whole sample boundaries) are
//! integrated exactly.

use ins_core::earth::{self, Geodetic};
use ins_core::truth::{Trajectory, TruthPoint};
use ins_core::{GpsTime, ImuSample, Mechanizer, NavState};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::budget::{BudgetSpec, BudgetTable, Source};
use crate::error::Error;
use crate::imu::{ImuErrorModel, ImuErrors, ImuSpec};

const DT_S: f64 = 0.01;
const DT_NS: i64 = 10_000_000;

/// A level vehicle: a turn in place at constant rate, then a constant along-track acceleration for a while,
/// then constant speed. Heading north at the start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Manoeuvre {
    /// Where.
    pub origin: Geodetic,
    /// Heading change of the turn, rad.
    pub turn_rad: f64,
    /// The turn lasts `[0, turn_s]` (0 for no turn).
    pub turn_s: f64,
    /// Acceleration starts at this time, s (after the turn).
    pub accel_start_s: f64,
    /// and lasts this long, s.
    pub accel_s: f64,
    /// Along-track acceleration, m/s^2.
    pub accel_mps2: f64,
}

impl Manoeuvre {
    /// At rest, heading north.
    pub fn at_rest() -> Self {
        Self {
            origin: Geodetic::from_degrees(51.08, -114.13, 1100.0),
            turn_rad: 0.0,
            turn_s: 0.0,
            accel_start_s: 0.0,
            accel_s: 0.0,
            accel_mps2: 0.0,
        }
    }

    fn breaks(&self) -> [f64; 3] {
        [self.turn_s, self.accel_start_s, self.accel_start_s + self.accel_s]
    }

    fn heading(&self, t: f64) -> (f64, f64) {
        if self.turn_s > 0.0 && t > 0.0 && t < self.turn_s {
            (self.turn_rad * t / self.turn_s, self.turn_rad / self.turn_s)
        } else if self.turn_s > 0.0 && t >= self.turn_s {
            (self.turn_rad, 0.0)
        } else {
            (0.0, 0.0)
        }
    }

    /// Along-track (distance, speed, acceleration) at `t`.
    fn along(&self, t: f64) -> (f64, f64, f64) {
        let a = self.accel_mps2;
        let tau = t - self.accel_start_s;
        if tau <= 0.0 || a == 0.0 {
            (0.0, 0.0, 0.0)
        } else if tau < self.accel_s {
            (0.5 * a * tau * tau, a * tau, a)
        } else {
            let v = a * self.accel_s;
            (0.5 * a * self.accel_s * self.accel_s + v * (tau - self.accel_s), v, 0.0)
        }
    }
}

impl Trajectory for Manoeuvre {
    fn at(&self, t_s: f64) -> TruthPoint {
        let (psi, rate) = self.heading(t_s);
        let (d, v, a) = self.along(t_s);
        let (s, c) = psi.sin_cos();
        let u = Vector3::new(c, s, 0.0);
        let c_ne = earth::c_ne(self.origin.lat_rad, self.origin.lon_rad);
        TruthPoint {
            pos_e_m: earth::geodetic_to_ecef(&self.origin) + c_ne * (u * d),
            vel_e_mps: c_ne * (u * v),
            acc_e_mps2: c_ne * (u * a),
            att_be: UnitQuaternion::from_matrix(&c_ne) * UnitQuaternion::from_euler_angles(0.0, 0.0, psi),
            omega_eb_b_radps: Vector3::new(0.0, 0.0, rate),
        }
    }
}

// 8-point Gauss-Legendre on [-1, 1] (Abramowitz & Stegun 25.4).
const GL_X: [f64; 4] =
    [0.183_434_642_495_649_8, 0.525_532_409_916_329, 0.796_666_477_413_626_7, 0.960_289_856_497_536_2];
const GL_W: [f64; 4] =
    [0.362_683_783_378_362, 0.313_706_645_877_887_3, 0.222_381_034_453_374_5, 0.101_228_536_290_376_3];

/// Error-free increments of the manoeuvre over `n` samples at 100 Hz from trajectory time 0, time-tagged
/// from `t0`.
pub fn manoeuvre_samples(m: &Manoeuvre, t0: GpsTime, n: usize) -> Result<Vec<ImuSample>, Error> {
    let breaks = m.breaks();
    (0..n)
        .map(|k| {
            let a = k as f64 * DT_S;
            let b = a + DT_S;
            let mut pts = vec![a];
            pts.extend(breaks.iter().copied().filter(|&x| x > a + 1e-12 && x < b - 1e-12));
            pts.push(b);
            let mut dth = Vector3::zeros();
            let mut dv = Vector3::zeros();
            for w in pts.windows(2) {
                let (mid, h) = (0.5 * (w[0] + w[1]), 0.5 * (w[1] - w[0]));
                for j in 0..4 {
                    for x in [mid - h * GL_X[j], mid + h * GL_X[j]] {
                        let (om, f) = m.at(x).sensed();
                        dth += om * (GL_W[j] * h);
                        dv += f * (GL_W[j] * h);
                    }
                }
            }
            Ok(ImuSample::new(t0.add_nanos((k as i64 + 1) * DT_NS), DT_S, dth, dv)?)
        })
        .collect()
}

fn t0() -> GpsTime {
    GpsTime::from_nanos(1285 * 604_800 * 1_000_000_000 + 200_000 * 1_000_000_000)
}

/// Mechanize `samples` (corrupted by `model`) from the truth at trajectory time 0 and return the NED position
/// error (held minus truth, at the origin's tangent) at each sample index in `at`.
fn run(
    m: &Manoeuvre,
    samples: &[ImuSample],
    model: &mut ImuErrorModel,
    at: &[usize],
) -> Result<Vec<Vector3<f64>>, Error> {
    let p0 = m.at(0.0);
    let mut ins =
        Mechanizer::new(NavState { time: t0(), pos_e_m: p0.pos_e_m, vel_e_mps: p0.vel_e_mps, att_be: p0.att_be })?;
    let c_en = earth::c_ne(m.origin.lat_rad, m.origin.lon_rad).transpose();
    let mut out = Vec::with_capacity(at.len());
    let last = at.iter().copied().max().unwrap_or(0);
    for (k, s) in samples.iter().enumerate().take(last) {
        ins.step(&model.corrupt(s))?;
        if at.contains(&(k + 1)) {
            let truth = m.at((k + 1) as f64 * DT_S);
            out.push(c_en * (ins.state().pos_e_m - truth.pos_e_m));
        }
    }
    Ok(out)
}

fn idx(t_s: f64) -> usize {
    (t_s / DT_S).round() as usize
}

/// The simulated position error of one source at each time, m (1-sigma per horizontal axis over `runs`
/// Monte Carlo runs for the noise rows; the horizontal error for the others). `None` for the accelerometer
/// misalignment row (the paper defines no manoeuvre for it).
pub fn simulate_source(
    spec: &BudgetSpec,
    source: Source,
    times_s: &[f64],
    runs: usize,
    seed: u64,
) -> Result<Option<Vec<f64>>, Error> {
    let perfect = ImuSpec::perfect();
    let tmax = times_s.iter().copied().fold(0.0, f64::max);
    let constant = |errors: ImuErrors| ImuErrorModel::with_errors(&perfect, errors, seed);
    let horizontal = |v: &[Vector3<f64>]| v.iter().map(|e| e.xy().norm()).collect::<Vec<f64>>();
    let turn_s = 0.5;
    Ok(Some(match source {
        Source::GyroBiasInstability | Source::AccelBiasInstability => {
            let m = Manoeuvre::at_rest();
            let samples = manoeuvre_samples(&m, t0(), idx(tmax))?;
            let mut e = ImuErrors::zero();
            if source == Source::GyroBiasInstability {
                e.gyro_bias_radps.x = spec.gyro_bias_instability_radps;
            } else {
                e.accel_bias_mps2.x = spec.accel_bias_instability_mps2;
            }
            let at: Vec<usize> = times_s.iter().map(|&t| idx(t)).collect();
            horizontal(&run(&m, &samples, &mut constant(e)?, &at)?)
        }
        Source::GyroNoise | Source::AccelNoise => {
            let m = Manoeuvre::at_rest();
            let samples = manoeuvre_samples(&m, t0(), idx(tmax))?;
            let mut noisy = perfect;
            if source == Source::GyroNoise {
                noisy.gyro.arw_rad_per_rts = Vector3::repeat(spec.gyro_arw_rad_per_rts);
            } else {
                noisy.accel.vrw_mps_per_rts = Vector3::repeat(spec.accel_vrw_mps_per_rts);
            }
            let at: Vec<usize> = times_s.iter().map(|&t| idx(t)).collect();
            let mut sq = vec![0.0; at.len()];
            for r in 0..runs.max(1) {
                let mut model = ImuErrorModel::new(&noisy, seed.wrapping_add(r as u64))?;
                let err = run(&m, &samples, &mut model, &at)?;
                for (s, e) in sq.iter_mut().zip(&err) {
                    *s += e.x * e.x + e.y * e.y;
                }
            }
            sq.iter().map(|s| (s / (2.0 * runs.max(1) as f64)).sqrt()).collect()
        }
        Source::GyroScaleFactor | Source::GyroMisalignment => {
            let mut m = Manoeuvre { turn_rad: spec.heading_change_rad, turn_s, ..Manoeuvre::at_rest() };
            let mut e = ImuErrors::zero();
            if source == Source::GyroScaleFactor {
                m.accel_start_s = turn_s;
                m.accel_s = tmax + 1.0;
                m.accel_mps2 = spec.turn_accel_mps2;
                e.gyro_matrix[(2, 2)] = spec.gyro_scale_factor;
            } else {
                e.gyro_matrix[(0, 2)] = spec.gyro_misalignment_rad;
            }
            let samples = manoeuvre_samples(&m, t0(), idx(tmax + turn_s))?;
            let at: Vec<usize> = times_s.iter().map(|&t| idx(t + turn_s)).collect();
            horizontal(&run(&m, &samples, &mut constant(e)?, &at)?)
        }
        Source::AccelScaleFactor => {
            let big_t = spec.accel_duration_s;
            let m =
                Manoeuvre { accel_start_s: 0.0, accel_s: big_t, accel_mps2: spec.accel_mps2, ..Manoeuvre::at_rest() };
            let samples = manoeuvre_samples(&m, t0(), idx(tmax + big_t))?;
            let mut e = ImuErrors::zero();
            e.accel_matrix[(0, 0)] = spec.accel_scale_factor;
            let mut at = vec![idx(big_t)];
            at.extend(times_s.iter().map(|&t| idx(t + big_t)));
            let err = run(&m, &samples, &mut constant(e)?, &at)?;
            err[1..].iter().map(|v| (v - err[0]).xy().norm()).collect()
        }
        Source::AccelMisalignment => return Ok(None),
    }))
}

/// The budget table with a simulated column for every row that has a manoeuvre.
pub fn simulated_table(spec: &BudgetSpec, times_s: &[f64], runs: usize, seed: u64) -> Result<BudgetTable, Error> {
    let mut t = BudgetTable::new(spec, times_s);
    for s in Source::ALL {
        let sim = simulate_source(spec, s, times_s, runs, seed)?;
        if let (Some(v), Some(row)) = (sim, t.row_mut(s)) {
            row.simulated_m = v.into_iter().map(Some).collect();
        }
    }
    Ok(t)
}

/// The gyro misalignment row with both the x and the y gyro sensing rotation about z by `mis`, m.
pub fn simulate_misalignment_both_axes(spec: &BudgetSpec, t_s: f64) -> Result<f64, Error> {
    let turn_s = 0.5;
    let m = Manoeuvre { turn_rad: spec.heading_change_rad, turn_s, ..Manoeuvre::at_rest() };
    let mut e = ImuErrors::zero();
    e.gyro_matrix = Matrix3::zeros();
    e.gyro_matrix[(0, 2)] = spec.gyro_misalignment_rad;
    e.gyro_matrix[(1, 2)] = spec.gyro_misalignment_rad;
    let samples = manoeuvre_samples(&m, t0(), idx(t_s + turn_s))?;
    let err = run(&m, &samples, &mut ImuErrorModel::with_errors(&ImuSpec::perfect(), e, 0)?, &[idx(t_s + turn_s)])?;
    Ok(err[0].xy().norm())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::budget::{physical_error_m, position_error_m};

    #[test]
    fn error_free_manoeuvres_mechanize_exactly() {
        for m in [
            Manoeuvre {
                turn_rad: std::f64::consts::PI,
                turn_s: 1.0,
                accel_start_s: 1.0,
                accel_s: 31.0,
                accel_mps2: 2.0,
                ..Manoeuvre::at_rest()
            },
            Manoeuvre { accel_s: 10.0, accel_mps2: 0.5, ..Manoeuvre::at_rest() },
        ] {
            let s = manoeuvre_samples(&m, t0(), 3100).unwrap();
            let e = run(&m, &s, &mut ImuErrorModel::new(&ImuSpec::perfect(), 0).unwrap(), &[3100]).unwrap();
            // 31 s: the algorithm's own error (coning/sculling at the rate steps) is millimetres.
            assert!(e[0].norm() < 0.005, "{}", e[0]);
        }
    }

    /// Each row against its closed form. Rows where the printed formula is the mechanization's closed form
    /// agree within 20 % of it; the misalignment and VRW rows agree within 20 % of the corrected closed form
    /// ([`physical_error_m`]) and are outside 20 % of the printed formula, for the reasons in the budget notes.
    #[test]
    fn simulation_agrees_with_the_closed_form() {
        let spec = BudgetSpec::siimu01_paper();
        let times = [10.0, 30.0];
        let t = simulated_table(&spec, &times, 300, 7).unwrap();
        for r in &t.rows {
            for i in 0..2 {
                let (Some(sim), Some(formula), Some(phys)) = (r.simulated_m[i], r.formula_m[i], r.physical_m[i]) else {
                    continue;
                };
                eprintln!(
                    "{:<24} t={:>2}: sim {sim:.4} formula {formula:.4} physical {phys:.4}",
                    r.source.name(),
                    times[i]
                );
                assert!((sim / phys - 1.0).abs() < 0.2, "{:?} t={}: sim {sim} vs {phys}", r.source, times[i]);
                let outside = matches!(r.source, Source::GyroMisalignment | Source::AccelNoise);
                assert_eq!((sim / formula - 1.0).abs() >= 0.2, outside, "{:?} t={}", r.source, times[i]);
            }
        }
        assert!(t.row(Source::AccelMisalignment).simulated_m.iter().all(Option::is_none));
        // Deterministic rows are much closer than 20 %: the remaining differences are Earth-rate and
        // gravity-gradient terms and the turn's 1 s duration.
        for s in [
            Source::GyroBiasInstability,
            Source::AccelBiasInstability,
            Source::GyroScaleFactor,
            Source::AccelScaleFactor,
        ] {
            for i in 0..2 {
                let r = t.row(s);
                let (sim, phys) = (r.simulated_m[i].unwrap(), r.physical_m[i].unwrap());
                assert!((sim / phys - 1.0).abs() < 0.03, "{s:?} t={}: {sim} vs {phys}", times[i]);
            }
        }
    }

    #[test]
    fn both_axes_misaligned_give_sqrt2_more() {
        let spec = BudgetSpec::siimu01_paper();
        let one = simulate_source(&spec, Source::GyroMisalignment, &[10.0], 1, 0).unwrap().unwrap()[0];
        let both = simulate_misalignment_both_axes(&spec, 10.0).unwrap();
        assert!((both / one - 2f64.sqrt()).abs() < 0.02, "{}", both / one);
        let f = position_error_m(&spec, Source::GyroMisalignment, 10.0).unwrap();
        // 0.90 of the printed formula for an instant U-turn; the 0.5 s turn adds about 5 % at 10 s.
        assert!((both / (0.90 * f) - 1.0).abs() < 0.10, "{}", both / f);
        let _ = physical_error_m(&spec, Source::GyroMisalignment, 10.0);
    }
}
