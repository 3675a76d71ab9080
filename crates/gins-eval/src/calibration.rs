//! The convergence summary of the self-calibration estimates at the end of a run: per component its prior,
//! final value and sigma, the time it took to settle, and whether the data observed it at all.
//!
//! Definitions (SI inside, the solution file's units in the table):
//! - *time to settle*: from the first epoch the parameter is a filter state to the first epoch `t_s` such that
//!   at every epoch from `t_s` to the end the estimate is within `2 sigma_final` of the final estimate
//!   (`|x(t) - x_final| <= 2 sigma_final`). A parameter that keeps wandering settles late, or at the last
//!   epoch; that is what the number should say.
//! - *unobservable*: the final sigma is more than 90 % of the prior sigma ([`UNOBSERVABLE_RATIO`]): the
//!   measurements shrank it by less than 10 %, so the estimate is the prior's starting value plus noise.
//!
//! And one installation parameter measured from the GNSS file alone, before the run:
//! [`velocity_latency_from_positions`], the receiver's velocity latency against its own positions.

use std::fmt::Write as _;

use gins_io::{CalibrationParam, GnssFix};
use gins_nav::{CalibrationEstimates, NavConfig};
use ins_core::{GpsTime, earth};
use nalgebra::Vector3;

/// A receiver's velocity latency measured from its fixes ([`velocity_latency_from_positions`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityLatency {
    /// The latency, s: the velocity tagged `t` is the antenna's at `t - latency_s`.
    pub latency_s: f64,
    /// Its standard error, s (from the residual scatter, inflated for the overlap of neighbouring
    /// differences).
    pub sigma_s: f64,
    /// Horizontal velocity components used (two per epoch).
    pub samples: usize,
    /// RMS of the residual `p' - v - latency a` over the samples used, m/s.
    pub residual_rms_mps: f64,
}

/// The IMU-to-GNSS time offset measured from the turns ([`imu_time_offset_from_turns`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurnTimeOffset {
    /// The offset, s, in the filter's sense: the GNSS time tag of an event is its IMU time plus this.
    pub offset_s: f64,
    /// Its standard error, s.
    pub sigma_s: f64,
    /// Fix intervals used.
    pub intervals: usize,
    /// RMS of the yaw-rate residual at the best offset, rad/s.
    pub residual_rms_radps: f64,
}

/// The largest standard error [`imu_time_offset_from_turns`] accepts, s.
pub const MAX_TURN_OFFSET_SIGMA_S: f64 = 0.02;

