//! A full run over a recording and its comparison with a reference: the solution rows, time to steady state,
//! position differences and attitude differences with the mounting offset removed (the paper's Table 10).

use ins_core::attitude::wrap_pi;
use ins_core::{GpsTime, earth};
use nalgebra::Vector3;

use crate::metrics::{self, AttitudeComparison, HeadingEpoch};
use crate::stats::rms;
use gins_io::{FilterStatus, SolutionRow};
use gins_nav::{NavCounters, NavError, Navigator, Solution, Status};
use gins_nav::{Policy, Recording, ReferencePointKind, Session, nearest};

/// What a full run gives.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// One row per GNSS epoch once the navigator is initialised.
    pub rows: Vec<SolutionRow>,
    /// The self-calibration estimates of each row (same length as `rows`).
    pub calibration: Vec<gins_nav::CalibrationEstimates>,
    /// INS heading against GNSS track at each epoch.
    pub headings: Vec<HeadingEpoch>,
    /// What the navigator did.
    pub counters: NavCounters,
    /// First motion (GNSS speed above the track threshold).
    pub first_motion: Option<GpsTime>,
    /// When the full state set came in.
    pub full_from: Option<GpsTime>,
    /// Measurement errors met (count) and the first messages.
    pub measurement_errors: (u64, Vec<String>),
}

impl RunOutput {
    /// The epoch from which the paper compares attitude ("both systems had reached steady state"): first
    /// motion plus the time to steady state, else the epoch the full state set came in.
    pub fn steady_from(&self, tolerance_rad: f64, min_speed_mps: f64) -> Option<GpsTime> {
        match (self.first_motion, self.ttss_s(tolerance_rad, min_speed_mps)) {
            (Some(m), Some(t)) => Some(m.add_seconds(t)),
            _ => self.full_from,
        }
    }

    /// The paper's time to steady state (2 deg, 10 consecutive epochs), s from first motion.
    pub fn ttss_s(&self, tolerance_rad: f64, min_speed_mps: f64) -> Option<f64> {
        metrics::time_to_steady_state(&self.headings, self.first_motion?, tolerance_rad, 10, min_speed_mps)
    }

    /// Time to steady state against the IMU point's track (the lever arm times the yaw rate removed from the
    /// antenna's), s from first motion; same tolerance and run length as the paper's.
    pub fn ttss_imu_track_s(&self, tolerance_rad: f64, min_speed_mps: f64) -> Option<f64> {
        metrics::time_to_steady_state_imu_track(&self.headings, self.first_motion?, tolerance_rad, 10, min_speed_mps)
    }

    /// Time to steady state against the reference's heading where the reference has attitude (Kingston's
    /// INSPVA): the paper's test (2 deg, 10 consecutive epochs above `min_speed_mps`, s from first motion)
    /// with the reference heading in place of the GNSS track. The track is not the heading in slow tight
    /// turns: a 1 Hz receiver velocity lags a 20 deg/s turn by several degrees, and the antenna swings
    /// sideways; the reference has neither error. `None` without reference attitude or if never reached.
    pub fn ttss_reference_s(&self, rec: &Recording, tolerance_rad: f64, min_speed_mps: f64) -> Option<f64> {
        let epochs: Vec<HeadingEpoch> = self
            .headings
            .iter()
            .filter_map(|e| {
                let h = rec.reference_at(e.time)?.euler.heading_rad;
                h.is_finite().then_some(HeadingEpoch { track_rad: h, imu_track_rad: h, ..*e })
            })
            .collect();
        metrics::time_to_steady_state(&epochs, self.first_motion?, tolerance_rad, 10, min_speed_mps)
    }

    /// Whether the run can be trusted: it produced solutions, left initialisation (a heading was found),
    /// and used most of the position fixes offered. An error says why not.
    pub fn check(&self) -> Result<(), RunFailure> {
        if self.rows.is_empty() {
            return Err(RunFailure::NoSolution);
        }
        let initialised = self.rows.iter().filter(|r| r.status != FilterStatus::Aligning).count();
        if initialised == 0 {
            return Err(RunFailure::NeverAligned { epochs: self.rows.len() });
        }
        let p = self.counters.kind(gins_nav::MeasurementKind::Position);
        if p.offered >= 10 && (p.used() as f64) < 0.5 * p.offered as f64 {
            return Err(RunFailure::MostFixesRejected { used: p.used(), offered: p.offered });
        }
        Ok(())
    }
}

