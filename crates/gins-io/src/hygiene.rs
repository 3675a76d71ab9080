//! IMU stream hygiene: gaps, duplicate and backwards time stamps.
//!
//! A **gap** is where samples are missing. The nominal interval is the median interval of the data.
//! - For **rate-type** data (Kingston, drive_0708) and for in-memory streams ([`check_samples`]) a gap is an
//!   interval between consecutive time stamps longer than 1.5 nominal intervals ([`GAP_FACTOR`]). The readers
//!   hold the rates across a gap no longer than [`ins_core::MAX_SAMPLE_INTERVAL_S`] ("bridged": the sample
//!   covers the whole interval) and otherwise restart the stream after it ("unbridged": the sample covers one
//!   nominal interval and the navigator sees a discontinuity it must bridge or refuse).
//! - For **increment** data a longer interval is a longer increment, not a missing sample: the increment
//!   already integrates the whole interval. KF-GINS files ([`crate::kfgins`]) have a gap only beyond
//!   [`crate::kfgins::MAX_INCREMENT_INTERVAL_S`] (the format's own rule); SiIMU01 captures
//!   ([`crate::siimu01`]) have fixed 10 ms frames, so a longer interval there is a lost or dropped frame.
//!
//! In the text formats every sample's interval ends at its time tag and starts at the previous tag, except
//! after an unbridged gap, so a navigator never has to bridge between samples of the file: no increment is
//! stretched or counted twice.
//!
//! A time stamp equal to the previous one (**duplicate**) or earlier (**backwards**) is an error naming the line
//! (or, for an in-memory stream, the 1-based sample number): such data cannot be integrated without guessing.
//!
//! ```
//! use gins_io::{hygiene::check_samples, TimeOrder, Error};
//! use ins_core::{GpsTime, ImuSample};
//! use nalgebra::Vector3;
//!
//! let t0 = GpsTime::from_week_sow(2374, 243300.0)?;
//! let z = Vector3::zeros();
//! let at = |ms: i64| ImuSample::new(t0.add_nanos(ms * 1_000_000), 0.01, z, z).unwrap();
//! // 10 ms samples with 30 ms missing after the second one.
//! let gaps = check_samples(&[at(10), at(20), at(60), at(70)], 0.01, "test")?;
//! assert_eq!(gaps.len(), 1);
//! assert!((gaps[0].length_s - 0.04).abs() < 1e-12);
//! assert_eq!(gaps[0].missing_samples, 3);
//! // A repeated stamp is an error naming sample 3.
//! let err = check_samples(&[at(10), at(20), at(20)], 0.01, "test").unwrap_err();
//! assert!(matches!(err, Error::TimeOrder { line: 3, order: TimeOrder::Duplicate, .. }));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fmt;
use std::path::{Path, PathBuf};

use ins_core::{GpsTime, ImuSample};

use super::Error;

/// An interval longer than this many nominal intervals is a gap.
pub const GAP_FACTOR: f64 = 1.5;

/// Why a time stamp was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum TimeOrder {
    /// Equal to the previous stamp.
    Duplicate,
    /// Earlier than the previous stamp.
    Backwards,
}

impl fmt::Display for TimeOrder {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            TimeOrder::Duplicate => "a duplicate",
            TimeOrder::Backwards => "backwards",
        })
    }
}

/// A gap in an IMU stream.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gap {
    /// Line (or 1-based sample number) of the first sample after the gap.
    pub line: usize,
    /// Time stamp of the last sample before the gap.
    pub start: GpsTime,
    /// Time stamp of the first sample after the gap.
    pub end: GpsTime,
    /// `end - start`, s.
    pub length_s: f64,
    /// Samples missing, `round(length / nominal) - 1`.
    pub missing_samples: usize,
    /// Whether the interval is short enough ([`ins_core::MAX_SAMPLE_INTERVAL_S`]) to be spanned by one sample.
    pub bridged: bool,
}

/// An incremental check of a stream of time stamps: feed stamps in file order with [`ImuStreamCheck::push`].
#[derive(Clone, Debug)]
pub struct ImuStreamCheck {
    file: PathBuf,
    field: &'static str,
    nominal_dt_s: f64,
    previous: Option<(usize, GpsTime)>,
    gaps: Vec<Gap>,
}

