//! The one interface every measurement model has: [`MeasurementModel`], evaluated in a [`ModelContext`].
//!
//! A navigator applies any model through this trait: it builds the context at the epoch (the INS state,
//! the IMU compensation and the raw rates, the estimated parameters, the filter's current layout), asks the
//! model for its linearised [`Measurement`], and hands that to the filter. The model decides from
//! [`ModelContext::layout`] which error-state blocks get Jacobian columns: a block that is not a filter state
//! gets none, a block that is gets its analytic columns. No per-call "which blocks" switches.
//!
//! Everything the model reads that an error state can perturb comes from the context, never from a copy made
//! when the model was built: the navigation state, the compensated rate and specific force
//! (recomputed from the raw sensor output through [`ModelContext::compensation`]), and the parameter
//! estimates in [`ModelContext::aux`] (the antenna lever arm when it is a state:
//! [`ModelContext::antenna_lever_arm_b_m`]). That is what lets a checker perturb the error state through the
//! real closed-loop correction and compare the change of the innovation with the Jacobian
//! (`dz(x_hat + dx) - dz(x_hat) = H dx` to first order).

use ins_core::{ImuCompensation, NavState};
use ins_kf::{AuxParams, BlockId, Measurement, StateLayout};
use nalgebra::Vector3;

use crate::Error;
use crate::blocks::{GyroBlocks, LeverArmBlock};

/// What a measurement model sees of the navigator at one epoch.
#[derive(Clone, Copy, Debug)]
pub struct ModelContext<'a> {
    /// The INS state at the measurement epoch (IMU point; ECEF, `C_b^e`).
    pub nav: &'a NavState,
    /// The IMU compensation in force (biases, scale and misalignment estimates).
    pub compensation: &'a ImuCompensation,
    /// The raw (uncompensated) body angular rate at the epoch, rad/s, body FRD.
    pub raw_omega_ib_b_radps: Vector3<f64>,
    /// The raw (uncompensated) body specific force at the epoch, m/s^2, body FRD.
    pub raw_f_ib_b_mps2: Vector3<f64>,
    /// The estimated parameters (lever arm, odometer scale, time offset, user blocks).
    pub aux: &'a AuxParams,
    /// The filter's current state layout: the blocks a model may emit Jacobian columns for.
    pub layout: &'a StateLayout,
}

impl ModelContext<'_> {
    /// The compensated angular rate `w_hat_ib^b`, rad/s (body): the compensation applied to the raw rate.
    pub fn omega_ib_b_radps(&self) -> Vector3<f64> {
        self.compensation.rate_radps(&self.raw_omega_ib_b_radps)
    }

    /// The compensated specific force `f_hat_ib^b`, m/s^2 (body).
    pub fn f_ib_b_mps2(&self) -> Vector3<f64> {
        self.compensation.specific_force_mps2(&self.raw_f_ib_b_mps2)
    }

    /// Whether the layout holds a block.
    pub fn has(&self, id: BlockId) -> bool {
        self.layout.contains(id)
    }

    /// The gyro-error columns the layout asks for.
    pub fn gyro_blocks(&self) -> GyroBlocks {
        match (self.has(BlockId::GyroBias), self.has(BlockId::GyroZColumn)) {
            (true, true) => GyroBlocks::BiasAndZColumn,
            (true, false) => GyroBlocks::Bias,
            _ => GyroBlocks::None,
        }
    }

    /// Whether the antenna lever arm is a filter state.
    pub fn lever_arm_block(&self) -> LeverArmBlock {
        if self.has(BlockId::LeverArm) { LeverArmBlock::Estimated } else { LeverArmBlock::Fixed }
    }

    /// The antenna lever-arm estimate to use (body, m): the filter's, [`AuxParams::lever_arm_b_m`], when the
    /// lever arm is a state (the closed loop corrects it there), else the model's own fixed value.
    pub fn antenna_lever_arm_b_m(&self, fixed_b_m: Vector3<f64>) -> Vector3<f64> {
        if self.has(BlockId::LeverArm) { self.aux.lever_arm_b_m } else { fixed_b_m }
    }

    /// The ECEF acceleration of the IMU, m/s^2: the navigation equation `a = C_b^e f + g(r) - 2 w_ie x v`
    /// (Groves 2nd ed. eq. 5.36) with the compensated specific force, so it moves with the attitude,
    /// position, velocity and accelerometer estimates like everything else the models read.
    pub fn acceleration_e_mps2(&self) -> Vector3<f64> {
        self.nav.acceleration_e_mps2(&self.f_ib_b_mps2())
    }
}

/// A measurement model: anything that can give a linearised [`Measurement`] at an epoch.
///
/// Contract (checked for the workspace's models by the Jacobian tests, and by the testing kit for yours):
/// - the innovation is predicted minus measured, `dz = h(x_hat) - z`;
/// - `H` is `d dz / d dx` with the error state *estimate minus truth* and the closed-loop correction
///   subtracting `dx`;
/// - columns only for blocks in [`ModelContext::layout`];
/// - an `Err` applies nothing; non-finite inputs are errors, never NaN rows.
pub trait MeasurementModel: std::fmt::Debug + Send + Sync {
    /// A short name for counters and reports (`"gnss-pos"`, `"wheel"`, ...).
    fn label(&self) -> &'static str;

