//! Land-vehicle trajectories with exact truth at any time.
//!
//! A [`LandVehicle`] moves in the tangent plane (NED) of a fixed geodetic origin, which is fixed to the Earth,
//! so the truth is an exact ECEF trajectory. Speed `s(t)`, heading `psi(t)` and pitch `theta(t)` (the road
//! grade) are sums of smooth "bumps": a change of `A` over `[t0, t0 + T]` with rate
//! `A / T * (1 - cos(2 pi tau / T))`, whose rate and rate of rate are continuous, so the quantity itself is C2
//! and the specific force and angular rate the IMU senses are C1. Roll is zero (the body is not banked).
//! Velocity in NED is `s [cos(theta) cos(psi), cos(theta) sin(psi), -sin(theta)]`, always along body x, so a
//! non-holonomic constraint holds exactly. Position is the integral of that velocity, evaluated by 8-point
//! Gauss-Legendre quadrature between knots that include every bump boundary and every whole second, so each
//! piece is analytic and the quadrature is exact to rounding (about 1e-12 m per piece).
//!
//! Over a few kilometres the tangent plane departs from the local level by distance / Earth radius (0.5 mrad
//! at 3 km) and rises above the ellipsoid by `d^2 / 2R` (0.7 m at 3 km); the route generator keeps the drive
//! within [`DriveSpec::max_radius_m`] of the origin.

use std::f64::consts::{PI, TAU};

use ins_core::earth::{self, Geodetic};
use ins_core::truth::{Trajectory, TruthPoint};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{Error, check};

/// A smooth change of a quantity by `amount` over `[start_s, start_s + duration_s]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bump {
    /// Start, s since the trajectory's start.
    pub start_s: f64,
    /// Length, s (> 0).
    pub duration_s: f64,
    /// Total change (unit of the channel: m/s for speed, rad for heading and pitch).
    pub amount: f64,
}

impl Bump {
    fn end_s(&self) -> f64 {
        self.start_s + self.duration_s
    }
    /// Change accumulated by time `t_s` (0 before, `amount` after).
    fn integral(&self, t_s: f64) -> f64 {
        let tau = t_s - self.start_s;
        if tau <= 0.0 {
            0.0
        } else if tau >= self.duration_s {
            self.amount
        } else {
            let u = tau / self.duration_s;
            self.amount * (u - (TAU * u).sin() / TAU)
        }
    }
    fn rate(&self, t_s: f64) -> f64 {
        let tau = t_s - self.start_s;
        if tau <= 0.0 || tau >= self.duration_s {
            0.0
        } else {
            self.amount / self.duration_s * (1.0 - (TAU * tau / self.duration_s).cos())
        }
    }
}

/// One profile (speed, heading or pitch): an initial value plus non-overlapping bumps in time order.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Channel {
    initial: f64,
    bumps: Vec<Bump>,
    prefix: Vec<f64>,
}

impl Channel {
    /// A channel from its initial value and bumps; the bumps are sorted and must not overlap.
    pub fn new(initial: f64, mut bumps: Vec<Bump>) -> Result<Self, Error> {
        check("channel initial value", initial, -1e9, 1e9)?;
        bumps.sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
        let mut prefix = Vec::with_capacity(bumps.len() + 1);
        prefix.push(0.0);
        let mut prev_end = f64::NEG_INFINITY;
        for b in &bumps {
            check("bump start [s]", b.start_s, -1e9, 1e9)?;
            check("bump duration [s]", b.duration_s, 1e-3, 1e6)?;
            check("bump amount", b.amount, -1e6, 1e6)?;
            if b.start_s < prev_end - 1e-9 {
                return Err(Error::BadConfig {
                    quantity: "bump start [s]",
                    value: b.start_s,
                    reason: "overlaps the previous bump",
                });
            }
            prev_end = b.end_s();
            prefix.push(prefix.last().copied().unwrap_or(0.0) + b.amount);
        }
        Ok(Self { initial, bumps, prefix })
    }

    fn active(&self, t_s: f64) -> Option<usize> {
        let n = self.bumps.partition_point(|b| b.start_s <= t_s);
        n.checked_sub(1)
    }

    /// Value at `t_s`.
    pub fn value(&self, t_s: f64) -> f64 {
        match self.active(t_s) {
            None => self.initial,
            Some(i) => self.initial + self.prefix[i] + self.bumps[i].integral(t_s),
        }
    }

    /// Time derivative at `t_s`.
    pub fn rate(&self, t_s: f64) -> f64 {
        self.active(t_s).map_or(0.0, |i| self.bumps[i].rate(t_s))
    }

