//! Sensor noise from the data: static segments of an IMU stream, the overlapping Allan deviation per axis,
//! and the white noise and bias instability read from it (IEEE Std 952-1997 Annex C; El-Sheimy, Hou, Niu,
//! "Analysis and Modeling of Inertial Sensors Using Allan Variance", IEEE TIM 57(1), 2008). Needs the `std`
//! feature (the curves are vectors).
//!
//! Everything works on plain slices: a rate signal is given as its running integral (cumulative angle or
//! velocity) on a uniform time grid ([`uniform_integral`] builds it from increments with their real,
//! jittery time tags: with a 1 % interval jitter, treating the samples as uniform would put
//! `g * jitter` = 0.01 m/s^2 of false noise into an accelerometer at tau = 1 s, as much as a consumer
//! MEMS's white noise). [`overlapping_adev`] then gives the curve, [`read_noise`] the two figures:
//!
//! - **White noise** (angle / velocity random walk) `N`: on the slope -1/2 of the curve `sigma(tau) =
//!   N / sqrt(tau)`, so `N` is the line's value at tau = 1 s, in (unit/s) sqrt(s) = unit/sqrt(s)
//!   (rad/sqrt(s), (m/s)/sqrt(s)).
//! - **Bias instability** `B`: the flat minimum of the curve is `sqrt(2 ln 2 / pi) B = 0.664 B` for flicker
//!   noise of the bias. A recording shorter than the minimum's tau shows only a falling curve: then the
//!   reading is an upper bound ([`NoiseReading::bias_floor_reached`] false).
//!
//! The confidence of each point: the equivalent degrees of freedom of the overlapping estimator for white
//! rate noise (Howe, Allan, Barnes 1981, as tabulated in NIST SP 1065 §5.3),
//! `edf = (3 (N - 1) / (2 m) - 2 (N - 2) / N) 4 m^2 / (4 m^2 + 5)` for `N` integral points and cluster size
//! `m`, and the deviation's relative 1-sigma `1 / sqrt(2 edf)` (chi-square with `edf` degrees of freedom,
//! normal approximation).

use std::ops::Range;
use std::vec::Vec;

use nalgebra::Vector3;

use crate::{GpsTime, ImuSample};

/// The flat minimum of the Allan deviation of flicker bias noise is this times the bias instability:
/// `sqrt(2 ln 2 / pi)` (IEEE Std 952-1997 eq. C.13).
pub const FLICKER_FLOOR_FACTOR: f64 = 0.664;

/// One point of an Allan deviation curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AllanPoint {
    /// Averaging time, s.
    pub tau_s: f64,
    /// Allan deviation, in the rate's unit (rad/s, m/s^2).
    pub adev: f64,
    /// Equivalent degrees of freedom for white rate noise (see the module docs).
    pub edf: f64,
}

impl AllanPoint {
    /// Relative 1-sigma of [`AllanPoint::adev`], `1 / sqrt(2 edf)`.
    pub fn relative_sigma(&self) -> f64 {
        1.0 / (2.0 * self.edf).sqrt()
    }
}

/// The running integral of a rate on a uniform grid `t_0, t_0 + dt_s, ...` from increments over intervals
/// ending at `t_end_s[k]` (the first interval starts at `t_end_s[0] - first_dt_s`): between the interval
/// ends the integral is interpolated linearly (exact for a rate constant over each interval). Empty when
/// the inputs are empty, of different lengths, not finite, or not increasing in time.
pub fn uniform_integral(t_end_s: &[f64], first_dt_s: f64, increments: &[f64], dt_s: f64) -> Vec<f64> {
    let n = t_end_s.len();
    let positive = |x: f64| x.is_finite() && x > 0.0;
    if n == 0 || increments.len() != n || !positive(dt_s) || !positive(first_dt_s) {
        return Vec::new();
    }
    let increasing = t_end_s.iter().all(|t| t.is_finite()) && t_end_s.windows(2).all(|w| w[1] > w[0]);
    if !increasing || increments.iter().any(|x| !x.is_finite()) {
        return Vec::new();
    }
    // Knots: (t0, 0), (t_end[k], sum of increments up to k).
    let t0 = t_end_s[0] - first_dt_s;
    let span = t_end_s[n - 1] - t0;
    let points = (span / dt_s).floor() as usize + 1;
    let mut out = Vec::with_capacity(points);
    let (mut k, mut prev_t, mut prev_x) = (0usize, t0, 0.0);
    let mut x_k = increments[0];
    for i in 0..points {
        let t = t0 + i as f64 * dt_s;
        while k < n && t_end_s[k] < t {
            prev_t = t_end_s[k];
            prev_x = x_k;
            k += 1;
            if k < n {
                x_k += increments[k];
            }
        }
        if k >= n {
            out.push(prev_x);
            continue;
        }
        let w = (t - prev_t) / (t_end_s[k] - prev_t);
        out.push(prev_x + w * (x_k - prev_x));
    }
    out
}

