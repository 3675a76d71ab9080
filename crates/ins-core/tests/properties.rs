//! Property tests: round trips and invariants.

use ins_core::earth::{self, Geodetic};
use ins_core::truth::{self, Trajectory, TurnTrajectory};
use ins_core::{Euler, GpsTime, ImuSample, Mechanizer, NavState};
use nalgebra::{UnitQuaternion, Vector3};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// Geodetic -> ECEF -> geodetic to 0.1 mm (the bound), from -10 km to 1000 km, poles included.
    #[test]
    fn geodetic_round_trip(lat in -90.0f64..=90.0, lon in -180.0f64..180.0, h in -10_000.0f64..1_000_000.0) {
        let g = Geodetic::from_degrees(lat, lon, h);
        let r = earth::geodetic_to_ecef(&g);
        let back = earth::ecef_to_geodetic(&r);
        let r2 = earth::geodetic_to_ecef(&back);
        prop_assert!((r - r2).norm() < 1e-4, "ECEF mismatch {} m", (r - r2).norm());
        prop_assert!((back.height_m - h).abs() < 1e-4);
        // Latitude error expressed as a distance on the ground.
        prop_assert!((back.lat_rad - g.lat_rad).abs() * 6.4e6 < 1e-4);
    }

    /// Euler -> DCM -> quaternion -> Euler, away from the pitch singularity (|pitch| < 89.9 deg).
    #[test]
    fn euler_dcm_quaternion_round_trip(r in -3.1f64..3.1, p in -1.569f64..1.569, y in -3.1f64..3.1) {
        let e = Euler::new(r, p, y);
        let q = UnitQuaternion::from_matrix(&e.to_dcm());
        prop_assert!((q.angle_to(&e.to_quaternion())).abs() < 1e-9);
        let back = Euler::from_quaternion(&q);
        let back2 = Euler::from_dcm(&e.to_dcm());
        for b in [back, back2] {
            prop_assert!((b.to_quaternion().angle_to(&e.to_quaternion())) < 1e-9);
            prop_assert!((b.roll_rad - r).abs() < 1e-7 && (b.pitch_rad - p).abs() < 1e-9 && (b.heading_rad - y).abs() < 1e-7);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// The attitude quaternion stays unit after many steps of arbitrary (valid) increments.
    #[test]
    fn quaternion_stays_unit(seed_rates in prop::collection::vec((-3.0f64..3.0, -3.0f64..3.0, -3.0f64..3.0), 50..400)) {
        let t0 = GpsTime::from_week_sow(2000, 100.0).unwrap();
        let s0 = NavState::from_geodetic(t0, &Geodetic::from_degrees(30.0, 40.0, 10.0), &Vector3::new(5.0, 0.0, 0.0), &Euler::default());
        let mut ins = Mechanizer::new(s0).unwrap();
        for (k, (a, b, c)) in seed_rates.iter().enumerate() {
            let s = ImuSample::from_rates(t0.add_nanos((k as i64 + 1) * 10_000_000), 0.01, Vector3::new(*a, *b, *c), Vector3::new(0.3, -0.2, -9.8)).unwrap();
            ins.step(&s).unwrap();
            let n = ins.state().att_be.quaternion().norm();
            prop_assert!((n - 1.0).abs() < 1e-12);
        }
    }

    /// Splitting a sample at any fraction and mechanizing both parts equals mechanizing it whole, to within
    /// the size of the neglected two-sample cross terms: 1 mm and 1e-7 rad over a 10 ms sample in a turn.
    #[test]
    fn split_sample_equals_whole(frac in 0.01f64..0.99, k0 in 1usize..50) {
        let traj = TurnTrajectory { origin: Geodetic::from_degrees(44.0, -76.0, 100.0), speed0_mps: 12.0, accel_mps2: 0.4, heading0_rad: 0.2, turn_rate_radps: 0.3 };
        let t0 = GpsTime::from_week_sow(1485, 1000.0).unwrap();
        let p = traj.at(0.0);
        let s0 = NavState { time: t0, pos_e_m: p.pos_e_m, vel_e_mps: p.vel_e_mps, att_be: p.att_be };
        let mut whole = Mechanizer::new(s0).unwrap();
        let sample = |k: usize| {
            let (dth, dv) = truth::exact_increments(&traj, k as f64 * 0.01, 0.01, 4);
            ImuSample::new(t0.add_nanos((k as i64 + 1) * 10_000_000), 0.01, dth, dv).unwrap()
        };
        for k in 0..k0 { whole.step(&sample(k)).unwrap(); }
        let mut split = whole.clone();
        let s = sample(k0);
        whole.step(&s).unwrap();
        let epoch = s.t_start().add_nanos((frac * 1e7).round().clamp(1.0, 9_999_999.0) as i64);
        let rest = split.step_until(&s, epoch).unwrap().unwrap();
        split.step(&rest).unwrap();
        let (a, b) = (whole.state(), split.state());
        prop_assert_eq!(a.time, b.time);
        prop_assert!((a.pos_e_m - b.pos_e_m).norm() < 1e-3);
        prop_assert!((a.vel_e_mps - b.vel_e_mps).norm() < 1e-4);
        prop_assert!(a.att_be.angle_to(&b.att_be) < 1e-7);
    }
}

/// `(|r - d / 1e9| in ns, one ulp of r in ns)`, exactly (integer arithmetic on the bits of `r`).
fn error_ns(r: f64, d_ns: i128) -> (f64, f64) {
    assert!(r.is_finite());
    if r == 0.0 {
        return (d_ns.abs() as f64, 0.0);
    }
    let bits = r.abs().to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    assert!(biased > 0, "subnormal result {r}");
    let mant = ((bits & ((1 << 52) - 1)) | (1 << 52)) as i128 * r.signum() as i128;
    // r = mant * 2^e exactly; for e < 0, |r 1e9 - d| = |mant 1e9 - d 2^-e| / 2^-e
    let e = biased - 1075;
    if e >= 0 {
        (((mant << e) * 1_000_000_000 - d_ns).abs() as f64, 1e9 * (1i128 << e) as f64)
    } else {
        let num = (mant * 1_000_000_000 - (d_ns << -e)).abs();
        (num as f64 / (1i128 << -e) as f64, 1e9 / (1i128 << -e) as f64)
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 5000, ..ProptestConfig::default() })]

    /// Over the whole representable range (up to 2^64 ns apart): no overflow, one ulp of the exact
    /// difference, antisymmetric, and better than 1 ns below 2^23 s.
    #[test]
    fn seconds_since_is_exact_to_one_ulp_over_the_whole_range(
        a in any::<i64>(),
        b in prop_oneof![any::<i64>(), (-1_000_000_000_000_000i64..1_000_000_000_000_000)],
        near in -10_000_000_000_000_000i64..10_000_000_000_000_000,
    ) {
        for (x, y) in [(a, b), (a, a.saturating_add(near)), (i64::MAX, i64::MIN), (i64::MIN, i64::MAX)] {
            let (tx, ty) = (GpsTime::from_nanos(x), GpsTime::from_nanos(y));
            let d = x as i128 - y as i128;
            let r = tx.seconds_since(ty);
            let (err_ns, ulp_ns) = error_ns(r, d);
            prop_assert!(err_ns <= ulp_ns, "{} - {}: {} s, off by {} ns, ulp {} ns", x, y, r, err_ns, ulp_ns);
            prop_assert_eq!(ty.seconds_since(tx), -r);
            prop_assert_eq!(tx - ty, r);
            if d.abs() < (1i128 << 23) * 1_000_000_000 {
                prop_assert!(err_ns < 1.0, "{} - {}: {} s, off by {} ns", x, y, r, err_ns);
            }
        }
    }
}

#[test]
fn seconds_since_at_the_ends_of_the_range() {
    let (lo, hi) = (GpsTime::from_nanos(i64::MIN), GpsTime::from_nanos(i64::MAX));
    // 2^64 - 1 ns: 18 446 744 073.709 551 615 s, to the f64 nearest (ulp 4e-6 s)
    approx::assert_relative_eq!(hi.seconds_since(lo), 18_446_744_073.709_551_615, max_relative = 1e-16);
    assert_eq!(lo.seconds_since(hi), -hi.seconds_since(lo));
    assert_eq!(hi.seconds_since(hi), 0.0);
}
