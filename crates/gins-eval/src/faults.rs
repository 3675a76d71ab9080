//! Faults injected into a recording, and how far a faulty run strays from the clean one: the injections the
//! robustness tests and the generality suite ([`crate::suite`]) share.
//!
//! Every injection works on a [`Recording`] in memory and on a half-open window `(from, from + length_s]`
//! of GPS time; nothing outside the window changes.

use ins_core::attitude::wrap_pi;
use ins_core::{GpsTime, earth};

use gins_io::SolutionRow;
use gins_nav::Recording;

/// Move every position fix in `[from, from + length_s)` by `north_m` metres north (a biased receiver: a
/// multipath run, a wrong datum for a while). Returns how many fixes were moved.
pub fn offset_fixes_north(rec: &mut Recording, from: GpsTime, length_s: f64, north_m: f64) -> usize {
    let to = from.add_seconds(length_s);
    let mut n = 0;
    for f in rec.fixes.iter_mut().filter(|f| f.time >= from && f.time < to) {
        // A north offset of d metres is d / (M + h) radians of latitude; the semi-major axis is within
        // 0.7 % of the meridian radius, a 0.2 m error on 30 m.
        f.position.lat_rad += north_m / earth::A_M;
        n += 1;
    }
    n
}

/// Remove the IMU samples ending in `(from, from + length_s]`: a gap of that length in the IMU stream.
/// Returns how many samples were removed.
pub fn remove_imu(rec: &mut Recording, from: GpsTime, length_s: f64) -> usize {
    let to = from.add_seconds(length_s);
    let n = rec.imu.len();
    rec.imu.retain(|s| !(s.t_end > from && s.t_end <= to));
    n - rec.imu.len()
}

/// Remove every GNSS fix and separate GNSS velocity in `(from, from + length_s]`: a GNSS outage (a tunnel).
/// Returns how many fixes were removed.
pub fn remove_gnss(rec: &mut Recording, from: GpsTime, length_s: f64) -> usize {
    let to = from.add_seconds(length_s);
    let n = rec.fixes.len();
    rec.fixes.retain(|f| !(f.time > from && f.time <= to));
    rec.velocities.retain(|v| !(v.time > from && v.time <= to));
    n - rec.fixes.len()
}

/// The largest horizontal distance (m) and heading difference (deg) between two runs' rows at their common
/// epochs within `[from, to]` (rows of `a` without a row of `b` at the same time are left out); `None`
/// without a common epoch.
pub fn max_difference(a: &[SolutionRow], b: &[SolutionRow], from: GpsTime, to: GpsTime) -> Option<(f64, f64)> {
    let mut out: Option<(f64, f64)> = None;
    for ra in a.iter().filter(|r| r.time >= from && r.time <= to) {
        let Ok(k) = b.binary_search_by(|r| r.time.cmp(&ra.time)) else { continue };
        let rb = &b[k];
        let n = earth::ned_offset_m(&rb.position, &ra.position.to_ecef());
        let dh = wrap_pi(ra.euler.heading_rad - rb.euler.heading_rad).abs().to_degrees();
        let (p, h) = out.unwrap_or((0.0, 0.0));
        out = Some((p.max(n.xy().norm()), h.max(dh)));
    }
    out
}

/// The horizontal distance (m) between two runs' rows at the first common epoch at or after `t`.
pub fn distance_at(a: &[SolutionRow], b: &[SolutionRow], t: GpsTime) -> Option<f64> {
    a.iter().filter(|r| r.time >= t).find_map(|ra| {
        let k = b.binary_search_by(|r| r.time.cmp(&ra.time)).ok()?;
        Some(earth::ned_offset_m(&b[k].position, &ra.position.to_ecef()).xy().norm())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use gins_io::FilterStatus;
    use ins_core::{Euler, Geodetic};
    use nalgebra::Vector3;

    fn row(t: GpsTime, north_m: f64, heading_deg: f64) -> SolutionRow {
        let z = Vector3::zeros();
        SolutionRow {
            time: t,
            position: Geodetic::from_degrees(44.0 + north_m / 111_100.0, -76.0, 80.0),
            vel_ned_mps: z,
            euler: Euler::from_degrees(0.0, 0.0, heading_deg),
            sigma_pos_ned_m: z,
            sigma_vel_ned_mps: z,
            sigma_euler_rad: z,
            status: FilterStatus::Full,
            gyro_bias_radps: z,
            accel_bias_mps2: z,
        }
    }

    #[test]
    fn differences_are_taken_at_common_epochs_and_wrap_heading() {
        let t0 = GpsTime::from_week_sow(1485, 1000.0).unwrap();
        let a: Vec<SolutionRow> = (0..10).map(|k| row(t0.add_seconds(k as f64), k as f64, 359.0)).collect();
        let b: Vec<SolutionRow> = (0..10).step_by(2).map(|k| row(t0.add_seconds(k as f64), 0.0, 1.0)).collect();
        let (p, h) = max_difference(&a, &b, t0, t0.add_seconds(5.0)).unwrap();
        // Common epochs 0, 2, 4 s: 4 m north at most (to 0.5 %: the degree of latitude used above), 2 deg
        // across north.
        assert!((p - 4.0).abs() < 0.02, "{p}");
        assert!((h - 2.0).abs() < 1e-9, "{h}");
        assert!(max_difference(&a, &b, t0.add_seconds(20.0), t0.add_seconds(30.0)).is_none());
        assert!((distance_at(&a, &b, t0.add_seconds(5.5)).unwrap() - 6.0).abs() < 0.03);
    }
}