/// Why a run's result is not trustworthy.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum RunFailure {
    /// No epoch produced a solution.
    #[error(
        "the run navigated nothing: no epoch produced a solution (do the IMU and GNSS time spans overlap? is the \
         GPS week right?)"
    )]
    NoSolution,
    /// The navigator never found a heading.
    #[error(
        "the navigator never left initialisation in {epochs} epochs: no heading (the vehicle never moved faster \
         than the heading speed threshold, and no heading was given)"
    )]
    NeverAligned {
        /// Epochs with a solution.
        epochs: usize,
    },
    /// The filter refused most of the fixes.
    #[error("the filter used only {used} of {offered} position fixes: the noise model or the inputs are wrong")]
    MostFixesRejected {
        /// Fixes used.
        used: u64,
        /// Fixes offered.
        offered: u64,
    },
}

/// A solution row from the navigator's solution (roll/pitch/heading sigmas from the NED attitude covariance
/// rotated into the heading frame).
pub fn to_row(t: GpsTime, s: &Solution, full_set_biases: bool) -> SolutionRow {
    // One ECEF -> geodetic conversion and one NED rotation for the position, the NED velocity and the
    // attitude (`NavState::geodetic`, `vel_ned_mps` and `euler` would each convert again): the same numbers.
    let position = s.nav.geodetic();
    let q_en = earth::q_ne(position.lat_rad, position.lon_rad).inverse();
    let e = ins_core::Euler::from_quaternion(&(q_en * s.nav.att_be));
    let (sh, ch) = e.heading_rad.sin_cos();
    // Tilt about the body's forward axis is roll, about its right axis pitch (to first order).
    let sn = s.sigma_att_ned_rad;
    let roll_sig = ((ch * sn.x).powi(2) + (sh * sn.y).powi(2)).sqrt();
    let pitch_sig = ((sh * sn.x).powi(2) + (ch * sn.y).powi(2)).sqrt();
    let nan3 = Vector3::repeat(f64::NAN);
    SolutionRow {
        time: t,
        position,
        vel_ned_mps: q_en * s.nav.vel_e_mps,
        euler: e,
        sigma_pos_ned_m: s.sigma_pos_ned_m,
        sigma_vel_ned_mps: s.sigma_vel_ned_mps,
        sigma_euler_rad: Vector3::new(roll_sig, pitch_sig, sn.z),
        status: match s.status {
            Status::Initializing => FilterStatus::Aligning,
            Status::Aligning => FilterStatus::NineState,
            Status::Navigating => FilterStatus::Full,
        },
        gyro_bias_radps: if full_set_biases { s.gyro_bias_radps } else { nan3 },
        accel_bias_mps2: if full_set_biases { s.accel_bias_mps2 } else { nan3 },
    }
}

/// The GNSS velocity (NED) at `t` from the recording's fixes or separate velocities.
fn gnss_velocity_at(rec: &Recording, t: GpsTime) -> Option<Vector3<f64>> {
    nearest(&rec.fixes, t, |f| f.time, 1e-6)
        .and_then(|f| f.vel_ned_mps)
        .or_else(|| nearest(&rec.velocities, t, |v| v.time, 1e-6).map(|v| v.vel_ned_mps))
}

/// Which epochs a run writes a solution row for.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum OutputRate {
    /// Each GNSS fix epoch, after its measurements (the default).
    #[default]
    FixEpochs,
    /// Every IMU sample end (and each fix epoch, where the row is the one after the update).
    Imu,
    /// The IMU-rate solution on a grid of GPS time, `step_s` apart: the first IMU-rate row at or after each
    /// node ([`gins_io::Grid`]), a fix epoch on a node being that epoch's updated row.
    Every {
        /// Grid step, s (1 ns to a week).
        step_s: f64,
    },
}

