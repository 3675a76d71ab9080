//! Finite-difference checks of the models as a navigator applies them, through
//! [`gnss_obs::MeasurementModel`] in a [`gnss_obs::ModelContext`], with every self-calibration block in the
//! layout: time offset, antenna lever arm, mounting angles, wheel lever arm, scale and latency, gyro and
//! accelerometer biases and scale factors.
//!
//! Each state is perturbed through the block's own closed-loop correction
//! ([`ins_kf::StateBlock::apply_correction`] + `ImuCompensation::refresh`): correcting by `-e` moves the
//! error state to `+e`, so `H e = (dz(correct(-e)) - dz(correct(+e))) / 2`. That checks the Jacobian, the
//! correction and the sign convention together, for every column of every block in the layout (a block
//! without columns must have a zero finite difference).

use std::sync::Arc;

use gnss_obs::{FixPosition, GnssPosition, GnssVelocity, MeasurementModel, ModelContext, Nhc, WheelSpeed, Zaru};
use ins_core::{Euler, Geodetic, GpsTime, ImuCompensation, NavState};
use ins_kf::{
    AuxParams, BiasBlock, BlockId, CorrectionTarget, ErrorModel, MatrixBlock, NavBlock, ParamBlock, Sensor, StateBlock,
    StateLayout,
};
use nalgebra::{DMatrix, Vector3};
use proptest::prelude::*;

/// Everything a context is made of, owned.
#[derive(Clone, Debug)]
struct World {
    nav: NavState,
    comp: ImuCompensation,
    raw_w: Vector3<f64>,
    raw_f: Vector3<f64>,
    aux: AuxParams,
}

fn full_layout() -> StateLayout {
    let rc = ErrorModel::random_constant;
    let blocks: Vec<Arc<dyn StateBlock>> = vec![
        Arc::new(NavBlock::position(Vector3::repeat(1.0)).unwrap()),
        Arc::new(NavBlock::velocity(Vector3::repeat(0.1), 0.0).unwrap()),
        Arc::new(NavBlock::attitude(Vector3::repeat(0.01), 0.0).unwrap()),
        Arc::new(BiasBlock::new(Sensor::Gyro, rc(1e-4)).unwrap()),
        Arc::new(BiasBlock::new(Sensor::Accel, rc(1e-2)).unwrap()),
        Arc::new(MatrixBlock::gyro_scale(rc(1e-3)).unwrap()),
        Arc::new(MatrixBlock::accel_scale(rc(1e-3)).unwrap()),
        Arc::new(ParamBlock::lever_arm(rc(0.1)).unwrap()),
        Arc::new(ParamBlock::time_offset(rc(0.1)).unwrap()),
        Arc::new(ParamBlock::mounting(rc(0.01)).unwrap()),
        Arc::new(ParamBlock::wheel_lever_arm(rc(0.1)).unwrap()),
        Arc::new(ParamBlock::odometer_scale(rc(0.01)).unwrap()),
        Arc::new(ParamBlock::wheel_latency(rc(0.1)).unwrap()),
    ];
    StateLayout::new(blocks).unwrap()
}

fn v3(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-range..range).prop_map(Vector3::from)
}

