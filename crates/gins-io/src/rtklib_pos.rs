//! An RTKLIB `.pos` writer: the solution in the layout `rnx2rtkp` writes with `out-solformat = llh`,
//! `out-timesys = gpst`, `out-timeform = hms`, `out-outvel = on`, so RTKPLOT, RTKLIB's own tools and the
//! scripts around them read a gins solution as they read an RTKLIB one (and [`crate::rtklib::read_pos`]
//! reads it back).
//!
//! ## Layout
//! `%` header lines (program, start and end of the data, the meaning of `Q`, the mapping used), then the
//! column header and one white-space separated line per row, with RTKLIB's C formats:
//!
//! | columns | from [`SolutionRow`] | printed |
//! |---|---|---|
//! | `GPST` | `time`, GPS time (no leap seconds) as `yyyy/mm/dd hh:mm:ss.sss` | rounded to 1 ms |
//! | `latitude(deg) longitude(deg)` | `position`, WGS84, degrees | `%14.9f` (1e-9 deg, 0.1 mm) |
//! | `height(m)` | `position.height_m`, **ellipsoidal** | `%10.4f` |
//! | `Q` | `status`, through [`PosQuality`] (below) | `%3d` |
//! | `ns` | not in the row: `0` | `%3d` |
//! | `sdn(m) sde(m) sdu(m)` | `sigma_pos_ned_m` (down and up sigmas are equal) | `%8.4f` |
//! | `sdne(m) sdeu(m) sdun(m)` | not in the row (only the diagonal is): `0` | `%8.4f` |
//! | `age(s) ratio` | not in the row (no differential age, no ambiguity ratio test): `0` | `%6.2f %6.1f` |
//! | `vn ve vu (m/s)` | `vel_ned_mps`, north, east, **up** (`-vd`) | `%10.5f` |
//! | `sdvn sdve sdvu` | `sigma_vel_ned_mps` | `%9.5f %8.5f %8.5f` |
//! | `sdvne sdveu sdvun` | not in the row: `0` | `%8.5f` |
//!
//! The velocity columns are left out with [`PosOptions::velocity`] `= false` (the 15-column layout).
//! A sigma below the printed resolution (0.1 mm, 0.01 mm/s) is written as that resolution, the smallest
//! positive value the column can hold: RTKLIB readers take `0` for "no sigma", and rounding a sigma up is
//! the conservative direction. A row without a sigma (NaN, "not estimated") or with a non-finite position
//! or velocity cannot be written honestly and is an error naming the row.
//!
//! ## The quality flag `Q`
//! RTKLIB's `Q` describes a GNSS solution (1 fix, 2 float, 3 SBAS, 4 DGPS, 5 single, 6 PPP); a gins row
//! says how far the *filter* has come, not what the aiding receiver had, and never that an integer
//! ambiguity was fixed. The default mapping ([`PosQuality::default`]) is the one for the paper's system, a
//! MEMS IMU aided by RTK positions:
//! - `full` (every state of the run, heading validated) -> **2 (float)**: a converged estimate from
//!   real-valued states as good as the RTK aiding allows, without any integer constraint of its own;
//! - `9-state` (navigating, heading and biases not yet validated) -> **5 (single)**: not to be trusted
//!   beyond a standalone fix;
//! - `aligning` (no attitude, so no inertial solution) -> **no line**: `rnx2rtkp` writes no line for an
//!   epoch without a solution (`Q = 0` does not occur in its files).
//!
//! For a run aided by standalone or DGPS fixes, set `full` to 5 or 4 so the file claims no more than the
//! aiding ([`PosQuality::standalone_aided`]). Values outside 1-6 are refused.
//!
//! ```
//! use gins_io::{FilterStatus, HeightDatum, SolutionRow, rtklib, rtklib_pos};
//! use ins_core::{Euler, Geodetic, GpsTime};
//! use nalgebra::Vector3;
//!
//! let row = SolutionRow {
//!     time: GpsTime::from_week_sow(1905, 486_000.25)?,
//!     position: Geodetic::from_degrees(35.6666666667, 139.7888888889, 59.5),
//!     vel_ned_mps: Vector3::new(3.0, -4.0, 0.2),
//!     euler: Euler::from_degrees(0.0, 0.0, 307.0),
//!     sigma_pos_ned_m: Vector3::new(0.02, 0.02, 0.05),
//!     sigma_vel_ned_mps: Vector3::repeat(0.01),
//!     sigma_euler_rad: Vector3::repeat(0.01),
//!     status: FilterStatus::Full,
//!     gyro_bias_radps: Vector3::zeros(),
//!     accel_bias_mps2: Vector3::zeros(),
//! };
//! let dir = std::env::temp_dir().join(format!("gins-io-pos-doc-{}", std::process::id()));
//! let path = dir.join("run.pos");
//! rtklib_pos::write_pos(&path, &[row], &rtklib_pos::PosOptions::default())?;
//! let text = std::fs::read_to_string(&path)?;
//! assert!(text.lines().last().unwrap().starts_with("2016/07/15 15:00:00.250   35.666666667  139.788888889"));
//! let back = rtklib::read_pos(&path, HeightDatum::Ellipsoid)?;
//! assert_eq!(back[0].quality, Some(2));
//! assert!((back[0].vel_ned_mps.unwrap().z - 0.2).abs() < 1e-5);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::calendar::civil;
use crate::fixed::fixed;
use crate::{AtomicFile, Error, FilterStatus, SolutionRow};

