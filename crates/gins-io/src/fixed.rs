//! Fixed-point number formatting for the writers: `{v:width.prec}` through integers.
//!
//! The standard formatter prints the exact decimal expansion of the f64 (a bignum path for `{:.9}`), about
//! 0.4 us a number; the writers print 10 to 20 numbers a row at up to 200 rows per second of data. Here
//! the value is scaled by `10^prec`, rounded once and printed as an integer, a tenth of the time. The scaled
//! product carries one rounding of its own (relative 1.1e-16), so a value within that of a half-way point
//! may round the other way from the exact expansion: a difference of one unit in the last printed digit,
//! no further from the true value than half a unit plus 1e-16 relative (0.01 ns of a 1e-9 deg latitude).

use std::fmt::Write as _;

const POW10: [f64; 11] = [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];

/// Append `v` with `prec` decimals, right-aligned in `width` characters, like `{v:width$.prec$}` (a value
/// that rounds to zero is printed without a sign).
pub(crate) fn fixed(s: &mut String, v: f64, prec: usize, width: usize) {
    let scaled = if prec < POW10.len() { (v * POW10[prec]).round() } else { f64::INFINITY };
    // Integers up to 9e15 are exact in both f64 and i64; beyond that (or NaN) the standard formatter.
    if scaled.is_nan() || scaled.abs() >= 9.0e15 {
        let _ = write!(s, "{v:width$.prec$}");
        return;
    }
    let n = scaled as i64;
    let mut buf = [0u8; 24];
    let mut i = buf.len();
    let mut m = n.unsigned_abs();
    let mut digits = 0;
    loop {
        if digits == prec && prec > 0 {
            i -= 1;
            buf[i] = b'.';
        }
        i -= 1;
        buf[i] = b'0' + (m % 10) as u8;
        m /= 10;
        digits += 1;
        if m == 0 && digits > prec {
            break;
        }
    }
    if n < 0 {
        i -= 1;
        buf[i] = b'-';
    }
    for _ in buf.len() - i..width {
        s.push(' ');
    }
    // Only ASCII digits, '.' and '-' are in the buffer.
    s.push_str(std::str::from_utf8(&buf[i..]).unwrap_or("?"));
}

#[cfg(test)]
mod tests {
    use super::fixed;
    use proptest::prelude::*;

    proptest! {
        /// The same text as the standard formatter but for the sign of a zero and, at a half-way point, one
        /// unit of the last digit.
        #[test]
        fn matches_the_standard_formatter(v in -1.0e6..1.0e6f64, prec in 0usize..=9, width in 0usize..20) {
            let mut a = String::new();
            fixed(&mut a, v, prec, width);
            let b = format!("{v:width$.prec$}");
            if a != b && a.trim().trim_start_matches('-') != b.trim().trim_start_matches('-') {
                // Compared in units of the last digit, as integers.
                let units = |t: &str| t.trim().replace('.', "").parse::<i128>().unwrap();
                prop_assert!((units(&a) - units(&b)).abs() <= 1, "{v} {prec}: {a} vs {b}");
                let unit = 10f64.powi(-(prec as i32));
                // ... and only where v is (within the f64 product's rounding) half way between two outputs.
                // The scaled value is off by at most a few of its own ulps (relative 2.2e-16 each).
                let scaled = v.abs() / unit;
                prop_assert!((scaled.fract() - 0.5).abs() <= scaled * 1e-15 + 1e-12, "{v} {prec}: {a} vs {b}");
                prop_assert_eq!(a.len(), b.len());
            }
        }
    }

    #[test]
    fn edge_cases() {
        for (v, prec, width, want) in [
            (0.0, 4, 8, "  0.0000"),
            (-0.00004, 4, 0, "0.0000"),
            (5.5, 0, 3, "  6"),
            (-76.4665, 9, 14, " -76.466500000"),
            (0.0005, 4, 0, "0.0005"),
            (1e16, 2, 0, "10000000000000000.00"),
        ] {
            let mut s = String::new();
            fixed(&mut s, v, prec, width);
            assert_eq!(s, want, "{v} {prec} {width}");
        }
    }
}
