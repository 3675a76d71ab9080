//! Exact GPS time.

use core::fmt;
use core::ops::{Add, Sub};

use crate::Error;
use crate::math;

/// Nanoseconds in one GPS week.
pub const NS_PER_WEEK: i64 = 604_800 * 1_000_000_000;

/// A GPS time: integer nanoseconds since the GPS epoch (1980-01-06 00:00:00 UTC), in the GPS time scale
/// (no leap seconds).
///
/// Integer nanoseconds keep the full precision over the whole GPS era (an `f64` count of seconds since 1980
/// has only about 0.2 µs resolution today). Differences of two times come back as `f64` seconds through
/// [`GpsTime::seconds_since`], for any two times without overflow, better than 1 ns for intervals under
/// 97 days.
///
/// With the `serde` feature a time is written as its GPS week and the integer nanoseconds of that week,
/// `{"week": 2374, "sow_ns": 243261854000001}`: exact, and both numbers stay below 2^53, so a JSON reader
/// that parses numbers as `f64` (JavaScript, say) keeps every nanosecond, which a single nanosecond count
/// since 1980 (about 1.4e18) would not. Reading refuses `sow_ns` outside `[0, 604800 s)` and weeks whose
/// nanoseconds leave the `i64` range.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "WeekNanos", into = "WeekNanos"))]
pub struct GpsTime {
    ns: i64,
}

impl GpsTime {
    /// The GPS epoch itself.
    pub const EPOCH: GpsTime = GpsTime { ns: 0 };

    /// From integer nanoseconds since the GPS epoch.
    pub const fn from_nanos(ns: i64) -> Self {
        Self { ns }
    }

    /// Integer nanoseconds since the GPS epoch.
    pub const fn as_nanos(self) -> i64 {
        self.ns
    }

    /// From a GPS week number (full, not modulo 1024) and seconds of week.
    ///
    /// The seconds of week are rounded to the nearest nanosecond; values outside `[0, 604800)` are allowed
    /// and roll into the neighbouring weeks.
    pub fn from_week_sow(week: u32, sow_s: f64) -> Result<Self, Error> {
        if !sow_s.is_finite() {
            return Err(Error::NonFinite { quantity: "seconds of week", value: sow_s });
        }
        if sow_s.abs() > 1.0e9 {
            return Err(Error::OutOfRange { quantity: "seconds of week", value: sow_s });
        }
        // Split into whole and fractional seconds before scaling so no precision is lost.
        let whole = math::floor(sow_s);
        let frac_ns = math::round((sow_s - whole) * 1e9) as i64;
        (week as i64)
            .checked_mul(NS_PER_WEEK)
            .and_then(|w| w.checked_add(whole as i64 * 1_000_000_000 + frac_ns))
            .map(|ns| Self { ns })
            .ok_or(Error::OutOfRange { quantity: "GPS week", value: week as f64 })
    }

    /// GPS week number (full).
    pub fn week(self) -> i64 {
        self.ns.div_euclid(NS_PER_WEEK)
    }

    /// Seconds of the GPS week, `[0, 604800)`.
    pub fn sow_s(self) -> f64 {
        let r = self.ns.rem_euclid(NS_PER_WEEK);
        (r / 1_000_000_000) as f64 + (r % 1_000_000_000) as f64 * 1e-9
    }

    /// `self - earlier` in seconds, for any two times (the difference is formed in `i128`, so the whole
    /// range, up to 2^64 ns = 584 years apart, never overflows). The whole seconds are exact and the
    /// nanoseconds are added once, so the result is within one unit in the last place of the exact
    /// difference: better than 1 ns while the interval is under 2^23 s (97 days).
    pub fn seconds_since(self, earlier: GpsTime) -> f64 {
        // The common case (times under 292 years apart) in i64: the same quotient and remainder, so the same
        // result bit for bit, without the i128 division and conversion (a few percent of a whole run).
        if let Some(d) = self.ns.checked_sub(earlier.ns) {
            return (d / 1_000_000_000) as f64 + (d % 1_000_000_000) as f64 * 1e-9;
        }
        let d = self.ns as i128 - earlier.ns as i128;
        // |d / 1e9| < 1.9e10 is an integer an f64 holds exactly; |d % 1e9| < 1e9 too.
        (d / 1_000_000_000) as f64 + (d % 1_000_000_000) as f64 * 1e-9
    }

