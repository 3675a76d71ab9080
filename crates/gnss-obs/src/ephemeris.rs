//! GPS broadcast ephemeris (LNAV): satellite position, velocity and clock at a transmit time, ephemeris
//! selection, and the transmit time of a pseudorange.
//!
//! The orbit is the IS-GPS-200 user algorithm (IS-GPS-200N, Table 20-IV) with the WGS84 constants it
//! prescribes ([`GM_GPS_M3PS2`] = 3.986005e14 m^3/s^2, [`OMEGA_E_DOT_GPS_RADPS`] = 7.2921151467e-5 rad/s;
//! these are the values the Control Segment fits the elements with, not the newer WGS84 values of
//! [`ins_core::earth`]). The velocity is the analytic time derivative of the same equations (IS-GPS-200N
//! Table 20-IV, "SV velocity"), so position and velocity agree to the finite-difference precision.
//!
//! **Frame and epoch**: [`GpsEphemeris::state_at`] gives the satellite at the GPS time `t` in the ECEF frame
//! *of that time*. Evaluated at the signal transmit time ([`EphemerisSet::transmit_state`]), that is what
//! [`SatStateEpoch::TransmitTimeTransmitFrame`](crate::SatStateEpoch) means: the carrier-phase models then
//! rotate it by the Earth rotation over the light time (Sagnac) themselves. Do not rotate it again.
//!
//! **Time**: every time is an exact [`GpsTime`]; `t - toe` and `t - toc` are differences of full GPS times,
//! so the week crossover of IS-GPS-200 20.3.3.4.3.1 (add or subtract 604800 s when only seconds of week
//! are known) is implicit. [`week_crossover_s`] is that rule for callers that hold seconds of week only;
//! the RINEX reader uses it to put `toe` in the week of `toc` when a file's week number goes with the other.
//!
//! **Clock** (IS-GPS-200N 20.3.3.3.3.1): `dt_sv = af0 + af1 (t - toc) + af2 (t - toc)^2 + dt_r`, with the
//! relativistic term `dt_r = F e sqrt(A) sin(E)`, `F = -2 sqrt(mu) / c^2 = -4.442807633e-10 s/m^(1/2)`.
//! The polynomial refers to the L1/L2 P(Y) ionosphere-free combination; the group delay `T_GD` moves it
//! to one frequency ([`GroupDelay`]): L1 `dt_sv - T_GD`, L2 `dt_sv - gamma T_GD` with
//! `gamma = (1575.42 / 1227.6)^2`, ionosphere-free L1/L2: `dt_sv` unchanged (20.3.3.3.3.2). The C/A code
//! differs from P(Y) on L1 by the inter-signal correction, which LNAV does not broadcast (a few decimetres
//! at most); it is not applied.
//!
//! **Selection** ([`EphemerisSet::select`]): among the healthy ephemerides (SV health 0) of the satellite
//! whose fit interval contains `t` (`|t - toe| <= fit / 2`, fit 4 h when the file says 0), the one with the
//! nearest `toe` (ties: the later upload, the higher IODE).
//!
//! **Transmit time** ([`EphemerisSet::transmit_state`]): with the receive time tag `t_rx` (receiver clock)
//! and the pseudorange `P`, `t_tx = t_rx - P / c - dt_sv(t_tx)`: the receiver clock offset is in both `t_rx`
//! and `P` and cancels, so the result is the true GPS transmit time. Two iterations of the satellite clock
//! converge to far below a nanosecond (`d dt_sv / dt` is 1e-11 or less).

use ins_core::GpsTime;
use nalgebra::Vector3;

use crate::SPEED_OF_LIGHT_MPS as C;
use crate::error::{Error, finite};

