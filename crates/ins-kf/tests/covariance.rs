//! Invariants of the covariance under any sequence of operations (proptest), and the typed errors that
//! leave the filter untouched.
use std::sync::Arc;

use ins_core::{Euler, Geodetic, GpsTime, ImuCompensation, ImuSample, NavState};
use ins_kf::{
    AuxParams, BiasBlock, BlockId, Error, ErrorModel, ErrorStateFilter, FilterConfig, Gate, LayoutConfig, MatrixBlock,
    Measurement, ParamBlock, PropagationInterval, Sensor, StateBlock, StateLayout, StateSet,
};
use nalgebra::{DMatrix, DVector, SymmetricEigen, Vector3};
use proptest::prelude::*;

fn cfg() -> LayoutConfig {
    let deg = std::f64::consts::PI / 180.0;
    LayoutConfig::new(
        10.0,
        0.5,
        Vector3::new(1.0, 1.0, 10.0) * deg,
        (0.3 * deg / 60.0).powi(2),
        (0.1f64 / 60.0).powi(2),
    )
    .expect("a valid layout configuration")
    .with_biases(ErrorModel::gauss_markov(100.0 * deg / 3600.0, 600.0), ErrorModel::gauss_markov(0.02, 300.0))
    .with_gyro_z_column(ErrorModel::random_constant(2e-3))
    .with_scale_factors(ErrorModel::random_constant(1e-3), ErrorModel::random_constant(1e-3))
}

/// Blocks that may join a running filter.
fn candidate(k: usize) -> Arc<dyn StateBlock> {
    let c = cfg();
    match k % 6 {
        0 => Arc::new(BiasBlock::per_axis(Sensor::Gyro, c.gyro_bias).unwrap()),
        1 => Arc::new(BiasBlock::per_axis(Sensor::Accel, c.accel_bias).unwrap()),
        2 => Arc::new(MatrixBlock::gyro_z_column(c.gyro_z_column).unwrap()),
        3 => Arc::new(
            MatrixBlock::new(
                BlockId::AccelMatrix,
                Sensor::Accel,
                [[true, false, false], [false, true, true], [false, false, true]],
                ErrorModel::random_constant(1e-3),
            )
            .unwrap(),
        ),
        4 => Arc::new(ParamBlock::lever_arm(ErrorModel::random_walk(0.1, 1e-6)).unwrap()),
        _ => Arc::new(ParamBlock::odometer_scale(ErrorModel::gauss_markov(0.01, 100.0)).unwrap()),
    }
}

#[derive(Clone, Debug)]
enum Op {
    /// `n` IMU steps with this body rate and specific force.
    Propagate(usize, [f64; 3], [f64; 3]),
    /// A measurement of `rows` rows on up to three blocks (chosen by index), with these numbers.
    Update(usize, Vec<usize>, Vec<f64>, f64),
    Expand(usize),
    Reduce(usize),
    Clone(u32),
    DropClone(usize),
    Correct,
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        3 => (1usize..150, prop::array::uniform3(-0.5..0.5f64), prop::array::uniform3(-3.0..3.0f64))
            .prop_map(|(n, w, f)| Op::Propagate(n, w, f)),
        3 => (1usize..4, prop::collection::vec(0usize..20, 1..3), prop::collection::vec(-1.0..1.0f64, 40), 1e-3..10.0f64)
            .prop_map(|(r, b, v, s)| Op::Update(r, b, v, s)),
        1 => (0usize..6).prop_map(Op::Expand),
        1 => (0usize..20).prop_map(Op::Reduce),
        1 => (0u32..4).prop_map(Op::Clone),
        1 => (0usize..4).prop_map(Op::DropClone),
        1 => Just(Op::Correct),
    ]
}

