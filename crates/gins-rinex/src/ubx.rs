//! u-blox UBX: NAV-PVT (the receiver's fix, velocity and accuracies) and RXM-RAWX (raw pseudorange,
//! carrier phase, Doppler, lock time, C/N0), decoded from a byte stream, and RAWX epochs into the
//! carrier-phase models' [`ObsEpoch`]s.
//!
//! Written from the u-blox protocol description (u-blox 8 / M8 and F9 HPG interface descriptions,
//! sections "UBX Frame Structure", "UBX-NAV-PVT", "UBX-RXM-RAWX") rather than with the `ublox` crate,
//! whose current release (0.10) needs Rust 1.88 where the workspace promises 1.85; the two messages are
//! a few dozen fixed-offset fields, each read in one place below.
//!
//! Frame: `B5 62`, class, id, payload length (u16 little endian), payload, and the 8-bit Fletcher
//! checksum `CK_A, CK_B` over class to the end of the payload. The [`UbxDecoder`] takes any chunking of
//! the bytes; after garbage, a length over [`MAX_PAYLOAD`] or a bad checksum it drops one byte and looks
//! for the next sync, so the next good frame is never lost.
//!
//! Carrier phase: RAWX `cpMes` grows with the range (u-blox initialises it near the pseudorange), so
//! the epochs go with [`PhaseSign::SameAsRange`](gnss_obs::PhaseSign) as RINEX does ([`crate::tdcp_config`]).

use std::collections::BTreeMap;

use gnss_obs::{EphemerisSet, GnssSystem, GroupDelay, ObsEpoch, SatObs, SvId};
use ins_core::{Geodetic, GpsTime};
use nalgebra::Vector3;

use crate::epochs::{Conversion, Rejected, SignalEpoch, SlipCount};
use crate::error::Error;

/// Largest payload the decoder accepts, bytes (RXM-RAWX with 255 measurements is 8176 bytes).
pub const MAX_PAYLOAD: usize = 8192;

/// A decoded UBX message.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum UbxMessage {
    /// UBX-NAV-PVT (class 0x01, id 0x07).
    NavPvt(NavPvt),
    /// UBX-RXM-RAWX (class 0x02, id 0x15).
    RxmRawx(RawxEpoch),
    /// A valid frame of another message.
    Other {
        /// Message class.
        class: u8,
        /// Message id.
        id: u8,
        /// Payload length, bytes.
        len: usize,
    },
}

/// GNSS fix type of NAV-PVT.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FixType {
    /// 0: no fix.
    NoFix,
    /// 1: dead reckoning only.
    DeadReckoning,
    /// 2: 2-D fix.
    Fix2d,
    /// 3: 3-D fix.
    Fix3d,
    /// 4: GNSS and dead reckoning combined.
    GnssDeadReckoning,
    /// 5: time only.
    TimeOnly,
}

/// UBX-NAV-PVT: the receiver's navigation solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NavPvt {
    /// GPS time of the solution (week from the UTC date, time of week from `iTOW`).
    pub time: GpsTime,
    /// Fix type.
    pub fix_type: FixType,
    /// `gnssFixOK`: the fix is within the receiver's accuracy masks.
    pub fix_ok: bool,
    /// Satellites used.
    pub num_sv: u8,
    /// Position, WGS84, ellipsoidal height.
    pub position: Geodetic,
    /// Height above mean sea level, m.
    pub height_msl_m: f64,
    /// Velocity north, east, down, m/s.
    pub vel_ned_mps: Vector3<f64>,
    /// Horizontal accuracy estimate (1 sigma), m.
    pub h_acc_m: f64,
    /// Vertical accuracy estimate, m.
    pub v_acc_m: f64,
    /// Speed accuracy estimate, m/s.
    pub s_acc_mps: f64,
}

/// One RXM-RAWX measurement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RawxMeas {
    /// The satellite (`None` for a system the models do not name).
    pub sv: Option<SvId>,
    /// u-blox GNSS id (0 GPS, 1 SBAS, 2 Galileo, 3 BeiDou, 5 QZSS, 6 GLONASS).
    pub gnss_id: u8,
    /// Signal id (GPS: 0 L1 C/A, 3 L2 CL, 4 L2 CM).
    pub sig_id: u8,
    /// Pseudorange, m.
    pub pseudorange_m: f64,
    /// Carrier phase, cycles (follows the range).
    pub phase_cycles: f64,
    /// Doppler, Hz.
    pub doppler_hz: f64,
    /// Carrier lock time, s (u-blox caps it at 64.5 s).
    pub lock_time_s: f64,
    /// C/N0, dB-Hz.
    pub cn0_dbhz: f64,
    /// Pseudorange standard deviation, m (`0.01 * 2^n`).
    pub pseudorange_sigma_m: f64,
    /// Carrier-phase standard deviation, cycles (`0.004 n`).
    pub phase_sigma_cycles: f64,
    /// Tracking status: bit 0 pseudorange valid, 1 carrier phase valid, 2 half cycle valid, 3 half
    /// cycle subtracted from the phase.
    pub trk_stat: u8,
}

