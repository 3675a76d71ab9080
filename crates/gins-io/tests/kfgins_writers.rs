//! The KF-GINS writers: whatever is written reads back through the strict readers to the same samples and
//! fixes (bit for bit: times from integer nanoseconds, numbers in their shortest round-trip form).

mod common;

use common::scratch;
use gins_io::kfgins::{self, GnssColumns};
use gins_io::{GnssFix, HeightDatum, ImuReadOptions};
use ins_core::{Geodetic, GpsTime, ImuSample};
use nalgebra::Vector3;
use proptest::prelude::*;

fn samples(t0_ns: i64, dts_ns: &[i64], seed: f64) -> Vec<ImuSample> {
    let mut t = GpsTime::from_nanos(t0_ns);
    dts_ns
        .iter()
        .enumerate()
        .map(|(k, &dt)| {
            t = t.add_nanos(dt);
            let x = seed + k as f64;
            let dt_s = dt as f64 * 1e-9;
            ImuSample::new(
                t,
                dt_s,
                Vector3::new(1e-4 * x.sin(), -3e-5 * x.cos(), 2e-6 * x) * dt_s * 100.0,
                Vector3::new(0.01 * x.cos(), 0.003, -9.81) * dt_s,
            )
            .unwrap()
        })
        .collect()
}

proptest! {
    #[test]
    fn imu_round_trip(start_ms in 0i64..600_000_000, dts in prop::collection::vec(5_000_000i64..13_000_000, 2..60), seed in -10.0f64..10.0) {
        let week = 2374i64;
        let t0 = week * 604_800_000_000_000 + start_ms * 1_000_000;
        let s = samples(t0, &dts, seed);
        prop_assume!(s.last().unwrap().t_end.week() == week);
        let dir = scratch("kfgins-imu");
        let path = dir.join("imu.txt");
        kfgins::write_imu(&path, &s).unwrap();
        let back = kfgins::read_imu(&path, &ImuReadOptions { gps_week: week as u32, ..ImuReadOptions::default() }).unwrap();
        prop_assert!(back.gaps.is_empty());
        prop_assert_eq!(back.samples.len(), s.len());
        // Every sample but the first (whose interval the format cannot carry) comes back unchanged.
        prop_assert_eq!(&back.samples[1..], &s[1..]);
        prop_assert_eq!(back.samples[0].t_end, s[0].t_end);
        prop_assert_eq!(back.samples[0].dtheta_rad, s[0].dtheta_rad);
    }
}

#[test]
fn gnss_round_trip_with_and_without_velocity() {
    let t0 = GpsTime::from_week_sow(1485, 152_200.25).unwrap();
    let fixes: Vec<GnssFix> = (0..20)
        .map(|k| GnssFix {
            time: t0.add_nanos(k * 250_000_000),
            position: Geodetic::from_degrees(44.23 + 1e-7 * k as f64, -76.49, 80.0 + 0.01 * k as f64),
            sigma_ned_m: Vector3::new(1.5, 1.25, 3.0),
            vel_ned_mps: (k % 3 != 0).then(|| Vector3::new(3.0, -4.0 + k as f64 * 0.1, 0.25)),
            sigma_vel_ned_mps: (k % 3 != 0).then(|| Vector3::new(0.05, 0.06, 0.1)),
            quality: None,
            num_sats: None,
        })
        .collect();
    let dir = scratch("kfgins-gnss");
    let path = dir.join("gnss.txt");
    kfgins::write_gnss(&path, &fixes, GnssColumns::WithVelocity).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let counts: Vec<usize> = text.lines().map(|l| l.split_whitespace().count()).collect();
    assert_eq!(counts[..3], [7, 13, 13]);
    let back = kfgins::read_gnss(&path, 1485, HeightDatum::Ellipsoid).unwrap();
    assert_eq!(back, fixes);
    kfgins::write_gnss(&path, &fixes, GnssColumns::PositionOnly).unwrap();
    let back = kfgins::read_gnss(&path, 1485, HeightDatum::Ellipsoid).unwrap();
    assert!(back.iter().all(|f| f.vel_ned_mps.is_none() && f.sigma_vel_ned_mps.is_none()));
    assert_eq!(
        back.iter().map(|f| (f.time, f.position)).collect::<Vec<_>>(),
        fixes.iter().map(|f| (f.time, f.position)).collect::<Vec<_>>()
    );
}

#[test]
fn times_out_of_order_or_across_weeks_are_refused() {
    let dir = scratch("kfgins-bad");
    let t0 = GpsTime::from_week_sow(1485, 604_799.995).unwrap();
    let s = samples(t0.as_nanos(), &[1_000_000, 10_000_000], 0.0);
    let e = kfgins::write_imu(&dir.join("imu.txt"), &s).unwrap_err().to_string();
    assert!(e.contains("same GPS week") && e.contains("record 2"), "{e}");
    let mut r = samples(GpsTime::from_week_sow(1485, 10.0).unwrap().as_nanos(), &[10_000_000, 10_000_000], 0.0);
    r.swap(0, 1);
    let e = kfgins::write_imu(&dir.join("imu.txt"), &r).unwrap_err().to_string();
    assert!(e.contains("strictly increase"), "{e}");
    assert!(!dir.join("imu.txt").exists(), "nothing written on an error");
}
