//! Double differences on simulated data: satellites on circular Kepler orbits generated here, a car on a
//! turning, accelerating trajectory, carrier phases formed in the inertial frame with the exact light time.

use gnss_obs::tdcp::{
    ExclusionReason, ObsEpoch, SatObs, TdcpConfig, double_differences, elevation_rad, select_satellites,
};
use gnss_obs::{Error, LeverArmBlock, PhaseSign, SatStateEpoch, SvId};
use ins_core::truth::{Trajectory, TurnTrajectory};
use ins_core::{Geodetic, GpsTime, NavState, earth};
use ins_kf::BlockId;
use nalgebra::{DMatrix, Matrix3, UnitQuaternion, Vector3};
use proptest::prelude::*;

const C: f64 = gnss_obs::SPEED_OF_LIGHT_MPS;
const LAMBDA_L1_M: f64 = C / 1575.42e6;
const T0_SOW: f64 = 152143.0;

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
    cn0: f64,
}

const A_SAT_M: f64 = 26_560_000.0;
const INC: f64 = 0.9599; // 55 deg

impl Sat {
    /// Inertial position and velocity at time t (s since T0).
    fn eci(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let n = (earth::GM_M3PS2 / A_SAT_M.powi(3)).sqrt();
        let u = self.u0 + n * t;
        let p_orb = Vector3::new(u.cos(), u.sin(), 0.0) * A_SAT_M;
        let v_orb = Vector3::new(-u.sin(), u.cos(), 0.0) * A_SAT_M * n;
        let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.raan)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), INC);
        (rot * p_orb, rot * v_orb)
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
                cn0: 35.0 + ((id * 13) % 17) as f64,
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

fn nav_at(t: f64) -> NavState {
    let p = traj().at(t);
    NavState {
        time: GpsTime::from_week_sow(1485, T0_SOW).unwrap().add_seconds(t),
        pos_e_m: p.pos_e_m,
        vel_e_mps: p.vel_e_mps,
        att_be: p.att_be,
    }
}

fn rx_clock(t: f64) -> f64 {
    2e-4 + 4e-7 * t
}

/// The observations at receive time t (s since T0), satellite states given as `mode` says, satellites
/// above 15 deg at t = 0 only.
fn epoch(t: f64, mode: SatStateEpoch, sign: PhaseSign) -> ObsEpoch {
    let w = earth::OMEGA_IE_RADPS;
    let nav = nav_at(t);
    let ra_e = nav.pos_e_m + nav.att_be * LEVER;
    let ra_i = r3(w * t).transpose() * ra_e;
    let ra0 = {
        let n0 = nav_at(0.0);
        n0.pos_e_m + n0.att_be * LEVER
    };
    let mut sats = Vec::new();
    for s in constellation() {
        if elevation_rad(&ra0, &(r3(0.0) * s.eci(0.0).0)) < 15f64.to_radians() {
            continue;
        }
        let mut tau = 0.07;
        for _ in 0..20 {
            tau = (s.eci(t - tau).0 - ra_i).norm() / C;
        }
        let (p_tx, _) = s.eci(t - tau);
        let rho = C * tau;
        let phase = match sign {
            PhaseSign::SameAsRange => 1.0,
            PhaseSign::OppositeToRange => -1.0,
        } * ((rho + C * (rx_clock(t) - s.clock(t - tau))) / LAMBDA_L1_M + s.ambiguity);
        let (pos, vel) = match mode {
            SatStateEpoch::TransmitTimeTransmitFrame => (r3(w * (t - tau)) * p_tx, Vector3::zeros()),
            SatStateEpoch::TransmitTimeReceiveFrame => (r3(w * t) * p_tx, Vector3::zeros()),
            SatStateEpoch::ReceiveTime => {
                let (p, v) = s.eci(t);
                let pe = r3(w * t) * p;
                (pe, r3(w * t) * v - earth::omega_ie_e().cross(&pe))
            }
        };
        sats.push(SatObs {
            sv: s.sv,
            phase_cycles: phase,
            phase_sigma_cycles: 0.01 * (1 + s.sv.prn() % 3) as f64,
            wavelength_m: LAMBDA_L1_M,
            cn0_dbhz: s.cn0,
            lock_time_s: 500.0 + t,
            sat_pos_e_m: pos,
            sat_vel_e_mps: vel,
            sat_clock_s: s.clock(t - tau),
        });
    }
    ObsEpoch { time: nav.time, sats }
}

