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
in seconds from first motion (Table 11), each next to the paper's figure. The time taken goes to stderr.\n\nWith --recorded: the same tables on the Kingston 2008 drive with a SiIMU01's errors injected into its recorded IMU (the repository's configs/kingston_siimu01.toml, built into the command, or --config), over --seeds realisations in parallel: drifts against the all-satellite carrier-phase displacement and against INSPVA's velocity, 15 and 18 states, every Table 9 variant, attitude against INSPVA and the time to steady state; then the double differences' residuals by elevation and C/N0. Needs the recordings: GINS_DATA must name their directory, else the command refuses (exit 1). Minutes on two cores.")]
    Paper(PaperArgs),
    /// Process a recording: write the solution CSV and print the comparison with the reference
    #[command(long_about = "Process a recording with the settings of CONFIG.\n\n\
Writes the solution to --out or the configuration's output.solution, in each --format: csv (GPS week and seconds \
of week, latitude and longitude in degrees, ellipsoidal height in m, NED velocity in m/s, roll/pitch/heading in \
degrees, their 1-sigma, the filter status and the bias estimates, then each [estimate] parameter and its \
1-sigma, units in the header), pos (RTKLIB), kml, geojson, nmea (GGA + RMC). One row per GNSS fix epoch by \
default; --rate imu writes every IMU epoch (the mechanization between updates), --rate HZ a grid of GPS time, \
--every N every N-th row. Each file is replaced atomically. Prints the navigator's counters, the time to steady \
state in s, and, where CONFIG has a reference, the position difference (RMS and mean north/east/up, p95 \
horizontal, m) and the attitude difference (standard deviation, degrees) from steady state on; with [estimate] \
parameters, a table of their start, final value, sigma, prior and time to settle (until they stay within 2 final \
sigmas), and a warning for each whose sigma shrank by less than 10 % (unobservable).\n\n\
Fails (exit 1) if the navigator never reaches its full state set or rejects most GNSS fixes.")]
    Run(RunArgs),
    /// Compare a solution CSV with the configuration's reference
    #[command(long_about = "Compare a solution CSV (as written by `gins run`) with the reference trajectory of \
CONFIG, from the first epoch with the full state set on.\n\n\
Prints the position difference (RMS and mean north/east/up, p95 horizontal, m) and, if the reference has attitude, \
the attitude difference with the constant mounting offset removed (standard deviation, degrees). Writes nothing.")]
    Compare(CompareArgs),
    /// IMU noise from the recording's static segments (Allan deviation per axis) and the config lines
    #[command(
        long_about = "Estimate the IMU noise of the recording of CONFIG from its static segments.\n\nFinds the stretches where the vehicle is at rest (1 s windows with a mean rate below 1 deg/s, a steady specific force to 0.05 m/s^2 and a GNSS speed below 0.1 m/s; at least 10 s), computes the overlapping Allan deviation of each gyro and accelerometer body axis pooled over them, and reads the white noise (angle random walk in deg/sqrt(h), velocity random walk in (m/s)/sqrt(h), from the -1/2 slope at tau = 1 s) and the bias instability (deg/h, mg: the curve's minimum / 0.664, marked as an upper bound where the curve still falls). Prints the table and the [imu.noise] lines to paste; `imu.noise_from_data = true` uses the same values in a run. Writes nothing.\n\nFails (exit 1) when the recording has no static segment long enough."
    )]
    Noise(NoiseArgs),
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
    /// The generality suite: variants of the shared recordings under minimal configurations, against bounds
    #[command(long_about = "The generality suite: from each shared recording (Kingston 2008 and drive_0708, \