/// A random world: anywhere below 80 deg latitude, car-to-aircraft speeds, any attitude, rates up to
/// 1 rad/s, specific forces around gravity, biases of a MEMS IMU, parameters off by up to 0.2 s (time
/// offset), 0.3 s (latency), 3 deg (mounting) and 5 % (odometer).
fn world_strategy() -> impl Strategy<Value = World> {
    let nav =
        (-80.0..80.0f64, -180.0..180.0f64, -100.0..5000.0f64, v3(40.0), v3(3.0)).prop_map(|(lat, lon, h, v, e)| {
            let t = GpsTime::from_week_sow(1485, 152143.0).unwrap();
            NavState::from_geodetic(
                t,
                &Geodetic::from_degrees(lat, lon, h),
                &v,
                &Euler::new(e[0] * 0.5, e[1] * 0.4, e[2]),
            )
        });
    let params = (v3(3.0), v3(3.0), -0.2..0.2f64, -0.3..0.3f64, v3(0.05), -0.05..0.05f64);
    (nav, v3(1.0), v3(3.0), v3(1e-3), v3(0.1), params).prop_map(|(nav, w, f, bg, ba, p)| {
        let mut comp = ImuCompensation::default();
        comp.gyro_bias_radps = bg;
        comp.accel_bias_mps2 = ba;
        comp.refresh().unwrap();
        let aux = AuxParams {
            lever_arm_b_m: p.0,
            wheel_lever_arm_b_m: p.1,
            time_offset_s: p.2,
            wheel_latency_s: p.3,
            mounting_vb: Euler::new(p.4.x, p.4.y, p.4.z).to_quaternion(),
            odometer_scale: p.5,
            ..AuxParams::default()
        };
        World { nav, comp, raw_w: w + bg, raw_f: f + Vector3::new(0.0, 0.0, -9.8) + ba, aux }
    })
}

fn innovation(model: &dyn MeasurementModel, w: &World, layout: &StateLayout) -> nalgebra::DVector<f64> {
    let ctx = ModelContext {
        nav: &w.nav,
        compensation: &w.comp,
        raw_omega_ib_b_radps: w.raw_w,
        raw_f_ib_b_mps2: w.raw_f,
        aux: &w.aux,
        layout,
    };
    model.measurement(&ctx).unwrap().innovation
}

/// The world after the closed-loop correction of one block by `dx`.
fn corrected(w: &World, block: &dyn StateBlock, dx: &[f64]) -> World {
    let mut out = w.clone();
    let mut t = CorrectionTarget { nav: &mut out.nav, imu: &mut out.comp, aux: &mut out.aux };
    block.apply_correction(dx, &mut t).unwrap();
    out.comp.refresh().unwrap();
    out
}

/// Finite-difference step per block: large enough that the rounding of ECEF-sized predictions
/// (|h| ~ 6.4e6 m, a few 1e-9 m per evaluation) stays below 1e-6 of the column, small enough that the
/// truncation error of the central difference (second order; only attitude and mounting enter
/// non-linearly, through rotations) stays below 1e-6 relative.
fn step(id: BlockId) -> f64 {
    match id {
        BlockId::Position => 1e-2,
        _ => 1e-3,
    }
}

// Tolerance: 1e-5 relative to (1 + |H_ij|), covering truncation and rounding above with a margin of 10.
const TOL: f64 = 1e-5;

