//! A user's barometer: a bias state block and a height measurement model, written against the public
//! traits only (`ins_kf::StateBlock`, `gnss_obs::MeasurementModel`).

use gnss_obs::{MeasurementModel, ModelContext};
use ins_core::earth;
use ins_kf::{BlockId, CorrectionTarget, Measurement, StateBlock};
use nalgebra::{DMatrix, DVector, RowVector3};

/// The block's id and the key of its value in `AuxParams::user`.
pub const BARO_BIAS: &str = "baro-bias";

/// Barometric height bias, m: a Gauss-Markov process (sigma 5 m, 10 minutes: weather and temperature drift).
#[derive(Debug)]
pub struct BaroBias;

impl BaroBias {
    const SIGMA_M: f64 = 5.0;
    const TAU_S: f64 = 600.0;
}

impl StateBlock for BaroBias {
    fn id(&self) -> BlockId {
        BlockId::User(BARO_BIAS)
    }
    fn dim(&self) -> usize {
        1
    }
    fn prior_sigma(&self) -> Vec<f64> {
        vec![Self::SIGMA_M]
    }
    fn correlation_time_s(&self) -> Option<f64> {
        Some(Self::TAU_S)
    }
    fn noise_psd(&self) -> Vec<f64> {
        vec![2.0 * Self::SIGMA_M * Self::SIGMA_M / Self::TAU_S]
    }
    fn apply_correction(&self, dx: &[f64], t: &mut CorrectionTarget<'_>) -> Result<(), ins_kf::Error> {
        // The estimate held in AuxParams; its error is estimate minus truth, so the correction subtracts.
        t.aux.user.entry(BARO_BIAS).or_insert_with(|| vec![0.0])[0] -= dx[0];
        Ok(())
    }
}

/// Which Jacobian the model gives (a deliberately broken one for the kit to catch).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Jacobian {
    /// `dh/dr` along the ellipsoid normal (geodetic up): right.
    Geodetic,
    /// `dh/dr` along the geocentric radius: wrong by up to 0.19 deg of direction at 45 deg latitude.
    GeocentricBroken,
}

/// A barometric height: `z = h(r) + b + v` with `h` the ellipsoidal height of the IMU, `b` the baro bias.
#[derive(Clone, Debug)]
pub struct BaroHeight {
    /// Measured height, m.
    pub height_m: f64,
    /// Noise sigma, m.
    pub sigma_m: f64,
    /// Which Jacobian.
    pub jacobian: Jacobian,
}

impl MeasurementModel for BaroHeight {
    fn label(&self) -> &'static str {
        "baro"
    }
    fn measurement(&self, ctx: &ModelContext<'_>) -> Result<Measurement, gnss_obs::Error> {
        let g = ctx.nav.geodetic();
        // The bias estimate from the context (zero if the layout does not estimate it).
        let b = if ctx.has(BlockId::User(BARO_BIAS)) {
            ctx.aux.user.get(BARO_BIAS).and_then(|v| v.first().copied()).unwrap_or(0.0)
        } else {
            0.0
        };
        let up_e = match self.jacobian {
            Jacobian::Geodetic => -earth::c_ne(g.lat_rad, g.lon_rad).column(2).into_owned(),
            Jacobian::GeocentricBroken => ctx.nav.pos_e_m.normalize(),
        };
        let mut jacobian =
            vec![(BlockId::Position, DMatrix::from_row_slice(1, 3, RowVector3::from(up_e.transpose()).as_slice()))];
        if ctx.has(BlockId::User(BARO_BIAS)) {
            jacobian.push((BlockId::User(BARO_BIAS), DMatrix::from_element(1, 1, 1.0)));
        }
        Ok(Measurement {
            label: "baro",
            innovation: DVector::from_element(1, g.height_m + b - self.height_m),
            jacobian,
            noise_cov: DMatrix::from_element(1, 1, self.sigma_m * self.sigma_m),
        })
    }
}
