//! IMU error models: specifications, presets, one seeded realisation, and the corrupted sample stream.
//!
//! Sensor model (the same one `ins_core::ImuCompensation` inverts), per sample of length `dt`:
//!
//! ```text
//! dtheta_meas = (I + M_g) dtheta + (b_g + b_g,GM(t)) dt + G dv + n_g,   n_g ~ N(0, diag(ARW)^2 dt)
//! dv_meas     = (I + M_a) dv     + (b_a + b_a,GM(t)) dt        + n_a,   n_a ~ N(0, diag(VRW)^2 dt)
//! ```
//!
//! `b` is the turn-on bias (constant over a run), `b_GM` a first-order Gauss-Markov process with stationary
//! standard deviation "bias instability" (per axis) and correlation time `T`, discretised exactly
//! (`b_k+1 = exp(-dt/T) b_k + sigma sqrt(1 - exp(-2 dt/T)) w_k`, started from its stationary distribution).
//! `M` holds scale factors on the diagonal and misalignments off it, `G` is the gyro g-sensitivity (rad/s per
//! m/s^2 of specific force). An optional quantisation rounds each output to its LSB and carries the remainder
//! into the next sample, as a real IMU's integrating counters do, so no error accumulates from it.
//!
//! Random numbers come from ChaCha8 seeded with the user's seed: stream 0 draws the run constants, stream 1
//! the noise, so the same seed reproduces a run bit for bit and changing the length of a run does not change
//! its constants.

use ins_core::{GpsTime, ImuCompensation, ImuSample};
use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::error::{Error, check};

// The specification types and presets live in ins-core (plain data, shared with the navigator); they are
// re-exported here so `ins_sim::imu::ImuSpec` keeps working.
pub use ins_core::{AccelSpec, DEG_PER_H, DEG_PER_RTH, G0_MPS2, GyroSpec, ImuSpec, MILLI_G, MPS_PER_RTH};

/// The constant errors of one run, drawn from an [`ImuSpec`] (the truth a filter's estimates are judged by).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuErrors {
    /// Turn-on gyro bias, rad/s.
    pub gyro_bias_radps: Vector3<f64>,
    /// Turn-on accelerometer bias, m/s^2.
    pub accel_bias_mps2: Vector3<f64>,
    /// Gyro scale/misalignment matrix `M_g` (`M[(i, j)]`: axis i's sensitivity to rotation about j).
    pub gyro_matrix: Matrix3<f64>,
    /// Accelerometer scale/misalignment matrix `M_a`.
    pub accel_matrix: Matrix3<f64>,
    /// Gyro g-sensitivity `G`, (rad/s) per (m/s^2).
    pub gyro_g_sensitivity: Matrix3<f64>,
}

impl ImuErrors {
    /// No errors.
    pub fn zero() -> Self {
        Self {
            gyro_bias_radps: Vector3::zeros(),
            accel_bias_mps2: Vector3::zeros(),
            gyro_matrix: Matrix3::zeros(),
            accel_matrix: Matrix3::zeros(),
            gyro_g_sensitivity: Matrix3::zeros(),
        }
    }

    /// The compensation that removes exactly these constant errors (g-sensitivity aside).
    pub fn compensation(&self) -> Result<ImuCompensation, Error> {
        Ok(ImuCompensation::new(self.gyro_bias_radps, self.accel_bias_mps2, self.gyro_matrix, self.accel_matrix)?)
    }
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    rng.sample(StandardNormal)
}

fn nvec(rng: &mut ChaCha8Rng, sigma: f64) -> Vector3<f64> {
    Vector3::new(normal(rng), normal(rng), normal(rng)) * sigma
}

/// Three normals with per-axis sigmas (drawn in the same order as [`nvec`]).
fn nvec3(rng: &mut ChaCha8Rng, sigma: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(normal(rng), normal(rng), normal(rng)).component_mul(sigma)
}

fn error_matrix(rng: &mut ChaCha8Rng, sf: f64, mis: f64) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| if i == j { sf * normal(rng) } else { mis * normal(rng) })
}

