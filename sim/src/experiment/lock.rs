//! One writer per run: the advisory lock each experiment process takes on a run before
//! writing it, and the check a finished file must pass before it is trusted.

use std::path::{Path, PathBuf};

/// What a damaged finished file is renamed to (with `.2`, `.3`... when taken): kept, never
/// deleted.
pub const CORRUPT_SUFFIX: &str = "NAME.mcap.corrupt";

/// This process's claim on one run: an advisory lock (`flock`, through std's
/// `File::try_lock`) on `.NAME.lock` beside the run's file, held from the decision to write
/// the run until its file has its finished name. Another process that finds the run locked
/// skips it. Dropping the claim removes the lock file while still holding it, then closes
/// it, which releases the lock; a killed writer's lock is released by the kernel, and its
/// `.partial` is resumed by whoever claims the run next.
pub struct RunLock {
    path: PathBuf,
    _file: std::fs::File,
}

impl Drop for RunLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Claims the run written to `out`: `None` when another process holds it.
pub fn lock_run(out: &Path) -> std::io::Result<Option<RunLock>> {
    let name = out
        .file_name()
        .map_or_else(|| "run".into(), |n| n.to_string_lossy().into_owned());
    let path = out.with_file_name(format!(".{name}.lock"));
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)?;
    match file.try_lock() {
        // The holder before us removes the lock file before releasing it: a lock taken on
        // a file no longer at `path` guards nothing (a third process may hold a new one).
        Ok(()) if !same_file(&file, &path) => Ok(None),
        Ok(()) => Ok(Some(RunLock { path, _file: file })),
        Err(std::fs::TryLockError::WouldBlock) => Ok(None),
        Err(std::fs::TryLockError::Error(e)) => Err(e),
    }
}

/// Whether the open `file` is still the one at `path`.
fn same_file(file: &std::fs::File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt as _;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// Whether a finished file can be trusted: the structural check (magic at both ends,
/// footer, summary), or with `full` every chunk's CRC and every message as well.
pub fn trusted(out: &Path, full: bool) -> Result<(), redrock_schemas::Damage> {
    if full {
        redrock_schemas::check_full(out).map(|_| ())
    } else {
        redrock_schemas::check_structure(out)
    }
}

/// Renames a damaged finished file to `NAME.mcap.corrupt` (or `.corrupt.2`, `.corrupt.3`,
/// ... when that is taken) and returns the new name. Call it holding the run's lock.
pub fn set_aside(out: &Path) -> std::io::Result<PathBuf> {
    let name = out
        .file_name()
        .map_or_else(|| "run.mcap".into(), |n| n.to_string_lossy().into_owned());
    for k in 1u32.. {
        let to = out.with_file_name(if k == 1 {
            format!("{name}.corrupt")
        } else {
            format!("{name}.corrupt.{k}")
        });
        if !to.exists() {
            std::fs::rename(out, &to)?;
            return Ok(to);
        }
    }
    unreachable!("some suffix is free")
}
