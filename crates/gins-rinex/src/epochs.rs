//! From RINEX records to the carrier-phase models' [`ObsEpoch`]s: one signal, satellite states from the
//! broadcast ephemeris, lock time from the cycle-slip detection.
//!
//! For each epoch and each satellite of the chosen system that has the signal's phase and code:
//! - `phase_cycles` is the RINEX phase (it follows the range: [`PhaseSign::SameAsRange`]);
//! - the satellite state is [`EphemerisSet::transmit_state`] at the transmit time of the code
//!   pseudorange, so the epochs go with [`SatStateEpoch::TransmitTimeTransmitFrame`] (use
//!   [`tdcp_config`]);
//! - `cn0_dbhz` is the signal's `S` observation (dB-Hz in RINEX 3), else its SSI mapped to the middle of
//!   the RINEX 3 band (`6 ssi + 3` dB-Hz), else 0 (such a satellite is never the reference);
//! - `lock_time_s` is the time since the start of the satellite's current arc. An arc ends at a cycle
//!   slip ([`SlipKind`]): loss-of-lock bit 0 on the phase, a gap (the satellite missing from the previous
//!   epoch, or more than [`SlipOptions::max_gap_s`] since its last phase), an epoch with the power-failure
//!   flag, and, when a second frequency is configured and observed, a jump of the geometry-free phase
//!   `lambda_1 L_1 - lambda_2 L_2` from its linear prediction off the two previous epochs, or of the
//!   Melbourne-Wubbena combination from its arc mean. At a slip the lock time restarts at 0, which the
//!   models read as a lock reset ([`gnss_obs::tdcp::lock_continuous`]).
//! - the arc also restarts where the satellite's broadcast ephemeris changes (another `toe` or IODE
//!   selected): the modelled range jumps there by decimetres (two uploads disagree by the broadcast
//!   orbit and clock error), which a time difference across the change would take for motion. These
//!   breaks are counted apart from the slips ([`SlipCount::ephemeris_change`]).
//!
//! Satellites left out (no usable ephemeris, a pseudorange outside 1000-100 000 km) are counted per
//! satellite in [`Conversion::rejected`], never dropped silently.

use std::collections::BTreeMap;

use gnss_obs::{EphemerisSet, GnssSystem, GroupDelay, ObsEpoch, PhaseSign, SatObs, SatStateEpoch, SvId, TdcpConfig};
use ins_core::GpsTime;

use crate::error::Error;
use crate::obs::{EpochFlag, ObsFile, ObsValue};

const C: f64 = gnss_obs::SPEED_OF_LIGHT_MPS;
/// GPS carrier frequencies, Hz.
const F_L1_HZ: f64 = 1575.42e6;
const F_L2_HZ: f64 = 1227.60e6;

/// The second frequency used only for cycle-slip detection.
#[derive(Clone, Debug, PartialEq)]
pub struct SecondFrequency {
    /// Phase observation codes, first found in the header wins (`L2W`, `L2`).
    pub phase: Vec<String>,
    /// Code observation codes (`C2W`, `P2`).
    pub code: Vec<String>,
    /// Carrier wavelength, m.
    pub wavelength_m: f64,
}

/// Which signal becomes the [`ObsEpoch`]s.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalChoice {
    /// The system. Only GPS has satellite states (GPS broadcast ephemeris).
    pub system: GnssSystem,
    /// Phase observation codes, first found in the header wins (`L1C`, `L1`).
    pub phase: Vec<String>,
    /// Pseudorange codes (`C1C`, `C1`).
    pub code: Vec<String>,
    /// Signal-strength codes (`S1C`, `S1`).
    pub snr: Vec<String>,
    /// Carrier wavelength, m.
    pub wavelength_m: f64,
    /// Which group delay the satellite clock gets.
    pub group_delay: GroupDelay,
    /// Phase standard deviation given to every observation, cycles (RINEX has none; default 0.01 cycle,
    /// 2 mm on L1, the thermal noise of a geodetic receiver; the models' elevation-dependent floor
    /// usually dominates).
    pub phase_sigma_cycles: f64,
    /// A second frequency for the geometry-free and Melbourne-Wubbena slip tests.
    pub second: Option<SecondFrequency>,
    /// Single frequency, or the ionosphere-free combination with the second frequency.
    pub combination: Combination,
}

