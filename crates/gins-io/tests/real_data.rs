//! The strict readers on the real recordings (`GINS_DATA`: the folder holding `navinst-kingston2008/` and
//! `rtklibexplorer-gnss-imu/`): the same row counts, spans and values as the recordings' descriptions give,
//! the inputs' time spans overlap, and one decimal comma injected into the real Kingston IMU file is caught
//! at its line. Without `GINS_DATA` each test prints `skipped: GINS_DATA not set` and returns.

mod common;

use approx::assert_relative_eq;
use common::data_dir;
use gins_io::{self as io, HeightDatum, ImuReadOptions, TimeSpan, check_overlap, kingston, rtklib};
use ins_core::GpsTime;
use nalgebra::Vector3;

fn mean3(v: impl Iterator<Item = Vector3<f64>>) -> Vector3<f64> {
    let mut n = 0.0;
    let mut s = Vector3::zeros();
    for x in v {
        s += x;
        n += 1.0;
    }
    s / n
}

#[test]
fn kingston_files() {
    let Some(data) = data_dir() else { return };
    let d = data.join("navinst-kingston2008/csv");
    let c_sb = io::sensor_to_body(180f64.to_radians(), 0.0, 90f64.to_radians());
    let t = std::time::Instant::now();
    let imu =
        kingston::read_imu(&d.join("imu_10hz.csv"), &ImuReadOptions { c_sb, gps_week: 1485, ..Default::default() })
            .unwrap();
    eprintln!("kingston imu_10hz.csv: {} samples read in {:?}", imu.samples.len(), t.elapsed());
    // SOURCE.md: 35 305 rows, SOW 152143.09-155673.49, dt 0.1 s, no gaps
    assert_eq!(imu.samples.len(), 35_305);
    assert_relative_eq!(imu.samples[0].t_end.sow_s(), 152143.09, epsilon = 1e-6);
    assert_relative_eq!(imu.samples.last().unwrap().t_end.sow_s(), 155673.49, epsilon = 1e-6);
    assert_relative_eq!(imu.nominal_dt_s, 0.1, epsilon = 1e-6);
    assert!(imu.gaps.is_empty(), "{:?}", &imu.gaps[..imu.gaps.len().min(3)]);
    // at rest for the first ~530 s: specific force ~ +g up, i.e. -9.8 on body z (FRD); |f| within 0.05 of
    // normal gravity at 44 N (9.806) — the HG1700 biases are ~1e-2 m/s^2
    let rest = &imu.samples[..5000];
    let f = mean3(rest.iter().map(|s| s.dv_mps / s.dt_s));
    assert!((f.norm() - 9.806).abs() < 0.05, "{f}");
    assert!(f.z < -9.7, "{f}");
    // and the gyros see Earth rate (7.3e-5 rad/s) plus bias: well under 1e-3 rad/s
    let w = mean3(rest.iter().map(|s| s.dtheta_rad / s.dt_s));
    assert!(w.norm() < 1e-3, "{w}");

    let pos = kingston::read_bestgpspos(&d.join("bestgpspos_1hz.csv"), 1485, HeightDatum::Msl { undulation_m: -34.1 })
        .unwrap();
    assert_eq!(pos.len(), 3532);
    assert_relative_eq!(pos[0].time.sow_s(), 152142.0);
    assert_relative_eq!(pos.last().unwrap().time.sow_s(), 155673.0);
    let pva = kingston::read_inspva(&d.join("inspva_ref_1hz.csv"), 1485).unwrap();
    assert_eq!(pva.len(), 3530);
    assert_relative_eq!(pva[0].time.sow_s(), 152143.0);
    assert_relative_eq!(pva.last().unwrap().time.sow_s(), 155672.0);
    // with the undulation, the GPS-only heights match INSPVA's ellipsoidal heights at rest to metres
    let dh = pos[1].position.height_m - pva[0].position.height_m;
    assert_eq!(pos[1].time, pva[0].time);
    assert!(dh.abs() < 3.0, "dh = {dh}");
    // INSPVA azimuth at the start (199.7 deg)
    assert_relative_eq!(pva[0].euler.heading_rad.to_degrees(), 199.7182, epsilon = 1e-9);

    let vel = kingston::read_bestgpsvel(&d.join("bestgpsvel_1hz.csv"), 1485).unwrap();
    assert_eq!(vel.len(), 3533);
    let obd = kingston::read_obd_speed(&d.join("obd_speed_1hz.csv"), 1485).unwrap();
    assert_eq!(obd.len(), 3532);
    assert!(obd.iter().map(|o| o.speed_mps).fold(0.0, f64::max) > 5.0);

    let t = std::time::Instant::now();
    let obs = kingston::read_raw_obs(&d.join("gps_raw_obs_1hz.csv")).unwrap();
    eprintln!("kingston gps_raw_obs_1hz.csv: {} epochs read in {:?}", obs.len(), t.elapsed());
    // SOURCE.md: 25 965 rows, 3523 epochs with satellites
    assert_eq!(obs.len(), 3523);
    assert_eq!(obs.iter().map(|e| e.sats.len()).sum::<usize>(), 25_965);
    // NovAtel ADR sign: d(ADR * lambda) ~ -d(pseudorange) over 1 s (SOURCE.md: to 2 cm at p90)
    let lambda_l1_m = 299_792_458.0 / 1575.42e6;
    let mut diffs = Vec::new();
    for w in obs.windows(2) {
        for a in &w[0].sats {
            if let Some(b) = w[1].sats.iter().find(|b| b.sv == a.sv) {
                let dphi = (b.adr_l1_cycles - a.adr_l1_cycles) * lambda_l1_m;
                let dpr = b.pseudorange_c1_m - a.pseudorange_c1_m;
                diffs.push((dphi + dpr).abs());
            }
        }
    }
    diffs.sort_by(f64::total_cmp);
    assert!(diffs[diffs.len() / 2] < 1.0, "median |d(ADR lambda) + d(PR)| = {}", diffs[diffs.len() / 2]);
}

