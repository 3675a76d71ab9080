//! What the kit's checks cost.
//!
//! Run: `cargo bench -p ins-testkit --bench kit`
//!
//! - `jacobian/18-state gnss-pos+gnss-vel`: one Jacobian check of each of the two GNSS models at a seeded
//!   random point of the 18-state layout (2 x 18 columns, 4 model evaluations per column with the
//!   perturbation through the real correction).
//! - `nees/50 runs x 60 s`: the consistency harness over 50 Monte Carlo runs of the ins-kf NEES scenario
//!   (turning car, 100 Hz IMU, 15 states, 1 Hz GNSS fixes, closed loop, the true error read back through
//!   the corrections at every epoch).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gnss_obs::{FixPosition, GnssPosition, GnssVelocity, MeasurementModel};
use ins_kf::{ErrorModel, LayoutConfig, StateLayout, StateSet};
use ins_testkit::strategies::{self, Attitudes};
use ins_testkit::{ConsistencyHarness, JacobianChecker, Scenario, Sensor, white_noise_imu};
use nalgebra::{DVector, Vector3};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::TestRunner;

fn cfg() -> LayoutConfig {
    let deg = std::f64::consts::PI / 180.0;
    LayoutConfig {
        position_sigma_m: 2.0,
        velocity_sigma_mps: 0.2,
        attitude_sigma_rad: Vector3::new(0.5, 0.5, 2.0) * deg,
        arw_psd_rad2ps: Vector3::repeat((0.3 * deg / 60.0).powi(2)),
        vrw_psd_m2ps3: Vector3::repeat((0.1f64 / 60.0).powi(2)),
        gyro_bias: ErrorModel::random_constant(10.0 * deg / 3600.0).into(),
        accel_bias: ErrorModel::random_constant(0.05).into(),
        gyro_z_column: ErrorModel::random_constant(1e-3),
        gyro_scale: ErrorModel::random_constant(1e-3),
        accel_scale: ErrorModel::random_constant(1e-3),
    }
}

fn jacobian(c: &mut Criterion) {
    let layout = StateLayout::standard(StateSet::ZColumn18, &cfg()).unwrap();
    let point = strategies::check_point(layout, 30.0, Attitudes::Uniform, 1.0)
        .new_tree(&mut TestRunner::deterministic())
        .unwrap()
        .current();
    let pos =
        GnssPosition::new(FixPosition::Ecef(point.nav.pos_e_m), Vector3::repeat(0.02), Vector3::new(0.3, 0.1, -1.2))
            .unwrap();
    let vel =
        GnssVelocity::new(point.nav.vel_e_mps, Vector3::repeat(0.05), Vector3::new(0.3, 0.1, -1.2), Vector3::zeros())
            .unwrap();
    let checker = JacobianChecker::new();
    let mut g = c.benchmark_group("jacobian");
    g.throughput(Throughput::Elements(2 * 18));
    g.bench_function("18-state gnss-pos+gnss-vel", |b| {
        b.iter(|| {
            let a = checker.check(black_box(&pos), black_box(&point)).unwrap();
            let v = checker.check(black_box(&vel), black_box(&point)).unwrap();
            assert!(a.passed() && v.passed());
            (a, v)
        })
    });
    g.finish();
}

fn nees(c: &mut Criterion) {
    let cfg = cfg();
    let scenario = Scenario::turning_car(white_noise_imu(cfg.arw_psd_rad2ps, cfg.vrw_psd_m2ps3), 60.0);
    let fixes = Sensor::new("gnss-pos", 3, |z: &DVector<f64>| {
        let fix = FixPosition::Ecef(Vector3::new(z[0], z[1], z[2]));
        Ok(Box::new(GnssPosition::new(fix, Vector3::repeat(0.5), Vector3::zeros())?) as Box<dyn MeasurementModel>)
    });
    let harness = ConsistencyHarness::new(StateLayout::standard(StateSet::Bias15, &cfg).unwrap(), scenario)
        .unwrap()
        .with_sensor(fixes);
    let mut g = c.benchmark_group("nees");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.throughput(Throughput::Elements(50));
    g.bench_function("50 runs x 60 s", |b| b.iter(|| harness.run(50, black_box(1000)).unwrap()));
    g.finish();
}

criterion_group!(benches, jacobian, nees);
criterion_main!(benches);
