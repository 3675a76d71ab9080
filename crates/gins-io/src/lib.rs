//! Readers and writers for the recordings gins runs on, and the solution CSV: strict, one file per format.
//!
//! ## Conventions (the same in every gins crate)
//! - **Time**: [`GpsTime`], exact integer nanoseconds of GPS time. Formats with only seconds of week take the
//!   week from the caller; seconds of week must lie in `[0, 604800)`.
//! - **IMU data** are [`ImuSample`] increments (delta-theta rad, delta-v m/s) over the interval ending at the
//!   sample's time, in the **body frame (FRD)**, after the sensor-to-body rotation the caller gives in
//!   [`ImuReadOptions`] (`C_s^b`, built with [`sensor_to_body`]). Rate-type files (rad/s, deg/s, m/s^2, g) are
//!   converted to increments here, explicitly, with the interval taken from consecutive time tags.
//! - **Positions** are [`Geodetic`] (WGS84, radians, **ellipsoidal** height): files with heights above mean
//!   sea level are converted with the geoid undulation the caller gives in [`HeightDatum`].
//! - **Velocities** are NED, m/s (north-east-up files are converted); **attitude** is roll, pitch, heading
//!   (ZYX Euler angles of the body with respect to NED) in [`ins_core::Euler`]; sigmas are 1-sigma.
//! - SI units inside; degrees only in the files.
//!
//! ## Strictness
//! Every reader checks, on every line: the **exact field count** (formats with optional columns list the
//! counts they allow; a decimal comma in a CSV shifts the columns and is caught here), the **numeric syntax**
//! (finite decimal numbers; `nan` only where a format documents it), the **ranges** (latitude, longitude,
//! height, speeds up to [`MAX_SPEED_MPS`], sigmas `> 0`, angles, rates, satellite data) and **strictly
//! increasing times**. Errors ([`Error`]) name the file, the 1-based line, the field and the offending value;
//! no input can make a reader panic. [`check_overlap`] refuses inputs whose time spans do not overlap.
//!
//! ## Writing
//! Every writer replaces its file atomically ([`write_atomic`], [`AtomicFile`]): a temporary file in the
//! same directory, flushed and synced, renamed over the target; a failed write leaves the previous file.
//!
//! ## Speed
//! Parsing reads the whole file into memory once, finds line ends and commas with the `memchr` crate (SIMD
//! byte search: a quarter fewer instructions than a byte loop on the Kingston IMU file, measured again) and
//! parses numbers with an exact fast path for plain decimals (`exact_decimal`: bit-identical to
//! `str::parse::<f64>`, which takes the rest; a quarter fewer instructions for the number parsing on
//! drive_0708) (no regex, no per-line allocation); texts over 16 MiB are parsed in parallel chunks (rayon), and the
//! checks that need the previous row (time order, intervals) run afterwards on the parsed rows. Read times
//! of the real recordings: `cargo bench -p gins-io --bench read` (with `GINS_DATA` set); instruction counts
//! that do not depend on the machine's load: the `read_once` example under `valgrind --tool=callgrind`.
//!
//! ## Formats
//! - [`kingston`]: the NavINST Kingston 2008 CSV exports (10 Hz IMU, BESTGPSPOS, BESTGPSVEL, INSPVA, OBD speed,
//!   raw GPS observations with satellite states);
//! - [`rtklib`]: RTKLIB `.pos` solutions, RTKLIB `str2str` time-tag files, and the drive_0708 IMU CSVs (the raw
//!   one with its `.tag` file, and the derived one already in GPST);
//! - [`kfgins`]: the KF-GINS text formats (IMU increments, GNSS positions with sigmas and optional velocity,
//!   truth `.nav`);
//! - [`siimu01`]: SiIMU01 serial captures with their time marks;
//! - [`solution`]: the per-epoch solution CSV gins writes (and reads back for comparisons);
//! - [`hygiene`]: checks of an IMU stream (gaps, duplicate and backwards time stamps).
//!
//! ```
//! use gins_io::{kfgins, sensor_to_body, ImuReadOptions};
//! let dir = std::env::temp_dir().join(format!("gins-io-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir)?;
//! // KF-GINS increments at 200 Hz from a sensor mounted upside down (x forward, y left, z up).
//! let path = dir.join("imu.txt");
//! std::fs::write(&path, "456300.000 0 0 1e-5 0 0 0.049\n456300.005 0 0 1e-5 0 0 0.049\n")?;
//! let opts = ImuReadOptions { c_sb: sensor_to_body(std::f64::consts::PI, 0.0, 0.0), gps_week: 2017, ..Default::default() };
//! let imu = kfgins::read_imu(&path, &opts)?;
//! assert_eq!(imu.samples.len(), 2);
//! assert!((imu.samples[1].dv_mps.z + 0.049).abs() < 1e-12); // up in the sensor is -down in FRD
//! assert!((imu.samples[1].dt_s - 0.005).abs() < 1e-12);
//! // A damaged line is an error that names the file, the line and the field.
//! std::fs::write(&path, "456300.000 0 0 1e-5 0 0 0.049\n456300.005 0 0 abc 0 0 0.049\n")?;
//! let msg = kfgins::read_imu(&path, &opts).unwrap_err().to_string();
//! assert!(msg.contains("imu.txt:2") && msg.contains("`dtheta_z`") && msg.contains("abc"), "{msg}");
//! // So is a line with a field too many.
//! std::fs::write(&path, "456300.000 0 0 1e-5 0 0 0.049\n456300.005 0 0 1e-5 0 0 0.049 0 1\n")?;
//! let msg = kfgins::read_imu(&path, &opts).unwrap_err().to_string();
//! assert!(msg.contains("imu.txt:2: 9 fields, expected 7"), "{msg}");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![deny(missing_docs)]

use std::path::{Path, PathBuf};

use ins_core::{Euler, Geodetic, GpsTime, ImuSample};
use nalgebra::{Rotation3, Vector3};
use rayon::prelude::*;

