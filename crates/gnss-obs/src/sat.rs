//! Satellites: identities with their constellation, why a satellite was left out, and the geometry every
//! carrier-phase model shares (range with the Earth rotation during the light time, elevation, lock
//! continuity).
//!
//! A satellite is named as in RINEX 3/4: the system letter and the two-digit satellite number, `G05`,
//! `R12`, `E24`, `C30`, `J02`, `S27`, `I03` ([`SvId`], [`GnssSystem`]). The constellation is part of the
//! identity because a PRN alone does not say which signal, wavelength and system time a satellite has:
//! `G05` and `E05` are different satellites.

use core::fmt;
use core::str::FromStr;

use ins_core::earth;
use nalgebra::{Matrix3, RowVector3, Vector3};

use crate::SPEED_OF_LIGHT_MPS as C;
use crate::error::Error;

/// A satellite navigation system, with its RINEX letter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum GnssSystem {
    /// GPS (`G`).
    Gps,
    /// GLONASS (`R`); FDMA: each satellite's wavelength depends on its frequency channel.
    Glonass,
    /// Galileo (`E`).
    Galileo,
    /// BeiDou (`C`).
    BeiDou,
    /// QZSS (`J`; the RINEX number is the PRN minus 192).
    Qzss,
    /// SBAS (`S`; the RINEX number is the PRN minus 100).
    Sbas,
    /// NavIC / IRNSS (`I`).
    Navic,
}

impl GnssSystem {
    /// Every system, in the order of [`Ord`].
    pub const ALL: [GnssSystem; 7] = [
        GnssSystem::Gps,
        GnssSystem::Glonass,
        GnssSystem::Galileo,
        GnssSystem::BeiDou,
        GnssSystem::Qzss,
        GnssSystem::Sbas,
        GnssSystem::Navic,
    ];

    /// The RINEX system letter (`G R E C J S I`).
    pub const fn letter(self) -> char {
        match self {
            GnssSystem::Gps => 'G',
            GnssSystem::Glonass => 'R',
            GnssSystem::Galileo => 'E',
            GnssSystem::BeiDou => 'C',
            GnssSystem::Qzss => 'J',
            GnssSystem::Sbas => 'S',
            GnssSystem::Navic => 'I',
        }
    }

    /// The system of a RINEX letter (upper case only, as RINEX writes it), `None` for any other character.
    pub const fn from_letter(letter: char) -> Option<GnssSystem> {
        Some(match letter {
            'G' => GnssSystem::Gps,
            'R' => GnssSystem::Glonass,
            'E' => GnssSystem::Galileo,
            'C' => GnssSystem::BeiDou,
            'J' => GnssSystem::Qzss,
            'S' => GnssSystem::Sbas,
            'I' => GnssSystem::Navic,
            _ => return None,
        })
    }
}

impl fmt::Display for GnssSystem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = match self {
            GnssSystem::Gps => "GPS",
            GnssSystem::Glonass => "GLONASS",
            GnssSystem::Galileo => "Galileo",
            GnssSystem::BeiDou => "BeiDou",
            GnssSystem::Qzss => "QZSS",
            GnssSystem::Sbas => "SBAS",
            GnssSystem::Navic => "NavIC",
        };
        f.write_str(name)
    }
}

/// A satellite: its system and its RINEX satellite number (1 to 99).
///
/// Ordered by system ([`GnssSystem`] order: GPS first), then number. Written and parsed as RINEX does,
/// `G05`; parsing also takes the blank-padded RINEX 2 form `G 5` and a single digit `G5`.
/// ```
/// use gnss_obs::{GnssSystem, SvId};
/// let sv: SvId = "E24".parse()?;
/// assert_eq!((sv.system(), sv.prn()), (GnssSystem::Galileo, 24));
/// assert_eq!(SvId::gps(5)?.to_string(), "G05");
/// assert!("G00".parse::<SvId>().is_err() && "X05".parse::<SvId>().is_err());
/// # Ok::<(), gnss_obs::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SvId {
    system: GnssSystem,
    prn: u8,
}

impl SvId {
    /// Largest satellite number: RINEX writes two digits.
    pub const MAX_PRN: u8 = 99;

