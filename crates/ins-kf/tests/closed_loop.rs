//! The closed loop: a correction subtracts the estimate per the convention, and the corrected solution
//! equals the uncorrected one minus the estimated error, to second order, also after mechanizing on.
use ins_core::attitude::rotation_from_vector;
use ins_core::truth::{self, Trajectory, TurnTrajectory};
use ins_core::{Geodetic, GpsTime, ImuCompensation, ImuSample, Mechanizer, NavState, skew};
use ins_kf::{
    AuxParams, BlockId, ErrorModel, ErrorStateFilter, FilterConfig, Gate, LayoutConfig, Measurement,
    PropagationInterval, StateLayout, StateSet,
};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

fn layout18() -> StateLayout {
    let deg = std::f64::consts::PI / 180.0;
    let cfg = LayoutConfig {
        position_sigma_m: 5.0,
        velocity_sigma_mps: 0.5,
        attitude_sigma_rad: Vector3::new(2.0, 2.0, 10.0) * deg,
        arw_psd_rad2ps: Vector3::repeat(0.0),
        vrw_psd_m2ps3: Vector3::repeat(0.0),
        gyro_bias: ErrorModel::random_constant(100.0 * deg / 3600.0).into(),
        accel_bias: ErrorModel::random_constant(0.05).into(),
        gyro_z_column: ErrorModel::random_constant(5e-3),
        gyro_scale: ErrorModel::random_constant(1e-3),
        accel_scale: ErrorModel::random_constant(1e-3),
    };
    StateLayout::standard(StateSet::ZColumn18, &cfg).unwrap()
}

/// A filter whose error estimate is (almost exactly) `e`: one 18-row update measuring every state
/// directly with negligible noise.
fn filter_with_estimate(e: &DVector<f64>) -> ErrorStateFilter {
    let fc = FilterConfig { propagation: PropagationInterval::Manual, ..FilterConfig::default() };
    let mut kf = ErrorStateFilter::new(layout18(), fc).unwrap();
    let ids = [
        BlockId::Position,
        BlockId::Velocity,
        BlockId::Attitude,
        BlockId::GyroBias,
        BlockId::AccelBias,
        BlockId::GyroZColumn,
    ];
    let jacobian = ids
        .iter()
        .enumerate()
        .map(|(k, id)| {
            let mut h = DMatrix::zeros(18, 3);
            h.view_mut((3 * k, 0), (3, 3)).fill_diagonal(1.0);
            (*id, h)
        })
        .collect();
    let sig2 = DVector::from_fn(18, |i, _| kf.covariance()[(i, i)]);
    let m = Measurement {
        label: "all",
        innovation: e.clone(),
        jacobian,
        noise_cov: DMatrix::from_diagonal(&(sig2 * 1e-14)),
    };
    kf.update(&m, Gate::None).unwrap();
    kf
}

fn error_vector(scale: f64) -> DVector<f64> {
    let deg = std::f64::consts::PI / 180.0;
    let v = [
        3.0,
        -2.0,
        4.0, // m
        0.3,
        -0.2,
        0.1, // m/s
        1.0 * deg,
        -0.5 * deg,
        3.0 * deg, // rad
        50.0 * deg / 3600.0,
        -30.0 * deg / 3600.0,
        80.0 * deg / 3600.0, // rad/s
        0.02,
        -0.03,
        0.01, // m/s^2
        2e-3,
        -1e-3,
        3e-3, // 1
    ];
    DVector::from_column_slice(&v) * scale
}

fn nav_error(a: &NavState, b: &NavState) -> DVector<f64> {
    let dr = a.pos_e_m - b.pos_e_m;
    let dv = a.vel_e_mps - b.vel_e_mps;
    let psi = (a.att_be * b.att_be.inverse()).scaled_axis();
    DVector::from_column_slice(&[dr.x, dr.y, dr.z, dv.x, dv.y, dv.z, psi.x, psi.y, psi.z])
}

