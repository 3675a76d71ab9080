//! Receiver displacement from time-differenced carrier phase (TDCP) of all tracked satellites: an
//! independent, centimetre-level reference of how far the antenna moved over an interval.
//!
//! For satellite `j` tracked without a slip over `t1 < t2`, the single time difference of the carrier range
//! (`Phi = s * lambda * phase`, `s` from [`PhaseSign`](crate::PhaseSign), the ambiguity cancels) is
//!
//! ```text
//! dPhi_j = [rho_j(t2, r1 + dr) - rho_j(t1, r1)] + c d(dt_r) - c [dt_s_j(t2) - dt_s_j(t1)] + noise
//! ```
//!
//! with `rho` the geometric range of [`geometric_range`] (satellite state per [`SatStateEpoch`](crate::SatStateEpoch), Earth
//! rotation during the light time), `r1` the antenna position at `t1` (ECEF, m, known to metres: an error
//! `e` in it moves the result by about `e` times the line-of-sight rotation, 2e-4 rad/s, i.e. 0.2 mm per
//! metre per second), `dr` the antenna displacement (ECEF, m) and `c d(dt_r)` the receiver clock change, m.
//! The four unknowns are solved by weighted Gauss-Newton least squares, `rho(t2)` re-evaluated at
//! `r1 + dr` every iteration, starting from the caller's guess of the position at `t2`. Ionosphere and
//! troposphere change by millimetres over seconds and are neglected.
//!
//! Weights: each phase has `sigma = max(reported sigma * lambda, floor / sin(elevation))` (as in
//! [`crate::tdcp`]); a time difference has variance `sigma(t1)^2 + sigma(t2)^2`.
//!
//! Screening, every exclusion recorded ([`Exclusion`]): satellites not tracked at both epochs, not in
//! [`TdcpConfig::selected`], of another system ([`TdcpConfig::systems`]), with a lock reset ([`lock_continuous`](crate::lock_continuous)) or below the elevation mask are left
//! out before the solve; after it, the satellite with the largest normalised residual
//! `|v_j| / (sigma_j sqrt(1 - h_jj))` (`h_jj` the leverage) is excluded while that exceeds
//! [`DisplacementOptions::outlier_sigmas`] and `|v_j|` exceeds [`DisplacementOptions::outlier_floor_m`],
//! and the solve is repeated. At least [`DisplacementOptions::min_satellites`] (default 5: 4 unknowns and
//! one redundancy, without which an outlier cannot even be detected) must remain, else
//! [`Error::TooFewSatellites`]. With one redundancy an outlier is detected but not identified (all normalised
//! residuals are equal), so the solve fails rather than returning a wrong answer.
//!
//! Accuracy (the tests `displacement_sim` and `displacement_kingston`): simulated, 3 mm phase noise, 8
//! satellites: 8 mm 3-D RMS per second, 5 mm over a chained 10 s (the intermediate epochs' noise cancels in
//! the sum). Kingston 2008 (NovAtel OEM4 L1, downtown, 7 satellites on average): at rest, where the truth is
//! zero, 3.8 / 2.1 / 6.2 mm RMS N / E / U per second and 16 / 13 / 20 mm over 10 s (8 / 10 / 13 mm where the
//! satellite clocks are known: the unmodelled satellite clock drift limits it); moving, the TDCP chain
//! agrees with a direct 10-s solve to 14 mm (horizontal median), while the INSPVA reference disagrees with
//! itself (velocity integral against positions) by more than with TDCP.
//!
//! ## Example
//! A receiver that moved 1 m east in a second with a 30 m receiver clock jump, six satellites, NovAtel ADR:
//! ```
//! use gnss_obs::displacement::displacement;
//! use gnss_obs::tdcp::{geometric_range, ObsEpoch, SatObs, TdcpConfig};
//! use gnss_obs::{PhaseSign, SatStateEpoch, SvId};
//! use ins_core::{earth, Geodetic, GpsTime};
//! use nalgebra::Vector3;
//!
//! let g = Geodetic::from_degrees(44.23, -76.47, 80.0);
//! let r1 = earth::geodetic_to_ecef(&g);
//! let c_ne = earth::c_ne(g.lat_rad, g.lon_rad);
//! let east = c_ne.column(1).into_owned();
//! let r2 = r1 + east;
//! // six satellites 20 000 km away, spread in azimuth, 30-80 deg elevation
//! let sats: Vec<Vector3<f64>> = (0..6)
//!     .map(|k| {
//!         let (az, el) = (k as f64 * 1.05, (30.0 + 10.0 * k as f64).to_radians());
//!         let ned = Vector3::new(az.cos() * el.cos(), az.sin() * el.cos(), -el.sin());
//!         r1 + c_ne * ned * 2.0e7
//!     })
//!     .collect();
//! let lambda_m = gnss_obs::SPEED_OF_LIGHT_MPS / 1575.42e6;
//! let t1 = GpsTime::from_week_sow(1485, 152143.0)?;
//! let epoch = |t: GpsTime, r: &Vector3<f64>, clock_m: f64, lock_s: f64| ObsEpoch {
//!     time: t,
//!     sats: sats.iter().enumerate().map(|(i, s)| {
//!         let rho = geometric_range(s, &Vector3::zeros(), r, SatStateEpoch::TransmitTimeReceiveFrame).range_m;
//!         SatObs { sv: SvId::gps(i as u8 + 1).expect("PRN 1 to 6"), phase_cycles: -(rho + clock_m) / lambda_m + 1e4, phase_sigma_cycles: 0.01,
//!                  wavelength_m: lambda_m, cn0_dbhz: 45.0, lock_time_s: lock_s,
//!                  sat_pos_e_m: *s, sat_vel_e_mps: Vector3::zeros(), sat_clock_s: 0.0 }
//!     }).collect(),
//! };
//! let (e1, e2) = (epoch(t1, &r1, 0.0, 100.0), epoch(t1.add_seconds(1.0), &r2, 30.0, 101.0));
//! let cfg = TdcpConfig::new(PhaseSign::OppositeToRange, SatStateEpoch::TransmitTimeReceiveFrame);
//! // the guess for t2 can be metres off: Gauss-Newton converges from it
//! let d = displacement(&e1, &e2, &r1, &(r1 + Vector3::new(3.0, -2.0, 1.0)), &cfg)?;
//! assert!((d.dr_e_m - east).norm() < 1e-6);
//! assert!((d.clock_change_m - 30.0).abs() < 1e-6);
//! assert_eq!(d.satellites_used, 6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use nalgebra::{DVector, Matrix3, Matrix4, Vector3, Vector4};

