//! The KF-GINS text formats (i2Nav-WHU KF-GINS and the open datasets that use it): white-space separated,
//! no header, lines starting with `#` or `%` skipped, times in GPS seconds of week (`[0, 604800)`; the week
//! comes from the caller). Every line must have exactly the field counts below; every number must be a
//! finite decimal (a decimal comma is a parse error naming the field).
//!
//! - **IMU** ([`read_imu`]): 7 fields `t dtheta_x dtheta_y dtheta_z dv_x dv_y dv_z` [s, rad x3, m/s x3], or 8
//!   with an odometer speed `odo` [m/s] last (checked, not used: the odometer has its own input). The
//!   increments are over the interval ending at `t`, in the IMU frame (FRD in the KF-GINS datasets).
//!   Increments per axis are limited by [`ins_core::MAX_RATE_RADPS`] and [`ins_core::MAX_SPECIFIC_FORCE_MPS2`]
//!   times the interval.
//! - **GNSS** ([`read_gnss`]): 7 fields `t lat lon h std_n std_e std_d` [s, deg, deg, m, m x3], or 13 fields
//!   `t lat lon h vn ve vd std_n std_e std_d std_vn std_ve std_vd` [s, deg, deg, m, m/s x3 (NED), m x3,
//!   m/s x3] (the order of KF-GINS's own `GnssFileLoader`: velocity before the position sigmas). Heights
//!   are ellipsoidal in the KF-GINS datasets; a [`HeightDatum`] converts others. Sigmas must be > 0.
//! - **Truth / solution `.nav`** ([`read_nav`]): 11 fields `week t lat lon h vn ve vd roll pitch yaw` [-, s,
//!   deg, deg, m, m/s x3 (NED), deg x3].
//!
//! Writers ([`write_imu`], [`write_gnss`]) produce the same formats (atomically): times as seconds of week
//! printed from the integer nanoseconds (`sow.nnnnnnnnn`, so they read back exactly), every other number in
//! Rust's shortest round-trip form (it reads back to the same `f64`). A file written and read back gives the
//! same samples and fixes, except the first IMU sample's interval (the format has no start time: the
//! reader gives it the interval after it) and what the format cannot carry (a fix's quality and satellite
//! count).
//!
//! Ranges checked everywhere: latitude `[-90, 90]`, longitude `[-180, 360]`, height `[-1000, 100000]` m,
//! speeds up to [`super::MAX_SPEED_MPS`], roll `[-180, 180]`, pitch `[-90, 90]`, yaw `[-180, 360]` deg.
//!
//! ## IMU intervals
//! An increment covers the whole interval since the previous time tag: `dt_k = t_k - t_{k-1}` (the first
//! sample gets the interval after it), so a 9 ms interval in a 6 ms stream is a 9 ms increment, not a
//! missing sample, and the samples tile the time line (each starts where the one before ended): no
//! increment is ever stretched or counted twice. The nominal interval ([`ImuData::nominal_dt_s`]) is the
//! median interval of the whole file. Only an interval longer than both [`MAX_INCREMENT_INTERVAL_S`]
//! (KF-GINS's own rule: its loader takes longer intervals as lost data) and [`GAP_FACTOR`] nominal intervals
//! is a gap: samples are missing there, the increment after it is taken to cover one nominal interval, and
//! the gap is reported unbridged.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use ins_core::{GpsTime, ImuSample};

use super::hygiene::GAP_FACTOR;
use super::{
    AtomicFile, Error, Gap, GnssFix, HeightDatum, ImuData, ImuReadOptions, Line, ReferencePoint, Sep, check_increasing,
    parse_table, read_text,
};

const COMMENTS: [char; 2] = ['#', '%'];

/// The longest interval a KF-GINS increment covers, s: KF-GINS's IMU loader uses the tag difference as the
/// interval below 0.1 s and the nominal interval above it (longer intervals are lost data).
pub const MAX_INCREMENT_INTERVAL_S: f64 = 0.1;