/// One RXM-RAWX epoch.
#[derive(Clone, Debug, PartialEq)]
pub struct RawxEpoch {
    /// Receive time (receiver's GPS time tag).
    pub time: GpsTime,
    /// GPS leap seconds the receiver knows.
    pub leap_s: i8,
    /// The measurements.
    pub meas: Vec<RawxMeas>,
}

fn u16le(b: &[u8], o: usize) -> u16 {
    u16::from_le_bytes([b[o], b[o + 1]])
}
fn u32le(b: &[u8], o: usize) -> u32 {
    u32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]])
}
fn i32le(b: &[u8], o: usize) -> i32 {
    u32le(b, o) as i32
}
fn f64le(b: &[u8], o: usize) -> f64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[o..o + 8]);
    f64::from_le_bytes(a)
}
fn f32le(b: &[u8], o: usize) -> f32 {
    f32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]])
}

/// The 8-bit Fletcher checksum of UBX over `bytes` (class, id, length and payload).
pub fn checksum(bytes: &[u8]) -> (u8, u8) {
    let (mut a, mut b) = (0u8, 0u8);
    for x in bytes {
        a = a.wrapping_add(*x);
        b = b.wrapping_add(a);
    }
    (a, b)
}

/// A complete frame for a payload (for tests and simulators).
pub fn encode_frame(class: u8, id: u8, payload: &[u8]) -> Vec<u8> {
    let mut f = vec![0xB5, 0x62, class, id];
    f.extend_from_slice(&(payload.len() as u16).to_le_bytes());
    f.extend_from_slice(payload);
    let (a, b) = checksum(&f[2..]);
    f.push(a);
    f.push(b);
    f
}

fn bad(what: &'static str, value: String) -> Error {
    Error::Ubx { field: what, value, reason: "outside what the protocol allows" }
}

fn sv_of(gnss_id: u8, sv_id: u8) -> Option<SvId> {
    let (system, prn) = match gnss_id {
        0 => (GnssSystem::Gps, sv_id),
        1 => (GnssSystem::Sbas, sv_id.checked_sub(100)?),
        2 => (GnssSystem::Galileo, sv_id),
        3 => (GnssSystem::BeiDou, sv_id),
        5 => (GnssSystem::Qzss, sv_id.checked_sub(192)?),
        6 => (GnssSystem::Glonass, sv_id),
        _ => return None,
    };
    SvId::new(system, prn).ok()
}

/// Decode a NAV-PVT payload (92 bytes; u-blox 8 and later).
pub fn decode_nav_pvt(p: &[u8]) -> Result<NavPvt, Error> {
    if p.len() != 92 {
        return Err(bad("NAV-PVT length (bytes)", p.len().to_string()));
    }
    let itow_ms = u32le(p, 0);
    let (year, month, day, hour, minute, second) = (u16le(p, 4), p[6], p[7], p[8], p[9], p[10]);
    let valid = p[11];
    if valid & 0x01 == 0 {
        return Err(bad("NAV-PVT valid (validDate)", format!("{valid:#04x}")));
    }
    if !(1..=12).contains(&month) || !(1..=31).contains(&day) || hour > 23 || minute > 59 || second > 60 {
        return Err(bad("NAV-PVT date", format!("{year}-{month}-{day} {hour}:{minute}:{second}")));
    }
    // the GPS week is the one that puts iTOW within half a week of the UTC date (leap seconds are
    // seconds, a week is 604800 s)
    let src = crate::text::Src::new("UBX NAV-PVT");
    let utc = src
        .gps_time(
            crate::text::CalendarTime {
                year: year as i64,
                month: month as i64,
                day: day as i64,
                hour: hour as i64,
                minute: minute as i64,
                second_ns: second as i64 * 1_000_000_000,
            },
            0,
        )
        .map_err(|_| bad("NAV-PVT date", format!("{year}-{month}-{day} {hour}:{minute}:{second}")))?;
    if itow_ms >= 604_800_000 {
        return Err(bad("NAV-PVT iTOW (ms)", itow_ms.to_string()));
    }
    let tow_ns = itow_ms as i64 * 1_000_000;
    let week = ((utc.as_nanos() - tow_ns) as f64 / ins_core::NS_PER_WEEK as f64).round() as i64;
    let time = GpsTime::from_nanos(week * ins_core::NS_PER_WEEK + tow_ns);
    let fix_type = match p[20] {
        0 => FixType::NoFix,
        1 => FixType::DeadReckoning,
        2 => FixType::Fix2d,
        3 => FixType::Fix3d,
        4 => FixType::GnssDeadReckoning,
        5 => FixType::TimeOnly,
        v => return Err(bad("NAV-PVT fixType", v.to_string())),
    };
    let mm = |o: usize| i32le(p, o) as f64 * 1e-3;
    let lat_deg = i32le(p, 28) as f64 * 1e-7;
    let lon_deg = i32le(p, 24) as f64 * 1e-7;
    if lat_deg.abs() > 90.0 || lon_deg.abs() > 180.0 {
        return Err(bad("NAV-PVT lat/lon (deg)", format!("{lat_deg} {lon_deg}")));
    }
    Ok(NavPvt {
        time,
        fix_type,
        fix_ok: p[21] & 0x01 == 1,
        num_sv: p[23],
        position: Geodetic::from_degrees(lat_deg, lon_deg, mm(32)),
        height_msl_m: mm(36),
        vel_ned_mps: Vector3::new(mm(48), mm(52), mm(56)),
        h_acc_m: u32le(p, 40) as f64 * 1e-3,
        v_acc_m: u32le(p, 44) as f64 * 1e-3,
        s_acc_mps: u32le(p, 68) as f64 * 1e-3,
    })
}

