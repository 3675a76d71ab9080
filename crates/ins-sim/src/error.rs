//! The one error type of ins-sim.

/// Everything that can go wrong in ins-sim. Each variant carries the evidence.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A configuration value that is not finite or outside its meaningful range.
    #[error("bad configuration: {quantity} = {value} ({reason})")]
    BadConfig {
        /// Which setting.
        quantity: &'static str,
        /// The value given.
        value: f64,
        /// Why it is refused.
        reason: &'static str,
    },
    /// The SiIMU01 encoder refused a sample.
    #[error("SiIMU01 encoder: {reason}")]
    Encode {
        /// The encoder's message.
        reason: String,
    },
    /// The ins-kf filter refused something (the covariance analysis).
    #[error("filter: {reason}")]
    Filter {
        /// The filter's message.
        reason: String,
    },
    /// An error from ins-core (a sample or state it refused).
    #[error(transparent)]
    Core(#[from] ins_core::Error),
}

/// Check that a configuration value is finite and within `[lo, hi]`.
pub(crate) fn check(quantity: &'static str, value: f64, lo: f64, hi: f64) -> Result<f64, Error> {
    if !value.is_finite() {
        return Err(Error::BadConfig { quantity, value, reason: "not finite" });
    }
    if value < lo || value > hi {
        return Err(Error::BadConfig { quantity, value, reason: "out of range" });
    }
    Ok(value)
}
