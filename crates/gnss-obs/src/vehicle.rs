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
//!
//! ## In a [`ModelContext`]: the vehicle frame, the wheel lever arm and latency
//! The constraints hold in the *vehicle* frame `v` (forward along the track, right, down), which the IMU
//! body frame may be mounted askew to: `C_b^v = (C_v^b)^T` from [`ins_kf::AuxParams::mounting_vb`], with
//! the error `C_hat_b^v = (I + [mu x]) C_b^v` ([`BlockId::Mounting`]), so `dh/dmu = -[(C_b^v x) x]`.
//! The wheel speed at time `t` is the vehicle's at `t - tau` ([`ins_kf::AuxParams::wheel_latency_s`]); to
//! first order the predicted wheel-point velocity is
//!
//! ```text
//! y = C_b^v (v_p^b - tau a^b),   a^b = d(C_e^b v)/dt = f + C_e^b (g(r) - 2 w_ie x v) - w_eb x (C_e^b v)
//! ```
//!
//! (`f` the compensated specific force; the angular-acceleration term `w_eb' x l` is left out: no context
//! holds it, and it matters only while the turn rate changes). The model is first order in `tau`: the
//! neglected `tau^2 j / 2` (`j` the jerk) is 1.3 mm/s per m/s^3 at 50 ms, a systematic error that follows
//! the speed changes; in ins-sim's self-calibration test it pulled the accelerometer x scale factor by
//! about one sigma more at 80 ms than at 0 (measured; the NEES of the scale block went from 4.5 to 7.2). `dh/dtau = -a^v_x`, the along-track
//! acceleration. The Jacobians of `a^b`: `dr: C^T G`, `dv: -2 C^T [w_ie x] - [w_eb x] C^T`,
//! `dpsi: C^T [(g - 2 w_ie x v) x] - [(C^T v) x] C^T [w_ie x] - [w_eb x] C^T [v x]`, `dw: [(C^T v) x]`,
//! `df: I`. The wheel lever arm is [`ins_kf::AuxParams::wheel_lever_arm_b_m`] when the
//! [`BlockId::WheelLeverArm`] block is in the layout (`dv_p/dl = [w_eb x]`), the constructor's otherwise;
//! the NHC point is the constructor's.

use ins_core::{NavState, earth, skew};
use ins_kf::{BlockId, Measurement};
use nalgebra::{DMatrix, DVector, Matrix3, RowVector3, Vector3};

use crate::ModelContext;
use crate::blocks::{Columns, GyroBlocks, dyn_mat};
use crate::error::{Error, check_nav, finite, finite_measurement, finite3, positive};

/// The vehicle-frame velocity of a body-fixed point, delayed by `tau`, and its Jacobians (3 rows each).
struct VehiclePoint {
    /// `y = C_b^v (v_p^b - tau a^b)`, m/s.
    y: Vector3<f64>,
    /// `a^v = C_b^v a^b`, m/s^2.
    a_v: Vector3<f64>,
    d_pos: Matrix3<f64>,
    d_vel: Matrix3<f64>,
    d_att: Matrix3<f64>,
    d_rate: Matrix3<f64>,
    d_force: Matrix3<f64>,
    d_lever: Matrix3<f64>,
    d_mount: Matrix3<f64>,
}