/// A seeded realisation of an [`ImuSpec`] that corrupts true increments sample by sample.
#[derive(Clone, Debug)]
pub struct ImuErrorModel {
    spec: ImuSpec,
    errors: ImuErrors,
    noise: ChaCha8Rng,
    gm_gyro: Vector3<f64>,
    gm_accel: Vector3<f64>,
    carry_gyro: Vector3<f64>,
    carry_accel: Vector3<f64>,
}

impl ImuErrorModel {
    /// Draw the run constants and the initial Gauss-Markov states from `seed`.
    pub fn new(spec: &ImuSpec, seed: u64) -> Result<Self, Error> {
        spec.validate()?;
        let mut c = ChaCha8Rng::seed_from_u64(seed);
        c.set_stream(0);
        let g = &spec.gyro;
        let a = &spec.accel;
        let errors = ImuErrors {
            gyro_bias_radps: nvec(&mut c, g.turn_on_bias_radps),
            accel_bias_mps2: nvec(&mut c, a.turn_on_bias_mps2),
            gyro_matrix: error_matrix(&mut c, g.scale_factor, g.misalignment_rad),
            accel_matrix: error_matrix(&mut c, a.scale_factor, a.misalignment_rad),
            gyro_g_sensitivity: Matrix3::from_fn(|_, _| g.g_sensitivity_radps_per_mps2 * normal(&mut c)),
        };
        let gm_gyro = nvec3(&mut c, &g.bias_instability_radps);
        let gm_accel = nvec3(&mut c, &a.bias_instability_mps2);
        let mut noise = ChaCha8Rng::seed_from_u64(seed);
        noise.set_stream(1);
        Ok(Self {
            spec: *spec,
            errors,
            noise,
            gm_gyro,
            gm_accel,
            carry_gyro: Vector3::zeros(),
            carry_accel: Vector3::zeros(),
        })
    }

    /// Like [`ImuErrorModel::new`] but with given run constants (for injecting one error at a time).
    pub fn with_errors(spec: &ImuSpec, errors: ImuErrors, seed: u64) -> Result<Self, Error> {
        let mut m = Self::new(spec, seed)?;
        m.errors = errors;
        Ok(m)
    }

    /// The run constants.
    pub fn errors(&self) -> &ImuErrors {
        &self.errors
    }

    /// The specification.
    pub fn spec(&self) -> &ImuSpec {
        &self.spec
    }

    /// The current Gauss-Markov bias states `(gyro rad/s, accel m/s^2)`.
    pub fn gauss_markov_bias(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.gm_gyro, self.gm_accel)
    }

    /// The total gyro and accelerometer bias now (turn-on plus Gauss-Markov).
    pub fn total_bias(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.errors.gyro_bias_radps + self.gm_gyro, self.errors.accel_bias_mps2 + self.gm_accel)
    }

    /// The measured sample for a true one.
    pub fn corrupt(&mut self, truth: &ImuSample) -> ImuSample {
        let dt = truth.dt_s;
        let g = self.spec.gyro;
        let a = self.spec.accel;
        let e = &self.errors;
        let mut dth = truth.dtheta_rad
            + e.gyro_matrix * truth.dtheta_rad
            + (e.gyro_bias_radps + self.gm_gyro) * dt
            + e.gyro_g_sensitivity * truth.dv_mps;
        let mut dv = truth.dv_mps + e.accel_matrix * truth.dv_mps + (e.accel_bias_mps2 + self.gm_accel) * dt;
        let sdt = dt.sqrt();
        let any = |v: &Vector3<f64>| v.iter().any(|x| *x > 0.0);
        if any(&g.arw_rad_per_rts) {
            dth += nvec3(&mut self.noise, &(g.arw_rad_per_rts * sdt));
        }
        if any(&a.vrw_mps_per_rts) {
            dv += nvec3(&mut self.noise, &(a.vrw_mps_per_rts * sdt));
        }
        // Gauss-Markov step (exact discretisation), per axis.
        for (state, sigma, tc) in [
            (&mut self.gm_gyro, g.bias_instability_radps, g.bias_corr_time_s),
            (&mut self.gm_accel, a.bias_instability_mps2, a.bias_corr_time_s),
        ] {
            if any(&sigma) {
                let phi = (-dt / tc).exp();
                let w = nvec3(&mut self.noise, &(sigma * (1.0 - phi * phi).sqrt()));
                *state = *state * phi + w;
            }
        }
        if g.quantization_rad > 0.0 {
            dth = quantize(dth, &mut self.carry_gyro, g.quantization_rad);
        }
        if a.quantization_mps > 0.0 {
            dv = quantize(dv, &mut self.carry_accel, a.quantization_mps);
        }
        ImuSample { t_end: truth.t_end, dt_s: dt, dtheta_rad: dth, dv_mps: dv }
    }
}