/// Cluster sizes 1, 2, 4, ... (octaves) up to a third of the points: beyond that the estimate rests on fewer
/// than about two independent clusters.
pub fn octave_clusters(points: usize) -> Vec<usize> {
    let mut m = 1;
    let mut v = Vec::new();
    while 3 * m < points {
        v.push(m);
        m *= 2;
    }
    v
}

/// Equivalent degrees of freedom of the overlapping Allan variance for white rate noise, `points` integral
/// points and cluster size `m` (module docs); at least 1.
pub fn white_noise_edf(points: usize, m: usize) -> f64 {
    let (n, m) = (points as f64, m as f64);
    let edf = (3.0 * (n - 1.0) / (2.0 * m) - 2.0 * (n - 2.0) / n) * 4.0 * m * m / (4.0 * m * m + 5.0);
    edf.max(1.0)
}

/// The overlapping Allan deviation of the rate whose running integral on a grid of `dt_s` is in each of
/// `segments` (several static stretches of one sensor are pooled: the squared second differences of all of
/// them are averaged, and their degrees of freedom add): `sigma^2(tau) = sum (x_{k+2m} - 2 x_{k+m} + x_k)^2 /
/// (2 tau^2 count)`, `tau = m dt_s` (IEEE Std 952-1997 eq. C.4 in its overlapping form). A cluster size no
/// segment is long enough for is left out.
pub fn overlapping_adev(segments: &[&[f64]], dt_s: f64, cluster_sizes: &[usize]) -> Vec<AllanPoint> {
    let mut out = Vec::new();
    for &m in cluster_sizes {
        if m == 0 {
            continue;
        }
        let (mut sum, mut count, mut edf) = (0.0, 0usize, 0.0);
        for x in segments {
            if x.len() < 2 * m + 1 {
                continue;
            }
            for k in 0..x.len() - 2 * m {
                let d = x[k + 2 * m] - 2.0 * x[k + m] + x[k];
                sum += d * d;
            }
            count += x.len() - 2 * m;
            edf += white_noise_edf(x.len(), m);
        }
        if count == 0 {
            continue;
        }
        let tau = m as f64 * dt_s;
        out.push(AllanPoint { tau_s: tau, adev: (sum / (2.0 * tau * tau * count as f64)).sqrt(), edf });
    }
    out
}

/// The white noise and bias instability read from an Allan deviation curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseReading {
    /// White-noise density `N` (angle / velocity random walk), rate unit times sqrt(s): rad/sqrt(s) for a
    /// gyro, (m/s)/sqrt(s) for an accelerometer.
    pub white: f64,
    /// Relative 1-sigma of `white` (from the degrees of freedom of the points it was read from).
    pub white_relative_sigma: f64,
    /// The averaging times the -1/2 line was fitted over, s.
    pub white_taus_s: (f64, f64),
    /// Bias instability `B = sigma_min / 0.664`, in the rate's unit.
    pub bias_instability: f64,
    /// The averaging time of the minimum, s.
    pub bias_tau_s: f64,
    /// Whether the curve turns up after its minimum, beyond its own uncertainty (a later point above the
    /// minimum by twice that point's relative 1-sigma). False: the curve still falls or only wobbles at the
    /// longest averaging times available, and `bias_instability` is an upper bound.
    pub bias_floor_reached: bool,
}

