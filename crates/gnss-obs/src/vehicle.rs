//! Vehicle measurements: wheel pickoff speed, non-holonomic constraints, zero velocity and zero angular rate.
//!
//! The velocity of a body-fixed point `p` at lever arm `l` (body, from the IMU), relative to the Earth and
//! resolved in the body frame:
//!
//! ```text
//! v_p^b = C_e^b v_eb^e + w_eb^b x l,      w_eb^b = w_ib^b - C_e^b w_ie^e
//! ```
//!
//! Its Jacobians (with `C_hat_b^e = (I + [psi x]) C_b^e`, `w_hat = w + db_g`):
//! `dv_p/dv = C^T`, `dv_p/dpsi = C^T [v x] + [l x] C^T [w_ie x]`, `dv_p/db_g = -[l x]`.

use ins_core::{NavState, earth, skew};
use ins_kf::{BlockId, Measurement};
use nalgebra::{DMatrix, DVector, Matrix3, RowVector3, Vector3};

use crate::blocks::{GyroBlocks, dyn_mat};
use crate::error::{Error, check_nav, finite, finite_measurement, finite3, positive};

/// The body-frame velocity of a body-fixed point and its Jacobians w.r.t. velocity, attitude and rate.
pub(crate) struct PointVelocity {
    pub v_b: Vector3<f64>,
    pub d_vel: Matrix3<f64>,
    pub d_att: Matrix3<f64>,
    pub d_rate: Matrix3<f64>,
}

pub(crate) fn point_velocity(nav: &NavState, lever_b_m: &Vector3<f64>, omega_ib_b: &Vector3<f64>) -> PointVelocity {
    let c = nav.att_be.to_rotation_matrix().into_inner();
    let ct = c.transpose();
    let wie = earth::omega_ie_e();
    let w_eb = omega_ib_b - ct * wie;
    PointVelocity {
        v_b: ct * nav.vel_e_mps + w_eb.cross(lever_b_m),
        d_vel: ct,
        d_att: ct * skew(&nav.vel_e_mps) + skew(lever_b_m) * ct * skew(&wie),
        d_rate: -skew(lever_b_m),
    }
}

/// Whether the odometer scale-factor error is a filter state ([`BlockId::OdometerScale`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum OdometerScaleBlock {
    /// The scale factor is a fixed, known parameter.
    #[default]
    Fixed,
    /// The scale-factor error `ds = s_hat - s` is estimated.
    Estimated,
}

/// Wheel pickoff: the odometer's along-track speed (1 row).
///
/// Model: the odometer reads `z = (1 + s) * v_x` where `v_x` is the forward (body x) component of the
/// Earth-relative velocity of the wheel contact point at lever arm `l_w` and `s` is the odometer scale-factor
/// error (dimensionless; `s = 0.01` means the odometer reads 1 % high). The prediction uses the current
/// estimate `s_hat`; `dh/ds = v_x`. A reversing vehicle gives a negative `v_x`: feed a signed speed, or
/// skip the update when the odometer cannot tell the direction.
#[derive(Clone, Debug, PartialEq)]
pub struct WheelSpeed {
    speed_mps: f64,
    sigma_mps: f64,
    lever_arm_b_m: Vector3<f64>,
    omega_ib_b_radps: Vector3<f64>,
    odometer_scale: f64,
    scale_block: OdometerScaleBlock,
    gyro_blocks: GyroBlocks,
}

impl WheelSpeed {
    /// A raw odometer speed (m/s) with its sigma (m/s), the wheel lever arm (body, IMU to the wheel contact
    /// point, m) and the compensated angular rate (rad/s). The scale estimate starts at 0.
    pub fn new(
        speed_mps: f64,
        sigma_mps: f64,
        lever_arm_b_m: Vector3<f64>,
        omega_ib_b_radps: Vector3<f64>,
    ) -> Result<Self, Error> {
        finite("wheel speed", speed_mps)?;
        positive("wheel speed sigma", sigma_mps)?;
        finite3("wheel lever arm", &lever_arm_b_m)?;
        finite3("angular rate", &omega_ib_b_radps)?;
        Ok(Self {
            speed_mps,
            sigma_mps,
            lever_arm_b_m,
            omega_ib_b_radps,
            odometer_scale: 0.0,
            scale_block: OdometerScaleBlock::Fixed,
            gyro_blocks: GyroBlocks::None,
        })
    }

    /// Use the current scale-factor estimate `s_hat` and say whether it is a filter state.
    pub fn with_odometer_scale(mut self, s_hat: f64, block: OdometerScaleBlock) -> Result<Self, Error> {
        self.odometer_scale = finite("odometer scale", s_hat)?;
        if s_hat <= -1.0 {
            return Err(Error::OutOfRange { quantity: "odometer scale", value: s_hat, reason: "must be > -1" });
        }
        self.scale_block = block;
        Ok(self)
    }

