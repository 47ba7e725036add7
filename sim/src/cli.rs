//! The `redrock-sim` command line (also mounted as `redrock sim`).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::commands;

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
