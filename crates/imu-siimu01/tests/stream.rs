//! Stream-level tests of the decoder: round trips, damage and resync, sequence bookkeeping, errors, time tags.

use imu_siimu01::{
    Converter, Decoded, Decoder, DecoderConfig, Encoder, Error, FRAME_LEN, Frame, Mounting, Sequence, Status, TagSource,
};
use ins_core::GpsTime;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use proptest::prelude::*;

fn t0() -> GpsTime {
    GpsTime::from_week_sow(1485, 152143.0).unwrap()
}

fn frame(counter: u16) -> Frame {
    Frame {
        counter,
        status: Status(0),
        dtheta_raw: [counter as i32 * 7, -(counter as i32), 1000],
        dv_raw: [5, counter as i32 * 3, -263_000_000],
        temperature_raw: 6400,
        reserved: 0,
    }
}

/// Decode `bytes` fed in chunks of the given sizes (cycled), then finish. Returns good frames and errors.
fn decode_chunked(dec: &mut Decoder, bytes: &[u8], chunks: &[usize]) -> (Vec<Decoded>, Vec<Error>) {
    let (mut good, mut bad) = (Vec::new(), Vec::new());
    let mut pos = 0;
    let mut k = 0;
    while pos < bytes.len() {
        let n = chunks.get(k % chunks.len().max(1)).copied().unwrap_or(bytes.len()).max(1);
        let end = (pos + n).min(bytes.len());
        for item in dec.feed(&bytes[pos..end]) {
            match item {
                Ok(d) => good.push(d),
                Err(e) => bad.push(e),
            }
        }
        pos = end;
        k += 1;
    }
    if let Some(e) = dec.finish() {
        bad.push(e);
    }
    (good, bad)
}

fn arb_frame() -> impl Strategy<Value = Frame> {
    (any::<u16>(), any::<u16>(), any::<[i32; 3]>(), any::<[i32; 3]>(), any::<i16>(), any::<u16>()).prop_map(
        |(counter, status, dtheta_raw, dv_raw, temperature_raw, reserved)| Frame {
            counter,
            status: Status(status),
            dtheta_raw,
            dv_raw,
            temperature_raw,
            reserved,
        },
    )
}

/// What happens to one byte of the clean stream.
#[derive(Clone, Debug)]
enum Damage {
    Keep,
    Flip(u8),
    Delete,
    InsertBefore(Vec<u8>),
}

fn arb_damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        600 => Just(Damage::Keep),
        1 => (0u8..8).prop_map(|b| Damage::Flip(1 << b)),
        1 => Just(Damage::Delete),
        1 => prop::collection::vec(any::<u8>(), 1..50).prop_map(Damage::InsertBefore),
        // Sync-looking garbage, and a partial frame (truncation) inserted.
        1 => Just(Damage::InsertBefore(vec![0xA5, 0x5A, 1, 40, 0, 0])),
        // (Cut before its CRC: with part of the CRC inserted, the bytes that follow could complete a foreign
        // frame by chance, 1 in 256 for one missing byte.)
        1 => (0usize..=36).prop_map(|n| Damage::InsertBefore(frame(999).to_bytes()[..n].to_vec())),
    ]
}

