//! THE test of the error model: the analytic transition the filter accumulates equals a numerical Jacobian
//! of the real ins-core mechanization.
//!
//! For a random trajectory (ins-core's `TurnTrajectory`: random place, speed, along-track acceleration,
//! heading and turn rate), the nominal solution is mechanized from the truth with exact increments for
//! 1 s at 100 Hz, and the filter accumulates every step. Then each state `j` is perturbed by `+-delta_j` per
//! the error convention (`r_hat = r + dr`, `C_hat = exp([psi x]) C`, compensated gyro output
//! `w + db_g + dM_g w`, accelerometer `f + db_a + dM_a f`), the perturbed runs are mechanized with the same
//! mechanizer, and the central difference of the final errors is the numerical column `j` of Phi.
use std::sync::Arc;

use ins_core::attitude::rotation_from_vector;
use ins_core::truth::{self, Trajectory, TurnTrajectory};
use ins_core::{Geodetic, GpsTime, ImuSample, Mechanizer, NavState};
use ins_kf::{
    BiasBlock, BlockId, ErrorModel, ErrorStateFilter, FilterConfig, MatrixBlock, NavBlock, ParamBlock,
    PropagationInterval, Sensor, StateBlock, StateLayout,
};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use proptest::prelude::*;

const DT: f64 = 0.01;
/// Relative tolerance of the transition check (see `analytic_transition_matches_mechanization`).
const REL_TOL: f64 = 2e-3;
const STEPS: usize = 100;

/// 9 nav + gyro bias 3 + accel bias 3 + gyro z column 3 + gyro matrix columns x,y (6) + accel matrix (9)
/// + a Gauss-Markov lever arm (3, decoupled) = 36 states.
fn layout() -> StateLayout {
    let blocks: Vec<Arc<dyn StateBlock>> = vec![
        Arc::new(NavBlock::position(Vector3::repeat(1.0)).unwrap()),
        Arc::new(NavBlock::velocity(Vector3::repeat(0.1), 0.0).unwrap()),
        Arc::new(NavBlock::attitude(Vector3::repeat(0.01), 0.0).unwrap()),
        Arc::new(BiasBlock::new(Sensor::Gyro, ErrorModel::gauss_markov(1e-4, 20.0)).unwrap()),
        Arc::new(BiasBlock::new(Sensor::Accel, ErrorModel::gauss_markov(1e-2, 5.0)).unwrap()),
        Arc::new(MatrixBlock::gyro_z_column(ErrorModel::random_constant(1e-3)).unwrap()),
        Arc::new(
            MatrixBlock::new(
                BlockId::GyroMatrix,
                Sensor::Gyro,
                [[true, true, false], [true, true, false], [true, true, false]],
                ErrorModel::random_constant(1e-3),
            )
            .unwrap(),
        ),
        Arc::new(
            MatrixBlock::new(BlockId::AccelMatrix, Sensor::Accel, [[true; 3]; 3], ErrorModel::gauss_markov(1e-3, 2.0))
                .unwrap(),
        ),
        Arc::new(ParamBlock::lever_arm(ErrorModel::gauss_markov(0.1, 3.0)).unwrap()),
    ];
    StateLayout::new(blocks).unwrap()
}

/// Perturbation sizes per state: large enough against ECEF rounding (1e-9 m), small enough that the
/// second-order terms the central difference leaves (~delta^2) are negligible.
fn deltas(l: &StateLayout) -> Vec<f64> {
    let mut d = Vec::new();
    for s in l.slots() {
        let v = match s.block.id() {
            BlockId::Position => 100.0,
            BlockId::Velocity => 1e-2,
            BlockId::Attitude => 1e-4,
            BlockId::GyroBias => 1e-4,
            BlockId::AccelBias => 1e-2,
            BlockId::LeverArm => 1e-2,
            // The level trajectory turns only about z: the x/y columns see Earth rate only (7e-5 rad/s).
            BlockId::GyroMatrix => 1.0,
            _ => 1e-3,
        };
        d.extend(std::iter::repeat_n(v, s.block.dim()));
    }
    d
}

/// Sensor errors `(dw, df)` of the error vector `x` at compensated rate `w` and specific force `f`.
fn sensor_errors(
    l: &StateLayout,
    x: &DVector<f64>,
    w: &Vector3<f64>,
    f: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let v3 = |o: usize| Vector3::new(x[o], x[o + 1], x[o + 2]);
    let (og, _) = l.range(BlockId::GyroBias).unwrap();
    let (oa, _) = l.range(BlockId::AccelBias).unwrap();
    let (oz, _) = l.range(BlockId::GyroZColumn).unwrap();
    let (om, _) = l.range(BlockId::GyroMatrix).unwrap();
    let (oam, _) = l.range(BlockId::AccelMatrix).unwrap();
    let mut mg = Matrix3::zeros();
    for i in 0..3 {
        mg[(i, 2)] += x[oz + i];
    }
    let mut k = om;
    for i in 0..3 {
        for j in 0..2 {
            mg[(i, j)] += x[k];
            k += 1;
        }
    }
    let ma = Matrix3::from_fn(|i, j| x[oam + 3 * i + j]);
    (v3(og) + mg * w, v3(oa) + ma * f)
}

