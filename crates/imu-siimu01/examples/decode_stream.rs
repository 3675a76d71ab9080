//! Decode a SiIMU01 byte stream with time tags: two seconds of a turning car, encoded at 100 Hz, with a
//! receiver time mark on every frame's first byte; on the line one frame loses a byte, another gets a bit
//! flipped and some garbage arrives; the receiver hands the bytes over in irregular chunks. The decoder
//! resyncs, reports what it dropped, and every good frame comes out as a body-frame increment sample tagged
//! with the end of its integration interval.
//!
//! `cargo run -p imu-siimu01 --example decode_stream`
use imu_siimu01::{Converter, Decoder, DecoderConfig, Encoder, Mounting, Sequence, Status};
use ins_core::GpsTime;
use ins_core::truth::{self, TurnTrajectory};
use nalgebra::UnitQuaternion;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let car = TurnTrajectory {
        origin: ins_core::Geodetic::from_degrees(51.08, -114.13, 1100.0),
        speed0_mps: 10.0,
        accel_mps2: 0.5,
        heading0_rad: 0.0,
        turn_rate_radps: 0.2,
    };
    let t0 = GpsTime::from_week_sow(2000, 3000.0)?;
    let latency_ns = 1_500_000; // the sensor sends 1.5 ms after its interval ends
    // Mounted with its x axis to the right of the vehicle: C_s^b is a +90 deg yaw.
    let mount = Mounting::from_rotation(&UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2));
    let mut enc = Encoder::new(65_500); // the counter wraps during the run

    // The line: frames back to back, each first byte's receive time marked by the receiver.
    let n = 200;
    let mut line: Vec<u8> = Vec::new();
    let mut marks: Vec<(u64, GpsTime)> = Vec::new();
    let mut truth_dtheta = Vec::new();
    for k in 0..n {
        let (dth_b, dv_b) = truth::exact_increments(&car, k as f64 * 0.01, 0.01, 4);
        truth_dtheta.push(dth_b);
        let frame = enc.encode(&mount.to_sensor(&dth_b), &mount.to_sensor(&dv_b), Status(0), 24.5)?;
        match k {
            50 => line.extend_from_slice(&frame[..frame.len() - 1]), // a byte lost: frame 50 truncated
            120 => {
                let mut f = frame;
                f[15] ^= 0x10; // a flipped bit: bad CRC
                marks.push((line.len() as u64, t0.add_nanos((k + 1) * 10_000_000 + latency_ns)));
                line.extend_from_slice(&f);
                continue;
            }
            150 => line.extend_from_slice(&[0xA5, 0x00, 0x13, 0x37]), // line noise, with a false sync byte
            _ => {}
        }
        if k != 50 {
            marks.push((line.len() as u64, t0.add_nanos((k + 1) * 10_000_000 + latency_ns)));
            line.extend_from_slice(&frame);
        }
    }

    // The receiver: chunks of 1 to 97 bytes, marks given as the bytes come.
    let mut dec = Decoder::new(DecoderConfig { latency_ns, ..DecoderConfig::default() });
    let conv = Converter::new(mount, 0.01)?;
    let (mut samples, mut errors, mut gaps) = (Vec::new(), Vec::new(), Vec::new());
    let (mut pos, mut mi, mut chunk) = (0usize, 0usize, 1usize);
    while pos < line.len() {
        let end = (pos + chunk).min(line.len());
        while mi < marks.len() && marks[mi].0 < end as u64 {
            dec.mark_time(marks[mi].0, marks[mi].1)?;
            mi += 1;
        }
        for item in dec.feed(&line[pos..end]) {
            match item {
                Ok(d) => {
                    if let Sequence::Gap { lost } = d.sequence {
                        gaps.push(lost);
                    }
                    samples.push(conv.convert(&d)?);
                }
                Err(e) => errors.push(e.to_string()),
            }
        }
        pos = end;
        chunk = chunk * 7 % 97 + 1;
    }
    if let Some(e) = dec.finish() {
        errors.push(e.to_string());
    }

    let s = dec.stats();
    println!(
        "{} bytes, {} frames decoded, {} lost, {} bad CRC, {} bytes skipped",
        s.bytes, s.frames, s.lost_frames, s.bad_checksum, s.skipped_bytes
    );
    for e in &errors {
        println!("  reported: {e}");
    }
    let first = &samples[0].sample;
    println!(
        "first sample: interval ends {:.4} s after the start, dt {:.4} s, dtheta {:.3e} rad (body)",
        first.t_end.seconds_since(t0),
        first.dt_s,
        first.dtheta_rad.norm()
    );
    // Two frames damaged, none else lost; both gaps reported; every tag is the interval end (mark minus
    // latency); increments back in body axes within one LSB of the encoder's input (2^-33 rad, carried).
    assert_eq!(samples.len(), n as usize - 2);
    assert_eq!(s.lost_frames, 2);
    assert_eq!(gaps, vec![1, 1]);
    assert!(s.bad_checksum >= 1);
    for m in &samples {
        let k = (m.sample.t_end.seconds_since(t0) / 0.01).round() as usize - 1;
        assert_eq!(m.sample.t_end, t0.add_nanos((k as i64 + 1) * 10_000_000));
        assert!((m.sample.dtheta_rad - truth_dtheta[k]).amax() < 2.0 * 2f64.powi(-33), "frame {k}");
    }
    let heading_change: f64 = samples.iter().map(|m| m.sample.dtheta_rad.z).sum();
    println!("summed z rotation {heading_change:.4} rad over {} samples (0.2 rad/s turn)", samples.len());
    Ok(())
}
