//! Error injection: a recorded IMU stream made to look like a worse IMU.
//!
//! A recording of a good IMU (a tactical-grade unit whose own errors are far smaller than those of the
//! [`ImuSpec`] injected) is treated as the truth, and one seeded realisation of the spec's errors is applied
//! to its increments with the sensor model of [`crate::imu`] (the one `ins_core::ImuCompensation` inverts),
//! sample by sample, in the body frame the samples are in:
//!
//! ```text
//! dtheta_out = (I + M_g) dtheta_in + (b_g + b_g,GM(t)) dt + G dv_in + n_g,   n_g ~ N(0, ARW^2 dt)
//! dv_out     = (I + M_a) dv_in     + (b_a + b_a,GM(t)) dt               + n_a,   n_a ~ N(0, VRW^2 dt)
//! ```
//!
//! turn-on bias `b`, bias instability as a first-order Gauss-Markov process `b_GM` (exact discretisation at
//! each sample's own interval, so a jittery recording is handled), angle and velocity random walk, scale
//! factor and misalignment `M`, gyro g-sensitivity `G`. The result is "the recorded drive as that IMU would
//! have measured it", plus the recording's own (small) errors: the injection adds errors, it cannot remove
//! those already there. Its noise adds in quadrature, its biases add linearly; with a SiIMU01 (100 deg/h,
//! 10 mg) on an HG1700-class recording (1 deg/h, 1 mg) the recording's share is about 1 % and 10 %.
//!
//! The constants and the summary of the bias time series come back in an [`InjectionReport`], so a run
//! can be checked against the truth it was given (and the report written beside its output). Random numbers
//! are ChaCha8 from the seed ([`ImuErrorModel`]): the same seed and the same input give the same output bit
//! for bit, on any machine.
//!
//! ```
//! use ins_core::{GpsTime, ImuSample};
//! use ins_sim::{ImuSpec, inject::inject};
//! use nalgebra::Vector3;
//!
//! let t0 = GpsTime::from_week_sow(1485, 0.0)?;
//! // 60 s at rest, 10 Hz: no rotation, gravity up on the body z axis (FRD: specific force -g on z).
//! let rec: Vec<ImuSample> = (1..=600)
//!     .map(|k| ImuSample::new(t0.add_nanos(k * 100_000_000), 0.1, Vector3::zeros(), Vector3::new(0.0, 0.0, -0.981)))
//!     .collect::<Result<_, _>>()?;
//! let out = inject(&rec, &ImuSpec::siimu01(), 7)?;
//! assert_eq!(out.samples.len(), rec.len());
//! // The mean rate error over the minute is the turn-on bias plus the Gauss-Markov part, to the ARW.
//! let mean_x = out.samples.iter().map(|s| s.dtheta_rad.x).sum::<f64>() / 60.0;
//! let r = &out.report;
//! let want = r.errors.gyro_bias_radps.x + r.gyro_gm.mean[0];
//! // 0.3 deg/sqrt(h) over 60 s is 6.3e-6 rad/s (1 sigma); the g-sensitivity adds 1e-6 rad/s at most here.
//! assert!((mean_x - want).abs() < 3e-5);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use ins_core::ImuSample;
use nalgebra::Vector3;

use crate::error::Error;
use crate::imu::{ImuErrorModel, ImuErrors, ImuSpec};

/// Per-axis summary of a bias time series (the value in force over each sample), SI units of the bias
/// (rad/s for gyros, m/s^2 for accelerometers).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BiasSeriesSummary {
    /// At the first sample.
    pub first: [f64; 3],
    /// At the last sample.
    pub last: [f64; 3],
    /// Mean over the samples.
    pub mean: [f64; 3],
    /// Standard deviation over the samples (population).
    pub std: [f64; 3],
    /// Largest magnitude over the samples.
    pub max_abs: [f64; 3],
}

