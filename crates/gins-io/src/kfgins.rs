//! The KF-GINS text formats (i2Nav-WHU KF-GINS and the open datasets that use it), whitespace separated, no
//! header (lines starting with `#` or `%` are skipped), times in GPS seconds of week:
//!
//! - IMU ([`read_imu`]): `t dtheta_x dtheta_y dtheta_z dv_x dv_y dv_z` (s, rad, m/s), increments over the
//!   interval ending at `t`, in the IMU frame (FRD for the KF-GINS datasets); extra columns (an odometer) are
//!   ignored.
//! - GNSS ([`read_gnss`]): `t lat lon h std_n std_e std_d` (s, deg, deg, m, m, m, m) (7 columns), or the
//!   13-column form `t lat lon h vn ve vd std_n std_e std_d std_vn std_ve std_vd`. Heights are ellipsoidal in
//!   the KF-GINS datasets; a [`HeightDatum`] converts others.
//! - Truth / solution `.nav` ([`read_nav`]): `week t lat lon h vn ve vd roll pitch yaw` [-, s, deg, deg, m,
//!   m/s x3, deg x3].

use std::path::Path;

use ins_core::{Euler, Geodetic, GpsTime, ImuSample};

use super::kingston::check_lat_lon;
use super::{
    Error, GnssFix, HeightDatum, ImuData, ImuReadOptions, ImuStreamCheck, Line, ReferencePoint, Sep, check_increasing,
    median_interval_s, parse_table, read_text,
};

const COMMENTS: [char; 2] = ['#', '%'];

