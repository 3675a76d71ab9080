//! Running the navigator over a recording: the streams merged in time order, IMU samples split at
//! measurement epochs, and checkpoints ([`Session`] is `Clone`) for the outage sweep.

use std::sync::Arc;

use gnss_obs::SvId;
use gnss_obs::tdcp::ObsEpoch;
use ins_core::{GpsTime, ImuSample};
use nalgebra::Vector3;

use crate::input::{GnssFix, OdometerSpeed, ReferencePoint, VelocityFix};
use crate::nav::{NavError, Navigator, Observation, Outcome};

/// Which physical point a reference trajectory describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum ReferencePointKind {
    /// The GNSS antenna (an RTK solution used as the reference).
    Antenna,
    /// The IMU (an INS reference such as NovAtel INSPVA, or a simulation's truth).
    #[default]
    Imu,
}

/// All the inputs of one run, in time order, in the navigator's conventions.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// A name for reports.
    pub name: String,
    /// IMU samples (body frame, strictly increasing end times).
    pub imu: Vec<ImuSample>,
    /// GNSS position fixes (with velocity where the source has it).
    pub fixes: Vec<GnssFix>,
    /// GNSS velocities from a separate source.
    pub velocities: Vec<VelocityFix>,
    /// 1-sigma of the separate velocities (per NED axis), m/s.
    pub velocity_sigma_mps: f64,
    /// Carrier-phase epochs.
    pub carrier: Vec<Arc<ObsEpoch>>,
    /// Wheel speeds.
    pub wheel: Vec<OdometerSpeed>,
    /// Reference trajectory (not used by the filter).
    pub reference: Vec<ReferencePoint>,
    /// Which point the reference describes.
    pub reference_point: ReferencePointKind,
}

impl Recording {
    /// The reference point at `t` (within 20 ms, the protocol's tolerance), by binary search.
    pub fn reference_at(&self, t: GpsTime) -> Option<&ReferencePoint> {
        nearest(&self.reference, t, |r| r.time, 0.020)
    }

    /// The sweep's T0: the first whole GPS second with a fix after the IMU starts, so that outages start on
    /// fix epochs (`None` without IMU samples or without such a fix).
    pub fn sweep_t0(&self) -> Option<GpsTime> {
        let imu0 = self.imu.first()?.t_start();
        self.fixes.iter().map(|f| f.time.add_nanos(500_000_000).floor_second()).find(|&t| t > imu0)
    }

    /// Keep only the fix nearest each whole GPS second, within 20 ms (the sweep protocol's 1 Hz rule).
    pub fn fixes_at_whole_seconds(&self) -> Vec<GnssFix> {
        let mut out: Vec<GnssFix> = Vec::new();
        for f in &self.fixes {
            let sec = f.time.add_nanos(500_000_000).floor_second();
            let d = f.time.seconds_since(sec).abs();
            if d > 0.020 {
                continue;
            }
            match out.last_mut() {
                Some(last) if last.time.add_nanos(500_000_000).floor_second() == sec => {
                    if d < last.time.seconds_since(sec).abs() {
                        *last = *f;
                    }
                }
                _ => out.push(*f),
            }
        }
        out
    }
}

/// The element of a time-sorted slice nearest `t`, if within `tol_s`.
pub fn nearest<T>(v: &[T], t: GpsTime, key: impl Fn(&T) -> GpsTime, tol_s: f64) -> Option<&T> {
    let i = v.partition_point(|x| key(x) < t);
    let mut best: Option<&T> = None;
    for j in [i.wrapping_sub(1), i] {
        if let Some(x) = v.get(j) {
            let d = key(x).seconds_since(t).abs();
            if d <= tol_s && best.is_none_or(|b| d < key(b).seconds_since(t).abs()) {
                best = Some(x);
            }
        }
    }
    best
}

/// Which measurements a stretch of a run uses.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Policy {
    /// GNSS position fixes.
    pub positions: bool,
    /// GNSS velocities (for heading initialisation and validation; as updates if the navigator says so).
    pub velocities: bool,
    /// Carrier-phase double differences: `None` off, `Some(None)` all satellites, `Some(Some(list))` only
    /// these.
    pub carrier: Option<Option<Vec<SvId>>>,
    /// Wheel speed.
    pub wheel: bool,
    /// Non-holonomic constraint at each fix epoch.
    pub nhc: bool,
}

impl Policy {
    /// Everything the recording has, except carrier phase and wheel speed.
    pub fn gnss_only() -> Self {
        Self { positions: true, velocities: true, carrier: None, wheel: false, nhc: false }
    }
}

/// Problems met while running that did not stop the run (each counted and the first few kept).
#[derive(Clone, Debug, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RunLog {
    /// Measurement errors (bad values, models that refused) with their text.
    pub measurement_errors: u64,
    /// The first messages.
    pub first_messages: Vec<String>,
}

impl RunLog {
    fn note(&mut self, e: &NavError) {
        self.note_text(&e.to_string());
    }

    fn note_text(&mut self, why: &str) {
        self.measurement_errors += 1;
        if self.first_messages.len() < 10 {
            self.first_messages.push(why.to_string());
        }
    }
}

/// A navigator with its read positions in a [`Recording`]. Cloning it is a checkpoint.
#[derive(Clone, Debug)]
pub struct Session {
    /// The navigator.
    pub nav: Navigator,
    imu_i: usize,
    pending: Option<ImuSample>,
    fix_i: usize,
    vel_i: usize,
    car_i: usize,
    wheel_i: usize,
    /// What went wrong along the way.
    pub log: RunLog,
}

