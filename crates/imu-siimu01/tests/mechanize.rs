//! End to end with ins-core: encode ideal increments, send them as a time-tagged byte stream, decode, convert
//! and mechanize. Checks that the interval end times and the nominal interval fit the mechanizer's continuity
//! rule and that quantisation costs nothing measurable.

use imu_siimu01::{Converter, Decoder, DecoderConfig, Encoder, Mounting, Sequence, Status};
use ins_core::truth::{self, Static, Trajectory};
use ins_core::{Euler, Geodetic, GpsTime, Mechanizer, NavState};
use nalgebra::{UnitQuaternion, Vector3};

/// Drift after 60 s at rest at 100 Hz, with the receiver's first-byte tags jittered by up to `jitter_ns`.
fn drift_m(jitter_ns: i64) -> f64 {
    let here = Geodetic::from_degrees(51.0, -114.0, 1100.0);
    // Sensor mounted rotated against the body; the truth is given in the body frame.
    let mount = Mounting::from_rotation(&UnitQuaternion::from_euler_angles(0.0, 0.0, core::f64::consts::FRAC_PI_2));
    let path = Static { position: here, att_bn: UnitQuaternion::from_euler_angles(0.02, -0.01, 1.0) };
    let t0 = GpsTime::from_week_sow(1485, 152143.0).unwrap();
    let start = NavState::from_geodetic(t0, &here, &Vector3::zeros(), &Euler::from_quaternion(&path.att_bn));
    let mut ins = Mechanizer::new(start).unwrap();
    let latency_ns = 1_500_000;
    let mut dec = Decoder::new(DecoderConfig { latency_ns, ..DecoderConfig::default() });
    let conv = Converter::new(mount, 0.01).unwrap();
    let mut enc = Encoder::new(60_000); // wraps during the run
    let n = 6000;
    for k in 0..n {
        let (dth_b, dv_b) = truth::exact_increments(&path, k as f64 * 0.01, 0.01, 2);
        let bytes = enc.encode(&mount.to_sensor(&dth_b), &mount.to_sensor(&dv_b), Status(0), 21.0).unwrap();
        let jitter = if jitter_ns == 0 { 0 } else { (k * 7919) % (2 * jitter_ns + 1) - jitter_ns };
        let t_first = t0.add_nanos((k + 1) * 10_000_000 + latency_ns + jitter);
        for item in dec.feed_at(&bytes, t_first) {
            let d = item.unwrap();
            assert!(matches!(d.sequence, Sequence::First | Sequence::Next));
            let m = conv.convert(&d).unwrap();
            ins.step(&m.sample).unwrap();
        }
    }
    assert_eq!(dec.stats().frames, n as u64);
    (ins.state().pos_e_m - path.at(n as f64 * 0.01).pos_e_m).norm()
}

#[test]
fn a_decoded_stream_mechanizes_like_the_truth() {
    // Exact tags: only the quantisation remains. Carried rounding keeps the summed delta-v within one LSB
    // (3.7e-9 m/s) and the summed delta-theta within 1.2e-10 rad, i.e. below 1e-6 m in 60 s; the bound leaves
    // room for the mechanization's own error at rest (below 1e-6 m in 10 s per ins-core's doctest).
    let d = drift_m(0);
    assert!(d < 1e-4, "drift {d} m");
}

#[test]
fn jittered_tags_pass_the_continuity_check() {
    // +-40 us of tag jitter (the paper's tags are good to 10 us): every sample is accepted. The increments are
    // spread over the tagged intervals, so gravity is integrated over up to 40 us too much or too little per
    // step, without accumulation: velocity error at most g * 40 us = 4e-4 m/s, position at most 60 s times that.
    let d = drift_m(40_000);
    assert!(d < 0.025, "drift {d} m");
}
