//! Property test: any sequence of IMU samples and fixes a device or a user can produce (non-finite values,
//! zero and negative sigmas, time going backwards, duplicates, gaps, absurd rates) gives errors, never a
//! panic, and the navigation state stays finite.

use gins::io::GnssFix;
use gins::nav::{NavConfig, Navigator};
use ins_core::{Geodetic, GpsTime, ImuSample};
use nalgebra::Vector3;
use proptest::prelude::*;

#[derive(Clone, Debug)]
enum Input {
    Imu { dt_ms: i64, w: [f64; 3], f: [f64; 3], interval_s: f64 },
    Fix { north_m: f64, sigma_m: f64, at_now: bool },
    Velocity { vn: f64, ve: f64, sigma: f64 },
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -20.0..20.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-1e300),
        1 => Just(0.0),
    ]
}

fn input() -> impl Strategy<Value = Input> {
    prop_oneof![
        6 => (prop_oneof![8 => Just(10i64), 1 => -20..30i64, 1 => Just(700i64), 1 => Just(0i64)],
              prop::array::uniform3(any_f64()), prop::array::uniform3(any_f64()),
              prop_oneof![8 => Just(0.01), 1 => any_f64()])
            .prop_map(|(dt_ms, w, f, interval_s)| Input::Imu { dt_ms, w, f, interval_s }),
        2 => (any_f64(), prop_oneof![6 => 0.01..5.0f64, 1 => Just(0.0), 1 => Just(-1.0), 1 => Just(f64::NAN)], any::<bool>())
            .prop_map(|(north_m, sigma_m, at_now)| Input::Fix { north_m, sigma_m, at_now }),
        1 => (any_f64(), any_f64(), prop_oneof![3 => 0.01..1.0f64, 1 => any_f64()])
            .prop_map(|(vn, ve, sigma)| Input::Velocity { vn, ve, sigma }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn no_input_sequence_panics_or_corrupts_the_state(seq in prop::collection::vec(input(), 1..300)) {
        let mut nav = Navigator::new(NavConfig::siimu01()).unwrap();
        let here = Geodetic::from_degrees(44.2, -76.5, 80.0);
        let mut t = GpsTime::from_week_sow(1485, 152143.0).unwrap();
        for i in seq {
            match i {
                Input::Imu { dt_ms, w, f, interval_s } => {
                    t = t.add_nanos(dt_ms * 1_000_000);
                    let s = ImuSample {
                        t_end: t,
                        dt_s: interval_s,
                        dtheta_rad: Vector3::from(w) * 0.01,
                        dv_mps: Vector3::from(f) * 0.01 + Vector3::new(0.0, 0.0, -0.098),
                    };
                    let _ = nav.imu(&s);
                }
                Input::Fix { north_m, sigma_m, at_now } => {
                    let time = if at_now { nav.imu_time().unwrap_or(t) } else { t.add_nanos(-3_000_000) };
                    let fix = GnssFix {
                        time,
                        position: Geodetic { lat_rad: here.lat_rad + north_m / 6.4e6, ..here },
                        sigma_ned_m: Vector3::repeat(sigma_m),
                        vel_ned_mps: None,
                        sigma_vel_ned_mps: None,
                        quality: None,
                        num_sats: None,
                    };
                    let _ = nav.gnss_position(&fix);
                }
                Input::Velocity { vn, ve, sigma } => {
                    if let Some(now) = nav.imu_time() {
                        let _ = nav.gnss_velocity(now, &Vector3::new(vn, ve, 0.0), &Vector3::repeat(sigma));
                    }
                }
            }
            if let Some(st) = nav.state() {
                prop_assert!(st.validate().is_ok(), "state corrupted: {st:?}");
            }
            if let Some(kf) = nav.filter() {
                prop_assert!(kf.covariance().iter().all(|x| x.is_finite()), "covariance not finite");
            }
        }
    }
}