proptest! {
    // 256 cases in CI; PROPTEST_CASES=N for a longer run.
    #![proptest_config(ProptestConfig {
        cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(256),
        ..ProptestConfig::default()
    })]

    #[test]
    fn encode_then_decode_gives_the_frame_back(f in arb_frame(), split in 0usize..=FRAME_LEN) {
        let b = f.to_bytes();
        prop_assert_eq!(Frame::from_bytes(&b).unwrap(), f);
        let mut dec = Decoder::default();
        let (good, bad) = decode_chunked(&mut dec, &b, &[split, FRAME_LEN]);
        prop_assert!(bad.is_empty());
        prop_assert_eq!(good.len(), 1);
        prop_assert_eq!(good[0].frame, f);
        prop_assert_eq!(good[0].offset, 0);
    }

    #[test]
    fn si_values_round_trip_within_half_an_lsb(
        g in prop::array::uniform3(-0.24f64..0.24),
        a in prop::array::uniform3(-7.9f64..7.9),
        temp in -100.0f64..100.0,
        counter in any::<u16>(),
    ) {
        let (g, a) = (Vector3::from(g), Vector3::from(a));
        let f = Frame::from_si(counter, Status(0), &g, &a, temp).unwrap();
        prop_assert_eq!(f.status, Status(0));
        let back = Frame::from_bytes(&f.to_bytes()).unwrap();
        prop_assert!((back.dtheta_rad() - g).amax() <= 0.5 * imu_siimu01::layout::DTHETA_LSB_RAD);
        prop_assert!((back.dv_mps() - a).amax() <= 0.5 * imu_siimu01::layout::DV_LSB_MPS);
        prop_assert!((back.temperature_c() - temp).abs() <= 0.5 * imu_siimu01::layout::TEMPERATURE_LSB_C);
    }

    #[test]
    fn any_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..3000), chunks in prop::collection::vec(1usize..100, 1..8)) {
        let mut dec = Decoder::default();
        let (good, _bad) = decode_chunked(&mut dec, &bytes, &chunks);
        prop_assert_eq!(dec.stats().bytes, bytes.len() as u64);
        prop_assert!(good.len() <= bytes.len() / FRAME_LEN);
    }

    #[test]
    fn any_configuration_and_marks_never_panic(
        interval_ns in any::<i64>(), byte_period_ns in any::<i64>(), latency_ns in any::<i64>(),
        marks in prop::collection::vec((0u64..400, any::<i64>()), 0..6),
        counters in prop::collection::vec(any::<u16>(), 0..8),
    ) {
        let mut dec = Decoder::new(DecoderConfig { interval_ns, byte_period_ns, latency_ns });
        for (offset, t) in marks {
            let _ = dec.mark_time(offset, GpsTime::from_nanos(t));
        }
        let bytes: Vec<u8> = counters.iter().flat_map(|&c| frame(c).to_bytes()).collect();
        let (good, _) = decode_chunked(&mut dec, &bytes, &[13]);
        prop_assert_eq!(good.len(), counters.len());
        let conv = Converter::new(Mounting::identity(), 0.01).unwrap();
        for d in &good {
            let _ = conv.convert(d);
        }
    }

    #[test]
    fn fragments_of_frames_never_panic(
        parts in prop::collection::vec((0u16..4, 0usize..=FRAME_LEN, any::<u8>(), 0usize..FRAME_LEN), 0..80),
        chunks in prop::collection::vec(1usize..60, 1..5),
    ) {
        // Streams built of frame prefixes with a byte patched: reach every path of the state machine.
        let mut bytes = Vec::new();
        for (c, n, v, at) in parts {
            let mut b = frame(c).to_bytes();
            if at < n { b[at] = v; }
            bytes.extend_from_slice(&b[..n]);
        }
        let mut dec = Decoder::default();
        let (good, _bad) = decode_chunked(&mut dec, &bytes, &chunks);
        prop_assert_eq!(dec.stats().bytes, bytes.len() as u64);
        for d in &good {
            prop_assert_eq!(&bytes[d.offset as usize..d.offset as usize + FRAME_LEN], &d.frame.to_bytes()[..]);
        }
    }

    #[test]
    fn damage_loses_only_the_damaged_frames(
        damage in prop::collection::vec(arb_damage(), 60 * FRAME_LEN),
        first in any::<u16>(),
        chunks in prop::collection::vec(1usize..200, 1..6),
    ) {
        let n = 62usize;
        let clean: Vec<u8> = (0..n).flat_map(|k| frame(first.wrapping_add(k as u16)).to_bytes()).collect();
        // The first and the last frame stay clean so every damaged frame lies inside a counter gap.
        let mut stream = clean[..FRAME_LEN].to_vec();
        let mut touched = vec![false; n];
        // Where each frame's first byte lands in the damaged stream.
        let mut at = vec![0usize; n];
        for pos in FRAME_LEN..(n - 1) * FRAME_LEN {
            // (Shrinking may shorten the damage list: the rest of the stream is then clean.)
            let dmg = damage.get(pos - FRAME_LEN).unwrap_or(&Damage::Keep);
            let k = pos / FRAME_LEN;
            let first_byte = pos % FRAME_LEN == 0;
            if let Damage::InsertBefore(ins) = dmg {
                stream.extend_from_slice(ins);
                // Bytes inserted before a frame's first byte lie between frames: no frame is touched.
                if !first_byte { touched[k] = true; }
            }
            if first_byte { at[k] = stream.len(); }
            match dmg {
                Damage::Keep | Damage::InsertBefore(_) => stream.push(clean[pos]),
                Damage::Flip(m) => { stream.push(clean[pos] ^ m); touched[k] = true; }
                Damage::Delete => touched[k] = true,
            }
        }
        at[n - 1] = stream.len();
        stream.extend_from_slice(&clean[(n - 1) * FRAME_LEN..]);
        let mut dec = Decoder::default();
        let (good, _bad) = decode_chunked(&mut dec, &stream, &chunks);
        // Every untouched frame must come out, in order. A damaged frame may survive by chance (a copy of its
        // first byte inserted after it, or the byte before it equal to the deleted sync byte, gives it back
        // whole); such a frame must then be really there in the stream, byte for byte.
        let index = |c: u16| c.wrapping_sub(first) as usize;
        let got: Vec<usize> = good.iter().map(|d| index(d.frame.counter)).collect();
        prop_assert!(got.windows(2).all(|w| w[0] < w[1]), "in order, no repeats: {:?}", got);
        for k in (0..n).filter(|&k| !touched[k] && !got.contains(&k)) {
            // The one way to lose an untouched frame: a damaged neighbour made whole again by borrowing its
            // bytes (frame k-1 ends in 0xA5 and loses that byte: the next sync byte completes it). Two good
            // frames cannot share bytes, so the decoder keeps the first.
            let thief = good.iter().any(|d| {
                let j = index(d.frame.counter);
                touched[j] && (d.offset as usize) < at[k] + FRAME_LEN && at[k] < d.offset as usize + FRAME_LEN
            });
            prop_assert!(thief, "untouched frame {} lost", k);
        }
        for d in &good {
            let o = d.offset as usize;
            prop_assert_eq!(&stream[o..o + FRAME_LEN], &d.frame.to_bytes()[..]);
        }
        let damaged = (n - got.len()) as u64;
        prop_assert!(damaged <= touched.iter().filter(|&&t| t).count() as u64);
        prop_assert_eq!(dec.stats().lost_frames, damaged, "damaged frames counted from the counter gaps");
        let lost_in_items: u64 = good.iter().map(|d| match d.sequence { Sequence::Gap { lost } => lost, _ => 0 }).sum();
        prop_assert_eq!(lost_in_items, damaged);
        prop_assert_eq!(dec.stats().duplicates + dec.stats().out_of_order, 0);
    }
}

