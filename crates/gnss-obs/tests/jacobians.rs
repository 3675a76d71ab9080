//! Finite-difference checks of every model's analytic Jacobian against its own measurement function.
//!
//! Each block is perturbed the way the error state is defined (`x_hat = x + dx`, attitude
//! `C_hat = exp([psi x]) C`), central differences, over random states (proptest).

use gnss_obs::{
    FixPosition, GnssPosition, GnssVelocity, GyroBlocks, LeverArmBlock, Nhc, OdometerScaleBlock, WheelSpeed, Zaru, Zupt,
};
use ins_core::{Euler, Geodetic, GpsTime, NavState};
use ins_kf::BlockId;
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3};
use proptest::prelude::*;

/// A random navigation state anywhere below 80 deg latitude, at car-to-aircraft speeds.
fn nav_strategy() -> impl Strategy<Value = NavState> {
    (
        -80.0..80.0f64,
        -180.0..180.0f64,
        -100.0..5000.0f64,
        prop::array::uniform3(-40.0..40.0f64),
        prop::array::uniform3(-3.0..3.0f64),
    )
        .prop_map(|(lat, lon, h, v, e)| {
            let t = GpsTime::from_week_sow(1485, 152143.0).unwrap();
            NavState::from_geodetic(
                t,
                &Geodetic::from_degrees(lat, lon, h),
                &Vector3::from(v),
                &Euler::new(e[0] * 0.5, e[1] * 0.4, e[2]),
            )
        })
}

fn v3(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-range..range).prop_map(Vector3::from)
}

/// Apply a perturbation of a navigation block.
fn perturb(nav: &NavState, block: BlockId, dx: &Vector3<f64>) -> NavState {
    let mut n = *nav;
    match block {
        BlockId::Position => n.pos_e_m += dx,
        BlockId::Velocity => n.vel_e_mps += dx,
        BlockId::Attitude => n.att_be = UnitQuaternion::from_scaled_axis(*dx) * nav.att_be,
        _ => {}
    }
    n
}

/// Compare the analytic columns of `block` (zero when absent) with central differences of `f`.
fn check_block(
    jac: &[(BlockId, DMatrix<f64>)],
    block: BlockId,
    dim: usize,
    step: f64,
    tol: f64,
    f: impl Fn(&DVector<f64>) -> DVector<f64>,
) -> Result<(), TestCaseError> {
    let rows = f(&DVector::zeros(dim)).len();
    let analytic = jac.iter().find(|(b, _)| *b == block).map(|(_, m)| m.clone()).unwrap_or(DMatrix::zeros(rows, dim));
    prop_assert_eq!(analytic.shape(), (rows, dim), "block {:?}", block);
    for j in 0..dim {
        let mut e = DVector::zeros(dim);
        e[j] = step;
        let fd = (f(&e) - f(&-e.clone())) / (2.0 * step);
        for i in 0..rows {
            let a = analytic[(i, j)];
            prop_assert!(
                (fd[i] - a).abs() <= tol * (1.0 + a.abs()),
                "{:?} ({},{}): analytic {} fd {}",
                block,
                i,
                j,
                a,
                fd[i]
            );
        }
    }
    Ok(())
}

fn v(d: &DVector<f64>) -> Vector3<f64> {
    Vector3::new(d[0], d[1], d[2])
}

