//! The solution CSV's self-calibration columns: written and read back (values within the written rounding),
//! files without them still read, and malformed calibration fields refused with the column named.

use gins_io::solution::{self, CalibrationParam};
use gins_io::{FilterStatus, SolutionRow};
use gins_nav::{CalibrationEstimates, Estimate};
use ins_core::{Euler, Geodetic, GpsTime};
use nalgebra::Vector3;
use proptest::prelude::*;

fn row(k: usize) -> SolutionRow {
    SolutionRow {
        time: GpsTime::from_week_sow(2374, 243300.0 + k as f64 * 0.25).unwrap(),
        position: Geodetic::from_degrees(40.1, -105.15, 1584.0),
        vel_ned_mps: Vector3::new(10.0, -2.0, 0.1),
        euler: Euler::from_degrees(0.5, -1.0, 200.0),
        sigma_pos_ned_m: Vector3::new(0.02, 0.02, 0.03),
        sigma_vel_ned_mps: Vector3::repeat(0.05),
        sigma_euler_rad: Vector3::repeat(0.1f64.to_radians()),
        status: FilterStatus::Full,
        gyro_bias_radps: Vector3::repeat(1e-5),
        accel_bias_mps2: Vector3::repeat(1e-3),
    }
}

fn cal(dt_s: f64, mount_rad: Vector3<f64>, k: f64) -> CalibrationEstimates {
    CalibrationEstimates {
        time_offset_s: Some(Estimate { value: dt_s, sigma: 0.002 }),
        mounting_rpy_rad: Some(Estimate { value: mount_rad, sigma: Vector3::repeat(0.01) }),
        wheel_scale: Some(Estimate { value: k, sigma: 1e-3 }),
        ..Default::default()
    }
}

