//! GNSS simulation: RTK position and velocity fixes, a GPS constellation from Kepler elements, L1 carrier
//! phases, and a wheel-speed (odometer) sensor.
//!
//! These are this crate's own plain types: gnss-obs had not committed its observation types when this was
//! written. They hold what a real receiver log holds (NovAtel BESTPOS/BESTVEL, RANGE with SATXYZ), so an
//! adapter to the navigator's reader types is a field-by-field copy.
//!
//! Carrier-phase model, per satellite `j` at receive time `t` (GPS time of the receiver clock's truth):
//!
//! ```text
//! phi_j(t) [cycles] = ( rho_j + c (dt_r(t) - dt_s,j(t - tau_j)) ) / lambda + N_j + e_j
//! rho_j = | R3(w_ie tau_j) r_s,j(t - tau_j) - r_ant(t) |,   tau_j = rho_j / c   (iterated light time)
//! ```
//!
//! with `r_s` the satellite's ECEF position at transmit time in the ECEF frame of transmit time, `R3(w tau)`
//! the Earth's rotation during the signal's travel (Sagnac), `N_j` an integer ambiguity fixed while the
//! satellite stays locked, and `e_j` white noise scaled with C/N0. The phase *grows with range*
//! ([`PhaseSign::RangeIncreasing`]; NovAtel's ADR is its negative). Ionosphere, troposphere and multipath are
//! not modelled: over the 1 s to 10 s differences the navigator forms they change by millimetres.

use std::f64::consts::{PI, TAU};

use gnss_obs::SvId;
use ins_core::GpsTime;
use ins_core::earth::{self, GM_M3PS2, OMEGA_IE_RADPS};
use ins_core::truth::Trajectory;
use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::error::{Error, check};

/// Speed of light, m/s.
pub const C_MPS: f64 = 299_792_458.0;
/// GPS L1 frequency, Hz.
pub const L1_HZ: f64 = 1_575.42e6;
/// GPS L1 wavelength, m.
pub const L1_WAVELENGTH_M: f64 = C_MPS / L1_HZ;

/// Almanac-style Kepler elements of one satellite (IS-GPS-200 almanac user algorithm, with the node given
/// as its ECEF longitude at the reference time, so no weekly-epoch sidereal term is needed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeplerElements {
    /// The satellite (system and number).
    pub sv: SvId,
    /// Semi-major axis, m.
    pub semi_major_axis_m: f64,
    /// Eccentricity.
    pub eccentricity: f64,
    /// Inclination, rad.
    pub inclination_rad: f64,
    /// Longitude of the ascending node (ECEF) at the reference time, rad.
    pub node_lon_rad: f64,
    /// Rate of right ascension of the node, rad/s.
    pub node_rate_radps: f64,
    /// Argument of perigee, rad.
    pub arg_perigee_rad: f64,
    /// Mean anomaly at the reference time, rad.
    pub mean_anomaly_rad: f64,
    /// Reference time of the elements.
    pub reference: GpsTime,
    /// Satellite clock offset at the reference time, s.
    pub clock_bias_s: f64,
    /// Satellite clock drift, s/s.
    pub clock_drift_sps: f64,
}

impl KeplerElements {
    /// ECEF position at `t`, m (in the ECEF frame of `t`).
    pub fn position_e_m(&self, t: GpsTime) -> Vector3<f64> {
        let a = self.semi_major_axis_m;
        let e = self.eccentricity;
        let tk = t - self.reference;
        let n0 = (GM_M3PS2 / (a * a * a)).sqrt();
        let m = self.mean_anomaly_rad + n0 * tk;
        let mut ea = m;
        for _ in 0..12 {
            ea -= (ea - e * ea.sin() - m) / (1.0 - e * ea.cos());
        }
        let nu = ((1.0 - e * e).sqrt() * ea.sin()).atan2(ea.cos() - e);
        let u = nu + self.arg_perigee_rad;
        let r = a * (1.0 - e * ea.cos());
        let (xp, yp) = (r * u.cos(), r * u.sin());
        let om = self.node_lon_rad + (self.node_rate_radps - OMEGA_IE_RADPS) * tk;
        let (so, co) = om.sin_cos();
        let (si, ci) = self.inclination_rad.sin_cos();
        Vector3::new(xp * co - yp * ci * so, xp * so + yp * ci * co, yp * si)
    }

