//! The paper's qualitative results, on the main job's simulated drives (`gins::paper`): where a simulation
//! of the paper's system should reproduce them, it must.
//!
//! One run of the default job (six drives, about 10 s of CPU with opt-level 3) feeds all the assertions;
//! the pull-in scan is left out (it is a report, not a claim of the paper).

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

use gins::eval::sweep::Variant;
use gins::paper::{self, DriveResult, Dynamics, PaperConfig};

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
    assert!(h2 < h0, "2 SV {h2:.3} m against 0 SV {h0:.3} m");
    assert!(h3 < h2, "3 SV {h3:.3} m against 2 SV {h2:.3} m");
    assert!(hw < h0, "WP {hw:.3} m against 0 SV {h0:.3} m");
    assert!(h(Variant::Sv3Wp) < h3, "3 SV + WP against 3 SV");
}

#[test]
fn nine_states_first_reaches_steady_state_no_later_than_all_states_on_average() {
    // The paper's Table 11: 183 s against 533 s on average. A drive that never reaches steady state counts
    // as its whole length after first motion (a lower bound, which favours neither procedure).
    let r = results();
    let all = paper::mean_ttss(r, |t| t.all_states_s);
    let nine = paper::mean_ttss(r, |t| t.nine_first_s);
    assert!(
        nine.lower_bound_s <= all.lower_bound_s,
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
    let cfg = config();
    assert_eq!(r.len(), 6);
    assert_eq!(cfg.drives.iter().filter(|d| d.dynamics == Dynamics::Medium).count(), 4);
    for d in r {
        assert!(d.sv0_15.outages.len() > 300, "{}: {} outages", d.label, d.sv0_15.outages.len());
        assert_eq!(d.states18.len(), paper::TABLE9_VARIANTS.len());
        // Attitude against the truth at the level of the paper's Table 10 (0.04-0.25 deg): under 1 deg.
        let a = d.attitude.as_ref().expect("attitude compared");
        assert!(a.std_rad.iter().all(|s| s.to_degrees() < 1.0), "{}: {:?}", d.label, a.std_rad);
        // The fast path (heading from the GNSS track) is at steady state at once.
        assert!(d.ttss.fast_path_s.is_some_and(|t| t < 30.0), "{}: {:?}", d.label, d.ttss);
    }
    let text = paper::report(r, &cfg);
    for t in ["Table 7", "Table 8", "Table 9", "Table 10", "Table 11"] {
        assert!(text.contains(t), "{t} missing");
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
