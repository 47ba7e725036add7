//! `redrock-analyze`: analysis of stored redrock logs.

use std::process::ExitCode;

use clap::Parser;
use redrock_analyze::cli::{Cli, run};
use redrock_analyze::error::is_usage;
use redrock_schemas::exit::report;

fn main() -> ExitCode {
    run(Cli::parse().command).unwrap_or_else(|e| report(&e, is_usage))
}