/// Decode an RXM-RAWX payload (16 + 32 n bytes).
pub fn decode_rxm_rawx(p: &[u8]) -> Result<RawxEpoch, Error> {
    if p.len() < 16 {
        return Err(bad("RXM-RAWX length (bytes)", p.len().to_string()));
    }
    let n = p[11] as usize;
    if p.len() != 16 + 32 * n {
        return Err(bad("RXM-RAWX length for numMeas (bytes)", format!("{} for {n}", p.len())));
    }
    let tow_s = f64le(p, 0);
    let week = u16le(p, 8);
    if !(0.0..604_800.0).contains(&tow_s) {
        return Err(bad("RXM-RAWX rcvTow (s)", tow_s.to_string()));
    }
    let time = GpsTime::from_week_sow(week as u32, tow_s).map_err(|_| bad("RXM-RAWX week", week.to_string()))?;
    let meas = (0..n)
        .map(|k| {
            let m = &p[16 + 32 * k..16 + 32 * (k + 1)];
            RawxMeas {
                sv: sv_of(m[20], m[21]),
                gnss_id: m[20],
                sig_id: m[22],
                pseudorange_m: f64le(m, 0),
                phase_cycles: f64le(m, 8),
                doppler_hz: f32le(m, 16) as f64,
                lock_time_s: u16le(m, 24) as f64 * 1e-3,
                cn0_dbhz: m[26] as f64,
                pseudorange_sigma_m: 0.01 * 2f64.powi((m[27] & 0x0f) as i32),
                phase_sigma_cycles: 0.004 * (m[28] & 0x0f) as f64,
                trk_stat: m[30],
            }
        })
        .collect();
    Ok(RawxEpoch { time, leap_s: p[10] as i8, meas })
}

/// A streaming UBX decoder: feed it bytes in any chunks, get messages and errors.
#[derive(Debug, Default)]
pub struct UbxDecoder {
    buf: Vec<u8>,
}

impl UbxDecoder {
    /// An empty decoder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Append `bytes` and decode every complete frame into `out`. A bad checksum, a length over
    /// [`MAX_PAYLOAD`] or an invalid payload gives an error in `out`; decoding resumes one byte after
    /// the bad frame's sync.
    pub fn feed(&mut self, bytes: &[u8], out: &mut Vec<Result<UbxMessage, Error>>) {
        self.buf.extend_from_slice(bytes);
        let mut i = 0;
        loop {
            // find the sync
            while i + 1 < self.buf.len() && !(self.buf[i] == 0xB5 && self.buf[i + 1] == 0x62) {
                i += 1;
            }
            if i + 6 > self.buf.len() {
                break;
            }
            let len = u16le(&self.buf, i + 4) as usize;
            if len > MAX_PAYLOAD {
                out.push(Err(bad("UBX payload length (bytes)", len.to_string())));
                i += 1;
                continue;
            }
            if i + 8 + len > self.buf.len() {
                break;
            }
            let frame = &self.buf[i..i + 8 + len];
            let (a, b) = checksum(&frame[2..6 + len]);
            if (a, b) != (frame[6 + len], frame[7 + len]) {
                out.push(Err(Error::Ubx {
                    field: "UBX checksum",
                    value: format!("{:02x}{:02x}, computed {a:02x}{b:02x}", frame[6 + len], frame[7 + len]),
                    reason: "checksum mismatch",
                }));
                i += 1;
                continue;
            }
            let (class, id, payload) = (frame[2], frame[3], &frame[6..6 + len]);
            out.push(match (class, id) {
                (0x01, 0x07) => decode_nav_pvt(payload).map(UbxMessage::NavPvt),
                (0x02, 0x15) => decode_rxm_rawx(payload).map(UbxMessage::RxmRawx),
                _ => Ok(UbxMessage::Other { class, id, len }),
            });
            i += 8 + len;
        }
        // keep a possible sync byte at the end
        let keep_from = if i < self.buf.len() { i } else { self.buf.len() };
        self.buf.drain(..keep_from);
    }
}