/// Symmetric and positive semi-definite: eigenvalues of the correlation form `D^-1/2 P D^-1/2` (the states'
/// units differ by 10 orders of magnitude) are above -1e-9.
fn assert_psd(p: &DMatrix<f64>) {
    let n = p.nrows();
    for i in 0..n {
        assert!(p[(i, i)] > 0.0, "P[{i},{i}] = {}", p[(i, i)]);
        for j in 0..i {
            assert_eq!(p[(i, j)], p[(j, i)], "asymmetric at ({i},{j})");
        }
    }
    let d = DVector::from_fn(n, |i, _| 1.0 / p[(i, i)].sqrt());
    let c = DMatrix::from_fn(n, n, |i, j| p[(i, j)] * d[i] * d[j]);
    let min = SymmetricEigen::new(c).eigenvalues.min();
    assert!(min > -1e-9, "min correlation eigenvalue {min}");
}

/// The covariance among the states of the blocks both filters share.
fn shared(a: &ErrorStateFilter, b: &ErrorStateFilter) -> (DMatrix<f64>, DMatrix<f64>) {
    let idx = |f: &ErrorStateFilter, ids: &[BlockId]| -> Vec<usize> {
        ids.iter()
            .flat_map(|id| {
                let (o, d) = f.layout().range(*id).unwrap();
                o..o + d
            })
            .collect()
    };
    let ids: Vec<BlockId> =
        a.layout().slots().iter().map(|s| s.block.id()).filter(|id| b.layout().contains(*id)).collect();
    let (ia, ib) = (idx(a, &ids), idx(b, &ids));
    let pa = DMatrix::from_fn(ia.len(), ia.len(), |i, j| a.covariance()[(ia[i], ia[j])]);
    let pb = DMatrix::from_fn(ib.len(), ib.len(), |i, j| b.covariance()[(ib[i], ib[j])]);
    (pa, pb)
}

