//! TDCP displacement on simulated data: satellites on circular Kepler orbits, a car on a turning,
//! accelerating trajectory with the antenna on a lever arm, a drifting receiver clock, carrier phases formed
//! in the inertial frame with the exact light time and 3 mm white noise per phase.

use gnss_obs::displacement::{DisplacementOptions, chained_displacement, displacement, displacement_with};
use gnss_obs::tdcp::{ExclusionReason, ObsEpoch, SatObs, TdcpConfig, elevation_rad};
use gnss_obs::{Error, PhaseSign, SatStateEpoch, SvId};
use ins_core::truth::{Trajectory, TurnTrajectory};
use ins_core::{Geodetic, GpsTime, earth};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

const C: f64 = gnss_obs::SPEED_OF_LIGHT_MPS;
const LAMBDA_L1_M: f64 = C / 1575.42e6;
const T0_SOW: f64 = 152143.0;
const PHASE_NOISE_M: f64 = 0.003;

/// ECI -> ECEF coordinate rotation by the Earth angle.
fn r3(theta: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
}

struct Sat {
    sv: SvId,
    raan: f64,
    u0: f64,
    clock_a0_s: f64,
    clock_a1: f64,
    ambiguity: f64,
}

const A_SAT_M: f64 = 26_560_000.0;
const INC: f64 = 0.9599; // 55 deg

impl Sat {
    /// Inertial position at time t (s since T0).
    fn eci(&self, t: f64) -> Vector3<f64> {
        let n = (earth::GM_M3PS2 / A_SAT_M.powi(3)).sqrt();
        let u = self.u0 + n * t;
        let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.raan)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), INC);
        rot * (Vector3::new(u.cos(), u.sin(), 0.0) * A_SAT_M)
    }
    fn clock(&self, t: f64) -> f64 {
        self.clock_a0_s + self.clock_a1 * t
    }
}

fn constellation() -> Vec<Sat> {
    let mut v = Vec::new();
    for p in 0..8 {
        for k in 0..4 {
            let id = p * 4 + k + 1;
            v.push(Sat {
                sv: SvId::gps(id as u8).expect("PRN 1 to 32"),
                raan: p as f64 * std::f64::consts::TAU / 8.0,
                u0: k as f64 * std::f64::consts::TAU / 4.0 + p as f64 * 0.4,
                clock_a0_s: 1e-5 * ((id * 7) % 11) as f64 - 5e-5,
                clock_a1: 1e-10 * ((id * 3) % 5) as f64,
                ambiguity: 1000.0 * id as f64 + 0.3,
            });
        }
    }
    v
}

fn traj() -> TurnTrajectory {
    TurnTrajectory {
        origin: Geodetic::from_degrees(44.23, -76.47, 80.0),
        speed0_mps: 12.0,
        accel_mps2: 0.5,
        heading0_rad: 1.0,
        turn_rate_radps: 0.15,
    }
}

const LEVER: Vector3<f64> = Vector3::new(0.5, -0.2, -1.3);

/// The true antenna position at t (s since T0), ECEF, m.
fn antenna(t: f64) -> Vector3<f64> {
    let p = traj().at(t);
    p.pos_e_m + p.att_be * LEVER
}

/// Receiver clock offset, s: 200 us and a drift of 0.4 ppm (120 m/s of clock change).
fn rx_clock(t: f64) -> f64 {
    2e-4 + 4e-7 * t
}

