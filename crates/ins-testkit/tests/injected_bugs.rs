//! Each checker catches a wrong sign, a wrong frame (NED used as ECEF) and a missing term (a dropped
//! lever-arm rotation term), and passes the correct model at the same points: the checks can fail.

use std::sync::Arc;

use gnss_obs::{FixPosition, GnssPosition, GnssVelocity, MeasurementModel, ModelContext};
use ins_core::{earth, skew};
use ins_kf::{
    BlockId, CorrectionTarget, Coupling, ErrorModel, LayoutConfig, Measurement, ParamBlock, SensorStructure,
    StateBlock, StateLayout, StateSet,
};
use ins_testkit::strategies::{self, Attitudes};
use ins_testkit::{
    CheckPoint, ConsistencyHarness, JacobianChecker, Scenario, Sensor, Tolerance, check_block, normal_vector,
    white_noise_imu,
};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::TestRunner;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Bug {
    None,
    /// The attitude columns with the wrong sign.
    Sign,
    /// The attitude columns resolved in NED while the rows are ECEF.
    Frame,
    /// The lever-arm rotation term `-[(C (w x l)) x]` dropped from the attitude columns, and the gyro
    /// columns `-C [l x]` with it.
    MissingTerm,
}

fn c_en(nav: &ins_core::NavState) -> Matrix3<f64> {
    let g = nav.geodetic();
    earth::c_ne(g.lat_rad, g.lon_rad).transpose()
}

/// GNSS velocity with an injected Jacobian bug (the innovation is the real model's).
#[derive(Debug)]
struct BuggyVelocity {
    inner: GnssVelocity,
    bug: Bug,
}

impl MeasurementModel for BuggyVelocity {
    fn label(&self) -> &'static str {
        "buggy-vel"
    }
    fn measurement(&self, ctx: &ModelContext<'_>) -> Result<Measurement, gnss_obs::Error> {
        let mut m = MeasurementModel::measurement(&self.inner, ctx)?;
        let c = ctx.nav.att_be.to_rotation_matrix().into_inner();
        let l = ctx.antenna_lever_arm_b_m(self.inner.lever_arm_b_m());
        let w = ctx.omega_ib_b_radps();
        for (id, blk) in &mut m.jacobian {
            if *id != BlockId::Attitude {
                continue;
            }
            match self.bug {
                Bug::None => {}
                Bug::Sign => *blk = -blk.clone(),
                Bug::Frame => *blk = to_dyn(&c_en(ctx.nav)) * blk.clone(),
                Bug::MissingTerm => *blk += to_dyn(&skew(&(c * w.cross(&l)))),
            }
        }
        if self.bug == Bug::MissingTerm {
            m.jacobian.retain(|(id, _)| *id != BlockId::GyroBias && *id != BlockId::GyroZColumn);
        }
        Ok(m)
    }
}

fn to_dyn(m: &Matrix3<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(3, 3, |i, j| m[(i, j)])
}

fn layout18_lever() -> StateLayout {
    let mut b = config().blocks(StateSet::ZColumn18).unwrap();
    b.push(Arc::new(ParamBlock::lever_arm(ErrorModel::random_constant(0.1)).unwrap()));
    StateLayout::new(b).unwrap()
}

fn config() -> LayoutConfig {
    let deg = std::f64::consts::PI / 180.0;
    LayoutConfig {
        position_sigma_m: 2.0,
        velocity_sigma_mps: 0.2,
        attitude_sigma_rad: Vector3::new(0.5, 0.5, 2.0) * deg,
        arw_psd_rad2ps: Vector3::repeat((0.3 * deg / 60.0).powi(2)),
        vrw_psd_m2ps3: Vector3::repeat((0.1f64 / 60.0).powi(2)),
        gyro_bias: ErrorModel::random_constant(10.0 * deg / 3600.0).into(),
        accel_bias: ErrorModel::random_constant(0.05).into(),
        gyro_z_column: ErrorModel::random_constant(1e-3),
        gyro_scale: ErrorModel::random_constant(1e-3),
        accel_scale: ErrorModel::random_constant(1e-3),
    }
}

fn some_points(n: usize) -> Vec<CheckPoint> {
    let s = strategies::check_point(layout18_lever(), 30.0, Attitudes::Uniform, 0.5);
    let mut r = TestRunner::deterministic();
    (0..n).map(|_| s.new_tree(&mut r).unwrap().current()).collect()
}

