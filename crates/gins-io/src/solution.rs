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
//! Self-calibration columns ([`CalibrationParam`]) may follow the 27: for each parameter the run estimates,
//! its value columns then its 1-sigma columns (`sd_` and the same name), units in the names
//! (`time_offset_s`, `antenna_lever_x_m`, `mounting_roll_deg`, `wheel_scale_ppm`, `wheel_latency_s`,
//! `wheel_lever_x_m`), in the order of [`CalibrationParam::ALL`]; `nan` where the parameter was not a state
//! at that epoch. [`write_solution_with_calibration`] writes them, [`parse_solution_with_calibration`] reads
//! them back; [`read_solution`] reads a file with or without them (and files from before they existed).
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

use gins_nav::{CalibrationEstimates, Estimate};
use ins_core::{Euler, Geodetic, GpsTime, NS_PER_WEEK, NavState};
use nalgebra::Vector3;

use super::{AtomicFile, Error, Line, Sep, check_increasing, parse_table, read_text, seconds_to_ns};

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

/// A self-calibration parameter the solution CSV can carry (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum CalibrationParam {
    /// IMU-to-GNSS time offset, s.
    TimeOffset,
    /// GNSS antenna lever arm, body FRD, m.
    AntennaLeverArm,
    /// IMU-to-vehicle mounting roll, pitch, yaw (deg in the file).
    Mounting,
    /// Wheel scale-factor error (ppm in the file).
    WheelScale,
    /// Wheel-speed latency, s.
    WheelLatency,
    /// Wheel lever arm, body FRD, m.
    WheelLeverArm,
}

/// How one parameter sits in the file: its value and sigma column names, the SI value of one file unit and
/// the decimals written. One table read by the writer and the reader.
struct CalLayout {
    values: &'static [&'static str],
    sigmas: &'static [&'static str],
    si_per_unit: f64,
    decimals: usize,
}

const DEG_RAD: f64 = core::f64::consts::PI / 180.0;

impl CalibrationParam {
    /// Every parameter, in the order their columns appear.
    pub const ALL: [CalibrationParam; 6] = [
        CalibrationParam::TimeOffset,
        CalibrationParam::AntennaLeverArm,
        CalibrationParam::Mounting,
        CalibrationParam::WheelScale,
        CalibrationParam::WheelLatency,
        CalibrationParam::WheelLeverArm,
    ];

    fn layout(self) -> CalLayout {
        // 1 us, 0.1 mm, 1e-5 deg and 0.1 ppm: below what any of them is estimated to.
        match self {
            CalibrationParam::TimeOffset => {
                CalLayout { values: &["time_offset_s"], sigmas: &["sd_time_offset_s"], si_per_unit: 1.0, decimals: 6 }
            }
            CalibrationParam::AntennaLeverArm => CalLayout {
                values: &["antenna_lever_x_m", "antenna_lever_y_m", "antenna_lever_z_m"],
                sigmas: &["sd_antenna_lever_x_m", "sd_antenna_lever_y_m", "sd_antenna_lever_z_m"],
                si_per_unit: 1.0,
                decimals: 4,
            },
            CalibrationParam::Mounting => CalLayout {
                values: &["mounting_roll_deg", "mounting_pitch_deg", "mounting_yaw_deg"],
                sigmas: &["sd_mounting_roll_deg", "sd_mounting_pitch_deg", "sd_mounting_yaw_deg"],
                si_per_unit: DEG_RAD,
                decimals: 5,
            },
            CalibrationParam::WheelScale => CalLayout {
                values: &["wheel_scale_ppm"],
                sigmas: &["sd_wheel_scale_ppm"],
                si_per_unit: 1e-6,
                decimals: 1,
            },
            CalibrationParam::WheelLatency => CalLayout {
                values: &["wheel_latency_s"],
                sigmas: &["sd_wheel_latency_s"],
                si_per_unit: 1.0,
                decimals: 6,
            },
            CalibrationParam::WheelLeverArm => CalLayout {
                values: &["wheel_lever_x_m", "wheel_lever_y_m", "wheel_lever_z_m"],
                sigmas: &["sd_wheel_lever_x_m", "sd_wheel_lever_y_m", "sd_wheel_lever_z_m"],
                si_per_unit: 1.0,
                decimals: 4,
            },
        }
    }