    /// The bumps, in time order.
    pub fn bumps(&self) -> &[Bump] {
        &self.bumps
    }
}

// 8-point Gauss-Legendre nodes and weights on [-1, 1] (Abramowitz & Stegun table 25.4).
const GL_X: [f64; 4] =
    [0.183_434_642_495_649_8, 0.525_532_409_916_329, 0.796_666_477_413_626_7, 0.960_289_856_497_536_2];
const GL_W: [f64; 4] =
    [0.362_683_783_378_362, 0.313_706_645_877_887_3, 0.222_381_034_453_374_5, 0.101_228_536_290_376_3];

/// A land vehicle in the tangent plane of `origin`: exact truth at any time (see the module doc).
#[derive(Clone, Debug)]
pub struct LandVehicle {
    origin: Geodetic,
    r0_e_m: Vector3<f64>,
    c_ne: Matrix3<f64>,
    q_ne: UnitQuaternion<f64>,
    speed: Channel,
    heading: Channel,
    pitch: Channel,
    knots: Vec<f64>,
    knot_pos: Vec<Vector3<f64>>,
    first_motion_s: f64,
    duration_s: f64,
}

impl LandVehicle {
    /// A vehicle from its three profiles (speed m/s, heading rad, pitch rad). Truth is tabulated for
    /// `[0, duration_s]` and computed by quadrature beyond it. Fails if the speed goes negative.
    pub fn new(
        origin: Geodetic,
        speed: Channel,
        heading: Channel,
        pitch: Channel,
        duration_s: f64,
    ) -> Result<Self, Error> {
        check("duration [s]", duration_s, 1.0, 1e7)?;
        check("origin latitude [rad]", origin.lat_rad, -1.5, 1.5)?;
        let mut knots: Vec<f64> = (0..=duration_s.ceil() as usize).map(|k| k as f64).collect();
        for ch in [&speed, &heading, &pitch] {
            for b in ch.bumps() {
                for t in [b.start_s, b.end_s()] {
                    if t > 0.0 && t < duration_s.ceil() {
                        knots.push(t);
                    }
                }
            }
        }
        knots.sort_by(f64::total_cmp);
        knots.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let c_ne = earth::c_ne(origin.lat_rad, origin.lon_rad);
        let mut lv = Self {
            origin,
            r0_e_m: earth::geodetic_to_ecef(&origin),
            c_ne,
            q_ne: UnitQuaternion::from_matrix(&c_ne),
            speed,
            heading,
            pitch,
            knots: Vec::new(),
            knot_pos: Vec::new(),
            first_motion_s: 0.0,
            duration_s,
        };
        // Speed minima sit at bump ends and where the speed channel is flat: checking every knot and
        // mid-knot is enough because a bump is monotone.
        for &t in &knots {
            let s = lv.speed.value(t);
            if s < -1e-9 {
                return Err(Error::BadConfig {
                    quantity: "speed [m/s]",
                    value: s,
                    reason: "negative speed in the profile",
                });
            }
        }
        let mut pos = Vec::with_capacity(knots.len());
        let mut p = Vector3::zeros();
        pos.push(p);
        for w in knots.windows(2) {
            p += lv.integrate_piece(w[0], w[1]);
            pos.push(p);
        }
        lv.first_motion_s = lv.speed.bumps().iter().find(|b| b.amount > 0.0).map_or(f64::INFINITY, |b| b.start_s);
        if lv.speed.value(0.0) > 0.0 {
            lv.first_motion_s = 0.0;
        }
        lv.knots = knots;
        lv.knot_pos = pos;
        Ok(lv)
    }

    /// The tangent-plane origin (the position at t = 0).
    pub fn origin(&self) -> Geodetic {
        self.origin
    }

    /// Time of first motion, s (0 if moving at the start, infinite if it never moves).
    pub fn first_motion_s(&self) -> f64 {
        self.first_motion_s
    }

    /// Tabulated length, s.
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// The speed profile (m/s).
    pub fn speed(&self) -> &Channel {
        &self.speed
    }

    /// The heading profile (rad, against the tangent plane's north).
    pub fn heading(&self) -> &Channel {
        &self.heading
    }

    /// The pitch (grade) profile (rad).
    pub fn pitch(&self) -> &Channel {
        &self.pitch
    }

    fn vel_t(&self, t: f64) -> Vector3<f64> {
        let s = self.speed.value(t);
        let (sp, cp) = self.heading.value(t).sin_cos();
        let (st, ct) = self.pitch.value(t).sin_cos();
        Vector3::new(s * ct * cp, s * ct * sp, -s * st)
    }