in the directory --data or GINS_DATA names) derive variants and run each with a minimal configuration (files and \
formats, sensor rotation, antenna lever arm, an IMU preset: nothing tuned; configs/minimal/ in the repository): \
moving starts, position-only fixes, a KF-GINS text round trip, the IMU rate halved and its intervals jittered, \
wrong initial headings, 10x wrong IMU noise, a fix bias, a persistent 5 m fix step, an IMU gap, a GNSS gap; and the simulated drives' \
pull-in from a 180 deg heading error.\n\n\
Prints a markdown table to standard output: per variant the seconds from first motion to the first epoch with a \
heading, the time to steady state (s), the 0 SV outage sweep's RMS horizontal end error of the full recording and \
of the variant on their common outages (m, change in %), the share of fixes used, each bound and its measured \
value, pass or FAIL. Derived files go to a temporary directory, removed afterwards.\n\n\
Fails (exit 1) when a variant misses a bound or cannot run, naming them; exit 2 without a data directory.")]
    Suite(SuiteArgs),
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
    /// The tables on the recorded Kingston drive with injected SiIMU01 errors (needs GINS_DATA)
    #[arg(long)]
    recorded: bool,
    /// Injection seeds of the recorded variant: 1 to N, N in [1, 100]
    #[arg(long, value_name = "N", default_value_t = 10, requires = "recorded", value_parser = clap::value_parser!(u64).range(1..=100))]
    seeds: u64,
    /// The recorded variant's configuration instead of the built-in configs/kingston_siimu01.toml (it must
    /// have an [imu.inject] table)
    #[arg(long, value_name = "CONFIG", requires = "recorded")]
    config: Option<PathBuf>,
}

/// A solution file format of `gins run`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum OutFormat {
    /// The gins solution CSV (every field; `gins compare` reads it back)
    Csv,
    /// RTKLIB .pos (llh, GPST, with velocities; Q 2 for the full state set, 5 for 9 states, aligning left out)
    Pos,
    /// KML track and points coloured by filter status (red aligning, yellow 9-state, green full)
    Kml,
    /// GeoJSON (RFC 7946) LineString of the track
    Geojson,
    /// NMEA 0183 GGA and RMC sentences (UTC, GPS - UTC from the leap-second table)
    Nmea,
}

impl OutFormat {
    fn extension(self) -> &'static str {
        match self {
            OutFormat::Csv => "csv",
            OutFormat::Pos => "pos",
            OutFormat::Kml => "kml",
            OutFormat::Geojson => "geojson",
            OutFormat::Nmea => "nmea",
        }
    }
}

/// Which epochs `gins run` writes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum RateArg {
    /// Each GNSS fix epoch.
    Fix,
    /// Each IMU sample.
    Imu,
    /// A grid of GPS time at this rate, Hz.
    Hz(f64),
}
/// The recorded variant's configuration, built into the command so that it runs from anywhere.
const KINGSTON_SIIMU01_TOML: &str = include_str!("../configs/kingston_siimu01.toml");

#[derive(clap::Args)]
struct RunArgs {
    /// The TOML run configuration
    config: PathBuf,
    /// The solution file to write (default: the configuration's output.solution); with several formats, or a
    /// format other than csv, each file is this path with the format's extension (.csv .pos .kml .geojson
    /// .nmea)
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Output formats, comma-separated or repeated: csv, pos, kml, geojson, nmea (default: csv)
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_enum)]
    format: Vec<OutFormat>,
    /// Which epochs to write: `fix` (each GNSS fix epoch, after its update; the default), `imu` (every IMU
    /// sample: the mechanization between updates), or a rate in Hz, in (0, 1000], for the IMU-rate solution
    /// on a grid of GPS time (the first IMU epoch at or after each multiple of 1/HZ s)
    #[arg(long, value_name = "fix|imu|HZ", value_parser = parse_rate)]
    rate: Option<RateArg>,
    /// Write every N-th epoch of --rate fix or --rate imu (N from 1 to 1000000)
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    every: Option<u32>,
}

