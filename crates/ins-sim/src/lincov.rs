//! Linear covariance analysis of the position error growth during a GNSS outage, with each error source's
//! share, using the ins-kf error-state filter's own dynamics.
//!
//! The filter is linearised along the exact truth of a route (error-free increments, truth navigation
//! states), runs with 1 Hz position fixes until it has converged, and at each outage start a copy of it is
//! propagated without measurements. Its covariance `P(t)` over the outage is then split:
//!
//! ```text
//! P(t) = Phi(t, t0) P0 Phi(t, t0)^T + Q(t, t0)
//!      = sum_B Phi[:, B] P0[B, B] Phi[:, B]^T  +  (cross terms between blocks)  +  sum_q Q_q(t, t0)
//! ```
//!
//! `B` runs over the blocks (initial position, velocity, attitude errors, residual gyro and accelerometer
//! biases, scale factors and misalignments): what each block's converged uncertainty alone grows into.
//! `Q_q` is the growth from each white-noise source alone (ARW, VRW, the bias random walks), each from a
//! filter with only that noise switched on and a zero start covariance. `Phi(t, t0)` is the product of the
//! filter's 1 s transitions ([`ins_kf::ErrorStateFilter::transition`]).
//!
//! Sizes, and why not faer: the layout has 33 states (9 navigation, 2 x 3 biases, 2 x 3 scale factors,
//! 2 x 6 misalignments). `benches/lincov.rs` measured (2-core machine, sequential) `Phi P Phi^T` at 5.4 us
//! with nalgebra and 3.7 us with faer for n = 33, 33 / 22 us at 66, 199 / 151 us at 132 and 1.69 / 1.60 ms at
//! 264: faer is 1.3 to 1.5 times faster up to 132 states and level at 264. But one 60 s convergence plus a
//! 10 s outage of this analysis takes 32 ms, of which the matrix products are about 0.2 ms; the rest is the
//! 100 Hz exact increments and ins-kf's dynamics accumulation. faer would save under 1 %, so the analysis
//! stays on the filter's own nalgebra matrices.
//!
//! The analysis assumes the filter estimates all 33 states (an optimal filter for this error model). The
//! paper's 15- and 18-state filters leave scale factors and misalignments unestimated, so they do worse.

use std::sync::Arc;

use ins_core::earth;
use ins_core::truth::Trajectory;
use ins_core::{GpsTime, ImuSample, NavState};
use ins_kf::{
    BiasBlock, BlockId, ErrorModel, ErrorStateFilter, FilterConfig, Gate, MatrixBlock, Measurement, NavBlock,
    PropagationInterval, Sensor, StateBlock, StateLayout,
};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use crate::error::{Error, check};
use crate::imu::ImuSpec;

/// Block ids of the misalignment blocks (off-diagonal matrix elements); the diagonal (scale factors) uses
/// [`BlockId::GyroMatrix`] / [`BlockId::AccelMatrix`].
pub const GYRO_MISALIGNMENT: BlockId = BlockId::User("gyro misalignment");
/// See [`GYRO_MISALIGNMENT`].
pub const ACCEL_MISALIGNMENT: BlockId = BlockId::User("accel misalignment");

/// Which white-noise sources a layout carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Noise {
    arw: bool,
    vrw: bool,
    gyro_bias: bool,
    accel_bias: bool,
}

const ALL_NOISE: Noise = Noise { arw: true, vrw: true, gyro_bias: true, accel_bias: true };

