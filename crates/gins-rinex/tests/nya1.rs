//! Real data: one day of the IGS station NYA1 (Ny-Alesund, 78.9 N; IGS / Norwegian Mapping Authority),
//! 2024-05-03, Compact RINEX 3.05 + gzip at 30 s, and the day's GPS broadcast navigation file. The
//! antenna does not move, so every displacement computed from the carrier phase is error, and the header
//! position (ITRF, centimetres) closes the pseudoranges.
//!
//! Run with `GINS_DATA=<data folder> cargo test --release -p gins-rinex --test nya1 -- --nocapture`.

use std::path::PathBuf;
use std::sync::OnceLock;
use std::time::Instant;

use gins_rinex::{
    Conversion, ObsFile, SignalChoice, SlipOptions, read_nav, read_obs, remove_troposphere, tdcp_config, to_obs_epochs,
};
use gnss_obs::tdcp::{elevation_rad, geometric_range};
use gnss_obs::{EphemerisSet, GnssSystem, GroupDelay, ObsEpoch, SatStateEpoch, displacement};
use ins_core::earth;
use nalgebra::Vector3;

const C: f64 = gnss_obs::SPEED_OF_LIGHT_MPS;
const OBS: &str = "igs-nya1-2024124/NYA100NOR_S_20241240000_01D_30S_MO.crx.gz";
const NAV: &str = "igs-nya1-2024124/NYA100NOR_S_20241240000_01D_GN.rnx.gz";

struct Day {
    obs: ObsFile,
    set: EphemerisSet,
    l1: Conversion,
    station: Vector3<f64>,
}

fn data_dir() -> Option<PathBuf> {
    match std::env::var_os("GINS_DATA") {
        Some(d) => Some(PathBuf::from(d)),
        None => {
            println!("skipped: GINS_DATA not set");
            None
        }
    }
}

fn day() -> Option<&'static Day> {
    static DAY: OnceLock<Day> = OnceLock::new();
    let dir = data_dir()?;
    Some(DAY.get_or_init(|| {
        let obs = read_obs(dir.join(OBS)).expect("observation file");
        let nav = read_nav(dir.join(NAV)).expect("navigation file");
        let set = nav.ephemeris_set().expect("ephemerides");
        let l1 = to_obs_epochs(&obs, &set, &SignalChoice::gps_l1ca(), &SlipOptions::default()).expect("L1 epochs");
        let station = obs.header.approx_position_e_m.expect("header position");
        Day { obs, set, l1, station }
    }))
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

#[test]
fn reading_speed_and_content() {
    let Some(dir) = data_dir() else { return };
    let t = Instant::now();
    let obs = read_obs(dir.join(OBS)).expect("observation file");
    let dt_obs = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let nav = read_nav(dir.join(NAV)).expect("navigation file");
    let dt_nav = t.elapsed().as_secs_f64();
    let recs: usize = obs.epochs.iter().map(|e| e.sats.len()).sum();
    println!(
        "read {OBS}: {} epochs, {recs} satellite records in {dt_obs:.3} s; {NAV}: {} GPS ephemerides in {dt_nav:.3} s",
        obs.epochs.len(),
        nav.ephemerides.len()
    );
    // the file's own description: 30 s over one day, 00:00:00 to 23:59:30 GPS time
    assert_eq!(obs.epochs.len(), 2880);
    assert!(obs.epochs.windows(2).all(|w| (w[1].time - w[0].time - 30.0).abs() < 1e-9));
    assert_eq!(obs.header.types(GnssSystem::Gps).len(), 16);
    assert_eq!(obs.header.types(GnssSystem::Glonass).len(), 20);
    assert_eq!(obs.header.marker_name, "NYA1");
    // 2024-05-03 00:00 GPST is Friday of GPS week 2312
    assert_eq!(obs.epochs[0].time.week(), 2312);
    assert!((obs.epochs[0].time.sow_s() - 432_000.0).abs() < 1e-9);
    // GPS broadcasts every 2 h: about 12 ephemerides per satellite for ~31 satellites
    // GPS uploads every 2 h: 215 ephemerides for 31 satellites over the day
    assert!(nav.ephemerides.len() > 180 && nav.ephemerides.len() < 400, "{}", nav.ephemerides.len());
}

