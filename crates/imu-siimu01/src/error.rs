//! The one error type of imu-siimu01.

use ins_core::GpsTime;

/// Everything that can go wrong in this crate. Stream errors carry the stream offset of the byte where the
/// rejected frame candidate started (`offset`, bytes since the decoder was created).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The two sync bytes are not there (only from [`crate::Frame::from_bytes`]; the stream decoder skips
    /// such bytes silently and counts them in [`crate::Stats::skipped_bytes`]).
    #[error("no sync at offset {offset}: found {found:02X?}")]
    NoSync {
        /// Offset of the candidate.
        offset: u64,
        /// The two bytes found.
        found: [u8; 2],
    },
    /// Sync found, but the version byte is not one this crate reads.
    #[error("unknown layout version {version} at offset {offset} (this crate reads {supported})")]
    UnknownVersion {
        /// Offset of the candidate.
        offset: u64,
        /// The version byte found.
        version: u8,
        /// The version this crate reads.
        supported: u8,
    },
    /// Sync and version found, but the declared length is not the frame length.
    #[error("bad declared length {length} at offset {offset} (expected {expected})")]
    BadLength {
        /// Offset of the candidate.
        offset: u64,
        /// The declared length.
        length: u8,
        /// The length of a frame of this layout.
        expected: u8,
    },
    /// A complete candidate whose CRC does not match (corruption, or a frame cut short and run into the next).
    #[error("bad CRC at offset {offset}: frame says {expected:#010x}, bytes give {computed:#010x}")]
    BadChecksum {
        /// Offset of the candidate.
        offset: u64,
        /// CRC carried in the frame.
        expected: u32,
        /// CRC computed over the frame's bytes.
        computed: u32,
    },
    /// Fewer bytes than a frame: from [`crate::Frame::from_bytes`], or from [`crate::Decoder::finish`] for a
    /// started frame at the end of the stream.
    #[error("truncated frame at offset {offset}: {have} of {need} bytes")]
    Truncated {
        /// Offset of the candidate.
        offset: u64,
        /// Bytes present.
        have: usize,
        /// Bytes a frame needs.
        need: usize,
    },
    /// A receive-time mark earlier than the one before it. The mark is ignored.
    #[error("receive time goes backwards at stream offset {offset}: {time} after {previous}")]
    TimeBackwards {
        /// Stream offset of the rejected mark.
        offset: u64,
        /// Time of the previous mark.
        previous: GpsTime,
        /// Time of the rejected mark.
        time: GpsTime,
    },
    /// A receive-time mark for a stream offset before the previous mark's. The mark is ignored.
    #[error("time mark for offset {offset} comes after one for offset {previous_offset}")]
    MarkOutOfOrder {
        /// Offset of the rejected mark.
        offset: u64,
        /// Offset of the previous mark.
        previous_offset: u64,
    },
    /// A frame without a receive time cannot become an [`ins_core::ImuSample`].
    #[error("frame at offset {offset} has no receive time (no time mark before or inside it)")]
    NoTimeTag {
        /// Offset of the frame.
        offset: u64,
    },
    /// A NaN or infinite value given to the encoder or a configuration.
    #[error("{quantity} is not finite: {value}")]
    NonFinite {
        /// What the number was.
        quantity: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A configuration value out of its range (a zero interval, a matrix that is not a rotation).
    #[error("{quantity} is out of range: {value}")]
    OutOfRange {
        /// What the number was.
        quantity: &'static str,
        /// The offending value (for a matrix: the largest deviation from orthonormality).
        value: f64,
    },
    /// ins-core rejected the converted sample.
    #[error("ins-core rejected the sample: {0}")]
    Core(#[from] ins_core::Error),
}
