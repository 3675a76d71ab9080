//! The crate's error type.

use crate::BlockId;

/// Everything that can go wrong in ins-kf. On any error the filter is left exactly as it was.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A number that must be finite is not.
    #[error("{quantity} is not finite ({value})")]
    NonFinite {
        /// What it was.
        quantity: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A standard deviation, PSD, correlation time or interval that must be positive is not.
    #[error("{quantity} must be positive, got {value}")]
    NonPositive {
        /// What it was.
        quantity: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A measurement or a request names a block that is not in the layout.
    #[error("block {block:?} is not in the state layout")]
    UnknownBlock {
        /// The block.
        block: BlockId,
    },
    /// A block would appear twice in the layout.
    #[error("block {block:?} is already in the state layout")]
    DuplicateBlock {
        /// The block.
        block: BlockId,
    },
    /// Position, velocity and attitude are always the first three blocks and cannot be removed.
    #[error("the navigation blocks (position, velocity, attitude) must lead the layout and stay: {block:?}")]
    NavigationBlock {
        /// The block the request was about.
        block: BlockId,
    },
    /// Matrix or vector sizes do not fit together.
    #[error("{quantity}: expected {expected}, found {found}")]
    Dimension {
        /// What was wrong.
        quantity: &'static str,
        /// Expected size.
        expected: usize,
        /// Size found.
        found: usize,
    },
    /// A matrix that must be symmetric positive definite is not (its Cholesky factorisation failed).
    #[error("{quantity} is not symmetric positive definite")]
    NotPositiveDefinite {
        /// Which matrix.
        quantity: &'static str,
    },
    /// A block declares body-axis noise ([`crate::NoiseFrame::Body`]) but is not the velocity or attitude
    /// block, the only ECEF-resolved vectors driven by the sensors' white noise.
    #[error("block {block:?}: body-axis noise is defined for the velocity and attitude blocks only")]
    BodyNoise {
        /// The block.
        block: BlockId,
    },
    /// A probability outside (0, 1).
    #[error("probability must lie in (0, 1), got {value}")]
    BadProbability {
        /// The value.
        value: f64,
    },
    /// The navigation state or IMU compensation could not take the correction (ins-core refused it).
    #[error("ins-core: {0}")]
    Core(#[from] ins_core::Error),
}
