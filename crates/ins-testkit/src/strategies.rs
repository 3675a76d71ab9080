//! proptest strategies for navigation quantities: positions anywhere (poles included, -10 km to 1000 km),
//! velocities, attitudes (uniform on SO(3), near gimbal lock), IMU increments with jittered intervals,
//! error states and covariances of a layout, satellite geometries, and whole check points.

use std::f64::consts::{FRAC_PI_2, PI};

use ins_core::{Geodetic, GpsTime, ImuCompensation, ImuSample, NavState, earth};
use ins_kf::StateLayout;
use nalgebra::{DMatrix, DVector, Matrix3, Quaternion, UnitQuaternion, Vector3};
use proptest::prelude::*;

use crate::CheckPoint;

/// Lowest height of [`geodetic`], m (a deep mine, the Dead Sea floor is -0.4 km).
pub const MIN_HEIGHT_M: f64 = -10e3;
/// Highest height of [`geodetic`], m (low Earth orbit).
pub const MAX_HEIGHT_M: f64 = 1000e3;

/// The epoch all strategies time-tag with (GPS week 2000).
pub fn epoch() -> GpsTime {
    GpsTime::from_nanos(2000 * ins_core::NS_PER_WEEK + 100_000_000_000_000)
}

/// A geodetic position: latitude uniform in area (`sin(lat)` uniform), with the poles themselves drawn one
/// time in ten; longitude uniform; height uniform in [-10 km, 1000 km].
pub fn geodetic() -> impl Strategy<Value = Geodetic> {
    let lat = prop_oneof![
        9 => (-1.0..=1.0f64).prop_map(f64::asin),
        1 => prop_oneof![Just(FRAC_PI_2), Just(-FRAC_PI_2)],
    ];
    (lat, -PI..PI, MIN_HEIGHT_M..=MAX_HEIGHT_M).prop_map(|(lat_rad, lon_rad, height_m)| Geodetic {
        lat_rad,
        lon_rad,
        height_m,
    })
}

/// An ECEF position, m, from [`geodetic`].
pub fn ecef_position() -> impl Strategy<Value = Vector3<f64>> {
    geodetic().prop_map(|g| g.to_ecef())
}

/// A vector with each component uniform in `[-max, max]` (any unit).
pub fn vector3(max: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-max..=max).prop_map(Vector3::from)
}

/// A NED velocity, m/s: horizontal speed up to `max_speed_mps` in any direction, vertical up to a tenth of it.
pub fn velocity_ned(max_speed_mps: f64) -> impl Strategy<Value = Vector3<f64>> {
    (0.0..=max_speed_mps, -PI..PI, -0.1..=0.1f64)
        .prop_map(move |(s, az, vz)| Vector3::new(s * az.cos(), s * az.sin(), vz * max_speed_mps))
}

/// An attitude uniform on SO(3) (Shoemake's method from three uniforms; Graphics Gems III, "Uniform random
/// rotations").
pub fn attitude() -> impl Strategy<Value = UnitQuaternion<f64>> {
    (0.0..1.0f64, 0.0..2.0 * PI, 0.0..2.0 * PI).prop_map(|(u, a, b)| {
        let (s1, s2) = ((1.0 - u).sqrt(), u.sqrt());
        UnitQuaternion::from_quaternion(Quaternion::new(s2 * b.cos(), s1 * a.sin(), s1 * a.cos(), s2 * b.sin()))
    })
}

/// A body-to-NED attitude within `max_off_rad` of gimbal lock (pitch +-90 deg, where roll and heading are
/// one degree of freedom), roll and heading anything.
pub fn attitude_near_gimbal_lock(max_off_rad: f64) -> impl Strategy<Value = UnitQuaternion<f64>> {
    (-PI..PI, 0.0..=max_off_rad, prop::bool::ANY, -PI..PI).prop_map(|(roll, off, up, heading)| {
        let pitch = if up { FRAC_PI_2 - off } else { off - FRAC_PI_2 };
        ins_core::Euler::new(roll, pitch, heading).to_quaternion()
    })
}

