//! # gins-nav: the integrated GNSS/INS navigator
//!
//! The system of Ford, Hamilton, Bobye and Day ("GPS/MEMS Inertial Integration Methodology and Results",
//! NovAtel/BAE): an INS task at IMU rate (ins-core's ECEF strapdown mechanization) and a Kalman filter task
//! (ins-kf's error-state filter) closed in a loop, with the alignment procedure that needs no
//! gyrocompassing, GNSS position and velocity updates, time-differenced carrier-phase double differences,
//! wheel speed, non-holonomic constraints and zero-velocity updates (gnss-obs's models), robust weighting
//! and fault handling.
#![deny(missing_docs)]

mod config;
mod counters;
mod input;
mod nav;
mod session;

pub use config::{
    AlignmentMode, HeadingInit, ImuNoise, InitialState, MAX_ACCEL_BIAS_MPS2, MAX_ARW_RAD_PER_SQRT_S,
    MAX_GYRO_BIAS_RADPS, MAX_LEVER_ARM_M, MAX_VRW_MPS_PER_SQRT_S, NavConfig, RobustConfig,
};
pub use counters::{KindCounters, MeasurementKind, NavCounters};
pub use input::{GnssFix, OdometerSpeed, ReferencePoint, VelocityFix};
pub use nav::{
    AuxSummary, DRIFT_CLONE_TAG, EpochReport, FIX_CLONE_TAG, MAX_GNSS_SPEED_MPS, MAX_UNGATED_INNOVATION_M, NavError,
    Navigator, Observation, Outcome, Solution, Status,
};
pub use session::*;
