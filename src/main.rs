//! The `gins` command: run the navigator on a recording, compare with a reference, sweep outages, print the
//! error budget, or (`gins paper`, and `gins` with no arguments) reproduce the paper's tables on simulated
//! drives.
//!
//! Exit status: 0 only with a trustworthy result, 1 when the work failed (unreadable input, a run that never
//! navigated, a sweep without outages), 2 for a usage error (unknown or repeated option, a value out of
//! range, conflicting options), always found before any data is read.
//!
//! The arguments are parsed by `clap` (derive): per-subcommand help, value checks with the option's name
//! and the standard exit codes, which a hand-written parser got wrong. Progress bars come from `indicatif`,
//! drawn on stderr only when stderr is a terminal.

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{CommandFactory, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use gins::eval::config::RunConfig;
use gins::eval::load::{self, LoadedRun};
use gins::eval::report;
use gins::eval::stats::ErrorKind;
use gins::eval::sweep::{self, DriftReference, SweepConfig, Variant};
use gins::nav::Navigator;

#[derive(Parser)]
#[command(
    name = "gins",
    version,
    about = "GNSS/INS navigation: a MEMS IMU loosely coupled with RTK GPS, carrier-phase double differences and wheel speed",
    long_about = "GNSS/INS navigation after Ford, Hamilton, Bobye and Day (NovAtel/BAE): a MEMS IMU loosely coupled \
with RTK GPS, time-differenced carrier-phase double differences and wheel pickoff.\n\n\
Without a subcommand, `gins` runs `gins paper`.\n\n\
CONFIG is a TOML run configuration (see configs/ in the repository); its paths may start with ${GINS_DATA}, \
the directory named by the GINS_DATA environment variable.\n\n\
Exit status: 0 with a trustworthy result, 1 when the work failed, 2 for a usage error.",
    propagate_version = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Reproduce the paper's Tables 7-11 on simulated drives (the default)
    #[command(long_about = "Reproduce the paper's Tables 7 to 11 on six simulated drives (ins-sim's SiIMU01 preset, \
fixed seeds, so the report is the same on every run).\n\n\
Writes the report (markdown) to standard output: per drive and pooled, RMS north/east/up end errors of 10 s outages \
and the horizontal error peak to peak in metres (Tables 7-9, 0 SV with 15 and 18 states, and the 2 SV, 3 SV and \
wheel variants), attitude standard deviations against the truth in degrees (Table 10), and times to steady state \
in seconds from first motion (Table 11), each next to the paper's figure. The time taken goes to stderr.")]
    Paper(PaperArgs),
    /// Process a recording: write the solution CSV and print the comparison with the reference
    #[command(long_about = "Process a recording with the settings of CONFIG.\n\n\
Writes the solution CSV (one row per GNSS epoch: GPS week and seconds of week, latitude and longitude in degrees, \
ellipsoidal height in m, NED velocity in m/s, roll/pitch/heading in degrees, their 1-sigma, the filter status and \
the bias estimates, then each [estimate] parameter and its 1-sigma, units in the header) to --out or the \
configuration's output.solution. Prints the navigator's counters, the time to steady state in s, and, where \
CONFIG has a reference, the position difference (RMS and mean north/east/up, p95 horizontal, m) and the attitude \
difference (standard deviation, degrees) from steady state on; with [estimate] parameters, a table of their \
start, final value, sigma, prior and time to settle (until they stay within 2 final sigmas), and a warning for \
each whose sigma shrank by less than 10 % (unobservable).\n\n\
Fails (exit 1) if the navigator never reaches its full state set or rejects most GNSS fixes.")]
    Run(RunArgs),
    /// Compare a solution CSV with the configuration's reference
    #[command(long_about = "Compare a solution CSV (as written by `gins run`) with the reference trajectory of \
CONFIG, from the first epoch with the full state set on.\n\n\
Prints the position difference (RMS and mean north/east/up, p95 horizontal, m) and, if the reference has attitude, \
the attitude difference with the constant mounting offset removed (standard deviation, degrees). Writes nothing.")]
    Compare(CompareArgs),
    /// The outage sweep: 10 s GNSS outages every second, errors at their ends
    #[command(long_about = "The outage sweep of docs/sweep-protocol.md: GNSS positions are withheld for --length \
