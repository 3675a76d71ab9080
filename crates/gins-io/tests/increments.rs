//! KF-GINS increments keep their own interval: the nominal interval is the file's median, a longer interval
//! is a longer increment (not a missing sample), so the samples tile the time line and the sum of the
//! increments read equals the sum in the file: nothing is stretched, bridged or counted twice. And the
//! 13-field GNSS form fills the velocity and its sigmas.

mod common;

use approx::assert_relative_eq;
use common::{scratch, write};
use gins_io::{HeightDatum, ImuData, ImuReadOptions, kfgins};
use nalgebra::Vector3;
use proptest::prelude::*;

fn opts() -> ImuReadOptions {
    ImuReadOptions { gps_week: 2017, ..Default::default() }
}

/// Write increments `(interval_s, dv_x)` as a KF-GINS file (times with 0.1 us digits), and return the file's
/// own sum of `dv_x`.
fn file(intervals: &[(f64, f64)]) -> (std::path::PathBuf, f64) {
    let dir = scratch("increments");
    let mut t = 456300.0;
    let mut text = String::new();
    let mut sum = 0.0;
    for &(dt, dv) in intervals {
        t += dt;
        text.push_str(&format!("{t:.7} 1e-6 0 0 {dv:.9} 0 -0.049\n"));
        sum += format!("{dv:.9}").parse::<f64>().unwrap();
    }
    (write(&dir, "imu.txt", &text), sum)
}

/// Each sample starts where the previous one ended (to the 0.1 us digits of the file).
fn assert_tiles(d: &ImuData) {
    for (k, w) in d.samples.windows(2).enumerate() {
        let start = w[1].t_start();
        assert!(
            (start - w[0].t_end).abs() < 1e-7,
            "sample {} starts {:.7} s after the previous end",
            k + 1,
            start - w[0].t_end
        );
    }
}

#[test]
fn a_long_interval_in_a_6ms_stream_is_one_longer_increment() {
    // The fault-injection case: 6 ms samples, one 9.5 ms interval. Before, it was a "gap", its sample got
    // 6 ms, and the navigator's bridge held that sample's rate over the 3.5 ms left: 1.58 times its dv.
    let mut iv = vec![(0.006, 0.01); 50];
    iv[25] = (0.0095, 0.0158);
    let (p, sum) = file(&iv);
    let d = kfgins::read_imu(&p, &opts()).unwrap();
    assert_relative_eq!(d.nominal_dt_s, 0.006, epsilon = 1e-9);
    assert!(d.gaps.is_empty(), "{:?}", d.gaps);
    assert_relative_eq!(d.samples[25].dt_s, 0.0095, epsilon = 1e-9);
    assert_tiles(&d);
    let read: f64 = d.samples.iter().map(|s| s.dv_mps.x).sum();
    assert_relative_eq!(read, sum, epsilon = 1e-12);
}

#[test]
fn a_decimated_stream_keeps_every_increment_once() {
    // 5 ms samples, decimated by summing pairs over the second half (10 ms increments): the median is 5 ms
    // and the 10 ms increments cover 10 ms each.
    let mut iv: Vec<(f64, f64)> = vec![(0.005, 0.004); 600];
    iv.extend(vec![(0.010, 0.008); 400]);
    let (p, sum) = file(&iv);
    let d = kfgins::read_imu(&p, &opts()).unwrap();
    assert_relative_eq!(d.nominal_dt_s, 0.005, epsilon = 1e-9);
    assert!(d.gaps.is_empty());
    assert_tiles(&d);
    let read: f64 = d.samples.iter().map(|s| s.dv_mps.x).sum();
    assert_relative_eq!(read, sum, epsilon = 1e-12);
    let covered: f64 = d.samples.iter().map(|s| s.dt_s).sum();
    // The first sample takes the interval after it (5 ms), the rest their own: 600 * 5 ms + 400 * 10 ms.
    assert_relative_eq!(covered, 7.0, epsilon = 1e-6);
}