mod atomic;
mod calendar;
mod decimate;
mod fixed;
pub mod geojson;
pub mod hygiene;
pub mod kfgins;
pub mod kingston;
pub mod kml;
pub mod nmea;
pub mod rtklib;
pub mod rtklib_pos;
pub mod siimu01;
pub mod solution;
mod span;

pub use atomic::{AtomicFile, write_atomic};
pub use calendar::{GPS_UTC_OFFSET_S, gps_utc_offset_s};
pub use decimate::{Grid, decimate, decimate_by};
pub use gins_nav::{GnssFix, OdometerSpeed, ReferencePoint, VelocityFix};
pub use hygiene::{Gap, ImuStreamCheck, TimeOrder};
pub use siimu01::{Capture, CaptureStats};
pub use solution::{CalibrationParam, CalibrationTrack, FilterStatus, SolutionRow};
pub use span::{TimeSpan, check_overlap};

/// Everything that can go wrong while reading or writing gins files.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The file could not be opened, read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// A field that does not hold what its column requires.
    #[error("{}:{line}: field `{field}` = `{value}`: {reason}", file.display())]
    Parse {
        /// The file.
        file: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The column name.
        field: &'static str,
        /// The text found there.
        value: String,
        /// Why it was rejected.
        reason: &'static str,
    },
    /// A line with fewer fields than the format needs (a truncated line, usually).
    #[error("{}:{line}: {found} fields, expected {expected} (missing field `{field}`; truncated line?)", file.display())]
    MissingField {
        /// The file.
        file: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The first missing column.
        field: &'static str,
        /// How many fields the line has.
        found: usize,
        /// How many the format needs.
        expected: usize,
    },
    /// A line with a field count the format does not allow (more fields than the format has, usually: a
    /// decimal comma or a stray separator shifts the columns).
    #[error("{}:{line}: {found} fields, expected {expected}: `{text}`", file.display())]
    FieldCount {
        /// The file.
        file: PathBuf,
        /// 1-based line number.
        line: usize,
        /// How many fields the line has.
        found: usize,
        /// The counts the format allows, in words.
        expected: String,
        /// The line (its first 120 characters).
        text: String,
    },
    /// A header line that is not the one the format starts with.
    #[error("{}:{line}: unexpected header `{found}`, expected `{expected}`", file.display())]
    Header {
        /// The file.
        file: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The header the format has.
        expected: String,
        /// The header found.
        found: String,
    },
    /// A time stamp equal to (duplicate) or earlier than (backwards) the one before it.
    #[error(
        "{}:{line}: field `{field}`: time {time} is {order} (previous sample at {previous}, line {previous_line})",
        file.display()
    )]
    TimeOrder {
        /// The file (or the name of an in-memory stream).
        file: PathBuf,
        /// 1-based line number (or sample index for an in-memory stream).
        line: usize,
        /// The time column.
        field: &'static str,
        /// Duplicate or backwards.
        order: TimeOrder,
        /// The offending time.
        time: GpsTime,
        /// The time before it.
        previous: GpsTime,
        /// The line of the time before it.
        previous_line: usize,
    },
    /// A line whose values were parsed but do not make a valid sample (ins-core's checks).
    #[error("{}:{line}: invalid sample: {source}", file.display())]
    Sample {
        /// The file.
        file: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What ins-core objected to.
        source: ins_core::Error,
    },
    /// A binary file whose layout is not the one expected (a time-tag file, say).
    #[error("{}: {reason}", file.display())]
    Format {
        /// The file.
        file: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// Two inputs whose time spans do not overlap (from [`check_overlap`]).
    #[error("`{first}` ({first_span}) and `{second}` ({second_span}) do not overlap in time")]
    NoOverlap {
        /// The input that ends first.
        first: String,
        /// Its span.
        first_span: TimeSpan,
        /// The input that starts last.
        second: String,
        /// Its span.
        second_span: TimeSpan,
    },
    /// A time mark of a SiIMU01 capture that cannot time the frames (too sparse, beyond the capture, out of
    /// order for the decoder).
    #[error("{}: time mark at {}:{line} (byte {offset}): {reason}", capture.display(), marks.display())]
    Mark {
        /// The capture.
        capture: PathBuf,
        /// The mark file.
        marks: PathBuf,
        /// 1-based line of the mark in the mark file.
        line: usize,
        /// The mark's byte offset.
        offset: u64,
        /// What is wrong.
        reason: String,
    },
    /// A SiIMU01 capture that decodes to no usable sample.
    #[error("{}: the capture decodes to no usable sample ({stats})", file.display())]
    EmptyCapture {
        /// The capture.
        file: PathBuf,
        /// What the decoder found (boxed: it is large, and errors travel by value).
        stats: Box<CaptureStats>,
    },
    /// A file with no data rows.
    #[error("{}: no data rows", file.display())]
    Empty {
        /// The file.
        file: PathBuf,
    },
    /// A run configuration that does not parse or names an unknown key (the message names the key).
    #[error("{}: {reason}", file.display())]
    Config {
        /// The configuration file.
        file: PathBuf,
        /// The TOML parser's message (it names the key and its line), or the check that failed.
        reason: String,
    },
    /// A configured input file that does not exist.
    #[error("{}: `{key}` names a file that does not exist: {}", config.display(), path.display())]
    MissingFile {
        /// The configuration file.
        config: PathBuf,
        /// The configuration key.
        key: String,
        /// The resolved path.
        path: PathBuf,
    },
    /// A configured path uses `${GINS_DATA}` but the variable is not set.
    #[error("{}: `{key}` uses ${{GINS_DATA}} but the environment variable GINS_DATA is not set", config.display())]
    MissingEnv {
        /// The configuration file.
        config: PathBuf,
        /// The configuration key.
        key: String,
    },
}

/// The largest GPS week accepted (year 2171; integer nanoseconds overflow after week 15 250).
pub const MAX_GPS_WEEK: u32 = 10_000;

