//! `redrock quickstart`: a small, meaningful slice of the `quick` experiment (every
//! heuristic group type, both neuro-evolution methods and random search, the baseline of what
//! selection adds, at the same seeds on three structures), its analysis report, and a replay
//! of the best CONE run's test simulation.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use redrock_analyze::claims::Options;
use redrock_replay::catalog::Selection;
use redrock_replay::export::{RERUN_VERSION, Request, Target, replay};
use redrock_schemas::config::text::ConfigSource;
use redrock_schemas::exit::{Exit, PartialError, UsageError};
use redrock_sim::experiment::runner;
use redrock_sim::presets::Preset;
use redrock_sim::record::RecordLevel;
use redrock_sim::spec::Method;

/// Degrees of structure of the slice: low, middle and high.
const STRUCTURES: [u32; 3] = [1, 5, 9];
/// Runs per cell: enough for a mean and a standard deviation.
const RUNS: u32 = 3;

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
    #[arg(long, value_enum, default_value_t = Preset::Quick, hide = true)]
    preset: Preset,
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
    // The report and the replay name the runs by their paths as text: refuse a directory
    // whose name is not UTF-8 before the experiment, not after it.
    if args.out.to_str().is_none() {
        return Err(UsageError(format!(
            "quickstart: --out {} is not valid UTF-8 (the report and the replay name the runs \
             by their paths as text); choose a UTF-8 directory name",
            args.out.display()
        ))
        .into());
    }
    let runs = args.out.join("runs");
    let report = args.out.join("report");
    let rrd = args.out.join("best-cone.rrd");
    eprintln!(
        "quickstart: the {} preset on structures {}, {RUNS} runs per cell, into {}",
        args.preset.name(),
        STRUCTURES.map(|s| s.to_string()).join(","),
        runs.display()
    );
    let request = runner::Request {
        preset: args.preset,
        out: runs.clone(),
        // Random search beside the NE methods at the same seeds: the report's "Does evolution
        // learn?" pairs each method's final teams with it.
        methods: vec![
            Method::Heuristic,
            Method::Conventional,
            Method::Cone,
            Method::RandomSearch,
        ],
        structures: STRUCTURES.to_vec(),
        runs: Some(RUNS),
        seed: 1,
        jobs: args.jobs,
        threads: std::num::NonZeroUsize::MIN,
        shard: (0, 1),
        resume: true,
        verify: false,
        record: RecordLevel::Frames,
        heuristic_record: RecordLevel::Events,
        vary: Vec::new(),
        source: ConfigSource::default(),
    };
    let code = redrock_sim::commands::experiment::run_request(&request)
        .unwrap_or_else(|e| redrock_schemas::exit::report(&e, redrock_sim::error::is_usage));
    step!("the experiment", code);

    // The typed library calls from here on: one reading of the runs serves the report and
    // the choice of the run to replay.
    let (rows, problems) =
        redrock_analyze::runs::read_rows(std::slice::from_ref(&runs), args.jobs)?;
    if rows.is_empty() {
        return Err(PartialError {
            warnings: Vec::new(),
            message: "quickstart: no run could be read; no report written".to_owned(),
        }
        .into());
    }
    redrock_analyze::report::write_reports(&report, rows.clone(), Options::default())?;
    let best = rows
        .iter()
        .filter(|r| r.method == "cone")
        .filter_map(|r| r.rrvg.map(|v| (v, r)))
        .max_by_key(|(v, r)| (*v, std::cmp::Reverse(r.file.clone())))
        .map(|(_, r)| r)
        .context("quickstart: no finished CONE run to replay")?;
    let outcome = replay(&Request {
        file: PathBuf::from(&best.file),
        selection: Selection::Test,
        iterations: None,
        stride: 1,
        fov: false,
        target: Target::File(Some(rrd.clone())),
    })?;
    for w in &outcome.warnings {
        eprintln!("warning: {w}");
    }
    eprintln!(
        "quickstart: replayed {} frames and {} events of the best CONE run",
        outcome.logged.frames, outcome.logged.events
    );

    redrock_schemas::outln!("runs:    {} ({} files)", runs.display(), rows.len())?;
    redrock_schemas::outln!("report:  {}", report.join("report.md").display())?;
    redrock_schemas::outln!(
        "replay:  {} (best CONE run: structure {}, seed {}, test RRVG {})",
        rrd.display(),
        best.structure,
        best.seed,
        best.rrvg.unwrap_or(0)
    )?;
    redrock_schemas::outln!(
        "view it: rerun {}   (viewer: pip install rerun-sdk=={})",
        rrd.display(),
        RERUN_VERSION
    )?;
    // Damage warned about above (a run read in part, frames left out of the replay): the
    // results stand on what was read, and the exit code says so (README: exit codes).
    Ok(if problems > 0 || !outcome.warnings.is_empty() {
        ExitCode::from(Exit::Partial)
    } else {
        ExitCode::SUCCESS
    })
}

/// Prints an error of the quickstart and maps it to the README's exit codes: a usage error
/// of any of the tools it chains is 2, partly readable input 3, anything else 1.
#[must_use]
pub fn report_error(e: &anyhow::Error) -> ExitCode {
    redrock_schemas::exit::report(e, |e| {
        redrock_sim::error::is_usage(e)
            || redrock_analyze::error::is_usage(e)
            || redrock_replay::error::is_usage(e)
    })
}