#[test]
fn one_hour_at_100_hz_with_counter_wraps_and_losses() {
    // 360 000 frames: the 16-bit counter wraps five times. Every 997th frame is lost, and one outage of
    // 40 000 frames (400 s, longer than half the counter range) is resolved by the time tags.
    let n: u64 = 360_000;
    let outage = 100_000..140_000u64;
    let mut enc = Encoder::new(0);
    let cfg = DecoderConfig::default();
    let mut dec = Decoder::new(cfg);
    let conv = Converter::new(Mounting::identity(), 0.01).unwrap();
    let dth = Vector3::new(1e-5, -2e-5, 3e-5);
    let dv = Vector3::new(0.0, 0.0, -0.0980665);
    let (mut frames, mut lost, mut wraps, mut last) = (0u64, 0u64, 0u64, None::<u16>);
    let mut sum_dv = Vector3::zeros();
    let mut expect_lost = 0u64;
    let mut chunk = [0u8; 3 * FRAME_LEN];
    for k in 0..n {
        let bytes = enc.encode(&dth, &dv, Status(0), 20.0).unwrap();
        if k % 997 == 500 || outage.contains(&k) {
            expect_lost += 1;
            continue;
        }
        // Receiver tags the first byte: 10 ms per frame plus a jitter of up to 40 us.
        let t = t0().add_nanos(k as i64 * 10_000_000 + (k as i64 * 7919 % 40_000));
        // Feed each frame in three uneven pieces, with a little garbage between frames.
        chunk[..FRAME_LEN].copy_from_slice(&bytes);
        let garbage = (k % 3) as usize;
        chunk[FRAME_LEN..FRAME_LEN + garbage].fill(0xA5);
        let total = FRAME_LEN + garbage;
        let cut = [0, 1 + (k % 17) as usize, 23, total];
        for w in cut.windows(2) {
            let items: Vec<_> = if w[0] == 0 {
                dec.feed_at(&chunk[w[0]..w[1]], t).collect()
            } else {
                dec.feed(&chunk[w[0]..w[1]]).collect()
            };
            for item in items {
                let d = item.unwrap();
                assert_eq!(d.time.unwrap().source, TagSource::Exact);
                assert!(!d.time_backwards);
                if let Sequence::Gap { lost: l } = d.sequence {
                    lost += l;
                }
                if last.is_some_and(|p| d.frame.counter < p) {
                    wraps += 1;
                }
                last = Some(d.frame.counter);
                let m = conv.convert(&d).unwrap();
                assert!(m.is_clean());
                sum_dv += m.sample.dv_mps;
                frames += 1;
            }
        }
    }
    assert_eq!(frames, n - expect_lost);
    assert_eq!(lost, expect_lost);
    assert_eq!(dec.stats().lost_frames, expect_lost);
    assert_eq!(dec.stats().frames, frames);
    assert_eq!(dec.stats().bad_checksum + dec.stats().bad_length + dec.stats().unknown_version, 0);
    assert!(wraps >= 4, "{wraps} wraps");
    // The encoder carries its rounding error, so the summed delta-v of the decoded frames is exact to one LSB
    // (3.7e-9 m/s) per run of lost frames, plus the f64 summation error (about 1e-9 m/s here).
    let expect_z = dv.z * frames as f64;
    assert!((sum_dv.z - expect_z).abs() < 1e-8 * (expect_lost as f64 + 1.0), "{} vs {}", sum_dv.z, expect_z);
}

