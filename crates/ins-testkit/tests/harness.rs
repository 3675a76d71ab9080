//! The consistency harness on one of ins-sim's drives (the paper's medium-dynamics route: turns every 30 s,
//! speed changes), with the drive's antenna lever arm, and the dynamics checker on every built-in sensor
//! block at random sensor outputs.

use std::sync::Arc;

use gnss_obs::{FixPosition, GnssPosition, MeasurementModel};
use ins_kf::{
    BiasBlock, BlockId, ErrorModel, LayoutConfig, MatrixBlock, Sensor as Triad, StateBlock, StateLayout, StateSet,
};
use ins_sim::DriveConfig;
use ins_testkit::strategies::{self, Attitudes};
use ins_testkit::{ConsistencyHarness, Scenario, Sensor, Tolerance, check_block, white_noise_imu};
use nalgebra::{DVector, Vector3};
use proptest::prelude::*;

fn cfg() -> LayoutConfig {
    let deg = std::f64::consts::PI / 180.0;
    LayoutConfig::new(2.0, 0.2, Vector3::new(0.5, 0.5, 2.0) * deg, (0.3 * deg / 60.0).powi(2), (0.1f64 / 60.0).powi(2))
        .expect("a valid layout configuration")
        .with_biases(ErrorModel::random_constant(10.0 * deg / 3600.0), ErrorModel::random_constant(0.05))
        .with_gyro_z_column(ErrorModel::random_constant(1e-3))
        .with_scale_factors(ErrorModel::random_constant(1e-3), ErrorModel::random_constant(1e-3))
}

/// 30 runs of 90 s of the medium-dynamics route from 70 s (after the 60 s at rest), 18 states, RTK-grade
/// fixes of the antenna (5 cm) at the drive's lever arm: NEES and NIS inside their 95 % intervals (grand
/// mean, and at least 80 % of the epochs: 95 % expected, epochs correlated).
#[test]
fn consistent_on_an_ins_sim_drive_with_a_lever_arm() {
    let c = cfg();
    let mut drive = DriveConfig::medium_dynamics();
    drive.imu = white_noise_imu(c.arw_psd_rad2ps, c.vrw_psd_m2ps3);
    let scenario = Scenario::from_drive(&drive, 3, 70.0, 90.0).unwrap();
    let lever = drive.lever_arm_b_m;
    assert_eq!(scenario.truth_aux.lever_arm_b_m, lever);
    let fixes = Sensor::new("gnss-pos", 3, move |z: &DVector<f64>| {
        let fix = FixPosition::Ecef(Vector3::new(z[0], z[1], z[2]));
        Ok(Box::new(GnssPosition::new(fix, Vector3::repeat(0.05), lever)?) as Box<dyn MeasurementModel>)
    });
    let layout = StateLayout::standard(StateSet::ZColumn18, &c).unwrap();
    let report = ConsistencyHarness::new(layout, scenario).unwrap().with_sensor(fixes).run(30, 100).unwrap();
    print!("{report}");
    assert_eq!(report.nees.per_epoch.len(), 90);
    assert!(report.passed(0.8), "{report}");
}

/// The same drive with a consumer-like triad whose white noise differs tenfold between axes (the gyro
/// densities of a measured MEMS unit at rest, 2.6 / 16.3 / 0.59 deg/sqrt(h) scaled to 0.26 / 1.63 /
/// 0.059, and 0.3 / 0.03 / 0.1 (m/s)/sqrt(h)), 15 states: with the per-axis model (`C_b^e diag(q) C_e^b`
/// turning with the car through the route's turns) NEES and NIS stay inside their 95 % intervals; the
/// isotropic model with the smallest density on every axis is overconfident and fails, so the check
/// can tell.
#[test]
fn consistent_with_per_axis_noise_on_an_ins_sim_drive() {
    let deg = std::f64::consts::PI / 180.0;
    let mut c = cfg();
    c.arw_psd_rad2ps = (Vector3::new(0.26, 1.63, 0.059) * deg / 60.0).map(|a| a * a);
    c.vrw_psd_m2ps3 = (Vector3::new(0.3, 0.03, 0.1) / 60.0).map(|a| a * a);
    let mut drive = DriveConfig::medium_dynamics();
    drive.imu = white_noise_imu(c.arw_psd_rad2ps, c.vrw_psd_m2ps3);
    let scenario = Scenario::from_drive(&drive, 3, 70.0, 90.0).unwrap();
    let lever = drive.lever_arm_b_m;
    let fixes = move || {
        Sensor::new("gnss-pos", 3, move |z: &DVector<f64>| {
            let fix = FixPosition::Ecef(Vector3::new(z[0], z[1], z[2]));
            Ok(Box::new(GnssPosition::new(fix, Vector3::repeat(0.05), lever)?) as Box<dyn MeasurementModel>)
        })
    };
    let run = |c: &LayoutConfig| {
        let layout = StateLayout::standard(StateSet::Bias15, c).unwrap();
        ConsistencyHarness::new(layout, scenario.clone()).unwrap().with_sensor(fixes()).run(30, 200).unwrap()
    };
    let report = run(&c);
    print!("{report}");
    assert!(report.passed(0.8), "{report}");
    let mut iso = c;
    iso.arw_psd_rad2ps = Vector3::repeat(c.arw_psd_rad2ps.min());
    iso.vrw_psd_m2ps3 = Vector3::repeat(c.vrw_psd_m2ps3.min());
    let wrong = run(&iso);
    println!("isotropic, smallest density:\n{wrong}");
    assert!(!wrong.passed(0.8), "{wrong}");
}

fn sensor_blocks() -> Vec<Arc<dyn StateBlock>> {
    let m = ErrorModel::random_constant(1e-3);
    vec![
        Arc::new(BiasBlock::new(Triad::Gyro, m).unwrap()),
        Arc::new(BiasBlock::new(Triad::Accel, m).unwrap()),
        Arc::new(MatrixBlock::gyro_z_column(m).unwrap()),
        Arc::new(MatrixBlock::new(BlockId::GyroMatrix, Triad::Gyro, [[true; 3]; 3], m).unwrap()),
        Arc::new(MatrixBlock::new(BlockId::AccelMatrix, Triad::Accel, [[true; 3]; 3], m).unwrap()),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Every built-in sensor block: `sensor_jacobian` against its correction, and its declared structure.
    #[test]
    fn built_in_sensor_blocks_pass_the_dynamics_check(
        p in strategies::check_point(StateLayout::standard(StateSet::Nav9, &cfg()).unwrap(), 30.0, Attitudes::Uniform, 3.0)
    ) {
        for b in sensor_blocks() {
            let r = check_block(&b, &p, Tolerance::default()).unwrap();
            prop_assert!(r.passed(), "{}", r);
        }
    }
}