    fn integrate_piece(&self, a: f64, b: f64) -> Vector3<f64> {
        let m = 0.5 * (a + b);
        let h = 0.5 * (b - a);
        let mut acc = Vector3::zeros();
        for k in 0..4 {
            acc += (self.vel_t(m - h * GL_X[k]) + self.vel_t(m + h * GL_X[k])) * GL_W[k];
        }
        acc * h
    }

    /// Tangent-plane NED position at `t_s`, m.
    pub fn position_ned_m(&self, t_s: f64) -> Vector3<f64> {
        if t_s <= 0.0 {
            return -self.integrate_span(t_s, 0.0);
        }
        let i = self.knots.partition_point(|&k| k <= t_s).saturating_sub(1);
        let k = self.knots[i];
        if i + 1 < self.knots.len() {
            self.knot_pos[i] + self.integrate_piece(k, t_s)
        } else {
            self.knot_pos[i] + self.integrate_span(k, t_s)
        }
    }

    fn integrate_span(&self, a: f64, b: f64) -> Vector3<f64> {
        let n = ((b - a).abs().ceil() as usize).max(1);
        let h = (b - a) / n as f64;
        (0..n).map(|j| self.integrate_piece(a + j as f64 * h, a + (j + 1) as f64 * h)).sum()
    }
}

impl Trajectory for LandVehicle {
    fn at(&self, t_s: f64) -> TruthPoint {
        let s = self.speed.value(t_s);
        let ds = self.speed.rate(t_s);
        let psi = self.heading.value(t_s);
        let dpsi = self.heading.rate(t_s);
        let th = self.pitch.value(t_s);
        let dth = self.pitch.rate(t_s);
        let (sp, cp) = psi.sin_cos();
        let (st, ct) = th.sin_cos();
        let u = Vector3::new(ct * cp, ct * sp, -st);
        let du = Vector3::new(-dth * st * cp - dpsi * ct * sp, -dth * st * sp + dpsi * ct * cp, -dth * ct);
        let p_t = self.position_ned_m(t_s);
        let q_bn = UnitQuaternion::from_euler_angles(0.0, th, psi);
        TruthPoint {
            pos_e_m: self.r0_e_m + self.c_ne * p_t,
            vel_e_mps: self.c_ne * (u * s),
            acc_e_mps2: self.c_ne * (u * ds + du * s),
            att_be: self.q_ne * q_bn,
            // Euler rates to body rates, roll zero (Groves eq. 2.58 inverted).
            omega_eb_b_radps: Vector3::new(-dpsi * st, dth, dpsi * ct),
        }
    }
}

/// How to generate a drive: the paper's "medium dynamics" (turns of 90 degrees or more every 30 s) and "low
/// dynamics" (every 2 minutes or so), with a stationary start, speed changes and gentle grades.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveSpec {
    /// Start point.
    pub origin: Geodetic,
    /// Heading at the start, rad.
    pub heading0_rad: f64,
    /// Time at rest before the first motion, s.
    pub stationary_s: f64,
    /// Total length, s.
    pub duration_s: f64,
    /// Mean time from one turn to the next, s.
    pub turn_interval_s: f64,
    /// Random spread of the turn interval (uniform, +-), s.
    pub turn_interval_jitter_s: f64,
    /// Cruise speeds are drawn uniformly from this range, m/s.
    pub cruise_speed_mps: (f64, f64),
    /// Speed through a 90-degree turn, m/s (half of it through a U-turn).
    pub turn_speed_mps: f64,
    /// Share of turns that are U-turns (180 degrees) rather than 90.
    pub u_turn_fraction: f64,
    /// Largest road grade, rad.
    pub max_grade_rad: f64,
    /// When the estimated distance from the origin exceeds this, turns head back towards it, m.
    pub max_radius_m: f64,
}

impl DriveSpec {
    /// The paper's medium-dynamics runs: turns every 30 s or so, urban speeds (8 to 14 m/s), 20 minutes.
    pub fn medium_dynamics() -> Self {
        Self {
            origin: Geodetic::from_degrees(51.0800, -114.1300, 1100.0),
            heading0_rad: 0.3,
            stationary_s: 60.0,
            duration_s: 1200.0,
            turn_interval_s: 30.0,
            turn_interval_jitter_s: 4.0,
            cruise_speed_mps: (8.0, 14.0),
            turn_speed_mps: 6.0,
            u_turn_fraction: 0.15,
            max_grade_rad: 0.03,
            max_radius_m: 800.0,
        }
    }

