//! The IGG-III robust gate: full weight near the prediction, inflated noise a little off, rejection far off.

use ins_kf::{
    BlockId, ErrorModel, ErrorStateFilter, FilterConfig, Gate, LayoutConfig, Measurement, StateLayout, StateSet,
};
use nalgebra::{DMatrix, DVector, Vector3};

fn filter() -> ErrorStateFilter {
    let cfg = LayoutConfig {
        position_sigma_m: 1.0,
        velocity_sigma_mps: 0.1,
        attitude_sigma_rad: Vector3::repeat(0.01),
        arw_psd_rad2ps: Vector3::repeat(0.0),
        vrw_psd_m2ps3: Vector3::repeat(0.0),
        gyro_bias: ErrorModel::random_constant(1e-4).into(),
        accel_bias: ErrorModel::random_constant(1e-2).into(),
        gyro_z_column: ErrorModel::random_constant(1e-3),
        gyro_scale: ErrorModel::random_constant(1e-3),
        accel_scale: ErrorModel::random_constant(1e-3),
    };
    ErrorStateFilter::new(StateLayout::standard(StateSet::Nav9, &cfg).unwrap(), FilterConfig::default()).unwrap()
}

/// One row on position x: prior sigma 1 m, measurement sigma 1 m, so S = 2 m^2 and t = |dz| / sqrt(2).
fn fix(dz_m: f64) -> Measurement {
    Measurement {
        label: "x",
        innovation: DVector::from_element(1, dz_m),
        jacobian: vec![(BlockId::Position, DMatrix::from_row_slice(1, 3, &[1.0, 0.0, 0.0]))],
        noise_cov: DMatrix::from_element(1, 1, 1.0),
    }
}

const GATE: Gate = Gate::Robust { downweight_from: 2.5, reject_from: 6.0 };

#[test]
fn full_weight_below_k0_is_the_plain_update() {
    let (mut a, mut b) = (filter(), filter());
    let ra = a.update(&fix(2.0 * 2f64.sqrt()), GATE).unwrap();
    let rb = b.update(&fix(2.0 * 2f64.sqrt()), Gate::None).unwrap();
    assert_eq!(ra.weight, 1.0);
    assert!((ra.dx[0] - rb.dx[0]).abs() < 1e-15 && (ra.dx[0] - 2.0 * 2f64.sqrt() * 0.5).abs() < 1e-12);
    assert!((a.covariance()[(0, 0)] - 0.5).abs() < 1e-12);
}

#[test]
fn between_k0_and_k1_the_noise_is_inflated_by_one_over_the_weight() {
    let mut kf = filter();
    // t = 4: w = (2.5 / 4) ((6 - 4) / 3.5)^2 = 0.2041; R' = R / w = 4.9 m^2, gain 1 / (1 + 4.9).
    let t = 4.0;
    let r = kf.update(&fix(t * 2f64.sqrt()), GATE).unwrap();
    let w = (2.5 / t) * ((6.0 - t) / 3.5f64).powi(2);
    assert!((r.weight - w).abs() < 1e-12, "{}", r.weight);
    let gain = 1.0 / (1.0 + 1.0 / w);
    assert!((r.dx[0] - gain * t * 2f64.sqrt()).abs() < 1e-12);
    // Joseph form with the inflated R: P' = (1 - K) P.
    assert!((kf.covariance()[(0, 0)] - (1.0 - gain)).abs() < 1e-12);
    assert!(!r.rejected);
}

#[test]
fn beyond_k1_nothing_changes() {
    let mut kf = filter();
    let p0 = kf.covariance().clone();
    let r = kf.update(&fix(6.5 * 2f64.sqrt()), GATE).unwrap();
    assert!(r.rejected && r.weight == 0.0);
    assert_eq!(kf.covariance(), &p0);
    assert!(kf.error_state().iter().all(|x| *x == 0.0));
}

#[test]
fn bad_robust_settings_are_errors() {
    let mut kf = filter();
    assert!(kf.update(&fix(0.1), Gate::Robust { downweight_from: 0.0, reject_from: 3.0 }).is_err());
    assert!(kf.update(&fix(0.1), Gate::Robust { downweight_from: 3.0, reject_from: 3.0 }).is_err());
    assert!(kf.update(&fix(0.1), Gate::Robust { downweight_from: f64::NAN, reject_from: 3.0 }).is_err());
}

proptest::proptest! {
    /// The weight is 1 up to k0, decreasing and positive up to k1, and None beyond.
    #[test]
    fn the_weight_function_is_monotone(t1 in 0.0f64..10.0, dt in 0.0f64..5.0) {
        let (a, b) = (GATE.weight(t1), GATE.weight(t1 + dt));
        match (a, b) {
            (Some(x), Some(y)) => proptest::prop_assert!(y <= x && y > 0.0 && x <= 1.0),
            (Some(_), None) => proptest::prop_assert!(t1 + dt >= 6.0),
            (None, Some(_)) => proptest::prop_assert!(false, "rejected at {t1}, accepted at {}", t1 + dt),
            (None, None) => {}
        }
    }
}
