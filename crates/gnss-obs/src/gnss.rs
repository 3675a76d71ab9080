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

use ins_core::{Geodetic, NavState, earth, skew};
use ins_kf::{BlockId, Measurement};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::blocks::{GyroBlocks, LeverArmBlock, dyn_mat, ned_sigmas_to_ecef};
use crate::error::{Error, check_nav, finite, finite_measurement, finite3, positive};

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
        })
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
        let cl = nav.att_be * self.lever_arm_b_m;
        nav.vel_e_mps + nav.att_be * self.omega_ib_b_radps.cross(&self.lever_arm_b_m) - earth::omega_ie_e().cross(&cl)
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