/// The largest time offset accepted in [`ImuReadOptions`], s (a day: anything larger is a wrong file).
pub const MAX_TIME_OFFSET_S: f64 = 86_400.0;

/// The largest speed a reader accepts, m/s: 1000 knots, the COCOM limit above which a civil GNSS receiver
/// gives no solution. Applied to the norm of every velocity and to every speed.
pub const MAX_SPEED_MPS: f64 = 514.4;

/// The largest 1-sigma a reader accepts for a position, m (a receiver writes huge sigmas for no solution;
/// beyond this the fix carries no information and the number is more likely garbage).
pub const MAX_SIGMA_M: f64 = 1.0e5;

/// The range of heights a reader accepts, m (below the lowest land, above any aircraft gins is meant for).
pub const HEIGHT_RANGE_M: (f64, f64) = (-1_000.0, 100_000.0);

/// How far a caller's nominal IMU interval may be from the file's median interval (relative): 5 %.
pub const NOMINAL_TOLERANCE: f64 = 0.05;

/// Check the caller's options: finite offset within a day, positive finite nominal interval, week in range.
pub(crate) fn check_options(file: &Path, opts: &ImuReadOptions) -> Result<(), Error> {
    let bad = |reason: String| Err(Error::Format { file: file.to_path_buf(), reason });
    if !(opts.time_offset_s.is_finite() && opts.time_offset_s.abs() <= MAX_TIME_OFFSET_S) {
        return bad(format!("time offset {} s is not finite or over a day", opts.time_offset_s));
    }
    if let Some(d) = opts.nominal_dt_s
        && !(d.is_finite() && d > 0.0 && d <= ins_core::MAX_SAMPLE_INTERVAL_S)
    {
        return bad(format!("nominal sample interval {d} s is not in (0, 1] s"));
    }
    if opts.gps_week > MAX_GPS_WEEK {
        return bad(format!("GPS week {} is beyond {MAX_GPS_WEEK}", opts.gps_week));
    }
    if opts.c_sb.matrix().iter().any(|v| !v.is_finite()) {
        return bad("the sensor-to-body rotation is not finite".into());
    }
    Ok(())
}

/// How a file states heights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HeightDatum {
    /// Heights above the WGS84 ellipsoid (kept as they are).
    Ellipsoid,
    /// Heights above mean sea level; the ellipsoidal height is `H_msl + undulation_m` (the geoid undulation
    /// `N` is the geoid's height above the ellipsoid: about -34.1 m in Kingston, about -17 m near Boulder).
    Msl {
        /// Geoid undulation `N`, m.
        undulation_m: f64,
    },
}

impl HeightDatum {
    /// The ellipsoidal height of a height stated in this datum, m.
    pub fn to_ellipsoidal_m(self, h_m: f64) -> f64 {
        match self {
            HeightDatum::Ellipsoid => h_m,
            HeightDatum::Msl { undulation_m } => h_m + undulation_m,
        }
    }
}

/// What an IMU reader needs from the caller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuReadOptions {
    /// `C_s^b`: takes sensor-frame components to body (FRD) components, `w_b = C_s^b w_s`, `f_b = C_s^b f_s`.
    /// Build it from configuration angles with [`sensor_to_body`].
    pub c_sb: Rotation3<f64>,
    /// Added to every IMU time stamp, s (a logging delay is corrected with a negative offset).
    pub time_offset_s: f64,
    /// The nominal sample interval, s, as a claim to check: the readers take the nominal interval from the
    /// data (the median interval of the file) and refuse a file whose median is more than
    /// [`NOMINAL_TOLERANCE`] away from this. `None`: no claim. (SiIMU01 captures: the frame interval,
    /// default 0.01 s.)
    pub nominal_dt_s: Option<f64>,
    /// GPS week for formats whose time column is only seconds of week (Kingston, KF-GINS); others ignore it.
    pub gps_week: u32,
}

impl Default for ImuReadOptions {
    fn default() -> Self {
        Self { c_sb: Rotation3::identity(), time_offset_s: 0.0, nominal_dt_s: None, gps_week: 0 }
    }
}

/// The sensor-to-body rotation `C_s^b` from the Euler angles (ZYX, roll-pitch-yaw) of the **body frame with
/// respect to the sensor frame**, the same way a vehicle's attitude is given with respect to NED:
/// `C_b^s = Rz(yaw) Ry(pitch) Rx(roll)` and `C_s^b = (C_b^s)^T`.
///
/// This is Groves's Euler-to-coordinate-transformation-matrix convention, so angles from software that uses it
/// (the drive_0708 author's roll 180, pitch -6.79, yaw 185.35 deg) go in unchanged. A sensor with axes
/// right-forward-up (Kingston) is roll 180, pitch 0, yaw 90 deg: `[f, r, d] = [y_s, x_s, -z_s]`.
pub fn sensor_to_body(roll_rad: f64, pitch_rad: f64, yaw_rad: f64) -> Rotation3<f64> {
    Rotation3::from_euler_angles(roll_rad, pitch_rad, yaw_rad).inverse()
}

/// An IMU file read into body-frame increments, with what the stream check found.
#[derive(Clone, Debug, PartialEq)]
pub struct ImuData {
    /// The samples, in time order, strictly increasing end times.
    pub samples: Vec<ImuSample>,
    /// The nominal sample interval, s: the median interval of the file (SiIMU01: the frame interval).
    pub nominal_dt_s: f64,
    /// Where samples are missing (see [`hygiene`] and each format's doc for what counts as a gap).
    pub gaps: Vec<Gap>,
}

impl ImuData {
    /// The time covered, from the start of the first sample's interval to the end of the last.
    pub fn span(&self) -> Option<TimeSpan> {
        TimeSpan::of_imu(&self.samples)
    }
}

/// Read a whole file as text.
pub(crate) fn read_text(path: &Path) -> Result<String, Error> {
    std::fs::read_to_string(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })
}

/// Field separator of a text format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Sep {
    Comma,
    Whitespace,
}

