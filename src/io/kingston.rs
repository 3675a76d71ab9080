//! The NavINST Kingston 2008 CSV exports (`navinst-kingston2008/csv/`, see its SOURCE.md).
//!
//! All files are comma separated with one header row, times in GPS seconds of week (week 1485, given by the
//! caller except in the raw observations, which carry it).
//!
//! | reader | file | content |
//! |---|---|---|
//! | [`read_imu`] | `imu_10hz.csv` | specific force m/s^2, rate rad/s, **sensor axes right-forward-up** |
//! | [`read_bestgpspos`] | `bestgpspos_1hz.csv` | GPS-only fix, **height above MSL**, per-axis sigmas |
//! | [`read_bestgpsvel`] | `bestgpsvel_1hz.csv` | GPS velocity north, east, up |
//! | [`read_inspva`] | `inspva_ref_1hz.csv` | SPAN reference: ellipsoidal height, NEU velocity, roll/pitch/azimuth |
//! | [`read_obd_speed`] | `obd_speed_1hz.csv` | OBD-II vehicle speed |
//! | [`read_raw_obs`] | `gps_raw_obs_1hz.csv` | one row per satellite per epoch, grouped here into [`ObsEpoch`] |

use std::path::Path;

use ins_core::{Euler, Geodetic, GpsTime};
use nalgebra::Vector3;

use super::{
    Error, GnssFix, GnssVelocity, HeightDatum, ImuData, ImuReadOptions, Line, RateRow, ReferencePoint, Sep, WheelSpeed,
    check_header, check_increasing, parse_table, rates_to_samples, read_text,
};

const IMU_COLS: [&str; 7] = ["gps_sow_s", "fx_mps2", "fy_mps2", "fz_mps2", "wx_rads", "wy_rads", "wz_rads"];
const POS_COLS: [&str; 7] = ["gps_sow_s", "lat_deg", "lon_deg", "height_m", "lat_std_m", "lon_std_m", "height_std_m"];
const VEL_COLS: [&str; 6] = ["gps_sow_s", "hor_speed_mps", "track_deg", "vn_mps", "ve_mps", "vu_mps"];
const PVA_COLS: [&str; 10] = [
    "gps_sow_s",
    "lat_deg",
    "lon_deg",
    "height_m",
    "vn_mps",
    "ve_mps",
    "vu_mps",
    "roll_deg",
    "pitch_deg",
    "azimuth_deg",
];
const OBD_COLS: [&str; 2] = ["gps_sow_s", "speed_mps"];
const OBS_COLS: [&str; 29] = [
    "gps_sow_s",
    "gps_week",
    "sv_no",
    "rho_C1",
    "rho_C1_std",
    "rho_P2",
    "rho_P2_std",
    "phase_L1",
    "phase_L1_std",
    "phase_L2",
    "phase_L2_std",
    "dopp_L1",
    "dopp_L2",
    "c_2_n_L1",
    "c_2_n_L2",
    "lockTime_L1",
    "lockTime_L2",
    "el_sat",
    "az_sat",
    "sat_x",
    "sat_y",
    "sat_z",
    "sat_vx",
    "sat_vy",
    "sat_vz",
    "dt_sv",
    "sat_clk_corr_m",
    "iono_corr_m",
    "tropo_corr_m",
];