seconds, starting every --step seconds from T0 + --warm-up (or --first-outage), with only what the variant leaves \
(0 SV: nothing; 2 SV / 3 SV: carrier-phase double differences; WP: wheel speed; NHC: non-holonomic constraints), \
and the position error at each outage end is recorded.\n\n\
Writes into --out (default: sweep-NAME beside the configured solution): per state set and variant a CSV of the \
outages (start in GPS seconds of week; end error, drift and the navigator's 1-sigma, north/east/up, m) and SVG \
plots of north, east and up; summary.md (RMS north/east/up and horizontal, p95 and max horizontal in m, outages \
used and skipped, share within 1 sigma in %), also printed; summary.json (the same, null where there is no figure).\n\n\
Fails (exit 1) when a variant has no outage, saying why they were skipped.")]
    Sweep(SweepArgs),
    /// The paper's error budget (Tables 5 and 6) next to its printed figures
    #[command(long_about = "The paper's error budget: the closed-form position error of each SiIMU01 sensor error \
(Tables 3-6) after an outage of the given lengths, in metres, next to the paper's printed figures, with notes \
where they differ and why. Writes the table to standard output.")]
    Budget(BudgetArgs),
}

#[derive(clap::Args)]
struct PaperArgs {
    /// Do not draw a progress bar (it is drawn on stderr only when stderr is a terminal)
    #[arg(long)]
    no_progress: bool,
}

#[derive(clap::Args)]
struct RunArgs {
    /// The TOML run configuration
    config: PathBuf,
    /// The solution CSV to write (default: the configuration's output.solution)
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

#[derive(clap::Args)]
struct CompareArgs {
    /// The TOML run configuration (for its reference and lever arm)
    config: PathBuf,
    /// The solution CSV to compare (default: the configuration's output.solution)
    #[arg(long, value_name = "FILE")]
    solution: Option<PathBuf>,
}

/// What the drift (error growth over the outage) is measured against.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum DriftArg {
    /// The protocol's: the reference positions at the outage start and end
    Positions,
    /// The reference velocity integrated over the outage (beyond the protocol)
    Velocity,
    /// The antenna displacement from the carrier phases of all satellites (beyond the protocol)
    Carrier,
}

#[derive(clap::Args)]
struct SweepArgs {
    /// The TOML run configuration
    config: PathBuf,
    /// Variants, comma-separated: 0sv, 2sv, 3sv, wp, 2sv_wp, 3sv_wp, nhc, nhc_wp (default: all the recording
    /// has the data for)
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = parse_variant)]
    variants: Vec<Variant>,
    /// State sets, comma-separated: 9, 15, 18, 21 (15 plus gyro and accelerometer scale factors)
    #[arg(long, value_name = "LIST", value_delimiter = ',', default_value = "15,18", value_parser = parse_states)]
    states: Vec<u32>,
    /// Outage length, s, in (0, 3600]
    #[arg(long, value_name = "S", default_value_t = 10.0, value_parser = parse_length, allow_negative_numbers = true)]
    length: f64,
    /// Step between outage starts, s, at least 0.001
    #[arg(long, value_name = "S", default_value_t = 1.0, value_parser = parse_step, allow_negative_numbers = true)]
    step: f64,
    /// Time from T0 (the first whole GPS second with a fix) to the first outage start, s, in [0, 604800]
    #[arg(long, value_name = "S", default_value_t = 120.0, value_parser = parse_warm_up, allow_negative_numbers = true, conflicts_with = "first_outage")]
    warm_up: f64,
    /// The first outage start instead, GPS seconds of week (of T0's week), in [0, 604800)
    #[arg(long, value_name = "SOW", value_parser = parse_sow, allow_negative_numbers = true)]
    first_outage: Option<f64>,
    /// Summarise the drift (error growth over the outage) against this reference instead of the end error
    #[arg(long, value_name = "REFERENCE", value_enum)]
    drift: Option<DriftArg>,
    /// Output directory (default: sweep-NAME beside the configured solution)
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Do not draw a progress bar (it is drawn on stderr only when stderr is a terminal)
    #[arg(long)]
    no_progress: bool,
}

#[derive(clap::Args)]
struct BudgetArgs {
    /// Outage lengths to evaluate, s, comma-separated, each in (0, 3600]
    #[arg(long, value_name = "LIST", value_delimiter = ',', default_value = "10,30", value_parser = parse_length, allow_negative_numbers = true)]
    at: Vec<f64>,
}