struct Case {
    start: NavState,
    samples: Vec<ImuSample>,
}

fn case(traj: &TurnTrajectory) -> Case {
    let t0 = GpsTime::from_week_sow(2000, 1000.0).unwrap();
    let tp = traj.at(0.0);
    let start = NavState { time: t0, pos_e_m: tp.pos_e_m, vel_e_mps: tp.vel_e_mps, att_be: tp.att_be };
    let samples = (0..STEPS)
        .map(|k| {
            let (dth, dv) = truth::exact_increments(traj, k as f64 * DT, DT, 8);
            ImuSample::new(t0.add_nanos((k as i64 + 1) * 10_000_000), DT, dth, dv).unwrap()
        })
        .collect();
    Case { start, samples }
}

/// Mechanize from the start perturbed by `x`; return the final state.
fn run(l: &StateLayout, c: &Case, x: &DVector<f64>) -> NavState {
    let mut s0 = c.start;
    s0.pos_e_m += Vector3::new(x[0], x[1], x[2]);
    s0.vel_e_mps += Vector3::new(x[3], x[4], x[5]);
    s0.att_be = rotation_from_vector(&Vector3::new(x[6], x[7], x[8])) * s0.att_be;
    // The sensor errors follow their own (Gauss-Markov) deterministic dynamics: x(t) = x0 exp(-t / tau).
    let mut decay = DVector::zeros(l.dim());
    for s in l.slots() {
        for k in 0..s.block.dim() {
            decay[s.offset + k] = s.block.correlation_time_s().map_or(0.0, |t| 1.0 / t);
        }
    }
    let mut m = Mechanizer::new(s0).unwrap();
    for (k, s) in c.samples.iter().enumerate() {
        let w = s.dtheta_rad / s.dt_s;
        let f = s.dv_mps / s.dt_s;
        let t_mid = (k as f64 + 0.5) * DT;
        let xt = x.zip_map(&decay, |v, d| v * (-d * t_mid).exp());
        let (dw, df) = sensor_errors(l, &xt, &w, &f);
        let p = ImuSample { dtheta_rad: s.dtheta_rad + dw * s.dt_s, dv_mps: s.dv_mps + df * s.dt_s, ..*s };
        m.step(&p).unwrap();
    }
    *m.state()
}

fn nav_error(a: &NavState, b: &NavState) -> [f64; 9] {
    let dr = a.pos_e_m - b.pos_e_m;
    let dv = a.vel_e_mps - b.vel_e_mps;
    let psi = (a.att_be * b.att_be.inverse()).scaled_axis();
    [dr.x, dr.y, dr.z, dv.x, dv.y, dv.z, psi.x, psi.y, psi.z]
}

fn numerical_phi(l: &StateLayout, c: &Case) -> DMatrix<f64> {
    let n = l.dim();
    let nominal = run(l, c, &DVector::zeros(n));
    let d = deltas(l);
    let mut phi = DMatrix::zeros(9, n);
    for j in 0..n {
        let mut x = DVector::zeros(n);
        x[j] = d[j];
        let p = nav_error(&run(l, c, &x), &nominal);
        x[j] = -d[j];
        let m = nav_error(&run(l, c, &x), &nominal);
        for i in 0..9 {
            phi[(i, j)] = (p[i] - m[i]) / (2.0 * d[j]);
        }
    }
    phi
}

fn analytic_phi(l: &StateLayout, c: &Case, substep_s: f64) -> DMatrix<f64> {
    let cfg = FilterConfig { propagation: PropagationInterval::Manual, dynamics_substep_s: substep_s };
    let mut kf = ErrorStateFilter::new(l.clone(), cfg).unwrap();
    let mut m = Mechanizer::new(c.start).unwrap();
    for s in &c.samples {
        kf.accumulate(m.state(), s).unwrap();
        m.step(s).unwrap();
    }
    kf.transition()
}

