//! ECEF strapdown mechanization from increments (Groves 2nd ed. section 5.5 and 5.5.4; Savage,
//! Strapdown Analytics, ch. 7 for the coning and sculling terms).

use nalgebra::{UnitQuaternion, Vector3};

use crate::attitude::Euler;
use crate::earth::{self, Geodetic, OMEGA_IE_RADPS};
use crate::frames::{Body, Ecef, Ned, Rot};
use crate::{Error, GpsTime, ImuSample};

/// How far the start of a sample may sit from the state's time before [`Mechanizer::step`] calls it a
/// discontinuity, s: 2 ms or half the sample interval, whichever is larger. Real time tags jitter by a few
/// per cent of the interval; more than half an interval is a lost or duplicated sample.
pub fn continuity_tolerance_s(dt_s: f64) -> f64 {
    (0.5 * dt_s).max(2e-3)
}

/// The navigation solution at one instant, in ECEF.
///
/// With the `serde` feature the fields are written by name; vectors as `[x, y, z]` and the attitude as
/// nalgebra writes a quaternion, `[i, j, k, w]` (vector part first, scalar last). Reading checks the state
/// as [`NavState::validate`] does (finite, physically possible, unit quaternion to 1e-6).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "NavStateFields"))]
pub struct NavState {
    /// Time of validity.
    pub time: GpsTime,
    /// Position of the IMU in ECEF, m.
    pub pos_e_m: Vector3<f64>,
    /// Velocity of the IMU against the Earth, resolved in ECEF, m/s.
    pub vel_e_mps: Vector3<f64>,
    /// Attitude: the rotation taking body (FRD) components to ECEF components, `C_b^e`.
    pub att_be: UnitQuaternion<f64>,
}

/// The fields of a [`NavState`] as read, before [`NavState::validate`].
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct NavStateFields {
    time: GpsTime,
    pos_e_m: Vector3<f64>,
    vel_e_mps: Vector3<f64>,
    att_be: UnitQuaternion<f64>,
}

#[cfg(feature = "serde")]
impl TryFrom<NavStateFields> for NavState {
    type Error = Error;
    fn try_from(f: NavStateFields) -> Result<Self, Error> {
        let s = NavState { time: f.time, pos_e_m: f.pos_e_m, vel_e_mps: f.vel_e_mps, att_be: f.att_be };
        s.validate()?;
        Ok(s)
    }
}

impl NavState {
    /// A state from geodetic position, NED velocity (m/s) and Euler attitude against NED.
    pub fn from_geodetic(time: GpsTime, pos: &Geodetic, vel_ned_mps: &Vector3<f64>, att: &Euler) -> Self {
        let q_ne = earth::q_ne(pos.lat_rad, pos.lon_rad);
        Self {
            time,
            pos_e_m: earth::geodetic_to_ecef(pos),
            vel_e_mps: q_ne * vel_ned_mps,
            att_be: q_ne * att.to_quaternion(),
        }
    }

    /// The IMU's acceleration against the Earth, resolved in ECEF, m/s^2, for the specific force `f_ib_b_mps2`
    /// (body, compensated): the navigation equation `a = C_b^e f + g(r) - 2 w_ie x v` (Groves 2nd ed.
    /// eq. 5.36), with `g` the J2 gravity of [`earth::gravity_ecef`]. The rate of [`NavState::vel_e_mps`].
    pub fn acceleration_e_mps2(&self, f_ib_b_mps2: &Vector3<f64>) -> Vector3<f64> {
        self.att_be * f_ib_b_mps2 + earth::gravity_ecef(&self.pos_e_m)
            - 2.0 * earth::omega_ie_e().cross(&self.vel_e_mps)
    }

    /// The velocity against the Earth of a point fixed to the body at `lever_b_m` (body FRD, m) from the IMU,
    /// resolved in ECEF, m/s, for the body rate `omega_ib_b_radps` (compensated, rad/s):
    /// `v + C_b^e (w_ib x l) - w_ie x (C_b^e l)` (an antenna or a wheel).
    pub fn point_velocity_e_mps(&self, lever_b_m: &Vector3<f64>, omega_ib_b_radps: &Vector3<f64>) -> Vector3<f64> {
        let cl = self.att_be * lever_b_m;
        self.vel_e_mps + self.att_be * omega_ib_b_radps.cross(lever_b_m) - earth::omega_ie_e().cross(&cl)
    }

