//! Read times of the real recordings (the files gins runs on): the Kingston 10 Hz IMU (35 305 lines), its
//! GNSS, reference and raw observations, and the drive_0708 IMU (54 858 lines, both forms) and RTKLIB fixes.
//! Needs `GINS_DATA` (the folder holding `navinst-kingston2008/` and `rtklibexplorer-gnss-imu/`); without it
//! the benchmark prints `skipped: GINS_DATA not set` and measures nothing.
//!
//! Run: `GINS_DATA=... cargo bench -p gins-io --bench read -- --measurement-time 3`

use std::hint::black_box;
use std::path::{Path, PathBuf};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gins_io::{HeightDatum, ImuReadOptions, kingston, rtklib};

fn data() -> Option<PathBuf> {
    match std::env::var_os("GINS_DATA") {
        Some(d) => Some(PathBuf::from(d)),
        None => {
            eprintln!("skipped: GINS_DATA not set");
            None
        }
    }
}

fn bench_file<T>(c: &mut Criterion, name: &str, path: &Path, read: impl Fn(&Path) -> T) {
    let bytes = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    let mut g = c.benchmark_group("read");
    g.throughput(Throughput::Bytes(bytes));
    g.bench_function(name, |b| b.iter(|| black_box(read(black_box(path)))));
    g.finish();
}

fn readers(c: &mut Criterion) {
    let Some(d) = data() else { return };
    let k = d.join("navinst-kingston2008/csv");
    let r = d.join("rtklibexplorer-gnss-imu/drive_0708");
    let kopts = ImuReadOptions { gps_week: 1485, ..Default::default() };
    let ropts = ImuReadOptions::default();
    bench_file(c, "kingston_imu_10hz", &k.join("imu_10hz.csv"), |p| kingston::read_imu(p, &kopts).unwrap());
    bench_file(c, "kingston_bestgpspos", &k.join("bestgpspos_1hz.csv"), |p| {
        kingston::read_bestgpspos(p, 1485, HeightDatum::Msl { undulation_m: -34.1 }).unwrap()
    });
    bench_file(c, "kingston_inspva", &k.join("inspva_ref_1hz.csv"), |p| kingston::read_inspva(p, 1485).unwrap());
    bench_file(c, "kingston_raw_obs", &k.join("gps_raw_obs_1hz.csv"), |p| kingston::read_raw_obs(p).unwrap());
    bench_file(c, "drive0708_imu_gpst", &r.join("imu_1934_raw_gpst.csv"), |p| {
        rtklib::read_drive0708_imu_gpst(p, &ropts).unwrap()
    });
    let tag = r.join("imu_1934.csv.tag");
    bench_file(c, "drive0708_imu_raw", &r.join("imu_1934.csv"), |p| {
        rtklib::read_drive0708_imu_raw(p, &tag, &ropts).unwrap()
    });
    bench_file(c, "drive0708_pos", &r.join("gnss_1934_sf.pos"), |p| {
        rtklib::read_pos(p, HeightDatum::Msl { undulation_m: -17.0 }).unwrap()
    });
}

criterion_group!(benches, readers);
criterion_main!(benches);
