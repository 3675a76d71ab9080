//! RINEX observation files: 2.11 and 3.0x, plain or Compact (Hatanaka), gzipped or not.
//!
//! Strict: every field the reader uses is read from its exact columns (RINEX 3.05 tables A2-A3, RINEX
//! 2.11 tables A1-A2) and checked; any error names the file, the line and the field. Epochs must
//! increase; a satellite may appear once per epoch; a data line may not carry more observations than the
//! header declares. Header records the reader does not use are kept verbatim in [`ObsHeader::other`].

use std::path::Path;

use gnss_obs::{GnssSystem, SvId};
use ins_core::GpsTime;
use nalgebra::Vector3;

use crate::error::Error;
use crate::hatanaka::{CrxDecoder, CrxRecord, CrxVersion};
use crate::text::{CalendarTime, Src, full_year, label, read_text};

fn parse_sat(src: &Src, s: &str, line: usize) -> Result<SvId, Error> {
    let b = s.as_bytes();
    if b.len() != 3 {
        return Err(src.field(line, "satellite", s, "three characters: system letter and two digits"));
    }
    // RINEX 2: a blank system letter is GPS
    let letter = if b[0] == b' ' { 'G' } else { b[0] as char };
    let system = GnssSystem::from_letter(letter)
        .ok_or_else(|| src.field(line, "satellite", s, "unknown system letter (G R E C J S I)"))?;
    let number: u8 =
        s[1..].trim().parse().map_err(|_| src.field(line, "satellite", s, "satellite number not an integer"))?;
    SvId::new(system, number).map_err(|_| src.field(line, "satellite", s, "satellite number 1-99"))
}

/// One observation: value (unit by type: m for `C`, cycles for `L`, Hz for `D`, dB-Hz for `S` in
/// RINEX 3), loss-of-lock indicator and signal-strength indicator (0 where the file is blank). A value
/// of exactly 0.0 is a missing observation (RINEX 2.11 and 3.05 say so) and is read as `None`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObsValue {
    /// The value as stored.
    pub value: f64,
    /// Loss of lock indicator: bit 0 a possible cycle slip, bit 1 half-cycle ambiguity, bit 2 BOC
    /// tracking / anti-spoofing (RINEX 3 / 2).
    pub lli: u8,
    /// Signal strength indicator 1-9 (0: unknown).
    pub ssi: u8,
}

/// One satellite at one epoch: its observations in the order of the header's types for its system.
#[derive(Clone, Debug, PartialEq)]
pub struct SatRecord {
    /// The satellite.
    pub sat: SvId,
    /// One entry per observation type of the system (`None`: not observed).
    pub values: Vec<Option<ObsValue>>,
}

/// The epoch flag (RINEX 3.05 table A3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EpochFlag {
    /// 0: observations.
    Ok,
    /// 1: power failure between the previous epoch and this one (every carrier phase may have slipped).
    PowerFailure,
}

/// One observation epoch.
#[derive(Clone, Debug, PartialEq)]
pub struct ObsRecord {
    /// Receive time tag (receiver clock, GPS time scale).
    pub time: GpsTime,
    /// The epoch flag.
    pub flag: EpochFlag,
    /// Receiver clock offset the file reports, s (`None` when blank).
    pub clock_offset_s: Option<f64>,
    /// The satellites, in file order.
    pub sats: Vec<SatRecord>,
    /// Line of the epoch record, 1-based (in the stored file).
    pub line: usize,
}

/// The header of an observation file: what the readers use, and the rest verbatim.
#[derive(Clone, Debug, PartialEq)]
pub struct ObsHeader {
    /// RINEX format version (`2.11`, `3.05`).
    pub version: f64,
    /// Compact RINEX version if the file was Hatanaka-compressed.
    pub compact: Option<CrxVersion>,
    /// Marker name.
    pub marker_name: String,
    /// Receiver type.
    pub receiver_type: String,
    /// Antenna type.
    pub antenna_type: String,
    /// Approximate marker position, ECEF, m.
    pub approx_position_e_m: Option<Vector3<f64>>,
    /// Antenna height, east and north eccentricities of the antenna reference point from the marker, m.
    pub antenna_delta_hen_m: Vector3<f64>,
    /// Observation interval, s.
    pub interval_s: Option<f64>,
    /// Time of the first observation.
    pub time_of_first_obs: Option<GpsTime>,
    /// Observation types per system letter (RINEX 2: the one list under every system letter), e.g.
    /// `C1C L1C D1C S1C` (RINEX 3) or `C1 L1 L2 P2` (RINEX 2).
    pub obs_types: Vec<(GnssSystem, Vec<String>)>,
    /// Every other header line, with its line number.
    pub other: Vec<(usize, String)>,
}

