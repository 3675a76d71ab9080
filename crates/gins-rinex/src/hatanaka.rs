//! Compact RINEX (Hatanaka) decompression, CRX 1.0 (RINEX 2) and CRX 3.0 (RINEX 3), following the format
//! of Y. Hatanaka, "A Compression Format and Tools for GNSS Observation Data", Bulletin of the
//! Geographical Survey Institute 55 (2008), and its reference decoder `CRX2RNX` 4.x.
//!
//! The body is one record per epoch:
//! - the **epoch line**, text-differenced against the previous one: a space keeps the previous character,
//!   `&` writes a space, any other character replaces it. A line starting with `>` (CRX 3) or `&` (CRX 1)
//!   starts afresh. The satellite list is part of it (CRX 3: from column 42; CRX 1: from column 33, all
//!   satellites on one line). An epoch with event flag 2-5 is written as in RINEX, followed by its special
//!   records unchanged.
//! - the **receiver clock offset line** (blank when there is none), coded like a data field below.
//! - one **data line** per satellite of the list: the observations of the header's types for its system,
//!   separated by one space, then (after one more space) the LLI/SSI flag string. A field is blank when
//!   the observation is missing (the arc ends), `k&value` starts an arc of difference order `k` with the
//!   value, and a bare `value` is the next difference: for arc order `k`, the first values after the start
//!   are differences of order 1, 2, ..., then `k` on. Values are integers in units of the last RINEX
//!   decimal (0.001 for observations; 1e-12 s (CRX 3) or 1e-9 s (CRX 1) for the clock). Trailing blank
//!   fields are omitted. The flag string (two characters per type: LLI, SSI) is text-differenced like the
//!   epoch line against the satellite's previous one.
//! - a satellite absent from the previous epoch starts with blank flags and every field must start an arc.

use std::collections::HashMap;

use crate::error::Error;
use crate::text::Src;

/// Which Compact RINEX version.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CrxVersion {
    /// CRX 1.0, for RINEX 2.
    V1,
    /// CRX 3.0, for RINEX 3 and 4.
    V3,
}

/// One differenced quantity (an arc).
#[derive(Clone, Copy, Debug)]
struct Arc {
    order_max: usize,
    order: usize,
    /// `u[k]`: the latest difference of order `k` (`u[0]` the value).
    u: [i64; 10],
}

impl Arc {
    fn start(order_max: usize, value: i64) -> Self {
        let mut u = [0; 10];
        u[0] = value;
        Self { order_max, order: 0, u }
    }

    fn next(&mut self, d: i64) -> Option<i64> {
        if self.order < self.order_max {
            self.order += 1;
        }
        self.u[self.order] = d;
        for k in (1..=self.order).rev() {
            self.u[k - 1] = self.u[k - 1].checked_add(self.u[k])?;
        }
        Some(self.u[0])
    }
}

/// One field: blank, the start of an arc, or a difference.
fn decode_field(arc: &mut Option<Arc>, tok: &str, src: &Src, line: usize) -> Result<Option<i64>, Error> {
    if tok.is_empty() {
        *arc = None;
        return Ok(None);
    }
    let b = tok.as_bytes();
    if b.len() >= 2 && b[1] == b'&' {
        let order = (b[0] as char)
            .to_digit(10)
            .filter(|d| (1..=9).contains(d))
            .ok_or_else(|| src.field(line, "compact RINEX arc order", tok, "a digit 1-9 before '&'"))?;
        let v: i64 =
            tok[2..].parse().map_err(|_| src.field(line, "compact RINEX arc start value", tok, "not an integer"))?;
        *arc = Some(Arc::start(order as usize, v));
        return Ok(Some(v));
    }
    let d: i64 = tok.parse().map_err(|_| src.field(line, "compact RINEX difference", tok, "not an integer"))?;
    let a = arc.as_mut().ok_or_else(|| {
        src.field(line, "compact RINEX difference", tok, "a difference for a quantity whose arc was never started")
    })?;
    a.next(d).map(Some).ok_or_else(|| src.field(line, "compact RINEX difference", tok, "the value overflows"))
}

