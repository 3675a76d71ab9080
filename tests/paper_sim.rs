//! The paper's qualitative results, on the main job's simulated drives (`gins::paper`): where a simulation
//! of the paper's system should reproduce them, it must.
//!
//! One run of the default job (six drives, about 10 s of CPU with opt-level 3) feeds all the assertions;
//! the pull-in scan is left out (it is a report, not a claim of the paper).

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

use gins::eval::sweep::Variant;
use gins::paper::{self, DriveResult, PaperConfig};

fn config() -> PaperConfig {
    PaperConfig { pull_in_errors_rad: Vec::new(), ..PaperConfig::default() }
}

/// Counts the job's progress reports.
#[derive(Default)]
struct Counted {
    total: AtomicU64,
    done: AtomicU64,
    early: AtomicU64,
}

impl paper::Progress for Counted {
    fn add_total(&self, units: u64) {
        self.total.fetch_add(units, Ordering::SeqCst);
    }
    fn advance(&self, units: u64) {
        if self.total.load(Ordering::SeqCst) == 0 {
            self.early.fetch_add(units, Ordering::SeqCst);
        }
        self.done.fetch_add(units, Ordering::SeqCst);
    }
}

fn progress() -> &'static Counted {
    static P: OnceLock<Counted> = OnceLock::new();
    P.get_or_init(Counted::default)
}

fn results() -> &'static [DriveResult] {
    static R: OnceLock<Vec<DriveResult>> = OnceLock::new();
    R.get_or_init(|| {
        paper::run_with_progress(&config(), progress()).expect("the main job runs on its simulated drives")
    })
}

#[test]
fn progress_is_announced_first_and_ends_at_its_total() {
    // A progress bar that stops short of, or runs past, 100 % would misreport the job.
    let _ = results();
    let p = progress();
    let (total, done) = (p.total.load(Ordering::SeqCst), p.done.load(Ordering::SeqCst));
    assert!(total > 0);
    assert_eq!(done, total, "work done against the total announced");
    assert_eq!(p.early.load(Ordering::SeqCst), 0, "work reported before the total");
}

#[test]
fn partial_coverage_reduces_horizontal_error_and_three_satellites_more_than_two() {
    // The paper's Table 9: 2 SV cut the horizontal RMS by 36 %, 3 SV by 60 %; wheel pickoff helps too.
    let r = results();
    let h = |v| paper::pooled18(r, v).summary.rms_horizontal_m;
    let (h0, h2, h3, hw) = (h(Variant::Sv0), h(Variant::Sv2), h(Variant::Sv3), h(Variant::Wp));
    let cut = |x: f64| 1.0 - x / h0;
    // Measured (pooled, 18 states): 2 SV -41 %, 3 SV -81 %, WP -40 %, 3 SV + WP -85 % (the paper: 36, 60,
    // 32, 72 %). Bounds: each reduction at least three quarters of the measured one.
    assert!(cut(h2) >= 0.30, "2 SV {h2:.3} m against 0 SV {h0:.3} m: {:.0} %", 100.0 * cut(h2));
    assert!(cut(h3) >= 0.60, "3 SV {h3:.3} m against 0 SV {h0:.3} m: {:.0} %", 100.0 * cut(h3));
    assert!(h3 < h2, "3 SV {h3:.3} m against 2 SV {h2:.3} m");
    assert!(cut(hw) >= 0.30, "WP {hw:.3} m against 0 SV {h0:.3} m: {:.0} %", 100.0 * cut(hw));
    assert!(h(Variant::Sv3Wp) < h3, "3 SV + WP against 3 SV");
    // "The wheel is worth about one double difference": WP's reduction within 15 points of 2 SV's
    // (measured: 1 point apart).
    assert!((cut(hw) - cut(h2)).abs() <= 0.15, "WP {:.0} % against 2 SV {:.0} %", 100.0 * cut(hw), 100.0 * cut(h2));
}

#[test]
fn eighteen_states_help_horizontally_a_little_and_not_vertically() {
    // The paper's Tables 7 and 8: 18 states cut the horizontal RMS by about 9 % and leave the vertical.
    // Measured: horizontal 0.874 -> 0.864 m (-1.1 %), vertical 0.434 -> 0.434 m. Bounds: 18 states no worse
    // horizontally and by less than 10 % better ("a little"), vertically within 5 %.
    let r = results();
    let (a, b) = (paper::pooled15(r).summary, paper::pooled18(r, Variant::Sv0).summary);
    assert!(b.rms_horizontal_m <= a.rms_horizontal_m, "{} vs {}", b.rms_horizontal_m, a.rms_horizontal_m);
    assert!(b.rms_horizontal_m >= 0.90 * a.rms_horizontal_m, "{} vs {}", b.rms_horizontal_m, a.rms_horizontal_m);
    assert!((b.rms_neu_m[2] / a.rms_neu_m[2] - 1.0).abs() < 0.05, "{:?} vs {:?}", b.rms_neu_m, a.rms_neu_m);
}