#[test]
fn broadcast_orbits_close_the_pseudoranges() {
    let Some(d) = day() else { return };
    let g = earth::ecef_to_geodetic(&d.station);
    let mut by_mask: Vec<(f64, Vec<f64>, Vec<f64>)> = vec![(10.0, vec![], vec![]), (20.0, vec![], vec![])];
    let mut n_epochs = 0;
    for e in &d.l1.epochs {
        // sats with range, elevation, measured-minus-modelled
        let rows: Vec<(f64, f64)> = e
            .epoch
            .sats
            .iter()
            .zip(&e.pseudorange_m)
            .map(|(s, p)| {
                let r = geometric_range(
                    &s.sat_pos_e_m,
                    &s.sat_vel_e_mps,
                    &d.station,
                    SatStateEpoch::TransmitTimeTransmitFrame,
                );
                let el = elevation_rad(&d.station, &r.sat_e_m);
                (el, p - (r.range_m - C * s.sat_clock_s))
            })
            .collect();
        for (mask_deg, raw, tropo) in &mut by_mask {
            let sel: Vec<(f64, f64)> = rows.iter().copied().filter(|(el, _)| *el > mask_deg.to_radians()).collect();
            if sel.len() < 5 {
                continue;
            }
            // one receiver clock per epoch: the least-squares solution with only the clock unknown is the mean
            let clk = sel.iter().map(|r| r.1).sum::<f64>() / sel.len() as f64;
            raw.extend(sel.iter().map(|r| r.1 - clk));
            let t: Vec<f64> =
                sel.iter().map(|(el, v)| v - gins_rinex::standard_troposphere_m(g.height_m, *el)).collect();
            let clk_t = t.iter().sum::<f64>() / t.len() as f64;
            tropo.extend(t.iter().map(|v| v - clk_t));
        }
        n_epochs += 1;
    }
    for (mask, raw, tropo) in &by_mask {
        println!(
            "L1 C/A pseudorange residuals, mask {mask} deg: RMS {:.2} m raw, {:.2} m with a standard troposphere ({} residuals, {n_epochs} epochs)",
            rms(raw),
            rms(tropo),
            raw.len()
        );
    }
    // Bounds: the residual holds what is not modelled, differential between satellites: the troposphere
    // (2.4 m at the zenith, 5-14 m at 10-30 deg), the L1 ionosphere (metres by day), the broadcast orbit
    // and clock error (about 1 m) and the code multipath (decimetres, a metre at low elevation). Measured
    // 2.9 / 1.6 m (10 / 20 deg) raw, and 1.4 / 1.2 m once a standard troposphere is removed: the rest is
    // the ionosphere. An ephemeris error of one second in time would be 3 km; of the Sagnac term, 30 m.
    let (raw10, raw20, trop20) = (rms(&by_mask[0].1), rms(&by_mask[1].1), rms(&by_mask[1].2));
    assert!(by_mask[1].1.len() > 2880 * 5, "too few residuals: {}", by_mask[1].1.len());
    assert!(raw10 < 4.0, "raw RMS at 10 deg {raw10} m");
    assert!(raw20 < 2.0, "raw RMS at 20 deg {raw20} m");
    assert!(trop20 < 1.0, "troposphere-corrected RMS at 20 deg {trop20} m");
}

#[test]
fn ionosphere_free_code_closes_to_a_metre() {
    // The L1/L2 P(Y) ionosphere-free code with the broadcast clock (which refers to it: no TGD), built
    // straight from the records, not through `to_obs_epochs`.
    let Some(d) = day() else { return };
    let g = earth::ecef_to_geodetic(&d.station);
    let (f1, f2) = (1575.42e6f64, 1227.60e6f64);
    let h = &d.obs.header;
    let (i1, _) = h.find_type(GnssSystem::Gps, &["C1W", "C1C"]).expect("L1 code");
    let (i2, _) = h.find_type(GnssSystem::Gps, &["C2W"]).expect("L2 P(Y) code");
    let mut res = Vec::new();
    for rec in &d.obs.epochs {
        let mut v = Vec::new();
        for s in rec.sats.iter().filter(|s| s.sat.system() == GnssSystem::Gps) {
            let (Some(p1), Some(p2)) = (s.values[i1], s.values[i2]) else { continue };
            let p = (f1 * f1 * p1.value - f2 * f2 * p2.value) / (f1 * f1 - f2 * f2);
            let Ok(st) = d.set.transmit_state(s.sat.prn(), rec.time, p, GroupDelay::IonosphereFree) else { continue };
            let r = geometric_range(&st.pos_e_m, &st.vel_e_mps, &d.station, SatStateEpoch::TransmitTimeTransmitFrame);
            let el = elevation_rad(&d.station, &r.sat_e_m);
            if el > 20f64.to_radians() {
                v.push(p - (r.range_m - C * st.clock_s) - gins_rinex::standard_troposphere_m(g.height_m, el));
            }
        }
        if v.len() >= 5 {
            let clk = v.iter().sum::<f64>() / v.len() as f64;
            res.extend(v.iter().map(|x| x - clk));
        }
    }
    let r = rms(&res);
    println!(
        "ionosphere-free code residuals (20 deg mask, standard troposphere): RMS {r:.2} m over {} residuals",
        res.len()
    );
    // Bound: broadcast orbit and clock (about 1 m RMS, IGS comparisons) plus three times the code noise and
    // multipath of the L1/L2 combination; measured 1.13 m (the C/A - P(Y) bias of the file's C1C, which
    // the broadcast TGD does not hold, is below a decimetre).
    assert!(res.len() > 2880 * 5);
    assert!(r < 1.4, "ionosphere-free RMS {r} m");
}

