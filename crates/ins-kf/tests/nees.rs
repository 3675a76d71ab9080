//! Consistency: a Monte Carlo of a short INS scenario (a turning, accelerating car, 100 Hz IMU with biases
//! and white noise, 1 Hz GNSS position fixes) through the real mechanization and the closed-loop 15-state
//! filter. The average NEES over the runs must lie inside its 95 % chi-square bounds.
use ins_core::attitude::rotation_from_vector;
use ins_core::truth::{self, Trajectory, TurnTrajectory};
use ins_core::{Geodetic, GpsTime, ImuCompensation, ImuSample, Mechanizer, NavState};
use ins_kf::{
    AuxParams, BlockId, ErrorModel, ErrorStateFilter, FilterConfig, Gate, LayoutConfig, Measurement,
    PropagationInterval, StateLayout, StateSet, chi_square_quantile,
};
use nalgebra::{DMatrix, DVector, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

const DT: f64 = 0.01;
const EPOCHS: usize = 60;
const RUNS: usize = 50;
const FIX_SIGMA_M: f64 = 0.5;

struct Model {
    cfg: LayoutConfig,
}

fn model() -> Model {
    let deg = std::f64::consts::PI / 180.0;
    Model {
        cfg: LayoutConfig {
            position_sigma_m: 2.0,
            velocity_sigma_mps: 0.2,
            attitude_sigma_rad: Vector3::new(0.5, 0.5, 2.0) * deg,
            arw_psd_rad2ps: (0.3 * deg / 60.0).powi(2),
            vrw_psd_m2ps3: (0.1f64 / 60.0).powi(2),
            gyro_bias: ErrorModel::random_constant(10.0 * deg / 3600.0),
            accel_bias: ErrorModel::random_constant(0.05),
            gyro_z_column: ErrorModel::random_constant(1e-3),
            gyro_scale: ErrorModel::random_constant(1e-3),
            accel_scale: ErrorModel::random_constant(1e-3),
        },
    }
}

fn gauss3(rng: &mut ChaCha8Rng, sigma: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        rng.sample::<f64, _>(StandardNormal) * sigma.x,
        rng.sample::<f64, _>(StandardNormal) * sigma.y,
        rng.sample::<f64, _>(StandardNormal) * sigma.z,
    )
}

struct Stats {
    nees: Vec<f64>,
    nis: Vec<f64>,
    /// Predicted standard deviations just before each update.
    prior_sigma: Vec<DVector<f64>>,
    /// Horizontal-plus-vertical position error norm after each correction, m.
    pos_err_m: Vec<f64>,
}

