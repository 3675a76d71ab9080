//! One 1-Hz filter cycle for the 18-state set, and nalgebra against faer for the covariance propagation.
//!
//! Run: `CARGO_TARGET_DIR=... cargo bench -p ins-kf --bench cycle -- --measurement-time 3`
//!
//! - `cycle/18`: 100 IMU-rate `accumulate` calls (a turning car's nav state and compensated samples),
//!   one covariance propagation (done by the update), one 3-row GNSS position update. Also the same plus
//!   the closed-loop correction, and the 15-state cycle.
//! - `propagate/{nalgebra,faer}/{9,18,30}`: `P' = Phi P Phi^T + Q` with dense `n x n` matrices, buffers
//!   allocated once, as the filter does it.

use std::hint::black_box;
use std::time::Duration;

use criterion::measurement::{Measurement as CriterionMeasurement, ValueFormatter};
use criterion::{BatchSize, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use ins_core::truth::{self, Trajectory, TurnTrajectory};
use ins_core::{Geodetic, GpsTime, ImuCompensation, ImuSample, NavState};
use ins_kf::{
    AuxParams, BlockId, ErrorModel, ErrorStateFilter, FilterConfig, Gate, LayoutConfig, Measurement,
    PropagationInterval, StateLayout, StateSet,
};
use nalgebra::{DMatrix, DVector, Vector3};

fn cfg() -> LayoutConfig {
    let deg = std::f64::consts::PI / 180.0;
    LayoutConfig {
        position_sigma_m: 10.0,
        velocity_sigma_mps: 0.5,
        attitude_sigma_rad: Vector3::new(1.0, 1.0, 10.0) * deg,
        arw_psd_rad2ps: Vector3::repeat((0.3 * deg / 60.0).powi(2)),
        vrw_psd_m2ps3: Vector3::repeat((0.1f64 / 60.0).powi(2)),
        gyro_bias: ErrorModel::gauss_markov(100.0 * deg / 3600.0, 600.0).into(),
        accel_bias: ErrorModel::gauss_markov(0.02, 300.0).into(),
        gyro_z_column: ErrorModel::random_constant(2e-3),
        gyro_scale: ErrorModel::random_constant(1e-3),
        accel_scale: ErrorModel::random_constant(1e-3),
    }
}

/// 100 steps of a turning car: (state at the step's start, compensated sample).
fn steps() -> Vec<(NavState, ImuSample)> {
    let traj = TurnTrajectory {
        origin: Geodetic::from_degrees(51.0, -114.0, 1100.0),
        speed0_mps: 15.0,
        accel_mps2: 0.5,
        heading0_rad: 0.3,
        turn_rate_radps: 0.2,
    };
    let t0 = GpsTime::from_week_sow(2000, 0.0).unwrap();
    (0..100)
        .map(|k| {
            let tp = traj.at(k as f64 * 0.01);
            let nav = NavState {
                time: t0.add_nanos(k * 10_000_000),
                pos_e_m: tp.pos_e_m,
                vel_e_mps: tp.vel_e_mps,
                att_be: tp.att_be,
            };
            let (dth, dv) = truth::exact_increments(&traj, k as f64 * 0.01, 0.01, 2);
            (nav, ImuSample::new(t0.add_nanos((k + 1) * 10_000_000), 0.01, dth, dv).unwrap())
        })
        .collect()
}

fn fix() -> Measurement {
    Measurement {
        label: "gnss-pos",
        innovation: DVector::from_column_slice(&[0.3, -0.2, 0.5]),
        jacobian: vec![(BlockId::Position, DMatrix::identity(3, 3))],
        noise_cov: DMatrix::identity(3, 3) * 0.02f64.powi(2),
    }
}

fn cycle(c: &mut Criterion) {
    cycle_named(c, "cycle");
}

fn cycle_named<M: CriterionMeasurement + 'static>(c: &mut Criterion<M>, group: &str) {
    let steps = steps();
    let m = fix();
    let mut g = c.benchmark_group(group);
    for (name, set) in [("15", StateSet::Bias15), ("18", StateSet::ZColumn18)] {
        let mut kf =
            ErrorStateFilter::new(StateLayout::standard(set, &cfg()).unwrap(), FilterConfig::default()).unwrap();
        g.bench_function(name, |b| {
            b.iter(|| {
                for (nav, s) in &steps {
                    kf.accumulate(nav, s).unwrap();
                }
                black_box(kf.update(&m, Gate::ChiSquare(0.999)).unwrap());
            })
        });
    }
    let mut kf =
        ErrorStateFilter::new(StateLayout::standard(StateSet::ZColumn18, &cfg()).unwrap(), FilterConfig::default())
            .unwrap();
    let (mut imu, mut aux) = (ImuCompensation::default(), AuxParams::default());
    g.bench_function("18+correction", |b| {
        b.iter(|| {
            for (nav, s) in &steps {
                kf.accumulate(nav, s).unwrap();
            }
            black_box(kf.update(&m, Gate::ChiSquare(0.999)).unwrap());
            let mut nav = steps[99].0;
            kf.apply_correction(&mut nav, &mut imu, &mut aux).unwrap();
            black_box(nav);
        })
    });
    // The parts, each on a fresh copy of a filter in a realistic state (cloning is not timed).
    let manual = FilterConfig { propagation: PropagationInterval::Manual, ..FilterConfig::default() };
    let base = ErrorStateFilter::new(StateLayout::standard(StateSet::ZColumn18, &cfg()).unwrap(), manual).unwrap();
    g.bench_function("18/accumulate-x100", |b| {
        b.iter_batched_ref(
            || base.clone(),
            |kf| {
                for (nav, s) in &steps {
                    kf.accumulate(nav, s).unwrap();
                }
            },
            BatchSize::SmallInput,
        )
    });
    let mut loaded = base.clone();
    for (nav, s) in &steps {
        loaded.accumulate(nav, s).unwrap();
    }
    g.bench_function("18/propagate", |b| {
        b.iter_batched_ref(|| loaded.clone(), |kf| kf.propagate_covariance(), BatchSize::SmallInput)
    });
    let mut propagated = loaded.clone();
    propagated.propagate_covariance();
    g.bench_function("18/update", |b| {
        b.iter_batched_ref(
            || propagated.clone(),
            |kf| black_box(kf.update(&m, Gate::ChiSquare(0.999)).unwrap()),
            BatchSize::SmallInput,
        )
    });
    g.finish();
}