    /// The file's value column names of this parameter (one per component, unit in the name).
    pub fn value_columns(self) -> &'static [&'static str] {
        self.layout().values
    }

    /// The SI value of one unit of the file's columns (rad per deg for the mounting, 1e-6 for ppm, else 1).
    pub fn si_per_unit(self) -> f64 {
        self.layout().si_per_unit
    }

    /// The SI value of the last digit written (1 us, 0.1 mm, 1e-5 deg, 0.1 ppm): values read back within
    /// half of it.
    pub fn resolution(self) -> f64 {
        let l = self.layout();
        l.si_per_unit * 10f64.powi(-(l.decimals as i32))
    }

    /// The file's column names of this parameter: values, then sigmas.
    pub fn columns(self) -> Vec<&'static str> {
        let l = self.layout();
        l.values.iter().chain(l.sigmas).copied().collect()
    }

    /// A short name for reports (`time offset`, `mounting`, ...).
    pub fn label(self) -> &'static str {
        match self {
            CalibrationParam::TimeOffset => "time offset",
            CalibrationParam::AntennaLeverArm => "antenna lever arm",
            CalibrationParam::Mounting => "mounting",
            CalibrationParam::WheelScale => "wheel scale",
            CalibrationParam::WheelLatency => "wheel latency",
            CalibrationParam::WheelLeverArm => "wheel lever arm",
        }
    }

    /// The parameters estimated at some epoch of `rows`, in column order.
    pub fn present_in(rows: &[CalibrationEstimates]) -> Vec<CalibrationParam> {
        Self::ALL.into_iter().filter(|p| rows.iter().any(|r| p.get(r).is_some())).collect()
    }

    /// Value and sigma components (SI) of this parameter in `e`, if estimated there.
    pub fn get(self, e: &CalibrationEstimates) -> Option<(Vec<f64>, Vec<f64>)> {
        let one = |x: Option<Estimate<f64>>| x.map(|x| (vec![x.value], vec![x.sigma]));
        let three =
            |x: Option<Estimate<Vector3<f64>>>| x.map(|x| (x.value.as_slice().to_vec(), x.sigma.as_slice().to_vec()));
        match self {
            CalibrationParam::TimeOffset => one(e.time_offset_s),
            CalibrationParam::AntennaLeverArm => three(e.antenna_lever_arm_b_m),
            CalibrationParam::Mounting => three(e.mounting_rpy_rad),
            CalibrationParam::WheelScale => one(e.wheel_scale),
            CalibrationParam::WheelLatency => one(e.wheel_latency_s),
            CalibrationParam::WheelLeverArm => three(e.wheel_lever_arm_b_m),
        }
    }

    fn set(self, e: &mut CalibrationEstimates, v: &[f64], s: &[f64]) {
        let one = || Some(Estimate { value: v[0], sigma: s[0] });
        let three = || Some(Estimate { value: Vector3::new(v[0], v[1], v[2]), sigma: Vector3::new(s[0], s[1], s[2]) });
        match self {
            CalibrationParam::TimeOffset => e.time_offset_s = one(),
            CalibrationParam::AntennaLeverArm => e.antenna_lever_arm_b_m = three(),
            CalibrationParam::Mounting => e.mounting_rpy_rad = three(),
            CalibrationParam::WheelScale => e.wheel_scale = one(),
            CalibrationParam::WheelLatency => e.wheel_latency_s = one(),
            CalibrationParam::WheelLeverArm => e.wheel_lever_arm_b_m = three(),
        }
    }
}

/// Append the calibration columns of `params` for one row (no newline).
fn format_calibration(s: &mut String, params: &[CalibrationParam], e: &CalibrationEstimates) {
    for p in params {
        let l = p.layout();
        match p.get(e) {
            Some((v, sd)) => {
                for x in v.iter().chain(&sd) {
                    num(s, x / l.si_per_unit, l.decimals);
                }
            }
            None => (0..2 * l.values.len()).for_each(|_| s.push_str(",nan")),
        }
    }
}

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
    format_fields(s, r);
    s.push('\n');
}