    /// ECEF velocity at `t`, m/s (central difference over +-10 ms: error below 1e-7 m/s, the orbit's jerk
    /// being 1e-4 m/s^3).
    pub fn velocity_e_mps(&self, t: GpsTime) -> Vector3<f64> {
        let h = 10_000_000;
        (self.position_e_m(t.add_nanos(h)) - self.position_e_m(t.add_nanos(-h))) / 0.02
    }

    /// Satellite clock offset at `t`, s.
    pub fn clock_s(&self, t: GpsTime) -> f64 {
        self.clock_bias_s + self.clock_drift_sps * (t - self.reference)
    }
}

/// A constellation: a set of satellites' elements.
#[derive(Clone, Debug, PartialEq)]
pub struct Constellation {
    /// The satellites.
    pub satellites: Vec<KeplerElements>,
}

// The baseline 24-slot GPS constellation (GPS SPS Performance Standard, 2008, table 3.2-1): for each
// orbital plane A..F, the ascending node's right ascension (deg) and the four slots' arguments of latitude (deg).
const PLANES: [(f64, [f64; 4]); 6] = [
    (272.847, [268.126, 161.786, 11.676, 41.806]),
    (332.847, [80.956, 173.336, 309.976, 204.376]),
    (32.847, [111.876, 11.796, 339.666, 241.556]),
    (92.847, [135.226, 265.446, 35.156, 167.356]),
    (152.847, [197.046, 302.596, 66.066, 333.686]),
    (212.847, [238.886, 345.226, 105.206, 135.346]),
];

impl Constellation {
    /// The 24-slot baseline GPS constellation plus three expansion satellites (27, PRN 1..27), near-circular
    /// (eccentricity 0.002 to 0.012), 55 deg inclination, semi-major axis 26 559.7 km, elements referenced
    /// to `reference`; satellite clocks drawn from `seed` (offsets of up to a few hundred microseconds).
    pub fn gps_nominal(reference: GpsTime, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut sats = Vec::with_capacity(27);
        let mut slots: Vec<(f64, f64)> = Vec::new();
        for (raan, lats) in PLANES {
            for l in lats {
                slots.push((raan, l));
            }
        }
        // Expansion slots B1F, D2F and F2F style: a fifth satellite in three planes.
        slots.push((PLANES[1].0, 127.0));
        slots.push((PLANES[3].0, 220.0));
        slots.push((PLANES[5].0, 290.0));
        for (k, (raan, lat)) in slots.into_iter().enumerate() {
            let e = 0.002 + 0.01 * ((k * 7) % 11) as f64 / 10.0;
            let w = ((k * 53) % 360) as f64 * PI / 180.0;
            let lat = lat * PI / 180.0;
            // Argument of latitude = w + true anomaly; start with true = mean anomaly (e is small).
            sats.push(KeplerElements {
                // 27 slots: PRN 1 to 27 are valid GPS numbers
                sv: SvId::gps(k as u8 + 1).expect("PRN 1 to 27"),
                semi_major_axis_m: 26_559_700.0,
                eccentricity: e,
                inclination_rad: 55f64.to_radians(),
                node_lon_rad: raan.to_radians(),
                node_rate_radps: -8.0e-9,
                arg_perigee_rad: w,
                mean_anomaly_rad: (lat - w).rem_euclid(TAU),
                reference,
                clock_bias_s: 2e-4 * rng.random_range(-1.0..=1.0),
                clock_drift_sps: 1e-11 * rng.random_range(-1.0..=1.0),
            });
        }
        Self { satellites: sats }
    }

    /// The satellite with this identifier.
    pub fn satellite(&self, sv: SvId) -> Option<&KeplerElements> {
        self.satellites.iter().find(|s| s.sv == sv)
    }
}

/// Elevation and azimuth (rad) of a satellite at `sat_e_m` seen from `rx_e_m`.
pub fn elevation_azimuth_rad(rx_e_m: &Vector3<f64>, sat_e_m: &Vector3<f64>) -> (f64, f64) {
    let g = earth::ecef_to_geodetic(rx_e_m);
    let los = earth::c_ne(g.lat_rad, g.lon_rad).transpose() * (sat_e_m - rx_e_m).normalize();
    ((-los.z).asin(), los.y.atan2(los.x))
}