#[test]
fn header_errors_are_typed_and_the_next_frame_survives() {
    let mut bad_version = frame(1).to_bytes();
    bad_version[2] = 7;
    let mut bad_length = frame(2).to_bytes();
    bad_length[3] = 200;
    let mut bad_crc = frame(3).to_bytes();
    bad_crc[20] ^= 0x10;
    let truncated = &frame(4).to_bytes()[..25];
    let mut stream = Vec::new();
    for part in [&bad_version[..], &frame(5).to_bytes(), &bad_length, &frame(6).to_bytes(), &bad_crc, truncated] {
        stream.extend_from_slice(part);
    }
    stream.extend_from_slice(&frame(7).to_bytes());
    stream.extend_from_slice(&frame(8).to_bytes()[..30]); // cut off at the end of the stream
    let mut dec = Decoder::default();
    let (good, bad) = decode_chunked(&mut dec, &stream, &[11]);
    assert_eq!(good.iter().map(|d| d.frame.counter).collect::<Vec<_>>(), vec![5, 6, 7]);
    assert!(matches!(bad[0], Error::UnknownVersion { offset: 0, version: 7, supported: 1 }));
    assert!(matches!(bad[1], Error::BadLength { offset: 80, length: 200, expected: 40 }));
    assert!(matches!(bad[2], Error::BadChecksum { offset: 160, .. }));
    // The truncated frame runs into frame 7 and fails its CRC; frame 7 is still found.
    assert!(bad.iter().any(|e| matches!(e, Error::BadChecksum { offset: 200, .. })));
    assert!(matches!(bad.last(), Some(Error::Truncated { have: 30, need: 40, .. })));
    assert_eq!(good[2].sequence, Sequence::Next);
    assert_eq!(dec.stats().unknown_version, 1);
    assert_eq!(dec.stats().bad_length, 1);
    assert!(matches!(Frame::from_bytes(truncated), Err(Error::Truncated { have: 25, .. })));
    assert!(matches!(Frame::from_bytes(&[0u8; 40]), Err(Error::NoSync { .. })));
}

