//! The `gins` command: run the navigator on a recording, compare with a reference, sweep outages, print the
//! error budget, or (no arguments) reproduce the paper's tables on simulated drives.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use gins::eval::config::RunConfig;
use gins::eval::load::{self, LoadedRun};
use gins::eval::report;
use gins::eval::stats::ErrorKind;
use gins::eval::sweep::{self, SweepConfig, Variant};
use gins::nav::Navigator;

const USAGE: &str = "\
gins: GNSS/INS navigation (Ford et al., NovAtel/BAE: MEMS IMU + RTK GPS)

usage:
  gins                          reproduce the paper's Tables 7-11 on simulated drives (SiIMU01, seeded)
  gins run CONFIG [--out FILE]  process a recording; write the solution CSV; print the comparison
  gins compare CONFIG [--solution FILE]
                                compare a solution CSV with the configuration's reference
  gins sweep CONFIG [--variants 0sv,2sv,3sv,wp,2sv_wp,3sv_wp,nhc,nhc_wp] [--states 15,18]
                    [--length S] [--step S] [--drift | --drift-velocity | --drift-carrier] [--out DIR]
                                the outage sweep of ../shared/bench/SWEEP-PROTOCOL.md
  gins budget                   the paper's error budget (Tables 5 and 6) next to its printed figures
  gins help                     this text

CONFIG is a TOML run configuration (see configs/); paths may start with ${GINS_DATA}.";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        None => gins::paper::main_job().map(|s| print!("{s}")),
        Some("run") => cmd_run(&args[1..]),
        Some("compare") => cmd_compare(&args[1..]),
        Some("sweep") => cmd_sweep(&args[1..]),
        Some("budget") => {
            print!("{}", ins_sim::budget_report(&ins_sim::BudgetSpec::siimu01_paper(), &[10.0, 30.0]));
            Ok(())
        }
        Some("help" | "--help" | "-h") => {
            println!("{USAGE}");
            Ok(())
        }
        Some(other) => Err(format!("unknown command `{other}`\n\n{USAGE}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gins: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `--key value` options after the positional arguments.
fn option<'a>(args: &'a [String], key: &str) -> Result<Option<&'a str>, String> {
    match args.iter().position(|a| a == key) {
        Some(i) => args.get(i + 1).map(|s| Some(s.as_str())).ok_or_else(|| format!("`{key}` needs a value")),
        None => Ok(None),
    }
}

fn check_options(args: &[String], known: &[&str], flags: &[&str]) -> Result<(), String> {
    let mut i = 0;
    while i < args.len() {
        let a = &args[i];
        if flags.contains(&a.as_str()) {
            i += 1;
        } else if known.contains(&a.as_str()) {
            i += 2;
        } else {
            return Err(format!("unknown option `{a}`\n\n{USAGE}"));
        }
    }
    Ok(())
}

