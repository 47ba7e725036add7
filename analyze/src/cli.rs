//! The `redrock-analyze` command line (also mounted as `redrock analyze`).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::commands;

/// Analyze stored redrock logs.
#[derive(Debug, Parser)]
#[command(name = "redrock-analyze", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: AnalyzeCommand,
}

/// Subcommands of `redrock-analyze`.
#[derive(Debug, Subcommand)]
pub enum AnalyzeCommand {
    /// Role time fractions of every agent of one epoch, and the group's composition.
    Roles(commands::roles::RolesArgs),
    /// One row per run: method, group, structure, seed, test RRVG, composition, caste.
    Summary(commands::summary::SummaryArgs),
    /// The paper's Tables 7-10 and claims C1-C7 on these runs (report.md, tables/).
    Report(commands::report::ReportArgs),
    /// Claims C1-C7 on several experiments side by side (compare.md, .csv, .svg).
    Compare(commands::compare::CompareArgs),
    /// Where each delivered rock's time goes in a run's test simulation.
    Cycle(commands::cycle::CycleArgs),
    /// Result sets and claims C1-C7 over the points of a `--vary` sweep (sensitivity.md,
    /// tables/, plots/).
    Sensitivity(commands::sensitivity::SensitivityArgs),
    /// Ranks the points of heuristic sweeps by the pre-registered calibration objective
    /// (docs/calibration.md) against the paper's Table 8 (calibration.md, tables/, plots/).
    Calibrate(commands::calibrate::CalibrateArgs),
}

/// Runs a parsed command.
pub fn run(command: AnalyzeCommand) -> anyhow::Result<ExitCode> {
    match command {
        AnalyzeCommand::Roles(args) => commands::roles::run(&args),
        AnalyzeCommand::Summary(args) => commands::summary::run(&args),
        AnalyzeCommand::Report(args) => commands::report::run(&args),
        AnalyzeCommand::Compare(args) => commands::compare::run(&args),
        AnalyzeCommand::Sensitivity(args) => commands::sensitivity::run(&args),
        AnalyzeCommand::Cycle(args) => commands::cycle::run(&args),
        AnalyzeCommand::Calibrate(args) => commands::calibrate::run(&args),
    }
}
