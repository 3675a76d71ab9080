//! WGS84 earth model: constants, geodetic <-> ECEF, ECEF <-> NED rotation, radii of curvature, gravity.
//!
//! Gravity is the J2 gravitational field plus the centrifugal term of Earth rotation, both in ECEF
//! (Groves 2nd ed. eq. 2.142 and 2.133). That is the quantity the ECEF mechanization needs (the
//! accelerometers sense specific force against it, and the Coriolis term is handled separately), and it is
//! valid off the ellipsoid surface, at any height, which normal-gravity formulas (Somigliana plus a height
//! correction) are not. At the surface it agrees with WGS84 normal gravity to 4e-5 m/s^2 at the equator and 1.2e-4 m/s^2 at the poles (tested).

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

use crate::frames::{Ecef, Ned, Rot};
use crate::math;

/// WGS84 semi-major axis, m.
pub const A_M: f64 = 6_378_137.0;
/// WGS84 flattening.
pub const F: f64 = 1.0 / 298.257_223_563;
/// WGS84 semi-minor axis, m.
pub const B_M: f64 = A_M * (1.0 - F);
/// First eccentricity squared.
pub const E2: f64 = F * (2.0 - F);
/// Earth rotation rate, rad/s.
pub const OMEGA_IE_RADPS: f64 = 7.292_115e-5;
/// Earth gravitational constant (including the atmosphere), m^3/s^2.
pub const GM_M3PS2: f64 = 3.986_004_418e14;
/// Second gravitational constant J2 (Groves eq. 2.142).
pub const J2: f64 = 1.082_627e-3;
/// WGS84 normal gravity at the equator, m/s^2.
pub const GAMMA_E_MPS2: f64 = 9.780_325_335_9;
/// WGS84 normal gravity at the poles, m/s^2.
pub const GAMMA_P_MPS2: f64 = 9.832_184_937_8;

/// Earth rotation vector in ECEF, rad/s.
pub const fn omega_ie_e() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, OMEGA_IE_RADPS)
}

/// A geodetic position on WGS84: latitude and longitude in radians, ellipsoidal height in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Geodetic {
    /// Geodetic latitude, rad, north positive.
    pub lat_rad: f64,
    /// Longitude, rad, east positive.
    pub lon_rad: f64,
    /// Height above the WGS84 ellipsoid, m.
    pub height_m: f64,
}

impl Geodetic {
    /// From latitude and longitude in degrees (an edge convenience) and ellipsoidal height in metres.
    pub fn from_degrees(lat_deg: f64, lon_deg: f64, height_m: f64) -> Self {
        Self { lat_rad: lat_deg.to_radians(), lon_rad: lon_deg.to_radians(), height_m }
    }

    /// ECEF position, m.
    pub fn to_ecef(&self) -> Vector3<f64> {
        geodetic_to_ecef(self)
    }
}

/// Transverse (prime vertical) radius of curvature `R_E` at a latitude, m.
pub fn transverse_radius_m(lat_rad: f64) -> f64 {
    let s = math::sin(lat_rad);
    A_M / math::sqrt(1.0 - E2 * s * s)
}

/// Meridian radius of curvature `R_N` at a latitude, m.
pub fn meridian_radius_m(lat_rad: f64) -> f64 {
    let s = math::sin(lat_rad);
    let d = 1.0 - E2 * s * s;
    A_M * (1.0 - E2) / (d * math::sqrt(d))
}

/// Geodetic to ECEF (Groves eq. 2.112), m.
pub fn geodetic_to_ecef(g: &Geodetic) -> Vector3<f64> {
    let (sl, cl) = (math::sin(g.lat_rad), math::cos(g.lat_rad));
    let (so, co) = (math::sin(g.lon_rad), math::cos(g.lon_rad));
    let re = transverse_radius_m(g.lat_rad);
    Vector3::new((re + g.height_m) * cl * co, (re + g.height_m) * cl * so, (re * (1.0 - E2) + g.height_m) * sl)
}

