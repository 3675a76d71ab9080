//! Decoding throughput: a long valid stream, and the same stream with 1 % of its bytes replaced at random.
//!
//! Run: `cargo bench -p imu-siimu01 --bench decode -- --measurement-time 3`

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use imu_siimu01::{Decoder, Encoder, FRAME_LEN, Status};
use nalgebra::Vector3;

/// 100 000 frames (1000 s of 100 Hz data, 4 MB).
const FRAMES: usize = 100_000;

/// A small seeded generator (SplitMix64), so the corrupted stream is the same on every run.
struct SplitMix(u64);
impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

fn valid_stream() -> Vec<u8> {
    let mut rng = SplitMix(1);
    let mut enc = Encoder::new(0);
    let mut out = Vec::with_capacity(FRAMES * FRAME_LEN);
    for _ in 0..FRAMES {
        let noise = |r: &mut SplitMix| (r.next() >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        let dth = Vector3::new(noise(&mut rng), noise(&mut rng), noise(&mut rng)) * 1e-3;
        let dv = Vector3::new(noise(&mut rng) * 0.01, noise(&mut rng) * 0.01, -0.0981);
        out.extend_from_slice(&enc.encode(&dth, &dv, Status(0), 25.0).unwrap());
    }
    out
}

fn corrupt(stream: &[u8], fraction: f64) -> Vec<u8> {
    let mut rng = SplitMix(2);
    let mut s = stream.to_vec();
    let n = (s.len() as f64 * fraction) as usize;
    for _ in 0..n {
        let i = (rng.next() % s.len() as u64) as usize;
        s[i] = rng.next() as u8;
    }
    s
}

/// Decode in 4 KiB chunks (a serial driver's buffer) and count the good frames.
fn decode(stream: &[u8]) -> u64 {
    let mut dec = Decoder::default();
    let mut good = 0u64;
    for chunk in stream.chunks(4096) {
        for item in dec.feed(chunk) {
            good += item.is_ok() as u64;
        }
    }
    good
}

fn bench(c: &mut Criterion) {
    let valid = valid_stream();
    let bad = corrupt(&valid, 0.01);
    let good_in_bad = decode(&bad);
    eprintln!(
        "valid stream: {} bytes, {} frames; corrupted stream: {} good frames of {} ({:.1} % lost)",
        valid.len(),
        decode(&valid),
        good_in_bad,
        FRAMES,
        100.0 * (1.0 - good_in_bad as f64 / FRAMES as f64)
    );
    let mut g = c.benchmark_group("decode");
    g.throughput(Throughput::Bytes(valid.len() as u64));
    g.sample_size(20).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    g.bench_function("valid", |b| b.iter(|| decode(black_box(&valid))));
    g.bench_function("corrupted_1pct", |b| b.iter(|| decode(black_box(&bad))));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
