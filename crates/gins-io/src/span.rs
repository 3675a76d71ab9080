//! Time spans of the inputs, and the check that they overlap.
//!
//! Recordings whose streams do not share any time (an IMU file and a GNSS file from different GPS weeks, a
//! wrong `gps_week` for a seconds-of-week format, a reference of another drive) give a run that navigates
//! nothing or aligns on the wrong data. [`check_overlap`] refuses them with an error that names both spans
//! in GPS week and seconds of week.
//!
//! ```
//! use gins_io::{TimeSpan, check_overlap, Error};
//! use ins_core::GpsTime;
//! let t = |week, sow| GpsTime::from_week_sow(week, sow).unwrap();
//! let imu = TimeSpan::new(t(1485, 152143.09), t(1485, 155673.49))?;
//! let gnss = TimeSpan::new(t(1485, 152142.0), t(1485, 155673.0))?;
//! assert_eq!(check_overlap(&[("imu", imu), ("gnss", gnss)])?, TimeSpan::new(t(1485, 152143.09), t(1485, 155673.0))?);
//! // The same seconds of week in another week: refused, both spans named.
//! let other = TimeSpan::new(t(1486, 152142.0), t(1486, 155673.0))?;
//! let e = check_overlap(&[("imu", imu), ("gnss", other)]).unwrap_err();
//! assert!(matches!(e, Error::NoOverlap { .. }));
//! assert!(e.to_string().contains("week 1485") && e.to_string().contains("week 1486"), "{e}");
//! # Ok::<(), Error>(())
//! ```

use std::fmt;

use ins_core::{GpsTime, ImuSample};

use super::Error;

/// A closed interval of GPS time, `start <= end`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TimeSpan {
    start: GpsTime,
    end: GpsTime,
}

impl TimeSpan {
    /// The span from `start` to `end`; an error if `end` is before `start`.
    pub fn new(start: GpsTime, end: GpsTime) -> Result<Self, Error> {
        if end < start {
            return Err(Error::Format {
                file: "<time span>".into(),
                reason: format!("span ends ({}) before it starts ({})", WeekSow(end), WeekSow(start)),
            });
        }
        Ok(Self { start, end })
    }

    /// The span of a series of times (any order); `None` for no times.
    pub fn of(times: impl IntoIterator<Item = GpsTime>) -> Option<Self> {
        times.into_iter().fold(None, |acc, t| match acc {
            None => Some(Self { start: t, end: t }),
            Some(s) => Some(Self { start: s.start.min(t), end: s.end.max(t) }),
        })
    }

    /// The span covered by IMU samples: from the start of the first interval to the end of the last.
    pub fn of_imu(samples: &[ImuSample]) -> Option<Self> {
        let (first, last) = (samples.first()?, samples.last()?);
        Some(Self { start: first.t_start().min(last.t_end), end: last.t_end.max(first.t_start()) })
    }

    /// First instant.
    pub fn start(&self) -> GpsTime {
        self.start
    }

    /// Last instant.
    pub fn end(&self) -> GpsTime {
        self.end
    }

    /// Length, s.
    pub fn length_s(&self) -> f64 {
        self.end - self.start
    }
}

impl fmt::Display for TimeSpan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (a, b) = (WeekSow(self.start), WeekSow(self.end));
        if self.start.week() == self.end.week() {
            write!(f, "GPS week {} {:.3}-{:.3} s", self.start.week(), a.sow_s(), b.sow_s())
        } else {
            write!(f, "{a} to {b}")
        }
    }
}

/// A time written as GPS week and seconds of week.
struct WeekSow(GpsTime);

impl WeekSow {
    fn sow_s(&self) -> f64 {
        self.0.sow_s()
    }
}

impl fmt::Display for WeekSow {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "GPS week {} {:.3} s", self.0.week(), self.0.sow_s())
    }
}

/// Check that named spans share some time and return the common span (their intersection).
///
/// The error ([`Error::NoOverlap`]) names the two spans that exclude each other: the one that starts last and
/// the one that ends first. Spans that only touch (one ends where the other starts) do not overlap: a
/// single shared instant navigates nothing. An empty list is an error too.
pub fn check_overlap(spans: &[(&str, TimeSpan)]) -> Result<TimeSpan, Error> {
    let (Some(late), Some(early)) =
        (spans.iter().max_by_key(|(_, s)| s.start), spans.iter().min_by_key(|(_, s)| s.end))
    else {
        return Err(Error::Format { file: "<time spans>".into(), reason: "no time spans to compare".into() });
    };
    if late.1.start >= early.1.end {
        // Name the one that ends first first (it is the earlier data).
        return Err(Error::NoOverlap {
            first: early.0.to_string(),
            first_span: early.1,
            second: late.0.to_string(),
            second_span: late.1,
        });
    }
    Ok(TimeSpan { start: late.1.start, end: early.1.end })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(week: u32, sow: f64) -> GpsTime {
        GpsTime::from_week_sow(week, sow).unwrap()
    }

    fn span(a: GpsTime, b: GpsTime) -> TimeSpan {
        TimeSpan::new(a, b).unwrap()
    }

    #[test]
    fn intersection_of_three() {
        let imu = span(t(2374, 243261.854), t(2374, 243810.585));
        let gnss = span(t(2374, 243258.499), t(2374, 243807.499));
        let reference = span(t(2374, 243300.0), t(2374, 243900.0));
        let c = check_overlap(&[("imu", imu), ("gnss", gnss), ("reference", reference)]).unwrap();
        assert_eq!(c, span(t(2374, 243300.0), t(2374, 243807.499)));
        assert!((c.length_s() - 507.499).abs() < 1e-9);
    }

    #[test]
    fn disjoint_names_both_spans_in_week_and_seconds() {
        let imu = span(t(1485, 152143.09), t(1485, 155673.49));
        let gnss = span(t(1486, 152142.0), t(1486, 155673.0));
        let reference = span(t(1485, 152143.0), t(1485, 155672.0));
        let e = check_overlap(&[("imu", imu), ("gnss", gnss), ("reference", reference)]).unwrap_err();
        let msg = e.to_string();
        // The reference ends first (155672 s of week 1485); the GNSS starts last.
        assert!(msg.contains("`reference`") && msg.contains("`gnss`"), "{msg}");
        assert!(msg.contains("GPS week 1485 152143.000-155672.000 s"), "{msg}");
        assert!(msg.contains("GPS week 1486 152142.000-155673.000 s"), "{msg}");
    }

    #[test]
    fn touching_spans_do_not_overlap_and_order_does_not_matter() {
        let a = span(t(2000, 10.0), t(2000, 20.0));
        let b = span(t(2000, 20.0), t(2000, 30.0));
        assert!(check_overlap(&[("a", a), ("b", b)]).is_err());
        assert!(check_overlap(&[("b", b), ("a", a)]).is_err());
        assert!(check_overlap(&[]).is_err());
        assert!(TimeSpan::new(t(2000, 20.0), t(2000, 10.0)).is_err());
        assert_eq!(TimeSpan::of([t(2000, 5.0), t(2000, 1.0), t(2000, 3.0)]), Some(span(t(2000, 1.0), t(2000, 5.0))));
        assert_eq!(TimeSpan::of([]), None);
    }

    #[test]
    fn a_span_across_a_week_boundary_shows_both_weeks() {
        let s = span(t(2000, 604_790.0), t(2001, 10.0));
        assert_eq!(s.to_string(), "GPS week 2000 604790.000 s to GPS week 2001 10.000 s");
    }
}
