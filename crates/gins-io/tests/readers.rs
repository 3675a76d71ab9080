//! Readers: malformed-input tests on small generated files (every reader, every kind of damage, each error
//! checked to name the file, the line and the field), values, intervals, and properties (no input makes a
//! reader panic; the solution CSV round-trips). Moved here from the root package's tests.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use approx::assert_relative_eq;
use gins_io::{
    self as io, Error, FilterStatus, HeightDatum, ImuReadOptions, SolutionRow, kfgins, kingston, rtklib, solution,
};
use ins_core::{Euler, Geodetic, GpsTime};
use nalgebra::Vector3;

// ---------------------------------------------------------------------------------------------------------
// helpers

static COUNTER: AtomicUsize = AtomicUsize::new(0);

/// A fresh directory for one test.
fn scratch() -> PathBuf {
    let n = COUNTER.fetch_add(1, Ordering::SeqCst);
    let d = std::env::temp_dir().join(format!("gins-readers-{}-{n}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The data directory, or `None` (and a note) when `GINS_DATA` is not set.
#[allow(dead_code)]
fn data_dir() -> Option<PathBuf> {
    match std::env::var_os("GINS_DATA") {
        Some(d) => {
            let d = PathBuf::from(d);
            Some(if d.is_absolute() { d } else { Path::new(env!("CARGO_MANIFEST_DIR")).join(d) })
        }
        None => {
            eprintln!("skipped: GINS_DATA not set");
            None
        }
    }
}

fn assert_names(e: &Error, file: &Path, line: usize, field: &str) {
    let msg = e.to_string();
    let loc = format!("{}:{line}:", file.display());
    assert!(msg.contains(&loc), "message `{msg}` should name `{loc}`");
    assert!(msg.contains(&format!("`{field}`")), "message `{msg}` should name field `{field}`");
}

/// One reader and how to make a valid file for it.
struct Case {
    name: &'static str,
    header: Option<&'static str>,
    sep: char,
    /// A valid data row `k` (times increase with `k`).
    row: fn(usize) -> String,
    /// Index and name of the time field that the order tests change.
    time_field: (usize, &'static str),
    /// Index and name of a numeric field the value tests corrupt.
    value_field: (usize, &'static str),
    /// The field reported missing when a row is cut to two fields (one for two-column formats).
    truncated_field: &'static str,
    /// The field named for a duplicate time stamp.
    duplicate_field: &'static str,
    /// Read a file (the second path is a time-tag file, for the raw drive_0708 reader).
    read: fn(&Path, &Path) -> Result<(), Error>,
}

const ROWS: usize = 8;
/// Row index that the tests damage.
const BAD: usize = 3;

fn build(case: &Case, edit: impl Fn(usize, &mut Vec<String>)) -> String {
    let mut out = String::new();
    if let Some(h) = case.header {
        out.push_str(h);
        out.push('\n');
    }
    for k in 0..ROWS {
        let mut f: Vec<String> = if case.sep == ',' {
            (case.row)(k).split(',').map(String::from).collect()
        } else {
            (case.row)(k).split_whitespace().map(String::from).collect()
        };
        edit(k, &mut f);
        out.push_str(&f.join(if case.sep == ',' { "," } else { " " }));
        out.push('\n');
    }
    out
}

fn line_of(case: &Case, k: usize) -> usize {
    k + 1 + usize::from(case.header.is_some())
}

fn time_of(case: &Case, k: usize) -> String {
    let r = (case.row)(k);
    let f: Vec<&str> = if case.sep == ',' { r.split(',').collect() } else { r.split_whitespace().collect() };
    f[case.time_field.0].to_string()
}

fn run_case(case: &Case) {
    let dir = scratch();
    let tag = write_tag(&dir);
    // valid file reads
    let good = write(&dir, "good", &build(case, |_, _| {}));
    (case.read)(&good, &tag).unwrap_or_else(|e| panic!("{}: valid file rejected: {e}", case.name));

    let check = |what: &str, text: String, field: &str| {
        let p = write(&dir, what, &text);
        let e = (case.read)(&p, &tag).err().unwrap_or_else(|| panic!("{}: {what} accepted", case.name));
        assert_names(&e, &p, line_of(case, BAD), field);
    };
    check(
        "truncated",
        build(case, |k, f| {
            if k == BAD {
                let n = f.len().min(3) - 1;
                f.truncate(n)
            }
        }),
        case.truncated_field,
    );
    check(
        "non-numeric",
        build(case, |k, f| {
            if k == BAD {
                f[case.value_field.0] = "1.2.3x".into()
            }
        }),
        case.value_field.1,
    );
    check(
        "nan",
        build(case, |k, f| {
            if k == BAD {
                f[case.value_field.0] = "nan".into()
            }
        }),
        case.value_field.1,
    );
    check(
        "backwards",
        build(case, |k, f| {
            if k == BAD {
                f[case.time_field.0] = time_of(case, 1)
            }
        }),
        case.time_field.1,
    );
    check(
        "duplicate",
        build(case, |k, f| {
            if k == BAD {
                f[case.time_field.0] = time_of(case, BAD - 1)
            }
        }),
        case.duplicate_field,
    );
    // missing file: an I/O error naming the path
    let missing = dir.join("does-not-exist.csv");
    let e = (case.read)(&missing, &tag).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{}: {e}", case.name);
    assert!(e.to_string().contains(&missing.display().to_string()), "{e}");
    // empty file
    let empty = write(&dir, "empty", case.header.map_or(String::new(), |h| format!("{h}\n")).as_str());
    assert!((case.read)(&empty, &tag).is_err(), "{}: empty file accepted", case.name);
}

/// A time-tag file for the raw drive_0708 case: start 2025-07-08 19:34:21.854 GPST, ticks matching the raw
/// rows' counter (10 ms steps) so the mapping scale is 1.
fn write_tag(dir: &Path) -> PathBuf {
    let mut b = Vec::new();
    let mut head = b"TIMETAG RTKLIB demo5".to_vec();
    head.resize(60, 0);
    b.extend_from_slice(&head);
    b.extend_from_slice(&1234u32.to_le_bytes());
    b.extend_from_slice(&1_752_003_261u32.to_le_bytes());
    b.extend_from_slice(&0.854f64.to_le_bytes());
    // rows 1..ROWS-2 are kept (first and last dropped): span (ROWS - 3) * 10 ms
    for (ms, off) in [(0u32, 0u32), (((ROWS - 3) * 10) as u32, 100)] {
        b.extend_from_slice(&ms.to_le_bytes());
        b.extend_from_slice(&off.to_le_bytes());
    }
    let p = dir.join("imu.csv.tag");
    std::fs::write(&p, b).unwrap();
    p
}

fn ok<T>(r: Result<T, Error>) -> Result<(), Error> {
    r.map(|_| ())
}

fn kingston_opts() -> ImuReadOptions {
    ImuReadOptions { gps_week: 1485, ..ImuReadOptions::default() }
}

// ---------------------------------------------------------------------------------------------------------
// malformed input, every reader

/// Every reader's case.
fn all_cases() -> Vec<Case> {
    vec![
        Case {
            name: "kingston imu",
            header: Some("gps_sow_s,fx_mps2,fy_mps2,fz_mps2,wx_rads,wy_rads,wz_rads"),
            sep: ',',
            row: |k| format!("{:.3},0.01,0.02,9.80,1e-5,2e-5,3e-5", 152143.09 + 0.1 * k as f64),
            time_field: (0, "gps_sow_s"),
            value_field: (3, "fz_mps2"),
            truncated_field: "fy_mps2",
            duplicate_field: "gps_sow_s",
            read: |p, _| ok(kingston::read_imu(p, &kingston_opts())),
        },
        Case {
            name: "bestgpspos",
            header: Some("gps_sow_s,lat_deg,lon_deg,height_m,lat_std_m,lon_std_m,height_std_m"),
            sep: ',',
            row: |k| format!("{},44.2324,-76.4664,73.68,1.5,1.5,3.5", 152142 + k),
            time_field: (0, "gps_sow_s"),
            value_field: (2, "lon_deg"),
            truncated_field: "lon_deg",
            duplicate_field: "gps_sow_s",
            read: |p, _| ok(kingston::read_bestgpspos(p, 1485, HeightDatum::Msl { undulation_m: -34.1 })),
        },
        Case {
            name: "bestgpsvel",
            header: Some("gps_sow_s,hor_speed_mps,track_deg,vn_mps,ve_mps,vu_mps"),
            sep: ',',
            row: |k| format!("{},1.0,90.0,0.0,1.0,0.01", 152142 + k),
            time_field: (0, "gps_sow_s"),
            value_field: (5, "vu_mps"),
            truncated_field: "track_deg",
            duplicate_field: "gps_sow_s",
            read: |p, _| ok(kingston::read_bestgpsvel(p, 1485)),
        },
        Case {
            name: "inspva",
            header: Some("gps_sow_s,lat_deg,lon_deg,height_m,vn_mps,ve_mps,vu_mps,roll_deg,pitch_deg,azimuth_deg"),
            sep: ',',
            row: |k| format!("{},44.2324,-76.4664,39.94,0.0,0.0,0.0,-0.22,-0.32,199.7", 152143 + k),
            time_field: (0, "gps_sow_s"),
            value_field: (9, "azimuth_deg"),
            truncated_field: "lon_deg",
            duplicate_field: "gps_sow_s",
            read: |p, _| ok(kingston::read_inspva(p, 1485)),
        },
        Case {
            name: "obd",
            header: Some("gps_sow_s,speed_mps"),
            sep: ',',
            row: |k| format!("{},{:.1}", 152142 + k, k as f64),
            time_field: (0, "gps_sow_s"),
            value_field: (1, "speed_mps"),
            truncated_field: "speed_mps",
            duplicate_field: "gps_sow_s",
            read: |p, _| ok(kingston::read_obd_speed(p, 1485)),
        },
        Case {
            name: "raw obs",
            header: Some(OBS_HEADER),
            sep: ',',
            row: |k| obs_row(152143.0 + k as f64, 22),
            time_field: (0, "gps_sow_s"),
            value_field: (7, "phase_L1"),
            truncated_field: "sv_no",
            // a repeated epoch time is how the file groups satellites; the same satellite twice is the error
            duplicate_field: "sv_no",
            read: |p, _| ok(kingston::read_raw_obs(p)),
        },
        Case {
            name: "drive0708 gpst",
            header: Some(GPST_HEADER),
            sep: ',',
            row: |k| {
                let tow = 243261.854 + 0.01 * k as f64;
                format!(
                    "{:.4},2374,{tow:.4},0.116,0.031,0.985,-0.359,0.946,0.168,{}",
                    1752003261.854 + 0.01 * k as f64,
                    261916 + 10 * k
                )
            },
            // Changing one time field leaves it disagreeing with the other (POSIX count against week + TOW): the
            // row is refused for that, naming the POSIX column, before the time order is looked at.
            time_field: (0, "gpst_posix_s"),
            value_field: (6, "gyro_x_dps"),
            truncated_field: "gps_tow_s",
            duplicate_field: "gpst_posix_s",
            read: |p, _| ok(rtklib::read_drive0708_imu_gpst(p, &ImuReadOptions::default())),
        },
        Case {
            name: "drive0708 raw",
            header: None,
            sep: ',',
            row: |k| format!("0.116,0.031,0.985,-0.359,0.946,0.168,{}", 261906 + 10 * k),
            time_field: (6, "imu_ms"),
            value_field: (2, "acc_z_g"),
            truncated_field: "acc_z_g",
            duplicate_field: "imu_ms",
            read: |p, tag| ok(rtklib::read_drive0708_imu_raw(p, tag, &ImuReadOptions::default())),
        },
        Case {
            name: "rtklib pos",
            header: Some(POS_HEADER),
            sep: ' ',
            row: pos_row,
            time_field: (1, "time"),
            value_field: (3, "longitude"),
            truncated_field: "latitude",
            duplicate_field: "time",
            read: |p, _| ok(rtklib::read_pos(p, HeightDatum::Msl { undulation_m: -17.0 })),
        },
        Case {
            name: "kf-gins imu",
            header: None,
            sep: ' ',
            row: |k| format!("{:.3} 1e-6 -2e-6 3e-6 0.001 0.002 -0.049", 456300.0 + 0.005 * k as f64),
            time_field: (0, "t"),
            value_field: (5, "dv_y"),
            truncated_field: "dtheta_y",
            duplicate_field: "t",
            read: |p, _| ok(kfgins::read_imu(p, &ImuReadOptions { gps_week: 2017, ..Default::default() })),
        },
        Case {
            name: "kf-gins gnss",
            header: None,
            sep: ' ',
            row: |k| format!("{}.000 30.4447873 114.4718038 20.899 0.005 0.004 0.008", 456300 + k),
            time_field: (0, "t"),
            value_field: (6, "std_d"),
            truncated_field: "lon",
            duplicate_field: "t",
            read: |p, _| ok(kfgins::read_gnss(p, 2017, HeightDatum::Ellipsoid)),
        },
        Case {
            name: "kf-gins nav",
            header: None,
            sep: ' ',
            row: |k| {
                format!(
                    "2017 {}.000 30.4447873 114.4718038 20.899 0.001 -0.002 0.0003 0.854 -2.0345 185.696",
                    456300 + k
                )
            },
            time_field: (1, "t"),
            value_field: (10, "yaw"),
            truncated_field: "lat",
            duplicate_field: "t",
            read: |p, _| ok(kfgins::read_nav(p, 0)),
        },
        Case {
            name: "solution",
            header: Some(
                "gps_week,gps_sow_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,heading_deg,sd_n_m,sd_e_m,sd_d_m,sd_vn_mps,sd_ve_mps,sd_vd_mps,sd_roll_deg,sd_pitch_deg,sd_heading_deg,status,gyro_bias_x_deg_per_h,gyro_bias_y_deg_per_h,gyro_bias_z_deg_per_h,accel_bias_x_mps2,accel_bias_y_mps2,accel_bias_z_mps2",
            ),
            sep: ',',
            row: |k| {
                let mut s = String::new();
                solution::format_row(&mut s, &sample_row(k));
                s.trim_end().to_string()
            },
            time_field: (1, "gps_sow_s"),
            value_field: (4, "h_m"),
            truncated_field: "lat_deg",
            duplicate_field: "gps_sow_s",
            read: |p, _| ok(solution::read_solution(p)),
        },
    ]
}

fn case(name: &str) -> Case {
    all_cases().into_iter().find(|c| c.name == name).unwrap()
}

#[test]
fn kingston_imu_malformed() {
    run_case(&case("kingston imu"));
}

#[test]
fn kingston_bestgpspos_malformed() {
    run_case(&case("bestgpspos"));
}

#[test]
fn kingston_bestgpsvel_malformed() {
    run_case(&case("bestgpsvel"));
}

#[test]
fn kingston_inspva_malformed() {
    run_case(&case("inspva"));
}

#[test]
fn kingston_obd_malformed() {
    run_case(&case("obd"));
}

const OBS_HEADER: &str = "gps_sow_s,gps_week,sv_no,rho_C1,rho_C1_std,rho_P2,rho_P2_std,phase_L1,phase_L1_std,phase_L2,phase_L2_std,dopp_L1,dopp_L2,c_2_n_L1,c_2_n_L2,lockTime_L1,lockTime_L2,el_sat,az_sat,sat_x,sat_y,sat_z,sat_vx,sat_vy,sat_vz,dt_sv,sat_clk_corr_m,iono_corr_m,tropo_corr_m";

fn obs_row(sow: f64, sv: u32) -> String {
    format!(
        "{sow:.6},1485.000000,{sv}.000000,23441273.2,0.05,23441269.4,0.11,-123184717.07,0.01,-95988068.42,0.012,-3605.5,-2809.4,44.0,37.0,1319.25,1318.78,21.2,164.6,11578481.6,-23353813.3,-4778178.0,110.2,701.0,-3065.8,0.000212,nan,nan,nan"
    )
}

#[test]
fn kingston_raw_obs_malformed() {
    run_case(&case("raw obs"));
}

#[test]
fn kingston_raw_obs_groups_epochs_and_keeps_missing_corrections() {
    let dir = scratch();
    let text = format!(
        "{OBS_HEADER}\n{}\n{}\n{}\n",
        obs_row(152143.0, 22),
        obs_row(152143.0, 31).replacen(",nan,nan,nan", ",-7323.4,-5.98,2.46", 1),
        obs_row(152144.0, 22)
    );
    let p = write(&dir, "obs.csv", &text);
    let e = kingston::read_raw_obs(&p).unwrap();
    assert_eq!(e.len(), 2);
    assert_eq!(e[0].sats.len(), 2);
    assert_eq!(e[0].sats[1].sv, gnss_obs::SvId::gps(31).unwrap());
    assert_eq!(e[0].sats[0].iono_corr_m, None);
    assert_eq!(e[0].sats[1].iono_corr_m, Some(-5.98));
    assert_relative_eq!(e[0].sats[0].carrier_phase_l1_cycles(), 123184717.07);
    assert_relative_eq!(e[0].sats[0].elevation_rad, 21.2f64.to_radians());
    assert_eq!(e[1].time - e[0].time, 1.0);
}

const GPST_HEADER: &str =
    "gpst_posix_s,gps_week,gps_tow_s,acc_x_g,acc_y_g,acc_z_g,gyro_x_dps,gyro_y_dps,gyro_z_dps,imu_ms_since_powerup";

#[test]
fn drive0708_gpst_malformed() {
    run_case(&case("drive0708 gpst"));
}

#[test]
fn drive0708_raw_malformed() {
    run_case(&case("drive0708 raw"));
}

#[test]
fn drive0708_raw_maps_counter_onto_tag_time() {
    let dir = scratch();
    let tag = write_tag(&dir);
    let rows: String = (0..ROWS).map(|k| format!("0.0,0.0,1.0,0.0,0.0,0.0,{}\n", 261906 + 10 * k)).collect();
    let p = write(&dir, "imu.csv", &rows);
    let d = rtklib::read_drive0708_imu_raw(&p, &tag, &ImuReadOptions::default()).unwrap();
    assert_eq!(d.samples.len(), ROWS - 2);
    // the first kept row (the second line) falls at the tag start, 2025-07-08 19:34:21.854 GPST
    assert_eq!(d.samples[0].t_end, GpsTime::from_week_sow(2374, 243261.854).unwrap());
    assert_relative_eq!(d.samples[1].t_end - d.samples[0].t_end, 0.01, epsilon = 1e-9);
    // 1 g up on the sensor z axis, identity mounting: dv = 9.80665 m/s^2 * 10 ms
    assert_relative_eq!(d.samples[1].dv_mps.z, 0.0980665, epsilon = 1e-12);
    // a damaged tag file is an error naming it
    let bad_tag = write(&dir, "bad.tag", "TIMETAG RTKLIB but far too short");
    let e = rtklib::read_drive0708_imu_raw(&p, &bad_tag, &ImuReadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("bad.tag"), "{e}");
}

const POS_HEADER: &str = "%  GPST            latitude(deg) longitude(deg) height(m) Q         ns        sdn(m)    sde(m)    sdu(m)    sdne(m)   sdeu(m)   sdun(m)  age(s)     ratio     vn(m/s)   ve(m/s)    vu(m/s)    sdvn      sdve     sdvu       sdvne    sdveu      sdvun";

fn pos_row(k: usize) -> String {
    let ms = 18_499 + 250 * k;
    format!(
        "2025/07/08 19:34:{:02}.{:03} 40.0966268 -105.1474483 1601.474 1 21 0.0099 0.0099 0.0100 0 0 0 0 0 0.010 -0.002 0.009 0.0586 0.0586 0.0586 0 0 0",
        ms / 1000,
        ms % 1000
    )
}

#[test]
fn rtklib_pos_malformed() {
    run_case(&case("rtklib pos"));
}

#[test]
fn rtklib_pos_values_and_utc_rejection() {
    let dir = scratch();
    let p = write(&dir, "a.pos", &format!("{POS_HEADER}\n{}\n{}\n", pos_row(0), pos_row(1)));
    let f = rtklib::read_pos(&p, HeightDatum::Msl { undulation_m: -17.0 }).unwrap();
    assert_eq!(f[0].time, GpsTime::from_week_sow(2374, 243258.499).unwrap());
    assert_relative_eq!(f[0].position.height_m, 1601.474 - 17.0, epsilon = 1e-9);
    // NEU in the file, NED stored
    assert_relative_eq!(f[0].vel_ned_mps.unwrap().z, -0.009);
    assert_eq!(f[0].quality, Some(1));
    assert_eq!(f[0].num_sats, Some(21));
    let utc = write(&dir, "utc.pos", &format!("{}\n{}\n", POS_HEADER.replace("GPST", "UTC "), pos_row(0)));
    let e = rtklib::read_pos(&utc, HeightDatum::Ellipsoid).unwrap_err();
    assert!(e.to_string().contains("utc.pos:1"), "{e}");
    // week/tow time form
    let wk = write(&dir, "wk.pos", "2374 243258.499 40.0966268 -105.1474483 1601.474 2 21 0.1 0.1 0.2 0 0 0 0 0\n");
    let f = rtklib::read_pos(&wk, HeightDatum::Ellipsoid).unwrap();
    assert_eq!(f[0].time, GpsTime::from_week_sow(2374, 243258.499).unwrap());
    assert_eq!(f[0].vel_ned_mps, None);
}

#[test]
fn kfgins_imu_malformed() {
    run_case(&case("kf-gins imu"));
}

#[test]
fn kfgins_gnss_malformed() {
    run_case(&case("kf-gins gnss"));
}

#[test]
fn kfgins_nav_malformed() {
    run_case(&case("kf-gins nav"));
}

#[test]
fn kfgins_values_intervals_and_gaps() {
    let dir = scratch();
    // 200 Hz increments with one 10 ms interval after the third, and a comment line
    let mut text = String::from("# t dtheta dv\n");
    for k in [0usize, 1, 2, 4, 5, 6] {
        text.push_str(&format!("{:.3} 1e-5 0 0 0 0 -0.049\n", 456300.0 + 0.005 * k as f64));
    }
    let p = write(&dir, "imu.txt", &text);
    let d = kfgins::read_imu(&p, &ImuReadOptions { gps_week: 2017, ..Default::default() }).unwrap();
    assert_eq!(d.samples.len(), 6);
    assert_relative_eq!(d.nominal_dt_s, 0.005, epsilon = 1e-9);
    // An increment covers its whole interval (KF-GINS: up to 0.1 s): a 10 ms increment, not a gap.
    assert!(d.gaps.is_empty(), "{:?}", d.gaps);
    assert_relative_eq!(d.samples[3].dt_s, 0.010, epsilon = 1e-9);
    assert_eq!(d.samples[0].t_end, GpsTime::from_week_sow(2017, 456300.0).unwrap());
    assert_relative_eq!(d.samples[0].dv_mps.z, -0.049);

    let g = write(&dir, "gnss13.txt", "456300 30.44 114.47 20.9 0.1 0.2 -0.3 0.005 0.004 0.008 0.01 0.01 0.02\n");
    let f = kfgins::read_gnss(&g, 2017, HeightDatum::Ellipsoid).unwrap();
    assert_relative_eq!(f[0].vel_ned_mps.unwrap().z, -0.3);
    assert_relative_eq!(f[0].sigma_ned_m.z, 0.008);
    assert_relative_eq!(f[0].position.lat_rad, 30.44f64.to_radians());
    let bad = write(&dir, "gnss9.txt", "456300 30.44 114.47 20.9 0.1 0.2 -0.3 0.005 0.004\n");
    let e = kfgins::read_gnss(&bad, 2017, HeightDatum::Ellipsoid).unwrap_err();
    assert!(e.to_string().contains(&format!("{}:1: 9 fields, expected 7", bad.display())), "{e}");

    let n = write(&dir, "t.nav", "0 456300.0 30.44 114.47 20.9 0.1 0.2 -0.3 1.0 -2.0 185.0\n");
    let r = kfgins::read_nav(&n, 2017).unwrap();
    assert_eq!(r[0].time.week(), 2017);
    assert_relative_eq!(r[0].euler.heading_rad, 185f64.to_radians());
    assert_relative_eq!(r[0].vel_ned_mps.z, -0.3);
}

fn sample_row(k: usize) -> SolutionRow {
    SolutionRow {
        time: GpsTime::from_week_sow(1485, 152200.0 + k as f64 * 0.25).unwrap(),
        position: Geodetic::from_degrees(44.2324913, -76.4664945, 39.94 + k as f64),
        vel_ned_mps: Vector3::new(1.25, -2.5, 0.125),
        euler: Euler::from_degrees(0.5, -1.25, if k.is_multiple_of(2) { 199.7 } else { -10.0 }),
        sigma_pos_ned_m: Vector3::new(0.5, 0.6, 1.1),
        sigma_vel_ned_mps: Vector3::repeat(0.05),
        sigma_euler_rad: Vector3::repeat(0.1f64.to_radians()),
        status: [FilterStatus::Aligning, FilterStatus::NineState, FilterStatus::Full][k % 3],
        gyro_bias_radps: if k == 0 { Vector3::repeat(f64::NAN) } else { Vector3::new(1e-5, -2e-5, 3e-5) },
        accel_bias_mps2: Vector3::new(1e-3, -2e-3, 3e-4),
    }
}

#[test]
fn solution_round_trip() {
    let dir = scratch();
    let rows: Vec<SolutionRow> = (0..5).map(sample_row).collect();
    let p = dir.join("sub").join("solution.csv");
    solution::write_solution(&p, &rows).unwrap();
    let back = solution::read_solution(&p).unwrap();
    assert_eq!(back.len(), rows.len());
    for (a, b) in rows.iter().zip(&back) {
        assert_eq!(a.time, b.time);
        assert_eq!(a.status, b.status);
        // 1e-10 deg of latitude is 11 um: the written precision
        assert_relative_eq!(a.position.lat_rad, b.position.lat_rad, epsilon = 1e-10f64.to_radians());
        assert_relative_eq!(a.position.height_m, b.position.height_m, epsilon = 1e-4);
        assert_relative_eq!(a.vel_ned_mps, b.vel_ned_mps, epsilon = 1e-4);
        assert_relative_eq!(a.euler.roll_rad, b.euler.roll_rad, epsilon = 1e-5f64.to_radians());
        // heading is written in [0, 360)
        let dh = ins_core::attitude::wrap_pi(a.euler.heading_rad - b.euler.heading_rad);
        assert!(dh.abs() < 1e-5f64.to_radians());
        assert_relative_eq!(a.sigma_euler_rad, b.sigma_euler_rad, epsilon = 1e-5f64.to_radians());
        assert_relative_eq!(a.accel_bias_mps2, b.accel_bias_mps2, epsilon = 1e-6);
        if a.gyro_bias_radps.x.is_nan() {
            assert!(b.gyro_bias_radps.iter().all(|v| v.is_nan()));
        } else {
            // 1e-4 deg/h written precision
            assert_relative_eq!(a.gyro_bias_radps, b.gyro_bias_radps, epsilon = 1e-4 * 4.85e-6);
        }
    }
}

#[test]
fn solution_row_from_state() {
    let here = Geodetic::from_degrees(40.0966, -105.1474, 1584.5);
    let t = GpsTime::from_week_sow(2374, 243300.25).unwrap();
    let e = Euler::from_degrees(1.0, -2.0, 185.0);
    let s = ins_core::NavState::from_geodetic(t, &here, &Vector3::new(3.0, -4.0, 0.5), &e);
    let r = SolutionRow::from_state(&s, FilterStatus::NineState);
    assert_eq!(r.time, t);
    assert_relative_eq!(r.position.lat_rad, here.lat_rad, epsilon = 1e-12);
    assert_relative_eq!(r.position.height_m, here.height_m, epsilon = 1e-6);
    assert_relative_eq!(r.vel_ned_mps, Vector3::new(3.0, -4.0, 0.5), epsilon = 1e-9);
    assert_relative_eq!(ins_core::attitude::wrap_pi(r.euler.heading_rad - e.heading_rad), 0.0, epsilon = 1e-12);
    assert!(r.sigma_pos_ned_m.x.is_nan() && r.gyro_bias_radps.z.is_nan());
    // NaNs are written as `nan` and read back as NaN
    let mut text = solution::HEADER.join(",") + "\n";
    solution::format_row(&mut text, &r);
    assert!(text.contains(",9-state,nan,nan,nan,"), "{text}");
    let back = solution::parse_solution(Path::new("mem"), &text).unwrap();
    assert!(back[0].sigma_euler_rad.iter().all(|v| v.is_nan()));
}

#[test]
fn solution_malformed() {
    run_case(&case("solution"));
    let dir = scratch();
    let mut s = solution::HEADER.join(",") + "\n";
    solution::format_row(&mut s, &sample_row(0));
    let p = write(&dir, "bad-status.csv", &s.replace(",aligning,", ",flying,"));
    assert_names(&solution::read_solution(&p).unwrap_err(), &p, 2, "status");
}

#[test]
fn large_files_parse_in_chunks_with_exact_line_numbers() {
    // 40 000 rows (about 2 MB): rows stay in order and errors keep their line (the chunked parallel path of
    // larger files has its own unit test in the crate).
    let dir = scratch();
    let n = 40_000;
    let row = |k: usize| format!("{:.3},0.01,0.02,9.80,1e-5,2e-5,3e-5\r\n", 152143.0 + 0.1 * k as f64);
    let head = "gps_sow_s,fx_mps2,fy_mps2,fz_mps2,wx_rads,wy_rads,wz_rads\r\n";
    let good: String = std::iter::once(head.to_string()).chain((0..n).map(row)).collect();
    let p = write(&dir, "big.csv", &good);
    let d = kingston::read_imu(&p, &kingston_opts()).unwrap();
    assert_eq!(d.samples.len(), n);
    assert!(d.gaps.is_empty());
    assert!(d.samples.windows(2).all(|w| (w[1].t_end - w[0].t_end - 0.1).abs() < 1e-9));
    for bad_row in [1, 9_999, 23_456, n - 1] {
        let text: String = std::iter::once(head.to_string())
            .chain((0..n).map(|k| if k == bad_row { row(k).replace("9.80", "9.8x") } else { row(k) }))
            .collect();
        let p = write(&dir, "big-bad.csv", &text);
        let e = kingston::read_imu(&p, &kingston_opts()).unwrap_err();
        assert_names(&e, &p, bad_row + 2, "fz_mps2");
    }
    // the first error in file order wins, whichever chunk finishes first
    let text: String = std::iter::once(head.to_string())
        .chain((0..n).map(|k| if k == 30_000 || k == 5_000 { row(k).replace("0.02", "x") } else { row(k) }))
        .collect();
    let p = write(&dir, "big-two.csv", &text);
    assert_names(&kingston::read_imu(&p, &kingston_opts()).unwrap_err(), &p, 5_002, "fy_mps2");
}

#[test]
fn wrong_header_is_named() {
    let dir = scratch();
    let p = write(&dir, "imu.csv", "t,fx,fy,fz,wx,wy,wz\n152143.09,0,0,9.8,0,0,0\n");
    let e = kingston::read_imu(&p, &kingston_opts()).unwrap_err();
    assert!(matches!(e, Error::Header { line: 1, .. }), "{e}");
    assert!(e.to_string().contains("gps_sow_s"), "{e}");
}

#[test]
fn rates_become_body_increments_over_tag_intervals() {
    // RFU sensor, Kingston mounting: sensor z up reads +g at rest; in FRD that is -g on z, and a rate about the
    // sensor y (forward) axis is a roll rate (body x).
    let dir = scratch();
    let text = "gps_sow_s,fx_mps2,fy_mps2,fz_mps2,wx_rads,wy_rads,wz_rads\n\
                152143.0,0,0,9.8,0,0.01,0\n152143.1,0,0,9.8,0,0.01,0\n152143.3,0,0,9.8,0,0.01,0\n";
    let p = write(&dir, "imu.csv", text);
    let c_sb = io::sensor_to_body(180f64.to_radians(), 0.0, 90f64.to_radians());
    let d =
        kingston::read_imu(&p, &ImuReadOptions { c_sb, nominal_dt_s: Some(0.1), gps_week: 1485, ..Default::default() })
            .unwrap();
    assert_eq!(d.samples.len(), 3);
    assert_relative_eq!(d.samples[0].dt_s, 0.1, epsilon = 1e-9); // first: the interval after it
    assert_relative_eq!(d.samples[2].dt_s, 0.2, epsilon = 1e-9); // bridged gap: rates held over 0.2 s
    assert_relative_eq!(d.samples[1].dv_mps, Vector3::new(0.0, 0.0, -0.98), epsilon = 1e-12);
    assert_relative_eq!(d.samples[1].dtheta_rad, Vector3::new(0.001, 0.0, 0.0), epsilon = 1e-15);
    assert_eq!(d.gaps.len(), 1);
    assert!(d.gaps[0].bridged);
}

// ---------------------------------------------------------------------------------------------------------
// properties: no input makes a reader panic; the solution CSV round-trips

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        /// Valid files with random bytes overwritten (digits, signs, separators, `nan`, `inf`, line breaks,
        /// non-ASCII): every reader returns Ok or an error, never panics.
        #[test]
        fn damaged_files_never_panic(
            edits in proptest::collection::vec((0usize..2000, prop::sample::select(
                vec!["0", "9", "-", ".", ",", " ", "\n", "e", "nan", "inf", "1e308", "\u{e9}", "", "/", ":"])), 0..6)
        ) {
            let dir = scratch();
            let tag = write_tag(&dir);
            for c in all_cases() {
                let mut text = build(&c, |_, _| {});
                for (at, s) in &edits {
                    let mut i = at % text.len().max(1);
                    while !text.is_char_boundary(i) { i -= 1; }
                    let j = (i + 1).min(text.len());
                    let j = (j..=text.len()).find(|k| text.is_char_boundary(*k)).unwrap_or(text.len());
                    text.replace_range(i..j, s);
                }
                let p = write(&dir, "damaged", &text);
                let _ = (c.read)(&p, &tag);
            }
        }

        /// Arbitrary short text under each format's header: no panic.
        #[test]
        fn arbitrary_text_never_panics(body in "[-0-9.,eEnaif /:%#\n]{0,200}") {
            let dir = scratch();
            let tag = write_tag(&dir);
            for c in all_cases() {
                let text = c.header.map_or(String::new(), |h| format!("{h}\n")) + &body;
                let p = write(&dir, "arbitrary", &text);
                let _ = (c.read)(&p, &tag);
            }
        }

        /// Written solutions read back to the written precision.
        #[test]
        fn solution_round_trips(
            sow_ns in 0i64..604_800_000_000_000,
            lat in -89.9f64..89.9, lon in -180.0f64..180.0, h in -500.0f64..9000.0,
            v in proptest::array::uniform3(-60.0f64..60.0),
            att in proptest::array::uniform3(-179.0f64..179.0),
            sd in proptest::array::uniform3(0.0f64..100.0),
            bias in proptest::array::uniform3(-1e-2f64..1e-2),
        ) {
            let time = GpsTime::from_nanos(2000 * ins_core::NS_PER_WEEK + sow_ns);
            let row = SolutionRow {
                time,
                position: Geodetic::from_degrees(lat, lon, h),
                vel_ned_mps: Vector3::from(v),
                euler: Euler::from_degrees(att[0], att[1] / 2.0, att[2]),
                sigma_pos_ned_m: Vector3::from(sd),
                sigma_vel_ned_mps: Vector3::from(sd) / 10.0,
                sigma_euler_rad: Vector3::from(sd) * 1e-3,
                status: FilterStatus::Full,
                gyro_bias_radps: Vector3::from(bias),
                accel_bias_mps2: Vector3::from(bias) * 10.0,
            };
            let mut text = solution::HEADER.join(",") + "\n";
            solution::format_row(&mut text, &row);
            let back = solution::parse_solution(Path::new("mem"), &text).unwrap();
            let b = &back[0];
            prop_assert_eq!(b.time, row.time);
            // written with 1e-10 deg, 0.1 mm, 0.1 mm/s, 1e-5 deg, 1e-4 deg/h, 1e-6 m/s^2
            prop_assert!((b.position.lat_rad - row.position.lat_rad).abs() <= 0.51e-10f64.to_radians());
            prop_assert!((b.position.lon_rad - row.position.lon_rad).abs() <= 0.51e-10f64.to_radians());
            prop_assert!((b.position.height_m - h).abs() <= 0.51e-4);
            prop_assert!((b.vel_ned_mps - row.vel_ned_mps).amax() <= 0.51e-4);
            let dh = ins_core::attitude::wrap_pi(b.euler.heading_rad - row.euler.heading_rad);
            prop_assert!(dh.abs() <= 0.51e-5f64.to_radians());
            prop_assert!((b.euler.roll_rad - row.euler.roll_rad).abs() <= 0.51e-5f64.to_radians());
            prop_assert!((b.gyro_bias_radps - row.gyro_bias_radps).amax() <= 0.51e-4 * 4.8482e-6);
            prop_assert!((b.accel_bias_mps2 - row.accel_bias_mps2).amax() <= 0.51e-6);
        }
    }
}