/// Measure the IMU-to-GNSS time offset from the turns: the body z rate of the IMU against the rate of
/// change of the course over ground of the position fixes.
///
/// The course at fix `k` is that of the central difference of the positions (the velocities may lag:
/// [`velocity_latency_from_positions`]); over fix intervals of at least 1 s while faster than 5 m/s, its
/// change divided by the interval is the yaw rate (to the cosine of roll and pitch, and for a car that does
/// not slip), compared with the mean body z rate of the samples over the same interval shifted by `-dt`,
/// less a constant (the gyro bias). The offset is the `dt` in +-1 s that minimises the mean square
/// residual, refined by a parabola through the 5 ms grid; its standard error is
/// `sigma_r / sqrt(n c)`, `c` the parabola's curvature (the mean squared yaw acceleration), times sqrt(2)
/// for neighbouring intervals sharing a fix. Needs centimetre-to-decimetre fixes (RTK): errors name what
/// was missing, or a standard error over [`MAX_TURN_OFFSET_SIGMA_S`].
pub fn imu_time_offset_from_turns(
    samples: &[ins_core::ImuSample],
    fixes: &[GnssFix],
) -> Result<TurnTimeOffset, String> {
    if samples.len() < 2 {
        return Err("fewer than 2 IMU samples".into());
    }
    let t0 = samples[0].t_end;
    // Cumulative body z angle at each sample end, for interval means by difference.
    let times: Vec<f64> = samples.iter().map(|s| s.t_end.seconds_since(t0)).collect();
    let mut cum = Vec::with_capacity(samples.len());
    let mut acc = 0.0;
    for s in samples {
        acc += s.dtheta_rad.z;
        cum.push(acc);
    }
    let angle_at = |t: f64| -> Option<f64> {
        let j = times.partition_point(|&x| x < t);
        if j == 0 || j >= times.len() {
            return None;
        }
        let w = (t - times[j - 1]) / (times[j] - times[j - 1]);
        Some(cum[j - 1] + w * (cum[j] - cum[j - 1]))
    };
    // Course of the central difference at each interior fix (NED of the middle fix), with its speed.
    let mut course: Vec<Option<(f64, f64, f64)>> = vec![None; fixes.len()];
    for k in 1..fixes.len().saturating_sub(1) {
        let (a, b, c) = (&fixes[k - 1], &fixes[k], &fixes[k + 1]);
        let h = c.time.seconds_since(a.time);
        if !(h > 0.0 && h < 5.0) {
            continue;
        }
        let c_en = earth::c_ne(b.position.lat_rad, b.position.lon_rad).transpose();
        let d: Vector3<f64> = c_en * (c.position.to_ecef() - a.position.to_ecef()) / h;
        course[k] = Some((b.time.seconds_since(t0), d.y.atan2(d.x), d.xy().norm()));
    }
    // Pairs (k, m): the first fix at least 1 s after k.
    let mut pairs = Vec::new();
    for k in 0..fixes.len() {
        let Some((tk, ck, vk)) = course[k] else { continue };
        let Some(m) = (k + 1..fixes.len()).find(|&m| course[m].is_some_and(|(tm, _, _)| tm - tk >= 1.0)) else {
            continue;
        };
        let (tm, cm, vm) = course[m].expect("found above");
        if vk < 5.0 || vm < 5.0 || tm - tk > 3.0 {
            continue;
        }
        let dc = (cm - ck + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
        pairs.push((tk, tm, dc / (tm - tk)));
    }
    if pairs.len() < 30 {
        return Err(format!("{} fix intervals of 1-3 s above 5 m/s, 30 needed", pairs.len()));
    }
    let ms_at = |dt: f64| -> Option<(f64, usize)> {
        let r: Vec<f64> = pairs
            .iter()
            .filter_map(|&(a, b, rate)| Some((angle_at(b - dt)? - angle_at(a - dt)?) / (b - a) - rate))
            .collect();
        if r.len() < 30 {
            return None;
        }
        let mean = r.iter().sum::<f64>() / r.len() as f64;
        Some((r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / r.len() as f64, r.len()))
    };
    let step = 0.005;
    let grid: Vec<(f64, f64)> =
        (-200..=200).filter_map(|i| ms_at(i as f64 * step).map(|(m, _)| (i as f64 * step, m))).collect();
    let (best, _) = grid
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.1.total_cmp(&b.1.1))
        .ok_or("no offset in +-1 s leaves 30 intervals inside the IMU record")?;
    if best == 0 || best + 1 >= grid.len() {
        return Err("the best offset is at the edge of +-1 s".into());
    }
    let (x0, y0) = grid[best];
    let (ym, yp) = (grid[best - 1].1, grid[best + 1].1);
    let curv = (yp - 2.0 * y0 + ym) / (step * step);
    let offset = x0 - step * (yp - ym) / (2.0 * (yp - 2.0 * y0 + ym));
    let (ms, n) = ms_at(offset).ok_or("the refined offset leaves too few intervals")?;
    // MS(dt) = sigma^2 + (c / 2) (dt - dt0)^2 with c the second difference: c / 2 is the mean squared
    // regressor, so the least-squares standard error is sigma / sqrt(n c / 2).
    let sigma = (2.0 * ms / (n as f64 * curv / 2.0)).sqrt();
    if !(curv > 0.0 && sigma.is_finite()) || sigma > MAX_TURN_OFFSET_SIGMA_S {
        return Err(format!(
            "offset {offset:.3} s with a standard error of {sigma:.3} s (over {MAX_TURN_OFFSET_SIGMA_S} s): the fixes \
             are too noisy, or the drive has too few turns, to measure it"
        ));
    }
    Ok(TurnTimeOffset { offset_s: offset, sigma_s: sigma, intervals: n, residual_rms_radps: ms.sqrt() })
}

/// The fewest moving epochs [`velocity_latency_from_positions`] accepts.
pub const MIN_LATENCY_EPOCHS: usize = 30;
/// The largest standard error [`velocity_latency_from_positions`] accepts, s: beyond it the fixes are too
/// noisy (or too still) to say; give the latency from the receiver's documentation instead.
pub const MAX_LATENCY_SIGMA_S: f64 = 0.01;

