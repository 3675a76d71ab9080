//! gins: the integrated navigator (being assembled).
#![deny(missing_docs)]

pub mod config;
pub mod io;
pub mod load;
pub mod metrics;
pub mod nav;
pub mod paper;
pub mod plot;
pub mod report;
pub mod run;
pub mod sim;
pub mod stats;
pub mod sweep;