/// Worst error of the analytic against the numerical transition (both less the identity), as a fraction of the tolerance
/// `REL_TOL |num| + floor / delta_j` per 3-vector (row group x column; element-wise ratios of tiny cross-axis
/// terms would be meaningless). The floor is the rounding of the numerical difference: ECEF coordinates
/// of 6.4e6 m carry ~1e-9 m, so 1e-8 m, 1e-10 m/s and 1e-12 rad over the 2 delta of a central difference.
/// Returns the worst plain relative error too, for reporting.
fn worst_relative(an: &DMatrix<f64>, num: &DMatrix<f64>, delta: &[f64]) -> (f64, f64) {
    const FLOOR: [f64; 3] = [1e-8, 1e-10, 1e-12];
    // Compare Phi - I: the small terms on the diagonal blocks (Earth rate, Coriolis, gravity gradient) must be
    // right too, not just lost next to the identity.
    let eye = DMatrix::<f64>::identity(9, num.ncols());
    let (an, num) = (an - &eye, num - &eye);
    let (mut worst_tol, mut worst_rel): (f64, f64) = (0.0, 0.0);
    for j in 0..num.ncols() {
        for g in 0..3 {
            let a = an.view((3 * g, j), (3, 1));
            let b = num.view((3 * g, j), (3, 1));
            let err = (a - b).norm();
            worst_tol = worst_tol.max(err / (REL_TOL * b.norm() + FLOOR[g] / delta[j]));
            if b.norm() > 100.0 * FLOOR[g] / delta[j] {
                worst_rel = worst_rel.max(err / b.norm());
            }
        }
    }
    (worst_tol, worst_rel)
}

fn traj(lat: f64, lon: f64, h: f64, v: f64, a: f64, hd: f64, r: f64) -> TurnTrajectory {
    TurnTrajectory {
        origin: Geodetic::from_degrees(lat, lon, h),
        speed0_mps: v,
        accel_mps2: a,
        heading0_rad: hd,
        turn_rate_radps: r,
    }
}

/// The rows of the non-navigation states: exp(-T / tau) on the diagonal, nothing else.
fn check_sensor_rows(l: &StateLayout, an: &DMatrix<f64>) {
    let t = STEPS as f64 * DT;
    for s in l.slots().iter().skip(3) {
        let e = s.block.correlation_time_s().map_or(1.0, |tau| (-t / tau).exp());
        for k in 0..s.block.dim() {
            let i = s.offset + k;
            for j in 0..l.dim() {
                let want = if i == j { e } else { 0.0 };
                assert!((an[(i, j)] - want).abs() < 1e-12, "Phi[{i},{j}] = {} want {want}", an[(i, j)]);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Tolerance 2e-3 relative per 3-vector response (row group x column) plus the rounding floor (see
    /// `worst_relative`), for sub-steps of 0 (every IMU step), 0.02, 0.1 and 0.25 s. Where the bound comes from (measured 1.8e-4 at every step and with 0.1 s
    /// sub-steps on the reference case, 2.9e-3 with a single 1 s sub-step): the mechanization is discrete (delta-v rotated with the
    /// start-of-step attitude, trapezoidal position, sculling) and differs from the continuous-time F by
    /// O(dt) relative; the sub-step averages f^e and C_b^e over 0.1 s. A sign error or a missing term
    /// gives O(1).
    #[test]
    fn analytic_transition_matches_mechanization(
        lat in -80.0..80.0f64, lon in -180.0..180.0f64, h in -100.0..3000.0f64,
        v in 0.0..40.0f64, a in -2.0..2.0f64, hd in -3.0..3.0f64, r in prop_oneof![-0.3..-0.01f64, 0.01..0.3f64],
        sub in prop_oneof![Just(0.0), Just(0.02), Just(0.1), Just(0.25)],
    ) {
        let l = layout();
        let c = case(&traj(lat, lon, h, v, a, hd, r));
        let num = numerical_phi(&l, &c);
        let an = analytic_phi(&l, &c, sub);
        check_sensor_rows(&l, &an);
        let (e, rel) = worst_relative(&an.rows(0, 9).into_owned(), &num, &deltas(&l));
        prop_assert!(e < 1.0, "worst error {e:.2} of the tolerance (relative {rel:.2e})");
    }
}

/// What the sub-step costs: with the mean and linear trend of f^e and the couplings per sub-step, even one
/// sub-step over the whole second stays within 5e-3 on a 0.2 rad/s turn (measured 2.9e-3; 1.8e-4 at 0.1 s
/// and at every IMU step).
#[test]
fn substep_length_costs_little() {
    let l = layout();
    let c = case(&traj(51.0, -114.0, 1100.0, 20.0, 1.0, 0.3, 0.2));
    let num = numerical_phi(&l, &c);
    let d = deltas(&l);
    let (_, every) = worst_relative(&analytic_phi(&l, &c, 0.0).rows(0, 9).into_owned(), &num, &d);
    let (_, fine) = worst_relative(&analytic_phi(&l, &c, 0.1).rows(0, 9).into_owned(), &num, &d);
    let (_, coarse) = worst_relative(&analytic_phi(&l, &c, 1.0).rows(0, 9).into_owned(), &num, &d);
    println!("worst relative error: every step {every:.2e}, substep 0.1 s {fine:.2e}, 1 s {coarse:.2e}");
    for sub in [0.2, 0.25, 0.5] {
        let (_, e) = worst_relative(&analytic_phi(&l, &c, sub).rows(0, 9).into_owned(), &num, &d);
        println!("substep {sub} s: {e:.2e}");
    }
    assert!(every < 1e-3 && fine < 1e-3 && coarse < 5e-3);
}
