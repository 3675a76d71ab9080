//! The generality suite: does gins work on a recording nobody tuned it for, and on what a user's recording
//! may differ in? From each shared recording (Kingston 2008, drive_0708) the suite derives variants and runs
//! each with a **minimal configuration**: the files and their formats, the sensor-to-body rotation, the
//! antenna lever arm and an IMU preset by name, nothing else ([`minimal_config_text`]; no tuned noise, no
//! time offset, no measurement switches beyond the GNSS the files carry, no alignment thresholds), with one
//! switch: the noise adapts to the innovations (a preset is a class's figures, not the unit's; without the
//! adaptation the consumer-MEMS preset starves the filter on drive_0708 and the run fails). Every
//! variant is compared with the full recording under the same configuration and checked against a bound:
//!
//! | variant | what changes | bound |
//! |---|---|---|
//! | moving start | the recording cut to begin at a fix above 5 m/s (three points) | aligned within 15 s; 0 SV sweep on the common outages within 10 % |
//! | position only | the fixes written as 7-column KF-GINS text (no velocity) and read back | aligns; sweep within 10 % |
//! | KF-GINS text | IMU and fixes (with velocity) written as KF-GINS text and read back | sweep within 2 % |
//! | IMU rate halved | increments summed pairwise (100 -> 50 Hz, 10 -> 5 Hz): exact | increments conserved; sweep within 15 % |
//! | IMU intervals jittered | every time tag moved by up to 15 % of the interval (intervals +-30 %), increments re-integrated from the piecewise-constant rates | increments conserved; sweep within 15 % |
//! | heading wrong | the initial heading given 90 deg and 180 deg off | steady state within 30 s of first motion |
//! | noise 10x | the preset's angle and velocity random walks 10x smaller / larger | at least 90 % of fixes used; sweep at most 1.3x |
//! | fix bias | 20 s of fixes 30 m north, mid-drive | the solution moves at most 2 m, the heading 1 deg |
//! | fix step | every fix 5 m north from mid-drive on (a receiver re-converging) | from 60 s after, the solution within 1 m of 5 m from the clean run's |
//! | IMU gap | 2 s of IMU samples removed, mid-drive | the gap reported; no row before it lost; full navigation again within 30 s |
//! | GNSS gap | 20 s of fixes removed | no row lost; within 1 m of the clean run 10 s after the gap |
//!
//! The sweep is the protocol's (`docs/sweep-protocol.md`: 10 s outages, 1 s step, first outage at T0 +
//! 120 s), 0 SV, 15 states; "common outages" are the outage starts both runs have. Derived files go to a
//! work directory the caller gives (a temporary one), never beside the recordings. Variants run in
//! parallel on rayon's pool (each sweep is parallel too).
//!
//! The simulated drives' pull-in (the paper's Table 11 from a 180 deg heading error) is gins-paper's
//! part of the suite; it returns [`SuiteRow`]s too.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use ins_core::{GpsTime, ImuSample};
use nalgebra::Vector3;
use rayon::prelude::*;

use crate::config::RunConfig;
use crate::faults;
use crate::load::{self, LoadOptions, LoadedRun};
use crate::report::{self, RunOutput};
use crate::stats::{ErrorKind, OutageResult, SweepSummary};
use crate::sweep::{self, SweepConfig, Variant};
use gins_io::FilterStatus;
use gins_io::kfgins::{self, GnssColumns};
use gins_nav::{HeadingInit, MeasurementKind, NavConfig, Navigator, Policy, Recording, nearest};

/// One of the shared recordings the suite derives its variants from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Source {
    /// NavINST Kingston 2008: HG1700-class IMU at 10 Hz, GPS-only fixes at 1 Hz, INSPVA reference.
    Kingston,
    /// rtklibexplorer drive_0708: consumer MEMS IMU at 100 Hz, u-blox RTK fixes at 4 Hz.
    Drive0708,
}

impl Source {
    /// Both recordings.
    pub const ALL: [Source; 2] = [Source::Kingston, Source::Drive0708];

    /// The short name used in the table.
    pub fn name(self) -> &'static str {
        match self {
            Source::Kingston => "kingston",
            Source::Drive0708 => "drive_0708",
        }
    }

    fn info(self) -> SourceInfo {
        match self {
            Source::Kingston => SourceInfo {
                comment: "# Sensor axes right-forward-up onto body forward-right-down.",
                gps_week: Some(1485),
                week_comment: "# Format facts: the CSVs carry seconds of week only (week 1485), and BESTGPSPOS heights are\n\
                               # above mean sea level; the geoid is 34.1 m below the ellipsoid at Kingston (see\n\
                               # configs/kingston.toml).",
                geoid_undulation_m: -34.1,
                inputs: "imu = { path = \"${GINS_DATA}/navinst-kingston2008/csv/imu_10hz.csv\", format = \"kingston-csv\" }\n\
                         gnss = { path = \"${GINS_DATA}/navinst-kingston2008/csv/bestgpspos_1hz.csv\", format = \"kingston-bestgpspos\", heights = \"msl\" }\n\
                         gnss_velocity = { path = \"${GINS_DATA}/navinst-kingston2008/csv/bestgpsvel_1hz.csv\", format = \"kingston-bestgpsvel\" }",
                reference: "reference = { path = \"${GINS_DATA}/navinst-kingston2008/csv/inspva_ref_1hz.csv\", format = \"kingston-inspva\", heights = \"ellipsoid\" }",
                rotation_deg: [180.0, 0.0, 90.0],
                preset: "hg1700",
                noise_from_data: false,
                lever_arm_m: [0.0, 0.0, 0.0],
            },
            Source::Drive0708 => SourceInfo {
                comment: "# The author's sensor-to-body rotation (see configs/drive_0708.toml).",
                gps_week: None,
                week_comment: "# Format fact: the .pos heights are above mean sea level (N = -17 m, see configs/drive_0708.toml).",
                geoid_undulation_m: -17.0,
                inputs: "imu = { path = \"${GINS_DATA}/rtklibexplorer-gnss-imu/drive_0708/imu_1934_raw_gpst.csv\", format = \"drive0708-gpst\" }\n\
                         gnss = { path = \"${GINS_DATA}/rtklibexplorer-gnss-imu/drive_0708/gnss_1934_sf.pos\", format = \"rtklib-pos\", heights = \"msl\" }",
                reference: "reference = { path = \"${GINS_DATA}/rtklibexplorer-gnss-imu/drive_0708/gnss_1934_sf.pos\", format = \"rtklib-pos\", heights = \"msl\" }",
                rotation_deg: [180.0, -6.79, 185.35],
                preset: "consumer-mems",
                noise_from_data: true,
                lever_arm_m: [0.0, -0.05, 0.0],
            },
        }
    }
}

