//! ins_sim (in progress)
#![deny(missing_docs)]
mod error;
pub mod trajectory;
pub use error::Error;
