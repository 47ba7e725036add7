//! The wall time a resumed run spent before its file was made again.
//!
//! Resuming copies a partial file's messages up to its last checkpoint into a new file
//! (so that it ends byte-identical to an uninterrupted run), and that new file's creation
//! time is the resume's. Its creation-to-last-write time is then only the last segment's,
//! while its generations count from the start. A hidden file beside the run,
//! `.NAME.mcap.earlier`, keeps the seconds of the segments before: `experiment status` adds
//! them, and measures rates on whole runs.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

const KIND: &str = "earlier";
const KEY: &str = "seconds_before";

/// The record of earlier segments beside the run `out` (`NAME.mcap`).
#[must_use]
pub fn path(out: &Path) -> PathBuf {
    super::path(out, KIND)
}

/// Seconds the run `out` spent in segments before its current file (0 when none are
/// recorded, or the record is unreadable: the figure then undercounts, as before).
#[must_use]
pub fn seconds(out: &Path) -> f64 {
    super::read::<f64>(out, KIND, KEY)
        .filter(|s| s.is_finite() && *s >= 0.0)
        .unwrap_or(0.0)
}

/// Wall seconds of the file at `file`, creation to last write (`None` without creation
/// times, or when they are out of order).
#[must_use]
pub fn file_seconds(file: &Path) -> Option<f64> {
    let m = std::fs::metadata(file).ok()?;
    let (c, w): (SystemTime, SystemTime) = (m.created().ok()?, m.modified().ok()?);
    w.duration_since(c).ok().map(|d| d.as_secs_f64())
}

/// Before resuming `partial` (the run `out`'s): the seconds its earlier segments and its
/// own file took, to keep once the copy replaces it.
#[must_use]
pub fn before_resume(partial: &Path, out: &Path) -> f64 {
    seconds(out) + file_seconds(partial).unwrap_or(0.0)
}

/// Keeps `seconds` as the run `out`'s earlier segments. A status figure only: failing to
/// write it loses no data, so the error is the caller's to ignore.
///
/// # Errors
/// The file cannot be written.
pub fn record(out: &Path, seconds: f64) -> std::io::Result<()> {
    super::write(out, KIND, KEY, seconds)
}

/// A run started from scratch has no earlier segments.
pub fn clear(out: &Path) {
    let _ = super::remove(out, KIND);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recorded_seconds_read_back_and_clear() {
        assert_eq!(
            path(Path::new("exp/cone-s5-r00.mcap")),
            Path::new("exp/.cone-s5-r00.mcap.earlier")
        );
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("cone-s5-r00.mcap");
        assert!((seconds(&out) - 0.0).abs() < f64::EPSILON);
        record(&out, 1234.5).unwrap();
        assert!((seconds(&out) - 1234.5).abs() < 1e-9);
        std::fs::write(path(&out), "seconds_before = -3\n").unwrap();
        assert!((seconds(&out) - 0.0).abs() < f64::EPSILON);
        clear(&out);
        assert!(!path(&out).exists());
    }
}