/// RAWX epochs of GPS L1 C/A into [`ObsEpoch`]s (satellite states from `nav`, the L1 group delay), with
/// the arcs of [`crate::to_obs_epochs`]: an arc restarts where the lock time did not grow by the interval
/// (it stays at u-blox's 64.5 s cap, so a capped lock time that stays capped is continuous), the carrier
/// phase was invalid, the half-cycle flags changed (a half-cycle jump of the phase), the satellite was
/// missing, or the ephemeris changed. `lock_time_s` is the time since the arc's start.
pub fn rawx_to_obs_epochs(epochs: &[RawxEpoch], nav: &EphemerisSet) -> Conversion {
    struct Track {
        last: GpsTime,
        last_k: usize,
        lock_s: f64,
        half: u8,
        toe: GpsTime,
        start: GpsTime,
    }
    const LOCK_CAP_S: f64 = 64.5;
    let mut tracks: BTreeMap<SvId, Track> = BTreeMap::new();
    let mut slips: BTreeMap<SvId, SlipCount> = BTreeMap::new();
    let mut rejected: BTreeMap<SvId, Rejected> = BTreeMap::new();
    let mut out = Vec::with_capacity(epochs.len());
    for (k, e) in epochs.iter().enumerate() {
        let (mut sats, mut prs) = (Vec::new(), Vec::new());
        for m in &e.meas {
            let Some(sv) = m.sv.filter(|s| s.system() == GnssSystem::Gps && m.sig_id == 0) else { continue };
            if m.trk_stat & 0x03 != 0x03 || !m.pseudorange_m.is_finite() || !m.phase_cycles.is_finite() {
                continue;
            }
            let state = match nav.transmit_state(sv.prn(), e.time, m.pseudorange_m, GroupDelay::L1) {
                Ok(s) => s,
                Err(gnss_obs::Error::NoEphemeris { .. }) => {
                    rejected.entry(sv).or_default().no_ephemeris += 1;
                    continue;
                }
                Err(_) => {
                    rejected.entry(sv).or_default().bad_code += 1;
                    continue;
                }
            };
            let half = m.trk_stat & 0x0c;
            let c = slips.entry(sv).or_default();
            c.epochs += 1;
            let restart = match tracks.get(&sv) {
                None => true,
                Some(t) => {
                    let dt = e.time - t.last;
                    let grew = m.lock_time_s + 0.1 >= (t.lock_s + dt).min(LOCK_CAP_S);
                    if t.last_k + 1 != k {
                        c.gap += 1;
                        true
                    } else if !grew || half != t.half {
                        c.loss_of_lock += 1;
                        true
                    } else if state.toe != t.toe {
                        c.ephemeris_change += 1;
                        true
                    } else {
                        false
                    }
                }
            };
            if restart {
                c.arcs += 1;
            }
            let start = if restart { e.time } else { tracks.get(&sv).map_or(e.time, |t| t.start) };
            tracks.insert(sv, Track { last: e.time, last_k: k, lock_s: m.lock_time_s, half, toe: state.toe, start });
            sats.push(SatObs {
                sv,
                phase_cycles: m.phase_cycles,
                phase_sigma_cycles: m.phase_sigma_cycles.max(0.004),
                wavelength_m: gnss_obs::SPEED_OF_LIGHT_MPS / 1575.42e6,
                cn0_dbhz: m.cn0_dbhz,
                lock_time_s: e.time - start,
                sat_pos_e_m: state.pos_e_m,
                sat_vel_e_mps: state.vel_e_mps,
                sat_clock_s: state.clock_s,
            });
            prs.push(m.pseudorange_m);
        }
        out.push(SignalEpoch { epoch: ObsEpoch { time: e.time, sats }, pseudorange_m: prs });
    }
    Conversion { codes: vec!["UBX RXM-RAWX GPS L1 C/A".into()], epochs: out, slips, rejected }
}
