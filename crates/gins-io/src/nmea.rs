//! NMEA 0183 `GGA` and `RMC` sentences from a solution, for the tools that take a receiver's output
//! (moving-map software, loggers, `gpsd` clients).
//!
//! ## Sentences
//! Each row gives a `GGA` then an `RMC` sentence, `$` to `*`, the checksum ([`checksum`]: the exclusive or of
//! every byte between `$` and `*`, two upper-case hex digits) and `<CR><LF>`, as NMEA 0183 prescribes.
//!
//! `$GPGGA,hhmmss.ss,ddmm.mmmmmmm,N,dddmm.mmmmmmm,E,q,,,alt,M,sep,M,,*hh`
//! - time: **UTC** = GPS time minus [`NmeaOptions::gps_utc_offset_s`] (default [`GPS_UTC_OFFSET_S`], 18 s,
//!   right since 2017-01-01; GPS time has no leap seconds and the offset is not in a solution file, so it is
//!   a parameter: [`crate::gps_utc_offset_s`] gives the value for an older recording), rounded to 10 ms;
//! - latitude and longitude: degrees and minutes with 7 decimals of a minute (0.19 mm), hemisphere letters;
//! - `q`, the fix quality: from the filter status through [`GgaQuality`] (see below);
//! - satellites, HDOP, age and station: not in a solution row, left empty (NMEA's null field);
//! - `alt`: height above the geoid `h - N` and `sep` the geoid separation `N`, m to 1 mm
//!   ([`NmeaOptions::undulation_m`], default 0: then `alt` is the ellipsoidal height and `sep` says so).
//!
//! Every sentence stays within NMEA's 82 characters (`$` to `<LF>`) for any height the readers accept and
//! any speed up to [`crate::MAX_SPEED_MPS`]. Times print to 10 ms: rows closer than that share a time
//! field, so write a solution [`crate::decimate`]d to the rate the consumer expects (1-20 Hz, usually).
//!
//! `$GPRMC,hhmmss.ss,S,ddmm.mmmmmmm,N,dddmm.mmmmmmm,E,sog,cog,ddmmyy,,,m*hh`
//! - `S`: `A` (valid) when the GGA quality is not 0, else `V`;
//! - `sog`: horizontal speed `sqrt(vn^2 + ve^2)` in knots (1 kn = 1852/3600 m/s exactly), 3 decimals;
//! - `cog`: course over ground `atan2(ve, vn)`, degrees true in `[0, 360)`, 2 decimals; empty at zero speed;
//! - `ddmmyy`: the UTC date; magnetic variation empty; `m`: the NMEA 2.3 mode of the GGA quality
//!   (0 `N`, 1 `A`, 2 `D`, 3 `P`, 4 `R`, 5 `F`, 6 `E`, 7 `M`, 8 `S`).
//!
//! ## The fix quality
//! As for RTKLIB's `Q` ([`crate::rtklib_pos`]), a row tells how far the filter has come, not what the aiding
//! receiver had. The default ([`GgaQuality::default`]) is for RTK aiding, the paper's system: `full` -> 5
//! (float RTK: real-valued states, never an integer fix of gins's own), `9-state` -> 1 (GPS fix, standalone
//! grade), `aligning` -> 0 (invalid: no attitude, no inertial solution; the sentence still carries the
//! position the navigator holds). Set `full` to 1 or 2 for standalone or DGPS aiding.
//!
//! ```
//! // The GGA example of the NMEA 0183 literature (gpsd's "NMEA revealed", NMEA's own manual), checksum 0x47.
//! let s = "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47";
//! assert_eq!(gins_io::nmea::checksum(&s[1..s.len() - 3]), 0x47);
//! assert!(gins_io::nmea::has_valid_checksum(s));
//! ```

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

pub use crate::calendar::GPS_UTC_OFFSET_S;
use crate::calendar::civil;
use crate::fixed::fixed;
use crate::rtklib_pos::{bad_row, check_position};
use crate::{AtomicFile, Error, FilterStatus, SolutionRow};

/// Metres per second in one knot (1852 m per hour, exactly).
pub const MPS_PER_KNOT: f64 = 1852.0 / 3600.0;

/// The two-letter talker identifier that starts each sentence.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Talker {
    /// `GP`: GPS (the paper's receiver; the default).
    #[default]
    Gps,
    /// `GN`: a combined GNSS solution.
    Gnss,
}

impl Talker {
    /// The two letters.
    pub fn as_str(self) -> &'static str {
        match self {
            Talker::Gps => "GP",
            Talker::Gnss => "GN",
        }
    }
}

