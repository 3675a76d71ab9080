//! # gins: GNSS/INS navigation crates, one name
//!
//! A facade over the workspace: each module is one of the gins crates, so `gins::nav::Navigator` is
//! `gins_nav::Navigator`. Depend on the crate you need directly to compile less (a user of the navigator
//! needs only `gins-nav`; see the README's crate map).
#![deny(missing_docs)]

pub use gins_eval as eval;
pub use gins_io as io;
pub use gins_nav as nav;
pub use gins_paper as paper;
pub use gnss_obs;
pub use imu_siimu01;
pub use ins_core;
pub use ins_kf;
pub use ins_sim;