/// Earth's gravitational constant of the GPS orbit model, m^3/s^2 (IS-GPS-200N Table 20-IV).
pub const GM_GPS_M3PS2: f64 = 3.986005e14;
/// Earth rotation rate of the GPS orbit model, rad/s (IS-GPS-200N Table 20-IV).
pub const OMEGA_E_DOT_GPS_RADPS: f64 = 7.2921151467e-5;
/// The relativistic clock constant `F = -2 sqrt(mu) / c^2`, s/m^(1/2) (IS-GPS-200N 20.3.3.3.3.1).
pub const F_REL_S_PER_SQRTM: f64 = -4.442807633e-10;
/// Half a GPS week, s: the bound of the week-crossover rule.
const HALF_WEEK_S: f64 = 302_400.0;
/// GPS L1 and L2 carrier frequencies, Hz.
const F_L1_HZ: f64 = 1575.42e6;
const F_L2_HZ: f64 = 1227.60e6;

/// The week-crossover rule of IS-GPS-200N 20.3.3.4.3.1 for a difference of two seconds-of-week values:
/// `dt_s` brought into `[-302400, 302400]` s by adding or subtracting one week (604800 s).
pub fn week_crossover_s(dt_s: f64) -> f64 {
    if dt_s > HALF_WEEK_S {
        dt_s - 2.0 * HALF_WEEK_S
    } else if dt_s < -HALF_WEEK_S {
        dt_s + 2.0 * HALF_WEEK_S
    } else {
        dt_s
    }
}

/// Which signal the satellite clock is corrected for (the broadcast group delay `T_GD`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GroupDelay {
    /// L1 single frequency (C/A or P(Y) on L1): `dt_sv - T_GD`.
    L1,
    /// L2 single frequency: `dt_sv - gamma T_GD`, `gamma = (f_L1 / f_L2)^2 = (77/60)^2`.
    L2,
    /// The L1/L2 ionosphere-free combination, to which the broadcast clock refers: no group delay.
    IonosphereFree,
}

/// One GPS LNAV broadcast ephemeris (subframes 1-3): clock polynomial, Keplerian elements and their
/// harmonic corrections. Angles in radians (RINEX stores them so), semicircles converted by the producer.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GpsEphemeris {
    /// The satellite's PRN (1-32 in use; up to 63 accepted).
    pub prn: u8,
    /// Clock reference time `toc`.
    pub toc: GpsTime,
    /// Clock bias `af0`, s.
    pub af0_s: f64,
    /// Clock drift `af1`, s/s.
    pub af1_sps: f64,
    /// Clock drift rate `af2`, s/s^2.
    pub af2_sps2: f64,
    /// Issue of data, ephemeris.
    pub iode: u32,
    /// Issue of data, clock.
    pub iodc: u32,
    /// Ephemeris reference time `toe`.
    pub toe: GpsTime,
    /// Square root of the semi-major axis, m^(1/2).
    pub sqrt_a_sqrtm: f64,
    /// Eccentricity, dimensionless, `[0, 1)`.
    pub e: f64,
    /// Inclination at `toe`, rad.
    pub i0_rad: f64,
    /// Longitude of the ascending node of the orbit plane at the start of the week, rad.
    pub omega0_rad: f64,
    /// Argument of perigee, rad.
    pub omega_rad: f64,
    /// Mean anomaly at `toe`, rad.
    pub m0_rad: f64,
    /// Mean motion difference from the computed value, rad/s.
    pub delta_n_radps: f64,
    /// Rate of right ascension, rad/s.
    pub omega_dot_radps: f64,
    /// Rate of inclination, rad/s.
    pub idot_radps: f64,
    /// Amplitude of the cosine harmonic correction to the argument of latitude, rad.
    pub cuc_rad: f64,
    /// Amplitude of the sine harmonic correction to the argument of latitude, rad.
    pub cus_rad: f64,
    /// Amplitude of the cosine harmonic correction to the orbit radius, m.
    pub crc_m: f64,
    /// Amplitude of the sine harmonic correction to the orbit radius, m.
    pub crs_m: f64,
    /// Amplitude of the cosine harmonic correction to the inclination, rad.
    pub cic_rad: f64,
    /// Amplitude of the sine harmonic correction to the inclination, rad.
    pub cis_rad: f64,
    /// Group delay differential `T_GD`, s.
    pub tgd_s: f64,
    /// SV health (the 6-bit word of subframe 1); 0 is healthy.
    pub health: u32,
    /// User range accuracy, m.
    pub ura_m: f64,
    /// Curve-fit interval, s (4 h unless the ephemeris says longer).
    pub fit_interval_s: f64,
}

