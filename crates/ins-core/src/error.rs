//! The one error type of ins-core.

use crate::GpsTime;

/// Everything that can go wrong in ins-core. Each variant carries the evidence.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A NaN or infinite number where a finite one is required.
    #[error("{quantity} is not finite: {value}")]
    NonFinite {
        /// What the number was.
        quantity: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A finite number outside the physically meaningful range.
    #[error("{quantity} is out of range: {value}")]
    OutOfRange {
        /// What the number was.
        quantity: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A sample interval shorter than [`crate::MIN_SAMPLE_INTERVAL_S`] (zero and negative included) or longer
    /// than [`crate::MAX_SAMPLE_INTERVAL_S`].
    #[error("sample interval {dt_s} s is not in [{min} s, {max} s]", min = crate::MIN_SAMPLE_INTERVAL_S, max = crate::MAX_SAMPLE_INTERVAL_S)]
    BadInterval {
        /// The interval given, in seconds.
        dt_s: f64,
    },
    /// A sample whose end time is not after the current time of the navigation state.
    #[error("time goes backwards: state at {state}, sample ends at {sample_end}")]
    TimeBackwards {
        /// Time of the navigation state.
        state: GpsTime,
        /// End time of the sample that was offered.
        sample_end: GpsTime,
    },
    /// A sample that does not start where the navigation state is (a gap or an overlap in the data).
    #[error("sample starts at {sample_start} but the state is at {state} (gap or overlap of {gap_s} s)")]
    Discontinuity {
        /// Time of the navigation state.
        state: GpsTime,
        /// Start time of the sample (end time minus interval).
        sample_start: GpsTime,
        /// `sample_start - state`, seconds (positive: a gap; negative: an overlap).
        gap_s: f64,
    },
    /// An epoch that does not fall strictly inside the sample that was to be split there.
    #[error("epoch {epoch} is not inside the sample ({start}, {end})")]
    EpochOutsideSample {
        /// The requested epoch.
        epoch: GpsTime,
        /// Sample start.
        start: GpsTime,
        /// Sample end.
        end: GpsTime,
    },
}
