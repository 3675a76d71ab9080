//! RTKLIB files and the drive_0708 IMU recordings (`rtklibexplorer-gnss-imu/drive_0708`, see its SOURCE.md).
//!
//! - [`read_pos`]: an RTKLIB `.pos` solution (lat/lon/height form, GPST, `yyyy/mm/dd hh:mm:ss.sss` or
//!   `week tow` time), with the optional velocity columns (north-east-**up** in the file, stored NED).
//! - [`read_time_tag`]: an RTKLIB `str2str` time-tag file (`*.tag`).
//! - [`read_drive0708_imu_gpst`]: `imu_1934_raw_gpst.csv`, the raw IMU already mapped onto GPST.
//! - [`read_drive0708_imu_raw`]: `imu_1934.csv` with its `imu_1934.csv.tag`: the same samples, with the IMU's
//!   millisecond counter mapped onto GPST here.
//!
//! The drive_0708 IMU gives acceleration in g ([`STANDARD_GRAVITY_MPS2`]) and rates in deg/s; they are converted
//! to SI and then to body-frame increments over the intervals between consecutive time tags.

use std::path::Path;

use ins_core::{Geodetic, GpsTime};
use nalgebra::Vector3;

use super::kingston::check_lat_lon;
use super::{
    Error, GnssFix, HeightDatum, ImuData, ImuReadOptions, Line, RateRow, Sep, check_header, check_increasing, lines,
    parse_table, rates_to_samples, read_text, seconds_to_ns,
};

/// Standard gravity, m/s^2, the unit "g" of the drive_0708 accelerometer output.
pub const STANDARD_GRAVITY_MPS2: f64 = 9.80665;

/// Seconds between the POSIX epoch (1970-01-01) and the GPS epoch (1980-01-06), counted without leap seconds
/// (RTKLIB's tag files store a POSIX-style count in the GPST scale, so no leap seconds apply).
pub const GPS_EPOCH_POSIX_S: i64 = 315_964_800;

/// Days from 1970-01-01 to a proleptic Gregorian date (H. Hinnant's `days_from_civil`).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// `yyyy/mm/dd` and `hh:mm:ss.sss` (GPST) to a [`GpsTime`].
fn calendar_time(l: &Line<'_>, date: &str, time: &str) -> Result<GpsTime, Error> {
    let bad_date = || l.parse_error("date", date, "not a yyyy/mm/dd date");
    let mut d = date.split('/');
    let (y, m, dd) = match (d.next(), d.next(), d.next(), d.next()) {
        (Some(y), Some(m), Some(dd), None) => (
            y.parse::<i64>().map_err(|_| bad_date())?,
            m.parse::<i64>().map_err(|_| bad_date())?,
            dd.parse::<i64>().map_err(|_| bad_date())?,
        ),
        _ => return Err(bad_date()),
    };
    if !(1980..=2200).contains(&y) || !(1..=12).contains(&m) || !(1..=31).contains(&dd) {
        return Err(bad_date());
    }
    let bad_time = || l.parse_error("time", time, "not a hh:mm:ss.sss time");
    let mut t = time.split(':');
    let (h, mi, s) = match (t.next(), t.next(), t.next(), t.next()) {
        (Some(h), Some(mi), Some(s), None) => (
            h.parse::<i64>().map_err(|_| bad_time())?,
            mi.parse::<i64>().map_err(|_| bad_time())?,
            seconds_to_ns(s).ok_or_else(bad_time)?,
        ),
        _ => return Err(bad_time()),
    };
    if !(0..24).contains(&h) || !(0..60).contains(&mi) || s >= 61_000_000_000 {
        return Err(bad_time());
    }
    let days = days_from_civil(y, m, dd) - days_from_civil(1980, 1, 6);
    Ok(GpsTime::from_nanos((days * 86_400 + h * 3600 + mi * 60) * 1_000_000_000 + s))
}

