//! Atomic file replacement: every file gins writes appears whole or not at all.
//!
//! The new content goes to a temporary file in the target's own directory (a rename is atomic only within
//! one file system), is flushed and `fsync`ed, and only then renamed over the target; the directory is synced
//! so the rename itself survives a crash. Any failure before the rename (a full disk, an error in the
//! caller's writer, a panic that drops the file) removes the temporary file and leaves the previous target
//! exactly as it was.
//!
//! Written with `std` alone: `File::create_new` gives the unique temporary name and `fs::rename` the atomic
//! replacement; the `tempfile` crate would add a dependency tree (rustix) for the same two calls and does
//! not sync the directory.
//!
//! ```
//! use std::io::Write;
//! let dir = std::env::temp_dir().join(format!("gins-io-atomic-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir)?;
//! let path = dir.join("summary.md");
//! gins_io::write_atomic(&path, |w| w.write_all(b"first\n"))?;
//! // A writer that fails half way: the error (naming the file) comes back, the first version is still there.
//! let r = gins_io::write_atomic(&path, |w| {
//!     w.write_all(b"second, partial")?;
//!     Err::<(), _>(std::io::Error::other("disk full"))
//! });
//! assert!(r.unwrap_err().to_string().contains("summary.md: disk full"));
//! assert_eq!(std::fs::read_to_string(&path)?, "first\n");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::Error;

/// Distinguishes temporary files of one process.
static SEQUENCE: AtomicU64 = AtomicU64::new(0);

/// A file being written in place of `target`: bytes go to a temporary sibling until [`AtomicFile::commit`].
/// Dropped without a commit, it removes the temporary file and the target is untouched.
#[derive(Debug)]
pub struct AtomicFile {
    out: Option<BufWriter<File>>,
    tmp: PathBuf,
    target: PathBuf,
}

impl AtomicFile {
    /// Start replacing `target` (its directory is created if needed). Nothing at `target` changes until
    /// [`AtomicFile::commit`].
    pub fn create(target: &Path) -> Result<Self, Error> {
        let io_err = |path: &Path| {
            let path = path.to_path_buf();
            move |source| Error::Io { path, source }
        };
        let name = target.file_name().ok_or_else(|| Error::Io {
            path: target.to_path_buf(),
            source: io::Error::new(io::ErrorKind::InvalidInput, "not a file name"),
        })?;
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&dir).map_err(io_err(&dir))?;
        loop {
            let n = SEQUENCE.fetch_add(1, Ordering::Relaxed);
            let mut tmp_name = std::ffi::OsString::from(".");
            tmp_name.push(name);
            tmp_name.push(format!(".{}.{n}.tmp", std::process::id()));
            let tmp = dir.join(tmp_name);
            match File::create_new(&tmp) {
                Ok(f) => {
                    // Keep the permissions of the file being replaced (best effort: a new target has none).
                    if let Ok(meta) = std::fs::metadata(target) {
                        let _ = f.set_permissions(meta.permissions());
                    }
                    return Ok(Self {
                        out: Some(BufWriter::with_capacity(1 << 16, f)),
                        tmp,
                        target: target.to_path_buf(),
                    });
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(io_err(&tmp)(e)),
            }
        }
    }

    /// The file this will replace.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Flush, `fsync`, rename over the target and sync its directory. On error the temporary file is removed
    /// and the target is as it was.
    pub fn commit(mut self) -> Result<(), Error> {
        let io_err = |path: &Path| {
            let path = path.to_path_buf();
            move |source| Error::Io { path, source }
        };
        let Some(out) = self.out.take() else { return Ok(()) };
        let file = out.into_inner().map_err(|e| io_err(&self.tmp)(e.into_error()))?;
        file.sync_all().map_err(io_err(&self.tmp))?;
        drop(file);
        std::fs::rename(&self.tmp, &self.target).map_err(io_err(&self.target))?;
        // Renamed: nothing left to clean up, whatever the directory sync says.
        self.tmp = PathBuf::new();
        sync_dir(&self.target).map_err(io_err(&self.target))
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self.out.as_mut() {
            Some(w) => w.write(buf),
            None => Err(io::Error::other("file already committed")),
        }
    }

    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        match self.out.as_mut() {
            Some(w) => w.write_all(buf),
            None => Err(io::Error::other("file already committed")),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        self.out.as_mut().map_or(Ok(()), |w| w.flush())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.tmp.as_os_str().is_empty() {
            // Not committed: close, then remove the partial file. Errors cannot be reported from a drop; the
            // target is untouched either way.
            drop(self.out.take());
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

#[cfg(unix)]
fn sync_dir(target: &Path) -> io::Result<()> {
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    File::open(dir)?.sync_all()
}

#[cfg(not(unix))]
fn sync_dir(_target: &Path) -> io::Result<()> {
    // Windows cannot open a directory as a file; its rename is already durable with the file's flush.
    Ok(())
}

/// Write `path` atomically: `write` fills a temporary file in the same directory, which replaces `path` only
/// after `write` returned `Ok` and the data is on disk (flush + `fsync` + rename). If `write` fails (or the
/// flush, sync or rename does) the error is returned and the previous file at `path` is left intact.
///
/// `write` sees an [`std::io::Write`]; its I/O error comes back as [`Error::Io`] naming `path`.
pub fn write_atomic<T>(path: &Path, write: impl FnOnce(&mut AtomicFile) -> io::Result<T>) -> Result<T, Error> {
    let mut f = AtomicFile::create(path)?;
    let out = write(&mut f).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
    f.commit()?;
    Ok(out)
}
