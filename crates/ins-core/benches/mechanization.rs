//! One ECEF mechanization step (two-sample coning/sculling, J2 gravity twice, Coriolis).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ins_core::{Euler, Geodetic, GpsTime, ImuSample, Mechanizer, NavState};
use nalgebra::Vector3;

fn bench_step(c: &mut Criterion) {
    let t0 = GpsTime::from_week_sow(1485, 152_143.0).unwrap();
    let s0 = NavState::from_geodetic(
        t0,
        &Geodetic::from_degrees(44.23, -76.47, 80.0),
        &Vector3::new(10.0, 3.0, 0.0),
        &Euler::from_degrees(1.0, -2.0, 30.0),
    );
    // Seeded, varied increments (a 100 Hz car in a turn with vibration).
    let samples: Vec<ImuSample> = (0..1000)
        .map(|k| {
            let x = k as f64;
            ImuSample::from_rates(
                t0.add_nanos((k + 1) * 10_000_000),
                0.01,
                Vector3::new(0.01 * (x * 0.37).sin(), 0.02 * (x * 0.11).cos(), 0.1 + 0.01 * (x * 0.05).sin()),
                Vector3::new(0.5 * (x * 0.21).sin(), 1.0, -9.81 + 0.2 * (x * 0.3).cos()),
            )
            .unwrap()
        })
        .collect();
    let mut g = c.benchmark_group("mechanization");
    g.throughput(Throughput::Elements(samples.len() as u64));
    g.bench_function("step x1000 (100 Hz)", |b| {
        b.iter(|| {
            let mut ins = Mechanizer::new(s0).unwrap();
            for s in &samples {
                ins.step(black_box(s)).unwrap();
            }
            black_box(ins.state().pos_e_m)
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(std::time::Duration::from_secs(3)).sample_size(30);
    targets = bench_step
}
criterion_main!(benches);