/// Measure how late a receiver's velocities are against its own positions, from the fixes alone.
///
/// At each fix `k` with evenly spaced neighbours (within 1 ms) while moving (1 m/s and more), the central
/// difference of the positions `p'_k = (p_{k+1} - p_{k-1}) / (t_{k+1} - t_{k-1})` is the antenna velocity at
/// `t_k` to second order, and the reported velocity is that at `t_k - tau`: `v_k = v(t_k) - tau a`. So
/// `p'_k - v_k = tau a_k + e`, with `a_k` the central difference of the reported velocities (their own
/// noise is far below the positions' differences: no errors-in-variables bias), solved by least squares
/// over the north and east components (the vertical velocity of many receivers is smoothed differently
/// and the vertical acceleration of a car is small). One pass of 4-sigma clipping drops float fixes and
/// cycle slips. The standard error is the least-squares one times sqrt(2): neighbouring differences share
/// a fix. Errors: fewer than [`MIN_LATENCY_EPOCHS`] usable epochs, or a standard error over
/// [`MAX_LATENCY_SIGMA_S`] (metre-level fixes cannot resolve it).
pub fn velocity_latency_from_positions(fixes: &[GnssFix]) -> Result<VelocityLatency, String> {
    let mut pts: Vec<(f64, f64)> = Vec::new();
    for w in fixes.windows(3) {
        let (a, b, c) = (&w[0], &w[1], &w[2]);
        let (Some(va), Some(vb), Some(vc)) = (a.vel_ned_mps, b.vel_ned_mps, c.vel_ned_mps) else { continue };
        let (h1, h2) = (b.time.seconds_since(a.time), c.time.seconds_since(b.time));
        if !(h1 > 0.0 && h2 > 0.0 && (h1 - h2).abs() < 1e-3 && h1 + h2 < 10.0) || vb.xy().norm() < 1.0 {
            continue;
        }
        let h = h1 + h2;
        let c_en = earth::c_ne(b.position.lat_rad, b.position.lon_rad).transpose();
        let d: Vector3<f64> = c_en * (c.position.to_ecef() - a.position.to_ecef()) / h;
        let acc = (vc - va) / h;
        for k in 0..2 {
            pts.push((acc[k], d[k] - vb[k]));
        }
    }
    if pts.len() < 2 * MIN_LATENCY_EPOCHS {
        return Err(format!(
            "{} moving epochs with velocities and evenly spaced neighbours, {MIN_LATENCY_EPOCHS} needed",
            pts.len() / 2
        ));
    }
    let fit = |pts: &[(f64, f64)]| {
        let saa: f64 = pts.iter().map(|(a, _)| a * a).sum();
        let tau = pts.iter().map(|(a, y)| a * y).sum::<f64>() / saa;
        let s2 = pts.iter().map(|(a, y)| (y - tau * a).powi(2)).sum::<f64>() / (pts.len() - 1) as f64;
        (tau, s2, saa)
    };
    let (tau0, s20, _) = fit(&pts);
    let kept: Vec<(f64, f64)> = pts.iter().copied().filter(|(a, y)| (y - tau0 * a).abs() <= 4.0 * s20.sqrt()).collect();
    if kept.len() < 2 * MIN_LATENCY_EPOCHS {
        return Err(format!("{} epochs left after clipping, {MIN_LATENCY_EPOCHS} needed", kept.len() / 2));
    }
    let (tau, s2, saa) = fit(&kept);
    let sigma = (2.0 * s2 / saa).sqrt();
    if !(tau.is_finite() && sigma.is_finite()) || sigma > MAX_LATENCY_SIGMA_S {
        return Err(format!(
            "latency {tau:.4} s with a standard error of {sigma:.4} s (over {MAX_LATENCY_SIGMA_S} s): the positions \
             are too noisy, or the drive too steady, to measure it"
        ));
    }
    Ok(VelocityLatency { latency_s: tau, sigma_s: sigma, samples: kept.len(), residual_rms_mps: s2.sqrt() })
}

/// A final sigma above this fraction of the prior marks a component unobservable.
pub const UNOBSERVABLE_RATIO: f64 = 0.9;