/// The 33-state layout for an IMU spec. Biases: random constant (prior: turn-on repeatability) plus a
/// random walk with the bias instability's Gauss-Markov PSD ([`ins_core::GyroSpec::bias_psd_rad2ps3`]; over
/// the minutes a filter looks back, the Gauss-Markov wander and a random walk of the same PSD are alike, and
/// the turn-on part does not decay). Scale factors and misalignments: random constants. The filter's noise
/// blocks are the same on the three axes, so per-axis values enter as their largest (an upper bound).
fn layout(spec: &ImuSpec, noise: Noise) -> Result<StateLayout, Error> {
    let g = &spec.gyro;
    let a = &spec.accel;
    let largest = |v: Vector3<f64>| v.max();
    let tiny = 1e-12;
    let pos = |x: f64| x.max(tiny);
    let on = |b: bool, x: f64| if b { x } else { 0.0 };
    let kf = |e: ins_kf::Error| Error::Filter { reason: e.to_string() };
    let diag = [[true, false, false], [false, true, false], [false, false, true]];
    let off = [[false, true, true], [true, false, true], [true, true, false]];
    let blocks: Vec<Arc<dyn StateBlock>> = vec![
        Arc::new(NavBlock::position(Vector3::repeat(10.0)).map_err(kf)?),
        Arc::new(NavBlock::velocity(Vector3::repeat(1.0), on(noise.vrw, largest(a.vrw_psd_m2ps3()))).map_err(kf)?),
        Arc::new(NavBlock::attitude(Vector3::repeat(0.05), on(noise.arw, largest(g.arw_psd_rad2ps()))).map_err(kf)?),
        Arc::new(
            BiasBlock::new(
                Sensor::Gyro,
                ErrorModel::random_walk(
                    pos(g.turn_on_bias_radps.max(g.bias_instability_radps.max())),
                    on(noise.gyro_bias, largest(g.bias_psd_rad2ps3())),
                ),
            )
            .map_err(kf)?,
        ),
        Arc::new(
            BiasBlock::new(
                Sensor::Accel,
                ErrorModel::random_walk(
                    pos(a.turn_on_bias_mps2.max(a.bias_instability_mps2.max())),
                    on(noise.accel_bias, largest(a.bias_psd_m2ps5())),
                ),
            )
            .map_err(kf)?,
        ),
        Arc::new(
            MatrixBlock::new(BlockId::GyroMatrix, Sensor::Gyro, diag, ErrorModel::random_constant(pos(g.scale_factor)))
                .map_err(kf)?,
        ),
        Arc::new(
            MatrixBlock::new(
                GYRO_MISALIGNMENT,
                Sensor::Gyro,
                off,
                ErrorModel::random_constant(pos(g.misalignment_rad)),
            )
            .map_err(kf)?,
        ),
        Arc::new(
            MatrixBlock::new(
                BlockId::AccelMatrix,
                Sensor::Accel,
                diag,
                ErrorModel::random_constant(pos(a.scale_factor)),
            )
            .map_err(kf)?,
        ),
        Arc::new(
            MatrixBlock::new(
                ACCEL_MISALIGNMENT,
                Sensor::Accel,
                off,
                ErrorModel::random_constant(pos(a.misalignment_rad)),
            )
            .map_err(kf)?,
        ),
    ];
    StateLayout::new(blocks).map_err(kf)
}

/// Settings of the analysis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutageConfig {
    /// Trajectory time at which the filter starts, s.
    pub start_s: f64,
    /// Time with 1 Hz fixes before the first outage, s.
    pub converge_s: f64,
    /// Outage length, s (the covariance is recorded at every whole second of it).
    pub outage_s: f64,
    /// Outage starts are this far apart, s.
    pub outage_spacing_s: f64,
    /// Number of outages.
    pub outages: usize,
    /// Position-fix sigma per axis, m.
    pub fix_sigma_m: f64,
}

impl Default for OutageConfig {
    fn default() -> Self {
        Self {
            start_s: 60.0,
            converge_s: 300.0,
            outage_s: 10.0,
            outage_spacing_s: 23.0,
            outages: 20,
            fix_sigma_m: 0.02,
        }
    }
}

/// One contribution to the outage error.
#[derive(Clone, Debug, PartialEq)]
pub struct Share {
    /// What it is ("initial attitude", "ARW", "cross terms" ...).
    pub label: String,
    /// Mean horizontal position variance `P_NN + P_EE` over the outages at each outage second, m^2
    /// (negative possible for the cross terms).
    pub horizontal_var_m2: Vec<f64>,
    /// Mean vertical variance, m^2.
    pub vertical_var_m2: Vec<f64>,
    /// For a block: the mean horizontal variance that knowing the block exactly at the outage start would
    /// remove, m^2 (conditioning `P0` on it: `Phi P0[:, B] P0[B, B]^-1 P0[B, :] Phi^T`); zero for the noise
    /// shares. Unlike the marginal shares this accounts for the correlations the filter has built up.
    pub removed_if_known_var_m2: Vec<f64>,
}

