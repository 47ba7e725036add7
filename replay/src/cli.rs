//! The `redrock-replay` command line (also mounted as `redrock replay`).

use std::process::ExitCode;

pub use crate::commands::replay::ReplayArgs;

/// Replay a recorded run as a rerun recording (`.rrd`), or stream it to a viewer.
#[derive(Debug, clap::Parser)]
#[command(name = "redrock-replay", version, about)]
pub struct Cli {
    /// What to replay.
    #[command(flatten)]
    pub args: ReplayArgs,
}

/// Runs a parsed command line.
pub fn run(args: &ReplayArgs) -> anyhow::Result<ExitCode> {
    crate::commands::replay::run(args)
}