/// Read [`NoiseReading`] from a curve (ascending `tau`): the white noise from the points on the slope
/// -1/2 (local log-log slope between -0.75 and -0.25, before the minimum), preferring those within a
/// factor 4 of tau = 1 s, fitted with the slope fixed (`N` = geometric mean of `sigma sqrt(tau)`); the
/// bias instability from the minimum after them. `None` when no point lies on a -1/2 slope (the record
/// is too short, or the noise is not white at any tau).
pub fn read_noise(curve: &[AllanPoint]) -> Option<NoiseReading> {
    if curve.len() < 3 {
        return None;
    }
    let ln = |p: &AllanPoint| (p.tau_s.ln(), p.adev.ln());
    let (imin, min) = curve
        .iter()
        .enumerate()
        .filter(|(_, p)| p.adev.is_finite() && p.adev > 0.0)
        .min_by(|a, b| a.1.adev.total_cmp(&b.1.adev))?;
    // Local slope at each point: central where it can be.
    let slope = |i: usize| {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(curve.len() - 1));
        let ((ta, sa), (tb, sb)) = (ln(&curve[a]), ln(&curve[b]));
        (sb - sa) / (tb - ta)
    };
    let on_slope: Vec<usize> = (0..=imin).filter(|&i| (-0.75..=-0.25).contains(&slope(i))).collect();
    let near: Vec<usize> = on_slope.iter().copied().filter(|&i| (0.25..=4.0).contains(&curve[i].tau_s)).collect();
    let used = if near.is_empty() { on_slope } else { near };
    if used.is_empty() {
        return None;
    }
    let mean_ln = used.iter().map(|&i| (curve[i].adev * curve[i].tau_s.sqrt()).ln()).sum::<f64>() / used.len() as f64;
    // The points overlap in the data they use; the best single point's confidence is the honest figure.
    let best_edf = used.iter().map(|&i| curve[i].edf).fold(0.0, f64::max);
    let last = curve.len() - 1;
    Some(NoiseReading {
        white: mean_ln.exp(),
        white_relative_sigma: 1.0 / (2.0 * best_edf).sqrt(),
        white_taus_s: (curve[used[0]].tau_s, curve[*used.last().unwrap_or(&used[0])].tau_s),
        bias_instability: min.adev / FLICKER_FLOOR_FACTOR,
        bias_tau_s: min.tau_s,
        // A floor only where the curve turns up significantly after it (a later point above the minimum by
        // twice that point's relative sigma): a short record's curve wobbles by its own uncertainty.
        bias_floor_reached: curve[imin + 1..=last].iter().any(|p| p.adev > min.adev * (1.0 + 2.0 * p.relative_sigma())),
    })
}

/// How [`static_segments`] decides that the vehicle is at rest. The defaults, and why:
/// - `window_s` 1 s: long enough to average out engine and road vibration (a car idling shows a few deg/s
///   rms at 30-40 Hz on a consumer gyro, which a 1 s mean takes below 0.1 deg/s), short enough to catch a
///   stop at a junction.
/// - `max_mean_rate_radps` 1 deg/s: the window's mean rate magnitude. Above consumer-MEMS turn-on biases
///   (a few tenths of a deg/s) and Earth rate (0.004 deg/s), below any turn a car makes (a parking
///   manoeuvre turns at 5-20 deg/s).
/// - `max_force_change_mps2` 0.05 m/s^2: the change of the window's mean specific force from the previous
///   window. A car changing speed by 5 cm/s in a second, or tilting by 0.3 deg, is caught.
/// - `max_speed_mps` 0.1 m/s: GNSS speed (when given) at every fix inside the window. A receiver at rest
///   reports a few cm/s; a vehicle creeping slower than this has no dynamics the IMU would show.
/// - `min_length_s` 10 s: the white noise is read at tau = 1 s, and 10 s give about 14 degrees of freedom
///   there (a 1-sigma of 19 %); shorter stops add little and are more likely a vehicle about to move.
///   The first and last window of a stop are dropped (stopping and starting).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticCriteria {
    /// Window length, s.
    pub window_s: f64,
    /// Largest mean angular-rate magnitude over a window, rad/s.
    pub max_mean_rate_radps: f64,
    /// Largest change of the window-mean specific force between neighbouring windows, m/s^2.
    pub max_force_change_mps2: f64,
    /// Largest GNSS speed inside a window, m/s.
    pub max_speed_mps: f64,
    /// Shortest segment kept, s (after dropping its first and last window).
    pub min_length_s: f64,
}