/// The RTKLIB `Q` written for each filter status; `None` leaves rows of that status out. See the module doc.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PosQuality {
    /// `Q` for rows still aligning (default `None`: no line).
    pub aligning: Option<u8>,
    /// `Q` for rows navigating with the 9 primary states (default 5, single).
    pub nine_state: Option<u8>,
    /// `Q` for rows with the full state set (default 2, float).
    pub full: Option<u8>,
}

impl Default for PosQuality {
    /// The mapping for RTK aiding (the paper's system): full 2, 9-state 5, aligning left out.
    fn default() -> Self {
        Self { aligning: None, nine_state: Some(5), full: Some(2) }
    }
}

impl PosQuality {
    /// The mapping for standalone aiding: full and 9-state both 5 (single), aligning left out.
    pub fn standalone_aided() -> Self {
        Self { aligning: None, nine_state: Some(5), full: Some(5) }
    }

    /// The `Q` for a status (`None`: no line).
    pub fn for_status(&self, status: FilterStatus) -> Option<u8> {
        match status {
            FilterStatus::Aligning => self.aligning,
            FilterStatus::NineState => self.nine_state,
            FilterStatus::Full => self.full,
        }
    }

    fn check(&self, file: &Path) -> Result<(), Error> {
        for (name, q) in [("aligning", self.aligning), ("9-state", self.nine_state), ("full", self.full)] {
            if let Some(q) = q {
                if !(1..=6).contains(&q) {
                    return Err(Error::Format {
                        file: file.to_path_buf(),
                        reason: format!("RTKLIB quality {q} for `{name}` rows is not one of 1-6"),
                    });
                }
            }
        }
        Ok(())
    }
}

/// What the `.pos` writer writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PosOptions {
    /// The `Q` of each filter status.
    pub quality: PosQuality,
    /// Write the nine velocity columns (RTKLIB's `out-outvel`; default `true`).
    pub velocity: bool,
}

impl Default for PosOptions {
    fn default() -> Self {
        Self { quality: PosQuality::default(), velocity: true }
    }
}

const COLUMNS: &str = "%  GPST                  latitude(deg) longitude(deg)  height(m)   Q  ns   sdn(m)   sde(m)   \
                       sdu(m)  sdne(m)  sdeu(m)  sdun(m) age(s)  ratio";
const VEL_COLUMNS: &str = "    vn(m/s)    ve(m/s)    vu(m/s)      sdvn     sdve     sdvu    sdvne    sdveu    sdvun";

/// `yyyy/mm/dd hh:mm:ss.sss` in GPST.
fn gpst(s: &mut String, row: &SolutionRow) {
    let c = civil(row.time, 0, 3);
    let _ = write!(
        s,
        "{:04}/{:02}/{:02} {:02}:{:02}:{:02}.{:03}",
        c.year, c.month, c.day, c.hour, c.minute, c.second, c.frac
    );
}

/// The error for row `k` that cannot be written.
pub(crate) fn bad_row(file: &Path, k: usize, row: &SolutionRow, what: &str) -> Error {
    Error::Format { file: file.to_path_buf(), reason: format!("row {k} (GPST {}): {what}", row.time) }
}

/// Check that the position is finite, naming the row otherwise.
pub(crate) fn check_position(file: &Path, k: usize, row: &SolutionRow) -> Result<(), Error> {
    let p = &row.position;
    for (name, v) in [("latitude", p.lat_rad), ("longitude", p.lon_rad), ("height", p.height_m)] {
        if !v.is_finite() {
            return Err(bad_row(file, k, row, &format!("{name} is {v}")));
        }
    }
    Ok(())
}

