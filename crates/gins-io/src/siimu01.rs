//! SiIMU01 serial captures: the raw bytes as the receiver logged them, and a time-mark file giving the
//! receive time of byte offsets (the receiver's first-byte interrupt), decoded through `imu-siimu01`'s
//! streaming decoder.
//!
//! **Capture file**: the bytes of the serial line, any number of frames ([`imu_siimu01::FRAME_LEN`] bytes
//! each, layout in `imu-siimu01`), with whatever garbage the line picked up (the decoder resyncs over it).
//!
//! **Time-mark file**: text, one mark per line, exactly 3 fields `byte_offset gps_week sow_s` (separated by
//! white space or commas): the byte offset in the capture (a whole number, inside the capture), the GPS week
//! (0-10000) and the seconds of week (`[0, 604800)`) at which that byte arrived. Offsets and times strictly
//! increase. Lines starting with `#` are comments.
//!
//! What the reader does with each decoded frame:
//! - **repeated** (same counter as the frame before) and **late** (counter behind the sequence) frames are
//!   dropped: they are copies or reorderings of data already used, and using them integrates the same
//!   motion twice;
//! - frames whose status word says the data is **invalid** (gyro or accelerometer built-in-test failure,
//!   power fault, initialising; [`imu_siimu01::Status::is_invalid`]) are **dropped**, not passed on marked:
//!   an [`ins_core::ImuSample`] has no validity flag, so a marked sample would still be integrated by any
//!   consumer that forgets to look, and a BIT-failed increment can be anything. The hole is an ordinary gap
//!   in [`ImuData::gaps`], which the navigator bridges (or refuses, if long) like a lost frame;
//! - **saturated** frames are kept and counted: the clipped increment is still the best value there is, and
//!   holding a neighbour's rates across it would be no better;
//! - frames before the first mark have no time: they are dropped and counted;
//! - a frame with no mark inside its own bytes would be timed by extrapolating from an earlier mark, which
//!   puts the line's idle time (about 6 ms per frame at 115 200 baud and 100 Hz) into its time: the marks
//!   are too sparse, and the capture is refused with an error naming both files, the mark line and the
//!   frame offset. A mark beyond the end of the capture is an error naming its line too.
//!
//! The first byte of every frame then gets the time of its mark (moved by the byte period if the mark is on a
//! later byte of the same frame), and the sample's interval end is that plus `opts.time_offset_s` (a
//! transport latency goes there, negative). Every count, the decoder's own [`imu_siimu01::Stats`] included,
//! comes back in [`CaptureStats`]. A capture that yields no sample is an error ([`Error::EmptyCapture`]).

use std::path::Path;

use imu_siimu01::{Converter, Decoder, DecoderConfig, Mounting, TagSource};
use ins_core::GpsTime;
use nalgebra::UnitQuaternion;

use super::{Error, ImuData, ImuReadOptions, hygiene};

/// One line of a time-mark file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TimeMark {
    /// 1-based line in the mark file.
    pub line: usize,
    /// Byte offset in the capture.
    pub offset: u64,
    /// Receive time of that byte.
    pub time: GpsTime,
}

/// What decoding a capture found besides the samples. Every frame the decoder returned is in exactly one of
/// `samples`, `repeated`, `late`, `invalid`, `untimed`; `saturated` counts samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CaptureStats {
    /// The decoder's own totals: bytes, good frames, lost frames (counter gaps), CRC / length / version
    /// rejections, bytes skipped while resyncing, restarts.
    pub decoder: imu_siimu01::Stats,
    /// Frames turned into samples.
    pub samples: u64,
    /// Frames dropped as repeats (the previous frame's counter).
    pub repeated: u64,
    /// Frames dropped as late (a counter behind the sequence).
    pub late: u64,
    /// Frames dropped because their status word says the data is invalid (BIT failure, power fault,
    /// initialising).
    pub invalid: u64,
    /// Samples with a saturated axis (kept).
    pub saturated: u64,
    /// Frames dropped because they came before the first time mark.
    pub untimed: u64,
    /// Decoder errors (bad CRC, bad header, a truncated last frame) and frames the converter refused.
    pub errors: u64,
}

/// A decoded capture: the samples (with their gaps) and the statistics.
#[derive(Clone, Debug, PartialEq)]
pub struct Capture {
    /// The samples, body frame, in time order.
    pub imu: ImuData,
    /// What the decoder and the reader counted.
    pub stats: CaptureStats,
}