/// One line of a text file split into fields, with what an error message needs.
pub(crate) struct Line<'a> {
    pub file: &'a Path,
    /// 1-based.
    pub no: usize,
    pub fields: &'a [&'a str],
    /// The whole line, for messages.
    pub text: &'a str,
}

/// The first 120 characters of a line, for a message.
pub(crate) fn excerpt(line: &str) -> String {
    match line.char_indices().nth(120) {
        Some((i, _)) => format!("{}...", &line[..i]),
        None => line.to_string(),
    }
}

/// Iterate the non-empty lines of `text` with their 1-based numbers, `\r` stripped.
pub(crate) fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    lines_after(text, 0)
}

/// As [`lines`], for a text whose first line is line `lines_before + 1` of its file.
///
/// The line ends are found with `memchr` (SIMD), not `str::split('\n')` or a byte loop: for lines of
/// 50-300 bytes the scan was a fifth of the read time of a 55 000-line IMU file.
pub(crate) fn lines_after(text: &str, lines_before: usize) -> impl Iterator<Item = (usize, &str)> {
    let mut start = 0usize;
    let mut no = lines_before;
    let bytes = text.as_bytes();
    std::iter::from_fn(move || {
        while start < bytes.len() {
            let end = memchr::memchr(b'\n', &bytes[start..]).map_or(bytes.len(), |i| start + i);
            // '\n' is ASCII, so both ends are char boundaries.
            let l = &text[start..end];
            start = end + 1;
            no += 1;
            let l = l.strip_suffix('\r').unwrap_or(l);
            if !l.trim_ascii().is_empty() {
                return Some((no, l));
            }
        }
        None
    })
}

/// Split `line` into `buf` (cleared first); comma-separated fields are trimmed of ASCII white space.
pub(crate) fn split_into<'a>(line: &'a str, sep: Sep, buf: &mut Vec<&'a str>) {
    buf.clear();
    match sep {
        Sep::Comma => {
            let mut start = 0;
            for i in memchr::memchr_iter(b',', line.as_bytes()) {
                // ',' is ASCII: `start` and `i` are char boundaries.
                buf.push(line[start..i].trim_ascii());
                start = i + 1;
            }
            buf.push(line[start..].trim_ascii());
        }
        Sep::Whitespace => buf.extend(line.split_ascii_whitespace()),
    }
}