/// Which attitudes a navigation-state strategy draws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Attitudes {
    /// Uniform on SO(3) (body-to-NED).
    Uniform,
    /// Within this many radians of gimbal lock.
    NearGimbalLock(f64),
    /// Vehicle-like: roll and pitch within this many radians, heading anything.
    Level(f64),
}

fn attitudes(a: Attitudes) -> BoxedStrategy<UnitQuaternion<f64>> {
    match a {
        Attitudes::Uniform => attitude().boxed(),
        Attitudes::NearGimbalLock(off) => attitude_near_gimbal_lock(off).boxed(),
        Attitudes::Level(tilt) => (-tilt..=tilt, -tilt..=tilt, -PI..PI)
            .prop_map(|(r, p, h)| ins_core::Euler::new(r, p, h).to_quaternion())
            .boxed(),
    }
}

/// A navigation state anywhere ([`geodetic`]), NED speed up to `max_speed_mps`, attitudes as asked, at
/// [`epoch`]. `C_b^e = C_n^e C_b^n`.
pub fn nav_state(max_speed_mps: f64, att: Attitudes) -> impl Strategy<Value = NavState> {
    (geodetic(), velocity_ned(max_speed_mps), attitudes(att)).prop_map(|(g, v_n, q_bn)| {
        let q_ne = earth::q_ne(g.lat_rad, g.lon_rad);
        NavState { time: epoch(), pos_e_m: g.to_ecef(), vel_e_mps: q_ne * v_n, att_be: q_ne * q_bn }
    })
}

/// An IMU sample interval, s: `nominal_dt_s` times `1 + u`, `u` uniform in `[-jitter, jitter]`.
pub fn interval_s(nominal_dt_s: f64, jitter: f64) -> impl Strategy<Value = f64> {
    (-jitter..=jitter).prop_map(move |u| nominal_dt_s * (1.0 + u))
}

/// A run of `n` IMU samples, back to back from [`epoch`], intervals from [`interval_s`] (whole
/// nanoseconds), body rates up to `max_rate_radps` per axis and specific force up to `max_accel_mps2` per
/// axis around 1 g downward-pointing gravity reaction (`f = [0, 0, -9.81] + a`).
pub fn imu_samples(
    n: usize,
    nominal_dt_s: f64,
    jitter: f64,
    max_rate_radps: f64,
    max_accel_mps2: f64,
) -> impl Strategy<Value = Vec<ImuSample>> {
    prop::collection::vec((interval_s(nominal_dt_s, jitter), vector3(max_rate_radps), vector3(max_accel_mps2)), n)
        .prop_map(|steps| {
            let mut t = epoch();
            steps
                .into_iter()
                .filter_map(|(dt, w, a)| {
                    let dns = (dt * 1e9).round() as i64;
                    t = t.add_nanos(dns);
                    let dt_s = dns as f64 * 1e-9;
                    let f = Vector3::new(0.0, 0.0, -earth::GAMMA_E_MPS2) + a;
                    ImuSample::new(t, dt_s, w * dt_s, f * dt_s).ok()
                })
                .collect()
        })
}

/// The layout's prior standard deviations, state by state.
pub fn prior_sigmas(layout: &StateLayout) -> Vec<f64> {
    layout.slots().iter().flat_map(|s| s.block.prior_sigma()).collect()
}

/// An error-state vector of the layout: each state uniform within `n_sigma` of its prior sigma.
pub fn error_state(layout: &StateLayout, n_sigma: f64) -> impl Strategy<Value = DVector<f64>> {
    let sig = prior_sigmas(layout);
    prop::collection::vec(-n_sigma..=n_sigma, sig.len())
        .prop_map(move |u| DVector::from_iterator(sig.len(), u.iter().zip(&sig).map(|(u, s)| u * s)))
}