fn quantize(x: Vector3<f64>, carry: &mut Vector3<f64>, lsb: f64) -> Vector3<f64> {
    let want = x + *carry;
    let out = want.map(|v| (v / lsb).round() * lsb);
    *carry = want - out;
    out
}

/// Ideal increments of a trajectory at `rate_hz` from `t0_s` (trajectory time) for `n` samples, time-tagged
/// from `t0` (the GPS time of trajectory time `t0_s`); `n_sub` Simpson sub-steps per sample.
pub fn ideal_samples<T: ins_core::truth::Trajectory + ?Sized>(
    traj: &T,
    t0: GpsTime,
    t0_s: f64,
    rate_hz: f64,
    n: usize,
    n_sub: usize,
) -> Result<Vec<ImuSample>, Error> {
    check("IMU rate [Hz]", rate_hz, 1.0, 10_000.0)?;
    let period_ns = (1e9 / rate_hz).round() as i64;
    let dt = period_ns as f64 * 1e-9;
    (0..n)
        .map(|k| {
            let (dth, dv) = ins_core::truth::exact_increments(traj, t0_s + k as f64 * dt, dt, n_sub);
            Ok(ImuSample::new(t0.add_nanos((k as i64 + 1) * period_ns), dt, dth, dv)?)
        })
        .collect()
}

/// Overlapping Allan deviation of a rate series sampled every `dt_s` (IEEE Std 952 / 1554), at cluster
/// sizes `m` (in samples). Returns `(tau_s, adev)` pairs for each `m` that fits at least twice. The
/// estimator is ins-core's [`ins_core::allan::overlapping_adev`] on the running integral of the rate.
pub fn allan_deviation(rate: &[f64], dt_s: f64, m_list: &[usize]) -> Vec<(f64, f64)> {
    let n = rate.len();
    let mut cum = Vec::with_capacity(n + 1);
    cum.push(0.0);
    for r in rate {
        cum.push(cum.last().copied().unwrap_or(0.0) + r * dt_s);
    }
    let fits: Vec<usize> = m_list.iter().copied().filter(|&m| m > 0 && 2 * m < n).collect();
    ins_core::allan::overlapping_adev(&[&cum], dt_s, &fits).into_iter().map(|p| (p.tau_s, p.adev)).collect()
}

