//! IMU increment samples and their compensation.

use nalgebra::{Matrix3, Vector3};

use crate::{Error, GpsTime};

/// The longest interval a single sample may span, s. Longer spans are gaps in the data: the caller
/// (a reader or the navigator) must report or bridge them explicitly.
pub const MAX_SAMPLE_INTERVAL_S: f64 = 1.0;
/// The shortest interval a sample may span, s: half the 1 ns resolution of [`GpsTime`]. Two distinct
/// times are at least 1 ns apart, so a shorter interval is not one the time tags can hold; it is garbage
/// (a denormal such as 5e-324 s), and the covariance propagation, which divides by the square of the
/// interval, would overflow.
pub const MIN_SAMPLE_INTERVAL_S: f64 = 0.5e-9;
/// The largest angular rate a sample may imply, rad/s (about 11 500 deg/s: no vehicle IMU measures more).
pub const MAX_RATE_RADPS: f64 = 200.0;
/// The largest specific force a sample may imply, m/s^2 (about 200 g).
pub const MAX_SPECIFIC_FORCE_MPS2: f64 = 2000.0;

/// One IMU output: the integrals of angular rate and specific force over an interval, in the body frame
/// (FRD, after any sensor-to-body rotation), with the interval's end time.
///
/// With the `serde` feature the fields are written by name; reading checks the sample as
/// [`ImuSample::new`] does.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "ImuSampleFields"))]
pub struct ImuSample {
    /// End of the interval (GPS time).
    pub t_end: GpsTime,
    /// Length of the interval, s.
    pub dt_s: f64,
    /// Delta-theta: integral of the body angular rate against inertial space, rad.
    pub dtheta_rad: Vector3<f64>,
    /// Delta-v: integral of the specific force, m/s.
    pub dv_mps: Vector3<f64>,
}

/// The fields of an [`ImuSample`] as read, before [`ImuSample::validate`].
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ImuSampleFields {
    t_end: GpsTime,
    dt_s: f64,
    dtheta_rad: Vector3<f64>,
    dv_mps: Vector3<f64>,
}

#[cfg(feature = "serde")]
impl TryFrom<ImuSampleFields> for ImuSample {
    type Error = Error;
    fn try_from(f: ImuSampleFields) -> Result<Self, Error> {
        ImuSample::new(f.t_end, f.dt_s, f.dtheta_rad, f.dv_mps)
    }
}

impl ImuSample {
    /// A checked sample: finite values, [`MIN_SAMPLE_INTERVAL_S`] `<= dt_s <=` [`MAX_SAMPLE_INTERVAL_S`],
    /// rates and specific forces below [`MAX_RATE_RADPS`] and [`MAX_SPECIFIC_FORCE_MPS2`].
    pub fn new(t_end: GpsTime, dt_s: f64, dtheta_rad: Vector3<f64>, dv_mps: Vector3<f64>) -> Result<Self, Error> {
        let s = Self { t_end, dt_s, dtheta_rad, dv_mps };
        s.validate()?;
        Ok(s)
    }

    /// From rate-type data (rad/s and m/s^2) held constant over the interval: `dtheta = w * dt`,
    /// `dv = f * dt`. Rate outputs are usually averages over the interval, for which this is exact.
    pub fn from_rates(
        t_end: GpsTime,
        dt_s: f64,
        omega_radps: Vector3<f64>,
        f_mps2: Vector3<f64>,
    ) -> Result<Self, Error> {
        Self::new(t_end, dt_s, omega_radps * dt_s, f_mps2 * dt_s)
    }