/// The summary of one component of one calibration parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct ComponentSummary {
    /// The parameter.
    pub param: CalibrationParam,
    /// The component's column name in the solution file (unit in the name).
    pub column: &'static str,
    /// The SI value of one unit of the column (to print in the file's unit).
    pub si_per_unit: f64,
    /// Prior sigma, SI.
    pub prior_sigma: f64,
    /// The first estimate, SI.
    pub first_value: f64,
    /// Final estimate, SI.
    pub final_value: f64,
    /// Final sigma, SI.
    pub final_sigma: f64,
    /// Time to settle (module docs), s from the epoch the parameter came in.
    pub settle_s: f64,
    /// When the parameter came in.
    pub since: GpsTime,
}

impl ComponentSummary {
    /// Whether the data left it unobservable (module docs; a NaN sigma counts as unobservable).
    pub fn unobservable(&self) -> bool {
        self.final_sigma.is_nan() || self.final_sigma > UNOBSERVABLE_RATIO * self.prior_sigma
    }
}

/// The prior sigmas (SI) of the parameters a navigator configuration estimates, per component.
fn prior_sigma(p: CalibrationParam, n: &NavConfig) -> Option<f64> {
    let c = &n.calibration;
    match p {
        CalibrationParam::TimeOffset => c.time_offset.map(|m| m.sigma),
        CalibrationParam::AntennaLeverArm => n.lever_arm_state.map(|m| m.sigma),
        CalibrationParam::Mounting => c.mounting.map(|m| m.sigma),
        CalibrationParam::WheelScale => n.odometer_scale.map(|m| m.sigma),
        CalibrationParam::WheelLatency => c.wheel_latency.map(|m| m.sigma),
        CalibrationParam::WheelLeverArm => c.wheel_lever_arm.map(|m| m.sigma),
        _ => None,
    }
}

/// Summarise the estimates of a run (`times[i]` is the epoch of `track[i]`) for the parameters `nav`
/// estimates. Parameters that never became states (the run never left alignment) are left out.
pub fn summarise(times: &[GpsTime], track: &[CalibrationEstimates], nav: &NavConfig) -> Vec<ComponentSummary> {
    let mut out = Vec::new();
    for p in CalibrationParam::ALL {
        let Some(prior) = prior_sigma(p, nav) else { continue };
        let series: Vec<(GpsTime, Vec<f64>, Vec<f64>)> =
            times.iter().zip(track).filter_map(|(t, e)| p.get(e).map(|(v, s)| (*t, v, s))).collect();
        let (Some(first), Some(last)) = (series.first(), series.last()) else { continue };
        for (k, column) in p.value_columns().iter().enumerate() {
            let (x_end, s_end) = (last.1[k], last.2[k]);
            // Walk back from the end while the estimate stays within 2 final sigmas of the final value.
            let mut settle_at = last.0;
            for (t, v, _) in series.iter().rev() {
                if (v[k] - x_end).abs() > 2.0 * s_end {
                    break;
                }
                settle_at = *t;
            }
            out.push(ComponentSummary {
                param: p,
                column,
                si_per_unit: p.si_per_unit(),
                prior_sigma: prior,
                first_value: first.1[k],
                final_value: x_end,
                final_sigma: s_end,
                settle_s: settle_at.seconds_since(first.0),
                since: first.0,
            });
        }
    }
    out
}

