//! `redrock`: the umbrella command. Each subcommand is a crate's own command line.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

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
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Sim(cmd) => redrock_sim::cli::run(cmd),
    }
}

fn main() -> ExitCode {
    run(Cli::parse()).unwrap_or_else(|e| redrock_sim::cli::report_error(&e))
}