/// Which carrier and code the epochs carry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Combination {
    /// The first frequency's phase and code as observed.
    Single,
    /// The first-order ionosphere-free combinations `(f1^2 X1 - f2^2 X2) / (f1^2 - f2^2)` of phase (in
    /// metres, given in cycles of the first wavelength: `phase_cycles = Phi_IF / lambda_1`, which the
    /// models multiply back) and code, with the satellite clock for the combination (no group delay).
    /// The ambiguity is no longer an integer, which time differences do not need; the noise is about
    /// three times that of L1 (the phase sigma is scaled by `sqrt(a1^2 + a2^2)`, 2.98 for L1/L2).
    IonosphereFree,
}

impl SignalChoice {
    /// GPS L1 C/A (RINEX 3 `C1C L1C S1C`, RINEX 2 `C1 L1 S1`), with L2 P(Y) (`C2W L2W`, `P2 L2`) for the
    /// dual-frequency slip tests where the file has it.
    pub fn gps_l1ca() -> Self {
        let v = |s: &[&str]| s.iter().map(|x| x.to_string()).collect();
        Self {
            system: GnssSystem::Gps,
            phase: v(&["L1C", "L1"]),
            code: v(&["C1C", "C1"]),
            snr: v(&["S1C", "S1"]),
            wavelength_m: C / F_L1_HZ,
            group_delay: GroupDelay::L1,
            phase_sigma_cycles: 0.01,
            second: Some(SecondFrequency {
                phase: v(&["L2W", "L2"]),
                code: v(&["C2W", "P2"]),
                wavelength_m: C / F_L2_HZ,
            }),
            combination: Combination::Single,
        }
    }

    /// The GPS L1/L2 P(Y) ionosphere-free combination (RINEX 3 `L1C C1W|C1C` with `L2W C2W`, RINEX 2
    /// `L1 P1|C1` with `L2 P2`). Satellites without both frequencies are left out.
    pub fn gps_l1l2_ionosphere_free() -> Self {
        let v = |s: &[&str]| s.iter().map(|x| x.to_string()).collect();
        Self {
            code: v(&["C1W", "C1C", "P1", "C1"]),
            group_delay: GroupDelay::IonosphereFree,
            combination: Combination::IonosphereFree,
            ..Self::gps_l1ca()
        }
    }
}

/// Settings of the cycle-slip detection.
#[derive(Clone, Debug, PartialEq)]
pub struct SlipOptions {
    /// Longest time between two phases of an arc, s (default: 1.5 times the header interval, or 1.5 times
    /// the median epoch spacing when the header has none).
    pub max_gap_s: Option<f64>,
    /// Geometry-free jump threshold, m (default 0.10 m: about half the smallest one-cycle jump on one
    /// frequency, 0.19 m for L1 alone and 0.24 m for L2 alone, leaving as much margin for the ionosphere
    /// as for the slip. On the polar station of the tests the ionosphere's departure from the linear
    /// prediction over 30 s exceeds 0.05 m often enough to break the arcs twice as often as the
    /// loss-of-lock flags do. A slip of both carriers by one cycle (0.054 m) passes; it is 0.19 m on L1
    /// and 0.11 m on the ionosphere-free phase, which the models' residual tests catch).
    pub geometry_free_m: f64,
    /// Melbourne-Wubbena jump threshold from the arc mean, wide-lane cycles (default 4: the combination's
    /// noise is that of the code, about 0.3 m = 0.35 cycle for a geodetic receiver, plus multipath; 4
    /// cycles is above 5 sigma at low elevation; it catches the slips of `N1 - N2` the geometry-free test
    /// can miss).
    pub melbourne_wubbena_cycles: f64,
}

impl Default for SlipOptions {
    fn default() -> Self {
        Self { max_gap_s: None, geometry_free_m: 0.10, melbourne_wubbena_cycles: 4.0 }
    }
}

/// Why an arc ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SlipKind {
    /// Loss-of-lock indicator bit 0 on the phase.
    LossOfLock,
    /// The satellite was missing, or too long since its last phase.
    Gap,
    /// The epoch has the power-failure flag.
    PowerFailure,
    /// Geometry-free phase jump.
    GeometryFree,
    /// Melbourne-Wubbena jump.
    MelbourneWubbena,
}