/// Run the navigator over the whole recording with a policy, a row per fix epoch.
pub fn run_full(rec: &Recording, nav: Navigator, policy: &Policy) -> Result<RunOutput, NavError> {
    run_full_at(rec, nav, policy, OutputRate::FixEpochs)
}

/// Run the navigator over the whole recording with a policy, with rows at `rate`. Between fix epochs a row is
/// the mechanization of the last corrected state, with the filter's covariance as last propagated. Rows are
/// kept as they come (an IMU-rate run holds only the rows of its grid). Error `NavError::Config` for a
/// grid step outside 1 ns to a week.
pub fn run_full_at(rec: &Recording, nav: Navigator, policy: &Policy, rate: OutputRate) -> Result<RunOutput, NavError> {
    let mut grid = match rate {
        OutputRate::FixEpochs | OutputRate::Imu => None,
        OutputRate::Every { step_s } => {
            let bad =
                NavError::Config { field: "output grid step [s]", value: step_s, reason: "not in [1 ns, 1 week]" };
            Some(gins_io::Grid::new(step_s).map_err(|_| bad)?)
        }
    };
    let mut s = Session::new(nav);
    let mut rows: Vec<SolutionRow> = Vec::new();
    let mut calibration = Vec::new();
    let mut headings = Vec::new();
    let mut full_from = None;
    let end = rec.imu.last().map(|x| x.t_end).unwrap_or_default();
    let fixes = rec.fixes.clone();
    // Both callbacks add rows (and their calibration estimates, one per row); they take turns, so the rows
    // sit in a cell rather than in two closures.
    let rows_cell = std::cell::RefCell::new((&mut rows, &mut calibration));
    let grid_cell = std::cell::RefCell::new(&mut grid);
    let mut on_imu = |nav: &Navigator| {
        if rate == OutputRate::FixEpochs {
            return;
        }
        let (Some(sol), Some(t)) = (nav.solution(), nav.imu_time()) else { return };
        if grid_cell.borrow_mut().as_mut().is_none_or(|g| g.keep(t)) {
            let mut cell = rows_cell.borrow_mut();
            cell.0.push(to_row(t, &sol, sol.status == Status::Navigating));
            cell.1.push(sol.calibration);
        }
    };
    let mut on_epoch = |nav: &Navigator, t: GpsTime| {
        let Some(sol) = nav.solution() else { return };
        if sol.status == Status::Navigating && full_from.is_none() {
            full_from = Some(t);
        }
        let row = to_row(t, &sol, sol.status == Status::Navigating);
        // The heading test below reuses the row's conversions.
        let (g, ins_heading_rad) = (row.position, row.euler.heading_rad);
        let mut cell = rows_cell.borrow_mut();
        let (rows, calibration) = &mut *cell;
        match rows.last_mut() {
            // The IMU-rate row of this epoch, before the update: the updated one replaces it.
            Some(last) if last.time == t => {
                *last = row;
                if let Some(c) = calibration.last_mut() {
                    *c = sol.calibration;
                }
            }
            _ => {
                if grid_cell.borrow_mut().as_mut().is_none_or(|g| g.keep(t)) {
                    rows.push(row);
                    calibration.push(sol.calibration);
                }
            }
        }
        if let Some(v) = gnss_velocity_at(rec, t) {
            // The IMU point's velocity: the antenna's less the lever-arm rotation term C_b^n (w x l).
            let c_bn = earth::c_ne(g.lat_rad, g.lon_rad).transpose() * sol.nav.att_be.to_rotation_matrix().into_inner();
            let v_imu = v - c_bn * nav.body_rate_radps().cross(&sol.aux.lever_arm_b_m);
            headings.push(HeadingEpoch {
                time: t,
                ins_heading_rad,
                track_rad: v.y.atan2(v.x),
                imu_track_rad: v_imu.y.atan2(v_imu.x),
                speed_mps: v.xy().norm(),
            });
        }
    };
    s.run_until_with_imu(rec, end, policy, &fixes, &mut on_epoch, &mut on_imu)?;
    Ok(RunOutput {
        rows,
        calibration,
        headings,
        counters: s.nav.counters().clone(),
        first_motion: s.nav.first_motion(),
        full_from,
        measurement_errors: (s.log.measurement_errors, s.log.first_messages.clone()),
    })
}

