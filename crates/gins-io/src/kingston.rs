//! The NavINST Kingston 2008 CSV exports (`navinst-kingston2008/csv/`, see its SOURCE.md).
//!
//! The NavINST Kingston 2008 CSV exports (one file per NovAtel log or sensor).
//!
//! All files are comma separated (`.` is the decimal point) with exactly the header row below, then rows
//! with **exactly** as many fields as the header (a decimal comma adds a field and is an error naming the
//! line); times in GPS seconds of week `[0, 604800)` (week 1485, given by the caller except in the raw
//! observations, which carry it), strictly increasing.
//!
//! | reader | file | fields | columns (units) |
//! |---|---|---|---|
//! | [`read_imu`] | `imu_10hz.csv` | 7 | `gps_sow_s, fx_mps2, fy_mps2, fz_mps2, wx_rads, wy_rads, wz_rads`: specific force m/s^2, rate rad/s, **sensor axes right-forward-up** |
//! | [`read_bestgpspos`] | `bestgpspos_1hz.csv` | 7 | `gps_sow_s, lat_deg, lon_deg, height_m, lat_std_m, lon_std_m, height_std_m`: GPS-only fix, **height above MSL**, 1-sigma north, east, up (m, > 0) |
//! | [`read_bestgpsvel`] | `bestgpsvel_1hz.csv` | 6 | `gps_sow_s, hor_speed_mps, track_deg, vn_mps, ve_mps, vu_mps`: velocity north, east, **up** (speed >= 0; track checked, not used) |
//! | [`read_inspva`] | `inspva_ref_1hz.csv` | 10 | `gps_sow_s, lat_deg, lon_deg, height_m, vn_mps, ve_mps, vu_mps, roll_deg, pitch_deg, azimuth_deg`: SPAN reference, **ellipsoidal** height, NEU velocity |
//! | [`read_obd_speed`] | `obd_speed_1hz.csv` | 2 | `gps_sow_s, speed_mps`: OBD-II vehicle speed (>= 0) |
//! | [`read_raw_obs`] | `gps_raw_obs_1hz.csv` | 29 | one row per satellite per epoch (columns at [`read_raw_obs`]), grouped here into [`ObsEpoch`] |
//!
//! Ranges: latitude `[-90, 90]`, longitude `[-180, 360]`, height `[-1000, 100000]` m, speeds up to
//! [`crate::MAX_SPEED_MPS`], rates up to [`ins_core::MAX_RATE_RADPS`], specific forces up to
//! [`ins_core::MAX_SPECIFIC_FORCE_MPS2`] per axis, roll `[-180, 180]`, pitch `[-90, 90]`, azimuth
//! `[-180, 360]` deg.

use std::path::Path;

use ins_core::GpsTime;
use nalgebra::Vector3;

use super::{
    Error, GnssFix, HeightDatum, ImuData, ImuReadOptions, Line, OdometerSpeed, RateRow, ReferencePoint, Sep,
    VelocityFix, check_header, check_increasing, parse_table, rates_to_samples, read_text,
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
        l.exact(cols)?;
        f(l)
    })?;
    if rows.is_empty() {
        return Err(Error::Empty { file: path.to_path_buf() });
    }
    Ok(rows)
}