/// Why an arc ended: a cycle slip, or a change of the broadcast ephemeris.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ArcBreak {
    Slip(SlipKind),
    EphemerisChange,
}

/// Cycle slips and arcs of one satellite.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SlipCount {
    /// Epochs with the signal's phase and code and a satellite state.
    pub epochs: usize,
    /// Continuous arcs (the first, plus one after every slip or ephemeris change).
    pub arcs: usize,
    /// Slips flagged by the loss-of-lock indicator.
    pub loss_of_lock: usize,
    /// Arcs broken by a gap.
    pub gap: usize,
    /// Slips at power-failure epochs.
    pub power_failure: usize,
    /// Slips found by the geometry-free test (and not flagged before it).
    pub geometry_free: usize,
    /// Slips found by the Melbourne-Wubbena test (and not by the ones before it).
    pub melbourne_wubbena: usize,
    /// Arcs ended by a change of the broadcast ephemeris (not a slip; see [`to_obs_epochs`]).
    pub ephemeris_change: usize,
}

impl SlipCount {
    /// All slips (every arc but the first).
    pub fn slips(&self) -> usize {
        self.loss_of_lock + self.gap + self.power_failure + self.geometry_free + self.melbourne_wubbena
    }
}

/// Observations left out of the epochs, per satellite.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Rejected {
    /// No healthy ephemeris covering the time.
    pub no_ephemeris: usize,
    /// A pseudorange or state the ephemeris could not use.
    pub bad_code: usize,
}

/// One epoch of the chosen signal.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalEpoch {
    /// The models' epoch.
    pub epoch: ObsEpoch,
    /// The code pseudorange of each satellite of `epoch.sats` (same order), m.
    pub pseudorange_m: Vec<f64>,
}

/// The result of [`to_obs_epochs`].
#[derive(Clone, Debug, PartialEq)]
pub struct Conversion {
    /// The observation codes used: phase, code, signal strength (if any), second phase and code (if any).
    pub codes: Vec<String>,
    /// Epochs in time order (an epoch with no usable satellite is kept, empty).
    pub epochs: Vec<SignalEpoch>,
    /// Arcs and slips per satellite.
    pub slips: BTreeMap<SvId, SlipCount>,
    /// Observations left out per satellite.
    pub rejected: BTreeMap<SvId, Rejected>,
}

impl Conversion {
    /// Total slips over all satellites.
    pub fn total_slips(&self) -> usize {
        self.slips.values().map(SlipCount::slips).sum()
    }
}

/// The carrier-phase models' settings for epochs made by [`to_obs_epochs`]: RINEX phase sign and
/// satellites at transmit time in the transmit-time frame; the other settings at their defaults.
pub fn tdcp_config() -> TdcpConfig {
    TdcpConfig::new(PhaseSign::SameAsRange, SatStateEpoch::TransmitTimeTransmitFrame)
}