impl<'a> Line<'a> {
    /// Error unless the line has at least `names.len()` fields; names the first missing one.
    pub fn require(&self, names: &[&'static str]) -> Result<(), Error> {
        if self.fields.len() < names.len() || (self.fields.len() == 1 && self.fields[0].is_empty()) {
            let found = self.fields.len();
            return Err(Error::MissingField {
                file: self.file.to_path_buf(),
                line: self.no,
                field: names[found.min(names.len() - 1)],
                found,
                expected: names.len(),
            });
        }
        Ok(())
    }

    /// Error unless the line has exactly `names.len()` fields: fewer names the first missing field, more
    /// gives the count and shows the line (a decimal comma in a comma-separated file lands here).
    pub fn exact(&self, names: &[&'static str]) -> Result<(), Error> {
        self.require(names)?;
        if self.fields.len() != names.len() {
            return Err(self.count_error(names.len().to_string()));
        }
        Ok(())
    }

    /// Error unless the field count is one of `allowed` (ascending); `names` are the fields of the longest
    /// form, for naming a missing one; `expected` says the allowed forms in words.
    pub fn count_in(&self, names: &[&'static str], allowed: &[usize], expected: &str) -> Result<(), Error> {
        let n = self.fields.len();
        if allowed.contains(&n) {
            return Ok(());
        }
        let shortest = allowed.first().copied().unwrap_or(names.len()).min(names.len());
        if n < shortest {
            self.require(&names[..shortest])?;
        }
        Err(self.count_error(expected.to_string()))
    }

    fn count_error(&self, expected: String) -> Error {
        Error::FieldCount {
            file: self.file.to_path_buf(),
            line: self.no,
            found: self.fields.len(),
            expected,
            text: excerpt(self.text),
        }
    }

    /// A finite number in `[lo, hi]`.
    pub fn ranged(&self, i: usize, field: &'static str, lo: f64, hi: f64, reason: &'static str) -> Result<f64, Error> {
        let v = self.f64(i, field)?;
        if !(lo..=hi).contains(&v) {
            return Err(self.parse_error(field, self.fields[i], reason));
        }
        Ok(v)
    }

    /// A 1-sigma: finite, `> 0` and at most `max`.
    pub fn sigma(&self, i: usize, field: &'static str, max: f64) -> Result<f64, Error> {
        let v = self.f64(i, field)?;
        if v <= 0.0 {
            return Err(self.parse_error(field, self.fields[i], "a standard deviation must be > 0"));
        }
        if v > max {
            return Err(self.parse_error(field, self.fields[i], "standard deviation implausibly large"));
        }
        Ok(v)
    }

    /// Three position sigmas (m) starting at field `i`.
    pub fn sigma3(&self, i: usize, names: [&'static str; 3]) -> Result<Vector3<f64>, Error> {
        Ok(Vector3::new(
            self.sigma(i, names[0], MAX_SIGMA_M)?,
            self.sigma(i + 1, names[1], MAX_SIGMA_M)?,
            self.sigma(i + 2, names[2], MAX_SIGMA_M)?,
        ))
    }

    /// Three velocity components (m/s) starting at field `i`, the norm at most [`MAX_SPEED_MPS`].
    pub fn velocity(&self, i: usize, names: [&'static str; 3]) -> Result<Vector3<f64>, Error> {
        let v = self.vec3(i, names)?;
        if v.norm() > MAX_SPEED_MPS {
            let k = v.iamax();
            return Err(self.parse_error(names[k], self.fields[i + k], "speed beyond 514.4 m/s (the COCOM limit)"));
        }
        Ok(v)
    }

    /// Latitude, longitude (deg) and height (m, converted to ellipsoidal with `datum`) from fields `i..i+3`:
    /// latitude in `[-90, 90]`, longitude in `[-180, 360]`, height in [`HEIGHT_RANGE_M`].
    pub fn lat_lon_h(&self, i: usize, names: [&'static str; 3], datum: HeightDatum) -> Result<Geodetic, Error> {
        let lat = self.ranged(i, names[0], -90.0, 90.0, "latitude outside [-90, 90] deg")?;
        let lon = self.ranged(i + 1, names[1], -180.0, 360.0, "longitude outside [-180, 360] deg")?;
        let (lo, hi) = HEIGHT_RANGE_M;
        let h = self.ranged(i + 2, names[2], lo, hi, "height outside [-1000, 100000] m")?;
        Ok(Geodetic::from_degrees(lat, lon, datum.to_ellipsoidal_m(h)))
    }

    /// Roll `[-180, 180]`, pitch `[-90, 90]`, heading `[-180, 360]` (deg) from fields `i..i+3`.
    pub fn euler_deg(&self, i: usize, names: [&'static str; 3]) -> Result<Euler, Error> {
        let r = self.ranged(i, names[0], -180.0, 180.0, "roll outside [-180, 180] deg")?;
        let p = self.ranged(i + 1, names[1], -90.0, 90.0, "pitch outside [-90, 90] deg")?;
        let y = self.ranged(i + 2, names[2], -180.0, 360.0, "heading outside [-180, 360] deg")?;
        Ok(Euler::from_degrees(r, p, y))
    }

    /// Three numbers from field `i`, multiplied by `scale`, each at most `max` in magnitude after scaling.
    pub fn bounded3(
        &self,
        i: usize,
        names: [&'static str; 3],
        scale: f64,
        max: f64,
        reason: &'static str,
    ) -> Result<Vector3<f64>, Error> {
        let v = self.vec3(i, names)? * scale;
        for k in 0..3 {
            if v[k].abs() > max {
                return Err(self.parse_error(names[k], self.fields[i + k], reason));
            }
        }
        Ok(v)
    }

    /// A time from field `i` in seconds of week and the given week.
    pub fn sow_time(&self, i: usize, field: &'static str, week: u32) -> Result<GpsTime, Error> {
        let sow = self.f64(i, field)?;
        if !(0.0..604_800.0).contains(&sow) {
            return Err(self.parse_error(field, self.fields[i], "seconds of week outside [0, 604800)"));
        }
        self.week_sow(week, sow, field)
    }

    fn raw(&self, i: usize, field: &'static str) -> Result<&'a str, Error> {
        match self.fields.get(i) {
            Some(s) if !s.is_empty() => Ok(s),
            Some(s) => Err(self.parse_error(field, s, "empty field")),
            None => Err(Error::MissingField {
                file: self.file.to_path_buf(),
                line: self.no,
                field,
                found: self.fields.len(),
                expected: i + 1,
            }),
        }
    }

    pub fn parse_error(&self, field: &'static str, value: &str, reason: &'static str) -> Error {
        Error::Parse { file: self.file.to_path_buf(), line: self.no, field, value: value.to_string(), reason }
    }

    /// A finite number.
    pub fn f64(&self, i: usize, field: &'static str) -> Result<f64, Error> {
        let s = self.raw(i, field)?;
        if let Some(v) = exact_decimal(s) {
            return Ok(v);
        }
        match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(self.parse_error(field, s, "not a finite number")),
            Err(_) => Err(self.parse_error(field, s, "not a number")),
        }
    }

    /// A number that may be `nan` (missing): `None` then. Infinities are errors.
    pub fn f64_or_nan(&self, i: usize, field: &'static str) -> Result<Option<f64>, Error> {
        let s = self.raw(i, field)?;
        if let Some(v) = exact_decimal(s) {
            return Ok(Some(v));
        }
        match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            Ok(v) if v.is_nan() => Ok(None),
            Ok(_) => Err(self.parse_error(field, s, "infinite")),
            Err(_) => Err(self.parse_error(field, s, "not a number")),
        }
    }

    /// Three consecutive finite numbers starting at field `i`.
    pub fn vec3(&self, i: usize, names: [&'static str; 3]) -> Result<Vector3<f64>, Error> {
        Ok(Vector3::new(self.f64(i, names[0])?, self.f64(i + 1, names[1])?, self.f64(i + 2, names[2])?))
    }

    /// A non-negative whole number written as an integer or as a float with zero fraction (`1485.000000`),
    /// at most `max`.
    pub fn whole(&self, i: usize, field: &'static str, max: u32) -> Result<u32, Error> {
        let s = self.raw(i, field)?;
        if let Ok(v) = s.parse::<u32>() {
            return if v <= max { Ok(v) } else { Err(self.parse_error(field, s, "out of range")) };
        }
        match s.parse::<f64>() {
            Ok(v) if v.is_finite() && v >= 0.0 && v <= max as f64 && v.fract() == 0.0 => Ok(v as u32),
            Ok(v) if v.is_finite() && v.fract() != 0.0 => Err(self.parse_error(field, s, "not a whole number")),
            Ok(v) if v.is_finite() => Err(self.parse_error(field, s, "out of range")),
            Ok(_) => Err(self.parse_error(field, s, "not a finite number")),
            Err(_) => Err(self.parse_error(field, s, "not a number")),
        }
    }

    /// A time from a GPS week and seconds of week (`sow` must be finite and within `[0, 604800]`).
    pub fn week_sow(&self, week: u32, sow_s: f64, field: &'static str) -> Result<GpsTime, Error> {
        if week > MAX_GPS_WEEK {
            return Err(self.parse_error("gps_week", &week.to_string(), "GPS week beyond 10000 (year 2171)"));
        }
        if !(0.0..604_800.0).contains(&sow_s) {
            return Err(self.parse_error(field, &format!("{sow_s}"), "seconds of week outside [0, 604800)"));
        }
        GpsTime::from_week_sow(week, sow_s).map_err(|e| Error::Sample {
            file: self.file.to_path_buf(),
            line: self.no,
            source: e,
        })
    }
}

/// Exact powers of ten, `10^0 ..= 10^22` (the largest exactly representable in an f64).
const EXACT_POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20,
    1e21, 1e22,
];

/// Append the run of decimal digits at `b[i..]` to `mant` (wrapping: the caller bounds the digit count),
/// and return the index after the run.
#[inline(always)]
fn push_digits(b: &[u8], mut i: usize, mant: &mut u64) -> usize {
    while let Some(&c) = b.get(i) {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        *mant = mant.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    i
}

/// A plain decimal number (`[+-]digits[.digits][(e|E)[+-]digits]`) whose significand has at most 18 digits
/// and is at most 2^53, and whose decimal exponent is within +-22, converted with one exact multiplication or division
/// (Clinger 1990, "How to read floating point numbers accurately": both operands are exact in an f64, so
/// the one IEEE operation rounds correctly and the result is the one `str::parse` gives, bit for bit).
/// `None` for anything else (longer significands, other syntax, errors), which the caller hands to
/// `str::parse`. Every number in the recordings takes this path; it is several times cheaper than the
/// general algorithm's parsing and dispatch (measured: the number parsing was a sixth of a whole run).
pub(crate) fn exact_decimal(s: &str) -> Option<f64> {
    let b = s.as_bytes();
    let mut i = 0;
    let neg = match b.first() {
        Some(b'-') => {
            i = 1;
            true
        }
        Some(b'+') => {
            i = 1;
            false
        }
        _ => false,
    };
    // The significand's digits, leading zeros included (at most 18, checked after each run of digits: the
    // products wrap harmlessly before that, and 19 digits never overflow a u64 anyway).
    let mut mant: u64 = 0;
    let int_start = i;
    i = push_digits(b, i, &mut mant);
    let mut ndigits = i - int_start;
    if ndigits > 18 {
        return None;
    }
    let mut frac = 0i32;
    if b.get(i) == Some(&b'.') {
        i += 1;
        let frac_start = i;
        i = push_digits(b, i, &mut mant);
        frac = (i - frac_start) as i32;
        ndigits += i - frac_start;
        if ndigits > 18 {
            return None;
        }
    }
    if ndigits == 0 || mant > 1 << 53 {
        return None;
    }
    let mut exp = 0i32;
    if matches!(b.get(i), Some(b'e' | b'E')) {
        i += 1;
        let eneg = match b.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let start = i;
        while let Some(&c) = b.get(i) {
            if !c.is_ascii_digit() || exp > 1000 {
                break;
            }
            exp = exp * 10 + i32::from(c - b'0');
            i += 1;
        }
        if i == start {
            return None;
        }
        if eneg {
            exp = -exp;
        }
    }
    if i != b.len() {
        return None;
    }
    let m = mant as f64;
    let e = exp - frac;
    let v = if mant == 0 {
        0.0
    } else if (0..=22).contains(&e) {
        m * EXACT_POW10[e as usize]
    } else if (-22..0).contains(&e) {
        m / EXACT_POW10[(-e) as usize]
    } else {
        return None;
    };
    Some(if neg { -v } else { v })
}

/// Check the first line of a CSV against the expected header (the same names in the same order, trimmed,
/// and no more).
pub(crate) fn check_header(file: &Path, text: &str, expected: &[&str]) -> Result<(), Error> {
    let (no, first) = lines(text).next().ok_or_else(|| Error::Empty { file: file.to_path_buf() })?;
    let got: Vec<&str> = first.split(',').map(str::trim).collect();
    if got.len() != expected.len() || got.iter().zip(expected).any(|(a, b)| a != b) {
        return Err(Error::Header {
            file: file.to_path_buf(),
            line: no,
            expected: expected.join(","),
            found: first.to_string(),
        });
    }
    Ok(())
}

/// Texts longer than this are parsed in parallel chunks. Parallel parsing buys wall time with CPU time
/// (starting the pool, its idle spinning, chunk bookkeeping: measured +5 ms of CPU on a 4 MB IMU file, with
/// 2 threads), so only files well beyond the recordings' IMU files (4-9 MB) take it.
const PARALLEL_MIN_BYTES: usize = 1 << 24;

/// Parse every data line of a text table with `f`, skipping `skip_header` leading non-empty lines and lines
/// starting with any of `comment` characters. Rows come back in file order; the error is the first in file
/// order.
///
/// Large texts are cut at line ends into one chunk per rayon thread (two per core) and parsed in parallel:
/// the lines are independent, and checks that need the previous row (time order) run afterwards on the rows.
pub(crate) fn parse_table<T: Send>(
    file: &Path,
    text: &str,
    sep: Sep,
    skip_header: usize,
    comment: &[char],
    f: impl Fn(&Line<'_>) -> Result<T, Error> + Sync,
) -> Result<Vec<T>, Error> {
    parse_table_from(file, text, sep, skip_header, comment, PARALLEL_MIN_BYTES, f)
}

/// [`parse_table`] with the size from which the text is parsed in parallel chunks.
fn parse_table_from<T: Send>(
    file: &Path,
    text: &str,
    sep: Sep,
    skip_header: usize,
    comment: &[char],
    parallel_min_bytes: usize,
    f: impl Fn(&Line<'_>) -> Result<T, Error> + Sync,
) -> Result<Vec<T>, Error> {
    // Skip the header lines: the body starts after the line end of the last of them.
    let (body, lines_before) = if skip_header == 0 {
        (text, 0)
    } else {
        match lines(text).nth(skip_header - 1) {
            Some((no, l)) => {
                // `l` is a sub-slice of `text`: its end offset is its start offset plus its length.
                let end = l.as_ptr() as usize - text.as_ptr() as usize + l.len();
                let start = text[end..].find('\n').map_or(text.len(), |i| end + i + 1);
                (&text[start..], no)
            }
            None => return Ok(Vec::new()),
        }
    };
    // The size test first: asking rayon for its thread count starts its pool.
    if body.len() < parallel_min_bytes {
        return parse_chunk(file, body, lines_before, sep, comment, &f);
    }
    let chunks = 2 * rayon::current_num_threads();
    if chunks < 2 {
        return parse_chunk(file, body, lines_before, sep, comment, &f);
    }
    let mut bounds = vec![0usize];
    for k in 1..chunks {
        let target = (body.len() * k / chunks).max(*bounds.last().unwrap_or(&0));
        let b = body[target..].find('\n').map_or(body.len(), |i| target + i + 1);
        if b > *bounds.last().unwrap_or(&0) && b < body.len() {
            bounds.push(b);
        }
    }
    bounds.push(body.len());
    let pieces: Vec<&str> = bounds.windows(2).map(|w| &body[w[0]..w[1]]).collect();
    let newlines: Vec<usize> = pieces.par_iter().map(|p| memchr::memchr_iter(b'\n', p.as_bytes()).count()).collect();
    let mut firsts = Vec::with_capacity(pieces.len());
    let mut acc = lines_before;
    for n in &newlines {
        firsts.push(acc);
        acc += n;
    }
    let parts: Vec<Result<Vec<T>, Error>> = pieces
        .par_iter()
        .zip(firsts.par_iter())
        .map(|(p, first)| parse_chunk(file, p, *first, sep, comment, &f))
        .collect();
    let mut out = Vec::with_capacity(parts.iter().map(|p| p.as_ref().map_or(0, Vec::len)).sum());
    for p in parts {
        out.extend(p?);
    }
    Ok(out)
}

fn parse_chunk<T>(
    file: &Path,
    text: &str,
    lines_before: usize,
    sep: Sep,
    comment: &[char],
    f: &(impl Fn(&Line<'_>) -> Result<T, Error> + Sync),
) -> Result<Vec<T>, Error> {
    let mut out = Vec::with_capacity(text.len() / 64);
    let mut buf: Vec<&str> = Vec::with_capacity(32);
    for (no, l) in lines_after(text, lines_before) {
        if !comment.is_empty() && l.trim_start().starts_with(comment) {
            continue;
        }
        split_into(l, sep, &mut buf);
        let line = Line { file, no, fields: &buf, text: l };
        out.push(f(&line)?);
    }
    Ok(out)
}

/// Check that `times` (with their lines) strictly increase; error naming the first that does not.
pub(crate) fn check_increasing(
    file: &Path,
    field: &'static str,
    times: impl Iterator<Item = (usize, GpsTime)>,
) -> Result<(), Error> {
    let mut prev: Option<(usize, GpsTime)> = None;
    for (line, t) in times {
        if let Some((pl, pt)) = prev
            && t <= pt
        {
            let order = if t == pt { TimeOrder::Duplicate } else { TimeOrder::Backwards };
            return Err(Error::TimeOrder {
                file: file.to_path_buf(),
                line,
                field,
                order,
                time: t,
                previous: pt,
                previous_line: pl,
            });
        }
        prev = Some((line, t));
    }
    Ok(())
}

/// One row of a rate-type IMU file, SI, sensor frame.
pub(crate) struct RateRow {
    pub line: usize,
    pub time: GpsTime,
    pub omega_radps: Vector3<f64>,
    pub f_mps2: Vector3<f64>,
}

/// Median of all the (positive) intervals of a time series, s (`None` with fewer than two times). Linear
/// time (a selection, not a sort): a 55 000-sample file costs well under a millisecond.
pub(crate) fn median_interval_s(times: &[GpsTime]) -> Option<f64> {
    let mut d: Vec<i64> = times.windows(2).map(|w| w[1].as_nanos() - w[0].as_nanos()).filter(|d| *d > 0).collect();
    if d.is_empty() {
        return None;
    }
    // The lower median: with an even count, gaps (the long intervals) must not pull it up.
    let mid = (d.len() - 1) / 2;
    let (_, m, _) = d.select_nth_unstable(mid);
    Some(*m as f64 * 1e-9)
}

/// The nominal interval of an IMU file: its median interval, checked against the caller's claim
/// (`opts.nominal_dt_s`, within [`NOMINAL_TOLERANCE`]). A single-row file takes the claim.
pub(crate) fn nominal_interval(file: &Path, times: &[GpsTime], opts: &ImuReadOptions) -> Result<f64, Error> {
    let bad = |reason: String| Error::Format { file: file.to_path_buf(), reason };
    match (median_interval_s(times), opts.nominal_dt_s) {
        (Some(m), Some(claim)) if (m / claim - 1.0).abs() > NOMINAL_TOLERANCE => Err(bad(format!(
            "the median sample interval is {:.6} s ({:.3} Hz) but the configured nominal interval is {claim:.6} s \
             ({:.3} Hz)",
            m,
            1.0 / m,
            1.0 / claim
        ))),
        (Some(m), _) => Ok(m),
        (None, Some(claim)) => Ok(claim),
        (None, None) => {
            Err(bad("cannot tell the sample interval: give it (nominal_dt_s) or supply at least two rows".into()))
        }
    }
}

/// Rate-type IMU rows (time, angular rate and specific force in the sensor frame, SI) turned into body-frame
/// increments: sample `k` holds the rates constant over `(t_{k-1}, t_k]`, so `dtheta = C_s^b w dt`,
/// `dv = C_s^b f dt` with `dt = t_k - t_{k-1}` (the samples tile the time line). The first row has no earlier
/// stamp; it gets the interval of the row after it (or the nominal interval). The nominal interval is the
/// file's median interval ([`nominal_interval`]). Over a gap (an interval over [`hygiene::GAP_FACTOR`]
/// nominal intervals) no longer than [`ins_core::MAX_SAMPLE_INTERVAL_S`] the rates are held across it (a
/// bridged gap); after a longer gap the sample gets the nominal interval and the stream is discontinuous
/// there (an unbridged gap, for the navigator to handle). Rates beyond [`ins_core::MAX_RATE_RADPS`] and
/// specific forces beyond [`ins_core::MAX_SPECIFIC_FORCE_MPS2`] on any axis are errors naming the field.
pub(crate) fn rates_to_samples(
    file: &Path,
    field: &'static str,
    rows: &[RateRow],
    opts: &ImuReadOptions,
) -> Result<ImuData, Error> {
    check_options(file, opts)?;
    if rows.is_empty() {
        return Err(Error::Empty { file: file.to_path_buf() });
    }
    check_increasing(file, field, rows.iter().map(|r| (r.line, r.time)))?;
    let times: Vec<GpsTime> = rows.iter().map(|r| r.time).collect();
    let nominal_dt_s = nominal_interval(file, &times, opts)?;
    let mut check = ImuStreamCheck::new(file, field, nominal_dt_s);
    let mut samples = Vec::with_capacity(rows.len());
    for (k, r) in rows.iter().enumerate() {
        let gap = check.push(r.line, r.time)?;
        let mut dt_s =
            if k == 0 { rows.get(1).map_or(nominal_dt_s, |n| n.time - r.time) } else { r.time - rows[k - 1].time };
        if gap.is_some_and(|g| !g.bridged) || dt_s > ins_core::MAX_SAMPLE_INTERVAL_S {
            dt_s = nominal_dt_s;
        }
        let t_end = r.time.add_seconds(opts.time_offset_s);
        let s = ImuSample::from_rates(t_end, dt_s, opts.c_sb * r.omega_radps, opts.c_sb * r.f_mps2)
            .map_err(|e| Error::Sample { file: file.to_path_buf(), line: r.line, source: e })?;
        samples.push(s);
    }
    Ok(ImuData { samples, nominal_dt_s, gaps: check.into_gaps() })
}

/// Parse a non-negative decimal number of seconds exactly to integer nanoseconds (`"18.499"` -> 18 499 000 000).
pub(crate) fn seconds_to_ns(s: &str) -> Option<i64> {
    let (whole, frac) = s.split_once('.').unwrap_or((s, ""));
    if whole.is_empty() || !whole.bytes().all(|b| b.is_ascii_digit()) || !frac.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let w: i64 = whole.parse().ok()?;
    let mut ns: i64 = 0;
    let mut scale = 100_000_000;
    let digits = frac.as_bytes();
    for &b in digits.iter().take(9) {
        ns += (b - b'0') as i64 * scale;
        scale /= 10;
    }
    // round on the tenth digit
    if digits.len() > 9 && digits[9] >= b'5' {
        ns += 1;
    }
    w.checked_mul(1_000_000_000)?.checked_add(ns)
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::exact_decimal;

    #[test]
    fn chunked_parsing_keeps_order_line_numbers_and_the_first_error() {
        // Below PARALLEL_MIN_BYTES the recordings parse in one piece; the chunked path, forced here with a
        // small threshold, must give the same rows and name the same first bad line.
        let text: String =
            std::iter::once("t,x\n".to_string()).chain((0..5_000).map(|k| format!("{k},{k}.5\n"))).collect();
        let file = std::path::Path::new("t.csv");
        let parse = |text: &str, min: usize| {
            super::parse_table_from(file, text, super::Sep::Comma, 1, &[], min, |l| Ok((l.no, l.f64(1, "x")?)))
        };
        let whole = parse(&text, usize::MAX).unwrap();
        let chunked = parse(&text, 1).unwrap();
        assert_eq!(whole.len(), 5_000);
        assert_eq!(whole, chunked);
        assert_eq!(chunked[4_321], (4_323, 4_321.5));
        let bad = text.replace("\n3000,3000.5\n", "\n3000,x\n").replace("\n4000,4000.5\n", "\n4000,y\n");
        match parse(&bad, 1).unwrap_err() {
            super::Error::Parse { line, field, .. } => assert_eq!((line, field), (3_002, "x")),
            e => panic!("{e}"),
        }
    }

    /// The fast path either declines or gives exactly what `str::parse` gives.
    fn agrees(s: &str) -> Result<(), TestCaseError> {
        if let Some(v) = exact_decimal(s) {
            let std: f64 = s.parse().map_err(|_| TestCaseError::fail(format!("{s}: std refuses it")))?;
            prop_assert_eq!(v.to_bits(), std.to_bits(), "{}", s);
        }
        Ok(())
    }

    #[test]
    fn the_recordings_numbers_take_the_fast_path_and_agree_bit_for_bit() {
        for s in [
            "3.798168172e-02",
            "-6.118521072e-02",
            "9.814637732e+00",
            "44.23249141201",
            "-76.46649456837",
            "152143.090",
            "1752003261.8540",
            "-0.0",
            "0",
            "1601.4740000",
            "0.0098995",
            "+1.5",
            "1.",
            ".5",
            "1E3",
        ] {
            assert!(exact_decimal(s).is_some(), "{s} should take the fast path");
            agrees(s).unwrap();
        }
        for s in [
            "",
            "-",
            ".",
            "e5",
            "1e",
            "1e+",
            "nan",
            "inf",
            "1,5",
            "1.5.2",
            "0x10",
            "12345678901234567890",
            "9007199254740993",
            "1e23",
        ] {
            assert!(exact_decimal(s).is_none(), "{s} is not for the fast path");
        }
    }

    proptest! {
        #[test]
        fn decimal_text_parses_as_std_does(
            neg in any::<bool>(),
            whole in 0u64..10_000_000_000,
            frac in proptest::option::of((0u64..100_000_000, 0usize..10)),
            exp in proptest::option::of(-30i32..30),
        ) {
            let mut s = if neg { "-".to_string() } else { String::new() };
            s += &whole.to_string();
            if let Some((f, zeros)) = frac {
                s += &format!(".{}{f}", "0".repeat(zeros));
            }
            if let Some(e) = exp {
                s += &format!("e{e}");
            }
            agrees(&s)?;
        }

        #[test]
        fn any_text_never_disagrees(s in "[-+0-9.eE]{0,24}") {
            agrees(&s)?;
        }
    }
}