    /// Check a sample built by hand (see [`ImuSample::new`]). The one check of a sample in the workspace:
    /// the mechanizer ([`crate::Mechanizer::step`]) and the filter's propagation both use it, so they accept
    /// and refuse the same samples.
    pub fn validate(&self) -> Result<(), Error> {
        if !self.dt_s.is_finite() {
            return Err(Error::NonFinite { quantity: "sample interval", value: self.dt_s });
        }
        if !(MIN_SAMPLE_INTERVAL_S..=MAX_SAMPLE_INTERVAL_S).contains(&self.dt_s) {
            return Err(Error::BadInterval { dt_s: self.dt_s });
        }
        for (q, v) in [("delta-theta", &self.dtheta_rad), ("delta-v", &self.dv_mps)] {
            for x in v.iter() {
                if !x.is_finite() {
                    return Err(Error::NonFinite { quantity: q, value: *x });
                }
            }
        }
        let w = self.dtheta_rad.norm() / self.dt_s;
        if w > MAX_RATE_RADPS {
            return Err(Error::OutOfRange { quantity: "angular rate [rad/s]", value: w });
        }
        let f = self.dv_mps.norm() / self.dt_s;
        if f > MAX_SPECIFIC_FORCE_MPS2 {
            return Err(Error::OutOfRange { quantity: "specific force [m/s^2]", value: f });
        }
        Ok(())
    }

    /// Start of the interval.
    pub fn t_start(&self) -> GpsTime {
        self.t_end.add_seconds(-self.dt_s)
    }

    /// Split at an epoch strictly inside the interval, assuming constant rates over it (the paper's
    /// "propagated to the even second mark with a fractional portion of the raw data").
    ///
    /// The first part ends at `epoch`; the second starts there and ends at `t_end`. The two parts' increments
    /// add up to the whole exactly.
    pub fn split_at(&self, epoch: GpsTime) -> Result<(ImuSample, ImuSample), Error> {
        let start = self.t_start();
        if epoch <= start || epoch >= self.t_end {
            return Err(Error::EpochOutsideSample { epoch, start, end: self.t_end });
        }
        let dt1 = epoch.seconds_since(start);
        let dt2 = self.t_end.seconds_since(epoch);
        let u = dt1 / (dt1 + dt2);
        let a = ImuSample { t_end: epoch, dt_s: dt1, dtheta_rad: self.dtheta_rad * u, dv_mps: self.dv_mps * u };
        let b = ImuSample {
            t_end: self.t_end,
            dt_s: dt2,
            dtheta_rad: self.dtheta_rad - a.dtheta_rad,
            dv_mps: self.dv_mps - a.dv_mps,
        };
        Ok((a, b))
    }

    /// The two samples as one: `next` must start where this one ends (to 1 us: time tags are integer
    /// nanoseconds, and a start is derived as end minus interval), and the result covers both intervals
    /// with the sum of their increments (the inverse of [`ImuSample::split_at`]; an IMU's rate halved
    /// exactly). A gap or an overlap is [`Error::Discontinuity`]; the joined sample is checked as
    /// [`ImuSample::new`] checks.
    pub fn join(&self, next: &ImuSample) -> Result<ImuSample, Error> {
        let gap_s = next.t_start().seconds_since(self.t_end);
        if !gap_s.is_finite() || gap_s.abs() >= 1e-6 {
            return Err(Error::Discontinuity { state: self.t_end, sample_start: next.t_start(), gap_s });
        }
        ImuSample::new(next.t_end, self.dt_s + next.dt_s, self.dtheta_rad + next.dtheta_rad, self.dv_mps + next.dv_mps)
    }
}

/// The IMU error compensation the navigator applies before mechanization, and that the filter's closed loop
/// refines.
///
/// Sensor model: `measured = (I + M) * true + bias * dt (+ noise)`, so the compensated increment is
/// `(I + M)^-1 * (measured - bias * dt)`. `M` holds scale factors on its diagonal and misalignments /
/// non-orthogonalities off it: `M[(i, j)]` is the sensitivity of axis `i` to motion about (along) axis `j`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuCompensation {
    /// Gyro bias, rad/s.
    pub gyro_bias_radps: Vector3<f64>,
    /// Accelerometer bias, m/s^2.
    pub accel_bias_mps2: Vector3<f64>,
    /// Gyro scale/misalignment matrix `M_g` (dimensionless).
    pub gyro_matrix: Matrix3<f64>,
    /// Accelerometer scale/misalignment matrix `M_a` (dimensionless).
    pub accel_matrix: Matrix3<f64>,
    gyro_inv: Matrix3<f64>,
    accel_inv: Matrix3<f64>,
}