#[test]
fn duplicates_out_of_order_and_restarts_are_reported() {
    let order = [10u16, 11, 11, 13, 12, 14, 3, 4, 5];
    let stream: Vec<u8> = order.iter().flat_map(|&c| frame(c).to_bytes()).collect();
    let mut dec = Decoder::default();
    let (good, bad) = decode_chunked(&mut dec, &stream, &[FRAME_LEN]);
    assert!(bad.is_empty());
    let seq: Vec<Sequence> = good.iter().map(|d| d.sequence).collect();
    assert_eq!(
        seq,
        vec![
            Sequence::First,
            Sequence::Next,
            Sequence::Duplicate,
            Sequence::Gap { lost: 1 },
            Sequence::OutOfOrder { expected: 14 },
            Sequence::Next,
            Sequence::OutOfOrder { expected: 15 },
            Sequence::Restart { expected: 15, lost: 0 },
            Sequence::Next,
        ]
    );
    assert!(good[2].is_repeat_or_late() && good[4].is_repeat_or_late() && !good[3].is_repeat_or_late());
    let s = dec.stats();
    assert_eq!((s.duplicates, s.out_of_order, s.restarts, s.lost_frames), (1, 2, 1, 1));
}

#[test]
fn counter_wrap_is_a_plain_successor() {
    let stream: Vec<u8> = [65534u16, 65535, 0, 2].iter().flat_map(|&c| frame(c).to_bytes()).collect();
    let mut dec = Decoder::default();
    let (good, _) = decode_chunked(&mut dec, &stream, &[7]);
    let seq: Vec<Sequence> = good.iter().map(|d| d.sequence).collect();
    assert_eq!(seq, vec![Sequence::First, Sequence::Next, Sequence::Next, Sequence::Gap { lost: 1 }]);
}

#[test]
fn time_tags_exact_within_frame_extrapolated_and_backwards() {
    let cfg = DecoderConfig { latency_ns: 1_000_000, ..DecoderConfig::default() };
    let bp = cfg.byte_period_ns;
    let mut dec = Decoder::new(cfg);
    let b: Vec<u8> = (0..4u16).flat_map(|c| frame(c).to_bytes()).collect();
    let l = FRAME_LEN as u64;
    // Frame 0: mark on its first byte. Frame 1: mark on its 10th byte. Frame 2: no mark (extrapolated from the
    // mark in frame 1). Frame 3: mark on its last byte, too early for the byte period: tagged before frame 2.
    dec.mark_time(0, t0()).unwrap();
    dec.mark_time(l + 9, t0().add_nanos(10_000_000)).unwrap();
    dec.mark_time(4 * l - 1, t0().add_nanos(12_000_000)).unwrap();
    let d: Vec<Decoded> = dec.feed(&b).map(Result::unwrap).collect();
    let tag = |i: usize| d[i].time.unwrap();
    assert_eq!(tag(0).source, TagSource::Exact);
    assert_eq!(tag(0).first_byte, t0());
    assert_eq!(tag(0).interval_end, t0().add_nanos(-1_000_000));
    assert_eq!(tag(1).source, TagSource::WithinFrame);
    assert_eq!(tag(1).first_byte, t0().add_nanos(10_000_000 - 9 * bp));
    assert_eq!(tag(2).source, TagSource::Extrapolated);
    assert_eq!(tag(2).first_byte, t0().add_nanos(10_000_000 + (l as i64 - 9) * bp));
    assert_eq!(tag(3).source, TagSource::WithinFrame);
    assert!(d[3].time_backwards && !d[2].time_backwards);
    assert_eq!(dec.stats().time_backwards, 1);
    // Marks that go back in time or in offset are rejected and counted; decoding goes on.
    let t_late = t0().add_nanos(50_000_000);
    dec.mark_time(dec.position(), t_late).unwrap();
    assert!(matches!(dec.mark_time(dec.position() + 1, t0()), Err(Error::TimeBackwards { .. })));
    assert!(matches!(dec.mark_time(3, t_late), Err(Error::MarkOutOfOrder { offset: 3, .. })));
    let f4 = frame(4).to_bytes();
    let items: Vec<_> = dec.feed_at(&f4, t0()).collect();
    assert!(matches!(items[0], Err(Error::TimeBackwards { .. })));
    let d4 = items[1].as_ref().unwrap();
    assert_eq!(d4.time.unwrap().first_byte, t_late, "the rejected mark is ignored");
    assert_eq!(dec.stats().marks_dropped, 3);
}