/// The summary as a Markdown table, one row per component, with a warning line per unobservable one.
pub fn table(rows: &[ComponentSummary]) -> String {
    let mut s = String::from(
        "| parameter | start | final | final sigma | prior sigma | sigma/prior | settled after |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let u = r.si_per_unit;
        let _ = writeln!(
            s,
            "| {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.2} | {:.0} s{} |",
            r.column,
            r.first_value / u,
            r.final_value / u,
            r.final_sigma / u,
            r.prior_sigma / u,
            r.final_sigma / r.prior_sigma,
            r.settle_s,
            if r.unobservable() { " (unobservable)" } else { "" },
        );
    }
    for r in rows.iter().filter(|r| r.unobservable()) {
        let _ = writeln!(
            s,
            "warning: {} ({}): its sigma shrank by {:.0} % of the prior only: the data do not observe it; the \
             estimate is the starting value plus noise",
            r.column,
            r.param.label(),
            100.0 * (1.0 - r.final_sigma / r.prior_sigma),
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use gins_nav::Estimate;
    use ins_kf::ErrorModel;

    fn t(s: f64) -> GpsTime {
        GpsTime::from_week_sow(2000, 1000.0 + s).expect("valid time")
    }

    #[test]
    fn settle_time_is_the_last_excursion_beyond_two_final_sigmas() {
        let mut nav = NavConfig::siimu01();
        nav.calibration.time_offset = Some(ErrorModel::random_constant(0.1));
        nav.calibration.wheel_latency = Some(ErrorModel::random_constant(0.3));
        // Time offset: 0 -> -0.25 s with sigma 0.1 -> 0.002 s; the last excursion beyond 2 sigma = 4 ms of the
        // final -0.25 s is at 30 s (-0.245), so it settles at 31 s. The latency's sigma never shrinks.
        let values = [0.0, -0.2, -0.245, -0.249, -0.2505, -0.2501];
        let times = [0.0, 10.0, 30.0, 31.0, 50.0, 100.0].map(t);
        let track: Vec<CalibrationEstimates> = values
            .iter()
            .enumerate()
            .map(|(i, v)| CalibrationEstimates {
                time_offset_s: Some(Estimate { value: *v, sigma: if i == 5 { 0.002 } else { 0.01 } }),
                wheel_latency_s: Some(Estimate { value: 0.0, sigma: 0.29 }),
                ..Default::default()
            })
            .collect();
        let s = summarise(&times, &track, &nav);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].column, "time_offset_s");
        assert!((s[0].settle_s - 31.0).abs() < 1e-9, "{}", s[0].settle_s);
        assert!(!s[0].unobservable());
        assert!(s[1].unobservable(), "0.29 of a 0.3 prior is only 3 % smaller");
        let text = table(&s);
        assert!(text.contains("warning: wheel_latency_s"), "{text}");
        assert!(!text.contains("warning: time_offset_s"), "{text}");
    }

    /// A car on a 50 m circle at 10 m/s, fixes at 4 Hz, velocities `lag_s` late and positions with white
    /// noise of `noise_m` per axis (a fixed sequence).
    fn circle_fixes(lag_s: f64, noise_m: f64) -> Vec<GnssFix> {
        let here = ins_core::Geodetic::from_degrees(40.0, -105.0, 1600.0);
        let c_ne = earth::c_ne(here.lat_rad, here.lon_rad);
        let (r, w) = (50.0, 0.2);
        let mut seed = 12345u64;
        let mut noise = || {
            // xorshift, uniform in [-1, 1] times sqrt(3): unit variance.
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            ((seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * 3f64.sqrt()
        };
        (0..800)
            .map(|k| {
                let ts = 0.25 * k as f64;
                let p = Vector3::new(r * (w * ts).cos(), r * (w * ts).sin(), 0.0)
                    + Vector3::new(noise(), noise(), noise()) * noise_m;
                let tl = ts - lag_s;
                let v = Vector3::new(-r * w * (w * tl).sin(), r * w * (w * tl).cos(), 0.0);
                GnssFix {
                    time: t(ts),
                    position: earth::ecef_to_geodetic(&(here.to_ecef() + c_ne * p)),
                    sigma_ned_m: Vector3::repeat(0.01),
                    vel_ned_mps: Some(v),
                    sigma_vel_ned_mps: Some(Vector3::repeat(0.05)),
                    quality: Some(1),
                    num_sats: Some(20),
                }
            })
            .collect()
    }

    #[test]
    fn velocity_latency_is_found_from_the_positions() {
        // Exact positions: the central difference is off by r w^3 h^2 / 6 (2 mm/s at h = 0.25 s), along the
        // velocity, so orthogonal to the acceleration: 0.125 s comes back to well under a millisecond.
        let m = velocity_latency_from_positions(&circle_fixes(0.125, 0.0)).unwrap();
        assert!((m.latency_s - 0.125).abs() < 5e-4, "{m:?}");
        // RTK-like 1 cm noise: the estimate is within 3 of its standard errors, and that is a few ms
        // (0.028 m/s of difference noise against 2 m/s^2 of acceleration over 800 epochs).
        let m = velocity_latency_from_positions(&circle_fixes(-0.05, 0.01)).unwrap();
        assert!((m.latency_s + 0.05).abs() < 3.0 * m.sigma_s && m.sigma_s < 2e-3, "{m:?}");
        // Metre-level fixes cannot resolve it: an error, not a number.
        let e = velocity_latency_from_positions(&circle_fixes(0.1, 3.0)).unwrap_err();
        assert!(e.contains("too noisy"), "{e}");
        // Standing still: nothing to measure.
        let mut still = circle_fixes(0.1, 0.0);
        still.iter_mut().for_each(|f| f.vel_ned_mps = Some(Vector3::zeros()));
        assert!(velocity_latency_from_positions(&still).unwrap_err().contains("moving epochs"));
    }

    /// A car at 10 m/s whose yaw rate swings as `0.3 sin(2 pi t / 20)` rad/s, fixes at 4 Hz (exact
    /// positions), and an IMU at 100 Hz whose samples are tagged `delay_s` late with a z gyro bias.
    fn weaving(delay_s: f64) -> (Vec<ins_core::ImuSample>, Vec<GnssFix>) {
        let here = ins_core::Geodetic::from_degrees(40.0, -105.0, 1600.0);
        let c_ne = earth::c_ne(here.lat_rad, here.lon_rad);
        let (v, w0, p) = (10.0, 0.3, 20.0);
        let k = 2.0 * std::f64::consts::PI / p;
        let heading = |t: f64| w0 / k * (1.0 - (k * t).cos());
        // Position by integrating the heading finely (1 ms).
        let mut pos = vec![Vector3::zeros()];
        for j in 0..300_000 {
            let h = heading(j as f64 * 1e-3 + 5e-4);
            let last = pos[j];
            pos.push(last + Vector3::new(h.cos(), h.sin(), 0.0) * v * 1e-3);
        }
        let fixes = (0..1000)
            .map(|n| {
                let ts = 0.25 * n as f64 + 10.0;
                let h = heading(ts);
                GnssFix {
                    time: t(ts),
                    position: earth::ecef_to_geodetic(&(here.to_ecef() + c_ne * pos[(ts * 1000.0).round() as usize])),
                    sigma_ned_m: Vector3::repeat(0.01),
                    vel_ned_mps: Some(Vector3::new(h.cos(), h.sin(), 0.0) * v),
                    sigma_vel_ned_mps: None,
                    quality: Some(1),
                    num_sats: Some(20),
                }
            })
            .collect();
        let bias = 0.003;
        let samples = (1..28_000)
            .map(|n| {
                let te = 0.01 * n as f64;
                // The angle turned over the sample (true interval ending at te), tagged delay_s later.
                let dth = heading(te) - heading(te - 0.01) + bias * 0.01;
                ins_core::ImuSample::new(t(te + delay_s), 0.01, Vector3::new(0.0, 0.0, dth), Vector3::zeros()).unwrap()
            })
            .collect();
        (samples, fixes)
    }

    #[test]
    fn imu_time_offset_is_found_from_the_turns() {
        // Tags 0.2 s late: the GNSS tag of an event is its IMU tag - 0.2 s, so the offset is -0.2 s. Exact
        // data: the interval means and the central-difference course are exact to O(h^2) of a 20 s swing,
        // so 5 ms (the grid step; the parabola refines it) bounds it with margin.
        let (s, f) = weaving(0.2);
        let m = imu_time_offset_from_turns(&s, &f).unwrap();
        assert!((m.offset_s + 0.2).abs() < 5e-3, "{m:?}");
        let (s, f) = weaving(-0.07);
        let m = imu_time_offset_from_turns(&s, &f).unwrap();
        assert!((m.offset_s - 0.07).abs() < 5e-3, "{m:?}");
        // Driving straight: no turns, nothing to measure (a flat curve, or too few intervals).
        let (s, mut f) = weaving(0.1);
        let p0 = f[0].position;
        f.iter_mut().enumerate().for_each(|(n, x)| {
            x.position = ins_core::Geodetic { lat_rad: p0.lat_rad + n as f64 * 4e-7, ..p0 };
        });
        let e = imu_time_offset_from_turns(&s, &f).unwrap_err();
        assert!(e.contains("edge") || e.contains("standard error"), "{e}");
    }
}
