//! RINEX navigation files: GPS LNAV ephemerides from RINEX 3.x (`G` or mixed `M` files) and RINEX 2.x
//! (`N` files), into [`gnss_obs::GpsEphemeris`].
//!
//! Fixed columns as RINEX 3.05 table A6 / RINEX 2.11 table A4 give them: the first line of a record holds
//! the satellite, the clock reference time and `af0 af1 af2`; seven "broadcast orbit" lines of four
//! `D19.12` fields follow (the last may be short). Records of other systems in a mixed file are skipped
//! (a record starts at a line whose first column is not blank). The GPS week of `toe` is taken from the
//! record and put in the week of `toc` by the IS-GPS-200 crossover rule when the two disagree by more
//! than half a week (writers differ on which week they store at a week boundary). A fit interval of 0 or
//! below 4 hours (some writers store the subframe-2 fit flag instead of hours) means the 4-hour fit.

use std::path::Path;

use gnss_obs::{EphemerisSet, GpsEphemeris};
use ins_core::GpsTime;

use crate::error::Error;
use crate::text::{CalendarTime, Src, full_year, label, read_text};

/// A navigation file: its GPS ephemerides and the header lines.
#[derive(Clone, Debug, PartialEq)]
pub struct NavFile {
    /// The file name as given.
    pub file: String,
    /// RINEX format version.
    pub version: f64,
    /// GPS ephemerides in file order.
    pub ephemerides: Vec<GpsEphemeris>,
    /// Records of other systems skipped (mixed files), with their line numbers.
    pub skipped: Vec<usize>,
    /// Header lines other than the version and the end, with their line numbers.
    pub header: Vec<(usize, String)>,
}

impl NavFile {
    /// The ephemerides as a set for selection by time ([`gnss_obs::EphemerisSet`]).
    pub fn ephemeris_set(&self) -> Result<EphemerisSet, Error> {
        Ok(EphemerisSet::new(self.ephemerides.iter().copied())?)
    }
}

/// Read a navigation file from disk (plain or gzipped, recognised by content).
pub fn read_nav(path: impl AsRef<Path>) -> Result<NavFile, Error> {
    let path = path.as_ref();
    let text = read_text(path)?;
    parse_nav(&text, &path.display().to_string())
}

/// Parse the text of a navigation file; `file` names it in errors.
pub fn parse_nav(text: &str, file: &str) -> Result<NavFile, Error> {
    let src = Src::new(file);
    let lines: Vec<(usize, &str)> = text.lines().enumerate().map(|(i, l)| (i + 1, l)).collect();
    let (l0, t0) = *lines.first().ok_or_else(|| src.truncated(0, "RINEX VERSION / TYPE"))?;
    if label(t0) != "RINEX VERSION / TYPE" {
        return Err(src.field(l0, "header label (columns 61-80)", label(t0), "RINEX VERSION / TYPE"));
    }
    let version = src.f64(src.cols(t0, l0, 0, 9)?, l0, "format version (columns 1-9)")?;
    let ftype = src.cols(t0, l0, 20, 21)?;
    let system = src.cols(t0, l0, 40, 41)?;
    let v3 = match version.floor() as i64 {
        3 => {
            if ftype != "N" || !(system == "G" || system == "M") {
                return Err(src.field(
                    l0,
                    "file type / system (columns 21, 41)",
                    &format!("{ftype} {system}"),
                    "N with G or M",
                ));
            }
            true
        }
        2 => {
            if ftype != "N" {
                return Err(src.field(l0, "file type (column 21)", ftype, "N (GPS navigation)"));
            }
            false
        }
        _ => return Err(src.unsupported(l0, format!("RINEX navigation version {version} (2.x and 3.x are)"))),
    };
    let mut out =
        NavFile { file: file.to_string(), version, ephemerides: Vec::new(), skipped: Vec::new(), header: Vec::new() };
    let mut i = 1;
    loop {
        let (ln, t) = *lines.get(i).ok_or_else(|| src.truncated(lines.len(), "END OF HEADER"))?;
        i += 1;
        if label(t) == "END OF HEADER" {
            break;
        }
        out.header.push((ln, t.to_string()));
    }
    // field layout: (first-line satellite/time columns, the data column starts)
    let starts: [usize; 4] = if v3 { [4, 23, 42, 61] } else { [3, 22, 41, 60] };
    while i < lines.len() {
        let (ln, t) = lines[i];
        if t.trim().is_empty() {
            i += 1;
            continue;
        }
        if v3 && !t.starts_with('G') {
            if t.starts_with(' ') {
                return Err(src.field(ln, "record start (column 1)", t, "a satellite code, not a continuation line"));
            }
            out.skipped.push(ln);
            i += 1;
            while i < lines.len() && lines[i].1.starts_with(' ') {
                i += 1;
            }
            continue;
        }
        let mut block: Vec<(usize, &str)> = Vec::with_capacity(8);
        block.push((ln, t));
        for k in 1..8 {
            let l = lines
                .get(i + k)
                .copied()
                .ok_or_else(|| src.truncated(lines.len(), "the 7 broadcast-orbit lines of a GPS record"))?;
            block.push(l);
        }
        i += 8;
        out.ephemerides.push(record(&src, &block, v3, &starts)?);
    }
    Ok(out)
}

const ORBIT_FIELDS: [[&str; 4]; 7] = [
    ["IODE", "Crs", "Delta n", "M0"],
    ["Cuc", "e", "Cus", "sqrt(A)"],
    ["Toe", "Cic", "OMEGA0", "Cis"],
    ["i0", "Crc", "omega", "OMEGA DOT"],
    ["IDOT", "codes on L2", "GPS week", "L2 P data flag"],
    ["SV accuracy", "SV health", "TGD", "IODC"],
    ["transmission time", "fit interval", "spare", "spare"],
];