#[test]
fn the_jacobian_checker_catches_sign_frame_and_missing_term() {
    for p in some_points(16) {
        let inner =
            GnssVelocity::new(Vector3::zeros(), Vector3::repeat(0.05), p.aux.lever_arm_b_m, Vector3::zeros()).unwrap();
        let checker = JacobianChecker::new();
        let good = checker.check(&BuggyVelocity { inner: inner.clone(), bug: Bug::None }, &p).unwrap();
        assert!(good.passed(), "{good}");
        for bug in [Bug::Sign, Bug::Frame, Bug::MissingTerm] {
            let r = checker.check(&BuggyVelocity { inner: inner.clone(), bug }, &p).unwrap();
            assert!(!r.passed(), "{bug:?} not caught:\n{r}");
            let failing: Vec<BlockId> = r.failures().map(|c| c.block).collect();
            assert!(failing.contains(&BlockId::Attitude), "{bug:?}: {failing:?}");
            if bug == Bug::MissingTerm {
                assert!(failing.contains(&BlockId::GyroBias), "{bug:?}: {failing:?}");
            }
            // The report names the states and carries the numbers.
            let text = r.to_string();
            assert!(text.contains("FAIL Attitude["), "{text}");
        }
    }
}

/// A user gyro block with an injected bug: a bias triad (`w_hat - w = db`).
#[derive(Debug)]
struct UserGyroBias(Bug);

impl StateBlock for UserGyroBias {
    fn id(&self) -> BlockId {
        BlockId::User("gyro-bias")
    }
    fn dim(&self) -> usize {
        3
    }
    fn prior_sigma(&self) -> Vec<f64> {
        vec![1e-4; 3]
    }
    fn coupling(&self) -> Coupling {
        Coupling::Gyro
    }
    fn sensor_jacobian(&self, _w: &Vector3<f64>, out: &mut [Vector3<f64>]) {
        for (j, o) in out.iter_mut().enumerate() {
            *o = Vector3::ith(j, 1.0);
        }
    }
    fn sensor_structure(&self) -> SensorStructure {
        SensorStructure::Bias
    }
    fn apply_correction(&self, dx: &[f64], t: &mut CorrectionTarget<'_>) -> Result<(), ins_kf::Error> {
        let d = Vector3::new(dx[0], dx[1], dx[2]);
        match self.0 {
            Bug::None => t.imu.gyro_bias_radps += d,
            // Corrections subtract the error from the estimate; the compensation *adds* a bias estimate: the
            // classic slip is to subtract here too.
            Bug::Sign => t.imu.gyro_bias_radps -= d,
            // The state is taken as NED-resolved and rotated into body for the compensation, while
            // sensor_jacobian says body axes.
            Bug::Frame => t.imu.gyro_bias_radps += t.nav.att_bn().inverse() * d,
            // The third state is a z-gyro error that scales with the rate (it also feeds the z scale
            // factor), and sensor_jacobian forgets the `w_z` term.
            Bug::MissingTerm => {
                t.imu.gyro_bias_radps += d;
                t.imu.gyro_matrix[(2, 2)] += dx[2];
            }
        }
        Ok(())
    }
}

#[test]
fn the_dynamics_checker_catches_sign_frame_and_missing_term() {
    for mut p in some_points(16) {
        p.raw_omega_ib_b_radps += Vector3::new(0.0, 0.0, 0.3);
        let tol = Tolerance::default();
        let good = check_block(&(Arc::new(UserGyroBias(Bug::None)) as Arc<dyn StateBlock>), &p, tol).unwrap();
        assert!(good.passed(), "{good}");
        for bug in [Bug::Sign, Bug::Frame, Bug::MissingTerm] {
            let r = check_block(&(Arc::new(UserGyroBias(bug)) as Arc<dyn StateBlock>), &p, tol).unwrap();
            assert!(!r.passed(), "{bug:?} not caught:\n{r}");
        }
    }
    // The built-in blocks pass, including the z column's element structure.
    let p = &some_points(1)[0];
    for slot in layout18_lever().slots() {
        let r = check_block(&slot.block, p, Tolerance::default()).unwrap();
        assert!(r.passed(), "{r}");
    }
}

/// A block whose declared structure disagrees with its Jacobian (says `Bias`, is a scale factor).
#[derive(Debug)]
struct MislabelledScale;

impl StateBlock for MislabelledScale {
    fn id(&self) -> BlockId {
        BlockId::User("z-scale")
    }
    fn dim(&self) -> usize {
        3
    }
    fn prior_sigma(&self) -> Vec<f64> {
        vec![1e-3; 3]
    }
    fn coupling(&self) -> Coupling {
        Coupling::Gyro
    }
    fn sensor_jacobian(&self, w: &Vector3<f64>, out: &mut [Vector3<f64>]) {
        for (j, o) in out.iter_mut().enumerate() {
            *o = Vector3::ith(j, w.z);
        }
    }
    fn sensor_structure(&self) -> SensorStructure {
        SensorStructure::Bias
    }
    fn apply_correction(&self, dx: &[f64], t: &mut CorrectionTarget<'_>) -> Result<(), ins_kf::Error> {
        for (j, d) in dx.iter().enumerate() {
            t.imu.gyro_matrix[(j, 2)] += d;
        }
        Ok(())
    }
}