#[test]
fn drive0708_files() {
    let Some(data) = data_dir() else { return };
    let d = data.join("rtklibexplorer-gnss-imu/drive_0708");
    let c_sb = io::sensor_to_body(180f64.to_radians(), (-6.79f64).to_radians(), 185.35f64.to_radians());
    let opts = ImuReadOptions { c_sb, ..Default::default() };
    let t = std::time::Instant::now();
    let a = rtklib::read_drive0708_imu_gpst(&d.join("imu_1934_raw_gpst.csv"), &opts).unwrap();
    eprintln!("drive_0708 imu_1934_raw_gpst.csv: {} samples read in {:?}", a.samples.len(), t.elapsed());
    // SOURCE.md: 54 858 samples, TOW 243261.854-243810.585, ~100 Hz, no gap over 15 ms
    assert_eq!(a.samples.len(), 54_858);
    assert_relative_eq!(a.samples[0].t_end.sow_s(), 243261.854, epsilon = 1e-6);
    assert_relative_eq!(a.samples.last().unwrap().t_end.sow_s(), 243810.585, epsilon = 1e-6);
    assert_relative_eq!(a.nominal_dt_s, 0.01, epsilon = 0.0015);
    assert!(a.gaps.iter().all(|g| g.length_s < 0.0155), "{:?}", a.gaps.first());
    // first 15 s at rest, author's mounting: f = [-0.003, 0.193, -9.931] m/s^2 in FRD (SOURCE.md)
    let rest: Vec<_> = a.samples.iter().take_while(|s| s.t_end - a.samples[0].t_end < 15.0).collect();
    let f = mean3(rest.iter().map(|s| s.dv_mps / s.dt_s));
    assert_relative_eq!(f, Vector3::new(-0.003, 0.193, -9.931), epsilon = 0.01);

    let t = std::time::Instant::now();
    let b = rtklib::read_drive0708_imu_raw(&d.join("imu_1934.csv"), &d.join("imu_1934.csv.tag"), &opts).unwrap();
    eprintln!("drive_0708 imu_1934.csv + tag: {} samples read in {:?}", b.samples.len(), t.elapsed());
    assert_eq!(b.samples.len(), a.samples.len());
    // the mapping of the ms counter onto GPST matches the derived file (written to 0.1 ms)
    let worst = a.samples.iter().zip(&b.samples).map(|(x, y)| (x.t_end - y.t_end).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-4, "worst time difference {worst} s");
    // same values; the intervals differ by the 0.1 ms rounding of the derived file's time tags (1 % of 10 ms)
    assert_relative_eq!(a.samples[1000].dv_mps, b.samples[1000].dv_mps, max_relative = 0.011);

    let tag = rtklib::read_time_tag(&d.join("imu_1934.csv.tag")).unwrap();
    assert_eq!(tag.start, GpsTime::from_week_sow(2374, 243261.854).unwrap());

    let pos = rtklib::read_pos(&d.join("gnss_1934_sf.pos"), HeightDatum::Msl { undulation_m: -17.0 }).unwrap();
    // SOURCE.md: 2197 epochs, TOW 243258.499-243807.499, Q1 2189, Q2 8
    assert_eq!(pos.len(), 2197);
    assert_relative_eq!(pos[0].time.sow_s(), 243258.499, epsilon = 1e-9);
    assert_relative_eq!(pos.last().unwrap().time.sow_s(), 243807.499, epsilon = 1e-9);
    assert_eq!(pos.iter().filter(|p| p.quality == Some(1)).count(), 2189);
    assert_eq!(pos.iter().filter(|p| p.quality == Some(2)).count(), 8);
    assert_relative_eq!(pos[0].position.height_m, 1601.474 - 17.0, epsilon = 1e-6);
    assert_relative_eq!(pos[0].vel_ned_mps.unwrap().z, -0.009);
    let speed = pos.iter().map(|p| p.vel_ned_mps.unwrap().norm()).fold(0.0, f64::max);
    assert!(speed > 10.0 && speed < 20.0, "max speed {speed}");
}