impl BiasSeriesSummary {
    fn from_series(
        first: Vector3<f64>,
        n: usize,
        sum: Vector3<f64>,
        sum_sq: Vector3<f64>,
        max_abs: Vector3<f64>,
        last: Vector3<f64>,
    ) -> Self {
        let nf = n.max(1) as f64;
        let mean = sum / nf;
        let var = (sum_sq / nf - mean.component_mul(&mean)).map(|v| v.max(0.0));
        Self {
            first: first.into(),
            last: last.into(),
            mean: mean.into(),
            std: var.map(f64::sqrt).into(),
            max_abs: max_abs.into(),
        }
    }
}

/// What was injected: the spec, the seed, the run constants and the Gauss-Markov bias series' summary.
#[derive(Clone, Debug, PartialEq)]
pub struct InjectionReport {
    /// The injected specification.
    pub spec: ImuSpec,
    /// The seed.
    pub seed: u64,
    /// Samples processed.
    pub samples: usize,
    /// Time covered by them (sum of the intervals), s.
    pub duration_s: f64,
    /// The run constants: turn-on biases, scale/misalignment matrices, g-sensitivity.
    pub errors: ImuErrors,
    /// The gyro Gauss-Markov bias over the run, rad/s (add `errors.gyro_bias_radps` for the total).
    pub gyro_gm: BiasSeriesSummary,
    /// The accelerometer Gauss-Markov bias over the run, m/s^2 (add `errors.accel_bias_mps2`).
    pub accel_gm: BiasSeriesSummary,
}

impl InjectionReport {
    /// The report as `key,value` CSV lines in SI units (one file beside a run's solution), matrices row by
    /// row as `name[i][j]`.
    pub fn to_csv(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::from("key,value\n");
        let _ = writeln!(s, "spec,{}", self.spec.name);
        let _ = writeln!(s, "seed,{}", self.seed);
        let _ = writeln!(s, "samples,{}", self.samples);
        let _ = writeln!(s, "duration_s,{}", self.duration_s);
        let e = &self.errors;
        for (name, v) in
            [("gyro_turn_on_bias_radps", e.gyro_bias_radps), ("accel_turn_on_bias_mps2", e.accel_bias_mps2)]
        {
            for (i, x) in v.iter().enumerate() {
                let _ = writeln!(s, "{name}[{i}],{x:e}");
            }
        }
        for (name, m) in [
            ("gyro_scale_misalignment", e.gyro_matrix),
            ("accel_scale_misalignment", e.accel_matrix),
            ("gyro_g_sensitivity_radps_per_mps2", e.gyro_g_sensitivity),
        ] {
            for i in 0..3 {
                for j in 0..3 {
                    let _ = writeln!(s, "{name}[{i}][{j}],{:e}", m[(i, j)]);
                }
            }
        }
        for (name, b) in [("gyro_gm_bias_radps", &self.gyro_gm), ("accel_gm_bias_mps2", &self.accel_gm)] {
            for (what, v) in
                [("first", b.first), ("last", b.last), ("mean", b.mean), ("std", b.std), ("max_abs", b.max_abs)]
            {
                for (i, x) in v.iter().enumerate() {
                    let _ = writeln!(s, "{name}_{what}[{i}],{x:e}");
                }
            }
        }
        s
    }
}

/// A recording with errors injected, and what was injected.
#[derive(Clone, Debug)]
pub struct Injection {
    /// The new samples (same times and intervals as the input).
    pub samples: Vec<ImuSample>,
    /// What was injected.
    pub report: InjectionReport,
}

