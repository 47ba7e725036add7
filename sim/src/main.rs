//! `redrock-sim`: simulate the collective survey task and record it to MCAP.

use std::process::ExitCode;

use clap::Parser;
use redrock_sim::cli::{Cli, report_error, run};

fn main() -> ExitCode {
    let cli = Cli::parse();
    run(cli.command).unwrap_or_else(|e| report_error(&e))
}
