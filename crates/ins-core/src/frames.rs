//! Frame-tagged vectors and rotations for the public edges.
//!
//! Inside numeric kernels the crate uses plain `nalgebra` types with the frame in the name (`pos_e_m`,
//! `att_be`). At the public edges these wrappers make mixing frames a compile error:
//!
//! ```compile_fail
//! use ins_core::frames::{Body, Ecef, Ned, Rot, Vec3};
//! use nalgebra::{UnitQuaternion, Vector3};
//! let c_bn: Rot<Body, Ned> = Rot::assume_from_to(UnitQuaternion::identity());
//! let v_e: Vec3<Ecef> = Vec3::new(Vector3::x());
//! let _ = c_bn * v_e; // a body-to-NED rotation does not take an ECEF vector
//! ```
//!
//! ```
//! use ins_core::frames::{Body, Ecef, Ned, Rot, Vec3};
//! use nalgebra::{UnitQuaternion, Vector3};
//! let c_bn: Rot<Body, Ned> = Rot::assume_from_to(UnitQuaternion::identity());
//! let c_ne: Rot<Ned, Ecef> = Rot::assume_from_to(UnitQuaternion::identity());
//! let f_b: Vec3<Body> = Vec3::new(Vector3::new(0.0, 0.0, -9.8));
//! let f_e: Vec3<Ecef> = (c_ne * c_bn) * f_b; // compositions line up
//! assert_eq!(f_e.inner().z, -9.8);
//! ```

use core::marker::PhantomData;
use core::ops::Mul;

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// A coordinate frame marker.
pub trait Frame: Copy + core::fmt::Debug {
    /// Short name, for messages.
    const NAME: &'static str;
}

/// Earth-centred, Earth-fixed (WGS84).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ecef;
/// Local level: north, east, down.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ned;
/// Body: forward, right, down.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Body;

impl Frame for Ecef {
    const NAME: &'static str = "ECEF";
}
impl Frame for Ned {
    const NAME: &'static str = "NED";
}
impl Frame for Body {
    const NAME: &'static str = "body FRD";
}

/// A 3-vector whose components are resolved in frame `F` (units are the caller's: m, m/s, rad/s ...).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vec3<F: Frame> {
    v: Vector3<f64>,
    _f: PhantomData<F>,
}

impl<F: Frame> Vec3<F> {
    /// Tag components as resolved in `F`.
    pub fn new(v: Vector3<f64>) -> Self {
        Self { v, _f: PhantomData }
    }
    /// The raw components.
    pub fn inner(&self) -> Vector3<f64> {
        self.v
    }
}

/// A rotation that takes vectors resolved in `From` to the same vectors resolved in `To`
/// (the coordinate transformation matrix `C_From^To`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rot<From: Frame, To: Frame> {
    q: UnitQuaternion<f64>,
    _f: PhantomData<(From, To)>,
}

impl<From: Frame, To: Frame> Rot<From, To> {
    /// Assert that `q` rotates `From` components into `To` components. The caller vouches for it.
    pub fn assume_from_to(q: UnitQuaternion<f64>) -> Self {
        Self { q, _f: PhantomData }
    }
    /// The quaternion.
    pub fn quaternion(&self) -> UnitQuaternion<f64> {
        self.q
    }
    /// The direction cosine matrix `C_From^To`.
    pub fn matrix(&self) -> Matrix3<f64> {
        self.q.to_rotation_matrix().into_inner()
    }
    /// The inverse rotation, `C_To^From`.
    pub fn inverse(&self) -> Rot<To, From> {
        Rot { q: self.q.inverse(), _f: PhantomData }
    }
}

impl<A: Frame, B: Frame> Mul<Vec3<A>> for Rot<A, B> {
    type Output = Vec3<B>;
    fn mul(self, rhs: Vec3<A>) -> Vec3<B> {
        Vec3::new(self.q * rhs.v)
    }
}

impl<A: Frame, B: Frame, C: Frame> Mul<Rot<A, B>> for Rot<B, C> {
    type Output = Rot<A, C>;
    fn mul(self, rhs: Rot<A, B>) -> Rot<A, C> {
        Rot { q: self.q * rhs.q, _f: PhantomData }
    }
}