#[test]
fn kingston_spans_overlap_and_a_wrong_week_is_refused() {
    let Some(data) = data_dir() else { return };
    let d = data.join("navinst-kingston2008/csv");
    let imu =
        kingston::read_imu(&d.join("imu_10hz.csv"), &ImuReadOptions { gps_week: 1485, ..Default::default() }).unwrap();
    let pos = kingston::read_bestgpspos(&d.join("bestgpspos_1hz.csv"), 1485, HeightDatum::Ellipsoid).unwrap();
    let pva = kingston::read_inspva(&d.join("inspva_ref_1hz.csv"), 1485).unwrap();
    let spans = [
        ("imu", imu.span().unwrap()),
        ("gnss", TimeSpan::of(pos.iter().map(|p| p.time)).unwrap()),
        ("reference", TimeSpan::of(pva.iter().map(|p| p.time)).unwrap()),
    ];
    // SOURCE.md: they overlap fully, for about 3529 s (INSPVA 152143-155672).
    let common = check_overlap(&spans).unwrap();
    assert_relative_eq!(common.length_s(), 3529.0, epsilon = 0.5);
    // The GNSS read with the wrong week: refused, naming both spans.
    let wrong = kingston::read_bestgpspos(&d.join("bestgpspos_1hz.csv"), 1486, HeightDatum::Ellipsoid).unwrap();
    let e = check_overlap(&[spans[0], ("gnss", TimeSpan::of(wrong.iter().map(|p| p.time)).unwrap())]).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("GPS week 1485 152142.990") && msg.contains("GPS week 1486 152142.000"), "{msg}");
}

#[test]
fn a_decimal_comma_in_the_real_kingston_imu_is_caught_at_its_line() {
    let Some(data) = data_dir() else { return };
    let text = std::fs::read_to_string(data.join("navinst-kingston2008/csv/imu_10hz.csv")).unwrap();
    // Line 20 000 (1-based): its specific force x written with a decimal comma.
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let f: Vec<&str> = lines[19_999].split(',').collect();
    let mut g: Vec<String> = f.iter().map(|s| s.to_string()).collect();
    g[1] = g[1].replacen('.', ",", 1);
    lines[19_999] = g.join(",");
    let dir = common::scratch("real-comma");
    let p = dir.join("imu_10hz.csv");
    std::fs::write(&p, lines.join("\n")).unwrap();
    let e = kingston::read_imu(&p, &ImuReadOptions { gps_week: 1485, ..Default::default() }).unwrap_err();
    assert!(e.to_string().contains(&format!("{}:20000: 8 fields, expected 7", p.display())), "{e}");
}
