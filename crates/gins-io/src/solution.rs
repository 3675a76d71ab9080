//! The per-epoch solution CSV gins writes, and a reader for it.
//!
//! One header row ([`HEADER`]), then one row per epoch with exactly its 27 comma-separated fields; degrees
//! and the units in the column names at this edge, SI in [`SolutionRow`]. Sigmas and bias estimates that the
//! filter does not carry (the biases while it runs 9 states) are written as `nan` and read back as NaN.
//!
//! The reader checks the field count, the numbers, latitude `[-90, 90]`, longitude `[-180, 360]`, roll
//! `[-180, 180]`, pitch `[-90, 90]`, heading `[-180, 360]` deg, sigmas `>= 0` or `nan` (the writer rounds:
//! a sigma below half its last digit reads back as 0), the status word and increasing times; heights and
//! velocities only need to be finite, so that a diverged solution can still be read back and compared.
//! The writer replaces its file atomically ([`SolutionWriter::create`], [`write_solution`]).
//!
//! ```
//! use gins_io::{FilterStatus, SolutionRow, solution};
//! use ins_core::{Euler, Geodetic, GpsTime};
//! use nalgebra::Vector3;
//!
//! let row = SolutionRow {
//!     time: GpsTime::from_week_sow(1485, 152200.0)?,
//!     position: Geodetic::from_degrees(44.2325, -76.4665, 39.9),
//!     vel_ned_mps: Vector3::new(1.0, -2.0, 0.1),
//!     euler: Euler::from_degrees(0.5, -1.0, 200.0),
//!     sigma_pos_ned_m: Vector3::new(0.5, 0.5, 1.0),
//!     sigma_vel_ned_mps: Vector3::repeat(0.05),
//!     sigma_euler_rad: Vector3::repeat(0.1f64.to_radians()),
//!     status: FilterStatus::Full,
//!     gyro_bias_radps: Vector3::repeat(1e-5),
//!     accel_bias_mps2: Vector3::repeat(1e-3),
//! };
//! let mut out = Vec::new();
//! let mut w = solution::SolutionWriter::new(&mut out)?;
//! w.write(&row)?;
//! drop(w);
//! let text = String::from_utf8(out)?;
//! let back = solution::parse_solution(std::path::Path::new("memory"), &text)?;
//! assert_eq!(back[0].time, row.time);
//! assert_eq!(back[0].status, FilterStatus::Full);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fmt::{self, Write as _};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use ins_core::{Euler, Geodetic, GpsTime, NS_PER_WEEK, NavState};
use nalgebra::Vector3;

use super::{AtomicFile, Error, Line, Sep, check_header, check_increasing, parse_table, read_text, seconds_to_ns};

/// The columns of the solution CSV, in order.
pub const HEADER: [&str; 27] = [
    "gps_week",
    "gps_sow_s",
    "lat_deg",
    "lon_deg",
    "h_m",
    "vn_mps",
    "ve_mps",
    "vd_mps",
    "roll_deg",
    "pitch_deg",
    "heading_deg",
    "sd_n_m",
    "sd_e_m",
    "sd_d_m",
    "sd_vn_mps",
    "sd_ve_mps",
    "sd_vd_mps",
    "sd_roll_deg",
    "sd_pitch_deg",
    "sd_heading_deg",
    "status",
    "gyro_bias_x_deg_per_h",
    "gyro_bias_y_deg_per_h",
    "gyro_bias_z_deg_per_h",
    "accel_bias_x_mps2",
    "accel_bias_y_mps2",
    "accel_bias_z_mps2",
];

/// What the filter was doing at an epoch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum FilterStatus {
    /// Before the attitude is known well enough to navigate (`aligning`).
    Aligning,
    /// Navigating with the 9 primary states, heading not yet validated (`9-state`).
    NineState,
    /// The full state set of the run (`full`).
    Full,
}

impl FilterStatus {
    /// The string written in the CSV.
    pub fn as_str(self) -> &'static str {
        match self {
            FilterStatus::Aligning => "aligning",
            FilterStatus::NineState => "9-state",
            FilterStatus::Full => "full",
        }
    }
}

