//! `redrock quickstart`: a small, meaningful slice of the `quick` experiment (every
//! heuristic group type and both neuro-evolution methods on three structures), its analysis
//! report, and a replay of the best CONE run's test simulation.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context as _;
use clap::Parser;

/// Degrees of structure of the slice: low, middle and high.
const STRUCTURES: &str = "1,5,9";
/// Runs per cell: enough for a mean and a standard deviation.
const RUNS: &str = "3";

/// Arguments of `quickstart`.
#[derive(Debug, clap::Args)]
pub struct QuickstartArgs {
    /// Directory for the runs, the report and the replay (rerunning resumes it).
    #[arg(long, default_value = "redrock-quickstart")]
    out: PathBuf,
    /// Parallel runs (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    jobs: Option<u32>,
    /// Experiment preset (tests use `smoke`).
    #[arg(long, default_value = "quick", hide = true)]
    preset: String,
}

#[derive(Parser)]
struct Sim {
    #[command(subcommand)]
    command: redrock_sim::cli::SimCommand,
}

#[derive(Parser)]
struct Analyze {
    #[command(subcommand)]
    command: redrock_analyze::cli::AnalyzeCommand,
}

#[derive(Parser)]
struct Replay {
    #[command(flatten)]
    args: redrock_replay::cli::ReplayArgs,
}

/// A path as the tools' arguments take it; a path that is not UTF-8 is a usage error.
fn s(p: &Path) -> anyhow::Result<&str> {
    p.to_str().ok_or_else(|| {
        redrock_sim::cli::UsageError(format!("--out {}: not valid UTF-8", p.display())).into()
    })
}

/// Passes on a step's exit code (2 usage, 3 partly readable input) after its own message.
macro_rules! step {
    ($name:expr, $code:expr) => {
        let code = $code;
        if code != ExitCode::SUCCESS {
            eprintln!("quickstart: stopped at {} (see above)", $name);
            return Ok(code);
        }
    };
}

/// Runs the quickstart.
pub fn run(args: &QuickstartArgs) -> anyhow::Result<ExitCode> {
    let runs = args.out.join("runs");
    let report = args.out.join("report");
    let rrd = args.out.join("best-cone.rrd");
    let jobs = args.jobs.map(|j| j.to_string());
    let mut sim_args = vec![
        "redrock sim",
        "experiment",
        "--preset",
        &args.preset,
        "--structures",
        STRUCTURES,
        "--runs",
        RUNS,
        "--resume",
        "--out",
        s(&runs)?,
    ];
    if let Some(j) = &jobs {
        sim_args.extend(["--jobs", j]);
    }
    eprintln!(
        "quickstart: the {} preset on structures {STRUCTURES}, {RUNS} runs per cell, into {}",
        args.preset,
        runs.display()
    );
    let sim = Sim::try_parse_from(&sim_args)?;
    let code =
        redrock_sim::cli::run(sim.command).unwrap_or_else(|e| redrock_sim::cli::report_error(&e));
    step!("the experiment", code);

    let analyze =
        Analyze::try_parse_from(["redrock analyze", "report", s(&runs)?, "--out", s(&report)?])?;
    let code = redrock_analyze::cli::run(analyze.command)
        .unwrap_or_else(|e| redrock_analyze::cli::report_error(&e));
    step!("the report", code);

    let (rows, problems) =
        redrock_analyze::runs::read_rows(std::slice::from_ref(&runs), args.jobs)?;
    let best = rows
        .iter()
        .filter(|r| r.method == "cone")
        .filter_map(|r| r.rrvg.map(|v| (v, r)))
        .max_by_key(|(v, r)| (*v, std::cmp::Reverse(r.file.clone())))
        .map(|(_, r)| r)
        .context("quickstart: no finished CONE run to replay")?;
    let replay = Replay::try_parse_from(["redrock replay", &best.file, "--test", "-o", s(&rrd)?])?;
    // The library call, not the command: the summary below says where the file is.
    let outcome = match redrock_replay::commands::replay::replay(&replay.args) {
        Ok(outcome) => outcome,
        Err(e) => {
            let code = redrock_replay::cli::report_error(&e);
            step!("the replay", code);
            return Ok(code);
        }
    };
    for w in &outcome.warnings {
        eprintln!("warning: {w}");
    }
    eprintln!(
        "quickstart: replayed {} frames and {} events of the best CONE run",
        outcome.logged.frames, outcome.logged.events
    );

    println!("runs:    {} ({} files)", runs.display(), rows.len());
    println!("report:  {}", report.join("report.md").display());
    println!(
        "replay:  {} (best CONE run: structure {}, seed {}, test RRVG {})",
        rrd.display(),
        best.structure,
        best.seed,
        best.rrvg.unwrap_or(0)
    );
    println!(
        "view it: rerun {}   (viewer: pip install rerun-sdk=={})",
        rrd.display(),
        redrock_replay::cli::RERUN_VERSION
    );
    // Damage warned about above (a run read in part, frames left out of the replay): the
    // results stand on what was read, and the exit code says so (README: exit codes).
    Ok(if problems > 0 || !outcome.warnings.is_empty() {
        ExitCode::from(redrock_analyze::cli::EXIT_PARTIAL)
    } else {
        ExitCode::SUCCESS
    })
}

/// Prints an error of the quickstart and maps it to the README's exit codes: a usage error
/// of any of the tools it chains is 2, partly readable input 3, anything else 1.
#[must_use]
pub fn report_error(e: &anyhow::Error) -> ExitCode {
    if e.downcast_ref::<redrock_sim::cli::UsageError>().is_some()
        || e.downcast_ref::<redrock_sim::spec::SpecError>().is_some()
    {
        return redrock_sim::cli::report_error(e);
    }
    if e.downcast_ref::<redrock_replay::cli::UsageError>()
        .is_some()
        || e.downcast_ref::<redrock_replay::cli::PartialError>()
            .is_some()
    {
        return redrock_replay::cli::report_error(e);
    }
    // The analyzer's policy covers its own usage and partial errors, and the rest as 1.
    redrock_analyze::cli::report_error(e)
}