#[test]
fn frames_without_marks_have_no_tag_and_do_not_convert() {
    let mut dec = Decoder::default();
    let d: Vec<Decoded> = dec.feed(&frame(1).to_bytes()).map(Result::unwrap).collect();
    assert!(d[0].time.is_none());
    let conv = Converter::new(Mounting::identity(), 0.01).unwrap();
    assert!(matches!(conv.convert(&d[0]), Err(Error::NoTimeTag { offset: 0 })));
}

#[test]
fn conversion_rotates_to_body_and_surfaces_saturation_and_status() {
    let q = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
    let conv = Converter::new(Mounting::from_rotation(&q), 0.01).unwrap();
    let g = Vector3::new(1e-3, 2e-3, -3e-3);
    let a = Vector3::new(0.05, -0.02, -0.098);
    let f = Frame::from_si(7, Status(Status::TEMPERATURE_WARNING), &g, &a, 80.0).unwrap();
    let m = conv.convert_frame(&f, t0()).unwrap();
    // Bound: the rounding of each axis, half an LSB (1e-10 rad, 4e-9 m/s), rotated.
    assert!((m.sample.dtheta_rad - q * g).amax() < 1e-9);
    assert!((m.sample.dv_mps - q * a).amax() < 1e-8);
    assert_eq!(m.sample.dt_s, 0.01);
    assert!(!m.saturation.any() && !m.status.is_invalid() && m.is_clean());
    assert!(m.status.contains(Status::TEMPERATURE_WARNING));
    assert!((m.temperature_c - 80.0).abs() < 0.002);

    // Beyond the field range: clipped, the over-range bit set by the encoder.
    let big = Frame::from_si(8, Status(0), &Vector3::new(0.0, 0.0, 0.3), &Vector3::new(-9.0, 0.0, 0.0), 20.0).unwrap();
    assert_eq!(big.status.gyro_saturated(), [false, false, true]);
    assert_eq!(big.status.accel_saturated(), [true, false, false]);
    assert_eq!(big.dtheta_raw[2], i32::MAX);
    let m = conv.convert_frame(&big, t0()).unwrap();
    assert_eq!(m.saturation.gyro, [false, false, true]);
    assert!(!m.is_clean());
    // Inside the field range but beyond the rated range (+-600 deg/s on y): flagged by the converter.
    let fast = Frame::from_si(9, Status(0), &Vector3::new(0.0, 700f64.to_radians() * 0.01, 0.0), &a, 20.0).unwrap();
    assert_eq!(fast.status, Status(0));
    assert_eq!(conv.convert_frame(&fast, t0()).unwrap().saturation.gyro, [false, true, false]);
    // BIT failure and initialising flags make the sample unclean but still convert.
    let bit = Frame { status: Status(Status::GYRO_BIT_FAIL), ..f };
    assert!(!conv.convert_frame(&bit, t0()).unwrap().is_clean());
    assert!(Status(Status::INITIALISING).is_invalid());
}

#[test]
fn mounting_matrix_must_be_a_rotation() {
    let c = UnitQuaternion::from_euler_angles(0.3, 0.2, -1.0).to_rotation_matrix().into_inner();
    let m = Mounting::from_matrix(&c).unwrap();
    let v = Vector3::new(1.0, 2.0, 3.0);
    assert!((m.to_sensor(&m.to_body(&v)) - v).amax() < 1e-15);
    let mirror = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
    assert!(matches!(Mounting::from_matrix(&mirror), Err(Error::OutOfRange { .. })));
    assert!(matches!(Mounting::from_matrix(&(c * 1.01)), Err(Error::OutOfRange { .. })));
    assert!(Converter::new(Mounting::identity(), 0.0).is_err());
    assert!(Converter::new(Mounting::identity(), f64::NAN).is_err());
}