    /// This time shifted by `dt_s` seconds (rounded to the nearest nanosecond; saturating at the ends of the
    /// representable range, about +-292 years, and a NaN shift is no shift). See [`GpsTime::checked_add_seconds`].
    pub fn add_seconds(self, dt_s: f64) -> Self {
        let d = math::round(dt_s * 1e9);
        let d = if d.is_nan() { 0 } else { d as i64 };
        Self { ns: self.ns.saturating_add(d) }
    }

    /// This time shifted by `dt_s` seconds, or `None` if the shift is not finite or leaves the range.
    pub fn checked_add_seconds(self, dt_s: f64) -> Option<Self> {
        let d = dt_s * 1e9;
        if !d.is_finite() || d.abs() > 9.0e18 {
            return None;
        }
        self.ns.checked_add(math::round(d) as i64).map(|ns| Self { ns })
    }

    /// The time shifted by whole nanoseconds (saturating).
    pub const fn add_nanos(self, dns: i64) -> Self {
        Self { ns: self.ns.saturating_add(dns) }
    }

    /// The whole GPS second at or before this time.
    pub fn floor_second(self) -> Self {
        Self { ns: self.ns.div_euclid(1_000_000_000) * 1_000_000_000 }
    }
}

/// The serialized form of a [`GpsTime`]: week and nanoseconds of the week.
#[cfg(feature = "serde")]
#[derive(Clone, Copy, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct WeekNanos {
    week: i64,
    sow_ns: i64,
}

#[cfg(feature = "serde")]
impl From<GpsTime> for WeekNanos {
    fn from(t: GpsTime) -> Self {
        WeekNanos { week: t.week(), sow_ns: t.ns.rem_euclid(NS_PER_WEEK) }
    }
}

#[cfg(feature = "serde")]
impl TryFrom<WeekNanos> for GpsTime {
    type Error = Error;
    fn try_from(w: WeekNanos) -> Result<Self, Error> {
        if !(0..NS_PER_WEEK).contains(&w.sow_ns) {
            return Err(Error::OutOfRange { quantity: "GPS time: nanoseconds of week", value: w.sow_ns as f64 });
        }
        w.week
            .checked_mul(NS_PER_WEEK)
            .and_then(|n| n.checked_add(w.sow_ns))
            .map(GpsTime::from_nanos)
            .ok_or(Error::OutOfRange { quantity: "GPS time: week", value: w.week as f64 })
    }
}

impl Sub for GpsTime {
    type Output = f64;
    /// Difference in seconds (see [`GpsTime::seconds_since`]).
    fn sub(self, rhs: GpsTime) -> f64 {
        self.seconds_since(rhs)
    }
}

impl Add<f64> for GpsTime {
    type Output = GpsTime;
    /// Shift by seconds.
    fn add(self, dt_s: f64) -> GpsTime {
        self.add_seconds(dt_s)
    }
}

impl fmt::Display for GpsTime {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let r = self.ns.rem_euclid(NS_PER_WEEK);
        write!(f, "{}:{}.{:09}", self.week(), r / 1_000_000_000, r % 1_000_000_000)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn week_sow_round_trip_keeps_nanoseconds() {
        let t = GpsTime::from_week_sow(2374, 243261.854_000_001).unwrap();
        assert_eq!(t.week(), 2374);
        assert_eq!(t.as_nanos() % 1_000_000_000, 854_000_001);
        let dt = t.add_nanos(10_000_000) - t;
        assert!((dt - 0.01).abs() < 1e-15);
    }

    #[test]
    fn huge_weeks_and_shifts_do_not_overflow() {
        assert!(matches!(GpsTime::from_week_sow(4_000_000_000, 0.0), Err(Error::OutOfRange { .. })));
        let t = GpsTime::from_week_sow(2000, 1.0).unwrap();
        assert_eq!(t.checked_add_seconds(1e30), None);
        assert_eq!(t.checked_add_seconds(f64::NAN), None);
        assert_eq!(t.add_seconds(1e30).as_nanos(), i64::MAX);
        assert_eq!(t.checked_add_seconds(0.5).unwrap().as_nanos() - t.as_nanos(), 500_000_000);
    }

    #[test]
    fn non_finite_sow_is_an_error() {
        assert!(matches!(GpsTime::from_week_sow(1, f64::NAN), Err(Error::NonFinite { .. })));
    }

    #[test]
    fn display_is_week_colon_sow() {
        let t = GpsTime::from_week_sow(1485, 152143.5).unwrap();
        assert_eq!(t.to_string(), "1485:152143.500000000");
    }
}