fn nav0() -> NavState {
    let t0 = GpsTime::from_week_sow(2000, 100.0).unwrap();
    NavState::from_geodetic(
        t0,
        &Geodetic::from_degrees(45.0, 7.0, 300.0),
        &Vector3::new(10.0, 2.0, 0.0),
        &Euler::default(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn covariance_stays_psd_and_kept_states_keep_covariance(ops in prop::collection::vec(op(), 1..25)) {
        let layout = StateLayout::standard(StateSet::Nav9, &cfg()).unwrap();
        let fc = FilterConfig { propagation: PropagationInterval::Seconds(0.5), dynamics_substep_s: 0.1 };
        let mut kf = ErrorStateFilter::new(layout, fc).unwrap();
        let mut nav = nav0();
        let mut imu = ImuCompensation::default();
        let mut aux = AuxParams::default();
        let mut clones: Vec<u32> = Vec::new();
        for op in ops {
            match op {
                Op::Propagate(n, w, f) => {
                    for _ in 0..n {
                        let t_end = nav.time.add_nanos(10_000_000);
                        let s = ImuSample::from_rates(t_end, 0.01, Vector3::from(w), Vector3::from(f)).unwrap();
                        kf.accumulate(&nav, &s).unwrap();
                        nav.time = t_end;
                    }
                }
                Op::Update(rows, blocks, vals, sigma) => {
                    let slots: Vec<_> = kf.layout().slots().iter().map(|s| (s.block.id(), s.block.dim())).collect();
                    let mut it = vals.iter().cycle();
                    let jac = blocks.iter().map(|b| {
                        let (id, d) = slots[b % slots.len()];
                        (id, DMatrix::from_fn(rows, d, |_, _| *it.next().unwrap()))
                    }).collect();
                    let m = Measurement {
                        label: "random",
                        innovation: DVector::from_fn(rows, |_, _| *it.next().unwrap()),
                        jacobian: jac,
                        noise_cov: DMatrix::identity(rows, rows) * sigma * sigma,
                    };
                    let r = kf.update(&m, Gate::ChiSquare(0.9999)).unwrap();
                    prop_assert!(r.nis >= 0.0);
                }
                Op::Expand(k) => {
                    let b = candidate(k);
                    if !kf.layout().contains(b.id()) {
                        kf.propagate_covariance();
                        let before = kf.clone();
                        kf.expand(vec![b.clone()]).unwrap();
                        let (a, c) = shared(&before, &kf);
                        prop_assert_eq!(a, c);
                        let (o, d) = kf.layout().range(b.id()).unwrap();
                        for (i, s) in b.prior_sigma().iter().enumerate() {
                            prop_assert_eq!(kf.covariance()[(o + i, o + i)], s * s);
                        }
                        prop_assert!(kf.covariance().view((o, 0), (d, o)).iter().all(|x| *x == 0.0));
                    } else {
                        let dup = matches!(kf.expand(vec![b.clone()]), Err(Error::DuplicateBlock { .. }));
                        prop_assert!(dup);
                    }
                }
                Op::Reduce(k) => {
                    let ids: Vec<BlockId> = kf.layout().slots().iter().skip(3).map(|s| s.block.id()).collect();
                    if ids.is_empty() {
                        prop_assert!(kf.reduce(&[BlockId::Velocity]).is_err());
                        continue;
                    }
                    let id = ids[k % ids.len()];
                    kf.propagate_covariance();
                    let before = kf.clone();
                    kf.reduce(&[id]).unwrap();
                    clones.retain(|t| BlockId::PositionClone(*t) != id);
                    prop_assert!(!kf.layout().contains(id));
                    let (a, c) = shared(&before, &kf);
                    prop_assert_eq!(a, c);
                }
                Op::Clone(tag) => {
                    if clones.contains(&tag) {
                        prop_assert!(kf.clone_position(tag).is_err());
                        continue;
                    }
                    kf.clone_position(tag).unwrap();
                    clones.push(tag);
                    let c = kf.block_covariance(BlockId::PositionClone(tag)).unwrap();
                    prop_assert_eq!(c, kf.block_covariance(BlockId::Position).unwrap());
                }
                Op::DropClone(k) => {
                    if clones.is_empty() {
                        let unknown = matches!(kf.drop_block(BlockId::PositionClone(99)), Err(Error::UnknownBlock { .. }));
                        prop_assert!(unknown);
                        continue;
                    }
                    let tag = clones.remove(k % clones.len());
                    kf.drop_block(BlockId::PositionClone(tag)).unwrap();
                }
                Op::Correct => {
                    kf.apply_correction(&mut nav, &mut imu, &mut aux).unwrap();
                    prop_assert!(kf.error_state().iter().all(|x| *x == 0.0));
                }
            }
            assert_psd(kf.covariance());
        }
    }
}

fn filter15() -> ErrorStateFilter {
    let fc = FilterConfig { propagation: PropagationInterval::Manual, ..FilterConfig::default() };
    ErrorStateFilter::new(StateLayout::standard(StateSet::Bias15, &cfg()).unwrap(), fc).unwrap()
}

fn pos_fix(dz: [f64; 3], sigma_m: f64) -> Measurement {
    Measurement {
        label: "pos",
        innovation: DVector::from_column_slice(&dz),
        jacobian: vec![(BlockId::Position, DMatrix::identity(3, 3))],
        noise_cov: DMatrix::identity(3, 3) * sigma_m * sigma_m,
    }
}

#[test]
fn bad_measurements_are_typed_errors_and_leave_the_filter_untouched() {
    let mut kf = filter15();
    let before = kf.clone();
    let same = |a: &ErrorStateFilter, b: &ErrorStateFilter| {
        a.covariance() == b.covariance() && a.error_state() == b.error_state()
    };

    let m = pos_fix([f64::NAN, 0.0, 0.0], 1.0);
    assert!(matches!(kf.update(&m, Gate::None), Err(Error::NonFinite { .. })));
    let m = pos_fix([0.0; 3], 0.0);
    assert!(matches!(kf.update(&m, Gate::None), Err(Error::NonPositive { .. })));
    let mut m = pos_fix([0.0; 3], 1.0);
    m.noise_cov[(0, 0)] = -1.0;
    assert!(matches!(kf.update(&m, Gate::None), Err(Error::NonPositive { .. })));
    let mut m = pos_fix([0.0; 3], 1.0);
    m.noise_cov[(0, 1)] = 2.0;
    m.noise_cov[(1, 0)] = 2.0;
    assert!(matches!(kf.update(&m, Gate::None), Err(Error::NotPositiveDefinite { .. })));
    let mut m = pos_fix([0.0; 3], 1.0);
    m.jacobian.push((BlockId::LeverArm, DMatrix::identity(3, 3)));
    assert!(matches!(kf.update(&m, Gate::None), Err(Error::UnknownBlock { block: BlockId::LeverArm })));
    let mut m = pos_fix([0.0; 3], 1.0);
    m.jacobian[0].1 = DMatrix::identity(3, 2);
    assert!(matches!(kf.update(&m, Gate::None), Err(Error::Dimension { .. })));
    let mut m = pos_fix([0.0; 3], 1.0);
    m.jacobian[0].1[(1, 1)] = f64::INFINITY;
    assert!(matches!(kf.update(&m, Gate::None), Err(Error::NonFinite { .. })));
    assert!(matches!(kf.update(&pos_fix([0.0; 3], 1.0), Gate::ChiSquare(1.5)), Err(Error::BadProbability { .. })));
    assert!(same(&kf, &before));

    // A non-positive-definite S: a filter whose covariance was made indefinite on purpose, and an exactly
    // known measurement of it.
    let mut p = kf.covariance().clone();
    p[(0, 0)] = -1.0;
    kf.set_covariance(p).unwrap();
    let snapshot = kf.clone();
    let mut m = pos_fix([0.0; 3], 1e-3);
    m.noise_cov = DMatrix::identity(3, 3) * 1e-6;
    assert!(matches!(kf.update(&m, Gate::None), Err(Error::NotPositiveDefinite { quantity: "innovation covariance" })));
    assert!(same(&kf, &snapshot));
}

#[test]
fn bad_layouts_and_inputs_are_typed_errors() {
    let c = cfg();
    let mut bad = c;
    bad.position_sigma_m = 0.0;
    assert!(matches!(StateLayout::standard(StateSet::Nav9, &bad), Err(Error::NonPositive { .. })));
    bad.position_sigma_m = f64::NAN;
    assert!(matches!(StateLayout::standard(StateSet::Nav9, &bad), Err(Error::NonFinite { .. })));
    let mut bad = c;
    bad.gyro_bias.tau_s = Some(-1.0);
    assert!(StateLayout::standard(StateSet::Bias15, &bad).is_err());
    let mut blocks = c.blocks(StateSet::Bias15).unwrap();
    blocks.swap(0, 1);
    assert!(matches!(StateLayout::new(blocks), Err(Error::NavigationBlock { .. })));
    let mut blocks = c.blocks(StateSet::Bias15).unwrap();
    blocks.push(blocks[3].clone());
    assert!(matches!(StateLayout::new(blocks), Err(Error::DuplicateBlock { block: BlockId::GyroBias })));
    let l = StateLayout::standard(StateSet::Nav9, &c).unwrap();
    let fc = FilterConfig { propagation: PropagationInterval::Seconds(0.0), ..FilterConfig::default() };
    assert!(matches!(ErrorStateFilter::new(l, fc), Err(Error::NonPositive { .. })));

    let mut kf = filter15();
    let before = kf.clone();
    assert!(matches!(kf.reduce(&[BlockId::Attitude]), Err(Error::NavigationBlock { .. })));
    assert!(matches!(kf.reduce(&[BlockId::GyroZColumn]), Err(Error::UnknownBlock { .. })));
    assert!(matches!(kf.expand(vec![candidate(0)]), Err(Error::DuplicateBlock { .. })));
    let mut nav = nav0();
    nav.pos_e_m.x = f64::NAN;
    let s = ImuSample::from_rates(nav.time.add_nanos(10_000_000), 0.01, Vector3::zeros(), Vector3::zeros()).unwrap();
    assert!(kf.accumulate(&nav, &s).is_err());
    let bad_sample = ImuSample { dt_s: -0.01, ..s };
    assert!(kf.accumulate(&nav0(), &bad_sample).is_err());
    assert_eq!(kf.covariance(), before.covariance());
    assert_eq!(kf.pending_s(), 0.0);
}

#[test]
fn gate_rejects_outliers_and_leaves_the_filter_untouched() {
    let mut kf = filter15();
    let before = kf.clone();
    // 10 m prior sigma per axis, 0.1 m noise: a 200 m innovation has NIS ~ 400 >> chi2(0.999, 3) = 16.3.
    let r = kf.update(&pos_fix([200.0, 0.0, 0.0], 0.1), Gate::ChiSquare(0.999)).unwrap();
    assert!(r.rejected);
    assert!((r.threshold - 16.266).abs() < 1e-3);
    assert!(r.nis > 300.0);
    assert_eq!(kf.covariance(), before.covariance());
    let r = kf.update(&pos_fix([5.0, -3.0, 1.0], 0.1), Gate::ChiSquare(0.999)).unwrap();
    assert!(!r.rejected);
    // NIS by hand: S = diag(100 + 0.01).
    let nis = (25.0 + 9.0 + 1.0) / 100.01;
    assert!((r.nis - nis).abs() < 1e-12);
    assert!(kf.block_sigma(BlockId::Position).unwrap().iter().all(|s| *s < 0.1));
}

/// Sequential rows (decorrelated through the Cholesky factor of R) give the batch result, and gate per row.
#[test]
fn sequential_update_equals_batch() {
    let mut a = filter15();
    // Correlate the states first with one update on position and attitude.
    let pre = Measurement {
        label: "pre",
        innovation: DVector::from_column_slice(&[1.0, -2.0]),
        jacobian: vec![
            (BlockId::Position, DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 0.0, 0.0, 1.0, 1.0])),
            (BlockId::Attitude, DMatrix::from_row_slice(2, 3, &[0.0, 5.0, 0.0, 0.0, 0.0, 9.0])),
        ],
        noise_cov: DMatrix::from_row_slice(2, 2, &[1.0, 0.3, 0.3, 2.0]),
    };
    a.update(&pre, Gate::None).unwrap();
    let mut b = a.clone();
    let m = Measurement {
        label: "corr",
        innovation: DVector::from_column_slice(&[0.5, 0.2, -0.4]),
        jacobian: vec![
            (BlockId::Position, DMatrix::identity(3, 3)),
            (BlockId::Velocity, DMatrix::identity(3, 3) * 2.0),
        ],
        noise_cov: DMatrix::from_row_slice(3, 3, &[0.5, 0.1, 0.0, 0.1, 0.4, -0.05, 0.0, -0.05, 0.3]),
    };
    let rb = a.update(&m, Gate::None).unwrap();
    let rs = b.update_sequential(&m, Gate::None).unwrap();
    assert_eq!(rs.len(), 3);
    let scale = a.covariance().abs().max();
    assert!((a.covariance() - b.covariance()).abs().max() < 1e-12 * scale);
    assert!((a.error_state() - b.error_state()).norm() < 1e-12 * a.error_state().norm());
    // Batch NIS = sum of the sequential (decorrelated, conditioned) NIS values.
    let sum: f64 = rs.iter().map(|r| r.nis).sum();
    assert!((rb.nis - sum).abs() < 1e-10 * rb.nis);

    // One outlier row is rejected alone.
    let mut c = filter15();
    let out = c.update_sequential(&pos_fix([0.5, 500.0, -0.3], 1.0), Gate::ChiSquare(0.999)).unwrap();
    assert_eq!(out.iter().map(|r| r.rejected).collect::<Vec<_>>(), vec![false, true, false]);
}

