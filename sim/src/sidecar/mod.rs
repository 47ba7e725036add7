//! Small hidden files beside a run, `.NAME.mcap.KIND`, that keep what its MCAP file cannot
//! say and `experiment status` needs: the wall time of the segments before a resume
//! ([`earlier`]) and the threads it runs on ([`threads`]). Each holds one `key = value`
//! line. They are figures for the status only: a missing or unreadable one reads as
//! "none", and failing to write one loses no data.
//!
//! The run's writers (`spec`, `resume`, the experiment runner) and its reader (`status`)
//! both sit above this module, so neither calls up into the other.

pub mod earlier;
pub mod threads;

use std::path::{Path, PathBuf};

/// The side file of kind `kind` beside the run `out` (`NAME.mcap`): `.NAME.mcap.KIND`.
#[must_use]
pub fn path(out: &Path, kind: &str) -> PathBuf {
    let name = out.file_name().map_or_else(Default::default, |n| {
        let mut s = std::ffi::OsString::from(".");
        s.push(n);
        s.push(".");
        s.push(kind);
        s
    });
    out.with_file_name(name)
}

/// The value of `key` in the side file `kind` of `out`, parsed (`None` without the file, the
/// line, or a value that parses).
fn read<T: std::str::FromStr>(out: &Path, kind: &str, key: &str) -> Option<T> {
    let text = std::fs::read_to_string(path(out, kind)).ok()?;
    text.lines()
        .find_map(|l| l.strip_prefix(key)?.strip_prefix(" = "))
        .and_then(|v| v.trim().parse::<T>().ok())
}

/// Writes `key = value` as the side file `kind` of `out`.
fn write(out: &Path, kind: &str, key: &str, value: impl std::fmt::Display) -> std::io::Result<()> {
    std::fs::write(path(out, kind), format!("{key} = {value}\n"))
}

/// Removes the side file `kind` of `out` (none there is no error).
fn remove(out: &Path, kind: &str) -> std::io::Result<()> {
    match std::fs::remove_file(path(out, kind)) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e),
        _ => Ok(()),
    }
}