/// Read an RTKLIB `.pos` file in latitude/longitude/height form with GPST times.
///
/// Header lines (`%`) are skipped; a column header naming UTC/JST times or ECEF/ENU coordinates is rejected
/// (this reader does not convert them). Heights are converted with `datum` (drive_0708's file has heights
/// above MSL). Columns: time (2 fields `date time` or `week tow`), lat, lon (deg), height (m), Q, ns, sdn, sde,
/// sdu, sdne, sdeu, sdun (m), age, ratio, and optionally vn, ve, vu (m/s, north-east-up), sdvn, sdve, sdvu.
/// `sigma_ned_m` is `[sdn, sde, sdu]` (the vertical sigma is the same up or down).
pub fn read_pos(path: &Path, datum: HeightDatum) -> Result<Vec<GnssFix>, Error> {
    let text = read_text(path)?;
    for (no, l) in lines(&text) {
        let l = l.trim_start();
        if !l.starts_with('%') {
            break;
        }
        if l.contains("ratio") || l.contains("latitude") || l.contains("x-ecef") || l.contains("e-baseline") {
            let head = l.trim_start_matches('%').trim_start();
            let unsupported = if head.starts_with("UTC") || head.starts_with("JST") {
                Some("times are not GPST")
            } else if !l.contains("latitude") {
                Some("positions are not latitude/longitude/height")
            } else {
                None
            };
            if let Some(why) = unsupported {
                return Err(Error::Header {
                    file: path.to_path_buf(),
                    line: no,
                    expected: format!("% GPST latitude(deg) longitude(deg) height(m) ... ({why})"),
                    found: l.to_string(),
                });
            }
        }
    }
    const NAMES: [&str; 15] = [
        "date",
        "time",
        "latitude",
        "longitude",
        "height",
        "Q",
        "ns",
        "sdn",
        "sde",
        "sdu",
        "sdne",
        "sdeu",
        "sdun",
        "age",
        "ratio",
    ];
    let rows = parse_table(path, &text, Sep::Whitespace, 0, &['%'], |l| {
        l.require(&NAMES)?;
        let time = if l.fields[0].contains('/') {
            calendar_time(l, l.fields[0], l.fields[1])?
        } else {
            let week = l.whole(0, "week", super::MAX_GPS_WEEK)?;
            let tow = l.f64(1, "tow")?;
            l.week_sow(week, tow, "tow")?
        };
        let lat = l.f64(2, "latitude")?;
        let lon = l.f64(3, "longitude")?;
        check_lat_lon(l, lat, lon, 2)?;
        let h = l.f64(4, "height")?;
        let q = l.whole(5, "Q", 6)?;
        let ns = l.whole(6, "ns", 255)?;
        let sigma = l.vec3(7, ["sdn", "sde", "sdu"])?;
        let (vel, sigma_vel) = if l.fields.len() >= 21 {
            let neu = l.vec3(15, ["vn", "ve", "vu"])?;
            let s = l.vec3(18, ["sdvn", "sdve", "sdvu"])?;
            (Some(Vector3::new(neu.x, neu.y, -neu.z)), Some(s))
        } else {
            (None, None)
        };
        Ok((
            l.no,
            GnssFix {
                time,
                position: Geodetic::from_degrees(lat, lon, datum.to_ellipsoidal_m(h)),
                sigma_ned_m: sigma,
                vel_ned_mps: vel,
                sigma_vel_ned_mps: sigma_vel,
                quality: Some(q as u8),
                num_sats: Some(ns as u8),
            },
        ))
    })?;
    if rows.is_empty() {
        return Err(Error::Empty { file: path.to_path_buf() });
    }
    check_increasing(path, "time", rows.iter().map(|(l, f)| (*l, f.time)))?;
    Ok(rows.into_iter().map(|(_, f)| f).collect())
}

/// An RTKLIB `str2str` time-tag file: when the logged stream started, and the milliseconds since then at which
/// each chunk of bytes arrived.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeTag {
    /// The text header (`TIMETAG RTKLIB ...`).
    pub header: String,
    /// The logging computer's millisecond tick at the start.
    pub tick_at_start_ms: u32,
    /// GPS time of the start.
    pub start: GpsTime,
    /// `(ms since start, byte offset in the logged file)` per chunk, in file order.
    pub records: Vec<(u32, u32)>,
}

impl TimeTag {
    /// The last record's milliseconds since the start (0 without records).
    pub fn last_tick_ms(&self) -> u32 {
        self.records.last().map_or(0, |r| r.0)
    }
}

