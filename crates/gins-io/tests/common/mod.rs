//! Helpers shared by the gins-io integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use gins_io::Error;

static COUNTER: AtomicUsize = AtomicUsize::new(0);

/// A fresh directory for one test.
pub fn scratch(tag: &str) -> PathBuf {
    let n = COUNTER.fetch_add(1, Ordering::SeqCst);
    let d = std::env::temp_dir().join(format!("gins-io-{tag}-{}-{n}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Write `text` to `dir/name`.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Assert that an error names `file:line:` and, if given, the field in backticks and the value.
pub fn assert_names(e: &Error, file: &Path, line: usize, field: Option<&str>, value: Option<&str>) {
    let msg = e.to_string();
    let loc = format!("{}:{line}:", file.display());
    assert!(msg.contains(&loc), "message `{msg}` should name `{loc}`");
    if let Some(f) = field {
        assert!(msg.contains(&format!("`{f}`")), "message `{msg}` should name field `{f}`");
    }
    if let Some(v) = value {
        assert!(msg.contains(v), "message `{msg}` should show the value `{v}`");
    }
}

/// The data directory, or `None` (and a note) when `GINS_DATA` is not set.
pub fn data_dir() -> Option<PathBuf> {
    match std::env::var_os("GINS_DATA") {
        Some(d) => Some(PathBuf::from(d)),
        None => {
            eprintln!("skipped: GINS_DATA not set");
            None
        }
    }
}