/// A solution compared with a reference.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// Epochs with a reference.
    pub count: usize,
    /// RMS of the position differences north, east, up, m.
    pub rms_neu_m: [f64; 3],
    /// Mean of the position differences north, east, up, m.
    pub mean_neu_m: [f64; 3],
    /// 95th percentile of the horizontal difference, m.
    pub p95_horizontal_m: f64,
    /// Attitude differences with the constant mounting offset removed, if the reference has attitude.
    pub attitude: Option<AttitudeComparison>,
}

/// Compare solution rows with the reference from `from` on. For an antenna reference the rows' IMU
/// positions are moved to the antenna with their own attitude and `antenna_lever_b_m`.
pub fn compare(
    rows: &[SolutionRow],
    antenna_lever_b_m: &Vector3<f64>,
    rec: &Recording,
    from: GpsTime,
) -> Option<Comparison> {
    let kind = rec.reference_point;
    let mut d = [Vec::new(), Vec::new(), Vec::new()];
    let mut horiz = Vec::new();
    let mut pairs = Vec::new();
    for row in rows {
        if row.time < from {
            continue;
        }
        let Some(r) = rec.reference_at(row.time) else { continue };
        let imu = earth::geodetic_to_ecef(&row.position);
        let p = match kind {
            ReferencePointKind::Antenna => {
                let q_ne = earth::q_ne(row.position.lat_rad, row.position.lon_rad);
                imu + q_ne * row.euler.to_quaternion() * antenna_lever_b_m
            }
            ReferencePointKind::Imu => imu,
        };
        let n = earth::ned_offset_m(&r.position, &p);
        d[0].push(n.x);
        d[1].push(n.y);
        d[2].push(-n.z);
        horiz.push(n.xy().norm());
        if r.euler.roll_rad.is_finite() {
            pairs.push((row.euler.to_quaternion(), r.euler.to_quaternion()));
        }
    }
    if d[0].is_empty() {
        return None;
    }
    horiz.sort_by(f64::total_cmp);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    Some(Comparison {
        count: d[0].len(),
        rms_neu_m: [rms(&d[0]), rms(&d[1]), rms(&d[2])],
        mean_neu_m: [mean(&d[0]), mean(&d[1]), mean(&d[2])],
        p95_horizontal_m: crate::stats::percentile_sorted(&horiz, 0.95),
        attitude: metrics::compare_attitude(&pairs),
    })
}

/// Heading stability: the std of INS heading minus GNSS track over moving epochs after `from`, rad
/// (sideslip and the mounting yaw are in it).
pub fn heading_track_std_rad(out: &RunOutput, from: GpsTime, min_speed_mps: f64) -> Option<f64> {
    let d: Vec<f64> = out
        .headings
        .iter()
        .filter(|h| h.time >= from && h.speed_mps >= min_speed_mps)
        .map(|h| wrap_pi(h.ins_heading_rad - h.track_rad))
        .collect();
    (!d.is_empty()).then(|| crate::stats::mean_std(&d).1)
}

#[cfg(test)]
mod output_rate_tests {
    use super::*;
    use gins_nav::{GnssFix, NavConfig};
    use ins_core::truth::{Trajectory, TurnTrajectory, exact_increments};
    use ins_core::{Geodetic, ImuSample};

