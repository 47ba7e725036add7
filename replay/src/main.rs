//! `redrock-replay`: a recorded run as a rerun recording.

use std::process::ExitCode;

use clap::Parser;
use redrock_replay::cli::{Cli, run};
use redrock_replay::error::is_usage;
use redrock_schemas::exit::report;

fn main() -> ExitCode {
    run(&Cli::parse().args).unwrap_or_else(|e| report(&e, is_usage))
}
