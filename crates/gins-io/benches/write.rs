//! Write times of the writers for other tools' formats (RTKLIB `.pos`, KML, GeoJSON, NMEA) and of the
//! decimation, on a seeded synthetic solution of 100 000 rows (a 500 s drive at 200 Hz), written to
//! memory so the disk is not measured.
//!
//! Run: `cargo bench -p gins-io --bench write -- --measurement-time 2 --warm-up-time 1`

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gins_io::{FilterStatus, SolutionRow, decimate, geojson, kml, nmea, rtklib_pos};
use ins_core::{Euler, Geodetic, GpsTime};
use nalgebra::Vector3;

const ROWS: usize = 100_000;

/// A smooth drive at 200 Hz: a 300 m circle at 15 m/s from Kingston, every status in turn.
fn rows() -> Vec<SolutionRow> {
    let t0 = GpsTime::from_week_sow(1485, 152_200.0).unwrap();
    (0..ROWS)
        .map(|k| {
            let t_s = k as f64 * 0.005;
            let a = t_s * 15.0 / 300.0;
            let (n_m, e_m) = (300.0 * a.sin(), 300.0 * (1.0 - a.cos()));
            SolutionRow {
                time: t0.add_nanos(k as i64 * 5_000_000),
                position: Geodetic::from_degrees(44.2325 + n_m / 111_111.0, -76.4665 + e_m / 79_700.0, 80.0),
                vel_ned_mps: Vector3::new(15.0 * a.cos(), 15.0 * a.sin(), 0.0),
                euler: Euler::from_degrees(0.5, -1.0, a.to_degrees()),
                sigma_pos_ned_m: Vector3::new(0.02, 0.02, 0.05),
                sigma_vel_ned_mps: Vector3::repeat(0.01),
                sigma_euler_rad: Vector3::repeat(0.002),
                status: [FilterStatus::Aligning, FilterStatus::NineState, FilterStatus::Full][(k * 3 / ROWS).min(2)],
                gyro_bias_radps: Vector3::repeat(1e-5),
                accel_bias_mps2: Vector3::repeat(1e-3),
            }
        })
        .collect()
}

fn writers(c: &mut Criterion) {
    let rows = rows();
    let file = Path::new("<bench>");
    let mut g = c.benchmark_group("write");
    g.throughput(Throughput::Elements(ROWS as u64));
    g.sample_size(10);
    let pos_opts = rtklib_pos::PosOptions {
        quality: rtklib_pos::PosQuality { aligning: Some(5), ..Default::default() },
        velocity: true,
    };
    g.bench_function("rtklib_pos", |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(ROWS * 260);
            rtklib_pos::write_pos_to(&mut out, file, black_box(&rows), &pos_opts).unwrap();
            out
        })
    });
    g.bench_function("kml", |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(ROWS * 400);
            kml::write_kml_to(&mut out, file, black_box(&rows), &kml::KmlOptions::default()).unwrap();
            out
        })
    });
    g.bench_function("geojson_track", |b| b.iter(|| serde_json::to_vec(&geojson::track(black_box(&rows))).unwrap()));
    g.bench_function("nmea_gga_rmc", |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(ROWS * 160);
            nmea::write_nmea_to(&mut out, file, black_box(&rows), &nmea::NmeaOptions::default()).unwrap();
            out
        })
    });
    g.bench_function("decimate_1hz", |b| b.iter(|| decimate(black_box(&rows), 1.0).unwrap()));
    g.finish();
}

criterion_group!(benches, writers);
criterion_main!(benches);