use crate::SPEED_OF_LIGHT_MPS as C;
use crate::error::{Error, finite, finite3, positive};
use crate::sat::{Exclusion, ExclusionReason, SvId, geometric_range};
use crate::tdcp::{ObsEpoch, SatObs, TdcpConfig, check_epoch, screened_pairs};

/// Settings of the displacement solve beyond the shared [`TdcpConfig`] (phase sign, satellite-state
/// convention, elevation mask, sigma floor, lock tolerance, satellite selection).
#[derive(Clone, Debug, PartialEq)]
pub struct DisplacementOptions {
    /// Outlier threshold on the normalised residual `|v| / (sigma sqrt(1 - h))`, dimensionless (default 5).
    pub outlier_sigmas: f64,
    /// Residuals smaller than this are never outliers, m (default 0.02 m: below that a residual is within
    /// the multipath of a moving antenna, and well below a one-cycle L1 slip of 0.19 m). Zero disables it.
    pub outlier_floor_m: f64,
    /// Fewest satellites a solution may rest on (default 5; at least 4, the number of unknowns).
    pub min_satellites: usize,
    /// Gauss-Newton iterations per solve (default 4; the update after the second is below 1e-6 m for any
    /// guess within kilometres, the range curvature being `|dr|^2 / (2 rho)`).
    pub iterations: usize,
}

impl Default for DisplacementOptions {
    fn default() -> Self {
        Self { outlier_sigmas: 5.0, outlier_floor_m: 0.02, min_satellites: 5, iterations: 4 }
    }
}

