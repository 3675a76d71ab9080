//! Simulated drives (ins-sim) as [`Recording`]s, so a simulated drive runs through exactly the code a
//! recorded one does.

use std::sync::Arc;

use ins_core::earth;
use ins_sim::SimulatedDrive;

use gins_nav::{GnssFix, OdometerSpeed, ReferencePoint};
use gins_nav::{Recording, ReferencePointKind};

/// The recording of a simulated drive: IMU, 1 Hz fixes with velocity, carrier phases, wheel speeds, and the
/// truth at every fix epoch as the reference (IMU point).
pub fn recording(drive: &SimulatedDrive) -> Recording {
    let fixes: Vec<GnssFix> = drive
        .fixes
        .iter()
        .map(|f| {
            let g = earth::ecef_to_geodetic(&f.pos_e_m);
            let c_en = earth::c_ne(g.lat_rad, g.lon_rad).transpose();
            GnssFix {
                time: f.time,
                position: g,
                sigma_ned_m: f.pos_sigma_ned_m,
                vel_ned_mps: Some(c_en * f.vel_e_mps),
                sigma_vel_ned_mps: Some(f.vel_sigma_ned_mps),
                quality: Some(1),
                num_sats: None,
            }
        })
        .collect();
    let carrier = drive.carrier.iter().map(|e| Arc::new(e.to_obs_epoch())).collect();
    // The filter runs at 1 Hz (the paper's Kalman filter task): the odometer interval ending at each whole
    // second is used, time-tagged at its midpoint, where its mean speed is the instantaneous speed to
    // second order.
    let wheel = drive
        .wheel
        .iter()
        .filter(|w| w.time.floor_second() == w.time)
        .map(|w| OdometerSpeed { time: w.time.add_seconds(-0.5 * w.dt_s), speed_mps: w.speed_mps })
        .collect();
    let reference = drive
        .fixes
        .iter()
        .map(|f| {
            let s = drive.truth_state(f.time);
            ReferencePoint { time: f.time, position: s.geodetic(), vel_ned_mps: s.vel_ned_mps(), euler: s.euler() }
        })
        .collect();
    Recording {
        name: drive.config.name.to_string(),
        imu: drive.imu.clone(),
        fixes,
        velocities: Vec::new(),
        velocity_sigma_mps: 0.03,
        carrier,
        wheel,
        reference,
        reference_point: ReferencePointKind::Imu,
    }
}

/// The carrier-phase sign convention of a simulated drive, in gnss-obs terms.
pub fn phase_sign(drive: &SimulatedDrive) -> gnss_obs::PhaseSign {
    drive
        .carrier
        .first()
        .and_then(|e| e.obs.first())
        .map_or(gnss_obs::PhaseSign::SameAsRange, |o| ins_sim::adapt::phase_sign(o.sign))
}

/// Navigator settings that match a simulated drive: the SiIMU01 defaults with the drive's lever arms,
/// odometer noise and carrier-phase conventions.
pub fn nav_config(drive: &SimulatedDrive) -> gins_nav::NavConfig {
    let mut c = gins_nav::NavConfig::siimu01();
    c.antenna_lever_b_m = drive.config.lever_arm_b_m;
    if let Some(w) = &drive.config.wheel {
        c.wheel_lever_b_m = w.lever_arm_b_m;
        // Noise plus quantisation (one tick per metre per interval, uniform) of one 0.1 s interval.
        let q = 1.0 / (w.ticks_per_m * (1.0 / w.rate_hz));
        c.wheel_sigma_mps = (w.noise_mps.powi(2) + q * q / 12.0).sqrt();
    }
    c.dd.phase_sign = phase_sign(drive);
    c.dd.sat_state_epoch = gnss_obs::tdcp::SatStateEpoch::TransmitTimeTransmitFrame;
    c
}
