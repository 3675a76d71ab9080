//! Attitude: Euler angles (roll, pitch, heading; ZYX), DCMs and quaternions, rotation vectors.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// Roll, pitch and heading (yaw) of the body frame against the local NED frame, radians.
///
/// The ZYX convention: `C_b^n = Rz(heading) * Ry(pitch) * Rx(roll)`; heading is clockwise from north seen
/// from above, pitch is nose up, roll is right wing down.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Euler {
    /// Roll, rad.
    pub roll_rad: f64,
    /// Pitch, rad, in [-pi/2, pi/2].
    pub pitch_rad: f64,
    /// Heading, rad, in (-pi, pi].
    pub heading_rad: f64,
}

impl Euler {
    /// From angles in radians.
    pub const fn new(roll_rad: f64, pitch_rad: f64, heading_rad: f64) -> Self {
        Self { roll_rad, pitch_rad, heading_rad }
    }

    /// From angles in degrees (an edge convenience).
    pub fn from_degrees(roll_deg: f64, pitch_deg: f64, heading_deg: f64) -> Self {
        Self::new(roll_deg.to_radians(), pitch_deg.to_radians(), heading_deg.to_radians())
    }

    /// The DCM `C_b^n`.
    pub fn to_dcm(&self) -> Matrix3<f64> {
        Rotation3::from_euler_angles(self.roll_rad, self.pitch_rad, self.heading_rad).into_inner()
    }

    /// The quaternion `q_b^n` (rotates body components into NED components).
    pub fn to_quaternion(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_euler_angles(self.roll_rad, self.pitch_rad, self.heading_rad)
    }

    /// From a body-to-NED quaternion.
    pub fn from_quaternion(q_bn: &UnitQuaternion<f64>) -> Self {
        let (r, p, y) = q_bn.euler_angles();
        Self::new(r, p, y)
    }

    /// From a body-to-NED DCM (must be orthonormal).
    pub fn from_dcm(c_bn: &Matrix3<f64>) -> Self {
        let (r, p, y) = Rotation3::from_matrix_unchecked(*c_bn).euler_angles();
        Self::new(r, p, y)
    }
}

/// The skew-symmetric (cross-product) matrix `[v x]`, so that `skew(a) * b == a.cross(&b)`.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The rotation of a rotation vector (axis times angle, rad): `exp([phi x])`.
#[inline]
pub fn rotation_from_vector(phi_rad: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(*phi_rad)
}

/// Wrap an angle to (-pi, pi].
pub fn wrap_pi(a_rad: f64) -> f64 {
    let two_pi = core::f64::consts::TAU;
    let mut x = a_rad % two_pi;
    if x <= -core::f64::consts::PI {
        x += two_pi;
    } else if x > core::f64::consts::PI {
        x -= two_pi;
    }
    x
}
