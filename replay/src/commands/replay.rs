//! `redrock replay FILE`: parses the flags into an [`export::Request`], replays, and says
//! where the recording is.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::catalog::Selection;
use crate::error::Exit;
use crate::export::{self, IterRange, RERUN_VERSION, Request, Target};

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
    /// Write a Foxglove MCAP file instead of an `.rrd`: Foxglove's own schemas (3D scene,
    /// plots, event log), opened as is by Foxglove (docs/foxglove.md).
    #[arg(long, value_name = "OUT.mcap", conflicts_with_all = ["out", "spawn", "connect"])]
    pub foxglove: Option<PathBuf>,
}

impl ReplayArgs {
    /// The typed request these flags ask for (clap has already refused conflicting ones).
    #[must_use]
    pub fn request(&self) -> Request {
        let selection = match (self.test, self.generation, self.epoch) {
            (true, _, _) => Selection::Test,
            (false, Some(generation), Some(epoch)) => Selection::Epoch { generation, epoch },
            _ => Selection::Default,
        };
        let target = if let Some(out) = &self.foxglove {
            Target::Foxglove(out.clone())
        } else if self.spawn {
            Target::Spawn {
                port: self.port,
                bind: self.bind,
            }
        } else if let Some(url) = &self.connect {
            Target::Connect(url.clone())
        } else {
            Target::File(self.out.clone())
        };
        Request {
            file: self.file.clone(),
            selection,
            iterations: self.iterations,
            stride: self.stride,
            fov: self.fov,
            target,
        }
    }
}

fn parse_range(s: &str) -> Result<IterRange, String> {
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

/// Runs a parsed command line and prints where the recording is.
pub fn run(args: &ReplayArgs) -> anyhow::Result<ExitCode> {
    let outcome = export::replay(&args.request())?;
    if let Some(out) = &outcome.out {
        redrock_schemas::outln!("{}", out.display())?;
    }
    eprintln!(
        "replayed {} frames, {} events, {} delivery chains{}",
        outcome.logged.frames,
        outcome.logged.events,
        outcome.logged.links,
        match (&outcome.out, args.foxglove.is_some()) {
            (Some(o), true) => format!(
                "; open {} in Foxglove, with the layout contrib/foxglove/redrock.json",
                o.display()
            ),
            (Some(o), false) => format!(
                "; view it with `rerun {}` (pip install rerun-sdk=={RERUN_VERSION})",
                o.display()
            ),
            (None, _) => String::new(),
        }
    );
    for w in &outcome.warnings {
        eprintln!("warning: {w}");
    }
    if outcome.warnings.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("warning: replayed what was readable and valid");
        Ok(ExitCode::from(Exit::Partial))
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::export::default_output;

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