#[test]
fn broadcast_velocities_close_the_dopplers() {
    // The satellite velocity from the ephemeris against the L1 Doppler: range rate measured `-lambda D`
    // minus modelled `u . (R3(w tau) v_sat) + c (drift_r - drift_s)`, one receiver clock drift per epoch.
    let Some(d) = day() else { return };
    let h = &d.obs.header;
    let (ic, _) = h.find_type(GnssSystem::Gps, &["C1C"]).expect("C1C");
    let (id, _) = h.find_type(GnssSystem::Gps, &["D1C"]).expect("D1C");
    let lambda = C / 1575.42e6;
    let w = ins_core::earth::OMEGA_IE_RADPS;
    let mut res = Vec::new();
    for rec in &d.obs.epochs {
        let mut v = Vec::new();
        for s in rec.sats.iter().filter(|s| s.sat.system() == GnssSystem::Gps) {
            let (Some(p), Some(dop)) = (s.values[ic], s.values[id]) else { continue };
            let Ok(st) = d.set.transmit_state(s.sat.prn(), rec.time, p.value, GroupDelay::L1) else { continue };
            let r = geometric_range(&st.pos_e_m, &st.vel_e_mps, &d.station, SatStateEpoch::TransmitTimeTransmitFrame);
            if elevation_rad(&d.station, &r.sat_e_m) < 20f64.to_radians() {
                continue;
            }
            let rot = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), -w * r.light_time_s);
            let rate = r.los_e.dot(&(rot * st.vel_e_mps)) - C * st.clock_drift_sps;
            v.push(-lambda * dop.value - rate);
        }
        if v.len() >= 5 {
            let drift = v.iter().sum::<f64>() / v.len() as f64;
            res.extend(v.iter().map(|x| x - drift));
        }
    }
    let r = rms(&res);
    println!("L1 Doppler range-rate residuals (20 deg mask): RMS {:.1} mm/s over {} residuals", r * 1e3, res.len());
    // Bound: Doppler noise (a few mm/s for a geodetic receiver), the ionosphere and troposphere rates
    // (mm/s), the broadcast orbit and clock rate errors (tenths of mm/s). The Earth-rotation term of
    // the velocity alone is 1.9 km/s at GPS altitude, and a velocity off by the satellite's 3.9 km/s
    // in time, by 0.3 m/s per second of time-tag error: a wrong derivative cannot hide under this.
    // Measured 6.4 mm/s.
    assert!(res.len() > 2880 * 5);
    assert!(r < 0.010, "Doppler RMS {r} m/s");
}

struct Stats {
    ned_mm: Vec<Vector3<f64>>,
    tried: usize,
}

/// The displacement of the antenna over `lag` epochs for every start epoch of the day, standard
/// troposphere removed, in NED (mm).
fn displacements(d: &Day, conv: &Conversion, lag: usize) -> Stats {
    let cfg = tdcp_config();
    let g = earth::ecef_to_geodetic(&d.station);
    let c_en = earth::c_ne(g.lat_rad, g.lon_rad).transpose();
    let epochs: Vec<ObsEpoch> = conv
        .epochs
        .iter()
        .map(|e| {
            let mut e = e.clone();
            remove_troposphere(&mut e, &d.station);
            e.epoch
        })
        .collect();
    let mut s = Stats { ned_mm: Vec::new(), tried: 0 };
    for k in 0..epochs.len().saturating_sub(lag) {
        s.tried += 1;
        // the antenna does not move: the truth is zero, and r2's guess is r1
        if let Ok(sol) = displacement(&epochs[k], &epochs[k + lag], &d.station, &d.station, &cfg) {
            s.ned_mm.push(c_en * sol.dr_e_m * 1000.0);
        }
    }
    s
}

/// RMS north, east, up and the 95th percentile of the 3-D error, mm.
fn report(name: &str, s: &Stats) -> [f64; 4] {
    let comp = |i: usize| rms(&s.ned_mm.iter().map(|v| v[i]).collect::<Vec<_>>());
    let mut norms: Vec<f64> = s.ned_mm.iter().map(|v| v.norm()).collect();
    norms.sort_by(f64::total_cmp);
    let p95 = norms.get(norms.len() * 95 / 100).copied().unwrap_or(f64::NAN);
    let out = [comp(0), comp(1), comp(2), p95];
    println!(
        "{name}: {} of {} intervals solved; RMS N/E/U {:.1} / {:.1} / {:.1} mm, 3-D 95th percentile {:.1} mm",
        s.ned_mm.len(),
        s.tried,
        out[0],
        out[1],
        out[2],
        out[3]
    );
    out
}

