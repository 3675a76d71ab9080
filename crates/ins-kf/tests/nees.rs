//! Consistency: a Monte Carlo of a short INS scenario (a turning, accelerating car, 100 Hz IMU with biases
//! and white noise, 1 Hz GNSS position fixes) through the real mechanization and the closed-loop 15-state
//! filter, on the testing kit's harness. The average NEES over the runs must lie inside its 95 % chi-square
//! bounds.
use gnss_obs::{FixPosition, GnssPosition, MeasurementModel};
use ins_kf::{ErrorModel, FilterConfig, LayoutConfig, PropagationInterval, StateLayout, StateSet};
use ins_testkit::{ConsistencyHarness, RunTrace, Scenario, Sensor, white_noise_imu};
use nalgebra::{DVector, Vector3};

const EPOCHS: usize = 60;
const RUNS: usize = 50;
const FIX_SIGMA_M: f64 = 0.5;

fn layout_config() -> LayoutConfig {
    let deg = std::f64::consts::PI / 180.0;
    LayoutConfig {
        position_sigma_m: 2.0,
        velocity_sigma_mps: 0.2,
        attitude_sigma_rad: Vector3::new(0.5, 0.5, 2.0) * deg,
        arw_psd_rad2ps: Vector3::repeat((0.3 * deg / 60.0).powi(2)),
        vrw_psd_m2ps3: Vector3::repeat((0.1f64 / 60.0).powi(2)),
        // The turn-on biases: the harness draws the initial error of every state from these priors.
        gyro_bias: ErrorModel::random_constant(10.0 * deg / 3600.0).into(),
        accel_bias: ErrorModel::random_constant(0.05).into(),
        gyro_z_column: ErrorModel::random_constant(1e-3),
        gyro_scale: ErrorModel::random_constant(1e-3),
        accel_scale: ErrorModel::random_constant(1e-3),
    }
}

/// 1 Hz antenna fixes (antenna at the IMU), 0.5 m per axis.
fn fixes() -> Sensor {
    Sensor::new("gnss-pos", 3, |z: &DVector<f64>| {
        let fix = FixPosition::Ecef(Vector3::new(z[0], z[1], z[2]));
        Ok(Box::new(GnssPosition::new(fix, Vector3::repeat(FIX_SIGMA_M), Vector3::zeros())?)
            as Box<dyn MeasurementModel>)
    })
}

fn harness(config: FilterConfig, fixes_until_s: f64) -> ConsistencyHarness {
    let c = layout_config();
    let scenario = Scenario::turning_car(white_noise_imu(c.arw_psd_rad2ps, c.vrw_psd_m2ps3), EPOCHS as f64);
    ConsistencyHarness::new(StateLayout::standard(StateSet::Bias15, &c).unwrap(), scenario)
        .unwrap()
        .with_filter_config(config)
        .with_sensor(fixes().during(0.0, fixes_until_s))
}

/// Average NEES per epoch over the runs against its two-sided 95 % bounds `chi2(RUNS n) / RUNS`. The runs are
/// independent, so each epoch's sum is chi-square with `RUNS * 15` degrees of freedom if the filter is
/// consistent; epochs are correlated in time, so we ask (a) for the grand average to lie inside the bounds
/// and (b) for at least 85 % of the epochs to (95 % expected). The NIS of the fixes is checked the same way.
#[test]
fn average_nees_lies_inside_95_percent_bounds() {
    let report = harness(FilterConfig::default(), f64::INFINITY).run(RUNS, 1000).unwrap();
    print!("{report}");
    let nis = report.nis("gnss-pos").unwrap();
    for t in [&report.nees, nis] {
        println!(
            "{} per epoch: {:?}",
            t.name,
            t.per_epoch.iter().map(|v| (v * 100.0).round() / 100.0).collect::<Vec<_>>()
        );
        assert_eq!(t.per_epoch.len(), EPOCHS, "{}", t.name);
        assert!(t.passed(0.85), "{t}");
    }
}

/// What the covariance propagation interval costs (reported in the crate docs): the same runs with the
/// covariance propagated every 1 s (the default), every 0.1 s, and at every IMU step with the transition
/// advanced at every step (the reference), with fixes for 30 s and then a 30 s outage. Compared: the
/// predicted sigmas at every second, and the position error (RMS over all epochs and runs, and at the end
/// of the outage). The bound asserted (sigmas within 1 % of the reference) is a regression guard
/// for what was measured (see the printout).
#[test]
fn propagation_interval_costs_little_accuracy() {
    let configs = [
        ("every IMU step", FilterConfig { propagation: PropagationInterval::EveryStep, dynamics_substep_s: 0.0 }),
        ("0.1 s", FilterConfig { propagation: PropagationInterval::Seconds(0.1), dynamics_substep_s: 0.1 }),
        ("1 s", FilterConfig { propagation: PropagationInterval::Seconds(1.0), dynamics_substep_s: 0.1 }),
        ("1 s, 1 s sub-step", FilterConfig { propagation: PropagationInterval::Seconds(1.0), dynamics_substep_s: 1.0 }),
    ];
    let all: Vec<Vec<RunTrace>> = configs
        .iter()
        .map(|(_, c)| {
            let h = harness(*c, 30.0);
            (0..20u64).map(|s| h.run_one(500 + s).unwrap()).collect()
        })
        .collect();
    let reference = &all[0];
    let pos_err = |e: &DVector<f64>| e.rows(0, 3).norm();
    for ((name, _), runs) in configs.iter().zip(&all) {
        let mut worst: f64 = 0.0;
        for (r, q) in runs.iter().zip(reference) {
            for (a, b) in r.sigma_before.iter().zip(&q.sigma_before) {
                for i in 0..a.len() {
                    worst = worst.max((a[i] / b[i] - 1.0).abs());
                }
            }
        }
        let rms = (runs.iter().flat_map(|r| r.error.iter().map(|e| pos_err(e).powi(2))).sum::<f64>()
            / (runs.len() * EPOCHS) as f64)
            .sqrt();
        let end = (runs.iter().map(|r| pos_err(&r.error[EPOCHS - 1]).powi(2)).sum::<f64>() / runs.len() as f64).sqrt();
        let nees = runs.iter().flat_map(|r| r.nees.iter()).sum::<f64>() / (runs.len() * EPOCHS) as f64;
        println!(
            "{name:>18}: worst sigma deviation from every-step {worst:.2e}, RMS position error {rms:.4} m, \
             after the 30 s outage {end:.3} m, mean NEES {nees:.2}"
        );
        assert!(worst < 1e-2, "{name}: {worst}");
    }
}
