//! `redrock`: the umbrella command. Each subcommand is a crate's own command line.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use redrock_schemas::exit::report;

mod commands;

/// Evolutionary swarm-robotics toolkit for the CONE survey task.
#[derive(Debug, Parser)]
#[command(name = "redrock", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Simulate and record (same as `redrock-sim`).
    #[command(subcommand)]
    Sim(redrock_sim::cli::SimCommand),
    /// Analyze stored logs (same as `redrock-analyze`).
    #[command(subcommand)]
    Analyze(redrock_analyze::cli::AnalyzeCommand),
    /// Replay a recorded run as a rerun recording (same as `redrock-replay`).
    Replay(redrock_replay::cli::ReplayArgs),
    /// Run a slice of the quick experiment, write its report and replay the best CONE run.
    Quickstart(commands::quickstart::QuickstartArgs),
}

fn main() -> ExitCode {
    // Each crate maps its own errors to exit codes (2 usage, 3 partly readable input).
    match Cli::parse().command {
        Command::Sim(cmd) => {
            redrock_sim::cli::run(cmd).unwrap_or_else(|e| report(&e, redrock_sim::error::is_usage))
        }
        Command::Analyze(cmd) => redrock_analyze::cli::run(cmd)
            .unwrap_or_else(|e| report(&e, redrock_analyze::error::is_usage)),
        Command::Replay(args) => redrock_replay::cli::run(&args)
            .unwrap_or_else(|e| report(&e, redrock_replay::error::is_usage)),
        Command::Quickstart(args) => commands::quickstart::run(&args)
            .unwrap_or_else(|e| commands::quickstart::report_error(&e)),
    }
}
