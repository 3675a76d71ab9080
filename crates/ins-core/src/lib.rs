//! # ins-core: strapdown inertial navigation in ECEF
//!
//! The INS task of the seed paper (Ford et al., NovAtel/BAE): at IMU rate, keep the attitude, rotate the
//! delta-v to ECEF, remove gravity and Coriolis, integrate once for velocity and again for position; at a
//! GNSS epoch inside an IMU interval, split the sample and stop at the exact epoch.
//!
//! ## Conventions (identical in every gins crate)
//! - **Units**: SI inside (m, s, rad, m/s, m/s^2). A bare `f64` in a public signature carries its unit in
//!   its name (`dt_s`, `lat_rad`). Degrees only at the edges (files, reports, `from_degrees`).
//! - **Frames**: ECEF (WGS84, `e`), local level NED (`n`), body FRD (`b`, forward-right-down). Names say the
//!   frame: `pos_e_m` is a position resolved in ECEF in metres.
//! - **Attitude**: `att_be` is the unit quaternion `C_b^e` that takes body components to ECEF components;
//!   `att_bn` likewise to NED. Euler angles are roll, pitch, heading in the ZYX order,
//!   `C_b^n = Rz(heading) Ry(pitch) Rx(roll)` ([`Euler`]).
//! - **Time**: [`GpsTime`], integer nanoseconds of GPS time; never an `f64` since 1980.
//! - **IMU data**: [`ImuSample`] holds increments, delta-theta (rad) and delta-v (m/s) over the interval
//!   that ends at `t_end`, in the body frame. Rate data is converted explicitly with
//!   [`ImuSample::from_rates`].
//! - **Error state** (used by ins-kf, gnss-obs and gins; stated here once): every error is *the value the
//!   navigator holds minus the truth*. Position and velocity errors are additive in ECEF:
//!   `dr = r_hat - r`, `dv = v_hat - v`. The attitude error `psi` is a small rotation vector resolved in
//!   ECEF, multiplying on the left: `C_hat_b^e = (I + [psi x]) C_b^e` (Groves eq. 14.5-14.7). Sensor-error
//!   states are the errors left in the *compensated* measurements, `w_hat - w = db_g + dM_g w`. A
//!   correction is therefore always *subtracted*: `r = r_hat - dr`, `C_b^e = (I - [psi x]) C_hat_b^e`,
//!   and the compensation absorbs it: `b_g += db_g`.
//!
//! ## IMU specifications
//! [`ImuSpec`] ([`GyroSpec`], [`AccelSpec`]): the error figures of an IMU, per axis where they differ in
//! practice, with the presets SiIMU01 (the paper's unit), HG1700 class and consumer MEMS, and the
//! power spectral densities a filter or a simulator derives from them.
//!
//! ## Mechanization
//! [`Mechanizer`] implements Groves 2nd ed. section 5.5 in ECEF: attitude update with the body rotation
//! vector (two-sample coning correction, Savage ch. 7) and the Earth-rotation term; delta-v with the
//! rotation and two-sample sculling terms and the Earth-rotation correction over the interval; gravity
//! ([`earth::gravity_ecef`], J2 plus centrifugal) and Coriolis at the interval midpoint; trapezoidal
//! position. Sample intervals may vary. [`Mechanizer::step_until`] stops at an exact epoch inside a
//! sample and hands back the rest.
//!
//! ## Features
//! - `std` (default): use the standard library.
//! - `libm`: `no_std` maths through `libm` (build with `--no-default-features --features libm`).
//! - `serde` (off by default): `Serialize` / `Deserialize` for [`GpsTime`] (GPS week and nanoseconds of
//!   week, exact), [`Euler`], [`Geodetic`], [`NavState`] and [`ImuSample`] (read back through the same
//!   checks as their constructors). Works without `std`. An `f64` comes back from JSON bit for bit with
//!   serde_json's `float_roundtrip` feature (without it, to within one unit in the last place).
//! - `hifitime` (off by default): `GpsTime::to_epoch` / `GpsTime::from_epoch` and `From` / `TryFrom`
//!   with [`hifitime::Epoch`](https://docs.rs/hifitime) in the GPST time scale, exact to the nanosecond
//!   both ways (hifitime is the Rust ecosystem's time library: UTC with leap seconds, TAI, TT, TDB, GNSS
//!   scales; gins keeps its own integer GPS time so that the mechanization needs no dependency).
//!
//! More: `cargo run -p ins-core --example mechanize_rates` mechanizes a minute of a turning car from rate
//! samples (converted to increments at the edge) and compares it with the exact trajectory.
//!
//! ## Example
//! A car at rest for ten seconds at 100 Hz, with the increments an ideal IMU would give:
//! ```
//! use ins_core::{earth::Geodetic, truth::{self, Static, Trajectory}, Euler, GpsTime, ImuSample, Mechanizer, NavState};
//! use nalgebra::{UnitQuaternion, Vector3};
//!
//! let here = Geodetic::from_degrees(51.0, -114.0, 1100.0);
//! let truth_path = Static { position: here, att_bn: UnitQuaternion::identity() };
//! let t0 = GpsTime::from_week_sow(1485, 152143.0)?;
//! let start = NavState::from_geodetic(t0, &here, &Vector3::zeros(), &Euler::default());
//! let mut ins = Mechanizer::new(start)?;
//! for k in 0..1000 {
//!     let (dth, dv) = truth::exact_increments(&truth_path, k as f64 * 0.01, 0.01, 2);
//!     let t_end = t0.add_nanos((k + 1) * 10_000_000);
//!     ins.step(&ImuSample::new(t_end, 0.01, dth, dv)?)?;
//! }
//! let drift_m = (ins.state().pos_e_m - truth_path.at(10.0).pos_e_m).norm();
//! assert!(drift_m < 1e-6);
//! # Ok::<(), ins_core::Error>(())
//! ```
#![cfg_attr(not(feature = "std"), no_std)]
#![deny(missing_docs)]

mod error;
#[cfg(feature = "hifitime")]
mod hifitime_bridge;
mod imu;
mod math;
mod mech;
mod spec;
mod time;

#[cfg(feature = "std")]
pub mod allan;
pub mod attitude;
pub mod earth;
pub mod frames;
pub mod truth;

/// The linear-algebra crate every public signature of the workspace uses (nalgebra 0.35), re-exported so
/// that a user's `Vector3` is the same type as ours without pinning the version twice.
pub use nalgebra;

pub use attitude::{Euler, skew};
pub use earth::Geodetic;
pub use error::Error;
pub use imu::{
    ImuCompensation, ImuSample, MAX_RATE_RADPS, MAX_SAMPLE_INTERVAL_S, MAX_SPECIFIC_FORCE_MPS2, MIN_SAMPLE_INTERVAL_S,
};
pub use mech::{Compensation, Mechanizer, NavState, continuity_tolerance_s};
pub use spec::{
    AccelSpec, DEG_PER_H, DEG_PER_RTH, G0_MPS2, GyroSpec, ImuSpec, MILLI_G, MPS_PER_RTH, SIIMU01_BIAS_CORR_TIME_S,
};
pub use time::{GpsTime, NS_PER_WEEK};
