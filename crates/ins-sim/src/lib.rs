//! ins_sim (in progress)
#![deny(missing_docs)]
mod error;
pub mod gnss;
pub mod imu;
pub mod trajectory;
pub use error::Error;
