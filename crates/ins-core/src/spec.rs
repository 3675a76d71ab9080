//! IMU error specifications: what a data sheet (or a measurement) says about a gyro and an accelerometer
//! triad, in SI units, and the presets the workspace uses.
//!
//! The noise terms are per axis ([`Vector3`], body FRD after the sensor-to-body rotation): real triads
//! differ, a consumer MEMS unit at rest can show angle random walks of 2.6, 16.3 and 0.59 deg/sqrt(h) on
//! its three axes. A specification that gives one figure per triad uses [`GyroSpec::isotropic`] /
//! [`AccelSpec::isotropic`] (or `Vector3::repeat`).
//!
//! The bias instability is modelled as a first-order Gauss-Markov process with stationary standard
//! deviation `sigma` and correlation time `T`; its driving white noise has the power spectral density
//! `q = 2 sigma^2 / T` ([`GyroSpec::bias_psd_rad2ps3`], [`AccelSpec::bias_psd_m2ps5`]). The same `q` is the
//! PSD of a random walk that grows like the Gauss-Markov process for times much shorter than `T` (its
//! variance `sigma^2 (1 - exp(-2 t / T))` starts as `q t`), which is how a filter that keeps the turn-on
//! bias as a constant models the instability on top of it.

use nalgebra::Vector3;

use crate::Error;

/// Degrees per hour in rad/s.
pub const DEG_PER_H: f64 = core::f64::consts::PI / 180.0 / 3600.0;
/// Degrees per root-hour in rad/sqrt(s).
pub const DEG_PER_RTH: f64 = core::f64::consts::PI / 180.0 / 60.0;
/// m/s per root-hour in m/s/sqrt(s).
pub const MPS_PER_RTH: f64 = 1.0 / 60.0;
/// Standard gravity, m/s^2 (the "g" of the specifications; CGPM 1901).
pub const G0_MPS2: f64 = 9.806_65;
/// One milli-g in m/s^2.
pub const MILLI_G: f64 = G0_MPS2 * 1e-3;

/// `2 sigma^2 / T` per axis: the PSD of the white noise that drives a Gauss-Markov process of stationary
/// sigma `sigma` and correlation time `T` (the one place this formula is written).
fn gauss_markov_psd(sigma: &Vector3<f64>, corr_time_s: f64) -> Vector3<f64> {
    sigma.map(|s| 2.0 * s * s / corr_time_s)
}

/// Error specification of a gyro triad (1-sigma values).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GyroSpec {
    /// Turn-on bias repeatability (the same on every axis), rad/s.
    pub turn_on_bias_radps: f64,
    /// Bias instability per axis: stationary sigma of the Gauss-Markov bias, rad/s.
    pub bias_instability_radps: Vector3<f64>,
    /// Correlation time of the Gauss-Markov bias, s.
    pub bias_corr_time_s: f64,
    /// Angle random walk per axis, rad/sqrt(s).
    pub arw_rad_per_rts: Vector3<f64>,
    /// Scale-factor error, dimensionless (1e-6 = 1 ppm).
    pub scale_factor: f64,
    /// Axis misalignment / non-orthogonality, rad.
    pub misalignment_rad: f64,
    /// g-sensitivity, (rad/s) per (m/s^2).
    pub g_sensitivity_radps_per_mps2: f64,
    /// Output quantisation (LSB of delta-theta), rad; 0 for none.
    pub quantization_rad: f64,
}

impl GyroSpec {
    /// A triad with the same bias instability and random walk on every axis, and no scale-factor,
    /// misalignment, g-sensitivity or quantisation errors (set those with struct update syntax).
    pub fn isotropic(
        turn_on_bias_radps: f64,
        bias_instability_radps: f64,
        bias_corr_time_s: f64,
        arw_rad_per_rts: f64,
    ) -> Self {
        Self {
            turn_on_bias_radps,
            bias_instability_radps: Vector3::repeat(bias_instability_radps),
            bias_corr_time_s,
            arw_rad_per_rts: Vector3::repeat(arw_rad_per_rts),
            scale_factor: 0.0,
            misalignment_rad: 0.0,
            g_sensitivity_radps_per_mps2: 0.0,
            quantization_rad: 0.0,
        }
    }