/// One run: returns the NEES after each epoch's update and closed-loop correction, and the NIS of each fix.
fn run(
    seed: u64,
    config: FilterConfig,
    increments: &[(Vector3<f64>, Vector3<f64>)],
    traj: &TurnTrajectory,
    outage_after_s: f64,
) -> Stats {
    let m = model();
    let c = &m.cfg;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let t0 = GpsTime::from_week_sow(2000, 3000.0).unwrap();
    let tp = traj.at(0.0);
    // The ECEF prior sigmas are the LayoutConfig's (per ECEF axis for the attitude too).
    let start = NavState {
        time: t0,
        pos_e_m: tp.pos_e_m + gauss3(&mut rng, &Vector3::repeat(c.position_sigma_m)),
        vel_e_mps: tp.vel_e_mps + gauss3(&mut rng, &Vector3::repeat(c.velocity_sigma_mps)),
        att_be: rotation_from_vector(&gauss3(&mut rng, &c.attitude_sigma_rad)) * tp.att_be,
    };
    let b_g = gauss3(&mut rng, &Vector3::repeat(c.gyro_bias.sigma));
    let b_a = gauss3(&mut rng, &Vector3::repeat(c.accel_bias.sigma));
    let sd_th = Vector3::repeat((c.arw_psd_rad2ps * DT).sqrt());
    let sd_dv = Vector3::repeat((c.vrw_psd_m2ps3 * DT).sqrt());

    let mut kf = ErrorStateFilter::new(StateLayout::standard(StateSet::Bias15, c).unwrap(), config).unwrap();
    let mut ins = Mechanizer::new(start).unwrap();
    let mut imu = ImuCompensation::default();
    let mut aux = AuxParams::default();
    let mut stats = Stats { nees: Vec::new(), nis: Vec::new(), prior_sigma: Vec::new(), pos_err_m: Vec::new() };
    for (k, (dth, dv)) in increments.iter().enumerate() {
        let raw = ImuSample::new(
            t0.add_nanos((k as i64 + 1) * 10_000_000),
            DT,
            dth + b_g * DT + gauss3(&mut rng, &sd_th),
            dv + b_a * DT + gauss3(&mut rng, &sd_dv),
        )
        .unwrap();
        let s = imu.apply(&raw);
        kf.accumulate(ins.state(), &s).unwrap();
        ins.step(&s).unwrap();
        if (k + 1) % 100 != 0 {
            continue;
        }
        let t = (k + 1) as f64 * DT;
        let truth_now = traj.at(t);
        let z = truth_now.pos_e_m + gauss3(&mut rng, &Vector3::repeat(FIX_SIGMA_M));
        let fix = Measurement {
            label: "gnss-pos",
            innovation: DVector::from_column_slice((ins.state().pos_e_m - z).as_slice()),
            jacobian: vec![(BlockId::Position, DMatrix::identity(3, 3))],
            noise_cov: DMatrix::identity(3, 3) * FIX_SIGMA_M.powi(2),
        };
        kf.propagate_covariance();
        stats.prior_sigma.push(kf.covariance().diagonal().map(f64::sqrt));
        let mut nav = *ins.state();
        if t <= outage_after_s {
            let r = kf.update(&fix, Gate::None).unwrap();
            stats.nis.push(r.nis);
            kf.apply_correction(&mut nav, &mut imu, &mut aux).unwrap();
            ins.correct(nav).unwrap();
        }
        // True error of the corrected solution, in the filter's convention.
        let dr = nav.pos_e_m - truth_now.pos_e_m;
        let dv = nav.vel_e_mps - truth_now.vel_e_mps;
        let psi = (nav.att_be * truth_now.att_be.inverse()).scaled_axis();
        let dbg = b_g - imu.gyro_bias_radps;
        let dba = b_a - imu.accel_bias_mps2;
        let e = DVector::from_iterator(15, [dr, dv, psi, dbg, dba].iter().flat_map(|v| v.iter().copied()));
        let p = kf.covariance().clone();
        let nees = e.dot(&p.cholesky().unwrap().solve(&e));
        stats.nees.push(nees);
        stats.pos_err_m.push(dr.norm());
    }
    stats
}

/// Exact increments `(dtheta, dv)` of every IMU step.
type Increments = Vec<(Vector3<f64>, Vector3<f64>)>;

fn scenario() -> (TurnTrajectory, Increments) {
    let traj = TurnTrajectory {
        origin: Geodetic::from_degrees(51.08, -114.13, 1100.0),
        speed0_mps: 5.0,
        accel_mps2: 0.3,
        heading0_rad: 0.5,
        turn_rate_radps: 0.1,
    };
    let inc = (0..EPOCHS * 100).map(|k| truth::exact_increments(&traj, k as f64 * DT, DT, 4)).collect();
    (traj, inc)
}

