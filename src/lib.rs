//! gins: the integrated navigator (being assembled).
#![deny(missing_docs)]

pub mod config;
pub mod io;
pub mod metrics;
pub mod stats;
