//! GNSS position and velocity fixes, with the antenna lever arm.
//!
//! The antenna sits at `l` (body frame, from the IMU to the antenna phase centre). Position and velocity
//! of the antenna (Groves 2nd ed. eq. 14.110-14.111):
//!
//! ```text
//! r_a = r + C_b^e l
//! v_a = v + C_b^e (w_ib^b x l) - [w_ie^e x] C_b^e l
//! ```
//!
//! With `x_hat = x + dx` and `C_hat_b^e = (I + [psi x]) C_b^e` the Jacobians are
//!
//! ```text
//! position:  H_r = I,  H_psi = -[(C l) x],                          H_l = C
//! velocity:  H_v = I,  H_psi = -[(C (w x l)) x] + [w_ie x][(C l) x],  H_l = C [w x] - [w_ie x] C,
//!            H_bg = -C [l x]   (w_hat = w + db_g),   H_zcol = -C [l x] w_z
//! ```
//!
//! ## In a [`ModelContext`]: the time offset
//! The GNSS time tag of an event is its IMU time plus `dt` ([`ins_kf::AuxParams::time_offset_s`]), so a fix
//! tagged `t`, applied with the INS at `t`, describes the antenna at IMU time `t - dt`. The predictions
//! (Taylor series in `dt`: to second order for the position, first for the velocity, since the jerk is
//! not known)
//!
//! ```text
//! position:  h = r_a - dt v_a + dt^2 a / 2    H_dt = -v_a + dt a
//! velocity:  h = v_a - dt a,                  H_dt = -a,    a = C f + g(r) - 2 w_ie x v
//! ```
//!
//! A receiver's velocity may lag its own positions ([`GnssVelocity::with_latency_s`]: a velocity from
//! the last epoch interval describes the middle of that interval); the velocity rows then use
//! `dt + latency` in place of `dt`, with the same `H_dt`.
//!
//! with `f` the compensated specific force (the second-order term is 3.6 mm at 2 m/s^2 and 60 ms, a third
//! of an RTK sigma, and would otherwise be a systematic error that follows the acceleration). `f` and the
//! rate are whatever the context holds at the epoch: a single raw sample of a noisy IMU (the SiIMU01's
//! 1 m/s/sqrt(h) is 0.17 m/s^2 in 10 ms) makes `H_dt` noisy and pulls the time-offset estimate towards
//! zero (errors in the regressor); give the context a mean over a window centred on the epoch. `a` is the IMU's ECEF acceleration; the antenna's differs by the
//! lever-arm terms `C (w x (w x l) + w' x l)`, about 0.1 m/s^2 in a 0.3 rad/s turn with a 1.2 m lever arm,
//! which times a residual offset of 5 ms is 0.5 mm/s, far below the velocity noise, and which needs the
//! angular acceleration no context holds: left out. Every other block's columns are those of the
//! zero-offset model minus `dt` times those of the rate term (`H_v`, `H_psi`, `H_l`, gyro columns for the
//! position rows; `G = dg/dr`, `-2 [w_ie x]`, `[(C f) x]` and accelerometer columns `-dt C` for the velocity
//! rows), so the Jacobian is exact for the prediction at any `dt_hat`. The lever arm is
//! [`ins_kf::AuxParams::lever_arm_b_m`] when the [`BlockId::LeverArm`] block is in the layout and the
//! constructor's otherwise.

use ins_core::{Geodetic, NavState, earth, skew};
use ins_kf::{BlockId, Measurement};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::ModelContext;
use crate::blocks::{Columns, GyroBlocks, LeverArmBlock, dyn_mat, ned_sigmas_to_ecef};
use crate::error::{Error, check_nav, finite, finite_measurement, finite3, positive};

/// The antenna velocity `v_a = v + C (w x l) - w_ie x (C l)` and its Jacobians w.r.t. attitude, lever arm and
/// rate (velocity: identity).
struct AntennaVelocity {
    v_a: Vector3<f64>,
    d_att: Matrix3<f64>,
    d_lever: Matrix3<f64>,
    d_rate: Matrix3<f64>,
}

