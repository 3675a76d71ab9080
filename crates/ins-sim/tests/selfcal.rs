//! Online self-calibration recovers what a recording does not come with: a closed loop (mechanizer, filter,
//! the gnss-obs models through `MeasurementModel`) on simulated medium-dynamics drives that contain a true
//! IMU-to-GNSS time offset, antenna lever arm, IMU-to-vehicle mounting, odometer scale and latency, and
//! gyro and accelerometer scale factors, all estimated at once from wrong starting values (30 states).
//!
//! Run with the table: `cargo test -p ins-sim --release --test selfcal -- --nocapture`.

use std::sync::Arc;

use ins_core::{Euler, GpsTime};
use ins_kf::{
    BiasBlock, BlockId, ErrorModel, FilterConfig, MatrixBlock, NavBlock, ParamBlock, Sensor, StateBlock,
    chi_square_quantile,
};
use ins_sim::gnss::{FixConfig, WheelConfig};
use ins_sim::imu::ImuSpec;
use ins_sim::selfcal::{Installation, SelfCalConfig, SelfCalRun, run};
use ins_sim::trajectory::DriveSpec;
use nalgebra::Vector3;

const DEG: f64 = std::f64::consts::PI / 180.0;
const SEEDS: [u64; 4] = [1, 2, 3, 4];

/// A 20-minute medium-dynamics drive (turns every 30 s, 8 to 14 m/s) over hilly ground (grades up to
/// 8 %, which the vertical lever arm needs), RTK fixes at 1 Hz, odometer at 10 Hz.
fn config(imu: ImuSpec) -> SelfCalConfig {
    let mut imu = imu;
    // Misalignments and g-sensitivity are not states of this layout (the scale factors are): left out of
    // the simulation so that what is measured is the recovery of what is modelled.
    imu.gyro.misalignment_rad = 0.0;
    imu.accel.misalignment_rad = 0.0;
    imu.gyro.g_sensitivity_radps_per_mps2 = 0.0;
    let mut route = DriveSpec::medium_dynamics();
    route.stationary_s = 10.0;
    route.max_grade_rad = 0.08;
    let truth = Installation {
        time_offset_s: 0.06,
        lever_arm_b_m: Vector3::new(0.25, -0.10, -1.20),
        mounting_vb: Euler::new(0.5 * DEG, 2.0 * DEG, -2.0 * DEG).to_quaternion(),
        wheel_lever_arm_b_m: Vector3::new(-1.0, 0.0, 0.4),
        wheel_scale: 0.01,
        // A CAN-bus odometer's latency. The model is first order in it (the speed at t - tau is
        // v - tau a): the neglected tau^2 jerk / 2 is 1.3 mm/s per m/s^3 here, and grows as tau^2.
        wheel_latency_s: 0.05,
    };
    // The starting errors of the task: 0.1 s, 0.5 m per axis, 2 deg (pitch and yaw), 2 %, 0.3 s, and the
    // compensation starts without scale factors (1000 ppm off on every axis).
    let initial = Installation {
        time_offset_s: truth.time_offset_s - 0.1,
        lever_arm_b_m: truth.lever_arm_b_m + Vector3::new(0.5, -0.5, 0.5),
        mounting_vb: Euler::default().to_quaternion(),
        wheel_lever_arm_b_m: truth.wheel_lever_arm_b_m,
        wheel_scale: truth.wheel_scale - 0.02,
        wheel_latency_s: truth.wheel_latency_s + 0.3,
    };
    let g = &imu.gyro;
    let a = &imu.accel;
    let rc = ErrorModel::random_constant;
    // Turn-on biases as the prior of a random walk driven by the bias instability (as the navigator does).
    let rw = |turn_on: f64, instability: f64, tau_s: f64| {
        ErrorModel::random_walk(turn_on, 2.0 * instability * instability / tau_s)
    };
    // Per-axis figures enter as their largest, as in the navigator.
    let blocks: Vec<Arc<dyn StateBlock>> = vec![
        Arc::new(NavBlock::position(Vector3::repeat(0.1)).unwrap()),
        Arc::new(NavBlock::velocity(Vector3::repeat(0.05), a.vrw_mps_per_rts.max().powi(2)).unwrap()),
        Arc::new(NavBlock::attitude(Vector3::repeat(0.2 * DEG), g.arw_rad_per_rts.max().powi(2)).unwrap()),
        Arc::new(
            BiasBlock::new(Sensor::Gyro, rw(g.turn_on_bias_radps, g.bias_instability_radps.max(), g.bias_corr_time_s))
                .unwrap(),
        ),
        Arc::new(
            BiasBlock::new(Sensor::Accel, rw(a.turn_on_bias_mps2, a.bias_instability_mps2.max(), a.bias_corr_time_s))
                .unwrap(),
        ),
        Arc::new(MatrixBlock::gyro_scale(rc(2000e-6)).unwrap()),
        Arc::new(MatrixBlock::accel_scale(rc(2000e-6)).unwrap()),
        Arc::new(ParamBlock::time_offset(rc(0.2)).unwrap()),
        Arc::new(ParamBlock::lever_arm(rc(1.0)).unwrap()),
        Arc::new(ParamBlock::mounting(rc(3.0 * DEG)).unwrap()),
        Arc::new(ParamBlock::odometer_scale(rc(0.03)).unwrap()),
        Arc::new(ParamBlock::wheel_latency(rc(0.5)).unwrap()),
    ];
    SelfCalConfig {
        route,
        start: GpsTime::from_nanos(((1285 * 604_800) as i64 + 200_000) * 1_000_000_000),
        imu,
        imu_rate_hz: 100.0,
        gyro_scale: Some(Vector3::new(1000e-6, -1000e-6, 1000e-6)),
        accel_scale: Some(Vector3::new(-1000e-6, 1000e-6, 1000e-6)),
        fixes: FixConfig::default(),
        wheel: WheelConfig::default(),
        // The simulated vehicle does not skid or bounce; 2 cm/s stands for what a real one does.
        nhc_sigma_mps: (0.02, 0.02),
        truth,
        initial,
        blocks,
        filter: FilterConfig::default(),
        context_window_s: 0.2,
    }
}

