//! The `redrock-sim` command line (also mounted as `redrock sim`).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::commands;

/// Exit code for usage errors (bad arguments, bad config, unwritable output).
pub const EXIT_USAGE: u8 = 2;

/// A usage error: the user asked for something invalid. Exits with code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

impl From<crate::spec::SpecError> for UsageError {
    fn from(e: crate::spec::SpecError) -> Self {
        Self(e.0)
    }
}

/// Simulate the collective survey task and record it to MCAP.
#[derive(Debug, Parser)]
#[command(name = "redrock-sim", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: SimCommand,
}

/// Subcommands of `redrock-sim`.
#[derive(Debug, Subcommand)]
pub enum SimCommand {
    /// Run one simulation or neuro-evolution run and record it.
    Run(commands::run::RunArgs),
    /// Run the paper's experiment grid (or a shard of it), one MCAP per run.
    Experiment(commands::experiment::ExperimentArgs),
    /// Print the effective configuration as TOML.
    Config(commands::config::ConfigArgs),
    /// List the 27 heuristic group types with their shares.
    Groups(commands::groups::GroupsArgs),
}

/// Runs a parsed command.
pub fn run(command: SimCommand) -> anyhow::Result<ExitCode> {
    match command {
        SimCommand::Run(args) => commands::run::run(&args),
        SimCommand::Experiment(args) => commands::experiment::run(&args),
        SimCommand::Config(args) => commands::config::run(&args),
        SimCommand::Groups(args) => commands::groups::run(&args),
    }
}

/// Maps an error to its exit code (2 for usage errors, 1 otherwise) after printing it.
#[must_use]
pub fn report_error(err: &anyhow::Error) -> ExitCode {
    eprintln!("error: {err:#}");
    if err.downcast_ref::<UsageError>().is_some()
        || err.downcast_ref::<crate::spec::SpecError>().is_some()
    {
        ExitCode::from(EXIT_USAGE)
    } else {
        ExitCode::FAILURE
    }
}
