//! Print the paper's Tables 5 and 6 (SiIMU01, 10 and 30 s) beside the printed figures, then the same budget
//! for the other IMU presets. `cargo run -p ins-sim --example budget [--simulate]`.
use ins_sim::budget::{BudgetSpec, budget_report};
use ins_sim::imu::ImuSpec;

fn main() {
    let simulate = std::env::args().any(|a| a == "--simulate");
    let spec = BudgetSpec::siimu01_paper();
    if simulate {
        match ins_sim::budget_sim::simulated_table(&spec, &[10.0, 30.0], 200, 1) {
            Ok(t) => println!("{t}"),
            Err(e) => eprintln!("simulation failed: {e}"),
        }
    } else {
        println!("{}", budget_report(&spec, &[10.0, 30.0]));
    }
    for imu in [ImuSpec::hg1700(), ImuSpec::consumer_mems()] {
        println!("{}", budget_report(&BudgetSpec::from_imu(&imu), &[10.0, 30.0]));
    }
}
