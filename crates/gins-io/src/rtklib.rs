//! RTKLIB files and the drive_0708 IMU recordings (rtklibexplorer's GNSS_IMU sample drive).
//!
//! - [`read_pos`]: an RTKLIB `.pos` solution in latitude/longitude/height form with GPST times, white-space
//!   separated, `%` header lines. Exactly **15** fields: time (2 fields: `yyyy/mm/dd hh:mm:ss.sss` or
//!   `week tow`), `latitude longitude` (deg), `height` (m), `Q` (1-6), `ns`, `sdn sde sdu` (m, > 0),
//!   `sdne sdeu sdun` (m: signed square roots of the covariances, `|sdne| <= sqrt(sdn sde)` to the file's
//!   0.1 mm resolution), `age` (s, >= 0), `ratio` (>= 0); or exactly **24** with RTKLIB's velocity output
//!   after them: `vn ve vu` (m/s, north-east-**up**, stored NED), `sdvn sdve sdvu` (m/s, > 0), `sdvne sdveu
//!   sdvun` (signed, as above). Degree-minute-second latitudes, ECEF or ENU positions and UTC/JST times are
//!   other layouts and refused.
//! - [`read_time_tag`]: an RTKLIB `str2str` time-tag file (`*.tag`, binary, layout at the function).
//! - [`read_drive0708_imu_gpst`]: `imu_1934_raw_gpst.csv`, the raw IMU already mapped onto GPST: a header
//!   and exactly **10** comma-separated fields `gpst_posix_s, gps_week, gps_tow_s, acc_x_g, acc_y_g,
//!   acc_z_g, gyro_x_dps, gyro_y_dps, gyro_z_dps, imu_ms_since_powerup`.
//! - [`read_drive0708_imu_raw`]: `imu_1934.csv`, no header, exactly **7** comma-separated fields `acc_x,
//!   acc_y, acc_z (g), gyro_x, gyro_y, gyro_z (deg/s), imu_ms` (first and last lines cut by the capture and
//!   dropped), with its `imu_1934.csv.tag`: the same samples, the IMU's millisecond counter mapped onto GPST
//!   here.
//!
//! The drive_0708 IMU gives acceleration in g ([`STANDARD_GRAVITY_MPS2`]) and rates in deg/s in its sensor
//! axes; they are converted to SI (limited to [`ins_core::MAX_SPECIFIC_FORCE_MPS2`] and
//! [`ins_core::MAX_RATE_RADPS`] per axis) and then to body-frame increments over the intervals between
//! consecutive time tags. Ranges elsewhere: latitude `[-90, 90]`, longitude `[-180, 360]`, height
//! `[-1000, 100000]` m, speeds up to [`crate::MAX_SPEED_MPS`].

use std::path::Path;