#[test]
fn encoder_rejects_non_finite_and_keeps_sums_exact() {
    let mut enc = Encoder::new(0);
    assert!(matches!(
        enc.encode(&Vector3::new(f64::NAN, 0.0, 0.0), &Vector3::zeros(), Status(0), 20.0),
        Err(Error::NonFinite { .. })
    ));
    assert_eq!(enc.counter(), 0, "a rejected frame does not use a counter value");
    // 1/3 of an LSB per frame: without the carried residual every frame would round to zero.
    let tiny = imu_siimu01::layout::DTHETA_LSB_RAD / 3.0;
    let mut sum = 0.0;
    for _ in 0..3000 {
        let f = enc.next_frame(&Vector3::new(tiny, 0.0, 0.0), &Vector3::zeros(), Status(0), 20.0).unwrap();
        sum += f.dtheta_rad().x;
    }
    assert!((sum - 1000.0 * imu_siimu01::layout::DTHETA_LSB_RAD).abs() <= imu_siimu01::layout::DTHETA_LSB_RAD);
    assert_eq!(enc.counter(), 3000);
    let s = ins_core::ImuSample::new(t0(), 0.01, Vector3::new(1e-3, 0.0, 0.0), Vector3::zeros()).unwrap();
    let b = enc.encode_sample(&s, Status(0), 20.0).unwrap();
    assert_eq!(Frame::from_bytes(&b).unwrap().counter, 3000);
    let one = imu_siimu01::encode(77, &s.dtheta_rad, &s.dv_mps, Status(Status::INITIALISING), 20.0).unwrap();
    let f = Frame::from_bytes(&one).unwrap();
    assert_eq!((f.counter, f.status), (77, Status(Status::INITIALISING)));
    assert!((f.dtheta_rad() - s.dtheta_rad).amax() <= 0.5 * imu_siimu01::layout::DTHETA_LSB_RAD);
}

#[test]
fn feed_left_unfinished_keeps_the_rest_of_the_input() {
    let stream: Vec<u8> = (0..3u16).flat_map(|c| frame(c).to_bytes()).collect();
    let mut dec = Decoder::default();
    let mut it = dec.feed(&stream);
    let first = it.next().unwrap().unwrap();
    assert_eq!(first.frame.counter, 0);
    assert_eq!(it.remaining().len(), 2 * FRAME_LEN);
    let rest = it.remaining().to_vec();
    let more: Vec<_> = dec.feed(&rest).map(|r| r.unwrap().frame.counter).collect();
    assert_eq!(more, vec![1, 2]);
}

#[test]
fn a_frame_made_whole_by_borrowing_the_next_sync_byte_takes_it() {
    // Found by the damage property test: frame 8 (counter 21193) ends in 0xA5; with that byte deleted, the
    // next frame's sync byte completes it, and the next frame has lost its sync. One frame is lost, counted.
    let first = 21185u16;
    assert_eq!(frame(first + 8).to_bytes()[FRAME_LEN - 1], 0xA5);
    let mut s: Vec<u8> = (0..12).flat_map(|k| frame(first + k).to_bytes()).collect();
    s.remove(9 * FRAME_LEN - 1);
    let mut dec = Decoder::default();
    let (good, bad) = decode_chunked(&mut dec, &s, &[1]);
    let got: Vec<u16> = good.iter().map(|d| d.frame.counter - first).collect();
    assert_eq!(got, vec![0, 1, 2, 3, 4, 5, 6, 7, 8, 10, 11]);
    assert!(bad.is_empty());
    assert_eq!(dec.stats().lost_frames, 1);
}

/// Feed one frame per counter in `frames` with an exact receive-time mark on its first byte at `t0 + steps *
/// 10 ms` (`steps` counted from the first frame); the sequence classes.
fn decode_marked(dec: &mut Decoder, frames: &[(u16, i64)]) -> Vec<Sequence> {
    frames
        .iter()
        .map(|&(c, steps)| {
            let items: Vec<_> = dec.feed_at(&frame(c).to_bytes(), t0().add_nanos(steps * 10_000_000)).collect();
            assert_eq!(items.len(), 1, "{items:?}");
            items[0].as_ref().unwrap().sequence
        })
        .collect()
}