/// A satellite's state from the broadcast ephemeris at one GPS time.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SatState {
    /// The GPS time of the state (the transmit time when it comes from [`EphemerisSet::transmit_state`]).
    pub time: GpsTime,
    /// Position, ECEF at `time` (the frame of that instant), m.
    pub pos_e_m: Vector3<f64>,
    /// Velocity relative to the rotating ECEF frame, m/s.
    pub vel_e_mps: Vector3<f64>,
    /// Clock offset (satellite clock minus GPS time), relativistic term and group delay included, s: the
    /// pseudorange is `rho + c (dt_r - clock_s)`.
    pub clock_s: f64,
    /// Clock drift including the rate of the relativistic term, s/s.
    pub clock_drift_sps: f64,
    /// IODE of the ephemeris used.
    pub iode: u32,
    /// `toe` of the ephemeris used: where it changes, the modelled orbit and clock jump (by decimetres),
    /// which a time difference across the change would take for motion.
    pub toe: GpsTime,
}

impl GpsEphemeris {
    /// Check that every element is finite and physically possible (eccentricity in `[0, 1)`, a semi-major
    /// axis between 1000 km and 100 000 km, a positive fit interval).
    pub fn validate(&self) -> Result<(), Error> {
        let fields: [(&'static str, f64); 22] = [
            ("af0 (s)", self.af0_s),
            ("af1 (s/s)", self.af1_sps),
            ("af2 (s/s^2)", self.af2_sps2),
            ("sqrt(A) (m^1/2)", self.sqrt_a_sqrtm),
            ("eccentricity", self.e),
            ("i0 (rad)", self.i0_rad),
            ("OMEGA0 (rad)", self.omega0_rad),
            ("omega (rad)", self.omega_rad),
            ("M0 (rad)", self.m0_rad),
            ("delta n (rad/s)", self.delta_n_radps),
            ("OMEGA DOT (rad/s)", self.omega_dot_radps),
            ("IDOT (rad/s)", self.idot_radps),
            ("Cuc (rad)", self.cuc_rad),
            ("Cus (rad)", self.cus_rad),
            ("Crc (m)", self.crc_m),
            ("Crs (m)", self.crs_m),
            ("Cic (rad)", self.cic_rad),
            ("Cis (rad)", self.cis_rad),
            ("TGD (s)", self.tgd_s),
            ("URA (m)", self.ura_m),
            ("fit interval (s)", self.fit_interval_s),
            ("PRN", self.prn as f64),
        ];
        for (q, v) in fields {
            finite(q, v)?;
        }
        if !(0.0..1.0).contains(&self.e) {
            return Err(Error::OutOfRange { quantity: "eccentricity", value: self.e, reason: "0 <= e < 1" });
        }
        let a = self.sqrt_a_sqrtm * self.sqrt_a_sqrtm;
        if !(1.0e6..1.0e8).contains(&a) || self.sqrt_a_sqrtm <= 0.0 {
            return Err(Error::OutOfRange {
                quantity: "sqrt(A) (m^1/2)",
                value: self.sqrt_a_sqrtm,
                reason: "the semi-major axis must be between 1000 km and 100 000 km",
            });
        }
        if self.fit_interval_s <= 0.0 {
            return Err(Error::OutOfRange {
                quantity: "fit interval (s)",
                value: self.fit_interval_s,
                reason: "must be positive",
            });
        }
        if self.prn == 0 || self.prn > 63 {
            return Err(Error::OutOfRange { quantity: "PRN", value: self.prn as f64, reason: "1 <= PRN <= 63" });
        }
        Ok(())
    }

    /// Whether `t` is inside the curve-fit interval, `|t - toe| <= fit / 2`.
    pub fn covers(&self, t: GpsTime) -> bool {
        (t - self.toe).abs() <= 0.5 * self.fit_interval_s
    }

    /// Semi-major axis, m.
    pub fn semi_major_axis_m(&self) -> f64 {
        self.sqrt_a_sqrtm * self.sqrt_a_sqrtm
    }

    /// The eccentric anomaly at `tk = t - toe` (s) and its rate, by Newton iteration of Kepler's equation
    /// `M = E - e sin E` to 1e-14 rad.
    fn eccentric_anomaly(&self, tk_s: f64) -> Result<(f64, f64), Error> {
        let a = self.semi_major_axis_m();
        let n = (GM_GPS_M3PS2 / (a * a * a)).sqrt() + self.delta_n_radps;
        let m = self.m0_rad + n * tk_s;
        let mut ecc = m;
        for _ in 0..30 {
            let d = (ecc - self.e * ecc.sin() - m) / (1.0 - self.e * ecc.cos());
            ecc -= d;
            if d.abs() < 1e-14 {
                let ecc_dot = n / (1.0 - self.e * ecc.cos());
                return Ok((ecc, ecc_dot));
            }
        }
        Err(Error::KeplerNotConverged { prn: self.prn, eccentricity: self.e, mean_anomaly_rad: m })
    }

    /// The satellite's state at GPS time `t` (position in the ECEF frame of `t`), clock corrected for the
    /// signal `group_delay`. No check of the fit interval or health here: see [`EphemerisSet::select`].
    pub fn state_at(&self, t: GpsTime, group_delay: GroupDelay) -> Result<SatState, Error> {
        let tk = t - self.toe;
        let a = self.semi_major_axis_m();
        let (ecc, ecc_dot) = self.eccentric_anomaly(tk)?;
        let (se, ce) = ecc.sin_cos();
        let b = (1.0 - self.e * self.e).sqrt();
        // true anomaly and its rate
        let nu = (b * se).atan2(ce - self.e);
        let nu_dot = ecc_dot * b / (1.0 - self.e * ce);
        let phi = nu + self.omega_rad;
        let (s2, c2) = (2.0 * phi).sin_cos();
        let du = self.cus_rad * s2 + self.cuc_rad * c2;
        let dr = self.crs_m * s2 + self.crc_m * c2;
        let di = self.cis_rad * s2 + self.cic_rad * c2;
        let u = phi + du;
        let r = a * (1.0 - self.e * ce) + dr;
        let inc = self.i0_rad + di + self.idot_radps * tk;
        let u_dot = nu_dot * (1.0 + 2.0 * (self.cus_rad * c2 - self.cuc_rad * s2));
        let r_dot = a * self.e * se * ecc_dot + 2.0 * nu_dot * (self.crs_m * c2 - self.crc_m * s2);
        let inc_dot = self.idot_radps + 2.0 * nu_dot * (self.cis_rad * c2 - self.cic_rad * s2);
        let (su, cu) = u.sin_cos();
        let (xp, yp) = (r * cu, r * su);
        let (xp_dot, yp_dot) = (r_dot * cu - r * u_dot * su, r_dot * su + r * u_dot * cu);
        // longitude of the ascending node in ECEF; toe in seconds of its week
        let big_omega_dot = self.omega_dot_radps - OMEGA_E_DOT_GPS_RADPS;
        let big_omega = self.omega0_rad + big_omega_dot * tk - OMEGA_E_DOT_GPS_RADPS * self.toe.sow_s();
        let (so, co) = big_omega.sin_cos();
        let (si, ci) = inc.sin_cos();
        let x = xp * co - yp * ci * so;
        let y = xp * so + yp * ci * co;
        let z = yp * si;
        let vx = xp_dot * co - yp_dot * ci * so + yp * si * so * inc_dot - y * big_omega_dot;
        let vy = xp_dot * so + yp_dot * ci * co - yp * si * co * inc_dot + x * big_omega_dot;
        let vz = yp_dot * si + yp * ci * inc_dot;

        let dtc = t - self.toc;
        let rel = F_REL_S_PER_SQRTM * self.e * self.sqrt_a_sqrtm * se;
        let rel_dot = F_REL_S_PER_SQRTM * self.e * self.sqrt_a_sqrtm * ce * ecc_dot;
        let gd = match group_delay {
            GroupDelay::L1 => self.tgd_s,
            GroupDelay::L2 => (F_L1_HZ / F_L2_HZ).powi(2) * self.tgd_s,
            GroupDelay::IonosphereFree => 0.0,
        };
        let clock_s = self.af0_s + self.af1_sps * dtc + self.af2_sps2 * dtc * dtc + rel - gd;
        let clock_drift_sps = self.af1_sps + 2.0 * self.af2_sps2 * dtc + rel_dot;
        let state = SatState {
            time: t,
            pos_e_m: Vector3::new(x, y, z),
            vel_e_mps: Vector3::new(vx, vy, vz),
            clock_s,
            clock_drift_sps,
            iode: self.iode,
            toe: self.toe,
        };
        for v in state.pos_e_m.iter().chain(state.vel_e_mps.iter()).chain([clock_s, clock_drift_sps].iter()) {
            finite("satellite state from the ephemeris", *v)?;
        }
        Ok(state)
    }
}

/// The broadcast ephemerides of a set of GPS satellites (a navigation file), for selection by time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EphemerisSet {
    /// Per PRN (index = PRN), sorted by `toe` then IODE.
    by_prn: Vec<Vec<GpsEphemeris>>,
}

