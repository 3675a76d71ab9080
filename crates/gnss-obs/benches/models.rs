//! Cost of building one measurement: GNSS position, wheel speed, and double differences of 4 and 10
//! satellites (1 s apart, satellites 20 000 km away in fixed directions).

use criterion::{Criterion, criterion_group, criterion_main};
use gnss_obs::tdcp::{ObsEpoch, SatObs, TdcpConfig, double_differences, geometric_range};
use gnss_obs::{FixPosition, GnssPosition, PhaseSign, SatStateEpoch, SvId, WheelSpeed};
use ins_core::{Euler, Geodetic, GpsTime, NavState};
use nalgebra::Vector3;
use std::hint::black_box;
use std::time::Duration;

fn setup(n: usize) -> (ObsEpoch, ObsEpoch, NavState, NavState) {
    let g = Geodetic::from_degrees(44.23, -76.47, 80.0);
    let t1 = GpsTime::from_week_sow(1485, 152_143.0).unwrap();
    let nav1 = NavState::from_geodetic(t1, &g, &Vector3::new(10.0, 2.0, 0.0), &Euler::from_degrees(1.0, 2.0, 30.0));
    let c_ne = ins_core::earth::c_ne(g.lat_rad, g.lon_rad);
    let nav2 =
        NavState { time: t1.add_seconds(1.0), pos_e_m: nav1.pos_e_m + c_ne * Vector3::new(10.0, 2.0, 0.0), ..nav1 };
    let lam = gnss_obs::SPEED_OF_LIGHT_MPS / 1575.42e6;
    let sats: Vec<Vector3<f64>> = (0..n)
        .map(|k| {
            let az = k as f64 * 2.4;
            let el = 0.4 + 0.1 * (k % 5) as f64;
            nav1.pos_e_m + c_ne * Vector3::new(az.cos() * el.cos(), az.sin() * el.cos(), -el.sin()) * 2.0e7
        })
        .collect();
    let epoch = |nav: &NavState| ObsEpoch {
        time: nav.time,
        sats: sats
            .iter()
            .enumerate()
            .map(|(i, s)| SatObs {
                sv: SvId::gps(i as u8 + 1).expect("PRN 1 to 8"),
                phase_cycles: -geometric_range(
                    s,
                    &Vector3::zeros(),
                    &nav.pos_e_m,
                    SatStateEpoch::TransmitTimeReceiveFrame,
                )
                .range_m
                    / lam,
                phase_sigma_cycles: 0.01,
                wavelength_m: lam,
                cn0_dbhz: 40.0 + i as f64,
                lock_time_s: 100.0 + (nav.time - t1),
                sat_pos_e_m: *s,
                sat_vel_e_mps: Vector3::zeros(),
                sat_clock_s: 0.0,
            })
            .collect(),
    };
    (epoch(&nav1), epoch(&nav2), nav1, nav2)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("gnss-obs");
    g.measurement_time(Duration::from_secs(2)).warm_up_time(Duration::from_millis(500)).sample_size(30);
    let (_, _, nav, _) = setup(2);
    let fix = FixPosition::Ecef(nav.pos_e_m + Vector3::new(0.3, -0.2, 0.1));
    let l = Vector3::new(0.5, 0.0, -1.2);
    g.bench_function("gnss position", |b| {
        b.iter(|| {
            GnssPosition::new(fix, Vector3::new(0.02, 0.02, 0.05), l).unwrap().measurement(black_box(&nav)).unwrap()
        })
    });
    g.bench_function("wheel speed", |b| {
        b.iter(|| {
            WheelSpeed::new(10.1, 0.05, l, Vector3::new(0.0, 0.0, 0.1)).unwrap().measurement(black_box(&nav)).unwrap()
        })
    });
    let cfg = TdcpConfig::new(PhaseSign::OppositeToRange, SatStateEpoch::TransmitTimeReceiveFrame);
    for n in [4usize, 10] {
        let (e1, e2, n1, n2) = setup(n);
        g.bench_function(format!("double differences, {n} satellites"), |b| {
            b.iter(|| double_differences(black_box(&e1), black_box(&e2), &n1, &n2, &l, &cfg).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