impl ObsHeader {
    /// The observation types of a system (empty if the file has none for it).
    pub fn types(&self, system: GnssSystem) -> &[String] {
        self.obs_types.iter().find(|(s, _)| *s == system).map_or(&[], |(_, t)| t.as_slice())
    }

    /// The index of the first of `codes` the file declares for `system`, with the code.
    pub fn find_type(&self, system: GnssSystem, codes: &[&str]) -> Option<(usize, String)> {
        let types = self.types(system);
        codes.iter().find_map(|c| types.iter().position(|t| t == c).map(|i| (i, c.to_string())))
    }
}

/// An observation file.
#[derive(Clone, Debug, PartialEq)]
pub struct ObsFile {
    /// The file name as given.
    pub file: String,
    /// The header.
    pub header: ObsHeader,
    /// The observation epochs (flags 0 and 1), in increasing time.
    pub epochs: Vec<ObsRecord>,
    /// Event records (flags 2-5) and cycle-slip records (flag 6) skipped, with their line numbers.
    pub events_skipped: Vec<usize>,
}

/// Read an observation file from disk: RINEX 2.11 or 3.x, plain or Compact RINEX 1.0 / 3.0, gzipped
/// or not (recognised by content, not by name).
pub fn read_obs(path: impl AsRef<Path>) -> Result<ObsFile, Error> {
    let path = path.as_ref();
    let text = read_text(path)?;
    parse_obs(&text, &path.display().to_string())
}

/// Parse the text of an observation file; `file` names it in errors.
pub fn parse_obs(text: &str, file: &str) -> Result<ObsFile, Error> {
    let src = Src::new(file);
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let mut compact = None;
    let mut first = lines.next().ok_or_else(|| src.truncated(0, "the first header line"))?;
    if label(first.1) == "CRINEX VERS   / TYPE" {
        let v = src.cols(first.1, first.0, 0, 20)?.trim();
        compact = Some(match v {
            "1.0" => CrxVersion::V1,
            "3.0" => CrxVersion::V3,
            _ => return Err(src.unsupported(first.0, format!("Compact RINEX version {v:?} (1.0 and 3.0 are)"))),
        });
        let prog = lines.next().ok_or_else(|| src.truncated(first.0, "CRINEX PROG / DATE"))?;
        if label(prog.1) != "CRINEX PROG / DATE" {
            return Err(src.field(prog.0, "header label (columns 61-80)", label(prog.1), "CRINEX PROG / DATE"));
        }
        first = lines.next().ok_or_else(|| src.truncated(prog.0, "RINEX VERSION / TYPE"))?;
    }
    let header = parse_header(&src, first, &mut lines, compact)?;
    let mut out = ObsFile { file: file.to_string(), header, epochs: Vec::new(), events_skipped: Vec::new() };
    match compact {
        None if out.header.version >= 3.0 => body_v3(&src, &mut lines, &mut out)?,
        None => body_v2(&src, &mut lines, &mut out)?,
        Some(v) => body_crx(&src, &mut lines, &mut out, v)?,
    }
    Ok(out)
}

