//! The `serde` feature: every public data type goes through JSON and back unchanged, and reading applies the
//! same checks as the constructors (run with `cargo test -p ins-core --features serde`).
#![cfg(feature = "serde")]

use ins_core::{Euler, Geodetic, GpsTime, ImuSample, NavState};
use nalgebra::Vector3;
use proptest::prelude::*;

fn round_trip<T: serde::Serialize + serde::de::DeserializeOwned>(v: &T) -> T {
    let text = serde_json::to_string(v).expect("serialize");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{text}: {e}"))
}

#[test]
fn gps_time_is_week_and_nanoseconds_of_week() {
    let t = GpsTime::from_week_sow(2374, 243_261.854_000_001).unwrap();
    let text = serde_json::to_string(&t).unwrap();
    assert_eq!(text, r#"{"week":2374,"sow_ns":243261854000001}"#);
    assert_eq!(round_trip(&t), t);
    // Before the GPS epoch: a negative week, the nanoseconds of week still in [0, 1 week).
    let early = GpsTime::from_nanos(-1);
    assert_eq!(serde_json::to_string(&early).unwrap(), r#"{"week":-1,"sow_ns":604799999999999}"#);
    assert_eq!(round_trip(&early), early);
}

#[test]
fn gps_time_refuses_what_is_not_a_time() {
    for bad in [
        r#"{"week":2374,"sow_ns":604800000000000}"#,
        r#"{"week":2374,"sow_ns":-1}"#,
        r#"{"week":20000,"sow_ns":0}"#,
        r#"{"week":2374}"#,
        r#"{"week":2374,"sow_ns":0,"extra":1}"#,
    ] {
        assert!(serde_json::from_str::<GpsTime>(bad).is_err(), "{bad} was accepted");
    }
}

fn state() -> NavState {
    NavState::from_geodetic(
        GpsTime::from_week_sow(1485, 152_143.25).unwrap(),
        &Geodetic::from_degrees(44.2325, -76.4665, 90.1),
        &Vector3::new(10.0, -3.0, 0.2),
        &Euler::from_degrees(1.0, -2.0, 123.0),
    )
}

#[test]
fn nav_state_round_trips_and_is_validated_on_reading() {
    let s = state();
    assert_eq!(round_trip(&s), s);
    let mut v: serde_json::Value = serde_json::to_value(s).unwrap();
    // nalgebra writes the quaternion [i, j, k, w]; a non-unit one is refused.
    v["att_be"] = serde_json::json!([0.0, 0.0, 0.0, 2.0]);
    let e = serde_json::from_value::<NavState>(v).unwrap_err().to_string();
    assert!(e.contains("quaternion norm"), "{e}");
}

#[test]
fn imu_sample_is_validated_on_reading() {
    let t = GpsTime::from_week_sow(1485, 1.0).unwrap();
    let s = ImuSample::new(t, 0.01, Vector3::new(1e-4, 0.0, 0.0), Vector3::new(0.0, 0.0, -0.098)).unwrap();
    assert_eq!(round_trip(&s), s);
    let mut v = serde_json::to_value(s).unwrap();
    v["dt_s"] = serde_json::json!(0.0);
    assert!(serde_json::from_value::<ImuSample>(v).is_err());
}

proptest! {
    /// Any time, any attitude and position: JSON keeps every nanosecond and every bit of the f64 fields
    /// (serde_json writes the shortest representation that parses back to the same f64; parsing it back
    /// exactly needs serde_json's `float_roundtrip` feature, which these tests use).
    #[test]
    fn round_trips_are_exact(ns in any::<i64>(), lat in -1.5f64..1.5, lon in -3.1f64..3.1, h in -100.0f64..9000.0,
                             r in -3.1f64..3.1, p in -1.5f64..1.5, y in -3.1f64..3.1) {
        let t = GpsTime::from_nanos(ns);
        prop_assert_eq!(round_trip(&t), t);
        let g = Geodetic { lat_rad: lat, lon_rad: lon, height_m: h };
        prop_assert_eq!(round_trip(&g), g);
        let e = Euler::new(r, p, y);
        prop_assert_eq!(round_trip(&e), e);
        let s = NavState::from_geodetic(t, &g, &Vector3::new(r, p, y), &e);
        prop_assert_eq!(round_trip(&s), s);
    }
}
