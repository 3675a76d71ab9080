//! A GNSS position update with an antenna lever arm: the INS starts 3 m off, one second of IMU data at
//! rest, an RTK fix of the antenna 1.2 m above and 0.4 m ahead of the IMU, one 15-state update through the
//! `MeasurementModel` interface and the closed loop. Also what ignoring the lever arm would cost.
//!
//! `cargo run -p gnss-obs --example position_update`
use gnss_obs::{FixPosition, GnssPosition, MeasurementModel, ModelContext};
use ins_core::truth::{self, Static, Trajectory};
use ins_core::{Euler, Geodetic, GpsTime, ImuCompensation, ImuSample, Mechanizer, NavState};
use ins_kf::{AuxParams, ErrorModel, ErrorStateFilter, FilterConfig, Gate, LayoutConfig, StateLayout, StateSet};
use nalgebra::Vector3;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let deg = std::f64::consts::PI / 180.0;
    let here = Geodetic::from_degrees(44.23, -76.49, 90.0);
    let heading = Euler::from_degrees(0.0, 0.0, 30.0);
    let truth_path = Static { position: here, att_bn: heading.to_quaternion() };
    let t0 = GpsTime::from_week_sow(1485, 152_143.0)?;
    let mut start = NavState::from_geodetic(t0, &here, &Vector3::zeros(), &heading);
    start.pos_e_m += Vector3::new(2.0, -2.0, 1.0); // 3 m off
    let mut ins = Mechanizer::new(start)?;
    let (mut imu, mut aux) = (ImuCompensation::default(), AuxParams::default());
    let cfg = LayoutConfig {
        position_sigma_m: 5.0,
        velocity_sigma_mps: 0.5,
        attitude_sigma_rad: Vector3::new(1.0, 1.0, 5.0) * deg,
        arw_psd_rad2ps: Vector3::repeat((0.3 * deg / 60.0).powi(2)),
        vrw_psd_m2ps3: Vector3::repeat((0.05 / 60.0f64).powi(2)),
        gyro_bias: ErrorModel::random_constant(100.0 * deg / 3600.0).into(),
        accel_bias: ErrorModel::random_constant(0.01).into(),
        gyro_z_column: ErrorModel::random_constant(1e-3),
        gyro_scale: ErrorModel::random_constant(1e-3),
        accel_scale: ErrorModel::random_constant(1e-3),
    };
    let layout = StateLayout::standard(StateSet::Bias15, &cfg)?;
    let mut kf = ErrorStateFilter::new(layout, FilterConfig::default())?;
    let mut last = None;
    for k in 0..100 {
        let (dth, dv) = truth::exact_increments(&truth_path, k as f64 * 0.01, 0.01, 2);
        let r = ImuSample::new(t0.add_nanos((k + 1) * 10_000_000), 0.01, dth, dv)?;
        let s = imu.apply(&r);
        kf.accumulate(ins.state(), &s)?;
        ins.step(&s)?;
        last = Some(r);
    }
    let raw = last.ok_or("no IMU samples")?;
    // The antenna: 0.4 m forward, 1.2 m up (body FRD: z down), where the receiver measures.
    let lever_b_m = Vector3::new(0.4, 0.0, -1.2);
    let imu_truth = truth_path.at(1.0);
    let antenna_e_m = imu_truth.pos_e_m + imu_truth.att_be * lever_b_m;
    let fix = GnssPosition::new(FixPosition::Ecef(antenna_e_m), Vector3::new(0.02, 0.02, 0.04), lever_b_m)?;
    let (w_radps, f_mps2) = (raw.dtheta_rad / raw.dt_s, raw.dv_mps / raw.dt_s);
    let m = {
        let ctx = ModelContext {
            nav: ins.state(),
            compensation: &imu,
            raw_omega_ib_b_radps: w_radps,
            raw_f_ib_b_mps2: f_mps2,
            aux: &aux,
            layout: kf.layout(),
        };
        MeasurementModel::measurement(&fix, &ctx)?
    };
    let report = kf.update(&m, Gate::ChiSquare(0.999))?;
    println!(
        "innovation (predicted minus measured antenna, ECEF) {:.3?} m, NIS {:.1}",
        report.innovation.as_slice(),
        report.nis
    );
    let before_m = (ins.state().pos_e_m - imu_truth.pos_e_m).norm();
    let mut nav = *ins.state();
    kf.apply_correction(&mut nav, &mut imu, &mut aux)?;
    ins.correct(nav)?;
    let after_m = (ins.state().pos_e_m - imu_truth.pos_e_m).norm();
    println!("IMU position error: {before_m:.3} m before the update, {after_m:.3} m after");
    // One RTK fix at 2-4 cm: the IMU point is found to the fix's accuracy (the 5 m prior is 100 times the
    // fix sigma, so the update takes almost all of the innovation).
    assert!(before_m > 2.9 && after_m < 0.1, "{before_m} -> {after_m}");

    // The same fix taken as the IMU position (lever arm ignored): the IMU lands on the antenna, 1.26 m off.
    let naive = GnssPosition::new(FixPosition::Ecef(antenna_e_m), Vector3::new(0.02, 0.02, 0.04), Vector3::zeros())?;
    let ctx = ModelContext {
        nav: ins.state(),
        compensation: &imu,
        raw_omega_ib_b_radps: w_radps,
        raw_f_ib_b_mps2: f_mps2,
        aux: &aux,
        layout: kf.layout(),
    };
    let naive_dz = MeasurementModel::measurement(&naive, &ctx)?.innovation;
    println!("ignoring the lever arm would leave a {:.3} m innovation", naive_dz.norm());
    assert!((naive_dz.norm() - lever_b_m.norm()).abs() < 0.1);
    Ok(())
}