/// Read an RTKLIB time-tag file: a 60-byte text header, u32 tick, u32 whole seconds of the start time (a
/// POSIX-style count in the GPST scale), f64 fraction of a second, then `(u32 ms, u32 offset)` records; little
/// endian.
pub fn read_time_tag(path: &Path) -> Result<TimeTag, Error> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    let fmt_err = |reason: String| Error::Format { file: path.to_path_buf(), reason };
    const HEAD: usize = 60 + 4 + 4 + 8;
    if bytes.len() < HEAD {
        return Err(fmt_err(format!("{} bytes, shorter than the {HEAD}-byte time-tag header", bytes.len())));
    }
    if !bytes.starts_with(b"TIMETAG RTKLIB") {
        return Err(fmt_err("does not start with `TIMETAG RTKLIB`".into()));
    }
    let u32_at = |i: usize| u32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    let header = String::from_utf8_lossy(&bytes[..60]).trim_end_matches('\0').trim().to_string();
    let tick_at_start_ms = u32_at(60);
    let sec = u32_at(64) as i64;
    let mut f = [0u8; 8];
    f.copy_from_slice(&bytes[68..76]);
    let frac = f64::from_le_bytes(f);
    if !(0.0..1.0).contains(&frac) {
        return Err(fmt_err(format!("start-time fraction {frac} is not in [0, 1)")));
    }
    if sec < GPS_EPOCH_POSIX_S {
        return Err(fmt_err(format!("start time {sec} s is before the GPS epoch")));
    }
    let start = GpsTime::from_nanos((sec - GPS_EPOCH_POSIX_S) * 1_000_000_000 + (frac * 1e9).round() as i64);
    let body = &bytes[HEAD..];
    if body.len() % 8 != 0 {
        return Err(fmt_err(format!("{} record bytes, not a multiple of 8 (truncated file?)", body.len())));
    }
    let records: Vec<(u32, u32)> =
        (0..body.len() / 8).map(|k| (u32_at(HEAD + 8 * k), u32_at(HEAD + 8 * k + 4))).collect();
    if let Some(k) = records.windows(2).position(|w| w[1].0 < w[0].0) {
        return Err(fmt_err(format!(
            "record {} goes back in time ({} ms after {} ms)",
            k + 2,
            records[k + 1].0,
            records[k].0
        )));
    }
    Ok(TimeTag { header, tick_at_start_ms, start, records })
}

const GPST_COLS: [&str; 10] = [
    "gpst_posix_s",
    "gps_week",
    "gps_tow_s",
    "acc_x_g",
    "acc_y_g",
    "acc_z_g",
    "gyro_x_dps",
    "gyro_y_dps",
    "gyro_z_dps",
    "imu_ms_since_powerup",
];

fn rate_row(l: &Line<'_>, first: usize, time: GpsTime) -> Result<RateRow, Error> {
    let a = l.vec3(first, [GPST_COLS[3], GPST_COLS[4], GPST_COLS[5]])?;
    let w = l.vec3(first + 3, [GPST_COLS[6], GPST_COLS[7], GPST_COLS[8]])?;
    Ok(RateRow { line: l.no, time, f_mps2: a * STANDARD_GRAVITY_MPS2, omega_radps: w * core::f64::consts::PI / 180.0 })
}

/// `imu_1934_raw_gpst.csv`: acceleration (g) and rate (deg/s) with GPST week and time of week, converted to SI
/// and to body-frame increments (`opts.c_sb`, `opts.time_offset_s`: drive_0708 needs -0.125 s); the interval of
/// each sample is the difference of consecutive time tags. A repeated or backwards tag is an error naming the
/// line.
pub fn read_drive0708_imu_gpst(path: &Path, opts: &ImuReadOptions) -> Result<ImuData, Error> {
    let text = read_text(path)?;
    check_header(path, &text, &GPST_COLS)?;
    let rows = parse_table(path, &text, Sep::Comma, 1, &[], |l| {
        l.require(&GPST_COLS)?;
        let week = l.whole(1, "gps_week", super::MAX_GPS_WEEK)?;
        let tow = l.f64(2, "gps_tow_s")?;
        let time = l.week_sow(week, tow, "gps_tow_s")?;
        rate_row(l, 3, time)
    })?;
    rates_to_samples(path, "gps_tow_s", &rows, opts)
}