use ins_core::GpsTime;
use nalgebra::Vector3;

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
/// above MSL). Fields: 15 or 24, see the module doc. `sigma_ned_m` is `[sdn, sde, sdu]` (the vertical sigma
/// is the same up or down); the velocity and its sigmas fill `vel_ned_mps` and `sigma_vel_ned_mps`.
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
    const NAMES: [&str; 24] = [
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
        "vn",
        "ve",
        "vu",
        "sdvn",
        "sdve",
        "sdvu",
        "sdvne",
        "sdveu",
        "sdvun",
    ];
    let rows = parse_table(path, &text, Sep::Whitespace, 0, &['%'], |l| {
        l.count_in(&NAMES, &[15, 24], "15 (position) or 24 (position and velocity)")?;
        let time = if l.fields[0].contains('/') {
            calendar_time(l, l.fields[0], l.fields[1])?
        } else {
            let week = l.whole(0, "week", super::MAX_GPS_WEEK)?;
            l.sow_time(1, "tow", week)?
        };
        let position = l.lat_lon_h(2, ["latitude", "longitude", "height"], datum)?;
        let q = l.whole(5, "Q", 6)?;
        if q == 0 {
            return Err(l.parse_error("Q", l.fields[5], "quality 0 is no solution"));
        }
        let ns = l.whole(6, "ns", 255)?;
        let sigma = l.sigma3(7, ["sdn", "sde", "sdu"])?;
        covariances(l, 10, sigma, ["sdne", "sdeu", "sdun"])?;
        l.ranged(13, "age", 0.0, 1.0e6, "negative age")?;
        l.ranged(14, "ratio", 0.0, 1.0e6, "negative ratio")?;
        let (vel, sigma_vel) = if l.fields.len() == 24 {
            let neu = l.velocity(15, ["vn", "ve", "vu"])?;
            let s = l.sigma3(18, ["sdvn", "sdve", "sdvu"])?;
            covariances(l, 21, s, ["sdvne", "sdveu", "sdvun"])?;
            (Some(Vector3::new(neu.x, neu.y, -neu.z)), Some(s))
        } else {
            (None, None)
        };
        Ok((
            l.no,
            GnssFix {
                time,
                position,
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

/// RTKLIB's signed square roots of the covariances (`sdne = sign(c_ne) sqrt(|c_ne|)`, then `eu`, `un`) at
/// fields `i..i+3`: each must be finite and satisfy Cauchy-Schwarz, `|c_ab| <= sd_a sd_b`, to the file's
/// 1e-4 resolution.
fn covariances(l: &Line<'_>, i: usize, sd: Vector3<f64>, names: [&'static str; 3]) -> Result<(), Error> {
    let pairs = [(0, 1), (1, 2), (2, 0)];
    for (k, (a, b)) in pairs.into_iter().enumerate() {
        let v = l.f64(i + k, names[k])?;
        let bound = (sd[a] * sd[b]).sqrt() + 1e-4;
        if v.abs() > bound {
            return Err(l.parse_error(names[k], l.fields[i + k], "covariance larger than the two sigmas allow"));
        }
    }
    Ok(())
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
    let f_mps2 = l.bounded3(
        first,
        [GPST_COLS[3], GPST_COLS[4], GPST_COLS[5]],
        STANDARD_GRAVITY_MPS2,
        ins_core::MAX_SPECIFIC_FORCE_MPS2,
        "specific force beyond 2000 m/s^2",
    )?;
    let omega_radps = l.bounded3(
        first + 3,
        [GPST_COLS[6], GPST_COLS[7], GPST_COLS[8]],
        core::f64::consts::PI / 180.0,
        ins_core::MAX_RATE_RADPS,
        "rate beyond 200 rad/s",
    )?;
    Ok(RateRow { line: l.no, time, f_mps2, omega_radps })
}

/// `imu_1934_raw_gpst.csv`: acceleration (g) and rate (deg/s) with GPST week and time of week, converted to SI
/// and to body-frame increments (`opts.c_sb`, `opts.time_offset_s`: drive_0708 needs -0.125 s); the interval of
/// each sample is the difference of consecutive time tags. A repeated or backwards tag is an error naming the
/// line.
pub fn read_drive0708_imu_gpst(path: &Path, opts: &ImuReadOptions) -> Result<ImuData, Error> {
    let text = read_text(path)?;
    check_header(path, &text, &GPST_COLS)?;
    let rows = parse_table(path, &text, Sep::Comma, 1, &[], |l| {
        l.exact(&GPST_COLS)?;
        let posix = l.f64(0, "gpst_posix_s")?;
        let week = l.whole(1, "gps_week", super::MAX_GPS_WEEK)?;
        let time = l.sow_time(2, "gps_tow_s", week)?;
        // The POSIX-style count (GPST scale) and week + TOW are the same instant; a mismatch is a damaged row.
        let from_posix = (posix - GPS_EPOCH_POSIX_S as f64) - time.as_nanos() as f64 * 1e-9;
        if from_posix.abs() > 1e-3 {
            return Err(l.parse_error("gpst_posix_s", l.fields[0], "does not match gps_week and gps_tow_s"));
        }
        l.whole(9, "imu_ms_since_powerup", u32::MAX)?;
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
        l.exact(&NAMES)?;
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
        let l = Line { file: Path::new("x"), no: 1, fields: &[], text: "" };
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