    /// The paper's low-dynamics runs: turns every 2 minutes or so, road speeds (15 to 22 m/s), 30 minutes.
    pub fn low_dynamics() -> Self {
        Self {
            turn_interval_s: 120.0,
            turn_interval_jitter_s: 15.0,
            cruise_speed_mps: (15.0, 22.0),
            turn_speed_mps: 8.0,
            u_turn_fraction: 0.1,
            max_grade_rad: 0.04,
            max_radius_m: 2500.0,
            duration_s: 1800.0,
            ..Self::medium_dynamics()
        }
    }

    /// Generate the route, deterministic for a given `seed`.
    pub fn generate(&self, seed: u64) -> Result<LandVehicle, Error> {
        check("stationary time [s]", self.stationary_s, 0.0, 1e6)?;
        check("duration [s]", self.duration_s, self.stationary_s + 1.0, 1e7)?;
        check("turn interval [s]", self.turn_interval_s, 25.0, 1e5)?;
        check("turn interval jitter [s]", self.turn_interval_jitter_s, 0.0, self.turn_interval_s * 0.3)?;
        check("min cruise speed [m/s]", self.cruise_speed_mps.0, 2.0, 60.0)?;
        check("max cruise speed [m/s]", self.cruise_speed_mps.1, self.cruise_speed_mps.0, 60.0)?;
        check("turn speed [m/s]", self.turn_speed_mps, 1.0, self.cruise_speed_mps.0)?;
        check("U-turn fraction", self.u_turn_fraction, 0.0, 1.0)?;
        check("max grade [rad]", self.max_grade_rad, 0.0, 0.2)?;
        check("max radius [m]", self.max_radius_m, 100.0, 1e6)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut speed_b = Vec::new();
        let mut head_b = Vec::new();
        let mut pitch_b = Vec::new();
        // Launch: 0 to cruise in 10 s (peak acceleration 2 * v / 10 s, 1.6 to 2.8 m/s^2).
        let mut t = self.stationary_s;
        let mut v = rng.random_range(self.cruise_speed_mps.0..=self.cruise_speed_mps.1);
        speed_b.push(Bump { start_s: t, duration_s: 10.0, amount: v });
        t += 10.0;
        let mut psi = self.heading0_rad;
        let mut pos = (v * 5.0 * psi.cos(), v * 5.0 * psi.sin());
        let mut grade = 0.0;
        let end = self.duration_s;
        loop {
            let interval = self.turn_interval_s + rng.random_range(-1.0..=1.0) * self.turn_interval_jitter_s;
            let u_turn = rng.random_bool(self.u_turn_fraction);
            let (angle, turn_v, turn_t) =
                if u_turn { (PI, 0.5 * self.turn_speed_mps, 12.0) } else { (0.5 * PI, self.turn_speed_mps, 8.0) };
            // straight: cruise, maybe a grade change in the middle, then slow down (4 s), turn, speed up (6 s).
            let straight = (interval - turn_t - 10.0).max(5.0);
            let t_turn = t + straight + 4.0;
            if t_turn + turn_t + 6.0 > end {
                break;
            }
            if straight > 12.0 && rng.random_bool(0.6) {
                let target = rng.random_range(-1.0..=1.0) * self.max_grade_rad;
                pitch_b.push(Bump { start_s: t + 0.5 * straight - 5.0, duration_s: 10.0, amount: target - grade });
                grade = target;
            }
            pos.0 += v * straight * psi.cos();
            pos.1 += v * straight * psi.sin();
            speed_b.push(Bump { start_s: t + straight, duration_s: 4.0, amount: turn_v - v });
            // Which way: random, unless far out, then whichever heads back towards the origin.
            let mut sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let r = (pos.0 * pos.0 + pos.1 * pos.1).sqrt();
            if r > self.max_radius_m {
                let home = (-pos.1).atan2(-pos.0);
                let score = |s: f64| (psi + s * angle - home).cos();
                // If neither 90-degree turn points home, the better one does at the next corner.
                sign = if score(1.0) >= score(-1.0) { 1.0 } else { -1.0 };
            }
            head_b.push(Bump { start_s: t_turn, duration_s: turn_t, amount: sign * angle });
            psi += sign * angle;
            let new_v = rng.random_range(self.cruise_speed_mps.0..=self.cruise_speed_mps.1);
            speed_b.push(Bump { start_s: t_turn + turn_t, duration_s: 6.0, amount: new_v - turn_v });
            v = new_v;
            pos.0 += v * 3.0 * psi.cos();
            pos.1 += v * 3.0 * psi.sin();
            t = t_turn + turn_t + 6.0;
        }
        LandVehicle::new(
            self.origin,
            Channel::new(0.0, speed_b)?,
            Channel::new(self.heading0_rad, head_b)?,
            Channel::new(0.0, pitch_b)?,
            self.duration_s,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ins_core::truth::exact_increments;
    use ins_core::{GpsTime, ImuSample, Mechanizer, NavState};

    fn md() -> LandVehicle {
        DriveSpec::medium_dynamics().generate(7).unwrap()
    }

    #[test]
    fn velocity_and_acceleration_are_derivatives() {
        let lv = md();
        let h = 1e-3;
        for k in 0..400 {
            let t = 3.0 * k as f64 + 0.37;
            let a = lv.at(t - h);
            let b = lv.at(t + h);
            let c = lv.at(t);
            // Central differences: error h^2/6 * third derivative (< 1 m/s^4 here) -> < 1e-6.
            assert!(((b.pos_e_m - a.pos_e_m) / (2.0 * h) - c.vel_e_mps).norm() < 1e-6, "vel at {t}");
            assert!(((b.vel_e_mps - a.vel_e_mps) / (2.0 * h) - c.acc_e_mps2).norm() < 1e-5, "acc at {t}");
            let dq = a.att_be.inverse() * b.att_be;
            assert!((dq.scaled_axis() / (2.0 * h) - c.omega_eb_b_radps).norm() < 1e-6, "omega at {t}");
            // Non-holonomic: velocity is along body x.
            let vb = c.att_be.inverse() * c.vel_e_mps;
            assert!(vb.y.abs() < 1e-9 && vb.z.abs() < 1e-9);
        }
    }

    #[test]
    fn the_routes_have_the_paper_dynamics() {
        for (spec, interval) in [(DriveSpec::medium_dynamics(), 30.0), (DriveSpec::low_dynamics(), 120.0)] {
            let lv = spec.generate(3).unwrap();
            let turns = lv.heading().bumps();
            assert!(turns.iter().all(|b| b.amount.abs() >= 0.5 * PI - 1e-12));
            let mean = (turns.last().unwrap().start_s - turns[0].start_s) / (turns.len() - 1) as f64;
            assert!((mean - interval).abs() < 0.1 * interval, "mean turn interval {mean}");
            assert_eq!(lv.first_motion_s(), spec.stationary_s);
            assert!(lv.at(spec.stationary_s - 1.0).vel_e_mps.norm() == 0.0);
            // Stays near the origin (the homing rule): 3 x the radius allows for the overshoot of one leg.
            for k in 0..(spec.duration_s as usize / 10) {
                let p = lv.position_ned_m(10.0 * k as f64);
                assert!(p.xy().norm() < 3.0 * spec.max_radius_m, "{p}");
            }
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_route() {
        let a = DriveSpec::medium_dynamics().generate(11).unwrap().at(700.0);
        let b = DriveSpec::medium_dynamics().generate(11).unwrap().at(700.0);
        let c = DriveSpec::medium_dynamics().generate(12).unwrap().at(700.0);
        assert_eq!(a, b);
        assert!((a.pos_e_m - c.pos_e_m).norm() > 1.0);
    }

    #[test]
    fn exact_increments_mechanize_back_to_the_truth() {
        let lv = md();
        let t0 = GpsTime::from_week_sow(1300, 300_000.0).unwrap();
        let p0 = lv.at(0.0);
        let mut ins =
            Mechanizer::new(NavState { time: t0, pos_e_m: p0.pos_e_m, vel_e_mps: p0.vel_e_mps, att_be: p0.att_be })
                .unwrap();
        let dt = 0.01;
        let n = 30_000; // 300 s: the start, the launch and 7 turns.
        for k in 0..n {
            let (dth, dv) = exact_increments(&lv, k as f64 * dt, dt, 4);
            ins.step(&ImuSample::new(t0.add_nanos((k as i64 + 1) * 10_000_000), dt, dth, dv).unwrap()).unwrap();
        }
        let tr = lv.at(n as f64 * dt);
        // Two-sample coning/sculling at 100 Hz and the midpoint gravity: millimetres after 300 s of turns.
        let dr = (ins.state().pos_e_m - tr.pos_e_m).norm();
        assert!(dr < 0.01, "position error {dr} m");
        assert!((ins.state().vel_e_mps - tr.vel_e_mps).norm() < 1e-3);
    }
}