impl EphemerisSet {
    /// Collect ephemerides (any order; each is validated, exact duplicates are kept once).
    pub fn new(ephemerides: impl IntoIterator<Item = GpsEphemeris>) -> Result<Self, Error> {
        let mut by_prn: Vec<Vec<GpsEphemeris>> = vec![Vec::new(); 64];
        for e in ephemerides {
            e.validate()?;
            let list = &mut by_prn[e.prn as usize];
            if !list.contains(&e) {
                list.push(e);
            }
        }
        for list in &mut by_prn {
            list.sort_by(|a, b| a.toe.cmp(&b.toe).then(a.iode.cmp(&b.iode)));
        }
        Ok(Self { by_prn })
    }

    /// Number of ephemerides held.
    pub fn len(&self) -> usize {
        self.by_prn.iter().map(Vec::len).sum()
    }

    /// Whether the set holds no ephemeris.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// All ephemerides of one satellite, by `toe`.
    pub fn of(&self, prn: u8) -> &[GpsEphemeris] {
        self.by_prn.get(prn as usize).map_or(&[], Vec::as_slice)
    }

    /// The ephemeris to use for satellite `prn` at `t`: healthy, `t` inside its fit interval, nearest
    /// `toe` (ties: the later upload). [`Error::NoEphemeris`] says why none qualifies.
    pub fn select(&self, prn: u8, t: GpsTime) -> Result<&GpsEphemeris, Error> {
        let list = self.of(prn);
        if list.is_empty() {
            return Err(Error::NoEphemeris { prn, time: t, reason: "no ephemeris of this satellite" });
        }
        let mut best: Option<&GpsEphemeris> = None;
        let mut any_in_fit = false;
        for e in list {
            if !e.covers(t) {
                continue;
            }
            any_in_fit = true;
            if e.health != 0 {
                continue;
            }
            let better = match best {
                None => true,
                Some(b) => (t - e.toe).abs() <= (t - b.toe).abs(),
            };
            if better {
                best = Some(e);
            }
        }
        best.ok_or(Error::NoEphemeris {
            prn,
            time: t,
            reason: if any_in_fit {
                "every ephemeris whose fit interval covers the time is flagged unhealthy"
            } else {
                "no ephemeris whose fit interval covers the time"
            },
        })
    }

