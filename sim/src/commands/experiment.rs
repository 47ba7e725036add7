//! `redrock-sim experiment`: the grid of section 9 (27 heuristic group types, conventional
//! NE, CONE) x structures x runs, one MCAP per run, in parallel, shardable across machines.
//! The arguments become a [`Request`] for [`runner::run`]; this prints what it hears.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::OnceLock;

use super::ConfigFlags;
use super::progress_bar;
use crate::error::Exit;
use crate::experiment::plan::{parse_shard, parse_structures, parse_vary};
use crate::experiment::runner::{self, Observer, Request};
use crate::presets::Preset;
use crate::record::{RecordLevel, RunOutcome};
use crate::spec::Method;

/// Arguments of `experiment`: run the grid, or `experiment status DIR`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct ExperimentArgs {
    /// Instead of running: report on an experiment directory.
    #[command(subcommand)]
    action: Option<ExperimentAction>,
    /// Evolution lengths and runs per cell.
    #[arg(long, value_enum, required = true)]
    preset: Option<Preset>,
    /// Directory for `experiment.toml` and one MCAP per run (shared by all shards).
    #[arg(long, required = true)]
    out: Option<PathBuf>,
    /// Methods to run, comma-separated.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = [Method::Heuristic, Method::Conventional, Method::Cone])]
    methods: Vec<Method>,
    /// Structures: a list and ranges, e.g. `0-9` or `0,4,7-9`.
    #[arg(long, default_value = "0-9")]
    structures: String,
    /// Runs per cell (default: the preset's).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    runs: Option<u32>,
    /// Experiment seed; every run's seed is derived from it.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Parallel runs (default: all cores / --threads). Results are byte-identical for any
    /// value.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    jobs: Option<u32>,
    /// Threads per NE run: the epochs of each generation run in parallel (heuristic runs use
    /// one). Composes with --jobs: jobs x threads cores. Results are byte-identical for any
    /// value.
    #[arg(long, default_value = "1", value_parser = super::parse_threads)]
    threads: std::num::NonZeroUsize,
    /// Run the I-th (1-based) of N disjoint slices of the grid, e.g. `--shard
    /// $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT` with `--array=1-N`.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Skip finished runs, resume or restart unfinished ones. A finished file that fails
    /// the structural check (magic, footer, summary) is moved to `NAME.mcap.corrupt` and run
    /// again.
    #[arg(long)]
    resume: bool,
    /// With `--resume`: check each finished file fully (every chunk's CRC, every message
    /// decoded, as `experiment verify` does) before trusting it, instead of structurally.
    #[arg(long, requires = "resume")]
    verify: bool,
    /// What NE runs record (frames: first and last generation and the test simulation).
    #[arg(long, value_enum, default_value_t = RecordLevel::Frames)]
    record: RecordLevel,
    /// What heuristic runs record.
    #[arg(long, value_enum, default_value_t = RecordLevel::Events)]
    heuristic_record: RecordLevel,
    /// Sweep an open parameter: one experiment per value under `DIR/KEY=VALUE/`, e.g.
    /// `--vary world.valued_rocks=2500,10000`. Repeatable: the points are the cartesian
    /// product, the first `--vary` outermost.
    #[arg(long, value_name = "KEY=V1,V2[,...]")]
    vary: Vec<String>,
    #[command(flatten)]
    source: ConfigFlags,
}

/// Subcommands of `experiment`.
#[derive(Debug, clap::Subcommand)]
pub enum ExperimentAction {
    /// Runs done, partial and missing per method and structure, core-hours spent and left,
    /// from the files alone (run it while the shards run). Exit code 0 when the grid is
    /// complete, 3 when not.
    Status(super::status::StatusArgs),
    /// Checks every finished run file fully: every chunk's CRC, every message decoded.
    /// Names the corrupt ones (exit code 3) and reports the throughput.
    Verify(super::verify::VerifyArgs),
}

