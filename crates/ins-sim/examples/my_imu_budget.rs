//! The error budget (the paper's Tables 3 and 4) for your own IMU's datasheet numbers, each row checked
//! by simulation through the real mechanization.
//!
//! `cargo run -p ins-sim --example my_imu_budget`
use ins_sim::budget::{BudgetSpec, Source, budget_report, physical_error_m};
use ins_sim::budget_sim::simulated_table;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let deg = std::f64::consts::PI / 180.0;
    let g = 9.80665;
    // A datasheet, converted to SI once, here at the edge (an industrial MEMS IMU, say).
    let spec = BudgetSpec {
        name: "my IMU",
        gyro_bias_instability_radps: 2.0 * deg / 3600.0, // 2 deg/h
        gyro_scale_factor: 500e-6,                       // 500 ppm
        gyro_arw_rad_per_rts: 0.15 * deg / 60.0,         // 0.15 deg/sqrt(h)
        gyro_misalignment_rad: 0.5e-3,                   // 0.5 mrad
        accel_bias_instability_mps2: 0.05e-3 * g,        // 50 ug
        accel_scale_factor: 300e-6,                      // 300 ppm
        accel_vrw_mps_per_rts: 0.03 / 60.0,              // 0.03 m/s/sqrt(h)
        accel_misalignment_rad: 0.5e-3,
        // The manoeuvres of the paper's budget: a 180 degree turn then 2 m/s^2, and 0.5 m/s^2 for 10 s.
        ..BudgetSpec::siimu01_paper()
    };
    let times = [10.0, 30.0];
    println!("{}", budget_report(&spec, &times));
    let sim = simulated_table(&spec, &times, 50, 7)?;
    println!("{:>24} {:>10} {:>10} {:>10}", "source (t = 10/30 s)", "closed form", "simulated", "ratio");
    for row in &sim.rows {
        for (i, t) in times.iter().enumerate() {
            let (Some(f), Some(s)) = (physical_error_m(&spec, row.source, *t), row.simulated_m[i]) else { continue };
            // (see below for the misalignment row's t + 0.25 s)
            let f = if row.source == Source::GyroMisalignment { f * ((t + 0.25) / t).powi(2) } else { f };
            println!("{:>24} {:>10.4} m {:>9.4} m {:>10.3}", format!("{} {t} s", row.source.name()), f, s, s / f);
            // The closed forms are first-order: a deterministic row must match the mechanization within
            // 2 % (second-order terms over 30 s at these error sizes stay below 1 %). The simulated turn
            // takes 0.5 s and the misalignment tilt builds from its middle, so that row is compared with
            // the formula at t + 0.25 s. The noise rows are a 50-run sigma (two axes each), whose
            // sampling error is 1 / sqrt(2 * 50 * 2) = 7 %: 25 % is three and a half sigma.
            let tol = if matches!(row.source, Source::GyroNoise | Source::AccelNoise) { 0.25 } else { 0.02 };
            assert!((s / f - 1.0).abs() < tol, "{:?} at {t} s: closed form {f}, simulated {s}", row.source);
        }
    }
    let rss = sim.rss_m();
    println!("RSS of the printed formulas: {:.3} m at 10 s, {:.3} m at 30 s", rss[0], rss[1]);
    Ok(())
}