fn sow_time(l: &Line<'_>, week: u32) -> Result<GpsTime, Error> {
    l.sow_time(0, "gps_sow_s", week)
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
                f_mps2: l.bounded3(
                    1,
                    ["fx_mps2", "fy_mps2", "fz_mps2"],
                    1.0,
                    ins_core::MAX_SPECIFIC_FORCE_MPS2,
                    "specific force beyond 2000 m/s^2",
                )?,
                omega_radps: l.bounded3(
                    4,
                    ["wx_rads", "wy_rads", "wz_rads"],
                    1.0,
                    ins_core::MAX_RATE_RADPS,
                    "rate beyond 200 rad/s",
                )?,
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
        let position = l.lat_lon_h(1, ["lat_deg", "lon_deg", "height_m"], datum)?;
        let sigma = l.sigma3(4, ["lat_std_m", "lon_std_m", "height_std_m"])?;
        Ok((
            l.no,
            GnssFix {
                time,
                position,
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

/// `bestgpsvel_1hz.csv`: the GPS-only velocity; north, east, up in the file, stored north, east, down. The
/// horizontal speed and track are checked but not used (the components carry the same information): speed
/// in `[0, 514.4]` m/s, track in `[-360, 720]` deg, wider than a heading because the export interpolates the
/// track as a plain number across the 0/360 wrap (the recording's last row has 403.1 deg).
pub fn read_bestgpsvel(path: &Path, gps_week: u32) -> Result<Vec<VelocityFix>, Error> {
    let rows = table(path, &VEL_COLS, |l| {
        let time = sow_time(l, gps_week)?;
        l.ranged(1, "hor_speed_mps", 0.0, super::MAX_SPEED_MPS, "horizontal speed outside [0, 514.4] m/s")?;
        l.ranged(2, "track_deg", -360.0, 720.0, "track outside [-360, 720] deg")?;
        let neu = l.velocity(3, ["vn_mps", "ve_mps", "vu_mps"])?;
        Ok((l.no, VelocityFix { time, vel_ned_mps: Vector3::new(neu.x, neu.y, -neu.z) }))
    })?;
    increasing(path, rows, |r| r.time)
}

/// `inspva_ref_1hz.csv`: the SPAN's own GNSS/INS solution (the reference). Heights are ellipsoidal; the
/// velocity is north, east, up in the file and stored NED; roll, pitch and azimuth (heading, clockwise from
/// north) are stored as they are in an [`ins_core::Euler`]. Note that NovAtel defines them for its own vehicle frame
/// and rotation order; compare with a constant mounting offset removed.
pub fn read_inspva(path: &Path, gps_week: u32) -> Result<Vec<ReferencePoint>, Error> {
    let rows = table(path, &PVA_COLS, |l| {
        let time = sow_time(l, gps_week)?;
        let position = l.lat_lon_h(1, ["lat_deg", "lon_deg", "height_m"], HeightDatum::Ellipsoid)?;
        let neu = l.velocity(4, ["vn_mps", "ve_mps", "vu_mps"])?;
        let euler = l.euler_deg(7, ["roll_deg", "pitch_deg", "azimuth_deg"])?;
        Ok((l.no, ReferencePoint { time, position, vel_ned_mps: Vector3::new(neu.x, neu.y, -neu.z), euler }))
    })?;
    increasing(path, rows, |r| r.time)
}

/// `obd_speed_1hz.csv`: the OBD-II vehicle speed, m/s, in `[0, 514.4]`.
pub fn read_obd_speed(path: &Path, gps_week: u32) -> Result<Vec<OdometerSpeed>, Error> {
    let rows = table(path, &OBD_COLS, |l| {
        let time = sow_time(l, gps_week)?;
        let speed_mps = l.f64(1, "speed_mps")?;
        if speed_mps < 0.0 {
            return Err(l.parse_error("speed_mps", l.fields[1], "negative speed"));
        }
        if speed_mps > super::MAX_SPEED_MPS {
            return Err(l.parse_error("speed_mps", l.fields[1], "speed beyond 514.4 m/s"));
        }
        Ok((l.no, OdometerSpeed { time, speed_mps }))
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

/// `gps_raw_obs_1hz.csv`: one row per satellite per epoch (29 fields, in this order): `gps_sow_s, gps_week,
/// sv_no, rho_C1 (m), rho_C1_std (m), rho_P2 (m), rho_P2_std (m), phase_L1 (cycles, NovAtel ADR sign),
/// phase_L1_std, phase_L2, phase_L2_std (cycles), dopp_L1, dopp_L2 (Hz), c_2_n_L1, c_2_n_L2 (dB-Hz),
/// lockTime_L1, lockTime_L2 (s), el_sat, az_sat (deg), sat_x, sat_y, sat_z (m, ECEF), sat_vx, sat_vy, sat_vz
/// (m/s, ECEF), dt_sv (s), sat_clk_corr_m, iono_corr_m, tropo_corr_m (m)`.
///
/// Grouped into epochs: rows of an epoch must be consecutive, epochs in increasing time and no satellite
/// twice in an epoch (errors name the line). The last three columns may be `nan` (not computed); every other
/// field must be finite and in range: week and PRN whole numbers (PRN 1-32, GPS), pseudoranges in
/// `[1e7, 4e7]` m (20 000-26 000 km to a GPS satellite, plus any receiver clock offset up to 1 ms), every
/// standard deviation `> 0`, C/N0 in `[0, 100]` dB-Hz, lock times `>= 0`, elevation `[-90, 90]`, azimuth
/// `[-180, 360]` deg, the satellite 20 000-30 000 km from the Earth's centre (GPS orbits at 26 560 km) and
/// slower than 10 km/s, its clock offset within 10 ms.
pub fn read_raw_obs(path: &Path) -> Result<Vec<ObsEpoch>, Error> {
    let rows = table(path, &OBS_COLS, |l| {
        let week = l.whole(1, "gps_week", super::MAX_GPS_WEEK)?;
        let time = sow_time(l, week)?;
        let sv = l.whole(2, "sv_no", 32)?;
        let sv = gnss_obs::SvId::gps(sv as u8)
            .map_err(|_| l.parse_error("sv_no", l.fields[2], "not a GPS PRN (1 to 32)"))?;
        let f = |i: usize| l.f64(i, OBS_COLS[i]);
        let range = |i: usize| l.ranged(i, OBS_COLS[i], 1.0e7, 4.0e7, "pseudorange outside [1e7, 4e7] m");
        let sd = |i: usize| l.sigma(i, OBS_COLS[i], 1.0e4);
        let cn0 = |i: usize| l.ranged(i, OBS_COLS[i], 0.0, 100.0, "C/N0 outside [0, 100] dB-Hz");
        let lock = |i: usize| l.ranged(i, OBS_COLS[i], 0.0, 1.0e9, "negative lock time");
        let sat_pos_e_m = l.vec3(19, ["sat_x", "sat_y", "sat_z"])?;
        if !(2.0e7..=3.0e7).contains(&sat_pos_e_m.norm()) {
            return Err(l.parse_error("sat_x", l.fields[19], "satellite not 20 000-30 000 km from the Earth's centre"));
        }
        let sat_vel_e_mps = l.vec3(22, ["sat_vx", "sat_vy", "sat_vz"])?;
        if sat_vel_e_mps.norm() > 1.0e4 {
            return Err(l.parse_error("sat_vx", l.fields[22], "satellite speed beyond 10 km/s"));
        }
        let o = SatObservation {
            sv,
            pseudorange_c1_m: range(3)?,
            sigma_c1_m: sd(4)?,
            pseudorange_p2_m: range(5)?,
            sigma_p2_m: sd(6)?,
            adr_l1_cycles: f(7)?,
            sigma_adr_l1_cycles: sd(8)?,
            adr_l2_cycles: f(9)?,
            sigma_adr_l2_cycles: sd(10)?,
            doppler_l1_hz: l.ranged(11, "dopp_L1", -1.0e5, 1.0e5, "Doppler beyond 100 kHz")?,
            doppler_l2_hz: l.ranged(12, "dopp_L2", -1.0e5, 1.0e5, "Doppler beyond 100 kHz")?,
            cn0_l1_dbhz: cn0(13)?,
            cn0_l2_dbhz: cn0(14)?,
            lock_time_l1_s: lock(15)?,
            lock_time_l2_s: lock(16)?,
            elevation_rad: l.ranged(17, "el_sat", -90.0, 90.0, "elevation outside [-90, 90] deg")?.to_radians(),
            azimuth_rad: l.ranged(18, "az_sat", -180.0, 360.0, "azimuth outside [-180, 360] deg")?.to_radians(),
            sat_pos_e_m,
            sat_vel_e_mps,
            sat_clock_s: l.ranged(25, "dt_sv", -0.01, 0.01, "satellite clock offset beyond 10 ms")?,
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
