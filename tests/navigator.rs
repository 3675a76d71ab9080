//! The navigator on a short simulated drive: behaviour on bad input, the exact-epoch loop, and the sweep's
//! checkpoints against the naive re-run.

use gins::eval::sweep::{self, SweepConfig, Variant};
use gins::io::GnssFix;
use gins::nav::{MeasurementKind, NavError, Navigator, Status};
use gins::nav::{Policy, Session};
use ins_core::ImuSample;
use ins_sim::{DriveConfig, SimulatedDrive};
use nalgebra::Vector3;

fn short_drive(seconds: f64) -> SimulatedDrive {
    let mut c = DriveConfig::medium_dynamics();
    c.route.duration_s = seconds;
    SimulatedDrive::simulate(&c, 7).unwrap()
}

/// A navigator that has run `secs` seconds of a drive.
fn running(drive: &SimulatedDrive, secs: f64) -> (Session, gins::nav::Recording) {
    let rec = gins::paper::sim::recording(drive);
    let mut s = Session::new(Navigator::new(gins::paper::sim::nav_config(drive)).unwrap());
    let fixes = rec.fixes.clone();
    s.run_until(&rec, drive.config.start.add_seconds(secs), &Policy::gnss_only(), &fixes, &mut |_, _| {}).unwrap();
    (s, rec)
}

#[test]
fn the_navigator_aligns_and_tracks_a_simulated_drive() {
    let drive = short_drive(300.0);
    let rec = gins::paper::sim::recording(&drive);
    let mut s = Session::new(Navigator::new(gins::paper::sim::nav_config(&drive)).unwrap());
    let fixes = rec.fixes.clone();
    // Every epoch in full navigation: the error against the truth in units of the navigator's own sigma,
    // north / east / down and heading.
    let mut z: Vec<[f64; 4]> = Vec::new();
    s.run_until(&rec, drive.config.start.add_seconds(300.0), &Policy::gnss_only(), &fixes, &mut |nav, _| {
        let Some(sol) = nav.solution().filter(|x| x.status == Status::Navigating) else { return };
        let truth = drive.truth_state(sol.nav.time);
        let g = sol.nav.geodetic();
        let e = ins_core::earth::c_ne(g.lat_rad, g.lon_rad).transpose() * (sol.nav.pos_e_m - truth.pos_e_m);
        let dh = ins_core::attitude::wrap_pi(sol.nav.euler().heading_rad - truth.euler().heading_rad);
        let p = sol.sigma_pos_ned_m;
        z.push([e.x / p.x, e.y / p.y, e.z / p.z, dh / sol.sigma_att_ned_rad.z]);
    })
    .unwrap();
    assert_eq!(s.nav.status(), Status::Navigating);
    assert_eq!(s.log.measurement_errors, 0);
    let n = z.len() as f64;
    let rms: Vec<f64> = (0..4).map(|i| (z.iter().map(|x| x[i] * x[i]).sum::<f64>() / n).sqrt()).collect();
    let within: Vec<f64> = (0..4).map(|i| z.iter().filter(|x| x[i].abs() <= 1.0).count() as f64 / n).collect();
    eprintln!("{} epochs; normalised error RMS N/E/D/heading {rms:.3?}; within 1 sigma {within:.3?}", z.len());
    let blocks: Vec<Vec<f64>> = z
        .chunks(z.len().div_ceil(8))
        .map(|b| (0..4).map(|i| (b.iter().map(|x| x[i] * x[i]).sum::<f64>() / b.len() as f64).sqrt()).collect())
        .collect();
    let se: Vec<f64> = (0..4)
        .map(|i| {
            let m = blocks.iter().map(|b| b[i]).sum::<f64>() / 8.0;
            (blocks.iter().map(|b| (b[i] - m).powi(2)).sum::<f64>() / 7.0 / 8.0).sqrt()
        })
        .collect();
    eprintln!("standard errors over eight blocks {se:.3?}");
    // 1 Hz RTK fixes with 1-2 cm noise and a SiIMU01: the errors are as large as the navigator says. Measured
    // (227 epochs in full navigation): RMS of error / sigma 0.975 / 0.986 / 0.983 north / east / down (an
    // honest filter gives 1), 0.62 for the heading (its sigma over-bounds); standard errors over eight
    // blocks in time 0.045 / 0.048 / 0.069 / 0.082. Bounds +- 3 standard errors: they hold 1 for the
    // position, not for the heading.
    for (i, (want, margin)) in [(0.975, 0.135), (0.986, 0.144), (0.983, 0.21), (0.620, 0.25)].into_iter().enumerate() {
        assert!((rms[i] - want).abs() <= margin, "normalised RMS {i}: {} outside {want} +- {margin}", rms[i]);
    }
}