fn parse_header<'a>(
    src: &Src,
    first: (usize, &'a str),
    lines: &mut impl Iterator<Item = (usize, &'a str)>,
    compact: Option<CrxVersion>,
) -> Result<ObsHeader, Error> {
    let (l0, t0) = first;
    if label(t0) != "RINEX VERSION / TYPE" {
        return Err(src.field(l0, "header label (columns 61-80)", label(t0), "RINEX VERSION / TYPE"));
    }
    let version = src.f64(src.cols(t0, l0, 0, 9)?, l0, "format version (columns 1-9)")?;
    let ftype = src.cols(t0, l0, 20, 21)?;
    if ftype != "O" {
        return Err(src.field(l0, "file type (column 21)", ftype, "O (observation data)"));
    }
    let major = version.floor();
    if !(major == 2.0 || major == 3.0) {
        return Err(src.unsupported(l0, format!("RINEX observation version {version} (2.x and 3.x are)")));
    }
    match (compact, major as u8) {
        (Some(CrxVersion::V1), 3) | (Some(CrxVersion::V3), 2) => {
            return Err(src.unsupported(l0, "Compact RINEX version does not match the RINEX version"));
        }
        _ => {}
    }
    let mut h = ObsHeader {
        version,
        compact,
        marker_name: String::new(),
        receiver_type: String::new(),
        antenna_type: String::new(),
        approx_position_e_m: None,
        antenna_delta_hen_m: Vector3::zeros(),
        interval_s: None,
        time_of_first_obs: None,
        obs_types: Vec::new(),
        other: Vec::new(),
    };
    let mut v2_types: Vec<String> = Vec::new();
    let mut v2_expected = 0usize;
    // RINEX 3 types: the system being continued and how many are still expected
    let mut v3_cont: Option<(GnssSystem, usize)> = None;
    let mut last = l0;
    loop {
        let (ln, t) = lines.next().ok_or_else(|| src.truncated(last, "END OF HEADER"))?;
        last = ln;
        let lab = label(t);
        let cols = |a, b| src.cols(t, ln, a, b);
        if let Some((sys, n)) = v3_cont {
            if lab != "SYS / # / OBS TYPES" {
                return Err(src.field(
                    ln,
                    "SYS / # / OBS TYPES",
                    &format!("{}: {n} more", sys.letter()),
                    "the declared observation types continue on the next line",
                ));
            }
        }
        match lab {
            "END OF HEADER" => break,
            "MARKER NAME" => h.marker_name = cols(0, 60)?.trim().to_string(),
            "REC # / TYPE / VERS" => h.receiver_type = cols(20, 40)?.trim().to_string(),
            "ANT # / TYPE" => h.antenna_type = cols(20, 40)?.trim().to_string(),
            "APPROX POSITION XYZ" => {
                let x = src.f64(cols(0, 14)?, ln, "APPROX POSITION X (columns 1-14)")?;
                let y = src.f64(cols(14, 28)?, ln, "APPROX POSITION Y (columns 15-28)")?;
                let z = src.f64(cols(28, 42)?, ln, "APPROX POSITION Z (columns 29-42)")?;
                h.approx_position_e_m = Some(Vector3::new(x, y, z));
            }
            "ANTENNA: DELTA H/E/N" => {
                h.antenna_delta_hen_m = Vector3::new(
                    src.f64(cols(0, 14)?, ln, "ANTENNA DELTA H (columns 1-14)")?,
                    src.f64(cols(14, 28)?, ln, "ANTENNA DELTA E (columns 15-28)")?,
                    src.f64(cols(28, 42)?, ln, "ANTENNA DELTA N (columns 29-42)")?,
                );
            }
            "INTERVAL" => {
                let v = src.f64(cols(0, 10)?, ln, "INTERVAL (columns 1-10)")?;
                if v < 0.0 {
                    return Err(src.field(ln, "INTERVAL (columns 1-10)", cols(0, 10)?, "negative interval"));
                }
                h.interval_s = Some(v);
            }
            "TIME OF FIRST OBS" => {
                let sys = cols(48, 51)?.trim();
                if !(sys.is_empty() || sys == "GPS") {
                    return Err(src.unsupported(ln, format!("time system {sys:?} (GPS time only)")));
                }
                let d = CalendarTime {
                    year: src.int(cols(0, 6)?, ln, "TIME OF FIRST OBS year")?,
                    month: src.int(cols(6, 12)?, ln, "TIME OF FIRST OBS month")?,
                    day: src.int(cols(12, 18)?, ln, "TIME OF FIRST OBS day")?,
                    hour: src.int(cols(18, 24)?, ln, "TIME OF FIRST OBS hour")?,
                    minute: src.int(cols(24, 30)?, ln, "TIME OF FIRST OBS minute")?,
                    second_ns: src.seconds_ns(cols(30, 43)?, ln, "TIME OF FIRST OBS second")?,
                };
                h.time_of_first_obs = Some(src.gps_time(d, ln)?);
            }
            "SYS / # / OBS TYPES" if major == 3.0 => {
                let s = cols(0, 1)?;
                let (sys, remaining) = if s == " " || s.is_empty() {
                    v3_cont.ok_or_else(|| {
                        src.field(
                            ln,
                            "SYS / # / OBS TYPES system (column 1)",
                            s,
                            "a continuation with nothing to continue",
                        )
                    })?
                } else {
                    let c =
                        s.chars().next().and_then(GnssSystem::from_letter).ok_or_else(|| {
                            src.field(ln, "SYS / # / OBS TYPES system (column 1)", s, "G R E C J S I")
                        })?;
                    if h.obs_types.iter().any(|(x, _)| *x == c) {
                        return Err(src.field(ln, "SYS / # / OBS TYPES system (column 1)", s, "system declared twice"));
                    }
                    let n = src.int(cols(3, 6)?, ln, "SYS / # / OBS TYPES number (columns 4-6)")?;
                    let n = usize::try_from(n).ok().filter(|n| (1..=99).contains(n)).ok_or_else(|| {
                        src.field(ln, "SYS / # / OBS TYPES number (columns 4-6)", cols(3, 6).unwrap_or(""), "1-99")
                    })?;
                    h.obs_types.push((c, Vec::with_capacity(n)));
                    (c, n)
                };
                let list = &mut h.obs_types.iter_mut().find(|(x, _)| *x == sys).expect("pushed above").1;
                let take = remaining.min(13);
                for k in 0..take {
                    let code = cols(7 + 4 * k, 10 + 4 * k)?.trim();
                    if code.len() != 3 {
                        return Err(src.field(ln, "SYS / # / OBS TYPES type", code, "a three-character code like C1C"));
                    }
                    list.push(code.to_string());
                }
                v3_cont = if remaining > take { Some((sys, remaining - take)) } else { None };
            }
            "# / TYPES OF OBSERV" if major == 2.0 => {
                if v2_types.is_empty() {
                    let n = src.int(cols(0, 6)?, ln, "# / TYPES OF OBSERV number (columns 1-6)")?;
                    v2_expected = usize::try_from(n).ok().filter(|n| (1..=99).contains(n)).ok_or_else(|| {
                        src.field(ln, "# / TYPES OF OBSERV number (columns 1-6)", cols(0, 6).unwrap_or(""), "1-99")
                    })?;
                }
                let take = (v2_expected - v2_types.len()).min(9);
                for k in 0..take {
                    let code = cols(10 + 6 * k, 12 + 6 * k)?.trim();
                    if code.len() != 2 {
                        return Err(src.field(ln, "# / TYPES OF OBSERV type", code, "a two-character code like L1"));
                    }
                    v2_types.push(code.to_string());
                }
            }
            _ => h.other.push((ln, t.to_string())),
        }
    }
    if major == 2.0 {
        if v2_types.len() != v2_expected || v2_types.is_empty() {
            return Err(Error::MissingHeader { file: src.file.clone(), record: "# / TYPES OF OBSERV" });
        }
        h.obs_types = GnssSystem::ALL.iter().map(|c| (*c, v2_types.clone())).collect();
    } else {
        if let Some((sys, n)) = v3_cont {
            return Err(src.field(
                last,
                "SYS / # / OBS TYPES",
                &format!("{}: {n} more", sys.letter()),
                "the header ends before every declared type is listed",
            ));
        }
        if h.obs_types.is_empty() {
            return Err(Error::MissingHeader { file: src.file.clone(), record: "SYS / # / OBS TYPES" });
        }
    }
    Ok(h)
}

/// The parsed epoch line.
struct EpochLine {
    time: Option<GpsTime>,
    flag: u8,
    count: usize,
    clock_offset_s: Option<f64>,
}

fn epoch_time(
    src: &Src,
    t: &str,
    ln: usize,
    c: [(usize, usize); 6],
    two_digit: bool,
) -> Result<Option<GpsTime>, Error> {
    let cols = |(a, b): (usize, usize)| src.cols(t, ln, a, b);
    let fields = [cols(c[0])?, cols(c[1])?, cols(c[2])?, cols(c[3])?, cols(c[4])?, cols(c[5])?];
    if fields.iter().all(|f| f.trim().is_empty()) {
        return Ok(None);
    }
    let y = src.int(fields[0], ln, "epoch year")?;
    let d = CalendarTime {
        year: if two_digit { full_year(y) } else { y },
        month: src.int(fields[1], ln, "epoch month")?,
        day: src.int(fields[2], ln, "epoch day")?,
        hour: src.int(fields[3], ln, "epoch hour")?,
        minute: src.int(fields[4], ln, "epoch minute")?,
        second_ns: src.seconds_ns(fields[5], ln, "epoch second")?,
    };
    src.gps_time(d, ln).map(Some)
}

fn epoch_flag_count(
    src: &Src,
    t: &str,
    ln: usize,
    flag_col: usize,
    count: (usize, usize),
) -> Result<(u8, usize), Error> {
    let f = src.cols(t, ln, flag_col, flag_col + 1)?;
    let flag = match f {
        "" | " " => 0,
        _ => f.parse::<u8>().ok().filter(|v| *v <= 6).ok_or_else(|| src.field(ln, "epoch flag", f, "a digit 0-6"))?,
    };
    let n = src.int(src.cols(t, ln, count.0, count.1)?, ln, "number of satellites / special records")?;
    let n = usize::try_from(n)
        .map_err(|_| src.field(ln, "number of satellites / special records", &n.to_string(), "negative"))?;
    Ok((flag, n))
}

/// RINEX 3 epoch line: `> yyyy mm dd hh mm ss.sssssss  f nnn      clock`.
fn epoch_line_v3(src: &Src, t: &str, ln: usize) -> Result<EpochLine, Error> {
    if !t.starts_with('>') {
        return Err(src.field(ln, "epoch record (column 1)", t, "an epoch record starting with '>'"));
    }
    let time = epoch_time(src, t, ln, [(2, 6), (7, 9), (10, 12), (13, 15), (16, 18), (18, 29)], false)?;
    let (flag, count) = epoch_flag_count(src, t, ln, 31, (32, 35))?;
    let clock_offset_s = src.opt_f64(src.cols(t, ln, 41, 56)?, ln, "receiver clock offset (columns 42-56)")?;
    Ok(EpochLine { time, flag, count, clock_offset_s })
}

/// RINEX 2 epoch line: ` yy mm dd hh mm ss.sssssss  f nnnG01G02...      clock`.
fn epoch_line_v2(src: &Src, t: &str, ln: usize, clock_cols: Option<(usize, usize)>) -> Result<EpochLine, Error> {
    let time = epoch_time(src, t, ln, [(0, 3), (3, 6), (6, 9), (9, 12), (12, 15), (15, 26)], true)?;
    let (flag, count) = epoch_flag_count(src, t, ln, 28, (29, 32))?;
    let clock_offset_s = match clock_cols {
        Some((a, b)) => src.opt_f64(src.cols(t, ln, a, b)?, ln, "receiver clock offset (columns 69-80)")?,
        None => None,
    };
    Ok(EpochLine { time, flag, count, clock_offset_s })
}

/// Checks shared by every body format; returns the record's time for a data epoch.
fn check_epoch(src: &Src, out: &ObsFile, e: &EpochLine, ln: usize) -> Result<GpsTime, Error> {
    let time = e.time.ok_or_else(|| src.field(ln, "epoch time", "", "blank epoch time on an observation epoch"))?;
    if let Some(prev) = out.epochs.last() {
        if time <= prev.time {
            return Err(Error::EpochNotIncreasing {
                file: src.file.clone(),
                line: ln,
                previous: prev.time,
                this: time,
            });
        }
    }
    Ok(time)
}

fn check_duplicate(src: &Src, sats: &[SatRecord], sat: SvId, ln: usize, time: GpsTime) -> Result<(), Error> {
    if sats.iter().any(|s| s.sat == sat) {
        return Err(Error::DuplicateSatellite { file: src.file.clone(), line: ln, sv: sat.to_string(), time });
    }
    Ok(())
}

/// One observation field (F14.3, LLI, SSI) at column `a` of a data line.
fn obs_field(src: &Src, t: &str, ln: usize, a: usize) -> Result<Option<ObsValue>, Error> {
    let v = src.opt_f64(src.cols(t, ln, a, a + 14)?, ln, "observation value (F14.3)")?;
    let flag = |c: &str, what: &'static str| -> Result<u8, Error> {
        match c {
            "" | " " => Ok(0),
            _ => c.parse::<u8>().map_err(|_| src.field(ln, what, c, "a digit 0-9 or blank")),
        }
    };
    let lli = flag(src.cols(t, ln, a + 14, a + 15)?, "loss of lock indicator")?;
    let ssi = flag(src.cols(t, ln, a + 15, a + 16)?, "signal strength indicator")?;
    // RINEX 2.11 section 5.7 / 3.05 section 5.4: a missing observation is blank or 0.0
    Ok(v.filter(|x| *x != 0.0).map(|value| ObsValue { value, lli, ssi }))
}