/// Text differencing: space keeps, `&` blanks, anything else replaces.
fn repair(old: &mut Vec<u8>, new: &[u8]) {
    if old.len() < new.len() {
        old.resize(new.len(), b' ');
    }
    for (o, n) in old.iter_mut().zip(new) {
        match n {
            b' ' => {}
            b'&' => *o = b' ',
            c => *o = *c,
        }
    }
}

/// One observation as decoded: integer value in thousandths, LLI and SSI characters.
pub(crate) type CrxValue = Option<(i64, u8, u8)>;

/// One satellite's record of an epoch.
pub(crate) struct CrxSat {
    pub(crate) line: usize,
    pub(crate) code: [u8; 3],
    pub(crate) values: Vec<CrxValue>,
}

/// One decoded record.
pub(crate) enum CrxRecord {
    /// An observation epoch: the RINEX epoch line as rebuilt (satellite list included), the clock offset
    /// (integer in units of the last decimal) and the satellites.
    Epoch { line: usize, epoch_line: String, clock: Option<i64>, sats: Vec<CrxSat> },
    /// An event (flag 2-5); its special records are skipped.
    Event { line: usize },
}

struct SatState {
    arcs: Vec<Option<Arc>>,
    flags: Vec<u8>,
}

/// The state of the decoder between epochs.
pub(crate) struct CrxDecoder {
    version: CrxVersion,
    epoch_line: Vec<u8>,
    clock: Option<Arc>,
    sats: HashMap<[u8; 3], SatState>,
}

impl CrxDecoder {
    pub(crate) fn new(version: CrxVersion) -> Self {
        Self { version, epoch_line: Vec::new(), clock: None, sats: HashMap::new() }
    }