/// The structured propagation equals the dense `Phi P Phi^T` (no process noise here, so that is all of it),
/// with decoupled Gauss-Markov and clone states in the layout too.
#[test]
fn structured_propagation_equals_dense() {
    let mut c = cfg();
    c.arw_psd_rad2ps = Vector3::zeros();
    c.vrw_psd_m2ps3 = Vector3::zeros();
    c.gyro_bias = ErrorModel { sigma: 1e-4, tau_s: Some(300.0), psd: 0.0 }.into();
    c.accel_bias = ErrorModel { sigma: 1e-2, tau_s: Some(100.0), psd: 0.0 }.into();
    let fc = FilterConfig { propagation: PropagationInterval::Manual, ..FilterConfig::default() };
    let mut kf = ErrorStateFilter::new(StateLayout::standard(StateSet::ZColumn18, &c).unwrap(), fc).unwrap();
    kf.expand(vec![Arc::new(
        ParamBlock::odometer_scale(ErrorModel { sigma: 0.01, tau_s: Some(50.0), psd: 0.0 }).unwrap(),
    )])
    .unwrap();
    kf.clone_position(1).unwrap();
    // Correlate everything.
    let n = kf.dim();
    let m = Measurement {
        label: "all",
        innovation: DVector::from_fn(n, |i, _| (i as f64).sin()),
        jacobian: kf
            .layout()
            .slots()
            .iter()
            .map(|s| {
                (s.block.id(), DMatrix::from_fn(n, s.block.dim(), |i, j| ((i * 7 + j * 3 + s.offset) as f64).cos()))
            })
            .collect(),
        noise_cov: DMatrix::identity(n, n) * 100.0,
    };
    kf.update(&m, Gate::None).unwrap();
    let mut nav = nav0();
    for _ in 0..100 {
        let t_end = nav.time.add_nanos(10_000_000);
        let s =
            ImuSample::from_rates(t_end, 0.01, Vector3::new(0.01, -0.02, 0.2), Vector3::new(1.0, 2.0, -9.8)).unwrap();
        kf.accumulate(&nav, &s).unwrap();
        nav.time = t_end;
    }
    let p0 = kf.covariance().clone();
    let phi = kf.transition();
    let want = &phi * &p0 * phi.transpose();
    kf.propagate_covariance();
    let err = (kf.covariance() - &want).abs().max();
    assert!(err < 1e-12 * want.abs().max(), "{err}");
}