/// What a minimal configuration of a recording says.
struct SourceInfo {
    comment: &'static str,
    gps_week: Option<u32>,
    week_comment: &'static str,
    geoid_undulation_m: f64,
    inputs: &'static str,
    reference: &'static str,
    rotation_deg: [f64; 3],
    preset: &'static str,
    /// Measure the white noise on the recording's static segments (`imu.noise_from_data`): for a preset
    /// that is a class, not a product (consumer MEMS: one unit can be far off its class).
    noise_from_data: bool,
    lever_arm_m: [f64; 3],
}

/// A TOML string literal of a path (quotes and backslashes escaped).
fn toml_path(p: &Path) -> String {
    format!("\"{}\"", p.display().to_string().replace('\\', "\\\\").replace('"', "\\\""))
}

fn config_text(
    src: Source,
    name: &str,
    gps_week: Option<u32>,
    inputs: &str,
    rotation_comment: &str,
    rotation_deg: [f64; 3],
    velocity: bool,
) -> String {
    let i = src.info();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# The {} recording with the least a new user knows: the files and their formats, the sensor axes, the\n\
         # antenna lever arm and the IMU class. No tuned noise, no time offset, no measurement models beyond the\n\
         # GNSS the files carry, no alignment thresholds. The generality suite (`gins suite`) runs it and its\n\
         # variants; configs/{}.toml is the tuned configuration, with every value's source.\n",
        src.name(),
        src.name()
    );
    let _ = writeln!(s, "name = \"{name}\"\n\n[inputs]\n{}", i.week_comment);
    if let Some(w) = gps_week {
        let _ = writeln!(s, "gps_week = {w}");
    }
    let _ = writeln!(s, "geoid_undulation_m = {:?}\n{inputs}", i.geoid_undulation_m);
    let _ = writeln!(s, "# For the comparison only (the filter does not use it).\n{}\n", i.reference);
    let [r, p, y] = rotation_deg;
    let _ = writeln!(
        s,
        "[imu]\n{rotation_comment}\nsensor_to_body = {{ roll_deg = {r:?}, pitch_deg = {p:?}, yaw_deg = {y:?} }}\n\
         preset = \"{}\"",
        i.preset
    );
    if i.noise_from_data {
        let _ = writeln!(
            s,
            "# A class, not this unit: the white noise measured on the recording's static segments (`gins noise`).\n\
             noise_from_data = true"
        );
    }
    let _ = writeln!(s);
    let [x, yy, z] = i.lever_arm_m;
    let _ = writeln!(s, "[gnss]\nantenna_lever_arm_m = [{x:?}, {yy:?}, {z:?}]\n");
    let _ = writeln!(
        s,
        "[filter]\nstates = 15\n# The preset is a class's figures, not this unit's: let the innovations adapt the noise (without it a\n\
         # unit noisier than its class starves the filter of fixes, and the run fails).\nrobust = {{ adapt_noise = true }}\n"
    );
    let _ = writeln!(s, "[measurements]\nposition = true\nvelocity = {velocity}\n");
    let _ = writeln!(s, "[alignment]\nmode = \"nine-first\"\n");
    let _ = write!(s, "[output]\nsolution = \"../../target/gins-out/{}_minimal_solution.csv\"\n", src.name());
    s
}

/// The minimal configuration of a recording (the text of `configs/minimal/NAME.toml` in the repository),
/// with `${GINS_DATA}` paths.
pub fn minimal_config_text(src: Source) -> String {
    let i = src.info();
    config_text(src, &format!("{}-minimal", src.name()), i.gps_week, i.inputs, i.comment, i.rotation_deg, true)
}

/// A derived configuration: the same recording's reference, preset and lever arm, with KF-GINS files
/// in the body frame (identity rotation).
fn kfgins_config_text(src: Source, tag: &str, week: u32, imu: &Path, gnss: &Path, velocity: bool) -> String {
    let inputs = format!(
        "imu = {{ path = {}, format = \"kf-gins\" }}\ngnss = {{ path = {}, format = \"kf-gins\", heights = \"ellipsoid\" }}",
        toml_path(imu),
        toml_path(gnss)
    );
    let c = "# The suite wrote the increments in the body frame.";
    config_text(src, &format!("{}-{tag}", src.name()), Some(week), &inputs, c, [0.0; 3], velocity)
}

/// One bound of a variant.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// What is bounded ("aligned after the cut", "sweep change").
    pub what: &'static str,
    /// The measured value (infinite when it never happened: never aligned, never reached steady state).
    pub value: f64,
    /// The bound.
    pub limit: f64,
    /// Whether the value must be at least the bound (else at most).
    pub at_least: bool,
    /// The unit both are in, as printed ("s", "%", "m", "deg", "x").
    pub unit: &'static str,
}

impl Check {
    fn at_most(what: &'static str, value: f64, limit: f64, unit: &'static str) -> Self {
        Self { what, value, limit, at_least: false, unit }
    }

    fn at_least(what: &'static str, value: f64, limit: f64, unit: &'static str) -> Self {
        Self { what, value, limit, at_least: true, unit }
    }

    /// Whether the bound holds (a NaN never does).
    pub fn passed(&self) -> bool {
        if self.at_least { self.value >= self.limit } else { self.value <= self.limit }
    }

    /// "what <= limit unit".
    pub fn bound_text(&self) -> String {
        format!("{} {} {}", self.what, if self.at_least { ">=" } else { "<=" }, fmt_value(self.limit, self.unit))
    }
}

fn fmt_value(v: f64, unit: &str) -> String {
    if v.is_infinite() {
        return "never".into();
    }
    match unit {
        "" => return format!("{v:.0}"),
        "relative" => return format!("{v:.0e}"),
        _ => {}
    }
    let digits = if v.abs() >= 100.0 || unit == "s" {
        0
    } else if v.abs() >= 10.0 {
        1
    } else {
        2
    };
    format!("{v:.digits$} {unit}")
}

/// The 0 SV sweep of a variant against the full recording's on their common outages.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepComparison {
    /// Common outages.
    pub outages: usize,
    /// The full recording's RMS horizontal end error on them, m.
    pub full_rms_h_m: f64,
    /// The variant's, m.
    pub variant_rms_h_m: f64,
}