    /// Geodetic position.
    pub fn geodetic(&self) -> Geodetic {
        earth::ecef_to_geodetic(&self.pos_e_m)
    }

    /// The rotation NED -> ECEF at the current position, as a unit quaternion.
    pub fn q_ne(&self) -> UnitQuaternion<f64> {
        let g = self.geodetic();
        earth::q_ne(g.lat_rad, g.lon_rad)
    }

    /// Velocity in NED at the current position, m/s.
    pub fn vel_ned_mps(&self) -> Vector3<f64> {
        self.q_ne().inverse() * self.vel_e_mps
    }

    /// Body-to-NED attitude quaternion at the current position.
    pub fn att_bn(&self) -> UnitQuaternion<f64> {
        self.q_ne().inverse() * self.att_be
    }

    /// Roll, pitch and heading against the local NED frame.
    pub fn euler(&self) -> Euler {
        Euler::from_quaternion(&self.att_bn())
    }

    /// The body-to-ECEF rotation, frame-tagged.
    pub fn rot_body_to_ecef(&self) -> Rot<Body, Ecef> {
        Rot::assume_from_to(self.att_be)
    }

    /// The body-to-NED rotation, frame-tagged.
    pub fn rot_body_to_ned(&self) -> Rot<Body, Ned> {
        Rot::assume_from_to(self.att_bn())
    }

    /// Check that every number is finite and the attitude is a unit quaternion.
    pub fn validate(&self) -> Result<(), Error> {
        for (q, v) in [("position", &self.pos_e_m), ("velocity", &self.vel_e_mps)] {
            for x in v.iter() {
                if !x.is_finite() {
                    return Err(Error::NonFinite { quantity: q, value: *x });
                }
            }
        }
        // Physically absurd but finite values are refused too: further from the Earth's centre than
        // 1e9 m (beyond the Moon), faster than 1e5 m/s (12 x orbital speed).
        let r = self.pos_e_m.norm();
        if r > 1.0e9 {
            return Err(Error::OutOfRange { quantity: "distance from the Earth's centre [m]", value: r });
        }
        let v = self.vel_e_mps.norm();
        if v > 1.0e5 {
            return Err(Error::OutOfRange { quantity: "speed [m/s]", value: v });
        }
        let n = self.att_be.quaternion().norm();
        if !n.is_finite() || (n - 1.0).abs() > 1e-6 {
            return Err(Error::OutOfRange { quantity: "attitude quaternion norm", value: n });
        }
        Ok(())
    }
}

/// Which compensation terms the attitude and velocity updates include.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compensation {
    /// Two-sample (previous-interval) coning and sculling plus the rotation term (the default).
    TwoSample,
    /// Rotation term only (`0.5 dtheta x dv`), no coning or sculling: for comparison tests.
    None,
}

/// The strapdown integrator: holds the navigation state and the previous sample that the coning and
/// sculling corrections need.
#[derive(Clone, Debug)]
pub struct Mechanizer {
    state: NavState,
    prev: Option<(Vector3<f64>, Vector3<f64>, f64)>,
    compensation: Compensation,
}

impl Mechanizer {
    /// A mechanizer starting from `state`, with two-sample coning and sculling.
    pub fn new(state: NavState) -> Result<Self, Error> {
        state.validate()?;
        Ok(Self { state, prev: None, compensation: Compensation::TwoSample })
    }

    /// Choose the compensation terms.
    pub fn with_compensation(mut self, c: Compensation) -> Self {
        self.compensation = c;
        self
    }

    /// The current navigation state.
    pub fn state(&self) -> &NavState {
        &self.state
    }

    /// Replace the navigation state (closed-loop corrections, resets). The time may not change; the
    /// coning/sculling history is kept, since the sensor motion has not changed.
    pub fn correct(&mut self, corrected: NavState) -> Result<(), Error> {
        corrected.validate()?;
        if corrected.time != self.state.time {
            return Err(Error::TimeBackwards { state: self.state.time, sample_end: corrected.time });
        }
        self.state = corrected;
        Ok(())
    }

