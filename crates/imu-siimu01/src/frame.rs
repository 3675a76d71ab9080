//! One frame: its fields as raw integers, their SI values, and the bytes on the wire.

use nalgebra::Vector3;

use crate::Error;
use crate::crc::crc32;
use crate::layout::{self, FRAME_LEN, FrameBytes, HEADER_LEN, LAYOUT, SYNC_BYTES, VERSION, idx};

/// The status / built-in-test word (this project's bit assignment). Bits not named here are passed through.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Status(pub u16);

impl Status {
    /// Gyro x, y, z over range at some time in the interval (bits 0-2): the increment is clipped.
    pub const GYRO_SATURATED: [u16; 3] = [1 << 0, 1 << 1, 1 << 2];
    /// Accelerometer x, y, z over range in the interval (bits 3-5).
    pub const ACCEL_SATURATED: [u16; 3] = [1 << 3, 1 << 4, 1 << 5];
    /// Gyro built-in test failed (bit 6).
    pub const GYRO_BIT_FAIL: u16 = 1 << 6;
    /// Accelerometer built-in test failed (bit 7).
    pub const ACCEL_BIT_FAIL: u16 = 1 << 7;
    /// Temperature outside the operating range, -40 to +75 degC (bit 8).
    pub const TEMPERATURE_WARNING: u16 = 1 << 8;
    /// Supply voltage out of tolerance (bit 9).
    pub const POWER_FAULT: u16 = 1 << 9;
    /// Start-up: data not yet valid, e.g. while the gyros spin up (bit 10).
    pub const INITIALISING: u16 = 1 << 10;
    /// The bits that say the data must not be trusted.
    pub const INVALID_MASK: u16 = Self::GYRO_BIT_FAIL | Self::ACCEL_BIT_FAIL | Self::POWER_FAULT | Self::INITIALISING;

    /// True if every bit of `mask` is set.
    pub const fn contains(self, mask: u16) -> bool {
        self.0 & mask == mask
    }

    /// True if the device says this frame's data is not valid (BIT failure, power fault, initialising).
    pub const fn is_invalid(self) -> bool {
        self.0 & Self::INVALID_MASK != 0
    }

    /// Gyro over-range flags, x, y, z.
    pub const fn gyro_saturated(self) -> [bool; 3] {
        let m = Self::GYRO_SATURATED;
        [self.0 & m[0] != 0, self.0 & m[1] != 0, self.0 & m[2] != 0]
    }

    /// Accelerometer over-range flags, x, y, z.
    pub const fn accel_saturated(self) -> [bool; 3] {
        let m = Self::ACCEL_SATURATED;
        [self.0 & m[0] != 0, self.0 & m[1] != 0, self.0 & m[2] != 0]
    }
}

/// One decoded (or to-be-encoded) frame, fields as raw integers exactly as on the wire. The increments are
/// in the **sensor** axes; [`crate::Converter`] applies the sensor-to-body rotation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Frame {
    /// Frame counter, +1 per frame, wrapping at 65536.
    pub counter: u16,
    /// Status / BIT word.
    pub status: Status,
    /// Delta-theta, x, y, z, in units of [`layout::DTHETA_LSB_RAD`].
    pub dtheta_raw: [i32; 3],
    /// Delta-v, x, y, z, in units of [`layout::DV_LSB_MPS`].
    pub dv_raw: [i32; 3],
    /// Temperature in units of [`layout::TEMPERATURE_LSB_C`].
    pub temperature_raw: i16,
    /// The reserved word (zero in version 1; passed through).
    pub reserved: u16,
}

/// The header checks (sync, version, length) on the first [`HEADER_LEN`] bytes, shared by the stream decoder
/// and [`Frame::from_bytes`].
#[inline(always)]
pub(crate) fn check_header(h: &[u8], offset: u64) -> Result<(), Error> {
    debug_assert!(h.len() >= HEADER_LEN);
    let s = LAYOUT[idx::SYNC].offset;
    if h[s] != SYNC_BYTES[0] || h[s + 1] != SYNC_BYTES[1] {
        return Err(Error::NoSync { offset, found: [h[s], h[s + 1]] });
    }
    let version = h[LAYOUT[idx::VERSION].offset];
    if version != VERSION {
        return Err(Error::UnknownVersion { offset, version, supported: VERSION });
    }
    let length = h[LAYOUT[idx::LENGTH].offset];
    if length as usize != FRAME_LEN {
        return Err(Error::BadLength { offset, length, expected: FRAME_LEN as u8 });
    }
    Ok(())
}