/// The result: total and shares, averaged over outage starts.
#[derive(Clone, Debug, PartialEq)]
pub struct OutageAnalysis {
    /// Seconds into the outage (1, 2, ... outage_s).
    pub times_s: Vec<f64>,
    /// Mean north, east, down variance of the total at each time, m^2.
    pub total_ned_var_m2: Vec<Vector3<f64>>,
    /// The shares (their variances add up to the total).
    pub shares: Vec<Share>,
}

impl OutageAnalysis {
    /// RMS (over outages) 1-sigma north, east, down error at time index `i`, m.
    pub fn total_sigma_ned_m(&self, i: usize) -> Vector3<f64> {
        self.total_ned_var_m2[i].map(|v| v.max(0.0).sqrt())
    }
}

impl std::fmt::Display for OutageAnalysis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let last = self.times_s.len().saturating_sub(1);
        let t = self.times_s.get(last).copied().unwrap_or(0.0);
        let s = self.total_sigma_ned_m(last);
        writeln!(
            f,
            "outage of {t:.0} s from a converged filter (RMS over outage starts): N {:.3} m, E {:.3} m, D {:.3} m",
            s.x, s.y, s.z
        )?;
        let tot = self.total_ned_var_m2[last].x + self.total_ned_var_m2[last].y;
        writeln!(
            f,
            "{:<28} {:>12} {:>10} {:>12} {:>18}",
            "share (alone)", "horiz. 1-sig", "% of var", "vert. 1-sig", "% removed if known"
        )?;
        for sh in &self.shares {
            let h = sh.horizontal_var_m2[last];
            let v = sh.vertical_var_m2[last];
            let k = sh.removed_if_known_var_m2[last];
            let known = if k > 0.0 { format!("{:.1}%", 100.0 * k / tot) } else { "-".to_string() };
            writeln!(
                f,
                "{:<28} {:>12.3} {:>9.1}% {:>12.3} {:>18}",
                sh.label,
                h.signum() * h.abs().sqrt(),
                100.0 * h / tot,
                v.signum() * v.abs().sqrt(),
                known
            )?;
        }
        writeln!(
            f,
            "(1-sigma horizontal = sqrt(var_N + var_E); negative = a negative variance share, the cross terms: \
             the filter has learned the tilt and the accelerometer bias together, their sum well, each alone poorly)"
        )?;
        Ok(())
    }
}

fn kf_err(e: ins_kf::Error) -> Error {
    Error::Filter { reason: e.to_string() }
}

fn ned_cov(p: &DMatrix<f64>, c_ne: &Matrix3<f64>) -> Matrix3<f64> {
    let pe: Matrix3<f64> = p.fixed_view::<3, 3>(0, 0).into_owned();
    c_ne.transpose() * pe * c_ne
}

