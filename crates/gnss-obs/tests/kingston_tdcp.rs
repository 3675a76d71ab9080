//! Real data: 1-s time-differenced double differences from the NovAtel OEM4 L1 ADR of the Kingston 2008
//! drive, against those predicted from the SPAN's own INSPVA trajectory (1 Hz).
//!
//! Data conventions (from `navinst-kingston2008/SOURCE.md` and checked here): ADR is minus the carrier
//! phase ([`PhaseSign::OppositeToRange`]); INSPVA heights are ellipsoidal; the satellite positions are at
//! transmit time already rotated into the receive-time ECEF frame ([`SatStateEpoch::TransmitTimeReceiveFrame`]:
//! pseudorange residuals against INSPVA spread 1.6 m across satellites with that reading, 13 m if Earth
//! rotation is applied again); `sat_clk_corr_m` is `c dt_s` (`P + sat_clk_corr_m = rho + c dt_r`). The
//! `dt_sv` column is printed with 1 us resolution (300 m) and is not usable. `sat_clk_corr_m` is NaN in 63 %
//! of the rows (after SOW 152295 most epochs); where it is known its 1-s change is 0 at the median and 3 mm at
//! p95, so for a satellite without it at either epoch the clock change is taken as zero (both set to 0).
//!
//! What limits the agreement (measured numbers at the end of the test): the reference, not the phase.
//! The real-time SPAN positions step at GNSS updates (integrating the INSPVA velocities instead cuts the
//! stationary p95 from 40 mm to 13.5 mm and halves the residual exclusions); INSPVA is the IMU (not the antenna) position and the lever arm is unknown, so
//! a turn moves the antenna differently from the IMU (|l| * turn angle, several cm for a 1 m lever arm at
//! 10 deg/s); INSPVA is a real-time solution interpolated to whole seconds; L1 phase noise and multipath
//! (about 3-5 mm per DD); the receiver-clock offset of the receive time; ionosphere and troposphere change
//! over 1 s (sub-mm).
//!
//! Run with `GINS_DATA=<the recordings directory> cargo test -p gnss-obs --test kingston_tdcp -- --nocapture`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use gnss_obs::tdcp::{ExclusionReason, ObsEpoch, SatObs, TdcpConfig, double_differences};
use gnss_obs::{Error, PhaseSign, SatStateEpoch, SvId};
use ins_core::{Euler, Geodetic, GpsTime, NavState};
use nalgebra::Vector3;

const C: f64 = gnss_obs::SPEED_OF_LIGHT_MPS;
const LAMBDA_L1_M: f64 = C / 1575.42e6;
const WEEK: u32 = 1485;

fn data_dir() -> Option<PathBuf> {
    let d = std::env::var("GINS_DATA").ok()?;
    let p = PathBuf::from(d);
    let p = if p.is_absolute() { p } else { PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..").join(p) };
    Some(p.join("navinst-kingston2008/csv"))
}

/// A small CSV reader: header names to column indices, rows of f64 (`nan` parses as NaN).
fn read_csv(path: &Path) -> (BTreeMap<String, usize>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().expect("header").split(',').enumerate().map(|(i, h)| (h.trim().to_string(), i)).collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(n, l)| {
            l.split(',')
                .map(|f| f.trim().parse::<f64>().unwrap_or_else(|e| panic!("{}:{}: {f:?}: {e}", path.display(), n + 2)))
                .collect()
        })
        .collect();
    (header, rows)
}

fn time(sow: f64) -> GpsTime {
    GpsTime::from_week_sow(WEEK, sow).unwrap()
}

fn load_inspva(dir: &Path) -> BTreeMap<i64, NavState> {
    let (h, rows) = read_csv(&dir.join("inspva_ref_1hz.csv"));
    let c = |r: &Vec<f64>, k: &str| r[h[k]];
    rows.iter()
        .map(|r| {
            let sow = c(r, "gps_sow_s");
            let g = Geodetic::from_degrees(c(r, "lat_deg"), c(r, "lon_deg"), c(r, "height_m"));
            let v_ned = Vector3::new(c(r, "vn_mps"), c(r, "ve_mps"), -c(r, "vu_mps"));
            let e = Euler::from_degrees(c(r, "roll_deg"), c(r, "pitch_deg"), c(r, "azimuth_deg"));
            (sow.round() as i64, NavState::from_geodetic(time(sow), &g, &v_ned, &e))
        })
        .collect()
}