fn format_fields(s: &mut String, r: &SolutionRow) {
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
}

/// A solution CSV being written: the header at creation, then rows.
pub struct SolutionWriter<W: Write> {
    out: W,
    buf: String,
    path: PathBuf,
    calibration: Vec<CalibrationParam>,
}

impl<W: Write> SolutionWriter<W> {
    /// Start a solution on `out` (writes the header).
    pub fn new(out: W) -> Result<Self, Error> {
        Self::with_name(out, PathBuf::from("<solution>"))
    }

    /// Start a solution with calibration columns for `params` (in [`CalibrationParam::ALL`] order whatever
    /// the order given; each once).
    pub fn with_calibration(out: W, params: &[CalibrationParam]) -> Result<Self, Error> {
        Self::with_columns(out, PathBuf::from("<solution>"), params)
    }

    fn with_name(out: W, path: PathBuf) -> Result<Self, Error> {
        Self::with_columns(out, path, &[])
    }

    fn with_columns(out: W, path: PathBuf, params: &[CalibrationParam]) -> Result<Self, Error> {
        let calibration: Vec<_> = CalibrationParam::ALL.into_iter().filter(|p| params.contains(p)).collect();
        let mut w = Self { out, buf: String::with_capacity(256), path, calibration };
        w.buf.push_str(&HEADER.join(","));
        for p in &w.calibration {
            for c in p.columns() {
                w.buf.push(',');
                w.buf.push_str(c);
            }
        }
        w.buf.push('\n');
        w.flush_buf()?;
        Ok(w)
    }

    fn flush_buf(&mut self) -> Result<(), Error> {
        let r = self.out.write_all(self.buf.as_bytes());
        self.buf.clear();
        r.map_err(|source| Error::Io { path: self.path.clone(), source })
    }

    /// Write one row (its calibration columns, if the writer has any, `nan`).
    pub fn write(&mut self, row: &SolutionRow) -> Result<(), Error> {
        self.write_with_calibration(row, &CalibrationEstimates::default())
    }