#[test]
fn a_gap_of_a_whole_counter_range_is_a_gap_not_a_duplicate() {
    // The counter returns to the same value after 65 536 intervals: 65 535 frames are missing. The exact
    // time marks say so; a real repeat (the same frame again one frame time later) stays a duplicate.
    let frame_time_steps = 0; // 40 bytes at 115 200 baud is 3.5 ms: rounds to 0 intervals
    let mut dec = Decoder::default();
    let seq = decode_marked(&mut dec, &[(7, 0), (7, 65_536), (7, 65_536 + frame_time_steps), (8, 65_537)]);
    assert_eq!(seq, vec![Sequence::First, Sequence::Gap { lost: 65_535 }, Sequence::Duplicate, Sequence::Next]);
    let s = dec.stats();
    assert_eq!((s.lost_frames, s.duplicates, s.out_of_order), (65_535, 1, 0));

    // One more interval: the counter is one ahead, 65 536 missing; two whole ranges: 131 071 missing.
    let mut dec = Decoder::default();
    let seq = decode_marked(&mut dec, &[(7, 0), (8, 65_537), (8, 65_537 + 131_072)]);
    assert_eq!(seq, vec![Sequence::First, Sequence::Gap { lost: 65_536 }, Sequence::Gap { lost: 131_071 }]);
    assert_eq!(dec.stats().lost_frames, 65_536 + 131_071);
}

#[test]
fn a_counter_restart_with_every_other_frame_lost_resynchronises_at_once() {
    // 20 001 frames, then the device restarts and every other frame is lost on the line: 0, 2, ..., 9998.
    let mut order: Vec<u16> = (0..=20_000).collect();
    order.extend((0..5_000).map(|k| 2 * k));
    let stream: Vec<u8> = order.iter().flat_map(|&c| frame(c).to_bytes()).collect();
    let mut dec = Decoder::default();
    let (good, bad) = decode_chunked(&mut dec, &stream, &[FRAME_LEN * 3 + 1]);
    assert!(bad.is_empty());
    let after: Vec<Sequence> = good[20_001..].iter().map(|d| d.sequence).collect();
    // the first frame after the restart cannot be told from a late frame; the second confirms the restart
    assert_eq!(after[0], Sequence::OutOfOrder { expected: 20_001 });
    assert!(matches!(after[1], Sequence::Restart { expected: 20_001, .. }), "{:?}", after[1]);
    assert!(after[2..].iter().all(|s| *s == Sequence::Gap { lost: 1 }));
    let s = dec.stats();
    assert_eq!((s.out_of_order, s.restarts, s.lost_frames), (1, 1, 4_999));
    assert_eq!(good.iter().filter(|d| d.is_repeat_or_late()).count(), 1);
}

proptest! {
    #[test]
    fn gaps_of_any_length_are_counted_exactly_with_time_marks(
        steps in prop::collection::vec(prop_oneof![1i64..4, 1i64..200_000, Just(65_536i64), Just(131_072i64)], 1..20),
        first in any::<u16>(),
    ) {
        let mut frames = vec![(first, 0i64)];
        let mut t = 0i64;
        for s in &steps {
            t += s;
            let counter = frames[frames.len() - 1].0.wrapping_add(*s as u16);
            frames.push((counter, t));
        }
        let mut dec = Decoder::default();
        let seq = decode_marked(&mut dec, &frames);
        for (k, s) in steps.iter().enumerate() {
            let expect = if *s == 1 { Sequence::Next } else { Sequence::Gap { lost: *s as u64 - 1 } };
            prop_assert_eq!(seq[k + 1], expect, "step {} of {}", k, s);
        }
        prop_assert_eq!(dec.stats().lost_frames, steps.iter().map(|s| *s as u64 - 1).sum::<u64>());
        prop_assert_eq!(dec.stats().duplicates + dec.stats().out_of_order, 0);
    }
}
