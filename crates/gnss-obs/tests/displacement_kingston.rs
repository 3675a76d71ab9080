//! Real data: TDCP displacements from the NovAtel OEM4 L1 ADR of all tracked satellites on the Kingston 2008
//! drive, over 1 s and chained over 10 s, against the SPAN's INSPVA: its velocity integrated over the same
//! interval (Simpson at 1 Hz for 10 s, trapezoid for 1 s) and its position difference.
//!
//! Data conventions (from `navinst-kingston2008/SOURCE.md` and `tests/kingston_tdcp.rs`): ADR is minus the
//! carrier phase ([`PhaseSign::OppositeToRange`]); satellite positions are at transmit time in the
//! receive-time frame ([`SatStateEpoch::TransmitTimeReceiveFrame`]); L1 wavelength `c / 1575.42 MHz`;
//! INSPVA heights are ellipsoidal. The `dt_sv` column is quantised to 1 us and is not used;
//! `sat_clk_corr_m` (`c dt_s`) is NaN in 63 % of the rows, so a satellite's clock is used only where it is
//! known at every epoch of the interval, else its clock change is taken as zero (known drifts: 0-3 mm/s,
//! the part common to all satellites goes into the receiver clock change). Where known it also jumps by
//! 1-5 m back and forth at some epochs; the outlier test removes the satellite for such an interval.
//!
//! At rest the true displacement is zero, so the TDCP numbers at rest are its own accuracy. While moving,
//! the comparison is limited by the reference: INSPVA is the IMU position (the antenna lever arm is
//! unknown, so a heading change of `dpsi` moves the antenna by `|l| dpsi` more or less than the IMU), the
//! INSPVA velocity is a real-time 1 Hz solution "interpolated to exact seconds" (its integral misses the
//! accelerations between samples), and the INSPVA positions step at GNSS updates.
//!
//! Run with `GINS_DATA=<the recordings directory> cargo test -p gnss-obs --test displacement_kingston -- --nocapture`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use gnss_obs::displacement::{chained_displacement, displacement, with_consistent_satellite_clocks};
use gnss_obs::tdcp::{ObsEpoch, SatObs, TdcpConfig};
use gnss_obs::{Error, ExclusionReason, PhaseSign, SatStateEpoch, SvId};
use ins_core::{Euler, Geodetic, GpsTime, NavState, earth};
use nalgebra::{Matrix3, Vector3};

const C: f64 = gnss_obs::SPEED_OF_LIGHT_MPS;
const LAMBDA_L1_M: f64 = C / 1575.42e6;
const WEEK: u32 = 1485;

