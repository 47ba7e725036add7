//! `redrock-sim`: simulate the collective survey task and record it to MCAP.

use std::process::ExitCode;

use clap::Parser;
use redrock_schemas::exit::report;
use redrock_sim::cli::{Cli, run};
use redrock_sim::error::is_usage;

fn main() -> ExitCode {
    let cli = Cli::parse();
    run(cli.command).unwrap_or_else(|e| report(&e, is_usage))
}
