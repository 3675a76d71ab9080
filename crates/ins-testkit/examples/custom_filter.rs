//! A 15-state filter with a custom state block (accelerometer z scale factor, coupled into the INS error
//! equations) and a custom measurement model (a dual-antenna GNSS baseline, which observes attitude),
//! property-tested with the kit: the block's dynamics and the model's Jacobian on random states, then a
//! Monte Carlo NEES/NIS test of the 16-state filter with GNSS fixes and the baseline.
//!
//! `cargo run -p ins-testkit --example custom_filter`
use std::sync::Arc;

use gnss_obs::{FixPosition, GnssPosition, MeasurementModel, ModelContext};
use ins_core::skew;
use ins_kf::{
    BlockId, CorrectionTarget, Coupling, ErrorModel, LayoutConfig, Measurement, StateBlock, StateLayout, StateSet,
};
use ins_testkit::strategies::{self, Attitudes};
use ins_testkit::{ConsistencyHarness, JacobianChecker, Scenario, Sensor, Tolerance, check_block, white_noise_imu};
use nalgebra::{DMatrix, DVector, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

/// The z accelerometer's scale-factor error `s` (dimensionless): `f_hat_z - f_z = s f_z`.
#[derive(Debug)]
struct AccelZScale;

impl StateBlock for AccelZScale {
    fn id(&self) -> BlockId {
        BlockId::User("accel-z-scale")
    }
    fn dim(&self) -> usize {
        1
    }
    fn prior_sigma(&self) -> Vec<f64> {
        vec![2e-3] // 2000 ppm
    }
    fn coupling(&self) -> Coupling {
        Coupling::Accel
    }
    fn sensor_jacobian(&self, f_b: &Vector3<f64>, out: &mut [Vector3<f64>]) {
        out[0] = Vector3::new(0.0, 0.0, f_b.z);
    }
    fn apply_correction(&self, dx: &[f64], t: &mut CorrectionTarget<'_>) -> Result<(), ins_kf::Error> {
        // The compensation divides by (I + M_a): adding the estimated error to M_a removes it.
        t.imu.accel_matrix[(2, 2)] += dx[0];
        Ok(())
    }
}

/// A dual-antenna GNSS baseline: the ECEF vector from antenna 1 to antenna 2, `z = C_b^e b + v`, with the
/// baseline `b` known in body axes. `H_psi = -[(C b) x]` (from `C_hat = (I + [psi x]) C`).
#[derive(Debug)]
struct Baseline {
    measured_e_m: Vector3<f64>,
    baseline_b_m: Vector3<f64>,
    sigma_m: f64,
}

impl MeasurementModel for Baseline {
    fn label(&self) -> &'static str {
        "baseline"
    }
    fn measurement(&self, ctx: &ModelContext<'_>) -> Result<Measurement, gnss_obs::Error> {
        let cb = ctx.nav.att_be * self.baseline_b_m;
        let h = -skew(&cb);
        Ok(Measurement {
            label: "baseline",
            innovation: DVector::from_column_slice((cb - self.measured_e_m).as_slice()),
            jacobian: vec![(BlockId::Attitude, DMatrix::from_fn(3, 3, |i, j| h[(i, j)]))],
            noise_cov: DMatrix::identity(3, 3) * self.sigma_m.powi(2),
        })
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let deg = std::f64::consts::PI / 180.0;
    let cfg = LayoutConfig {
        position_sigma_m: 2.0,
        velocity_sigma_mps: 0.2,
        attitude_sigma_rad: Vector3::new(0.5, 0.5, 3.0) * deg,
        arw_psd_rad2ps: Vector3::repeat((0.3 * deg / 60.0).powi(2)),
        vrw_psd_m2ps3: Vector3::repeat((0.1f64 / 60.0).powi(2)),
        gyro_bias: ErrorModel::random_constant(10.0 * deg / 3600.0).into(),
        accel_bias: ErrorModel::random_constant(0.05).into(),
        gyro_z_column: ErrorModel::random_constant(1e-3),
        gyro_scale: ErrorModel::random_constant(1e-3),
        accel_scale: ErrorModel::random_constant(1e-3),
    };
    let mut blocks = cfg.blocks(StateSet::Bias15)?;
    blocks.push(Arc::new(AccelZScale));
    let layout = StateLayout::new(blocks)?;
    let baseline_b_m = Vector3::new(1.2, 0.0, 0.0);

    // 1. The block's coupling at 256 random sensor outputs (its Jacobian against its own correction).
    let mut runner = TestRunner::new(Config { failure_persistence: None, ..Config::with_cases(256) });
    let points = strategies::check_point(layout.clone(), 40.0, Attitudes::Uniform, 2.0);
    let block: Arc<dyn StateBlock> = Arc::new(AccelZScale);
    runner.run(&points, |p| {
        let r = check_block(&block, &p, Tolerance::default()).map_err(|e| TestCaseError::fail(e.to_string()))?;
        r.ensure().map_err(TestCaseError::fail)
    })?;
    println!("accel-z-scale block: sensor_jacobian matches its correction at 256 random sensor outputs");

    // 2. The baseline model's Jacobian, every one of the 16 columns, at 256 random states.
    runner.run(&points, |p| {
        let m = Baseline { measured_e_m: Vector3::zeros(), baseline_b_m, sigma_m: 0.005 };
        let r = JacobianChecker::new().check(&m, &p).map_err(|e| TestCaseError::fail(e.to_string()))?;
        r.ensure().map_err(TestCaseError::fail)
    })?;
    println!("baseline model: Jacobian matches at 256 random states (SO(3) attitudes, poles, up to 1000 km)");

    // 3. Consistency: 20 runs, 60 s of a turning car; GNSS fixes (0.5 m) and the baseline (5 mm) at 1 Hz.
    let gnss = Sensor::new("gnss-pos", 3, |z: &DVector<f64>| {
        let fix = FixPosition::Ecef(Vector3::new(z[0], z[1], z[2]));
        Ok(Box::new(GnssPosition::new(fix, Vector3::repeat(0.5), Vector3::zeros())?) as Box<dyn MeasurementModel>)
    });
    let base = Sensor::new("baseline", 3, move |z: &DVector<f64>| {
        Ok(Box::new(Baseline { measured_e_m: Vector3::new(z[0], z[1], z[2]), baseline_b_m, sigma_m: 0.005 })
            as Box<dyn MeasurementModel>)
    });
    let scenario = Scenario::turning_car(white_noise_imu(cfg.arw_psd_rad2ps, cfg.vrw_psd_m2ps3), 60.0);
    let harness = ConsistencyHarness::new(layout, scenario)?.with_sensor(gnss).with_sensor(base);
    let report = harness.run(20, 11)?;
    print!("{report}");
    assert!(report.passed(0.8), "{report}");
    // What the baseline buys: the heading sigma after a minute, against the 3 deg prior.
    let heading_sigma_deg = report.traces[0].sigma_before.last().map_or(f64::NAN, |s| s.rows(6, 3).max()) / deg;
    println!("largest attitude sigma after 60 s: {heading_sigma_deg:.3} deg (prior 3 deg)");
    assert!(heading_sigma_deg < 0.5);
    Ok(())
}
