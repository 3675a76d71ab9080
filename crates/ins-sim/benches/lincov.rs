//! What the linear covariance analysis costs, and whether faer would pay at larger sizes.
//!
//! - `phi_p_phit/{nalgebra,faer}/n`: `Phi P Phi^T` with dense `n x n` matrices (33 = this crate's layout; 66,
//!   132, 264 = many more error sources, or stacked epochs of a long horizon), sequential (2 shared cores).
//! - `outage/10s`: one 10 s outage of the 33-state analysis end to end (100 Hz accumulation, 10 propagations,
//!   the shares), after a 60 s convergence.
use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par};
use ins_sim::imu::ImuSpec;
use ins_sim::lincov::{OutageConfig, outage_analysis};
use ins_sim::trajectory::DriveSpec;
use nalgebra::DMatrix;

fn inputs(n: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let phi = DMatrix::from_fn(n, n, |i, j| if i == j { 1.0 } else { 1e-3 * ((i * 7 + j * 3) % 11) as f64 });
    let a = DMatrix::from_fn(n, n, |i, j| 1e-2 * ((i * 5 + j * 13) % 17) as f64);
    (phi, &a * a.transpose() + DMatrix::identity(n, n))
}

fn products(c: &mut Criterion) {
    let mut g = c.benchmark_group("phi_p_phit");
    for n in [33usize, 66, 132, 264] {
        let (phi, p) = inputs(n);
        let mut tmp = DMatrix::zeros(n, n);
        let mut out = DMatrix::zeros(n, n);
        let mut phi_t = DMatrix::zeros(n, n);
        g.bench_with_input(BenchmarkId::new("nalgebra", n), &n, |b, _| {
            b.iter(|| {
                tmp.gemm(1.0, &phi, &p, 0.0);
                phi.transpose_to(&mut phi_t);
                out.gemm(1.0, &tmp, &phi_t, 0.0);
                black_box(&out);
            })
        });
        let fphi = Mat::<f64>::from_fn(n, n, |i, j| phi[(i, j)]);
        let fp = Mat::<f64>::from_fn(n, n, |i, j| p[(i, j)]);
        let mut ftmp = Mat::<f64>::zeros(n, n);
        let mut fout = Mat::<f64>::zeros(n, n);
        g.bench_with_input(BenchmarkId::new("faer", n), &n, |b, _| {
            b.iter(|| {
                matmul(ftmp.as_mut(), Accum::Replace, fphi.as_ref(), fp.as_ref(), 1.0, Par::Seq);
                matmul(fout.as_mut(), Accum::Replace, ftmp.as_ref(), fphi.transpose(), 1.0, Par::Seq);
                black_box(&fout);
            })
        });
    }
    g.finish();
}

fn outage(c: &mut Criterion) {
    let lv = DriveSpec::medium_dynamics().generate(4).expect("route");
    let cfg = OutageConfig { outages: 1, converge_s: 60.0, ..Default::default() };
    c.bench_function("outage/60s_converge_plus_10s", |b| {
        b.iter(|| black_box(outage_analysis(&ImuSpec::siimu01(), &lv, &cfg).expect("analysis")))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(2)).warm_up_time(Duration::from_millis(300)).sample_size(10);
    targets = products, outage
}
criterion_main!(benches);