/// Runs the experiment (or this shard of it), or every point of a sweep.
pub fn run(args: &ExperimentArgs) -> anyhow::Result<ExitCode> {
    match &args.action {
        Some(ExperimentAction::Status(status)) => return super::status::run(status),
        Some(ExperimentAction::Verify(verify)) => return super::verify::run(verify),
        None => {}
    }
    let (Some(preset), Some(out)) = (args.preset, args.out.clone()) else {
        unreachable!("clap requires --preset and --out without a subcommand");
    };
    let structures = parse_structures(&args.structures)?;
    let shard = match &args.shard {
        Some(s) => parse_shard(s)?,
        None => (0, 1),
    };
    let vary = args
        .vary
        .iter()
        .map(|v| parse_vary(v))
        .collect::<Result<_, _>>()?;
    run_request(&Request {
        preset,
        out,
        methods: args.methods.clone(),
        structures,
        runs: args.runs,
        seed: args.seed,
        jobs: args.jobs,
        threads: args.threads,
        shard,
        resume: args.resume,
        verify: args.verify,
        record: args.record,
        heuristic_record: args.heuristic_record,
        vary,
        source: args.source.source(),
    })
}

/// Runs `request` with a progress bar and prints how it went: the exit code is 0 when
/// every run finished, 1 when one failed, 3 when runs held by another process are not
/// finished yet.
///
/// # Errors
/// A usage error, before any run starts.
pub fn run_request(request: &Request) -> anyhow::Result<ExitCode> {
    let observer = Bar {
        dir: request.out.clone(),
        bar: OnceLock::new(),
    };
    let report = runner::run(request, &observer)?;
    if let Some(bar) = observer.bar.get() {
        bar.finish_and_clear();
    }
    for f in &report.failures {
        eprintln!("error: {f}");
    }
    eprintln!(
        "experiment {}: {} runs done, {} failed, {} held by another process, wall {:.1}s",
        request.out.display(),
        report.done(),
        report.failures.len(),
        report.held.len(),
        report.wall_seconds
    );
    if !report.unfinished.is_empty() {
        eprintln!(
            "warning: {} runs held by another process are not finished yet (run experiment status, or --resume once it has ended): {}",
            report.unfinished.len(),
            report
                .unfinished
                .iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(if !report.failures.is_empty() {
        ExitCode::FAILURE
    } else if report.unfinished.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(Exit::Partial)
    })
}

/// The progress bar of a run of the grid, made once the runs are decided.
struct Bar {
    dir: PathBuf,
    bar: OnceLock<indicatif::ProgressBar>,
}

impl Observer for Bar {
    fn start(&self, runs: usize, skipped: usize, jobs: usize, total_agent_steps: u64) {
        eprintln!(
            "experiment {}: {runs} runs in this shard ({skipped} already finished), {jobs} jobs",
            self.dir.display(),
        );
        let _ = self.bar.set(progress_bar(
            total_agent_steps,
            format!("{} runs", runs - skipped),
        ));
    }

    fn advance(&self, done_agent_steps: u64) {
        if let Some(bar) = self.bar.get() {
            bar.set_position(done_agent_steps);
        }
    }

    fn finished(&self, o: &RunOutcome, wall_seconds: f64) {
        if let Some(bar) = self.bar.get() {
            bar.println(format!(
                "{} rrvg={} iterations={} wall={wall_seconds:.3}s",
                o.path.display(),
                o.rrvg,
                o.iterations,
            ));
        }
    }

    // A line a log must keep: above the bar on a terminal, and on stderr when the bar is
    // hidden (a pipe, a Slurm log), where `println` prints nothing.
    fn notice(&self, line: &str) {
        match self.bar.get() {
            Some(bar) if !bar.is_hidden() => bar.println(line),
            _ => eprintln!("{line}"),
        }
    }

    fn note(&self, line: &str) {
        eprintln!("{line}");
    }
}