/// Format one data line (with its newline), or say why the row cannot be written.
fn line(s: &mut String, file: &Path, k: usize, row: &SolutionRow, q: u8, velocity: bool) -> Result<(), Error> {
    check_position(file, k, row)?;
    let sigma = |v: f64, name: &str, floor: f64| {
        if v.is_finite() && v >= 0.0 {
            Ok(v.max(floor))
        } else {
            Err(bad_row(file, k, row, &format!("{name} is {v} (not estimated): the format has no empty sigma")))
        }
    };
    let sp = row.sigma_pos_ned_m;
    let (sn, se, su) = (sigma(sp.x, "sdn", 1e-4)?, sigma(sp.y, "sde", 1e-4)?, sigma(sp.z, "sdu", 1e-4)?);
    gpst(s, row);
    s.push(' ');
    fixed(s, row.position.lat_rad.to_degrees(), 9, 14);
    s.push(' ');
    fixed(s, row.position.lon_rad.to_degrees(), 9, 14);
    s.push(' ');
    fixed(s, row.position.height_m, 4, 10);
    let _ = write!(s, " {q:3} {:3}", 0);
    for v in [sn, se, su, 0.0, 0.0, 0.0] {
        s.push(' ');
        fixed(s, v, 4, 8);
    }
    s.push_str("   0.00    0.0");
    if velocity {
        let v = row.vel_ned_mps;
        if !v.iter().all(|x| x.is_finite()) {
            return Err(bad_row(file, k, row, "the velocity is not finite"));
        }
        let sv = row.sigma_vel_ned_mps;
        let (a, b, c) = (sigma(sv.x, "sdvn", 1e-5)?, sigma(sv.y, "sdve", 1e-5)?, sigma(sv.z, "sdvu", 1e-5)?);
        for (x, w) in [(v.x, 10), (v.y, 10), (-v.z, 10), (a, 9), (b, 8), (c, 8), (0.0, 8), (0.0, 8), (0.0, 8)] {
            s.push(' ');
            fixed(s, x, 5, w);
        }
    }
    s.push('\n');
    Ok(())
}

/// Write the `.pos` text of `rows` to `out` (`file` names it in errors). Rows are written in the order
/// given, and their times, rounded to the millisecond the format prints, must strictly increase (RTKLIB
/// readers refuse a repeated epoch): a solution faster than 1 kHz, or out of order, is an error naming the
/// row; [`crate::decimate`] it first.
pub fn write_pos_to(out: &mut impl Write, file: &Path, rows: &[SolutionRow], opts: &PosOptions) -> Result<(), Error> {
    opts.quality.check(file)?;
    let io = |source| Error::Io { path: file.to_path_buf(), source };
    let q = &opts.quality;
    let name = |q: Option<u8>| q.map_or_else(|| "no line".to_string(), |q| q.to_string());
    let mut s = String::with_capacity(1 << 16);
    let _ = writeln!(s, "% program   : gins {} (gins-io RTKLIB .pos writer)", env!("CARGO_PKG_VERSION"));
    let written: Vec<&SolutionRow> = rows.iter().filter(|r| q.for_status(r.status).is_some()).collect();
    for (label, r) in [("obs start", written.first()), ("obs end  ", written.last())] {
        if let Some(r) = r {
            s.push_str("% ");
            s.push_str(label);
            s.push_str(" : ");
            gpst(&mut s, r);
            let _ = writeln!(s, " GPST (week{:04} {:10.3}s)", r.time.week(), r.time.sow_s());
        }
    }
    s.push_str("% pos mode  : GNSS/INS integrated (gins)\n");
    s.push_str(
        "% (lat/lon/height=WGS84/ellipsoidal,Q=1:fix,2:float,3:sbas,4:dgps,5:single,6:ppp,ns=# of satellites)\n",
    );
    let _ = writeln!(
        s,
        "% Q from the gins filter status: full={}, 9-state={}, aligning={}; ns, age, cross terms not carried (0)",
        name(q.full),
        name(q.nine_state),
        name(q.aligning)
    );
    s.push_str(COLUMNS);
    if opts.velocity {
        s.push_str(VEL_COLUMNS);
    }
    s.push('\n');
    // The format resolves 1 ms: two rows in the same printed millisecond would read back as a duplicate
    // epoch, so they are refused here, where the caller can still decimate.
    let mut last_ms: Option<(usize, i64)> = None;
    for (k, r) in rows.iter().enumerate() {
        if let Some(qv) = q.for_status(r.status) {
            let ms = r.time.as_nanos().saturating_add(500_000).div_euclid(1_000_000);
            if let Some((j, prev)) = last_ms {
                if ms <= prev {
                    return Err(bad_row(
                        file,
                        k,
                        r,
                        &format!(
                            "its time prints as the same or an earlier millisecond than row {j}'s (the format \
                             has 1 ms; decimate the solution)"
                        ),
                    ));
                }
            }
            last_ms = Some((k, ms));
            line(&mut s, file, k, r, qv, opts.velocity)?;
        }
        if s.len() > 1 << 16 {
            out.write_all(s.as_bytes()).map_err(io)?;
            s.clear();
        }
    }
    out.write_all(s.as_bytes()).map_err(io)?;
    out.flush().map_err(io)
}

/// Write `rows` to an RTKLIB `.pos` file at `path`, atomically ([`crate::write_atomic`]'s guarantee: a failed
/// write, or a row that cannot be written, leaves the previous file).
pub fn write_pos(path: &Path, rows: &[SolutionRow], opts: &PosOptions) -> Result<(), Error> {
    let mut f = AtomicFile::create(path)?;
    write_pos_to(&mut f, path, rows, opts)?;
    f.commit()
}

/// The `.pos` text of `rows`, in memory.
pub fn to_pos_string(rows: &[SolutionRow], opts: &PosOptions) -> Result<String, Error> {
    let mut out = Vec::new();
    write_pos_to(&mut out, &PathBuf::from("<pos>"), rows, opts)?;
    // Only ASCII is ever written.
    Ok(String::from_utf8_lossy(&out).into_owned())
}