fn antenna_velocity(nav: &NavState, l: &Vector3<f64>, w: &Vector3<f64>) -> AntennaVelocity {
    let c = nav.att_be.to_rotation_matrix().into_inner();
    let wie = earth::omega_ie_e();
    let cl = c * l;
    AntennaVelocity {
        v_a: nav.vel_e_mps + c * w.cross(l) - wie.cross(&cl),
        d_att: -skew(&(c * w.cross(l))) + skew(&wie) * skew(&cl),
        d_lever: c * skew(w) - skew(&wie) * c,
        d_rate: -c * skew(l),
    }
}

/// The lever arm and time offset a GNSS model uses in a context.
fn context_lever_and_offset(ctx: &ModelContext<'_>, own: &Vector3<f64>) -> Result<(Vector3<f64>, f64), Error> {
    let l = if ctx.has(BlockId::LeverArm) { ctx.aux.lever_arm_b_m } else { *own };
    finite3("lever arm estimate", &l)?;
    let dt = finite("time offset estimate [s]", ctx.aux.time_offset_s)?;
    Ok((l, dt))
}

/// Where a GNSS position fix is given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FixPosition {
    /// ECEF, m.
    Ecef(Vector3<f64>),
    /// Geodetic (WGS84, ellipsoidal height: convert heights above the geoid before).
    Geodetic(Geodetic),
}

impl FixPosition {
    fn ecef_and_geodetic(&self) -> (Vector3<f64>, Geodetic) {
        match self {
            FixPosition::Ecef(r) => (*r, earth::ecef_to_geodetic(r)),
            FixPosition::Geodetic(g) => (g.to_ecef(), *g),
        }
    }
}

/// A GNSS antenna position fix as a measurement of the INS position (3 rows, ECEF).
///
/// Noise: the fix's per-axis NED sigmas, each raised to at least the floor, rotated to ECEF at the fix:
/// `R = C_n^e diag(max(sigma_i, floor)^2) C_n^e^T`. The default floor, [`GnssPosition::DEFAULT_SIGMA_FLOOR_M`]
/// = 1 cm, is the level of an RTK fixed solution, below which receiver-reported sigmas are usually optimistic
/// (multipath, antenna phase-centre variation).
#[derive(Clone, Debug, PartialEq)]
pub struct GnssPosition {
    pos_e_m: Vector3<f64>,
    at: Geodetic,
    sigma_ned_m: Vector3<f64>,
    sigma_floor_m: f64,
    lever_arm_b_m: Vector3<f64>,
    lever_arm_block: LeverArmBlock,
}

impl GnssPosition {
    /// The default sigma floor, m.
    pub const DEFAULT_SIGMA_FLOOR_M: f64 = 0.01;

    /// A fix with per-axis NED sigmas (m) and the current lever-arm estimate (body, IMU to antenna, m).
    pub fn new(fix: FixPosition, sigma_ned_m: Vector3<f64>, lever_arm_b_m: Vector3<f64>) -> Result<Self, Error> {
        if let FixPosition::Geodetic(g) = &fix {
            finite("fix latitude", g.lat_rad)?;
            finite("fix longitude", g.lon_rad)?;
            finite("fix height", g.height_m)?;
        }
        let (pos_e_m, at) = fix.ecef_and_geodetic();
        finite3("fix position", &pos_e_m)?;
        for s in sigma_ned_m.iter() {
            positive("fix NED sigma", *s)?;
        }
        finite3("lever arm", &lever_arm_b_m)?;
        Ok(Self {
            pos_e_m,
            at,
            sigma_ned_m,
            sigma_floor_m: Self::DEFAULT_SIGMA_FLOOR_M,
            lever_arm_b_m,
            lever_arm_block: LeverArmBlock::Fixed,
        })
    }

    /// Set the sigma floor, m (must be positive).
    pub fn with_sigma_floor_m(mut self, sigma_floor_m: f64) -> Result<Self, Error> {
        self.sigma_floor_m = positive("sigma floor", sigma_floor_m)?;
        Ok(self)
    }