impl Default for ImuCompensation {
    fn default() -> Self {
        Self {
            gyro_bias_radps: Vector3::zeros(),
            accel_bias_mps2: Vector3::zeros(),
            gyro_matrix: Matrix3::zeros(),
            accel_matrix: Matrix3::zeros(),
            gyro_inv: Matrix3::identity(),
            accel_inv: Matrix3::identity(),
        }
    }
}

impl ImuCompensation {
    /// A compensation with the given biases and error matrices. Fails if `I + M` is singular or not finite.
    pub fn new(
        gyro_bias_radps: Vector3<f64>,
        accel_bias_mps2: Vector3<f64>,
        gyro_matrix: Matrix3<f64>,
        accel_matrix: Matrix3<f64>,
    ) -> Result<Self, Error> {
        let mut c = Self { gyro_bias_radps, accel_bias_mps2, gyro_matrix, accel_matrix, ..Self::default() };
        c.refresh()?;
        Ok(c)
    }

    /// Recompute the cached inverses after the public fields were changed. Fails (leaving the cached
    /// inverses as they were) if a value is not finite or `I + M` is singular.
    pub fn refresh(&mut self) -> Result<(), Error> {
        for x in self.gyro_bias_radps.iter().chain(self.accel_bias_mps2.iter()) {
            if !x.is_finite() {
                return Err(Error::NonFinite { quantity: "IMU bias", value: *x });
            }
        }
        let gi = (Matrix3::identity() + self.gyro_matrix)
            .try_inverse()
            .ok_or(Error::OutOfRange { quantity: "gyro scale/misalignment matrix", value: f64::NAN })?;
        let ai = (Matrix3::identity() + self.accel_matrix)
            .try_inverse()
            .ok_or(Error::OutOfRange { quantity: "accelerometer scale/misalignment matrix", value: f64::NAN })?;
        for x in gi.iter().chain(ai.iter()) {
            if !x.is_finite() {
                return Err(Error::NonFinite { quantity: "IMU error matrix", value: *x });
            }
        }
        self.gyro_inv = gi;
        self.accel_inv = ai;
        Ok(())
    }

    /// The compensated angular rate `(I + M_g)^-1 (w_raw - b_g)`, rad/s, body.
    #[inline]
    pub fn rate_radps(&self, raw_omega_ib_b_radps: &Vector3<f64>) -> Vector3<f64> {
        self.gyro_inv * (raw_omega_ib_b_radps - self.gyro_bias_radps)
    }

    /// The compensated specific force `(I + M_a)^-1 (f_raw - b_a)`, m/s^2, body.
    #[inline]
    pub fn specific_force_mps2(&self, raw_f_ib_b_mps2: &Vector3<f64>) -> Vector3<f64> {
        self.accel_inv * (raw_f_ib_b_mps2 - self.accel_bias_mps2)
    }