#[test]
fn correction_subtracts_the_estimate_and_resets_with_the_attitude_jacobian() {
    let e = error_vector(1.0);
    let mut kf = filter_with_estimate(&e);
    let dx = kf.error_state().clone();
    assert!((&dx - &e).norm() < 1e-6 * e.norm());
    let p = kf.covariance().clone();
    let traj = TurnTrajectory {
        origin: Geodetic::from_degrees(45.0, 10.0, 200.0),
        speed0_mps: 15.0,
        accel_mps2: 0.5,
        heading0_rad: 1.0,
        turn_rate_radps: 0.1,
    };
    let tp = traj.at(0.0);
    let t0 = GpsTime::from_week_sow(2000, 0.0).unwrap();
    let nav_hat = NavState { time: t0, pos_e_m: tp.pos_e_m, vel_e_mps: tp.vel_e_mps, att_be: tp.att_be };
    let imu_hat = ImuCompensation::default();
    let (mut nav, mut imu, mut aux) = (nav_hat, imu_hat, AuxParams::default());
    kf.apply_correction(&mut nav, &mut imu, &mut aux).unwrap();

    let v3 = |o: usize| Vector3::new(dx[o], dx[o + 1], dx[o + 2]);
    assert!((nav.pos_e_m - (nav_hat.pos_e_m - v3(0))).norm() < 1e-9);
    assert!((nav.vel_e_mps - (nav_hat.vel_e_mps - v3(3))).norm() < 1e-12);
    // C = (I - [psi x]) C_hat to second order: the exact rotation exp(-[psi x]) C_hat.
    let c_hat = nav_hat.att_be.to_rotation_matrix().into_inner();
    let c = nav.att_be.to_rotation_matrix().into_inner();
    let first = (Matrix3::identity() - skew(&v3(6))) * c_hat;
    assert!((c - first).norm() < v3(6).norm_squared(), "second-order agreement");
    let second = (Matrix3::identity() - skew(&v3(6)) + 0.5 * skew(&v3(6)) * skew(&v3(6))) * c_hat;
    assert!((c - second).norm() < v3(6).norm().powi(3));
    assert!((imu.gyro_bias_radps - v3(9)).norm() < 1e-15);
    assert!((imu.accel_bias_mps2 - v3(12)).norm() < 1e-15);
    assert!((imu.gyro_matrix.column(2) - v3(15)).norm() < 1e-15);
    assert!(kf.error_state().iter().all(|x| *x == 0.0));
    // Covariance: J P J^T with J = I except I - [psi x] / 2 on the attitude block.
    let mut j = DMatrix::<f64>::identity(18, 18);
    j.view_mut((6, 6), (3, 3)).copy_from(&(Matrix3::identity() - 0.5 * skew(&v3(6))));
    let want = &j * &p * j.transpose();
    assert!((kf.covariance() - &want).abs().max() < 1e-12 * want.abs().max());
}

/// The reset Jacobian: with the true error `psi` and the correction `psi_hat`, the remaining error is
/// `(I - [psi_hat x] / 2) psi - psi_hat` to second order (BCH). The residual must scale with the cube.
#[test]
fn attitude_reset_jacobian_is_second_order_exact() {
    let mut worst = Vec::new();
    for scale in [1e-2, 5e-3] {
        let psi = Vector3::new(0.7, -1.1, 2.0) * scale;
        let psi_hat = Vector3::new(0.9, -0.8, 1.7) * scale;
        let c = rotation_from_vector(&Vector3::new(0.3, 0.2, -1.0));
        let c_hat = rotation_from_vector(&psi) * c;
        let c_new = rotation_from_vector(&(-psi_hat)) * c_hat;
        let remaining = (c_new * c.inverse()).scaled_axis();
        let predicted = (Matrix3::identity() - 0.5 * skew(&psi_hat)) * psi - psi_hat;
        worst.push((remaining - predicted).norm());
        assert!((remaining - predicted).norm() < 3.0 * scale.powi(3) * 8.0);
    }
    // Halving the errors divides the residual by ~8: third order.
    assert!(worst[0] / worst[1] > 6.0, "{worst:?}");
}