    /// Emit lever-arm columns or not.
    pub fn with_lever_arm_block(mut self, block: LeverArmBlock) -> Self {
        self.lever_arm_block = block;
        self
    }

    /// Replace the lever-arm estimate (body, IMU to antenna, m).
    pub fn with_lever_arm_b_m(mut self, lever_arm_b_m: Vector3<f64>) -> Result<Self, Error> {
        finite3("lever arm", &lever_arm_b_m)?;
        self.lever_arm_b_m = lever_arm_b_m;
        Ok(self)
    }

    /// The measured antenna position, ECEF, m.
    pub fn measured_e_m(&self) -> Vector3<f64> {
        self.pos_e_m
    }

    /// The lever-arm value the model holds (body, IMU to antenna, m).
    pub fn lever_arm_b_m(&self) -> Vector3<f64> {
        self.lever_arm_b_m
    }

    /// The antenna position predicted from a navigation state: `r + C_b^e l`, ECEF, m.
    pub fn predict(&self, nav: &NavState) -> Vector3<f64> {
        nav.pos_e_m + nav.att_be * self.lever_arm_b_m
    }

    /// The noise covariance, ECEF, m^2.
    #[doc(alias = "R")]
    pub fn noise_cov(&self) -> Matrix3<f64> {
        let s = self.sigma_ned_m.map(|x| x.max(self.sigma_floor_m));
        ned_sigmas_to_ecef(self.at.lat_rad, self.at.lon_rad, &s)
    }

    /// The Jacobian blocks at a navigation state.
    #[doc(alias = "H")]
    pub fn jacobian(&self, nav: &NavState) -> Vec<(BlockId, DMatrix<f64>)> {
        let c = nav.att_be.to_rotation_matrix().into_inner();
        let cl = c * self.lever_arm_b_m;
        let mut out =
            vec![(BlockId::Position, dyn_mat(&Matrix3::identity())), (BlockId::Attitude, dyn_mat(&-skew(&cl)))];
        if self.lever_arm_block == LeverArmBlock::Estimated {
            out.push((BlockId::LeverArm, dyn_mat(&c)));
        }
        out
    }

    /// The antenna position predicted in a context, with the time offset: `r + C l - dt v_a + dt^2 a / 2`,
    /// ECEF, m
    /// (see the module doc for `l` and `dt`).
    pub fn predict_in(&self, ctx: &ModelContext<'_>) -> Result<Vector3<f64>, Error> {
        let (l, dt) = context_lever_and_offset(ctx, &self.lever_arm_b_m)?;
        let w = ctx.omega_ib_b_radps();
        let nav = ctx.nav;
        Ok(nav.pos_e_m + nav.att_be * l - antenna_velocity(nav, &l, &w).v_a * dt
            + ctx.acceleration_e_mps2() * (0.5 * dt * dt))
    }

    /// The linearised measurement in a context (the [`crate::MeasurementModel`] path): columns for the
    /// layout's blocks, time offset and lever arm from [`ModelContext::aux`].
    pub(crate) fn measurement_in(&self, ctx: &ModelContext<'_>) -> Result<Measurement, Error> {
        let nav = ctx.nav;
        check_nav(nav)?;
        let (l, dt) = context_lever_and_offset(ctx, &self.lever_arm_b_m)?;
        let w = ctx.omega_ib_b_radps();
        finite3("angular rate", &w)?;
        let c = nav.att_be.to_rotation_matrix().into_inner();
        let av = antenna_velocity(nav, &l, &w);
        let a = ctx.acceleration_e_mps2();
        let f = ctx.f_ib_b_mps2();
        finite3("specific force", &f)?;
        let h2 = 0.5 * dt * dt;
        let dz = nav.pos_e_m + c * l - av.v_a * dt + a * h2 - self.pos_e_m;
        let wie = skew(&earth::omega_ie_e());
        let mut cols = Columns::new(ctx.layout, 3);
        // The second-order term through a: d a / dr = G, dv = -2 [w_ie x], dpsi = -[(C f) x], df = C.
        cols.add(BlockId::Position, dyn_mat(&Matrix3::identity()));
        cols.add(BlockId::Attitude, dyn_mat(&(-skew(&(c * l)) - av.d_att * dt - skew(&(c * f)) * h2)));
        if dt != 0.0 {
            cols.add(BlockId::Position, dyn_mat(&(ins_kf::gravity_gradient(&nav.pos_e_m) * h2)));
            cols.add(BlockId::Velocity, dyn_mat(&(-Matrix3::identity() * dt - wie * (2.0 * h2))));
            cols.sensors(ins_kf::Coupling::Gyro, &dyn_mat(&(-av.d_rate * dt)), &w);
            cols.sensors(ins_kf::Coupling::Accel, &dyn_mat(&(c * h2)), &f);
        }
        cols.add(BlockId::LeverArm, dyn_mat(&(c - av.d_lever * dt)));
        cols.add(BlockId::TimeOffset, dyn_mat(&(-av.v_a + a * dt)));
        finite_measurement(Measurement {
            label: "gnss-pos",
            innovation: DVector::from_column_slice(dz.as_slice()),
            jacobian: cols.finish(),
            noise_cov: dyn_mat(&self.noise_cov()),
        })
    }