fn vehicle_point(ctx: &ModelContext<'_>, lever_b_m: &Vector3<f64>, tau_s: f64) -> Result<VehiclePoint, Error> {
    let nav = ctx.nav;
    check_nav(nav)?;
    let w = ctx.omega_ib_b_radps();
    let f = ctx.f_ib_b_mps2();
    finite3("angular rate", &w)?;
    finite3("specific force", &f)?;
    finite3("lever arm", lever_b_m)?;
    finite("latency [s]", tau_s)?;
    for x in ctx.aux.mounting_vb.coords.iter() {
        finite("mounting quaternion", *x)?;
    }
    let r = ctx.aux.mounting_vb.to_rotation_matrix().into_inner().transpose();
    let p = point_velocity(nav, lever_b_m, &w);
    let c = nav.att_be.to_rotation_matrix().into_inner();
    let ct = c.transpose();
    let wie = earth::omega_ie_e();
    let w_eb = w - ct * wie;
    let q = ct * nav.vel_e_mps;
    let g_cor = earth::gravity_ecef(&nav.pos_e_m) - 2.0 * wie.cross(&nav.vel_e_mps);
    let a_b = f + ct * g_cor - w_eb.cross(&q);
    let y = r * (p.v_b - a_b * tau_s);
    let mut vp = VehiclePoint {
        y,
        a_v: r * a_b,
        d_pos: Matrix3::zeros(),
        d_vel: r * p.d_vel,
        d_att: r * p.d_att,
        d_rate: r * p.d_rate,
        d_force: Matrix3::zeros(),
        d_lever: r * skew(&w_eb),
        d_mount: -skew(&y),
    };
    if tau_s != 0.0 {
        let sw = skew(&wie);
        vp.d_pos = -(r * ct * ins_kf::gravity_gradient(&nav.pos_e_m)) * tau_s;
        vp.d_vel -= r * (-2.0 * ct * sw - skew(&w_eb) * ct) * tau_s;
        vp.d_att -= r * (ct * skew(&g_cor) - skew(&q) * ct * sw - skew(&w_eb) * ct * skew(&nav.vel_e_mps)) * tau_s;
        vp.d_rate -= r * skew(&q) * tau_s;
        vp.d_force = -r * tau_s;
    }
    Ok(vp)
}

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

    /// The predicted odometer speed in a context, m/s: `(1 + s_hat) y_x` with the vehicle frame, lever arm,
    /// latency and scale from the context (see the module doc).
    pub fn predict_in(&self, ctx: &ModelContext<'_>) -> Result<f64, Error> {
        let (l, k) = self.context_lever_and_scale(ctx)?;
        Ok(k * vehicle_point(ctx, &l, ctx.aux.wheel_latency_s)?.y.x)
    }

    fn context_lever_and_scale(&self, ctx: &ModelContext<'_>) -> Result<(Vector3<f64>, f64), Error> {
        let l = if ctx.has(BlockId::WheelLeverArm) { ctx.aux.wheel_lever_arm_b_m } else { self.lever_arm_b_m };
        let s = finite("odometer scale", ctx.aux.odometer_scale)?;
        if s <= -1.0 {
            return Err(Error::OutOfRange { quantity: "odometer scale", value: s, reason: "must be > -1" });
        }
        Ok((l, 1.0 + s))
    }

    /// The linearised measurement in a context (the [`crate::MeasurementModel`] path).
    pub(crate) fn measurement_in(&self, ctx: &ModelContext<'_>) -> Result<Measurement, Error> {
        let (l, k) = self.context_lever_and_scale(ctx)?;
        let tau = ctx.aux.wheel_latency_s;
        let p = vehicle_point(ctx, &l, tau)?;
        let row = |m: &Matrix3<f64>| -> DMatrix<f64> { dyn_mat(&(RowVector3::new(k, 0.0, 0.0) * m)) };
        let mut cols = Columns::new(ctx.layout, 1);
        cols.add(BlockId::Velocity, row(&p.d_vel));
        cols.add(BlockId::Attitude, row(&p.d_att));
        cols.sensors(ins_kf::Coupling::Gyro, &row(&p.d_rate), &ctx.omega_ib_b_radps());
        if tau != 0.0 {
            cols.add(BlockId::Position, row(&p.d_pos));
            cols.sensors(ins_kf::Coupling::Accel, &row(&p.d_force), &ctx.f_ib_b_mps2());
        }
        cols.add(BlockId::Mounting, row(&p.d_mount));
        cols.add(BlockId::OdometerScale, DMatrix::from_element(1, 1, p.y.x));
        cols.add(BlockId::WheelLeverArm, row(&p.d_lever));
        cols.add(BlockId::WheelLatency, DMatrix::from_element(1, 1, -k * p.a_v.x));
        finite_measurement(Measurement {
            label: "wheel",
            innovation: DVector::from_element(1, k * p.y.x - self.speed_mps),
            jacobian: cols.finish(),
            noise_cov: DMatrix::from_element(1, 1, self.sigma_mps * self.sigma_mps),
        })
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

    /// The predicted vehicle-frame y and z velocity of the point in a context, m/s.
    pub fn predict_in(&self, ctx: &ModelContext<'_>) -> Result<nalgebra::Vector2<f64>, Error> {
        let y = vehicle_point(ctx, &self.lever_arm_b_m, 0.0)?.y;
        Ok(nalgebra::Vector2::new(y.y, y.z))
    }

    /// The linearised measurement in a context (the [`crate::MeasurementModel`] path): the constraint holds
    /// in the vehicle frame of [`ins_kf::AuxParams::mounting_vb`].
    pub(crate) fn measurement_in(&self, ctx: &ModelContext<'_>) -> Result<Measurement, Error> {
        let p = vehicle_point(ctx, &self.lever_arm_b_m, 0.0)?;
        let rows = |m: &Matrix3<f64>| -> DMatrix<f64> { dyn_mat(&m.fixed_view::<2, 3>(1, 0).into_owned()) };
        let mut cols = Columns::new(ctx.layout, 2);
        cols.add(BlockId::Velocity, rows(&p.d_vel));
        cols.add(BlockId::Attitude, rows(&p.d_att));
        cols.sensors(ins_kf::Coupling::Gyro, &rows(&p.d_rate), &ctx.omega_ib_b_radps());
        cols.add(BlockId::Mounting, rows(&p.d_mount));
        let r = nalgebra::Vector2::new(self.sigma_lateral_mps.powi(2), self.sigma_vertical_mps.powi(2));
        finite_measurement(Measurement {
            label: "nhc",
            innovation: DVector::from_column_slice(&[p.y.y, p.y.z]),
            jacobian: cols.finish(),
            noise_cov: DMatrix::from_diagonal(&DVector::from_column_slice(r.as_slice())),
        })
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

    /// The linearised measurement in a context (the [`crate::MeasurementModel`] path): the rate is the
    /// context's compensated rate and every gyro block of the layout gets its columns.
    pub(crate) fn measurement_in(&self, ctx: &ModelContext<'_>) -> Result<Measurement, Error> {
        let nav = ctx.nav;
        check_nav(nav)?;
        let w = ctx.omega_ib_b_radps();
        finite3("angular rate", &w)?;
        let ct = nav.att_be.to_rotation_matrix().into_inner().transpose();
        let mut cols = Columns::new(ctx.layout, 3);
        cols.add(BlockId::Attitude, dyn_mat(&(-ct * skew(&earth::omega_ie_e()))));
        cols.sensors(ins_kf::Coupling::Gyro, &DMatrix::identity(3, 3), &w);
        finite_measurement(Measurement {
            label: "zaru",
            innovation: DVector::from_column_slice((w - ct * earth::omega_ie_e()).as_slice()),
            jacobian: cols.finish(),
            noise_cov: DMatrix::identity(3, 3) * self.sigma_radps.powi(2),
        })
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
