//! Development: double differences in a few Kingston outages.
use gins::eval::config::RunConfig;
use gins::nav::Navigator;
use gins::nav::{Policy, Session};
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cfg = RunConfig::from_file(Path::new(&args[1])).unwrap();
    let run = gins::eval::load::load(&cfg, gins::eval::load::LoadOptions::all()).unwrap();
    let rec = &run.recording;
    let fixes = rec.fixes_at_whole_seconds();
    let mut s = Session::new(Navigator::new(run.nav.clone()).unwrap());
    let t0 = rec.imu[0].t_start();
    let k: f64 = args.get(2).and_then(|x| x.parse().ok()).unwrap_or(1000.0);
    if args.get(3).is_some() {
        let (mut ok, mut none) = (0, 0);
        for i in 0..200 {
            let t = t0.add_seconds(600.0 + 10.0 * i as f64).floor_second();
            let Some(r0) = rec.reference_at(t) else { continue };
            let p0 = ins_core::earth::geodetic_to_ecef(&r0.position);
            match gins::eval::sweep::carrier_displacement_e(rec, t, t.add_seconds(10.0), &p0, &run.nav.dd) {
                Some(d) => {
                    ok += 1;
                    let disp = gins::eval::sweep::reference_displacement_ned(rec, t, t.add_seconds(10.0)).unwrap();
                    let c_en = ins_core::earth::c_ne(r0.position.lat_rad, r0.position.lon_rad).transpose();
                    let dn = c_en * d - disp;
                    if i % 10 == 0 {
                        println!("{} tdcp-vel {:.3} {:.3} {:.3}", t.sow_s(), dn.x, dn.y, dn.z);
                    }
                }
                None => none += 1,
            }
        }
        println!("ok {ok} none {none}");
        return;
    }
    let ts = t0.add_seconds(k).floor_second();
    s.run_until(rec, ts, &Policy::gnss_only(), &fixes, &mut |_, _| {}).unwrap();
    println!("status {:?} at {}", s.nav.status(), ts);
    let te = ts.add_seconds(10.0);
    let sel = gins::eval::sweep::outage_satellites(rec, ts, te, 3, 0.1);
    println!("selected {:?}", sel);
    let c0 = rec.carrier.iter().find(|c| c.time == ts).unwrap();
    let mut o = s.clone();
    println!("open {:?}", o.nav.carrier_epoch(c0.clone(), Some(&sel)));
    // step through the outage epoch by epoch
    let mut t = ts;
    let mut prev = *o.nav.state().unwrap();
    while t < te {
        t = t.add_seconds(1.0);
        {
            let mut p2 = o.clone();
            let pol0 = Policy { positions: false, velocities: false, carrier: None, wheel: false, nhc: false };
            p2.run_until(rec, t, &pol0, &fixes, &mut |_, _| {}).unwrap();
            let n2 = *p2.nav.state().unwrap();
            let e1 = rec.carrier.iter().find(|c| c.time == prev.time).unwrap();
            let e2 = rec.carrier.iter().find(|c| c.time == t).unwrap();
            let mut cfgd = run.nav.dd.clone();
            cfgd.selected = Some(sel.clone());
            match gnss_obs::tdcp::double_differences(e1, e2, &prev, &n2, &nalgebra::Vector3::zeros(), &cfgd) {
                Ok(d) => println!("  nav dd innov {:?}", d.measurement.innovation.as_slice()),
                Err(e) => println!("  err {e}"),
            }
        }
        let pol =
            Policy { positions: false, velocities: false, carrier: Some(Some(sel.clone())), wheel: false, nhc: false };
        o.run_until(rec, t, &pol, &fixes, &mut |_, _| {}).unwrap();
        let c = o.nav.counters();
        let st = o.nav.state().unwrap();
        let r = rec.reference_at(t).unwrap();
        let d = ins_core::earth::ned_offset_m(&r.position, &st.pos_e_m);
        prev = *o.nav.state().unwrap();
        println!(
            "{} dd ok {} rej {} d {:.2} {:.2} {:.2} log {:?}",
            t.sow_s(),
            c.dd_updates,
            c.dd_rejected,
            d.x,
            d.y,
            d.z,
            o.log.first_messages
        );
    }
    // direct model check
    let e1 = rec.carrier.iter().find(|c| c.time == ts).unwrap();
    let e2 = rec.carrier.iter().find(|c| c.time == ts.add_seconds(1.0)).unwrap();
    let mut cfgd = run.nav.dd.clone();
    cfgd.selected = Some(sel.clone());
    let r1 = rec.reference_at(ts).unwrap();
    let r2 = rec.reference_at(ts.add_seconds(1.0)).unwrap();
    let n1 = ins_core::NavState::from_geodetic(ts, &r1.position, &r1.vel_ned_mps, &r1.euler);
    let n2 = ins_core::NavState::from_geodetic(ts.add_seconds(1.0), &r2.position, &r2.vel_ned_mps, &r2.euler);
    let dd = gnss_obs::tdcp::double_differences(e1, e2, &n1, &n2, &nalgebra::Vector3::zeros(), &cfgd);
    match dd {
        Ok(d) => println!("ref-traj dd innov {:?} excl {:?}", d.measurement.innovation.as_slice(), d.excluded),
        Err(e) => println!("err {e}"),
    }
}