    /// The linearised measurement (innovation = predicted minus measured).
    pub fn measurement(&self, nav: &NavState) -> Result<Measurement, Error> {
        check_nav(nav)?;
        let dz = self.predict(nav) - self.pos_e_m;
        finite_measurement(Measurement {
            label: "gnss-pos",
            innovation: DVector::from_column_slice(dz.as_slice()),
            jacobian: self.jacobian(nav),
            noise_cov: dyn_mat(&self.noise_cov()),
        })
    }
}

/// A GNSS antenna velocity as a measurement of the INS velocity (3 rows, ECEF), with the lever-arm
/// rotation term.
///
/// Noise: per-axis NED sigmas raised to the floor ([`GnssVelocity::DEFAULT_SIGMA_FLOOR_MPS`] = 2 cm/s, the
/// level of Doppler velocity from a good receiver), rotated to ECEF at the navigation state's position.
#[derive(Clone, Debug, PartialEq)]
pub struct GnssVelocity {
    vel_e_mps: Vector3<f64>,
    sigma_ned_mps: Vector3<f64>,
    sigma_floor_mps: f64,
    lever_arm_b_m: Vector3<f64>,
    omega_ib_b_radps: Vector3<f64>,
    lever_arm_block: LeverArmBlock,
    gyro_blocks: GyroBlocks,
    latency_s: f64,
}

impl GnssVelocity {
    /// The default sigma floor, m/s.
    pub const DEFAULT_SIGMA_FLOOR_MPS: f64 = 0.02;

    /// An ECEF antenna velocity (m/s) with per-axis NED sigmas (m/s), the current lever-arm estimate (body,
    /// m) and the compensated body angular rate at the fix epoch (rad/s).
    pub fn new(
        vel_e_mps: Vector3<f64>,
        sigma_ned_mps: Vector3<f64>,
        lever_arm_b_m: Vector3<f64>,
        omega_ib_b_radps: Vector3<f64>,
    ) -> Result<Self, Error> {
        finite3("fix velocity", &vel_e_mps)?;
        for s in sigma_ned_mps.iter() {
            positive("fix NED velocity sigma", *s)?;
        }
        finite3("lever arm", &lever_arm_b_m)?;
        finite3("angular rate", &omega_ib_b_radps)?;
        Ok(Self {
            vel_e_mps,
            sigma_ned_mps,
            sigma_floor_mps: Self::DEFAULT_SIGMA_FLOOR_MPS,
            lever_arm_b_m,
            omega_ib_b_radps,
            lever_arm_block: LeverArmBlock::Fixed,
            gyro_blocks: GyroBlocks::None,
            latency_s: 0.0,
        })
    }