impl SweepComparison {
    /// `variant / full - 1`, %.
    pub fn change_pct(&self) -> f64 {
        100.0 * (self.variant_rms_h_m / self.full_rms_h_m - 1.0)
    }
}

/// One row of the suite's table.
#[derive(Clone, Debug, PartialEq)]
pub struct SuiteRow {
    /// The recording (or "simulated").
    pub recording: String,
    /// The variant.
    pub variant: String,
    /// Seconds from first motion (or from the first fix, if later: a moving start) to the first epoch with
    /// a heading; `None` when the run never aligned or does not say.
    pub aligned_s: Option<f64>,
    /// Time to steady state, the paper's definition (INS heading within 2 deg of the GNSS track for 10
    /// epochs), s from first motion.
    pub ttss_s: Option<f64>,
    /// The same test against the reference's heading where the reference has attitude
    /// ([`RunOutput::ttss_reference_s`]).
    pub ttss_reference_s: Option<f64>,
    /// The sweep against the full recording's.
    pub sweep: Option<SweepComparison>,
    /// Share of the position fixes offered that the filter used (applied or down-weighted).
    pub fixes_used: Option<f64>,
    /// The bounds.
    pub checks: Vec<Check>,
    /// Why the variant could not be run at all (a navigator or input error).
    pub error: Option<String>,
}

impl SuiteRow {
    /// A row with nothing measured yet.
    pub fn new(recording: &str, variant: impl Into<String>) -> Self {
        Self {
            recording: recording.into(),
            variant: variant.into(),
            aligned_s: None,
            ttss_s: None,
            ttss_reference_s: None,
            sweep: None,
            fixes_used: None,
            checks: Vec::new(),
            error: None,
        }
    }

    /// A row for a variant that failed to run.
    pub fn failed(recording: &str, variant: impl Into<String>, error: String) -> Self {
        Self { error: Some(error), ..Self::new(recording, variant) }
    }

    /// Add a bound `value <= limit`.
    pub fn check_at_most(&mut self, what: &'static str, value: f64, limit: f64, unit: &'static str) {
        self.checks.push(Check::at_most(what, value, limit, unit));
    }

    /// Add a bound `value >= limit`.
    pub fn check_at_least(&mut self, what: &'static str, value: f64, limit: f64, unit: &'static str) {
        self.checks.push(Check::at_least(what, value, limit, unit));
    }

    /// The check named `what`.
    pub fn check(&self, what: &str) -> Option<&Check> {
        self.checks.iter().find(|c| c.what == what)
    }

    /// Whether the variant ran and every bound holds.
    pub fn passed(&self) -> bool {
        self.error.is_none() && self.checks.iter().all(Check::passed)
    }
}

/// The suite's table (markdown), with a closing line counting the bounds missed.
pub fn table_markdown(rows: &[SuiteRow]) -> String {
    let mut s = String::from(
        "| recording | variant | aligned at (s after first motion) | TTSS (s): track / reference | 0 SV sweep RMS horizontal: full -> variant (common outages) | fixes used | bound | measured | result |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    let opt = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.0}"));
    for r in rows {
        let sweep = r.sweep.map_or("-".to_string(), |c| {
            format!("{:.3} -> {:.3} m ({:+.1} %, {})", c.full_rms_h_m, c.variant_rms_h_m, c.change_pct(), c.outages)
        });
        let used = r.fixes_used.map_or("-".to_string(), |u| format!("{:.1} %", 100.0 * u));
        let bound: Vec<String> = r.checks.iter().map(Check::bound_text).collect();
        let measured: Vec<String> = r
            .checks
            .iter()
            .map(|c| format!("{}{}", fmt_value(c.value, c.unit), if c.passed() { "" } else { " (missed)" }))
            .collect();
        let (bound, measured, result) = match &r.error {
            Some(e) => ("-".to_string(), e.replace('|', "/").replace('\n', " "), "FAIL"),
            None => (bound.join("; "), measured.join("; "), if r.passed() { "pass" } else { "FAIL" }),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} / {} | {sweep} | {used} | {bound} | {measured} | {result} |",
            r.recording,
            r.variant,
            opt(r.aligned_s),
            opt(r.ttss_s),
            opt(r.ttss_reference_s)
        );
    }
    let checks: usize = rows.iter().map(|r| r.checks.len()).sum();
    let missed: usize = rows.iter().map(|r| r.checks.iter().filter(|c| !c.passed()).count()).sum();
    let errors = rows.iter().filter(|r| r.error.is_some()).count();
    let _ = writeln!(s, "\n{} variants, {checks} bounds: {missed} missed, {errors} variants failed to run", rows.len());
    s
}

/// Where the suite reads and writes.
#[derive(Clone, Debug)]
pub struct SuiteOptions {
    /// The directory holding the shared recordings (what `${GINS_DATA}` stands for).
    pub data_dir: PathBuf,
    /// Where the configurations and derived files are written (created; the caller removes it).
    pub work_dir: PathBuf,
    /// The recordings to derive from.
    pub sources: Vec<Source>,
}

/// Why the suite could not start.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SuiteError {
    /// The work directory could not be made or written.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
    /// A recording's minimal configuration or its inputs could not be read, or its full run failed.
    #[error("{recording}: {reason}")]
    Recording {
        /// The recording.
        recording: &'static str,
        /// What went wrong.
        reason: String,
    },
}

/// The full recording under its minimal configuration: the run and sweep every variant is compared with.
struct Base {
    src: Source,
    run: LoadedRun,
    out: RunOutput,
    sweep: Vec<OutageResult>,
    /// Where the faults go: the middle of the drive after first motion.
    mid: GpsTime,
    /// The heading at the first fix, rad: the reference's where it has attitude, else the GNSS track at
    /// first motion (the car starts straight).
    initial_heading_rad: f64,
}

/// The protocol's sweep settings.
fn sweep_cfg() -> SweepConfig {
    SweepConfig::default()
}

fn err(src: Source, reason: impl std::fmt::Display) -> SuiteError {
    SuiteError::Recording { recording: src.name(), reason: reason.to_string() }
}

fn write_file(path: &Path, text: &str) -> Result<(), SuiteError> {
    std::fs::write(path, text).map_err(|source| SuiteError::Io { path: path.to_path_buf(), source })
}

