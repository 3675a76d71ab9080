//! SiIMU01 captures: repeated and late frames are dropped, BIT-failed frames are dropped (a gap the
//! navigator bridges), the decoder's statistics come back with the data, sparse or unusable time marks are
//! errors naming the files and the mark line, and a capture that decodes to nothing is an error.

mod common;

use std::path::PathBuf;

use common::{scratch, write};
use gins_io::{Capture, Error, ImuReadOptions, siimu01};
use imu_siimu01::{FRAME_LEN, Status, encode};
use ins_core::GpsTime;
use nalgebra::Vector3;

const DTH: f64 = 1e-4;
const DV: f64 = -0.098;

/// A capture: frames `(counter, status)` in line order, each marked at its first byte when `marked(k)`
/// (k = position in the stream). A frame arrives at `counter * 10 ms`, except one whose counter does not
/// advance (a repeat, a late copy): it arrives 4 ms after the frame before it.
struct Stream {
    bytes: Vec<u8>,
    marks: String,
}

fn stream(frames: &[(u16, Status)], marked: impl Fn(usize) -> bool) -> Stream {
    let t0 = GpsTime::from_week_sow(2374, 243300.0).unwrap();
    let mut s = Stream { bytes: Vec::new(), marks: "# byte_offset gps_week sow_s\n".into() };
    let mut t = t0;
    let mut last: Option<u16> = None;
    for (k, &(counter, status)) in frames.iter().enumerate() {
        t = match last {
            Some(l) if counter <= l => t.add_nanos(4_000_000),
            _ => t0.add_nanos(counter as i64 * 10_000_000),
        };
        last = Some(last.map_or(counter, |l| l.max(counter)));
        if marked(k) {
            s.marks.push_str(&format!("{} {} {:.9}\n", s.bytes.len(), t.week(), t.sow_s()));
        }
        s.bytes.extend_from_slice(
            &encode(counter, &Vector3::new(DTH, 0.0, 0.0), &Vector3::new(0.0, 0.0, DV), status, 25.0).unwrap(),
        );
    }
    s
}

fn files(s: &Stream) -> (PathBuf, PathBuf) {
    let dir = scratch("capture");
    let bin = dir.join("imu.bin");
    std::fs::write(&bin, &s.bytes).unwrap();
    (bin, write(&dir, "imu.bin.tag", &s.marks))
}

fn read(s: &Stream) -> Result<Capture, Error> {
    let (bin, tag) = files(s);
    siimu01::read_capture(&bin, &tag, &ImuReadOptions::default())
}

#[test]
fn repeated_late_and_bit_fail_frames_are_not_samples() {
    // 100 frames; frame 20 sent twice, a late copy of frame 55 after frame 60, frames 40-49 BIT-failed.
    let mut frames = Vec::new();
    for c in 0..100u16 {
        let st = if (40..50).contains(&c) { Status(Status::GYRO_BIT_FAIL) } else { Status(0) };
        frames.push((c, st));
        if c == 20 {
            frames.push((c, Status(0)));
        }
        if c == 60 {
            frames.push((55, Status(0)));
        }
    }
    let s = stream(&frames, |_| true);
    assert_eq!(s.bytes.len(), 102 * FRAME_LEN);
    let Capture { imu, stats } = read(&s).unwrap();
    assert_eq!(imu.samples.len(), 90);
    assert_eq!(stats.samples, 90);
    assert_eq!((stats.repeated, stats.late, stats.invalid, stats.untimed, stats.errors), (1, 1, 10, 0, 0));
    // The decoder's own totals come back: every good frame, and its counts of repeats and late frames.
    assert_eq!(stats.decoder.frames, 102);
    assert_eq!((stats.decoder.duplicates, stats.decoder.out_of_order, stats.decoder.lost_frames), (1, 1, 0));
    // Every frame is accounted for exactly once.
    assert_eq!(stats.samples + stats.repeated + stats.late + stats.invalid + stats.untimed, stats.decoder.frames);
    // The sum of the increments is that of the 90 good frames (to the frame quantisation, 2^-33 rad each).
    let sum: f64 = imu.samples.iter().map(|s| s.dtheta_rad.x).sum();
    assert!((sum - 90.0 * DTH).abs() < 90.0 * 2f64.powi(-33), "{sum}");
    // The samples are frames 0-39 and 50-99 at their own times; the BIT-failed stretch is one gap of 110 ms
    // (10 frames missing), for the navigator to bridge.
    let t = |c: i64| GpsTime::from_week_sow(2374, 243300.0).unwrap().add_nanos(c * 10_000_000);
    assert!(imu.samples.iter().zip((0..40).chain(50..100)).all(|(s, c)| s.t_end == t(c)));
    assert_eq!(imu.gaps.len(), 1, "{:?}", imu.gaps);
    assert_eq!(imu.gaps[0].missing_samples, 10);
    assert_eq!((imu.gaps[0].start, imu.gaps[0].end), (t(39), t(50)));
}

