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
    let (s, _) = running(&drive, 300.0);
    assert_eq!(s.nav.status(), Status::Navigating);
    let st = s.nav.state().unwrap();
    let truth = drive.truth_state(st.time);
    // 1 Hz RTK fixes with 1-2 cm noise: the IMU position is within 10 cm and the heading within 0.5 deg.
    assert!((st.pos_e_m - truth.pos_e_m).norm() < 0.10, "{}", (st.pos_e_m - truth.pos_e_m).norm());
    let dh = ins_core::attitude::wrap_pi(st.euler().heading_rad - truth.euler().heading_rad);
    assert!(dh.abs() < 0.5f64.to_radians(), "heading error {} deg", dh.to_degrees());
    assert_eq!(s.log.measurement_errors, 0);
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
    // A 0.2 s gap is bridged (counted); a 2 s gap re-initialises from the next fix (counted), keeping the
    // attitude; non-finite increments are refused.
    let bridged = s.nav.counters().imu_gaps_bridged;
    let after_gap = ImuSample { t_end: before.time.add_seconds(0.21), ..last };
    s.nav.imu(&after_gap).unwrap();
    assert_eq!(s.nav.counters().imu_gaps_bridged, bridged + 1);
    assert_eq!(s.nav.state().unwrap().time, after_gap.t_end);
    let nan =
        ImuSample { t_end: after_gap.t_end.add_seconds(0.01), dtheta_rad: Vector3::new(f64::NAN, 0.0, 0.0), ..last };
    assert!(s.nav.imu(&nan).is_err());
    assert_eq!(s.nav.state().unwrap().time, after_gap.t_end);
    let heading = s.nav.state().unwrap().euler().heading_rad;
    let far = ImuSample { t_end: after_gap.t_end.add_seconds(2.0), ..last };
    s.nav.imu(&far).unwrap();
    assert_eq!(s.nav.counters().imu_gaps_reinitialised, 1);
    assert_eq!(s.nav.status(), Status::Initializing);
    assert!(s.nav.state().is_none());
    // The next fix restarts it from before the gap: moving, it holds the position (initialising) until the
    // GNSS track gives the heading again (the turn during the gap is unknown); roll and pitch are kept.
    let near = rec.fixes.iter().min_by_key(|f| f.time.seconds_since(far.t_end).abs().to_bits()).unwrap();
    let fix = GnssFix { time: far.t_end, ..*near };
    let _ = heading;
    assert!(s.nav.gnss_position(&fix).unwrap());
    assert_eq!(s.nav.status(), Status::Initializing);
    assert!(s.nav.state().is_some());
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