    /// Replace the compensated angular rate, rad/s (body).
    pub fn with_rate_radps(mut self, omega_ib_b_radps: Vector3<f64>) -> Result<Self, Error> {
        finite3("angular rate", &omega_ib_b_radps)?;
        self.omega_ib_b_radps = omega_ib_b_radps;
        Ok(self)
    }

    /// Emit gyro-error columns.
    pub fn with_gyro_blocks(mut self, blocks: GyroBlocks) -> Self {
        self.gyro_blocks = blocks;
        self
    }

    /// The predicted odometer speed, m/s.
    pub fn predict(&self, nav: &NavState) -> f64 {
        (1.0 + self.odometer_scale) * point_velocity(nav, &self.lever_arm_b_m, &self.omega_ib_b_radps).v_b.x
    }

    /// The Jacobian blocks (1 row each).
    #[doc(alias = "H")]
    pub fn jacobian(&self, nav: &NavState) -> Vec<(BlockId, DMatrix<f64>)> {
        let p = point_velocity(nav, &self.lever_arm_b_m, &self.omega_ib_b_radps);
        let k = 1.0 + self.odometer_scale;
        let row = |m: &Matrix3<f64>| -> DMatrix<f64> { dyn_mat(&(RowVector3::new(k, 0.0, 0.0) * m)) };
        let mut out = vec![(BlockId::Velocity, row(&p.d_vel)), (BlockId::Attitude, row(&p.d_att))];
        if self.scale_block == OdometerScaleBlock::Estimated {
            out.push((BlockId::OdometerScale, DMatrix::from_element(1, 1, p.v_b.x)));
        }
        self.gyro_blocks.push(&mut out, row(&p.d_rate), self.omega_ib_b_radps.z);
        out
    }

    /// The linearised measurement.
    pub fn measurement(&self, nav: &NavState) -> Result<Measurement, Error> {
        check_nav(nav)?;
        finite_measurement(Measurement {
            label: "wheel",
            innovation: DVector::from_element(1, self.predict(nav) - self.speed_mps),
            jacobian: self.jacobian(nav),
            noise_cov: DMatrix::from_element(1, 1, self.sigma_mps * self.sigma_mps),
        })
    }
}

/// Non-holonomic constraints: the lateral (body y) and vertical (body z) velocity of a body point (usually
/// the rear-axle centre, at lever arm `l`) are zero (2 rows: y, z).
#[derive(Clone, Debug, PartialEq)]
pub struct Nhc {
    sigma_lateral_mps: f64,
    sigma_vertical_mps: f64,
    lever_arm_b_m: Vector3<f64>,
    omega_ib_b_radps: Vector3<f64>,
    gyro_blocks: GyroBlocks,
}

impl Nhc {
    /// Pseudo-measurement sigmas (m/s; they stand for skid and suspension motion), the lever arm of the
    /// constrained point (body, m) and the compensated angular rate (rad/s).
    pub fn new(
        sigma_lateral_mps: f64,
        sigma_vertical_mps: f64,
        lever_arm_b_m: Vector3<f64>,
        omega_ib_b_radps: Vector3<f64>,
    ) -> Result<Self, Error> {
        positive("NHC lateral sigma", sigma_lateral_mps)?;
        positive("NHC vertical sigma", sigma_vertical_mps)?;
        finite3("NHC lever arm", &lever_arm_b_m)?;
        finite3("angular rate", &omega_ib_b_radps)?;
        Ok(Self {
            sigma_lateral_mps,
            sigma_vertical_mps,
            lever_arm_b_m,
            omega_ib_b_radps,
            gyro_blocks: GyroBlocks::None,
        })
    }

    /// Replace the compensated angular rate, rad/s (body).
    pub fn with_rate_radps(mut self, omega_ib_b_radps: Vector3<f64>) -> Result<Self, Error> {
        finite3("angular rate", &omega_ib_b_radps)?;
        self.omega_ib_b_radps = omega_ib_b_radps;
        Ok(self)
    }

    /// Emit gyro-error columns.
    pub fn with_gyro_blocks(mut self, blocks: GyroBlocks) -> Self {
        self.gyro_blocks = blocks;
        self
    }

    /// The predicted body y and z velocity of the point, m/s.
    pub fn predict(&self, nav: &NavState) -> nalgebra::Vector2<f64> {
        let v = point_velocity(nav, &self.lever_arm_b_m, &self.omega_ib_b_radps).v_b;
        nalgebra::Vector2::new(v.y, v.z)
    }

    /// The Jacobian blocks (2 rows each).
    #[doc(alias = "H")]
    pub fn jacobian(&self, nav: &NavState) -> Vec<(BlockId, DMatrix<f64>)> {
        let p = point_velocity(nav, &self.lever_arm_b_m, &self.omega_ib_b_radps);
        let rows = |m: &Matrix3<f64>| -> DMatrix<f64> { dyn_mat(&m.fixed_view::<2, 3>(1, 0).into_owned()) };
        let mut out = vec![(BlockId::Velocity, rows(&p.d_vel)), (BlockId::Attitude, rows(&p.d_att))];
        self.gyro_blocks.push(&mut out, rows(&p.d_rate), self.omega_ib_b_radps.z);
        out
    }