    /// PSD of the angle random walk per axis, rad^2/s (`ARW^2`).
    pub fn arw_psd_rad2ps(&self) -> Vector3<f64> {
        self.arw_rad_per_rts.component_mul(&self.arw_rad_per_rts)
    }

    /// PSD of the noise driving the bias instability per axis, rad^2/s^3: `2 sigma^2 / T`.
    pub fn bias_psd_rad2ps3(&self) -> Vector3<f64> {
        gauss_markov_psd(&self.bias_instability_radps, self.bias_corr_time_s)
    }
}

/// Error specification of an accelerometer triad (1-sigma values).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelSpec {
    /// Turn-on bias repeatability (the same on every axis), m/s^2.
    pub turn_on_bias_mps2: f64,
    /// Bias instability per axis: stationary sigma of the Gauss-Markov bias, m/s^2.
    pub bias_instability_mps2: Vector3<f64>,
    /// Correlation time of the Gauss-Markov bias, s.
    pub bias_corr_time_s: f64,
    /// Velocity random walk per axis, m/s/sqrt(s).
    pub vrw_mps_per_rts: Vector3<f64>,
    /// Scale-factor error, dimensionless.
    pub scale_factor: f64,
    /// Axis misalignment / non-orthogonality, rad.
    pub misalignment_rad: f64,
    /// Output quantisation (LSB of delta-v), m/s; 0 for none.
    pub quantization_mps: f64,
}

impl AccelSpec {
    /// A triad with the same bias instability and random walk on every axis, and no scale-factor,
    /// misalignment or quantisation errors (set those with struct update syntax).
    pub fn isotropic(
        turn_on_bias_mps2: f64,
        bias_instability_mps2: f64,
        bias_corr_time_s: f64,
        vrw_mps_per_rts: f64,
    ) -> Self {
        Self {
            turn_on_bias_mps2,
            bias_instability_mps2: Vector3::repeat(bias_instability_mps2),
            bias_corr_time_s,
            vrw_mps_per_rts: Vector3::repeat(vrw_mps_per_rts),
            scale_factor: 0.0,
            misalignment_rad: 0.0,
            quantization_mps: 0.0,
        }
    }

    /// PSD of the velocity random walk per axis, m^2/s^3 (`VRW^2`).
    pub fn vrw_psd_m2ps3(&self) -> Vector3<f64> {
        self.vrw_mps_per_rts.component_mul(&self.vrw_mps_per_rts)
    }

    /// PSD of the noise driving the bias instability per axis, m^2/s^5: `2 sigma^2 / T`.
    pub fn bias_psd_m2ps5(&self) -> Vector3<f64> {
        gauss_markov_psd(&self.bias_instability_mps2, self.bias_corr_time_s)
    }
}

/// A full IMU error specification.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuSpec {
    /// Name for reports.
    pub name: &'static str,
    /// Gyros.
    pub gyro: GyroSpec,
    /// Accelerometers.
    pub accel: AccelSpec,
}

/// Correlation time of the SiIMU01 bias instability, s. The paper gives none; 100 s is a choice. It is
/// the conservative one of the two values the workspace had (100 s in the simulator, 300 s in the
/// navigator): the random walk that models the instability in a filter gets three times the PSD of 300 s,
/// so the filter never trusts its bias estimate more than the sensor deserves. Over the paper's 10 and 30 s
/// outages the bias then wanders by `5 deg/h * sqrt(2 t / T)` = 2.2 and 3.9 deg/h, within the 5 deg/h
/// that its Table 3 budgets as the bias left after estimation. A measured Allan deviation of the unit
/// should replace it (a Gauss-Markov process has its Allan deviation peak, 0.62 sigma, at 1.89 T).
pub const SIIMU01_BIAS_CORR_TIME_S: f64 = 100.0;