#[test]
fn sparse_marks_are_an_error_naming_the_mark_line() {
    // One mark per 10 frames: frames between marks would be timed across the line's idle time.
    let frames: Vec<(u16, Status)> = (0..50u16).map(|c| (c, Status(0))).collect();
    let s = stream(&frames, |k| k % 10 == 0);
    let (bin, tag) = files(&s);
    let e = siimu01::read_capture(&bin, &tag, &ImuReadOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, Error::Mark { line: 2, offset: 0, .. }), "{msg}");
    assert!(msg.contains(&bin.display().to_string()) && msg.contains(&format!("{}:2", tag.display())), "{msg}");
    assert!(msg.contains("too sparse") && msg.contains(&format!("byte {FRAME_LEN} ")), "{msg}");
}

#[test]
fn a_mark_beyond_the_capture_names_its_line() {
    let frames: Vec<(u16, Status)> = (0..5u16).map(|c| (c, Status(0))).collect();
    let mut s = stream(&frames, |_| true);
    s.marks.push_str(&format!("{} 2374 243400.0\n", 5 * FRAME_LEN + 100));
    let (bin, tag) = files(&s);
    let e = siimu01::read_capture(&bin, &tag, &ImuReadOptions::default()).unwrap_err();
    assert!(matches!(e, Error::Mark { line: 7, .. }), "{e}");
    assert!(e.to_string().contains("only 200 bytes") || e.to_string().contains("bytes"), "{e}");
}

#[test]
fn frames_before_the_first_mark_are_counted_not_used() {
    let frames: Vec<(u16, Status)> = (0..20u16).map(|c| (c, Status(0))).collect();
    let s = stream(&frames, |k| k >= 5);
    let Capture { imu, stats } = read(&s).unwrap();
    assert_eq!((imu.samples.len(), stats.untimed), (15, 5));
}

#[test]
fn a_capture_that_decodes_to_nothing_is_an_error() {
    // Every frame BIT-failed.
    let frames: Vec<(u16, Status)> = (0..20u16).map(|c| (c, Status(Status::ACCEL_BIT_FAIL))).collect();
    let e = read(&stream(&frames, |_| true)).unwrap_err();
    assert!(matches!(&e, Error::EmptyCapture { stats, .. } if stats.invalid == 20), "{e}");
    assert!(e.to_string().contains("20 invalid"), "{e}");
    // Garbage only (one mark so the mark file is valid).
    let s = Stream { bytes: vec![0x55; 4000], marks: "0 2374 243300.0\n".into() };
    let e = read(&s).unwrap_err();
    assert!(matches!(&e, Error::EmptyCapture { stats, .. } if stats.decoder.skipped_bytes == 4000), "{e}");
}

#[test]
fn saturated_frames_are_kept_and_counted() {
    let frames: Vec<(u16, Status)> =
        (0..20u16).map(|c| (c, if c == 7 { Status(Status::GYRO_SATURATED[2]) } else { Status(0) })).collect();
    let Capture { imu, stats } = read(&stream(&frames, |_| true)).unwrap();
    assert_eq!((imu.samples.len(), stats.saturated), (20, 1));
}