fn check_all(model: &dyn MeasurementModel, w: &World, layout: &StateLayout) -> Result<(), TestCaseError> {
    let ctx = ModelContext {
        nav: &w.nav,
        compensation: &w.comp,
        raw_omega_ib_b_radps: w.raw_w,
        raw_f_ib_b_mps2: w.raw_f,
        aux: &w.aux,
        layout,
    };
    let m = model.measurement(&ctx).unwrap();
    let rows = m.innovation.len();
    for (id, blk) in &m.jacobian {
        prop_assert!(layout.contains(*id), "{} emitted {:?}, not in the layout", model.label(), id);
        let d = layout.range(*id).unwrap().1;
        prop_assert_eq!(blk.shape(), (rows, d), "{} {:?}", model.label(), id);
    }
    for slot in layout.slots() {
        let b = slot.block.as_ref();
        let d = b.dim();
        let analytic =
            m.jacobian.iter().filter(|(id, _)| *id == b.id()).fold(DMatrix::zeros(rows, d), |acc, (_, blk)| acc + blk);
        let h = step(b.id());
        for j in 0..d {
            let mut e = vec![0.0; d];
            e[j] = h;
            let plus = innovation(model, &corrected(w, b, &e.iter().map(|x| -x).collect::<Vec<_>>()), layout);
            let minus = innovation(model, &corrected(w, b, &e), layout);
            let fd = (plus - minus) / (2.0 * h);
            for i in 0..rows {
                let a = analytic[(i, j)];
                prop_assert!(
                    (fd[i] - a).abs() <= TOL * (1.0 + a.abs()),
                    "{} {:?} ({}, {}): analytic {} finite difference {}",
                    model.label(),
                    b.id(),
                    i,
                    j,
                    a,
                    fd[i]
                );
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn gnss_position_with_time_offset_and_lever_arm(w in world_strategy()) {
        let layout = full_layout();
        let fix = FixPosition::Ecef(w.nav.pos_e_m + Vector3::new(1.0, -2.0, 0.5));
        let model = GnssPosition::new(fix, Vector3::new(0.02, 0.02, 0.05), Vector3::new(9.0, 9.0, 9.0)).unwrap();
        check_all(&model, &w, &layout)?;
    }

    #[test]
    fn gnss_velocity_with_time_offset_and_lever_arm(w in world_strategy()) {
        let layout = full_layout();
        let z = w.nav.vel_e_mps + Vector3::new(0.1, 0.2, -0.1);
        let model = GnssVelocity::new(z, Vector3::new(0.05, 0.05, 0.1), Vector3::new(9.0, 9.0, 9.0), Vector3::zeros()).unwrap();
        check_all(&model, &w, &layout)?;
    }

    #[test]
    fn gnss_velocity_with_a_velocity_latency(w in world_strategy(), latency_s in -0.5f64..0.5) {
        // The latency adds to the time offset: the columns must still be those of the prediction.
        let layout = full_layout();
        let z = w.nav.vel_e_mps + Vector3::new(0.1, 0.2, -0.1);
        let model = GnssVelocity::new(z, Vector3::new(0.05, 0.05, 0.1), Vector3::new(9.0, 9.0, 9.0), Vector3::zeros())
            .unwrap()
            .with_latency_s(latency_s)
            .unwrap();
        check_all(&model, &w, &layout)?;
        // And it is exactly an extra time offset: the same prediction as a context whose offset is larger
        // by the latency (to 1e-9 relative: rounding of one sum).
        let mut w2 = w.clone();
        w2.aux.time_offset_s += latency_s;
        let plain = GnssVelocity::new(z, Vector3::new(0.05, 0.05, 0.1), Vector3::new(9.0, 9.0, 9.0), Vector3::zeros()).unwrap();
        fn ctx<'a>(w: &'a World, layout: &'a StateLayout) -> ModelContext<'a> {
            ModelContext {
                nav: &w.nav,
                compensation: &w.comp,
                raw_omega_ib_b_radps: w.raw_w,
                raw_f_ib_b_mps2: w.raw_f,
                aux: &w.aux,
                layout,
            }
        }
        let with_latency = model.predict_in(&ctx(&w, &layout)).unwrap();
        let with_offset = plain.predict_in(&ctx(&w2, &layout)).unwrap();
        prop_assert!((with_latency - with_offset).norm() < 1e-9 * (1.0 + with_offset.norm()));
    }
    #[test]
    fn wheel_with_mounting_lever_arm_scale_and_latency(w in world_strategy()) {
        let layout = full_layout();
        let model = WheelSpeed::new(10.0, 0.05, Vector3::new(9.0, 9.0, 9.0), Vector3::zeros()).unwrap();
        check_all(&model, &w, &layout)?;
    }

    #[test]
    fn nhc_with_mounting(w in world_strategy(), l in v3(3.0)) {
        let layout = full_layout();
        let model = Nhc::new(0.1, 0.05, l, Vector3::zeros()).unwrap();
        check_all(&model, &w, &layout)?;
    }

    #[test]
    fn zaru_with_gyro_scale(w in world_strategy()) {
        let layout = full_layout();
        let model = Zaru::new(Vector3::zeros(), 1e-4).unwrap();
        check_all(&model, &w, &layout)?;
    }
}

/// Absent blocks get no columns, but their values still shape the prediction: with a 9-state layout only
/// position, velocity and attitude columns come out, while the time offset, mounting, latency and scale in
/// `AuxParams` still move the innovations (fixed, known parameters), and the lever arms are the
/// constructors' instead of `AuxParams`'.
#[test]
fn absent_blocks_get_no_columns_but_their_values_are_used() {
    let nav9 = StateLayout::new(full_layout().slots()[..3].iter().map(|s| s.block.clone()).collect()).unwrap();
    let t = GpsTime::from_week_sow(1485, 152143.0).unwrap();
    let nav = NavState::from_geodetic(
        t,
        &Geodetic::from_degrees(45.0, 7.0, 300.0),
        &Vector3::new(10.0, 2.0, 0.0),
        &Euler::new(0.0, 0.0, 0.2),
    );
    let base = World {
        nav,
        comp: ImuCompensation::default(),
        raw_w: Vector3::new(0.0, 0.0, 0.2),
        raw_f: Vector3::new(1.0, 0.5, -9.8),
        aux: AuxParams::default(),
    };
    let mut shifted = base.clone();
    shifted.aux.time_offset_s = 0.1;
    shifted.aux.wheel_latency_s = 0.3;
    shifted.aux.odometer_scale = 0.01;
    shifted.aux.mounting_vb = Euler::new(0.0, 0.02, 0.02).to_quaternion();
    shifted.aux.lever_arm_b_m = Vector3::new(5.0, 5.0, 5.0);
    shifted.aux.wheel_lever_arm_b_m = Vector3::new(5.0, 5.0, 5.0);
    let l = Vector3::new(0.3, -0.1, -1.2);
    let models: Vec<Box<dyn MeasurementModel>> = vec![
        Box::new(GnssPosition::new(FixPosition::Ecef(nav.pos_e_m), Vector3::repeat(0.02), l).unwrap()),
        Box::new(GnssVelocity::new(nav.vel_e_mps, Vector3::repeat(0.05), l, Vector3::zeros()).unwrap()),
        Box::new(WheelSpeed::new(10.0, 0.05, Vector3::new(-1.0, 0.0, 0.4), Vector3::zeros()).unwrap()),
        Box::new(Nhc::new(0.1, 0.05, Vector3::zeros(), Vector3::zeros()).unwrap()),
    ];
    for m in &models {
        fn ctx<'a>(w: &'a World, layout: &'a StateLayout) -> ModelContext<'a> {
            ModelContext {
                nav: &w.nav,
                compensation: &w.comp,
                raw_omega_ib_b_radps: w.raw_w,
                raw_f_ib_b_mps2: w.raw_f,
                aux: &w.aux,
                layout,
            }
        }
        let a = m.measurement(&ctx(&base, &nav9)).unwrap();
        let b = m.measurement(&ctx(&shifted, &nav9)).unwrap();
        assert!(
            b.jacobian.iter().all(|(id, _)| matches!(id, BlockId::Position | BlockId::Velocity | BlockId::Attitude)),
            "{}",
            m.label()
        );
        // 0.1 s at 10 m/s is 1 m (position), 0.1 s of 1 m/s^2 is 0.1 m/s (velocity), 0.3 s of it less 1 %
        // of 10 m/s is 0.2 m/s (wheel), 0.02 rad of
        // 10 m/s is 0.2 m/s (NHC): every model moves by at least 5 cm(/s); a 5 m lever arm would move the
        // GNSS predictions by metres, and does not, since the block is absent.
        let moved = (&b.innovation - &a.innovation).norm();
        assert!(moved > 0.05 && moved < 2.0, "{}: innovation moved by {moved}", m.label());
    }
}
