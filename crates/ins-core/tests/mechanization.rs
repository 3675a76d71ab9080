//! Physics tests of the ECEF mechanization against exact truth.

use ins_core::earth::{self, Geodetic};
use ins_core::truth::{self, Static, Trajectory, TurnTrajectory};
use ins_core::{Compensation, Error, GpsTime, ImuSample, Mechanizer, NavState};
use nalgebra::{UnitQuaternion, Vector3};

fn t0() -> GpsTime {
    GpsTime::from_week_sow(2374, 243_300.0).unwrap()
}

fn start_from_truth<T: Trajectory>(traj: &T, t: GpsTime) -> NavState {
    let p = traj.at(0.0);
    NavState { time: t, pos_e_m: p.pos_e_m, vel_e_mps: p.vel_e_mps, att_be: p.att_be }
}

/// Run `n` steps of `dt_s` from the truth start, with exact increments; return the final state.
fn run<T: Trajectory>(traj: &T, dt_s: f64, n: usize, comp: Compensation) -> NavState {
    let mut ins = Mechanizer::new(start_from_truth(traj, t0())).unwrap().with_compensation(comp);
    let dt_ns = (dt_s * 1e9).round() as i64;
    for k in 0..n {
        let (dth, dv) = truth::exact_increments(traj, k as f64 * dt_s, dt_s, 8);
        let s = ImuSample::new(t0().add_nanos((k as i64 + 1) * dt_ns), dt_s, dth, dv).unwrap();
        ins.step(&s).unwrap();
    }
    *ins.state()
}

fn att_err_rad(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    (a * b.inverse()).angle()
}

#[test]
fn at_rest_for_one_hour_drifts_below_a_centimetre_and_a_microradian() {
    // Error-free increments from the exact Earth rate and gravity at the point: any drift is the
    // algorithm's own. Bounds from the issue: 1 cm and 1 microradian after 1 h at 100 Hz. Measured: at most
    // 0.55 mm (45 deg latitude) and 7e-11 rad; the residual is rounding in the velocity sum.
    for lat_deg in [0.0, 45.0, 80.0] {
        let here = Geodetic::from_degrees(lat_deg, -76.5, 120.0);
        let traj = Static { position: here, att_bn: UnitQuaternion::from_euler_angles(0.02, -0.01, 1.2) };
        let end = run(&traj, 0.01, 360_000, Compensation::TwoSample);
        let truth = traj.at(3600.0);
        let dp = (end.pos_e_m - truth.pos_e_m).norm();
        let da = att_err_rad(&end.att_be, &truth.att_be);
        eprintln!("static lat {lat_deg}: dp {dp:.3e} m da {da:.3e} rad");
        assert!(dp < 0.01, "lat {lat_deg}: position drift {dp} m");
        assert!(da < 1e-6, "lat {lat_deg}: attitude drift {da} rad");
        assert!(end.vel_e_mps.norm() < 1e-5);
    }
}

#[test]
fn constant_rate_turn_with_acceleration_tracks_truth_for_60_s() {
    // A 60 s turn at 6 deg/s while accelerating at 0.5 m/s^2 from 5 m/s, at three latitudes. Measured:
    // 0.06 mm, 6 um/s, 2e-13 rad (the residual is the O(dt^2) trapezoidal position rule and the midpoint
    // gravity/Coriolis). Bounds with ~8x margin: 0.5 mm, 50 um/s, 1e-9 rad.
    for lat_deg in [-33.0, 10.0, 70.0] {
        let traj = TurnTrajectory {
            origin: Geodetic::from_degrees(lat_deg, 151.0, 50.0),
            speed0_mps: 5.0,
            accel_mps2: 0.5,
            heading0_rad: 0.3,
            turn_rate_radps: 6f64.to_radians(),
        };
        let end = run(&traj, 0.01, 6000, Compensation::TwoSample);
        let truth = traj.at(60.0);
        let dp = (end.pos_e_m - truth.pos_e_m).norm();
        let dv = (end.vel_e_mps - truth.vel_e_mps).norm();
        let da = att_err_rad(&end.att_be, &truth.att_be);
        eprintln!("turn lat {lat_deg}: dp {dp:.3e} m dv {dv:.3e} m/s da {da:.3e} rad");
        assert!(dp < 5e-4, "lat {lat_deg}: position error {dp} m");
        assert!(dv < 5e-5, "lat {lat_deg}: velocity error {dv} m/s");
        assert!(da < 1e-9, "lat {lat_deg}: attitude error {da} rad");
    }
}

