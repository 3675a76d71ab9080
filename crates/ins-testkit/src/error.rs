//! The crate's one error type.

use ins_kf::BlockId;

/// What went wrong in a check or a harness run (not a failed check: that is a report with `passed() ==
/// false`; this is a check that could not be carried out).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The filter crate refused something (a layout, a correction, an update).
    #[error("ins-kf: {0}")]
    Filter(#[from] ins_kf::Error),
    /// A measurement model refused its context or inputs.
    #[error("model: {0}")]
    Model(#[from] gnss_obs::Error),
    /// ins-core refused a state, a sample or a correction.
    #[error("ins-core: {0}")]
    Core(#[from] ins_core::Error),
    /// The simulator refused its configuration.
    #[error("ins-sim: {0}")]
    Sim(#[from] ins_sim::Error),
    /// A model broke the measurement contract in a way that makes a Jacobian check meaningless.
    #[error("model `{model}` breaks the measurement contract: {what}")]
    Contract {
        /// The model's label.
        model: &'static str,
        /// What is wrong (sizes, a block not in the layout, ...), with the numbers.
        what: String,
    },
    /// A state of the layout cannot be read back from an estimate against the truth: its block's correction
    /// changes nothing the kit can see (the INS state, the IMU compensation, the parameters).
    #[error(
        "state {index} of block {block:?} is not observable in the correction target (its correction changes nothing)"
    )]
    NotIdentifiable {
        /// The block.
        block: BlockId,
        /// The state's index inside the block.
        index: usize,
    },
    /// A setting out of range.
    #[error("{quantity} = {value} is out of range")]
    Setting {
        /// Which setting, with its unit.
        quantity: &'static str,
        /// The value given.
        value: f64,
    },
    /// A covariance that should be positive definite is not.
    #[error("{quantity} is not positive definite")]
    NotPositiveDefinite {
        /// Which matrix.
        quantity: &'static str,
    },
}
