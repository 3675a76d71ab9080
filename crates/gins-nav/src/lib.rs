//! # gins-nav: the integrated GNSS/INS navigator
//!
//! The system of Ford, Hamilton, Bobye and Day ("GPS/MEMS Inertial Integration Methodology and Results",
//! NovAtel/BAE): an INS task at IMU rate (ins-core's ECEF strapdown mechanization) and a Kalman filter task
//! (ins-kf's error-state filter) closed in a loop, with the alignment procedure that needs no
//! gyrocompassing, GNSS position and velocity updates, time-differenced carrier-phase double differences,
//! wheel speed, non-holonomic constraints and zero-velocity updates (gnss-obs's models).
#![deny(missing_docs)]

mod input;
mod nav;
mod session;

pub use input::{GnssFix, OdometerSpeed, ReferencePoint, VelocityFix};
pub use nav::*;
pub use session::*;