fn flag_of(flag: u8) -> EpochFlag {
    if flag == 1 { EpochFlag::PowerFailure } else { EpochFlag::Ok }
}

fn body_v3<'a>(src: &Src, lines: &mut impl Iterator<Item = (usize, &'a str)>, out: &mut ObsFile) -> Result<(), Error> {
    while let Some((ln, t)) = lines.next() {
        if t.trim().is_empty() {
            continue;
        }
        let e = epoch_line_v3(src, t, ln)?;
        if (2..=6).contains(&e.flag) {
            for _ in 0..e.count {
                lines.next().ok_or_else(|| src.truncated(ln, "the special records of an event"))?;
            }
            out.events_skipped.push(ln);
            continue;
        }
        let time = check_epoch(src, out, &e, ln)?;
        let mut sats = Vec::with_capacity(e.count);
        for _ in 0..e.count {
            let (dl, d) = lines.next().ok_or_else(|| src.truncated(ln, "a satellite record of the epoch"))?;
            if d.starts_with('>') {
                return Err(src.truncated(dl, "a satellite record (the epoch has fewer than its count)"));
            }
            let sat = parse_sat(src, src.cols(d, dl, 0, 3)?, dl)?;
            check_duplicate(src, &sats, sat, dl, time)?;
            let n = out.header.types(sat.system()).len();
            if n == 0 {
                return Err(src.field(dl, "satellite", &sat.to_string(), "a system without observation types"));
            }
            if d.trim_end().len() > 3 + 16 * n {
                return Err(src.field(dl, "data record", d, "more observations than the header declares"));
            }
            let values = (0..n).map(|i| obs_field(src, d, dl, 3 + 16 * i)).collect::<Result<_, _>>()?;
            sats.push(SatRecord { sat, values });
        }
        out.epochs.push(ObsRecord { time, flag: flag_of(e.flag), clock_offset_s: e.clock_offset_s, sats, line: ln });
    }
    Ok(())
}