    /// A satellite of `system` with RINEX number `prn` (1 to [`SvId::MAX_PRN`]; for QZSS and SBAS the
    /// RINEX number, PRN minus 192 or minus 100). Error [`Error::InvalidSatellite`] otherwise.
    pub fn new(system: GnssSystem, prn: u8) -> Result<SvId, Error> {
        if (1..=Self::MAX_PRN).contains(&prn) {
            Ok(SvId { system, prn })
        } else {
            Err(Error::InvalidSatellite {
                id: format!("{}{prn:02}", system.letter()),
                reason: "the satellite number must be 1 to 99",
            })
        }
    }

    /// A GPS satellite by PRN (1 to 99).
    pub fn gps(prn: u8) -> Result<SvId, Error> {
        SvId::new(GnssSystem::Gps, prn)
    }

    /// The satellite's system.
    pub const fn system(self) -> GnssSystem {
        self.system
    }

    /// The RINEX satellite number (PRN for GPS, Galileo, BeiDou and NavIC, slot for GLONASS).
    pub const fn prn(self) -> u8 {
        self.prn
    }
}

impl fmt::Display for SvId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}{:02}", self.system.letter(), self.prn)
    }
}

/// With the `serde` feature a satellite is written as its RINEX name, `"G05"`, and read through
/// [`SvId::from_str`] (so `"G 5"` and `"G5"` are read too, and `"G00"` is refused).
#[cfg(feature = "serde")]
impl serde::Serialize for SvId {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for SvId {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<SvId, D::Error> {
        struct Name;
        impl serde::de::Visitor<'_> for Name {
            type Value = SvId;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a RINEX satellite name such as \"G05\"")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<SvId, E> {
                v.parse().map_err(E::custom)
            }
        }
        d.deserialize_str(Name)
    }
}

impl FromStr for SvId {
    type Err = Error;

    fn from_str(text: &str) -> Result<SvId, Error> {
        let bad = |reason| Error::InvalidSatellite { id: text.to_string(), reason };
        let mut chars = text.chars();
        let letter = chars.next().ok_or_else(|| bad("empty satellite identifier"))?;
        let system =
            GnssSystem::from_letter(letter).ok_or_else(|| bad("the system letter must be one of G R E C J S I"))?;
        let digits = chars.as_str().trim_start_matches(' ');
        if digits.is_empty() || digits.len() > 2 || !digits.bytes().all(|b| b.is_ascii_digit()) {
            return Err(bad("the satellite number must be one or two digits after the system letter"));
        }
        let prn: u8 = digits.parse().map_err(|_| bad("the satellite number is not a number"))?;
        SvId::new(system, prn).map_err(|_| bad("the satellite number must be 1 to 99"))
    }
}

/// At which epoch, and in which ECEF frame, satellite positions are given.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SatStateEpoch {
    /// At signal transmit time, in the ECEF frame of transmit time (NovAtel SATXYZ, ephemeris evaluated at
    /// the transmit time): the Earth rotation over the light time is applied here.
    TransmitTimeTransmitFrame,
    /// At signal transmit time, already rotated into the ECEF frame of receive time (Sagnac applied by the
    /// producer; the Kingston 2008 `gps_raw_obs` export, found from its pseudorange residuals).
    TransmitTimeReceiveFrame,
    /// At the receive time, ECEF of receive time: moved back by `v tau` (the neglected `a tau^2 / 2` is
    /// about 1.5 mm and cancels in the time difference to well below 0.1 mm), then rotated.
    ReceiveTime,
}

/// Why a satellite was left out.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ExclusionReason {
    /// Not observed at both epochs.
    NotInBothEpochs,
    /// Not among the satellites chosen by [`TdcpConfig::selected`](crate::TdcpConfig::selected).
    NotSelected,
    /// The lock time did not grow by the interval: the tracking loop lost lock (cycle slip).
    LockReset {
        /// Lock time at t1, s.
        lock1_s: f64,
        /// Lock time at t2, s.
        lock2_s: f64,
    },
    /// Below the elevation mask at either epoch.
    BelowMask {
        /// The lower of the two elevations, rad.
        elevation_rad: f64,
    },
    /// The single time difference is too far from the INS prediction (after removing the median, which
    /// holds the receiver clock change): a cycle slip, or multipath.
    Residual {
        /// Residual (predicted minus measured, median removed), m.
        residual_m: f64,
        /// The threshold, m.
        threshold_m: f64,
    },
    /// Of another system than the one the double differences or the displacement are formed in
    /// ([`SystemMixing::SingleSystem`](crate::tdcp::SystemMixing::SingleSystem)).
    OtherSystem {
        /// The satellite's system.
        system: GnssSystem,
        /// The system used.
        used: GnssSystem,
    },
}