impl DisplacementOptions {
    fn validate(&self) -> Result<(), Error> {
        positive("outlier threshold (sigmas)", self.outlier_sigmas)?;
        let f = finite("outlier floor", self.outlier_floor_m)?;
        if f < 0.0 {
            return Err(Error::OutOfRange { quantity: "outlier floor (m)", value: f, reason: "must be >= 0" });
        }
        if self.min_satellites < 4 {
            return Err(Error::OutOfRange {
                quantity: "minimum number of satellites",
                value: self.min_satellites as f64,
                reason: "at least 4 (three displacement components and the clock change)",
            });
        }
        if self.iterations == 0 {
            return Err(Error::OutOfRange { quantity: "Gauss-Newton iterations", value: 0.0, reason: "at least 1" });
        }
        Ok(())
    }
}

/// The antenna displacement over one interval.
#[derive(Clone, Debug, PartialEq)]
pub struct Displacement {
    /// Antenna displacement `r(t2) - r(t1)`, ECEF, m.
    pub dr_e_m: Vector3<f64>,
    /// Receiver clock change `c (dt_r(t2) - dt_r(t1))`, m.
    pub clock_change_m: f64,
    /// Root mean square of the post-fit residuals of the satellites used, m.
    pub residual_rms_m: f64,
    /// Number of satellites in the final solve.
    pub satellites_used: usize,
    /// The satellites used, by identifier.
    pub used: Vec<SvId>,
    /// Satellites left out, with reasons (outliers as [`ExclusionReason::Residual`], the residual being the
    /// post-fit residual, measured minus predicted, and the threshold the one it exceeded).
    pub excluded: Vec<Exclusion>,
    /// Formal covariance of `dr_e_m` from the a-priori phase sigmas (not scaled by the residuals), ECEF, m^2.
    pub cov_e_m2: Matrix3<f64>,
}

/// One satellite's single time difference.
struct Sd {
    sv: SvId,
    o2: SatObs,
    /// Measured minus the t1 range and the satellite clock change, m: `dPhi + c d(dt_s) + rho(t1)`.
    target_m: f64,
    var_m2: f64,
}

/// The displacement of the antenna over `epoch1 -> epoch2` with the defaults of [`DisplacementOptions`].
///
/// `r1_e_m` is the antenna position at `t1` (ECEF, m, metre-level accuracy suffices for centimetres over
/// tens of seconds), `r2_guess_e_m` a guess of it at `t2` (the Gauss-Newton start; the INS or a code fix).
/// Errors (nothing returned): non-finite or non-positive inputs, a duplicated satellite, `t2 <= t1`, a
/// wavelength changing between the epochs, a satellite closer than 1000 km or below the horizon, a
/// degenerate geometry, fewer than 5 usable satellites ([`Error::TooFewSatellites`]).
pub fn displacement(
    epoch1: &ObsEpoch,
    epoch2: &ObsEpoch,
    r1_e_m: &Vector3<f64>,
    r2_guess_e_m: &Vector3<f64>,
    cfg: &TdcpConfig,
) -> Result<Displacement, Error> {
    displacement_with(epoch1, epoch2, r1_e_m, r2_guess_e_m, cfg, &DisplacementOptions::default())
}

