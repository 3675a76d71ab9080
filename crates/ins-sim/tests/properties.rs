//! Property tests of the simulator's and the budget's invariants.
use ins_core::truth::Trajectory;
use ins_sim::budget::{BudgetSpec, Source, physical_error_m, position_error_m};
use ins_sim::imu::{ImuErrorModel, ImuSpec};
use ins_sim::trajectory::{Bump, Channel, DriveSpec};
use nalgebra::Vector3;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Any seed gives a route whose velocity is along body x, whose speed is never negative, and whose
    /// position is continuous across the knots (no jump larger than speed * dt).
    #[test]
    fn routes_are_land_vehicle_like(seed in any::<u64>(), t in 0.0f64..1200.0) {
        let lv = DriveSpec::medium_dynamics().generate(seed).unwrap();
        let p = lv.at(t);
        let vb = p.att_be.inverse() * p.vel_e_mps;
        prop_assert!(vb.x >= -1e-9 && vb.y.abs() < 1e-9 && vb.z.abs() < 1e-9);
        let q = lv.at(t + 1e-4);
        prop_assert!((q.pos_e_m - p.pos_e_m).norm() <= 1e-4 * (vb.x + 1.0));
    }

    /// A channel's value is continuous and its rate is the derivative of its value.
    #[test]
    fn channels_are_smooth(amounts in proptest::collection::vec(-3.0f64..3.0, 1..6), t in 0.0f64..60.0) {
        let bumps: Vec<Bump> = amounts.iter().enumerate()
            .map(|(i, &a)| Bump { start_s: 10.0 * i as f64, duration_s: 7.0, amount: a }).collect();
        let ch = Channel::new(0.5, bumps).unwrap();
        let h = 1e-5;
        let fd = (ch.value(t + h) - ch.value(t - h)) / (2.0 * h);
        prop_assert!((fd - ch.rate(t)).abs() < 1e-6, "{} vs {}", fd, ch.rate(t));
        let total: f64 = amounts.iter().sum();
        prop_assert!((ch.value(1e3) - 0.5 - total).abs() < 1e-12);
    }

    /// Without noise, the run's own compensation undoes the corruption (the sensor model is the one
    /// ins-core inverts), for any seed and any increments.
    #[test]
    fn compensation_inverts_the_error_model(seed in any::<u64>(), w in proptest::array::uniform3(-2.0f64..2.0),
                                            f in proptest::array::uniform3(-20.0f64..20.0)) {
        let mut spec = ImuSpec::siimu01();
        spec.gyro.arw_rad_per_rts = nalgebra::Vector3::zeros();
        spec.accel.vrw_mps_per_rts = nalgebra::Vector3::zeros();
        spec.gyro.bias_instability_radps = nalgebra::Vector3::zeros();
        spec.accel.bias_instability_mps2 = nalgebra::Vector3::zeros();
        spec.gyro.g_sensitivity_radps_per_mps2 = 0.0;
        let mut m = ImuErrorModel::new(&spec, seed).unwrap();
        let dt = 0.01;
        let truth = ins_core::ImuSample::new(ins_core::GpsTime::from_nanos(10_000_000), dt,
            Vector3::from(w) * dt, Vector3::from(f) * dt).unwrap();
        let out = m.errors().compensation().unwrap().apply(&m.corrupt(&truth));
        prop_assert!((out.dtheta_rad - truth.dtheta_rad).amax() < 1e-15);
        prop_assert!((out.dv_mps - truth.dv_mps).amax() < 1e-14);
    }

    /// Every budget row is linear in its sensor error and grows with time by its power of t.
    #[test]
    fn budget_rows_scale(k in 0.1f64..10.0, t in 1.0f64..100.0) {
        let s = BudgetSpec::siimu01_paper();
        let mut s2 = s;
        s2.gyro_bias_instability_radps *= k;
        s2.gyro_arw_rad_per_rts *= k;
        s2.gyro_misalignment_rad *= k;
        s2.accel_bias_instability_mps2 *= k;
        s2.accel_scale_factor *= k;
        s2.accel_vrw_mps_per_rts *= k;
        for (src, power) in [(Source::GyroBiasInstability, 3.0), (Source::GyroNoise, 2.5), (Source::GyroMisalignment, 2.0),
                             (Source::AccelBiasInstability, 2.0), (Source::AccelScaleFactor, 1.0), (Source::AccelNoise, 1.5)] {
            let a = position_error_m(&s, src, t).unwrap();
            let b = position_error_m(&s2, src, t).unwrap();
            prop_assert!((b / a / k - 1.0).abs() < 1e-9, "{:?}", src);
            let a2 = position_error_m(&s, src, 2.0 * t).unwrap();
            prop_assert!((a2 / a / 2f64.powf(power) - 1.0).abs() < 1e-9, "{:?}", src);
            let p = physical_error_m(&s, src, t).unwrap();
            prop_assert!(p > 0.0 && p.is_finite());
        }
    }
}
