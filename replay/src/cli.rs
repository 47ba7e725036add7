//! The `redrock-replay` command line (also mounted as `redrock replay`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use redrock_schemas::ReadError;

use crate::catalog::CatalogError;
use crate::commands::replay::replay;

/// Exit code for usage errors.
pub const EXIT_USAGE: u8 = 2;
/// Exit code when the input was only partly readable (what was read is replayed).
pub const EXIT_PARTIAL: u8 = 3;

/// The rerun version this build writes; `pip install rerun-sdk==` this gives the viewer.
pub const RERUN_VERSION: &str = "0.36.3";

/// A usage error (exit code 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Nothing could be replayed because the input is cut short or inconsistent (exit code 3):
/// the warnings say what was lost, the message what could not be done.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct PartialError {
    /// What was lost, one line each (printed as warnings before the error).
    pub warnings: Vec<String>,
    /// What could not be done.
    pub message: String,
}

/// Replay a recorded run as a rerun recording (`.rrd`), or stream it to a viewer.
#[derive(Debug, clap::Parser)]
#[command(name = "redrock-replay", version, about)]
pub struct Cli {
    /// What to replay.
    #[command(flatten)]
    pub args: ReplayArgs,
}

/// Arguments of a replay.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The run file (`.mcap`, or a killed run's `.mcap.partial`).
    pub file: PathBuf,
    /// Output `.rrd` (default: the input's name with `.rrd`).
    #[arg(short = 'o', long, conflicts_with_all = ["spawn", "connect"])]
    pub out: Option<PathBuf>,
    /// Replay the test simulation (the default when the file has one).
    #[arg(long, conflicts_with_all = ["generation", "epoch"])]
    pub test: bool,
    /// Generation of the epoch to replay (evolution runs; with --epoch).
    #[arg(long, requires = "epoch")]
    pub generation: Option<u32>,
    /// Epoch to replay (with --generation).
    #[arg(long, requires = "generation")]
    pub epoch: Option<u32>,
    /// Iterations to replay, `A..B` (B exclusive; `A..` or `..B` also work).
    #[arg(long, value_parser = parse_range)]
    pub iterations: Option<IterRange>,
    /// Log every N-th recorded frame.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub stride: u32,
    /// Also draw each agent's field-of-view footprint on the base.
    #[arg(long)]
    pub fov: bool,
    /// Start a `rerun` viewer found on PATH and stream to it (no file is written).
    #[arg(long, conflicts_with = "connect")]
    pub spawn: bool,
    /// The port of the viewer `--spawn` starts (a viewer already listening there is
    /// reused, as rerun does).
    #[arg(long, default_value_t = 9876, requires = "spawn")]
    pub port: u16,
    /// The address the viewer `--spawn` starts listens on. The default, loopback, keeps the
    /// streamed swarm and the viewer's proxy on this machine; another address (`0.0.0.0`:
    /// every interface) lets other machines connect, and anyone who can reach the port can
    /// read the recording or log into the viewer.
    #[arg(long, default_value_t = std::net::IpAddr::V4(std::net::Ipv4Addr::LOCALHOST), requires = "spawn")]
    pub bind: std::net::IpAddr,
    /// Stream to a running viewer, e.g. `rerun+http://127.0.0.1:9876/proxy`.
    #[arg(long)]
    pub connect: Option<String>,
}

/// An iteration range `A..B` (either end optional).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IterRange {
    /// First iteration.
    pub start: Option<u32>,
    /// One past the last iteration.
    pub end: Option<u32>,
}

pub(crate) fn parse_range(s: &str) -> Result<IterRange, String> {
    let (a, b) = s
        .split_once("..")
        .ok_or_else(|| format!("`{s}`: expected A..B, A.. or ..B (iterations, B exclusive)"))?;
    let num = |t: &str| -> Result<Option<u32>, String> {
        if t.is_empty() {
            Ok(None)
        } else {
            t.parse()
                .map(Some)
                .map_err(|_| format!("`{t}` is not an iteration number (0..2^32)"))
        }
    };
    let r = IterRange {
        start: num(a)?,
        end: num(b)?,
    };
    if let (Some(a), Some(b)) = (r.start, r.end)
        && a >= b
    {
        return Err(format!("`{s}`: the range is empty (A must be below B)"));
    }
    Ok(r)
}

/// The default output: the input's name with `.rrd` (`run.mcap`, `run.mcap.partial` ->
/// `run.rrd`).
#[must_use]
pub fn default_output(input: &Path) -> PathBuf {
    let name = input
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stem = name
        .strip_suffix(".partial")
        .unwrap_or(&name)
        .strip_suffix(".mcap")
        .unwrap_or_else(|| name.strip_suffix(".partial").unwrap_or(&name))
        .to_owned();
    input.with_file_name(format!("{stem}.rrd"))
}

/// Runs a parsed command line and prints where the recording is.
pub fn run(args: &ReplayArgs) -> anyhow::Result<ExitCode> {
    let outcome = replay(args)?;
    if let Some(out) = &outcome.out {
        println!("{}", out.display());
    }
    eprintln!(
        "replayed {} frames, {} events, {} delivery chains{}",
        outcome.logged.frames,
        outcome.logged.events,
        outcome.logged.links,
        outcome.out.as_ref().map_or(String::new(), |o| format!(
            "; view it with `rerun {}` (pip install rerun-sdk=={RERUN_VERSION})",
            o.display()
        ))
    );
    for w in &outcome.warnings {
        eprintln!("warning: {w}");
    }
    if outcome.warnings.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("warning: replayed what was readable and valid");
        Ok(ExitCode::from(EXIT_PARTIAL))
    }
}

/// Prints an error and maps it to its exit code.
#[must_use]
pub fn report_error(err: &anyhow::Error) -> ExitCode {
    if let Some(partial) = err.downcast_ref::<PartialError>() {
        for w in &partial.warnings {
            eprintln!("warning: {w}");
        }
        eprintln!("error: {err:#}");
        return ExitCode::from(EXIT_PARTIAL);
    }
    eprintln!("error: {err:#}");
    let unreadable = |e: &ReadError| {
        matches!(
            e,
            ReadError::NotMcap { .. }
                | ReadError::UnsupportedSchema { .. }
                | ReadError::Io { .. }
                | ReadError::BadHeader { .. }
        )
    };
    let usage = err.downcast_ref::<UsageError>().is_some()
        || err.downcast_ref::<CatalogError>().is_some()
        || err.downcast_ref::<ReadError>().is_some_and(unreadable);
    if usage {
        ExitCode::from(EXIT_USAGE)
    } else {
        ExitCode::FAILURE
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_parse_and_refuse_nonsense() {
        assert_eq!(
            parse_range("10..20"),
            Ok(IterRange {
                start: Some(10),
                end: Some(20)
            })
        );
        assert_eq!(
            parse_range("..20").unwrap(),
            IterRange {
                start: None,
                end: Some(20)
            }
        );
        assert!(parse_range("20..10").is_err());
        assert!(parse_range("5").is_err());
        assert!(parse_range("a..b").is_err());
    }

    #[test]
    fn default_output_replaces_the_extension() {
        assert_eq!(
            default_output(Path::new("/d/run.mcap")),
            PathBuf::from("/d/run.rrd")
        );
        assert_eq!(
            default_output(Path::new("/d/run.mcap.partial")),
            PathBuf::from("/d/run.rrd")
        );
        assert_eq!(default_output(Path::new("x")), PathBuf::from("x.rrd"));
    }
}