fn parse_number(s: &str) -> Result<f64, String> {
    let x: f64 = s.trim().parse().map_err(|_| format!("`{s}` is not a number"))?;
    if x.is_finite() { Ok(x) } else { Err(format!("`{s}` is not finite")) }
}

fn parse_length(s: &str) -> Result<f64, String> {
    let x = parse_number(s)?;
    if x > 0.0 && x <= sweep::MAX_OUTAGE_S {
        Ok(x)
    } else {
        Err(format!("{x} s is outside (0, {}] s", sweep::MAX_OUTAGE_S))
    }
}

fn parse_step(s: &str) -> Result<f64, String> {
    let x = parse_number(s)?;
    if (sweep::MIN_STEP_S..=sweep::MAX_WARMUP_S).contains(&x) {
        Ok(x)
    } else {
        Err(format!(
            "{s} s is outside [{}, {}] s (a step below 1 ms would mean millions of outages)",
            sweep::MIN_STEP_S,
            sweep::MAX_WARMUP_S
        ))
    }
}

fn parse_warm_up(s: &str) -> Result<f64, String> {
    let x = parse_number(s)?;
    if (0.0..=sweep::MAX_WARMUP_S).contains(&x) {
        Ok(x)
    } else {
        Err(format!("{x} s is outside [0, {}] s", sweep::MAX_WARMUP_S))
    }
}

fn parse_sow(s: &str) -> Result<f64, String> {
    let x = parse_number(s)?;
    if (0.0..604_800.0).contains(&x) { Ok(x) } else { Err(format!("{x} s is outside [0, 604800) s of week")) }
}

fn parse_variant(s: &str) -> Result<Variant, String> {
    Variant::parse(s).ok_or_else(|| {
        let all: Vec<&str> = Variant::ALL.iter().map(|v| v.slug()).collect();
        format!("unknown variant `{s}` (one of {})", all.join(", "))
    })
}

