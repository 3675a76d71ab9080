//! # gnss-obs: GNSS and vehicle measurement models for the ECEF error-state INS filter
//!
//! The measurements of the seed paper (Ford et al., NovAtel/BAE) as models any filter on [`ins_kf`] can use:
//! GNSS position and velocity with the antenna lever arm, time-differenced carrier-phase double differences
//! with a cloned position block, wheel pickoff speed, non-holonomic constraints, zero velocity and zero
//! angular rate. Each model has a measurement function `predict(nav)`, analytic Jacobian blocks
//! `jacobian(nav)` and `measurement(nav)`, which gives an [`ins_kf::Measurement`]; through
//! [`MeasurementModel`] it is evaluated in a [`ModelContext`]. `tests/jacobians.rs` checks every model's
//! columns against finite differences through the real closed-loop correction with ins-testkit, the same
//! checker a user runs on their own models.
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
//! - **Self-calibration parameters** (the [`MeasurementModel`] path, evaluated in a [`ModelContext`]): every
//!   value comes from [`ins_kf::AuxParams`] and gets Jacobian columns when its block is in the layout. Time
//!   offset `dt` ([`ins_kf::BlockId::TimeOffset`]): a GNSS time tag is the IMU time of the event plus `dt`,
//!   so the position rows get `-v_a + dt a` and the velocity rows `-a`. Mounting
//!   ([`ins_kf::BlockId::Mounting`]): NHC and wheel speed hold in the vehicle frame `C_b^v = (C_v^b)^T`,
//!   error `C_hat_b^v = (I + [mu x]) C_b^v`. Wheel latency `tau` ([`ins_kf::BlockId::WheelLatency`]): the
//!   speed output at `t` is the vehicle's at `t - tau`, column `-(1 + s) a_x`. Lever arms
//!   ([`ins_kf::BlockId::LeverArm`], [`ins_kf::BlockId::WheelLeverArm`]) from `AuxParams` when their block
//!   is in the layout, the constructor's otherwise. Sensor blocks (biases, z column, scale factors, matrix
//!   elements, user blocks) get columns through their own [`ins_kf::StateBlock::sensor_jacobian`].
//! - **Carrier phase** sign is an explicit input, [`PhaseSign`]: NovAtel's accumulated Doppler range (ADR) is
//!   *minus* the carrier phase ([`PhaseSign::OppositeToRange`]); RINEX phase follows the range
//!   ([`PhaseSign::SameAsRange`]).
//!
//! ## Models
//! - [`GnssPosition`], [`GnssVelocity`] (with the lever-arm rotation term).
//! - [`WheelSpeed`] (odometer along-track speed), [`Nhc`], [`Zupt`], [`Zaru`].
//! - [`tdcp`]: time-differenced carrier-phase double differences, cycle-slip screening and satellite
//!   selection; [`mod@displacement`]: the receiver displacement from the same observations.
//! - Satellites: [`SvId`] (system and number, `G05`), [`GnssSystem`], [`Exclusion`], and the shared
//!   geometry [`geometric_range`], [`elevation_rad`], [`lock_continuous`].
//! - [`GpsEphemeris`], [`EphemerisSet`]: GPS broadcast (LNAV) satellite position, velocity and clock at a
//!   transmit time (IS-GPS-200), ephemeris selection, the transmit time of a pseudorange; the state it
//!   gives is [`SatStateEpoch::TransmitTimeTransmitFrame`].
//!
//! `cargo run -p gnss-obs --example position_update`: a 15-state GNSS position update with a lever arm.
//!
//! ## Features
//! - `serde` (off by default): `Serialize` / `Deserialize` for [`SvId`] (its RINEX name, `"G05"`),
//!   [`GnssSystem`] (`"gps"`, `"galileo"`, ...), [`SatObs`], [`ObsEpoch`], [`PhaseSign`], [`SatState`] and
//!   [`GpsEphemeris`], with ins-core's `serde` for the times.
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

/// nalgebra, as every public signature uses it (re-exported from ins-core).
pub use ins_core::nalgebra;

mod blocks;
pub mod displacement;
mod ephemeris;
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
pub use ephemeris::{
    EphemerisSet, F_REL_S_PER_SQRTM, GM_GPS_M3PS2, GpsEphemeris, GroupDelay, OMEGA_E_DOT_GPS_RADPS, SatState,
    week_crossover_s,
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
