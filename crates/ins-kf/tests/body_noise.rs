//! Per-axis IMU white noise: the attitude and velocity errors are ECEF-resolved, so gyro and accelerometer
//! noise with a different density on each body axis enters them as `C_b^e diag(q) C_e^b`, a full block that
//! turns with the vehicle.
//!
//! - Property: with three equal densities the full-block path gives the isotropic numbers (the block itself
//!   is `q I` for every attitude, and a filter pushed onto the full-block path agrees with the diagonal one).
//! - Monte Carlo: per-axis white noise added to the increments of a turning car, mechanized by ins-core;
//!   the sample covariance of the true attitude and velocity errors after 2 s matches the filter's
//!   propagated covariance within its sampling bound, and the isotropic model with the mean density does
//!   not (so the test can tell).
use ins_core::truth::{self, Trajectory, TurnTrajectory};
use ins_core::{Geodetic, GpsTime, ImuSample, Mechanizer, NavState};
use ins_kf::{
    ErrorModel, ErrorStateFilter, FilterConfig, LayoutConfig, PropagationInterval, StateLayout, StateSet,
    body_noise_ecef,
};
use nalgebra::{DMatrix, Matrix3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

const DEG: f64 = std::f64::consts::PI / 180.0;
const DT_S: f64 = 0.01;

fn layout(arw_psd_rad2ps: Vector3<f64>, vrw_psd_m2ps3: Vector3<f64>) -> StateLayout {
    // Priors far below the noise accumulated over the test (1e-9 against 1e-4 rad and 1e-3 m/s).
    let tiny = ErrorModel::random_constant(1e-9);
    let c = LayoutConfig {
        position_sigma_m: 1e-9,
        velocity_sigma_mps: 1e-9,
        attitude_sigma_rad: Vector3::repeat(1e-9),
        arw_psd_rad2ps,
        vrw_psd_m2ps3,
        gyro_bias: tiny.into(),
        accel_bias: tiny.into(),
        gyro_z_column: tiny,
        gyro_scale: tiny,
        accel_scale: tiny,
    };
    StateLayout::standard(StateSet::Nav9, &c).unwrap()
}

fn car(turn_rate_radps: f64, heading0_rad: f64) -> TurnTrajectory {
    TurnTrajectory {
        origin: Geodetic::from_degrees(51.08, -114.13, 1100.0),
        speed0_mps: 10.0,
        accel_mps2: 0.5,
        heading0_rad,
        turn_rate_radps,
    }
}

fn start_time() -> GpsTime {
    GpsTime::from_week_sow(2000, 3000.0).unwrap()
}

fn nav_at(traj: &TurnTrajectory, t_s: f64) -> NavState {
    let p = traj.at(t_s);
    NavState { time: start_time().add_seconds(t_s), pos_e_m: p.pos_e_m, vel_e_mps: p.vel_e_mps, att_be: p.att_be }
}

/// The filter's covariance after `steps` IMU steps along the trajectory (propagated every `every_s`).
fn propagated(layout: StateLayout, traj: &TurnTrajectory, steps: usize, every_s: f64) -> DMatrix<f64> {
    let cfg = FilterConfig { propagation: PropagationInterval::Seconds(every_s), dynamics_substep_s: every_s };
    let mut kf = ErrorStateFilter::new(layout, cfg).unwrap();
    for k in 0..steps {
        let t = k as f64 * DT_S;
        let (dth, dv) = truth::exact_increments(traj, t, DT_S, 4);
        let s = ImuSample::new(start_time().add_seconds(t + DT_S), DT_S, dth, dv).unwrap();
        kf.accumulate(&nav_at(traj, t), &s).unwrap();
    }
    kf.propagate_covariance();
    kf.covariance().clone()
}

fn rotation(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    UnitQuaternion::from_euler_angles(roll, pitch, yaw).to_rotation_matrix().into_inner()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// `C diag(q, q, q) C^T = q I` for any attitude (to rounding: 4e-15 relative, the rounding of the
    /// quaternion-built rotation and the products), and for unequal densities the block is the body diagonal seen from ECEF: symmetric, trace
    /// `q_x + q_y + q_z`, `C^T M C = diag(q)`.
    #[test]
    fn block_is_isotropic_for_equal_densities(
        r in -3.2f64..3.2, p in -1.5f64..1.5, y in -3.2f64..3.2,
        q in 1e-12f64..1e-2, qy in 1e-12f64..1e-2, qz in 1e-12f64..1e-2,
    ) {
        let c = rotation(r, p, y);
        let m = body_noise_ecef(&c, &Vector3::repeat(q));
        prop_assert!((m - Matrix3::identity() * q).abs().max() <= 4e-15 * q, "{m}");
        let d = Vector3::new(q, qy, qz);
        let m = body_noise_ecef(&c, &d);
        let scale = d.max();
        prop_assert!((m - m.transpose()).abs().max() <= 4e-15 * scale);
        prop_assert!((m.trace() - d.sum()).abs() <= 4e-15 * scale);
        prop_assert!((c.transpose() * m * c - Matrix3::from_diagonal(&d)).abs().max() <= 4e-15 * scale);
    }

    /// A filter with densities `(q, q, q (1 + 1e-12))` takes the full-block path; after 3 s of a turning,
    /// accelerating car its covariance equals the isotropic filter's (the diagonal path) to 1e-9 relative
    /// (the perturbation is 1e-12; the rest is rounding in 300 rank-three updates).
    #[test]
    fn full_block_path_equals_the_isotropic_one(
        turn in 0.01f64..0.6, heading in -3.0f64..3.0, qg in 1e-12f64..1e-8, qa in 1e-8f64..1e-4,
    ) {
        let traj = car(turn, heading);
        let iso = propagated(layout(Vector3::repeat(qg), Vector3::repeat(qa)), &traj, 300, 1.0);
        let nudge = Vector3::new(1.0, 1.0, 1.0 + 1e-12);
        let full = propagated(layout(Vector3::repeat(qg).component_mul(&nudge), Vector3::repeat(qa).component_mul(&nudge)), &traj, 300, 1.0);
        for i in 0..9 {
            for j in 0..9 {
                let s = (iso[(i, i)] * iso[(j, j)]).sqrt();
                prop_assert!((iso[(i, j)] - full[(i, j)]).abs() <= 1e-9 * s, "({i},{j}): {} vs {}", iso[(i, j)], full[(i, j)]);
            }
        }
    }
}

/// The Monte Carlo of the discretised noise. 3000 runs of 2 s of a car turning at 0.5 rad/s (1 rad of
/// heading change, so the body axes sweep through ECEF), 100 Hz; each run adds independent white noise to
/// the exact increments, `dtheta += sqrt(q_g dt) n`, `dv += sqrt(q_a dt) n` per body axis, with a tenfold
/// spread between axes, and is mechanized by ins-core from the true start. The true errors (estimate minus
/// truth: `dv`, and `psi` from `C_hat C^T = exp([psi x])`) are compared with the filter's covariance
/// propagated every 0.1 s (where the trapezoid's `F Q F^T T^3` overstatement is 1e-3 of the velocity
/// variance at these densities).
///
/// Bound: for zero-mean Gaussian errors the sample covariance `S_ij = sum x_i x_j / N` has standard
/// deviation `sqrt((P_ii P_jj + P_ij^2) / N)`; every attitude and velocity element must be within 4 of
/// them (21 elements: a false alarm below 1e-3 for a correct model).
#[test]
fn monte_carlo_covariance_matches_the_per_axis_noise() {
    const RUNS: usize = 3000;
    const STEPS: usize = 200;
    let traj = car(0.5, 0.3);
    let arw = Vector3::new(0.5, 5.0, 1.5) * DEG / 60.0; // rad/sqrt(s): 0.5 / 5 / 1.5 deg/sqrt(h)
    let vrw = Vector3::new(1.5, 0.15, 0.5) / 60.0; // (m/s)/sqrt(s): 1.5 / 0.15 / 0.5 (m/s)/sqrt(h)
    let (qg, qa) = (arw.component_mul(&arw), vrw.component_mul(&vrw));
    let p = propagated(layout(qg, qa), &traj, STEPS, 0.1);
    let mean = |q: &Vector3<f64>| Vector3::repeat(q.mean());
    let p_iso = propagated(layout(mean(&qg), mean(&qa)), &traj, STEPS, 0.1);

    let increments: Vec<_> = (0..STEPS).map(|k| truth::exact_increments(&traj, k as f64 * DT_S, DT_S, 4)).collect();
    let end = traj.at(STEPS as f64 * DT_S);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let n3 = |rng: &mut ChaCha8Rng| {
        Vector3::new(rng.sample::<f64, _>(StandardNormal), rng.sample(StandardNormal), rng.sample(StandardNormal))
    };
    let (sg, sa) = (arw * DT_S.sqrt(), vrw * DT_S.sqrt());
    let mut s = DMatrix::<f64>::zeros(6, 6);
    for _ in 0..RUNS {
        let mut ins = Mechanizer::new(nav_at(&traj, 0.0)).unwrap();
        for (k, (dth, dv)) in increments.iter().enumerate() {
            let dth = dth + sg.component_mul(&n3(&mut rng));
            let dv = dv + sa.component_mul(&n3(&mut rng));
            let t = start_time().add_seconds((k + 1) as f64 * DT_S);
            ins.step(&ImuSample::new(t, DT_S, dth, dv).unwrap()).unwrap();
        }
        let x = ins.state();
        let dv = x.vel_e_mps - end.vel_e_mps;
        let psi = (x.att_be * end.att_be.inverse()).scaled_axis();
        let e = [dv.x, dv.y, dv.z, psi.x, psi.y, psi.z];
        for i in 0..6 {
            for j in 0..6 {
                s[(i, j)] += e[i] * e[j] / RUNS as f64;
            }
        }
    }
    // The filter's velocity (3..6) and attitude (6..9) states.
    let worst = |p: &DMatrix<f64>| {
        let mut worst: f64 = 0.0;
        for i in 0..6 {
            for j in 0..=i {
                let (a, b) = (i + 3, j + 3);
                let sd = ((p[(a, a)] * p[(b, b)] + p[(a, b)].powi(2)) / RUNS as f64).sqrt();
                worst = worst.max((s[(i, j)] - p[(a, b)]).abs() / sd);
            }
        }
        worst
    };
    let (w, w_iso) = (worst(&p), worst(&p_iso));
    println!("worst deviation in sampling sigmas: per-axis model {w:.2}, isotropic mean model {w_iso:.1}");
    for (name, i) in [("vel x", 3), ("vel y", 4), ("vel z", 5), ("psi x", 6), ("psi y", 7), ("psi z", 8)] {
        println!(
            "{name}: Monte Carlo sigma {:.4e}, per-axis {:.4e}, isotropic {:.4e}",
            s[(i - 3, i - 3)].sqrt(),
            p[(i, i)].sqrt(),
            p_iso[(i, i)].sqrt()
        );
    }
    assert!(w < 4.0, "the per-axis covariance is {w:.2} sampling sigmas off the Monte Carlo");
    assert!(w_iso > 8.0, "the isotropic model should be far off ({w_iso:.1} sampling sigmas)");
}