fn table<T: Send>(path: &Path, f: impl Fn(&Line<'_>) -> Result<T, Error> + Sync) -> Result<Vec<T>, Error> {
    let text = read_text(path)?;
    let rows = parse_table(path, &text, Sep::Whitespace, 0, &COMMENTS, f)?;
    if rows.is_empty() {
        return Err(Error::Empty { file: path.to_path_buf() });
    }
    Ok(rows)
}

/// A KF-GINS IMU increment file (7 or 8 fields, see the module doc for the intervals and gaps). Increments
/// are rotated by `opts.c_sb` (identity for FRD data) and stamps shifted by `opts.time_offset_s`; the week
/// comes from `opts.gps_week`. A given `opts.nominal_dt_s` must agree with the file's median interval
/// within [`super::NOMINAL_TOLERANCE`].
pub fn read_imu(path: &Path, opts: &ImuReadOptions) -> Result<ImuData, Error> {
    const NAMES: [&str; 8] = ["t", "dtheta_x", "dtheta_y", "dtheta_z", "dv_x", "dv_y", "dv_z", "odo"];
    super::check_options(path, opts)?;
    let rows = table(path, |l| {
        l.count_in(&NAMES, &[7, 8], "7 (`t dtheta_xyz dv_xyz`) or 8 (with `odo`)")?;
        let time = l.sow_time(0, "t", opts.gps_week)?;
        let dth = l.vec3(1, ["dtheta_x", "dtheta_y", "dtheta_z"])?;
        let dv = l.vec3(4, ["dv_x", "dv_y", "dv_z"])?;
        if l.fields.len() == 8 {
            l.ranged(7, "odo", -super::MAX_SPEED_MPS, super::MAX_SPEED_MPS, "odometer speed beyond 515 m/s")?;
        }
        Ok((l.no, time, dth, dv))
    })?;
    check_increasing(path, "t", rows.iter().map(|r| (r.0, r.1)))?;
    let times: Vec<GpsTime> = rows.iter().map(|r| r.1).collect();
    let nominal_dt_s = super::nominal_interval(path, &times, opts)?;
    let gap_s = MAX_INCREMENT_INTERVAL_S.max(GAP_FACTOR * nominal_dt_s);
    let mut samples = Vec::with_capacity(rows.len());
    let mut gaps = Vec::new();
    for (k, &(line, time, dth, dv)) in rows.iter().enumerate() {
        let mut dt_s = if k == 0 { rows.get(1).map_or(nominal_dt_s, |n| n.1 - time) } else { time - rows[k - 1].1 };
        if dt_s > gap_s {
            if k > 0 {
                gaps.push(Gap {
                    line,
                    start: rows[k - 1].1,
                    end: time,
                    length_s: dt_s,
                    missing_samples: ((dt_s / nominal_dt_s).round() as usize).saturating_sub(1),
                    bridged: false,
                });
            }
            dt_s = nominal_dt_s;
        }
        for (i, v) in dth.iter().enumerate() {
            if v.abs() > ins_core::MAX_RATE_RADPS * dt_s {
                return Err(line_err(path, line, ["dtheta_x", "dtheta_y", "dtheta_z"][i], *v, "rate beyond 200 rad/s"));
            }
        }
        for (i, v) in dv.iter().enumerate() {
            if v.abs() > ins_core::MAX_SPECIFIC_FORCE_MPS2 * dt_s {
                return Err(line_err(path, line, ["dv_x", "dv_y", "dv_z"][i], *v, "specific force beyond 2000 m/s^2"));
            }
        }
        let s = ImuSample::new(time.add_seconds(opts.time_offset_s), dt_s, opts.c_sb * dth, opts.c_sb * dv)
            .map_err(|e| Error::Sample { file: path.to_path_buf(), line, source: e })?;
        samples.push(s);
    }
    Ok(ImuData { samples, nominal_dt_s, gaps })
}

fn line_err(path: &Path, line: usize, field: &'static str, v: f64, reason: &'static str) -> Error {
    Error::Parse { file: path.to_path_buf(), line, field, value: format!("{v}"), reason }
}

/// A KF-GINS GNSS position file (7 or 13 fields, see the module doc), week from `gps_week`. The 13-field form
/// fills [`GnssFix::vel_ned_mps`] and [`GnssFix::sigma_vel_ned_mps`].
pub fn read_gnss(path: &Path, gps_week: u32, datum: HeightDatum) -> Result<Vec<GnssFix>, Error> {
    const NAMES7: [&str; 7] = ["t", "lat", "lon", "h", "std_n", "std_e", "std_d"];
    const NAMES13: [&str; 13] =
        ["t", "lat", "lon", "h", "vn", "ve", "vd", "std_n", "std_e", "std_d", "std_vn", "std_ve", "std_vd"];
    let rows = table(path, |l| {
        let names: &[&'static str] = if l.fields.len() >= 13 { &NAMES13 } else { &NAMES7 };
        l.count_in(names, &[7, 13], "7 (`t lat lon h std_ned`) or 13 (`t lat lon h v_ned std_ned std_v_ned`)")?;
        let time = l.sow_time(0, "t", gps_week)?;
        let position = l.lat_lon_h(1, ["lat", "lon", "h"], datum)?;
        let (vel, sigma, sigma_vel) = if l.fields.len() == 13 {
            (
                Some(l.velocity(4, ["vn", "ve", "vd"])?),
                l.sigma3(7, ["std_n", "std_e", "std_d"])?,
                Some(l.sigma3(10, ["std_vn", "std_ve", "std_vd"])?),
            )
        } else {
            (None, l.sigma3(4, ["std_n", "std_e", "std_d"])?, None)
        };
        Ok((
            l.no,
            GnssFix {
                time,
                position,
                sigma_ned_m: sigma,
                vel_ned_mps: vel,
                sigma_vel_ned_mps: sigma_vel,
                quality: None,
                num_sats: None,
            },
        ))
    })?;
    check_increasing(path, "t", rows.iter().map(|(l, f)| (*l, f.time)))?;
    Ok(rows.into_iter().map(|(_, f)| f).collect())
}

/// A KF-GINS `.nav` file (truth or solution, 11 fields). Some datasets write week 0; `default_week` replaces
/// it.
pub fn read_nav(path: &Path, default_week: u32) -> Result<Vec<ReferencePoint>, Error> {
    const NAMES: [&str; 11] = ["week", "t", "lat", "lon", "h", "vn", "ve", "vd", "roll", "pitch", "yaw"];
    let rows = table(path, |l| {
        l.exact(&NAMES)?;
        let week = match l.whole(0, "week", super::MAX_GPS_WEEK)? {
            0 => default_week,
            w => w,
        };
        let time = l.sow_time(1, "t", week)?;
        let position = l.lat_lon_h(2, ["lat", "lon", "h"], HeightDatum::Ellipsoid)?;
        let vel = l.velocity(5, ["vn", "ve", "vd"])?;
        let euler = l.euler_deg(8, ["roll", "pitch", "yaw"])?;
        Ok((l.no, ReferencePoint { time, position, vel_ned_mps: vel, euler }))
    })?;
    check_increasing(path, "t", rows.iter().map(|(l, f)| (*l, f.time)))?;
    Ok(rows.into_iter().map(|(_, f)| f).collect())
}

/// Seconds of week from the integer nanoseconds, 9 decimals: read back exactly.
fn push_sow(s: &mut String, t: GpsTime) {
    let r = t.as_nanos().rem_euclid(604_800 * 1_000_000_000);
    let _ = write!(s, "{}.{:09}", r / 1_000_000_000, r % 1_000_000_000);
}

/// The times of a file must strictly increase and lie in one GPS week (the format has seconds of week only).
fn check_times(path: &Path, times: impl Iterator<Item = GpsTime>) -> Result<(), Error> {
    let mut prev: Option<GpsTime> = None;
    for (k, t) in times.enumerate() {
        if let Some(p) = prev {
            let reason = if t <= p {
                Some("times must strictly increase")
            } else if t.week() != p.week() {
                Some("the format holds seconds of week only: every record must be in the same GPS week")
            } else {
                None
            };
            if let Some(reason) = reason {
                return Err(Error::Format {
                    file: path.to_path_buf(),
                    reason: format!("record {}: {reason} ({t})", k + 1),
                });
            }
        }
        prev = Some(t);
    }
    Ok(())
}

fn write_text(path: &Path, text: &str) -> Result<(), Error> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(text.as_bytes()).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    f.commit()
}

/// Write IMU increments as a KF-GINS IMU file (7 fields: `t dtheta_xyz dv_xyz`, increments in the samples'
/// own frame: body FRD for the navigator's samples, so read it back with an identity `c_sb`), atomically.
/// Times must strictly increase within one GPS week (an error names the record).
pub fn write_imu(path: &Path, samples: &[ImuSample]) -> Result<(), Error> {
    check_times(path, samples.iter().map(|s| s.t_end))?;
    let mut s = String::with_capacity(samples.len() * 120);
    for x in samples {
        push_sow(&mut s, x.t_end);
        let (a, v) = (x.dtheta_rad, x.dv_mps);
        let _ = writeln!(s, " {} {} {} {} {} {}", a.x, a.y, a.z, v.x, v.y, v.z);
    }
    write_text(path, &s)
}

/// Write GNSS fixes as a KF-GINS GNSS file, atomically: 13 fields (`t lat lon h v_ned std_ned std_v_ned`)
/// for a fix with a velocity and its sigmas, 7 (`t lat lon h std_ned`) otherwise, so
/// `GnssColumns::PositionOnly` writes a position-only file of any fixes. Heights as the fixes hold them
/// (ellipsoidal); latitude and longitude in degrees. Times must strictly increase within one GPS week.
pub fn write_gnss(path: &Path, fixes: &[GnssFix], columns: GnssColumns) -> Result<(), Error> {
    check_times(path, fixes.iter().map(|f| f.time))?;
    let mut s = String::with_capacity(fixes.len() * 200);
    for f in fixes {
        push_sow(&mut s, f.time);
        let p = &f.position;
        let _ = write!(s, " {} {} {}", p.lat_rad.to_degrees(), p.lon_rad.to_degrees(), p.height_m);
        let sig = f.sigma_ned_m;
        match (columns, f.vel_ned_mps, f.sigma_vel_ned_mps) {
            (GnssColumns::WithVelocity, Some(v), Some(sv)) => {
                let _ =
                    writeln!(s, " {} {} {} {} {} {} {} {} {}", v.x, v.y, v.z, sig.x, sig.y, sig.z, sv.x, sv.y, sv.z);
            }
            _ => {
                let _ = writeln!(s, " {} {} {}", sig.x, sig.y, sig.z);
            }
        }
    }
    write_text(path, &s)
}

/// Which KF-GINS GNSS columns [`write_gnss`] writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GnssColumns {
    /// 13 fields where a fix has a velocity with sigmas, 7 elsewhere.
    WithVelocity,
    /// 7 fields for every fix (the velocity is left out).
    PositionOnly,
}