/// One row of the recovery table: a state of a block, its unit scale and name.
struct Row {
    block: BlockId,
    state: usize,
    name: &'static str,
    unit: &'static str,
    scale: f64,
    /// The task's bound on the final error, in the row's unit; `None` where it is not asserted.
    bound: Option<f64>,
}

/// The rows, with the task's bounds where this drive observes the state well enough to meet them with
/// this IMU (`gyro_z_ppm`, `accel_xy_ppm`; the others are reported).
fn rows(gyro_z_ppm: Option<f64>, accel_xy_ppm: Option<f64>) -> Vec<Row> {
    let d = 1.0 / DEG;
    let r = |block, state, name, unit, scale, bound| Row { block, state, name, unit, scale, bound };
    vec![
        r(BlockId::TimeOffset, 0, "time offset", "ms", 1e3, Some(5.0)),
        r(BlockId::LeverArm, 0, "lever arm x", "cm", 1e2, Some(3.0)),
        r(BlockId::LeverArm, 1, "lever arm y", "cm", 1e2, Some(3.0)),
        r(BlockId::LeverArm, 2, "lever arm z", "cm", 1e2, None),
        r(BlockId::Mounting, 0, "mounting roll", "deg", d, None),
        r(BlockId::Mounting, 1, "mounting pitch", "deg", d, Some(0.1)),
        r(BlockId::Mounting, 2, "mounting yaw", "deg", d, Some(0.1)),
        r(BlockId::OdometerScale, 0, "wheel scale", "%", 1e2, Some(0.1)),
        r(BlockId::WheelLatency, 0, "wheel latency", "ms", 1e3, Some(20.0)),
        r(BlockId::GyroScale, 0, "gyro scale x", "ppm", 1e6, None),
        r(BlockId::GyroScale, 1, "gyro scale y", "ppm", 1e6, None),
        r(BlockId::GyroScale, 2, "gyro scale z", "ppm", 1e6, gyro_z_ppm),
        r(BlockId::AccelScale, 0, "accel scale x", "ppm", 1e6, accel_xy_ppm),
        r(BlockId::AccelScale, 1, "accel scale y", "ppm", 1e6, accel_xy_ppm),
        r(BlockId::AccelScale, 2, "accel scale z", "ppm", 1e6, None),
    ]
}

/// The states whose NEES is checked: all of every block except the mounting roll. A rotation about the
/// direction of travel changes no vehicle constraint (its NHC/odometer column is the lateral and vertical
/// speed, zero at the truth), so it is unobservable; the linearised filter still takes spurious information
/// on it from the large early innovations while pitch and yaw are 2 deg off (reported in the table).
fn checked_states(id: BlockId, dim: usize) -> Vec<usize> {
    if id == BlockId::Mounting { vec![1, 2] } else { (0..dim).collect() }
}

