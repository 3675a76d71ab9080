//! # gins-eval: run configurations, loading, comparison, the outage sweep and reports
//!
//! What turns the navigator into an evaluation tool: a TOML run configuration (schema and checks), loading a
//! recording through gins-io's readers, running it through gins-nav, comparing the solution with a reference,
//! the outage sweep, statistics, reports and plots.
#![deny(missing_docs)]

pub mod calibration;
pub mod config;
pub mod load;
pub mod metrics;
pub mod plot;
pub mod report;
pub mod stats;
pub mod sweep;
