//! `redrock-replay`: a recorded run as a rerun recording.

use std::process::ExitCode;

use clap::Parser;
use redrock_replay::cli::{Cli, report_error, run};

fn main() -> ExitCode {
    run(&Cli::parse().args).unwrap_or_else(|e| report_error(&e))
}