/// Mechanize the uncorrected and the corrected solution for 1 s through a turn with the same raw IMU data;
/// their difference must be `Phi dx` (the filter's own transition along the uncorrected path) to second
/// order: the residual shrinks fourfold when `dx` is halved.
#[test]
fn corrected_solution_is_uncorrected_minus_propagated_estimate_to_second_order() {
    let traj = TurnTrajectory {
        origin: Geodetic::from_degrees(-33.0, 151.0, 50.0),
        speed0_mps: 20.0,
        accel_mps2: -0.5,
        heading0_rad: -2.0,
        turn_rate_radps: 0.15,
    };
    let t0 = GpsTime::from_week_sow(2000, 0.0).unwrap();
    let tp = traj.at(0.0);
    let nav_hat = NavState { time: t0, pos_e_m: tp.pos_e_m, vel_e_mps: tp.vel_e_mps, att_be: tp.att_be };
    let raw: Vec<ImuSample> = (0..100)
        .map(|k| {
            let (dth, dv) = truth::exact_increments(&traj, k as f64 * 0.01, 0.01, 4);
            ImuSample::new(t0.add_nanos((k + 1) * 10_000_000), 0.01, dth, dv).unwrap()
        })
        .collect();
    let mut residuals = Vec::new();
    for scale in [0.2, 0.1] {
        let e = error_vector(scale);
        let mut kf = filter_with_estimate(&e);
        let dx = kf.error_state().clone();
        let (mut nav_c, mut imu_c, mut aux) = (nav_hat, ImuCompensation::default(), AuxParams::default());
        kf.apply_correction(&mut nav_c, &mut imu_c, &mut aux).unwrap();
        // Uncorrected path, with the filter accumulating its transition along it.
        let imu_u = ImuCompensation::default();
        let mut a = Mechanizer::new(nav_hat).unwrap();
        let mut b = Mechanizer::new(nav_c).unwrap();
        for s in &raw {
            let su = imu_u.apply(s);
            kf.accumulate(a.state(), &su).unwrap();
            a.step(&su).unwrap();
            b.step(&imu_c.apply(s)).unwrap();
        }
        let phi = kf.transition();
        let predicted = (&phi * &dx).rows(0, 9).into_owned();
        let actual = nav_error(a.state(), b.state());
        // Relative to the error's size, per group (m, m/s, rad).
        let r: Vec<f64> = (0..3)
            .map(|g| (actual.rows(3 * g, 3) - predicted.rows(3 * g, 3)).norm() / predicted.rows(3 * g, 3).norm())
            .collect();
        println!("scale {scale}: relative residual pos/vel/att {r:?}");
        residuals.push(r);
    }
    for g in 0..3 {
        // First-order agreement (residual a few per cent of errors of 0.6 deg attitude, 0.8 m position) ...
        assert!(residuals[0][g] < 0.05, "{residuals:?}");
        // ... and the residual is second order: halving dx halves the relative residual (x4 absolute).
        let ratio = residuals[0][g] / residuals[1][g];
        assert!(ratio > 1.6 && ratio < 2.4, "group {g}: ratio {ratio}, {residuals:?}");
    }
}

/// A block whose correction fails (as ins-core refusing a singular compensation would): the error comes back
/// and nothing changes, although the navigation blocks before it had already corrected their copies.
#[derive(Debug)]
struct Refuses;

