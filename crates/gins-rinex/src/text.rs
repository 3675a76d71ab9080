//! Reading files (gzip or plain) and the fixed-column field parsers shared by the readers.

use std::io::Read;
use std::path::Path;

use ins_core::GpsTime;

use crate::error::{Error, shown};

/// Read a whole file as text, un-gzipping it when it starts with the gzip magic bytes (`1f 8b`), whatever
/// its name. Multi-member gzip streams are read to the end.
pub(crate) fn read_text(path: &Path) -> Result<String, Error> {
    let file = path.display().to_string();
    let io = |source: std::io::Error| Error::Io { file: file.clone(), source };
    let bytes = std::fs::read(path).map_err(io)?;
    let bytes = if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut out = Vec::with_capacity(bytes.len() * 4);
        flate2::read::MultiGzDecoder::new(&bytes[..]).read_to_end(&mut out).map_err(io)?;
        out
    } else {
        bytes
    };
    String::from_utf8(bytes).map_err(|e| {
        let line = 1 + e.as_bytes()[..e.utf8_error().valid_up_to()].iter().filter(|b| **b == b'\n').count();
        Error::Field { file: file.clone(), line, field: "text", value: String::new(), reason: "not ASCII / UTF-8 text" }
    })
}

/// The source of the lines being parsed, for error messages.
#[derive(Clone, Debug)]
pub(crate) struct Src {
    pub(crate) file: String,
}

impl Src {
    pub(crate) fn new(file: impl Into<String>) -> Self {
        Self { file: file.into() }
    }

    pub(crate) fn field(&self, line: usize, field: &'static str, value: &str, reason: &'static str) -> Error {
        Error::Field { file: self.file.clone(), line, field, value: shown(value), reason }
    }

    pub(crate) fn truncated(&self, line: usize, expected: &'static str) -> Error {
        Error::Truncated { file: self.file.clone(), line, expected }
    }

    pub(crate) fn unsupported(&self, line: usize, what: impl Into<String>) -> Error {
        Error::Unsupported { file: self.file.clone(), line, what: what.into() }
    }

    /// Columns `[a, b)` of an ASCII line (short lines read as blank there). A line with a non-ASCII
    /// character is an error: RINEX is ASCII and the columns would be wrong.
    pub(crate) fn cols<'a>(&self, text: &'a str, line: usize, a: usize, b: usize) -> Result<&'a str, Error> {
        if !text.is_ascii() {
            return Err(self.field(line, "line", text, "non-ASCII character in a fixed-column record"));
        }
        let n = text.len();
        Ok(if a >= n { "" } else { &text[a..b.min(n)] })
    }

    /// A floating-point field: `None` when blank. Fortran `D` exponents are accepted. Anything else than
    /// digits, one sign, a point and an exponent is an error (no `nan`, `inf`).
    pub(crate) fn opt_f64(&self, s: &str, line: usize, field: &'static str) -> Result<Option<f64>, Error> {
        let t = s.trim();
        if t.is_empty() {
            return Ok(None);
        }
        if !t.bytes().all(|c| c.is_ascii_digit() || matches!(c, b'+' | b'-' | b'.' | b'E' | b'e' | b'D' | b'd')) {
            return Err(self.field(line, field, s, "not a number"));
        }
        let v: f64 = if t.contains(['D', 'd']) { t.replace(['D', 'd'], "E").parse() } else { t.parse() }
            .map_err(|_| self.field(line, field, s, "not a number"))?;
        if !v.is_finite() {
            return Err(self.field(line, field, s, "not a finite number"));
        }
        Ok(Some(v))
    }

    /// A required floating-point field.
    pub(crate) fn f64(&self, s: &str, line: usize, field: &'static str) -> Result<f64, Error> {
        self.opt_f64(s, line, field)?.ok_or_else(|| self.field(line, field, s, "blank, a number is required"))
    }

    /// An integer field: `None` when blank.
    pub(crate) fn opt_int(&self, s: &str, line: usize, field: &'static str) -> Result<Option<i64>, Error> {
        let t = s.trim();
        if t.is_empty() {
            return Ok(None);
        }
        t.parse::<i64>().map(Some).map_err(|_| self.field(line, field, s, "not an integer"))
    }

    /// A required integer field.
    pub(crate) fn int(&self, s: &str, line: usize, field: &'static str) -> Result<i64, Error> {
        self.opt_int(s, line, field)?.ok_or_else(|| self.field(line, field, s, "blank, an integer is required"))
    }

    /// Seconds with up to 9 decimals, to exact nanoseconds (no float rounding of `ss.sssssss`).
    pub(crate) fn seconds_ns(&self, s: &str, line: usize, field: &'static str) -> Result<i64, Error> {
        let t = s.trim();
        let bad = || self.field(line, field, s, "seconds must be a non-negative decimal number below 61");
        let (whole, frac) = t.split_once('.').unwrap_or((t, ""));
        if whole.is_empty() || !whole.bytes().all(|c| c.is_ascii_digit()) || !frac.bytes().all(|c| c.is_ascii_digit()) {
            return Err(bad());
        }
        if frac.len() > 9 || whole.len() > 2 {
            return Err(bad());
        }
        let w: i64 = whole.parse().map_err(|_| bad())?;
        let mut f: i64 = if frac.is_empty() { 0 } else { frac.parse().map_err(|_| bad())? };
        for _ in frac.len()..9 {
            f *= 10;
        }
        if w > 60 {
            return Err(bad());
        }
        Ok(w * 1_000_000_000 + f)
    }

    /// A calendar date and time in the GPS time scale.
    pub(crate) fn gps_time(&self, d: CalendarTime, line: usize) -> Result<GpsTime, Error> {
        let f = |name: &'static str, v: i64, lo: i64, hi: i64| -> Result<(), Error> {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(self.field(line, name, &v.to_string(), "calendar field out of range"))
            }
        };
        f("year", d.year, 1980, 2200)?;
        f("month", d.month, 1, 12)?;
        f("day", d.day, 1, days_in_month(d.year, d.month))?;
        f("hour", d.hour, 0, 23)?;
        f("minute", d.minute, 0, 59)?;
        let days = days_from_civil(d.year, d.month, d.day) - days_from_civil(1980, 1, 6);
        let ns = ((days * 24 + d.hour) * 60 + d.minute) * 60 * 1_000_000_000 + d.second_ns;
        Ok(GpsTime::from_nanos(ns))
    }
}