// Steps and tolerances: steps of 1e-2 m (position), 1e-3 m (lever arm) and 1e-3 rad (attitude) keep the
// truncation error of the central difference (second order in the step) below 1e-6 relative, and the
// rounding error of an ECEF-valued h (1e7 m * 2e-16 / 1e-3) at 2e-6: a 1e-5 relative tolerance covers both.
const TOL: f64 = 1e-5;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn gnss_position(nav in nav_strategy(), l in v3(3.0)) {
        let fix = FixPosition::Ecef(nav.pos_e_m + Vector3::new(1.0, -2.0, 0.5));
        let model = |l: Vector3<f64>| GnssPosition::new(fix, Vector3::new(0.02, 0.02, 0.05), l).unwrap().with_lever_arm_block(LeverArmBlock::Estimated);
        let jac = model(l).jacobian(&nav);
        let h = |n: &NavState, l: Vector3<f64>| DVector::from_column_slice(model(l).predict(n).as_slice());
        for (b, step) in [(BlockId::Position, 1e-2), (BlockId::Velocity, 1e-3), (BlockId::Attitude, 1e-3)] {
            check_block(&jac, b, 3, step, TOL, |d| h(&perturb(&nav, b, &v(d)), l))?;
        }
        check_block(&jac, BlockId::LeverArm, 3, 1e-3, TOL, |d| h(&nav, l + v(d)))?;
    }

    #[test]
    fn gnss_velocity(nav in nav_strategy(), l in v3(3.0), w in v3(1.0)) {
        let model = |l: Vector3<f64>, w: Vector3<f64>| GnssVelocity::new(Vector3::zeros(), Vector3::new(0.05, 0.05, 0.1), l, w)
            .unwrap().with_lever_arm_block(LeverArmBlock::Estimated).with_gyro_blocks(GyroBlocks::BiasAndZColumn);
        let jac = model(l, w).jacobian(&nav);
        let h = |n: &NavState, l, w| DVector::from_column_slice(model(l, w).predict(n).as_slice());
        for (b, step) in [(BlockId::Position, 1e-2), (BlockId::Velocity, 1e-3), (BlockId::Attitude, 1e-3)] {
            check_block(&jac, b, 3, step, TOL, |d| h(&perturb(&nav, b, &v(d)), l, w))?;
        }
        check_block(&jac, BlockId::LeverArm, 3, 1e-3, TOL, |d| h(&nav, l + v(d), w))?;
        check_block(&jac, BlockId::GyroBias, 3, 1e-6, TOL, |d| h(&nav, l, w + v(d)))?;
        // the z column of M_g: w_hat = (I + dM) w with dM = [0 0 d] (third column)
        check_block(&jac, BlockId::GyroZColumn, 3, 1e-6, TOL, |d| h(&nav, l, w + v(d) * w.z))?;
    }

    #[test]
    fn wheel_speed(nav in nav_strategy(), l in v3(3.0), w in v3(1.0), s in -0.05..0.05f64) {
        let model = |w: Vector3<f64>, s: f64| WheelSpeed::new(10.0, 0.05, l, w).unwrap()
            .with_odometer_scale(s, OdometerScaleBlock::Estimated).unwrap().with_gyro_blocks(GyroBlocks::BiasAndZColumn);
        let jac = model(w, s).jacobian(&nav);
        let h = |n: &NavState, w, s| DVector::from_element(1, model(w, s).predict(n));
        for (b, step) in [(BlockId::Position, 1e-2), (BlockId::Velocity, 1e-3), (BlockId::Attitude, 1e-3)] {
            check_block(&jac, b, 3, step, TOL, |d| h(&perturb(&nav, b, &v(d)), w, s))?;
        }
        check_block(&jac, BlockId::GyroBias, 3, 1e-6, TOL, |d| h(&nav, w + v(d), s))?;
        check_block(&jac, BlockId::GyroZColumn, 3, 1e-6, TOL, |d| h(&nav, w + v(d) * w.z, s))?;
        check_block(&jac, BlockId::OdometerScale, 1, 1e-6, TOL, |d| h(&nav, w, s + d[0]))?;
    }

    #[test]
    fn nhc(nav in nav_strategy(), l in v3(3.0), w in v3(1.0)) {
        let model = |w: Vector3<f64>| Nhc::new(0.1, 0.05, l, w).unwrap().with_gyro_blocks(GyroBlocks::BiasAndZColumn);
        let jac = model(w).jacobian(&nav);
        let h = |n: &NavState, w| DVector::from_column_slice(model(w).predict(n).as_slice());
        for (b, step) in [(BlockId::Position, 1e-2), (BlockId::Velocity, 1e-3), (BlockId::Attitude, 1e-3)] {
            check_block(&jac, b, 3, step, TOL, |d| h(&perturb(&nav, b, &v(d)), w))?;
        }
        check_block(&jac, BlockId::GyroBias, 3, 1e-6, TOL, |d| h(&nav, w + v(d)))?;
        check_block(&jac, BlockId::GyroZColumn, 3, 1e-6, TOL, |d| h(&nav, w + v(d) * w.z))?;
    }

    #[test]
    fn zupt_zaru(nav in nav_strategy(), w in v3(1e-3)) {
        let zupt = Zupt::new(0.01).unwrap();
        let jac = zupt.jacobian(&nav);
        for (b, step) in [(BlockId::Position, 1e-2), (BlockId::Velocity, 1e-3), (BlockId::Attitude, 1e-3)] {
            check_block(&jac, b, 3, step, TOL, |d| DVector::from_column_slice(zupt.predict(&perturb(&nav, b, &v(d))).as_slice()))?;
        }
        let zaru = |w: Vector3<f64>| Zaru::new(w, 1e-5).unwrap().with_gyro_blocks(GyroBlocks::BiasAndZColumn);
        let jac = zaru(w).jacobian(&nav);
        let h = |n: &NavState, w| DVector::from_column_slice(zaru(w).predict(n).as_slice());
        // rates are ~1e-4 rad/s here: tighter absolute tolerance
        for (b, step) in [(BlockId::Position, 1e-2), (BlockId::Velocity, 1e-3), (BlockId::Attitude, 1e-3)] {
            check_block(&jac, b, 3, step, 1e-9, |d| h(&perturb(&nav, b, &v(d)), w))?;
        }
        check_block(&jac, BlockId::GyroBias, 3, 1e-6, 1e-9, |d| h(&nav, w + v(d)))?;
        check_block(&jac, BlockId::GyroZColumn, 3, 1e-6, 1e-9, |d| h(&nav, w + v(d) * w.z))?;
    }
}