impl ImuSpec {
    /// The BAE SiIMU01 as the paper (Ford et al., NovAtel/BAE, "GPS/MEMS Inertial Integration Methodology
    /// and Results") characterises it. Table 2 (the data sheet as printed there): 100 deg/h and 10 mg
    /// turn-on bias, 5 deg/h and 0.5 mg bias instability, 1 m/s/sqrt(h) velocity random walk, 1 deg/h/g.
    /// Tables 5 and 6 (inputs of the error budget): ARW 0.3 deg/sqrt(h) "based on raw data collected"
    /// (used here instead of the data sheet's 1 deg/sqrt(h), see [`ImuSpec::siimu01_datasheet`]),
    /// 1500 ppm gyro and 2000 ppm accelerometer scale factor, 1 mrad misalignment. Correlation time:
    /// [`SIIMU01_BIAS_CORR_TIME_S`] (chosen, not in the paper). Quantisation: the SiIMU01's scaling belongs
    /// to its frame encoder, so none here.
    pub fn siimu01() -> Self {
        Self {
            name: "SiIMU01",
            gyro: GyroSpec {
                scale_factor: 1500e-6,
                misalignment_rad: 1e-3,
                g_sensitivity_radps_per_mps2: 1.0 * DEG_PER_H / G0_MPS2,
                ..GyroSpec::isotropic(100.0 * DEG_PER_H, 5.0 * DEG_PER_H, SIIMU01_BIAS_CORR_TIME_S, 0.3 * DEG_PER_RTH)
            },
            accel: AccelSpec {
                scale_factor: 2000e-6,
                misalignment_rad: 1e-3,
                ..AccelSpec::isotropic(10.0 * MILLI_G, 0.5 * MILLI_G, SIIMU01_BIAS_CORR_TIME_S, 1.0 * MPS_PER_RTH)
            },
        }
    }

    /// The SiIMU01 with the data-sheet angle random walk of the paper's Table 2 (1 deg/sqrt(h)) instead of
    /// the 0.3 deg/sqrt(h) measured for Table 5.
    pub fn siimu01_datasheet() -> Self {
        let mut s = Self::siimu01();
        s.name = "SiIMU01 (data sheet)";
        s.gyro.arw_rad_per_rts = Vector3::repeat(1.0 * DEG_PER_RTH);
        s
    }

    /// A Honeywell HG1700-class tactical IMU (ring-laser gyros; the paper's attitude reference, of which
    /// it states only the 1 deg/h gyro bias): 1 deg/h and 1 mg turn-on bias, 0.35 deg/h and 0.05 mg
    /// instability (300 s), 0.125 deg/sqrt(h), 0.03 m/s/sqrt(h), 150 / 300 ppm, 0.1 mrad. Class values of
    /// the published tactical grade, not a data sheet.
    pub fn hg1700() -> Self {
        Self {
            name: "HG1700-class",
            gyro: GyroSpec {
                scale_factor: 150e-6,
                misalignment_rad: 0.1e-3,
                ..GyroSpec::isotropic(1.0 * DEG_PER_H, 0.35 * DEG_PER_H, 300.0, 0.125 * DEG_PER_RTH)
            },
            accel: AccelSpec {
                scale_factor: 300e-6,
                misalignment_rad: 0.1e-3,
                ..AccelSpec::isotropic(1.0 * MILLI_G, 0.05 * MILLI_G, 300.0, 0.03 * MPS_PER_RTH)
            },
        }
    }

    /// A consumer MEMS IMU (phone / automotive grade): 0.5 deg/s and 30 mg turn-on bias, 20 deg/h and
    /// 0.2 mg instability (60 s), 0.5 deg/sqrt(h), 0.25 m/s/sqrt(h), 0.5 % scale factor, 5 mrad,
    /// 20 deg/h/g. Class values, not a data sheet; one unit can be far off them, and per axis (see the
    /// module doc): measure it.
    pub fn consumer_mems() -> Self {
        Self {
            name: "consumer MEMS",
            gyro: GyroSpec {
                scale_factor: 5000e-6,
                misalignment_rad: 5e-3,
                g_sensitivity_radps_per_mps2: 20.0 * DEG_PER_H / G0_MPS2,
                ..GyroSpec::isotropic(1800.0 * DEG_PER_H, 20.0 * DEG_PER_H, 60.0, 0.5 * DEG_PER_RTH)
            },
            accel: AccelSpec {
                scale_factor: 5000e-6,
                misalignment_rad: 5e-3,
                ..AccelSpec::isotropic(30.0 * MILLI_G, 0.2 * MILLI_G, 60.0, 0.25 * MPS_PER_RTH)
            },
        }
    }

