//! A whole simulated drive: route, IMU samples, GNSS fixes, carrier phases, wheel speeds and the truth.

use ins_core::truth::{Trajectory, TruthPoint};
use ins_core::{Euler, GpsTime, ImuSample, NavState};
use nalgebra::Vector3;

use crate::error::{Error, check};
use crate::gnss::{
    self, CarrierConfig, CarrierEpoch, Constellation, FixConfig, GnssFix, WheelConfig, WheelSpeed, antenna_state,
};
use crate::imu::{ImuErrorModel, ImuErrors, ImuSpec};
use crate::trajectory::{DriveSpec, LandVehicle};

/// Everything that defines a simulated drive (with a seed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveConfig {
    /// Name for reports ("MD", "LD").
    pub name: &'static str,
    /// The route.
    pub route: DriveSpec,
    /// GPS time of trajectory time 0 (must be a whole second for the 1 Hz epochs to fall on seconds).
    pub start: GpsTime,
    /// The IMU.
    pub imu: ImuSpec,
    /// IMU sample rate, Hz.
    pub imu_rate_hz: f64,
    /// Simpson sub-steps per IMU sample for the exact increments.
    pub increments_sub_steps: usize,
    /// IMU-to-antenna lever arm, body frame, m.
    pub lever_arm_b_m: Vector3<f64>,
    /// GNSS fixes.
    pub fixes: FixConfig,
    /// Carrier phases (1 Hz, on the whole seconds).
    pub carrier: CarrierConfig,
    /// Wheel speed; `None` for no odometer.
    pub wheel: Option<WheelConfig>,
}

impl DriveConfig {
    /// The paper's medium-dynamics run: SiIMU01 at 100 Hz, RTK at 1 Hz, carrier at 1 Hz, wheel at 10 Hz,
    /// turns every 30 s, 20 minutes including 60 s at rest.
    pub fn medium_dynamics() -> Self {
        Self {
            name: "MD",
            route: DriveSpec::medium_dynamics(),
            // 2004-ish (week 1285), a Tuesday morning.
            start: GpsTime::from_nanos(((1285 * 604_800) as i64 + 200_000) * 1_000_000_000),
            imu: ImuSpec::siimu01(),
            imu_rate_hz: 100.0,
            increments_sub_steps: 4,
            lever_arm_b_m: Vector3::new(0.25, -0.10, -1.20),
            fixes: FixConfig::default(),
            carrier: CarrierConfig::default(),
            wheel: Some(WheelConfig::default()),
        }
    }

    /// The paper's low-dynamics run: as [`DriveConfig::medium_dynamics`] with turns every 2 minutes, 30
    /// minutes.
    pub fn low_dynamics() -> Self {
        Self { name: "LD", route: DriveSpec::low_dynamics(), ..Self::medium_dynamics() }
    }
}

/// A simulated drive: the inputs a navigator reads, and the truth to judge it by.
#[derive(Clone, Debug)]
pub struct SimulatedDrive {
    /// The configuration it came from.
    pub config: DriveConfig,
    /// The seed it came from.
    pub seed: u64,
    /// The route (exact truth at any time, in trajectory seconds).
    pub trajectory: LandVehicle,
    /// The run's constant IMU errors (turn-on biases, scale factors, misalignments, g-sensitivity).
    pub imu_errors: ImuErrors,
    /// Measured IMU samples, back to back from `config.start`.
    pub imu: Vec<ImuSample>,
    /// GNSS fixes of the antenna, 1 Hz.
    pub fixes: Vec<GnssFix>,
    /// Carrier phases, 1 Hz.
    pub carrier: Vec<CarrierEpoch>,
    /// Wheel speeds.
    pub wheel: Vec<WheelSpeed>,
    /// The constellation the phases came from.
    pub constellation: Constellation,
}