/// Deterministic standard normal numbers (splitmix64 + Box-Muller), no extra dependency.
struct Gauss(u64);
impl Gauss {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// The observations at receive time t (s since T0), NovAtel ADR sign, satellite positions at transmit time
/// in the receive-time frame, satellites above 15 deg at t = 0, phase noise `noise_m` (m, per phase).
fn epoch(t: f64, noise_m: f64, rng: &mut Gauss) -> ObsEpoch {
    let w = earth::OMEGA_IE_RADPS;
    let ra_e = antenna(t);
    let ra_i = r3(w * t).transpose() * ra_e;
    let ra0 = antenna(0.0);
    let mut sats = Vec::new();
    for s in constellation() {
        if elevation_rad(&ra0, &s.eci(0.0)) < 15f64.to_radians() {
            continue;
        }
        let mut tau = 0.07;
        for _ in 0..20 {
            tau = (s.eci(t - tau) - ra_i).norm() / C;
        }
        let rho = C * tau;
        let carrier_range_m = rho + C * (rx_clock(t) - s.clock(t - tau)) + noise_m * rng.normal();
        sats.push(SatObs {
            sv: s.sv,
            phase_cycles: -(carrier_range_m / LAMBDA_L1_M + s.ambiguity),
            phase_sigma_cycles: PHASE_NOISE_M / LAMBDA_L1_M,
            wavelength_m: LAMBDA_L1_M,
            cn0_dbhz: 45.0,
            lock_time_s: 500.0 + t,
            sat_pos_e_m: r3(w * t) * s.eci(t - tau),
            sat_vel_e_mps: Vector3::zeros(),
            sat_clock_s: s.clock(t - tau),
        });
    }
    ObsEpoch { time: GpsTime::from_week_sow(1485, T0_SOW).unwrap().add_seconds(t), sats }
}

fn cfg() -> TdcpConfig {
    TdcpConfig::new(PhaseSign::OppositeToRange, SatStateEpoch::TransmitTimeReceiveFrame)
}

#[test]
fn error_free_displacement_is_exact() {
    let mut rng = Gauss(1);
    for (t1, t2) in [(0.0, 1.0), (3.0, 13.0)] {
        let (e1, e2) = (epoch(t1, 0.0, &mut rng), epoch(t2, 0.0, &mut rng));
        assert!(e2.sats.len() >= 7, "{} satellites", e2.sats.len());
        // a guess 5 m off: Gauss-Newton converges from it
        let guess = antenna(t2) + Vector3::new(5.0, -3.0, 2.0);
        let d = displacement(&e1, &e2, &antenna(t1), &guess, &cfg()).unwrap();
        let truth = antenna(t2) - antenna(t1);
        // 0.1 mm: the model is exact (same light-time physics); residual numerical error only
        assert!((d.dr_e_m - truth).norm() < 1e-4, "{t1}->{t2}: {:?}", d.dr_e_m - truth);
        let clock_truth = C * (rx_clock(t2) - rx_clock(t1));
        assert!((d.clock_change_m - clock_truth).abs() < 1e-4, "{} vs {clock_truth}", d.clock_change_m);
        assert!(d.residual_rms_m < 1e-4);
        assert_eq!(d.satellites_used, e2.sats.len());
        assert!(d.excluded.is_empty());
        assert!(truth.norm() > 10.0); // the car really moved
    }
}

#[test]
fn noisy_one_second_and_chained_ten_seconds() {
    let mut rng = Gauss(42);
    let epochs: Vec<ObsEpoch> = (0..=10).map(|k| epoch(k as f64, PHASE_NOISE_M, &mut rng)).collect();
    // the start position is known to metres (a code fix), the guesses are 2 m off and wander
    let r_start = antenna(0.0) + Vector3::new(1.5, -1.0, 2.0);
    let guesses: Vec<Vector3<f64>> =
        (0..=10).map(|k| antenna(k as f64) + Vector3::new(2.0, 0.3 * k as f64, -1.0)).collect();
    let g0 = traj().origin;
    let c_en = earth::c_ne(g0.lat_rad, g0.lon_rad).transpose();
    let (mut sum2, mut worst_h, mut worst_3d) = (0.0, 0.0f64, 0.0f64);
    for k in 1..=10 {
        let d = displacement(&epochs[k - 1], &epochs[k], &antenna((k - 1) as f64), &guesses[k], &cfg()).unwrap();
        let e_n = c_en * (d.dr_e_m - (antenna(k as f64) - antenna((k - 1) as f64)));
        assert!(d.excluded.is_empty(), "{:?}", d.excluded);
        assert_eq!(d.satellites_used, epochs[k].sats.len());
        println!(
            "{k}: {} satellites, error N {:+.2} E {:+.2} D {:+.2} mm, formal 3-D sigma {:.2} mm",
            d.satellites_used,
            e_n.x * 1e3,
            e_n.y * 1e3,
            e_n.z * 1e3,
            d.cov_e_m2.trace().sqrt() * 1e3
        );
        sum2 += e_n.norm_squared();
        worst_h = worst_h.max(e_n.xy().norm());
        worst_3d = worst_3d.max(e_n.norm());
        // the formal sigma holds the floor 3 mm / sin(elevation) weights, above the simulated 3 mm
        assert!(d.cov_e_m2.trace().sqrt() < 0.02);
    }
    let rms = (sum2 / 10.0).sqrt();
    println!(
        "1-s errors: 3-D RMS {:.2} mm, worst horizontal {:.2} mm, worst 3-D {:.2} mm",
        rms * 1e3,
        worst_h * 1e3,
        worst_3d * 1e3
    );
    // 3 mm per phase is 4.2 mm per time difference; 8 satellites above 15 deg with the clock estimated give
    // a PDOP near 2 (mostly vertical), so a 3-D RMS of about 8 mm: below 1 cm RMS and horizontally, 3-D
    // within 2 cm (3 sigma) every second.
    assert!(rms < 0.01, "1-s 3-D RMS {rms} m");
    assert!(worst_h < 0.01, "1-s horizontal {worst_h} m");
    assert!(worst_3d < 0.02, "1-s 3-D {worst_3d} m");
    let (total, cov) = chained_displacement(&epochs, &r_start, &guesses, &cfg()).unwrap();
    let err = (total - (antenna(10.0) - antenna(0.0))).norm();
    println!(
        "chained 10-s displacement error: {:.2} mm (formal 3-D sigma {:.2} mm)",
        err * 1e3,
        cov.trace().sqrt() * 1e3
    );
    // a random walk of 10 one-second errors of a few mm, plus the start position error of ~3 m times the
    // line-of-sight rotation (2e-4 rad/s): well below 3 cm
    assert!(err < 0.03, "10-s error {err} m");
    // the summed covariance is an upper bound (the intermediate epochs' noise cancels in the sum): 10 times
    // the 1-s formal variance
    assert!(cov.trace().sqrt() < 0.06);
}

#[test]
fn formal_covariance_is_consistent_with_the_errors() {
    let mut rng = Gauss(7);
    let mut cfg = cfg();
    cfg.sigma_floor_zenith_m = 1e-4; // the reported sigma (the simulated 3 mm) sets the weights
    let n = 200;
    let mut chi2 = 0.0;
    for i in 0..n {
        let t = (i % 20) as f64;
        let (e1, e2) = (epoch(t, PHASE_NOISE_M, &mut rng), epoch(t + 1.0, PHASE_NOISE_M, &mut rng));
        let d = displacement(&e1, &e2, &antenna(t), &antenna(t + 1.0), &cfg).unwrap();
        let e = d.dr_e_m - (antenna(t + 1.0) - antenna(t));
        chi2 += (e.transpose() * d.cov_e_m2.try_inverse().unwrap() * e)[0];
    }
    let mean = chi2 / n as f64;
    // chi-square with 3 degrees of freedom: mean 3, the mean of 200 has a sigma of sqrt(6 / 200) = 0.17
    assert!((2.4..3.6).contains(&mean), "mean chi2 {mean}");
}

#[test]
fn one_cycle_slip_is_excluded() {
    let mut rng = Gauss(3);
    let (e1, mut e2) = (epoch(0.0, PHASE_NOISE_M, &mut rng), epoch(1.0, PHASE_NOISE_M, &mut rng));
    let slipped = e2.sats[2].sv;
    e2.sats[2].phase_cycles += 1.0;
    let reset = e2.sats[4].sv;
    e2.sats[4].lock_time_s = 0.3;
    let d = displacement(&e1, &e2, &antenna(0.0), &antenna(1.0), &cfg()).unwrap();
    assert_eq!(d.satellites_used, e2.sats.len() - 2);
    assert!(!d.used.contains(&slipped) && !d.used.contains(&reset));
    let why = |sv| d.excluded.iter().find(|x| x.sv == sv).unwrap().reason;
    match why(slipped) {
        // one L1 cycle, 0.19 m, of which a fraction 1 - h (h the satellite's leverage, up to 0.7 for the
        // satellite that alone fixes a direction) shows in the residual; the rest leaks into the first solve
        ExclusionReason::Residual { residual_m, threshold_m } => {
            assert!(residual_m.abs() > 0.02 && residual_m.abs() < LAMBDA_L1_M + 0.01, "{residual_m}");
            assert!(threshold_m < residual_m.abs());
        }
        r => panic!("{r:?}"),
    }
    assert!(matches!(why(reset), ExclusionReason::LockReset { .. }));
    // the result is exactly the solve without the two satellites
    let drop = |e: &ObsEpoch| ObsEpoch {
        time: e.time,
        sats: e.sats.iter().filter(|o| o.sv != slipped && o.sv != reset).copied().collect(),
    };
    let clean = displacement(&drop(&e1), &drop(&e2), &antenna(0.0), &antenna(1.0), &cfg()).unwrap();
    // (to 1 um: the two solves start Gauss-Newton from different points; ranges of 2e7 m carry 4e-9 m rounding)
    assert!((clean.dr_e_m - d.dr_e_m).norm() < 1e-6);
    assert_eq!(clean.used, d.used);
    assert!(clean.excluded.is_empty());
    let err = (d.dr_e_m - (antenna(1.0) - antenna(0.0))).norm();
    let sigma = d.cov_e_m2.trace().sqrt();
    println!("error after the exclusions (6 satellites left): {:.2} mm, formal {:.2} mm", err * 1e3, sigma * 1e3);
    assert!(err < 3.0 * sigma, "{err} against a formal 3-D sigma {sigma}");
}

fn subset(e: &ObsEpoch, n: usize) -> ObsEpoch {
    ObsEpoch { time: e.time, sats: e.sats.iter().take(n).copied().collect() }
}

#[test]
fn five_satellites_needed() {
    let mut rng = Gauss(5);
    let (f1, f2) = (epoch(0.0, PHASE_NOISE_M, &mut rng), epoch(1.0, PHASE_NOISE_M, &mut rng));
    let (r1, r2) = (antenna(0.0), antenna(1.0));
    let ok = displacement(&subset(&f1, 5), &subset(&f2, 5), &r1, &r2, &cfg()).unwrap();
    assert_eq!(ok.satellites_used, 5);
    match displacement(&subset(&f1, 4), &subset(&f2, 4), &r1, &r2, &cfg()) {
        Err(Error::TooFewSatellites { usable: 4, .. }) => {}
        r => panic!("{r:?}"),
    }
    // five satellites with a slip: detected but not identifiable (one redundancy) -> an error, not a guess
    let mut s2 = subset(&f2, 5);
    s2.sats[0].phase_cycles += 1.0;
    match displacement(&subset(&f1, 5), &s2, &r1, &r2, &cfg()) {
        Err(Error::TooFewSatellites { usable: 4, excluded }) => assert_eq!(excluded.len(), 1),
        r => panic!("{r:?}"),
    }
    // four allowed explicitly: a solution without redundancy
    let opts = DisplacementOptions { min_satellites: 4, ..DisplacementOptions::default() };
    let d = displacement_with(&subset(&f1, 4), &subset(&f2, 4), &r1, &r2, &cfg(), &opts).unwrap();
    assert!(d.residual_rms_m < 1e-9);
    // five tracked, one below a raised mask -> too few
    let high = TdcpConfig { elevation_mask_rad: 85f64.to_radians(), ..cfg() };
    assert!(matches!(
        displacement(&subset(&f1, 5), &subset(&f2, 5), &r1, &r2, &high),
        Err(Error::TooFewSatellites { .. })
    ));
}

#[test]
fn invalid_inputs_are_errors() {
    let mut rng = Gauss(9);
    let (e1, e2) = (epoch(0.0, 0.0, &mut rng), epoch(1.0, 0.0, &mut rng));
    let (r1, r2) = (antenna(0.0), antenna(1.0));
    let nan = Vector3::new(f64::NAN, 0.0, 0.0);
    assert!(matches!(displacement(&e1, &e2, &(r1 + nan), &r2, &cfg()), Err(Error::NonFinite { .. })));
    assert!(matches!(displacement(&e1, &e2, &r1, &(r2 + nan), &cfg()), Err(Error::NonFinite { .. })));
    let mut bad = e2.clone();
    bad.sats[0].phase_cycles = f64::INFINITY;
    assert!(matches!(displacement(&e1, &bad, &r1, &r2, &cfg()), Err(Error::NonFinite { .. })));
    let mut bad = e1.clone();
    bad.sats[1].sat_pos_e_m.z = f64::NAN;
    assert!(matches!(displacement(&bad, &e2, &r1, &r2, &cfg()), Err(Error::NonFinite { .. })));
    // reversed interval, duplicated satellite, bad options
    assert!(matches!(displacement(&e2, &e1, &r2, &r1, &cfg()), Err(Error::OutOfRange { .. })));
    let mut dup = e2.clone();
    dup.sats.push(dup.sats[0]);
    assert!(matches!(displacement(&e1, &dup, &r1, &r2, &cfg()), Err(Error::DuplicateSatellite { .. })));
    for opts in [
        DisplacementOptions { outlier_sigmas: f64::NAN, ..Default::default() },
        DisplacementOptions { outlier_floor_m: -1.0, ..Default::default() },
        DisplacementOptions { min_satellites: 3, ..Default::default() },
        DisplacementOptions { iterations: 0, ..Default::default() },
    ] {
        assert!(displacement_with(&e1, &e2, &r1, &r2, &cfg(), &opts).is_err(), "{opts:?}");
    }
    // chained: length mismatch, too few epochs, non-finite guess
    let es = vec![e1.clone(), e2.clone()];
    assert!(chained_displacement(&es, &r1, &[r1], &cfg()).is_err());
    assert!(chained_displacement(&es[..1], &r1, &[r1], &cfg()).is_err());
    assert!(chained_displacement(&es, &r1, &[r1, nan], &cfg()).is_err());
    assert!(chained_displacement(&es, &r1, &[r1, r2], &cfg()).is_ok());
}

#[test]
fn phase_sign_convention_is_honoured() {
    let mut rng = Gauss(11);
    let (e1, e2) = (epoch(0.0, PHASE_NOISE_M, &mut rng), epoch(1.0, PHASE_NOISE_M, &mut rng));
    let flip = |e: &ObsEpoch| ObsEpoch {
        time: e.time,
        sats: e.sats.iter().map(|o| SatObs { phase_cycles: -o.phase_cycles, ..*o }).collect(),
    };
    let d = displacement(&e1, &e2, &antenna(0.0), &antenna(1.0), &cfg()).unwrap();
    let same = TdcpConfig { phase_sign: PhaseSign::SameAsRange, ..cfg() };
    let f = displacement(&flip(&e1), &flip(&e2), &antenna(0.0), &antenna(1.0), &same).unwrap();
    assert!((d.dr_e_m - f.dr_e_m).norm() < 1e-9);
    // the wrong sign: the phases then say the range shrinks by what it grew, nothing fits
    let wrong = displacement(&e1, &e2, &antenna(0.0), &antenna(1.0), &same);
    assert!(wrong.is_err() || wrong.unwrap().residual_rms_m > 1.0);
}

#[test]
fn satellite_clock_change_is_applied() {
    let mut rng = Gauss(13);
    let (e1, mut e2) = (epoch(0.0, 0.0, &mut rng), epoch(1.0, 0.0, &mut rng));
    // a satellite clock change the phase does not show is an error of c * d(dt_s) on that satellite:
    // 10 cm is an outlier and goes
    e2.sats[3].sat_clock_s += 0.1 / C;
    let d = displacement(&e1, &e2, &antenna(0.0), &antenna(1.0), &cfg()).unwrap();
    assert_eq!(d.excluded.len(), 1);
    assert_eq!(d.excluded[0].sv, e2.sats[3].sv);
}

proptest::proptest! {
    /// Integer ambiguities per satellite, a common receiver clock jump and a metre-level guess error do not
    /// change the displacement.
    #[test]
    fn invariant_to_ambiguities_clock_jumps_and_guess(
        n in proptest::collection::vec(-1_000_000i32..1_000_000, 16),
        jump_m in -1.0e5f64..1.0e5,
        guess in proptest::array::uniform3(-20.0f64..20.0),
        t in 0.0f64..50.0,
    ) {
        let mut rng = Gauss(17);
        let (e1, e2) = (epoch(t, 0.0, &mut rng), epoch(t + 1.0, 0.0, &mut rng));
        let base = displacement(&e1, &e2, &antenna(t), &antenna(t + 1.0), &cfg()).unwrap();
        let shift = |e: &ObsEpoch, clock_m: f64| ObsEpoch {
            time: e.time,
            sats: e
                .sats
                .iter()
                .map(|o| SatObs {
                    phase_cycles: o.phase_cycles + f64::from(n[usize::from(o.sv.prn()) % 16]) - clock_m / LAMBDA_L1_M,
                    ..*o
                })
                .collect(),
        };
        let g = antenna(t + 1.0) + Vector3::from(guess);
        let d = displacement(&shift(&e1, 0.0), &shift(&e2, jump_m), &antenna(t), &g, &cfg()).unwrap();
        // 0.1 mm: phases of 1e8 cycles carry 1e-8 cycles of rounding, and the guess changes the weights
        // (elevations at the guess) only by micro-radians
        proptest::prop_assert!((d.dr_e_m - base.dr_e_m).norm() < 1e-4, "{:?}", d.dr_e_m - base.dr_e_m);
        proptest::prop_assert!((d.clock_change_m - base.clock_change_m - jump_m).abs() < 1e-3);
    }
}

#[test]
fn unknown_satellite_clocks_become_zero_throughout() {
    let mut rng = Gauss(19);
    let mut es: Vec<ObsEpoch> = (0..3).map(|k| epoch(k as f64, 0.0, &mut rng)).collect();
    let sv = es[1].sats[0].sv;
    es[1].sats[0].sat_clock_s = f64::NAN;
    let fixed = gnss_obs::with_consistent_satellite_clocks(&es);
    for e in &fixed {
        for o in &e.sats {
            if o.sv == sv {
                assert_eq!(o.sat_clock_s, 0.0);
            } else {
                assert!(o.sat_clock_s != 0.0 && o.sat_clock_s.is_finite());
            }
        }
    }
    // the NaN is an error as given, and fine after the fix (the simulated clock drifts by 0.1-0.4 ns/s,
    // 3-12 cm/s: excluded as an outlier, or absorbed)
    assert!(matches!(displacement(&es[0], &es[1], &antenna(0.0), &antenna(1.0), &cfg()), Err(Error::NonFinite { .. })));
    assert!(displacement(&fixed[0], &fixed[1], &antenna(0.0), &antenna(1.0), &cfg()).is_ok());
}