fn cfg(mode: SatStateEpoch, sign: PhaseSign) -> TdcpConfig {
    TdcpConfig { lever_arm_block: LeverArmBlock::Estimated, ..TdcpConfig::new(sign, mode) }
}

#[test]
fn error_free_predictions_match_to_a_millimetre() {
    let modes =
        [SatStateEpoch::TransmitTimeTransmitFrame, SatStateEpoch::TransmitTimeReceiveFrame, SatStateEpoch::ReceiveTime];
    for mode in modes {
        for sign in [PhaseSign::SameAsRange, PhaseSign::OppositeToRange] {
            for (t1, t2) in [(0.0, 1.0), (3.0, 13.0)] {
                let (e1, e2) = (epoch(t1, mode, sign), epoch(t2, mode, sign));
                assert!(e2.sats.len() >= 6, "{} satellites visible", e2.sats.len());
                let dd = double_differences(&e1, &e2, &nav_at(t1), &nav_at(t2), &LEVER, &cfg(mode, sign)).unwrap();
                assert_eq!(dd.rows.len(), e2.sats.len() - 1);
                assert!(dd.excluded.is_empty(), "{:?}", dd.excluded);
                // 1 mm: the model is exact up to the receive-time back-propagation (a tau^2 / 2 = 1.4 mm,
                // common to both epochs); the DDs themselves are hundreds of metres over 10 s.
                let worst = dd.measurement.innovation.amax();
                assert!(worst < 1e-3, "{mode:?} {sign:?} {t1}->{t2}: {worst} m");
                assert!(dd.measured_m.amax() > 1.0);
            }
        }
    }
}

#[test]
fn sagnac_and_sign_matter() {
    // Ignoring the Earth rotation (positions taken as already rotated) costs centimetres over 10 s.
    let mode = SatStateEpoch::TransmitTimeTransmitFrame;
    let (e1, e2) = (epoch(0.0, mode, PhaseSign::SameAsRange), epoch(10.0, mode, PhaseSign::SameAsRange));
    let wrong = cfg(SatStateEpoch::TransmitTimeReceiveFrame, PhaseSign::SameAsRange);
    let dd = double_differences(
        &e1,
        &e2,
        &nav_at(0.0),
        &nav_at(10.0),
        &LEVER,
        &TdcpConfig { slip_threshold_m: 1e9, ..wrong },
    )
    .unwrap();
    assert!(dd.measurement.innovation.amax() > 0.01);
    let wrong_sign = cfg(mode, PhaseSign::OppositeToRange);
    let r = double_differences(&e1, &e2, &nav_at(0.0), &nav_at(10.0), &LEVER, &wrong_sign);
    assert!(r.is_err() || !r.unwrap().excluded.is_empty());
}

fn subset(e: &ObsEpoch, n: usize) -> ObsEpoch {
    ObsEpoch { time: e.time, sats: e.sats.iter().take(n).copied().collect() }
}