/// Rotation of ECEF by the Earth's rotation over `tau_s` (transmit frame to receive frame, Sagnac).
pub fn sagnac_rotation(tau_s: f64) -> Matrix3<f64> {
    let (s, c) = (OMEGA_IE_RADPS * tau_s).sin_cos();
    Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Solve the light time from satellite `sat` to a receiver at `rx_e_m` at receive time `t_rx`:
/// `(tau_s, range_m, sat position at transmit time in the transmit-time ECEF frame)`.
pub fn light_time(sat: &KeplerElements, rx_e_m: &Vector3<f64>, t_rx: GpsTime) -> (f64, f64, Vector3<f64>) {
    let mut tau = 0.075;
    let mut ps = sat.position_e_m(t_rx);
    let mut rho = 0.0;
    for _ in 0..4 {
        ps = sat.position_e_m(t_rx.add_seconds(-tau));
        rho = (sagnac_rotation(tau) * ps - rx_e_m).norm();
        tau = rho / C_MPS;
    }
    (tau, rho, ps)
}

/// How a carrier phase's sign relates to the range.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PhaseSign {
    /// Phase grows as the range grows (RINEX convention).
    RangeIncreasing,
    /// Phase falls as the range grows (NovAtel accumulated Doppler range, ADR).
    RangeDecreasing,
}

/// One satellite's carrier observation at one epoch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CarrierObs {
    /// The satellite (system and number).
    pub sv: SvId,
    /// Receive time (GPS time).
    pub time: GpsTime,
    /// Accumulated carrier phase, cycles.
    pub phase_cycles: f64,
    /// Its sign convention.
    pub sign: PhaseSign,
    /// Carrier wavelength, m.
    pub wavelength_m: f64,
    /// 1-sigma phase noise, cycles (the receiver's reported tracking noise).
    pub phase_sigma_cycles: f64,
    /// Carrier-to-noise density, dB-Hz.
    pub cn0_dbhz: f64,
    /// Time since continuous tracking started (reset by a cycle slip), s.
    pub lock_time_s: f64,
    /// Satellite position at transmit time, ECEF of transmit time, m.
    pub sat_pos_e_m: Vector3<f64>,
    /// Satellite velocity at transmit time, m/s.
    pub sat_vel_e_mps: Vector3<f64>,
    /// Satellite clock offset at transmit time, s (already in the phase: remove it with `+ c dt_s / lambda`).
    pub sat_clock_s: f64,
    /// Satellite clock drift, s/s.
    pub sat_clock_drift_sps: f64,
    /// Signal travel time, s.
    pub travel_time_s: f64,
    /// Elevation at the receiver, rad.
    pub elevation_rad: f64,
}

/// All carrier observations of one epoch.
#[derive(Clone, Debug, PartialEq)]
pub struct CarrierEpoch {
    /// Receive time.
    pub time: GpsTime,
    /// One per tracked satellite, in PRN order.
    pub obs: Vec<CarrierObs>,
}

/// Carrier-phase simulation settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CarrierConfig {
    /// Elevation mask, rad.
    pub mask_rad: f64,
    /// C/N0 at zenith, dB-Hz.
    pub cn0_zenith_dbhz: f64,
    /// C/N0 at the horizon, dB-Hz (linear in sin(elevation) between).
    pub cn0_horizon_dbhz: f64,
    /// Phase noise at the zenith C/N0, m; scaled by `10^((cn0_zenith - cn0) / 20)` (PLL thermal noise goes
    /// as `1/sqrt(C/N0)`).
    pub sigma_zenith_m: f64,
    /// Probability of a cycle slip per satellite per epoch.
    pub slip_probability: f64,
    /// Receiver clock offset at the start, s.
    pub rx_clock_bias_s: f64,
    /// Receiver clock drift, s/s.
    pub rx_clock_drift_sps: f64,
    /// Random walk of the receiver clock drift, (s/s)/sqrt(s).
    pub rx_clock_drift_rw: f64,
}

impl Default for CarrierConfig {
    fn default() -> Self {
        Self {
            mask_rad: 10f64.to_radians(),
            cn0_zenith_dbhz: 50.0,
            cn0_horizon_dbhz: 36.0,
            sigma_zenith_m: 0.002,
            slip_probability: 0.0,
            rx_clock_bias_s: 1.2e-4,
            rx_clock_drift_sps: 3e-8,
            rx_clock_drift_rw: 1e-10,
        }
    }
}

