//! The paper's qualitative results, on the main job's simulated drives (`gins::paper`): where a simulation
//! of the paper's system should reproduce them, it must.
//!
//! One run of the default job (six drives, about 10 s of CPU with opt-level 3) feeds all the assertions;
//! the pull-in scan is left out (it is a report, not a claim of the paper).
//!
//! Each figure is asserted at the value the README gives, within a margin of 3 standard errors, the
//! standard error taken as the spread (sample standard deviation) of the same figure over the six drives
//! divided by sqrt(6): a change that moves a figure by more than drawing other drives would is caught.
//! `cargo test --release --test paper_sim -- --nocapture` prints every figure with its per-drive values.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};

use gins::eval::stats::ErrorKind;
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

/// Sample standard deviation over the drives / sqrt(n), printed with the figure and the per-drive values.
fn standard_error(what: &str, whole: f64, per_drive: &[f64]) -> f64 {
    let n = per_drive.len() as f64;
    let mean = per_drive.iter().sum::<f64>() / n;
    let sd = (per_drive.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    eprintln!("{what}: {whole:.4} (per drive {per_drive:.4?}, standard error {:.4})", sd / n.sqrt());
    sd / n.sqrt()
}

/// Assert `value` within `want +- margin`.
#[track_caller]
fn near(what: &str, value: f64, want: f64, margin: f64) {
    assert!((value - want).abs() <= margin, "{what}: {value:.4} is outside {want} +- {margin}");
}

fn h18(d: &DriveResult, v: Variant) -> f64 {
    d.variant18(v).expect("every Table 9 variant").summary(ErrorKind::EndError).rms_horizontal_m
}

#[test]
fn partial_coverage_reduces_horizontal_error_as_table_9_says() {
    // The paper's Table 9: 2 SV cut the horizontal RMS by 36 %, 3 SV by 60 %, WP by 32 %, 2 SV + WP by 63 %,
    // 3 SV + WP by 72 %. Measured (pooled, 18 states; README): 41 / 81 / 40 / 78 / 85 %, standard errors
    // over the drives 4.4 / 1.9 / 2.3 / 2.6 / 1.6 points; bounds +- 3 of them.
    let r = results();
    let h = |v| paper::pooled18(r, v).summary.rms_horizontal_m;
    let cut = |v| 1.0 - h(v) / h(Variant::Sv0);
    let per = |v| r.iter().map(|d| 1.0 - h18(d, v) / h18(d, Variant::Sv0)).collect::<Vec<_>>();
    for (v, want, margin) in [
        (Variant::Sv2, 0.41, 0.14),
        (Variant::Sv3, 0.81, 0.06),
        (Variant::Wp, 0.40, 0.07),
        (Variant::Sv2Wp, 0.78, 0.08),
        (Variant::Sv3Wp, 0.85, 0.05),
    ] {
        standard_error(&format!("{} reduction", v.label()), cut(v), &per(v));
        near(&format!("{} reduction against 0 SV", v.label()), cut(v), want, margin);
    }
    // The orderings of the paper: 3 SV more than 2 SV, the wheel adds to either.
    assert!(cut(Variant::Sv3) > cut(Variant::Sv2) && cut(Variant::Sv3Wp) > cut(Variant::Sv3));
    assert!(cut(Variant::Sv2Wp) > cut(Variant::Sv2));
    // "The wheel is worth about one double difference": WP's reduction minus 2 SV's, measured -1.0 points,
    // standard error 2.6 points over the drives: within -1 +- 8 points.
    let d = cut(Variant::Wp) - cut(Variant::Sv2);
    let per_d: Vec<f64> =
        r.iter().map(|x| (h18(x, Variant::Sv2) - h18(x, Variant::Wp)) / h18(x, Variant::Sv0)).collect();
    standard_error("WP reduction minus 2 SV reduction", d, &per_d);
    near("WP reduction minus 2 SV reduction", d, -0.01, 0.08);
}

#[test]
fn eighteen_states_help_horizontally_a_little_and_not_vertically() {
    // The paper's Tables 7 and 8: 18 states cut the horizontal RMS by about 9 % and leave the vertical.
    // Measured (README Tables 7 and 8): horizontal 0.874 -> 0.864 m, ratio 0.988 (standard error over the
    // drives 0.008): within 0.988 +- 0.024 and below 1 ("help", which holds at 1.5 standard errors only);
    // vertical ratio 1.000 (standard error 0.004): within +- 0.013.
    let r = results();
    let (a, b) = (paper::pooled15(r).summary, paper::pooled18(r, Variant::Sv0).summary);
    let s15 = |d: &DriveResult| d.sv0_15.summary(ErrorKind::EndError);
    let ratio_h = b.rms_horizontal_m / a.rms_horizontal_m;
    let per_h: Vec<f64> = r.iter().map(|d| h18(d, Variant::Sv0) / s15(d).rms_horizontal_m).collect();
    standard_error("18 / 15 states horizontal", ratio_h, &per_h);
    near("18 / 15 states horizontal RMS", ratio_h, 0.988, 0.024);
    assert!(ratio_h < 1.0, "18 states do not help horizontally: ratio {ratio_h}");
    let ratio_u = b.rms_neu_m[2] / a.rms_neu_m[2];
    let per_u: Vec<f64> = r
        .iter()
        .map(|d| d.variant18(Variant::Sv0).unwrap().summary(ErrorKind::EndError).rms_neu_m[2] / s15(d).rms_neu_m[2])
        .collect();
    standard_error("18 / 15 states vertical", ratio_u, &per_u);
    near("18 / 15 states vertical RMS", ratio_u, 1.000, 0.013);
    // Tables 7 and 8 themselves, N / E / U (README): 0.659 / 0.574 / 0.434 m and 0.650 / 0.569 / 0.434 m,
    // standard errors over the drives 0.08 / 0.03 / 0.014 m (the 5:LD drive's north error dominates); bounds
    // +- 3 of them.
    for (name, s, want) in [("15 states", &a, [0.659, 0.574, 0.434]), ("18 states", &b, [0.650, 0.569, 0.434])] {
        for (i, (m, margin)) in want.iter().zip([0.25, 0.09, 0.045]).enumerate() {
            near(&format!("{name} RMS {}", ["N", "E", "U"][i]), s.rms_neu_m[i], *m, margin);
        }
    }
}

#[test]
fn nine_states_first_reaches_steady_state_sooner_on_average() {
    // The paper's Table 11: 183 s against 533 s on average. Measured from a 60 deg heading error (README):
    // 9 states first 7.5 s, all states from the start 89.5 s (per drive 1-26 s and 19-234 s; standard
    // errors 3.9 s and 37 s). Every drive reaches steady state. (The heading from the GNSS velocity, 0 s, is
    // 0 by construction: the heading is the track at first motion; not asserted.)
    // Bounds +- 3 standard errors, and 9 states first sooner than all states on average (the paper's
    // claim; on drive 4:MD it is not: 26 s against 19 s).
    let r = results();
    let all = paper::mean_ttss(r, |t| t.all_states_s);
    let nine = paper::mean_ttss(r, |t| t.nine_first_s);
    let per =
        |f: fn(&paper::Ttss) -> Option<f64>| r.iter().map(|d| f(&d.ttss).unwrap_or(d.moving_s)).collect::<Vec<_>>();
    standard_error("TTSS all states", all.lower_bound_s, &per(|t| t.all_states_s));
    standard_error("TTSS 9 states first", nine.lower_bound_s, &per(|t| t.nine_first_s));
    assert_eq!((all.not_reached, nine.not_reached), (0, 0));
    near("TTSS 9 states first, s", nine.reached_mean_s, 7.5, 12.0);
    near("TTSS all states, s", all.reached_mean_s, 89.5, 113.0);
    assert!(nine.reached_mean_s < all.reached_mean_s, "9 states first {nine:?} against all states {all:?}");
}

#[test]
fn sigmas_bound_the_complete_outage_errors_about_68_percent_of_the_time() {
    // Measured (README Tables 7 and 8): 68 / 68 / 67 % within 1 sigma (15 states), 69 / 69 / 68 % (18 states);
    // standard errors over the drives 2.3 / 1.9 / 0.9 and 2.6 / 1.6 / 1.0 points. Bounds +- 3 of them
    // (rounded out), which also hold the Gaussian 68.3 %: the sigmas are honest.
    let r = results();
    let rows = [
        ("15 states", paper::pooled15(r).summary, [0.684, 0.685, 0.673], [0.07, 0.06, 0.03]),
        ("18 states", paper::pooled18(r, Variant::Sv0).summary, [0.693, 0.693, 0.678], [0.08, 0.05, 0.03]),
    ];
    for (name, s, want, margin) in rows {
        for i in 0..3 {
            near(&format!("{name} within 1 sigma {}", ["N", "E", "U"][i]), s.within_sigma[i], want[i], margin[i]);
            assert!((s.within_sigma[i] - 0.683).abs() <= margin[i], "{name}: {:?}", s.within_sigma);
        }
    }
}

#[test]
fn attitude_against_the_truth_on_the_medium_dynamics_drives() {
    // The paper's Table 10: 0.073 / 0.064 / 0.177 deg against an HG1700. Measured on the four medium-dynamics
    // drives against the simulation truth (README: 0.03-0.05 / 0.03-0.05 / 0.14-0.20 deg): means 0.039 /
    // 0.037 / 0.172 deg, standard errors over the four 0.004 / 0.004 / 0.013 deg; bounds +- 3 of them. The
    // low-dynamics drives are not in the README's row (they turn every 2 minutes and hold a lateral
    // accelerometer bias as roll between turns: up to 0.35 deg roll, 0.72 deg heading).
    let r = results();
    let md: Vec<[f64; 3]> = r
        .iter()
        .filter(|d| d.label.ends_with("MD"))
        .map(|d| d.attitude.as_ref().expect("attitude compared").std_rad.map(f64::to_degrees))
        .collect();
    assert_eq!(md.len(), 4);
    for (i, (want, margin)) in [(0.039, 0.012), (0.037, 0.013), (0.172, 0.039)].into_iter().enumerate() {
        let per: Vec<f64> = md.iter().map(|a| a[i]).collect();
        let mean = per.iter().sum::<f64>() / 4.0;
        standard_error(&format!("MD attitude std {}, deg", ["roll", "pitch", "heading"][i]), mean, &per);
        near(&format!("MD attitude std {}, deg (mean of 4)", ["roll", "pitch", "heading"][i]), mean, want, margin);
    }
}

#[test]
fn no_outage_is_lost() {
    // Every outage the protocol starts on a simulated drive has its result: the truth is known everywhere
    // and the navigator is in full navigation from T0 + 60 s, so a skipped outage is a fault.
    for d in results() {
        assert_eq!(d.sv0_15.skipped, 0, "{}: {}", d.label, d.sv0_15.skip_reasons.describe());
        for v in &d.states18 {
            assert_eq!(v.skipped, 0, "{} {}: {}", d.label, v.variant.label(), v.skip_reasons.describe());
        }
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

/// One double-difference epoch on a simulated drive with code-grade fixes (the truth known, the filter's
/// models exact): 1 s outages every 4 s, drift against the all-satellite carrier-phase displacement. The
/// double differences of 3 satellites measure the position change over the second, so the navigator's
/// position change must get much better than with none, and the drift sigma it reports (the sigma of the
/// change) must describe it.
///
/// Two defects made one double-difference epoch look worse than none here, as on the Kingston drive: the
/// drift was measured from the start position as it was, though the update also corrects the start
/// (through the position-velocity correlation; 3 SV 0.410 against 0 SV 0.216 m, 15 % within 1 sigma),
/// and the slip screen's fixed 8 cm threshold took the INS's own decimetre error in the change for slips
/// and refused a third of the updates (0.197 m, 46 %). Measured now: 0 SV 0.216, 3 SV 0.042 m, 71 %.
/// Bounds: 3 SV below half of 0 SV (the double differences fix two of the three directions to
/// centimetres, and the vertical is not in the horizontal figure); the share of the horizontal components
/// within the navigator's 1 sigma between 50 and 90 % (68 % for a Gaussian; about 3 binomial standard
/// errors of the 250 components, widened for the linearisation the Gaussian figure does not have).
#[test]
fn one_double_difference_epoch_cuts_the_change_error_on_a_simulated_drive() {
    use gins::eval::sweep::{self, DriftReference, SweepConfig};
    use gins::nav::{Navigator, Policy};
    let cfg = config();
    let spec = cfg.drives[0];
    // Code fixes as on the Kingston drive (receiver sigmas 1.5 m horizontal, 3.5 m vertical; Doppler
    // velocities 0.1 m/s), not RTK: the position is then known to metres, and correlated with the velocity.
    let mut dc = cfg.drive_config(&spec);
    dc.fixes.pos_sigma_ned_m = nalgebra::Vector3::new(1.5, 1.5, 3.5);
    dc.fixes.vel_sigma_ned_mps = nalgebra::Vector3::repeat(0.1);
    let drive = gins::ins_sim::SimulatedDrive::simulate(&dc, spec.seed).expect("the drive simulates");
    let rec = paper::sim::recording(&drive);
    let nav = Navigator::new(paper::sim::nav_config(&drive)).expect("the navigator builds");
    let sc = SweepConfig { outage_s: 1.0, step_s: 4.0, drift_reference: DriftReference::CarrierPhase, ..cfg.sweep };
    let t0 = rec.fixes[0].time.floor_second();
    let res = sweep::sweep_with_policy(&rec, nav, t0, &[Variant::Sv0, Variant::Sv3], &sc, &Policy::gnss_only())
        .expect("the sweep runs");
    let (o0, o3) = (&res[0].outages, &res[1].outages);
    assert!(o3.len() >= 100, "{} outages with 3 satellites", o3.len());
    let rms = |o: &[gins::eval::stats::OutageResult]| {
        (o.iter().map(|x| x.drift_neu_m[0].powi(2) + x.drift_neu_m[1].powi(2)).sum::<f64>() / o.len() as f64).sqrt()
    };
    let within = o3
        .iter()
        .flat_map(|x| (0..2).map(move |i| x.drift_neu_m[i].abs() <= x.drift_sigma_neu_m[i]))
        .filter(|w| *w)
        .count() as f64
        / (2 * o3.len()) as f64;
    println!(
        "{} 1 s outages: 0 SV {:.3} m, 3 SV {:.3} m RMS horizontal, 3 SV within 1 sigma {:.0} %",
        o3.len(),
        rms(o0),
        rms(o3),
        100.0 * within
    );
    assert!(rms(o3) < 0.5 * rms(o0), "3 SV {:.3} m against 0 SV {:.3} m", rms(o3), rms(o0));
    assert!((0.5..0.9).contains(&within), "within 1 sigma {:.0} %", 100.0 * within);
}
