//! Noise from the data on drive_0708 (needs `GINS_DATA`): the static segments the car's two stops give,
//! and what the Allan analysis reads from them against the rms of the raw samples at rest.
use std::path::PathBuf;

use gins::eval::config::RunConfig;
use gins::eval::noise;
use gins::ins_core::allan::StaticCriteria;

fn config() -> Option<RunConfig> {
    let Some(data) = std::env::var_os("GINS_DATA") else {
        eprintln!("skipped: GINS_DATA not set");
        return None;
    };
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("configs/drive_0708.toml");
    Some(RunConfig::from_file_with_data_dir(&path, Some(PathBuf::from(data))).unwrap())
}

/// The car rests about 34 s at the start and 19 s at the end (GNSS speed below 0.1 m/s); with the first
/// and last 1 s window of each stop dropped, at least 40 s remain in two segments. The gyro's white noise
/// at tau = 1 s is far below what the rms of the raw samples at rest suggests (`rms * sqrt(dt)`, the
/// white-noise density that would give that rms at 100 Hz): the raw y gyro carries engine vibration at
/// 30-40 Hz, which averages out within the filter's time scales; the Allan reading does not count it.
#[test]
fn drive_0708_static_noise_per_axis() {
    let Some(c) = config() else { return };
    let imu = c.read_imu().unwrap();
    let fixes = c.read_gnss().unwrap();
    let est = noise::estimate(&imu.samples, &fixes, &StaticCriteria::default()).unwrap();
    print!("{}", est.report());
    let total: f64 = est.segments.iter().map(|s| s.1).sum();
    assert_eq!(est.segments.len(), 2, "{:?}", est.segments);
    assert!(total > 40.0, "{total} s at rest");
    // The rms-based density of the first segment, per axis.
    let (t0, len) = est.segments[0];
    let at_rest: Vec<_> =
        imu.samples.iter().filter(|s| s.t_start() >= t0 && s.t_end.seconds_since(t0) <= len).collect();
    let arw = est.arw_rad_per_sqrt_s();
    for k in 0..3 {
        let rates: Vec<f64> = at_rest.iter().map(|s| s.dtheta_rad[k] / s.dt_s).collect();
        let mean = rates.iter().sum::<f64>() / rates.len() as f64;
        let rms = (rates.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / rates.len() as f64).sqrt();
        let naive = rms * 0.01f64.sqrt();
        let deg = std::f64::consts::PI / 180.0;
        println!("gyro {k}: Allan {:.2}, rms-based {:.2} deg/sqrt(h)", arw[k] / deg * 60.0, naive / deg * 60.0);
        // The Allan reading never exceeds the rms-based one by more than its 3-sigma (white noise gives the
        // same value both ways; anything else at high frequency only raises the rms-based one).
        let sigma = est.gyro[k].unwrap().white_relative_sigma;
        assert!(arw[k] <= naive * (1.0 + 3.0 * sigma), "gyro {k}");
    }
    // The vibrating y axis: the rms-based figure is several times the white noise.
    let y: Vec<f64> = at_rest.iter().map(|s| s.dtheta_rad[1] / s.dt_s).collect();
    let m = y.iter().sum::<f64>() / y.len() as f64;
    let naive_y = (y.iter().map(|r| (r - m).powi(2)).sum::<f64>() / y.len() as f64).sqrt() * 0.1;
    assert!(naive_y > 3.0 * arw[1], "rms-based {naive_y} against Allan {}", arw[1]);
}
