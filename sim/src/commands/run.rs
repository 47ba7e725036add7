//! `redrock-sim run`: one simulation, recorded to MCAP.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};

use super::ConfigSource;
use crate::cli::UsageError;
use crate::groups::{group_names, group_type};
use crate::record::{HeuristicRun, RecordLevel};

/// Control method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Hand-made castes (Tables 3-5).
    Heuristic,
}

/// Arguments of `run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Control method.
    #[arg(long, value_enum, default_value_t = Method::Heuristic)]
    method: Method,
    /// Heuristic group type: A..U or V..ZA (see `redrock-sim groups`).
    #[arg(long)]
    group: String,
    /// Degree of structure of the rock distribution, 0 (uniform) ..= 9 (clustered).
    #[arg(long)]
    structure: u32,
    /// Run seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output MCAP file (written as `<out>.partial` until the run finishes).
    #[arg(long)]
    out: PathBuf,
    /// Iterations (default: `simulation.iterations`, 2500 as in Table 6).
    #[arg(long)]
    iterations: Option<u32>,
    /// What to record.
    #[arg(long, value_enum, default_value_t = RecordLevel::Frames)]
    record: RecordLevel,
    /// Record every N-th iteration's frame.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    frame_stride: u32,
    #[command(flatten)]
    source: ConfigSource,
}

/// Runs the simulation and prints `file rrvg iterations wall time` on stdout.
pub fn run(args: &RunArgs) -> anyhow::Result<ExitCode> {
    let mut config = args.source.load()?;
    if let Some(n) = args.iterations {
        config
            .set(&format!("simulation.iterations={n}"))
            .and_then(|()| config.validate())
            .map_err(|e| UsageError(format!("--iterations {n}: {e}")))?;
    }
    let Some(group) = group_type(&args.group) else {
        return Err(UsageError(format!(
            "--group {}: unknown group type; valid: {}",
            args.group,
            group_names()
        ))
        .into());
    };
    if args.structure > 9 {
        return Err(UsageError(format!(
            "--structure {}: out of range; valid: 0..=9",
            args.structure
        ))
        .into());
    }
    let Method::Heuristic = args.method;
    check_writable(&args.out)?;
    let run = HeuristicRun {
        config,
        group,
        structure: args.structure,
        seed: args.seed,
        record: args.record,
        frame_stride: args.frame_stride,
    };
    let iterations = run.config.simulation.iterations;
    let bar = ProgressBar::new(u64::from(iterations)).with_style(
        ProgressStyle::with_template(
            "{spinner} {msg} [{bar:40}] {pos}/{len} iterations, ETA {eta}",
        )
        .expect("static template")
        .progress_chars("=> "),
    );
    bar.set_message(format!("group {} structure {}", group.name, args.structure));
    let started = Instant::now();
    let outcome = run
        .execute(&args.out, |i| bar.set_position(u64::from(i)))
        .with_context(|| format!("recording {}", args.out.display()))?;
    bar.finish_and_clear();
    println!(
        "{} rrvg={} iterations={} wall={:.3}s",
        outcome.path.display(),
        outcome.rrvg,
        outcome.iterations,
        started.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

/// Fails early (usage error, nothing left behind) if `<out>.partial` cannot be created.
fn check_writable(out: &std::path::Path) -> Result<(), UsageError> {
    let partial = redrock_schemas::partial_path(out);
    if out.is_dir() {
        return Err(UsageError(format!(
            "--out {}: is a directory; give a file name",
            out.display()
        )));
    }
    std::fs::File::create(&partial)
        .and_then(|_| std::fs::remove_file(&partial))
        .map_err(|e| UsageError(format!("--out {}: cannot write here: {e}", out.display())))
}