/// Apply one seeded realisation of `spec` to recorded body-frame increments (see the module doc).
///
/// Errors: the spec out of range ([`Error::BadConfig`]), or an output sample that `ins_core` refuses
/// (a rate or specific force beyond its limits, [`Error::Core`]), naming the quantity and value.
pub fn inject(recorded: &[ImuSample], spec: &ImuSpec, seed: u64) -> Result<Injection, Error> {
    let mut model = ImuErrorModel::new(spec, seed)?;
    let errors = *model.errors();
    let (g0, a0) = model.gauss_markov_bias();
    let mut acc = [(Vector3::zeros(), Vector3::zeros(), Vector3::<f64>::zeros()); 2];
    let mut last = (g0, a0);
    let mut duration_s = 0.0;
    let mut samples = Vec::with_capacity(recorded.len());
    for s in recorded {
        // The bias in force over this sample is the Gauss-Markov state before `corrupt` steps it.
        let (g, a) = model.gauss_markov_bias();
        for (k, b) in [g, a].into_iter().enumerate() {
            acc[k].0 += b;
            acc[k].1 += b.component_mul(&b);
            acc[k].2 = acc[k].2.zip_map(&b, |m, x| m.max(x.abs()));
        }
        last = (g, a);
        let out = model.corrupt(s);
        samples.push(ImuSample::new(out.t_end, out.dt_s, out.dtheta_rad, out.dv_mps)?);
        duration_s += s.dt_s;
    }
    let n = recorded.len();
    let report = InjectionReport {
        spec: *spec,
        seed,
        samples: n,
        duration_s,
        errors,
        gyro_gm: BiasSeriesSummary::from_series(g0, n, acc[0].0, acc[0].1, acc[0].2, last.0),
        accel_gm: BiasSeriesSummary::from_series(a0, n, acc[1].0, acc[1].1, acc[1].2, last.1),
    };
    Ok(Injection { samples, report })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use ins_core::GpsTime;

    /// A static-looking record at `dt_s`: a constant rotation rate about x and gravity on z, with the
    /// recording's own small jitter-free values (what a tactical IMU at rest would give, noise aside).
    fn record(n: usize, dt_s: f64, rate_x_radps: f64) -> Vec<ImuSample> {
        let t0 = GpsTime::from_week_sow(1485, 0.0).unwrap();
        let step = (dt_s * 1e9).round() as i64;
        (1..=n as i64)
            .map(|k| {
                ImuSample::new(
                    t0.add_nanos(k * step),
                    dt_s,
                    Vector3::new(rate_x_radps * dt_s, 1e-5 * dt_s, 0.0),
                    Vector3::new(0.05 * dt_s, 0.0, -9.81 * dt_s),
                )
                .unwrap()
            })
            .collect()
    }

    const I3: nalgebra::Matrix3<f64> = nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);

    /// Mean square over the axes of a per-axis figure (the pooled variance the tests estimate).
    fn ms(v: Vector3<f64>) -> f64 {
        v.norm_squared() / 3.0
    }

    fn only(f: impl Fn(&mut ImuSpec)) -> ImuSpec {
        let mut s = ImuSpec::perfect();
        f(&mut s);
        s
    }

    #[test]
    fn zero_spec_is_the_identity() {
        let rec = record(2000, 0.01, 0.3);
        let out = inject(&rec, &ImuSpec::perfect(), 3).unwrap();
        // Bit for bit: every added term is an exact zero.
        assert_eq!(out.samples, rec);
        assert_eq!(out.report.errors, ImuErrors::zero());
        assert_eq!(out.report.gyro_gm.max_abs, [0.0; 3]);
    }

    #[test]
    fn same_seed_same_output_other_seed_other_output() {
        let rec = record(3000, 0.01, 0.1);
        let a = inject(&rec, &ImuSpec::siimu01(), 11).unwrap();
        let b = inject(&rec, &ImuSpec::siimu01(), 11).unwrap();
        let c = inject(&rec, &ImuSpec::siimu01(), 12).unwrap();
        assert_eq!(a.samples, b.samples);
        assert_eq!(a.report, b.report);
        assert!(a.samples.iter().zip(&c.samples).all(|(x, y)| x.dtheta_rad != y.dtheta_rad));
        assert_ne!(a.report.errors, c.report.errors);
        // Times and intervals are the recording's.
        assert!(a.samples.iter().zip(&rec).all(|(x, y)| x.t_end == y.t_end && x.dt_s == y.dt_s));
    }

    /// Turn-on bias over 400 seeds: the mean rate / specific-force error of each 1 s record (turn-on plus
    /// Gauss-Markov plus the random walk averaged over 1 s) has the spread
    /// `sqrt(b0^2 + b_GM^2 + N^2 / 1 s)`. 1200 draws (3 axes): the sample sigma is within 6 % of the true one
    /// at 3 sigma (relative sigma of a sample sigma is 1 / sqrt(2 n) = 2 %).
    #[test]
    fn bias_spread_over_seeds_matches_the_spec() {
        let spec = ImuSpec::siimu01();
        let rec = record(100, 0.01, 0.0);
        let (mut sg, mut sa, mut n) = (0.0, 0.0, 0.0);
        for seed in 0..400 {
            let out = inject(&rec, &spec, seed).unwrap();
            let (mut dg, mut da) = (Vector3::zeros(), Vector3::zeros());
            for (o, i) in out.samples.iter().zip(&rec) {
                dg += o.dtheta_rad
                    - (I3 + out.report.errors.gyro_matrix) * i.dtheta_rad
                    - out.report.errors.gyro_g_sensitivity * i.dv_mps;
                da += o.dv_mps - (I3 + out.report.errors.accel_matrix) * i.dv_mps;
            }
            sg += (dg / 1.0).norm_squared();
            sa += (da / 1.0).norm_squared();
            n += 3.0;
        }
        let want_g = (spec.gyro.turn_on_bias_radps.powi(2)
            + ms(spec.gyro.bias_instability_radps)
            + ms(spec.gyro.arw_rad_per_rts))
        .sqrt();
        let want_a = (spec.accel.turn_on_bias_mps2.powi(2)
            + ms(spec.accel.bias_instability_mps2)
            + ms(spec.accel.vrw_mps_per_rts))
        .sqrt();
        assert_relative_eq!((sg / n).sqrt(), want_g, max_relative = 0.06);
        assert_relative_eq!((sa / n).sqrt(), want_a, max_relative = 0.06);
    }

    /// ARW and VRW from the increments' variance: with only the random walks injected, the injected part of
    /// each increment has variance `N^2 dt`, so its variance divided by `dt` is the same at 100 Hz and at
    /// 10 Hz and equals `N^2` (the "slope" of variance against interval). 30 000 samples x 3 axes: a sample
    /// variance is good to sqrt(2 / 90 000) = 0.5 %; 3 % covers 6 sigma.
    #[test]
    fn random_walk_slope_from_increment_variance() {
        let spec = only(|s| {
            s.gyro.arw_rad_per_rts = ImuSpec::siimu01().gyro.arw_rad_per_rts;
            s.accel.vrw_mps_per_rts = ImuSpec::siimu01().accel.vrw_mps_per_rts;
        });
        for dt in [0.01, 0.1] {
            let rec = record(30_000, dt, 0.2);
            let out = inject(&rec, &spec, 5).unwrap();
            let (mut vg, mut va) = (0.0, 0.0);
            for (o, i) in out.samples.iter().zip(&rec) {
                vg += (o.dtheta_rad - i.dtheta_rad).norm_squared();
                va += (o.dv_mps - i.dv_mps).norm_squared();
            }
            let n = 3.0 * rec.len() as f64;
            assert_relative_eq!((vg / n / dt).sqrt(), ms(spec.gyro.arw_rad_per_rts).sqrt(), max_relative = 0.03);
            assert_relative_eq!((va / n / dt).sqrt(), ms(spec.accel.vrw_mps_per_rts).sqrt(), max_relative = 0.03);
        }
    }

    /// Scale factor and misalignment are applied as `(I + M)` to the recorded increment: with only them
    /// injected the output is exactly that product (to rounding, 1e-15 relative), and over 300 seeds the
    /// diagonal has the spec's scale-factor sigma (900 draws: within 10 % at 3 sigma).
    #[test]
    fn scale_factor_and_misalignment_are_applied() {
        let sf = ImuSpec::siimu01();
        let spec = only(|s| {
            s.gyro.scale_factor = sf.gyro.scale_factor;
            s.gyro.misalignment_rad = sf.gyro.misalignment_rad;
            s.accel.scale_factor = sf.accel.scale_factor;
            s.accel.misalignment_rad = sf.accel.misalignment_rad;
        });
        let rec = record(50, 0.01, 1.0);
        let mut sq = 0.0;
        for seed in 0..300 {
            let out = inject(&rec, &spec, seed).unwrap();
            let e = &out.report.errors;
            for (o, i) in out.samples.iter().zip(&rec) {
                let want = (I3 + e.gyro_matrix) * i.dtheta_rad;
                assert!((o.dtheta_rad - want).norm() <= 1e-15 * i.dtheta_rad.norm());
                let want = (I3 + e.accel_matrix) * i.dv_mps;
                assert!((o.dv_mps - want).norm() <= 1e-15 * i.dv_mps.norm());
            }
            // The x-gyro's relative error on the 1 rad/s input is its scale factor plus 1e-5 x a misalignment.
            let s0 = &out.samples[0];
            let rel = s0.dtheta_rad.x / rec[0].dtheta_rad.x - 1.0;
            assert_relative_eq!(rel, e.gyro_matrix[(0, 0)] + 1e-5 * e.gyro_matrix[(0, 1)], epsilon = 1e-12);
            sq += (0..3).map(|i| e.gyro_matrix[(i, i)].powi(2)).sum::<f64>();
        }
        assert_relative_eq!((sq / 900.0).sqrt(), sf.gyro.scale_factor, max_relative = 0.10);
    }

    /// The Gauss-Markov summary: over a 2 h record with a 100 s correlation time the bias series' standard
    /// deviation approaches the stationary sigma. A GM sample variance over a record of `T_rec` has a relative
    /// sigma of about `sqrt(T / T_rec)` = 12 % per axis (72 correlation times), 7 % pooled over 3 axes, i.e.
    /// 3.5 % in the deviation: 15 % covers 4 sigma. And the g-sensitivity uses the recorded specific force.
    #[test]
    fn gauss_markov_summary_and_g_sensitivity() {
        let spec = only(|s| {
            s.gyro.bias_instability_radps = ImuSpec::siimu01().gyro.bias_instability_radps;
            s.gyro.bias_corr_time_s = 100.0;
        });
        let rec = record(72_000, 0.1, 0.0);
        let out = inject(&rec, &spec, 9).unwrap();
        let sd = out.report.gyro_gm.std;
        let pooled = ((sd[0] * sd[0] + sd[1] * sd[1] + sd[2] * sd[2]) / 3.0).sqrt();
        assert_relative_eq!(pooled, ms(spec.gyro.bias_instability_radps).sqrt(), max_relative = 0.15);
        // The mean injected rate error is the series mean (nothing else injected).
        let mean_x = out.samples.iter().zip(&rec).map(|(o, i)| o.dtheta_rad.x - i.dtheta_rad.x).sum::<f64>()
            / out.report.duration_s;
        assert_relative_eq!(mean_x, out.report.gyro_gm.mean[0], max_relative = 1e-9);

        let g = only(|s| s.gyro.g_sensitivity_radps_per_mps2 = 1e-5);
        let out = inject(&rec[..10], &g, 2).unwrap();
        let gs = out.report.errors.gyro_g_sensitivity;
        let want = rec[0].dtheta_rad + gs * rec[0].dv_mps;
        assert!((out.samples[0].dtheta_rad - want).norm() < 1e-18);
        assert!(gs.norm() > 0.0);
        let csv = out.report.to_csv();
        assert!(csv.contains("gyro_g_sensitivity_radps_per_mps2[2][2]"), "{csv}");
    }
}