/// The ionosphere-free coefficients `a1 = f1^2 / (f1^2 - f2^2)`, `a2 = f2^2 / (f1^2 - f2^2)`.
fn if_coefficients(f1: f64, f2: f64) -> (f64, f64) {
    let d = f1 * f1 - f2 * f2;
    (f1 * f1 / d, f2 * f2 / d)
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

struct Track {
    last_time: GpsTime,
    last_epoch: usize,
    toe: GpsTime,
    iode: u32,
    arc_start: GpsTime,
    /// geometry-free values (time, m) of the arc, the last two
    gf: Vec<(GpsTime, f64)>,
    /// Melbourne-Wubbena running mean (cycles) and count
    mw_mean: f64,
    mw_n: usize,
}

/// Turn an observation file into [`ObsEpoch`]s of one signal with satellite states from `nav`.
pub fn to_obs_epochs(
    obs: &ObsFile,
    nav: &EphemerisSet,
    choice: &SignalChoice,
    slip: &SlipOptions,
) -> Result<Conversion, Error> {
    if choice.system != GnssSystem::Gps {
        return Err(Error::Unsupported {
            file: obs.file.clone(),
            line: 0,
            what: format!("satellite states for system {} (GPS broadcast ephemeris only)", choice.system),
        });
    }
    let sys = choice.system;
    let h = &obs.header;
    let missing = |codes: &[String]| Error::MissingSignal {
        file: obs.file.clone(),
        system: sys,
        wanted: codes.join(" or "),
        available: h.types(sys).to_vec(),
    };
    let (i_phase, c_phase) = h.find_type(sys, &strs(&choice.phase)).ok_or_else(|| missing(&choice.phase))?;
    let (i_code, c_code) = h.find_type(sys, &strs(&choice.code)).ok_or_else(|| missing(&choice.code))?;
    let snr = h.find_type(sys, &strs(&choice.snr));
    let second = choice.second.as_ref().and_then(|s| {
        let p = h.find_type(sys, &strs(&s.phase))?;
        let c = h.find_type(sys, &strs(&s.code))?;
        Some((p, c, s.wavelength_m))
    });
    if choice.combination == Combination::IonosphereFree && second.is_none() {
        let wanted = choice.second.as_ref().map_or(Vec::new(), |s| s.phase.clone());
        return Err(missing(&wanted));
    }
    let mut codes = vec![c_phase, c_code];
    codes.extend(snr.iter().map(|s| s.1.clone()));
    if let Some((p, c, _)) = &second {
        codes.push(p.1.clone());
        codes.push(c.1.clone());
    }
    let max_gap_s = match (slip.max_gap_s, h.interval_s) {
        (Some(g), _) => g,
        (None, Some(i)) if i > 0.0 => 1.5 * i,
        _ => {
            let mut d: Vec<f64> = obs.epochs.windows(2).map(|w| w[1].time - w[0].time).collect();
            d.sort_by(f64::total_cmp);
            1.5 * d.get(d.len() / 2).copied().unwrap_or(1.0)
        }
    };
    let lam1 = choice.wavelength_m;
    let f1 = C / lam1;
    let sigma_scale = match (choice.combination, &second) {
        (Combination::IonosphereFree, Some((_, _, lam2))) => {
            let (a1, a2) = if_coefficients(f1, C / lam2);
            (a1 * a1 + a2 * a2).sqrt()
        }
        _ => 1.0,
    };

    let mut tracks: BTreeMap<SvId, Track> = BTreeMap::new();
    let mut slips: BTreeMap<SvId, SlipCount> = BTreeMap::new();
    let mut rejected: BTreeMap<SvId, Rejected> = BTreeMap::new();
    let mut epochs = Vec::with_capacity(obs.epochs.len());
    for (k, rec) in obs.epochs.iter().enumerate() {
        let t = rec.time;
        let mut sats = Vec::new();
        let mut prs = Vec::new();
        for s in rec.sats.iter().filter(|s| s.sat.system() == sys) {
            let get = |i: usize| -> Option<ObsValue> { s.values.get(i).copied().flatten() };
            let (Some(phase), Some(code)) = (get(i_phase), get(i_code)) else { continue };
            let (phase_cycles, code_m) = match (choice.combination, &second) {
                (Combination::IonosphereFree, Some(((ip2, _), (ic2, _), lam2))) => {
                    let (Some(p2), Some(c2)) = (get(*ip2), get(*ic2)) else { continue };
                    let (a1, a2) = if_coefficients(f1, C / lam2);
                    let phi_m = a1 * lam1 * phase.value - a2 * lam2 * p2.value;
                    (phi_m / lam1, a1 * code.value - a2 * c2.value)
                }
                _ => (phase.value, code.value),
            };
            let state = match nav.transmit_state(s.sat.prn(), t, code_m, choice.group_delay) {
                Ok(st) => st,
                Err(gnss_obs::Error::NoEphemeris { .. }) => {
                    rejected.entry(s.sat).or_default().no_ephemeris += 1;
                    continue;
                }
                Err(_) => {
                    rejected.entry(s.sat).or_default().bad_code += 1;
                    continue;
                }
            };
            // second frequency, for the slip tests
            let dual = second.as_ref().and_then(|((ip2, _), (ic2, _), lam2)| {
                let (p2, c2) = (get(*ip2)?, get(*ic2)?);
                let f2 = C / lam2;
                let gf = lam1 * phase.value - lam2 * p2.value;
                let mw_m = (f1 * lam1 * phase.value - f2 * lam2 * p2.value) / (f1 - f2)
                    - (f1 * code.value + f2 * c2.value) / (f1 + f2);
                let lam_w = C / (f1 - f2);
                Some((gf, mw_m / lam_w, p2.lli))
            });
            let count = slips.entry(s.sat).or_default();
            count.epochs += 1;
            let reason = match tracks.get(&s.sat) {
                None => None,
                Some(tr) => {
                    let lli = phase.lli | dual.map_or(0, |d| d.2);
                    if rec.flag == EpochFlag::PowerFailure {
                        Some(ArcBreak::Slip(SlipKind::PowerFailure))
                    } else if k == 0 || tr.last_epoch != k - 1 || t - tr.last_time > max_gap_s {
                        Some(ArcBreak::Slip(SlipKind::Gap))
                    } else if lli & 1 == 1 {
                        Some(ArcBreak::Slip(SlipKind::LossOfLock))
                    } else if let Some((gf, mw, _)) = dual {
                        let gf_jump = match tr.gf.as_slice() {
                            [.., (t1, g1), (t2, g2)] => {
                                let pred = g2 + (g2 - g1) * ((t - *t2) / (*t2 - *t1));
                                (gf - pred).abs() > slip.geometry_free_m
                            }
                            [(_, g2)] => (gf - g2).abs() > slip.geometry_free_m,
                            [] => false,
                        };
                        if gf_jump {
                            Some(ArcBreak::Slip(SlipKind::GeometryFree))
                        } else if tr.mw_n > 0 && (mw - tr.mw_mean).abs() > slip.melbourne_wubbena_cycles {
                            Some(ArcBreak::Slip(SlipKind::MelbourneWubbena))
                        } else {
                            None
                        }
                    } else {
                        None
                    }
                    .or(if state.toe != tr.toe || state.iode != tr.iode {
                        Some(ArcBreak::EphemerisChange)
                    } else {
                        None
                    })
                }
            };
            let new_arc = !tracks.contains_key(&s.sat) || reason.is_some();
            match reason {
                Some(ArcBreak::Slip(SlipKind::LossOfLock)) => count.loss_of_lock += 1,
                Some(ArcBreak::Slip(SlipKind::Gap)) => count.gap += 1,
                Some(ArcBreak::Slip(SlipKind::PowerFailure)) => count.power_failure += 1,
                Some(ArcBreak::Slip(SlipKind::GeometryFree)) => count.geometry_free += 1,
                Some(ArcBreak::Slip(SlipKind::MelbourneWubbena)) => count.melbourne_wubbena += 1,
                Some(ArcBreak::EphemerisChange) => count.ephemeris_change += 1,
                None => {}
            }
            if new_arc {
                count.arcs += 1;
                tracks.insert(
                    s.sat,
                    Track {
                        last_time: t,
                        last_epoch: k,
                        toe: state.toe,
                        iode: state.iode,
                        arc_start: t,
                        gf: Vec::new(),
                        mw_mean: 0.0,
                        mw_n: 0,
                    },
                );
            }
            let tr = tracks.get_mut(&s.sat).expect("inserted above");
            tr.last_time = t;
            tr.last_epoch = k;
            match dual {
                Some((gf, mw, _)) => {
                    tr.gf.push((t, gf));
                    if tr.gf.len() > 2 {
                        tr.gf.remove(0);
                    }
                    tr.mw_n += 1;
                    tr.mw_mean += (mw - tr.mw_mean) / tr.mw_n as f64;
                }
                None => {
                    // without the second frequency the history no longer joins up: start it again
                    tr.gf.clear();
                }
            }
            let cn0_dbhz = snr
                .as_ref()
                .and_then(|(i, _)| get(*i))
                .map(|v| v.value)
                .or(if phase.ssi > 0 { Some(6.0 * phase.ssi as f64 + 3.0) } else { None })
                .unwrap_or(0.0);
            sats.push(SatObs {
                sv: s.sat,
                phase_cycles,
                phase_sigma_cycles: choice.phase_sigma_cycles * sigma_scale,
                wavelength_m: lam1,
                cn0_dbhz,
                lock_time_s: t - tr.arc_start,
                sat_pos_e_m: state.pos_e_m,
                sat_vel_e_mps: state.vel_e_mps,
                sat_clock_s: state.clock_s,
            });
            prs.push(code_m);
        }
        epochs.push(SignalEpoch { epoch: ObsEpoch { time: t, sats }, pseudorange_m: prs });
    }
    Ok(Conversion { codes, epochs, slips, rejected })
}
