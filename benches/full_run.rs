//! Whole runs on the shared recordings (files read, navigated, solution written; throughput in IMU samples
//! per second) and the outage sweep, checkpointed against the naive re-run. Needs GINS_DATA; without it the
//! benchmarks say so and skip. Wall time on a shared machine follows its load: the CPU time and instruction
//! counts of `gins run` itself (`perf stat`, `valgrind --tool=callgrind`; README, Speed) are the figures to
//! compare builds by.

use std::path::PathBuf;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gins::eval::config::RunConfig;
use gins::eval::load::{self, LoadOptions};
use gins::eval::sweep::{self, SweepConfig, Variant};
use gins::nav::Navigator;

fn config(name: &str) -> Option<RunConfig> {
    let data = std::env::var_os("GINS_DATA").map(PathBuf::from)?;
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("configs").join(name);
    Some(RunConfig::from_file_with_data_dir(&path, Some(data)).expect("config"))
}

fn full_runs(c: &mut Criterion) {
    for name in ["kingston.toml", "drive_0708.toml"] {
        let Some(cfg) = config(name) else {
            eprintln!("skipped: GINS_DATA not set");
            return;
        };
        let out = std::env::temp_dir().join(format!("gins-bench-{name}.csv"));
        let n = load::load(&cfg, LoadOptions::for_config(&cfg)).unwrap().recording.imu.len();
        let mut g = c.benchmark_group("full run (read, navigate, write; IMU samples/s)");
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(name, |b| {
            b.iter(|| {
                let run = load::load(&cfg, LoadOptions::for_config(&cfg)).unwrap();
                let nav = Navigator::new(run.nav.clone()).unwrap();
                let o = gins::eval::report::run_full(&run.recording, nav, &run.policy).unwrap();
                gins::io::solution::write_solution(&out, &o.rows).unwrap();
                o.rows.len()
            })
        });
        g.finish();
    }
}

fn sweeps(c: &mut Criterion) {
    for (name, naive_step_s) in [("drive_0708.toml", 20.0), ("kingston.toml", 300.0)] {
        let Some(cfg) = config(name) else {
            eprintln!("skipped: GINS_DATA not set");
            return;
        };
        let run = load::load(&cfg, LoadOptions { carrier: false, wheel: false }).unwrap();
        let t0 = run.recording.sweep_t0().unwrap();
        let nav = Navigator::new(run.nav.clone()).unwrap();
        let full = SweepConfig::default();
        let starts = sweep::outage_starts(t0, run.recording.imu.last().unwrap().t_end, &full).unwrap().len();
        let mut g = c.benchmark_group("outage sweep, 0 SV, 10 s outages");
        g.sample_size(10).measurement_time(Duration::from_secs(8));
        g.throughput(Throughput::Elements(starts as u64));
        g.bench_function(format!("{name}: checkpointed, 1 s step, all outages"), |b| {
            b.iter(|| {
                sweep::sweep_with_policy(&run.recording, nav.clone(), t0, &[Variant::Sv0], &full, &run.policy).unwrap()
            })
        });
        // The naive way re-runs from the start for every outage: timed on every n-th outage only.
        let sparse = SweepConfig { step_s: naive_step_s, ..full };
        let n = sweep::outage_starts(t0, run.recording.imu.last().unwrap().t_end, &sparse).unwrap().len();
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("{name}: naive re-run, {naive_step_s} s step ({n} outages)"), |b| {
            b.iter(|| sweep::sweep_naive(&run.recording, nav.clone(), t0, Variant::Sv0, &sparse, &run.policy).unwrap())
        });
        g.finish();
    }
}

/// The partial-coverage variants, where each outage selects its satellites from the carrier epochs of its
/// window (the part of the sweep that touches the carrier-phase data).
fn carrier_sweeps(c: &mut Criterion) {
    let Some(cfg) = config("kingston.toml") else {
        eprintln!("skipped: GINS_DATA not set");
        return;
    };
    let run = load::load(&cfg, LoadOptions { carrier: true, wheel: false }).unwrap();
    let t0 = run.recording.sweep_t0().unwrap();
    let nav = Navigator::new(run.nav.clone()).unwrap();
    let cfg = SweepConfig { step_s: 5.0, ..SweepConfig::default() };
    let starts = sweep::outage_starts(t0, run.recording.imu.last().unwrap().t_end, &cfg).unwrap().len();
    let mut g = c.benchmark_group("outage sweep, 2 SV and 3 SV, 10 s outages");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    g.throughput(Throughput::Elements(2 * starts as u64));
    g.bench_function(format!("kingston.toml: checkpointed, 5 s step ({starts} outages x 2 variants)"), |b| {
        b.iter(|| {
            sweep::sweep_with_policy(&run.recording, nav.clone(), t0, &[Variant::Sv2, Variant::Sv3], &cfg, &run.policy)
                .unwrap()
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(4)).sample_size(20);
    targets = full_runs, sweeps, carrier_sweeps
}
criterion_main!(benches);