/// A satellite left out and why.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exclusion {
    /// The satellite.
    pub sv: SvId,
    /// Why.
    pub reason: ExclusionReason,
}

/// A range from a satellite to a receiver, with the derivative used in the Jacobians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Geometric range, m.
    pub range_m: f64,
    /// Light time, s.
    pub light_time_s: f64,
    /// The satellite at transmit time in the receive-time ECEF frame, m.
    pub sat_e_m: Vector3<f64>,
    /// Unit line of sight receiver to satellite, ECEF.
    pub los_e: Vector3<f64>,
    /// `d range / d receiver position` (1 x 3, includes the light-time dependence).
    pub d_range_d_rx: RowVector3<f64>,
}

/// `R3(theta)`: the ECEF coordinates of a fixed inertial point after the Earth has turned by `theta`.
fn r3(theta: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
}

fn r3_dot(theta: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    Matrix3::new(-s, c, 0.0, -c, -s, 0.0, 0.0, 0.0, 0.0)
}

/// The geometric range from a satellite (state as `epoch` says) to a receiver at receive time, with the
/// Earth rotation during the light time.
pub fn geometric_range(
    sat_pos_e_m: &Vector3<f64>,
    sat_vel_e_mps: &Vector3<f64>,
    rx_e_m: &Vector3<f64>,
    epoch: SatStateEpoch,
) -> Range {
    let w = earth::OMEGA_IE_RADPS;
    // s(tau) and ds/dtau
    let sat = |tau: f64| -> (Vector3<f64>, Vector3<f64>) {
        match epoch {
            SatStateEpoch::TransmitTimeReceiveFrame => (*sat_pos_e_m, Vector3::zeros()),
            SatStateEpoch::TransmitTimeTransmitFrame => (r3(w * tau) * sat_pos_e_m, r3_dot(w * tau) * sat_pos_e_m * w),
            SatStateEpoch::ReceiveTime => {
                let p = sat_pos_e_m - sat_vel_e_mps * tau;
                (r3(w * tau) * p, r3_dot(w * tau) * p * w - r3(w * tau) * sat_vel_e_mps)
            }
        }
    };
    let mut tau = (sat_pos_e_m - rx_e_m).norm() / C;
    let (mut s, mut sd) = sat(tau);
    for _ in 0..10 {
        let t_new = (s - rx_e_m).norm() / C;
        let done = (t_new - tau).abs() < 1e-14;
        tau = t_new;
        (s, sd) = sat(tau);
        if done {
            break;
        }
    }
    let d = s - rx_e_m;
    let rho = d.norm();
    let u = d / rho;
    let k = 1.0 / (1.0 - u.dot(&sd) / C);
    Range { range_m: rho, light_time_s: tau, sat_e_m: s, los_e: u, d_range_d_rx: -u.transpose() * k }
}

/// Elevation of a point seen from a receiver (above the ellipsoid normal), rad.
pub fn elevation_rad(rx_e_m: &Vector3<f64>, target_e_m: &Vector3<f64>) -> f64 {
    let g = earth::ecef_to_geodetic(rx_e_m);
    let up = -earth::c_ne(g.lat_rad, g.lon_rad).column(2).into_owned();
    let u = (target_e_m - rx_e_m).normalize();
    u.dot(&up).clamp(-1.0, 1.0).asin()
}

/// Whether the lock time grew by the interval (no loss of lock between the epochs). A receiver that caps its
/// lock time makes a satellite at the cap look reset: such satellites are excluded, never wrongly accepted.
pub fn lock_continuous(lock1_s: f64, lock2_s: f64, dt_s: f64, tolerance_s: f64) -> bool {
    lock2_s + tolerance_s >= lock1_s + dt_s
}
