//! SiIMU01 serial captures: the raw bytes as the receiver logged them, and a time-mark file giving the
//! receive time of byte offsets (the receiver's first-byte interrupt), decoded through `imu-siimu01`.
//!
//! Time-mark file: text, one mark per line, `byte_offset gps_week sow_s` (whitespace or commas), offsets
//! increasing; lines starting with `#` are comments. Every decoded frame gets the time of its first byte
//! from the latest mark at or before it (moved by the byte period), then the interval end time
//! `latency_ns` earlier ([`imu_siimu01::DecoderConfig`]).

use std::path::Path;

use imu_siimu01::{Converter, Decoder, DecoderConfig, Mounting};
use ins_core::GpsTime;
use nalgebra::UnitQuaternion;

use super::{Error, ImuData, ImuReadOptions, hygiene};

/// What decoding a capture found besides the samples.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CaptureStats {
    /// Frames decoded.
    pub frames: u64,
    /// Frames lost (from counter gaps).
    pub lost: u64,
    /// Decoder errors (bad CRC, bad header, truncation), each followed by a resync.
    pub errors: u64,
    /// Frames with a saturated axis or a built-in-test failure flagged.
    pub flagged: u64,
}

/// Read the time marks.
pub fn read_marks(path: &Path) -> Result<Vec<(u64, GpsTime)>, Error> {
    let text = super::read_text(path)?;
    let mut out: Vec<(u64, GpsTime)> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let no = i + 1;
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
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
            return Err(parse_err("line", l, "expected `byte_offset gps_week sow_s`"));
        }
        let off: u64 = f[0].parse().map_err(|_| parse_err("byte_offset", f[0], "not a whole number"))?;
        let week: u32 = f[1].parse().map_err(|_| parse_err("gps_week", f[1], "not a whole number"))?;
        if week > 10_000 {
            return Err(parse_err("gps_week", f[1], "beyond week 10000"));
        }
        let sow: f64 = f[2].parse().map_err(|_| parse_err("sow_s", f[2], "not a number"))?;
        if !(sow.is_finite() && (0.0..604_800.0).contains(&sow)) {
            return Err(parse_err("sow_s", f[2], "not in [0, 604800)"));
        }
        let t = GpsTime::from_week_sow(week, sow).map_err(|e| Error::Sample {
            file: path.to_path_buf(),
            line: no,
            source: e,
        })?;
        if let Some(&(po, pt)) = out.last() {
            if off <= po || t <= pt {
                return Err(parse_err("byte_offset", f[0], "marks must increase in offset and time"));
            }
        }
        out.push((off, t));
    }
    if out.is_empty() {
        return Err(Error::Empty { file: path.to_path_buf() });
    }
    Ok(out)
}

/// Decode a capture into body-frame increments (`opts.c_sb` is the mounting, `opts.time_offset_s` is added
/// to every time: a transport latency from the interval end to the first byte goes there, negative). Damaged stretches are skipped by the decoder's resync and counted; frames before the
/// first mark have no time and are counted as errors.
pub fn read_capture(
    bytes_path: &Path,
    marks_path: &Path,
    opts: &ImuReadOptions,
) -> Result<(ImuData, CaptureStats), Error> {
    let bytes = std::fs::read(bytes_path).map_err(|source| Error::Io { path: bytes_path.to_path_buf(), source })?;
    let marks = read_marks(marks_path)?;
    let q = UnitQuaternion::from_rotation_matrix(&opts.c_sb);
    let conv = Converter::new(Mounting::from_rotation(&q), 0.01)
        .map_err(|e| Error::Format { file: bytes_path.to_path_buf(), reason: e.to_string() })?;
    let mut dec = Decoder::new(DecoderConfig::default());
    let mut stats = CaptureStats::default();
    let mut samples = Vec::with_capacity(bytes.len() / imu_siimu01::FRAME_LEN + 1);
    let shift = (opts.time_offset_s * 1e9).round() as i64;
    let mut start = 0usize;
    let mut push = |dec: &mut Decoder, chunk: &[u8], t: Option<GpsTime>, stats: &mut CaptureStats| {
        let items: Vec<_> = match t {
            Some(t) => dec.feed_at(chunk, t).collect(),
            None => dec.feed(chunk).collect(),
        };
        for item in items {
            match item.and_then(|d| conv.convert(&d)) {
                Ok(m) => {
                    stats.frames += 1;
                    if m.status.0 != 0 {
                        stats.flagged += 1;
                    }
                    samples.push(ins_core::ImuSample { t_end: m.sample.t_end.add_nanos(shift), ..m.sample });
                }
                Err(_) => stats.errors += 1,
            }
        }
    };
    for (k, &(off, t)) in marks.iter().enumerate() {
        let off = (off as usize).min(bytes.len());
        if off > start {
            push(&mut dec, &bytes[start..off], None, &mut stats);
        }
        let end = marks.get(k + 1).map(|m| (m.0 as usize).min(bytes.len())).unwrap_or(bytes.len());
        if end > off {
            push(&mut dec, &bytes[off..end], Some(t), &mut stats);
        }
        start = end.max(off);
    }
    stats.lost = dec.stats().lost_frames;
    let nominal = opts.nominal_dt_s.unwrap_or(0.01);
    let gaps = hygiene::check_samples(&samples, nominal, &bytes_path.display().to_string())?;
    Ok((ImuData { samples, nominal_dt_s: nominal, gaps }, stats))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn marks_with_errors_name_the_line() {
        let dir = std::env::temp_dir().join(format!("gins-siimu-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("m.tag");
        std::fs::File::create(&p).unwrap().write_all(b"# marks\n0 1485 100.0\n40 1485 99.0\n").unwrap();
        let e = read_marks(&p).unwrap_err().to_string();
        assert!(e.contains(":3:") && e.contains("byte_offset"), "{e}");
        std::fs::File::create(&p).unwrap().write_all(b"0 1485 nan\n").unwrap();
        assert!(read_marks(&p).unwrap_err().to_string().contains("sow_s"));
    }
}