/// Read a time-mark file (format in the module doc).
pub fn read_marks(path: &Path) -> Result<Vec<TimeMark>, Error> {
    let text = super::read_text(path)?;
    let mut out: Vec<TimeMark> = Vec::new();
    for (no, line) in super::lines(&text) {
        let l = line.trim();
        if l.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = l.split(|c: char| c == ',' || c.is_whitespace()).filter(|s| !s.is_empty()).collect();
        let parse_err = |field: &'static str, value: &str, reason: &'static str| Error::Parse {
            file: path.to_path_buf(),
            line: no,
            field,
            value: value.to_string(),
            reason,
        };
        if f.len() != 3 {
            return Err(Error::FieldCount {
                file: path.to_path_buf(),
                line: no,
                found: f.len(),
                expected: "3 (`byte_offset gps_week sow_s`)".into(),
                text: super::excerpt(l),
            });
        }
        let offset: u64 = f[0].parse().map_err(|_| parse_err("byte_offset", f[0], "not a whole number"))?;
        let week: u32 = f[1].parse().map_err(|_| parse_err("gps_week", f[1], "not a whole number"))?;
        if week > super::MAX_GPS_WEEK {
            return Err(parse_err("gps_week", f[1], "beyond week 10000"));
        }
        let sow: f64 = f[2].parse().map_err(|_| parse_err("sow_s", f[2], "not a number"))?;
        if !(sow.is_finite() && (0.0..604_800.0).contains(&sow)) {
            return Err(parse_err("sow_s", f[2], "not in [0, 604800)"));
        }
        let time = GpsTime::from_week_sow(week, sow).map_err(|e| Error::Sample {
            file: path.to_path_buf(),
            line: no,
            source: e,
        })?;
        if let Some(p) = out.last() {
            if offset <= p.offset {
                return Err(parse_err("byte_offset", f[0], "offsets must increase"));
            }
            if time <= p.time {
                return Err(parse_err("sow_s", f[2], "times must increase"));
            }
        }
        out.push(TimeMark { line: no, offset, time });
    }
    if out.is_empty() {
        return Err(Error::Empty { file: path.to_path_buf() });
    }
    Ok(out)
}