fn load_obs(dir: &Path) -> BTreeMap<i64, ObsEpoch> {
    let (h, rows) = read_csv(&dir.join("gps_raw_obs_1hz.csv"));
    let c = |r: &Vec<f64>, k: &str| r[h[k]];
    let mut out: BTreeMap<i64, ObsEpoch> = BTreeMap::new();
    for r in &rows {
        let sow = c(r, "gps_sow_s");
        let o = SatObs {
            sv: SvId::gps(c(r, "sv_no") as u8).expect("Kingston sv_no is a GPS PRN"),
            phase_cycles: c(r, "phase_L1"),
            phase_sigma_cycles: c(r, "phase_L1_std"),
            wavelength_m: LAMBDA_L1_M,
            cn0_dbhz: c(r, "c_2_n_L1"),
            lock_time_s: c(r, "lockTime_L1"),
            sat_pos_e_m: Vector3::new(c(r, "sat_x"), c(r, "sat_y"), c(r, "sat_z")),
            sat_vel_e_mps: Vector3::new(c(r, "sat_vx"), c(r, "sat_vy"), c(r, "sat_vz")),
            sat_clock_s: c(r, "sat_clk_corr_m") / C,
        };
        // the satellite clock may be NaN here; `pair` below deals with it
        let finite = [o.phase_cycles, o.phase_sigma_cycles, o.cn0_dbhz, o.lock_time_s]
            .iter()
            .chain(o.sat_pos_e_m.iter())
            .all(|x| x.is_finite());
        if finite && o.phase_cycles != 0.0 {
            out.entry(sow.round() as i64)
                .or_insert_with(|| ObsEpoch { time: time(sow), sats: Vec::new() })
                .sats
                .push(o);
        }
    }
    out
}

/// Copies of two epochs in which a satellite whose clock is unknown at either epoch gets clock 0 at both.
fn pair(e1: &ObsEpoch, e2: &ObsEpoch) -> (ObsEpoch, ObsEpoch) {
    let known = |e: &ObsEpoch, sv: SvId| e.sats.iter().any(|o| o.sv == sv && o.sat_clock_s.is_finite());
    let fix = |e: &ObsEpoch, other: &ObsEpoch| ObsEpoch {
        time: e.time,
        sats: e
            .sats
            .iter()
            .map(|o| {
                let both = o.sat_clock_s.is_finite() && known(other, o.sv);
                SatObs { sat_clock_s: if both { o.sat_clock_s } else { 0.0 }, ..*o }
            })
            .collect(),
    };
    (fix(e1, e2), fix(e2, e1))
}

struct Stats {
    residuals: Vec<f64>,
    epochs: usize,
    failed: usize,
    lock_resets: usize,
    residual_exclusions: usize,
}

/// How the position at t2 is taken from INSPVA.
#[derive(Clone, Copy, PartialEq)]
enum Delta {
    /// The INSPVA position at t2.
    Positions,
    /// The INSPVA position at t1 plus the trapezoid of the INSPVA velocities: free of the position steps
    /// the real-time SPAN solution makes at GNSS updates.
    Velocities,
}

