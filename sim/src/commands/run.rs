//! `redrock-sim run`: one simulation or neuro-evolution run, recorded to MCAP.

use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;

use super::{ConfigFlags, print_outcome, progress_bar};
use crate::error::UsageError;
use crate::presets::Preset;
use crate::record::RecordLevel;
use crate::spec::{Method, Request, RunSpec};
use redrock_schemas::config::Config;

/// Arguments of `run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Control method.
    #[arg(long, value_enum, default_value_t = Method::Heuristic)]
    method: Method,
    /// Heuristic group type: A..U or V..ZA (see `redrock-sim groups`).
    #[arg(long, required_if_eq("method", "heuristic"))]
    group: Option<String>,
    /// Degree of structure of the rock distribution, 0 (uniform) ..= 9 (clustered).
    #[arg(long, required_unless_present = "resume")]
    structure: Option<u32>,
    /// Run seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output MCAP file (written as `<out>.partial` until the run finishes).
    #[arg(long, required_unless_present = "resume")]
    out: Option<PathBuf>,
    /// Continue a killed neuro-evolution run from its last checkpoint.
    #[arg(long, value_name = "RUN.mcap.partial", conflicts_with_all = ["group", "structure", "out", "preset"])]
    resume: Option<PathBuf>,
    /// Iterations of the heuristic run or NE test simulation (default: 2500, Table 6).
    #[arg(long)]
    iterations: Option<u32>,
    /// Generations (NE).
    #[arg(long)]
    generations: Option<u32>,
    /// Epochs per lifetime (NE).
    #[arg(long)]
    epochs: Option<u32>,
    /// Iterations per epoch (NE).
    #[arg(long)]
    epoch_iterations: Option<u32>,
    /// Evolution lengths of a preset (flags above override it).
    #[arg(long, value_enum)]
    preset: Option<Preset>,
    /// What to record.
    #[arg(long, value_enum, default_value_t = RecordLevel::Frames)]
    record: RecordLevel,
    /// Record every N-th iteration's frame.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    frame_stride: u32,
    /// NE: record frames and events of every N-th generation and the last (default: first
    /// and last); the test simulation always has them.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    frame_generations: Option<u32>,
    /// NE: threads the epochs of each generation run on (the file has the same bytes for
    /// every count; a heuristic run uses one).
    #[arg(long, default_value = "1", value_parser = super::parse_threads)]
    threads: NonZeroUsize,
    #[command(flatten)]
    source: ConfigFlags,
}

/// Applies the length flags to `config` and validates it; an error names the flag that set
/// the setting out of its range.
fn apply_lengths(config: &mut Config, args: &RunArgs) -> Result<(), UsageError> {
    // Each flag and the setting it sets; the value given and the field, in the same order.
    let (sim, evo) = (&mut config.simulation, &mut config.evolution);
    let flags = [
        ("--iterations", "simulation.iterations"),
        ("--generations", "evolution.generations"),
        ("--epochs", "evolution.epochs"),
        ("--epoch-iterations", "evolution.epoch_iterations"),
    ];
    let values = [
        (args.iterations, &mut sim.iterations),
        (args.generations, &mut evo.generations),
        (args.epochs, &mut evo.epochs),
        (args.epoch_iterations, &mut evo.epoch_iterations),
    ];
    let mut given = Vec::new();
    for ((flag, key), (value, field)) in flags.into_iter().zip(values) {
        if let Some(v) = value {
            *field = v;
            given.push((flag, key, v));
        }
    }
    config.validate().map_err(|e| {
        let e = e.to_string();
        match given.iter().find(|(_, key, _)| e.contains(key)) {
            Some((flag, _, v)) => UsageError(format!("{flag} {v}: {e}")),
            None => UsageError(e),
        }
    })
}

/// Runs and prints `file rrvg iterations wall time` on stdout.
pub fn run(args: &RunArgs) -> anyhow::Result<ExitCode> {
    if let Some(partial) = &args.resume {
        if args.source.config.is_some() || !args.source.set.is_empty() {
            return Err(UsageError(format!(
                "--resume {}: a resumed run keeps the config recorded in the file; drop --config and --set",
                partial.display()
            ))
            .into());
        }
        return super::resume::run(partial, args.threads);
    }
    let mut config = crate::presets::load(&args.source.source(), args.preset)?;
    apply_lengths(&mut config, args)?;
    // clap requires both unless --resume, which returned above.
    let (Some(structure), Some(out)) = (args.structure, args.out.clone()) else {
        return Err(
            UsageError("--structure and --out are required without --resume".to_owned()).into(),
        );
    };
    let spec = RunSpec::new(Request {
        method: args.method,
        group: args.group.as_deref(),
        structure,
        seed: args.seed,
        config,
        record: args.record,
        frame_stride: args.frame_stride,
        frame_generations: args.frame_generations,
    })
    .map_err(UsageError::from)?;
    check_writable(&out)?;
    let label = match &spec {
        RunSpec::Heuristic(h) => format!("group {} structure {structure}", h.group.name),
        RunSpec::Ne(n) => format!("{:?} structure {structure}", n.method),
    };
    let bar = progress_bar(spec.total_work(), label);
    let started = Instant::now();
    let outcome = spec
        .execute(&out, args.threads, &mut |done, _| bar.set_position(done))
        .with_context(|| format!("recording {}", out.display()))?;
    bar.finish_and_clear();
    print_outcome(&outcome, started)?;
    Ok(ExitCode::SUCCESS)
}

/// Fails early (usage error, nothing left behind) if `<out>.partial` cannot be created.
pub fn check_writable(out: &Path) -> Result<(), UsageError> {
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