impl ins_kf::StateBlock for Refuses {
    fn id(&self) -> BlockId {
        BlockId::User("refuses")
    }
    fn dim(&self) -> usize {
        1
    }
    fn prior_sigma(&self) -> Vec<f64> {
        vec![1.0]
    }
    fn apply_correction(&self, dx: &[f64], _t: &mut ins_kf::CorrectionTarget<'_>) -> Result<(), ins_kf::Error> {
        Err(ins_kf::Error::NonPositive { quantity: "test correction", value: dx[0] })
    }
}

#[test]
fn refused_correction_changes_nothing() {
    let mut kf = filter_with_estimate(&error_vector(1.0));
    kf.expand(vec![std::sync::Arc::new(Refuses)]).unwrap();
    let before = kf.clone();
    let t0 = GpsTime::from_week_sow(2000, 0.0).unwrap();
    let mut nav =
        NavState::from_geodetic(t0, &Geodetic::from_degrees(10.0, 20.0, 0.0), &Vector3::zeros(), &Default::default());
    let mut imu = ImuCompensation::default();
    let mut aux = AuxParams::default();
    let (nav0, imu0) = (nav, imu);
    let r = kf.apply_correction(&mut nav, &mut imu, &mut aux);
    assert!(matches!(r, Err(ins_kf::Error::NonPositive { .. })), "{r:?}");
    assert_eq!(kf.error_state(), before.error_state());
    assert_eq!(kf.covariance(), before.covariance());
    assert_eq!(nav, nav0);
    assert_eq!(imu, imu0);
    assert_eq!(aux, AuxParams::default());
}

/// `StateLayout::apply_correction`, the path the filter's closed loop takes, for any `dx`: each block
/// subtracts its part; a wrong length is an error that changes nothing.
#[test]
fn layout_correction_applies_any_dx_block_by_block() {
    use ins_kf::{CorrectionTarget, Error as KfError};
    let cfg = ins_kf::LayoutConfig {
        position_sigma_m: 1.0,
        velocity_sigma_mps: 0.1,
        attitude_sigma_rad: nalgebra::Vector3::repeat(0.01),
        arw_psd_rad2ps: Vector3::repeat(1e-8),
        vrw_psd_m2ps3: Vector3::repeat(1e-6),
        gyro_bias: ins_kf::ErrorModel::random_constant(1e-4).into(),
        accel_bias: ins_kf::ErrorModel::random_constant(1e-2).into(),
        gyro_z_column: ins_kf::ErrorModel::random_constant(1e-3),
        gyro_scale: ins_kf::ErrorModel::random_constant(1e-3),
        accel_scale: ins_kf::ErrorModel::random_constant(1e-3),
    };
    let layout = ins_kf::StateLayout::standard(ins_kf::StateSet::Bias15, &cfg).unwrap();
    let t0 = ins_core::GpsTime::from_week_sow(2000, 0.0).unwrap();
    let mut nav = ins_core::NavState::from_geodetic(
        t0,
        &ins_core::Geodetic::from_degrees(45.0, 7.0, 300.0),
        &nalgebra::Vector3::zeros(),
        &ins_core::Euler::default(),
    );
    let before = nav;
    let mut imu = ins_core::ImuCompensation::default();
    let mut aux = ins_kf::AuxParams::default();
    let mut dx = vec![0.0; 15];
    dx[0] = 1.5; // position x, m
    dx[9] = 2e-4; // gyro bias x, rad/s
    let mut t = CorrectionTarget { nav: &mut nav, imu: &mut imu, aux: &mut aux };
    assert!(matches!(
        layout.apply_correction(&dx[..14], &mut t),
        Err(KfError::Dimension { expected: 15, found: 14, .. })
    ));
    layout.apply_correction(&dx, &mut t).unwrap();
    // Errors are estimate minus truth: the position moves back by 1.5 m, the bias estimate absorbs +2e-4.
    assert!((nav.pos_e_m.x - (before.pos_e_m.x - 1.5)).abs() < 1e-9);
    assert!((imu.gyro_bias_radps.x - 2e-4).abs() < 1e-18);
}