#[test]
fn only_an_interval_beyond_kfgins_limit_is_a_gap() {
    // 5 ms samples with 0.3 s lost: KF-GINS's loader (and this reader) take the increment after it as one
    // nominal interval, and the gap is reported for the navigator (unbridged).
    let mut iv = vec![(0.005, 0.004); 100];
    iv[50] = (0.3, 0.004);
    let (p, _) = file(&iv);
    let d = kfgins::read_imu(&p, &opts()).unwrap();
    assert_eq!(d.gaps.len(), 1);
    let g = d.gaps[0];
    assert_eq!(g.line, 51);
    assert!(!g.bridged);
    assert_relative_eq!(g.length_s, 0.3, epsilon = 1e-7);
    assert_eq!(g.missing_samples, 59);
    assert_relative_eq!(d.samples[50].dt_s, 0.005, epsilon = 1e-9);
}

#[test]
fn a_stated_nominal_interval_must_match_the_data() {
    let (p, _) = file(&vec![(0.006, 0.01); 50]);
    // 200 Hz claimed for a 166.7 Hz file: refused with both figures.
    let e = kfgins::read_imu(&p, &ImuReadOptions { nominal_dt_s: Some(0.005), ..opts() }).unwrap_err();
    assert!(e.to_string().contains("0.006000 s") && e.to_string().contains("0.005000 s"), "{e}");
    kfgins::read_imu(&p, &ImuReadOptions { nominal_dt_s: Some(0.006), ..opts() }).unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Intervals jittered by up to +-30 % of 5 ms, any increments: the reader's dv sum equals the file's,
    /// the samples tile, no gap is invented.
    #[test]
    fn jittered_intervals_keep_the_sum(
        jitter in proptest::collection::vec(-0.3f64..0.3, 20..300),
        dvs in proptest::collection::vec(-0.05f64..0.05, 300),
    ) {
        let iv: Vec<(f64, f64)> = jitter.iter().zip(&dvs).map(|(j, dv)| (0.005 * (1.0 + j), *dv)).collect();
        let (p, sum) = file(&iv);
        let d = kfgins::read_imu(&p, &opts()).unwrap();
        prop_assert!(d.gaps.is_empty());
        prop_assert!((d.nominal_dt_s - 0.005).abs() < 0.0016);
        assert_tiles(&d);
        let read: f64 = d.samples.iter().map(|s| s.dv_mps.x).sum();
        prop_assert!((read - sum).abs() < 1e-12, "read {read}, file {sum}");
    }
}

#[test]
fn thirteen_field_gnss_fills_velocity_and_its_sigmas() {
    let dir = scratch("gnss13");
    // KF-GINS's 13-field order: t lat lon h vn ve vd std_n std_e std_d std_vn std_ve std_vd.
    let p = write(
        &dir,
        "gnss.txt",
        "456300.0 30.4447 114.4718 20.9 1.5 -0.5 0.02 0.005 0.004 0.008 0.03 0.031 0.05\n\
         456301.0 30.4448 114.4718 20.9 1.6 -0.4 0.01 0.005 0.004 0.008 0.03 0.031 0.05\n",
    );
    let g = kfgins::read_gnss(&p, 2017, HeightDatum::Ellipsoid).unwrap();
    assert_eq!(g.len(), 2);
    assert_eq!(g[0].vel_ned_mps, Some(Vector3::new(1.5, -0.5, 0.02)));
    assert_eq!(g[0].sigma_ned_m, Vector3::new(0.005, 0.004, 0.008));
    assert_eq!(g[0].sigma_vel_ned_mps, Some(Vector3::new(0.03, 0.031, 0.05)));
    // The 7-field form has none.
    let p = write(&dir, "gnss7.txt", "456300.0 30.4447 114.4718 20.9 0.005 0.004 0.008\n");
    let g = kfgins::read_gnss(&p, 2017, HeightDatum::Ellipsoid).unwrap();
    assert_eq!(g[0].vel_ned_mps, None);
    assert_eq!(g[0].sigma_vel_ned_mps, None);
    assert_eq!(g[0].sigma_ned_m, Vector3::new(0.005, 0.004, 0.008));
}