/// CRC check and field extraction of a complete frame whose header is known to be good.
#[inline(always)]
pub(crate) fn check_body(b: &FrameBytes, offset: u64) -> Result<Frame, Error> {
    let computed = crc32(&b[..layout::CRC_OFFSET]);
    let expected = layout::read(b, &LAYOUT[idx::CRC]) as u32;
    if computed != expected {
        return Err(Error::BadChecksum { offset, expected, computed });
    }
    let r = |i: usize| layout::read(b, &LAYOUT[i]);
    Ok(Frame {
        counter: r(idx::COUNTER) as u16,
        status: Status(r(idx::STATUS) as u16),
        dtheta_raw: idx::DTHETA.map(|i| r(i) as i32),
        dv_raw: idx::DV.map(|i| r(i) as i32),
        temperature_raw: r(idx::TEMPERATURE) as i16,
        reserved: r(idx::RESERVED) as u16,
    })
}

/// Round `x / lsb` to the nearest raw value of the field, clipping to its range. Returns the raw value and
/// whether it was clipped.
fn quantise(x: f64, field: &layout::Field) -> (i64, bool) {
    let q = math::round(x / field.scale);
    let (lo, hi) = (field.ty.min() as f64, field.ty.max() as f64);
    if q < lo {
        (lo as i64, true)
    } else if q > hi {
        (hi as i64, true)
    } else {
        (q as i64, false)
    }
}

pub(crate) mod math {
    /// Round half away from zero, in std and no_std alike.
    #[inline]
    pub fn round(x: f64) -> f64 {
        #[cfg(feature = "std")]
        {
            x.round()
        }
        #[cfg(not(feature = "std"))]
        {
            let t = x as i64 as f64; // truncation toward zero; |x| here is below 2^63 after the range checks
            let d = x - t;
            if d >= 0.5 {
                t + 1.0
            } else if d <= -0.5 {
                t - 1.0
            } else {
                t
            }
        }
    }
}

impl Frame {
    /// Check and decode one complete frame (exactly [`FRAME_LEN`] bytes or more; extra bytes are ignored).
    pub fn from_bytes(bytes: &[u8]) -> Result<Frame, Error> {
        if bytes.len() < FRAME_LEN {
            return Err(Error::Truncated { offset: 0, have: bytes.len(), need: FRAME_LEN });
        }
        let mut b = [0u8; FRAME_LEN];
        b.copy_from_slice(&bytes[..FRAME_LEN]);
        check_header(&b, 0)?;
        check_body(&b, 0)
    }

    /// The frame on the wire: fields at their [`LAYOUT`] offsets, the CRC last.
    pub fn to_bytes(&self) -> FrameBytes {
        let mut b = [0u8; FRAME_LEN];
        let w = |b: &mut FrameBytes, i: usize, v: i64| layout::write(b, &LAYOUT[i], v);
        w(&mut b, idx::SYNC, u16::from_le_bytes(SYNC_BYTES) as i64);
        w(&mut b, idx::VERSION, VERSION as i64);
        w(&mut b, idx::LENGTH, FRAME_LEN as i64);
        w(&mut b, idx::COUNTER, self.counter as i64);
        w(&mut b, idx::STATUS, self.status.0 as i64);
        for k in 0..3 {
            w(&mut b, idx::DTHETA[k], self.dtheta_raw[k] as i64);
            w(&mut b, idx::DV[k], self.dv_raw[k] as i64);
        }
        w(&mut b, idx::TEMPERATURE, self.temperature_raw as i64);
        w(&mut b, idx::RESERVED, self.reserved as i64);
        let crc = crc32(&b[..layout::CRC_OFFSET]);
        w(&mut b, idx::CRC, crc as i64);
        b
    }

    /// A frame from SI values in the sensor axes, each rounded to the nearest LSB. An increment beyond the
    /// field's range is clipped and its over-range bit is set in the status (as the sensor would do).
    pub fn from_si(
        counter: u16,
        status: Status,
        dtheta_rad: &Vector3<f64>,
        dv_mps: &Vector3<f64>,
        temperature_c: f64,
    ) -> Result<Frame, Error> {
        let mut st = status.0;
        let mut frame = Frame { counter, ..Frame::default() };
        for k in 0..3 {
            finite("delta-theta", dtheta_rad[k])?;
            finite("delta-v", dv_mps[k])?;
            let (g, gs) = quantise(dtheta_rad[k], &LAYOUT[idx::DTHETA[k]]);
            let (a, as_) = quantise(dv_mps[k], &LAYOUT[idx::DV[k]]);
            frame.dtheta_raw[k] = g as i32;
            frame.dv_raw[k] = a as i32;
            if gs {
                st |= Status::GYRO_SATURATED[k];
            }
            if as_ {
                st |= Status::ACCEL_SATURATED[k];
            }
        }
        finite("temperature", temperature_c)?;
        frame.temperature_raw = quantise(temperature_c, &LAYOUT[idx::TEMPERATURE]).0 as i16;
        frame.status = Status(st);
        Ok(frame)
    }

