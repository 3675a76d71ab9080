//! IMU noise from the data: the static segments of a recording (ins-core's [`allan::static_segments`],
//! with the GNSS speed where the fixes have velocities), the overlapping Allan deviation per body axis
//! pooled over the segments, and the white noise and bias instability read from it
//! ([`allan::read_noise`]), in the configuration's units and as `[imu.noise]` lines to paste.
//!
//! `gins noise CONFIG` prints it; `imu.noise_from_data = true` makes the loader use it (white noise per
//! axis always; a bias instability only where the curve reaches its floor, otherwise the configured one).

use std::fmt::Write as _;

use gins_io::GnssFix;
use ins_core::allan::{self, AllanPoint, NoiseReading, StaticCriteria};
use ins_core::{GpsTime, ImuSample};
use nalgebra::Vector3;

use crate::config::MPS2_PER_MG;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// What the static segments of a recording say about its IMU, per body axis x, y, z.
#[derive(Clone, Debug, PartialEq)]
pub struct NoiseEstimate {
    /// The static segments used: start and length, s.
    pub segments: Vec<(GpsTime, f64)>,
    /// The uniform grid the increments were resampled on, s (the median sample interval).
    pub dt_s: f64,
    /// Gyro Allan deviation per axis (rad/s).
    pub gyro_curve: [Vec<AllanPoint>; 3],
    /// Accelerometer Allan deviation per axis (m/s^2).
    pub accel_curve: [Vec<AllanPoint>; 3],
    /// Gyro readings per axis (white noise rad/sqrt(s), bias instability rad/s); `None` where no point is
    /// on a -1/2 slope.
    pub gyro: [Option<NoiseReading>; 3],
    /// Accelerometer readings per axis ((m/s)/sqrt(s), m/s^2).
    pub accel: [Option<NoiseReading>; 3],
}

/// Estimate the noise of body-frame samples (time order) at rest; `fixes` give the GNSS speed where they
/// have velocities. Errors say what is missing (no static segment of the minimum length, no -1/2 slope).
pub fn estimate(samples: &[ImuSample], fixes: &[GnssFix], criteria: &StaticCriteria) -> Result<NoiseEstimate, String> {
    let speed: Vec<(GpsTime, f64)> =
        fixes.iter().filter_map(|f| f.vel_ned_mps.map(|v| (f.time, v.x.hypot(v.y)))).collect();
    let ranges = allan::static_segments(samples, criteria, &speed);
    if ranges.is_empty() {
        return Err(format!(
            "no static segment of at least {} s (mean rate below {:.2} deg/s, specific force steady to {} m/s^2, \
             GNSS speed below {} m/s) in {} samples",
            criteria.min_length_s,
            criteria.max_mean_rate_radps / DEG,
            criteria.max_force_change_mps2,
            criteria.max_speed_mps,
            samples.len()
        ));
    }
    let mut dts: Vec<f64> = samples.iter().map(|s| s.dt_s).collect();
    dts.sort_by(f64::total_cmp);
    let dt = dts[dts.len() / 2];
    let segments = ranges
        .iter()
        .map(|r| (samples[r.start].t_start(), samples[r.end - 1].t_end.seconds_since(samples[r.start].t_start())))
        .collect();
    let axis_curve = |pick: &dyn Fn(&ImuSample) -> f64| {
        let integrals: Vec<Vec<f64>> = ranges
            .iter()
            .map(|r| {
                let s = &samples[r.clone()];
                let t0 = s[0].t_start();
                let t: Vec<f64> = s.iter().map(|x| x.t_end.seconds_since(t0)).collect();
                let inc: Vec<f64> = s.iter().map(pick).collect();
                allan::uniform_integral(&t, s[0].dt_s, &inc, dt)
            })
            .collect();
        let longest = integrals.iter().map(Vec::len).max().unwrap_or(0);
        let refs: Vec<&[f64]> = integrals.iter().map(Vec::as_slice).collect();
        allan::overlapping_adev(&refs, dt, &allan::octave_clusters(longest))
    };
    let gyro_curve = [0, 1, 2].map(|k| axis_curve(&|s: &ImuSample| s.dtheta_rad[k]));
    let accel_curve = [0, 1, 2].map(|k| axis_curve(&|s: &ImuSample| s.dv_mps[k]));
    let gyro = [0, 1, 2].map(|k| allan::read_noise(&gyro_curve[k]));
    let accel = [0, 1, 2].map(|k| allan::read_noise(&accel_curve[k]));
    let missing: Vec<String> = [("gyro", &gyro), ("accelerometer", &accel)]
        .iter()
        .flat_map(|(name, r)| (0..3).filter(|&k| r[k].is_none()).map(move |k| format!("{name} {}", ["x", "y", "z"][k])))
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "the Allan deviation of the static segments has no -1/2 slope on {}: the segments are too short, the \
             output is constant (no noise) or the noise is not white",
            missing.join(", ")
        ));
    }
    Ok(NoiseEstimate { segments, dt_s: dt, gyro_curve, accel_curve, gyro, accel })
}