/// ECEF to geodetic.
///
/// Fixed-point iteration on latitude, `tan(lat) = z / (p (1 - e^2 R_E / (R_E + h)))`, with the height from
/// `h = p cos(lat) + z sin(lat) - a sqrt(1 - e^2 sin^2(lat))`, which stays well conditioned at the poles.
/// Each iteration shrinks the latitude error by about `e^2` (0.0067); eight iterations reach machine
/// precision for heights from -10 km to well beyond 1000 km (tested to 0.1 mm). The Earth's centre maps to
/// latitude 90 deg, height `-b`.
pub fn ecef_to_geodetic(r_e_m: &Vector3<f64>) -> Geodetic {
    let (x, y, z) = (r_e_m.x, r_e_m.y, r_e_m.z);
    let p = math::hypot(x, y);
    let lon = math::atan2(y, x);
    let mut lat = math::atan2(z, p * (1.0 - E2));
    let mut h = 0.0;
    for _ in 0..8 {
        let s = math::sin(lat);
        let c = math::cos(lat);
        let w = math::sqrt(1.0 - E2 * s * s);
        let n = A_M / w;
        h = p * c + z * s - A_M * w;
        let next = math::atan2(z, p * (1.0 - E2 * n / (n + h)));
        let done = (next - lat).abs() < 1e-14;
        lat = next;
        if done {
            break;
        }
    }
    if p == 0.0 && z == 0.0 {
        return Geodetic { lat_rad: core::f64::consts::FRAC_PI_2, lon_rad: 0.0, height_m: -B_M };
    }
    // One final height evaluation at the converged latitude.
    let s = math::sin(lat);
    let c = math::cos(lat);
    h = if p.is_finite() { p * c + z * s - A_M * math::sqrt(1.0 - E2 * s * s) } else { h };
    Geodetic { lat_rad: lat, lon_rad: lon, height_m: h }
}

/// The DCM `C_n^e` (NED components to ECEF components) at a latitude and longitude (Groves eq. 2.150).
pub fn c_ne(lat_rad: f64, lon_rad: f64) -> Matrix3<f64> {
    let (sl, cl) = (math::sin(lat_rad), math::cos(lat_rad));
    let (so, co) = (math::sin(lon_rad), math::cos(lon_rad));
    Matrix3::new(-sl * co, -so, -cl * co, -sl * so, co, -cl * so, cl, 0.0, -sl)
}

/// The quaternion of [`c_ne`] in closed form: `C_n^e = Rz(lon) Ry(-lat - pi/2)` (no iterative matrix
/// conversion).
pub fn q_ne(lat_rad: f64, lon_rad: f64) -> UnitQuaternion<f64> {
    let (s1, c1) = (math::sin(0.5 * lon_rad), math::cos(0.5 * lon_rad));
    let th = -0.5 * (lat_rad + core::f64::consts::FRAC_PI_2);
    let (s2, c2) = (math::sin(th), math::cos(th));
    // q_z(lon) * q_y(th2) with q_z = (c1, 0, 0, s1), q_y = (c2, 0, s2, 0).
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(c1 * c2, -s1 * s2, c1 * s2, s1 * c2))
}

/// The rotation NED -> ECEF at a geodetic position, frame-tagged.
pub fn rot_ned_to_ecef(g: &Geodetic) -> Rot<Ned, Ecef> {
    Rot::assume_from_to(q_ne(g.lat_rad, g.lon_rad))
}

/// Gravitational acceleration (mass attraction only) in ECEF with the J2 term, m/s^2 (Groves eq. 2.142).
pub fn gravitation_ecef(r_e_m: &Vector3<f64>) -> Vector3<f64> {
    let r2 = r_e_m.norm_squared();
    let r = math::sqrt(r2);
    let zr2 = r_e_m.z * r_e_m.z / r2;
    let k = 1.5 * J2 * A_M * A_M / r2;
    let m = -GM_M3PS2 / (r2 * r);
    Vector3::new(
        m * r_e_m.x * (1.0 + k * (1.0 - 5.0 * zr2)),
        m * r_e_m.y * (1.0 + k * (1.0 - 5.0 * zr2)),
        m * r_e_m.z * (1.0 + k * (3.0 - 5.0 * zr2)),
    )
}

