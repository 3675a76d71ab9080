//! An outage sweep on a recording, as a library user writes it: read a run configuration, load the
//! recording through the strict readers, run the 10 s 0 SV and NHC sweeps (docs/sweep-protocol.md) with
//! 15 states, print the summary table.
//!
//! `GINS_DATA=/path/to/recordings cargo run --release -p gins-eval --example sweep_recording [CONFIG]`
//! (default `configs/drive_0708.toml`; without `GINS_DATA` it says so and does nothing).

use std::path::PathBuf;

use gins_eval::config::RunConfig;
use gins_eval::load::{self, LoadOptions};
use gins_eval::stats::ErrorKind;
use gins_eval::sweep::{self, SweepConfig, Variant};
use gins_nav::Navigator;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(data) = std::env::var_os("GINS_DATA").map(PathBuf::from) else {
        println!("skipped: GINS_DATA not set (it names the directory of the recordings)");
        return Ok(());
    };
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let config = std::env::args().nth(1).map(PathBuf::from).unwrap_or_else(|| root.join("configs/drive_0708.toml"));
    let data = if data.is_relative() { std::env::current_dir()?.join(data) } else { data };
    let cfg = RunConfig::from_file_with_data_dir(&config, Some(data))?;
    let mut run = load::load(&cfg, LoadOptions::for_config(&cfg))?;
    run.nav.state_set = ins_kf::StateSet::Bias15;
    let t0 = run.recording.sweep_t0().ok_or("no GNSS fix after the IMU starts")?;
    let results = sweep::sweep_with_policy(
        &run.recording,
        Navigator::new(run.nav.clone())?,
        t0,
        &[Variant::Sv0, Variant::Nhc],
        &SweepConfig::default(),
        &run.policy,
    )?;
    let named: Vec<(String, sweep::VariantResult)> =
        results.into_iter().map(|r| (format!("15 states, {}", r.variant.label()), r)).collect();
    print!("{}", sweep::summary_markdown(&run.recording.name, &named, ErrorKind::EndError));
    // Every outage of the 0 SV row has an end error and the navigator's own sigma.
    let sv0 = &named[0].1;
    assert!(!sv0.outages.is_empty(), "no outage: the recording is shorter than the warm-up");
    Ok(())
}
