//! The navigator's input types: what readers produce and the navigator consumes, in the workspace
//! conventions (GPS time, geodetic positions with ellipsoidal heights, NED velocities in m/s).

use ins_core::{Euler, Geodetic, GpsTime};
use nalgebra::Vector3;

/// A GNSS position fix (with its velocity where the format has one).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GnssFix {
    /// Time of the fix.
    pub time: GpsTime,
    /// Antenna position, ellipsoidal height.
    pub position: Geodetic,
    /// 1-sigma of the position north, east, down, m.
    pub sigma_ned_m: Vector3<f64>,
    /// Antenna velocity NED, m/s, where the format has it.
    pub vel_ned_mps: Option<Vector3<f64>>,
    /// 1-sigma of the velocity north, east, down, m/s, where the format has it.
    pub sigma_vel_ned_mps: Option<Vector3<f64>>,
    /// Solution quality where the format has it (RTKLIB `Q`: 1 fixed, 2 float, 4 DGPS, 5 single, ...).
    pub quality: Option<u8>,
    /// Number of satellites where the format has it.
    pub num_sats: Option<u8>,
}

/// A GNSS antenna velocity from a source separate from the position fixes (Kingston BESTGPSVEL).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct VelocityFix {
    /// Time of the velocity.
    pub time: GpsTime,
    /// Antenna velocity NED, m/s.
    pub vel_ned_mps: Vector3<f64>,
}

/// A reference (truth) epoch: position, velocity and attitude (Kingston INSPVA, KF-GINS `.nav`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ReferencePoint {
    /// Epoch.
    pub time: GpsTime,
    /// Position, ellipsoidal height.
    pub position: Geodetic,
    /// Velocity NED, m/s.
    pub vel_ned_mps: Vector3<f64>,
    /// Attitude (roll, pitch, heading) as the file states it.
    pub euler: Euler,
}

/// A wheel (odometer) along-track speed reading.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct OdometerSpeed {
    /// Epoch.
    pub time: GpsTime,
    /// Along-track speed, m/s.
    pub speed_mps: f64,
}
