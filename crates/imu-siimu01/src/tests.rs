//! Unit tests on the layout and the CRC that need crate internals.

extern crate std;
use std::collections::HashSet;
use std::string::String;
use std::vec::Vec;

use crate::layout::{self, CRC_OFFSET, FRAME_LEN, LAYOUT};
use crate::{Decoder, Frame, Status, crc32};

fn sample_frame() -> Frame {
    Frame {
        counter: 0x1234,
        status: Status(0x0401),
        dtheta_raw: [123_456, -7_654_321, 2_000_000_000],
        dv_raw: [-1, 0, -2_147_483_648],
        temperature_raw: 25 * 256,
        reserved: 0,
    }
}

#[test]
fn the_documented_table_is_the_layout_table() {
    let mut rendered = String::new();
    layout::write_markdown_table(&mut rendered).unwrap();
    let doc: String = include_str!("lib.rs")
        .lines()
        .filter_map(|l| l.strip_prefix("//! "))
        .filter(|l| l.starts_with('|'))
        .map(|l| std::format!("{l}\n"))
        .collect();
    assert!(doc.contains(&rendered), "crate docs must contain the rendered LAYOUT:\n{rendered}");
    assert_eq!(FRAME_LEN, 40);
    assert!(rendered.contains(&std::format!("bytes ({FRAME_LEN})")));
    assert!(rendered.contains(&std::format!("CRC-32 of bytes 0..{CRC_OFFSET}")));
}

#[test]
fn encoder_writes_every_field_where_the_table_says() {
    let f = sample_frame();
    let b = f.to_bytes();
    let read = |i: usize| layout::read(&b, &LAYOUT[i]);
    assert_eq!(read(layout::idx::SYNC), 0x5AA5);
    assert_eq!(&b[..2], &layout::SYNC_BYTES);
    assert_eq!(read(layout::idx::LENGTH), FRAME_LEN as i64);
    assert_eq!(read(layout::idx::COUNTER), 0x1234);
    assert_eq!(read(layout::idx::DTHETA[1]), -7_654_321);
    assert_eq!(read(layout::idx::DV[2]), i32::MIN as i64);
    assert_eq!(read(layout::idx::CRC) as u32, crc32(&b[..CRC_OFFSET]));
    assert_eq!(Frame::from_bytes(&b).unwrap(), f);
}

/// The error syndrome of each single-bit error of a frame: the XOR of the frame's CRC field and the CRC of its
/// covered bytes changes by this much. The CRC is affine in its input at a fixed length, so the syndrome of
/// any error pattern is the XOR of its bits' syndromes, and a pattern escapes iff that XOR is zero.
fn single_bit_syndromes() -> Vec<u32> {
    let zero = [0u8; CRC_OFFSET];
    let base = crc32(&zero);
    let mut s = Vec::with_capacity(FRAME_LEN * 8);
    for byte in 0..CRC_OFFSET {
        for bit in 0..8 {
            let mut m = zero;
            m[byte] ^= 1 << bit;
            s.push(crc32(&m) ^ base);
        }
    }
    for byte in 0..4 {
        for bit in 0..8 {
            s.push(1u32 << (8 * byte + bit));
        }
    }
    s
}

#[test]
fn every_one_and_two_bit_error_is_rejected_exhaustively() {
    // Direct: flip the bits in a real frame and decode it, both whole and through the stream decoder.
    let good = sample_frame().to_bytes();
    let nbits = FRAME_LEN * 8;
    let flip = |b: &mut [u8; FRAME_LEN], i: usize| b[i / 8] ^= 1 << (i % 8);
    let mut tried = 0usize;
    for i in 0..nbits {
        for j in i..nbits {
            let mut b = good;
            flip(&mut b, i);
            if j != i {
                flip(&mut b, j);
            }
            assert!(Frame::from_bytes(&b).is_err(), "bits {i} and {j}");
            let mut dec = Decoder::default();
            assert!(dec.feed(&b).all(|item| item.is_err()), "stream decoder accepted bits {i} and {j}");
            tried += 1;
        }
    }
    assert_eq!(tried, nbits + nbits * (nbits - 1) / 2);
}

#[test]
fn hamming_distance_is_at_least_five() {
    // Proof by syndromes over all 320 bit positions (CRC field included):
    let s = single_bit_syndromes();
    let set: HashSet<u32> = s.iter().copied().collect();
    // 1 bit: no syndrome is zero. 2 bits: all syndromes distinct.
    assert!(!set.contains(&0));
    assert_eq!(set.len(), s.len());
    // 3 bits: no pair's XOR is a third syndrome. 4 bits: all pair XORs distinct (two pairs sharing a bit
    // would need two equal syndromes, excluded above).
    let mut pairs = Vec::with_capacity(s.len() * s.len() / 2);
    for i in 0..s.len() {
        for j in i + 1..s.len() {
            let x = s[i] ^ s[j];
            assert!(!set.contains(&x), "3-bit error {i}, {j} escapes");
            pairs.push(x);
        }
    }
    pairs.sort_unstable();
    assert!(pairs.windows(2).all(|w| w[0] != w[1]), "some 4-bit error escapes");
}

#[test]
fn quantisation_is_far_below_the_table_2_noise() {
    // Paper Table 2: gyro random walk 1 deg/sqrt(h), accelerometer 1 m/s/sqrt(h); 10 ms frames.
    let dt_s: f64 = 0.01;
    let arw_rad_per_frame = (1.0f64 / 60.0).to_radians() * dt_s.sqrt();
    let vrw_mps_per_frame = (1.0 / 60.0) * dt_s.sqrt();
    let q_gyro = layout::DTHETA_LSB_RAD / 12f64.sqrt();
    let q_acc = layout::DV_LSB_MPS / 12f64.sqrt();
    assert!(arw_rad_per_frame / q_gyro > 8.6e5, "{}", arw_rad_per_frame / q_gyro);
    assert!(vrw_mps_per_frame / q_acc > 1.5e6, "{}", vrw_mps_per_frame / q_acc);
    // And the ranges hold the rated +-1000 deg/s and +-50 g over one frame.
    let max_dtheta = i32::MAX as f64 * layout::DTHETA_LSB_RAD;
    let max_dv = i32::MAX as f64 * layout::DV_LSB_MPS;
    assert!(max_dtheta > 1000f64.to_radians() * dt_s);
    assert!(max_dv > 50.0 * 9.80665 * dt_s);
}
