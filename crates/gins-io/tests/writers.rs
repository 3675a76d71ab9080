//! Atomic writers: a write that fails part way (an injected I/O error, as from a full disk) leaves the
//! previous file exactly as it was and no temporary file behind; a write that succeeds replaces it whole.

mod common;

use std::io::{self, Write};
use std::path::Path;

use common::scratch;
use gins_io::{AtomicFile, FilterStatus, SolutionRow, solution, write_atomic};
use ins_core::{Euler, Geodetic, GpsTime};
use nalgebra::Vector3;

fn row(k: usize) -> SolutionRow {
    SolutionRow {
        time: GpsTime::from_week_sow(1485, 152200.0 + k as f64).unwrap(),
        position: Geodetic::from_degrees(44.2325, -76.4665, 39.9),
        vel_ned_mps: Vector3::new(1.0, -2.0, 0.1),
        euler: Euler::from_degrees(0.5, -1.0, 200.0),
        sigma_pos_ned_m: Vector3::new(0.5, 0.5, 1.0),
        sigma_vel_ned_mps: Vector3::repeat(0.05),
        sigma_euler_rad: Vector3::repeat(0.1f64.to_radians()),
        status: FilterStatus::Full,
        gyro_bias_radps: Vector3::repeat(1e-5),
        accel_bias_mps2: Vector3::repeat(1e-3),
    }
}

/// The names in `dir` other than `keep`.
fn others(dir: &Path, keep: &str) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != keep)
        .collect()
}

/// A writer that accepts `budget` bytes and then fails like a full disk (ENOSPC).
struct FullDisk<W> {
    inner: W,
    budget: usize,
}

impl<W: Write> Write for FullDisk<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.budget == 0 {
            return Err(io::Error::new(io::ErrorKind::StorageFull, "no space left on device"));
        }
        let n = buf.len().min(self.budget);
        self.budget -= n;
        self.inner.write(&buf[..n])
    }
    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

#[test]
fn a_write_failing_midway_keeps_the_previous_file() {
    let dir = scratch("atomic-fail");
    let path = dir.join("summary.md");
    std::fs::write(&path, "previous summary\n").unwrap();
    // 10 kB written, then the disk is full.
    let e = write_atomic(&path, |w| {
        let mut w = FullDisk { inner: w, budget: 10_000 };
        for k in 0..10_000 {
            writeln!(w, "line {k} of the new summary")?;
        }
        Ok(())
    })
    .unwrap_err();
    assert!(e.to_string().contains("summary.md") && e.to_string().contains("no space left"), "{e}");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "previous summary\n");
    assert!(others(&dir, "summary.md").is_empty(), "temporary files left: {:?}", others(&dir, "summary.md"));
    // The same call without the failure replaces the file whole.
    write_atomic(&path, |w| {
        for k in 0..10_000 {
            writeln!(w, "line {k} of the new summary")?;
        }
        Ok(())
    })
    .unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.lines().count(), 10_000);
    assert!(text.ends_with("line 9999 of the new summary\n"));
    assert!(others(&dir, "summary.md").is_empty());
}

#[test]
fn a_solution_that_fails_midway_keeps_the_previous_solution() {
    let dir = scratch("atomic-solution");
    let path = dir.join("solution.csv");
    let old: Vec<SolutionRow> = (0..5).map(row).collect();
    solution::write_solution(&path, &old).unwrap();
    let before = std::fs::read(&path).unwrap();
    // A run that writes 1000 rows through the streaming writer and then fails (the writer is dropped
    // without a commit, as `?` does on an error).
    let run = || -> Result<(), gins_io::Error> {
        let mut w = solution::SolutionWriter::create(&path)?;
        for k in 0..1000 {
            w.write(&row(k))?;
        }
        Err(gins_io::Error::Empty { file: path.clone() })
    };
    assert!(run().is_err());
    assert_eq!(std::fs::read(&path).unwrap(), before);
    assert!(others(&dir, "solution.csv").is_empty(), "{:?}", others(&dir, "solution.csv"));
    let back = solution::read_solution(&path).unwrap();
    assert_eq!(back.len(), old.len());
    assert_eq!(back[4].time, old[4].time);
    // Committed, the new solution replaces it.
    let mut w = solution::SolutionWriter::create(&path).unwrap();
    for k in 0..1000 {
        w.write(&row(k)).unwrap();
    }
    w.commit().unwrap();
    assert_eq!(solution::read_solution(&path).unwrap().len(), 1000);
}

#[test]
fn a_solution_write_into_a_full_disk_keeps_the_previous_solution() {
    let dir = scratch("atomic-full");
    let path = dir.join("solution.csv");
    solution::write_solution(&path, &[row(0)]).unwrap();
    let before = std::fs::read(&path).unwrap();
    // The solution writer on an atomic file behind a writer that runs out of space after 5 kB.
    let e = write_atomic(&path, |f| {
        let mut w = solution::SolutionWriter::new(FullDisk { inner: f, budget: 5_000 })
            .map_err(|e| io::Error::other(e.to_string()))?;
        for k in 0..100 {
            w.write(&row(k)).map_err(|e| io::Error::other(e.to_string()))?;
        }
        w.finish().map(|_| ()).map_err(|e| io::Error::other(e.to_string()))
    })
    .unwrap_err();
    assert!(e.to_string().contains("no space left"), "{e}");
    assert_eq!(std::fs::read(&path).unwrap(), before);
    assert!(others(&dir, "solution.csv").is_empty());
}

#[test]
fn atomic_file_creates_the_directory_and_keeps_permissions() {
    let dir = scratch("atomic-dir");
    let path = dir.join("a/b/out.csv");
    let mut f = AtomicFile::create(&path).unwrap();
    assert_eq!(f.target(), path.as_path());
    f.write_all(b"x\n").unwrap();
    assert!(!path.exists(), "nothing at the target before the commit");
    f.commit().unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "x\n");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o640)).unwrap();
        write_atomic(&path, |w| w.write_all(b"y\n")).unwrap();
        assert_eq!(std::fs::metadata(&path).unwrap().permissions().mode() & 0o777, 0o640);
    }
}