impl Session {
    /// A session at the start of a recording.
    pub fn new(nav: Navigator) -> Self {
        Self { nav, imu_i: 0, pending: None, fix_i: 0, vel_i: 0, car_i: 0, wheel_i: 0, log: RunLog::default() }
    }

    /// The time of the last IMU sample end processed.
    pub fn time(&self) -> Option<GpsTime> {
        self.nav.imu_time()
    }

    /// Advance the INS to exactly `t` (splitting the sample that spans it), calling `on_imu` after each
    /// (part of a) sample is mechanized.
    fn advance_imu_to(
        &mut self,
        rec: &Recording,
        t: GpsTime,
        on_imu: &mut dyn FnMut(&Navigator),
    ) -> Result<(), NavError> {
        loop {
            let s = match self.pending {
                Some(p) => p,
                None => match rec.imu.get(self.imu_i) {
                    Some(s) => *s,
                    None => return Ok(()),
                },
            };
            if s.t_end <= t {
                self.nav.imu(&s)?;
                on_imu(&self.nav);
                if self.pending.take().is_none() {
                    self.imu_i += 1;
                }
                continue;
            }
            if s.t_start() < t {
                if self.nav.imu_time().is_some_and(|now| now >= t) {
                    return Ok(());
                }
                let (a, b) = s.split_at(t)?;
                self.nav.imu(&a)?;
                on_imu(&self.nav);
                if self.pending.take().is_none() {
                    self.imu_i += 1;
                }
                self.pending = Some(b);
            }
            return Ok(());
        }
    }

    /// Run until `t_stop` (inclusive) with a measurement policy; `on_epoch` is called after each GNSS fix
    /// epoch has been processed (whether the fix was used or withheld), with the fix time.
    pub fn run_until(
        &mut self,
        rec: &Recording,
        t_stop: GpsTime,
        policy: &Policy,
        fixes: &[GnssFix],
        on_epoch: &mut dyn FnMut(&Navigator, GpsTime),
    ) -> Result<(), NavError> {
        self.run_until_with_imu(rec, t_stop, policy, fixes, on_epoch, &mut |_| {})
    }

    /// [`Session::run_until`], with `on_imu` called after every IMU sample is mechanized, for output at the
    /// IMU rate: at each sample end, and at each measurement epoch inside a sample after its first part
    /// (there before the epoch's measurements are applied; `on_epoch` follows with the updated state).
    /// The solution between measurement epochs is the mechanization of the corrected state.
    pub fn run_until_with_imu(
        &mut self,
        rec: &Recording,
        t_stop: GpsTime,
        policy: &Policy,
        fixes: &[GnssFix],
        on_epoch: &mut dyn FnMut(&Navigator, GpsTime),
        on_imu: &mut dyn FnMut(&Navigator),
    ) -> Result<(), NavError> {
        loop {
            let next = [
                fixes.get(self.fix_i).map(|f| f.time),
                rec.velocities.get(self.vel_i).map(|v| v.time),
                rec.carrier.get(self.car_i).map(|c| c.time),
                rec.wheel.get(self.wheel_i).map(|w| w.time),
            ]
            .into_iter()
            .flatten()
            .min();
            let t = match next {
                Some(t) if t <= t_stop => t,
                _ => {
                    self.advance_imu_to(rec, t_stop, on_imu)?;
                    return Ok(());
                }
            };
            self.advance_imu_to(rec, t, on_imu)?;
            let at_epoch = self.nav.imu_time() == Some(t);
            // Every stream's events at this time are pushed, then applied together in the navigator's
            // canonical order (the order of the pushes does not matter).
            let mut fix_epoch = false;
            let mut obs: Vec<Observation> = Vec::new();
            while let Some(f) = fixes.get(self.fix_i).filter(|f| f.time == t) {
                self.fix_i += 1;
                fix_epoch = true;
                if policy.positions && at_epoch {
                    obs.push(Observation::Position(*f));
                }
                if policy.velocities
                    && at_epoch
                    && let (Some(v), Some(s)) = (f.vel_ned_mps, f.sigma_vel_ned_mps)
                {
                    obs.push(Observation::Velocity { time: t, vel_ned_mps: v, sigma_ned_mps: s });
                }
            }
            while let Some(v) = rec.velocities.get(self.vel_i).filter(|v| v.time == t) {
                self.vel_i += 1;
                if policy.velocities && at_epoch {
                    let s = Vector3::repeat(rec.velocity_sigma_mps);
                    obs.push(Observation::Velocity { time: t, vel_ned_mps: v.vel_ned_mps, sigma_ned_mps: s });
                }
            }
            while let Some(c) = rec.carrier.get(self.car_i).filter(|c| c.time == t) {
                self.car_i += 1;
                match (&policy.carrier, at_epoch) {
                    (Some(sel), true) => obs.push(Observation::Carrier { obs: c.clone(), select: sel.clone() }),
                    _ => self.nav.end_carrier()?,
                }
            }
            while let Some(w) = rec.wheel.get(self.wheel_i).filter(|w| w.time == t) {
                self.wheel_i += 1;
                if policy.wheel && at_epoch {
                    obs.push(Observation::Wheel(*w));
                }
            }
            if fix_epoch && policy.nhc && at_epoch {
                obs.push(Observation::Nhc { time: t });
            }
            for o in obs {
                if let Err(e) = self.nav.push(o) {
                    self.log.note(&e);
                }
            }
            let report = self.nav.end_epoch()?;
            for (_, o) in &report.outcomes {
                if let Outcome::Refused(why) = o {
                    self.log.note_text(why);
                }
            }
            if fix_epoch {
                on_epoch(&self.nav, t);
            }
        }
    }
}