impl fmt::Display for FilterStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for FilterStatus {
    type Err = ();
    fn from_str(s: &str) -> Result<Self, ()> {
        match s {
            "aligning" => Ok(FilterStatus::Aligning),
            "9-state" => Ok(FilterStatus::NineState),
            "full" => Ok(FilterStatus::Full),
            _ => Err(()),
        }
    }
}

/// One epoch of the solution, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolutionRow {
    /// Epoch.
    pub time: GpsTime,
    /// Position (of the IMU / body origin), ellipsoidal height.
    pub position: Geodetic,
    /// Velocity NED, m/s.
    pub vel_ned_mps: Vector3<f64>,
    /// Roll, pitch, heading of the body frame.
    pub euler: Euler,
    /// 1-sigma of the position north, east, down, m.
    pub sigma_pos_ned_m: Vector3<f64>,
    /// 1-sigma of the velocity north, east, down, m/s.
    pub sigma_vel_ned_mps: Vector3<f64>,
    /// 1-sigma of roll, pitch, heading, rad.
    pub sigma_euler_rad: Vector3<f64>,
    /// Filter status.
    pub status: FilterStatus,
    /// Estimated gyro biases (body x, y, z), rad/s (NaN when not estimated).
    pub gyro_bias_radps: Vector3<f64>,
    /// Estimated accelerometer biases (body x, y, z), m/s^2 (NaN when not estimated).
    pub accel_bias_mps2: Vector3<f64>,
}

impl SolutionRow {
    /// A row holding the navigation state, with every sigma and bias NaN ("not estimated") for the caller to
    /// fill in from the filter.
    pub fn from_state(state: &NavState, status: FilterStatus) -> Self {
        let nan = Vector3::repeat(f64::NAN);
        Self {
            time: state.time,
            position: state.geodetic(),
            vel_ned_mps: state.vel_ned_mps(),
            euler: state.euler(),
            sigma_pos_ned_m: nan,
            sigma_vel_ned_mps: nan,
            sigma_euler_rad: nan,
            status,
            gyro_bias_radps: nan,
            accel_bias_mps2: nan,
        }
    }
}

const RADPS_PER_DEG_PER_H: f64 = core::f64::consts::PI / 180.0 / 3600.0;

/// Write a number with `prec` decimals, `nan` for NaN.
fn num(s: &mut String, v: f64, prec: usize) {
    const POW10: [f64; 11] = [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];
    if v.is_nan() {
        s.push_str(",nan");
        return;
    }
    // Fixed point through integers where the scaled value is exact in an i64 (|v| 10^prec < 2^53): the
    // standard formatter's exact-digits path (Dragon4 on bignums) is a tenth of a full run otherwise; the
    // digits by `itoa` rather than `write!` (the formatting machinery was most of the writer's cost).
    let scaled = if prec < POW10.len() { (v * POW10[prec]).round() } else { f64::INFINITY };
    if scaled.abs() < 9.0e15 {
        let n = scaled as i64;
        let p = POW10[prec] as u64;
        let (whole, frac) = (n.unsigned_abs() / p, n.unsigned_abs() % p);
        s.push(',');
        if n < 0 {
            s.push('-');
        }
        let mut b = itoa::Buffer::new();
        s.push_str(b.format(whole));
        if prec > 0 {
            s.push('.');
            let f = b.format(frac);
            for _ in f.len()..prec {
                s.push('0');
            }
            s.push_str(f);
        }
    } else {
        let _ = write!(s, ",{v:.prec$}");
    }
}