#[test]
fn a_structure_that_disagrees_with_the_jacobian_is_reported() {
    let mut p = some_points(1).remove(0);
    p.raw_omega_ib_b_radps = Vector3::new(0.1, -0.2, 0.4);
    let r = check_block(&(Arc::new(MislabelledScale) as Arc<dyn StateBlock>), &p, Tolerance::default()).unwrap();
    // The numeric columns agree with sensor_jacobian (the dynamics are right) but the structure lies.
    assert!(r.columns.iter().all(|c| c.passed), "{r}");
    assert!(r.structure.is_err() && !r.passed(), "{r}");
}

/// GNSS antenna position with an injected bug in both `h` and `H` (consistent with each other, so only the
/// harness, with fixes simulated from the truth, can see it), or in `H` alone.
#[derive(Debug)]
struct BuggyPosition {
    fix: Vector3<f64>,
    lever_b_m: Vector3<f64>,
    bug: Bug,
}

const FIX_SIGMA_M: f64 = 0.02;

impl MeasurementModel for BuggyPosition {
    fn label(&self) -> &'static str {
        "buggy-pos"
    }
    fn measurement(&self, ctx: &ModelContext<'_>) -> Result<Measurement, gnss_obs::Error> {
        let mut m = GnssPosition::new(FixPosition::Ecef(self.fix), Vector3::repeat(FIX_SIGMA_M), self.lever_b_m)?
            .measurement(ctx.nav)?;
        match self.bug {
            Bug::None => {}
            Bug::Sign => {
                for (id, blk) in &mut m.jacobian {
                    if *id == BlockId::Position {
                        *blk = -blk.clone();
                    }
                }
            }
            // The lever arm rotated with C_b^n and added to an ECEF position, in h and H alike.
            Bug::Frame => {
                let c_bn = ctx.nav.att_bn().to_rotation_matrix().into_inner();
                let dz = ctx.nav.pos_e_m + c_bn * self.lever_b_m - self.fix;
                m.innovation = DVector::from_column_slice(dz.as_slice());
                for (id, blk) in &mut m.jacobian {
                    if *id == BlockId::Attitude {
                        *blk = to_dyn(&-skew(&(c_bn * self.lever_b_m)));
                    }
                }
            }
            // The lever-arm rotation column -[(C l) x] dropped.
            Bug::MissingTerm => m.jacobian.retain(|(id, _)| *id != BlockId::Attitude),
        }
        Ok(m)
    }
}

fn position_harness(bug: Bug) -> ConsistencyHarness {
    let c = config();
    let lever = Vector3::new(1.5, 0.5, -1.0);
    let layout = StateLayout::standard(StateSet::Bias15, &c).unwrap();
    let scenario = Scenario::turning_car(white_noise_imu(c.arw_psd_rad2ps, c.vrw_psd_m2ps3), 30.0);
    let sensor = Sensor::new("buggy-pos", 3, move |z: &DVector<f64>| {
        Ok(Box::new(BuggyPosition { fix: Vector3::new(z[0], z[1], z[2]), lever_b_m: lever, bug })
            as Box<dyn MeasurementModel>)
    })
    // RTK-grade fixes of the true antenna, simulated independently of the model under test.
    .simulated_by(move |truth: &CheckPoint, rng| {
        let antenna = truth.nav.pos_e_m + truth.nav.att_be * lever;
        DVector::from_column_slice(antenna.as_slice()) + normal_vector(rng, 3) * FIX_SIGMA_M
    });
    ConsistencyHarness::new(layout, scenario).unwrap().with_sensor(sensor)
}

#[test]
fn the_consistency_harness_catches_sign_frame_and_missing_term() {
    let good = position_harness(Bug::None).run(20, 7).unwrap();
    println!("correct model:\n{good}");
    assert!(good.passed(0.8), "{good}");
    for bug in [Bug::Sign, Bug::Frame, Bug::MissingTerm] {
        let r = position_harness(bug).run(20, 7);
        match r {
            Ok(r) => {
                println!("{bug:?}:\n{r}");
                assert!(!r.passed(0.8), "{bug:?} not caught:\n{r}");
            }
            // A wrong sign can blow the filter up: a refused correction is a loud failure too.
            Err(e) => println!("{bug:?}: the run failed: {e}"),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// The checker itself: at any point, the error read back through the corrections is the error put in.
    #[test]
    fn estimate_error_inverts_perturbed(p in strategies::check_point(layout18_lever(), 30.0, Attitudes::Uniform, 0.5),
                                        d in strategies::error_state(&layout18_lever(), 3.0)) {
        let est = p.perturbed(d.as_slice()).unwrap();
        let steps = ins_testkit::probe_steps(&p.layout);
        let e = ins_testkit::estimate_error(&est, &p, &steps).unwrap();
        // Additive states to the rounding of ECEF coordinates (eps * 6.4e6 m = 1.4e-9 m); attitude errors of
        // 3 sigma (0.1 rad) compose exactly, the probe's rounding (eps / 1.7e-7 rad) gives 1e-9 relative.
        for i in 0..d.len() {
            prop_assert!((e[i] - d[i]).abs() <= 1e-8 * (1.0 + d[i].abs()), "state {}: {} vs {}", i, e[i], d[i]);
        }
    }
}
