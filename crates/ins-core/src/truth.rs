//! Exact IMU increments from a known trajectory, for tests and simulation.
//!
//! A [`Trajectory`] gives position, velocity, acceleration, attitude and body angular rate at any time.
//! [`exact_increments`] integrates what an ideal IMU senses over an interval: the angular rate against
//! inertial space `w_ib^b = w_eb^b + C_e^b w_ie^e`, and the specific force
//! `f^b = C_e^b (a^e + 2 w_ie x v^e - g^e(r))` (the ECEF navigation equation, Groves eq. 5.36, solved for f),
//! by composite Simpson quadrature over sub-steps.

use nalgebra::{UnitQuaternion, Vector3};

use crate::earth::{self, Geodetic};
use crate::math;

/// The truth at one instant, ECEF.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TruthPoint {
    /// Position, m.
    pub pos_e_m: Vector3<f64>,
    /// Velocity against the Earth in ECEF, m/s.
    pub vel_e_mps: Vector3<f64>,
    /// Time derivative of the ECEF velocity components, m/s^2.
    pub acc_e_mps2: Vector3<f64>,
    /// Attitude `C_b^e`.
    pub att_be: UnitQuaternion<f64>,
    /// Angular rate of the body against the Earth, resolved in body axes, rad/s.
    pub omega_eb_b_radps: Vector3<f64>,
}

/// A trajectory known in closed form (or to any precision) at every time `t_s` seconds after its start.
pub trait Trajectory {
    /// The truth at `t_s`.
    fn at(&self, t_s: f64) -> TruthPoint;
}

impl TruthPoint {
    /// What an ideal IMU senses at this instant: `(w_ib^b [rad/s], f^b [m/s^2])`.
    pub fn sensed(&self) -> (Vector3<f64>, Vector3<f64>) {
        let c_eb = self.att_be.inverse();
        let omega = earth::omega_ie_e();
        let w_ib = self.omega_eb_b_radps + c_eb * omega;
        let f_e = self.acc_e_mps2 + 2.0 * omega.cross(&self.vel_e_mps) - earth::gravity_ecef(&self.pos_e_m);
        (w_ib, c_eb * f_e)
    }
}

/// Exact increments `(dtheta [rad], dv [m/s])` over `[t0_s, t0_s + dt_s]`, by Simpson's rule on `n_sub`
/// sub-intervals (rounded up to even). With smooth trajectories 8 sub-steps at 100 Hz are exact to
/// better than 1e-15 relative.
pub fn exact_increments<T: Trajectory + ?Sized>(
    traj: &T,
    t0_s: f64,
    dt_s: f64,
    n_sub: usize,
) -> (Vector3<f64>, Vector3<f64>) {
    let n = n_sub.max(2).next_multiple_of(2);
    let h = dt_s / n as f64;
    let mut sw = Vector3::zeros();
    let mut sf = Vector3::zeros();
    for i in 0..=n {
        let wgt = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        let (w, f) = traj.at(t0_s + i as f64 * h).sensed();
        sw += w * wgt;
        sf += f * wgt;
    }
    (sw * (h / 3.0), sf * (h / 3.0))
}

/// A closed-form test trajectory: motion in the tangent plane at a geodetic origin, level (roll and
/// pitch zero against that plane), with constant along-track acceleration and constant turn rate.
///
/// In the tangent-plane NED frame at the origin, speed is `s(t) = s0 + a t`, heading
/// `psi(t) = psi0 + r t`, and the horizontal position is the closed-form integral
/// `p(t) = F(t) - F(0)` with `F(t) = e^{i psi(t)} ((s0 + a t) / (i r) + a / r^2)` (north = real part,
/// east = imaginary). The tangent plane is fixed to the Earth, so this is an exact, smooth ECEF trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurnTrajectory {
    /// Origin of the tangent plane.
    pub origin: Geodetic,
    /// Initial speed, m/s.
    pub speed0_mps: f64,
    /// Along-track acceleration, m/s^2.
    pub accel_mps2: f64,
    /// Initial heading, rad.
    pub heading0_rad: f64,
    /// Turn rate, rad/s (non-zero; use a tiny value for a straight line).
    pub turn_rate_radps: f64,
}

impl TurnTrajectory {
    fn f_complex(&self, t: f64) -> (f64, f64) {
        let r = self.turn_rate_radps;
        let psi = self.heading0_rad + r * t;
        let (c, s) = (math::cos(psi), math::sin(psi));
        let sp = self.speed0_mps + self.accel_mps2 * t;
        // (sp / (i r)) = -i sp / r ; plus a / r^2 (real): multiply by (c + i s).
        let re_k = self.accel_mps2 / (r * r);
        let im_k = -sp / r;
        (c * re_k - s * im_k, s * re_k + c * im_k)
    }
}

impl Trajectory for TurnTrajectory {
    fn at(&self, t_s: f64) -> TruthPoint {
        let r = self.turn_rate_radps;
        let psi = self.heading0_rad + r * t_s;
        let (c, s) = (math::cos(psi), math::sin(psi));
        let sp = self.speed0_mps + self.accel_mps2 * t_s;
        let (fx, fy) = self.f_complex(t_s);
        let (f0x, f0y) = self.f_complex(0.0);
        let p_n = Vector3::new(fx - f0x, fy - f0y, 0.0);
        let v_n = Vector3::new(sp * c, sp * s, 0.0);
        let a_n = Vector3::new(self.accel_mps2 * c - sp * r * s, self.accel_mps2 * s + sp * r * c, 0.0);
        let c_ne = earth::c_ne(self.origin.lat_rad, self.origin.lon_rad);
        let q_ne = earth::q_ne(self.origin.lat_rad, self.origin.lon_rad);
        let q_bn = UnitQuaternion::from_euler_angles(0.0, 0.0, psi);
        TruthPoint {
            pos_e_m: earth::geodetic_to_ecef(&self.origin) + c_ne * p_n,
            vel_e_mps: c_ne * v_n,
            acc_e_mps2: c_ne * a_n,
            att_be: q_ne * q_bn,
            omega_eb_b_radps: Vector3::new(0.0, 0.0, r),
        }
    }
}

/// A vehicle at rest at a geodetic point with a fixed attitude against NED.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Static {
    /// Where.
    pub position: Geodetic,
    /// Attitude `C_b^n`.
    pub att_bn: UnitQuaternion<f64>,
}

impl Trajectory for Static {
    fn at(&self, _t_s: f64) -> TruthPoint {
        TruthPoint {
            pos_e_m: earth::geodetic_to_ecef(&self.position),
            vel_e_mps: Vector3::zeros(),
            acc_e_mps2: Vector3::zeros(),
            att_be: earth::q_ne(self.position.lat_rad, self.position.lon_rad) * self.att_bn,
            omega_eb_b_radps: Vector3::zeros(),
        }
    }
}
