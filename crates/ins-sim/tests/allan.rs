//! ins-core's Allan analysis against ins-sim's IMU error model with known values: four hours at rest,
//! 100 Hz, white noise per axis (tenfold spread) plus a bias random walk (a Gauss-Markov bias with a
//! correlation time of 1e6 s, far beyond the hour: a random walk of rate PSD `K^2 = 2 sigma^2 / T`).
//! Four hours (the minimum is flat: a factor 2 either side of it raises the deviation by only 12 %, so the
//! curve must run well past it to show the floor). The curve is then `sigma^2(tau) = N^2 / tau + K^2 tau / 3`, with its minimum `2 N K / sqrt(3)` at
//! `tau = sqrt(3) N / K`, chosen at 200 s.
use ins_core::allan::{self, AllanPoint};
use ins_core::truth::{self, Static};
use ins_core::{DEG_PER_RTH, Geodetic, GpsTime, ImuSample, ImuSpec, MPS_PER_RTH};
use ins_sim::imu::ImuErrorModel;
use nalgebra::{UnitQuaternion, Vector3};

const DT_S: f64 = 0.01;
const SECONDS: usize = 4 * 3600;
const TAU_MIN_S: f64 = 200.0;

fn spec() -> ImuSpec {
    let mut s = ImuSpec::perfect();
    s.gyro.arw_rad_per_rts = Vector3::new(0.3, 1.0, 3.0) * DEG_PER_RTH;
    s.accel.vrw_mps_per_rts = Vector3::new(0.05, 0.2, 0.5) * MPS_PER_RTH;
    let tc = 1e6;
    // K = sqrt(3) N / tau_min; sigma = K sqrt(T / 2).
    s.gyro.bias_corr_time_s = tc;
    s.accel.bias_corr_time_s = tc;
    s.gyro.bias_instability_radps = s.gyro.arw_rad_per_rts * (3f64.sqrt() / TAU_MIN_S * (tc / 2.0).sqrt());
    s.accel.bias_instability_mps2 = s.accel.vrw_mps_per_rts * (3f64.sqrt() / TAU_MIN_S * (tc / 2.0).sqrt());
    s
}

#[test]
fn allan_reading_recovers_simulated_white_noise_and_the_bias_minimum() {
    let spec = spec();
    let here = Static { position: Geodetic::from_degrees(40.1, -105.15, 1600.0), att_bn: UnitQuaternion::identity() };
    let (dth, dv) = truth::exact_increments(&here, 0.0, DT_S, 2);
    let t0 = GpsTime::from_week_sow(2374, 243000.0).unwrap();
    let mut model = ImuErrorModel::new(&spec, 11).unwrap();
    let n = SECONDS * 100;
    let samples: Vec<ImuSample> = (0..n)
        .map(|k| model.corrupt(&ImuSample::new(t0.add_nanos((k as i64 + 1) * 10_000_000), DT_S, dth, dv).unwrap()))
        .collect();
    let t: Vec<f64> = samples.iter().map(|s| s.t_end.seconds_since(t0)).collect();
    let (g, a) = (&spec.gyro, &spec.accel);
    for axis in 0..3 {
        for (name, inc, white, k_rw) in [
            (
                "gyro",
                samples.iter().map(|s| s.dtheta_rad[axis]).collect::<Vec<_>>(),
                g.arw_rad_per_rts[axis],
                (g.bias_psd_rad2ps3()[axis]).sqrt(),
            ),
            (
                "accel",
                samples.iter().map(|s| s.dv_mps[axis]).collect::<Vec<_>>(),
                a.vrw_mps_per_rts[axis],
                (a.bias_psd_m2ps5()[axis]).sqrt(),
            ),
        ] {
            let x = allan::uniform_integral(&t, DT_S, &inc, DT_S);
            let curve: Vec<AllanPoint> = allan::overlapping_adev(&[&x], DT_S, &allan::octave_clusters(x.len()));
            let r = allan::read_noise(&curve).unwrap();
            // White noise within 3 sigma of the estimator (its relative sigma from the degrees of freedom,
            // about 0.3 % at tau = 1 s over four hours) plus 1 %: the bias random walk adds K^2 tau / 3 to the
            // variance over the fitted taus (0.25-4 s), (tau / tau_min)^2 / 3 relative, below 0.02 %.
            let err = r.white / white - 1.0;
            println!(
                "{name} {axis}: white {:.4e} (true {white:.4e}, {:+.2} %, sigma {:.2} %), minimum {:.4e} at {} s",
                r.white,
                100.0 * err,
                100.0 * r.white_relative_sigma,
                r.bias_instability * allan::FLICKER_FLOOR_FACTOR,
                r.bias_tau_s
            );
            assert!(err.abs() < 3.0 * r.white_relative_sigma + 0.01, "{name} {axis}: {err}");
            // The minimum: 2 N K / sqrt(3) in variance. The octave grid samples within a factor sqrt(2) of
            // the true tau_min, where the curve is at most 6 % above it in variance (3 % in deviation);
            // the estimator's sigma at tau ~ 200 s over four hours: about 1 / sqrt(2 * 1.5 * 14400 / 200) = 7 %.
            let want = (2.0 * white * k_rw / 3f64.sqrt()).sqrt();
            let min = curve.iter().find(|p| p.tau_s == r.bias_tau_s).unwrap();
            let got = r.bias_instability * allan::FLICKER_FLOOR_FACTOR;
            assert!(r.bias_floor_reached, "{name} {axis}: the minimum at 200 s lies inside four hours");
            assert!(
                (got / want - 1.0).abs() < 3.0 * min.relative_sigma() + 0.03,
                "{name} {axis}: minimum {got:.3e} against {want:.3e}"
            );
            assert!((r.bias_tau_s / TAU_MIN_S).ln().abs() <= 4f64.ln() + 1e-9, "{name} {axis}: tau {}", r.bias_tau_s);
        }
    }
}
