//! Mechanize a drive from rate samples: a gyro/accelerometer that outputs rates (rad/s, m/s^2) at 100 Hz,
//! converted to increments explicitly at the edge, through the ECEF strapdown mechanization; compared
//! with the exact trajectory.
//!
//! `cargo run -p ins-core --example mechanize_rates`
use ins_core::truth::{Trajectory, TurnTrajectory};
use ins_core::{Geodetic, GpsTime, ImuSample, Mechanizer, NavState};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // A car turning at 0.1 rad/s while speeding up at 0.3 m/s^2 from 5 m/s, Calgary.
    let drive = TurnTrajectory {
        origin: Geodetic::from_degrees(51.08, -114.13, 1100.0),
        speed0_mps: 5.0,
        accel_mps2: 0.3,
        heading0_rad: 0.5,
        turn_rate_radps: 0.1,
    };
    let t0 = GpsTime::from_week_sow(2000, 3000.0)?;
    let start = drive.at(0.0);
    let mut ins = Mechanizer::new(NavState {
        time: t0,
        pos_e_m: start.pos_e_m,
        vel_e_mps: start.vel_e_mps,
        att_be: start.att_be,
    })?;
    let dt_s = 0.01;
    let n = 6000; // 60 s
    for k in 0..n {
        // The sensor reports the rates at the middle of each 10 ms interval (what an averaging output
        // filter gives); the reader turns them into increments, explicitly.
        let (w_radps, f_mps2) = drive.at((k as f64 + 0.5) * dt_s).sensed();
        let sample = ImuSample::from_rates(t0.add_nanos((k + 1) * 10_000_000), dt_s, w_radps, f_mps2)?;
        ins.step(&sample)?;
    }
    let truth = drive.at(n as f64 * dt_s);
    let s = ins.state();
    let pos_err_m = (s.pos_e_m - truth.pos_e_m).norm();
    let vel_err_mps = (s.vel_e_mps - truth.vel_e_mps).norm();
    let att_err_rad = (s.att_be * truth.att_be.inverse()).angle();
    let g = s.geodetic();
    println!(
        "after 60 s: at {:.6} deg, {:.6} deg, {:.2} m; speed {:.2} m/s",
        g.lat_rad.to_degrees(),
        g.lon_rad.to_degrees(),
        g.height_m,
        s.vel_e_mps.norm()
    );
    println!("error against the exact trajectory: {pos_err_m:.2e} m, {vel_err_mps:.2e} m/s, {att_err_rad:.2e} rad");
    // Midpoint rate samples give the increments with an O(dt^3) error per step (the rates of this
    // trajectory change slowly), which the double integration turns into tens of micrometres over a minute;
    // measured 5.7e-5 m, 3.1e-6 m/s, 1.1e-10 rad. The bounds are about 15 times that: a regression (losing the
    // Earth-rate, Coriolis or rotation terms gives metres) trips them.
    assert!(pos_err_m < 1e-3, "position error {pos_err_m} m");
    assert!(vel_err_mps < 5e-5, "velocity error {vel_err_mps} m/s");
    assert!(att_err_rad < 2e-9, "attitude error {att_err_rad} rad");
    Ok(())
}