    /// The linearised measurement at the context's estimate.
    fn measurement(&self, ctx: &ModelContext<'_>) -> Result<Measurement, Error>;
}

impl MeasurementModel for crate::GnssPosition {
    fn label(&self) -> &'static str {
        "gnss-pos"
    }
    fn measurement(&self, ctx: &ModelContext<'_>) -> Result<Measurement, Error> {
        self.measurement_in(ctx)
    }
}

impl MeasurementModel for crate::GnssVelocity {
    fn label(&self) -> &'static str {
        "gnss-vel"
    }
    fn measurement(&self, ctx: &ModelContext<'_>) -> Result<Measurement, Error> {
        self.measurement_in(ctx)
    }
}

impl MeasurementModel for crate::WheelSpeed {
    fn label(&self) -> &'static str {
        "wheel"
    }
    fn measurement(&self, ctx: &ModelContext<'_>) -> Result<Measurement, Error> {
        self.measurement_in(ctx)
    }
}

impl MeasurementModel for crate::Nhc {
    fn label(&self) -> &'static str {
        "nhc"
    }
    fn measurement(&self, ctx: &ModelContext<'_>) -> Result<Measurement, Error> {
        self.measurement_in(ctx)
    }
}

impl MeasurementModel for crate::Zupt {
    fn label(&self) -> &'static str {
        "zupt"
    }
    fn measurement(&self, ctx: &ModelContext<'_>) -> Result<Measurement, Error> {
        crate::Zupt::measurement(self, ctx.nav)
    }
}

impl MeasurementModel for crate::Zaru {
    fn label(&self) -> &'static str {
        "zaru"
    }
    fn measurement(&self, ctx: &ModelContext<'_>) -> Result<Measurement, Error> {
        self.measurement_in(ctx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ins_core::{Euler, Geodetic, GpsTime};
    use ins_kf::{ErrorModel, LayoutConfig, StateSet};

    fn layout(set: StateSet) -> StateLayout {
        let lc = LayoutConfig::new(1.0, 0.1, Vector3::repeat(0.01), 1e-8, 1e-6)
            .expect("a valid layout configuration")
            .with_biases(ErrorModel::random_constant(1e-4), ErrorModel::random_constant(1e-2))
            .with_gyro_z_column(ErrorModel::random_constant(1e-3))
            .with_scale_factors(ErrorModel::random_constant(1e-3), ErrorModel::random_constant(1e-3));
        StateLayout::standard(set, &lc).unwrap()
    }

    #[test]
    fn the_layout_decides_the_columns_and_the_compensation_the_rate() {
        let here = Geodetic::from_degrees(44.2, -76.5, 90.0);
        let t = GpsTime::from_week_sow(1485, 1000.0).unwrap();
        let nav = NavState::from_geodetic(t, &here, &Vector3::new(10.0, 1.0, 0.0), &Euler::new(0.0, 0.0, 0.3));
        let mut comp = ImuCompensation::default();
        comp.gyro_bias_radps = Vector3::new(0.0, 0.0, 0.01);
        comp.refresh().unwrap();
        let aux = AuxParams::default();
        let wheel = crate::WheelSpeed::new(10.0, 0.05, Vector3::new(-1.0, 0.5, 1.0), Vector3::zeros()).unwrap();
        let l9 = layout(StateSet::Nav9);
        let l18 = layout(StateSet::ZColumn18);
        let raw = Vector3::new(0.0, 0.0, 0.21);
        let ctx = |l| ModelContext {
            nav: &nav,
            compensation: &comp,
            raw_omega_ib_b_radps: raw,
            raw_f_ib_b_mps2: Vector3::zeros(),
            aux: &aux,
            layout: l,
        };
        let m9 = MeasurementModel::measurement(&wheel, &ctx(&l9)).unwrap();
        let m18 = MeasurementModel::measurement(&wheel, &ctx(&l18)).unwrap();
        let ids = |m: &Measurement| m.jacobian.iter().map(|(id, _)| *id).collect::<Vec<_>>();
        assert_eq!(ids(&m9), vec![BlockId::Velocity, BlockId::Attitude]);
        assert_eq!(ids(&m18), vec![BlockId::Velocity, BlockId::Attitude, BlockId::GyroBias, BlockId::GyroZColumn]);
        // The model used the compensated rate 0.2 rad/s (raw 0.21 minus the 0.01 bias), not the raw one:
        // the yaw-rate term moves a point 0.5 m right of the IMU by -0.5 * w_z along x.
        let direct = wheel.clone().with_rate_radps(Vector3::new(0.0, 0.0, 0.2)).unwrap().measurement(&nav).unwrap();
        assert!((direct.innovation[0] - m9.innovation[0]).abs() < 1e-12);
        let raw_used = wheel.with_rate_radps(raw).unwrap().measurement(&nav).unwrap();
        assert!((raw_used.innovation[0] - m9.innovation[0]).abs() > 4e-3);
        assert_eq!(MeasurementModel::label(&crate::Zupt::new(0.01).unwrap()), "zupt");
    }
}