#[test]
fn duplicate_backwards_and_gapped_imu_samples() {
    let drive = short_drive(120.0);
    let (mut s, rec) = running(&drive, 90.0);
    let before = *s.nav.state().unwrap();
    let last = drive.imu.iter().rfind(|x| x.t_end <= before.time).copied().unwrap();
    // The same sample again, and one ending earlier: errors that name the sample, state untouched.
    for bad in [last, ImuSample { t_end: last.t_end.add_nanos(-5_000_000), ..last }] {
        match s.nav.imu(&bad) {
            Err(NavError::ImuTimeOrder { t_end, .. }) => assert_eq!(t_end, bad.t_end),
            other => panic!("expected a time-order error, got {other:?}"),
        }
        assert_eq!(*s.nav.state().unwrap(), before);
    }
    // A 0.2 s gap is bridged (counted); a 2 s gap is coasted and re-initialises the filter from the next fix
    // (counted), keeping the attitude; non-finite increments are refused.
    let bridged = s.nav.counters().imu_gaps_bridged;
    let after_gap = ImuSample { t_end: before.time.add_seconds(0.21), ..last };
    s.nav.imu(&after_gap).unwrap();
    assert_eq!(s.nav.counters().imu_gaps_bridged, bridged + 1);
    assert_eq!(s.nav.state().unwrap().time, after_gap.t_end);
    let nan =
        ImuSample { t_end: after_gap.t_end.add_seconds(0.01), dtheta_rad: Vector3::new(f64::NAN, 0.0, 0.0), ..last };
    assert!(s.nav.imu(&nan).is_err());
    assert_eq!(s.nav.state().unwrap().time, after_gap.t_end);
    let far = ImuSample { t_end: after_gap.t_end.add_seconds(2.0), ..last };
    s.nav.imu(&far).unwrap();
    assert_eq!(s.nav.counters().imu_gaps_reinitialised, 1);
    assert_eq!(s.nav.status(), Status::Initializing);
    assert!(s.nav.solution().is_none(), "no filter until the next fix");
    // The INS coasted across the gap and integrated the sample after it.
    assert_eq!(s.nav.state().unwrap().time, far.t_end);
    let kept = s.nav.state().unwrap().euler();
    // The next fix restarts the filter from the coasted attitude: the heading was validated before the gap
    // and the coast's bound is zero here (the same rates on both sides), so it is kept with the full set.
    let near = rec.fixes.iter().min_by_key(|f| f.time.seconds_since(far.t_end).abs().to_bits()).unwrap();
    let fix = GnssFix { time: far.t_end, ..*near };
    assert!(s.nav.gnss_position(&fix).unwrap());
    assert_eq!(s.nav.status(), Status::Navigating);
    let restarted = s.nav.state().unwrap().euler();
    // Roll and pitch are the coasted ones, to 1e-7 rad: they are kept as Euler angles against the
    // local level at the fix, and the IMU point the state is resolved at is 0.27 m horizontally from the
    // antenna (the drive's lever arm), which tilts the local level by 0.27 m / R = 4e-8 rad.
    assert!((restarted.roll_rad - kept.roll_rad).abs() < 1e-7, "roll {restarted:?} against {kept:?}");
    assert!((restarted.pitch_rad - kept.pitch_rad).abs() < 1e-7, "pitch {restarted:?} against {kept:?}");
}

