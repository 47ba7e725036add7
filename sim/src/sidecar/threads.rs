//! The threads a run runs on, kept beside it for `experiment status`.
//!
//! A run's epochs may run on several threads (`--threads`), which the run file cannot say:
//! its bytes are the same for every thread count. The experiment runner writes
//! `.NAME.mcap.threads` when it starts or resumes a run on more than one thread (and
//! removes it at one); `status` counts a run's core time as its wall time times that.

use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};

const KIND: &str = "threads";
const KEY: &str = "threads";

/// The record beside the run `out` (`NAME.mcap`).
#[must_use]
pub fn path(out: &Path) -> PathBuf {
    super::path(out, KIND)
}

/// The threads the run `out` ran on: 1 without a record (or with an unreadable one).
#[must_use]
pub fn threads(out: &Path) -> u32 {
    super::read::<u32>(out, KIND, KEY)
        .filter(|&n| n >= 1)
        .unwrap_or(1)
}

/// Records that the run `out` runs on `threads` threads. A status figure only: failing to
/// write it loses no data, so the error is the caller's to ignore.
///
/// # Errors
/// The file cannot be written or removed.
pub fn record(out: &Path, threads: NonZeroUsize) -> std::io::Result<()> {
    if threads.get() > 1 {
        super::write(out, KIND, KEY, threads)
    } else {
        super::remove(out, KIND)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recorded_threads_read_back_and_one_removes_the_record() {
        assert_eq!(
            path(Path::new("exp/cone-s5-r00.mcap")),
            Path::new("exp/.cone-s5-r00.mcap.threads")
        );
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("cone-s5-r00.mcap");
        assert_eq!(threads(&out), 1);
        record(&out, NonZeroUsize::new(4).unwrap()).unwrap();
        assert_eq!(threads(&out), 4);
        record(&out, NonZeroUsize::MIN).unwrap();
        assert!(!path(&out).exists());
        assert_eq!(threads(&out), 1);
        std::fs::write(path(&out), "threads = 0\n").unwrap();
        assert_eq!(threads(&out), 1, "0 threads is no record");
    }
}