/// A calendar date and time of day as a RINEX record writes it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CalendarTime {
    pub(crate) year: i64,
    pub(crate) month: i64,
    pub(crate) day: i64,
    pub(crate) hour: i64,
    pub(crate) minute: i64,
    pub(crate) second_ns: i64,
}

fn days_in_month(y: i64, m: i64) -> i64 {
    match m {
        2 if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 => 29,
        2 => 28,
        4 | 6 | 9 | 11 => 30,
        _ => 31,
    }
}

/// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's `days_from_civil`).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// The header label of a RINEX header line (columns 61-80), trimmed.
pub(crate) fn label(line: &str) -> &str {
    if line.len() > 60 && line.is_char_boundary(60) { line[60..].trim() } else { "" }
}

/// Two-digit RINEX 2 years: 80-99 are 1980-1999, 00-79 are 2000-2079.
pub(crate) fn full_year(y: i64) -> i64 {
    if y >= 100 {
        y
    } else if y >= 80 {
        1900 + y
    } else {
        2000 + y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calendar_to_gps() {
        let s = Src::new("t");
        let t = |y, mo, d, h, mi, sns| {
            s.gps_time(CalendarTime { year: y, month: mo, day: d, hour: h, minute: mi, second_ns: sns }, 1).unwrap()
        };
        assert_eq!(t(1980, 1, 6, 0, 0, 0), GpsTime::EPOCH);
        // 2024-05-03 is GPS week 2312, Friday (day 5)
        let g = t(2024, 5, 3, 0, 0, 0);
        assert_eq!(g.week(), 2312);
        assert!((g.sow_s() - 5.0 * 86_400.0).abs() < 1e-9);
        assert!(
            s.gps_time(CalendarTime { year: 2023, month: 2, day: 29, hour: 0, minute: 0, second_ns: 0 }, 3).is_err()
        );
        assert_eq!(s.seconds_ns(" 30.0000000", 1, "s").unwrap(), 30_000_000_000);
        assert_eq!(s.seconds_ns("59.1234567", 1, "s").unwrap(), 59_123_456_700);
        assert!(s.seconds_ns("5x.0", 1, "s").is_err());
        assert!(s.opt_f64("nan", 1, "x").is_err());
        assert_eq!(s.opt_f64(" -1.5D-03", 1, "x").unwrap(), Some(-1.5e-3));
    }
}
