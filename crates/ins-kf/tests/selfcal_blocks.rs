//! The self-calibration blocks: the 21-state set, the scale-factor blocks and the parameter corrections.

use ins_core::{Euler, ImuCompensation, NavState};
use ins_kf::{
    AuxParams, BlockId, CorrectionTarget, ErrorModel, LayoutConfig, MatrixBlock, ParamBlock, StateBlock, StateLayout,
    StateSet,
};
use nalgebra::{UnitQuaternion, Vector3};

fn cfg() -> LayoutConfig {
    let rc = ErrorModel::random_constant;
    LayoutConfig {
        position_sigma_m: 1.0,
        velocity_sigma_mps: 0.1,
        attitude_sigma_rad: Vector3::repeat(0.01),
        arw_psd_rad2ps: Vector3::repeat(1e-8),
        vrw_psd_m2ps3: Vector3::repeat(1e-6),
        gyro_bias: rc(1e-4).into(),
        accel_bias: rc(1e-2).into(),
        gyro_z_column: rc(1e-3),
        gyro_scale: rc(1.5e-3),
        accel_scale: rc(2e-3),
    }
}

#[test]
fn the_21_state_set_is_the_15_plus_both_scale_diagonals() {
    let l = StateLayout::standard(StateSet::Scale21, &cfg()).unwrap();
    assert_eq!(l.dim(), 21);
    let ids: Vec<_> = l.slots().iter().map(|s| s.block.id()).collect();
    assert_eq!(&ids[5..], &[BlockId::GyroScale, BlockId::AccelScale]);
    assert_eq!(l.range(BlockId::AccelScale), Some((18, 3)));
    let prior = l.slot(BlockId::AccelScale).unwrap().block.prior_sigma();
    assert_eq!(prior, vec![2e-3; 3]);
}

#[test]
fn scale_blocks_are_the_diagonals_and_their_correction_adds_to_them() {
    let g = MatrixBlock::gyro_scale(ErrorModel::random_constant(1e-3)).unwrap();
    assert_eq!(g.elements(), &[(0, 0), (1, 1), (2, 2)]);
    let mut out = [Vector3::zeros(); 3];
    g.sensor_jacobian(&Vector3::new(0.1, -0.2, 0.3), &mut out);
    // d(dw)/d(dM_ii) = e_i w_i
    assert_eq!(out[1], Vector3::new(0.0, -0.2, 0.0));
    let mut nav = NavState::from_geodetic(
        ins_core::GpsTime::from_week_sow(1485, 0.0).unwrap(),
        &ins_core::Geodetic::from_degrees(45.0, 7.0, 0.0),
        &Vector3::zeros(),
        &Euler::default(),
    );
    let mut imu = ImuCompensation::default();
    let mut aux = AuxParams::default();
    let a = MatrixBlock::accel_scale(ErrorModel::random_constant(1e-3)).unwrap();
    a.apply_correction(&[1e-3, 2e-3, -3e-3], &mut CorrectionTarget { nav: &mut nav, imu: &mut imu, aux: &mut aux })
        .unwrap();
    assert_eq!(imu.accel_matrix.diagonal(), Vector3::new(1e-3, 2e-3, -3e-3));
    assert_eq!(imu.gyro_matrix.diagonal(), Vector3::zeros());
}

#[test]
fn parameter_corrections_subtract_the_error_and_the_mounting_composes_it() {
    let nav0 = NavState::from_geodetic(
        ins_core::GpsTime::from_week_sow(1485, 0.0).unwrap(),
        &ins_core::Geodetic::from_degrees(45.0, 7.0, 0.0),
        &Vector3::zeros(),
        &Euler::default(),
    );
    let deg = std::f64::consts::PI / 180.0;
    let truth_vb = Euler::new(0.5 * deg, 2.0 * deg, -2.0 * deg).to_quaternion();
    // An estimate with a known mounting error mu (vehicle frame, left of C_b^v): C_hat_b^v = exp(mu) C_b^v.
    let mu = Vector3::new(0.01, -0.02, 0.03);
    let est_bv = UnitQuaternion::from_scaled_axis(mu) * truth_vb.inverse();
    let mut aux = AuxParams {
        mounting_vb: est_bv.inverse(),
        wheel_lever_arm_b_m: Vector3::new(-1.0, 0.1, 0.4),
        wheel_latency_s: 0.35,
        time_offset_s: 0.02,
        ..AuxParams::default()
    };
    let (mut nav, mut imu) = (nav0, ImuCompensation::default());
    let mut t = CorrectionTarget { nav: &mut nav, imu: &mut imu, aux: &mut aux };
    let rc = ErrorModel::random_constant;
    ParamBlock::mounting(rc(0.05)).unwrap().apply_correction(mu.as_slice(), &mut t).unwrap();
    ParamBlock::wheel_lever_arm(rc(0.1)).unwrap().apply_correction(&[0.1, 0.1, -0.1], &mut t).unwrap();
    ParamBlock::wheel_latency(rc(0.1)).unwrap().apply_correction(&[0.3], &mut t).unwrap();
    ParamBlock::time_offset(rc(0.1)).unwrap().apply_correction(&[-0.04], &mut t).unwrap();
    // The correction by the whole error lands on the truth (rotation to rounding, 1e-15 rad).
    assert!(aux.mounting_vb.angle_to(&truth_vb) < 1e-12);
    assert!((aux.wheel_lever_arm_b_m - Vector3::new(-1.1, 0.0, 0.5)).norm() < 1e-15);
    assert!((aux.wheel_latency_s - 0.05).abs() < 1e-15);
    assert!((aux.time_offset_s - 0.06).abs() < 1e-15);
    assert_eq!(ParamBlock::mounting(rc(0.05)).unwrap().dim(), 3);
    assert_eq!(ParamBlock::wheel_latency(rc(0.05)).unwrap().id(), BlockId::WheelLatency);
}