#[test]
fn expand_with_an_explicit_prior() {
    let mut kf = filter15();
    let before = kf.covariance().clone();
    let lever = Arc::new(ParamBlock::lever_arm(ErrorModel::random_constant(0.1)).unwrap());
    let bad = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    assert!(matches!(kf.expand_with_prior(lever.clone(), bad), Err(Error::NotPositiveDefinite { .. })));
    assert!(matches!(kf.expand_with_prior(lever.clone(), DMatrix::identity(2, 2)), Err(Error::Dimension { .. })));
    assert_eq!(kf.dim(), 15);
    let prior = DMatrix::from_row_slice(3, 3, &[0.04, 0.01, 0.0, 0.01, 0.04, 0.0, 0.0, 0.0, 0.09]);
    kf.expand_with_prior(lever, prior.clone()).unwrap();
    assert_eq!(kf.block_covariance(BlockId::LeverArm).unwrap(), prior);
    assert_eq!(kf.covariance().view((0, 0), (15, 15)).into_owned(), before);
    assert!(kf.covariance().view((15, 0), (3, 15)).iter().all(|x| *x == 0.0));
}

/// The filter refuses exactly the samples the mechanizer refuses (one check, `ImuSample::validate`), and a
/// refused sample leaves the covariance bit for bit as it was.
#[test]
fn samples_the_mechanizer_refuses_are_refused_and_leave_the_covariance_untouched() {
    let fc = FilterConfig { propagation: PropagationInterval::EveryStep, ..FilterConfig::default() };
    let mut kf = ErrorStateFilter::new(StateLayout::standard(StateSet::Bias15, &cfg()).unwrap(), fc).unwrap();
    let nav = nav0();
    let good =
        ImuSample::from_rates(nav.time.add_nanos(10_000_000), 0.01, Vector3::zeros(), Vector3::new(0.0, 0.0, -9.8))
            .unwrap();
    kf.accumulate(&nav, &good).unwrap();
    let before = kf.covariance().clone();
    // finite but absurd: 2e323 m/s^2; and a finite position beyond the Moon
    let absurd = ImuSample { dt_s: 5e-324, dv_mps: Vector3::new(1e300, 0.0, 0.0), ..good };
    let mech = ins_core::Mechanizer::new(nav).unwrap().step(&absurd).unwrap_err();
    assert_eq!(kf.accumulate(&nav, &absurd).unwrap_err(), Error::Core(mech));
    let far = NavState { pos_e_m: Vector3::new(1e300, 0.0, 0.0), ..nav };
    assert!(kf.accumulate(&far, &good).is_err());
    assert_eq!(kf.covariance(), &before);
    assert_eq!(kf.pending_s(), 0.0);
    kf.accumulate(&nav, &good).unwrap();
    assert!(kf.covariance().iter().all(|x| x.is_finite()));
    // A denormal interval without any motion is refused too (the propagation divides by its square), while
    // the shortest real one (1 ns, the time resolution) propagates to a finite covariance.
    let before = kf.covariance().clone();
    let denormal = ImuSample { dt_s: 5e-324, dtheta_rad: Vector3::zeros(), dv_mps: Vector3::zeros(), ..good };
    assert!(matches!(kf.accumulate(&nav, &denormal), Err(Error::Core(ins_core::Error::BadInterval { .. }))));
    assert_eq!(kf.covariance(), &before);
    kf.accumulate(&nav, &ImuSample { dt_s: 1e-9, ..denormal }).unwrap();
    assert!(kf.covariance().iter().all(|x| x.is_finite()));
}

