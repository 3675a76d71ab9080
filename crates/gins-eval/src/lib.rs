//! # gins-eval: run configurations, loading, comparison, the outage sweep and reports
//!
//! What turns the navigator into an evaluation tool: a TOML run configuration (schema and checks), loading a
//! recording through gins-io's readers, running it through gins-nav, comparing the solution with a reference,
//! the outage sweep, statistics, reports and plots.
//!
//! ## The batch path: configuration, load, run, rows
//! A run configuration names the input files and their formats, the IMU's noise model (here the
//! SiIMU01 preset), the state set and the alignment; [`load::load`] reads the files through gins-io's
//! strict readers into a [`gins_nav::Recording`] and the navigator's settings; [`report::run_full`] runs
//! the navigator over it and gives one solution row per GNSS epoch; [`report::RunOutput::check`] says
//! whether the result can be trusted. Here the inputs are written first: 90 s of a car accelerating from
//! 2 m/s on a gentle curve, error-free 100 Hz increments and exact fixes (given a 2 cm sigma) at whole
//! seconds, in the KF-GINS text formats.
//! ```
//! use gins_eval::config::RunConfig;
//! use gins_eval::load::{self, LoadOptions};
//! use gins_eval::report;
//! use gins_nav::Navigator;
//! use ins_core::truth::{exact_increments, Trajectory, TurnTrajectory};
//! use ins_core::{earth, Geodetic, GpsTime};
//! use std::fmt::Write as _;
//!
//! let truth = TurnTrajectory {
//!     origin: Geodetic::from_degrees(44.23, -76.49, 90.0),
//!     speed0_mps: 2.0,
//!     accel_mps2: 0.2,
//!     heading0_rad: 0.3,
//!     turn_rate_radps: 0.01,
//! };
//! let sow0 = 100_000.0; // GPS week 2200
//! let (mut imu, mut gnss) = (String::new(), String::new());
//! for k in 0..9000 {
//!     // KF-GINS IMU: `t dtheta_xyz dv_xyz`, increments over the 10 ms ending at t, body FRD.
//!     let (dth, dv) = exact_increments(&truth, k as f64 * 0.01, 0.01, 2);
//!     let t = sow0 + (k + 1) as f64 * 0.01;
//!     writeln!(imu, "{t:.3} {:.15e} {:.15e} {:.15e} {:.15e} {:.15e} {:.15e}", dth.x, dth.y, dth.z, dv.x, dv.y, dv.z)?;
//! }
//! for s in 1..=90 {
//!     // KF-GINS GNSS: `t lat lon h std_n std_e std_d` (deg, ellipsoidal height, m).
//!     let g = earth::ecef_to_geodetic(&truth.at(s as f64).pos_e_m);
//!     let (lat, lon) = (g.lat_rad.to_degrees(), g.lon_rad.to_degrees());
//!     writeln!(gnss, "{:.3} {lat:.10} {lon:.10} {:.4} 0.02 0.02 0.02", sow0 + s as f64, g.height_m)?;
//! }
//! let dir = std::env::temp_dir().join(format!("gins-eval-batch-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir)?;
//! std::fs::write(dir.join("imu.txt"), imu)?;
//! std::fs::write(dir.join("gnss.txt"), gnss)?;
//!
//! let toml = r#"
//! [inputs]
//! gps_week = 2200
//! imu = { path = "imu.txt", format = "kf-gins" }
//! gnss = { path = "gnss.txt", format = "kf-gins", heights = "ellipsoid" }
//! [imu]
//! sensor_to_body = { roll_deg = 0.0, pitch_deg = 0.0, yaw_deg = 0.0 }
//! preset = "siimu01"
//! [gnss]
//! antenna_lever_arm_m = [0.0, 0.0, 0.0]
//! [filter]
//! states = 15
//! [measurements]
//! position = true
//! [alignment]
//! mode = "nine-first"
//! [output]
//! solution = "solution.csv"
//! "#;
//! // Paths are relative to the configuration's directory; no `${GINS_DATA}` here.
//! let cfg = RunConfig::from_toml_str(toml, &dir.join("run.toml"), None)?;
//! let run = load::load(&cfg, LoadOptions::for_config(&cfg))?;
//! assert_eq!((run.recording.imu.len(), run.recording.fixes.len()), (9000, 90));
//! let out = report::run_full(&run.recording, Navigator::new(run.nav.clone())?, &run.policy)?;
//! out.check()?; // navigated, left alignment, used most fixes
//! let last = out.rows.last().ok_or("no rows")?;
//! assert_eq!(last.status, gins_io::FilterStatus::Full);
//! assert!(out.rows.iter().all(|r| r.position.lat_rad.is_finite() && r.sigma_pos_ned_m.iter().all(|s| s.is_finite())));
//! // The IMU position at the last epoch against the truth. The increments are error-free and the fixes exact
//! // to their printed digits (1e-10 deg, 11 um), so the filter lands on the truth (measured 25 um), far
//! // inside its own 1-sigma for 2 cm fixes (measured 1.7 cm): 1 mm.
//! let t_s = last.time.seconds_since(GpsTime::from_week_sow(2200, sow0)?);
//! let err = last.position.to_ecef() - truth.at(t_s).pos_e_m;
//! assert!(err.norm() < 1e-3, "{} m", err.norm());
//! assert!(last.sigma_pos_ned_m.iter().all(|s| (0.01..0.02).contains(s)), "{:?}", last.sigma_pos_ned_m);
//! // The heading came from the track between fixes (the truth's, 0.3 rad + 0.01 rad/s): measured 0.28 deg off;
//! // a 0.2 m/s^2 acceleration observes it weakly in 90 s (the filter still gives it 5 deg of sigma).
//! let dh = ins_core::attitude::wrap_pi(last.euler.heading_rad - (0.3 + 0.01 * t_s));
//! assert!(dh.abs() < 0.5f64.to_radians(), "heading error {} deg", dh.to_degrees());
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod calibration;
pub mod config;
pub mod faults;
pub mod load;
pub mod metrics;
pub mod noise;
pub mod plot;
pub mod report;
pub mod stats;
pub mod suite;
pub mod sweep;