    /// The satellite state at the transmit time of a signal received at `t_rx` (the receiver's time tag,
    /// GPS time plus the receiver clock offset) with pseudorange `pseudorange_m`:
    /// `t_tx = t_rx - P / c - dt_sv(t_tx)`, the satellite position in the ECEF frame of `t_tx`
    /// ([`SatStateEpoch::TransmitTimeTransmitFrame`](crate::SatStateEpoch)). The ephemeris is selected at
    /// `t_tx`.
    pub fn transmit_state(
        &self,
        prn: u8,
        t_rx: GpsTime,
        pseudorange_m: f64,
        group_delay: GroupDelay,
    ) -> Result<SatState, Error> {
        let p = finite("pseudorange (m)", pseudorange_m)?;
        // GNSS ranges are 19 000 - 40 000 km; a value outside 1000 km - 100 000 km is not a pseudorange.
        if !(1.0e6..1.0e8).contains(&p) {
            return Err(Error::OutOfRange {
                quantity: "pseudorange (m)",
                value: p,
                reason: "between 1000 km and 100 000 km",
            });
        }
        let t_sv = t_rx.add_seconds(-p / C);
        let eph = self.select(prn, t_sv)?;
        let mut t_tx = t_sv;
        for _ in 0..3 {
            let dt = eph.state_at(t_tx, group_delay)?.clock_s;
            t_tx = t_sv.add_seconds(-dt);
        }
        eph.state_at(t_tx, group_delay)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SatStateEpoch;
    use crate::tdcp::geometric_range;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    /// A typical GPS orbit (elements of the order of a real LNAV ephemeris).
    fn eph() -> GpsEphemeris {
        let toe = GpsTime::from_week_sow(2313, 439_200.0).unwrap();
        GpsEphemeris {
            prn: 27,
            toc: toe,
            af0_s: 2.1e-4,
            af1_sps: -3.4e-12,
            af2_sps2: 0.0,
            iode: 50,
            iodc: 50,
            toe,
            sqrt_a_sqrtm: 5153.7,
            e: 0.012,
            i0_rad: 0.96,
            omega0_rad: -2.1,
            omega_rad: 0.7,
            m0_rad: 1.2,
            delta_n_radps: 4.5e-9,
            omega_dot_radps: -8.0e-9,
            idot_radps: 1.0e-10,
            cuc_rad: 2.0e-6,
            cus_rad: 8.0e-6,
            crc_m: 220.0,
            crs_m: 40.0,
            cic_rad: 1.0e-7,
            cis_rad: -5.0e-8,
            tgd_s: -1.1e-8,
            health: 0,
            ura_m: 2.0,
            fit_interval_s: 14_400.0,
        }
    }

    #[test]
    fn crossover_rule() {
        assert_relative_eq!(week_crossover_s(1800.0 - 597_600.0), 9000.0);
        assert_relative_eq!(week_crossover_s(597_600.0 - 1800.0), -9000.0);
        assert_relative_eq!(week_crossover_s(-100.0), -100.0);
    }

    #[test]
    fn circular_unperturbed_orbit_is_kepler() {
        // e = 0 and no corrections: radius A, inertial speed sqrt(GM / A) (exact two-body values).
        let e = GpsEphemeris {
            e: 0.0,
            delta_n_radps: 0.0,
            cuc_rad: 0.0,
            cus_rad: 0.0,
            crc_m: 0.0,
            crs_m: 0.0,
            cic_rad: 0.0,
            cis_rad: 0.0,
            idot_radps: 0.0,
            omega_dot_radps: 0.0,
            ..eph()
        };
        let a = e.semi_major_axis_m();
        for k in 0..10 {
            let s = e.state_at(e.toe.add_seconds(k as f64 * 1000.0 - 5000.0), GroupDelay::IonosphereFree).unwrap();
            assert_relative_eq!(s.pos_e_m.norm(), a, max_relative = 1e-14);
            let w = Vector3::new(0.0, 0.0, OMEGA_E_DOT_GPS_RADPS);
            let v_inertial = s.vel_e_mps + w.cross(&s.pos_e_m);
            assert_relative_eq!(v_inertial.norm(), (GM_GPS_M3PS2 / a).sqrt(), max_relative = 1e-12);
            // e = 0: no relativistic clock term
            assert_relative_eq!(s.clock_s, e.af0_s + e.af1_sps * (s.time - e.toc), max_relative = 1e-12);
        }
    }

    #[test]
    fn group_delay_by_signal() {
        let e = eph();
        let t = e.toe.add_seconds(600.0);
        let l1 = e.state_at(t, GroupDelay::L1).unwrap().clock_s;
        let l2 = e.state_at(t, GroupDelay::L2).unwrap().clock_s;
        let iflc = e.state_at(t, GroupDelay::IonosphereFree).unwrap().clock_s;
        assert_relative_eq!(iflc - l1, e.tgd_s, max_relative = 1e-9);
        assert_relative_eq!(iflc - l2, (77.0f64 / 60.0).powi(2) * e.tgd_s, max_relative = 1e-9);
    }

    #[test]
    fn week_crossover_is_continuous() {
        // an ephemeris at the end of a week, evaluated across the week boundary: the orbit is continuous
        // (positions 1 s apart differ by the orbital speed, 3.9 km/s, not by a week's worth of motion)
        let toe = GpsTime::from_week_sow(2313, 602_784.0).unwrap();
        let e = GpsEphemeris { toe, toc: toe, ..eph() };
        let before = e.state_at(GpsTime::from_week_sow(2313, 604_799.5).unwrap(), GroupDelay::L1).unwrap();
        let after = e.state_at(GpsTime::from_week_sow(2314, 0.5).unwrap(), GroupDelay::L1).unwrap();
        let step_m = (after.pos_e_m - before.pos_e_m).norm();
        assert!((step_m - before.vel_e_mps.norm()).abs() < 1.0, "step {step_m} m");
        assert!(e.covers(after.time));
    }

    proptest! {
        #[test]
        fn velocity_is_the_derivative_of_position(tk in -7200.0f64..7200.0, m0 in -3.1f64..3.1, e in 0.0f64..0.03) {
            let eph = GpsEphemeris { m0_rad: m0, e, ..eph() };
            let t = eph.toe.add_seconds(tk);
            let h = 0.01;
            let s = eph.state_at(t, GroupDelay::L1).unwrap();
            let sp = eph.state_at(t.add_seconds(h), GroupDelay::L1).unwrap();
            let sm = eph.state_at(t.add_seconds(-h), GroupDelay::L1).unwrap();
            let fd = (sp.pos_e_m - sm.pos_e_m) / (2.0 * h);
            // central difference over 10 ms: truncation |a| h^2 / 6 ~ 1e-5 m/s, rounding 3e7 * 1e-16 / h ~ 1e-6
            prop_assert!((fd - s.vel_e_mps).norm() < 1e-4, "fd {fd} analytic {}", s.vel_e_mps);
            let fd_clock = (sp.clock_s - sm.clock_s) / (2.0 * h);
            prop_assert!((fd_clock - s.clock_drift_sps).abs() < 1e-13);
            // the orbit radius stays within the perigee / apogee band widened by the radius correction
            let a = eph.semi_major_axis_m();
            let r = s.pos_e_m.norm();
            prop_assert!(r > a * (1.0 - e) - 300.0 && r < a * (1.0 + e) + 300.0);
        }
    }

    #[test]
    fn selection_nearest_healthy_in_fit() {
        let base = eph();
        let mk = |dt_s: f64, iode: u32, health: u32| GpsEphemeris {
            toe: base.toe.add_seconds(dt_s),
            toc: base.toe.add_seconds(dt_s),
            iode,
            health,
            ..base
        };
        let set = EphemerisSet::new([mk(0.0, 1, 0), mk(7200.0, 2, 0), mk(14_400.0, 3, 1)]).unwrap();
        assert_eq!(set.len(), 3);
        assert_eq!(set.select(27, base.toe.add_seconds(3000.0)).unwrap().iode, 1);
        assert_eq!(set.select(27, base.toe.add_seconds(4000.0)).unwrap().iode, 2);
        // nearest is unhealthy: the healthy one still covering the time is used
        assert_eq!(set.select(27, base.toe.add_seconds(13_000.0)).unwrap().iode, 2);
        // outside every healthy fit interval
        let err = set.select(27, base.toe.add_seconds(16_000.0)).unwrap_err();
        assert!(matches!(err, Error::NoEphemeris { prn: 27, reason, .. } if reason.contains("unhealthy")));
        assert!(matches!(set.select(5, base.toe), Err(Error::NoEphemeris { prn: 5, .. })));
        assert!(matches!(set.select(27, base.toe.add_seconds(40_000.0)), Err(Error::NoEphemeris { .. })));
    }

    #[test]
    fn invalid_elements_are_rejected() {
        assert!(matches!(GpsEphemeris { e: 1.2, ..eph() }.validate(), Err(Error::OutOfRange { .. })));
        assert!(matches!(GpsEphemeris { crs_m: f64::NAN, ..eph() }.validate(), Err(Error::NonFinite { .. })));
        assert!(matches!(GpsEphemeris { sqrt_a_sqrtm: 10.0, ..eph() }.validate(), Err(Error::OutOfRange { .. })));
        assert!(EphemerisSet::new([GpsEphemeris { prn: 0, ..eph() }]).is_err());
    }

    #[test]
    fn transmit_time_closes_the_pseudorange_with_the_tdcp_range() {
        // Simulate a pseudorange exactly: true transmit time t_tx, satellite at t_tx in its own ECEF frame,
        // range with the Earth rotation over the light time, receiver clock 0.4 ms.
        let e = eph();
        let set = EphemerisSet::new([e]).unwrap();
        let rx = ins_core::Geodetic::from_degrees(78.93, 11.87, 80.0).to_ecef();
        let t_true_rx = e.toe.add_seconds(1234.5);
        let dt_r = 4.0e-4;
        // solve the light time with the same rotation convention as the carrier-phase models
        let mut tau = 0.07;
        let mut sat = e.state_at(t_true_rx.add_seconds(-tau), GroupDelay::L1).unwrap();
        for _ in 0..10 {
            sat = e.state_at(t_true_rx.add_seconds(-tau), GroupDelay::L1).unwrap();
            let w = OMEGA_E_DOT_GPS_RADPS * tau;
            let rot = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), -w);
            tau = (rot * sat.pos_e_m - rx).norm() / C;
        }
        let rho_true = tau * C;
        assert!(sat.pos_e_m.norm() > 2.0e7);
        let p = rho_true + C * (dt_r - sat.clock_s);
        let s = set.transmit_state(27, t_true_rx.add_seconds(dt_r), p, GroupDelay::L1).unwrap();
        // transmit time to 1 ns (rounding of GpsTime to nanoseconds)
        assert!((s.time - sat.time).abs() < 1.5e-9, "t_tx off by {} s", s.time - sat.time);
        // the carrier-phase models' range of this state closes the pseudorange to 1 cm (3.9 km/s * 1 ns
        // = 4 mm of satellite motion per nanosecond of transmit-time rounding, and the models' Earth rate
        // differs from the GPS value by 1.5e-14 rad/s)
        let g = geometric_range(&s.pos_e_m, &s.vel_e_mps, &rx, SatStateEpoch::TransmitTimeTransmitFrame);
        let closure = p - (g.range_m + C * (dt_r - s.clock_s));
        assert!(closure.abs() < 0.01, "closure {closure} m");
        // pseudorange outside any plausible range
        assert!(matches!(set.transmit_state(27, t_true_rx, 10.0, GroupDelay::L1), Err(Error::OutOfRange { .. })));
    }
}