impl Default for StaticCriteria {
    fn default() -> Self {
        let deg = core::f64::consts::PI / 180.0;
        Self {
            window_s: 1.0,
            max_mean_rate_radps: 1.0 * deg,
            max_force_change_mps2: 0.05,
            max_speed_mps: 0.1,
            min_length_s: 10.0,
        }
    }
}

/// The index ranges of `samples` where the vehicle is at rest by `criteria`, given the GNSS speed
/// (`(time, horizontal speed m/s)`, ascending; empty for IMU-only detection). Samples must be in time order.
pub fn static_segments(
    samples: &[ImuSample],
    criteria: &StaticCriteria,
    speed: &[(GpsTime, f64)],
) -> Vec<Range<usize>> {
    // Windows of whole samples.
    let mut windows: Vec<(Range<usize>, bool)> = Vec::new();
    let mut prev_force: Option<Vector3<f64>> = None;
    let mut start = 0;
    while start < samples.len() {
        let t0 = samples[start].t_start();
        let mut end = start;
        let (mut dth, mut dv, mut dt) = (Vector3::zeros(), Vector3::zeros(), 0.0);
        while end < samples.len() && samples[end].t_end.seconds_since(t0) <= criteria.window_s + 1e-9 {
            dth += samples[end].dtheta_rad;
            dv += samples[end].dv_mps;
            dt += samples[end].dt_s;
            end += 1;
        }
        if end == start {
            end = start + 1;
            dt = samples[start].dt_s;
            dth = samples[start].dtheta_rad;
            dv = samples[start].dv_mps;
        }
        let t1 = samples[end - 1].t_end;
        let force = dv / dt;
        let still_rate = (dth / dt).norm() <= criteria.max_mean_rate_radps;
        let still_force = prev_force.is_none_or(|p| (force - p).norm() <= criteria.max_force_change_mps2);
        let lo = speed.partition_point(|(t, _)| *t < t0);
        let still_speed = speed[lo..].iter().take_while(|(t, _)| *t <= t1).all(|(_, s)| *s <= criteria.max_speed_mps);
        windows.push((start..end, still_rate && still_force && still_speed));
        prev_force = Some(force);
        start = end;
    }
    let mut out = Vec::new();
    let mut k = 0;
    while k < windows.len() {
        if !windows[k].1 {
            k += 1;
            continue;
        }
        let first = k;
        while k < windows.len() && windows[k].1 {
            k += 1;
        }
        // Drop the first and last window (stopping, starting).
        if k - first >= 3 {
            let r = windows[first + 1].0.start..windows[k - 2].0.end;
            let len_s = samples[r.end - 1].t_end.seconds_since(samples[r.start].t_start());
            if len_s >= criteria.min_length_s {
                out.push(r);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integral_on_a_uniform_grid_is_exact_for_piecewise_constant_rates() {
        // A constant rate of 2 units/s sampled with jittered intervals: the integral at t is 2 t exactly.
        let mut t = Vec::new();
        let mut inc = Vec::new();
        let mut now = 0.01;
        for k in 0..1000 {
            let dt = 0.01 * (1.0 + 0.3 * ((k * 7919) % 13) as f64 / 13.0 - 0.15);
            if k > 0 {
                now += dt;
            }
            t.push(now);
            inc.push(2.0 * if k == 0 { 0.01 } else { dt });
        }
        let x = uniform_integral(&t, 0.01, &inc, 0.01);
        for (i, v) in x.iter().enumerate() {
            // 1e-12: rounding of the running sums
            assert!((v - 2.0 * 0.01 * i as f64).abs() < 1e-12, "{i}: {v}");
        }
    }
}