/// The Allan deviation a white rate noise of density `n_per_rts` (rate unit times sqrt(s)) plus a first-order
/// Gauss-Markov process (stationary `sigma`, correlation time `tc_s`) should have at `tau_s`.
///
/// White: `N^2 / tau`. Gauss-Markov (from its autocorrelation `sigma^2 exp(-|t| / T)`, integrated over the
/// Allan filter): `sigma^2 T^2 / tau^2 * (2 tau / T - 3 + 4 exp(-tau / T) - exp(-2 tau / T))`.
pub fn allan_deviation_model(n_per_rts: f64, sigma: f64, tc_s: f64, tau_s: f64) -> f64 {
    let x = tau_s / tc_s;
    let gm = sigma * sigma / (x * x) * (2.0 * x - 3.0 + 4.0 * (-x).exp() - (-2.0 * x).exp());
    (n_per_rts * n_per_rts / tau_s + gm).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn t0() -> GpsTime {
        GpsTime::from_week_sow(1300, 0.0).unwrap()
    }

    fn zero_sample(k: usize, dt: f64) -> ImuSample {
        ImuSample {
            t_end: t0().add_nanos((k as i64 + 1) * (dt * 1e9).round() as i64),
            dt_s: dt,
            dtheta_rad: Vector3::zeros(),
            dv_mps: Vector3::zeros(),
        }
    }

    #[test]
    fn seeds_reproduce_bit_for_bit() {
        let run = |seed| {
            let mut m = ImuErrorModel::new(&ImuSpec::siimu01(), seed).unwrap();
            (0..1000).map(|k| m.corrupt(&zero_sample(k, 0.01))).collect::<Vec<_>>()
        };
        let a = run(5);
        let b = run(5);
        let c = run(6);
        assert!(a.iter().zip(&b).all(|(x, y)| x.dtheta_rad == y.dtheta_rad && x.dv_mps == y.dv_mps));
        assert!(a.iter().zip(&c).any(|(x, y)| x.dtheta_rad != y.dtheta_rad));
    }

    #[test]
    fn run_constants_have_the_specified_spread() {
        let spec = ImuSpec::siimu01();
        let n = 400;
        let (mut sb, mut ssf, mut smis) = (0.0, 0.0, 0.0);
        for seed in 0..n {
            let e = *ImuErrorModel::new(&spec, seed).unwrap().errors();
            sb += e.gyro_bias_radps.norm_squared() / 3.0;
            ssf += e.accel_matrix[(0, 0)].powi(2);
            smis += e.gyro_matrix[(0, 2)].powi(2);
        }
        // 400 (or 1200) draws: the sample sigma is within 10 % of the true one at > 3 sigma.
        assert_relative_eq!((sb / n as f64).sqrt(), spec.gyro.turn_on_bias_radps, max_relative = 0.06);
        assert_relative_eq!((ssf / n as f64).sqrt(), spec.accel.scale_factor, max_relative = 0.12);
        assert_relative_eq!((smis / n as f64).sqrt(), spec.gyro.misalignment_rad, max_relative = 0.12);
    }

    #[test]
    fn quantisation_carries_its_remainder() {
        let mut spec = ImuSpec::perfect();
        spec.gyro.quantization_rad = 1e-5;
        let mut m = ImuErrorModel::new(&spec, 1).unwrap();
        let mut sum = 0.0;
        for k in 0..10_000 {
            let mut s = zero_sample(k, 0.01);
            s.dtheta_rad.x = 3.3e-6;
            let out = m.corrupt(&s);
            assert_relative_eq!((out.dtheta_rad.x / 1e-5).round() * 1e-5, out.dtheta_rad.x, epsilon = 1e-18);
            sum += out.dtheta_rad.x;
        }
        // The total angle is kept to one LSB.
        assert!((sum - 3.3e-2).abs() <= 1e-5 + 1e-12);
    }

    /// A static record of the SiIMU01 model, with a 30 s correlation time so that 6 h of data hold many
    /// correlation times: the Allan deviation at 0.1 s gives the ARW / VRW (white noise dominates; the GM part
    /// adds 0.03 % there), and at 60 s (near the GM peak, 1.9 T) the GM part, after the known white part is
    /// subtracted, gives the bias instability; each within 10 %. The three axes are pooled: with 360
    /// independent 60 s clusters per axis the pooled variance is good to about 4 %, i.e. 3.5 % in the GM
    /// deviation after the subtraction.
    #[test]
    fn allan_deviation_shows_the_configured_noise() {
        let mut spec = ImuSpec::siimu01();
        spec.gyro.turn_on_bias_radps = 0.0;
        spec.accel.turn_on_bias_mps2 = 0.0;
        spec.gyro.bias_corr_time_s = 30.0;
        spec.accel.bias_corr_time_s = 30.0;
        let mut m = ImuErrorModel::new(&spec, 42).unwrap();
        let dt = 0.05;
        let n = 432_000; // 6 h at 20 Hz
        let mut gx: Vec<Vec<f64>> = (0..3).map(|_| Vec::with_capacity(n)).collect();
        let mut ax: Vec<Vec<f64>> = (0..3).map(|_| Vec::with_capacity(n)).collect();
        for k in 0..n {
            let s = m.corrupt(&zero_sample(k, dt));
            for i in 0..3 {
                gx[i].push(s.dtheta_rad[i] / dt);
                ax[i].push(s.dv_mps[i] / dt);
            }
        }
        let pooled = |series: &[Vec<f64>]| -> Vec<(f64, f64)> {
            let per: Vec<Vec<(f64, f64)>> = series.iter().map(|r| allan_deviation(r, dt, &[2, 1200])).collect();
            (0..2).map(|j| (per[0][j].0, (per.iter().map(|p| p[j].1.powi(2)).sum::<f64>() / 3.0).sqrt())).collect()
        };
        // the preset is isotropic, so the pooled axes share one value (the x one)
        let (g, a) = (&spec.gyro, &spec.accel);
        assert_eq!(g.arw_rad_per_rts, Vector3::repeat(g.arw_rad_per_rts.x));
        for (ad, white, sigma, tc) in [
            (pooled(&gx), g.arw_rad_per_rts.x, g.bias_instability_radps.x, g.bias_corr_time_s),
            (pooled(&ax), a.vrw_mps_per_rts.x, a.bias_instability_mps2.x, a.bias_corr_time_s),
        ] {
            let rw = ad[0].1 * ad[0].0.sqrt();
            assert_relative_eq!(rw, white, max_relative = 0.10);
            let tau = ad[1].0;
            let gm = (ad[1].1.powi(2) - white * white / tau).max(0.0).sqrt();
            let gm_model = allan_deviation_model(0.0, sigma, tc, tau);
            eprintln!("random walk {rw:.4e} (set {white:.4e}); GM part at {tau} s {gm:.4e} (model {gm_model:.4e})");
            assert_relative_eq!(gm, gm_model, max_relative = 0.10);
            // And the whole curve at 60 s against the model, tighter.
            assert_relative_eq!(ad[1].1, allan_deviation_model(white, sigma, tc, tau), max_relative = 0.05);
        }
    }

    /// Per-axis noise reaches each axis: angle random walks of 2.6, 16.3 and 0.59 deg/sqrt(h) (the size a
    /// consumer MEMS unit shows at rest) and unequal velocity random walks come out of the simulated
    /// increments axis by axis. 100 000 samples: the sample sigma is within 1 % of the true one at 3 sigma
    /// (`3 / sqrt(2 n)`), so 2 % is a safe bound.
    #[test]
    fn per_axis_random_walks_reach_their_axes() {
        let mut spec = ImuSpec::perfect();
        spec.gyro.arw_rad_per_rts = Vector3::new(2.6, 16.3, 0.59) * DEG_PER_RTH;
        spec.accel.vrw_mps_per_rts = Vector3::new(0.1, 0.5, 0.02) * MPS_PER_RTH;
        let mut m = ImuErrorModel::new(&spec, 7).unwrap();
        let (n, dt) = (100_000usize, 0.01);
        let (mut sg, mut sa) = (Vector3::<f64>::zeros(), Vector3::<f64>::zeros());
        for k in 0..n {
            let s = m.corrupt(&zero_sample(k, dt));
            sg += s.dtheta_rad.component_mul(&s.dtheta_rad);
            sa += s.dv_mps.component_mul(&s.dv_mps);
        }
        for i in 0..3 {
            assert_relative_eq!((sg[i] / n as f64 / dt).sqrt(), spec.gyro.arw_rad_per_rts[i], max_relative = 0.02);
            assert_relative_eq!((sa[i] / n as f64 / dt).sqrt(), spec.accel.vrw_mps_per_rts[i], max_relative = 0.02);
        }
    }
}
