//! # gins-nav: the integrated GNSS/INS navigator
//!
//! The system of Ford, Hamilton, Bobye and Day ("GPS/MEMS Inertial Integration Methodology and Results",
//! NovAtel/BAE): an INS task at IMU rate (ins-core's ECEF strapdown mechanization) and a Kalman filter task
//! (ins-kf's error-state filter) closed in a loop, with the alignment procedure that needs no
//! gyrocompassing, GNSS position and velocity updates, time-differenced carrier-phase double differences,
//! wheel speed, non-holonomic constraints and zero-velocity updates (gnss-obs's models), robust weighting
//! and fault handling.
//!
//! ## Conventions (identical in every gins crate)
//! - SI units inside; degrees only at the edges. Frames: ECEF (WGS84), NED, body FRD; attitude `C_b^e`.
//! - Time: [`ins_core::GpsTime`], exact integer nanoseconds.
//! - IMU samples are increments (delta-theta, delta-v) over the interval ending at `t_end`, body frame,
//!   before compensation: the navigator applies its own bias and scale estimates.
//! - Positions of fixes are the antenna's ([`NavConfig::antenna_lever_b_m`] from the IMU, body frame); the
//!   solution is the IMU's.
//! - Error state: estimate minus truth, attitude error `psi` in ECEF on the left, corrections subtracted,
//!   innovations predicted minus measured (see ins-kf and gnss-obs).
//!
//! ## Feeding a live stream, sample by sample
//! Bring the INS to each observation's time (split the IMU sample that spans it), push what arrived for that
//! time, end the epoch, read the solution. Here a car accelerating north from 2 m/s, with position-only
//! fixes half a sample off the IMU grid: the navigator takes its heading from the track between fixes.
//! ```
//! use gins_nav::{GnssFix, NavConfig, Navigator, Observation, Status};
//! use ins_core::truth::{exact_increments, Trajectory, TurnTrajectory};
//! use ins_core::{Geodetic, GpsTime, ImuSample};
//! use nalgebra::Vector3;
//!
//! let truth = TurnTrajectory {
//!     origin: Geodetic::from_degrees(44.23, -76.49, 90.0),
//!     speed0_mps: 2.0,
//!     accel_mps2: 0.2,
//!     heading0_rad: 0.3,
//!     turn_rate_radps: 0.01,
//! };
//! let t0 = GpsTime::from_week_sow(2200, 100_000.0)?;
//! let mut nav = Navigator::new(NavConfig::siimu01())?;
//! let dt = 0.01;
//! let fix_at = |k: i64| t0.add_nanos(k * 1_000_000_000 + 5_000_000); // whole seconds + 5 ms
//! let mut next_fix = 0i64;
//! for k in 0..6000 {
//!     let (dth, dv) = exact_increments(&truth, k as f64 * dt, dt, 2);
//!     let sample = ImuSample::new(t0.add_nanos((k + 1) * 10_000_000), dt, dth, dv)?;
//!     let mut rest = Some(sample);
//!     while let Some(s) = rest {
//!         let tf = fix_at(next_fix);
//!         if s.t_start() < tf && tf < s.t_end {
//!             // A fix inside this sample: integrate up to it, apply it, go on with the remainder.
//!             let (a, b) = s.split_at(tf)?;
//!             nav.imu(&a)?;
//!             let p = truth.at(tf.seconds_since(t0));
//!             let fix = GnssFix {
//!                 time: tf,
//!                 position: ins_core::earth::ecef_to_geodetic(&p.pos_e_m),
//!                 sigma_ned_m: Vector3::repeat(0.02),
//!                 vel_ned_mps: None,
//!                 sigma_vel_ned_mps: None,
//!                 quality: None,
//!                 num_sats: None,
//!             };
//!             nav.push(Observation::Position(fix))?;
//!             nav.end_epoch()?;
//!             next_fix += 1;
//!             rest = Some(b);
//!         } else {
//!             nav.imu(&s)?;
//!             rest = None;
//!         }
//!     }
//! }
//! assert_eq!(nav.status(), Status::Navigating);
//! let sol = nav.solution().unwrap();
//! let err = sol.nav.pos_e_m - truth.at(sol.nav.time.seconds_since(t0)).pos_e_m;
//! assert!(err.norm() < 0.05, "{err}");
//! let truth_heading = 0.3 + 0.01 * sol.nav.time.seconds_since(t0);
//! let dh = ins_core::attitude::wrap_pi(sol.nav.euler().heading_rad - truth_heading);
//! assert!(dh.abs() < 0.5f64.to_radians(), "heading error {dh} rad");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Features
//! - `serde` (off by default): `Serialize` / `Deserialize` for [`Solution`] (with ins-core's `NavState`),
//!   [`Status`], [`AuxSummary`], the input types ([`GnssFix`], [`VelocityFix`], [`ReferencePoint`],
//!   [`OdometerSpeed`]), [`EpochReport`] and [`Outcome`], [`Policy`], [`RunLog`] and the counters
//!   ([`NavCounters`], [`KindCounters`], [`MeasurementKind`] as a string). Field names are the Rust ones
//!   (snake case, units in the names); enums are snake-case strings.
//!
//! ## A recorded run
//! [`Session`] does the same over a [`Recording`] (IMU samples, fixes, velocities, carrier epochs, wheel
//! speeds), with a [`Policy`] saying which measurements to use, and can be cloned as a checkpoint (the
//! outage sweep restarts every outage from one). gins-io reads recordings into these types and gins-eval
//! runs, compares and sweeps them.
#![deny(missing_docs)]

/// nalgebra, as every public signature uses it (re-exported from ins-core).
pub use ins_core::nalgebra;

mod config;
mod counters;
mod input;
mod nav;
mod session;

pub use config::{
    AlignmentMode, HeadingInit, ImuNoise, InitialState, MAX_ACCEL_BIAS_MPS2, MAX_ARW_RAD_PER_SQRT_S,
    MAX_GYRO_BIAS_RADPS, MAX_LEVER_ARM_M, MAX_TIME_OFFSET_S, MAX_VRW_MPS_PER_SQRT_S, NavConfig, RobustConfig,
    SelfCalibration,
};
pub use counters::{KindCounters, MeasurementKind, NavCounters};
pub use input::{GnssFix, OdometerSpeed, ReferencePoint, VelocityFix};
pub use nav::{
    AuxSummary, CalibrationEstimates, DRIFT_CLONE_TAG, EpochReport, Estimate, FIX_CLONE_TAG, MAX_GNSS_SPEED_MPS,
    MAX_UNGATED_INNOVATION_M, NavError, Navigator, Observation, Outcome, Solution, Status,
};
pub use session::{Policy, Recording, ReferencePointKind, RunLog, Session, nearest};
