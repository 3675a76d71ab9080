//! # ins-testkit: property-based testing of filter models
//!
//! The checks the gins crates run on their own models, offered for yours: write a measurement model
//! ([`gnss_obs::MeasurementModel`]) or a state block ([`ins_kf::StateBlock`]) and check it in a few lines.
//!
//! - [`strategies`]: proptest strategies for positions anywhere (poles included, -10 km to 1000 km),
//!   velocities, attitudes (uniform on SO(3), near gimbal lock), IMU increments with jittered intervals,
//!   error states and SPD covariances of a layout, satellite geometries, whole [`CheckPoint`]s.
//! - [`JacobianChecker`]: any model's analytic Jacobian against central differences of its innovation,
//!   with the estimate moved through the real closed-loop correction of the layout's blocks
//!   ([`ins_kf::StateLayout::apply_correction`]); a per-column [`JacobianReport`].
//! - [`check_block`]: a coupled block's `sensor_jacobian` against finite differences of the compensated
//!   sensor output through its own `apply_correction`, and its `sensor_structure` against its Jacobian.
//! - [`ConsistencyHarness`]: Monte Carlo over a layout and your sensors on a simulated trajectory (ins-sim's
//!   routes and IMU error models) through the real mechanization and closed loop; NEES and NIS against
//!   their chi-square intervals in a [`ConsistencyReport`].
//!
//! ## Why a crate and not a feature
//! It is meant as a **dev-dependency**: proptest, the simulator and the harness never enter a library
//! crate's normal build (a `testkit` feature on ins-kf or gnss-obs would put proptest into their
//! dependency graph and make them depend on ins-sim, against the direction of the workspace's arrows).
//! A dev-dependency cycle (`gnss-obs` dev-depends on `ins-testkit`, which depends on `gnss-obs`) is fine for
//! integration tests, which is how the workspace's own model tests use it.
//!
//! ## Conventions (identical in every gins crate)
//! - **Units** SI; a bare `f64` in a public signature carries its unit in its name. **Frames** ECEF WGS84
//!   (`e`), NED (`n`), body FRD (`b`); `att_be` = `C_b^e`.
//! - **Error state** *estimate minus truth*: `dr = r_hat - r`, `C_hat = (I + [psi x]) C` with `psi` in ECEF
//!   multiplying on the left, sensor errors `w_hat - w = db_g + dM_g w`, parameters `l_hat - l`.
//!   **Corrections subtract** it. The kit never assumes this: `x_hat + d` is always made by correcting with
//!   `-d` through the blocks ([`CheckPoint::perturbed`]), so a block whose correction has the wrong sign shows
//!   up as a Jacobian of the wrong sign.
//! - **Innovations** predicted minus measured, `dz = h(x_hat) - z`, `H = d dz / d dx`.
//!
//! ## Example: check GNSS velocity (lever arm with the rotation term) on random states
//! ```
//! use gnss_obs::GnssVelocity;
//! use ins_kf::{ErrorModel, LayoutConfig, ParamBlock, StateLayout, StateSet};
//! use ins_testkit::{JacobianChecker, strategies::{self, Attitudes}};
//! use nalgebra::Vector3;
//! use proptest::{strategy::{Strategy, ValueTree}, test_runner::TestRunner};
//! use std::sync::Arc;
//!
//! let cfg = LayoutConfig {
//!     position_sigma_m: 1.0, velocity_sigma_mps: 0.1, attitude_sigma_rad: Vector3::repeat(0.01),
//!     arw_psd_rad2ps: Vector3::repeat(1e-8), vrw_psd_m2ps3: Vector3::repeat(1e-6),
//!     gyro_bias: ErrorModel::random_constant(1e-4).into(), accel_bias: ErrorModel::random_constant(1e-2).into(),
//!     gyro_z_column: ErrorModel::random_constant(1e-3),
//!     gyro_scale: ErrorModel::random_constant(1e-3),
//!     accel_scale: ErrorModel::random_constant(1e-3),
//! };
//! let mut blocks = cfg.blocks(StateSet::ZColumn18)?;
//! blocks.push(Arc::new(ParamBlock::lever_arm(ErrorModel::random_constant(0.1))?));
//! let layout = StateLayout::new(blocks)?;
//! let model = GnssVelocity::new(Vector3::zeros(), Vector3::repeat(0.05), Vector3::zeros(), Vector3::zeros())?;
//! let points = strategies::check_point(layout, 40.0, Attitudes::Uniform, 1.0);
//! let mut runner = TestRunner::deterministic();
//! for _ in 0..8 {
//!     let point = points.new_tree(&mut runner).map_err(|e| e.to_string())?.current();
//!     let report = JacobianChecker::new().check(&model, &point)?;
//!     assert!(report.passed(), "{report}");
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Examples: `cargo run -p ins-testkit --example barometer` (a user's barometer bias block and height
//! model, checked by the kit), `--example custom_filter` (a 15-state filter with a custom block and model,
//! property-tested and Monte Carlo-tested). Benchmarks: `cargo bench -p ins-testkit --bench kit`.
//!
//! ## Cost (measured)
//! `cargo bench -p ins-testkit --bench kit`, wall time on the shared 2-core development machine at load
//! 8-14 (so upper bounds; two runs, before and after the GNSS models gained their time-offset terms):
//!
//! | operation | time |
//! |---|---|
//! | Jacobian check of GNSS position + velocity on the 18-state layout (36 columns) | 157-205 us (4-6 us a column) |
//! | consistency harness, 50 runs x 60 s (15 states, 100 Hz IMU, 1 Hz fixes, NEES every epoch) | 421-451 ms (9 ms a run) |
//!
//! A proptest of 64 points over a 22-state layout is therefore a few tens of milliseconds, and a 50-run NEES
//! test a fraction of a second in an optimised test profile.
#![deny(missing_docs)]

mod consistency;
mod dynamics;
mod error;
mod jacobian;
mod point;
pub mod strategies;

pub use consistency::{
    AverageTest, ConsistencyHarness, ConsistencyReport, MakeModel, RunTrace, Scenario, Sensor, SimulateTruth,
    normal_vector, white_noise_imu,
};
pub use dynamics::{DynamicsReport, check_block};
pub use error::Error;
pub use jacobian::{CBRT_EPS, ColumnCheck, JacobianChecker, JacobianReport, Tolerance, default_step};
pub use point::{CheckPoint, estimate_error, probe_steps};
/// The generator the harness hands to [`Sensor::simulated_by`] functions.
pub use rand_chacha::ChaCha8Rng;
