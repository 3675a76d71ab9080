//! The navigator's SiIMU01 noise model and the simulator's SiIMU01 are one preset: a simulated drive is
//! navigated with the noise it was generated with.

use approx::assert_relative_eq;
use gins::nav::ImuNoise;
use ins_sim::imu::ImuSpec;

#[test]
fn navigator_and_simulator_share_the_siimu01_preset() {
    let nav = ImuNoise::siimu01();
    let spec = ImuSpec::siimu01();
    // The bias random walk has the Gauss-Markov PSD 2 sigma^2 / T of the simulated instability; with the
    // former 300 s (navigator) against 100 s (simulator) these differed by a factor of 3.
    // Per body axis, as the specification gives them.
    let sig = |v: f64| nalgebra::Vector3::repeat(v);
    assert_relative_eq!(nav.gyro_bias.psd, spec.gyro.bias_psd_rad2ps3(), max_relative = 1e-12);
    assert_relative_eq!(nav.accel_bias.psd, spec.accel.bias_psd_m2ps5(), max_relative = 1e-12);
    assert_relative_eq!(nav.gyro_bias.sigma, sig(spec.gyro.turn_on_bias_radps), max_relative = 1e-12);
    assert_relative_eq!(nav.accel_bias.sigma, sig(spec.accel.turn_on_bias_mps2), max_relative = 1e-12);
    assert_relative_eq!(nav.gyro_arw_rad_per_sqrt_s, spec.gyro.arw_rad_per_rts, max_relative = 1e-12);
    assert_relative_eq!(nav.accel_vrw_mps_per_sqrt_s, spec.accel.vrw_mps_per_rts, max_relative = 1e-12);
}