fn print_slips(name: &str, conv: &Conversion) -> (usize, usize) {
    let total = conv.total_slips();
    let arcs: usize = conv.slips.values().map(|c| c.arcs).sum();
    let eph: usize = conv.slips.values().map(|c| c.ephemeris_change).sum();
    println!("{name}: codes {:?}; {arcs} arcs, {total} cycle slips, {eph} ephemeris changes", conv.codes);
    for (sat, c) in &conv.slips {
        println!(
            "  {sat}: {} epochs, {} arcs; slips: LLI {}, gap {}, power {}, geometry-free {}, Melbourne-Wubbena {}; ephemeris changes {}",
            c.epochs,
            c.arcs,
            c.loss_of_lock,
            c.gap,
            c.power_failure,
            c.geometry_free,
            c.melbourne_wubbena,
            c.ephemeris_change
        );
    }
    for (sat, r) in &conv.rejected {
        println!("  {sat}: {} epochs without a usable ephemeris, {} unusable codes", r.no_ephemeris, r.bad_code);
    }
    (arcs, total)
}

/// Bounds (the measured values in the comments, 10 deg mask, standard troposphere removed): the
/// displacement of a fixed antenna is the error of the time differences: the change over the interval
/// of the broadcast orbit and clock errors (about 1 m RMS with a correlation time of an hour or two,
/// i.e. rates of a few tenths of a mm/s), of the troposphere model's error (a few per cent of a slant
/// delay changing by up to 24 cm in 30 s at 10 deg), of the L1 ionosphere (single frequency), and the
/// phase noise and multipath. The vertical is 3-4 times the horizontal: at 79 N no satellite passes
/// overhead and the vertical is solved against the receiver clock change.
#[test]
fn static_antenna_carrier_phase_displacement_l1() {
    let Some(d) = day() else { return };
    let (arcs, total) = print_slips("L1 C/A", &d.l1);
    let s30 = report("L1 C/A, 30 s", &displacements(d, &d.l1, 1));
    let s600 = report("L1 C/A, 10 min", &displacements(d, &d.l1, 20));
    // 30 s: measured 23.7 / 20.6 / 76.7 mm RMS
    assert!(s30[0] < 30.0 && s30[1] < 27.0 && s30[2] < 100.0, "30 s RMS {s30:?} mm");
    // 10 min: the L1 ionosphere changes by decimetres between satellites; 0.34 / 0.32 / 1.45 m measured
    assert!(s600[0] < 450.0 && s600[1] < 420.0 && s600[2] < 1900.0, "10 min RMS {s600:?} mm");
    // slips are found and counted: a day of 31 satellites rising and setting has many arcs; a slip test
    // firing at every other epoch would leave no arc long enough for the 10-min intervals
    assert!(arcs > 100 && total > 0 && total < arcs, "{arcs} arcs, {total} slips");
}

#[test]
fn static_antenna_carrier_phase_displacement_ionosphere_free() {
    let Some(d) = day() else { return };
    let conv = to_obs_epochs(&d.obs, &d.set, &SignalChoice::gps_l1l2_ionosphere_free(), &SlipOptions::default())
        .expect("ionosphere-free epochs");
    print_slips("L1/L2 ionosphere-free", &conv);
    let st30 = displacements(d, &conv, 1);
    let s30 = report("ionosphere-free, 30 s", &st30);
    let st600 = displacements(d, &conv, 20);
    let s600 = report("ionosphere-free, 10 min", &st600);
    // nearly every 30 s interval and most 10 min intervals have 5 satellites tracked throughout
    assert!(st30.ned_mm.len() as f64 > 0.97 * st30.tried as f64, "30 s: {} of {}", st30.ned_mm.len(), st30.tried);
    assert!(st600.ned_mm.len() as f64 > 0.85 * st600.tried as f64, "10 min: {} of {}", st600.ned_mm.len(), st600.tried);
    // 30 s: measured 10.0 / 9.4 / 36.9 mm RMS: the ionosphere gone, the broadcast orbit and clock rates
    // and the troposphere model error are what is left
    assert!(s30[0] < 13.0 && s30[1] < 12.0 && s30[2] < 48.0, "30 s RMS {s30:?} mm");
    // 10 min: measured 75 / 68 / 269 mm RMS: twenty times the interval, the broadcast errors' change
    assert!(s600[0] < 100.0 && s600[1] < 90.0 && s600[2] < 350.0, "10 min RMS {s600:?} mm");
}
