//! The `LayoutConfig` constructor checks its inputs and defaults no sensor model.

use ins_kf::{Error, ErrorModel, LayoutConfig, StateLayout, StateSet};
use nalgebra::Vector3;

fn nav() -> Result<LayoutConfig, Error> {
    LayoutConfig::new(1.0, 0.1, Vector3::repeat(0.01), 1e-8, 1e-6)
}

#[test]
fn bad_priors_and_noise_are_named_errors() {
    let att = Vector3::repeat(0.01);
    assert!(matches!(LayoutConfig::new(-1.0, 0.1, att, 1e-8, 1e-6), Err(Error::NonPositive { .. })));
    assert!(matches!(LayoutConfig::new(1.0, f64::NAN, att, 1e-8, 1e-6), Err(Error::NonFinite { .. })));
    assert!(matches!(
        LayoutConfig::new(1.0, 0.1, Vector3::new(0.01, 0.0, 0.01), 1e-8, 1e-6),
        Err(Error::NonPositive { .. })
    ));
    assert!(matches!(LayoutConfig::new(1.0, 0.1, att, -1e-8, 1e-6), Err(Error::NonPositive { .. })));
    // A zero PSD is allowed (a noise-free axis), a zero sigma is not.
    assert!(LayoutConfig::new(1.0, 0.1, att, 0.0, 0.0).is_ok());
}

#[test]
fn a_set_needs_the_models_it_estimates_and_the_builder_matches_the_literal() {
    let cfg = nav().unwrap();
    // Nine states need no sensor model; fifteen need the biases, which have no default.
    assert_eq!(StateLayout::standard(StateSet::Nav9, &cfg).unwrap().dim(), 9);
    assert!(StateLayout::standard(StateSet::Bias15, &cfg).is_err());
    let gb = ErrorModel::gauss_markov(1e-4, 600.0);
    let ab = ErrorModel::random_constant(1e-2);
    let cfg = cfg.with_biases(gb, ab);
    assert_eq!(StateLayout::standard(StateSet::Bias15, &cfg).unwrap().dim(), 15);
    assert!(StateLayout::standard(StateSet::ZColumn18, &cfg).is_err());
    let zc = ErrorModel::random_constant(1e-3);
    let (gs, as_) = (ErrorModel::random_constant(2e-3), ErrorModel::random_constant(3e-3));
    let cfg = cfg.with_gyro_z_column(zc).with_scale_factors(gs, as_);
    assert_eq!(StateLayout::standard(StateSet::ZColumn18, &cfg).unwrap().dim(), 18);
    let literal = LayoutConfig {
        position_sigma_m: 1.0,
        velocity_sigma_mps: 0.1,
        attitude_sigma_rad: Vector3::repeat(0.01),
        arw_psd_rad2ps: Vector3::repeat(1e-8),
        vrw_psd_m2ps3: Vector3::repeat(1e-6),
        gyro_bias: gb.into(),
        accel_bias: ab.into(),
        gyro_z_column: zc,
        gyro_scale: gs,
        accel_scale: as_,
    };
    assert_eq!(cfg, literal);
}
