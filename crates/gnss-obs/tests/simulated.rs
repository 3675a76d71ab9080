//! Error-free simulated data: every model predicts its measurement (mm, mm/s) when the state is the truth.
//!
//! The truth comes from `ins_core::truth` trajectories; the "measurements" of points on the body are formed
//! independently of the models, by differencing their positions in time.

use gnss_obs::{FixPosition, GnssPosition, GnssVelocity, Nhc, OdometerScaleBlock, WheelSpeed, Zaru, Zupt};
use ins_core::truth::{Static, Trajectory, TruthPoint, TurnTrajectory};
use ins_core::{Geodetic, GpsTime, NavState, earth};
use nalgebra::{UnitQuaternion, Vector3};

fn turn() -> TurnTrajectory {
    TurnTrajectory {
        origin: Geodetic::from_degrees(44.23, -76.47, 80.0),
        speed0_mps: 8.0,
        accel_mps2: 0.7,
        heading0_rad: 0.4,
        turn_rate_radps: 0.25,
    }
}

fn nav_of(p: &TruthPoint) -> NavState {
    NavState {
        time: GpsTime::from_week_sow(1485, 152143.0).unwrap(),
        pos_e_m: p.pos_e_m,
        vel_e_mps: p.vel_e_mps,
        att_be: p.att_be,
    }
}

fn omega_ib_b(p: &TruthPoint) -> Vector3<f64> {
    p.omega_eb_b_radps + p.att_be.inverse() * earth::omega_ie_e()
}

/// Earth-relative velocity of a body point, ECEF, by a central difference of its position over +-1 ms (the
/// truncation error, jerk * dt^2 / 6, is below 1e-6 m/s for these trajectories).
fn point_vel_e(traj: &impl Trajectory, t: f64, l: &Vector3<f64>) -> Vector3<f64> {
    let dt = 1e-3;
    let r = |t: f64| {
        let p = traj.at(t);
        p.pos_e_m + p.att_be * l
    };
    (r(t + dt) - r(t - dt)) / (2.0 * dt)
}

#[test]
fn gnss_position_and_velocity_match_truth() {
    let traj = turn();
    let l = Vector3::new(0.8, -0.3, -1.4);
    for k in 0..20 {
        let t = k as f64 * 1.7;
        let p = traj.at(t);
        let nav = nav_of(&p);
        let ant = p.pos_e_m + p.att_be * l;
        let g = earth::ecef_to_geodetic(&ant);
        let pos = GnssPosition::new(FixPosition::Geodetic(g), Vector3::new(0.01, 0.01, 0.02), l).unwrap();
        // 1 mm: the geodetic round trip is exact to 0.1 mm (ins-core), the model adds no approximation.
        assert!(pos.measurement(&nav).unwrap().innovation.norm() < 1e-3);
        let v_ant = point_vel_e(&traj, t, &l);
        let vel = GnssVelocity::new(v_ant, Vector3::new(0.02, 0.02, 0.04), l, omega_ib_b(&p)).unwrap();
        // 1 mm/s, against the differenced truth positions.
        let dz = vel.measurement(&nav).unwrap().innovation;
        assert!(dz.norm() < 1e-3, "t {t}: {dz}");
    }
}

#[test]
fn wheel_speed_and_nhc_match_truth() {
    let traj = turn();
    let l_wheel = Vector3::new(-1.2, 0.75, 1.1);
    let scale = 0.03; // the odometer reads 3 % high
    for k in 0..20 {
        let t = k as f64 * 1.3;
        let p = traj.at(t);
        let nav = nav_of(&p);
        let v_b = p.att_be.inverse() * point_vel_e(&traj, t, &l_wheel);
        let w = WheelSpeed::new((1.0 + scale) * v_b.x, 0.05, l_wheel, omega_ib_b(&p))
            .unwrap()
            .with_odometer_scale(scale, OdometerScaleBlock::Estimated)
            .unwrap();
        let dz = w.measurement(&nav).unwrap().innovation[0];
        assert!(dz.abs() < 1e-3, "t {t}: {dz}");
        // the point has a lateral speed (it is off the turning axis): the NHC model predicts exactly it
        let nhc = Nhc::new(0.1, 0.1, l_wheel, omega_ib_b(&p)).unwrap();
        let h = nhc.predict(&nav);
        assert!((h.x - v_b.y).abs() < 1e-3 && (h.y - v_b.z).abs() < 1e-3);
        // on the vertical through the IMU (which moves along its heading) there is no lateral or vertical speed
        let nhc0 = Nhc::new(0.1, 0.1, Vector3::new(0.0, 0.0, 1.0), omega_ib_b(&p)).unwrap();
        assert!(nhc0.measurement(&nav).unwrap().innovation.norm() < 1e-3);
    }
}

#[test]
fn zupt_and_zaru_at_rest() {
    let s = Static {
        position: Geodetic::from_degrees(44.23, -76.47, 80.0),
        att_bn: UnitQuaternion::from_euler_angles(0.02, -0.01, 2.0),
    };
    let p = s.at(0.0);
    let nav = nav_of(&p);
    assert!(Zupt::new(0.01).unwrap().measurement(&nav).unwrap().innovation.norm() < 1e-12);
    // the gyros of a stationary IMU sense Earth rate only
    let m = Zaru::new(omega_ib_b(&p), 1e-5).unwrap().measurement(&nav).unwrap();
    assert!(m.innovation.norm() < 1e-15);
}

#[test]
fn bad_inputs_are_typed_errors() {
    use gnss_obs::Error;
    let l = Vector3::zeros();
    let e = GnssPosition::new(FixPosition::Ecef(Vector3::new(f64::NAN, 0.0, 0.0)), Vector3::repeat(0.1), l);
    assert!(matches!(e, Err(Error::NonFinite { .. })));
    let e = GnssPosition::new(FixPosition::Ecef(Vector3::new(6.4e6, 0.0, 0.0)), Vector3::new(0.1, 0.0, 0.1), l);
    assert!(matches!(e, Err(Error::NonPositiveSigma { .. })));
    assert!(matches!(Zupt::new(-1.0), Err(Error::NonPositiveSigma { .. })));
    assert!(matches!(WheelSpeed::new(f64::INFINITY, 0.1, l, l), Err(Error::NonFinite { .. })));
    assert!(matches!(Nhc::new(0.1, 0.0, l, l), Err(Error::NonPositiveSigma { .. })));
    let nav = NavState { pos_e_m: Vector3::new(f64::NAN, 0.0, 0.0), ..nav_of(&turn().at(0.0)) };
    assert!(matches!(Zupt::new(0.1).unwrap().measurement(&nav), Err(Error::NonFinite { .. })));
}

#[test]
fn position_noise_is_rotated_and_floored() {
    let g = Geodetic::from_degrees(44.23, -76.47, 80.0);
    let m = GnssPosition::new(FixPosition::Geodetic(g), Vector3::new(0.001, 0.3, 0.5), Vector3::zeros()).unwrap();
    let r = m.noise_cov();
    let c = earth::c_ne(g.lat_rad, g.lon_rad);
    let r_ned = c.transpose() * r * c;
    // north sigma 1 mm is raised to the 1 cm floor; east and down kept
    approx::assert_relative_eq!(r_ned[(0, 0)], 1e-4, epsilon = 1e-12);
    approx::assert_relative_eq!(r_ned[(1, 1)], 0.09, epsilon = 1e-12);
    approx::assert_relative_eq!(r_ned[(2, 2)], 0.25, epsilon = 1e-12);
    approx::assert_relative_eq!(r_ned[(0, 1)], 0.0, epsilon = 1e-12);
}