fn table<T: Send>(
    path: &Path,
    cols: &[&'static str],
    f: impl Fn(&Line<'_>) -> Result<(usize, T), Error> + Sync,
) -> Result<Vec<(usize, T)>, Error> {
    let text = read_text(path)?;
    check_header(path, &text, cols)?;
    let rows = parse_table(path, &text, Sep::Comma, 1, &[], |l| {
        l.require(cols)?;
        f(l)
    })?;
    if rows.is_empty() {
        return Err(Error::Empty { file: path.to_path_buf() });
    }
    Ok(rows)
}

fn sow_time(l: &Line<'_>, week: u32) -> Result<GpsTime, Error> {
    let sow = l.f64(0, "gps_sow_s")?;
    l.week_sow(week, sow, "gps_sow_s")
}

fn increasing<T>(path: &Path, rows: Vec<(usize, T)>, time: impl Fn(&T) -> GpsTime) -> Result<Vec<T>, Error> {
    check_increasing(path, "gps_sow_s", rows.iter().map(|(l, r)| (*l, time(r))))?;
    Ok(rows.into_iter().map(|(_, r)| r).collect())
}

/// `imu_10hz.csv`: specific force (m/s^2) and angular rate (rad/s) at 10 Hz in the sensor frame, turned into
/// body-frame increments (`opts.c_sb`; the sensor axes are right-forward-up, so FRD needs roll 180, yaw 90 deg,
/// see [`super::sensor_to_body`]). The interval of sample `k` is `t_k - t_{k-1}` from the time tags.
pub fn read_imu(path: &Path, opts: &ImuReadOptions) -> Result<ImuData, Error> {
    let rows = table(path, &IMU_COLS, |l| {
        Ok((
            l.no,
            RateRow {
                line: l.no,
                time: sow_time(l, opts.gps_week)?,
                f_mps2: l.vec3(1, ["fx_mps2", "fy_mps2", "fz_mps2"])?,
                omega_radps: l.vec3(4, ["wx_rads", "wy_rads", "wz_rads"])?,
            },
        ))
    })?;
    let rows: Vec<RateRow> = rows.into_iter().map(|(_, r)| r).collect();
    rates_to_samples(path, "gps_sow_s", &rows, opts)
}

/// `bestgpspos_1hz.csv`: the GPS-only receiver fix. Heights in the file are above MSL: give
/// `HeightDatum::Msl { undulation_m: -34.1 }` (Kingston) to get ellipsoidal heights. The per-axis standard
/// deviations (lat, lon, height, m) become `sigma_ned_m`.
pub fn read_bestgpspos(path: &Path, gps_week: u32, datum: HeightDatum) -> Result<Vec<GnssFix>, Error> {
    let rows = table(path, &POS_COLS, |l| {
        let time = sow_time(l, gps_week)?;
        let lat = l.f64(1, "lat_deg")?;
        let lon = l.f64(2, "lon_deg")?;
        let h = l.f64(3, "height_m")?;
        check_lat_lon(l, lat, lon, 1)?;
        let sigma = l.vec3(4, ["lat_std_m", "lon_std_m", "height_std_m"])?;
        for (i, s) in sigma.iter().enumerate() {
            if *s <= 0.0 {
                return Err(l.parse_error(POS_COLS[4 + i], l.fields[4 + i], "standard deviation must be > 0"));
            }
        }
        Ok((
            l.no,
            GnssFix {
                time,
                position: Geodetic::from_degrees(lat, lon, datum.to_ellipsoidal_m(h)),
                sigma_ned_m: sigma,
                vel_ned_mps: None,
                sigma_vel_ned_mps: None,
                quality: None,
                num_sats: None,
            },
        ))
    })?;
    increasing(path, rows, |r| r.time)
}

pub(crate) fn check_lat_lon(l: &Line<'_>, lat_deg: f64, lon_deg: f64, first: usize) -> Result<(), Error> {
    if !(-90.0..=90.0).contains(&lat_deg) {
        return Err(l.parse_error("lat_deg", l.fields[first], "latitude outside [-90, 90] deg"));
    }
    if !(-360.0..=360.0).contains(&lon_deg) {
        return Err(l.parse_error("lon_deg", l.fields[first + 1], "longitude outside [-360, 360] deg"));
    }
    Ok(())
}

/// `bestgpsvel_1hz.csv`: the GPS-only velocity; north, east, up in the file, stored north, east, down.
pub fn read_bestgpsvel(path: &Path, gps_week: u32) -> Result<Vec<GnssVelocity>, Error> {
    let rows = table(path, &VEL_COLS, |l| {
        let time = sow_time(l, gps_week)?;
        let neu = l.vec3(3, ["vn_mps", "ve_mps", "vu_mps"])?;
        Ok((l.no, GnssVelocity { time, vel_ned_mps: Vector3::new(neu.x, neu.y, -neu.z) }))
    })?;
    increasing(path, rows, |r| r.time)
}

/// `inspva_ref_1hz.csv`: the SPAN's own GNSS/INS solution (the reference). Heights are ellipsoidal; the
/// velocity is north, east, up in the file and stored NED; roll, pitch and azimuth (heading, clockwise from
/// north) are stored as they are in an [`Euler`]. Note that NovAtel defines them for its own vehicle frame
/// and rotation order; compare with a constant mounting offset removed.
pub fn read_inspva(path: &Path, gps_week: u32) -> Result<Vec<ReferencePoint>, Error> {
    let rows = table(path, &PVA_COLS, |l| {
        let time = sow_time(l, gps_week)?;
        let lat = l.f64(1, "lat_deg")?;
        let lon = l.f64(2, "lon_deg")?;
        check_lat_lon(l, lat, lon, 1)?;
        let h = l.f64(3, "height_m")?;
        let neu = l.vec3(4, ["vn_mps", "ve_mps", "vu_mps"])?;
        let att = l.vec3(7, ["roll_deg", "pitch_deg", "azimuth_deg"])?;
        Ok((
            l.no,
            ReferencePoint {
                time,
                position: Geodetic::from_degrees(lat, lon, h),
                vel_ned_mps: Vector3::new(neu.x, neu.y, -neu.z),
                euler: Euler::from_degrees(att.x, att.y, att.z),
            },
        ))
    })?;
    increasing(path, rows, |r| r.time)
}

/// `obd_speed_1hz.csv`: the OBD-II vehicle speed, m/s (not negative).
pub fn read_obd_speed(path: &Path, gps_week: u32) -> Result<Vec<WheelSpeed>, Error> {
    let rows = table(path, &OBD_COLS, |l| {
        let time = sow_time(l, gps_week)?;
        let speed_mps = l.f64(1, "speed_mps")?;
        if speed_mps < 0.0 {
            return Err(l.parse_error("speed_mps", l.fields[1], "negative speed"));
        }
        Ok((l.no, WheelSpeed { time, speed_mps }))
    })?;
    increasing(path, rows, |r| r.time)
}

/// One satellite's observations at one epoch (`gps_raw_obs_1hz.csv`), SI except the carrier phases (cycles).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SatObservation {
    /// The satellite (the `sv_no` column: a GPS PRN; the recording is GPS only).
    pub sv: gnss_obs::SvId,
    /// C/A code pseudorange, m.
    pub pseudorange_c1_m: f64,
    /// Its standard deviation, m.
    pub sigma_c1_m: f64,
    /// P2 code pseudorange, m.
    pub pseudorange_p2_m: f64,
    /// Its standard deviation, m.
    pub sigma_p2_m: f64,
    /// L1 accumulated Doppler range in **NovAtel ADR sign**: ADR = -carrier phase, so `d(ADR * lambda)` is about
    /// `-d(pseudorange)`; cycles. See [`SatObservation::carrier_phase_l1_cycles`].
    pub adr_l1_cycles: f64,
    /// Its standard deviation, cycles.
    pub sigma_adr_l1_cycles: f64,
    /// L2 accumulated Doppler range (NovAtel sign), cycles.
    pub adr_l2_cycles: f64,
    /// Its standard deviation, cycles.
    pub sigma_adr_l2_cycles: f64,
    /// L1 Doppler, Hz (positive when approaching: `d(pseudorange)/dt` about `-Doppler * lambda`).
    pub doppler_l1_hz: f64,
    /// L2 Doppler, Hz.
    pub doppler_l2_hz: f64,
    /// L1 carrier-to-noise density, dB-Hz.
    pub cn0_l1_dbhz: f64,
    /// L2 carrier-to-noise density, dB-Hz.
    pub cn0_l2_dbhz: f64,
    /// L1 continuous tracking time, s (a decrease means a cycle slip / re-lock).
    pub lock_time_l1_s: f64,
    /// L2 continuous tracking time, s.
    pub lock_time_l2_s: f64,
    /// Satellite elevation, rad.
    pub elevation_rad: f64,
    /// Satellite azimuth, rad.
    pub azimuth_rad: f64,
    /// Satellite position, ECEF, m.
    pub sat_pos_e_m: Vector3<f64>,
    /// Satellite velocity, ECEF, m/s.
    pub sat_vel_e_mps: Vector3<f64>,
    /// Satellite clock offset `dt_sv`, s.
    pub sat_clock_s: f64,
    /// Satellite clock correction, m (`nan` in the file: `None`).
    pub sat_clock_corr_m: Option<f64>,
    /// Ionospheric correction, m (`None` where the file has `nan`).
    pub iono_corr_m: Option<f64>,
    /// Tropospheric correction, m (`None` where the file has `nan`).
    pub tropo_corr_m: Option<f64>,
}

impl SatObservation {
    /// The L1 carrier phase in the usual (RINEX) sign, cycles: `-ADR`.
    pub fn carrier_phase_l1_cycles(&self) -> f64 {
        -self.adr_l1_cycles
    }

    /// The L2 carrier phase in the usual (RINEX) sign, cycles: `-ADR`.
    pub fn carrier_phase_l2_cycles(&self) -> f64 {
        -self.adr_l2_cycles
    }
}

/// The satellites observed at one epoch.
#[derive(Clone, Debug, PartialEq)]
pub struct ObsEpoch {
    /// Receiver time of the epoch.
    pub time: GpsTime,
    /// One entry per satellite, in file order (no PRN twice).
    pub sats: Vec<SatObservation>,
}

/// `gps_raw_obs_1hz.csv`: one row per satellite per epoch, grouped into epochs. Rows of an epoch must be
/// consecutive, epochs in increasing time and no satellite twice in an epoch (errors name the line). The last
/// three columns (clock, iono, tropo corrections) may be `nan`; every other field must be finite.
pub fn read_raw_obs(path: &Path) -> Result<Vec<ObsEpoch>, Error> {
    let rows = table(path, &OBS_COLS, |l| {
        let week = l.whole(1, "gps_week", super::MAX_GPS_WEEK)?;
        let time = sow_time(l, week)?;
        let sv = l.whole(2, "sv_no", u32::from(gnss_obs::SvId::MAX_PRN))?;
        let sv = gnss_obs::SvId::gps(sv as u8)
            .map_err(|_| l.parse_error("sv_no", l.fields[2], "not a GPS PRN (1 to 99)"))?;
        let f = |i: usize| l.f64(i, OBS_COLS[i]);
        let o = SatObservation {
            sv,
            pseudorange_c1_m: f(3)?,
            sigma_c1_m: f(4)?,
            pseudorange_p2_m: f(5)?,
            sigma_p2_m: f(6)?,
            adr_l1_cycles: f(7)?,
            sigma_adr_l1_cycles: f(8)?,
            adr_l2_cycles: f(9)?,
            sigma_adr_l2_cycles: f(10)?,
            doppler_l1_hz: f(11)?,
            doppler_l2_hz: f(12)?,
            cn0_l1_dbhz: f(13)?,
            cn0_l2_dbhz: f(14)?,
            lock_time_l1_s: f(15)?,
            lock_time_l2_s: f(16)?,
            elevation_rad: f(17)?.to_radians(),
            azimuth_rad: f(18)?.to_radians(),
            sat_pos_e_m: l.vec3(19, ["sat_x", "sat_y", "sat_z"])?,
            sat_vel_e_mps: l.vec3(22, ["sat_vx", "sat_vy", "sat_vz"])?,
            sat_clock_s: f(25)?,
            sat_clock_corr_m: l.f64_or_nan(26, "sat_clk_corr_m")?,
            iono_corr_m: l.f64_or_nan(27, "iono_corr_m")?,
            tropo_corr_m: l.f64_or_nan(28, "tropo_corr_m")?,
        };
        Ok((l.no, (time, o)))
    })?;
    let mut epochs: Vec<ObsEpoch> = Vec::with_capacity(rows.len() / 6 + 1);
    let mut epoch_line = 0;
    for (line, (time, o)) in rows {
        match epochs.last_mut() {
            Some(e) if e.time == time => {
                if e.sats.iter().any(|s| s.sv == o.sv) {
                    return Err(Error::Parse {
                        file: path.to_path_buf(),
                        line,
                        field: "sv_no",
                        value: o.sv.to_string(),
                        reason: "satellite already observed at this epoch",
                    });
                }
                e.sats.push(o);
            }
            Some(e) if time < e.time => {
                return Err(Error::TimeOrder {
                    file: path.to_path_buf(),
                    line,
                    field: "gps_sow_s",
                    order: super::TimeOrder::Backwards,
                    time,
                    previous: e.time,
                    previous_line: epoch_line,
                });
            }
            _ => {
                epoch_line = line;
                epochs.push(ObsEpoch { time, sats: vec![o] });
            }
        }
    }
    Ok(epochs)
}
