//! The navigator fed a live stream sample by sample: a car accelerating north from 2 m/s with a 100 Hz IMU
//! and position-only fixes at 1 Hz, half a sample off the IMU grid. The INS is brought to each fix's time
//! by splitting the IMU sample that spans it; the navigator takes its heading from the track between fixes,
//! validates it with 9 states and then estimates all 18. Run: `cargo run -p gins-nav --example live_stream`.

use gins_nav::{GnssFix, NavConfig, Navigator, Observation, Status};
use ins_core::truth::{Trajectory, TurnTrajectory, exact_increments};
use ins_core::{Geodetic, GpsTime, ImuSample};
use nalgebra::Vector3;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let truth = TurnTrajectory {
        origin: Geodetic::from_degrees(44.23, -76.49, 90.0),
        speed0_mps: 2.0,
        accel_mps2: 0.2,
        heading0_rad: 0.3,
        turn_rate_radps: 0.01,
    };
    let t0 = GpsTime::from_week_sow(2200, 100_000.0)?;
    let mut nav = Navigator::new(NavConfig::siimu01())?;
    let dt = 0.01;
    let fix_at = |k: i64| t0.add_nanos(k * 1_000_000_000 + 5_000_000); // whole seconds + 5 ms
    let mut next_fix = 0i64;
    let mut last_status = nav.status();
    for k in 0..9000 {
        let (dth, dv) = exact_increments(&truth, k as f64 * dt, dt, 2);
        let sample = ImuSample::new(t0.add_nanos((k + 1) * 10_000_000), dt, dth, dv)?;
        let mut rest = Some(sample);
        while let Some(s) = rest {
            let tf = fix_at(next_fix);
            if s.t_start() < tf && tf < s.t_end {
                // A fix inside this sample: integrate up to it, apply it, go on with the remainder.
                let (a, b) = s.split_at(tf)?;
                nav.imu(&a)?;
                let p = truth.at(tf.seconds_since(t0));
                let fix = GnssFix {
                    time: tf,
                    position: ins_core::earth::ecef_to_geodetic(&p.pos_e_m),
                    sigma_ned_m: Vector3::repeat(0.02),
                    vel_ned_mps: None,
                    sigma_vel_ned_mps: None,
                    quality: None,
                    num_sats: None,
                };
                nav.push(Observation::Position(fix))?;
                nav.end_epoch()?;
                if nav.status() != last_status {
                    println!("{:6.1} s: {}", tf.seconds_since(t0), nav.status().as_str());
                    last_status = nav.status();
                }
                next_fix += 1;
                rest = Some(b);
            } else {
                nav.imu(&s)?;
                rest = None;
            }
        }
    }
    let sol = nav.solution().ok_or("no solution")?;
    let err = sol.nav.pos_e_m - truth.at(sol.nav.time.seconds_since(t0)).pos_e_m;
    println!(
        "after {:.0} s: {}; position error {:.3} m; counters\n{}",
        sol.nav.time.seconds_since(t0),
        nav.status().as_str(),
        err.norm(),
        nav.counters()
    );
    assert_eq!(nav.status(), Status::Navigating);
    // Perfect increments and fixes with 2 cm sigmas: the IMU position within 5 cm.
    assert!(err.norm() < 0.05, "{err}");
    Ok(())
}