fn vec3(r: &[Option<NoiseReading>; 3], f: impl Fn(&NoiseReading) -> f64) -> Vector3<f64> {
    Vector3::from_fn(|i, _| r[i].as_ref().map_or(f64::NAN, &f))
}

impl NoiseEstimate {
    /// Angle random walk per body axis, rad/sqrt(s).
    pub fn arw_rad_per_sqrt_s(&self) -> Vector3<f64> {
        vec3(&self.gyro, |r| r.white)
    }
    /// Velocity random walk per body axis, (m/s)/sqrt(s).
    pub fn vrw_mps_per_sqrt_s(&self) -> Vector3<f64> {
        vec3(&self.accel, |r| r.white)
    }
    /// Gyro bias instability per axis, rad/s, where the floor was reached.
    pub fn gyro_bias_instability_radps(&self) -> [Option<f64>; 3] {
        self.gyro.map(|r| r.filter(|r| r.bias_floor_reached).map(|r| r.bias_instability))
    }
    /// Accelerometer bias instability per axis, m/s^2, where the floor was reached.
    pub fn accel_bias_instability_mps2(&self) -> [Option<f64>; 3] {
        self.accel.map(|r| r.filter(|r| r.bias_floor_reached).map(|r| r.bias_instability))
    }

    /// A report: the segments, the readings per axis with their confidence, and the `[imu.noise]` lines.
    pub fn report(&self) -> String {
        let mut s = String::new();
        let total: f64 = self.segments.iter().map(|x| x.1).sum();
        let _ = writeln!(s, "static segments: {} ({total:.1} s, grid {:.4} s)", self.segments.len(), self.dt_s);
        for (t, len) in &self.segments {
            let _ = writeln!(s, "  from {:.3} s of week, {len:.1} s", t.sow_s());
        }
        let _ = writeln!(s, "\n| axis | ARW deg/sqrt(h) | VRW (m/s)/sqrt(h) | gyro BI deg/h | accel BI mg |");
        let _ = writeln!(s, "|---|---|---|---|---|");
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            let (g, a) = (self.gyro[k].unwrap_or(EMPTY), self.accel[k].unwrap_or(EMPTY));
            let bound = |r: &NoiseReading| if r.bias_floor_reached { "" } else { "<= " };
            let _ = writeln!(
                s,
                "| {axis} | {:.3} +- {:.0} % (tau {}-{} s) | {:.4} +- {:.0} % | {}{:.2} (tau {:.1} s) | {}{:.4} (tau {:.1} s) |",
                g.white / DEG * 60.0,
                100.0 * g.white_relative_sigma,
                g.white_taus_s.0,
                g.white_taus_s.1,
                a.white * 60.0,
                100.0 * a.white_relative_sigma,
                bound(&g),
                g.bias_instability / DEG * 3600.0,
                g.bias_tau_s,
                bound(&a),
                a.bias_instability / MPS2_PER_MG,
                a.bias_tau_s,
            );
        }
        let _ = writeln!(s, "\n(\"<=\": the curve still falls at the longest tau, an upper bound only)\n");
        s.push_str(&self.config_lines());
        s
    }

    /// The `[imu.noise]` lines a user would paste (bias instabilities only where the floor was reached).
    pub fn config_lines(&self) -> String {
        let v = |x: Vector3<f64>| format!("[{:.4}, {:.4}, {:.4}]", x.x, x.y, x.z);
        let mut s =
            String::from("[imu.noise]\n# measured with `gins noise` (Allan deviation of the static segments)\n");
        let _ = writeln!(s, "gyro_arw_deg_per_sqrt_h = {}", v(self.arw_rad_per_sqrt_s() / DEG * 60.0));
        let _ = writeln!(s, "accel_vrw_mps_per_sqrt_h = {}", v(self.vrw_mps_per_sqrt_s() * 60.0));
        let all =
            |b: [Option<f64>; 3]| b.iter().all(Option::is_some).then(|| Vector3::from_fn(|i, _| b[i].unwrap_or(0.0)));
        match all(self.gyro_bias_instability_radps()) {
            Some(b) => {
                let _ = writeln!(s, "gyro_bias_instability_deg_per_h = {}", v(b / DEG * 3600.0));
            }
            None => {
                s.push_str("# gyro_bias_instability_deg_per_h: not measurable here (no floor in the Allan curve)\n")
            }
        }
        match all(self.accel_bias_instability_mps2()) {
            Some(b) => {
                let _ = writeln!(s, "accel_bias_instability_mg = {}", v(b / MPS2_PER_MG));
            }
            None => s.push_str("# accel_bias_instability_mg: not measurable here (no floor in the Allan curve)\n"),
        }
        s
    }
}

const EMPTY: NoiseReading = NoiseReading {
    white: f64::NAN,
    white_relative_sigma: f64::NAN,
    white_taus_s: (f64::NAN, f64::NAN),
    bias_instability: f64::NAN,
    bias_tau_s: f64::NAN,
    bias_floor_reached: false,
};