#[test]
fn bad_and_late_fixes_are_refused_with_a_reason() {
    let drive = short_drive(120.0);
    let (mut s, rec) = running(&drive, 100.0);
    let now = s.nav.state().unwrap().time;
    let good = *rec.fixes.iter().find(|f| f.time == now).unwrap();
    let before = *s.nav.state().unwrap();
    let cases = [
        GnssFix { sigma_ned_m: Vector3::new(0.0, 0.01, 0.01), ..good },
        GnssFix { sigma_ned_m: Vector3::new(-0.01, 0.01, 0.01), ..good },
        GnssFix { sigma_ned_m: Vector3::new(f64::NAN, 0.01, 0.01), ..good },
        GnssFix { position: ins_core::Geodetic { height_m: f64::INFINITY, ..good.position }, ..good },
    ];
    for f in cases {
        assert!(matches!(s.nav.gnss_position(&f), Err(NavError::BadMeasurement { .. })), "{f:?}");
        assert_eq!(*s.nav.state().unwrap(), before);
    }
    // A fix that is not at the INS time (a late one) is refused and counted, not misapplied.
    let late = GnssFix { time: now.add_seconds(-1.0), ..good };
    assert!(matches!(s.nav.gnss_position(&late), Err(NavError::NotAtEpoch { .. })));
    assert_eq!(s.nav.counters().kind(MeasurementKind::Position).refused, 5);
    assert_eq!(*s.nav.state().unwrap(), before);
    // A fix 50 m off is gated and counted.
    let off = GnssFix {
        position: ins_core::Geodetic { lat_rad: good.position.lat_rad + 50.0 / 6.4e6, ..good.position },
        ..good
    };
    let rejected = s.nav.counters().kind(MeasurementKind::Position).rejected;
    assert!(!s.nav.gnss_position(&off).unwrap());
    assert_eq!(s.nav.counters().kind(MeasurementKind::Position).rejected, rejected + 1);
}

#[test]
fn checkpointed_sweep_equals_the_naive_rerun() {
    let drive = short_drive(180.0);
    let rec = gins::paper::sim::recording(&drive);
    let cfg = SweepConfig { step_s: 7.0, ..SweepConfig::default() };
    let nav = Navigator::new(gins::paper::sim::nav_config(&drive)).unwrap();
    let t0 = drive.config.start;
    let fast = sweep::sweep(&rec, nav.clone(), t0, &[Variant::Sv0, Variant::Sv2], &cfg).unwrap();
    for (i, v) in [Variant::Sv0, Variant::Sv2].into_iter().enumerate() {
        let slow = sweep::sweep_naive(&rec, nav.clone(), t0, v, &cfg, &Policy::gnss_only()).unwrap();
        assert!(!slow.outages.is_empty());
        assert_eq!(slow.outages, fast[i].outages, "{v:?}");
        assert_eq!(slow.skipped, fast[i].skipped);
    }
}

#[test]
fn outages_do_not_depend_on_how_the_sweep_is_batched() {
    // The sweep holds checkpoints for a few hundred outages at a time. 380 outages (1 s step from T0 + 30 s
    // on a 420 s drive) span two batches; a second sweep starting 200 outages later has its batch boundaries
    // elsewhere. Its outages must be the first sweep's from there on, bit for bit.
    let drive = short_drive(420.0);
    let rec = gins::paper::sim::recording(&drive);
    let nav = Navigator::new(gins::paper::sim::nav_config(&drive)).unwrap();
    let t0 = drive.config.start;
    let cfg = SweepConfig { warmup_s: 30.0, ..SweepConfig::default() };
    let variants = [Variant::Sv0, Variant::Sv2Wp];
    let all = sweep::sweep(&rec, nav.clone(), t0, &variants, &cfg).unwrap();
    let later_start = t0.add_seconds(30.0 + 200.0);
    let later =
        sweep::sweep(&rec, nav, t0, &variants, &SweepConfig { first_outage: Some(later_start), ..cfg }).unwrap();
    for (a, b) in all.iter().zip(&later) {
        let tail: Vec<_> = a.outages.iter().filter(|o| o.start_sow_s >= later_start.sow_s() - 1e-6).copied().collect();
        assert!(
            a.outages.len() > 300 && tail.len() > 150,
            "{:?}: {} / {} outages",
            a.variant,
            a.outages.len(),
            tail.len()
        );
        assert_eq!(tail, b.outages, "{:?}", a.variant);
    }
}