    /// An error-free IMU (correlation times 100 s, unused).
    pub fn perfect() -> Self {
        Self {
            name: "perfect",
            gyro: GyroSpec::isotropic(0.0, 0.0, 100.0, 0.0),
            accel: AccelSpec::isotropic(0.0, 0.0, 100.0, 0.0),
        }
    }

    /// Check every value: finite, not negative, correlation times of 1 ms to 1e9 s, and below physical
    /// bounds no real IMU exceeds (biases under 1 rad/s and 10 m/s^2, scale factors and misalignments under
    /// 10 %). Errors name the field ([`Error::NonFinite`], [`Error::OutOfRange`]).
    pub fn validate(&self) -> Result<(), Error> {
        let g = &self.gyro;
        let a = &self.accel;
        check("gyro turn-on bias [rad/s]", g.turn_on_bias_radps, 0.0, 1.0)?;
        check3("gyro bias instability [rad/s]", &g.bias_instability_radps, 0.0, 1.0)?;
        check("gyro bias correlation time [s]", g.bias_corr_time_s, 1e-3, 1e9)?;
        check3("gyro ARW [rad/sqrt(s)]", &g.arw_rad_per_rts, 0.0, 1.0)?;
        check("gyro scale factor", g.scale_factor, 0.0, 0.1)?;
        check("gyro misalignment [rad]", g.misalignment_rad, 0.0, 0.1)?;
        check("gyro g-sensitivity [(rad/s)/(m/s^2)]", g.g_sensitivity_radps_per_mps2, 0.0, 1e-2)?;
        check("gyro quantisation [rad]", g.quantization_rad, 0.0, 1e-2)?;
        check("accel turn-on bias [m/s^2]", a.turn_on_bias_mps2, 0.0, 10.0)?;
        check3("accel bias instability [m/s^2]", &a.bias_instability_mps2, 0.0, 10.0)?;
        check("accel bias correlation time [s]", a.bias_corr_time_s, 1e-3, 1e9)?;
        check3("accel VRW [m/s/sqrt(s)]", &a.vrw_mps_per_rts, 0.0, 10.0)?;
        check("accel scale factor", a.scale_factor, 0.0, 0.1)?;
        check("accel misalignment [rad]", a.misalignment_rad, 0.0, 0.1)?;
        check("accel quantisation [m/s]", a.quantization_mps, 0.0, 1.0)?;
        Ok(())
    }
}

fn check(quantity: &'static str, value: f64, lo: f64, hi: f64) -> Result<(), Error> {
    if !value.is_finite() {
        return Err(Error::NonFinite { quantity, value });
    }
    if value < lo || value > hi {
        return Err(Error::OutOfRange { quantity, value });
    }
    Ok(())
}

fn check3(quantity: &'static str, v: &Vector3<f64>, lo: f64, hi: f64) -> Result<(), Error> {
    v.iter().try_for_each(|x| check(quantity, *x, lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_the_psd_is_two_sigma_squared_over_tau() {
        for s in [
            ImuSpec::siimu01(),
            ImuSpec::siimu01_datasheet(),
            ImuSpec::hg1700(),
            ImuSpec::consumer_mems(),
            ImuSpec::perfect(),
        ] {
            s.validate().unwrap();
        }
        let s = ImuSpec::siimu01();
        let q = s.gyro.bias_psd_rad2ps3();
        // 5 deg/h = 2.424e-5 rad/s; 2 sigma^2 / 100 s = 1.175e-11 rad^2/s^3
        assert!((q.x - 2.0 * (5.0 * DEG_PER_H).powi(2) / 100.0).abs() < 1e-25);
        assert!((s.accel.vrw_psd_m2ps3().z - (1.0f64 / 60.0).powi(2)).abs() < 1e-18);
        let mut bad = s;
        bad.gyro.arw_rad_per_rts.y = f64::NAN;
        assert!(matches!(bad.validate(), Err(Error::NonFinite { quantity: "gyro ARW [rad/sqrt(s)]", .. })));
        bad.gyro.arw_rad_per_rts.y = -1e-4;
        assert!(matches!(bad.validate(), Err(Error::OutOfRange { .. })));
    }
}