/// `imu_1934.csv` (no header: acc x, y, z (g), gyro x, y, z (deg/s), IMU ms counter) with its RTKLIB time-tag
/// file. The first and last lines of a `str2str` capture are cut mid-line, so both are dropped. The counter is
/// mapped linearly onto GPST so that the first kept sample falls at the tag start time and the last at the start
/// plus the last tag tick (drive_0708: scale 1.000292, the IMU's clock runs slow against the logger's). Then as
/// [`read_drive0708_imu_gpst`].
pub fn read_drive0708_imu_raw(csv: &Path, tag: &Path, opts: &ImuReadOptions) -> Result<ImuData, Error> {
    let tag = read_time_tag(tag)?;
    let text = read_text(csv)?;
    const NAMES: [&str; 7] = ["acc_x_g", "acc_y_g", "acc_z_g", "gyro_x_dps", "gyro_y_dps", "gyro_z_dps", "imu_ms"];
    // Drop the last non-empty line (cut mid-line by the capture); `parse_table` drops the first as a header.
    let body_end = text.trim_end().rfind('\n').unwrap_or(0);
    let parsed = parse_table(csv, &text[..body_end], Sep::Comma, 1, &[], |l| {
        l.require(&NAMES)?;
        let ms = l.whole(6, "imu_ms", u32::MAX)?;
        // The time is filled in below, once the counter span is known.
        Ok((rate_row(l, 0, GpsTime::EPOCH)?, ms))
    })?;
    if parsed.len() < 2 {
        return Err(Error::Empty { file: csv.to_path_buf() });
    }
    for w in parsed.windows(2) {
        let ((prev, prev_ms), (row, ms)) = (&w[0], &w[1]);
        if ms <= prev_ms {
            let order = if ms == prev_ms { super::TimeOrder::Duplicate } else { super::TimeOrder::Backwards };
            return Err(Error::TimeOrder {
                file: csv.to_path_buf(),
                line: row.line,
                field: "imu_ms",
                order,
                time: GpsTime::from_nanos(*ms as i64 * 1_000_000),
                previous: GpsTime::from_nanos(*prev_ms as i64 * 1_000_000),
                previous_line: prev.line,
            });
        }
    }
    let ms0 = parsed[0].1;
    let span_ms = (parsed[parsed.len() - 1].1 - ms0) as f64;
    let scale = tag.last_tick_ms() as f64 / span_ms;
    if !(0.99..=1.01).contains(&scale) {
        return Err(Error::Format {
            file: csv.to_path_buf(),
            reason: format!(
                "IMU counter span {span_ms} ms does not match the time tag's {} ms (scale {scale})",
                tag.last_tick_ms()
            ),
        });
    }
    let rows: Vec<RateRow> = parsed
        .into_iter()
        .map(|(mut r, ms)| {
            r.time = tag.start.add_nanos(((ms - ms0) as f64 * 1e6 * scale).round() as i64);
            r
        })
        .collect();
    rates_to_samples(csv, "imu_ms", &rows, opts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calendar_matches_week_and_tow() {
        // 2025/07/08 19:34:18.499 GPST is week 2374, TOW 243258.499 (drive_0708 SOURCE.md).
        let l = Line { file: Path::new("x"), no: 1, fields: &[] };
        let t = calendar_time(&l, "2025/07/08", "19:34:18.499").unwrap();
        assert_eq!(t, GpsTime::from_week_sow(2374, 243258.499).unwrap());
        assert_eq!(days_from_civil(1970, 1, 1), 0);
        assert_eq!(days_from_civil(1980, 1, 6) * 86_400, GPS_EPOCH_POSIX_S);
    }

    #[test]
    fn seconds_parse_exactly() {
        assert_eq!(seconds_to_ns("18.499"), Some(18_499_000_000));
        assert_eq!(seconds_to_ns("7"), Some(7_000_000_000));
        assert_eq!(seconds_to_ns("0.0000000015"), Some(2));
        assert_eq!(seconds_to_ns("-1.0"), None);
        assert_eq!(seconds_to_ns("1.2e3"), None);
        assert_eq!(seconds_to_ns(""), None);
    }
}