    /// Restart from a new state at any time, forgetting the coning/sculling history (after a data gap).
    pub fn reset(&mut self, state: NavState) -> Result<(), Error> {
        state.validate()?;
        self.state = state;
        self.prev = None;
        Ok(())
    }

    /// Integrate one sample. The sample must start where the state is (within
    /// [`continuity_tolerance_s`]) and end after it. On error the state is unchanged.
    pub fn step(&mut self, s: &ImuSample) -> Result<(), Error> {
        s.validate()?;
        if s.t_end <= self.state.time {
            return Err(Error::TimeBackwards { state: self.state.time, sample_end: s.t_end });
        }
        let gap_s = s.t_start().seconds_since(self.state.time);
        if gap_s.abs() > continuity_tolerance_s(s.dt_s) {
            return Err(Error::Discontinuity { state: self.state.time, sample_start: s.t_start(), gap_s });
        }
        // The interval actually integrated is the state's time to the sample end; the sample's increments
        // are spread over it (time-tag jitter below the tolerance is absorbed here).
        let dt = s.t_end.seconds_since(self.state.time);
        let next = self.propagate(s, dt);
        self.prev = Some((s.dtheta_rad, s.dv_mps, s.dt_s));
        self.state = next;
        Ok(())
    }

    /// Integrate a sample up to `epoch` only, if the epoch falls inside it, and return the rest of the sample
    /// (to be stepped after the filter update at the epoch). If the sample ends at or before the epoch, it is
    /// stepped whole and `None` is returned.
    pub fn step_until(&mut self, s: &ImuSample, epoch: GpsTime) -> Result<Option<ImuSample>, Error> {
        if s.t_end <= epoch || s.t_start() >= epoch {
            self.step(s)?;
            return Ok(None);
        }
        if epoch <= self.state.time {
            return Err(Error::TimeBackwards { state: self.state.time, sample_end: epoch });
        }
        let (a, b) = s.split_at(epoch)?;
        self.step(&a)?;
        Ok(Some(b))
    }

    fn propagate(&self, s: &ImuSample, dt: f64) -> NavState {
        let st = &self.state;
        let dth = s.dtheta_rad;
        let dv = s.dv_mps;
        // Coning and sculling from the previous sample, scaled to this sample's length so that unequal
        // intervals see the same rates (Savage eq. 7.1.1.1-11 and 7.2.2.2.2-15, two-sample form).
        let (alpha, dv_b) = match (self.compensation, self.prev) {
            (Compensation::TwoSample, Some((pth, pdv, pdt))) => {
                let k = s.dt_s / pdt;
                let pth = pth * k;
                let pdv = pdv * k;
                let alpha = dth + pth.cross(&dth) / 12.0;
                let scul = (pth.cross(&dv) + pdv.cross(&dth)) / 12.0;
                (alpha, dv + 0.5 * dth.cross(&dv) + scul)
            }
            _ => (dth, dv + 0.5 * dth.cross(&dv)),
        };
        let w = OMEGA_IE_RADPS;
        // Attitude: body rotation against inertial space, then the Earth's rotation over dt (Groves eq. 5.73).
        let q_earth = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -w * dt);
        let mut att = q_earth * st.att_be * UnitQuaternion::from_scaled_axis(alpha);
        att.renormalize_fast();
        // Specific-force increment in ECEF, with the Earth-rotation term over the interval (Groves eq. 5.84).
        let dv_rot = st.att_be * dv_b;
        let omega = earth::omega_ie_e();
        let dv_e = dv_rot - 0.5 * dt * omega.cross(&(st.att_be * dv));
        // Gravity and Coriolis at the interval's midpoint (predictor for velocity and position).
        let g0 = earth::gravity_ecef(&st.pos_e_m);
        let v_mid = st.vel_e_mps + 0.5 * (dv_e + (g0 - 2.0 * omega.cross(&st.vel_e_mps)) * dt);
        let r_mid = st.pos_e_m + 0.5 * dt * v_mid;
        let g_mid = earth::gravity_ecef(&r_mid);
        let vel = st.vel_e_mps + dv_e + (g_mid - 2.0 * omega.cross(&v_mid)) * dt;
        let pos = st.pos_e_m + 0.5 * dt * (st.vel_e_mps + vel);
        NavState { time: s.t_end, pos_e_m: pos, vel_e_mps: vel, att_be: att }
    }
}
