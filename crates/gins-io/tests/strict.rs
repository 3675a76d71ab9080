//! Strict readers: every format checks its exact field count, numeric syntax, ranges and every sigma, and the
//! error names the file, the line, the field and the value. Each check is run on every format from one table
//! of valid rows, damaging one row.

mod common;

use std::path::{Path, PathBuf};

use common::{assert_names, scratch, write};
use gins_io::{Error, HeightDatum, ImuReadOptions, kfgins, kingston, rtklib, siimu01, solution};

/// One reader and how to make a valid file for it.
struct Format {
    name: &'static str,
    header: Option<&'static str>,
    comma: bool,
    /// A valid data row `k` (times increase with `k`).
    row: fn(usize) -> String,
    /// Read a file (the second path is the drive_0708 time-tag file, used only by the raw reader).
    read: fn(&Path, &Path) -> Result<(), Error>,
    /// Every sigma field: (index, name).
    sigmas: &'static [(usize, &'static str)],
    /// The latitude field, if the format has one.
    lat: Option<(usize, &'static str)>,
    /// Velocity fields (index of the first component, its name), if any.
    vel: Option<(usize, &'static str)>,
}

const ROWS: usize = 8;
const BAD: usize = 3;

fn ok<T>(r: Result<T, Error>) -> Result<(), Error> {
    r.map(|_| ())
}

fn kopts() -> ImuReadOptions {
    ImuReadOptions { gps_week: 1485, ..Default::default() }
}

fn obs_row(k: usize) -> String {
    format!(
        "{}.000000,1485.000000,22.000000,23441273.203,0.05,23441269.43,0.113,-123184717.07,0.01,-95988068.42,0.012,\
         -3605.512,-2809.492,44.0,37.0,1319.25,1318.781,21.224432,164.672028,11578481.680645,-23353813.351056,\
         -4778178.026911,110.23261,701.067174,-2978.2,0.0001,nan,2.5,nan",
        152143 + k
    )
}

fn pos15(k: usize) -> String {
    format!(
        "2025/07/08 19:34:{:06.3} 40.0966268 -105.1474483 1601.474 1 21 0.0099 0.0099 0.0100 0.0000 0.0000 0.0000 0.0 0.0",
        18.499 + k as f64 * 0.25
    )
}

fn pos24(k: usize) -> String {
    format!("{} 0.0100 -0.0020 0.0090 0.0587 0.0587 0.0587 0.0000 0.0000 0.0000", pos15(k))
}

fn formats() -> Vec<Format> {
    vec![
        Format {
            name: "kingston imu",
            header: Some("gps_sow_s,fx_mps2,fy_mps2,fz_mps2,wx_rads,wy_rads,wz_rads"),
            comma: true,
            row: |k| format!("{:.3},0.1,0.2,9.8,0.001,0.002,0.003", 152143.09 + 0.1 * k as f64),
            read: |p, _| ok(kingston::read_imu(p, &kopts())),
            sigmas: &[],
            lat: None,
            vel: None,
        },
        Format {
            name: "kingston bestgpspos",
            header: Some("gps_sow_s,lat_deg,lon_deg,height_m,lat_std_m,lon_std_m,height_std_m"),
            comma: true,
            row: |k| format!("{},44.23249141201,-76.46649456837,73.6865,1.5068,1.4928,3.5062", 152142 + k),
            read: |p, _| ok(kingston::read_bestgpspos(p, 1485, HeightDatum::Msl { undulation_m: -34.1 })),
            sigmas: &[(4, "lat_std_m"), (5, "lon_std_m"), (6, "height_std_m")],
            lat: Some((1, "lat_deg")),
            vel: None,
        },
        Format {
            name: "kingston bestgpsvel",
            header: Some("gps_sow_s,hor_speed_mps,track_deg,vn_mps,ve_mps,vu_mps"),
            comma: true,
            row: |k| format!("{},0.019300,173.809813,-0.019187,0.002081,-0.027600", 152142 + k),
            read: |p, _| ok(kingston::read_bestgpsvel(p, 1485)),
            sigmas: &[],
            lat: None,
            vel: Some((3, "vn_mps")),
        },
        Format {
            name: "kingston inspva",
            header: Some("gps_sow_s,lat_deg,lon_deg,height_m,vn_mps,ve_mps,vu_mps,roll_deg,pitch_deg,azimuth_deg"),
            comma: true,
            row: |k| {
                format!(
                    "{},44.23249073998,-76.46649200588,39.9407,-0.0017,0.0025,0.0000,-0.2260,-0.3205,199.7182",
                    152143 + k
                )
            },
            read: |p, _| ok(kingston::read_inspva(p, 1485)),
            sigmas: &[],
            lat: Some((1, "lat_deg")),
            vel: Some((4, "vn_mps")),
        },
        Format {
            name: "kingston obd",
            header: Some("gps_sow_s,speed_mps"),
            comma: true,
            row: |k| format!("{},5.25", 152142 + k),
            read: |p, _| ok(kingston::read_obd_speed(p, 1485)),
            sigmas: &[],
            lat: None,
            vel: None,
        },
        Format {
            name: "kingston raw obs",
            header: Some(
                "gps_sow_s,gps_week,sv_no,rho_C1,rho_C1_std,rho_P2,rho_P2_std,phase_L1,phase_L1_std,phase_L2,\
                 phase_L2_std,dopp_L1,dopp_L2,c_2_n_L1,c_2_n_L2,lockTime_L1,lockTime_L2,el_sat,az_sat,sat_x,sat_y,\
                 sat_z,sat_vx,sat_vy,sat_vz,dt_sv,sat_clk_corr_m,iono_corr_m,tropo_corr_m",
            ),
            comma: true,
            row: obs_row,
            read: |p, _| ok(kingston::read_raw_obs(p)),
            sigmas: &[(4, "rho_C1_std"), (6, "rho_P2_std"), (8, "phase_L1_std"), (10, "phase_L2_std")],
            lat: None,
            vel: None,
        },
        Format {
            name: "drive0708 gpst imu",
            header: Some(
                "gpst_posix_s,gps_week,gps_tow_s,acc_x_g,acc_y_g,acc_z_g,gyro_x_dps,gyro_y_dps,gyro_z_dps,\
                 imu_ms_since_powerup",
            ),
            comma: true,
            row: |k| {
                format!(
                    "{:.4},2374,{:.4},0.116,0.031,0.985,-0.359,0.946,0.168,{}",
                    1752003261.854 + 0.01 * k as f64,
                    243261.854 + 0.01 * k as f64,
                    261916 + 10 * k
                )
            },
            read: |p, _| ok(rtklib::read_drive0708_imu_gpst(p, &ImuReadOptions::default())),
            sigmas: &[],
            lat: None,
            vel: None,
        },
        Format {
            name: "drive0708 raw imu",
            header: Some("0.119,0.027,1.013,-0.671,3.082,0.198,261"),
            comma: true,
            row: |k| format!("0.116,0.031,0.985,-0.359,0.946,0.168,{}", 261916 + 10 * k),
            read: |p, tag| ok(rtklib::read_drive0708_imu_raw(p, tag, &ImuReadOptions::default())),
            sigmas: &[],
            lat: None,
            vel: None,
        },
        Format {
            name: "rtklib pos (15)",
            header: Some(
                "%  GPST latitude(deg) longitude(deg) height(m) Q ns sdn(m) sde(m) sdu(m) sdne(m) sdeu(m) sdun(m) age(s) ratio",
            ),
            comma: false,
            row: pos15,
            read: |p, _| ok(rtklib::read_pos(p, HeightDatum::Msl { undulation_m: -17.0 })),
            sigmas: &[(7, "sdn"), (8, "sde"), (9, "sdu")],
            lat: Some((2, "latitude")),
            vel: None,
        },
        Format {
            name: "rtklib pos (24)",
            header: None,
            comma: false,
            row: pos24,
            read: |p, _| ok(rtklib::read_pos(p, HeightDatum::Msl { undulation_m: -17.0 })),
            sigmas: &[(7, "sdn"), (8, "sde"), (9, "sdu"), (18, "sdvn"), (19, "sdve"), (20, "sdvu")],
            lat: Some((2, "latitude")),
            vel: Some((15, "vn")),
        },
        Format {
            name: "kfgins imu",
            header: None,
            comma: false,
            row: |k| format!("{:.3} 1e-5 -2e-5 3e-5 0.001 -0.002 -0.049", 456300.0 + 0.005 * k as f64),
            read: |p, _| ok(kfgins::read_imu(p, &ImuReadOptions { gps_week: 2017, ..Default::default() })),
            sigmas: &[],
            lat: None,
            vel: None,
        },
        Format {
            name: "kfgins gnss (7)",
            header: None,
            comma: false,
            row: |k| format!("{}.0 30.4447 114.4718 20.9 0.005 0.004 0.008", 456300 + k),
            read: |p, _| ok(kfgins::read_gnss(p, 2017, HeightDatum::Ellipsoid)),
            sigmas: &[(4, "std_n"), (5, "std_e"), (6, "std_d")],
            lat: Some((1, "lat")),
            vel: None,
        },
        Format {
            name: "kfgins gnss (13)",
            header: None,
            comma: false,
            row: |k| format!("{}.0 30.4447 114.4718 20.9 1.5 -0.5 0.02 0.005 0.004 0.008 0.03 0.03 0.05", 456300 + k),
            read: |p, _| ok(kfgins::read_gnss(p, 2017, HeightDatum::Ellipsoid)),
            sigmas: &[(7, "std_n"), (8, "std_e"), (9, "std_d"), (10, "std_vn"), (11, "std_ve"), (12, "std_vd")],
            lat: Some((1, "lat")),
            vel: Some((4, "vn")),
        },
        Format {
            name: "kfgins nav",
            header: None,
            comma: false,
            row: |k| format!("2017 {}.0 30.4447 114.4718 20.9 1.5 -0.5 0.02 0.1 -0.2 178.5", 456300 + k),
            read: |p, _| ok(kfgins::read_nav(p, 2017)),
            sigmas: &[],
            lat: Some((2, "lat")),
            vel: Some((5, "vn")),
        },
        Format {
            name: "solution",
            header: Some(
                "gps_week,gps_sow_s,lat_deg,lon_deg,h_m,vn_mps,ve_mps,vd_mps,roll_deg,pitch_deg,heading_deg,sd_n_m,\
                 sd_e_m,sd_d_m,sd_vn_mps,sd_ve_mps,sd_vd_mps,sd_roll_deg,sd_pitch_deg,sd_heading_deg,status,\
                 gyro_bias_x_deg_per_h,gyro_bias_y_deg_per_h,gyro_bias_z_deg_per_h,accel_bias_x_mps2,\
                 accel_bias_y_mps2,accel_bias_z_mps2",
            ),
            comma: true,
            row: |k| {
                format!(
                    "1485,{}.000000000,44.2324907400,-76.4664920059,39.9407,1.0,-2.0,0.1,0.5,-1.0,200.0,0.5,0.5,1.0,\
                     0.05,0.05,0.05,0.1,0.1,0.2,full,3.6,nan,nan,0.001,0.001,0.001",
                    152200 + k
                )
            },
            read: |p, _| ok(solution::read_solution(p)),
            sigmas: &[(11, "sd_n_m"), (14, "sd_vn_mps"), (19, "sd_heading_deg")],
            lat: Some((2, "lat_deg")),
            vel: None, // the solution reader reads any finite velocity its writer wrote
        },
        Format {
            name: "siimu01 marks",
            header: Some("# byte_offset gps_week sow_s"),
            comma: false,
            row: |k| format!("{} 2374 {:.6}", 40 * k, 243300.0 + 0.01 * k as f64),
            read: |p, _| ok(siimu01::read_marks(p)),
            sigmas: &[],
            lat: None,
            vel: None,
        },
    ]
}

fn split(f: &Format, row: &str) -> Vec<String> {
    if f.comma {
        row.split(',').map(String::from).collect()
    } else {
        row.split_whitespace().map(String::from).collect()
    }
}

/// The file text with row `BAD` edited (rtklib's 24-field rows start with a 2-field time: indices count that).
fn build(f: &Format, edit: impl Fn(&mut Vec<String>)) -> String {
    let mut out = String::new();
    if let Some(h) = f.header {
        out.push_str(h);
        out.push('\n');
    }
    for k in 0..ROWS {
        let mut fields = split(f, &(f.row)(k));
        if k == BAD {
            edit(&mut fields);
        }
        out.push_str(&fields.join(if f.comma { "," } else { " " }));
        out.push('\n');
    }
    out
}

fn line_of(f: &Format) -> usize {
    BAD + 1 + usize::from(f.header.is_some())
}

/// A time-tag file for the raw drive_0708 reader matching the rows' counter (scale 1).
fn write_tag(dir: &Path) -> PathBuf {
    let mut b = Vec::new();
    let mut head = b"TIMETAG RTKLIB demo5".to_vec();
    head.resize(60, 0);
    b.extend_from_slice(&head);
    b.extend_from_slice(&1234u32.to_le_bytes());
    b.extend_from_slice(&1_752_003_261u32.to_le_bytes());
    b.extend_from_slice(&0.854f64.to_le_bytes());
    // rows 0..ROWS-2 are kept (the header line and the last line are dropped): span (ROWS - 2) * 10 ms
    for (ms, off) in [(0u32, 0u32), (((ROWS - 2) * 10) as u32, 100)] {
        b.extend_from_slice(&ms.to_le_bytes());
        b.extend_from_slice(&off.to_le_bytes());
    }
    let p = dir.join("imu.csv.tag");
    std::fs::write(&p, b).unwrap();
    p
}

#[test]
fn valid_files_read() {
    for f in formats() {
        let dir = scratch("strict-valid");
        let tag = write_tag(&dir);
        let p = write(&dir, "good", &build(&f, |_| {}));
        (f.read)(&p, &tag).unwrap_or_else(|e| panic!("{}: valid file rejected: {e}", f.name));
    }
}

#[test]
fn an_extra_field_is_refused_with_file_line_and_count() {
    for f in formats() {
        let dir = scratch("strict-extra");
        let tag = write_tag(&dir);
        // Comma formats: a decimal comma in a numeric field ("0.2" -> "0,2"); white-space formats: a stray
        // trailing number.
        let text = build(&f, |fields| {
            if f.comma {
                let i = fields.len() - 2;
                let v = fields[i].clone();
                fields[i] = if v.contains('.') { v.replacen('.', ",", 1) } else { format!("{v},5") };
            } else {
                fields.push("0".into());
                if f.name == "kfgins imu" {
                    fields.push("0".into()); // 8 fields is the documented odometer form
                }
            }
        });
        let p = write(&dir, "extra", &text);
        let e = (f.read)(&p, &tag).err().unwrap_or_else(|| panic!("{}: a line with an extra field was read", f.name));
        assert!(matches!(e, Error::FieldCount { .. }), "{}: {e}", f.name);
        assert_names(&e, &p, line_of(&f), None, Some("fields, expected"));
    }
}

#[test]
fn the_kingston_decimal_comma_is_named() {
    // The fault-injection case: "1,5" in one specific-force field shifted every column after it.
    let dir = scratch("strict-comma");
    let f = &formats()[0];
    let text = build(f, |fields| fields[1] = "1,5".into());
    let p = write(&dir, "imu_10hz.csv", &text);
    let e = kingston::read_imu(&p, &kopts()).unwrap_err();
    assert_names(&e, &p, line_of(f), None, Some("8 fields, expected 7"));
    assert!(e.to_string().contains(",1,5,0.2,"), "the message shows the line: {e}");
}

#[test]
fn every_sigma_must_be_positive_and_finite() {
    for f in formats() {
        for &(i, name) in f.sigmas {
            for bad in ["-0.0099", "0", "0.0", "inf", "nan", "1e9"] {
                if bad == "nan" && f.name == "solution" {
                    continue; // the solution writes `nan` for a sigma the filter does not carry
                }
                if (bad == "0" || bad == "0.0") && f.name == "solution" {
                    continue; // rounded to the written digits, a tiny sigma reads back as 0 (documented)
                }
                if bad == "1e9" && f.name == "solution" {
                    continue;
                }
                let dir = scratch("strict-sigma");
                let tag = write_tag(&dir);
                let p = write(&dir, "sigma", &build(&f, |fields| fields[i] = bad.into()));
                let e =
                    (f.read)(&p, &tag).err().unwrap_or_else(|| panic!("{}: sigma `{name}` = {bad} accepted", f.name));
                assert_names(&e, &p, line_of(&f), Some(name), Some(bad));
            }
        }
    }
}

#[test]
fn latitudes_and_speeds_out_of_range_are_refused() {
    for f in formats() {
        let dir = scratch("strict-range");
        let tag = write_tag(&dir);
        if let Some((i, name)) = f.lat {
            for bad in ["90.5", "-91", "1e3"] {
                let p = write(&dir, "lat", &build(&f, |fields| fields[i] = bad.into()));
                let e = (f.read)(&p, &tag).err().unwrap_or_else(|| panic!("{}: latitude {bad} accepted", f.name));
                assert_names(&e, &p, line_of(&f), Some(name), Some(bad));
            }
        }
        if let Some((i, name)) = f.vel {
            // 600 m/s is beyond the COCOM limit (514.4 m/s).
            let p = write(&dir, "vel", &build(&f, |fields| fields[i] = "600.0".into()));
            let e = (f.read)(&p, &tag).err().unwrap_or_else(|| panic!("{}: 600 m/s accepted", f.name));
            assert_names(&e, &p, line_of(&f), Some(name), Some("600.0"));
        }
    }
}

#[test]
fn format_specific_ranges() {
    let dir = scratch("strict-specific");
    let tag = write_tag(&dir);
    let fs = formats();
    let by = |n: &str| fs.iter().find(|f| f.name == n).unwrap();
    let cases: [(&str, usize, &str, &str); 14] = [
        ("kingston obd", 1, "speed_mps", "-0.5"),
        ("kingston obd", 1, "speed_mps", "600"),
        ("kingston imu", 6, "wz_rads", "250"),
        ("kingston imu", 3, "fz_mps2", "-3000"),
        ("kingston inspva", 8, "pitch_deg", "95"),
        ("kingston inspva", 9, "azimuth_deg", "400"),
        ("kingston bestgpsvel", 2, "track_deg", "721"),
        ("kingston raw obs", 2, "sv_no", "33.000000"),
        ("kingston raw obs", 3, "rho_C1", "-5.0"),
        ("kingston raw obs", 13, "c_2_n_L1", "-3"),
        ("drive0708 gpst imu", 0, "gpst_posix_s", "1752003262.8540"),
        ("rtklib pos (15)", 5, "Q", "0"),
        ("rtklib pos (15)", 10, "sdne", "0.5"),
        ("kfgins nav", 9, "pitch", "-91"),
    ];
    for (name, i, field, bad) in cases {
        let f = by(name);
        let p = write(&dir, "case", &build(f, |fields| fields[i] = bad.into()));
        let e = (f.read)(&p, &tag).err().unwrap_or_else(|| panic!("{name}: `{field}` = {bad} accepted"));
        assert_names(&e, &p, line_of(f), Some(field), Some(bad));
    }
}

#[test]
fn optional_columns_allow_exactly_the_documented_counts() {
    let dir = scratch("strict-optional");
    // KF-GINS IMU: 7 or 8 (odometer); 9 is refused.
    let imu = "456300.000 0 0 1e-5 0 0 0.049 3.2\n456300.005 0 0 1e-5 0 0 0.049 3.2\n";
    let p = write(&dir, "imu8.txt", imu);
    kfgins::read_imu(&p, &ImuReadOptions { gps_week: 2017, ..Default::default() }).unwrap();
    let p = write(&dir, "imu9.txt", &imu.replace(" 3.2\n", " 3.2 1\n"));
    let e = kfgins::read_imu(&p, &ImuReadOptions { gps_week: 2017, ..Default::default() }).unwrap_err();
    assert_names(&e, &p, 1, None, Some("9 fields, expected 7"));
    // KF-GINS GNSS: 7 or 13; 10 is refused.
    let p = write(&dir, "gnss10.txt", "456300.0 30.4447 114.4718 20.9 1.5 -0.5 0.02 0.005 0.004 0.008\n");
    let e = kfgins::read_gnss(&p, 2017, HeightDatum::Ellipsoid).unwrap_err();
    assert_names(&e, &p, 1, None, Some("10 fields, expected 7"));
    // RTKLIB: 15 or 24; 21 (velocity without its covariances) is refused.
    let row21: Vec<String> = pos24(0).split_whitespace().take(21).map(String::from).collect();
    let p = write(&dir, "p21.pos", &format!("{}\n", row21.join(" ")));
    let e = rtklib::read_pos(&p, HeightDatum::Ellipsoid).unwrap_err();
    assert_names(&e, &p, 1, None, Some("21 fields, expected 15"));
    // A header with an extra column is not the format's header.
    let p = write(&dir, "obd.csv", "gps_sow_s,speed_mps,extra\n152142,1.0,2\n");
    assert!(matches!(kingston::read_obd_speed(&p, 1485).unwrap_err(), Error::Header { .. }));
}

#[test]
fn seconds_of_week_must_be_below_a_week() {
    let dir = scratch("strict-sow");
    let p = write(&dir, "obd.csv", "gps_sow_s,speed_mps\n604799,1.0\n604800,1.0\n");
    let e = kingston::read_obd_speed(&p, 1485).unwrap_err();
    assert_names(&e, &p, 3, Some("gps_sow_s"), Some("604800"));
}