fn write(rows: &[SolutionRow], cal: &[CalibrationEstimates]) -> String {
    let dir = std::env::temp_dir().join(format!("gins-solcal-{}-{}", std::process::id(), rows.len()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("s{}.csv", cal.len()));
    solution::write_solution_with_calibration(&path, rows, cal).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    text
}

#[test]
fn calibration_columns_round_trip_with_units_in_the_header() {
    let rows: Vec<_> = (0..3).map(row).collect();
    // The first row before the blocks came in: nan there.
    let cals = vec![
        CalibrationEstimates::default(),
        cal(-0.1234567, Vector3::new(0.01, -0.02, 0.03), 0.0123),
        cal(-0.25, Vector3::new(0.0, -0.1, 0.05), -0.02),
    ];
    let text = write(&rows, &cals);
    let header = text.lines().next().unwrap();
    assert!(header.ends_with(
        "time_offset_s,sd_time_offset_s,mounting_roll_deg,mounting_pitch_deg,mounting_yaw_deg,sd_mounting_roll_deg,\
         sd_mounting_pitch_deg,sd_mounting_yaw_deg,wheel_scale_ppm,sd_wheel_scale_ppm"
    ));
    let (back, track) = solution::parse_solution_with_calibration(std::path::Path::new("mem"), &text).unwrap();
    assert_eq!(back.len(), 3);
    assert_eq!(
        track.params,
        vec![CalibrationParam::TimeOffset, CalibrationParam::Mounting, CalibrationParam::WheelScale]
    );
    assert_eq!(track.rows[0], CalibrationEstimates::default());
    for (a, b) in cals.iter().zip(&track.rows).skip(1) {
        // Written to 1 us, 1e-5 deg and 0.1 ppm: half a digit is the round-trip bound.
        let (x, y) = (a.time_offset_s.unwrap(), b.time_offset_s.unwrap());
        assert!((x.value - y.value).abs() <= 0.5e-6 + 1e-12 && (x.sigma - y.sigma).abs() <= 0.5e-6 + 1e-12);
        let (x, y) = (a.mounting_rpy_rad.unwrap(), b.mounting_rpy_rad.unwrap());
        assert!((x.value - y.value).amax() <= 0.5e-5f64.to_radians() + 1e-12);
        let (x, y) = (a.wheel_scale.unwrap(), b.wheel_scale.unwrap());
        assert!((x.value - y.value).abs() <= 0.05e-6 + 1e-12);
        assert!(b.antenna_lever_arm_b_m.is_none() && b.wheel_latency_s.is_none());
    }
    // The plain reader reads the file too, with the same rows.
    let plain = solution::parse_solution(std::path::Path::new("mem"), &text).unwrap();
    assert_eq!(plain, back);
}

#[test]
fn files_without_calibration_columns_still_read() {
    let rows: Vec<_> = (0..2).map(row).collect();
    let mut out = Vec::new();
    let mut w = solution::SolutionWriter::new(&mut out).unwrap();
    for r in &rows {
        w.write(r).unwrap();
    }
    drop(w);
    let text = String::from_utf8(out).unwrap();
    assert_eq!(text.lines().next().unwrap(), solution::HEADER.join(","));
    let (back, track) = solution::parse_solution_with_calibration(std::path::Path::new("old"), &text).unwrap();
    assert_eq!(back.len(), 2);
    assert!(track.params.is_empty());
    assert_eq!(track.rows, vec![CalibrationEstimates::default(); 2]);
}

#[test]
fn malformed_calibration_fields_are_refused_with_the_column_named() {
    let rows = vec![row(0)];
    let text = write(&rows, &[cal(-0.2, Vector3::zeros(), 0.0)]);
    // Half a parameter nan: refused.
    let half = text.replacen(",0.002000,", ",nan,", 1);
    let e = solution::parse_solution(std::path::Path::new("half"), &half).unwrap_err().to_string();
    assert!(e.contains("sd_time_offset_s"), "{e}");
    // A negative sigma: refused.
    let neg = text.replacen(",0.002000,", ",-0.002000,", 1);
    let e = solution::parse_solution(std::path::Path::new("neg"), &neg).unwrap_err().to_string();
    assert!(e.contains("sd_time_offset_s") && e.contains("negative"), "{e}");
    // An unknown extra column: a header error.
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines[0].push_str(",bogus_s");
    lines[1].push_str(",1.0");
    let e = solution::parse_solution(std::path::Path::new("bogus"), &lines.join("\n")).unwrap_err().to_string();
    assert!(e.contains("bogus_s"), "{e}");
}

proptest! {
    /// Any estimates written read back within the written rounding, whichever parameters are present.
    #[test]
    fn any_estimates_round_trip(
        dt in -1.0f64..1.0, lever in prop::array::uniform3(-5.0f64..5.0), sd in 0.0f64..1.0,
        present in prop::array::uniform6(any::<bool>()),
    ) {
        let l = Vector3::from(lever);
        let mut c = CalibrationEstimates::default();
        if present[0] { c.time_offset_s = Some(Estimate { value: dt, sigma: sd }); }
        if present[1] { c.antenna_lever_arm_b_m = Some(Estimate { value: l, sigma: Vector3::repeat(sd) }); }
        if present[2] { c.mounting_rpy_rad = Some(Estimate { value: l * 0.1, sigma: Vector3::repeat(sd) }); }
        if present[3] { c.wheel_scale = Some(Estimate { value: dt * 0.1, sigma: sd * 0.01 }); }
        if present[4] { c.wheel_latency_s = Some(Estimate { value: dt, sigma: sd }); }
        if present[5] { c.wheel_lever_arm_b_m = Some(Estimate { value: -l, sigma: Vector3::repeat(sd) }); }
        let mut out = Vec::new();
        let params = CalibrationParam::present_in(std::slice::from_ref(&c));
        let mut w = solution::SolutionWriter::with_calibration(&mut out, &params).unwrap();
        w.write_with_calibration(&row(0), &c).unwrap();
        drop(w);
        let text = String::from_utf8(out).unwrap();
        let (_, t) = solution::parse_solution_with_calibration(std::path::Path::new("p"), &text).unwrap();
        prop_assert_eq!(&t.params, &params);
        for p in CalibrationParam::ALL {
            match (p.get(&c), p.get(&t.rows[0])) {
                (None, None) => {}
                (Some((v, s)), Some((v2, s2))) => {
                    // Half the last written digit (1 us, 0.1 mm, 1e-5 deg, 0.1 ppm), plus float rounding.
                    let tol = 0.5 * p.resolution() * (1.0 + 1e-6) + 1e-12;
                    for (a, b) in v.iter().chain(&s).zip(v2.iter().chain(&s2)) {
                        prop_assert!((a - b).abs() <= tol, "{:?}: {} vs {}", p, a, b);
                    }
                }
                (a, b) => prop_assert!(false, "{:?}: {:?} vs {:?}", p, a, b),
            }
        }
    }
}