/// Classic coning: the body axis precesses on a cone. Angular rate (body) of the classic coning motion
/// of half-angle `a` at frequency `w`: `w_ib^b = (-2 w sin^2(a/2), -w sin a sin wt, w sin a cos wt)`,
/// whose integral has a closed form; the true attitude is `q(t) = R_x(a) about a rotating axis`.
struct Coning {
    half_angle_rad: f64,
    freq_radps: f64,
    base: UnitQuaternion<f64>,
}

impl Coning {
    fn q(&self, t: f64) -> UnitQuaternion<f64> {
        // Attitude of classic coning (Savage 7.1.1.3): rotation by angle `a` about the axis
        // (0, cos wt, sin wt) in the reference frame.
        let axis =
            nalgebra::Unit::new_normalize(Vector3::new(0.0, (self.freq_radps * t).cos(), (self.freq_radps * t).sin()));
        UnitQuaternion::from_axis_angle(&axis, self.half_angle_rad)
    }
}

#[test]
fn coning_compensation_beats_the_uncompensated_run_by_ten() {
    // Inertial-space coning with the vehicle otherwise stationary and the Earth not rotating would need a
    // separate integrator; instead compare both runs against the exact attitude built from the same motion.
    // The coning axis frame rotates slowly against ECEF at the site, and we integrate only the attitude part:
    // generate dtheta from the closed-form attitude by the exact rotation-vector of each sub-interval.
    let c =
        Coning { half_angle_rad: 0.02, freq_radps: 2.0 * std::f64::consts::PI * 2.0, base: UnitQuaternion::identity() };
    let dt = 0.01;
    let n = 3000;
    // Body rate w(t) = 2 * vee(q^-1 dq/dt); integrate finely (Simpson) for dtheta.
    let rate = |t: f64| -> Vector3<f64> {
        let h = 1e-6;
        let dq = (c.q(t + h).into_inner() - c.q(t - h).into_inner()) / (2.0 * h);
        let w = c.q(t).inverse().into_inner() * dq * 2.0;
        Vector3::new(w.i, w.j, w.k)
    };
    let mut errs = Vec::new();
    for comp in [Compensation::TwoSample, Compensation::None] {
        // Pure attitude integration, the mechanizer's attitude update without Earth rate: build a
        // quaternion chain with the same coning formula the mechanizer uses.
        let mut q = c.base * c.q(0.0);
        let mut prev: Option<Vector3<f64>> = None;
        for k in 0..n {
            let t = k as f64 * dt;
            let m = 16;
            let hh = dt / m as f64;
            let mut dth = Vector3::zeros();
            for i in 0..=m {
                let wgt = if i == 0 || i == m {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                dth += rate(t + i as f64 * hh) * wgt;
            }
            dth *= hh / 3.0;
            let alpha = match (comp, prev) {
                (Compensation::TwoSample, Some(p)) => dth + p.cross(&dth) / 12.0,
                _ => dth,
            };
            q *= UnitQuaternion::from_scaled_axis(alpha);
            prev = Some(dth);
        }
        errs.push(att_err_rad(&q, &(c.base * c.q(n as f64 * dt))));
    }
    let (with, without) = (errs[0], errs[1]);
    assert!(with * 10.0 < without, "compensated {with} rad vs uncompensated {without} rad");
}

#[test]
fn coning_through_the_mechanizer_reduces_attitude_error() {
    // The same comparison through the real Mechanizer: a coning body at rest on the Earth. Truth attitude
    // C_b^e(t) = C_n^e * q_cone(t); exact increments come from the Trajectory machinery.
    struct ConingAtRest {
        here: Geodetic,
        c: Coning,
    }
    impl Trajectory for ConingAtRest {
        fn at(&self, t: f64) -> truth::TruthPoint {
            let h = 1e-5;
            let q = |t: f64| self.c.q(t);
            let dq = (q(t + h).into_inner() - q(t - h).into_inner()) / (2.0 * h);
            let w = q(t).inverse().into_inner() * dq * 2.0;
            let s = Static { position: self.here, att_bn: q(t) }.at(t);
            truth::TruthPoint { omega_eb_b_radps: Vector3::new(w.i, w.j, w.k), ..s }
        }
    }
    let traj = ConingAtRest {
        here: Geodetic::from_degrees(44.2, -76.5, 80.0),
        c: Coning {
            half_angle_rad: 0.02,
            freq_radps: 2.0 * std::f64::consts::PI * 2.0,
            base: UnitQuaternion::identity(),
        },
    };
    let a = run(&traj, 0.01, 3000, Compensation::TwoSample);
    let b = run(&traj, 0.01, 3000, Compensation::None);
    let truth = traj.at(30.0).att_be;
    let (ea, eb) = (att_err_rad(&a.att_be, &truth), att_err_rad(&b.att_be, &truth));
    eprintln!("coning: {ea:.3e} vs {eb:.3e} rad");
    assert!(ea * 10.0 < eb, "compensated {ea} rad vs uncompensated {eb} rad");
}

#[test]
fn a_gnss_epoch_inside_a_sample_is_reached_exactly() {
    let traj = TurnTrajectory {
        origin: Geodetic::from_degrees(40.1, -105.1, 1600.0),
        speed0_mps: 10.0,
        accel_mps2: 0.2,
        heading0_rad: 1.0,
        turn_rate_radps: 0.1,
    };
    let mut ins = Mechanizer::new(start_from_truth(&traj, t0())).unwrap();
    // 100 Hz samples offset by 3 ms from the whole second.
    let epoch = t0().add_nanos(1_000_000_000);
    let mut k = 0i64;
    let rest;
    loop {
        let t_end = t0().add_nanos(3_000_000 + k * 10_000_000);
        let t_start_s = if k == 0 { 0.0 } else { (3_000_000 + (k - 1) * 10_000_000) as f64 * 1e-9 };
        let dt = t_end.seconds_since(t0()) - t_start_s;
        let (dth, dv) = truth::exact_increments(&traj, t_start_s, dt, 8);
        let s = ImuSample::new(t_end, dt, dth, dv).unwrap();
        if let Some(r) = ins.step_until(&s, epoch).unwrap() {
            rest = Some(r);
            break;
        }
        k += 1;
    }
    assert_eq!(ins.state().time, epoch);
    let truth_at = traj.at(1.0);
    // 5 mm: the constant-rate split of one 10 ms sample under 1 m/s^2 of centripetal acceleration.
    assert!((ins.state().pos_e_m - truth_at.pos_e_m).norm() < 5e-3);
    let r = rest.unwrap();
    ins.step(&r).unwrap();
    assert_eq!(ins.state().time, r.t_end);
}

#[test]
fn bad_steps_leave_the_state_untouched() {
    let here = Geodetic::from_degrees(10.0, 20.0, 0.0);
    let traj = Static { position: here, att_bn: UnitQuaternion::identity() };
    let mut ins = Mechanizer::new(start_from_truth(&traj, t0())).unwrap();
    let before = *ins.state();
    let z = Vector3::zeros();
    // Time going backwards.
    let back = ImuSample { t_end: t0().add_nanos(-10_000_000), dt_s: 0.01, dtheta_rad: z, dv_mps: z };
    assert!(matches!(ins.step(&back), Err(Error::TimeBackwards { .. })));
    // A 0.5 s gap in front of a 10 ms sample.
    let gap = ImuSample { t_end: t0().add_nanos(510_000_000), dt_s: 0.01, dtheta_rad: z, dv_mps: z };
    assert!(matches!(ins.step(&gap), Err(Error::Discontinuity { .. })));
    // Non-finite increments.
    let nan = ImuSample {
        t_end: t0().add_nanos(10_000_000),
        dt_s: 0.01,
        dtheta_rad: Vector3::new(f64::NAN, 0.0, 0.0),
        dv_mps: z,
    };
    assert!(matches!(ins.step(&nan), Err(Error::NonFinite { .. })));
    // Absurd interval.
    let long = ImuSample { t_end: t0().add_nanos(5_000_000_000), dt_s: 5.0, dtheta_rad: z, dv_mps: z };
    assert!(matches!(ins.step(&long), Err(Error::BadInterval { .. })));
    assert_eq!(*ins.state(), before);
    // A corrupted state is refused.
    let mut bad = before;
    bad.pos_e_m.x = f64::INFINITY;
    assert!(ins.correct(bad).is_err());
    assert!(Mechanizer::new(bad).is_err());
    assert_eq!(*ins.state(), before);
}

#[test]
fn gravity_is_consistent_with_geodetic_height() {
    // Sanity on the gravity model the mechanization uses: magnitude drops by about 3.086e-6 s^-2 per metre
    // (free-air gradient) near the surface.
    let g0 = earth::gravity_ecef(&Geodetic::from_degrees(45.0, 0.0, 0.0).to_ecef()).norm();
    let g1 = earth::gravity_ecef(&Geodetic::from_degrees(45.0, 0.0, 1000.0).to_ecef()).norm();
    let grad = (g0 - g1) / 1000.0;
    assert!((grad - 3.086e-6).abs() < 0.02e-6, "free-air gradient {grad}");
}