fn data_dir() -> Option<PathBuf> {
    let d = std::env::var("GINS_DATA").ok()?;
    let p = PathBuf::from(d);
    let p = if p.is_absolute() { p } else { PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..").join(p) };
    Some(p.join("navinst-kingston2008/csv"))
}

/// A small CSV reader: header names to column indices, rows of f64 (`nan` parses as NaN).
fn read_csv(path: &Path) -> (BTreeMap<String, usize>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().expect("header").split(',').enumerate().map(|(i, h)| (h.trim().to_string(), i)).collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .enumerate()
        .map(|(n, l)| {
            l.split(',')
                .map(|f| f.trim().parse::<f64>().unwrap_or_else(|e| panic!("{}:{}: {f:?}: {e}", path.display(), n + 2)))
                .collect()
        })
        .collect();
    (header, rows)
}

fn time(sow: f64) -> GpsTime {
    GpsTime::from_week_sow(WEEK, sow).unwrap()
}

fn load_inspva(dir: &Path) -> BTreeMap<i64, NavState> {
    let (h, rows) = read_csv(&dir.join("inspva_ref_1hz.csv"));
    let c = |r: &Vec<f64>, k: &str| r[h[k]];
    rows.iter()
        .map(|r| {
            let sow = c(r, "gps_sow_s");
            let g = Geodetic::from_degrees(c(r, "lat_deg"), c(r, "lon_deg"), c(r, "height_m"));
            let v_ned = Vector3::new(c(r, "vn_mps"), c(r, "ve_mps"), -c(r, "vu_mps"));
            let e = Euler::from_degrees(c(r, "roll_deg"), c(r, "pitch_deg"), c(r, "azimuth_deg"));
            (sow.round() as i64, NavState::from_geodetic(time(sow), &g, &v_ned, &e))
        })
        .collect()
}

fn load_obs(dir: &Path) -> BTreeMap<i64, ObsEpoch> {
    let (h, rows) = read_csv(&dir.join("gps_raw_obs_1hz.csv"));
    let c = |r: &Vec<f64>, k: &str| r[h[k]];
    let mut out: BTreeMap<i64, ObsEpoch> = BTreeMap::new();
    for r in &rows {
        let sow = c(r, "gps_sow_s");
        let o = SatObs {
            sv: SvId::gps(c(r, "sv_no") as u8).expect("Kingston sv_no is a GPS PRN"),
            phase_cycles: c(r, "phase_L1"),
            phase_sigma_cycles: c(r, "phase_L1_std"),
            wavelength_m: LAMBDA_L1_M,
            cn0_dbhz: c(r, "c_2_n_L1"),
            lock_time_s: c(r, "lockTime_L1"),
            sat_pos_e_m: Vector3::new(c(r, "sat_x"), c(r, "sat_y"), c(r, "sat_z")),
            sat_vel_e_mps: Vector3::new(c(r, "sat_vx"), c(r, "sat_vy"), c(r, "sat_vz")),
            sat_clock_s: c(r, "sat_clk_corr_m") / C, // may be NaN: see `with_consistent_satellite_clocks`
        };
        let finite = [o.phase_cycles, o.phase_sigma_cycles, o.cn0_dbhz, o.lock_time_s]
            .iter()
            .chain(o.sat_pos_e_m.iter())
            .all(|x| x.is_finite());
        if finite && o.phase_cycles != 0.0 && o.phase_sigma_cycles > 0.0 {
            out.entry(sow.round() as i64)
                .or_insert_with(|| ObsEpoch { time: time(sow), sats: Vec::new() })
                .sats
                .push(o);
        }
    }
    out
}

/// ECEF -> NED at a position.
fn c_en(r_e_m: &Vector3<f64>) -> Matrix3<f64> {
    let g = earth::ecef_to_geodetic(r_e_m);
    earth::c_ne(g.lat_rad, g.lon_rad).transpose()
}

#[derive(Default)]
struct Diffs {
    /// TDCP minus the INSPVA velocity integral, NED, m.
    vs_vel: Vec<Vector3<f64>>,
    /// TDCP minus the INSPVA position difference, NED, m.
    vs_pos: Vec<Vector3<f64>>,
    /// TDCP itself, NED, m (at rest: its error).
    tdcp: Vec<Vector3<f64>>,
    /// INSPVA velocity change over the interval, NED, m/s (a time offset `dt` between the GNSS epochs and
    /// the INSPVA samples shifts the integral by `dv dt`).
    dv: Vec<Vector3<f64>>,
    /// The INSPVA velocity integral minus its position difference, NED, m (the reference's own spread).
    vel_vs_pos: Vec<Vector3<f64>>,
    /// INSPVA heading change over the interval, rad.
    dpsi_rad: Vec<f64>,
    /// Along-track relative differences (TDCP - velocity integral, TDCP - position difference, velocity
    /// integral - position difference) projected on the TDCP displacement, over its length.
    along_rel: Vec<[f64; 3]>,
    /// Cross-track (horizontal, to the right) TDCP - velocity integral over the horizontal TDCP length.
    cross_rel: Vec<f64>,
}

impl Diffs {
    fn push(&mut self, c_en: &Matrix3<f64>, tdcp: &Vector3<f64>, vel_int: &Vector3<f64>, pos_diff: &Vector3<f64>) {
        self.vs_vel.push(c_en * (tdcp - vel_int));
        self.vs_pos.push(c_en * (tdcp - pos_diff));
        self.tdcp.push(c_en * tdcp);
        self.vel_vs_pos.push(c_en * (vel_int - pos_diff));
        let u = tdcp / tdcp.norm().max(1e-9);
        let l = tdcp.norm().max(1e-9);
        let h = c_en * tdcp;
        let eh = c_en * (tdcp - vel_int);
        let lh = h.xy().norm().max(1e-9);
        // right of the track: (e x u) . down for u the horizontal track direction
        self.cross_rel.push((h.x * eh.y - h.y * eh.x) / (lh * lh));
        self.along_rel.push([
            (tdcp - vel_int).dot(&u) / l,
            (tdcp - pos_diff).dot(&u) / l,
            (vel_int - pos_diff).dot(&u) / l,
        ]);
    }
}

/// RMS of N, E, U (m).
fn rms_neu(v: &[Vector3<f64>]) -> [f64; 3] {
    let n = v.len().max(1) as f64;
    let r = |i: usize, s: f64| (v.iter().map(|x| (s * x[i]).powi(2)).sum::<f64>() / n).sqrt();
    [r(0, 1.0), r(1, 1.0), r(2, -1.0)]
}

fn pct_horizontal(v: &[Vector3<f64>], p: f64) -> f64 {
    let mut a: Vec<f64> = v.iter().map(|x| x.xy().norm()).collect();
    a.sort_by(f64::total_cmp);
    a.get(((a.len().max(1) - 1) as f64 * p) as usize).copied().unwrap_or(f64::NAN)
}

fn print(name: &str, d: &Diffs) {
    let f = |v: &[Vector3<f64>]| {
        let r = rms_neu(v);
        format!(
            "RMS N {:.4} E {:.4} U {:.4} m, horizontal p50 {:.4} p95 {:.4} m",
            r[0],
            r[1],
            r[2],
            pct_horizontal(v, 0.5),
            pct_horizontal(v, 0.95)
        )
    };
    println!("{name}: {} intervals", d.tdcp.len());
    println!("    TDCP - INSPVA velocity integral:  {}", f(&d.vs_vel));
    println!("    TDCP - INSPVA position difference: {}", f(&d.vs_pos));
    println!("    TDCP itself:                       {}", f(&d.tdcp));
    println!("    INSPVA velocity integral - position difference: {}", f(&d.vel_vs_pos));
    if d.dv.len() == d.vs_vel.len() && !d.dv.is_empty() {
        let (off, rest) = time_offset(&d.vs_vel, &d.dv);
        println!(
            "    time offset fitted to TDCP - velocity integral = dv * dt: dt = {off:.4} s; after removing it: {}",
            f(&rest)
        );
    }
    let med = |i: usize| {
        let mut a: Vec<f64> = d.along_rel.iter().map(|x| x[i]).collect();
        a.sort_by(f64::total_cmp);
        (
            a.get(a.len() / 4).copied().unwrap_or(f64::NAN),
            a.get(a.len() / 2).copied().unwrap_or(f64::NAN),
            a.get(3 * a.len() / 4).copied().unwrap_or(f64::NAN),
        )
    };
    println!("    along-track relative (p25, p50, p75): T-V {:?}  T-P {:?}  V-P {:?}", med(0), med(1), med(2));
    let mut c = d.cross_rel.clone();
    c.sort_by(f64::total_cmp);
    if !c.is_empty() {
        println!(
            "    cross-track relative T-V (p25, p50, p75): {:.5} {:.5} {:.5}",
            c[c.len() / 4],
            c[c.len() / 2],
            c[3 * c.len() / 4]
        );
        let chunk = d.cross_rel.len().div_ceil(8);
        let meds: Vec<String> = d
            .cross_rel
            .chunks(chunk)
            .map(|ch| {
                let mut a = ch.to_vec();
                a.sort_by(f64::total_cmp);
                format!("{:.4}", a[a.len() / 2])
            })
            .collect();
        println!("    cross-track relative T-V median over 8 consecutive parts of the drive: {}", meds.join(" "));
    }
    if !d.dpsi_rad.is_empty() {
        for (lo, hi) in [(0.0, 2.0), (2.0, 10.0), (10.0, 30.0), (30.0, 360.0)] {
            let sel: Vec<Vector3<f64>> = d
                .vs_vel
                .iter()
                .zip(&d.dpsi_rad)
                .filter(|(_, a)| (lo..hi).contains(&a.to_degrees().abs()))
                .map(|(v, _)| *v)
                .collect();
            let r = rms_neu(&sel);
            println!(
                "    heading change {lo}-{hi} deg: {} intervals, TDCP - velocity integral RMS N {:.4} E {:.4} U {:.4} m, horizontal p50 {:.4}",
                sel.len(),
                r[0],
                r[1],
                r[2],
                pct_horizontal(&sel, 0.5)
            );
        }
    }
}

/// Least-squares `dt` in `e = dv dt`, and what remains.
fn time_offset(e: &[Vector3<f64>], dv: &[Vector3<f64>]) -> (f64, Vec<Vector3<f64>>) {
    let num: f64 = e.iter().zip(dv).map(|(e, v)| e.dot(v)).sum();
    let den: f64 = dv.iter().map(|v| v.norm_squared()).sum();
    let dt = if den > 0.0 { num / den } else { 0.0 };
    (dt, e.iter().zip(dv).map(|(e, v)| e - v * dt).collect())
}

fn dpsi(a: &NavState, b: &NavState) -> f64 {
    ins_core::attitude::wrap_pi(b.euler().heading_rad - a.euler().heading_rad)
}

/// Speed class of an interval from the INSPVA speeds at its epochs.
fn class(navs: &[&NavState]) -> Option<bool> {
    let speeds: Vec<f64> = navs.iter().map(|n| n.vel_e_mps.norm()).collect();
    if speeds.iter().all(|s| *s < 0.05) {
        Some(false)
    } else if speeds.iter().all(|s| *s > 1.0) {
        Some(true)
    } else {
        None
    }
}

#[test]
fn kingston_tdcp_displacement_against_inspva() {
    let Some(dir) = data_dir() else {
        println!("skipped: GINS_DATA not set");
        return;
    };
    let ins = load_inspva(&dir);
    let obs = load_obs(&dir);
    let cfg = TdcpConfig::new(PhaseSign::OppositeToRange, SatStateEpoch::TransmitTimeReceiveFrame);

    // 1-s displacements
    let (mut rest1, mut mov1) = (Diffs::default(), Diffs::default());
    let (mut n1, mut fail1, mut used1, mut outliers1) = (0usize, 0usize, 0usize, 0usize);
    // failed intervals: by usable satellites (0..=4), then their lock resets, mask, residual and
    // not-in-both-epochs exclusions
    let mut why1 = [0usize; 9];
    let (mut clock_rest, mut clock_mov, mut rrms_rest, mut rrms_mov) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (t, e2) in &obs {
        let (Some(e1), Some(a), Some(b)) = (obs.get(&(t - 1)), ins.get(&(t - 1)), ins.get(t)) else { continue };
        let Some(moving) = class(&[a, b]) else { continue };
        let pair = with_consistent_satellite_clocks(&[(*e1).clone(), e2.clone()]);
        n1 += 1;
        match displacement(&pair[0], &pair[1], &a.pos_e_m, &b.pos_e_m, &cfg) {
            Ok(d) => {
                used1 += d.satellites_used;
                outliers1 += d.excluded.iter().filter(|x| matches!(x.reason, ExclusionReason::Residual { .. })).count();
                let vel_int = (a.vel_e_mps + b.vel_e_mps) * (0.5 * (b.time - a.time));
                let pos_diff = b.pos_e_m - a.pos_e_m;
                let target = if moving { &mut mov1 } else { &mut rest1 };
                target.push(&c_en(&a.pos_e_m), &d.dr_e_m, &vel_int, &pos_diff);
                if moving {
                    clock_mov.push(d.clock_change_m);
                    rrms_mov.push(d.residual_rms_m);
                } else {
                    clock_rest.push(d.clock_change_m);
                    rrms_rest.push(d.residual_rms_m);
                }
                target.dpsi_rad.push(dpsi(a, b));
                target.dv.push(c_en(&a.pos_e_m) * (b.vel_e_mps - a.vel_e_mps));
            }
            Err(Error::TooFewSatellites { usable, excluded }) => {
                fail1 += 1;
                why1[usable.min(4)] += 1;
                for x in &excluded {
                    match x.reason {
                        ExclusionReason::LockReset { .. } => why1[5] += 1,
                        ExclusionReason::BelowMask { .. } => why1[6] += 1,
                        ExclusionReason::Residual { .. } => why1[7] += 1,
                        ExclusionReason::NotInBothEpochs => why1[8] += 1,
                        _ => {}
                    }
                }
            }
            Err(e) => panic!("{t}: {e}"),
        }
    }
    let ok1 = n1 - fail1;
    println!(
        "1 s: {n1} intervals at rest or moving > 1 m/s, {fail1} with < 5 usable satellites; mean {:.2} satellites used, {outliers1} outlier exclusions",
        used1 as f64 / ok1.max(1) as f64
    );
    println!(
        "1 s receiver clock change |.| p50/p95: rest {:.3}/{:.3} m, moving {:.3}/{:.3} m; residual RMS p50/p95: rest {:.4}/{:.4} m, moving {:.4}/{:.4} m",
        pct(&clock_rest, 0.5),
        pct(&clock_rest, 0.95),
        pct(&clock_mov, 0.5),
        pct(&clock_mov, 0.95),
        pct(&rrms_rest, 0.5),
        pct(&rrms_rest, 0.95),
        pct(&rrms_mov, 0.5),
        pct(&rrms_mov, 0.95)
    );
    println!(
        "1 s failures: usable 0-4 satellites {:?}; their exclusions: lock reset {}, below mask {}, residual {}, not in both epochs {}",
        &why1[..5],
        why1[5],
        why1[6],
        why1[7],
        why1[8]
    );
    print("1 s at rest", &rest1);
    print("1 s moving > 1 m/s", &mov1);

    // 10-s chained displacements, windows starting every second
    let (mut rest10, mut mov10) = (Diffs::default(), Diffs::default());
    // TDCP at rest (its error), split by whether every satellite clock is known in the window
    let (mut rest10_clocks, mut rest10_noclocks) = (Vec::new(), Vec::new());
    let (mut n10, mut fail10) = (0usize, 0usize);
    // chained minus the direct 10-s solve (t0 -> t10 in one difference), NED, m; formal sigmas, m
    let (mut chain_vs_direct, mut sigma10_mov) = (Vec::new(), Vec::new());
    for t0 in obs.keys() {
        let ts: Vec<i64> = (0..=10).map(|k| t0 + k).collect();
        let (Some(es), Some(ns)) = (
            ts.iter().map(|t| obs.get(t)).collect::<Option<Vec<_>>>(),
            ts.iter().map(|t| ins.get(t)).collect::<Option<Vec<_>>>(),
        ) else {
            continue;
        };
        let Some(moving) = class(&ns) else { continue };
        let epochs = with_consistent_satellite_clocks(&es.iter().map(|e| (*e).clone()).collect::<Vec<_>>());
        let guesses: Vec<Vector3<f64>> = ns.iter().map(|n| n.pos_e_m).collect();
        n10 += 1;
        match chained_displacement(&epochs, &ns[0].pos_e_m, &guesses, &cfg) {
            Ok((dr, cov)) => {
                if moving {
                    sigma10_mov.push(cov.trace().sqrt());
                    if let Ok(d) = displacement(&epochs[0], &epochs[10], &ns[0].pos_e_m, &ns[10].pos_e_m, &cfg) {
                        chain_vs_direct.push(c_en(&ns[0].pos_e_m) * (dr - d.dr_e_m));
                    }
                }
                // Simpson's rule over the 11 velocity samples at 1 s
                let vel_int = ns
                    .iter()
                    .enumerate()
                    .map(|(k, n)| {
                        n.vel_e_mps
                            * if k == 0 || k == 10 {
                                1.0
                            } else if k % 2 == 1 {
                                4.0
                            } else {
                                2.0
                            }
                    })
                    .sum::<Vector3<f64>>()
                    / 3.0;
                let pos_diff = ns[10].pos_e_m - ns[0].pos_e_m;
                let target = if moving { &mut mov10 } else { &mut rest10 };
                target.push(&c_en(&ns[0].pos_e_m), &dr, &vel_int, &pos_diff);
                if !moving {
                    let all_clocks = epochs.iter().all(|e| e.sats.iter().all(|o| o.sat_clock_s != 0.0));
                    let c = if all_clocks { &mut rest10_clocks } else { &mut rest10_noclocks };
                    c.push(c_en(&ns[0].pos_e_m) * dr);
                }
                target.dpsi_rad.push(dpsi(ns[0], ns[10]));
                target.dv.push(c_en(&ns[0].pos_e_m) * (ns[10].vel_e_mps - ns[0].vel_e_mps));
            }
            Err(Error::TooFewSatellites { .. }) => fail10 += 1,
            Err(e) => panic!("{t0}: {e}"),
        }
    }
    println!("10 s: {n10} windows at rest or moving > 1 m/s, {fail10} with an interval of < 5 usable satellites");
    let r = rms_neu(&chain_vs_direct);
    println!(
        "10 s moving: formal 3-D sigma (summed, an upper bound) p50 {:.4} m p95 {:.4} m; chained - direct 10-s solve ({} windows): RMS N {:.4} E {:.4} U {:.4} m, horizontal p50 {:.4} p95 {:.4} m",
        pct(&sigma10_mov, 0.5),
        pct(&sigma10_mov, 0.95),
        chain_vs_direct.len(),
        r[0],
        r[1],
        r[2],
        pct_horizontal(&chain_vs_direct, 0.5),
        pct_horizontal(&chain_vs_direct, 0.95)
    );
    for (name, v) in
        [("all satellite clocks known", &rest10_clocks), ("some clock changes taken as zero", &rest10_noclocks)]
    {
        let r = rms_neu(v);
        println!("10 s at rest, {name}: {} windows, TDCP RMS N {:.4} E {:.4} U {:.4} m", v.len(), r[0], r[1], r[2]);
    }
    print("10 s at rest", &rest10);
    print("10 s moving > 1 m/s", &mov10);

    // Measured (2026-12-13, release build; the same in debug), RMS per axis N / E / U:
    //   1 s, 3247 intervals (347 with < 5 usable satellites, 232 of them with 4: mostly satellites lost
    //   between the epochs in the downtown streets, then lock resets), 7.0 satellites used on average:
    //     at rest (878):   TDCP itself 3.8 / 2.1 / 6.2 mm; TDCP - velocity integral 7.4 / 5.2 / 7.6 mm
    //     moving (2022):   TDCP - velocity integral 55 / 49 / 41 mm (horizontal p50 51 mm); TDCP - position
    //                      difference 105 / 101 / 63 mm; post-fit residual RMS p50 3.3 mm, p95 14.5 mm
    //   10 s chained, 2736 windows (837 with an interval of < 5 satellites):
    //     at rest (669):   TDCP itself 16 / 13 / 20 mm (8 / 10 / 13 mm where every satellite clock is known,
    //                      24 / 17 / 27 mm where some clock changes are taken as zero: the satellite clock
    //                      drift of 0-3 mm/s limits it); TDCP - velocity integral 35 / 35 / 30 mm
    //     moving (1230):   TDCP - velocity integral 449 / 338 / 224 mm (horizontal p50 0.36 m), TDCP -
    //                      position difference 643 / 715 / 424 mm; but INSPVA's velocity integral minus its
    //                      own position difference is 592 / 696 / 405 mm, the TDCP chain agrees with the direct
    //                      10-s TDCP solve to 14 mm horizontal p50, its formal (upper-bound) sigma is 59 mm p50,
    //                      a 3-sigma / 1-cm outlier test changes nothing, and the differences are neither a
    //                      time offset (fitted 1 ms), nor a scale (along-track median 0.04 %), nor heading-
    //                      dependent (a lever arm): a slowly varying ~3 cm/s horizontal velocity error, which
    //                      points at the real-time INSPVA velocity. The reference limits the moving numbers.
    // The bounds keep about 50 % margin.
    assert!(n1 > 3000 && fail1 * 100 < 15 * n1, "{n1} intervals, {fail1} failed");
    assert!(rest1.tdcp.len() > 800 && mov1.tdcp.len() > 1800);
    for (name, v, bound) in [
        ("1 s at rest, TDCP", &rest1.tdcp, 0.01),
        ("1 s at rest, TDCP - velocity integral", &rest1.vs_vel, 0.012),
        ("1 s moving, TDCP - velocity integral", &mov1.vs_vel, 0.08),
        ("10 s at rest, TDCP", &rest10.tdcp, 0.03),
        ("10 s at rest with known clocks, TDCP", &rest10_clocks, 0.02),
        ("10 s at rest, TDCP - velocity integral", &rest10.vs_vel, 0.05),
        ("10 s moving, TDCP - velocity integral", &mov10.vs_vel, 0.7),
    ] {
        let r = rms_neu(v);
        assert!(r.iter().all(|x| *x < bound), "{name}: RMS N/E/U {r:?} m, bound {bound} m");
    }
    // the velocity integral is the better reference (the INSPVA positions step at GNSS updates)
    assert!(pct_horizontal(&mov1.vs_vel, 0.5) < pct_horizontal(&mov1.vs_pos, 0.5));
    assert!(pct_horizontal(&rest10.vs_vel, 0.95) < pct_horizontal(&rest10.vs_pos, 0.95));
    assert!(mov10.tdcp.len() > 1000 && rest10.tdcp.len() > 500);
    assert!(pct_horizontal(&chain_vs_direct, 0.5) < 0.03);
}

fn pct(v: &[f64], p: f64) -> f64 {
    let mut a: Vec<f64> = v.iter().map(|x| x.abs()).collect();
    a.sort_by(f64::total_cmp);
    a.get(((a.len().max(1) - 1) as f64 * p) as usize).copied().unwrap_or(f64::NAN)
}