    /// The receiver's velocity latency against its own positions, s: the velocity tagged `t` is the
    /// antenna's at GNSS time `t - latency_s` (a receiver that derives its velocity from the last epoch
    /// interval reports it half an interval late). Used in a context only ([`crate::MeasurementModel`]),
    /// where it adds to the IMU-to-GNSS time offset: `h = v_a - (dt + latency_s) a`. The time-offset
    /// column stays `-a`; the latency itself is a fixed, known value (measure it with the position fixes).
    pub fn with_latency_s(mut self, latency_s: f64) -> Result<Self, Error> {
        let l = finite("velocity latency [s]", latency_s)?;
        if l.abs() > 10.0 {
            return Err(Error::OutOfRange {
                quantity: "velocity latency [s]",
                value: l,
                reason: "must be within 10 s",
            });
        }
        self.latency_s = l;
        Ok(self)
    }

    /// The velocity latency the model holds, s (see [`Self::with_latency_s`]).
    pub fn latency_s(&self) -> f64 {
        self.latency_s
    }

    /// A NED antenna velocity at a geodetic position (the fix's), rotated to ECEF; otherwise as [`Self::new`].
    pub fn from_ned(
        vel_ned_mps: Vector3<f64>,
        at: &Geodetic,
        sigma_ned_mps: Vector3<f64>,
        lever_arm_b_m: Vector3<f64>,
        omega_ib_b_radps: Vector3<f64>,
    ) -> Result<Self, Error> {
        finite("fix latitude", at.lat_rad)?;
        finite("fix longitude", at.lon_rad)?;
        let v = earth::c_ne(at.lat_rad, at.lon_rad) * vel_ned_mps;
        Self::new(v, sigma_ned_mps, lever_arm_b_m, omega_ib_b_radps)
    }

    /// Set the sigma floor, m/s (must be positive).
    pub fn with_sigma_floor_mps(mut self, sigma_floor_mps: f64) -> Result<Self, Error> {
        self.sigma_floor_mps = positive("sigma floor", sigma_floor_mps)?;
        Ok(self)
    }

    /// Emit lever-arm columns or not.
    pub fn with_lever_arm_block(mut self, block: LeverArmBlock) -> Self {
        self.lever_arm_block = block;
        self
    }

    /// Replace the compensated angular rate, rad/s (body).
    pub fn with_rate_radps(mut self, omega_ib_b_radps: Vector3<f64>) -> Result<Self, Error> {
        finite3("angular rate", &omega_ib_b_radps)?;
        self.omega_ib_b_radps = omega_ib_b_radps;
        Ok(self)
    }

    /// Replace the lever-arm estimate (body, IMU to antenna, m).
    pub fn with_lever_arm_b_m(mut self, lever_arm_b_m: Vector3<f64>) -> Result<Self, Error> {
        finite3("lever arm", &lever_arm_b_m)?;
        self.lever_arm_b_m = lever_arm_b_m;
        Ok(self)
    }

    /// Emit gyro-error columns (the rotation term depends on the rate).
    pub fn with_gyro_blocks(mut self, blocks: GyroBlocks) -> Self {
        self.gyro_blocks = blocks;
        self
    }

    /// The measured antenna velocity, ECEF, m/s.
    pub fn measured_e_mps(&self) -> Vector3<f64> {
        self.vel_e_mps
    }

    /// The lever-arm value the model holds (body, IMU to antenna, m).
    pub fn lever_arm_b_m(&self) -> Vector3<f64> {
        self.lever_arm_b_m
    }

    /// The antenna velocity predicted from a navigation state, ECEF, m/s.
    pub fn predict(&self, nav: &NavState) -> Vector3<f64> {
        nav.point_velocity_e_mps(&self.lever_arm_b_m, &self.omega_ib_b_radps)
    }

    /// The noise covariance at a navigation state's position, ECEF, (m/s)^2.
    #[doc(alias = "R")]
    pub fn noise_cov(&self, nav: &NavState) -> Matrix3<f64> {
        let g = nav.geodetic();
        let s = self.sigma_ned_mps.map(|x| x.max(self.sigma_floor_mps));
        ned_sigmas_to_ecef(g.lat_rad, g.lon_rad, &s)
    }