proptest! {
    #[test]
    fn the_filter_accepts_a_sample_iff_the_shared_check_does(
        dt in prop_oneof![Just(5e-324), Just(1e-12), 1e-4..1.5f64, Just(-0.01), Just(f64::NAN)],
        dth in prop::array::uniform3(prop_oneof![-1e3..1e3f64, Just(1e300), Just(0.0)]),
        dv in prop::array::uniform3(prop_oneof![-1e3..1e3f64, Just(-1e300), Just(0.0)]),
    ) {
        let fc = FilterConfig { propagation: PropagationInterval::EveryStep, ..FilterConfig::default() };
        let mut kf = ErrorStateFilter::new(StateLayout::standard(StateSet::Bias15, &cfg()).unwrap(), fc).unwrap();
        let nav = nav0();
        let s = ImuSample { t_end: nav.time.add_seconds(if dt.is_finite() && dt > 0.0 { dt } else { 0.01 }), dt_s: dt,
            dtheta_rad: Vector3::from(dth), dv_mps: Vector3::from(dv) };
        let before = kf.covariance().clone();
        let valid = s.validate().is_ok();
        let kf_ok = kf.accumulate(&nav, &s).is_ok();
        prop_assert_eq!(kf_ok, valid);
        // the mechanizer refuses every sample the check refuses (and more: its own time continuity)
        prop_assert!(valid || ins_core::Mechanizer::new(nav).unwrap().step(&s).is_err());
        if kf_ok {
            prop_assert!(kf.covariance().iter().all(|x| x.is_finite()));
        } else {
            prop_assert_eq!(kf.covariance(), &before);
        }
    }
}