    /// 100 s of a car speeding up on a gentle turn: exact 100 Hz increments, 1 Hz fixes with velocity.
    fn drive() -> (Recording, TurnTrajectory, GpsTime) {
        let truth = TurnTrajectory {
            origin: Geodetic::from_degrees(44.23, -76.49, 90.0),
            speed0_mps: 2.0,
            accel_mps2: 0.2,
            heading0_rad: 0.3,
            turn_rate_radps: 0.01,
        };
        let t0 = GpsTime::from_week_sow(2200, 100_000.0).unwrap();
        let imu = (0..10_000i64)
            .map(|k| {
                let (dth, dv) = exact_increments(&truth, k as f64 * 0.01, 0.01, 2);
                ImuSample::new(t0.add_nanos((k + 1) * 10_000_000), 0.01, dth, dv).unwrap()
            })
            .collect();
        let fixes = (1..100i64)
            .map(|k| {
                let p = truth.at(k as f64);
                let g = earth::ecef_to_geodetic(&p.pos_e_m);
                GnssFix {
                    time: t0.add_nanos(k * 1_000_000_000),
                    position: g,
                    sigma_ned_m: Vector3::repeat(0.02),
                    vel_ned_mps: Some(earth::q_ne(g.lat_rad, g.lon_rad).inverse() * p.vel_e_mps),
                    sigma_vel_ned_mps: Some(Vector3::repeat(0.05)),
                    quality: None,
                    num_sats: None,
                }
            })
            .collect();
        (Recording { name: "drive".into(), imu, fixes, ..Default::default() }, truth, t0)
    }

    /// A row as the solution CSV writes it (NaN biases compare equal there, unlike in `PartialEq`).
    fn text(r: &SolutionRow) -> String {
        let mut s = String::new();
        gins_io::solution::format_row(&mut s, r);
        s
    }

    fn run(rec: &Recording, rate: OutputRate) -> Vec<SolutionRow> {
        let nav = Navigator::new(NavConfig::siimu01()).unwrap();
        run_full_at(rec, nav, &Policy::gnss_only(), rate).unwrap().rows
    }

    #[test]
    fn imu_rate_rows_between_fixes_follow_the_truth() {
        let (rec, truth, t0) = drive();
        let at_fixes = run(&rec, OutputRate::FixEpochs);
        let at_imu = run(&rec, OutputRate::Imu);
        assert!(at_imu.windows(2).all(|w| w[0].time < w[1].time), "IMU-rate rows must strictly increase");
        // One row per IMU sample end from initialisation (the first fix) on: 99 s at 100 Hz.
        assert!((9_890..=9_901).contains(&at_imu.len()), "{} IMU-rate rows", at_imu.len());
        // At each fix epoch the IMU-rate output holds the same updated row as the fix-epoch output.
        for r in &at_fixes {
            let m = at_imu.iter().find(|x| x.time == r.time).expect("fix epoch in the IMU-rate rows");
            assert_eq!(text(m), text(r));
        }
        // Between fixes the rows are the mechanization of exact increments from the corrected state: once
        // navigating, within 5 cm of the truth (the fixes' 2 cm sigma, with the heading and velocity errors
        // of the filter grown over at most one second).
        let mut worst: f64 = 0.0;
        for r in at_imu.iter().filter(|r| r.status == FilterStatus::Full) {
            let p = truth.at(r.time.seconds_since(t0)).pos_e_m;
            worst = worst.max((earth::geodetic_to_ecef(&r.position) - p).norm());
        }
        assert!(at_imu.iter().any(|r| r.status == FilterStatus::Full));
        assert!(worst < 0.05, "worst position error between fixes {worst} m");
    }

    #[test]
    fn a_grid_keeps_the_first_row_at_or_after_each_node() {
        let (rec, _, _) = drive();
        let rows = run(&rec, OutputRate::Every { step_s: 0.25 });
        let at_imu = run(&rec, OutputRate::Imu);
        assert!((390..=397).contains(&rows.len()), "{} rows at 4 Hz", rows.len());
        for r in &rows {
            // The IMU samples end on the 10 ms grid, so a kept row is on its node (the nodes are multiples of
            // 10 ms too), and it is the IMU-rate row of that time.
            assert_eq!(r.time.as_nanos() % 250_000_000, 0, "{}", r.time);
            assert_eq!(at_imu.iter().find(|x| x.time == r.time).map(text), Some(text(r)));
        }
        let nav = Navigator::new(NavConfig::siimu01()).unwrap();
        let bad = run_full_at(&rec, nav, &Policy::gnss_only(), OutputRate::Every { step_s: 0.0 });
        assert!(matches!(bad, Err(NavError::Config { .. })));
    }
}
