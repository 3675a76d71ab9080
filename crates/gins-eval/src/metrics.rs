//! Time to steady state and attitude comparison, as the paper defines them.

use ins_core::attitude::wrap_pi;
use ins_core::{Euler, GpsTime};
use nalgebra::{UnitQuaternion, Vector3};

use crate::stats::mean_std;

/// One epoch of heading agreement: INS heading and GNSS velocity track, with the speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeadingEpoch {
    /// Epoch.
    pub time: GpsTime,
    /// INS heading, rad.
    pub ins_heading_rad: f64,
    /// Track (direction of the horizontal GNSS antenna velocity), rad: what the paper compares with.
    pub track_rad: f64,
    /// Track of the IMU point: the antenna velocity less the lever-arm rotation term `C_b^n (w x l)`, rad.
    /// A heading compared with this is not penalised for the antenna swinging sideways in a turn.
    pub imu_track_rad: f64,
    /// Horizontal speed, m/s.
    pub speed_mps: f64,
}

/// The paper's time to steady state: from `first_motion` to the first of `run_len` consecutive epochs
/// (the paper: 10 at 1 Hz) whose INS heading agrees with the GNSS velocity direction within
/// `tolerance_rad` (the paper: 2 deg). Epochs slower than `min_speed_mps` carry no track and neither count
/// nor break a run. Returns seconds, or `None` if steady state is never reached.
pub fn time_to_steady_state(
    epochs: &[HeadingEpoch],
    first_motion: GpsTime,
    tolerance_rad: f64,
    run_len: usize,
    min_speed_mps: f64,
) -> Option<f64> {
    steady_state_by(epochs, first_motion, tolerance_rad, run_len, min_speed_mps, |e| e.track_rad)
}

/// As [`time_to_steady_state`], against the IMU point's track ([`HeadingEpoch::imu_track_rad`]).
pub fn time_to_steady_state_imu_track(
    epochs: &[HeadingEpoch],
    first_motion: GpsTime,
    tolerance_rad: f64,
    run_len: usize,
    min_speed_mps: f64,
) -> Option<f64> {
    steady_state_by(epochs, first_motion, tolerance_rad, run_len, min_speed_mps, |e| e.imu_track_rad)
}

fn steady_state_by(
    epochs: &[HeadingEpoch],
    first_motion: GpsTime,
    tolerance_rad: f64,
    run_len: usize,
    min_speed_mps: f64,
    track: impl Fn(&HeadingEpoch) -> f64,
) -> Option<f64> {
    let mut run_start: Option<GpsTime> = None;
    let mut run = 0usize;
    for e in epochs.iter().filter(|e| e.time >= first_motion && e.speed_mps >= min_speed_mps) {
        if wrap_pi(e.ins_heading_rad - track(e)).abs() <= tolerance_rad {
            if run == 0 {
                run_start = Some(e.time);
            }
            run += 1;
            if run >= run_len {
                return run_start.map(|t| t.seconds_since(first_motion));
            }
        } else {
            run = 0;
        }
    }
    None
}

/// Standard deviations of roll, pitch and heading differences between a solution and a reference, after
/// removing the constant mounting offset (the paper's Table 10), in radians; plus the offset itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttitudeComparison {
    /// Epochs compared.
    pub count: usize,
    /// The constant body-frame mounting rotation removed (`q_nav = q_ref * offset`), roll/pitch/yaw.
    pub offset: Euler,
    /// Std of the roll, pitch and heading differences after the offset is removed, rad.
    pub std_rad: [f64; 3],
    /// RMS of the same differences, rad.
    pub rms_rad: [f64; 3],
}

/// Compare attitude pairs `(q_bn_nav, q_bn_ref)`. The mounting offset is the mean body-frame rotation
/// between the two (mean of the rotation vectors about the first), so that attitude differences that vary
/// over time are what remains.
pub fn compare_attitude(pairs: &[(UnitQuaternion<f64>, UnitQuaternion<f64>)]) -> Option<AttitudeComparison> {
    let first = pairs.first()?;
    let m0 = first.1.inverse() * first.0;
    let mut acc = Vector3::zeros();
    for (nav, rf) in pairs {
        acc += (m0.inverse() * (rf.inverse() * nav)).scaled_axis();
    }
    let offset = m0 * UnitQuaternion::from_scaled_axis(acc / pairs.len() as f64);
    let mut d = [Vec::new(), Vec::new(), Vec::new()];
    for (nav, rf) in pairs {
        let corrected = Euler::from_quaternion(&(nav * offset.inverse()));
        let r = Euler::from_quaternion(rf);
        d[0].push(wrap_pi(corrected.roll_rad - r.roll_rad));
        d[1].push(corrected.pitch_rad - r.pitch_rad);
        d[2].push(wrap_pi(corrected.heading_rad - r.heading_rad));
    }
    let s: Vec<(f64, f64)> = d.iter().map(|x| mean_std(x)).collect();
    Some(AttitudeComparison {
        count: pairs.len(),
        offset: Euler::from_quaternion(&offset),
        std_rad: [s[0].1, s[1].1, s[2].1],
        rms_rad: [crate::stats::rms(&d[0]), crate::stats::rms(&d[1]), crate::stats::rms(&d[2])],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ttss_counts_from_first_motion_to_the_start_of_the_run() {
        let t0 = GpsTime::from_week_sow(1, 0.0).unwrap();
        let mut v = Vec::new();
        for k in 0..40 {
            let err = if k < 20 { 0.2 } else { 0.01 };
            v.push(HeadingEpoch {
                time: t0 + k as f64,
                ins_heading_rad: 1.0 + err,
                track_rad: 1.0,
                imu_track_rad: 1.0,
                speed_mps: 5.0,
            });
        }
        let t = time_to_steady_state(&v, t0 + 5.0, 2f64.to_radians(), 10, 1.0).unwrap();
        assert!((t - 15.0).abs() < 1e-9);
        // A break in the run restarts it.
        v[25].ins_heading_rad = 2.0;
        let t = time_to_steady_state(&v, t0 + 5.0, 2f64.to_radians(), 10, 1.0).unwrap();
        assert!((t - 21.0).abs() < 1e-9);
        assert!(time_to_steady_state(&v[..28], t0, 2f64.to_radians(), 10, 1.0).is_none());
    }

    #[test]
    fn constant_mounting_offset_is_removed() {
        let offset = UnitQuaternion::from_euler_angles(0.01, -0.02, 0.05);
        let pairs: Vec<_> = (0..200)
            .map(|k| {
                let rf = UnitQuaternion::from_euler_angles(0.05 * (k as f64 * 0.1).sin(), 0.02, k as f64 * 0.03);
                let wobble = UnitQuaternion::from_euler_angles(0.0, 0.0, 1e-3 * if k % 2 == 0 { 1.0 } else { -1.0 });
                (rf * offset * wobble, rf)
            })
            .collect();
        let c = compare_attitude(&pairs).unwrap();
        assert!(c.std_rad[0] < 1e-4 && c.std_rad[1] < 1e-4);
        assert!((c.std_rad[2] - 1e-3).abs() < 1e-4, "heading std {}", c.std_rad[2]);
        assert!((c.offset.heading_rad - 0.05).abs() < 1e-3);
    }
}
