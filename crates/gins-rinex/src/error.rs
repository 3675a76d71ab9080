//! The crate's error type.

use ins_core::GpsTime;

/// Everything that can go wrong reading a RINEX file or turning it into carrier-phase epochs. Every
/// variant that comes from a file names it and the line (1-based, in the file as stored: for Compact
/// RINEX, the compressed line).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The file could not be opened or read (or its gzip stream is corrupt).
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The operating-system or gzip error.
        #[source]
        source: std::io::Error,
    },
    /// A field does not hold what the format says it must.
    #[error("{file}:{line}: {field}: {reason} (found {value:?})")]
    Field {
        /// The file.
        file: String,
        /// Line number, 1-based.
        line: usize,
        /// The field, as the format names it (with its columns where they are fixed).
        field: &'static str,
        /// The text found (trimmed, at most 80 characters).
        value: String,
        /// What was expected.
        reason: &'static str,
    },
    /// The file ends inside a header or an epoch.
    #[error("{file}:{line}: file ends early: {expected}")]
    Truncated {
        /// The file.
        file: String,
        /// The last line read, 1-based.
        line: usize,
        /// What was still expected.
        expected: &'static str,
    },
    /// A header record the reader needs is missing.
    #[error("{file}: header record {record:?} missing")]
    MissingHeader {
        /// The file.
        file: String,
        /// The RINEX header label.
        record: &'static str,
    },
    /// A valid file of a kind or version this reader does not handle.
    #[error("{file}:{line}: not supported: {what}")]
    Unsupported {
        /// The file.
        file: String,
        /// Line number, 1-based.
        line: usize,
        /// What.
        what: String,
    },
    /// An epoch is not later than the one before it.
    #[error("{file}:{line}: epoch {this} is not after the previous epoch {previous}")]
    EpochNotIncreasing {
        /// The file.
        file: String,
        /// Line number of the epoch record, 1-based.
        line: usize,
        /// The previous epoch (GPS week:seconds).
        previous: GpsTime,
        /// This epoch.
        this: GpsTime,
    },
    /// A satellite appears twice in one epoch.
    #[error("{file}:{line}: satellite {sv} appears twice in the epoch at {time}")]
    DuplicateSatellite {
        /// The file.
        file: String,
        /// Line number of the second appearance, 1-based.
        line: usize,
        /// The satellite, RINEX 3 style (`G05`).
        sv: String,
        /// The epoch.
        time: GpsTime,
    },
    /// The signal asked for is not in the file's observation types.
    #[error("{file}: no observation type {wanted} for system {system} (the file has {available:?})")]
    MissingSignal {
        /// The file.
        file: String,
        /// The system.
        system: gnss_obs::GnssSystem,
        /// The observation codes that would do.
        wanted: String,
        /// The codes the header declares for the system.
        available: Vec<String>,
    },
    /// A UBX frame or field is invalid (bad checksum, length, or a field out of its range).
    #[error("UBX: {field}: {reason} (found {value})")]
    Ubx {
        /// The message and field.
        field: &'static str,
        /// The value found.
        value: String,
        /// What was expected.
        reason: &'static str,
    },
    /// A model computation (ephemeris, geometry) failed.
    #[error(transparent)]
    Model(#[from] gnss_obs::Error),
}

/// Shorten a field for an error message.
pub(crate) fn shown(s: &str) -> String {
    let t = s.trim();
    if t.len() <= 80 {
        t.to_string()
    } else {
        let mut end = 80;
        while !t.is_char_boundary(end) {
            end -= 1;
        }
        format!("{}...", &t[..end])
    }
}