/// Simulate carrier phases at the epochs `times` (any spacing, usually 1 Hz) for an antenna moving along
/// `antenna_e_m(t)`, deterministic for `seed`.
pub fn simulate_carrier(
    constellation: &Constellation,
    cfg: &CarrierConfig,
    times: &[GpsTime],
    antenna_e_m: impl Fn(GpsTime) -> Vector3<f64>,
    seed: u64,
) -> Result<Vec<CarrierEpoch>, Error> {
    check("elevation mask [rad]", cfg.mask_rad, -0.1, 1.4)?;
    check("C/N0 zenith [dB-Hz]", cfg.cn0_zenith_dbhz, 20.0, 60.0)?;
    check("C/N0 horizon [dB-Hz]", cfg.cn0_horizon_dbhz, 10.0, cfg.cn0_zenith_dbhz)?;
    check("phase sigma [m]", cfg.sigma_zenith_m, 0.0, 1.0)?;
    check("slip probability", cfg.slip_probability, 0.0, 1.0)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let lambda = L1_WAVELENGTH_M;
    let n = constellation.satellites.len();
    // Per satellite: Some((ambiguity, lock start)) while tracked.
    let mut track: Vec<Option<(f64, GpsTime)>> = vec![None; n];
    let mut clock = cfg.rx_clock_bias_s;
    let mut drift = cfg.rx_clock_drift_sps;
    let mut last: Option<GpsTime> = None;
    let mut out = Vec::with_capacity(times.len());
    for &t in times {
        if let Some(p) = last {
            let dt = t - p;
            clock += drift * dt;
            drift += cfg.rx_clock_drift_rw * dt.abs().sqrt() * rng.sample::<f64, _>(StandardNormal);
        }
        last = Some(t);
        let rx = antenna_e_m(t);
        let mut obs = Vec::new();
        for (j, sat) in constellation.satellites.iter().enumerate() {
            let (tau, rho, ps) = light_time(sat, &rx, t);
            let (el, _) = elevation_azimuth_rad(&rx, &(sagnac_rotation(tau) * ps));
            if el < cfg.mask_rad {
                track[j] = None;
                continue;
            }
            let (amb, lock) = track[j].get_or_insert_with(|| (rng.random_range(-2e6_f64..2e6).round(), t));
            if cfg.slip_probability > 0.0 && rng.random_bool(cfg.slip_probability) {
                let k = rng.random_range(1..=5) as f64 * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                *amb += k;
                *lock = t;
            }
            let sin_el = el.sin().max(0.0);
            let cn0 = cfg.cn0_horizon_dbhz + (cfg.cn0_zenith_dbhz - cfg.cn0_horizon_dbhz) * sin_el;
            let sigma_m = cfg.sigma_zenith_m * 10f64.powf((cfg.cn0_zenith_dbhz - cn0) / 20.0);
            let t_tx = t.add_seconds(-tau);
            let dts = sat.clock_s(t_tx);
            let noise = sigma_m * rng.sample::<f64, _>(StandardNormal);
            let phase = (rho + C_MPS * (clock - dts) + noise) / lambda + *amb;
            obs.push(CarrierObs {
                sv: sat.sv,
                time: t,
                phase_cycles: phase,
                sign: PhaseSign::RangeIncreasing,
                wavelength_m: lambda,
                phase_sigma_cycles: sigma_m / lambda,
                cn0_dbhz: cn0,
                lock_time_s: t - *lock,
                sat_pos_e_m: ps,
                sat_vel_e_mps: sat.velocity_e_mps(t_tx),
                sat_clock_s: dts,
                sat_clock_drift_sps: sat.clock_drift_sps,
                travel_time_s: tau,
                elevation_rad: el,
            });
        }
        out.push(CarrierEpoch { time: t, obs });
    }
    Ok(out)
}

/// A GNSS position and velocity fix (an RTK receiver's BESTPOS / BESTVEL), of the antenna.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GnssFix {
    /// Time of validity.
    pub time: GpsTime,
    /// Antenna position, ECEF, m.
    pub pos_e_m: Vector3<f64>,
    /// Reported 1-sigma of north, east, down position, m.
    pub pos_sigma_ned_m: Vector3<f64>,
    /// Antenna velocity, ECEF, m/s.
    pub vel_e_mps: Vector3<f64>,
    /// Reported 1-sigma of north, east, down velocity, m/s.
    pub vel_sigma_ned_mps: Vector3<f64>,
}

impl GnssFix {
    /// The antenna position as geodetic coordinates (ellipsoidal height).
    pub fn geodetic(&self) -> earth::Geodetic {
        earth::ecef_to_geodetic(&self.pos_e_m)
    }