#[test]
fn rows_reference_and_covariance_for_2_3_6_satellites() {
    let mode = SatStateEpoch::TransmitTimeReceiveFrame;
    let sign = PhaseSign::OppositeToRange;
    let (f1, f2) = (epoch(0.0, mode, sign), epoch(1.0, mode, sign));
    let mut c = cfg(mode, sign);
    c.sigma_floor_zenith_m = 1e-4; // below the reported sigmas, so R follows them exactly
    for n in [2usize, 3, 6] {
        let (e1, e2) = (subset(&f1, n), subset(&f2, n));
        let dd = double_differences(&e1, &e2, &nav_at(0.0), &nav_at(1.0), &LEVER, &c).unwrap();
        assert_eq!(dd.measurement.innovation.len(), n - 1);
        for (_, h) in &dd.measurement.jacobian {
            assert_eq!(h.shape(), (n - 1, 3));
        }
        let blocks: Vec<BlockId> = dd.measurement.jacobian.iter().map(|b| b.0).collect();
        assert_eq!(blocks, [BlockId::Position, BlockId::PositionClone(0), BlockId::Attitude, BlockId::LeverArm]);
        // the reference has the highest C/N0
        let best = e2.sats.iter().max_by(|a, b| a.cn0_dbhz.total_cmp(&b.cn0_dbhz)).unwrap();
        assert_eq!(dd.reference, best.sv);
        // R = D diag(q) D^T with q = sigma(t1)^2 + sigma(t2)^2 per satellite
        let q = |sv: SvId| {
            let s = e2.sats.iter().find(|o| o.sv == sv).unwrap().phase_sigma_cycles * LAMBDA_L1_M;
            2.0 * s * s
        };
        let all: Vec<SvId> = std::iter::once(dd.reference).chain(dd.rows.iter().copied()).collect();
        let mut d = DMatrix::zeros(n - 1, n);
        for i in 0..n - 1 {
            d[(i, 0)] = -1.0;
            d[(i, i + 1)] = 1.0;
        }
        let qd = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(n, all.iter().map(|s| q(*s))));
        let expect = &d * qd * d.transpose();
        approx::assert_relative_eq!(dd.measurement.noise_cov, expect, max_relative = 1e-12);
        assert!(dd.measurement.noise_cov.clone().cholesky().is_some());
        if n > 2 {
            assert!(dd.measurement.noise_cov[(0, 1)] > 0.0); // rows share the reference
        }
    }
}

#[test]
fn one_cycle_slip_is_detected_and_excluded() {
    let mode = SatStateEpoch::TransmitTimeReceiveFrame;
    let sign = PhaseSign::OppositeToRange;
    let (e1, mut e2) = (epoch(0.0, mode, sign), epoch(1.0, mode, sign));
    // a slip on the reference candidate (highest C/N0) and a lock reset on another
    let ibest = (0..e2.sats.len()).max_by(|&a, &b| e2.sats[a].cn0_dbhz.total_cmp(&e2.sats[b].cn0_dbhz)).unwrap();
    let slipped = e2.sats[ibest].sv;
    e2.sats[ibest].phase_cycles += 1.0;
    let ireset = (ibest + 1) % e2.sats.len();
    let reset = e2.sats[ireset].sv;
    e2.sats[ireset].lock_time_s = 0.4;
    let dd = double_differences(&e1, &e2, &nav_at(0.0), &nav_at(1.0), &LEVER, &cfg(mode, sign)).unwrap();
    assert_eq!(dd.rows.len(), e2.sats.len() - 3);
    assert!(dd.reference != slipped && !dd.rows.contains(&slipped) && !dd.rows.contains(&reset));
    let why = |sv| dd.excluded.iter().find(|x| x.sv == sv).unwrap().reason;
    match why(slipped) {
        // the slip is one L1 cycle, 0.19 m, seen against the median of the others
        ExclusionReason::Residual { residual_m, .. } => assert!((residual_m.abs() - LAMBDA_L1_M).abs() < 1e-3),
        r => panic!("{r:?}"),
    }
    assert!(matches!(why(reset), ExclusionReason::LockReset { .. }));
    assert!(dd.measurement.innovation.amax() < 1e-3);
    // with two satellites a slip cannot be attributed: both excluded, nothing to apply
    let (mut a, b) = (subset(&e1, 2), subset(&epoch(1.0, mode, sign), 2));
    a.sats[0].phase_cycles -= 1.0;
    let r = double_differences(&a, &b, &nav_at(0.0), &nav_at(1.0), &LEVER, &cfg(mode, sign));
    assert!(matches!(r, Err(Error::TooFewSatellites { usable: 0, .. })));
}