/// Read a configuration written into the work directory and its inputs.
fn load_config(path: &Path, data_dir: &Path) -> Result<LoadedRun, String> {
    let cfg = RunConfig::from_file_with_data_dir(path, Some(data_dir.to_path_buf())).map_err(|e| e.to_string())?;
    load::load(&cfg, LoadOptions { carrier: false, wheel: false }).map_err(|e| e.to_string())
}

fn run(rec: &Recording, nav: &NavConfig, policy: &Policy) -> Result<RunOutput, String> {
    let n = Navigator::new(nav.clone()).map_err(|e| e.to_string())?;
    report::run_full(rec, n, policy).map_err(|e| e.to_string())
}

fn run_sweep(rec: &Recording, nav: &NavConfig, policy: &Policy) -> Result<Vec<OutageResult>, String> {
    let t0 = rec.sweep_t0().ok_or("no T0 for the sweep (no fix after the IMU starts)")?;
    let n = Navigator::new(nav.clone()).map_err(|e| e.to_string())?;
    let mut r =
        sweep::sweep_with_policy(rec, n, t0, &[Variant::Sv0], &sweep_cfg(), policy).map_err(|e| e.to_string())?;
    Ok(r.remove(0).outages)
}

/// The GNSS speed at a fix (its own velocity, or the separate velocity at its time), m/s.
fn speed_at(rec: &Recording, t: GpsTime) -> Option<f64> {
    nearest(&rec.fixes, t, |f| f.time, 1e-3)
        .and_then(|f| f.vel_ned_mps)
        .or_else(|| nearest(&rec.velocities, t, |v| v.time, 1e-3).map(|v| v.vel_ned_mps))
        .map(|v| v.xy().norm())
}

fn load_base(src: Source, opts: &SuiteOptions) -> Result<Base, SuiteError> {
    let path = opts.work_dir.join(format!("{}_minimal.toml", src.name()));
    write_file(&path, &minimal_config_text(src))?;
    let run = load_config(&path, &opts.data_dir).map_err(|e| err(src, e))?;
    let out = self::run(&run.recording, &run.nav, &run.policy).map_err(|e| err(src, e))?;
    out.check().map_err(|e| err(src, format!("the full recording's run: {e}")))?;
    let sweep = run_sweep(&run.recording, &run.nav, &run.policy).map_err(|e| err(src, e))?;
    let rec = &run.recording;
    let motion = out.first_motion.ok_or_else(|| err(src, "no motion in the full recording"))?;
    let end = rec.imu.last().map(|s| s.t_end).unwrap_or(motion);
    let mid = motion.add_seconds(0.5 * end.seconds_since(motion)).floor_second();
    let first_fix = rec.fixes.first().map(|f| f.time).unwrap_or(motion);
    let reference = rec.reference_at(first_fix).map(|r| r.euler.heading_rad).filter(|h| h.is_finite());
    let track = out.headings.iter().find(|h| h.time >= motion).map(|h| h.track_rad);
    let initial_heading_rad =
        reference.or(track).ok_or_else(|| err(src, "no heading at the start (no reference attitude, no track)"))?;
    Ok(Base { src, run, out, sweep, mid, initial_heading_rad })
}

/// The outages both sweeps have, as a comparison.
fn compare_sweeps(full: &[OutageResult], variant: &[OutageResult]) -> Option<SweepComparison> {
    let key = |o: &OutageResult| (o.start_sow_s * 1e3).round() as i64;
    let mut a = Vec::new();
    let mut b = Vec::new();
    for o in variant {
        if let Ok(k) = full.binary_search_by_key(&key(o), key) {
            a.push(full[k]);
            b.push(*o);
        }
    }
    if a.is_empty() {
        return None;
    }
    let h = |v: &[OutageResult]| SweepSummary::from_outages(v, 0, ErrorKind::EndError).rms_horizontal_m;
    Some(SweepComparison { outages: a.len(), full_rms_h_m: h(&a), variant_rms_h_m: h(&b) })
}

/// The first epoch with a heading (a row no longer aligning), s after first motion or after `start`,
/// whichever is later (`start`: the first fix of a recording that starts moving).
pub fn aligned_s(out: &RunOutput, start: GpsTime) -> Option<f64> {
    let from = out.first_motion.map_or(start, |m| m.max(start));
    let t = out.rows.iter().find(|r| r.status != FilterStatus::Aligning)?.time;
    Some(t.seconds_since(from).max(0.0))
}

/// The share of the position fixes offered that the filter used (applied or down-weighted).
pub fn fixes_used(out: &RunOutput) -> Option<f64> {
    let p = out.counters.kind(MeasurementKind::Position);
    (p.offered > 0).then(|| p.used() as f64 / p.offered as f64)
}

/// What every variant fills in from its run.
fn measured_row(base: &Base, variant: impl Into<String>, out: &RunOutput, start: GpsTime) -> SuiteRow {
    let tol = base.run.nav.heading_tolerance_rad;
    let v = base.run.nav.track_min_speed_mps;
    SuiteRow {
        aligned_s: aligned_s(out, start),
        ttss_s: out.ttss_s(tol, v),
        ttss_reference_s: out.ttss_reference_s(&base.run.recording, tol, v),
        fixes_used: fixes_used(out),
        ..SuiteRow::new(base.src.name(), variant)
    }
}

/// Sum of all increments (delta-theta, delta-v) and of the intervals: what a re-sampling must conserve.
fn totals(s: &[ImuSample]) -> (Vector3<f64>, Vector3<f64>, f64) {
    s.iter()
        .fold((Vector3::zeros(), Vector3::zeros(), 0.0), |(a, v, t), x| (a + x.dtheta_rad, v + x.dv_mps, t + x.dt_s))
}

/// The largest relative change of the summed increments and intervals, against the summed magnitudes.
fn conservation_error(a: &[ImuSample], b: &[ImuSample]) -> f64 {
    let (ta, va, da) = totals(a);
    let (tb, vb, db) = totals(b);
    let mag = |s: &[ImuSample]| s.iter().fold((0.0, 0.0), |(x, y), k| (x + k.dtheta_rad.norm(), y + k.dv_mps.norm()));
    let (ma, mv) = mag(a);
    ((ta - tb).norm() / ma).max((va - vb).norm() / mv).max((da - db).abs() / da)
}

/// Pairwise sums of consecutive samples that tile (the second starts where the first ends, to 1 us): half
/// the rate, exactly the same increments over each pair. A sample without a partner (before a gap, the last
/// one) is kept as it is.
pub fn halve_rate(samples: &[ImuSample]) -> Vec<ImuSample> {
    let mut out = Vec::with_capacity(samples.len() / 2 + 1);
    let mut k = 0;
    while k < samples.len() {
        let a = samples[k];
        match samples.get(k + 1).map(|b| a.join(b)) {
            Some(Ok(s)) => {
                out.push(s);
                k += 2;
            }
            _ => {
                out.push(a);
                k += 1;
            }
        }
    }
    out
}

