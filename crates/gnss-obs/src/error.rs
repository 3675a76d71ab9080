//! The crate's error type.

use crate::sat::{Exclusion, SvId};

/// Everything that can go wrong building a measurement. Nothing is applied when an error is returned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An input value is NaN or infinite.
    #[error("{quantity} is not finite: {value}")]
    NonFinite {
        /// Which input.
        quantity: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A standard deviation (or a floor, a threshold) that must be positive is zero or negative.
    #[error("{quantity} must be positive, got {value}")]
    NonPositiveSigma {
        /// Which sigma.
        quantity: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A value is outside the range the model accepts (a wavelength, an interval, a mask angle).
    #[error("{quantity} = {value} is out of range: {reason}")]
    OutOfRange {
        /// Which input.
        quantity: &'static str,
        /// The offending value.
        value: f64,
        /// What the model expects.
        reason: &'static str,
    },
    /// A tracked satellite is below the geometric horizon of the receiver: the satellite position, the
    /// receiver position or the satellite identity is wrong.
    #[error("satellite {sv} is below the horizon (elevation {elevation_rad} rad)")]
    BelowHorizon {
        /// The satellite.
        sv: SvId,
        /// Its elevation seen from the predicted antenna position, rad.
        elevation_rad: f64,
    },
    /// The same satellite appears twice in one epoch.
    #[error("satellite {sv} appears twice in one epoch")]
    DuplicateSatellite {
        /// The satellite.
        sv: SvId,
    },
    /// Fewer than two satellites are left, so no double difference can be formed.
    #[error("{usable} usable satellite(s), at least 2 needed; excluded: {excluded:?}")]
    TooFewSatellites {
        /// Satellites left after the exclusions.
        usable: usize,
        /// The satellites excluded, with the reasons.
        excluded: Vec<Exclusion>,
    },
    /// A satellite identifier that is not one: an unknown system letter, a satellite number outside 1 to 99,
    /// or text that is not `G05`-like.
    #[error("invalid satellite identifier {id:?}: {reason}")]
    InvalidSatellite {
        /// The identifier as given (text, or system letter and number).
        id: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The navigation state's time does not match the observation epoch.
    #[error("navigation state at {nav_sow_s} s of week, observations at {obs_sow_s} s of week")]
    TimeMismatch {
        /// Navigation state time, seconds of week.
        nav_sow_s: f64,
        /// Observation epoch, seconds of week.
        obs_sow_s: f64,
    },
    /// No broadcast ephemeris can be used for a satellite at a time (none, none covering the time with its
    /// fit interval, or only unhealthy ones).
    #[error("no usable ephemeris for GPS PRN {prn} at {time}: {reason}")]
    NoEphemeris {
        /// The satellite's PRN.
        prn: u8,
        /// The time asked for (GPS week:seconds).
        time: ins_core::GpsTime,
        /// Why none qualifies.
        reason: &'static str,
    },
    /// Kepler's equation did not converge (an eccentricity or mean anomaly no real orbit has).
    #[error("Kepler's equation did not converge for PRN {prn} (e = {eccentricity}, M = {mean_anomaly_rad} rad)")]
    KeplerNotConverged {
        /// The satellite's PRN.
        prn: u8,
        /// Eccentricity.
        eccentricity: f64,
        /// Mean anomaly, rad.
        mean_anomaly_rad: f64,
    },
}

pub(crate) fn finite(quantity: &'static str, value: f64) -> Result<f64, Error> {
    if value.is_finite() { Ok(value) } else { Err(Error::NonFinite { quantity, value }) }
}

pub(crate) fn finite3(quantity: &'static str, v: &nalgebra::Vector3<f64>) -> Result<(), Error> {
    for x in v.iter() {
        finite(quantity, *x)?;
    }
    Ok(())
}

pub(crate) fn positive(quantity: &'static str, value: f64) -> Result<f64, Error> {
    finite(quantity, value)?;
    if value > 0.0 { Ok(value) } else { Err(Error::NonPositiveSigma { quantity, value }) }
}

pub(crate) fn check_nav(nav: &ins_core::NavState) -> Result<(), Error> {
    finite3("nav position", &nav.pos_e_m)?;
    finite3("nav velocity", &nav.vel_e_mps)?;
    for x in nav.att_be.coords.iter() {
        finite("nav attitude quaternion", *x)?;
    }
    Ok(())
}

/// A measurement is only handed out when every number in it is finite.
pub(crate) fn finite_measurement(m: ins_kf::Measurement) -> Result<ins_kf::Measurement, Error> {
    let values = m.innovation.iter().chain(m.noise_cov.iter()).chain(m.jacobian.iter().flat_map(|b| b.1.iter()));
    for v in values {
        finite("measurement (innovation, covariance or Jacobian)", *v)?;
    }
    Ok(m)
}