    /// Delta-theta in the sensor axes, rad.
    pub fn dtheta_rad(&self) -> Vector3<f64> {
        Vector3::from_fn(|k, _| self.dtheta_raw[k] as f64 * LAYOUT[idx::DTHETA[k]].scale)
    }

    /// Delta-v in the sensor axes, m/s.
    pub fn dv_mps(&self) -> Vector3<f64> {
        Vector3::from_fn(|k, _| self.dv_raw[k] as f64 * LAYOUT[idx::DV[k]].scale)
    }

    /// Temperature, degC.
    pub fn temperature_c(&self) -> f64 {
        self.temperature_raw as f64 * LAYOUT[idx::TEMPERATURE].scale
    }
}

/// One frame's bytes from SI increments in the sensor axes (rad, m/s), with an explicit counter: shorthand for
/// [`Frame::from_si`] then [`Frame::to_bytes`]. Each value is rounded on its own; for long simulated streams
/// prefer [`Encoder`], which carries the rounding error from frame to frame.
pub fn encode(
    counter: u16,
    dtheta_rad: &Vector3<f64>,
    dv_mps: &Vector3<f64>,
    status: Status,
    temperature_c: f64,
) -> Result<FrameBytes, Error> {
    Ok(Frame::from_si(counter, status, dtheta_rad, dv_mps, temperature_c)?.to_bytes())
}

pub(crate) fn finite(quantity: &'static str, value: f64) -> Result<(), Error> {
    if value.is_finite() { Ok(()) } else { Err(Error::NonFinite { quantity, value }) }
}

/// The frame's increments with the quantisation error carried from frame to frame, so that the *sum* of
/// the encoded increments stays within one LSB of the sum of the true ones (what an IMU's integrating
/// output does), and a counter that advances by one per frame. For simulators: `ins-sim` makes byte
/// streams with it. Increments are in the sensor axes: from body-frame increments use
/// [`crate::Mounting::to_sensor`] first.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Encoder {
    counter: u16,
    residual_dtheta_rad: [f64; 3],
    residual_dv_mps: [f64; 3],
}

impl Encoder {
    /// An encoder whose first frame carries `first_counter`.
    pub fn new(first_counter: u16) -> Self {
        Self { counter: first_counter, ..Self::default() }
    }

    /// The counter the next frame will carry.
    pub fn counter(&self) -> u16 {
        self.counter
    }

    /// The next frame's bytes from increments in the sensor axes (rad, m/s), status and temperature.
    /// Clipped axes set their over-range bits and drop their carried residual.
    pub fn encode(
        &mut self,
        dtheta_rad: &Vector3<f64>,
        dv_mps: &Vector3<f64>,
        status: Status,
        temperature_c: f64,
    ) -> Result<FrameBytes, Error> {
        Ok(self.next_frame(dtheta_rad, dv_mps, status, temperature_c)?.to_bytes())
    }

    /// Like [`Encoder::encode`], taking the increments of an [`ins_core::ImuSample`] (its time is not on the
    /// wire: the receiver tags the first byte).
    pub fn encode_sample(
        &mut self,
        sample: &ins_core::ImuSample,
        status: Status,
        temperature_c: f64,
    ) -> Result<FrameBytes, Error> {
        self.encode(&sample.dtheta_rad, &sample.dv_mps, status, temperature_c)
    }

    /// Like [`Encoder::encode`], returning the [`Frame`] instead of its bytes.
    pub fn next_frame(
        &mut self,
        dtheta_rad: &Vector3<f64>,
        dv_mps: &Vector3<f64>,
        status: Status,
        temperature_c: f64,
    ) -> Result<Frame, Error> {
        let g = Vector3::from_fn(|k, _| dtheta_rad[k] + self.residual_dtheta_rad[k]);
        let a = Vector3::from_fn(|k, _| dv_mps[k] + self.residual_dv_mps[k]);
        let frame = Frame::from_si(self.counter, status, &g, &a, temperature_c)?;
        let q_g = frame.dtheta_rad();
        let q_a = frame.dv_mps();
        let (gs, as_) = (frame.status.gyro_saturated(), frame.status.accel_saturated());
        for k in 0..3 {
            self.residual_dtheta_rad[k] = if gs[k] { 0.0 } else { g[k] - q_g[k] };
            self.residual_dv_mps[k] = if as_[k] { 0.0 } else { a[k] - q_a[k] };
        }
        self.counter = self.counter.wrapping_add(1);
        Ok(frame)
    }
}
