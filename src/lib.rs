//! gins: the integrated navigator (being assembled).
#![deny(missing_docs)]

pub mod metrics;
pub mod stats;
