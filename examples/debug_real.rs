//! Development: print the solution against the reference epoch by epoch.
use gins::eval::config::RunConfig;
use gins::nav::Navigator;
use gins::nav::Session;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cfg = RunConfig::from_file(Path::new(&args[1])).unwrap();
    let run = gins::eval::load::load(&cfg, gins::eval::load::LoadOptions::for_config(&cfg)).unwrap();
    let every: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10);
    let mut s = Session::new(Navigator::new(run.nav.clone()).unwrap());
    let rec = &run.recording;
    let fixes = rec.fixes.clone();
    let mut k = 0usize;
    let mut last = *s.nav.counters();
    s.run_until(rec, rec.imu.last().unwrap().t_end, &run.policy, &fixes, &mut |nav, t| {
        k += 1;
        let c = *nav.counters();
        let rej = c.position_rejected - last.position_rejected;
        if k % every != 0 && rej == 0 { return; }
        last = c;
        let Some(sol) = nav.solution() else { return };
        let Some(r) = rec.reference_at(t) else { return };
        let ant = nav.antenna_position_e_m().unwrap();
        let d = ins_core::earth::ned_offset_m(&r.position, &ant);
        let e = sol.nav.euler();
        println!("{:.2} {:?} rej+{} d {:.2} {:.2} {:.2} rpy {:.1} {:.1} {:.1} v {:.2} bg {:.0} {:.0} {:.0} ba {:.2} {:.2} {:.2} sig {:.3}",
            t.sow_s(), sol.status, rej, d.x, d.y, d.z, e.roll_rad.to_degrees(), e.pitch_rad.to_degrees(), e.heading_rad.to_degrees(),
            sol.nav.vel_ned_mps().norm(),
            sol.gyro_bias_radps.x.to_degrees()*3600.0, sol.gyro_bias_radps.y.to_degrees()*3600.0, sol.gyro_bias_radps.z.to_degrees()*3600.0,
            sol.accel_bias_mps2.x, sol.accel_bias_mps2.y, sol.accel_bias_mps2.z, sol.sigma_pos_ned_m.x);
    }).unwrap();
}