    /// Decode the next record from `lines` (line number, text). `ntypes(system)` is the number of
    /// observation types of a system letter, `None` for a system the header does not declare.
    pub(crate) fn next<'a>(
        &mut self,
        lines: &mut impl Iterator<Item = (usize, &'a str)>,
        ntypes: &impl Fn(u8) -> Option<usize>,
        src: &Src,
    ) -> Result<Option<CrxRecord>, Error> {
        let Some((lno, text)) = lines.next() else { return Ok(None) };
        if !text.is_ascii() {
            return Err(src.field(lno, "compact RINEX epoch line", text, "non-ASCII character"));
        }
        let (init, flag_col, nsat_cols, list_col) = match self.version {
            CrxVersion::V3 => (b'>', 31, (32, 35), 41),
            CrxVersion::V1 => (b'&', 28, (29, 32), 32),
        };
        let fresh = text.as_bytes().first() == Some(&init);
        if fresh {
            let flag = text.as_bytes().get(flag_col).copied().unwrap_or(b' ');
            if (b'2'..=b'5').contains(&flag) {
                // event: the line and its special records as in RINEX; the epoch-line state is kept
                let rebuilt =
                    if self.version == CrxVersion::V1 { text.replacen('&', " ", 1) } else { text.to_string() };
                let n =
                    src.int(src.cols(&rebuilt, lno, nsat_cols.0, nsat_cols.1)?, lno, "number of special records")?;
                let n = usize::try_from(n)
                    .map_err(|_| src.field(lno, "number of special records", &n.to_string(), "negative"))?;
                for _ in 0..n {
                    lines.next().ok_or_else(|| src.truncated(lno, "the special records of an event"))?;
                }
                return Ok(Some(CrxRecord::Event { line: lno }));
            }
            self.epoch_line.clear();
        } else if self.epoch_line.is_empty() {
            return Err(src.field(
                lno,
                "compact RINEX epoch line",
                text,
                "a differenced epoch line before any complete one",
            ));
        }
        repair(&mut self.epoch_line, text.as_bytes());
        let epoch_line = String::from_utf8_lossy(&self.epoch_line).trim_end().to_string();
        let nsat = src.int(src.cols(&epoch_line, lno, nsat_cols.0, nsat_cols.1)?, lno, "number of satellites")?;
        let nsat =
            usize::try_from(nsat).map_err(|_| src.field(lno, "number of satellites", &nsat.to_string(), "negative"))?;

        // receiver clock line
        let (cl, ctext) = lines.next().ok_or_else(|| src.truncated(lno, "the receiver clock line"))?;
        let clock = decode_field(&mut self.clock, ctext.trim(), src, cl)?;

        let mut sats = Vec::with_capacity(nsat);
        let mut next_state: HashMap<[u8; 3], SatState> = HashMap::with_capacity(nsat);
        for k in 0..nsat {
            let a = list_col + 3 * k;
            let code_s = src.cols(&epoch_line, lno, a, a + 3)?;
            if code_s.len() != 3 {
                return Err(src.field(lno, "satellite list", code_s, "fewer satellites listed than the count says"));
            }
            let mut code = [0u8; 3];
            code.copy_from_slice(code_s.as_bytes());
            if code[0] == b' ' {
                code[0] = b'G'; // RINEX 2: blank system is GPS
            }
            let n = ntypes(code[0])
                .ok_or_else(|| src.field(lno, "satellite list", code_s, "a system without observation types"))?;
            let (dl, dtext) = lines.next().ok_or_else(|| src.truncated(lno, "a satellite data line"))?;
            if !dtext.is_ascii() {
                return Err(src.field(dl, "compact RINEX data line", dtext, "non-ASCII character"));
            }
            let mut st = self.sats.remove(&code).unwrap_or_else(|| SatState { arcs: vec![None; n], flags: Vec::new() });
            if next_state.contains_key(&code) {
                return Err(src.field(lno, "satellite list", code_s, "a satellite listed twice"));
            }
            st.arcs.resize(n, None);
            let mut values = Vec::with_capacity(n);
            let mut pos = 0;
            let bytes = dtext.as_bytes();
            for i in 0..n {
                let tok = if pos >= bytes.len() {
                    ""
                } else {
                    let end = dtext[pos..].find(' ').map_or(bytes.len(), |e| pos + e);
                    let t = &dtext[pos..end];
                    pos = end + 1;
                    t
                };
                values.push(decode_field(&mut st.arcs[i], tok, src, dl)?);
            }
            if pos < bytes.len() {
                repair(&mut st.flags, &bytes[pos..]);
            }
            st.flags.resize(2 * n, b' ');
            let vals =
                values.iter().enumerate().map(|(i, v)| v.map(|x| (x, st.flags[2 * i], st.flags[2 * i + 1]))).collect();
            sats.push(CrxSat { line: dl, code, values: vals });
            next_state.insert(code, st);
        }
        self.sats = next_state;
        Ok(Some(CrxRecord::Epoch { line: lno, epoch_line, clock, sats }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arcs_integrate_the_differences() {
        // values 10, 13, 19, 28, 40: first differences 3 6 9 12, second 3 3 3, third 0 0
        let mut a = Arc::start(3, 10);
        let out: Vec<i64> = [3, 3, 0, 0].iter().map(|d| a.next(*d).unwrap()).collect();
        assert_eq!(out, vec![13, 19, 28, 40]);
    }

    #[test]
    fn text_repair() {
        let mut old = b"> 2024  5  3  0  0  0.0000000  0 36".to_vec();
        repair(&mut old, b"                   3");
        assert_eq!(&old[..], b"> 2024  5  3  0  0 30.0000000  0 36");
        repair(&mut old, &[b" ".repeat(33), b"&&".to_vec()].concat());
        assert_eq!(&old[..], b"> 2024  5  3  0  0 30.0000000  0   ");
    }
}