/// A small seeded generator (splitmix64): the jitter is the same on every run.
struct SplitMix(u64);

impl SplitMix {
    /// Uniform in [-1, 1).
    fn next_sym(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// Move every time tag by up to `fraction` of its interval (uniform, seeded), keeping the first start and
/// the last end, and re-integrate: each new increment is the integral over its new interval of the rates the
/// original samples held constant over theirs (the running sums of the increments, interpolated linearly
/// within each original interval). Nothing is counted twice or lost: the new increments add up to the old
/// ones exactly. With `fraction` 0.15 the intervals vary by up to +-30 %. Runs of samples separated by a
/// gap (a start more than 1 us from the previous end) are jittered separately, the gap kept.
pub fn jitter_intervals(samples: &[ImuSample], fraction: f64, seed: u64) -> Vec<ImuSample> {
    let mut rng = SplitMix(seed);
    let mut out = Vec::with_capacity(samples.len());
    let mut start = 0;
    while start < samples.len() {
        let mut end = start + 1;
        while end < samples.len() && samples[end].t_start().seconds_since(samples[end - 1].t_end).abs() < 1e-6 {
            end += 1;
        }
        jitter_run(&samples[start..end], fraction, &mut rng, &mut out);
        start = end;
    }
    out
}

fn jitter_run(run: &[ImuSample], fraction: f64, rng: &mut SplitMix, out: &mut Vec<ImuSample>) {
    let t0 = run[0].t_start();
    // Boundaries (s after t0) and the running sums of the increments at them.
    let mut b = vec![0.0];
    let mut cum = vec![(Vector3::zeros(), Vector3::zeros())];
    for s in run {
        b.push(s.t_end.seconds_since(t0));
        let (a, v) = *cum.last().unwrap_or(&(Vector3::zeros(), Vector3::zeros()));
        cum.push((a + s.dtheta_rad, v + s.dv_mps));
    }
    // The running sums at any time in [0, b_last], by linear interpolation within an original interval.
    let at = |t: f64| {
        let k = b.partition_point(|&x| x <= t).clamp(1, b.len() - 1);
        let w = ((t - b[k - 1]) / (b[k] - b[k - 1])).clamp(0.0, 1.0);
        let (a0, v0) = cum[k - 1];
        let (a1, v1) = cum[k];
        (a0 + (a1 - a0) * w, v0 + (v1 - v0) * w)
    };
    let n = run.len();
    // New boundaries: each interior one moved by up to `fraction` of the shorter interval beside it, so
    // they stay in order; rounded to the nanosecond (the time tags' resolution).
    let mut nb: Vec<f64> = Vec::with_capacity(n + 1);
    nb.push(0.0);
    for k in 1..n {
        let room = (b[k] - b[k - 1]).min(b[k + 1] - b[k]);
        nb.push(((b[k] + fraction * room * rng.next_sym()) * 1e9).round() * 1e-9);
    }
    nb.push(b[n]);
    let mut prev = at(0.0);
    for k in 1..=n {
        let (t_end, now) = if k == n { (run[n - 1].t_end, cum[n]) } else { (t0.add_seconds(nb[k]), at(nb[k])) };
        let dt = t_end.seconds_since(if k == 1 { t0 } else { t0.add_seconds(nb[k - 1]) });
        let s = ImuSample::new(t_end, dt, now.0 - prev.0, now.1 - prev.1);
        match s {
            Ok(s) => out.push(s),
            // An interval the mechanization refuses (it cannot happen for a valid stream jittered by under
            // half): keep the original sample instead.
            Err(_) => out.push(run[k - 1]),
        }
        prev = now;
    }
}

/// A variant's recipe.
#[derive(Clone, Copy, Debug)]
enum Spec {
    MovingStart(GpsTime),
    PositionOnly,
    KfGinsText,
    HalfRate,
    Jitter,
    HeadingWrong(f64),
    Noise(f64),
    FixBias,
    FixStep,
    ImuGap,
    GnssGap,
}

impl Spec {
    fn label(self, base: &Base) -> String {
        match self {
            Spec::MovingStart(t) => {
                let s = base.run.recording.fixes.first().map_or(0.0, |f| t.seconds_since(f.time));
                let v = speed_at(&base.run.recording, t).unwrap_or(f64::NAN);
                format!("moving start at {s:.0} s ({v:.1} m/s)")
            }
            Spec::PositionOnly => "position only (KF-GINS 7 columns)".into(),
            Spec::KfGinsText => "written as KF-GINS text, read back".into(),
            Spec::HalfRate => {
                let hz = base.run.recording.imu.len() as f64
                    / base.run.recording.imu.iter().map(|s| s.dt_s).sum::<f64>().max(1e-9);
                format!("IMU {:.0} -> {:.0} Hz (pairwise sums)", hz, hz / 2.0)
            }
            Spec::Jitter => "IMU intervals jittered +-30 %".into(),
            Spec::HeadingWrong(d) => format!("initial heading {d:+.0} deg wrong"),
            Spec::Noise(f) if f < 1.0 => format!("IMU noise {:.0}x optimistic", 1.0 / f),
            Spec::Noise(f) => format!("IMU noise {f:.0}x pessimistic"),
            Spec::FixBias => "fixes 30 m off for 20 s".into(),
            Spec::FixStep => "a persistent 5 m step in the fixes".into(),
            Spec::ImuGap => "2 s IMU gap".into(),
            Spec::GnssGap => "20 s GNSS gap".into(),
        }
    }
}

/// The moving-start cut points: the first fix above 5 m/s at or after 20, 40 and 60 % of the time from
/// first motion to the last start that leaves the sweep its warm-up and 60 outages.
fn cut_points(base: &Base) -> Vec<GpsTime> {
    let rec = &base.run.recording;
    let Some(motion) = base.out.first_motion else { return Vec::new() };
    let Some(end) = rec.imu.last().map(|s| s.t_end) else { return Vec::new() };
    let span = end.seconds_since(motion) - sweep_cfg().warmup_s - 70.0;
    let mut out: Vec<GpsTime> = Vec::new();
    for frac in [0.2, 0.4, 0.6] {
        let from = motion.add_seconds(frac * span);
        let t = rec.fixes.iter().map(|f| f.time).find(|&t| t >= from && speed_at(rec, t).is_some_and(|v| v > 5.0));
        if let Some(t) = t.filter(|t| !out.contains(t)) {
            out.push(t);
        }
    }
    out
}

/// The work directory of one variant.
fn variant_dir(opts: &SuiteOptions, src: Source, tag: &str) -> Result<PathBuf, String> {
    let d = opts.work_dir.join(format!("{}_{tag}", src.name()));
    std::fs::create_dir_all(&d).map_err(|e| format!("{}: {e}", d.display()))?;
    Ok(d)
}

/// The fixes with the separate GNSS velocities folded in (nearest within 1 ms, with the recording's
/// velocity sigma), for a format that holds both in one line.
fn fixes_with_velocity(rec: &Recording) -> Vec<gins_nav::GnssFix> {
    rec.fixes
        .iter()
        .map(|f| {
            let mut f = *f;
            if f.vel_ned_mps.is_none()
                && let Some(v) = nearest(&rec.velocities, f.time, |v| v.time, 1e-3)
            {
                f.vel_ned_mps = Some(v.vel_ned_mps);
                f.sigma_vel_ned_mps = Some(Vector3::repeat(rec.velocity_sigma_mps));
            }
            if f.vel_ned_mps.is_some() && f.sigma_vel_ned_mps.is_none() {
                f.sigma_vel_ned_mps = Some(Vector3::repeat(rec.velocity_sigma_mps));
            }
            f
        })
        .collect()
}

/// Write the recording's IMU and fixes as KF-GINS text and load them back with a derived configuration.
fn kfgins_round_trip(base: &Base, opts: &SuiteOptions, tag: &str, columns: GnssColumns) -> Result<LoadedRun, String> {
    let rec = &base.run.recording;
    let dir = variant_dir(opts, base.src, tag)?;
    let (imu, gnss) = (dir.join("imu.txt"), dir.join("gnss.txt"));
    kfgins::write_imu(&imu, &rec.imu).map_err(|e| e.to_string())?;
    kfgins::write_gnss(&gnss, &fixes_with_velocity(rec), columns).map_err(|e| e.to_string())?;
    let week = rec.fixes.first().and_then(|f| u32::try_from(f.time.week()).ok()).ok_or("no fixes")?;
    let velocity = columns == GnssColumns::WithVelocity;
    let path = dir.join("run.toml");
    std::fs::write(&path, kfgins_config_text(base.src, tag, week, &imu, &gnss, velocity))
        .map_err(|e| format!("{}: {e}", path.display()))?;
    load_config(&path, &opts.data_dir)
}

fn add_sweep(row: &mut SuiteRow, base: &Base, rec: &Recording, nav: &NavConfig, policy: &Policy) -> Result<(), String> {
    let outages = run_sweep(rec, nav, policy)?;
    row.sweep = compare_sweeps(&base.sweep, &outages);
    Ok(())
}

fn evaluate(base: &Base, spec: Spec, opts: &SuiteOptions) -> SuiteRow {
    let label = spec.label(base);
    match evaluate_inner(base, spec, opts, &label) {
        Ok(r) => r,
        Err(e) => SuiteRow::failed(base.src.name(), label, e),
    }
}

fn evaluate_inner(base: &Base, spec: Spec, opts: &SuiteOptions, label: &str) -> Result<SuiteRow, String> {
    let b = &base.run;
    let first_fix = b.recording.fixes.first().map(|f| f.time).ok_or("no fixes")?;
    let sweep_change = |row: &SuiteRow| row.sweep.map_or(f64::INFINITY, |c| c.change_pct().abs());
    match spec {
        Spec::MovingStart(t) => {
            let mut rec = b.recording.clone();
            // The IMU from one second before the first fix (a logger switched on while driving).
            let imu_from = t.add_seconds(-1.0);
            rec.imu.retain(|s| s.t_start() >= imu_from);
            rec.fixes.retain(|f| f.time >= t);
            rec.velocities.retain(|v| v.time >= t);
            let out = run(&rec, &b.nav, &b.policy)?;
            let mut row = measured_row(base, label, &out, t);
            add_sweep(&mut row, base, &rec, &b.nav, &b.policy)?;
            row.check_at_most("aligned after the first fix", row.aligned_s.unwrap_or(f64::INFINITY), 15.0, "s");
            row.check_at_most("sweep change", sweep_change(&row), 10.0, "%");
            Ok(row)
        }
        Spec::PositionOnly | Spec::KfGinsText => {
            let columns =
                if matches!(spec, Spec::PositionOnly) { GnssColumns::PositionOnly } else { GnssColumns::WithVelocity };
            let tag = if matches!(spec, Spec::PositionOnly) { "position_only" } else { "kfgins" };
            let r = kfgins_round_trip(base, opts, tag, columns)?;
            if columns == GnssColumns::PositionOnly
                && (r.recording.fixes.iter().any(|f| f.vel_ned_mps.is_some()) || !r.recording.velocities.is_empty())
            {
                return Err("the position-only files still carry a velocity".into());
            }
            let out = run(&r.recording, &r.nav, &r.policy)?;
            out.check().map_err(|e| e.to_string())?;
            let mut row = measured_row(base, label, &out, first_fix);
            add_sweep(&mut row, base, &r.recording, &r.nav, &r.policy)?;
            if matches!(spec, Spec::PositionOnly) {
                row.check_at_most("aligned after first motion", row.aligned_s.unwrap_or(f64::INFINITY), 60.0, "s");
                row.check_at_most("sweep change", sweep_change(&row), 10.0, "%");
            } else {
                row.check_at_most("sweep change", sweep_change(&row), 2.0, "%");
            }
            Ok(row)
        }
        Spec::HalfRate | Spec::Jitter => {
            let mut rec = b.recording.clone();
            rec.imu = if matches!(spec, Spec::HalfRate) {
                halve_rate(&b.recording.imu)
            } else {
                jitter_intervals(&b.recording.imu, 0.15, 0x5EED)
            };
            let conserved = conservation_error(&b.recording.imu, &rec.imu);
            let out = run(&rec, &b.nav, &b.policy)?;
            out.check().map_err(|e| e.to_string())?;
            let mut row = measured_row(base, label, &out, first_fix);
            add_sweep(&mut row, base, &rec, &b.nav, &b.policy)?;
            // Summing 5e4 increments in another order changes the sums by about 1e-16 each: 1e-12
            // relative is rounding, a double-counted sample would be 1e-5.
            row.check_at_most("increments not conserved", conserved, 1e-12, "relative");
            row.check_at_most("sweep change", sweep_change(&row), 15.0, "%");
            Ok(row)
        }
        Spec::HeadingWrong(deg) => {
            let mut nav = b.nav.clone();
            // The sigma a user gets who writes only `initial_heading_deg`.
            let (HeadingInit::GnssVelocity { sigma_rad: sigma, .. } | HeadingInit::Given { sigma_rad: sigma, .. }) =
                nav.heading;
            nav.heading =
                HeadingInit::Given { heading_rad: base.initial_heading_rad + deg.to_radians(), sigma_rad: sigma };
            let out = run(&b.recording, &nav, &b.policy)?;
            out.check().map_err(|e| e.to_string())?;
            let mut row = measured_row(base, label, &out, first_fix);
            // Against the reference's heading where there is one: the track is not the heading in the slow
            // turns after first motion (see `RunOutput::ttss_reference_s`).
            let ttss = if base.out.ttss_reference_s(&b.recording, b.nav.heading_tolerance_rad, 3.0).is_some() {
                row.ttss_reference_s
            } else {
                row.ttss_s
            };
            row.check_at_most("TTSS", ttss.unwrap_or(f64::INFINITY), 30.0, "s");
            Ok(row)
        }
        Spec::Noise(f) => {
            let mut nav = b.nav.clone();
            nav.imu.gyro_arw_rad_per_sqrt_s *= f;
            nav.imu.accel_vrw_mps_per_sqrt_s *= f;
            let out = run(&b.recording, &nav, &b.policy)?;
            let mut row = measured_row(base, label, &out, first_fix);
            add_sweep(&mut row, base, &b.recording, &nav, &b.policy)?;
            row.check_at_least("fixes used", 100.0 * row.fixes_used.unwrap_or(0.0), 90.0, "%");
            let ratio = row.sweep.map_or(f64::INFINITY, |c| c.variant_rms_h_m / c.full_rms_h_m);
            row.check_at_most("sweep ratio", ratio, 1.3, "x");
            Ok(row)
        }
        Spec::FixBias => {
            let mut rec = b.recording.clone();
            faults::offset_fixes_north(&mut rec, base.mid, 20.0, 30.0);
            let out = run(&rec, &b.nav, &b.policy)?;
            out.check().map_err(|e| e.to_string())?;
            let mut row = measured_row(base, label, &out, first_fix);
            let (dp, dh) = faults::max_difference(&out.rows, &base.out.rows, base.mid, base.mid.add_seconds(80.0))
                .ok_or("no common epochs after the fault")?;
            row.check_at_most("solution moved", dp, 2.0, "m");
            row.check_at_most("heading moved", dh, 1.0, "deg");
            Ok(row)
        }
        Spec::FixStep => {
            // A receiver re-converging: every fix from the middle on 5 m north. Followed: from 60 s after the
            // step the solution is 5 m from the clean run's (the distance measured every 10 s to the end of
            // the next 120 s; the largest departure from 5 m is the figure).
            let mut rec = b.recording.clone();
            faults::offset_fixes_north(&mut rec, base.mid, 1e6, 5.0);
            let out = run(&rec, &b.nav, &b.policy)?;
            out.check().map_err(|e| e.to_string())?;
            let mut row = measured_row(base, label, &out, first_fix);
            let off = (6..=18)
                .filter_map(|k| faults::distance_at(&out.rows, &base.out.rows, base.mid.add_seconds(10.0 * k as f64)))
                .map(|d| (d - 5.0).abs())
                .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
                .ok_or("no common epochs after the step")?;
            row.check_at_most("off the stepped fixes from 60 s after", off, 1.0, "m");
            Ok(row)
        }
        Spec::ImuGap => {
            let mut rec = b.recording.clone();
            faults::remove_imu(&mut rec, base.mid, 2.0);
            let out = run(&rec, &b.nav, &b.policy)?;
            out.check().map_err(|e| e.to_string())?;
            let mut row = measured_row(base, label, &out, first_fix);
            let before = |o: &RunOutput| o.rows.iter().filter(|r| r.time <= base.mid).count();
            let lost = before(&base.out).saturating_sub(before(&out));
            let reported = out.counters.imu_gaps_bridged + out.counters.imu_gaps_reinitialised;
            let back = out
                .rows
                .iter()
                .find(|r| r.time > base.mid.add_seconds(2.0) && r.status == FilterStatus::Full)
                .map_or(f64::INFINITY, |r| r.time.seconds_since(base.mid.add_seconds(2.0)));
            row.check_at_least("gaps reported", reported as f64, 1.0, "");
            row.check_at_most("rows lost before the gap", lost as f64, 0.0, "");
            row.check_at_most("full navigation again after", back, 30.0, "s");
            Ok(row)
        }
        Spec::GnssGap => {
            let mut rec = b.recording.clone();
            faults::remove_gnss(&mut rec, base.mid, 20.0);
            let out = run(&rec, &b.nav, &b.policy)?;
            out.check().map_err(|e| e.to_string())?;
            let mut row = measured_row(base, label, &out, first_fix);
            // Rows are per GNSS epoch: the gap's own epochs have none; every row before it must stay.
            let before = |o: &RunOutput| o.rows.iter().filter(|r| r.time <= base.mid).count();
            let rows_lost = before(&base.out).saturating_sub(before(&out)) as f64;
            let after = faults::distance_at(&out.rows, &base.out.rows, base.mid.add_seconds(30.0))
                .ok_or("no common epoch after the gap")?;
            row.check_at_most("rows lost before the gap", rows_lost, 0.0, "");
            row.check_at_most("off the clean run 10 s after", after, 1.0, "m");
            Ok(row)
        }
    }
}

/// The full recording's own row: its run must be trustworthy and use at least 90 % of its fixes.
fn base_row(base: &Base) -> SuiteRow {
    let first_fix = base.run.recording.fixes.first().map_or(GpsTime::default(), |f| f.time);
    let mut row = measured_row(base, "full recording", &base.out, first_fix);
    let full = compare_sweeps(&base.sweep, &base.sweep);
    row.sweep = full;
    row.check_at_least("fixes used", 100.0 * row.fixes_used.unwrap_or(0.0), 90.0, "%");
    row
}

/// Run the suite on the recordings: the full recording's row first, then every variant, in a fixed order
/// (the variants run in parallel). An error only when a recording cannot be read or its full run fails;
/// a variant that fails is a row with its error.
pub fn run_suite(opts: &SuiteOptions) -> Result<Vec<SuiteRow>, SuiteError> {
    std::fs::create_dir_all(&opts.work_dir).map_err(|source| SuiteError::Io { path: opts.work_dir.clone(), source })?;
    let bases: Vec<Base> = opts.sources.par_iter().map(|&s| load_base(s, opts)).collect::<Result<_, _>>()?;
    let mut jobs: Vec<(usize, Spec)> = Vec::new();
    for (i, b) in bases.iter().enumerate() {
        let mut specs: Vec<Spec> = cut_points(b).into_iter().map(Spec::MovingStart).collect();
        specs.extend([Spec::PositionOnly, Spec::KfGinsText, Spec::HalfRate, Spec::Jitter]);
        specs.extend([Spec::HeadingWrong(90.0), Spec::HeadingWrong(-90.0), Spec::HeadingWrong(180.0)]);
        specs.extend([Spec::Noise(0.1), Spec::Noise(10.0), Spec::FixBias, Spec::FixStep, Spec::ImuGap, Spec::GnssGap]);
        jobs.extend(specs.into_iter().map(|s| (i, s)));
    }
    let rows: Vec<SuiteRow> = jobs.par_iter().map(|&(i, s)| evaluate(&bases[i], s, opts)).collect();
    let mut out = Vec::with_capacity(rows.len() + bases.len());
    for (i, b) in bases.iter().enumerate() {
        out.push(base_row(b));
        out.extend(jobs.iter().zip(&rows).filter(|((j, _), _)| *j == i).map(|(_, r)| r.clone()));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stream(n: usize, dt_ns: i64) -> Vec<ImuSample> {
        let t0 = GpsTime::from_week_sow(2374, 1000.0).unwrap();
        (1..=n as i64)
            .map(|k| {
                let x = k as f64;
                let dt = dt_ns as f64 * 1e-9;
                ImuSample::new(
                    t0.add_nanos(k * dt_ns),
                    dt,
                    Vector3::new(0.1 * x.sin(), 0.02, -0.05 * x.cos()) * dt,
                    Vector3::new(x.cos(), 0.3, -9.8) * dt,
                )
                .unwrap()
            })
            .collect()
    }

    #[test]
    fn halving_the_rate_sums_pairs_exactly() {
        let s = stream(101, 10_000_000);
        let h = halve_rate(&s);
        assert_eq!(h.len(), 51);
        assert_eq!(h[0].t_end, s[1].t_end);
        assert!((h[0].dt_s - 0.02).abs() < 1e-15);
        assert_eq!(h[0].dtheta_rad, s[0].dtheta_rad + s[1].dtheta_rad);
        // The odd sample at the end is kept alone.
        assert_eq!(h[50], s[100]);
        assert!(conservation_error(&s, &h) < 1e-14);
        // Samples on both sides of a gap are not paired across it.
        let mut g = stream(6, 10_000_000);
        g.remove(1);
        let h = halve_rate(&g);
        assert_eq!(h.len(), 3);
        assert_eq!(h[0], g[0]);
        assert_eq!((h[1].t_end, h[2].t_end), (g[2].t_end, g[4].t_end));
    }

    #[test]
    fn jitter_keeps_the_increments_and_moves_the_tags_within_the_fraction() {
        let s = stream(500, 10_000_000);
        let j = jitter_intervals(&s, 0.15, 7);
        assert_eq!(j.len(), s.len());
        assert_eq!(j.last().unwrap().t_end, s.last().unwrap().t_end);
        assert!(conservation_error(&s, &j) < 1e-12, "{}", conservation_error(&s, &j));
        let dts: Vec<f64> = j.iter().map(|x| x.dt_s).collect();
        let (lo, hi) = dts.iter().fold((f64::MAX, 0.0f64), |(a, b), &d| (a.min(d), b.max(d)));
        // Each tag moves by at most 15 % of 10 ms: intervals within 7 and 13 ms, and they do vary.
        assert!(lo >= 0.007 - 1e-9 && hi <= 0.013 + 1e-9, "{lo} {hi}");
        assert!(hi - lo > 0.004, "{lo} {hi}");
        // The samples tile the time line: each starts where the previous ended.
        for w in j.windows(2) {
            assert!(w[1].t_start().seconds_since(w[0].t_end).abs() < 1e-9);
        }
        // A constant rate stays that rate: the re-integration is exact for it.
        let c: Vec<ImuSample> = stream(50, 10_000_000)
            .into_iter()
            .map(|x| ImuSample::new(x.t_end, x.dt_s, Vector3::new(0.01, 0.0, 0.0) * x.dt_s, x.dv_mps).unwrap())
            .collect();
        for x in jitter_intervals(&c, 0.15, 3) {
            assert!((x.dtheta_rad.x / x.dt_s - 0.01).abs() < 1e-9);
        }
    }

    #[test]
    fn the_table_marks_missed_bounds_and_failures() {
        let mut a = SuiteRow::new("kingston", "x");
        a.check_at_most("sweep change", 3.0, 10.0, "%");
        let mut b = SuiteRow::new("kingston", "y");
        b.check_at_most("TTSS", f64::INFINITY, 30.0, "s");
        let c = SuiteRow::failed("drive_0708", "z", "a | b".into());
        assert!(a.passed() && !b.passed() && !c.passed());
        let t = table_markdown(&[a, b, c]);
        assert!(t.contains("never (missed)"), "{t}");
        assert!(t.contains("3 variants, 2 bounds: 1 missed, 1 variants failed to run"), "{t}");
        assert!(t.contains("a / b"), "{t}");
    }

    #[test]
    fn the_minimal_configurations_name_only_what_the_suite_allows() {
        for src in Source::ALL {
            let text = minimal_config_text(src);
            let v: toml::Table = toml::from_str(&text).unwrap();
            let keys = |t: &str| -> Vec<String> { v[t].as_table().unwrap().keys().cloned().collect() };
            let mut imu = keys("imu");
            imu.sort();
            // A class preset also has its white noise measured on the recording (no figure is given).
            let want: &[&str] = if src.info().noise_from_data {
                &["noise_from_data", "preset", "sensor_to_body"]
            } else {
                &["preset", "sensor_to_body"]
            };
            assert_eq!(imu, want, "{src:?}");
            assert_eq!(keys("gnss"), ["antenna_lever_arm_m"]);
            assert!(!text.contains("[imu.noise]") && !text.contains("time_offset"));
        }
    }
}