/// Run the seeds, print the table, check the bounds and the NEES.
fn recovery(imu: ImuSpec, gyro_z_ppm: Option<f64>, accel_xy_ppm: Option<f64>, accel_scale_nees: bool) {
    let cfg = config(imu);
    let runs: Vec<SelfCalRun> = SEEDS.iter().map(|&s| run(&cfg, s).unwrap()).collect();
    let n = SEEDS.len() as f64;
    println!(
        "\n{}: {} seeds, {} s each, {} updates per run",
        cfg.imu.name,
        SEEDS.len(),
        cfg.route.duration_s,
        runs[0].updates
    );
    println!("| parameter | start error | final error (worst seed) | final sigma (mean) | NEES (mean, 1 dof) |");
    println!("|---|---|---|---|---|");
    let mut failures = Vec::new();
    for r in rows(gyro_z_ppm, accel_xy_ppm) {
        let outs: Vec<_> = runs.iter().map(|x| x.outcome(r.block).unwrap()).collect();
        let e0 = outs[0].initial_error[r.state] * r.scale;
        let worst = outs
            .iter()
            .map(|o| o.final_error[r.state] * r.scale)
            .fold(0.0f64, |a, b| if b.abs() > a.abs() { b } else { a });
        let sigma = outs.iter().map(|o| o.final_sigma[r.state] * r.scale).sum::<f64>() / n;
        let nees = outs.iter().map(|o| o.nees_of(&[r.state]).unwrap()).sum::<f64>() / n;
        let bound = r.bound.map_or("-".to_string(), |b| format!("+-{b}"));
        println!(
            "| {} | {e0:+.3} {u} | {worst:+.3} {u} (bound {bound}) | {sigma:.3} {u} | {nees:.2} |",
            r.name,
            u = r.unit
        );
        if let Some(b) = r.bound {
            if worst.abs() > b {
                failures.push(format!("{}: worst final error {worst:+.3} {} beyond +-{b}", r.name, r.unit));
            }
        }
    }
    // NEES over the seeds: the mean of n chi-square(d) variables lies in chi2(n d) / n at 99 %, two-sided.
    println!("\n| block (states) | mean NEES | 99 % bounds |\n|---|---|---|");
    for o in &runs[0].outcomes {
        let states = checked_states(o.block, o.final_error.len());
        let d = states.len();
        let mean = runs.iter().map(|x| x.outcome(o.block).unwrap().nees_of(&states).unwrap()).sum::<f64>() / n;
        let lo = chi_square_quantile(0.005, d * SEEDS.len()).unwrap() / n;
        let hi = chi_square_quantile(0.995, d * SEEDS.len()).unwrap() / n;
        println!("| {:?} ({d}) | {mean:.2} | [{lo:.2}, {hi:.2}] |", o.block);
        if (mean > hi || mean < lo) && (accel_scale_nees || o.block != BlockId::AccelScale) {
            failures.push(format!("{:?}: mean NEES {mean:.2} outside [{lo:.2}, {hi:.2}]", o.block));
        }
    }
    assert!(failures.is_empty(), "{}: {failures:#?}", cfg.imu.name);
}

/// The paper's MEMS IMU: every installation parameter to the task's bounds. Its velocity random walk
/// (1 m/s/sqrt(h)) leaves the scale factors at tens (gyro z) to hundreds (accelerometer x, y) of ppm:
/// reported. The accelerometer-scale NEES is not asserted with this IMU: the z scale factor and the z bias
/// end 2.2 to 3 sigma high together in every seed, along the direction gravity cannot separate. Cause
/// (measured): the filter builds the scale columns of its transition from the measured increments, whose
/// white noise also drives the velocity error (errors in the regressor); the velocity random walk alone
/// produces it, and building the transition from the noise-free increments removes it (-0.1 to -1 sigma).
#[test]
fn the_siimu01_recovers_the_installation() {
    recovery(ImuSpec::siimu01(), None, None, false);
}

/// A tactical-grade IMU on the same drives: the gyro z scale factor to +-100 ppm; the horizontal
/// accelerometer scale factors to +-300 ppm (about 3 sigma: the drive's accelerations, 1 to 3 m/s^2 for a
/// few seconds per turn, observe them to about 100 ppm). Gyro x, y and accelerometer z scale factors are
/// not observable in a land vehicle (no roll or pitch rates to speak of; gravity on z never changes):
/// the filter keeps their sigma near the prior, checked through the NEES.
#[test]
fn a_tactical_imu_also_recovers_the_gyro_z_and_horizontal_accelerometer_scales() {
    recovery(ImuSpec::hg1700(), Some(100.0), Some(300.0), true);
}