fn record(src: &Src, block: &[(usize, &str)], v3: bool, starts: &[usize; 4]) -> Result<GpsEphemeris, Error> {
    let (ln, t) = block[0];
    let c = |a, b| src.cols(t, ln, a, b);
    let (prn, d) = if v3 {
        let prn = src.int(c(1, 3)?, ln, "satellite number (columns 2-3)")?;
        let d = CalendarTime {
            year: src.int(c(4, 8)?, ln, "toc year")?,
            month: src.int(c(9, 11)?, ln, "toc month")?,
            day: src.int(c(12, 14)?, ln, "toc day")?,
            hour: src.int(c(15, 17)?, ln, "toc hour")?,
            minute: src.int(c(18, 20)?, ln, "toc minute")?,
            second_ns: src.seconds_ns(c(21, 23)?, ln, "toc second")?,
        };
        (prn, d)
    } else {
        let prn = src.int(c(0, 2)?, ln, "satellite number (columns 1-2)")?;
        let d = CalendarTime {
            year: full_year(src.int(c(2, 5)?, ln, "toc year")?),
            month: src.int(c(5, 8)?, ln, "toc month")?,
            day: src.int(c(8, 11)?, ln, "toc day")?,
            hour: src.int(c(11, 14)?, ln, "toc hour")?,
            minute: src.int(c(14, 17)?, ln, "toc minute")?,
            second_ns: src.seconds_ns(c(17, 22)?, ln, "toc second")?,
        };
        (prn, d)
    };
    let prn = u8::try_from(prn)
        .ok()
        .filter(|p| (1..=63).contains(p))
        .ok_or_else(|| src.field(ln, "satellite number", &prn.to_string(), "a GPS PRN 1-63"))?;
    let toc = src.gps_time(d, ln)?;
    let mut clk = [0.0; 3];
    for k in 0..3 {
        let a = starts[k + 1];
        clk[k] = src.f64(c(a, a + 19)?, ln, ["af0 (clock bias)", "af1 (clock drift)", "af2 (clock drift rate)"][k])?;
    }
    let mut o = [[None; 4]; 7];
    for (r, (bl, bt)) in block[1..].iter().enumerate() {
        if !bt.starts_with("   ") || bt.trim().is_empty() {
            return Err(src.field(*bl, "broadcast orbit line", bt, "a continuation line of the GPS record"));
        }
        for k in 0..4 {
            let a = starts[k];
            o[r][k] = src.opt_f64(src.cols(bt, *bl, a, a + 19)?, *bl, ORBIT_FIELDS[r][k])?;
        }
    }
    let need = |r: usize, k: usize| -> Result<f64, Error> {
        o[r][k].ok_or_else(|| src.field(block[r + 1].0, ORBIT_FIELDS[r][k], "", "blank, a value is required"))
    };
    let whole = |r: usize, k: usize, v: f64, max: f64| -> Result<u32, Error> {
        if v < 0.0 || v > max || v.fract() != 0.0 {
            return Err(src.field(block[r + 1].0, ORBIT_FIELDS[r][k], &v.to_string(), "a non-negative whole number"));
        }
        Ok(v as u32)
    };
    let toe_sow = need(2, 0)?;
    if !(0.0..604_800.0).contains(&toe_sow) {
        return Err(src.field(block[3].0, "Toe", &toe_sow.to_string(), "seconds of week in [0, 604800)"));
    }
    let week = whole(4, 2, need(4, 2)?, 1.0e5)?;
    let mut toe = GpsTime::from_week_sow(week, toe_sow)
        .map_err(|_| src.field(block[5].0, "GPS week", &week.to_string(), "a GPS week"))?;
    // the week of toe put next to toc (IS-GPS-200 week crossover)
    let off = toe - toc;
    let fixed = gnss_obs::week_crossover_s(off);
    if fixed != off {
        toe = toc.add_seconds(fixed);
    }
    let fit_h = o[6][1].unwrap_or(0.0);
    let fit_interval_s = if fit_h < 4.0 { 4.0 * 3600.0 } else { fit_h * 3600.0 };
    let e = GpsEphemeris {
        prn,
        toc,
        af0_s: clk[0],
        af1_sps: clk[1],
        af2_sps2: clk[2],
        iode: whole(0, 0, need(0, 0)?, 1023.0)?,
        iodc: whole(5, 3, need(5, 3)?, 1023.0)?,
        toe,
        sqrt_a_sqrtm: need(1, 3)?,
        e: need(1, 1)?,
        i0_rad: need(3, 0)?,
        omega0_rad: need(2, 2)?,
        omega_rad: need(3, 2)?,
        m0_rad: need(0, 3)?,
        delta_n_radps: need(0, 2)?,
        omega_dot_radps: need(3, 3)?,
        idot_radps: need(4, 0)?,
        cuc_rad: need(1, 0)?,
        cus_rad: need(1, 2)?,
        crc_m: need(3, 1)?,
        crs_m: need(0, 1)?,
        cic_rad: need(2, 1)?,
        cis_rad: need(2, 3)?,
        tgd_s: need(5, 2)?,
        health: whole(5, 1, need(5, 1)?, 63.0)?,
        ura_m: need(5, 0)?,
        fit_interval_s,
    };
    e.validate().map_err(|err| match err {
        gnss_obs::Error::OutOfRange { quantity, .. } | gnss_obs::Error::NonFinite { quantity, .. } => {
            src.field(ln, quantity, &format!("{err}"), "not a possible GPS orbit")
        }
        other => Error::Model(other),
    })?;
    Ok(e)
}
