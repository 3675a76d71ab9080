//! Development smoke run: the navigator on a simulated medium-dynamics drive.
use gins::nav::{NavConfig, Navigator};
use gins::nav::{Policy, Session};
use ins_core::earth;

fn main() {
    let t = std::time::Instant::now();
    let drive = ins_sim::SimulatedDrive::medium_dynamics(1).unwrap();
    println!("simulated in {:?}: {} imu, {} fixes", t.elapsed(), drive.imu.len(), drive.fixes.len());
    let rec = gins::paper::sim::recording(&drive);
    let mut cfg = NavConfig::siimu01();
    cfg.antenna_lever_b_m = drive.config.lever_arm_b_m;
    if std::env::var("SET15").is_ok() {
        cfg.state_set = ins_kf::StateSet::Bias15;
    }
    if std::env::var("NOSWEEP").is_ok() {
        std::process::exit(run_only(&drive, &rec, cfg));
    }
    let mut s = Session::new(Navigator::new(cfg).unwrap());
    let fixes = rec.fixes.clone();
    let t = std::time::Instant::now();
    let mut last_status = None;
    let mut rows = Vec::new();
    s.run_until(&rec, rec.imu.last().unwrap().t_end, &Policy::gnss_only(), &fixes, &mut |nav, t| {
        if let Some(sol) = nav.solution() {
            if last_status != Some(sol.status) {
                println!("{} status {:?}", t.sow_s(), sol.status);
                last_status = Some(sol.status);
            }
            let tr = drive.truth_state(t);
            let g = tr.geodetic();
            let d = earth::c_ne(g.lat_rad, g.lon_rad).transpose() * (sol.nav.pos_e_m - tr.pos_e_m);
            let dh = ins_core::attitude::wrap_pi(sol.nav.euler().heading_rad - tr.euler().heading_rad).to_degrees();
            rows.push((t.sow_s(), d, dh, sol.sigma_pos_ned_m, sol.gyro_bias_radps));
        }
    })
    .unwrap();
    println!("ran in {:?}; counters {:?}; log {:?}", t.elapsed(), s.nav.counters(), s.log.first_messages);
    for r in rows.iter().step_by(60) {
        println!(
            "{:.0} dpos {:.3} {:.3} {:.3} dhead {:.3} deg sig {:.3} bg {:.1} deg/h",
            r.0,
            r.1.x,
            r.1.y,
            r.1.z,
            r.2,
            r.3.x,
            r.4.z.to_degrees() * 3600.0
        );
    }
    println!("true gyro bias {:?}", drive.imu_errors);
    let mut cfg = gins::paper::sim::nav_config(&drive);
    for set in [ins_kf::StateSet::Bias15, ins_kf::StateSet::ZColumn18] {
        cfg.state_set = set;
        let t = std::time::Instant::now();
        let res = gins::eval::sweep::sweep(
            &rec,
            Navigator::new(cfg.clone()).unwrap(),
            rec.imu[0].t_end,
            &std::env::var("VARIANT")
                .ok()
                .and_then(|v| gins::eval::sweep::Variant::parse(&v))
                .map(|v| vec![v])
                .unwrap_or(gins::eval::sweep::Variant::ALL.to_vec()),
            &Default::default(),
        )
        .unwrap();
        println!("sweep {:?} in {:?}", set, t.elapsed());
        let named: Vec<_> = res.into_iter().map(|r| (format!("{:?}", set), r)).collect();
        println!("{}", gins::eval::sweep::summary_markdown("MD", &named, gins::eval::stats::ErrorKind::EndError));
    }
}

fn run_only(drive: &ins_sim::SimulatedDrive, rec: &gins::nav::Recording, cfg: NavConfig) -> i32 {
    let mut s = Session::new(Navigator::new(cfg).unwrap());
    let fixes = rec.fixes.clone();
    let mut k = 0;
    s.run_until(rec, rec.imu.last().unwrap().t_end, &Policy::gnss_only(), &fixes, &mut |nav, t| {
        k += 1;
        if k % 30 != 0 {
            return;
        }
        if let Some(sol) = nav.solution() {
            let tr = drive.truth_state(t);
            let g = tr.geodetic();
            let d = earth::c_ne(g.lat_rad, g.lon_rad).transpose() * (sol.nav.pos_e_m - tr.pos_e_m);
            let dh = ins_core::attitude::wrap_pi(sol.nav.euler().heading_rad - tr.euler().heading_rad).to_degrees();
            println!(
                "{:.0} {:?} dpos {:.3} {:.3} {:.3} dhead {:.3} bg {:.1} {:.1} {:.1} ba {:.3} {:.3} {:.3}",
                t.sow_s(),
                sol.status,
                d.x,
                d.y,
                d.z,
                dh,
                sol.gyro_bias_radps.x.to_degrees() * 3600.0,
                sol.gyro_bias_radps.y.to_degrees() * 3600.0,
                sol.gyro_bias_radps.z.to_degrees() * 3600.0,
                sol.accel_bias_mps2.x,
                sol.accel_bias_mps2.y,
                sol.accel_bias_mps2.z
            );
        }
    })
    .unwrap();
    println!("{:?}", s.nav.counters());
    0
}