fn body_v2<'a>(src: &Src, lines: &mut impl Iterator<Item = (usize, &'a str)>, out: &mut ObsFile) -> Result<(), Error> {
    let n = out.header.types(GnssSystem::Gps).len();
    let per_line = 5;
    while let Some((ln, t)) = lines.next() {
        if t.trim().is_empty() {
            continue;
        }
        let e = epoch_line_v2(src, t, ln, Some((68, 80)))?;
        if (2..=6).contains(&e.flag) {
            for _ in 0..e.count {
                lines.next().ok_or_else(|| src.truncated(ln, "the special records of an event"))?;
            }
            out.events_skipped.push(ln);
            continue;
        }
        let time = check_epoch(src, out, &e, ln)?;
        // satellite list: 12 per line from column 33, continued on following lines
        let mut list = Vec::with_capacity(e.count);
        let mut cur = (ln, t);
        for k in 0..e.count {
            if k > 0 && k % 12 == 0 {
                cur = lines.next().ok_or_else(|| src.truncated(ln, "a satellite-list continuation line"))?;
            }
            let a = 32 + 3 * (k % 12);
            list.push((cur.0, parse_sat(src, src.cols(cur.1, cur.0, a, a + 3)?, cur.0)?));
        }
        let mut sats: Vec<SatRecord> = Vec::with_capacity(e.count);
        for (sl, sat) in list {
            check_duplicate(src, &sats, sat, sl, time)?;
            let mut values = Vec::with_capacity(n);
            for chunk in 0..n.div_ceil(per_line) {
                let (dl, d) = lines.next().ok_or_else(|| src.truncated(ln, "an observation line of the epoch"))?;
                let k = (n - chunk * per_line).min(per_line);
                if d.trim_end().len() > 16 * k {
                    return Err(src.field(dl, "data record", d, "more observations than the header declares"));
                }
                for i in 0..k {
                    values.push(obs_field(src, d, dl, 16 * i)?);
                }
            }
            sats.push(SatRecord { sat, values });
        }
        out.epochs.push(ObsRecord { time, flag: flag_of(e.flag), clock_offset_s: e.clock_offset_s, sats, line: ln });
    }
    Ok(())
}