    /// Write one row with its calibration estimates (the writer's parameters that `cal` lacks: `nan`).
    pub fn write_with_calibration(&mut self, row: &SolutionRow, cal: &CalibrationEstimates) -> Result<(), Error> {
        format_fields(&mut self.buf, row);
        format_calibration(&mut self.buf, &self.calibration, cal);
        self.buf.push('\n');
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

    /// [`SolutionWriter::create`] with calibration columns for `params`.
    pub fn create_with_calibration(path: &Path, params: &[CalibrationParam]) -> Result<Self, Error> {
        Self::with_columns(AtomicFile::create(path)?, path.to_path_buf(), params)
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

/// Write a whole solution with the calibration columns of the parameters estimated at some epoch of `cal`
/// (one entry per row; `rows.len() == cal.len()`, else an error naming both), atomically.
pub fn write_solution_with_calibration(
    path: &Path,
    rows: &[SolutionRow],
    cal: &[CalibrationEstimates],
) -> Result<(), Error> {
    if rows.len() != cal.len() {
        return Err(Error::Config {
            file: path.to_path_buf(),
            reason: format!("{} solution rows but {} calibration rows", rows.len(), cal.len()),
        });
    }
    let mut w = SolutionWriter::create_with_calibration(path, &CalibrationParam::present_in(cal))?;
    for (r, c) in rows.iter().zip(cal) {
        w.write_with_calibration(r, c)?;
    }
    w.commit()
}

/// The calibration columns of a solution file: which parameters, and one estimate set per row.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CalibrationTrack {
    /// The parameters the file has columns for, in column order.
    pub params: Vec<CalibrationParam>,
    /// Per row: the estimates (a parameter whose fields are all `nan` in that row is `None`).
    pub rows: Vec<CalibrationEstimates>,
}

/// Read a solution CSV written by [`SolutionWriter`] (at least one row); calibration columns, if any, are
/// checked and dropped ([`read_solution_with_calibration`] keeps them).
pub fn read_solution(path: &Path) -> Result<Vec<SolutionRow>, Error> {
    let text = read_text(path)?;
    parse_solution(path, &text)
}

/// Read a solution CSV with its calibration columns.
pub fn read_solution_with_calibration(path: &Path) -> Result<(Vec<SolutionRow>, CalibrationTrack), Error> {
    let text = read_text(path)?;
    parse_solution_with_calibration(path, &text)
}

/// The calibration parameters named by the header after the 27 base columns, or the header error.
fn calibration_header(file: &Path, text: &str) -> Result<Vec<CalibrationParam>, Error> {
    let (no, first) = super::lines(text).next().ok_or_else(|| Error::Empty { file: file.to_path_buf() })?;
    let got: Vec<&str> = first.split(',').map(str::trim).collect();
    let bad = || Error::Header {
        file: file.to_path_buf(),
        line: no,
        expected: format!(
            "{} followed by the columns of any of: {}",
            HEADER.join(","),
            CalibrationParam::ALL.map(|p| p.columns().join(",")).join(" | ")
        ),
        found: first.to_string(),
    };
    if got.len() < HEADER.len() || got.iter().zip(HEADER).any(|(a, b)| *a != b) {
        return Err(bad());
    }
    let mut rest = &got[HEADER.len()..];
    let mut params = Vec::new();
    for p in CalibrationParam::ALL {
        let c = p.columns();
        if rest.len() >= c.len() && rest[..c.len()] == c[..] {
            params.push(p);
            rest = &rest[c.len()..];
        }
    }
    if !rest.is_empty() {
        return Err(bad());
    }
    Ok(params)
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
    parse_solution_with_calibration(file, text).map(|(rows, _)| rows)
}

/// Parse the text of a solution CSV with its calibration columns (`file` names it in errors).
pub fn parse_solution_with_calibration(file: &Path, text: &str) -> Result<(Vec<SolutionRow>, CalibrationTrack), Error> {
    let params = calibration_header(file, text)?;
    let mut names: Vec<&'static str> = HEADER.to_vec();
    for p in &params {
        names.extend(p.columns());
    }
    let rows = parse_table(file, text, Sep::Comma, 1, &[], |l| {
        l.exact(&names)?;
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
            parse_calibration(l, &params, &names)?,
        ))
    })?;
    if rows.is_empty() {
        return Err(Error::Empty { file: file.to_path_buf() });
    }
    check_increasing(file, "gps_sow_s", rows.iter().map(|(l, r, _)| (*l, r.time)))?;
    let (rows, cal): (Vec<SolutionRow>, Vec<CalibrationEstimates>) = rows.into_iter().map(|(_, r, c)| (r, c)).unzip();
    Ok((rows, CalibrationTrack { params, rows: cal }))
}

/// The calibration fields of one line: per parameter all `nan` (not estimated) or all numbers, the sigmas
/// `>= 0`.
fn parse_calibration(
    l: &Line<'_>,
    params: &[CalibrationParam],
    names: &[&'static str],
) -> Result<CalibrationEstimates, Error> {
    let mut out = CalibrationEstimates::default();
    let mut i = HEADER.len();
    for p in params {
        let lay = p.layout();
        let n = lay.values.len();
        let mut f = Vec::with_capacity(2 * n);
        for k in 0..2 * n {
            f.push(l.f64_or_nan(i + k, names[i + k])?);
        }
        let missing = f.iter().filter(|x| x.is_none()).count();
        if missing == 0 {
            for k in n..2 * n {
                if f[k].is_some_and(|s| s < 0.0) {
                    return Err(l.parse_error(names[i + k], l.fields[i + k], "negative standard deviation"));
                }
            }
            let v: Vec<f64> = f.iter().map(|x| x.unwrap_or(f64::NAN) * lay.si_per_unit).collect();
            p.set(&mut out, &v[..n], &v[n..]);
        } else if missing != 2 * n {
            let k = f.iter().position(|x| x.is_none()).unwrap_or(0);
            return Err(l.parse_error(
                names[i + k],
                l.fields[i + k],
                "a parameter's columns are all numbers (estimated) or all nan (not estimated)",
            ));
        }
        i += 2 * n;
    }
    Ok(out)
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