/// Seeded SPD-ish inputs: a transition near identity and a covariance `A A^T + I`.
fn inputs(n: usize) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let mut x = 12345u64;
    let mut r = move || {
        x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((x >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let phi = DMatrix::from_fn(n, n, |i, j| if i == j { 1.0 } else { 0.0 } + 0.1 * r());
    let a = DMatrix::from_fn(n, n, |_, _| r());
    let p = &a * a.transpose() + DMatrix::identity(n, n);
    let q = DMatrix::from_diagonal(&DVector::from_fn(n, |_, _| 1e-3 * (1.0 + r())));
    (phi, p, q)
}

fn propagate(c: &mut Criterion) {
    propagate_named(c, "propagate");
}

fn propagate_named<M: CriterionMeasurement + 'static>(c: &mut Criterion<M>, group: &str) {
    let mut g = c.benchmark_group(group);
    for n in [9usize, 18, 30] {
        let (phi, p0, q) = inputs(n);
        // nalgebra: the filter's own kernel (gemm into preallocated buffers).
        let mut p = p0.clone();
        let mut tmp = DMatrix::zeros(n, n);
        let mut phi_t = DMatrix::zeros(n, n);
        g.bench_with_input(BenchmarkId::new("nalgebra", n), &n, |b, _| {
            b.iter(|| {
                p.copy_from(&p0);
                tmp.gemm(1.0, &phi, &p, 0.0);
                phi.transpose_to(&mut phi_t);
                p.gemm(1.0, &tmp, &phi_t, 0.0);
                p += &q;
                black_box(&p);
            })
        });
        // faer, sequential (a 2-core machine shared with the INS task: no thread pool).
        let fphi = Mat::<f64>::from_fn(n, n, |i, j| phi[(i, j)]);
        let fp0 = Mat::<f64>::from_fn(n, n, |i, j| p0[(i, j)]);
        let fq = Mat::<f64>::from_fn(n, n, |i, j| q[(i, j)]);
        let mut fp = fp0.clone();
        let mut ftmp = Mat::<f64>::zeros(n, n);
        g.bench_with_input(BenchmarkId::new("faer", n), &n, |b, _| {
            b.iter(|| {
                fp.copy_from(&fp0);
                matmul(ftmp.as_mut(), Accum::Replace, fphi.as_ref(), fp.as_ref(), 1.0, Par::Seq);
                matmul(fp.as_mut(), Accum::Replace, ftmp.as_ref(), fphi.transpose(), 1.0, Par::Seq);
                fp += &fq;
                black_box(&fp);
            })
        });
    }
    g.finish();
}

/// CPU time of this thread (`/proc/thread-self/schedstat`, time on a CPU in ns): on a shared 2-core machine
/// wall time includes waiting for a core, which says nothing about the code. Reported as the `cpu/` groups;
/// the scheduler's accounting can lag by up to a tick per reading, which averages out over the 2 s samples.
struct CpuTime;

fn thread_cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|v| v.parse().ok()))
        .unwrap_or(0)
}

struct NsFormatter;

impl ValueFormatter for NsFormatter {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (div, unit) = if typical < 1e3 {
            (1.0, "ns")
        } else if typical < 1e6 {
            (1e3, "us")
        } else {
            (1e6, "ms")
        };
        values.iter_mut().for_each(|v| *v /= div);
        unit
    }
    fn scale_throughputs(&self, _typical: f64, _t: &Throughput, values: &mut [f64]) -> &'static str {
        values.iter_mut().for_each(|v| *v = 1e9 / *v);
        "iter/s"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

impl CriterionMeasurement for CpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, i: u64) -> u64 {
        thread_cpu_ns().saturating_sub(i)
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &NsFormatter
    }
}

fn config<M: CriterionMeasurement>(c: Criterion<M>) -> Criterion<M> {
    c.measurement_time(Duration::from_secs(2)).warm_up_time(Duration::from_millis(500)).sample_size(30)
}

criterion_group! {
    name = wall;
    config = config(Criterion::default());
    targets = cycle, propagate
}
criterion_group! {
    name = cpu;
    config = config(Criterion::default().with_measurement(CpuTime));
    targets = cycle_cpu, propagate_cpu
}

/// The same benchmarks measured in thread CPU time, under the group names `cpu-cycle` / `cpu-propagate`.
fn cycle_cpu(c: &mut Criterion<CpuTime>) {
    cycle_named(c, "cpu-cycle");
}
fn propagate_cpu(c: &mut Criterion<CpuTime>) {
    propagate_named(c, "cpu-propagate");
}
criterion_main!(wall, cpu);
