//! # imu-siimu01: SiIMU01-style serial frames
//!
//! The seed paper's IMU task: the BAE SiIMU01 sends a message every 10 ms (100 Hz) over RS-232; the
//! receiver time-tags the first byte of each message (to 10 µs) and holds the tag while the rest arrives.
//! This crate turns such a byte stream into time-tagged increment samples for ins-core, and makes such
//! streams (for ins-sim). `no_std`, no allocation.
//!
//! ## Conventions (identical in every gins crate)
//! - **Units**: SI inside (m, s, rad, m/s, m/s^2). A bare `f64` in a public signature carries its unit in its
//!   name (`dt_s`, `temperature_c`). Degrees only at the edges.
//! - **Frames**: ECEF (`e`), NED (`n`), body FRD (`b`). The IMU measures in its **sensor** axes (`s`);
//!   [`Mounting`] holds `C_s^b` (sensor to body) and [`Converter`] applies it, so every [`ImuSample`] out
//!   of this crate is in the body frame. [`Frame`] and [`Saturation`] stay in sensor axes.
//! - **Time**: [`ins_core::GpsTime`], integer nanoseconds. A frame's receive time is the time of its first
//!   byte; its increments cover the interval that ends `latency_ns` before that ([`DecoderConfig`]).
//! - **IMU data**: increments, delta-theta (rad) and delta-v (m/s), as in [`ins_core::ImuSample`].
//! - **Error state**: the workspace's (estimate minus truth, corrections subtracted); not used here.
//!
//! ## The frame layout (this project's, not BAE's)
//! The SiIMU01 reference manual is not public, and no public source gives its byte layout, so this is a
//! layout of this project that fits every public fact: 100 Hz, delta-theta and delta-v for three axes,
//! ranges of +-600 deg/s (x, y), +-1000 deg/s (z) and +-50 g, a status / built-in-test word, a
//! temperature, a frame counter and a checksum. It lives in one table, [`LAYOUT`], which the decoder and
//! the encoder both read; a true layout replaces it in one place. Little-endian; 40 bytes per frame, i.e.
//! 4000 B/s at 100 Hz, 35 % of a 115 200 baud 8N1 line.
//!
//! | field | offset | type | scale (value of 1 LSB) | unit |
//! |---|---|---|---|---|
//! | sync | 0 | u16 | 1 | 0x5AA5 (bytes A5 5A) |
//! | version | 2 | u8 | 1 | 1 |
//! | length | 3 | u8 | 1 | bytes (40) |
//! | counter | 4 | u16 | 1 | frames, wraps at 65536 |
//! | status | 6 | u16 | 1 | bit flags |
//! | dtheta_x | 8 | i32 | 2^-33 | rad |
//! | dtheta_y | 12 | i32 | 2^-33 | rad |
//! | dtheta_z | 16 | i32 | 2^-33 | rad |
//! | dv_x | 20 | i32 | 2^-28 | m/s |
//! | dv_y | 24 | i32 | 2^-28 | m/s |
//! | dv_z | 28 | i32 | 2^-28 | m/s |
//! | temperature | 32 | i16 | 2^-8 | degC |
//! | reserved | 34 | u16 | 1 | 0 |
//! | crc | 36 | u32 | 1 | CRC-32 of bytes 0..36 |
//!
//! (A test checks that this table is what [`layout::write_markdown_table`] renders from [`LAYOUT`].)
//!
//! **Status bits** ([`Status`]): 0-2 gyro x/y/z over range, 3-5 accelerometer x/y/z over range, 6 gyro BIT
//! fail, 7 accelerometer BIT fail, 8 temperature warning, 9 power fault, 10 initialising; 11-15 reserved
//! and passed through.
//!
//! **Ranges**: the i32 increments hold +-0.25 rad (+-1432 deg/s over 10 ms) and +-8 m/s (+-81.6 g), above
//! the rated ranges, so over-range is signalled by the status bits rather than by wrap-around.
//!
//! **Quantisation against the paper's Table 2** (per 10 ms frame; the quantisation noise of a uniform
//! rounding error is LSB/sqrt(12)):
//!
//! | | LSB | quantisation sigma | Table 2 noise per frame | ratio |
//! |---|---|---|---|---|
//! | gyro | 2^-33 rad = 1.16e-10 rad | 3.4e-11 rad | 1 deg/sqrt(h) * sqrt(0.01 s) = 2.9e-5 rad | 8.7e5 |
//! | accelerometer | 2^-28 m/s = 3.7e-9 m/s | 1.1e-9 m/s | 1 m/s/sqrt(h) * sqrt(0.01 s) = 1.7e-3 m/s | 1.5e6 |
//!
//! The bias instabilities (5 deg/h and 0.5 mg) integrate to 2.4e-7 rad and 4.9e-5 m/s per frame, 2 000
//! and 13 000 LSB. The [`Encoder`] carries the rounding error to the next frame, so summed increments
//! stay within one LSB of the truth over any length of stream.
//!
//! **Checksum**: CRC-32/ISO-HDLC over bytes 0..36 ([`crc32`], const tables, no dependency). The tests
//! prove exhaustively that every 1-, 2-, 3- and 4-bit error in a frame is detected.
//!
//! ## Decoding
//! [`Decoder`] takes bytes in any chunking ([`Decoder::feed`]) and yields [`Decoded`] frames and typed
//! [`Error`]s. It checks sync, version and declared length before it buffers a frame; after a bad header,
//! a bad CRC or a truncated frame it drops one byte and searches for sync again, so no good frame after
//! damage is lost. It counts lost frames from counter gaps (wrap-around included) and reports duplicates,
//! out-of-order frames and counter restarts ([`Sequence`]). Time tags: the caller gives the receive time of
//! byte offsets ([`Decoder::mark_time`], [`Decoder::feed_at`]) as a receiver interrupt would; each frame
//! gets the time of its first byte ([`TimeTag`]).
//!
//! ## Speed
//! `benches/decode.rs` (criterion) decodes a 4 MB stream at 480-710 MiB/s, and the same stream with 1 % of
//! its bytes corrupted at 330-450 MiB/s, on the shared development machine (figures in the README).
//!
//! ## Features
//! - `std` (default): use the standard library.
//! - `libm`: build without it (`cargo build -p imu-siimu01 --no-default-features --features libm`).
//!
//! More: `cargo run -p imu-siimu01 --example decode_stream` decodes a damaged, time-marked stream handed
//! over in irregular chunks.
//!
//! ## Example
//! Encode three frames, lose one, feed the stream one byte at a time with a receiver time mark on each
//! frame's first byte, and convert to body-frame samples with a sensor mounted upside down:
//! ```
//! use imu_siimu01::{Converter, Decoder, Encoder, Mounting, Sequence, Status, FRAME_LEN};
//! use ins_core::GpsTime;
//! use nalgebra::{UnitQuaternion, Vector3};
//!
//! let mut enc = Encoder::new(65535); // the counter wraps to 0 after the first frame
//! let dtheta = Vector3::new(1e-4, -2e-4, 3e-3); // rad over 10 ms
//! let dv = Vector3::new(0.01, 0.0, -0.0981); // m/s over 10 ms: at rest, z down
//! let frames: Vec<[u8; FRAME_LEN]> = (0..3).map(|_| enc.encode(&dtheta, &dv, Status(0), 25.0)).collect::<Result<_, _>>()?;
//!
//! let t0 = GpsTime::from_week_sow(1485, 152143.0)?;
//! let mut dec = Decoder::default();
//! let conv = Converter::new(Mounting::from_rotation(&UnitQuaternion::from_euler_angles(core::f64::consts::PI, 0.0, 0.0)), 0.01)?;
//! let mut out = Vec::new();
//! for k in [0usize, 2] { // frame 1 is lost on the line
//!     for (i, byte) in frames[k].iter().enumerate() {
//!         let items: Vec<_> = if i == 0 {
//!             dec.feed_at(core::slice::from_ref(byte), t0.add_nanos(k as i64 * 10_000_000)).collect()
//!         } else {
//!             dec.feed(core::slice::from_ref(byte)).collect()
//!         };
//!         for item in items {
//!             let d = item?;
//!             out.push((d.sequence, conv.convert(&d)?));
//!         }
//!     }
//! }
//! assert_eq!(out.len(), 2);
//! assert_eq!(out[1].0, Sequence::Gap { lost: 1 });
//! assert_eq!(dec.stats().lost_frames, 1);
//! let m = &out[1].1;
//! assert_eq!(m.counter, 1);
//! assert_eq!(m.sample.t_end, t0.add_nanos(20_000_000));
//! // Rolled by 180 deg: body y and z are minus sensor y and z; one LSB is 2^-28 m/s.
//! assert!((m.sample.dv_mps - Vector3::new(0.01, 0.0, 0.0981)).amax() < 1e-8);
//! assert!(m.is_clean());
//! # Ok::<(), imu_siimu01::Error>(())
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

mod convert;
mod crc;
mod decoder;
mod error;
mod frame;
pub mod layout;

pub use convert::{ACCEL_RANGE_MPS2, Converter, GYRO_RANGE_RADPS, ImuMeasurement, Mounting, Saturation};
pub use crc::crc32;
pub use decoder::{Decoded, Decoder, DecoderConfig, Feed, MARK_CAPACITY, Sequence, Stats, TagSource, TimeTag};
pub use error::Error;
pub use frame::{Encoder, Frame, Status, encode};
pub use ins_core::ImuSample;
pub use layout::{FRAME_LEN, FrameBytes, LAYOUT};

#[cfg(all(test, feature = "std"))]
mod tests;
