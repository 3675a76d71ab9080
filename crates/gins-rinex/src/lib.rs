//! # gins-rinex: RINEX observations and GPS navigation into the carrier-phase models
//!
//! Strict readers of the standard GNSS exchange formats, so the carrier-phase models of [`gnss_obs`]
//! (time-differenced double differences, [`gnss_obs::tdcp`]; the displacement solve,
//! [`gnss_obs::displacement()`]) run from any receiver's files:
//! - observations: RINEX 3.0x and 2.11, Compact RINEX (Hatanaka) CRX 3.0 and 1.0, plain or gzip
//!   ([`read_obs`], [`ObsFile`]);
//! - GPS navigation: RINEX 3.x (`G` and mixed files) and 2.x ([`read_nav`], [`NavFile`]) into
//!   [`gnss_obs::GpsEphemeris`];
//! - one signal of the observations as [`gnss_obs::ObsEpoch`]s with satellite positions, velocities and
//!   clocks at the transmit time and lock times from cycle-slip detection, slips counted per satellite
//!   ([`to_obs_epochs`], [`Conversion`]);
//! - u-blox UBX NAV-PVT and RXM-RAWX from a byte stream, RAWX into the same epochs ([`ubx`]).
//!
//! ## Conventions (identical in every gins crate)
//! - **Units**: SI inside; a bare `f64` in a public signature carries its unit in its name. RINEX values
//!   are kept in the file's units where the type says so ([`ObsValue::value`]: m, cycles, Hz, dB-Hz).
//! - **Frames**: ECEF WGS84. Satellite states from [`to_obs_epochs`] are at the signal transmit time in the
//!   ECEF frame of that time ([`gnss_obs::SatStateEpoch::TransmitTimeTransmitFrame`]); the models apply the
//!   Earth rotation over the light time.
//! - **Time**: exact [`ins_core::GpsTime`] (integer nanoseconds; RINEX seconds are read digit by digit).
//!   Files must be in GPS time (RINEX 3 `TIME OF FIRST OBS` system `GPS` or blank). Epoch times are the
//!   receiver's time tags (GPS time plus the receiver clock offset): the transmit time computed from them
//!   and the pseudorange is the true GPS transmit time, the clock offset cancelling.
//! - **Carrier phase**: RINEX phase follows the range ([`gnss_obs::PhaseSign::SameAsRange`]);
//!   [`tdcp_config`] gives the models' settings for these epochs.
//! - **Errors**: every error from a file names it, the line (as stored: for Compact RINEX the compressed
//!   line) and the field, with the text found ([`Error`]). Nothing is skipped silently: skipped events,
//!   other systems' navigation records and observations without an ephemeris are listed or counted.
//!
//! ## Why a reader of our own
//! The `rinex` crate (georust / nav-solutions, 0.24) reads the day file of the tests (one day at 30 s,
//! Compact RINEX 3 + gzip, 2880 epochs) in 1.2 s where this reader takes 0.13-0.3 s on the same loaded
//! machine, but it brings 97 crates for observations alone and about 240 with navigation (`anise`, a
//! second `nalgebra`), and it is lenient: a non-numeric observation field is dropped without an error,
//! and no error carries a line number. That is the silent failure the project rules out, so the
//! readers here are strict fixed-column parsers, and the Hatanaka decompressor (no maintained crate does
//! only that) is written from the format description (module `hatanaka`). `flate2` does gzip.
//!
//! ## Example
//! A RINEX 3 observation snippet and a one-record GPS navigation file, into carrier-phase epochs:
//! ```
//! use gins_rinex::{parse_nav, parse_obs, to_obs_epochs, SignalChoice, SlipOptions};
//! use gnss_obs::{tdcp::geometric_range, SatStateEpoch};
//!
//! let obs = &r"
//!      3.05           OBSERVATION DATA    G (GPS)             RINEX VERSION / TYPE
//!   1202434.1303   252632.2212  6237772.4351                  APPROX POSITION XYZ
//! G    4 C1C L1C D1C S1C                                      SYS / # / OBS TYPES
//!     30.000                                                  INTERVAL
//!                                                             END OF HEADER
//! > 2024 05 03 02 00  0.0000000  0  1
//! G15  21068631.766   110716535.460 9     -1342.074          50.000
//! > 2024 05 03 02 00 30.0000000  0  1
//! G15  21076355.562   110757123.450 9     -1363.773          49.900
//! "[1..];
//! let nav = &r"
//!      3.05           N: GNSS NAV DATA    G: GPS              RINEX VERSION / TYPE
//!                                                             END OF HEADER
//! G15 2024 05 03 02 00 00 1.548686996102E-04 4.092726157978E-12 0.000000000000E+00
//!      8.700000000000E+01-7.940625000000E+01 5.559874448230E-09 6.274489069655E-01
//!     -3.954395651817E-06 1.554453372955E-02 5.695968866348E-06 5.153642282486E+03
//!      4.392000000000E+05-1.844018697739E-07-1.820014657636E+00-2.980232238770E-08
//!      9.348261370666E-01 2.626250000000E+02 1.306212045729E+00-8.908585364053E-09
//!     -3.107272287506E-10 1.000000000000E+00 2.312000000000E+03 0.000000000000E+00
//!      2.000000000000E+00 0.000000000000E+00-1.024454832077E-08 8.700000000000E+01
//!      4.320180000000E+05 4.000000000000E+00
//! "[1..];
//! let obs = parse_obs(obs, "snippet.rnx")?;
//! let nav = parse_nav(nav, "snippet.nav")?.ephemeris_set()?;
//! let conv = to_obs_epochs(&obs, &nav, &SignalChoice::gps_l1ca(), &SlipOptions::default())?;
//! assert_eq!(conv.epochs.len(), 2);
//! let (e1, e2) = (&conv.epochs[0], &conv.epochs[1]);
//! assert_eq!(e2.epoch.sats[0].lock_time_s, 30.0); // tracked without a slip since the first epoch
//! // the broadcast orbit closes the pseudoranges at the station to metres (satellite clock applied; the
//! // receiver clock, troposphere and ionosphere are in the residual, all the same over 30 s)
//! let station = obs.header.approx_position_e_m.unwrap();
//! let resid = |e: &gins_rinex::SignalEpoch| {
//!     let s = &e.epoch.sats[0];
//!     let g = geometric_range(&s.sat_pos_e_m, &s.sat_vel_e_mps, &station, SatStateEpoch::TransmitTimeTransmitFrame);
//!     e.pseudorange_m[0] - (g.range_m - gnss_obs::SPEED_OF_LIGHT_MPS * s.sat_clock_s)
//! };
//! assert!((resid(e2) - resid(e1)).abs() < 1.0);
//! # Ok::<(), gins_rinex::Error>(())
//! ```
#![deny(missing_docs)]

mod epochs;
mod error;
pub mod hatanaka;
mod nav;
mod obs;
mod text;
mod troposphere;
pub mod ubx;

pub use epochs::{
    Combination, Conversion, Rejected, SecondFrequency, SignalChoice, SignalEpoch, SlipCount, SlipKind, SlipOptions,
    tdcp_config, to_obs_epochs,
};
pub use error::Error;
pub use hatanaka::CrxVersion;
pub use nav::{NavFile, parse_nav, read_nav};
pub use obs::{EpochFlag, ObsFile, ObsHeader, ObsRecord, ObsValue, SatRecord, parse_obs, read_obs};
pub use troposphere::{remove_troposphere, standard_troposphere_m};
