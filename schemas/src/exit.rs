//! The exit-code policy every redrock binary follows (README, "Exit codes"), in one place:
//! the codes, the two errors that carry them, one `report` that prints an error and maps it
//! to its code, and the stdout writer that treats a reader who stopped early as no error.
//!
//! It lives here because schemas is the one crate every binary depends on; each crate's
//! `error.rs` adds only which of its own library errors count as usage errors.

use std::io::Write as _;
use std::process::ExitCode;

/// The exit codes of every redrock binary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Exit {
    /// Done, nothing lost.
    Success = 0,
    /// A failure that is not the input's or the user's fault (a bug, a full disk).
    Failure = 1,
    /// A usage error: bad arguments, a bad config, an unreadable or foreign input file.
    Usage = 2,
    /// Some input was only partly readable, or a grid is incomplete: what was read is
    /// reported, and warnings say what was lost.
    Partial = 3,
}

impl From<Exit> for ExitCode {
    fn from(exit: Exit) -> Self {
        Self::from(exit as u8)
    }
}

/// A usage error: the user asked for something invalid (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Nothing could be answered because the input is cut short or inconsistent (exit code 3):
/// the warnings say what was lost, the message what could not be done.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct PartialError {
    /// What was lost, one line each (printed as warnings before the error).
    pub warnings: Vec<String>,
    /// What could not be done.
    pub message: String,
}

/// True when `err`, or an error in its chain, is a broken pipe: the reader of stdout
/// stopped early (`| head`), which is not the command's failure.
#[must_use]
pub fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|e| {
        e.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Prints `err` to stderr and maps it to its exit code: warnings and 3 for a
/// [`PartialError`]; 2 for a [`UsageError`] or anything `is_usage` accepts (a crate's own
/// library errors that mean bad input); silence and 0 for a broken pipe; 1 otherwise.
#[must_use]
pub fn report(err: &anyhow::Error, is_usage: impl Fn(&anyhow::Error) -> bool) -> ExitCode {
    if is_broken_pipe(err) {
        return Exit::Success.into();
    }
    if let Some(partial) = err.downcast_ref::<PartialError>() {
        for w in &partial.warnings {
            eprintln!("warning: {w}");
        }
        eprintln!("error: {err:#}");
        return Exit::Partial.into();
    }
    eprintln!("error: {err:#}");
    if err.downcast_ref::<UsageError>().is_some() || is_usage(err) {
        Exit::Usage.into()
    } else {
        Exit::Failure.into()
    }
}

/// Writes `text` to stdout. A reader that stopped early (`| head`) is not an error: the rest
/// is dropped and the command's exit code still says how it went.
///
/// # Errors
/// Any other write error of stdout.
pub fn print(text: &str) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => other,
    }
}

/// Writes one line to stdout through [`print()`] (`println!` panics on a closed pipe).
#[macro_export]
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::exit::print(&format!("{}\n", format_args!($($arg)*)))
    };
}

/// Runs `cmd` with its stdout closed before it starts (a reader that stopped at once, as
/// `| head -0`), stderr captured: the check every binary's exit-code test makes.
///
/// # Errors
/// When the pipe cannot be made or the command cannot start.
pub fn run_with_closed_stdout(
    cmd: &mut std::process::Command,
) -> std::io::Result<std::process::Output> {
    let (reader, writer) = std::io::pipe()?;
    drop(reader);
    cmd.stdout(writer)
        .stderr(std::process::Stdio::piped())
        .output()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn code(err: impl Into<anyhow::Error>) -> ExitCode {
        report(&err.into(), |e| {
            e.downcast_ref::<std::fmt::Error>().is_some()
        })
    }

    #[test]
    fn each_error_maps_to_its_code() {
        assert_eq!(code(UsageError("bad".into())), ExitCode::from(2));
        assert_eq!(
            code(anyhow::Error::new(UsageError("bad".into())).context("reading x")),
            ExitCode::from(2)
        );
        assert_eq!(
            code(PartialError {
                warnings: vec!["lost".into()],
                message: "cut".into()
            }),
            ExitCode::from(3)
        );
        assert_eq!(code(std::fmt::Error), ExitCode::from(2));
        assert_eq!(code(anyhow::anyhow!("bug")), ExitCode::from(1));
        let pipe = std::io::Error::from(std::io::ErrorKind::BrokenPipe);
        assert_eq!(
            code(anyhow::Error::new(pipe).context("writing")),
            ExitCode::from(0)
        );
        let full = std::io::Error::from(std::io::ErrorKind::StorageFull);
        assert_eq!(code(full), ExitCode::from(1));
    }

    #[test]
    fn exit_values_are_the_readmes() {
        assert_eq!(
            [Exit::Success, Exit::Failure, Exit::Usage, Exit::Partial].map(|e| e as u8),
            [0, 1, 2, 3]
        );
    }
}
