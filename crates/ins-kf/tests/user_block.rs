//! A block defined outside ins-kf, through the public trait: an accelerometer z scale factor (coupled into
//! the INS error equations) and a barometer bias (not coupled). The coupled one must produce exactly the
//! same transition as the built-in matrix block with the single element (2, 2).
use std::sync::Arc;

use ins_core::truth::{self, Trajectory, TurnTrajectory};
use ins_core::{Geodetic, GpsTime, ImuCompensation, ImuSample, NavState};
use ins_kf::{
    AuxParams, BlockId, CorrectionTarget, Coupling, Error, ErrorModel, ErrorStateFilter, FilterConfig, Gate,
    MatrixBlock, Measurement, NavBlock, PropagationInterval, Sensor, StateBlock, StateLayout,
};
use nalgebra::{DMatrix, DVector, Vector3};

#[derive(Debug)]
struct AccelZScale;

impl StateBlock for AccelZScale {
    fn id(&self) -> BlockId {
        BlockId::User("accel-z-scale")
    }
    fn dim(&self) -> usize {
        1
    }
    fn prior_sigma(&self) -> Vec<f64> {
        vec![1e-3]
    }
    fn coupling(&self) -> Coupling {
        Coupling::Accel
    }
    fn sensor_jacobian(&self, f_b: &Vector3<f64>, out: &mut [Vector3<f64>]) {
        out[0] = Vector3::new(0.0, 0.0, f_b.z);
    }
    fn apply_correction(&self, dx: &[f64], t: &mut CorrectionTarget<'_>) -> Result<(), Error> {
        t.imu.accel_matrix[(2, 2)] += dx[0];
        Ok(())
    }
}

#[derive(Debug)]
struct BaroBias;

impl StateBlock for BaroBias {
    fn id(&self) -> BlockId {
        BlockId::User("baro-bias")
    }
    fn dim(&self) -> usize {
        1
    }
    fn prior_sigma(&self) -> Vec<f64> {
        vec![5.0]
    }
    fn correlation_time_s(&self) -> Option<f64> {
        Some(600.0)
    }
    fn noise_psd(&self) -> Vec<f64> {
        vec![2.0 * 25.0 / 600.0]
    }
    fn apply_correction(&self, dx: &[f64], t: &mut CorrectionTarget<'_>) -> Result<(), Error> {
        t.aux.user.entry("baro-bias").or_insert_with(|| vec![0.0])[0] -= dx[0];
        Ok(())
    }
}

fn nav_blocks() -> Vec<Arc<dyn StateBlock>> {
    vec![
        Arc::new(NavBlock::position(Vector3::repeat(1.0)).unwrap()),
        Arc::new(NavBlock::velocity(Vector3::repeat(0.1), 1e-6).unwrap()),
        Arc::new(NavBlock::attitude(Vector3::repeat(0.01), 1e-9).unwrap()),
    ]
}

fn transition(extra: Arc<dyn StateBlock>) -> DMatrix<f64> {
    let mut blocks = nav_blocks();
    blocks.push(extra);
    let fc = FilterConfig { propagation: PropagationInterval::Manual, ..FilterConfig::default() };
    let mut kf = ErrorStateFilter::new(StateLayout::new(blocks).unwrap(), fc).unwrap();
    let traj = TurnTrajectory {
        origin: Geodetic::from_degrees(30.0, 30.0, 0.0),
        speed0_mps: 10.0,
        accel_mps2: 1.0,
        heading0_rad: 0.0,
        turn_rate_radps: 0.2,
    };
    let t0 = GpsTime::from_week_sow(2000, 0.0).unwrap();
    for k in 0..100 {
        let tp = traj.at(k as f64 * 0.01);
        let nav = NavState { time: t0, pos_e_m: tp.pos_e_m, vel_e_mps: tp.vel_e_mps, att_be: tp.att_be };
        let (dth, dv) = truth::exact_increments(&traj, k as f64 * 0.01, 0.01, 2);
        kf.accumulate(&nav, &ImuSample::new(t0.add_nanos((k + 1) * 10_000_000), 0.01, dth, dv).unwrap()).unwrap();
    }
    kf.transition()
}

#[test]
fn user_coupled_block_equals_the_built_in_one() {
    let user = transition(Arc::new(AccelZScale));
    let mut mask = [[false; 3]; 3];
    mask[2][2] = true;
    let builtin = transition(Arc::new(
        MatrixBlock::new(BlockId::AccelMatrix, Sensor::Accel, mask, ErrorModel::random_constant(1e-3)).unwrap(),
    ));
    let diff = (&user - &builtin).abs().max();
    assert!(diff < 1e-12, "{diff}");
    // The scale factor reaches velocity (about f_z * 1 s = -9.8 m/s per unit) and position.
    assert!(user.view((3, 9), (3, 1)).norm() > 9.0);
}

#[test]
fn user_blocks_join_update_and_correct() {
    let mut blocks = nav_blocks();
    blocks.push(Arc::new(AccelZScale));
    let mut kf = ErrorStateFilter::new(StateLayout::new(blocks).unwrap(), FilterConfig::default()).unwrap();
    kf.expand(vec![Arc::new(BaroBias)]).unwrap();
    assert_eq!(kf.dim(), 11);
    // A barometric height measurement: h(x_hat) - z with the baro bias; dz = 3 m, H picks the baro bias
    // (the position part is left out to isolate the bias).
    let m = Measurement {
        label: "baro",
        innovation: DVector::from_element(1, 3.0),
        jacobian: vec![(BlockId::User("baro-bias"), DMatrix::from_element(1, 1, 1.0))],
        noise_cov: DMatrix::from_element(1, 1, 1.0),
    };
    let r = kf.update(&m, Gate::ChiSquare(0.999)).unwrap();
    assert!(!r.rejected);
    let (mut nav, mut imu, mut aux) = (
        NavState::from_geodetic(
            GpsTime::from_week_sow(2000, 0.0).unwrap(),
            &Geodetic::from_degrees(0.0, 0.0, 0.0),
            &Vector3::zeros(),
            &ins_core::Euler::default(),
        ),
        ImuCompensation::default(),
        AuxParams::default(),
    );
    kf.apply_correction(&mut nav, &mut imu, &mut aux).unwrap();
    // dx = K dz = 25 / 26 * 3; the estimate (the held value) moves by -dx.
    assert!((aux.user["baro-bias"][0] + 25.0 / 26.0 * 3.0).abs() < 1e-12);
    kf.drop_block(BlockId::User("baro-bias")).unwrap();
    assert_eq!(kf.dim(), 10);
}