fn table<T: Send>(path: &Path, f: impl Fn(&Line<'_>) -> Result<T, Error> + Sync) -> Result<Vec<T>, Error> {
    let text = read_text(path)?;
    let rows = parse_table(path, &text, Sep::Whitespace, 0, &COMMENTS, f)?;
    if rows.is_empty() {
        return Err(Error::Empty { file: path.to_path_buf() });
    }
    Ok(rows)
}

/// A KF-GINS IMU increment file. The interval of sample `k` is `t_k - t_{k-1}`; the first sample gets the
/// interval after it. Increments cannot be spread over lost samples, so the sample after a gap keeps one
/// nominal interval and the gap is reported unbridged. Increments are rotated by `opts.c_sb` (identity for
/// FRD data) and stamps shifted by `opts.time_offset_s`; the week comes from `opts.gps_week`.
pub fn read_imu(path: &Path, opts: &ImuReadOptions) -> Result<ImuData, Error> {
    const NAMES: [&str; 7] = ["t", "dtheta_x", "dtheta_y", "dtheta_z", "dv_x", "dv_y", "dv_z"];
    super::check_options(path, opts)?;
    let rows = table(path, |l| {
        l.require(&NAMES)?;
        let sow = l.f64(0, "t")?;
        let time = l.week_sow(opts.gps_week, sow, "t")?;
        Ok((l.no, time, l.vec3(1, ["dtheta_x", "dtheta_y", "dtheta_z"])?, l.vec3(4, ["dv_x", "dv_y", "dv_z"])?))
    })?;
    check_increasing(path, "t", rows.iter().map(|r| (r.0, r.1)))?;
    let times: Vec<GpsTime> = rows.iter().map(|r| r.1).collect();
    let nominal_dt_s = match opts.nominal_dt_s.or_else(|| median_interval_s(&times)) {
        Some(d) if d.is_finite() && d > 0.0 => d,
        _ => {
            return Err(Error::Format {
                file: path.to_path_buf(),
                reason: "cannot tell the sample interval: give it (nominal_dt_s) or supply at least two rows".into(),
            });
        }
    };
    let mut check = ImuStreamCheck::new(path, "t", nominal_dt_s);
    let mut samples = Vec::with_capacity(rows.len());
    let mut gaps = Vec::new();
    for (k, &(line, time, dth, dv)) in rows.iter().enumerate() {
        let gap = check.push(line, time)?;
        let dt_s = match gap {
            Some(mut g) => {
                g.bridged = false;
                gaps.push(g);
                nominal_dt_s
            }
            None if k == 0 => rows.get(1).map_or(nominal_dt_s, |n| n.1 - time),
            None => time - rows[k - 1].1,
        };
        let s = ImuSample::new(time.add_seconds(opts.time_offset_s), dt_s, opts.c_sb * dth, opts.c_sb * dv)
            .map_err(|e| Error::Sample { file: path.to_path_buf(), line, source: e })?;
        samples.push(s);
    }
    Ok(ImuData { samples, nominal_dt_s, gaps })
}

/// A KF-GINS GNSS position file (7 or 13 columns, see the module doc), week from `gps_week`.
pub fn read_gnss(path: &Path, gps_week: u32, datum: HeightDatum) -> Result<Vec<GnssFix>, Error> {
    const NAMES: [&str; 7] = ["t", "lat", "lon", "h", "std_n", "std_e", "std_d"];
    let rows = table(path, |l| {
        l.require(&NAMES)?;
        let n = l.fields.len();
        if n != 7 && n != 13 {
            return Err(l.parse_error("columns", &n.to_string(), "a KF-GINS GNSS line has 7 or 13 columns"));
        }
        let sow = l.f64(0, "t")?;
        let time = l.week_sow(gps_week, sow, "t")?;
        let lat = l.f64(1, "lat")?;
        let lon = l.f64(2, "lon")?;
        check_lat_lon(l, lat, lon, 1)?;
        let h = l.f64(3, "h")?;
        let (vel, sigma, sigma_vel) = if n == 13 {
            (
                Some(l.vec3(4, ["vn", "ve", "vd"])?),
                l.vec3(7, ["std_n", "std_e", "std_d"])?,
                Some(l.vec3(10, ["std_vn", "std_ve", "std_vd"])?),
            )
        } else {
            (None, l.vec3(4, ["std_n", "std_e", "std_d"])?, None)
        };
        for (i, s) in sigma.iter().enumerate() {
            if *s <= 0.0 {
                let idx = if n == 13 { 7 + i } else { 4 + i };
                return Err(l.parse_error(
                    ["std_n", "std_e", "std_d"][i],
                    l.fields[idx],
                    "standard deviation must be > 0",
                ));
            }
        }
        Ok((
            l.no,
            GnssFix {
                time,
                position: Geodetic::from_degrees(lat, lon, datum.to_ellipsoidal_m(h)),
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

/// A KF-GINS `.nav` file (truth or solution). Some datasets write week 0; `default_week` replaces it.
pub fn read_nav(path: &Path, default_week: u32) -> Result<Vec<ReferencePoint>, Error> {
    const NAMES: [&str; 11] = ["week", "t", "lat", "lon", "h", "vn", "ve", "vd", "roll", "pitch", "yaw"];
    let rows = table(path, |l| {
        l.require(&NAMES)?;
        let week = match l.whole(0, "week", super::MAX_GPS_WEEK)? {
            0 => default_week,
            w => w,
        };
        let sow = l.f64(1, "t")?;
        let time = l.week_sow(week, sow, "t")?;
        let lat = l.f64(2, "lat")?;
        let lon = l.f64(3, "lon")?;
        check_lat_lon(l, lat, lon, 2)?;
        let h = l.f64(4, "h")?;
        let vel = l.vec3(5, ["vn", "ve", "vd"])?;
        let att = l.vec3(8, ["roll", "pitch", "yaw"])?;
        Ok((
            l.no,
            ReferencePoint {
                time,
                position: Geodetic::from_degrees(lat, lon, h),
                vel_ned_mps: vel,
                euler: Euler::from_degrees(att.x, att.y, att.z),
            },
        ))
    })?;
    check_increasing(path, "t", rows.iter().map(|(l, f)| (*l, f.time)))?;
    Ok(rows.into_iter().map(|(_, f)| f).collect())
}