    /// The antenna velocity in NED at the fix position, m/s.
    pub fn vel_ned_mps(&self) -> Vector3<f64> {
        let g = self.geodetic();
        earth::c_ne(g.lat_rad, g.lon_rad).transpose() * self.vel_e_mps
    }
}

/// GNSS fix simulation settings (white noise, reported sigma = true sigma).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixConfig {
    /// Fix rate, Hz.
    pub rate_hz: f64,
    /// Position noise sigma N, E, D, m (RTK: 1 cm horizontal, 2 cm vertical).
    pub pos_sigma_ned_m: Vector3<f64>,
    /// Velocity noise sigma N, E, D, m/s.
    pub vel_sigma_ned_mps: Vector3<f64>,
}

impl Default for FixConfig {
    fn default() -> Self {
        Self {
            rate_hz: 1.0,
            pos_sigma_ned_m: Vector3::new(0.01, 0.01, 0.02),
            vel_sigma_ned_mps: Vector3::new(0.02, 0.02, 0.03),
        }
    }
}

/// Antenna position and velocity for a trajectory point and a body-frame lever arm (IMU to antenna).
pub fn antenna_state(p: &ins_core::truth::TruthPoint, lever_arm_b_m: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let c_be = p.att_be.to_rotation_matrix();
    let pos = p.pos_e_m + c_be * lever_arm_b_m;
    let vel = p.vel_e_mps + c_be * p.omega_eb_b_radps.cross(lever_arm_b_m);
    (pos, vel)
}

/// Simulate position/velocity fixes of the antenna along `traj` at the epochs `times`, where `t0` is the GPS
/// time of trajectory time 0.
pub fn simulate_fixes<T: Trajectory + ?Sized>(
    traj: &T,
    t0: GpsTime,
    times: &[GpsTime],
    lever_arm_b_m: &Vector3<f64>,
    cfg: &FixConfig,
    seed: u64,
) -> Result<Vec<GnssFix>, Error> {
    for s in cfg.pos_sigma_ned_m.iter().chain(cfg.vel_sigma_ned_mps.iter()) {
        check("fix sigma", *s, 0.0, 100.0)?;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut nvec = |s: &Vector3<f64>| {
        Vector3::new(rng.sample::<f64, _>(StandardNormal), rng.sample(StandardNormal), rng.sample(StandardNormal))
            .component_mul(s)
    };
    Ok(times
        .iter()
        .map(|&t| {
            let p = traj.at(t - t0);
            let (pos, vel) = antenna_state(&p, lever_arm_b_m);
            let g = earth::ecef_to_geodetic(&pos);
            let c_ne = earth::c_ne(g.lat_rad, g.lon_rad);
            GnssFix {
                time: t,
                pos_e_m: pos + c_ne * nvec(&cfg.pos_sigma_ned_m),
                pos_sigma_ned_m: cfg.pos_sigma_ned_m,
                vel_e_mps: vel + c_ne * nvec(&cfg.vel_sigma_ned_mps),
                vel_sigma_ned_mps: cfg.vel_sigma_ned_mps,
            }
        })
        .collect())
}

/// One wheel-speed output: the mean along-track speed of the wheel point over the interval ending at `time`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelSpeed {
    /// End of the interval.
    pub time: GpsTime,
    /// Interval length, s.
    pub dt_s: f64,
    /// Mean speed over the interval, m/s (from the tick count).
    pub speed_mps: f64,
    /// Nominal 1-sigma of the speed, m/s (noise and quantisation).
    pub sigma_mps: f64,
}

impl WheelSpeed {
    /// The middle of the interval (the time the mean speed best represents).
    pub fn mid_time(&self) -> GpsTime {
        self.time.add_seconds(-0.5 * self.dt_s)
    }
}

/// Odometer settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelConfig {
    /// Output rate, Hz.
    pub rate_hz: f64,
    /// Scale-factor error (measured = (1 + sf) * true distance).
    pub scale_factor: f64,
    /// Ticks per metre (quantisation 1 / (ticks_per_m * dt) in speed, with the remainder carried).
    pub ticks_per_m: f64,
    /// White speed noise, m/s.
    pub noise_mps: f64,
    /// Wheel contact point in the body frame, m.
    pub lever_arm_b_m: Vector3<f64>,
}