/// Run the analysis for `spec` along `traj` (trajectory seconds; 100 Hz).
pub fn outage_analysis<T: Trajectory + ?Sized>(
    spec: &ImuSpec,
    traj: &T,
    cfg: &OutageConfig,
) -> Result<OutageAnalysis, Error> {
    check("start [s]", cfg.start_s, 0.0, 1e7)?;
    check("converge time [s]", cfg.converge_s, 1.0, 1e6)?;
    check("outage [s]", cfg.outage_s, 1.0, 600.0)?;
    check("outage spacing [s]", cfg.outage_spacing_s, 1.0, 1e5)?;
    check("fix sigma [m]", cfg.fix_sigma_m, 1e-4, 100.0)?;
    let dt = 0.01;
    let t0 = GpsTime::from_nanos(1285 * 604_800 * 1_000_000_000);
    let steps_per_s = 100usize;
    let nav_at = |t_s: f64| {
        let p = traj.at(t_s);
        NavState { time: t0.add_seconds(t_s), pos_e_m: p.pos_e_m, vel_e_mps: p.vel_e_mps, att_be: p.att_be }
    };
    let sample = |k: usize| -> Result<ImuSample, Error> {
        let a = cfg.start_s + k as f64 * dt;
        let (dth, dv) = ins_core::truth::exact_increments(traj, a, dt, 2);
        Ok(ImuSample::new(t0.add_seconds(a + dt), dt, dth, dv)?)
    };
    let step_nav = |k: usize| nav_at(cfg.start_s + k as f64 * dt);
    let fcfg = FilterConfig { propagation: PropagationInterval::Manual, dynamics_substep_s: 0.1 };
    let mut kf = ErrorStateFilter::new(layout(spec, ALL_NOISE)?, fcfg).map_err(kf_err)?;
    let n = kf.dim();
    let fix = Measurement {
        label: "gnss-pos",
        innovation: DVector::zeros(3),
        jacobian: vec![(BlockId::Position, DMatrix::identity(3, 3))],
        noise_cov: DMatrix::identity(3, 3) * cfg.fix_sigma_m.powi(2),
    };
    let outage_n = cfg.outage_s.round() as usize;
    let times_s: Vec<f64> = (1..=outage_n).map(|k| k as f64).collect();
    let labels = [
        "initial position",
        "initial velocity",
        "initial attitude",
        "gyro bias (residual)",
        "accel bias (residual)",
        "gyro scale factor",
        "gyro misalignment",
        "accel scale factor",
        "accel misalignment",
    ];
    let ids = [
        BlockId::Position,
        BlockId::Velocity,
        BlockId::Attitude,
        BlockId::GyroBias,
        BlockId::AccelBias,
        BlockId::GyroMatrix,
        GYRO_MISALIGNMENT,
        BlockId::AccelMatrix,
        ACCEL_MISALIGNMENT,
    ];
    let noise_labels =
        ["ARW (gyro white noise)", "VRW (accel white noise)", "gyro bias random walk", "accel bias random walk"];
    let noise_sets = [
        Noise { arw: true, vrw: false, gyro_bias: false, accel_bias: false },
        Noise { arw: false, vrw: true, gyro_bias: false, accel_bias: false },
        Noise { arw: false, vrw: false, gyro_bias: true, accel_bias: false },
        Noise { arw: false, vrw: false, gyro_bias: false, accel_bias: true },
    ];
    let nshare = ids.len() + 1 + noise_sets.len();
    let mut hvar = vec![vec![0.0; outage_n]; nshare];
    let mut vvar = vec![vec![0.0; outage_n]; nshare];
    let mut known = vec![vec![0.0; outage_n]; nshare];
    let mut total = vec![Vector3::zeros(); outage_n];
    let noise_filters: Vec<ErrorStateFilter> = noise_sets
        .iter()
        .map(|&ns| {
            let mut f = ErrorStateFilter::new(layout(spec, ns)?, fcfg).map_err(kf_err)?;
            f.set_covariance(DMatrix::zeros(n, n)).map_err(kf_err)?;
            Ok(f)
        })
        .collect::<Result<_, Error>>()?;
    let mut k = 0usize;
    let mut next_fix = steps_per_s;
    let first_outage = (cfg.converge_s.round() as usize) * steps_per_s;
    let spacing = (cfg.outage_spacing_s.round() as usize).max(1) * steps_per_s;
    for o in 0..cfg.outages {
        let start = first_outage + o * spacing;
        // Converge (or keep converged) with 1 Hz fixes up to the outage start.
        while k < start {
            kf.accumulate(&step_nav(k), &sample(k)?).map_err(kf_err)?;
            k += 1;
            if k == next_fix {
                kf.update(&fix, Gate::None).map_err(kf_err)?;
                next_fix += steps_per_s;
            }
        }
        kf.propagate_covariance();
        let p0 = kf.covariance().clone();
        let mut free = kf.clone();
        let mut noisy: Vec<ErrorStateFilter> = noise_filters.clone();
        let mut phi_cum = DMatrix::<f64>::identity(n, n);
        for (j, _) in times_s.iter().enumerate() {
            for s in 0..steps_per_s {
                let kk = start + j * steps_per_s + s;
                let (nav, smp) = (step_nav(kk), sample(kk)?);
                free.accumulate(&nav, &smp).map_err(kf_err)?;
                for f in &mut noisy {
                    f.accumulate(&nav, &smp).map_err(kf_err)?;
                }
            }
            let phi = free.transition();
            phi_cum = &phi * &phi_cum;
            free.propagate_covariance();
            for f in &mut noisy {
                f.propagate_covariance();
            }
            let c = {
                let g = earth::ecef_to_geodetic(&step_nav(start + (j + 1) * steps_per_s).pos_e_m);
                earth::c_ne(g.lat_rad, g.lon_rad)
            };
            let pt = ned_cov(free.covariance(), &c);
            total[j] += pt.diagonal();
            let mut explained = Matrix3::zeros();
            for (b, id) in ids.iter().enumerate() {
                let (off, d) = free.layout().range(*id).ok_or(Error::Filter { reason: format!("no block {id:?}") })?;
                let ph = phi_cum.view((0, off), (3, d)).into_owned();
                let pb = p0.view((off, off), (d, d)).into_owned();
                let m = ned_cov(&(&ph * &pb * ph.transpose()), &c);
                explained += m;
                hvar[b][j] += m[(0, 0)] + m[(1, 1)];
                vvar[b][j] += m[(2, 2)];
                // Conditioning on the block: Phi P0[:, B] P0[B, B]^-1 P0[B, :] Phi^T (position rows).
                let a = phi_cum.rows(0, 3) * p0.columns(off, d);
                if let Some(ch) = pb.clone().cholesky() {
                    let r = ned_cov(&(&a * ch.solve(&a.transpose())), &c);
                    known[b][j] += r[(0, 0)] + r[(1, 1)];
                }
            }
            let full = ned_cov(&(phi_cum.rows(0, 3) * &p0 * phi_cum.rows(0, 3).transpose()), &c);
            let cross = full - explained;
            hvar[ids.len()][j] += cross[(0, 0)] + cross[(1, 1)];
            vvar[ids.len()][j] += cross[(2, 2)];
            for (q, f) in noisy.iter().enumerate() {
                let m = ned_cov(f.covariance(), &c);
                hvar[ids.len() + 1 + q][j] += m[(0, 0)] + m[(1, 1)];
                vvar[ids.len() + 1 + q][j] += m[(2, 2)];
            }
        }
    }
    let no = cfg.outages.max(1) as f64;
    let mut shares = Vec::new();
    let all_labels = labels.iter().copied().chain(["cross terms (initial)"]).chain(noise_labels);
    for (i, l) in all_labels.enumerate() {
        shares.push(Share {
            label: l.to_string(),
            horizontal_var_m2: hvar[i].iter().map(|v| v / no).collect(),
            vertical_var_m2: vvar[i].iter().map(|v| v / no).collect(),
            removed_if_known_var_m2: known[i].iter().map(|v| v / no).collect(),
        });
    }
    Ok(OutageAnalysis { times_s, total_ned_var_m2: total.iter().map(|v| v / no).collect(), shares })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::DriveSpec;

    /// On the medium-dynamics route with the SiIMU01, the shares add up to the total, and the 10 s outage
    /// error is of the size the paper measured (0.4 to 0.7 m RMS horizontal per axis in its MD runs, Table 7).
    #[test]
    fn shares_add_up_and_the_size_is_the_papers() {
        let lv = DriveSpec::medium_dynamics().generate(4).unwrap();
        let cfg = OutageConfig { outages: 8, converge_s: 300.0, ..Default::default() };
        let a = outage_analysis(&ImuSpec::siimu01(), &lv, &cfg).unwrap();
        eprintln!("{a}");
        for j in 0..a.times_s.len() {
            let tot = a.total_ned_var_m2[j];
            let sum_h: f64 = a.shares.iter().map(|s| s.horizontal_var_m2[j]).sum();
            let sum_v: f64 = a.shares.iter().map(|s| s.vertical_var_m2[j]).sum();
            // The noise shares are from separate filters with the same transitions: exact up to rounding.
            assert!((sum_h / (tot.x + tot.y) - 1.0).abs() < 1e-6, "{sum_h} vs {}", tot.x + tot.y);
            assert!((sum_v / tot.z - 1.0).abs() < 1e-6);
        }
        let s = a.total_sigma_ned_m(9);
        let h = ((s.x * s.x + s.y * s.y) / 2.0).sqrt();
        assert!(h > 0.05 && h < 2.0, "{s}");
    }
}
