//! From frames to [`ins_core::ImuSample`]: SI units, the sensor-to-body rotation, saturation and status.

use ins_core::{GpsTime, ImuSample};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::Error;
use crate::decoder::Decoded;
use crate::frame::{Frame, Status};
use crate::layout::{self, idx};

/// Rated gyro range, x, y, z, rad/s (+-600, +-600, +-1000 deg/s).
pub const GYRO_RANGE_RADPS: [f64; 3] = [
    600.0 * core::f64::consts::PI / 180.0,
    600.0 * core::f64::consts::PI / 180.0,
    1000.0 * core::f64::consts::PI / 180.0,
];
/// Rated accelerometer range, m/s^2 (+-50 g, g = 9.80665 m/s^2).
pub const ACCEL_RANGE_MPS2: f64 = 50.0 * 9.806_65;

/// The rotation from the sensor axes to the body frame (FRD), `C_s^b`: `v_b = C_s^b v_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mounting {
    c_bs: Matrix3<f64>,
    identity: bool,
}

impl Default for Mounting {
    fn default() -> Self {
        Self::identity()
    }
}

impl Mounting {
    /// Sensor axes are the body axes.
    pub fn identity() -> Self {
        Self { c_bs: Matrix3::identity(), identity: true }
    }

    /// From the unit quaternion `C_s^b`.
    pub fn from_rotation(sensor_to_body: &UnitQuaternion<f64>) -> Self {
        Self { c_bs: sensor_to_body.to_rotation_matrix().into_inner(), identity: false }
    }

    /// From the direction cosine matrix `C_s^b`. Fails unless it is a proper rotation to 1e-9
    /// (`|C^T C - I|` elementwise and `det C = +1`), so a transposed or mirrored matrix is caught.
    pub fn from_matrix(sensor_to_body: &Matrix3<f64>) -> Result<Self, Error> {
        for x in sensor_to_body.iter() {
            crate::frame::finite("sensor-to-body matrix", *x)?;
        }
        let dev = (sensor_to_body.transpose() * sensor_to_body - Matrix3::identity()).amax();
        let det = sensor_to_body.determinant();
        if dev > 1e-9 || (det - 1.0).abs() > 1e-9 {
            return Err(Error::OutOfRange {
                quantity: "sensor-to-body matrix (not a rotation)",
                value: dev.max((det - 1.0).abs()),
            });
        }
        Ok(Self { c_bs: *sensor_to_body, identity: false })
    }

    /// The matrix `C_s^b`.
    pub fn matrix(&self) -> &Matrix3<f64> {
        &self.c_bs
    }

    /// A sensor-axes vector in body axes.
    #[inline]
    pub fn to_body(&self, v_s: &Vector3<f64>) -> Vector3<f64> {
        if self.identity { *v_s } else { self.c_bs * v_s }
    }

    /// A body-axes vector in sensor axes (for encoders: body increments to what the sensor measures).
    #[inline]
    pub fn to_sensor(&self, v_b: &Vector3<f64>) -> Vector3<f64> {
        if self.identity { *v_b } else { self.c_bs.transpose() * v_b }
    }
}

/// Per-axis saturation, in the **sensor** axes: the device's over-range bit, a raw value at the end of its
/// field's range, or an increment beyond the rated range over the nominal interval.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Saturation {
    /// Gyro x, y, z.
    pub gyro: [bool; 3],
    /// Accelerometer x, y, z.
    pub accel: [bool; 3],
}

impl Saturation {
    /// True if any axis saturated.
    pub fn any(&self) -> bool {
        self.gyro.iter().chain(self.accel.iter()).any(|&s| s)
    }
}

/// A converted frame: the sample for ins-core plus everything the frame said about itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuMeasurement {
    /// Increments in the body frame, SI, ending at the frame's interval end time.
    pub sample: ImuSample,
    /// The frame counter.
    pub counter: u16,
    /// The status / BIT word as sent.
    pub status: Status,
    /// Saturated axes (sensor axes).
    pub saturation: Saturation,
    /// Sensor temperature, degC.
    pub temperature_c: f64,
}

impl ImuMeasurement {
    /// True if the sample may be used as it is: no BIT failure, no power fault, not initialising, no
    /// saturated axis.
    pub fn is_clean(&self) -> bool {
        !self.status.is_invalid() && !self.saturation.any()
    }
}

/// Turns frames into [`ImuMeasurement`]s: scale, mounting rotation and the nominal interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Converter {
    mounting: Mounting,
    interval_s: f64,
}

impl Converter {
    /// A converter for frames covering `interval_s` each (0.01 s for the SiIMU01), with the given mounting.
    pub fn new(mounting: Mounting, interval_s: f64) -> Result<Self, Error> {
        crate::frame::finite("sample interval", interval_s)?;
        if interval_s <= 0.0 || interval_s > ins_core::MAX_SAMPLE_INTERVAL_S {
            return Err(Error::OutOfRange { quantity: "sample interval [s]", value: interval_s });
        }
        Ok(Self { mounting, interval_s })
    }

    /// The mounting rotation.
    pub fn mounting(&self) -> &Mounting {
        &self.mounting
    }

    /// The nominal interval, s.
    pub fn interval_s(&self) -> f64 {
        self.interval_s
    }

    /// Convert a decoded frame, timed by its tag's interval end. Fails without a time tag.
    pub fn convert(&self, d: &Decoded) -> Result<ImuMeasurement, Error> {
        let tag = d.time.ok_or(Error::NoTimeTag { offset: d.offset })?;
        self.convert_frame(&d.frame, tag.interval_end)
    }

    /// Convert a frame whose interval ends at `t_end`.
    pub fn convert_frame(&self, frame: &Frame, t_end: GpsTime) -> Result<ImuMeasurement, Error> {
        let dth_s = frame.dtheta_rad();
        let dv_s = frame.dv_mps();
        let flags_g = frame.status.gyro_saturated();
        let flags_a = frame.status.accel_saturated();
        let mut saturation = Saturation::default();
        let at_end = |raw: i32, field: usize| {
            let ty = layout::LAYOUT[field].ty;
            raw as i64 == ty.min() || raw as i64 == ty.max()
        };
        for k in 0..3 {
            saturation.gyro[k] = flags_g[k]
                || at_end(frame.dtheta_raw[k], idx::DTHETA[k])
                || dth_s[k].abs() > GYRO_RANGE_RADPS[k] * self.interval_s;
            saturation.accel[k] =
                flags_a[k] || at_end(frame.dv_raw[k], idx::DV[k]) || dv_s[k].abs() > ACCEL_RANGE_MPS2 * self.interval_s;
        }
        let sample =
            ImuSample::new(t_end, self.interval_s, self.mounting.to_body(&dth_s), self.mounting.to_body(&dv_s))?;
        Ok(ImuMeasurement {
            sample,
            counter: frame.counter,
            status: frame.status,
            saturation,
            temperature_c: frame.temperature_c(),
        })
    }
}
