//! The `serde` feature: a real solution, epoch report and counters of a short run through JSON and back
//! (run with `cargo test -p gins-nav --features serde`).
#![cfg(feature = "serde")]

use gins_nav::{GnssFix, KindCounters, MeasurementKind, NavConfig, NavCounters, Navigator, Observation, Status};
use ins_core::truth::{Static, Trajectory, exact_increments};
use ins_core::{Geodetic, GpsTime, ImuSample};
use nalgebra::{UnitQuaternion, Vector3};

fn round_trip<T: serde::Serialize + serde::de::DeserializeOwned>(v: &T) -> T {
    let text = serde_json::to_string(v).expect("serialize");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{text}: {e}"))
}

/// Ten seconds at rest with 1 Hz fixes: a solution with real covariances and counters.
#[test]
fn solution_report_and_counters_round_trip() {
    let here = Geodetic::from_degrees(44.23, -76.49, 90.0);
    let truth = Static { position: here, att_bn: UnitQuaternion::identity() };
    let t0 = GpsTime::from_week_sow(2200, 100_000.0).unwrap();
    let mut nav = Navigator::new(NavConfig::siimu01()).unwrap();
    let mut report = None;
    for k in 0..1000i64 {
        let (dth, dv) = exact_increments(&truth, k as f64 * 0.01, 0.01, 2);
        let t = t0.add_nanos((k + 1) * 10_000_000);
        nav.imu(&ImuSample::new(t, 0.01, dth, dv).unwrap()).unwrap();
        if (k + 1) % 100 == 0 {
            let p = truth.at(t.seconds_since(t0));
            let fix = GnssFix {
                time: t,
                position: ins_core::earth::ecef_to_geodetic(&p.pos_e_m),
                sigma_ned_m: Vector3::repeat(0.02),
                vel_ned_mps: Some(Vector3::zeros()),
                sigma_vel_ned_mps: Some(Vector3::repeat(0.05)),
                quality: Some(1),
                num_sats: Some(9),
            };
            assert_eq!(round_trip(&fix), fix);
            nav.push(Observation::Position(fix)).unwrap();
            report = Some(nav.end_epoch().unwrap());
        }
    }
    let sol = nav.solution().expect("initialised from the fixes");
    assert_eq!(round_trip(&sol), sol);
    let report = report.unwrap();
    assert!(!report.outcomes.is_empty());
    assert_eq!(round_trip(&report), report);
    let counters = nav.counters().clone();
    assert!(counters.kind(MeasurementKind::Position).offered == 10);
    let text = serde_json::to_string(&counters).unwrap();
    assert!(text.contains(r#""kinds":{"position":{"offered":10,"#), "{text}");
    assert_eq!(serde_json::from_str::<NavCounters>(&text).unwrap(), counters);
    assert_eq!(serde_json::to_string(&Status::Navigating).unwrap(), r#""navigating""#);
}

#[test]
fn user_kinds_are_written_but_not_read_back() {
    let mut c = NavCounters::default();
    c.kinds.insert(MeasurementKind::User("baro"), KindCounters { offered: 3, ..Default::default() });
    c.kinds.insert(MeasurementKind::DoubleDifference, KindCounters { applied: 2, ..Default::default() });
    let text = serde_json::to_string(&c).unwrap();
    assert!(text.contains(r#""double_difference":"#) && text.contains(r#""user:baro":"#), "{text}");
    let e = serde_json::from_str::<NavCounters>(&text).unwrap_err().to_string();
    assert!(e.contains("user:baro"), "{e}");
    let e = serde_json::from_str::<MeasurementKind>(r#""gravity""#).unwrap_err().to_string();
    assert!(e.contains("unknown measurement kind `gravity`"), "{e}");
}

/// The self-calibration estimates of a solution row (every block present, vector and scalar) through JSON
/// and back, exactly.
#[test]
fn calibration_estimates_round_trip() {
    use gins_nav::{CalibrationEstimates, Estimate};
    let v = |x: f64| Estimate { value: Vector3::new(x, -2.0 * x, 0.5), sigma: Vector3::new(0.01, 0.02, 0.03) };
    let s = |x: f64| Estimate { value: x, sigma: x.abs() / 10.0 + 1e-9 };
    let c = CalibrationEstimates {
        time_offset_s: Some(s(-0.2513)),
        antenna_lever_arm_b_m: Some(v(0.7)),
        mounting_rpy_rad: Some(v(0.0123)),
        wheel_scale: Some(s(-0.0112)),
        wheel_latency_s: Some(s(0.187)),
        wheel_lever_arm_b_m: None,
    };
    assert_eq!(round_trip(&c), c);
    assert_eq!(round_trip(&CalibrationEstimates::default()), CalibrationEstimates::default());
}