/// [`displacement`] with explicit [`DisplacementOptions`].
pub fn displacement_with(
    epoch1: &ObsEpoch,
    epoch2: &ObsEpoch,
    r1_e_m: &Vector3<f64>,
    r2_guess_e_m: &Vector3<f64>,
    cfg: &TdcpConfig,
    opts: &DisplacementOptions,
) -> Result<Displacement, Error> {
    cfg.validate()?;
    opts.validate()?;
    finite3("antenna position at t1", r1_e_m)?;
    finite3("antenna position guess at t2", r2_guess_e_m)?;
    check_epoch(epoch1)?;
    check_epoch(epoch2)?;
    let dt_s = epoch2.time - epoch1.time;
    if dt_s <= 0.0 {
        return Err(Error::OutOfRange { quantity: "interval t2 - t1 (s)", value: dt_s, reason: "must be positive" });
    }
    let mut excluded = Vec::new();
    let mut sds: Vec<Sd> = screened_pairs(epoch1, epoch2, r1_e_m, r2_guess_e_m, dt_s, cfg, &mut excluded)?
        .into_iter()
        .map(|p| Sd {
            sv: p.o2.sv,
            o2: *p.o2,
            target_m: p.d_phi_m + C * (p.o2.sat_clock_s - p.o1.sat_clock_s) + p.g1.range_m,
            var_m2: p.var_m2,
        })
        .collect();
    sds.sort_by_key(|s| s.sv);

    let mut dr = r2_guess_e_m - r1_e_m;
    loop {
        if sds.len() < opts.min_satellites {
            return Err(Error::TooFewSatellites { usable: sds.len(), excluded });
        }
        let sol = solve(&sds, r1_e_m, dr, cfg, opts)?;
        dr = sol.x.xyz();
        // the worst normalised residual
        let worst = (0..sds.len())
            .map(|j| {
                let s_v = (sds[j].var_m2 * (1.0 - sol.leverage[j]).max(1e-12)).sqrt();
                (j, sol.v[j], sol.v[j].abs() / s_v, s_v)
            })
            .max_by(|a, b| a.2.total_cmp(&b.2));
        // with 4 satellites (no redundancy) the residuals are zero and say nothing
        if let Some((j, v, w, s_v)) = worst.filter(|_| sds.len() > 4)
            && w > opts.outlier_sigmas
            && v.abs() > opts.outlier_floor_m
        {
            let threshold_m = (opts.outlier_sigmas * s_v).max(opts.outlier_floor_m);
            let s = sds.remove(j);
            excluded.push(Exclusion { sv: s.sv, reason: ExclusionReason::Residual { residual_m: v, threshold_m } });
            continue;
        }
        let n = sds.len();
        let residual_rms_m = (sol.v.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        let cov_e_m2: Matrix3<f64> = sol.cov.fixed_view::<3, 3>(0, 0).into_owned();
        for v in sol.x.iter().chain(cov_e_m2.iter()).chain(core::iter::once(&residual_rms_m)) {
            finite("displacement solution (estimate, covariance or residuals)", *v)?;
        }
        return Ok(Displacement {
            dr_e_m: dr,
            clock_change_m: sol.x[3],
            residual_rms_m,
            satellites_used: n,
            used: sds.iter().map(|s| s.sv).collect(),
            excluded,
            cov_e_m2,
        });
    }
}

struct Solution {
    /// `[dr (ECEF, m); clock change (m)]`.
    x: Vector4<f64>,
    /// Post-fit residuals, measured minus predicted, m.
    v: DVector<f64>,
    /// Leverage `h_jj` of each satellite (diagonal of the hat matrix).
    leverage: Vec<f64>,
    /// `(H^T W H)^-1`, m^2.
    cov: Matrix4<f64>,
}

/// Weighted Gauss-Newton from `dr0`.
fn solve(
    sds: &[Sd],
    r1_e_m: &Vector3<f64>,
    dr0: Vector3<f64>,
    cfg: &TdcpConfig,
    opts: &DisplacementOptions,
) -> Result<Solution, Error> {
    let n = sds.len();
    let mut x = Vector4::new(dr0.x, dr0.y, dr0.z, 0.0);
    // the clock change starts from the mean of the measured-minus-predicted differences
    let mut first = true;
    let mut h = vec![Vector4::<f64>::zeros(); n];
    let mut y = DVector::<f64>::zeros(n);
    for it in 0..=opts.iterations {
        let r2 = r1_e_m + x.xyz();
        for (j, s) in sds.iter().enumerate() {
            let g2 = geometric_range(&s.o2.sat_pos_e_m, &s.o2.sat_vel_e_mps, &r2, cfg.sat_state_epoch);
            y[j] = s.target_m - g2.range_m - x[3];
            h[j] = Vector4::new(g2.d_range_d_rx[0], g2.d_range_d_rx[1], g2.d_range_d_rx[2], 1.0);
        }
        if first {
            let mean = y.mean();
            x[3] = mean;
            y.add_scalar_mut(-mean);
            first = false;
        }
        if it == opts.iterations {
            break;
        }
        let mut nm = Matrix4::<f64>::zeros();
        let mut b = Vector4::<f64>::zeros();
        for j in 0..n {
            let w = 1.0 / sds[j].var_m2;
            nm += h[j] * h[j].transpose() * w;
            b += h[j] * (w * y[j]);
        }
        let Some(ch) = nm.cholesky() else { return Err(degenerate(&nm)) };
        x += ch.solve(&b);
    }
    let mut nm = Matrix4::<f64>::zeros();
    for j in 0..n {
        nm += h[j] * h[j].transpose() / sds[j].var_m2;
    }
    let Some(cov) = nm.try_inverse() else { return Err(degenerate(&nm)) };
    let leverage = (0..n).map(|j| (h[j].transpose() * cov * h[j])[0] / sds[j].var_m2).collect();
    Ok(Solution { x, v: y, leverage, cov })
}

fn degenerate(nm: &Matrix4<f64>) -> Error {
    Error::OutOfRange {
        quantity: "determinant of the displacement normal matrix",
        value: nm.determinant(),
        reason: "the satellite geometry does not determine the displacement and the clock change",
    }
}

/// Copies of `epochs` in which a satellite whose clock (`sat_clock_s`) is not finite at any of them gets
/// clock 0 at all of them: its clock change over the sequence is taken as zero (an error of the satellite
/// clock drift, a few mm/s for GPS, times the interval), while satellites with a known clock throughout keep
/// it. For receivers that export the satellite clock only at some epochs (the Kingston 2008 recording).
pub fn with_consistent_satellite_clocks(epochs: &[ObsEpoch]) -> Vec<ObsEpoch> {
    let unknown = |sv: SvId| epochs.iter().any(|e| e.sats.iter().any(|o| o.sv == sv && !o.sat_clock_s.is_finite()));
    epochs
        .iter()
        .map(|e| ObsEpoch {
            time: e.time,
            sats: e
                .sats
                .iter()
                .map(|o| SatObs { sat_clock_s: if unknown(o.sv) { 0.0 } else { o.sat_clock_s }, ..*o })
                .collect(),
        })
        .collect()
}

/// The antenna displacement over a sequence of epochs, `r(t_last) - r(t_first)`: the sum of the
/// consecutive-epoch [`displacement`]s, each solved from `r1 = r_start + (sum so far)` with the guess
/// `r1 + positions_guess[k] - positions_guess[k - 1]` (so a constant offset of the guesses does not matter).
///
/// `r_start_e_m` is the antenna position at the first epoch (ECEF, m); `positions_guess` (ECEF, m) has one
/// entry per epoch. Returns the total displacement (ECEF, m) and the sum of the intervals' covariances
/// (ECEF, m^2). That sum is an upper bound: consecutive time differences share the phase noise of their
/// common epoch with opposite signs, which cancels in the sum when the satellites stay the same.
/// Errors: different lengths or fewer than two epochs ([`Error::OutOfRange`]), a non-finite guess, and the
/// first error of any interval (the whole chain fails, nothing is bridged).
pub fn chained_displacement(
    epochs: &[ObsEpoch],
    r_start_e_m: &Vector3<f64>,
    positions_guess: &[Vector3<f64>],
    cfg: &TdcpConfig,
) -> Result<(Vector3<f64>, Matrix3<f64>), Error> {
    chained_displacement_with(epochs, r_start_e_m, positions_guess, cfg, &DisplacementOptions::default())
}

/// [`chained_displacement`] with explicit [`DisplacementOptions`].
pub fn chained_displacement_with(
    epochs: &[ObsEpoch],
    r_start_e_m: &Vector3<f64>,
    positions_guess: &[Vector3<f64>],
    cfg: &TdcpConfig,
    opts: &DisplacementOptions,
) -> Result<(Vector3<f64>, Matrix3<f64>), Error> {
    if positions_guess.len() != epochs.len() {
        return Err(Error::OutOfRange {
            quantity: "number of position guesses",
            value: positions_guess.len() as f64,
            reason: "one guess per epoch",
        });
    }
    if epochs.len() < 2 {
        return Err(Error::OutOfRange {
            quantity: "number of epochs",
            value: epochs.len() as f64,
            reason: "at least two epochs",
        });
    }
    finite3("start position", r_start_e_m)?;
    for g in positions_guess {
        finite3("position guess", g)?;
    }
    let mut total = Vector3::zeros();
    let mut cov = Matrix3::zeros();
    for k in 1..epochs.len() {
        let r1 = r_start_e_m + total;
        let guess = r1 + (positions_guess[k] - positions_guess[k - 1]);
        let d = displacement_with(&epochs[k - 1], &epochs[k], &r1, &guess, cfg, opts)?;
        total += d.dr_e_m;
        cov += d.cov_e_m2;
    }
    Ok((total, cov))
}