/// Append one row (with its newline) to `s`.
pub fn format_row(s: &mut String, r: &SolutionRow) {
    let ns = r.time.as_nanos().rem_euclid(NS_PER_WEEK);
    let mut b = itoa::Buffer::new();
    s.push_str(b.format(r.time.week()));
    s.push(',');
    s.push_str(b.format(ns / 1_000_000_000));
    s.push('.');
    let f = b.format(ns % 1_000_000_000);
    for _ in f.len()..9 {
        s.push('0');
    }
    s.push_str(f);
    // 1e-9 deg is 0.1 mm on the ground; 0.1 mm, 0.1 mm/s, 1e-5 deg are below anything gins resolves.
    num(s, r.position.lat_rad.to_degrees(), 10);
    num(s, r.position.lon_rad.to_degrees(), 10);
    num(s, r.position.height_m, 4);
    for v in r.vel_ned_mps.iter() {
        num(s, *v, 4);
    }
    let heading = r.euler.heading_rad.to_degrees().rem_euclid(360.0);
    num(s, r.euler.roll_rad.to_degrees(), 5);
    num(s, r.euler.pitch_rad.to_degrees(), 5);
    num(s, heading, 5);
    for v in r.sigma_pos_ned_m.iter() {
        num(s, *v, 4);
    }
    for v in r.sigma_vel_ned_mps.iter() {
        num(s, *v, 5);
    }
    for v in r.sigma_euler_rad.iter() {
        num(s, v.to_degrees(), 5);
    }
    s.push(',');
    s.push_str(r.status.as_str());
    for v in r.gyro_bias_radps.iter() {
        num(s, *v / RADPS_PER_DEG_PER_H, 4);
    }
    for v in r.accel_bias_mps2.iter() {
        num(s, *v, 6);
    }
    s.push('\n');
}

/// A solution CSV being written: the header at creation, then rows.
pub struct SolutionWriter<W: Write> {
    out: W,
    buf: String,
    path: PathBuf,
}

impl<W: Write> SolutionWriter<W> {
    /// Start a solution on `out` (writes the header).
    pub fn new(out: W) -> Result<Self, Error> {
        Self::with_name(out, PathBuf::from("<solution>"))
    }

    fn with_name(out: W, path: PathBuf) -> Result<Self, Error> {
        let mut w = Self { out, buf: String::with_capacity(256), path };
        w.buf.push_str(&HEADER.join(","));
        w.buf.push('\n');
        w.flush_buf()?;
        Ok(w)
    }

    fn flush_buf(&mut self) -> Result<(), Error> {
        let r = self.out.write_all(self.buf.as_bytes());
        self.buf.clear();
        r.map_err(|source| Error::Io { path: self.path.clone(), source })
    }

    /// Write one row.
    pub fn write(&mut self, row: &SolutionRow) -> Result<(), Error> {
        format_row(&mut self.buf, row);
        self.flush_buf()
    }

    /// Flush and hand back the output.
    pub fn finish(mut self) -> Result<W, Error> {
        self.out.flush().map_err(|source| Error::Io { path: self.path.clone(), source })?;
        Ok(self.out)
    }
}

impl SolutionWriter<AtomicFile> {
    /// Start replacing the file at `path` (its directory is created if needed) and write the header. The rows
    /// go to a temporary file beside it; [`SolutionWriter::commit`] puts the solution in place. A writer
    /// dropped without a commit (a failed run) leaves the previous file at `path` as it was.
    pub fn create(path: &Path) -> Result<Self, Error> {
        Self::with_name(AtomicFile::create(path)?, path.to_path_buf())
    }

    /// Flush, sync and rename the solution over its target ([`AtomicFile::commit`]).
    pub fn commit(self) -> Result<(), Error> {
        self.finish()?.commit()
    }
}

/// Write a whole solution to `path`, atomically: the previous file stays until the new one is complete.
pub fn write_solution(path: &Path, rows: &[SolutionRow]) -> Result<(), Error> {
    let mut w = SolutionWriter::create(path)?;
    for r in rows {
        w.write(r)?;
    }
    w.commit()
}

/// Read a solution CSV written by [`SolutionWriter`] (at least one row).
pub fn read_solution(path: &Path) -> Result<Vec<SolutionRow>, Error> {
    let text = read_text(path)?;
    parse_solution(path, &text)
}

fn maybe(l: &Line<'_>, i: usize) -> Result<f64, Error> {
    Ok(l.f64_or_nan(i, HEADER[i])?.unwrap_or(f64::NAN))
}