impl Default for WheelConfig {
    fn default() -> Self {
        Self {
            rate_hz: 10.0,
            scale_factor: 0.004,
            ticks_per_m: 100.0,
            noise_mps: 0.02,
            lever_arm_b_m: Vector3::new(-1.0, 0.0, 0.4),
        }
    }
}

/// Simulate wheel speeds along `traj` from trajectory time 0 to `duration_s` (`t0` = GPS time of 0).
pub fn simulate_wheel<T: Trajectory + ?Sized>(
    traj: &T,
    t0: GpsTime,
    duration_s: f64,
    cfg: &WheelConfig,
    seed: u64,
) -> Result<Vec<WheelSpeed>, Error> {
    check("wheel rate [Hz]", cfg.rate_hz, 0.1, 1000.0)?;
    check("wheel scale factor", cfg.scale_factor, -0.2, 0.2)?;
    check("ticks per metre", cfg.ticks_per_m, 0.1, 1e6)?;
    check("wheel noise [m/s]", cfg.noise_mps, 0.0, 10.0)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let period_ns = (1e9 / cfg.rate_hz).round() as i64;
    let dt = period_ns as f64 * 1e-9;
    let n = (duration_s / dt).floor() as usize;
    let vx = |t: f64| {
        let p = traj.at(t);
        let vb = p.att_be.inverse() * p.vel_e_mps + p.omega_eb_b_radps.cross(&cfg.lever_arm_b_m);
        vb.x
    };
    let quant = 1.0 / (cfg.ticks_per_m * dt);
    let sigma = (cfg.noise_mps.powi(2) + quant * quant / 12.0).sqrt();
    let mut carry = 0.0;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let a = k as f64 * dt;
        // Simpson over 8 sub-intervals: the distance of the wheel point in this interval.
        let h = dt / 8.0;
        let mut d = 0.0;
        for i in 0..=8 {
            let w = if i == 0 || i == 8 {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            d += w * vx(a + i as f64 * h);
        }
        d *= h / 3.0;
        let ticks_f = (1.0 + cfg.scale_factor) * d * cfg.ticks_per_m + carry;
        let ticks = ticks_f.round();
        carry = ticks_f - ticks;
        let speed = ticks / cfg.ticks_per_m / dt + cfg.noise_mps * rng.sample::<f64, _>(StandardNormal);
        out.push(WheelSpeed {
            time: t0.add_nanos((k as i64 + 1) * period_ns),
            dt_s: dt,
            speed_mps: speed,
            sigma_mps: sigma,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::DriveSpec;

    fn t0() -> GpsTime {
        GpsTime::from_week_sow(1300, 345_600.0).unwrap()
    }

    #[test]
    fn orbits_are_gps_like() {
        let c = Constellation::gps_nominal(t0(), 1);
        assert_eq!(c.satellites.len(), 27);
        for s in &c.satellites {
            let r = s.position_e_m(t0().add_seconds(1234.0)).norm();
            assert!((r - 26_559_700.0).abs() < 0.013 * 26_559_700.0 + 1.0, "{r}");
            // Inertial speed about 3.87 km/s; ECEF speed differs by the Earth's rotation (up to 1.9 km/s).
            let v = s.velocity_e_mps(t0()).norm();
            assert!(v > 1500.0 && v < 4500.0, "{v}");
        }
        // Half a sidereal day later a satellite is back over the same ECEF point (ground track repeats
        // after a sidereal day; after one orbital period it is 180 degrees of longitude away).
        let s = &c.satellites[0];
        let sidereal = 2.0 * PI / OMEGA_IE_RADPS;
        let d = (s.position_e_m(t0()) - s.position_e_m(t0().add_seconds(sidereal))).norm();
        assert!(d < 50_000.0, "{d}");
    }

    #[test]
    fn a_receiver_sees_enough_satellites() {
        let c = Constellation::gps_nominal(t0(), 1);
        let rx = earth::geodetic_to_ecef(&earth::Geodetic::from_degrees(51.08, -114.13, 1100.0));
        for h in 0..24 {
            let t = t0().add_seconds(h as f64 * 3600.0);
            let n = c
                .satellites
                .iter()
                .filter(|s| {
                    let (tau, _, ps) = light_time(s, &rx, t);
                    elevation_azimuth_rad(&rx, &(sagnac_rotation(tau) * ps)).0 > 10f64.to_radians()
                })
                .count();
            assert!(n >= 5, "{n} satellites at hour {h}");
        }
    }

    /// Time-differenced, then between-satellite differenced phases equal the change of the true geometric
    /// ranges: the receiver clock and ambiguities cancel, and what is left is the phase noise,
    /// `sqrt(4) sigma` for one double difference of independent phases.
    #[test]
    fn double_differences_match_the_truth_position_change() {
        let lv = DriveSpec::medium_dynamics().generate(2).unwrap();
        let c = Constellation::gps_nominal(t0(), 3);
        let lever = Vector3::new(0.3, 0.0, -1.2);
        let ant = |t: GpsTime| antenna_state(&lv.at(t - t0()), &lever).0;
        let times: Vec<GpsTime> = (0..600).map(|k| t0().add_seconds(k as f64)).collect();
        let cfg = CarrierConfig::default();
        let ep = simulate_carrier(&c, &cfg, &times, ant, 9).unwrap();
        let mut sq = 0.0;
        let mut var = 0.0;
        let mut count = 0;
        let mut max_motion: f64 = 0.0;
        for w in ep.windows(2) {
            let (e1, e2) = (&w[0], &w[1]);
            let r1 = ant(e1.time);
            let r2 = ant(e2.time);
            max_motion = max_motion.max((r2 - r1).norm());
            // Single time differences with the satellite clocks removed, minus the true range change computed
            // from the observation's own satellite data (transmit-time positions, Sagnac).
            let td: Vec<(SvId, f64, f64)> = e2
                .obs
                .iter()
                .filter_map(|o2| {
                    let o1 = e1.obs.iter().find(|o| o.sv == o2.sv)?;
                    let range = |o: &CarrierObs, r: &Vector3<f64>| {
                        (sagnac_rotation(o.travel_time_s) * o.sat_pos_e_m - r).norm()
                    };
                    let dphi = (o2.phase_cycles - o1.phase_cycles) * o2.wavelength_m
                        + C_MPS * (o2.sat_clock_s - o1.sat_clock_s);
                    let s2 = o1.phase_sigma_cycles.powi(2) + o2.phase_sigma_cycles.powi(2);
                    Some((o2.sv, dphi - (range(o2, &r2) - range(o1, &r1)), s2 * o2.wavelength_m.powi(2)))
                })
                .collect();
            let Some(&(_, ref_res, ref_var)) = td.first() else { continue };
            for &(_, res, v) in &td[1..] {
                let dd = res - ref_res;
                sq += dd * dd;
                var += v + ref_var;
                count += 1;
            }
        }
        assert!(max_motion > 10.0, "the vehicle moves: {max_motion} m per second");
        let rms = (sq / count as f64).sqrt();
        let expected = (var / count as f64).sqrt();
        eprintln!("double-difference residual rms {rms:.5} m, configured {expected:.5} m, {count} DDs");
        // thousands of double differences: the RMS is within 5 % of the configured noise.
        assert!(count > 2000, "{count}");
        assert!((rms / expected - 1.0).abs() < 0.05, "rms {rms} expected {expected}");
    }

    /// The same double differences, solved for the position change by Gauss-Newton from the start position,
    /// give the truth position change to the phase noise times the geometry (a few millimetres).
    #[test]
    fn double_differences_solve_for_the_position_change() {
        let lv = DriveSpec::medium_dynamics().generate(2).unwrap();
        let c = Constellation::gps_nominal(t0(), 3);
        let lever = Vector3::new(0.3, 0.0, -1.2);
        let ant = |t: GpsTime| antenna_state(&lv.at(t - t0()), &lever).0;
        let times: Vec<GpsTime> = (0..400).map(|k| t0().add_seconds(k as f64)).collect();
        let ep = simulate_carrier(&c, &CarrierConfig::default(), &times, ant, 19).unwrap();
        let mut sq = 0.0;
        let mut n = 0;
        for w in ep.windows(2) {
            let (e1, e2) = (&w[0], &w[1]);
            let r1 = ant(e1.time);
            let pairs: Vec<(&CarrierObs, &CarrierObs)> =
                e2.obs.iter().filter_map(|o2| Some((e1.obs.iter().find(|o| o.sv == o2.sv)?, o2))).collect();
            if pairs.len() < 5 {
                continue;
            }
            let sat = |o: &CarrierObs| sagnac_rotation(o.travel_time_s) * o.sat_pos_e_m;
            let meas: Vec<f64> = pairs
                .iter()
                .map(|(o1, o2)| {
                    (o2.phase_cycles - o1.phase_cycles) * o2.wavelength_m
                        + C_MPS * (o2.sat_clock_s - o1.sat_clock_s)
                        + (sat(o1) - r1).norm()
                })
                .collect();
            // Unknowns: r2 (3) and the receiver clock change (1): single differences in time.
            let mut x = r1;
            let mut clk = 0.0;
            for _ in 0..5 {
                let mut h = nalgebra::DMatrix::zeros(pairs.len(), 4);
                let mut z = nalgebra::DVector::zeros(pairs.len());
                for (i, (_, o2)) in pairs.iter().enumerate() {
                    let d = sat(o2) - x;
                    let u = d / d.norm();
                    z[i] = meas[i] - (d.norm() + clk);
                    h[(i, 0)] = -u.x;
                    h[(i, 1)] = -u.y;
                    h[(i, 2)] = -u.z;
                    h[(i, 3)] = 1.0;
                }
                let dx = (h.transpose() * &h).lu().solve(&(h.transpose() * z)).unwrap();
                x += Vector3::new(dx[0], dx[1], dx[2]);
                clk += dx[3];
            }
            sq += (x - ant(e2.time)).norm_squared();
            n += 1;
        }
        let rms = (sq / n as f64).sqrt();
        eprintln!("position change from double differences: 3-D rms error {rms:.4} m over {n} epochs");
        // 2 to 3 mm phase noise per time difference, PDOP 2 to 3: below 2 cm; above 1 mm, or noise is missing.
        assert!(n > 300 && rms < 0.02 && rms > 0.001, "rms {rms} over {n} epochs");
    }

    #[test]
    fn slips_reset_lock_time_and_shift_the_phase_by_whole_cycles() {
        let c = Constellation::gps_nominal(t0(), 3);
        let rx = earth::geodetic_to_ecef(&earth::Geodetic::from_degrees(51.08, -114.13, 1100.0));
        let times: Vec<GpsTime> = (0..300).map(|k| t0().add_seconds(k as f64)).collect();
        let cfg =
            CarrierConfig { slip_probability: 0.02, sigma_zenith_m: 0.0, rx_clock_drift_rw: 0.0, ..Default::default() };
        let ep = simulate_carrier(&c, &cfg, &times, |_| rx, 4).unwrap();
        let mut slips = 0;
        for w in ep.windows(2) {
            for o2 in &w[1].obs {
                let Some(o1) = w[0].obs.iter().find(|o| o.sv == o2.sv) else { continue };
                let range = |o: &CarrierObs| (sagnac_rotation(o.travel_time_s) * o.sat_pos_e_m - rx).norm();
                let clk = cfg.rx_clock_drift_sps * 1.0;
                let pred =
                    (range(o2) - range(o1) + C_MPS * (clk - (o2.sat_clock_s - o1.sat_clock_s))) / o2.wavelength_m;
                let jump = o2.phase_cycles - o1.phase_cycles - pred;
                if o2.lock_time_s == 0.0 {
                    slips += 1;
                    assert!((jump - jump.round()).abs() < 1e-3 && jump.round().abs() >= 1.0, "{jump}");
                } else {
                    assert!(jump.abs() < 1e-3, "{jump}");
                    assert!((o2.lock_time_s - o1.lock_time_s - 1.0).abs() < 1e-9);
                }
            }
        }
        assert!(slips > 20, "{slips}");
    }

    #[test]
    fn wheel_speed_measures_the_scaled_distance() {
        let lv = DriveSpec::medium_dynamics().generate(2).unwrap();
        let cfg = WheelConfig::default();
        let w = simulate_wheel(&lv, t0(), 600.0, &cfg, 1).unwrap();
        let dist: f64 = w.iter().map(|s| s.speed_mps * s.dt_s).sum();
        // The wheel point's distance equals the IMU's path length on straights; turns add only the small
        // lever-arm term, which integrates to zero over a turn and back. Path length from the speed profile:
        let n = 60_000;
        let path: f64 = (0..n).map(|k| lv.speed().value((k as f64 + 0.5) * 0.01) * 0.01).sum();
        // Noise: 0.02 m/s * 0.1 s * sqrt(6000) = 0.15 m; the lever-arm term over turns: below 0.5 m.
        assert!((dist - (1.0 + cfg.scale_factor) * path).abs() < 1.0, "{dist} vs {path}");
    }
}
