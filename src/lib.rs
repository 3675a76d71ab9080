//! gins: the integrated navigator (being assembled).
#![deny(missing_docs)]

pub mod config;
pub mod io;
pub mod metrics;
pub mod nav;
pub mod plot;
pub mod run;
pub mod sim;
pub mod stats;
pub mod sweep;