#[test]
fn bad_inputs_are_typed_errors() {
    let mode = SatStateEpoch::TransmitTimeReceiveFrame;
    let sign = PhaseSign::OppositeToRange;
    let (e1, e2) = (epoch(0.0, mode, sign), epoch(1.0, mode, sign));
    let (n1, n2) = (nav_at(0.0), nav_at(1.0));
    let c = cfg(mode, sign);
    let run = |a: &ObsEpoch, b: &ObsEpoch| double_differences(a, b, &n1, &n2, &LEVER, &c);
    let mut bad = e2.clone();
    bad.sats[1].phase_cycles = f64::NAN;
    assert!(matches!(run(&e1, &bad), Err(Error::NonFinite { .. })));
    let mut bad = e2.clone();
    bad.sats[0].phase_sigma_cycles = 0.0;
    assert!(matches!(run(&e1, &bad), Err(Error::NonPositiveSigma { .. })));
    assert!(matches!(run(&subset(&e1, 1), &subset(&e2, 1)), Err(Error::TooFewSatellites { usable: 1, .. })));
    let mut bad = e2.clone();
    bad.sats[0].sat_pos_e_m = -bad.sats[0].sat_pos_e_m; // the far side of the Earth
    assert!(matches!(run(&e1, &bad), Err(Error::BelowHorizon { .. })));
    let mut dup = e2.clone();
    dup.sats.push(dup.sats[0]);
    assert!(matches!(run(&e1, &dup), Err(Error::DuplicateSatellite { .. })));
    assert!(matches!(double_differences(&e1, &e2, &n2, &n2, &LEVER, &c), Err(Error::TimeMismatch { .. })));
    let low = TdcpConfig { sigma_floor_zenith_m: -1.0, ..c.clone() };
    assert!(matches!(double_differences(&e1, &e2, &n1, &n2, &LEVER, &low), Err(Error::NonPositiveSigma { .. })));
    // a mask above every satellite: all excluded with their elevation, then too few
    let high = TdcpConfig { elevation_mask_rad: 1.5, ..c.clone() };
    match double_differences(&e1, &e2, &n1, &n2, &LEVER, &high) {
        Err(Error::TooFewSatellites { usable: 0, excluded }) => {
            assert!(excluded.iter().all(|x| matches!(x.reason, ExclusionReason::BelowMask { .. })))
        }
        r => panic!("{r:?}"),
    }
}

#[test]
fn selection_takes_the_strongest_unslipped_satellites() {
    let mode = SatStateEpoch::TransmitTimeReceiveFrame;
    let sign = PhaseSign::OppositeToRange;
    let mut epochs: Vec<ObsEpoch> = (0..=10).map(|k| epoch(k as f64, mode, sign)).collect();
    let mut by_cn0: Vec<(SvId, f64)> = epochs[0].sats.iter().map(|o| (o.sv, o.cn0_dbhz)).collect();
    by_cn0.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    // the strongest loses lock at epoch 6
    let strongest = by_cn0[0].0;
    for e in &mut epochs[6..] {
        for o in &mut e.sats {
            if o.sv == strongest {
                o.lock_time_s -= 505.5;
            }
        }
    }
    let sel = select_satellites(&epochs, 3, 0.1);
    assert_eq!(sel, vec![by_cn0[1].0, by_cn0[2].0, by_cn0[3].0]);
    // the selection restricts the double differences over the outage
    let c = TdcpConfig { selected: Some(sel.clone()), ..cfg(mode, sign) };
    let dd = double_differences(&epochs[0], &epochs[10], &nav_at(0.0), &nav_at(10.0), &LEVER, &c).unwrap();
    assert_eq!(dd.rows.len(), 2);
    assert_eq!(dd.reference, sel[0]);
}