fn run(
    obs: &BTreeMap<i64, ObsEpoch>,
    ins: &BTreeMap<i64, NavState>,
    cfg: &TdcpConfig,
    delta: Delta,
    keep: impl Fn(&NavState) -> bool,
) -> Stats {
    let mut s = Stats { residuals: Vec::new(), epochs: 0, failed: 0, lock_resets: 0, residual_exclusions: 0 };
    for (t, e2) in obs {
        let (Some(e1), Some(n1), Some(n2)) = (obs.get(&(t - 1)), ins.get(&(t - 1)), ins.get(t)) else { continue };
        if !keep(n2) {
            continue;
        }
        let (e1, e2) = pair(e1, e2);
        let n2v = NavState { pos_e_m: n1.pos_e_m + (n1.vel_e_mps + n2.vel_e_mps) * (0.5 * (n2.time - n1.time)), ..*n2 };
        let n2 = if delta == Delta::Velocities { &n2v } else { n2 };
        match double_differences(&e1, &e2, n1, n2, &Vector3::zeros(), cfg) {
            Ok(dd) => {
                s.epochs += 1;
                s.residuals.extend(dd.measurement.innovation.iter());
                for x in &dd.excluded {
                    match x.reason {
                        ExclusionReason::LockReset { .. } => s.lock_resets += 1,
                        ExclusionReason::Residual { .. } => s.residual_exclusions += 1,
                        _ => {}
                    }
                }
            }
            Err(Error::TooFewSatellites { .. }) => s.failed += 1,
            Err(e) => panic!("epoch {t}: {e}"),
        }
    }
    s
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

fn pct(v: &[f64], p: f64) -> f64 {
    let mut a: Vec<f64> = v.iter().map(|x| x.abs()).collect();
    a.sort_by(f64::total_cmp);
    a[((a.len() - 1) as f64 * p) as usize]
}

fn report(name: &str, s: &Stats) {
    println!(
        "{name}: {} intervals ({} with < 2 usable satellites), {} DDs: RMS {:.4} m, |.| p50 {:.4} m, p95 {:.4} m, max {:.3} m; lock resets {}, residual exclusions {}",
        s.epochs,
        s.failed,
        s.residuals.len(),
        rms(&s.residuals),
        pct(&s.residuals, 0.5),
        pct(&s.residuals, 0.95),
        pct(&s.residuals, 1.0),
        s.lock_resets,
        s.residual_exclusions
    );
}

#[test]
fn kingston_one_second_double_differences_agree_with_inspva() {
    let Some(dir) = data_dir() else {
        println!("skipped: GINS_DATA not set");
        return;
    };
    let ins = load_inspva(&dir);
    let obs = load_obs(&dir);
    let base = TdcpConfig::new(PhaseSign::OppositeToRange, SatStateEpoch::TransmitTimeReceiveFrame);
    // Raw agreement: the residual test switched off, so nothing is hidden.
    let raw = TdcpConfig { slip_threshold_m: 1e9, ..base.clone() };
    let all = run(&obs, &ins, &raw, Delta::Positions, |_| true);
    report("all, no residual screening", &all);
    let moving = |n: &NavState| n.vel_e_mps.norm() > 1.0;
    let mov = run(&obs, &ins, &raw, Delta::Positions, moving);
    report("moving > 1 m/s", &mov);
    let stat = run(&obs, &ins, &raw, Delta::Positions, |n| n.vel_e_mps.norm() < 0.05);
    report("stationary", &stat);
    let screened = run(&obs, &ins, &base, Delta::Positions, |_| true);
    report("default screening (0.08 m)", &screened);
    // Applying the Earth rotation a second time changes 1-s DDs by only a few mm (it shifts both epochs'
    // geometry alike); the 10-s simulated test is where it shows. Reported, not asserted.
    let sagnac = run(
        &obs,
        &ins,
        &TdcpConfig { sat_state_epoch: SatStateEpoch::TransmitTimeTransmitFrame, ..raw.clone() },
        Delta::Positions,
        |_| true,
    );
    report("Earth rotation applied twice", &sagnac);
    let vall = run(&obs, &ins, &raw, Delta::Velocities, |_| true);
    report("INSPVA velocity-integrated, no screening", &vall);
    let vstat = run(&obs, &ins, &raw, Delta::Velocities, |n| n.vel_e_mps.norm() < 0.05);
    report("INSPVA velocity-integrated, stationary", &vstat);
    let vscr = run(&obs, &ins, &base, Delta::Velocities, |_| true);
    report("INSPVA velocity-integrated, default screening", &vscr);

    // Measured (release build, 2026-12-13): 3508 one-second intervals, 20052 DDs.
    //   no screening:   p50 15.6 mm, p95 0.130 m, RMS 0.088 m (a few slips the lock time misses, up to 3.1 m)
    //   stationary:     p50  3.4 mm, p95 0.040 m
    //   moving > 1 m/s: p50 29 mm,   p95 0.144 m
    //   screened 8 cm:  p50 12.0 mm, p95 0.071 m, RMS 0.032 m, max 0.155 m (1910 satellite-intervals excluded)
    // The median residual grows with the vehicle's acceleration (2 cm below 0.25 m/s^2, 5 cm at 1.5-2 m/s^2):
    // the trajectory, not the phase, limits it (1 Hz INSPVA interpolated to whole seconds, unknown lever arm).
    // With the position change integrated from the INSPVA velocities instead: stationary p95 13.5 mm (max
    // 0.13 m instead of 2.0 m), all p50 12.3 mm / p95 0.088 m, screened p95 0.065 m with 970 exclusions
    // instead of 1910: the SPAN positions step at GNSS updates; the phases do not.
    // The bounds below keep about 50 % margin on those numbers.
    assert!(all.epochs > 3400, "{} intervals", all.epochs);
    assert!(all.lock_resets > 0);
    assert!(pct(&stat.residuals, 0.5) < 0.006, "stationary p50 {}", pct(&stat.residuals, 0.5));
    assert!(pct(&stat.residuals, 0.95) < 0.06, "stationary p95 {}", pct(&stat.residuals, 0.95));
    assert!(pct(&all.residuals, 0.5) < 0.025, "p50 {}", pct(&all.residuals, 0.5));
    assert!(pct(&screened.residuals, 0.5) < 0.02, "screened p50 {}", pct(&screened.residuals, 0.5));
    assert!(pct(&screened.residuals, 0.95) < 0.10, "screened p95 {}", pct(&screened.residuals, 0.95));
    assert!(rms(&screened.residuals) < 0.045, "screened RMS {}", rms(&screened.residuals));
    assert!(pct(&vstat.residuals, 0.95) < 0.02, "velocity-integrated stationary p95 {}", pct(&vstat.residuals, 0.95));
    assert!(pct(&vall.residuals, 0.95) < pct(&all.residuals, 0.95));
    assert!(vscr.residual_exclusions < screened.residual_exclusions);
}