    /// The linearised measurement (measured value zero).
    pub fn measurement(&self, nav: &NavState) -> Result<Measurement, Error> {
        check_nav(nav)?;
        let h = self.predict(nav);
        let r = nalgebra::Vector2::new(self.sigma_lateral_mps.powi(2), self.sigma_vertical_mps.powi(2));
        finite_measurement(Measurement {
            label: "nhc",
            innovation: DVector::from_column_slice(h.as_slice()),
            jacobian: self.jacobian(nav),
            noise_cov: DMatrix::from_diagonal(&DVector::from_column_slice(r.as_slice())),
        })
    }
}

/// Zero-velocity update: the ECEF velocity of the IMU is zero (3 rows).
#[derive(Clone, Debug, PartialEq)]
pub struct Zupt {
    sigma_mps: f64,
}

impl Zupt {
    /// With an isotropic sigma, m/s (vibration of a stopped vehicle, engine running: about 0.01 m/s).
    pub fn new(sigma_mps: f64) -> Result<Self, Error> {
        Ok(Self { sigma_mps: positive("ZUPT sigma", sigma_mps)? })
    }

    /// The predicted velocity, ECEF, m/s.
    pub fn predict(&self, nav: &NavState) -> Vector3<f64> {
        nav.vel_e_mps
    }

    /// The Jacobian blocks.
    #[doc(alias = "H")]
    pub fn jacobian(&self, _nav: &NavState) -> Vec<(BlockId, DMatrix<f64>)> {
        vec![(BlockId::Velocity, DMatrix::identity(3, 3))]
    }

    /// The linearised measurement (measured value zero).
    pub fn measurement(&self, nav: &NavState) -> Result<Measurement, Error> {
        check_nav(nav)?;
        finite_measurement(Measurement {
            label: "zupt",
            innovation: DVector::from_column_slice(nav.vel_e_mps.as_slice()),
            jacobian: self.jacobian(nav),
            noise_cov: DMatrix::identity(3, 3) * self.sigma_mps.powi(2),
        })
    }
}

/// Zero angular-rate update: at rest the body turns with the Earth only, `w_eb^b = w_ib^b - C_e^b w_ie^e = 0`
/// (3 rows, body). `dh/db_g = I`, `dh/dpsi = -C^T [w_ie x]`, `dh/dM_g(:,2) = w_z I`.
#[derive(Clone, Debug, PartialEq)]
pub struct Zaru {
    sigma_radps: f64,
    omega_ib_b_radps: Vector3<f64>,
    gyro_blocks: GyroBlocks,
}

impl Zaru {
    /// The compensated angular rate (averaged over the stationary interval, rad/s) and the sigma (rad/s).
    /// Emits the gyro bias block by default (without it the update observes almost nothing).
    pub fn new(omega_ib_b_radps: Vector3<f64>, sigma_radps: f64) -> Result<Self, Error> {
        finite3("angular rate", &omega_ib_b_radps)?;
        Ok(Self { sigma_radps: positive("ZARU sigma", sigma_radps)?, omega_ib_b_radps, gyro_blocks: GyroBlocks::Bias })
    }

    /// Replace the compensated angular rate, rad/s (body).
    pub fn with_rate_radps(mut self, omega_ib_b_radps: Vector3<f64>) -> Result<Self, Error> {
        finite3("angular rate", &omega_ib_b_radps)?;
        self.omega_ib_b_radps = omega_ib_b_radps;
        Ok(self)
    }

    /// Choose the gyro-error columns.
    pub fn with_gyro_blocks(mut self, blocks: GyroBlocks) -> Self {
        self.gyro_blocks = blocks;
        self
    }

    /// The predicted body rate relative to the Earth, rad/s.
    pub fn predict(&self, nav: &NavState) -> Vector3<f64> {
        self.omega_ib_b_radps - nav.att_be.inverse() * earth::omega_ie_e()
    }

    /// The Jacobian blocks.
    #[doc(alias = "H")]
    pub fn jacobian(&self, nav: &NavState) -> Vec<(BlockId, DMatrix<f64>)> {
        let ct = nav.att_be.to_rotation_matrix().into_inner().transpose();
        let mut out = vec![(BlockId::Attitude, dyn_mat(&(-ct * skew(&earth::omega_ie_e()))))];
        self.gyro_blocks.push(&mut out, DMatrix::identity(3, 3), self.omega_ib_b_radps.z);
        out
    }

    /// The linearised measurement (measured value zero).
    pub fn measurement(&self, nav: &NavState) -> Result<Measurement, Error> {
        check_nav(nav)?;
        finite_measurement(Measurement {
            label: "zaru",
            innovation: DVector::from_column_slice(self.predict(nav).as_slice()),
            jacobian: self.jacobian(nav),
            noise_cov: DMatrix::identity(3, 3) * self.sigma_radps.powi(2),
        })
    }
}