/// Independent sub-seeds from one seed (SplitMix64 finaliser): one per random part of the drive.
fn sub_seed(seed: u64, part: u64) -> u64 {
    let mut z = seed ^ part.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl SimulatedDrive {
    /// Simulate a drive, deterministic for `seed` (the same seed gives the same drive bit for bit).
    pub fn simulate(config: &DriveConfig, seed: u64) -> Result<Self, Error> {
        check("IMU rate [Hz]", config.imu_rate_hz, 10.0, 2000.0)?;
        let trajectory = config.route.generate(sub_seed(seed, 1))?;
        let mut model = ImuErrorModel::new(&config.imu, sub_seed(seed, 2))?;
        let n = (config.route.duration_s * config.imu_rate_hz).floor() as usize;
        let ideal = crate::imu::ideal_samples(
            &trajectory,
            config.start,
            0.0,
            config.imu_rate_hz,
            n,
            config.increments_sub_steps,
        )?;
        let imu = ideal.iter().map(|s| model.corrupt(s)).collect();
        let secs = config.route.duration_s.floor() as usize;
        let epochs: Vec<GpsTime> = (1..=secs).map(|k| config.start.add_nanos(k as i64 * 1_000_000_000)).collect();
        let fix_step = (1.0 / config.fixes.rate_hz).round().max(1.0) as usize;
        let fix_epochs: Vec<GpsTime> = epochs.iter().copied().step_by(fix_step).collect();
        let fixes = gnss::simulate_fixes(
            &trajectory,
            config.start,
            &fix_epochs,
            &config.lever_arm_b_m,
            &config.fixes,
            sub_seed(seed, 3),
        )?;
        let constellation = Constellation::gps_nominal(config.start, sub_seed(seed, 4));
        let start = config.start;
        let lever = config.lever_arm_b_m;
        let carrier = gnss::simulate_carrier(
            &constellation,
            &config.carrier,
            &epochs,
            |t| antenna_state(&trajectory.at(t - start), &lever).0,
            sub_seed(seed, 5),
        )?;
        let wheel = match &config.wheel {
            Some(w) => gnss::simulate_wheel(&trajectory, config.start, config.route.duration_s, w, sub_seed(seed, 6))?,
            None => Vec::new(),
        };
        Ok(Self {
            config: *config,
            seed,
            trajectory,
            imu_errors: *model.errors(),
            imu,
            fixes,
            carrier,
            wheel,
            constellation,
        })
    }

    /// The paper's medium-dynamics run (see [`DriveConfig::medium_dynamics`]).
    pub fn medium_dynamics(seed: u64) -> Result<Self, Error> {
        Self::simulate(&DriveConfig::medium_dynamics(), seed)
    }

    /// The paper's low-dynamics run (see [`DriveConfig::low_dynamics`]).
    pub fn low_dynamics(seed: u64) -> Result<Self, Error> {
        Self::simulate(&DriveConfig::low_dynamics(), seed)
    }

    /// The truth (of the IMU) at GPS time `t`.
    pub fn truth(&self, t: GpsTime) -> TruthPoint {
        self.trajectory.at(t - self.config.start)
    }

    /// The true navigation state (of the IMU) at GPS time `t`.
    pub fn truth_state(&self, t: GpsTime) -> NavState {
        let p = self.truth(t);
        NavState { time: t, pos_e_m: p.pos_e_m, vel_e_mps: p.vel_e_mps, att_be: p.att_be }
    }

    /// The true Euler attitude against the local NED frame at `t`.
    pub fn truth_euler(&self, t: GpsTime) -> Euler {
        self.truth_state(t).euler()
    }

    /// The truth as a reference solution at `t`: geodetic position, NED velocity (m/s) and Euler attitude of
    /// the IMU (what a SPAN-type reference file holds).
    pub fn reference(&self, t: GpsTime) -> (ins_core::Geodetic, Vector3<f64>, Euler) {
        let s = self.truth_state(t);
        (s.geodetic(), s.vel_ned_mps(), s.euler())
    }

    /// The IMU samples as a SiIMU01 serial byte stream (sensor axes = body axes, no output latency), with
    /// the receive time of each frame's first byte.
    pub fn siimu01_stream(&self) -> Result<crate::adapt::SiImuStream, Error> {
        crate::adapt::siimu01_stream(&self.imu, &imu_siimu01::Mounting::identity(), 0, 25.0)
    }

    /// The carrier epochs as gnss-obs observation epochs (use with [`crate::adapt::tdcp_config`]).
    pub fn obs_epochs(&self) -> Vec<gnss_obs::ObsEpoch> {
        self.carrier.iter().map(CarrierEpoch::to_obs_epoch).collect()
    }

    /// GPS time of the first motion.
    pub fn first_motion(&self) -> GpsTime {
        self.config.start.add_seconds(self.trajectory.first_motion_s())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ins_core::Mechanizer;

    fn short(name: &'static str) -> DriveConfig {
        let mut c = if name == "MD" { DriveConfig::medium_dynamics() } else { DriveConfig::low_dynamics() };
        c.route.duration_s = 300.0;
        c
    }

    #[test]
    fn a_drive_is_reproducible_and_complete() {
        let cfg = short("MD");
        let a = SimulatedDrive::simulate(&cfg, 77).unwrap();
        let b = SimulatedDrive::simulate(&cfg, 77).unwrap();
        assert_eq!(a.imu, b.imu);
        assert_eq!(a.fixes, b.fixes);
        assert_eq!(a.carrier, b.carrier);
        assert_eq!(a.wheel, b.wheel);
        assert_eq!(a.imu.len(), 30_000);
        assert_eq!(a.fixes.len(), 300);
        assert_eq!(a.carrier.len(), 300);
        assert_eq!(a.wheel.len(), 3000);
        assert!(a.carrier.iter().all(|e| e.obs.len() >= 5));
        // Samples are back to back from the start.
        assert_eq!(a.imu[0].t_start(), cfg.start);
        assert!(a.imu.windows(2).all(|w| w[1].t_start() == w[0].t_end));
        // Fixes are the antenna to a few centimetres.
        for f in &a.fixes {
            let (ant, _) = antenna_state(&a.truth(f.time), &cfg.lever_arm_b_m);
            assert!((f.pos_e_m - ant).norm() < 0.15);
        }
        let c = SimulatedDrive::simulate(&cfg, 78).unwrap();
        assert_ne!(a.imu, c.imu);
    }

    #[test]
    fn compensated_perfectly_known_errors_mechanize_close_to_the_truth() {
        // With the noise-free part of the errors compensated exactly, a free INS on the SiIMU01 stays within
        // what the remaining noise and bias instability explain: Table 5/6 give metres after 30 s; after 10 s
        // the budget is well under 2 m.
        let mut cfg = short("LD");
        cfg.imu.gyro.g_sensitivity_radps_per_mps2 = 0.0;
        let d = SimulatedDrive::simulate(&cfg, 5).unwrap();
        let comp = d.imu_errors.compensation().unwrap();
        let t_start = d.first_motion().add_seconds(30.0);
        let mut ins = Mechanizer::new(d.truth_state(t_start)).unwrap();
        for s in d.imu.iter().filter(|s| s.t_start() >= t_start).take(1000) {
            ins.step(&comp.apply(s)).unwrap();
        }
        let err = (ins.state().pos_e_m - d.truth(ins.state().time).pos_e_m).norm();
        assert!(err < 2.0, "{err}");
    }
}