#[test]
fn nine_states_first_reaches_steady_state_no_later_than_all_states_on_average() {
    // The paper's Table 11: 183 s against 533 s on average. A drive that never reaches steady state counts
    // as its whole length after first motion (a lower bound, which favours neither procedure).
    let r = results();
    let all = paper::mean_ttss(r, |t| t.all_states_s);
    let nine = paper::mean_ttss(r, |t| t.nine_first_s);
    // Measured: 8 s against 90 s (the paper: 183 against 533 s). Bound: 9 states first in at most half the
    // time of all states from the start.
    assert!(
        nine.lower_bound_s <= 0.5 * all.lower_bound_s,
        "9 states first {:.0} s ({} not reached) against all states {:.0} s ({} not reached)",
        nine.lower_bound_s,
        nine.not_reached,
        all.lower_bound_s,
        all.not_reached
    );
}

#[test]
fn sigmas_bound_the_complete_outage_errors_about_68_percent_of_the_time() {
    // An honest filter's 1-sigma holds about 68 % of its errors; 50-85 % per horizontal axis allows for the
    // outages being strongly correlated (one per second, 10 s long: a few hundred independent ones).
    let r = results();
    let rows = [("15 states", paper::pooled15(r)), ("18 states", paper::pooled18(r, Variant::Sv0))];
    for (name, row) in rows {
        for (axis, share) in ["north", "east"].iter().zip(&row.summary.within_sigma[..2]) {
            assert!((0.5..=0.85).contains(share), "{name} {axis}: {:.0} % within 1 sigma", 100.0 * share);
        }
    }
}

#[test]
fn every_table_has_its_rows() {
    let r = results();
    for d in r {
        assert!(d.sv0_15.outages.len() > 300, "{}: {} outages", d.label, d.sv0_15.outages.len());
        assert_eq!(d.states18.len(), paper::TABLE9_VARIANTS.len());
        // Attitude against the truth (the paper's Table 10: 0.073 / 0.064 / 0.177 deg against an HG1700).
        // Measured on the medium-dynamics drives: roll and pitch 0.030-0.050 deg, heading 0.14-0.20 deg;
        // bounds 2x the largest. The low-dynamics drives turn every 2 minutes and hold a lateral
        // accelerometer bias as roll between turns (measured up to 0.35 deg roll, 0.72 deg heading): 1 deg.
        let a = d.attitude.as_ref().expect("attitude compared");
        let deg = a.std_rad.map(f64::to_degrees);
        let (tilt, heading) = if d.label.ends_with("MD") { (0.1, 0.4) } else { (1.0, 1.0) };
        assert!(deg[0] < tilt && deg[1] < tilt && deg[2] < heading, "{}: {deg:?} deg", d.label);
    }
}

#[test]
fn the_report_is_deterministic() {
    // One short drive, twice: the same text bit for bit (seeded simulation, ordered parallel collection).
    let mut cfg = config();
    cfg.drives.truncate(1);
    cfg.md_duration_s = 300.0;
    let a = paper::report(&paper::run(&cfg).unwrap(), &cfg);
    let b = paper::report(&paper::run(&cfg).unwrap(), &cfg);
    assert_eq!(a, b);
}

#[test]
fn a_heading_180_deg_wrong_is_pulled_in_and_the_fixes_are_used_again() {
    // The generality suite's simulated rows: steady state within 30 s of first motion on all six drives,
    // and the position back on the fixes (at least 90 % used; measured 98.2-98.9 %). Before the re-seed
    // reset the velocity and opened the position covariance, the heading agreed in 9 s but 10-76 % of the
    // fixes were used: a heading that matches the track is not yet a solution.
    let rows = paper::suite_pull_in(&config(), &[std::f64::consts::PI]).expect("the simulated drives run");
    assert_eq!(rows.len(), 6);
    for r in &rows {
        assert!(r.passed(), "{}: {:?}", r.variant, r.checks);
    }
}