/// A symmetric positive-definite covariance of the layout: the prior sigmas on the diagonal and random
/// correlations, `P = D C D` with `C` the correlation matrix of `A A^T + n I` (`A` uniform in [-1, 1]), so
/// correlations stay below about 0.5 and the condition number is bounded by the sigmas' spread.
pub fn covariance(layout: &StateLayout) -> impl Strategy<Value = DMatrix<f64>> {
    let sig = prior_sigmas(layout);
    let n = sig.len();
    prop::collection::vec(-1.0..=1.0f64, n * n).prop_map(move |a| {
        let a = DMatrix::from_vec(n, n, a);
        let s = &a * a.transpose() + DMatrix::identity(n, n) * n as f64;
        DMatrix::from_fn(n, n, |i, j| s[(i, j)] / (s[(i, i)] * s[(j, j)]).sqrt() * sig[i] * sig[j])
    })
}

/// Satellites around a receiver.
#[derive(Clone, Debug, PartialEq)]
pub struct SatelliteGeometry {
    /// The receiver, ECEF, m.
    pub receiver_e_m: Vector3<f64>,
    /// The satellites, ECEF, m, each above the mask seen from the receiver.
    pub satellites_e_m: Vec<Vector3<f64>>,
    /// Their elevations, rad (same order).
    pub elevations_rad: Vec<f64>,
}

/// GPS orbit radius, m (semi-major axis 26 560 km).
pub const GPS_ORBIT_RADIUS_M: f64 = 26_560e3;

/// `count` satellites (range given) at GPS orbit radius, each at an elevation above `mask_rad` and any
/// azimuth as seen from a receiver drawn by [`geodetic`] (capped at 20 km height: above that the Earth no
/// longer hides anything and the mask means little).
pub fn satellite_geometry(
    mask_rad: f64,
    count: std::ops::RangeInclusive<usize>,
) -> impl Strategy<Value = SatelliteGeometry> {
    let rx = geodetic().prop_map(|g| Geodetic { height_m: g.height_m.min(20e3), ..g });
    (rx, prop::collection::vec((mask_rad..FRAC_PI_2, -PI..PI), count)).prop_map(|(g, sats)| {
        let r = g.to_ecef();
        let c = earth::c_ne(g.lat_rad, g.lon_rad);
        let mut out = SatelliteGeometry { receiver_e_m: r, satellites_e_m: Vec::new(), elevations_rad: Vec::new() };
        for (el, az) in sats {
            let u = c * Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), -el.sin());
            // |r + rho u| = R: rho = -r.u + sqrt((r.u)^2 - |r|^2 + R^2).
            let ru = r.dot(&u);
            let rho = -ru + (ru * ru - r.norm_squared() + GPS_ORBIT_RADIUS_M * GPS_ORBIT_RADIUS_M).sqrt();
            out.satellites_e_m.push(r + u * rho);
            out.elevations_rad.push(el);
        }
        out
    })
}

/// A check point of the layout: a [`nav_state`], raw rates up to `max_rate_radps` per axis and specific
/// force around 1 g (+-5 m/s^2 per axis), a compensation with random biases (10 deg/h-class gyro, 50 mg
/// accelerometer; matrices zero, see [`crate::check_block`]) and parameter estimates (lever arm within
/// 3 m, odometer scale within 5 %, time offset within 10 ms). User blocks' values are left to the caller.
pub fn check_point(
    layout: StateLayout,
    max_speed_mps: f64,
    att: Attitudes,
    max_rate_radps: f64,
) -> impl Strategy<Value = CheckPoint> {
    (
        nav_state(max_speed_mps, att),
        vector3(max_rate_radps),
        vector3(5.0),
        vector3(5e-5),
        vector3(0.5),
        vector3(3.0),
        -0.05..=0.05f64,
        -0.01..=0.01f64,
    )
        .prop_map(move |(nav, w, a, bg, ba, l, s, dt)| {
            let mut p = CheckPoint::new(nav, layout.clone());
            p.raw_omega_ib_b_radps = w + bg;
            p.raw_f_ib_b_mps2 = Vector3::new(0.0, 0.0, -earth::GAMMA_E_MPS2) + a + ba;
            // Finite biases and zero matrices: `new` cannot fail.
            p.compensation = ImuCompensation::new(bg, ba, Matrix3::zeros(), Matrix3::zeros()).unwrap_or_default();
            p.aux.lever_arm_b_m = l;
            p.aux.odometer_scale = s;
            p.aux.time_offset_s = dt;
            p
        })
}
