//! # ins-sim: the error budget of the seed paper and simulated drives with known truth
//!
//! Two jobs. **The simulator** produces the paper's test drives (Ford et al., NovAtel/BAE: a land vehicle
//! with turns every 30 s, "medium dynamics", or every 2 minutes, "low dynamics") with exact truth, so the
//! whole navigator can be run and judged on data whose truth is known: [`trajectory`] (routes, exact
//! position / velocity / attitude at any time), [`imu`] (SiIMU01, HG1700-class and consumer-MEMS error models,
//! Allan deviation), [`inject`] (an IMU spec's errors applied to a recorded stream: "a SiIMU01 on a real
//! drive"), [`gnss`] (RTK fixes, a Kepler GPS constellation, carrier phases, wheel speed) and
//! [`drive`] (the bundle), [`adapt`] (the carrier phases as gnss-obs `ObsEpoch`s, the IMU samples as a
//! SiIMU01 byte stream through the imu-siimu01 encoder). **The error budget**: [`budget`] reproduces the
//! paper's INS ERROR ANALYSIS, Tables 3 to 6, in closed form beside the printed figures
//! ([`budget_report`]); [`budget_sim`] checks each row by simulation through `ins_core::Mechanizer`;
//! [`lincov`] is a linear covariance analysis of the outage error growth on the ins-kf filter, with each
//! source's share. [`selfcal`] runs a closed-loop filter on a drive that contains the installation and sensor
//! parameters a recording does not come with (time offset, lever arm, mounting, odometer scale and latency,
//! scale factors) and measures how well it recovers them.
//!
//! Examples: `cargo run -p ins-sim --example budget [-- --simulate]`, `--example lincov`, `--example drive`,
//! `--example my_imu_budget` (the budget for your own IMU's datasheet numbers, each row checked by simulation).
//!
//! ## Conventions (identical in every gins crate)
//! - **Units**: SI inside; a bare `f64` in a public signature carries its unit in its name (`dt_s`,
//!   `sigma_m`, `arw_rad_per_rts`). Degrees, deg/h, mg and ppm only in presets, reports and constants
//!   ([`imu::DEG_PER_H`], [`imu::MILLI_G`]).
//! - **Frames**: ECEF WGS84 (`e`), NED (`n`), body FRD (`b`); `att_be` = `C_b^e`. Euler angles roll, pitch,
//!   heading in the ZYX order.
//! - **Time**: `ins_core::GpsTime` for every time tag; trajectories are parametrised by seconds since their
//!   start (`t_s`), and a drive maps them with its `start` time.
//! - **IMU samples** are `ins_core::ImuSample` increments. The sensor model is the one
//!   `ins_core::ImuCompensation` inverts: `measured = (I + M) true + bias dt + noise`.
//! - **Errors** are *value held minus truth* (the workspace's error-state convention).
//! - **Randomness**: ChaCha8, seeded by the caller; the same seed reproduces a drive bit for bit.
//!
//! ## Example
//! A short medium-dynamics drive, and a free INS on its IMU with the turn-on errors removed:
//! ```
//! use ins_sim::drive::{DriveConfig, SimulatedDrive};
//! use ins_core::Mechanizer;
//!
//! let mut cfg = DriveConfig::medium_dynamics();
//! cfg.route.duration_s = 120.0;
//! let drive = SimulatedDrive::simulate(&cfg, 1)?;
//! assert_eq!(drive.imu.len(), 12_000);
//! assert_eq!(drive.fixes.len(), 120);
//! let comp = drive.imu_errors.compensation()?;
//! let mut ins = Mechanizer::new(drive.truth_state(cfg.start))?;
//! for s in &drive.imu[..1000] {
//!     ins.step(&comp.apply(s))?;
//! }
//! let err_m = (ins.state().pos_e_m - drive.truth(ins.state().time).pos_e_m).norm();
//! assert!(err_m < 1.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod error;

pub mod adapt;
pub mod budget;
pub mod budget_sim;
pub mod drive;
pub mod gnss;
pub mod imu;
pub mod inject;
pub mod lincov;
pub mod selfcal;
pub mod trajectory;

pub use budget::{BudgetSpec, BudgetTable, Source, budget_report};
pub use drive::{DriveConfig, SimulatedDrive};
pub use error::Error;
pub use imu::{ImuErrorModel, ImuErrors, ImuSpec};
pub use trajectory::{DriveSpec, LandVehicle};
