//! `redrock-analyze`: analysis of stored redrock logs.

use std::process::ExitCode;

use clap::Parser;
use redrock_analyze::cli::{Cli, report_error, run};

fn main() -> ExitCode {
    run(Cli::parse().command).unwrap_or_else(|e| report_error(&e))
}
