//! # gnss-obs: GNSS and vehicle measurement models for the ECEF error-state INS filter
//!
//! The measurements of the seed paper (Ford et al., NovAtel/BAE) as models any filter on [`ins_kf`] can use:
//! GNSS position and velocity with the antenna lever arm, time-differenced carrier-phase double differences
//! with a cloned position block, wheel pickoff speed, non-holonomic constraints, zero velocity and zero
//! angular rate. Each model has a measurement function `predict(nav)`, analytic Jacobian blocks
//! `jacobian(nav)` (checked against finite differences of `predict` in the tests) and `measurement(nav)`,
//! which gives an [`ins_kf::Measurement`].
//!
//! ## Conventions (identical in every gins crate)
//! - **Units**: SI inside; a bare `f64` in a public signature carries its unit in its name. Degrees only at
//!   the edges.
//! - **Frames**: ECEF WGS84 (`e`), NED (`n`), body FRD (`b`). `att_be` is `C_b^e`.
//! - **Error state**: every error is *the value the navigator holds minus the truth*: `dr = r_hat - r`,
//!   `dv = v_hat - v` (ECEF), attitude `C_hat_b^e = (I + [psi x]) C_b^e` with `psi` resolved in ECEF, sensor
//!   errors `w_hat - w = db_g + dM_g w`, lever arm `dl = l_hat - l`, odometer scale `ds = s_hat - s`, clone
//!   `dr_1 = r_hat(t1) - r(t1)`.
//! - **Measurements**: innovation `dz = h(x_hat) - z` (**predicted minus measured**), `H = dh/d(dx)` with
//!   `x_hat = x + dx`, so `dz = H dx - v`, `v ~ N(0, R)`; the filter estimates `dx_hat = K dz` and subtracts it.
//! - **Lever arms** are body-frame vectors from the IMU to the point (antenna phase centre, wheel contact
//!   point), in metres. Models take the *current estimate* of a lever arm, of the odometer scale and of the
//!   compensated angular rate; whether the matching error blocks get Jacobian columns is chosen with
//!   [`LeverArmBlock`], [`GyroBlocks`] and [`OdometerScaleBlock`].
//! - **Carrier phase** sign is an explicit input, [`PhaseSign`]: NovAtel's accumulated Doppler range (ADR) is
//!   *minus* the carrier phase ([`PhaseSign::OppositeToRange`]); RINEX phase follows the range
//!   ([`PhaseSign::SameAsRange`]).
//!
//! ## Models
//! - [`GnssPosition`], [`GnssVelocity`] (with the lever-arm rotation term).
//! - [`WheelSpeed`] (odometer along-track speed), [`Nhc`], [`Zupt`], [`Zaru`].
//! - [`tdcp`]: time-differenced carrier-phase double differences, cycle-slip screening and satellite
//!   selection; [`displacement()`]: the receiver displacement from the same observations.
//! - Satellites: [`SvId`] (system and number, `G05`), [`GnssSystem`], [`Exclusion`], and the shared
//!   geometry [`geometric_range`], [`elevation_rad`], [`lock_continuous`].
//!
//! ## Example
//! A GNSS fix 1 m north of where the INS thinks its antenna is:
//! ```
//! use gnss_obs::{FixPosition, GnssPosition};
//! use ins_core::{Euler, Geodetic, GpsTime, NavState};
//! use nalgebra::Vector3;
//!
//! let here = Geodetic::from_degrees(44.23, -76.47, 80.0);
//! let nav = NavState::from_geodetic(GpsTime::from_week_sow(1485, 152143.0)?, &here, &Vector3::zeros(), &Euler::default());
//! let lever_b_m = Vector3::new(0.0, 0.0, -1.5); // antenna 1.5 m above the IMU
//! let antenna = NavState { pos_e_m: nav.pos_e_m + nav.att_be * lever_b_m, ..nav };
//! let north = ins_core::earth::c_ne(here.lat_rad, here.lon_rad).column(0).into_owned();
//! let fix = FixPosition::Ecef(antenna.pos_e_m + north);
//! let model = GnssPosition::new(fix, Vector3::new(0.02, 0.02, 0.05), lever_b_m)?;
//! let m = model.measurement(&nav)?;
//! // predicted minus measured: the INS is 1 m south of the fix
//! assert!((m.innovation.norm() - 1.0).abs() < 1e-6);
//! assert_eq!(m.jacobian.len(), 2); // Position and Attitude
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod blocks;
pub mod displacement;
mod error;
mod gnss;
mod model;
mod sat;
pub mod tdcp;
mod vehicle;

pub use blocks::{GyroBlocks, LeverArmBlock};
pub use displacement::{
    Displacement, DisplacementOptions, chained_displacement, chained_displacement_with, displacement,
    displacement_with, with_consistent_satellite_clocks,
};
pub use error::Error;
pub use gnss::{FixPosition, GnssPosition, GnssVelocity};
pub use model::{MeasurementModel, ModelContext};
pub use sat::{
    Exclusion, ExclusionReason, GnssSystem, Range, SatStateEpoch, SvId, elevation_rad, geometric_range, lock_continuous,
};
pub use tdcp::{
    DoubleDifferences, ObsEpoch, PhaseSign, SatObs, SystemMixing, TdcpConfig, double_differences, select_satellites,
    select_satellites_geometry,
};
pub use vehicle::{Nhc, OdometerScaleBlock, WheelSpeed, Zaru, Zupt};

/// Speed of light in vacuum, m/s (the GPS value, IS-GPS-200).
pub const SPEED_OF_LIGHT_MPS: f64 = 299_792_458.0;