/// Perturb the navigation states at t1 and t2 as the error blocks say.
fn perturbed(
    block: BlockId,
    d: &Vector3<f64>,
    n1: &NavState,
    n2: &NavState,
    l: &Vector3<f64>,
) -> (NavState, NavState, Vector3<f64>) {
    let (mut a, mut b, mut l) = (*n1, *n2, *l);
    match block {
        BlockId::Position => b.pos_e_m += d,
        BlockId::PositionClone(_) => a.pos_e_m += d,
        BlockId::Attitude => {
            let q = UnitQuaternion::from_scaled_axis(*d);
            a.att_be = q * a.att_be;
            b.att_be = q * b.att_be;
        }
        BlockId::LeverArm => l += d,
        _ => {}
    }
    (a, b, l)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn jacobian_matches_finite_differences(
        mode in prop::sample::select(vec![SatStateEpoch::TransmitTimeTransmitFrame, SatStateEpoch::TransmitTimeReceiveFrame, SatStateEpoch::ReceiveTime]),
        dt in 1u32..20,
        off in prop::array::uniform3(-200.0..200.0f64),
        rot in prop::array::uniform3(-0.5..0.5f64),
        l in prop::array::uniform3(-2.0..2.0f64),
    ) {
        let sign = PhaseSign::SameAsRange;
        let (t1, t2) = (0.0, dt as f64);
        let (e1, e2) = (epoch(t1, mode, sign), epoch(t2, mode, sign));
        let q = UnitQuaternion::from_scaled_axis(Vector3::from(rot));
        let shift = |n: NavState| NavState { pos_e_m: n.pos_e_m + Vector3::from(off), att_be: q * n.att_be, ..n };
        let (n1, n2, l) = (shift(nav_at(t1)), shift(nav_at(t2)), Vector3::from(l));
        let c = TdcpConfig { slip_threshold_m: 1e9, clone_id: 7, ..cfg(mode, sign) };
        let dd = double_differences(&e1, &e2, &n1, &n2, &l, &c).unwrap();
        let jac = dd.measurement.jacobian.clone();
        // steps: 1 m in position (the range's curvature 1/rho gives a 1e-15 truncation error), 1e-3 rad
        // and 1e-3 m for attitude and lever arm; rounding of 2e7 m ranges is 4e-9 m / step. The tolerance,
        // 3e-5, covers the light-time terms of order v_sat/c = 1e-5 that the analytic Jacobian leaves out
        // (one case, ReceiveTime mode with a 2 m lever arm, showed 1.1e-5).
        for (block, step) in [(BlockId::Position, 1.0), (BlockId::PositionClone(7), 1.0), (BlockId::Attitude, 1e-3), (BlockId::LeverArm, 1e-3)] {
            let h = jac.iter().find(|b| b.0 == block).unwrap().1.clone();
            for j in 0..3 {
                let mut d = Vector3::zeros();
                d[j] = step;
                let f = |d: &Vector3<f64>| {
                    let (a, b, l) = perturbed(block, d, &n1, &n2, &l);
                    let r = double_differences(&e1, &e2, &a, &b, &l, &c).unwrap();
                    prop_assert_eq!(&r.rows, &dd.rows);
                    Ok(r.predicted_m)
                };
                let fd = (f(&d)? - f(&-d)?) / (2.0 * step);
                for i in 0..fd.len() {
                    prop_assert!((fd[i] - h[(i, j)]).abs() < 3e-5 * (1.0 + h[(i, j)].abs()), "{:?} ({},{}) fd {} h {}", block, i, j, fd[i], h[(i, j)]);
                }
            }
        }
    }
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(-1.0), Just(f64::NAN), Just(f64::INFINITY), Just(1e300), -3e7..3e7f64,]
}

