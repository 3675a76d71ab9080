//! Decimation of a solution onto a time grid, for the writers (a KML with a point per IMU epoch is
//! unusable; a 1 Hz track is what a map or an NMEA consumer wants).
//!
//! The grid is anchored on GPS time itself: its nodes are the whole multiples of the step since the GPS
//! epoch, so a 1 s step keeps the whole GPS seconds and a 0.2 s step keeps `.0 .2 .4 .6 .8`, whatever the
//! first row's time. From each grid interval `[k step, (k + 1) step)` the **first** row is kept: a row exactly
//! on a node (the navigator's output at a GNSS epoch, say) is kept, and a stream whose time tags jitter
//! still gives one row per interval, the one closest after the node. All arithmetic is on the integer
//! nanoseconds of [`GpsTime`]: no row is lost or doubled by a floating-point remainder.

use std::path::PathBuf;

use ins_core::GpsTime;

use crate::{Error, SolutionRow};

/// The largest grid step accepted, s (a week: a larger step is a unit mistake).
const MAX_STEP_S: f64 = 604_800.0;

/// The first row of each `every_s` interval of GPS time (see the module doc), in the order given.
///
/// `every_s` is rounded to whole nanoseconds; it must be finite, at least 1 ns and at most a week. Rows are
/// expected in increasing time (as the navigator writes them); a row in an interval before that of the last
/// row kept is dropped, so the output is strictly increasing in time even if the input is not.
///
/// ```
/// use gins_io::{FilterStatus, SolutionRow, decimate};
/// use ins_core::{Euler, Geodetic, GpsTime};
/// use nalgebra::Vector3;
/// # fn row(t_ns: i64) -> SolutionRow {
/// #     let z = Vector3::zeros();
/// #     SolutionRow { time: GpsTime::from_nanos(t_ns), position: Geodetic::from_degrees(44.0, -76.0, 80.0),
/// #         vel_ned_mps: z, euler: Euler::from_degrees(0.0, 0.0, 0.0), sigma_pos_ned_m: z, sigma_vel_ned_mps: z,
/// #         sigma_euler_rad: z, status: FilterStatus::Full, gyro_bias_radps: z, accel_bias_mps2: z }
/// # }
/// // 200 Hz rows with a little jitter: one row per whole second, the first at or after it.
/// let rows: Vec<SolutionRow> = (0..1000).map(|k| row(k * 5_000_000 + (k % 3) * 10_000)).collect();
/// let kept = decimate(&rows, 1.0)?;
/// let t: Vec<i64> = kept.iter().map(|r| r.time.as_nanos()).collect();
/// assert_eq!(t, [0, 1_000_020_000, 2_000_010_000, 3_000_000_000, 4_000_020_000]);
/// # Ok::<(), gins_io::Error>(())
/// ```
pub fn decimate(rows: &[SolutionRow], every_s: f64) -> Result<Vec<SolutionRow>, Error> {
    Ok(decimate_by(rows, every_s, |r| r.time)?.into_iter().copied().collect())
}

/// [`decimate`] for any records with a time: references to the first record of each `every_s` interval.
pub fn decimate_by<T>(items: &[T], every_s: f64, time: impl Fn(&T) -> GpsTime) -> Result<Vec<&T>, Error> {
    let mut grid = Grid::new(every_s)?;
    let mut out = Vec::with_capacity(items.len().min(1 << 20));
    for it in items {
        if grid.keep(time(it)) {
            out.push(it);
        }
    }
    Ok(out)
}

/// The rule of [`decimate`] for a stream, one time at a time: a writer that gets the solution at the IMU
/// rate keeps only the rows it will write, instead of holding an hour of 200 Hz rows first.
///
/// ```
/// use gins_io::Grid;
/// use ins_core::GpsTime;
/// let mut grid = Grid::new(0.5)?;
/// let kept: Vec<i64> = (0..12).map(|k| k * 100_000_000).filter(|&ns| grid.keep(GpsTime::from_nanos(ns))).collect();
/// assert_eq!(kept, [0, 500_000_000, 1_000_000_000]);
/// # Ok::<(), gins_io::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Grid {
    step_ns: i64,
    last: Option<i64>,
}

impl Grid {
    /// A grid of `every_s` seconds of GPS time (rounded to whole nanoseconds; finite, at least 1 ns, at most a
    /// week; an error naming the value otherwise).
    pub fn new(every_s: f64) -> Result<Grid, Error> {
        if !(1e-9..=MAX_STEP_S).contains(&every_s) {
            return Err(Error::Format {
                file: PathBuf::from("<decimate>"),
                reason: format!("grid step every_s = {every_s} s is not in [1e-9, 604800] s"),
            });
        }
        Ok(Grid { step_ns: (every_s * 1e9).round() as i64, last: None })
    }

    /// Whether a row at `t` is kept: the first in its interval, and in a later interval than the last kept.
    pub fn keep(&mut self, t: GpsTime) -> bool {
        let k = t.as_nanos().div_euclid(self.step_ns);
        if self.last.is_none_or(|l| k > l) {
            self.last = Some(k);
            true
        } else {
            false
        }
    }
}