/// Average NEES per epoch over the runs against its two-sided 95 % bounds `chi2(RUNS n) / RUNS`. The runs are
/// independent, so each epoch's sum is chi-square with `RUNS * 15` degrees of freedom if the filter is
/// consistent; epochs are correlated in time, so we ask (a) for the grand average to lie inside the bounds
/// and (b) for at least 85 % of the epochs to (95 % expected). The NIS of the fixes is checked the same way.
#[test]
fn average_nees_lies_inside_95_percent_bounds() {
    let (traj, inc) = scenario();
    let cfg = FilterConfig::default();
    let runs: Vec<Stats> = (0..RUNS as u64).map(|s| run(1000 + s, cfg, &inc, &traj, f64::INFINITY)).collect();
    for (what, dof, get) in [
        ("NEES", 15usize, (|s: &Stats| s.nees.clone()) as fn(&Stats) -> Vec<f64>),
        ("NIS", 3usize, |s: &Stats| s.nis.clone()),
    ] {
        let lo = chi_square_quantile(0.025, RUNS * dof).unwrap() / RUNS as f64;
        let hi = chi_square_quantile(0.975, RUNS * dof).unwrap() / RUNS as f64;
        let per_epoch: Vec<f64> =
            (0..EPOCHS).map(|e| runs.iter().map(|r| get(r)[e]).sum::<f64>() / RUNS as f64).collect();
        let inside = per_epoch.iter().filter(|v| **v >= lo && **v <= hi).count();
        let grand = per_epoch.iter().sum::<f64>() / EPOCHS as f64;
        println!("{what}: bounds [{lo:.2}, {hi:.2}], grand mean {grand:.2}, {inside}/{EPOCHS} epochs inside");
        println!("{what} per epoch: {:?}", per_epoch.iter().map(|v| (v * 100.0).round() / 100.0).collect::<Vec<_>>());
        assert!(grand >= lo && grand <= hi, "{what} grand mean {grand} outside [{lo}, {hi}]");
        assert!(inside as f64 >= 0.85 * EPOCHS as f64, "{what}: only {inside}/{EPOCHS} epochs inside");
    }
}

/// What the covariance propagation interval costs (reported in the crate docs): the same runs with the
/// covariance propagated every 1 s (the default), every 0.1 s, and at every IMU step with the transition
/// advanced at every step (the reference), with fixes for 30 s and then a 30 s outage. Compared: the
/// predicted sigmas at every second, and the position error (RMS over all epochs and runs, and at the end
/// of the outage). The bound asserted (sigmas within 1 % of the reference) is a regression guard
/// for what was measured (see the printout).
#[test]
fn propagation_interval_costs_little_accuracy() {
    let (traj, inc) = scenario();
    let configs = [
        ("every IMU step", FilterConfig { propagation: PropagationInterval::EveryStep, dynamics_substep_s: 0.0 }),
        ("0.1 s", FilterConfig { propagation: PropagationInterval::Seconds(0.1), dynamics_substep_s: 0.1 }),
        ("1 s", FilterConfig { propagation: PropagationInterval::Seconds(1.0), dynamics_substep_s: 0.1 }),
        ("1 s, 1 s sub-step", FilterConfig { propagation: PropagationInterval::Seconds(1.0), dynamics_substep_s: 1.0 }),
    ];
    let seeds = 0..20u64;
    let all: Vec<Vec<Stats>> =
        configs.iter().map(|(_, c)| seeds.clone().map(|s| run(500 + s, *c, &inc, &traj, 30.0)).collect()).collect();
    let reference = &all[0];
    for ((name, _), runs) in configs.iter().zip(&all) {
        let mut worst: f64 = 0.0;
        for (r, q) in runs.iter().zip(reference) {
            for (a, b) in r.prior_sigma.iter().zip(&q.prior_sigma) {
                for i in 0..a.len() {
                    worst = worst.max((a[i] / b[i] - 1.0).abs());
                }
            }
        }
        let rms = (runs.iter().flat_map(|r| r.pos_err_m.iter().map(|e| e * e)).sum::<f64>()
            / (runs.len() * EPOCHS) as f64)
            .sqrt();
        let end = (runs.iter().map(|r| r.pos_err_m[EPOCHS - 1].powi(2)).sum::<f64>() / runs.len() as f64).sqrt();
        let nees = runs.iter().flat_map(|r| r.nees.iter()).sum::<f64>() / (runs.len() * EPOCHS) as f64;
        println!(
            "{name:>18}: worst sigma deviation from every-step {worst:.2e}, RMS position error {rms:.4} m, \
             after the 30 s outage {end:.3} m, mean NEES {nees:.2}"
        );
        assert!(worst < 1e-2, "{name}: {worst}");
    }
}