/// The GGA fix quality (0-8) written for each filter status. See the module doc.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GgaQuality {
    /// Quality for rows still aligning (default 0, invalid).
    pub aligning: u8,
    /// Quality for rows navigating with the 9 primary states (default 1, GPS fix).
    pub nine_state: u8,
    /// Quality for rows with the full state set (default 5, float RTK).
    pub full: u8,
}

impl Default for GgaQuality {
    fn default() -> Self {
        Self { aligning: 0, nine_state: 1, full: 5 }
    }
}

impl GgaQuality {
    /// The quality of a status.
    pub fn for_status(&self, status: FilterStatus) -> u8 {
        match status {
            FilterStatus::Aligning => self.aligning,
            FilterStatus::NineState => self.nine_state,
            FilterStatus::Full => self.full,
        }
    }
}

/// What the NMEA writer writes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NmeaOptions {
    /// GPS time minus UTC, s (default [`GPS_UTC_OFFSET_S`]; see the module doc).
    pub gps_utc_offset_s: i64,
    /// Geoid undulation `N` (geoid above ellipsoid), m: GGA's altitude is `h - N` (default 0).
    pub undulation_m: f64,
    /// The fix quality of each status.
    pub quality: GgaQuality,
    /// The talker identifier (default `GP`).
    pub talker: Talker,
}

impl Default for NmeaOptions {
    fn default() -> Self {
        Self {
            gps_utc_offset_s: GPS_UTC_OFFSET_S,
            undulation_m: 0.0,
            quality: GgaQuality::default(),
            talker: Talker::default(),
        }
    }
}

impl NmeaOptions {
    fn check(&self, file: &Path) -> Result<(), Error> {
        let bad = |reason: String| Err(Error::Format { file: file.to_path_buf(), reason });
        let q = &self.quality;
        for (name, v) in [("aligning", q.aligning), ("9-state", q.nine_state), ("full", q.full)] {
            if v > 8 {
                return bad(format!("GGA quality {v} for `{name}` rows is not one of 0-8"));
            }
        }
        if !(self.undulation_m.is_finite() && self.undulation_m.abs() <= 200.0) {
            return bad(format!("geoid undulation {} m is not within +-200 m", self.undulation_m));
        }
        if !(0..=100).contains(&self.gps_utc_offset_s) {
            return bad(format!("GPS-UTC offset {} s is not within [0, 100] s", self.gps_utc_offset_s));
        }
        Ok(())
    }
}

/// The NMEA checksum of a sentence body (the characters between `$` and `*`): the exclusive or of its bytes.
pub fn checksum(body: &str) -> u8 {
    body.bytes().fold(0, |a, b| a ^ b)
}

/// Whether `sentence` (`$...*hh`, optionally followed by `\r\n`) carries the checksum of its body.
pub fn has_valid_checksum(sentence: &str) -> bool {
    let s = sentence.trim_end_matches(['\r', '\n']);
    let Some(body) = s.strip_prefix('$') else { return false };
    let Some((body, hex)) = body.rsplit_once('*') else { return false };
    hex.len() == 2 && u8::from_str_radix(hex, 16).is_ok_and(|c| c == checksum(body))
}

/// Append `$body*hh\r\n`.
fn finish(s: &mut String, body: &str) {
    let _ = write!(s, "${body}*{:02X}\r\n", checksum(body));
}

/// `ddmm.mmmmmmm,N` (or `dddmm...` with `deg_digits = 3`), rounding on whole 1e-7 minutes so a carry into
/// the degrees never prints 60 minutes.
fn angle(s: &mut String, rad: f64, deg_digits: usize, pos: char, neg: char) {
    let deg = rad.to_degrees();
    let units = (deg.abs() * 60.0 * 1e7).round() as i64;
    let (d, m) = (units / 600_000_000, units % 600_000_000);
    let hemi = if deg < 0.0 && units != 0 { neg } else { pos };
    let _ = write!(s, ",{d:0deg_digits$}{:02}.{:07},{hemi}", m / 10_000_000, m % 10_000_000);
}

fn hhmmss(s: &mut String, row: &SolutionRow, opts: &NmeaOptions) -> (i64, u32, u32) {
    let c = civil(row.time, opts.gps_utc_offset_s, 2);
    let _ = write!(s, ",{:02}{:02}{:02}.{:02}", c.hour, c.minute, c.second, c.frac);
    (c.year, c.month, c.day)
}

