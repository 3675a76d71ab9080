//! Simulate the paper's medium- and low-dynamics drives and summarise them.
//! `cargo run --release -p ins-sim --example drive [seed]`.
use ins_sim::drive::SimulatedDrive;

fn main() {
    let seed = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1u64);
    for make in [SimulatedDrive::medium_dynamics, SimulatedDrive::low_dynamics] {
        let d = match make(seed) {
            Ok(d) => d,
            Err(e) => return eprintln!("simulation failed: {e}"),
        };
        let turns = d.trajectory.heading().bumps().len();
        let nsv: Vec<usize> = d.carrier.iter().map(|e| e.obs.len()).collect();
        let max_speed = d.trajectory.speed().bumps().iter().scan(0.0, |v, b| {
            *v += b.amount;
            Some(*v)
        });
        println!(
            "{} seed {}: {:.0} s, first motion at {:.0} s, {} turns, top speed {:.1} m/s, {} IMU samples, {} fixes, \
             {}..{} satellites, {} wheel speeds",
            d.config.name,
            seed,
            d.config.route.duration_s,
            d.trajectory.first_motion_s(),
            turns,
            max_speed.fold(0.0, f64::max),
            d.imu.len(),
            d.fixes.len(),
            nsv.iter().min().unwrap_or(&0),
            nsv.iter().max().unwrap_or(&0),
            d.wheel.len()
        );
        let e = &d.imu_errors;
        println!(
            "  run constants: gyro bias {:.1} deg/h, accel bias {:.2} mg (norms)",
            e.gyro_bias_radps.norm() / ins_sim::imu::DEG_PER_H,
            e.accel_bias_mps2.norm() / ins_sim::imu::MILLI_G
        );
    }
}
