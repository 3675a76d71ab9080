//! The barometer example's block and model: the kit passes them on random states, and fails loudly, naming
//! the position columns, when the example's Jacobian is deliberately broken.

#[path = "../examples/barometer/baro.rs"]
mod baro;

use std::sync::Arc;

use baro::{BARO_BIAS, BaroBias, BaroHeight, Jacobian};
use ins_kf::{BlockId, ErrorModel, LayoutConfig, StateLayout, StateSet};
use ins_testkit::strategies::{self, Attitudes};
use ins_testkit::{CheckPoint, JacobianChecker};
use nalgebra::Vector3;
use proptest::prelude::*;

fn layout() -> StateLayout {
    let cfg = LayoutConfig {
        position_sigma_m: 2.0,
        velocity_sigma_mps: 0.2,
        attitude_sigma_rad: Vector3::repeat(0.01),
        arw_psd_rad2ps: Vector3::repeat(1e-8),
        vrw_psd_m2ps3: Vector3::repeat(1e-6),
        gyro_bias: ErrorModel::random_constant(1e-4).into(),
        accel_bias: ErrorModel::random_constant(0.05).into(),
        gyro_z_column: ErrorModel::random_constant(1e-3),
        gyro_scale: ErrorModel::random_constant(1e-3),
        accel_scale: ErrorModel::random_constant(1e-3),
    };
    let mut blocks = cfg.blocks(StateSet::Bias15).unwrap();
    blocks.push(Arc::new(BaroBias));
    StateLayout::new(blocks).unwrap()
}

fn points() -> impl Strategy<Value = CheckPoint> {
    (strategies::check_point(layout(), 40.0, Attitudes::Uniform, 1.0), -20.0..20.0f64).prop_map(|(mut p, b)| {
        p.aux.user.insert(BARO_BIAS, vec![b]);
        p
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn the_baro_jacobian_passes(p in points(), z in -500.0..5000.0f64) {
        let r = JacobianChecker::new().check(&BaroHeight { height_m: z, sigma_m: 0.3, jacobian: Jacobian::Geodetic }, &p).unwrap();
        prop_assert!(r.passed(), "{}", r);
    }

    /// Geocentric instead of geodetic up: the direction is off by up to 0.19 deg (`e^2 sin(2 lat) / 2`
    /// rad), 3.3e-3 in the position columns at 45 deg, 300 times the tolerance; anywhere the offset
    /// exceeds 1e-4 (latitudes 1 to 89 deg) the check must fail, on the position columns only.
    #[test]
    fn a_broken_baro_jacobian_fails_loudly(mut p in points(), lat in prop_oneof![1.0..89.0f64, -89.0..-1.0f64], lon in -180.0..180.0f64) {
        let h = ins_core::earth::ecef_to_geodetic(&p.nav.pos_e_m).height_m;
        p.nav.pos_e_m = ins_core::Geodetic::from_degrees(lat, lon, h).to_ecef();
        let broken = BaroHeight { height_m: 100.0, sigma_m: 0.3, jacobian: Jacobian::GeocentricBroken };
        let r = JacobianChecker::new().check(&broken, &p).unwrap();
        prop_assert!(!r.passed());
        prop_assert!(r.failures().all(|c| c.block == BlockId::Position), "{}", r);
        let text = r.to_string();
        prop_assert!(text.contains("FAIL Position["), "{}", text);
        // The bias column is right and says so.
        prop_assert!(r.columns.iter().any(|c| c.block == BlockId::User(BARO_BIAS) && c.passed));
    }
}