fn gga_into(out: &mut String, body: &mut String, row: &SolutionRow, opts: &NmeaOptions) {
    body.clear();
    body.push_str(opts.talker.as_str());
    body.push_str("GGA");
    hhmmss(body, row, opts);
    angle(body, row.position.lat_rad, 2, 'N', 'S');
    angle(body, row.position.lon_rad, 3, 'E', 'W');
    let q = opts.quality.for_status(row.status);
    let alt = row.position.height_m - opts.undulation_m;
    // Millimetres: with 4 decimals an extreme height would take the sentence past NMEA's 82 characters.
    let _ = write!(body, ",{q},,,");
    fixed(body, alt, 3, 0);
    body.push_str(",M,");
    fixed(body, opts.undulation_m, 3, 0);
    body.push_str(",M,,");
    finish(out, body);
}

fn rmc_into(
    out: &mut String,
    body: &mut String,
    file: &Path,
    k: usize,
    row: &SolutionRow,
    opts: &NmeaOptions,
) -> Result<(), Error> {
    let (vn, ve) = (row.vel_ned_mps.x, row.vel_ned_mps.y);
    if !(vn.is_finite() && ve.is_finite()) {
        return Err(bad_row(file, k, row, "the horizontal velocity is not finite"));
    }
    body.clear();
    body.push_str(opts.talker.as_str());
    body.push_str("RMC");
    let (y, mo, d) = hhmmss(body, row, opts);
    let q = opts.quality.for_status(row.status);
    body.push_str(if q == 0 { ",V" } else { ",A" });
    angle(body, row.position.lat_rad, 2, 'N', 'S');
    angle(body, row.position.lon_rad, 3, 'E', 'W');
    let speed = vn.hypot(ve);
    body.push(',');
    fixed(body, speed / MPS_PER_KNOT, 3, 0);
    body.push(',');
    if speed > 0.0 {
        let mut cog = ve.atan2(vn).rem_euclid(2.0 * PI).to_degrees();
        // rem_euclid can return exactly 2 pi for a tiny negative angle; 360.00 is not a course.
        if cog >= 359.995 {
            cog = 0.0;
        }
        fixed(body, cog, 2, 0);
    }
    let mode = b"NADPRFEMS"[q as usize] as char;
    let _ = write!(body, ",{d:02}{mo:02}{:02},,,{mode}", y.rem_euclid(100));
    finish(out, body);
    Ok(())
}

/// The GGA sentence of a row (with its `\r\n`).
pub fn gga(row: &SolutionRow, opts: &NmeaOptions) -> Result<String, Error> {
    let file = PathBuf::from("<nmea>");
    opts.check(&file)?;
    check_position(&file, 0, row)?;
    let (mut out, mut body) = (String::new(), String::new());
    gga_into(&mut out, &mut body, row, opts);
    Ok(out)
}

/// The RMC sentence of a row (with its `\r\n`).
pub fn rmc(row: &SolutionRow, opts: &NmeaOptions) -> Result<String, Error> {
    let file = PathBuf::from("<nmea>");
    opts.check(&file)?;
    check_position(&file, 0, row)?;
    let (mut out, mut body) = (String::new(), String::new());
    rmc_into(&mut out, &mut body, &file, 0, row, opts)?;
    Ok(out)
}

/// Write a GGA and an RMC sentence per row to `out` (`file` names it in errors).
pub fn write_nmea_to(out: &mut impl Write, file: &Path, rows: &[SolutionRow], opts: &NmeaOptions) -> Result<(), Error> {
    opts.check(file)?;
    let io = |source| Error::Io { path: file.to_path_buf(), source };
    let (mut s, mut body) = (String::with_capacity(1 << 16), String::with_capacity(128));
    for (k, r) in rows.iter().enumerate() {
        check_position(file, k, r)?;
        gga_into(&mut s, &mut body, r, opts);
        rmc_into(&mut s, &mut body, file, k, r, opts)?;
        if s.len() > 1 << 16 {
            out.write_all(s.as_bytes()).map_err(io)?;
            s.clear();
        }
    }
    out.write_all(s.as_bytes()).map_err(io)?;
    out.flush().map_err(io)
}

/// Write the sentences of `rows` to `path`, atomically (a failed write leaves the previous file).
pub fn write_nmea(path: &Path, rows: &[SolutionRow], opts: &NmeaOptions) -> Result<(), Error> {
    let mut f = AtomicFile::create(path)?;
    write_nmea_to(&mut f, path, rows, opts)?;
    f.commit()
}