fn parse_states(s: &str) -> Result<u32, String> {
    match s.trim() {
        "9" => Ok(9),
        "15" => Ok(15),
        "18" => Ok(18),
        "21" => Ok(21),
        _ => Err(format!("`{s}` is not 9, 15, 18 or 21")),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command.unwrap_or(Command::Paper(PaperArgs { no_progress: false })) {
        Command::Paper(a) => cmd_paper(&a),
        Command::Run(a) => cmd_run(&a),
        Command::Compare(a) => cmd_compare(&a),
        Command::Sweep(a) => cmd_sweep(&a),
        Command::Budget(a) => {
            print!("{}", ins_sim::budget_report(&ins_sim::BudgetSpec::siimu01_paper(), &a.at));
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gins: {e}");
            ExitCode::FAILURE
        }
    }
}

/// A usage error found after parsing (options that cannot go together): clap's message, exit status 2.
fn usage_error(subcommand: &str, msg: impl std::fmt::Display) -> ! {
    let mut cmd = Cli::command();
    let sub = cmd.find_subcommand_mut(subcommand).map(|c| c.clone()).unwrap_or(cmd);
    sub.bin_name(format!("gins {subcommand}")).error(clap::error::ErrorKind::ValueValidation, msg).exit()
}

/// A progress bar on stderr, hidden unless stderr is a terminal (and not switched off); `len` is the
/// initial length (`None`: set later, `Some(0)`: grown with `inc_length`).
fn progress_bar(what: &str, enabled: bool, len: Option<u64>) -> ProgressBar {
    let target = if enabled && std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(len, target);
    let style = ProgressStyle::with_template("{msg} [{elapsed_precise}] {wide_bar} {pos}/{len} (eta {eta})")
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar.set_message(what.to_string());
    bar
}

/// The paper job's progress on a bar.
struct BarProgress(ProgressBar);

impl gins::paper::Progress for BarProgress {
    fn add_total(&self, units: u64) {
        self.0.inc_length(units);
    }
    fn advance(&self, units: u64) {
        self.0.inc(units);
    }
}

fn cmd_paper(a: &PaperArgs) -> Result<(), String> {
    let bar = BarProgress(progress_bar("paper tables (outages)", !a.no_progress, Some(0)));
    let report = gins::paper::main_job_with_progress(&bar);
    bar.0.finish_and_clear();
    print!("{}", report?);
    Ok(())
}

fn read_config(path: &Path) -> Result<RunConfig, String> {
    RunConfig::from_file(path).map_err(|e| e.to_string())
}

fn load_run(cfg: &RunConfig, all_inputs: bool) -> Result<LoadedRun, String> {
    let t = Instant::now();
    let what = if all_inputs { load::LoadOptions::all() } else { load::LoadOptions::for_config(cfg) };
    let run = load::load(cfg, what).map_err(|e| e.to_string())?;
    eprintln!(
        "read {} IMU samples, {} fixes, {} carrier epochs, {} wheel speeds, {} reference epochs in {:.2} s",
        run.recording.imu.len(),
        run.recording.fixes.len(),
        run.recording.carrier.len(),
        run.recording.wheel.len(),
        run.recording.reference.len(),
        t.elapsed().as_secs_f64()
    );
    for (t, len) in &run.imu_gaps {
        eprintln!("IMU gap of {len:.3} s at {t}");
    }
    if let Some(c) = &run.capture {
        eprintln!("SiIMU01 capture: {c:?}");
    }
    Ok(run)
}

fn print_comparison(c: &report::Comparison) {
    println!(
        "position minus reference ({} epochs): RMS N {:.3} E {:.3} U {:.3} m, mean N {:.3} E {:.3} U {:.3} m, p95 horizontal {:.3} m",
        c.count,
        c.rms_neu_m[0],
        c.rms_neu_m[1],
        c.rms_neu_m[2],
        c.mean_neu_m[0],
        c.mean_neu_m[1],
        c.mean_neu_m[2],
        c.p95_horizontal_m
    );
    if let Some(a) = &c.attitude {
        println!(
            "attitude minus reference, mounting offset (r {:.3} p {:.3} h {:.3} deg) removed: std roll {:.3} pitch {:.3} heading {:.3} deg",
            a.offset.roll_rad.to_degrees(),
            a.offset.pitch_rad.to_degrees(),
            a.offset.heading_rad.to_degrees(),
            a.std_rad[0].to_degrees(),
            a.std_rad[1].to_degrees(),
            a.std_rad[2].to_degrees()
        );
    }
}

fn cmd_run(a: &RunArgs) -> Result<(), String> {
    let cfg = read_config(&a.config)?;
    let run = load_run(&cfg, false)?;
    let out_path = a.out.clone().unwrap_or(run.config.output.solution.clone());
    let t = Instant::now();
    let nav = Navigator::new(run.nav.clone()).map_err(|e| e.to_string())?;
    let out = report::run_full(&run.recording, nav, &run.policy).map_err(|e| e.to_string())?;
    let dt = t.elapsed().as_secs_f64();
    eprintln!(
        "navigated {} IMU samples in {:.3} s ({:.1} M samples/s)",
        run.recording.imu.len(),
        dt,
        run.recording.imu.len() as f64 / dt / 1e6
    );
    println!("{}", out.counters);
    if out.measurement_errors.0 > 0 {
        println!("measurement errors: {} (first: {:?})", out.measurement_errors.0, out.measurement_errors.1);
    }
    // A run that cannot be trusted writes nothing: the previous solution stays as it was.
    out.check().map_err(|e| format!("{e}; no solution written (the previous {} is untouched)", out_path.display()))?;
    if out.full_from.is_none() {
        return Err(format!(
            "the navigator never reached its full state set in {} epochs: no solution written",
            out.rows.len()
        ));
    }
    if let Some(dir) = out_path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    gins::io::solution::write_solution_with_calibration(&out_path, &out.rows, &out.calibration)
        .map_err(|e| e.to_string())?;
    let navigating = out.rows.iter().filter(|r| r.status == gins::io::FilterStatus::Full).count();
    println!(
        "solution: {} ({} epochs, {} with the full state set{})",
        out_path.display(),
        out.rows.len(),
        navigating,
        if navigating < out.rows.len() { "; the others are marked by their status column" } else { "" }
    );
    if let Some(inj) = &run.injection {
        // What `[imu.inject]` put into the IMU samples, beside the solution, to judge the estimates by.
        let p = out_path.with_extension("injection.csv");
        gins::io::write_atomic(&p, |f| std::io::Write::write_all(f, inj.to_csv().as_bytes()))
            .map_err(|e| e.to_string())?;
        println!("injected IMU errors ({}, seed {}): {}", inj.spec.name, inj.seed, p.display());
    }
    let tol = run.nav.heading_tolerance_rad;
    let v = run.nav.track_min_speed_mps;
    match (out.first_motion, out.ttss_s(tol, v)) {
        (Some(m), Some(t)) => println!(
            "first motion {m}; time to steady state {t:.0} s (paper: heading within 2 deg of the antenna's GNSS track for 10 epochs)"
        ),
        (Some(m), None) => println!("first motion {m}; steady state (paper's definition) not reached"),
        _ => println!("no motion seen"),
    }
    if let Some(t) = out.ttss_imu_track_s(tol, v) {
        println!("time to steady state against the IMU point's track (lever arm x yaw rate removed): {t:.0} s");
    }
    let from = out.steady_from(tol, run.nav.track_min_speed_mps).unwrap_or_default();
    println!("compared from {from} (steady state)");
    if let Some(c) = report::compare(&out.rows, &run.nav.antenna_lever_b_m, &run.recording, from) {
        print_comparison(&c);
    }
    if let Some(s) = report::heading_track_std_rad(&out, from, 5.0) {
        println!("heading minus GNSS track above 5 m/s: std {:.3} deg", s.to_degrees());
    }
    print_calibration(&out, &run.nav);
    Ok(())
}

/// The self-calibration convergence table (`[estimate]` and the extra lever-arm and odometer blocks).
fn print_calibration(out: &report::RunOutput, nav: &gins::nav::NavConfig) {
    let times: Vec<_> = out.rows.iter().map(|r| r.time).collect();
    let summary = gins::eval::calibration::summarise(&times, &out.calibration, nav);
    if summary.is_empty() {
        return;
    }
    println!(
        "self-calibration (file units; settled: from the parameter's first epoch until it stays within 2 final \
         sigmas of its final value):"
    );
    print!("{}", gins::eval::calibration::table(&summary));
}

fn cmd_compare(a: &CompareArgs) -> Result<(), String> {
    let cfg = read_config(&a.config)?;
    let run = load_run(&cfg, false)?;
    let path = a.solution.clone().unwrap_or(run.config.output.solution.clone());
    let rows = gins::io::solution::read_solution(&path).map_err(|e| e.to_string())?;
    let from = rows
        .iter()
        .find(|r| r.status == gins::io::FilterStatus::Full)
        .map(|r| r.time)
        .ok_or_else(|| format!("{}: no epoch with the full state set", path.display()))?;
    let c = report::compare(&rows, &run.nav.antenna_lever_b_m, &run.recording, from)
        .ok_or_else(|| "no reference epochs match the solution".to_string())?;
    print_comparison(&c);
    Ok(())
}

/// The values in their first order, each once.
fn unique<T: PartialEq + Copy>(v: &[T]) -> Vec<T> {
    let mut out: Vec<T> = Vec::with_capacity(v.len());
    for &x in v {
        if !out.contains(&x) {
            out.push(x);
        }
    }
    out
}

fn cmd_sweep(a: &SweepArgs) -> Result<(), String> {
    // Everything the options alone decide is checked before the configuration is read.
    let mut cfg = SweepConfig { outage_s: a.length, step_s: a.step, warmup_s: a.warm_up, ..SweepConfig::default() };
    let kind = match a.drift {
        None => ErrorKind::EndError,
        Some(d) => {
            cfg.drift_reference = match d {
                DriftArg::Positions => DriftReference::Position,
                DriftArg::Velocity => DriftReference::Velocity,
                DriftArg::Carrier => DriftReference::CarrierPhase,
            };
            ErrorKind::Drift
        }
    };
    if let Err(e) = cfg.validate() {
        usage_error("sweep", e);
    }
    let states = unique(&a.states);
    let requested = unique(&a.variants);

    let run_cfg = read_config(&a.config)?;
    let run = load_run(&run_cfg, true)?;
    let rec = &run.recording;
    let variants: Vec<Variant> = if requested.is_empty() {
        Variant::ALL.iter().copied().filter(|v| v.available(rec)).collect()
    } else {
        if let Some(v) = requested.iter().find(|v| !v.available(rec)) {
            return Err(format!(
                "variant {} needs {} but {} has none",
                v.slug(),
                if v.satellites() > 0 {
                    "carrier-phase observations (inputs.raw_obs)"
                } else {
                    "wheel speeds (inputs.wheel_speed)"
                },
                a.config.display()
            ));
        }
        requested
    };
    let t0 = rec.sweep_t0().ok_or("no IMU samples, or no GNSS fix after the IMU starts: no T0 for the sweep")?;
    if let Some(sow) = a.first_outage {
        let week = u32::try_from(t0.week()).map_err(|_| format!("T0 {t0} has no GPS week"))?;
        cfg.first_outage =
            Some(ins_core::GpsTime::from_week_sow(week, sow).map_err(|e| format!("--first-outage: {e}"))?);
    }
    let out_dir = a.out.clone().unwrap_or_else(|| {
        run.config
            .output
            .solution
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default()
            .join(format!("sweep-{}", rec.name))
    });
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;

    let bar = progress_bar("sweep (outage windows)", !a.no_progress, None);
    let mut named = Vec::new();
    let t = Instant::now();
    for &n in &states {
        let mut nav_cfg = run.nav.clone();
        nav_cfg.state_set = match n {
            9 => ins_kf::StateSet::Nav9,
            15 => ins_kf::StateSet::Bias15,
            18 => ins_kf::StateSet::ZColumn18,
            _ => ins_kf::StateSet::Scale21,
        };
        let nav = Navigator::new(nav_cfg).map_err(|e| e.to_string())?;
        let mut last = 0;
        let mut on_progress = |p: sweep::SweepProgress| {
            if bar.length().is_none() {
                bar.set_length((p.total * states.len()) as u64);
            }
            bar.inc((p.done - last) as u64);
            last = p.done;
        };
        let res = sweep::sweep_with_progress(rec, nav, t0, &variants, &cfg, &run.policy, &mut on_progress);
        let res = res.inspect_err(|_| bar.finish_and_clear()).map_err(|e| format!("{}: {e}", a.config.display()))?;
        for r in res {
            let name = format!("{} states, {}", n, r.variant.label());
            let stem = format!("{}_{}", n, r.variant.slug());
            let path = out_dir.join(format!("{stem}.csv"));
            std::fs::write(&path, sweep::outages_csv(&r)).map_err(|e| format!("{}: {e}", path.display()))?;
            for (axis, svg) in sweep::plots(&rec.name, &r, kind) {
                let path = out_dir.join(format!("{stem}_{axis}.svg"));
                std::fs::write(&path, svg).map_err(|e| format!("{}: {e}", path.display()))?;
            }
            named.push((name, r));
        }
    }
    bar.finish_and_clear();
    let dt = t.elapsed().as_secs_f64();
    let outages: usize = named.iter().map(|(_, r)| r.outages.len() + r.skipped).sum();
    let first = match cfg.first_outage {
        Some(f) => format!("from {:.3} s of week", f.sow_s()),
        None => format!("from T0 + {} s", cfg.warmup_s),
    };
    let md = sweep::summary_markdown(
        &format!("{}: {} s outages every {} s {first} (T0 = {t0})", rec.name, cfg.outage_s, cfg.step_s),
        &named,
        kind,
    );
    let path = out_dir.join("summary.md");
    std::fs::write(&path, &md).map_err(|e| format!("{}: {e}", path.display()))?;
    let path = out_dir.join("summary.json");
    std::fs::write(&path, sweep::summary_json(&named, kind)).map_err(|e| format!("{}: {e}", path.display()))?;
    print!("{md}");
    println!(
        "\n{outages} outages in {dt:.2} s; per-outage CSV, summary.md, summary.json and SVG plots in {}",
        out_dir.display()
    );
    let empty: Vec<String> = named
        .iter()
        .filter(|(_, r)| r.outages.is_empty())
        .map(|(name, r)| {
            let err = r.first_error.as_deref().map(|e| format!("; first navigator error: {e}")).unwrap_or_default();
            format!("{name}: no outage used of {} ({}{err})", r.skipped, r.skip_reasons.describe())
        })
        .collect();
    if !empty.is_empty() {
        return Err(format!("no result for every variant:\n  {}", empty.join("\n  ")));
    }
    Ok(())
}
