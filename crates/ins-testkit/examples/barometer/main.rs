//! A user-defined barometer bias block and barometer height model, checked by the kit: the Jacobian on
//! random states anywhere, the block's coupling, and a Monte Carlo NEES/NIS test with GNSS fixes.
//!
//! `cargo run -p ins-testkit --example barometer`

mod baro;

use std::sync::Arc;

use baro::{BARO_BIAS, BaroBias, BaroHeight, Jacobian};
use gnss_obs::{FixPosition, GnssPosition, MeasurementModel};
use ins_kf::{ErrorModel, LayoutConfig, StateBlock, StateLayout, StateSet};
use ins_testkit::strategies::{self, Attitudes};
use ins_testkit::{ConsistencyHarness, JacobianChecker, Scenario, Sensor, Tolerance, check_block, white_noise_imu};
use nalgebra::{DVector, Vector3};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, TestRunner};

fn layout() -> StateLayout {
    let deg = std::f64::consts::PI / 180.0;
    let cfg = LayoutConfig::new(
        2.0,
        0.2,
        Vector3::new(0.5, 0.5, 2.0) * deg,
        (0.3 * deg / 60.0).powi(2),
        (0.1f64 / 60.0).powi(2),
    )
    .expect("a valid layout configuration")
    .with_biases(ErrorModel::random_constant(10.0 * deg / 3600.0), ErrorModel::random_constant(0.05))
    .with_gyro_z_column(ErrorModel::random_constant(1e-3))
    .with_scale_factors(ErrorModel::random_constant(1e-3), ErrorModel::random_constant(1e-3));
    let mut blocks = cfg.blocks(StateSet::Bias15).unwrap();
    blocks.push(Arc::new(BaroBias));
    StateLayout::new(blocks).unwrap()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // 1. The Jacobian, at 256 random states (poles, up to 1000 km, any attitude), through the real
    //    corrections of all 16 states.
    let mut runner = TestRunner::new(Config { failure_persistence: None, ..Config::with_cases(256) });
    let points = strategies::check_point(layout(), 40.0, Attitudes::Uniform, 1.0).prop_map(|mut p| {
        p.aux.user.insert(BARO_BIAS, vec![3.0]);
        p
    });
    let worst = std::cell::Cell::new(0.0f64);
    runner.run(&points, |p| {
        let model = BaroHeight { height_m: 120.0, sigma_m: 0.3, jacobian: Jacobian::Geodetic };
        let r = JacobianChecker::new().check(&model, &p).map_err(|e| TestCaseError::fail(e.to_string()))?;
        worst.set(worst.get().max(r.worst().map_or(0.0, |c| c.abs_error)));
        r.ensure().map_err(TestCaseError::fail)
    })?;
    println!("baro Jacobian: 256 random states pass, worst column error {:.1e}", worst.get());

    // The same check on a deliberately broken Jacobian (geocentric instead of geodetic up: 0.19 deg off at
    // 45 deg latitude) fails, and says where.
    let mut p45 = points.new_tree(&mut TestRunner::deterministic()).map_err(|e| e.to_string())?.current();
    p45.nav.pos_e_m = ins_core::Geodetic::from_degrees(45.0, 10.0, 300.0).to_ecef();
    let broken = BaroHeight { height_m: 120.0, sigma_m: 0.3, jacobian: Jacobian::GeocentricBroken };
    let r = JacobianChecker::new().check(&broken, &p45)?;
    assert!(!r.passed());
    for c in r.failures() {
        println!(
            "broken baro Jacobian caught: {:?}[{}] abs error {:.1e} (analytic {:.6}, numeric {:.6})",
            c.block, c.index, c.abs_error, c.analytic[0], c.numeric[0]
        );
    }

    // 2. The block's coupling: an uncoupled block must not move the compensated IMU output.
    let block: Arc<dyn StateBlock> = Arc::new(BaroBias);
    let p = points.new_tree(&mut TestRunner::deterministic()).map_err(|e| e.to_string())?.current();
    let r = check_block(&block, &p, Tolerance::default())?;
    assert!(r.passed(), "{r}");
    println!("baro-bias block: uncoupled, its correction leaves the IMU output alone");

    // 3. Consistency: 20 runs of 60 s of a turning car, 1 Hz GNSS fixes (0.5 m) and 1 Hz baro (0.3 m).
    let l = layout();
    let c = &l; // the white noise the layout's navigation blocks declare
    let body = |k: usize| Vector3::from_column_slice(&c.slots()[k].block.noise_psd());
    let (arw, vrw) = (body(2), body(1));
    let gnss = Sensor::new("gnss-pos", 3, |z: &DVector<f64>| {
        let fix = FixPosition::Ecef(Vector3::new(z[0], z[1], z[2]));
        Ok(Box::new(GnssPosition::new(fix, Vector3::repeat(0.5), Vector3::zeros())?) as Box<dyn MeasurementModel>)
    });
    let baro = Sensor::new("baro", 1, |z: &DVector<f64>| {
        Ok(Box::new(BaroHeight { height_m: z[0], sigma_m: 0.3, jacobian: Jacobian::Geodetic })
            as Box<dyn MeasurementModel>)
    });
    let harness = ConsistencyHarness::new(l.clone(), Scenario::turning_car(white_noise_imu(arw, vrw), 60.0))?
        .with_sensor(gnss)
        .with_sensor(baro);
    let report = harness.run(20, 1)?;
    print!("{report}");
    assert!(report.passed(0.8), "{report}");
    Ok(())
}
