//! Every model's analytic Jacobian against finite differences, through the testing kit: for each state of
//! a 22-state layout (18 states, lever arm, odometer scale) the estimate is moved by +-h through the
//! blocks' own closed-loop corrections and the change of the innovation compared with the model's column
//! (columns the model does not emit must be zero numerically too). Random states anywhere on and above
//! the Earth (poles included, -10 km to 1000 km), attitudes uniform on SO(3) and near gimbal lock, rates
//! and sensor biases (proptest).
//!
//! Steps and tolerances are the kit's ([`ins_testkit::default_step`]): 1e-5 absolute plus 1e-5 relative,
//! five times the worst truncation/rounding error of the steps on ECEF-valued rows. ZARU's rows are rates of
//! ~1e-3 rad/s, so its absolute tolerance is 1e-9 (its entries are 0 or 1 and rounding at that scale is
//! 1e-13).

use std::sync::Arc;

use gnss_obs::{FixPosition, GnssPosition, GnssVelocity, MeasurementModel, Nhc, WheelSpeed, Zaru, Zupt};
use ins_kf::{ErrorModel, LayoutConfig, ParamBlock, StateLayout, StateSet};
use ins_testkit::strategies::{self, Attitudes};
use ins_testkit::{CheckPoint, JacobianChecker, Tolerance};
use nalgebra::Vector3;
use proptest::prelude::*;

fn layout() -> StateLayout {
    let cfg = LayoutConfig {
        position_sigma_m: 1.0,
        velocity_sigma_mps: 0.1,
        attitude_sigma_rad: Vector3::repeat(0.01),
        arw_psd_rad2ps: Vector3::repeat(1e-8),
        vrw_psd_m2ps3: Vector3::repeat(1e-6),
        gyro_bias: ErrorModel::random_constant(1e-4).into(),
        accel_bias: ErrorModel::random_constant(1e-2).into(),
        gyro_z_column: ErrorModel::random_constant(1e-3),
        gyro_scale: ErrorModel::random_constant(1e-3),
        accel_scale: ErrorModel::random_constant(1e-3),
    };
    let mut blocks = cfg.blocks(StateSet::ZColumn18).unwrap();
    blocks.push(Arc::new(ParamBlock::lever_arm(ErrorModel::random_constant(0.1)).unwrap()));
    blocks.push(Arc::new(ParamBlock::odometer_scale(ErrorModel::random_constant(0.01)).unwrap()));
    StateLayout::new(blocks).unwrap()
}

/// Car-to-aircraft speeds, rates up to 1 rad/s; one case in four near gimbal lock.
fn points(max_rate_radps: f64) -> impl Strategy<Value = CheckPoint> {
    prop_oneof![
        3 => strategies::check_point(layout(), 40.0, Attitudes::Uniform, max_rate_radps),
        1 => strategies::check_point(layout(), 40.0, Attitudes::NearGimbalLock(1e-3), max_rate_radps),
    ]
}

fn check(model: &dyn MeasurementModel, p: &CheckPoint, tol: Tolerance) -> Result<(), TestCaseError> {
    let report =
        JacobianChecker::new().with_tolerance(tol).check(model, p).map_err(|e| TestCaseError::fail(e.to_string()))?;
    report.ensure().map_err(TestCaseError::fail)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn gnss_position(p in points(1.0), offset in strategies::vector3(3.0)) {
        let fix = FixPosition::Ecef(p.nav.pos_e_m + offset);
        let model = GnssPosition::new(fix, Vector3::new(0.02, 0.02, 0.05), p.aux.lever_arm_b_m).unwrap();
        check(&model, &p, Tolerance::default())?;
    }

    #[test]
    fn gnss_velocity(p in points(1.0)) {
        let model = GnssVelocity::new(Vector3::zeros(), Vector3::new(0.05, 0.05, 0.1), p.aux.lever_arm_b_m, Vector3::zeros()).unwrap();
        check(&model, &p, Tolerance::default())?;
    }

    #[test]
    fn wheel_speed(p in points(1.0), l in strategies::vector3(3.0)) {
        let model = WheelSpeed::new(10.0, 0.05, l, Vector3::zeros()).unwrap();
        check(&model, &p, Tolerance::default())?;
    }

    #[test]
    fn nhc(p in points(1.0), l in strategies::vector3(3.0)) {
        let model = Nhc::new(0.1, 0.05, l, Vector3::zeros()).unwrap();
        check(&model, &p, Tolerance::default())?;
    }

    #[test]
    fn zupt_zaru(p in points(1e-3)) {
        check(&Zupt::new(0.01).unwrap(), &p, Tolerance::default())?;
        let zaru = Zaru::new(Vector3::zeros(), 1e-5).unwrap();
        check(&zaru, &p, Tolerance { abs: 1e-9, rel: 1e-5 })?;
    }
}