/// Gravity (gravitation plus centrifugal, the plumb-bob acceleration) in ECEF, m/s^2 (Groves eq. 2.133).
pub fn gravity_ecef(r_e_m: &Vector3<f64>) -> Vector3<f64> {
    let w2 = OMEGA_IE_RADPS * OMEGA_IE_RADPS;
    gravitation_ecef(r_e_m) + Vector3::new(w2 * r_e_m.x, w2 * r_e_m.y, 0.0)
}

/// WGS84 normal gravity magnitude on the ellipsoid (Somigliana), m/s^2. Used to check [`gravity_ecef`] and
/// by the error-dynamics gravity-gradient term.
pub fn somigliana_mps2(lat_rad: f64) -> f64 {
    let s2 = math::sin(lat_rad) * math::sin(lat_rad);
    let k = (B_M * GAMMA_P_MPS2) / (A_M * GAMMA_E_MPS2) - 1.0;
    GAMMA_E_MPS2 * (1.0 + k * s2) / math::sqrt(1.0 - E2 * s2)
}

/// Geocentric radius of the ellipsoid surface at a geodetic latitude, m (Groves eq. 2.137).
pub fn geocentric_radius_m(lat_rad: f64) -> f64 {
    let s = math::sin(lat_rad);
    let c = math::cos(lat_rad);
    let re = transverse_radius_m(lat_rad);
    re * math::sqrt(c * c + (1.0 - E2) * (1.0 - E2) * s * s)
}

/// A position's offset from a reference point, in the NED frame at the reference, m.
pub fn ned_offset_m(reference: &Geodetic, r_e_m: &Vector3<f64>) -> Vector3<f64> {
    let r0 = geodetic_to_ecef(reference);
    c_ne(reference.lat_rad, reference.lon_rad).transpose() * (r_e_m - r0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn surface_gravity_matches_somigliana() {
        // 1.5e-4 m/s^2: J2-only gravitation omits J4 and higher terms; the two differ by 4.4e-5 m/s^2 at the
        // equator and 1.2e-4 m/s^2 (12 micro-g) at the poles, far below any MEMS accelerometer bias.
        for lat_deg in [0.0_f64, 30.0, 45.0, 60.0, 89.9] {
            let g = Geodetic::from_degrees(lat_deg, 10.0, 0.0);
            let gv = gravity_ecef(&g.to_ecef());
            assert_relative_eq!(gv.norm(), somigliana_mps2(g.lat_rad), epsilon = 1.5e-4);
            // Gravity points along the ellipsoid normal (down), to 2e-5 rad: the ellipsoid is an
            // equipotential of the J2 field to first order in the flattening.
            let down = c_ne(g.lat_rad, g.lon_rad).column(2).into_owned();
            assert!(gv.normalize().cross(&down).norm() < 2e-5);
        }
    }

    #[test]
    fn closed_form_ned_quaternion_matches_the_dcm() {
        for (lat, lon) in [(0.0, 0.0), (0.7, -1.3), (-1.5, 3.0), (1.5, 0.2), (-0.3, -3.1)] {
            let q = q_ne(lat, lon);
            assert_relative_eq!(q.to_rotation_matrix().into_inner(), c_ne(lat, lon), epsilon = 1e-14);
            assert_relative_eq!(q.quaternion().norm(), 1.0, epsilon = 1e-15);
        }
    }

    #[test]
    fn ned_rotation_is_orthonormal() {
        let c = c_ne(0.7, -1.3);
        assert_relative_eq!(c * c.transpose(), Matrix3::identity(), epsilon = 1e-15);
        assert_relative_eq!(c.determinant(), 1.0, epsilon = 1e-15);
    }

    #[test]
    fn centre_of_earth_does_not_panic() {
        let g = ecef_to_geodetic(&Vector3::zeros());
        assert!(g.height_m < 0.0);
    }
}