fn body_crx<'a>(
    src: &Src,
    lines: &mut impl Iterator<Item = (usize, &'a str)>,
    out: &mut ObsFile,
    version: CrxVersion,
) -> Result<(), Error> {
    let counts: Vec<(u8, usize)> = out.header.obs_types.iter().map(|(s, t)| (s.letter() as u8, t.len())).collect();
    let ntypes = |s: u8| counts.iter().find(|(c, _)| *c == s).map(|(_, n)| *n);
    let mut dec = CrxDecoder::new(version);
    let clock_unit = if version == CrxVersion::V3 { 1e-12 } else { 1e-9 };
    while let Some(rec) = dec.next(lines, &ntypes, src)? {
        match rec {
            CrxRecord::Event { line, .. } => out.events_skipped.push(line),
            CrxRecord::Epoch { line, epoch_line, clock, sats: crx_sats } => {
                let e = match version {
                    CrxVersion::V3 => epoch_line_v3(src, &epoch_line[..epoch_line.len().min(41)], line)?,
                    CrxVersion::V1 => epoch_line_v2(src, &epoch_line[..epoch_line.len().min(32)], line, None)?,
                };
                if e.flag == 6 {
                    out.events_skipped.push(line);
                    continue;
                }
                let time = check_epoch(src, out, &e, line)?;
                let mut sats: Vec<SatRecord> = Vec::with_capacity(crx_sats.len());
                for s in crx_sats {
                    let code = std::str::from_utf8(&s.code).unwrap_or("???");
                    let sat = parse_sat(src, code, line)?;
                    check_duplicate(src, &sats, sat, s.line, time)?;
                    let mut values = Vec::with_capacity(s.values.len());
                    for v in s.values {
                        values.push(match v {
                            // a missing observation is blank or 0.0 (RINEX 3.05 section 5.4)
                            None | Some((0, _, _)) => None,
                            Some((x, lli, ssi)) => {
                                let digit = |c: u8, what: &'static str| -> Result<u8, Error> {
                                    match c {
                                        b' ' => Ok(0),
                                        b'0'..=b'9' => Ok(c - b'0'),
                                        _ => Err(src.field(s.line, what, &(c as char).to_string(), "a digit or blank")),
                                    }
                                };
                                Some(ObsValue {
                                    value: x as f64 / 1000.0,
                                    lli: digit(lli, "loss of lock indicator")?,
                                    ssi: digit(ssi, "signal strength indicator")?,
                                })
                            }
                        });
                    }
                    sats.push(SatRecord { sat, values });
                }
                let clock_offset_s = clock.map(|c| c as f64 * clock_unit).or(e.clock_offset_s);
                out.epochs.push(ObsRecord { time, flag: flag_of(e.flag), clock_offset_s, sats, line });
            }
        }
    }
    Ok(())
}