fn load_config(args: &[String], all_inputs: bool) -> Result<(LoadedRun, &[String]), String> {
    let path = args.first().ok_or_else(|| format!("missing CONFIG\n\n{USAGE}"))?;
    let cfg = RunConfig::from_file(Path::new(path)).map_err(|e| e.to_string())?;
    let t = Instant::now();
    let what = if all_inputs { load::LoadOptions::all() } else { load::LoadOptions::for_config(&cfg) };
    let run = load::load(&cfg, what).map_err(|e| e.to_string())?;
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
    Ok((run, &args[1..]))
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

fn cmd_run(args: &[String]) -> Result<(), String> {
    let (run, rest) = load_config(args, false)?;
    check_options(rest, &["--out"], &[])?;
    let out_path = option(rest, "--out")?.map(PathBuf::from).unwrap_or(run.config.output.solution.clone());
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
    if let Some(dir) = out_path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    gins::io::solution::write_solution(&out_path, &out.rows).map_err(|e| e.to_string())?;
    println!("solution: {} ({} epochs)", out_path.display(), out.rows.len());
    if let Some(inj) = &run.injection {
        // What `[imu.inject]` put into the IMU samples, beside the solution, to judge the estimates by.
        let p = out_path.with_extension("injection.csv");
        gins::io::write_atomic(&p, |f| std::io::Write::write_all(f, inj.to_csv().as_bytes()))
            .map_err(|e| e.to_string())?;
        println!("injected IMU errors ({}, seed {}): {}", inj.spec.name, inj.seed, p.display());
    }
    println!("counters: {:?}", out.counters);
    if out.measurement_errors.0 > 0 {
        println!("measurement errors: {} (first: {:?})", out.measurement_errors.0, out.measurement_errors.1);
    }
    let tol = run.nav.heading_tolerance_rad;
    match (out.first_motion, out.ttss_s(tol, run.nav.track_min_speed_mps)) {
        (Some(m), Some(t)) => println!("first motion {m}; time to steady state {t:.0} s"),
        (Some(m), None) => println!("first motion {m}; steady state not reached"),
        _ => println!("no motion seen"),
    }
    let from = out.steady_from(tol, run.nav.track_min_speed_mps).unwrap_or_default();
    println!("compared from {from} (steady state)");
    if let Some(c) = report::compare(&out.rows, &run.nav.antenna_lever_b_m, &run.recording, from) {
        print_comparison(&c);
    }
    if let Some(s) = report::heading_track_std_rad(&out, from, 5.0) {
        println!("heading minus GNSS track above 5 m/s: std {:.3} deg", s.to_degrees());
    }
    Ok(())
}

fn cmd_compare(args: &[String]) -> Result<(), String> {
    let (run, rest) = load_config(args, false)?;
    check_options(rest, &["--solution"], &[])?;
    let path = option(rest, "--solution")?.map(PathBuf::from).unwrap_or(run.config.output.solution.clone());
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

fn cmd_sweep(args: &[String]) -> Result<(), String> {
    let (run, rest) = load_config(args, true)?;
    check_options(
        rest,
        &["--variants", "--states", "--length", "--step", "--out"],
        &["--drift", "--drift-velocity", "--drift-carrier"],
    )?;
    let variants: Vec<Variant> = match option(rest, "--variants")? {
        Some(list) => list
            .split(',')
            .map(|v| Variant::parse(v).ok_or_else(|| format!("--variants: unknown variant `{v}`")))
            .collect::<Result<_, _>>()?,
        None => Variant::ALL.iter().copied().filter(|v| v.available(&run.recording)).collect(),
    };
    let states: Vec<u32> = match option(rest, "--states")? {
        Some(s) => s
            .split(',')
            .map(|x| x.trim().parse::<u32>().map_err(|_| format!("--states: `{x}`")))
            .collect::<Result<_, _>>()?,
        None => vec![15, 18],
    };
    let mut cfg = SweepConfig::default();
    if let Some(l) = option(rest, "--length")? {
        cfg.outage_s = l.parse().map_err(|_| format!("--length: `{l}` is not a number of seconds"))?;
    }
    if let Some(s) = option(rest, "--step")? {
        cfg.step_s = s.parse().map_err(|_| format!("--step: `{s}` is not a number of seconds"))?;
    }
    if !(cfg.outage_s > 0.0 && cfg.step_s > 0.0) {
        return Err("--length and --step must be positive".into());
    }
    let has = |f: &str| rest.iter().any(|a| a == f);
    if has("--drift-velocity") {
        cfg.drift_reference = sweep::DriftReference::Velocity;
    }
    if has("--drift-carrier") {
        cfg.drift_reference = sweep::DriftReference::CarrierPhase;
    }
    let kind = if has("--drift") || has("--drift-velocity") || has("--drift-carrier") {
        ErrorKind::Drift
    } else {
        ErrorKind::EndError
    };
    let out_dir = option(rest, "--out")?.map(PathBuf::from).unwrap_or_else(|| {
        run.config
            .output
            .solution
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default()
            .join(format!("sweep-{}", run.recording.name))
    });
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let t0 = run.recording.sweep_t0().ok_or("no IMU samples, or no GNSS fix after the IMU starts")?;
    let mut named = Vec::new();
    let t = Instant::now();
    for n in states {
        let mut nav_cfg = run.nav.clone();
        nav_cfg.state_set = match n {
            9 => ins_kf::StateSet::Nav9,
            15 => ins_kf::StateSet::Bias15,
            18 => ins_kf::StateSet::ZColumn18,
            _ => return Err(format!("--states: {n} is not 9, 15 or 18")),
        };
        let nav = Navigator::new(nav_cfg).map_err(|e| e.to_string())?;
        let res = sweep::sweep_with_policy(&run.recording, nav, t0, &variants, &cfg, &run.policy)
            .map_err(|e| e.to_string())?;
        for r in res {
            let name = format!("{} states, {}", n, r.variant.label());
            let stem = format!("{}_{}", n, r.variant.slug());
            std::fs::write(out_dir.join(format!("{stem}.csv")), sweep::outages_csv(&r)).map_err(|e| e.to_string())?;
            for (axis, svg) in sweep::plots(&run.recording.name, &r, kind) {
                std::fs::write(out_dir.join(format!("{stem}_{axis}.svg")), svg).map_err(|e| e.to_string())?;
            }
            named.push((name, r));
        }
    }
    let dt = t.elapsed().as_secs_f64();
    let outages: usize = named.iter().map(|(_, r)| r.outages.len() + r.skipped).sum();
    let md = sweep::summary_markdown(
        &format!("{}: {} s outages every {} s (T0 = {t0})", run.recording.name, cfg.outage_s, cfg.step_s),
        &named,
        kind,
    );
    std::fs::write(out_dir.join("summary.md"), &md).map_err(|e| e.to_string())?;
    std::fs::write(out_dir.join("summary.json"), sweep::summary_json(&named, kind)).map_err(|e| e.to_string())?;
    print!("{md}");
    println!(
        "\n{outages} outages in {dt:.2} s; per-outage CSV, summary.md, summary.json and SVG plots in {}",
        out_dir.display()
    );
    Ok(())
}