#[derive(clap::Args)]
struct NoiseArgs {
    /// The TOML run configuration (for its IMU file, sensor rotation and GNSS fixes)
    config: PathBuf,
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
    /// State sets, comma-separated: 9, 15, 18, 21 (15 plus gyro and accelerometer scale factors); 18 and 21
    /// take their extra blocks' priors from the configuration (or its `imu.preset`), which must give them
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
struct SuiteArgs {
    /// The directory of the shared recordings (default: the GINS_DATA environment variable)
    #[arg(long, value_name = "DIR")]
    data: Option<PathBuf>,
    /// Leave out the simulated drives' pull-in
    #[arg(long)]
    no_simulated: bool,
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

fn parse_rate(s: &str) -> Result<RateArg, String> {
    match s.trim() {
        "fix" => Ok(RateArg::Fix),
        "imu" => Ok(RateArg::Imu),
        t => {
            let x = parse_number(t).map_err(|e| format!("{e} (expected fix, imu or a rate in Hz)"))?;
            if x > 0.0 && x <= 1000.0 { Ok(RateArg::Hz(x)) } else { Err(format!("{x} Hz is outside (0, 1000] Hz")) }
        }
    }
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
    let result = match cli.command.unwrap_or(Command::Paper(PaperArgs {
        no_progress: false,
        recorded: false,
        seeds: 10,
        config: None,
    })) {
        Command::Paper(a) => cmd_paper(&a),
        Command::Run(a) => cmd_run(&a),
        Command::Compare(a) => cmd_compare(&a),
        Command::Noise(a) => cmd_noise(&a),
        Command::Sweep(a) => cmd_sweep(&a),
        Command::Suite(a) => cmd_suite(&a),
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
    if a.recorded {
        return cmd_paper_recorded(a);
    }
    let bar = BarProgress(progress_bar("paper tables (outages)", !a.no_progress, Some(0)));
    let report = gins::paper::main_job_with_progress(&bar);
    bar.0.finish_and_clear();
    print!("{}", report?);
    Ok(())
}

/// `gins paper --recorded`: the tables on the injected Kingston drive.
fn cmd_paper_recorded(a: &PaperArgs) -> Result<(), String> {
    let data = std::env::var_os(gins::eval::config::DATA_ENV).filter(|v| !v.is_empty()).ok_or(
        "`gins paper --recorded` reads the Kingston 2008 recording, and GINS_DATA is not set: set it to the \
         directory that holds navinst-kingston2008/ (without --recorded, `gins paper` needs no files)",
    )?;
    let data = PathBuf::from(data);
    if !data.is_dir() {
        return Err(format!("GINS_DATA = {}: not a directory", data.display()));
    }
    let cfg = match &a.config {
        Some(p) => RunConfig::from_file_with_data_dir(p, Some(data)),
        None => {
            RunConfig::from_toml_str(KINGSTON_SIIMU01_TOML, Path::new("configs/kingston_siimu01.toml"), Some(&data))
        }
    }
    .map_err(|e| e.to_string())?;
    if cfg.imu.inject.is_none() {
        return Err(format!(
            "{}: no [imu.inject] table: the recorded variant injects IMU errors",
            cfg.source.display()
        ));
    }
    let mut clean_cfg = cfg.clone();
    clean_cfg.imu.inject = None;
    let t = Instant::now();
    let clean = load::load(&clean_cfg, load::LoadOptions::all()).map_err(|e| e.to_string())?;
    let rc = gins::paper::recorded::RecordedConfig { seeds: (1..=a.seeds).collect(), ..Default::default() };
    let bar = BarProgress(progress_bar("recorded paper tables (outages)", !a.no_progress, Some(0)));
    let runs = gins::paper::recorded::run_recorded(&cfg, &clean, &rc, &bar);
    bar.0.finish_and_clear();
    let runs = runs?;
    let check = gins::paper::recorded::reference_check(&clean.recording, &clean.nav, &rc.sweep)?;
    let mut md = gins::paper::recorded::recorded_report(&clean.recording.name, &runs, &rc, &check);
    let res = gins::paper::recorded::dd_residuals(&clean.recording, &clean.nav.dd);
    md.push_str(&format!(
        "### Double-difference residuals on the recording (1 s, each pair against the other satellites' displacement)\n\n{}",
        gins::paper::recorded::dd_residual_table(&res, clean.nav.dd.sigma_floor_zenith_m)
    ));
    eprintln!("gins: the recorded tables computed in {:.1} s", t.elapsed().as_secs_f64());
    print!("{md}");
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
    if let Some(m) = &run.velocity_latency {
        eprintln!(
            "GNSS velocity latency measured from the positions (velocity against the central difference of the \
             fixes): {:.4} s +- {:.4} s ({} components, residual {:.3} m/s RMS); the velocity updates use it",
            m.latency_s, m.sigma_s, m.samples, m.residual_rms_mps
        );
    }
    if let Some(m) = &run.turn_time_offset {
        eprintln!(
            "IMU time offset measured from the turns (body z rate against the course rate of the fixes): {:.4} s +- \
             {:.4} s ({} intervals, residual {:.2} deg/s RMS); the estimate starts there",
            m.offset_s,
            m.sigma_s,
            m.intervals,
            m.residual_rms_radps.to_degrees()
        );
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

/// The file of each format: `base` itself for a lone csv, `base` with the format's extension otherwise.
fn output_paths(base: &Path, formats: &[OutFormat]) -> Vec<(OutFormat, PathBuf)> {
    formats
        .iter()
        .map(|&f| {
            let p = if formats == [OutFormat::Csv] { base.to_path_buf() } else { base.with_extension(f.extension()) };
            (f, p)
        })
        .collect()
}

/// Write the rows in one format (each writer replaces its file atomically).
fn write_format(
    format: OutFormat,
    path: &Path,
    rows: &[gins::io::SolutionRow],
    name: &str,
) -> Result<(), gins::io::Error> {
    use gins::io::{geojson, kml, nmea, rtklib_pos, solution};
    match format {
        OutFormat::Csv => solution::write_solution(path, rows),
        OutFormat::Pos => rtklib_pos::write_pos(path, rows, &rtklib_pos::PosOptions::default()),
        OutFormat::Kml => kml::write_kml(path, rows, &kml::KmlOptions { name: name.to_string(), ..Default::default() }),
        OutFormat::Geojson => geojson::write_track(path, rows),
        OutFormat::Nmea => nmea::write_nmea(path, rows, &nmea::NmeaOptions::default()),
    }
}

fn cmd_run(a: &RunArgs) -> Result<(), String> {
    // The options alone are checked before anything is read.
    let rate = match (a.rate.unwrap_or(RateArg::Fix), a.every) {
        (RateArg::Hz(hz), Some(n)) => usage_error(
            "run",
            format!(
                "--every {n} with --rate {hz}: give the grid rate alone (--rate {} is every {n}-th)",
                hz / n as f64
            ),
        ),
        (RateArg::Fix, _) => report::OutputRate::FixEpochs,
        (RateArg::Imu, _) => report::OutputRate::Imu,
        (RateArg::Hz(hz), None) => report::OutputRate::Every { step_s: 1.0 / hz },
    };
    let formats = if a.format.is_empty() { vec![OutFormat::Csv] } else { unique(&a.format) };
    // An --out naming one format's file cannot also hold another format's.
    if let Some(out) = &a.out
        && let Some(ext) = out.extension().and_then(|e| e.to_str())
        && let Some(named) = OutFormat::value_variants().iter().find(|f| f.extension() == ext)
        && formats != [*named]
    {
        let asked: Vec<&str> = formats.iter().map(|f| f.extension()).collect();
        usage_error(
            "run",
            format!(
                "--out {} names a .{ext} file but --format is {}: give --out without an extension (each format \
                 gets its own)",
                out.display(),
                asked.join(",")
            ),
        );
    }
    let cfg = read_config(&a.config)?;
    let run = load_run(&cfg, false)?;
    let out_path = a.out.clone().unwrap_or(run.config.output.solution.clone());
    let t = Instant::now();
    let nav = Navigator::new(run.nav.clone()).map_err(|e| e.to_string())?;
    let out = report::run_full_at(&run.recording, nav, &run.policy, rate).map_err(|e| e.to_string())?;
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
    let (rows, calibration): (Vec<gins::io::SolutionRow>, Vec<_>) = match a.every {
        Some(n) if n > 1 => out.rows.iter().zip(&out.calibration).step_by(n as usize).map(|(r, c)| (*r, *c)).unzip(),
        _ => (out.rows.clone(), out.calibration.clone()),
    };
    let navigating = rows.iter().filter(|r| r.status == gins::io::FilterStatus::Full).count();
    for (format, path) in output_paths(&out_path, &formats) {
        match format {
            // The CSV carries every estimated calibration parameter and its sigma.
            OutFormat::Csv => gins::io::solution::write_solution_with_calibration(&path, &rows, &calibration),
            _ => write_format(format, &path, &rows, &run.recording.name),
        }
        .map_err(|e| e.to_string())?;
        println!(
            "solution ({}): {} ({} epochs, {} with the full state set{})",
            format.extension(),
            path.display(),
            rows.len(),
            navigating,
            if navigating < rows.len() { "; the others are marked by their status" } else { "" }
        );
    }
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
    if let Some(t) = out.ttss_reference_s(&run.recording, tol, v) {
        println!(
            "time to steady state against the reference's heading (same test, the reference in place of the track): {t:.0} s"
        );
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

fn cmd_noise(a: &NoiseArgs) -> Result<(), String> {
    let cfg = read_config(&a.config)?;
    let imu = cfg.read_imu().map_err(|e| e.to_string())?;
    let fixes = cfg.read_gnss().map_err(|e| e.to_string())?;
    let est = gins::eval::noise::estimate(&imu.samples, &fixes, &ins_core::allan::StaticCriteria::default())
        .map_err(|e| format!("{}: {e}", cfg.inputs.imu.path.display()))?;
    print!("{}", est.report());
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
    // Each state set's priors for the blocks only it estimates come from the configuration, checked before
    // the data is read: a state set the configuration does not name needs them there too (never a
    // placeholder).
    let priors = states
        .iter()
        .map(|&n| {
            let set = match n {
                9 => gins::eval::config::StateSet::Nine,
                15 => gins::eval::config::StateSet::Fifteen,
                18 => gins::eval::config::StateSet::Eighteen,
                _ => gins::eval::config::StateSet::TwentyOne,
            };
            load::block_priors(&run_cfg, set).map_err(|e| format!("--states {n}: {e}"))
        })
        .collect::<Result<Vec<_>, _>>()?;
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
    for (&n, p) in states.iter().zip(&priors) {
        let mut nav_cfg = run.nav.clone();
        nav_cfg.imu.gyro_z_column = ins_kf::ErrorModel::random_constant(p.gyro_z_column);
        nav_cfg.imu.gyro_scale = ins_kf::ErrorModel::random_constant(p.gyro_scale);
        nav_cfg.imu.accel_scale = ins_kf::ErrorModel::random_constant(p.accel_scale);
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

fn cmd_suite(a: &SuiteArgs) -> Result<(), String> {
    use gins::eval::suite::{self, Source, SuiteOptions};
    let Some(data) = a.data.clone().or_else(|| std::env::var_os("GINS_DATA").map(PathBuf::from)) else {
        usage_error("suite", "no data directory: give --data DIR or set GINS_DATA")
    };
    if !data.is_dir() {
        return Err(format!("--data {}: not a directory (the shared recordings)", data.display()));
    }
    let work = std::env::temp_dir().join(format!("gins-suite-{}", std::process::id()));
    let opts = SuiteOptions { data_dir: data, work_dir: work.clone(), sources: Source::ALL.to_vec() };
    let t = Instant::now();
    let rows = suite::run_suite(&opts);
    // The derived files are scratch: removed whatever happened.
    let _ = std::fs::remove_dir_all(&work);
    let mut rows = rows.map_err(|e| e.to_string())?;
    if !a.no_simulated {
        rows.extend(gins::paper::suite_pull_in(&gins::paper::PaperConfig::default(), &[std::f64::consts::PI])?);
    }
    print!("{}", suite::table_markdown(&rows));
    eprintln!("suite: {} variants in {:.1} s", rows.len(), t.elapsed().as_secs_f64());
    let missed: Vec<String> =
        rows.iter().filter(|r| !r.passed()).map(|r| format!("{} / {}", r.recording, r.variant)).collect();
    if !missed.is_empty() {
        return Err(format!(
            "{} of {} variants missed a bound or failed: {}",
            missed.len(),
            rows.len(),
            missed.join(", ")
        ));
    }
    Ok(())
}