impl ImuStreamCheck {
    /// A check for the stream read from `file` (a name for messages), time column `field`, nominal interval
    /// `nominal_dt_s` (> 0).
    pub fn new(file: &Path, field: &'static str, nominal_dt_s: f64) -> Self {
        Self { file: file.to_path_buf(), field, nominal_dt_s, previous: None, gaps: Vec::new() }
    }

    /// The next stamp, from `line`. A gap before it is recorded and returned; a duplicate or backwards stamp is
    /// an error ([`Error::TimeOrder`]) and leaves the check as it was.
    pub fn push(&mut self, line: usize, time: GpsTime) -> Result<Option<Gap>, Error> {
        let mut gap = None;
        if let Some((previous_line, previous)) = self.previous {
            if time <= previous {
                let order = if time == previous { TimeOrder::Duplicate } else { TimeOrder::Backwards };
                return Err(Error::TimeOrder {
                    file: self.file.clone(),
                    line,
                    field: self.field,
                    order,
                    time,
                    previous,
                    previous_line,
                });
            }
            let length_s = time - previous;
            if length_s > GAP_FACTOR * self.nominal_dt_s {
                let g = Gap {
                    line,
                    start: previous,
                    end: time,
                    length_s,
                    missing_samples: ((length_s / self.nominal_dt_s).round() as usize).saturating_sub(1),
                    bridged: length_s <= ins_core::MAX_SAMPLE_INTERVAL_S,
                };
                self.gaps.push(g);
                gap = Some(g);
            }
        }
        self.previous = Some((line, time));
        Ok(gap)
    }

    /// The gaps found so far.
    pub fn gaps(&self) -> &[Gap] {
        &self.gaps
    }

    /// The gaps found, consuming the check.
    pub fn into_gaps(self) -> Vec<Gap> {
        self.gaps
    }
}

/// Check an in-memory stream of samples (their end times): the gaps, or an error naming the 1-based number of
/// the first sample whose stamp repeats or goes back. `name` labels the stream in messages.
pub fn check_samples(samples: &[ImuSample], nominal_dt_s: f64, name: &str) -> Result<Vec<Gap>, Error> {
    let mut c = ImuStreamCheck::new(Path::new(name), "t_end", nominal_dt_s);
    for (i, s) in samples.iter().enumerate() {
        c.push(i + 1, s.t_end)?;
    }
    Ok(c.into_gaps())
}

/// Total time missing in `gaps` beyond one nominal interval each, s.
pub fn missing_time_s(gaps: &[Gap], nominal_dt_s: f64) -> f64 {
    gaps.iter().map(|g| g.length_s - nominal_dt_s).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(ms: i64) -> GpsTime {
        GpsTime::from_nanos(1_000_000_000_000 + ms * 1_000_000)
    }

    #[test]
    fn gap_threshold_is_one_and_a_half_intervals() {
        let mut c = ImuStreamCheck::new(Path::new("x"), "t", 0.01);
        assert!(c.push(1, t(0)).unwrap().is_none());
        assert!(c.push(2, t(14)).unwrap().is_none()); // 1.4 intervals: jitter, not a gap
        let g = c.push(3, t(30)).unwrap().unwrap(); // 1.6 intervals
        assert_eq!(g.line, 3);
        assert_eq!(g.missing_samples, 1);
        assert!(g.bridged);
        let g = c.push(4, t(2030)).unwrap().unwrap();
        assert!(!g.bridged);
        assert_eq!(g.missing_samples, 199);
        assert_eq!(c.gaps().len(), 2);
        assert!((missing_time_s(c.gaps(), 0.01) - (0.006 + 1.99)).abs() < 1e-9);
    }

    #[test]
    fn backwards_names_both_lines() {
        let mut c = ImuStreamCheck::new(Path::new("imu.csv"), "gps_sow_s", 0.1);
        c.push(7, t(100)).unwrap();
        let e = c.push(8, t(50)).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("imu.csv:8") && msg.contains("gps_sow_s") && msg.contains("line 7"), "{msg}");
        assert!(matches!(e, Error::TimeOrder { order: TimeOrder::Backwards, .. }));
        // the check is unchanged: the next good stamp is accepted
        assert!(c.push(9, t(200)).is_ok());
    }
}