fn any_obs() -> impl Strategy<Value = SatObs> {
    (1u8..5, prop::collection::vec(any_f64(), 12)).prop_map(|(sv, v)| SatObs {
        sv: SvId::gps(sv).expect("PRN 1 to 4"),
        phase_cycles: v[0],
        phase_sigma_cycles: v[1],
        wavelength_m: v[2],
        cn0_dbhz: v[3],
        lock_time_s: v[4],
        sat_pos_e_m: Vector3::new(v[5], v[6], v[7]),
        sat_vel_e_mps: Vector3::new(v[8], v[9], v[10]),
        sat_clock_s: v[11],
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Garbage in: an error or a finite measurement, never a panic.
    #[test]
    fn never_panics_on_garbage(
        a in prop::collection::vec(any_obs(), 0..5),
        b in prop::collection::vec(any_obs(), 0..5),
        real in any::<bool>(),
    ) {
        let mode = SatStateEpoch::ReceiveTime;
        let (mut e1, mut e2) = (epoch(0.0, mode, PhaseSign::SameAsRange), epoch(1.0, mode, PhaseSign::SameAsRange));
        if !real {
            e1.sats.clear();
            e2.sats.clear();
        }
        e1.sats.extend(a);
        e2.sats.extend(b);
        if let Ok(dd) = double_differences(&e1, &e2, &nav_at(0.0), &nav_at(1.0), &LEVER, &cfg(mode, PhaseSign::SameAsRange)) {
            prop_assert!(dd.measurement.innovation.iter().all(|x| x.is_finite()));
            prop_assert!(dd.measurement.noise_cov.iter().all(|x| x.is_finite()));
        }
    }
}

/// BeiDou B1I wavelength, m (1561.098 MHz), different from GPS L1's 0.1903 m.
const LAMBDA_B1I_M: f64 = C / 1561.098e6;

/// `e` with the satellites of the given PRNs turned into BeiDou satellites on B1I: their phase in B1I
/// cycles, plus an inter-system receiver clock bias of `isb_m` (constant, as a real one is over seconds).
fn with_beidou(e: &ObsEpoch, prns: &[u8], sign: PhaseSign, isb_m: f64) -> ObsEpoch {
    let s = match sign {
        PhaseSign::SameAsRange => 1.0,
        PhaseSign::OppositeToRange => -1.0,
    };
    let sats = e
        .sats
        .iter()
        .map(|o| {
            if !prns.contains(&o.sv.prn()) {
                return *o;
            }
            SatObs {
                sv: SvId::new(gnss_obs::GnssSystem::BeiDou, o.sv.prn()).unwrap(),
                phase_cycles: (o.phase_cycles * LAMBDA_L1_M + s * isb_m) / LAMBDA_B1I_M,
                wavelength_m: LAMBDA_B1I_M,
                ..*o
            }
        })
        .collect();
    ObsEpoch { time: e.time, sats }
}

#[test]
fn systems_are_not_mixed_unless_asked_and_mixing_is_exact_in_metres() {
    use gnss_obs::{GnssSystem, SystemMixing};
    let mode = SatStateEpoch::TransmitTimeReceiveFrame;
    let sign = PhaseSign::OppositeToRange;
    let (f1, f2) = (epoch(0.0, mode, sign), epoch(1.0, mode, sign));
    let prns: Vec<u8> = f2.sats.iter().map(|o| o.sv.prn()).collect();
    assert!(prns.len() >= 6, "{} satellites", prns.len());
    let few = &prns[..2];
    let (e1, e2) = (with_beidou(&f1, few, sign, 30.0), with_beidou(&f2, few, sign, 30.0));
    let (n1, n2) = (nav_at(0.0), nav_at(1.0));

    // Default: one system, the one with the most satellites (GPS); the BeiDou ones are excluded, named.
    let dd = double_differences(&e1, &e2, &n1, &n2, &LEVER, &cfg(mode, sign)).unwrap();
    assert_eq!(dd.rows.len(), prns.len() - 3);
    assert!(std::iter::once(dd.reference).chain(dd.rows.iter().copied()).all(|s| s.system() == GnssSystem::Gps));
    let other: Vec<_> = dd
        .excluded
        .iter()
        .filter(|x| x.reason == ExclusionReason::OtherSystem { system: GnssSystem::BeiDou, used: GnssSystem::Gps })
        .collect();
    assert_eq!(other.len(), 2, "{:?}", dd.excluded);
    // 1 mm: the error-free model bound of `error_free_predictions_match_to_a_millimetre`
    assert!(dd.measurement.innovation.amax() < 1e-3);

    // Most satellites BeiDou: BeiDou is used and GPS excluded.
    let many = &prns[..prns.len() - 2];
    let (b1, b2) = (with_beidou(&f1, many, sign, 30.0), with_beidou(&f2, many, sign, 30.0));
    let dd = double_differences(&b1, &b2, &n1, &n2, &LEVER, &cfg(mode, sign)).unwrap();
    assert!(dd.rows.iter().all(|s| s.system() == GnssSystem::BeiDou));
    assert_eq!(dd.excluded.len(), 2);

    // Asked for: all satellites, each with its own wavelength; the inter-system bias cancels in time, so
    // the double differences stay exact to the same 1 mm.
    let all = TdcpConfig { systems: SystemMixing::AllSystems, ..cfg(mode, sign) };
    let dd = double_differences(&e1, &e2, &n1, &n2, &LEVER, &all).unwrap();
    assert_eq!(dd.rows.len(), prns.len() - 1);
    assert!(dd.excluded.is_empty(), "{:?}", dd.excluded);
    assert!(dd.measurement.innovation.amax() < 1e-3, "{}", dd.measurement.innovation.amax());

    // The displacement shares the screening: GPS only by default.
    let ra = |n: &NavState| n.pos_e_m + n.att_be * LEVER;
    let d = gnss_obs::displacement(&e1, &e2, &ra(&n1), &ra(&n2), &cfg(mode, sign)).unwrap();
    assert!(d.used.iter().all(|s| s.system() == GnssSystem::Gps));
    assert_eq!(d.used.len(), prns.len() - 2);
}

proptest! {
    #[test]
    fn satellite_ids_round_trip_and_parsing_never_panics(sys in 0usize..7, prn in 1u8..=99, text in ".{0,5}") {
        let sv = SvId::new(gnss_obs::GnssSystem::ALL[sys], prn).unwrap();
        let s = sv.to_string();
        prop_assert_eq!(s.len(), 3);
        prop_assert_eq!(s.parse::<SvId>().unwrap(), sv);
        if let Ok(p) = text.parse::<SvId>() {
            prop_assert!((1..=99).contains(&p.prn()));
        }
    }
}

#[test]
fn satellite_ids_parse_rinex_forms_and_refuse_others() {
    let g5 = SvId::gps(5).unwrap();
    for ok in ["G05", "G5", "G 5"] {
        assert_eq!(ok.parse::<SvId>().unwrap(), g5, "{ok}");
    }
    for bad in ["", "G", "G00", "G100", "X05", "g05", "G-5", "G5a", "05"] {
        assert!(matches!(bad.parse::<SvId>(), Err(Error::InvalidSatellite { .. })), "{bad}");
    }
    assert!(SvId::gps(0).is_err() && SvId::gps(100).is_err());
    // GPS before GLONASS, then by number
    let r1 = SvId::new(gnss_obs::GnssSystem::Glonass, 1).unwrap();
    assert!(g5 < r1 && SvId::gps(4).unwrap() < g5);
}
