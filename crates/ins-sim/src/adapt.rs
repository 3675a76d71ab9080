//! The simulated data in the types the rest of the workspace reads: gnss-obs observation epochs, and the
//! SiIMU01 serial byte stream through the imu-siimu01 encoder.

use gnss_obs::{ObsEpoch, PhaseSign, SatObs, SatStateEpoch, TdcpConfig};
use imu_siimu01::{Encoder, FRAME_LEN, Mounting, Status};
use ins_core::{GpsTime, ImuSample};

use crate::error::Error;
use crate::gnss::{self, CarrierEpoch};

impl CarrierEpoch {
    /// This epoch as gnss-obs's [`ObsEpoch`] (satellite positions at transmit time in the transmit-time
    /// frame, phase sign as simulated).
    pub fn to_obs_epoch(&self) -> ObsEpoch {
        ObsEpoch {
            time: self.time,
            sats: self
                .obs
                .iter()
                .map(|o| SatObs {
                    sv: o.sv,
                    phase_cycles: o.phase_cycles,
                    phase_sigma_cycles: o.phase_sigma_cycles,
                    wavelength_m: o.wavelength_m,
                    cn0_dbhz: o.cn0_dbhz,
                    lock_time_s: o.lock_time_s,
                    sat_pos_e_m: o.sat_pos_e_m,
                    sat_vel_e_mps: o.sat_vel_e_mps,
                    sat_clock_s: o.sat_clock_s,
                })
                .collect(),
        }
    }
}

/// The gnss-obs phase sign of a simulated sign.
pub fn phase_sign(s: gnss::PhaseSign) -> PhaseSign {
    match s {
        gnss::PhaseSign::RangeIncreasing => PhaseSign::SameAsRange,
        gnss::PhaseSign::RangeDecreasing => PhaseSign::OppositeToRange,
    }
}

/// The double-difference configuration that matches simulated carrier phases.
pub fn tdcp_config() -> TdcpConfig {
    TdcpConfig::new(PhaseSign::SameAsRange, SatStateEpoch::TransmitTimeTransmitFrame)
}

/// A SiIMU01 byte stream: the frames back to back, and the receive time of each frame's first byte (what
/// the receiver's interrupt records), as `(byte offset, time)`.
#[derive(Clone, Debug, PartialEq)]
pub struct SiImuStream {
    /// The bytes.
    pub bytes: Vec<u8>,
    /// `(offset of a frame's first byte, its receive time)`, one per frame.
    pub marks: Vec<(u64, GpsTime)>,
}

/// Encode body-frame samples as a SiIMU01 stream: each sample rotated to the sensor axes by `mounting`,
/// encoded with the quantisation carried between frames, its first byte received `latency_ns` after the
/// sample's interval end. Fails on a sample the frame cannot hold.
pub fn siimu01_stream(
    samples: &[ImuSample],
    mounting: &Mounting,
    latency_ns: i64,
    temperature_c: f64,
) -> Result<SiImuStream, Error> {
    let mut enc = Encoder::new(0);
    let mut bytes = Vec::with_capacity(samples.len() * FRAME_LEN);
    let mut marks = Vec::with_capacity(samples.len());
    for s in samples {
        let frame = enc
            .encode(&mounting.to_sensor(&s.dtheta_rad), &mounting.to_sensor(&s.dv_mps), Status(0), temperature_c)
            .map_err(|e| Error::Encode { reason: e.to_string() })?;
        marks.push((bytes.len() as u64, s.t_end.add_nanos(latency_ns)));
        bytes.extend_from_slice(&frame);
    }
    Ok(SiImuStream { bytes, marks })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drive::{DriveConfig, SimulatedDrive};
    use imu_siimu01::{Converter, Decoder, DecoderConfig};
    use nalgebra::{UnitQuaternion, Vector3};

    fn drive() -> SimulatedDrive {
        let mut cfg = DriveConfig::medium_dynamics();
        cfg.route.duration_s = 200.0;
        SimulatedDrive::simulate(&cfg, 3).unwrap()
    }

    /// gnss-obs's double differences on simulated phases with the true states: the innovations are the
    /// phase noise (predicted minus measured with perfect states), normalised innovations chi-square-like.
    #[test]
    fn gnss_obs_double_differences_see_only_noise_with_the_truth() {
        let d = drive();
        let cfg = tdcp_config();
        let lever = d.config.lever_arm_b_m;
        let mut nis = 0.0;
        let mut rows = 0;
        let mut worst: f64 = 0.0;
        for w in d.carrier.windows(2) {
            let (e1, e2) = (w[0].to_obs_epoch(), w[1].to_obs_epoch());
            let dd =
                gnss_obs::double_differences(&e1, &e2, &d.truth_state(e1.time), &d.truth_state(e2.time), &lever, &cfg)
                    .unwrap();
            assert!(dd.excluded.is_empty(), "{:?}", dd.excluded);
            let m = &dd.measurement;
            worst = worst.max(m.innovation.amax());
            let chol = m.noise_cov.clone().cholesky().unwrap();
            nis += m.innovation.dot(&chol.solve(&m.innovation));
            rows += m.innovation.len();
        }
        // gnss-obs puts a 3 mm / sin(el) floor on the sigma, above the simulated 2 mm-at-zenith noise, so the
        // mean NIS per row is below 1; it must not be above it (that would be a model mismatch).
        let mean = nis / rows as f64;
        eprintln!(
            "gnss-obs DD on simulated phases: {rows} rows, mean NIS/row {mean:.3}, worst |innovation| {worst:.4} m"
        );
        assert!(mean < 1.0 && mean > 0.2, "{mean}");
        assert!(worst < 0.05);
    }

    #[test]
    fn the_byte_stream_decodes_to_the_samples() {
        let d = drive();
        let mounting = Mounting::from_rotation(&UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0));
        let samples = &d.imu[..2000];
        let st = siimu01_stream(samples, &mounting, 0, 25.0).unwrap();
        assert_eq!(st.bytes.len(), 2000 * FRAME_LEN);
        let mut dec = Decoder::new(DecoderConfig::default());
        let conv = Converter::new(mounting, 0.01).unwrap();
        let mut out = Vec::new();
        for (off, t) in &st.marks {
            let frame = &st.bytes[*off as usize..*off as usize + FRAME_LEN];
            for item in dec.feed_at(frame, *t) {
                out.push(conv.convert(&item.unwrap()).unwrap());
            }
        }
        assert_eq!(out.len(), 2000);
        let mut sum_in = Vector3::zeros();
        let mut sum_out = Vector3::zeros();
        for (a, b) in samples.iter().zip(&out) {
            assert_eq!(a.t_end, b.sample.t_end);
            // One LSB (2^-33 rad, 2^-28 m/s) per frame, plus the sensor-to-body rotation's rounding.
            assert!((a.dtheta_rad - b.sample.dtheta_rad).amax() < 2e-10);
            assert!((a.dv_mps - b.sample.dv_mps).amax() < 8e-9);
            sum_in += a.dv_mps;
            sum_out += b.sample.dv_mps;
        }
        // The encoder carries the rounding: the sums agree to about one LSB.
        assert!((sum_in - sum_out).amax() < 1e-8);
    }
}
