//! A configuration that names only an `imu.preset` gets the figures of the one set of presets,
//! `ins_core::ImuSpec` (the ones the simulator makes data with): before they were shared, the SiIMU01
//! preset here had a 300 s bias correlation time against the simulator's 100 s.

use approx::assert_relative_eq;
use gins_eval::config::{ImuNoise, ImuPreset};
use ins_core::ImuSpec;

#[test]
fn configuration_presets_are_the_spec_presets() {
    for (preset, spec) in [
        (ImuPreset::Siimu01, ImuSpec::siimu01()),
        (ImuPreset::Hg1700, ImuSpec::hg1700()),
        (ImuPreset::ConsumerMems, ImuSpec::consumer_mems()),
    ] {
        let si = ImuNoise::default().to_si(Some(preset)).unwrap();
        let (g, a) = (&spec.gyro, &spec.accel);
        assert_eq!((si.gyro_bias_tau_s, si.accel_bias_tau_s), (g.bias_corr_time_s, a.bias_corr_time_s), "{preset:?}");
        // datasheet units and back, per body axis: equal to rounding (1e-12 relative)
        for (config, spec) in [
            (si.gyro_arw_rad_per_sqrt_s, g.arw_rad_per_rts),
            (si.accel_vrw_mps_per_sqrt_s, a.vrw_mps_per_rts),
            (si.gyro_bias_sigma_radps, g.bias_instability_radps),
            (si.accel_bias_sigma_mps2, a.bias_instability_mps2),
        ] {
            assert_relative_eq!(config, spec, max_relative = 1e-12);
        }
        assert_relative_eq!(si.initial_gyro_bias_sigma_radps, g.turn_on_bias_radps, max_relative = 1e-12);
        assert_relative_eq!(si.initial_accel_bias_sigma_mps2, a.turn_on_bias_mps2, max_relative = 1e-12);
    }
}