    /// The Jacobian blocks at a navigation state.
    #[doc(alias = "H")]
    pub fn jacobian(&self, nav: &NavState) -> Vec<(BlockId, DMatrix<f64>)> {
        let c = nav.att_be.to_rotation_matrix().into_inner();
        let l = self.lever_arm_b_m;
        let w = self.omega_ib_b_radps;
        let wie = skew(&earth::omega_ie_e());
        let h_att = -skew(&(c * w.cross(&l))) + wie * skew(&(c * l));
        let mut out = vec![(BlockId::Velocity, dyn_mat(&Matrix3::identity())), (BlockId::Attitude, dyn_mat(&h_att))];
        if self.lever_arm_block == LeverArmBlock::Estimated {
            out.push((BlockId::LeverArm, dyn_mat(&(c * skew(&w) - wie * c))));
        }
        self.gyro_blocks.push(&mut out, dyn_mat(&(-c * skew(&l))), w.z);
        out
    }

    /// The antenna velocity predicted in a context, with the time offset: `v_a - dt a`, ECEF, m/s (see the
    /// module doc).
    pub fn predict_in(&self, ctx: &ModelContext<'_>) -> Result<Vector3<f64>, Error> {
        let (l, dt) = context_lever_and_offset(ctx, &self.lever_arm_b_m)?;
        let dt = dt + self.latency_s;
        let w = ctx.omega_ib_b_radps();
        Ok(antenna_velocity(ctx.nav, &l, &w).v_a - ctx.acceleration_e_mps2() * dt)
    }

    /// The linearised measurement in a context (the [`crate::MeasurementModel`] path).
    pub(crate) fn measurement_in(&self, ctx: &ModelContext<'_>) -> Result<Measurement, Error> {
        let nav = ctx.nav;
        check_nav(nav)?;
        let (l, dt) = context_lever_and_offset(ctx, &self.lever_arm_b_m)?;
        // The fix is the antenna's at IMU time `t - dt - latency`.
        let dt = dt + self.latency_s;
        let w = ctx.omega_ib_b_radps();
        let f = ctx.f_ib_b_mps2();
        finite3("angular rate", &w)?;
        finite3("specific force", &f)?;
        let c = nav.att_be.to_rotation_matrix().into_inner();
        let av = antenna_velocity(nav, &l, &w);
        let a = ctx.acceleration_e_mps2();
        let dz = av.v_a - a * dt - self.vel_e_mps;
        let wie = skew(&earth::omega_ie_e());
        let mut cols = Columns::new(ctx.layout, 3);
        // d a / dv = -2 [w_ie x], d a / dpsi = -[(C f) x], d a / dr = G, d a / df = C.
        cols.add(BlockId::Velocity, dyn_mat(&(Matrix3::identity() + wie * (2.0 * dt))));
        cols.add(BlockId::Attitude, dyn_mat(&(av.d_att + skew(&(c * f)) * dt)));
        cols.add(BlockId::LeverArm, dyn_mat(&av.d_lever));
        cols.sensors(ins_kf::Coupling::Gyro, &dyn_mat(&av.d_rate), &w);
        if dt != 0.0 {
            cols.add(BlockId::Position, dyn_mat(&(-ins_kf::gravity_gradient(&nav.pos_e_m) * dt)));
            cols.sensors(ins_kf::Coupling::Accel, &dyn_mat(&(-c * dt)), &f);
        }
        cols.add(BlockId::TimeOffset, dyn_mat(&(-a)));
        finite_measurement(Measurement {
            label: "gnss-vel",
            innovation: DVector::from_column_slice(dz.as_slice()),
            jacobian: cols.finish(),
            noise_cov: dyn_mat(&self.noise_cov(nav)),
        })
    }

    /// The linearised measurement (innovation = predicted minus measured).
    pub fn measurement(&self, nav: &NavState) -> Result<Measurement, Error> {
        check_nav(nav)?;
        let dz = self.predict(nav) - self.vel_e_mps;
        finite_measurement(Measurement {
            label: "gnss-vel",
            innovation: DVector::from_column_slice(dz.as_slice()),
            jacobian: self.jacobian(nav),
            noise_cov: dyn_mat(&self.noise_cov(nav)),
        })
    }
}