    /// The compensated sample.
    #[inline]
    pub fn apply(&self, s: &ImuSample) -> ImuSample {
        ImuSample {
            t_end: s.t_end,
            dt_s: s.dt_s,
            dtheta_rad: self.gyro_inv * (s.dtheta_rad - self.gyro_bias_radps * s.dt_s),
            dv_mps: self.accel_inv * (s.dv_mps - self.accel_bias_mps2 * s.dt_s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(s: f64) -> GpsTime {
        GpsTime::from_week_sow(2000, s).unwrap()
    }

    #[test]
    fn join_undoes_split_and_refuses_a_gap_or_an_overlap() {
        let s =
            ImuSample::new(t(10.0), 0.01, Vector3::new(1e-4, -2e-4, 3e-5), Vector3::new(0.02, 0.0, -0.098)).unwrap();
        let (a, b) = s.split_at(t(9.997)).unwrap();
        let j = a.join(&b).unwrap();
        assert_eq!(j.t_end, s.t_end);
        // The parts add up to the whole to rounding: 1e-15 of the increments.
        assert!((j.dt_s - s.dt_s).abs() < 1e-15);
        assert!((j.dtheta_rad - s.dtheta_rad).norm() < 1e-18 && (j.dv_mps - s.dv_mps).norm() < 1e-16);
        // b then a overlaps (a ends before b starts going backwards); a sample 1 ms later leaves a gap.
        assert!(matches!(b.join(&a), Err(Error::Discontinuity { .. })));
        let later = ImuSample::new(t(10.011), 0.01, s.dtheta_rad, s.dv_mps).unwrap();
        match s.join(&later) {
            Err(Error::Discontinuity { gap_s, .. }) => assert!((gap_s - 1e-3).abs() < 1e-9, "{gap_s}"),
            other => panic!("{other:?}"),
        }
        // Two long samples joined past the longest interval a sample may have: refused as `new` refuses.
        let long = ImuSample::new(t(11.0), 1.0, Vector3::zeros(), Vector3::zeros()).unwrap();
        let next = ImuSample::new(t(12.0), 1.0, Vector3::zeros(), Vector3::zeros()).unwrap();
        assert!(matches!(long.join(&next), Err(Error::BadInterval { .. })));
    }

    #[test]
    fn bad_samples_are_rejected() {
        let z = Vector3::zeros();
        assert!(matches!(ImuSample::new(t(1.0), 0.0, z, z), Err(Error::BadInterval { .. })));
        assert!(matches!(ImuSample::new(t(1.0), -0.01, z, z), Err(Error::BadInterval { .. })));
        assert!(matches!(ImuSample::new(t(1.0), 2.0, z, z), Err(Error::BadInterval { .. })));
        assert!(matches!(ImuSample::new(t(1.0), f64::NAN, z, z), Err(Error::NonFinite { .. })));
        let nan = Vector3::new(0.0, f64::INFINITY, 0.0);
        assert!(matches!(ImuSample::new(t(1.0), 0.01, nan, z), Err(Error::NonFinite { .. })));
        assert!(matches!(ImuSample::new(t(1.0), 0.01, Vector3::new(5.0, 0.0, 0.0), z), Err(Error::OutOfRange { .. })));
    }

    #[test]
    fn split_adds_up_and_checks_the_epoch() {
        let s = ImuSample::new(t(10.0), 0.01, Vector3::new(1e-3, 2e-3, 3e-3), Vector3::new(0.1, 0.0, -0.098)).unwrap();
        let (a, b) = s.split_at(t(9.997)).unwrap();
        assert_eq!(a.t_end, t(9.997));
        assert!((a.dt_s - 0.007).abs() < 1e-12 && (b.dt_s - 0.003).abs() < 1e-12);
        assert!((a.dtheta_rad + b.dtheta_rad - s.dtheta_rad).norm() < 1e-18);
        assert!(s.split_at(t(10.0)).is_err());
        assert!(s.split_at(t(9.99)).is_err());
    }

    #[test]
    fn compensation_inverts_the_sensor_model() {
        let mg = Matrix3::new(1e-3, 2e-4, -3e-4, 0.0, -5e-4, 1e-4, 7e-4, 2e-4, 1.5e-3);
        let c = ImuCompensation::new(Vector3::new(1e-4, -2e-4, 3e-4), Vector3::new(0.01, 0.02, -0.03), mg, mg * 0.5)
            .unwrap();
        let w = Vector3::new(0.1, -0.2, 0.5);
        let f = Vector3::new(1.0, 0.3, -9.8);
        let dt = 0.01;
        let meas = ImuSample {
            t_end: t(1.0),
            dt_s: dt,
            dtheta_rad: (Matrix3::identity() + mg) * w * dt + c.gyro_bias_radps * dt,
            dv_mps: (Matrix3::identity() + mg * 0.5) * f * dt + c.accel_bias_mps2 * dt,
        };
        let out = c.apply(&meas);
        assert!((out.dtheta_rad - w * dt).norm() < 1e-16);
        assert!((out.dv_mps - f * dt).norm() < 1e-15);
    }
}