/// Decode a capture into body-frame increments (`opts.c_sb` is the mounting, `opts.time_offset_s` is added
/// to every time, `opts.nominal_dt_s` is the frame interval, default 0.01 s). See the module doc for what is
/// dropped, what is an error, and why.
pub fn read_capture(bytes_path: &Path, marks_path: &Path, opts: &ImuReadOptions) -> Result<Capture, Error> {
    super::check_options(bytes_path, opts)?;
    let bytes = std::fs::read(bytes_path).map_err(|source| Error::Io { path: bytes_path.to_path_buf(), source })?;
    let marks = read_marks(marks_path)?;
    let mark_err = |m: &TimeMark, reason: String| Error::Mark {
        capture: bytes_path.to_path_buf(),
        marks: marks_path.to_path_buf(),
        line: m.line,
        offset: m.offset,
        reason,
    };
    if let Some(m) = marks.iter().find(|m| m.offset >= bytes.len() as u64) {
        return Err(mark_err(m, format!("the capture has only {} bytes", bytes.len())));
    }
    let interval_s = opts.nominal_dt_s.unwrap_or(0.01);
    let q = UnitQuaternion::from_rotation_matrix(&opts.c_sb);
    let conv = Converter::new(Mounting::from_rotation(&q), interval_s)
        .map_err(|e| Error::Format { file: bytes_path.to_path_buf(), reason: e.to_string() })?;
    let mut dec =
        Decoder::new(DecoderConfig { interval_ns: (interval_s * 1e9).round() as i64, ..DecoderConfig::default() });
    let mut stats = CaptureStats::default();
    let mut samples = Vec::with_capacity(bytes.len() / imu_siimu01::FRAME_LEN + 1);
    let shift = (opts.time_offset_s * 1e9).round() as i64;
    // The latest mark before a byte offset (for the sparse-marks error).
    let mark_before = |offset: u64| marks[..marks.partition_point(|m| m.offset <= offset)].last();
    let mut handle =
        |item: Result<imu_siimu01::Decoded, imu_siimu01::Error>, stats: &mut CaptureStats| -> Result<(), Error> {
            let d = match item {
                Ok(d) => d,
                Err(_) => {
                    stats.errors += 1;
                    return Ok(());
                }
            };
            match d.sequence {
                imu_siimu01::Sequence::Duplicate => stats.repeated += 1,
                imu_siimu01::Sequence::OutOfOrder { .. } => stats.late += 1,
                _ => {}
            }
            if d.is_repeat_or_late() {
                return Ok(());
            }
            let Some(tag) = d.time else {
                stats.untimed += 1;
                return Ok(());
            };
            if tag.source == TagSource::Extrapolated {
                let m = mark_before(d.offset).ok_or_else(|| Error::Format {
                    file: bytes_path.to_path_buf(),
                    reason: format!("frame at byte {} is timed without a mark before it", d.offset),
                })?;
                return Err(mark_err(
                    m,
                    format!(
                        "time marks too sparse: the frame at byte {} has no mark within its {} bytes and would be \
                     timed {} bytes after this mark, across the line's idle time (one mark per frame is needed)",
                        d.offset,
                        imu_siimu01::FRAME_LEN,
                        d.offset - m.offset
                    ),
                ));
            }
            match conv.convert(&d) {
                Ok(m) if m.status.is_invalid() => stats.invalid += 1,
                Ok(m) => {
                    if m.saturation.any() {
                        stats.saturated += 1;
                    }
                    stats.samples += 1;
                    samples.push(ins_core::ImuSample { t_end: m.sample.t_end.add_nanos(shift), ..m.sample });
                }
                Err(_) => stats.errors += 1,
            }
            Ok(())
        };
    // Bytes before the first mark, then each mark's stretch up to the next mark.
    let first = marks[0].offset as usize;
    for item in dec.feed(&bytes[..first]) {
        handle(item, &mut stats)?;
    }
    for (k, m) in marks.iter().enumerate() {
        let end = marks.get(k + 1).map_or(bytes.len(), |n| n.offset as usize);
        dec.mark_time(m.offset, m.time).map_err(|e| mark_err(m, e.to_string()))?;
        for item in dec.feed(&bytes[m.offset as usize..end]) {
            handle(item, &mut stats)?;
        }
    }
    if dec.finish().is_some() {
        stats.errors += 1;
    }
    stats.decoder = *dec.stats();
    if samples.is_empty() {
        return Err(Error::EmptyCapture { file: bytes_path.to_path_buf(), stats: Box::new(stats) });
    }
    let gaps = hygiene::check_samples(&samples, interval_s, &bytes_path.display().to_string())?;
    Ok(Capture { imu: ImuData { samples, nominal_dt_s: interval_s, gaps }, stats })
}

impl std::fmt::Display for CaptureStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let d = &self.decoder;
        write!(
            f,
            "{} bytes, {} frames decoded, {} samples, {} repeated and {} late dropped, {} invalid (BIT) dropped, \
             {} before the first mark, {} saturated, {} lost, {} decoder errors, {} bytes skipped",
            d.bytes,
            d.frames,
            self.samples,
            self.repeated,
            self.late,
            self.invalid,
            self.untimed,
            self.saturated,
            d.lost_frames,
            self.errors,
            d.skipped_bytes
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marks_with_errors_name_the_line() {
        let dir = std::env::temp_dir().join(format!("gins-siimu-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("m.tag");
        std::fs::write(&p, b"# marks\n0 1485 100.0\n40 1485 99.0\n").unwrap();
        let e = read_marks(&p).unwrap_err().to_string();
        assert!(e.contains(":3:") && e.contains("sow_s"), "{e}");
        std::fs::write(&p, b"0 1485 100.0\n0 1485 101.0\n").unwrap();
        let e = read_marks(&p).unwrap_err().to_string();
        assert!(e.contains(":2:") && e.contains("byte_offset"), "{e}");
        std::fs::write(&p, b"0 1485 nan\n").unwrap();
        assert!(read_marks(&p).unwrap_err().to_string().contains("sow_s"));
        std::fs::write(&p, b"0 1485 100.0 7\n").unwrap();
        let e = read_marks(&p).unwrap_err().to_string();
        assert!(e.contains(":1: 4 fields, expected 3"), "{e}");
    }
}
