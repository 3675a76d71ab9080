//! A standard-atmosphere troposphere, to take out of the observations before time differencing.
//!
//! The carrier-phase models of [`gnss_obs`] neglect the troposphere because its change over a second is
//! millimetres. Over 30 s and more it is not: the slant delay `T(e) = T_z m(e)` changes with the
//! elevation `e` at `dT/dt = -T_z m'(e) de/dt`; with `T_z = 2.4 m` and GPS elevation rates up to
//! 1.5e-4 rad/s that is 1 mm/s at 30 deg and 8 mm/s at 10 deg, i.e. 3 cm and 24 cm over 30 s. A model
//! removes most of it; what is left is the model's error (a few per cent of the delay).
//!
//! Model: Saastamoinen's zenith hydrostatic delay `0.0022768 P` (m, `P` in hPa) for the standard
//! atmosphere pressure at the receiver height, `P = 1013.25 (1 - 2.2557e-5 h)^5.2568`, a 0.1 m wet delay,
//! and the RTCA DO-229 mapping `m(e) = 1.001 / sqrt(0.002001 + sin^2 e)`.

use gnss_obs::SatStateEpoch;
use gnss_obs::tdcp::{elevation_rad, geometric_range};
use nalgebra::Vector3;

use crate::epochs::SignalEpoch;

/// Slant tropospheric delay of the standard atmosphere, m, at ellipsoidal height `height_m` and
/// elevation `elevation_rad` (clamped at 2 deg, where the mapping stops being meaningful).
pub fn standard_troposphere_m(height_m: f64, elevation_rad: f64) -> f64 {
    let h = height_m.clamp(-500.0, 9000.0);
    let p_hpa = 1013.25 * (1.0 - 2.2557e-5 * h).powf(5.2568);
    let zenith_m = 0.0022768 * p_hpa + 0.1;
    let s = elevation_rad.max(2f64.to_radians()).sin();
    zenith_m * 1.001 / (0.002001 + s * s).sqrt()
}

/// Subtract the standard troposphere seen from `receiver_e_m` (ECEF, m; metres of error change the
/// delay by far less than its model error) from every satellite's phase and pseudorange of the epoch.
/// Satellites below the horizon are left as they are (the models reject them).
pub fn remove_troposphere(epoch: &mut SignalEpoch, receiver_e_m: &Vector3<f64>) {
    let g = ins_core::earth::ecef_to_geodetic(receiver_e_m);
    for (s, p) in epoch.epoch.sats.iter_mut().zip(epoch.pseudorange_m.iter_mut()) {
        let r =
            geometric_range(&s.sat_pos_e_m, &s.sat_vel_e_mps, receiver_e_m, SatStateEpoch::TransmitTimeTransmitFrame);
        let el = elevation_rad(receiver_e_m, &r.sat_e_m);
        if el > 0.0 {
            let t = standard_troposphere_m(g.height_m, el);
            s.phase_cycles -= t / s.wavelength_m;
            *p -= t;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zenith_and_mapping() {
        // sea level: 2.31 m hydrostatic + 0.1 m wet at the zenith; about 1 / sin(e) at 30 deg
        let z = standard_troposphere_m(0.0, core::f64::consts::FRAC_PI_2);
        assert!((z - 2.407).abs() < 0.005, "{z}");
        let t30 = standard_troposphere_m(0.0, 30f64.to_radians());
        assert!((t30 / z - 2.0).abs() < 0.01, "{}", t30 / z);
        // 1000 m up: 12 % less pressure
        assert!(standard_troposphere_m(1000.0, 1.0) < 0.9 * standard_troposphere_m(0.0, 1.0));
    }
}