fn maybe3(l: &Line<'_>, i: usize, scale: f64) -> Result<Vector3<f64>, Error> {
    Ok(Vector3::new(maybe(l, i)? * scale, maybe(l, i + 1)? * scale, maybe(l, i + 2)? * scale))
}

/// Three sigmas that may be `nan` (not estimated) and are otherwise `>= 0`: the writer rounds, so a sigma
/// below half the last written digit reads back as zero.
fn sigma3(l: &Line<'_>, i: usize, scale: f64) -> Result<Vector3<f64>, Error> {
    let v = maybe3(l, i, scale)?;
    for k in 0..3 {
        if v[k] < 0.0 {
            return Err(l.parse_error(HEADER[i + k], l.fields[i + k], "negative standard deviation"));
        }
    }
    Ok(v)
}

/// Parse the text of a solution CSV (`file` names it in errors).
pub fn parse_solution(file: &Path, text: &str) -> Result<Vec<SolutionRow>, Error> {
    check_header(file, text, &HEADER)?;
    let rows = parse_table(file, text, Sep::Comma, 1, &[], |l| {
        l.exact(&HEADER)?;
        let week = l.whole(0, "gps_week", super::MAX_GPS_WEEK)?;
        let sow_ns = seconds_to_ns(l.fields[1])
            .filter(|ns| *ns < NS_PER_WEEK)
            .ok_or_else(|| l.parse_error("gps_sow_s", l.fields[1], "not seconds of week in [0, 604800)"))?;
        let time = GpsTime::from_nanos(week as i64 * NS_PER_WEEK + sow_ns);
        // Latitude, longitude and angles in their ranges; height and velocity only finite: the reader must
        // read whatever the writer wrote, a diverged solution included.
        let lat = l.ranged(2, "lat_deg", -90.0, 90.0, "latitude outside [-90, 90] deg")?;
        let lon = l.ranged(3, "lon_deg", -180.0, 360.0, "longitude outside [-180, 360] deg")?;
        let position = Geodetic::from_degrees(lat, lon, l.f64(4, "h_m")?);
        let vel = l.vec3(5, ["vn_mps", "ve_mps", "vd_mps"])?;
        let euler = l.euler_deg(8, ["roll_deg", "pitch_deg", "heading_deg"])?;
        let status = l.fields[20]
            .parse::<FilterStatus>()
            .map_err(|_| l.parse_error("status", l.fields[20], "not one of aligning, 9-state, full"))?;
        Ok((
            l.no,
            SolutionRow {
                time,
                position,
                vel_ned_mps: vel,
                euler,
                sigma_pos_ned_m: sigma3(l, 11, 1.0)?,
                sigma_vel_ned_mps: sigma3(l, 14, 1.0)?,
                sigma_euler_rad: sigma3(l, 17, 1.0f64.to_radians())?,
                status,
                gyro_bias_radps: maybe3(l, 21, RADPS_PER_DEG_PER_H)?,
                accel_bias_mps2: maybe3(l, 24, 1.0)?,
            },
        ))
    })?;
    if rows.is_empty() {
        return Err(Error::Empty { file: file.to_path_buf() });
    }
    check_increasing(file, "gps_sow_s", rows.iter().map(|(l, r)| (*l, r.time)))?;
    Ok(rows.into_iter().map(|(_, r)| r).collect())
}

#[cfg(test)]
mod num_tests {
    use super::num;

    #[test]
    fn fixed_point_matches_the_standard_formatter() {
        for (v, p) in [
            (44.232491412345, 10),
            (-76.466494568, 10),
            (0.0, 4),
            (-0.00004, 4),
            (-0.00006, 4),
            (1e12, 3),
            (5.5, 0),
            (-9.99996, 4),
            (123.456789, 5),
        ] {
            let mut a = String::new();
            num(&mut a, v, p);
            let b = format!(",{v:.p$}");
            // The two may differ only in the sign of a zero ("-0.0000" against "0.0000").
            assert!(a == b || a.replace('-', "") == b.replace('-', ""), "{v} {p}: {a} vs {b}");
        }
    }
}
