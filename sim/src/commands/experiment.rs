//! `redrock-sim experiment`: the grid of section 9 (27 heuristic group types, conventional
//! NE, CONE) x structures x runs, one MCAP per run, in parallel, shardable across machines.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::Context;
use serde::{Deserialize, Serialize};

use super::ConfigSource;
use super::run::{Method, RunSpec, progress_bar};
use crate::cli::UsageError;
use crate::config::Config;
use crate::groups::GROUP_TYPES;
use crate::presets::Preset;
use crate::record::RecordLevel;
use crate::rng::derive_seed;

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
    /// Parallel runs (default: all cores). Results are byte-identical for any value.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    jobs: Option<u32>,
    /// Run the I-th (1-based) of N disjoint slices of the grid, e.g. `--shard
    /// $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT` with `--array=1-N`.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Skip finished runs, resume or restart unfinished ones.
    #[arg(long)]
    resume: bool,
    /// What NE runs record (frames: first and last generation and the test simulation).
    #[arg(long, value_enum, default_value_t = RecordLevel::Frames)]
    record: RecordLevel,
    /// What heuristic runs record.
    #[arg(long, value_enum, default_value_t = RecordLevel::Events)]
    heuristic_record: RecordLevel,
    #[command(flatten)]
    source: ConfigSource,
}

/// Subcommands of `experiment`.
#[derive(Debug, clap::Subcommand)]
pub enum ExperimentAction {
    /// Runs done, partial and missing per method and structure, core-hours spent and left,
    /// from the files alone (run it while the shards run). Exit code 0 when the grid is
    /// complete, 3 when not.
    Status(super::status::StatusArgs),
}

/// One run of the grid, as listed in `experiment.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridRun {
    /// File name inside the experiment directory.
    pub file: String,
    /// Method.
    pub method: Method,
    /// Heuristic group type (empty for NE).
    pub group: String,
    /// Degree of structure.
    pub structure: u32,
    /// Run index within the cell.
    pub run: u32,
    /// Run seed (shared by every method and group of the same structure and run, so they
    /// face the same worlds: common random numbers).
    pub seed: u64,
}

/// `experiment.toml`: the grid, the config and the seeds. Shards and `--resume` refuse to
/// mix runs of different experiments in one directory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExperimentFile {
    /// Preset.
    pub preset: Preset,
    /// Experiment seed.
    pub seed: u64,
    /// NE record level.
    pub record: String,
    /// Heuristic record level.
    pub heuristic_record: String,
    /// Structures.
    pub structures: Vec<u32>,
    /// Runs per cell.
    pub runs: u32,
    /// The effective configuration of every run.
    pub config: Config,
    /// Every run of the grid, in grid order.
    pub grid: Vec<GridRun>,
}

fn parse_structures(s: &str) -> Result<Vec<u32>, UsageError> {
    let bad = || {
        UsageError(format!(
            "--structures {s}: expected a list of 0..=9 and ranges, e.g. 0-9 or 0,4,7-9"
        ))
    };
    let mut out = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (a, b) = part.split_once('-').unwrap_or((part, part));
        let (a, b): (u32, u32) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        if a > b || b > 9 {
            return Err(bad());
        }
        out.extend(a..=b);
    }
    out.sort_unstable();
    out.dedup();
    if out.is_empty() {
        return Err(bad());
    }
    Ok(out)
}

fn parse_shard(s: &str) -> Result<(usize, usize), UsageError> {
    let bad = |why: &str| {
        UsageError(format!(
            "--shard {s}: {why}; expected I/N with 1 <= I <= N (Slurm: --array=1-N)"
        ))
    };
    let (i, n) = s.split_once('/').ok_or_else(|| bad("no '/'"))?;
    let i: usize = i.trim().parse().map_err(|_| bad("I is not a number"))?;
    let n: usize = n.trim().parse().map_err(|_| bad("N is not a number"))?;
    if n == 0 || i == 0 || i > n {
        return Err(bad("out of range"));
    }
    Ok((i - 1, n))
}

fn level_name(l: RecordLevel) -> String {
    format!("{l:?}").to_lowercase()
}

/// The grid in its fixed order: heuristic groups (table order), conventional, CONE; then
/// structures; then runs.
#[must_use]
pub fn grid(methods: &[Method], structures: &[u32], runs: u32, seed: u64) -> Vec<GridRun> {
    let mut cells: Vec<(Method, String)> = Vec::new();
    for m in [Method::Heuristic, Method::Conventional, Method::Cone] {
        if !methods.contains(&m) {
            continue;
        }
        match m {
            Method::Heuristic => cells.extend(GROUP_TYPES.iter().map(|g| (m, g.name.to_owned()))),
            _ => cells.push((m, String::new())),
        }
    }
    let mut out = Vec::new();
    for (method, group) in cells {
        for &structure in structures {
            for run in 0..runs {
                let name = match method {
                    Method::Heuristic => format!("heuristic-{group}"),
                    Method::Conventional => "conventional".to_owned(),
                    Method::Cone => "cone".to_owned(),
                };
                out.push(GridRun {
                    file: format!("{name}-s{structure}-r{run:02}.mcap"),
                    method,
                    group: group.clone(),
                    structure,
                    run,
                    seed: derive_seed(seed, u64::from(structure), u64::from(run), 0),
                });
            }
        }
    }
    out
}

fn write_or_check_manifest(dir: &Path, manifest: &ExperimentFile) -> Result<(), UsageError> {
    let path = dir.join("experiment.toml");
    let text = toml::to_string(manifest).expect("manifest serializes");
    match std::fs::read_to_string(&path) {
        Ok(existing) => {
            let theirs: Result<ExperimentFile, _> = toml::from_str(&existing);
            match theirs {
                Ok(t) if t == *manifest => Ok(()),
                Ok(t) => {
                    let what = if t.config == manifest.config {
                        "grid or seeds"
                    } else {
                        "config"
                    };
                    Err(UsageError(format!(
                        "{}: this directory holds another experiment (its {what} differs from this command's); use a new --out or the same settings",
                        path.display()
                    )))
                }
                Err(e) => Err(UsageError(format!(
                    "{}: unreadable experiment file: {e}",
                    path.display()
                ))),
            }
        }
        Err(_) => {
            std::fs::create_dir_all(dir)
                .map_err(|e| UsageError(format!("--out {}: {e}", dir.display())))?;
            // Atomic: shards starting together must not see a half-written file. The name
            // carries host and pid: shards on different nodes can have the same pid.
            let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
                .map(|h| h.trim().to_owned())
                .unwrap_or_default();
            let tmp = dir.join(format!(".experiment.toml.{host}.{}", std::process::id()));
            std::fs::write(&tmp, &text)
                .and_then(|()| std::fs::rename(&tmp, &path))
                .map_err(|e| {
                    UsageError(format!(
                        "--out {}: cannot write experiment.toml: {e}",
                        dir.display()
                    ))
                })
        }
    }
}

/// The runs of shard `shard` (0-based) of `shards`: every `shards`-th run of the grid from
/// the `shard`-th, so each shard gets a mix of methods and structures and the shards' sizes
/// differ by at most one.
fn shard_runs(all: Vec<GridRun>, shard: usize, shards: usize) -> Vec<GridRun> {
    all.into_iter()
        .enumerate()
        .filter(|(k, _)| k % shards == shard)
        .map(|(_, r)| r)
        .collect()
}

/// Runs the experiment (or this shard of it).
pub fn run(args: &ExperimentArgs) -> anyhow::Result<ExitCode> {
    if let Some(ExperimentAction::Status(status)) = &args.action {
        return super::status::run(status);
    }
    let (Some(preset), Some(dir)) = (args.preset, args.out.as_deref()) else {
        unreachable!("clap requires --preset and --out without a subcommand");
    };
    let config = args.source.load_with_preset(Some(preset))?;
    let structures = parse_structures(&args.structures)?;
    let (shard, shards) = match &args.shard {
        Some(s) => parse_shard(s)?,
        None => (0, 1),
    };
    let runs = args.runs.unwrap_or_else(|| preset.runs());
    let all = grid(&args.methods, &structures, runs, args.seed);
    let manifest = ExperimentFile {
        preset,
        seed: args.seed,
        record: level_name(args.record),
        heuristic_record: level_name(args.heuristic_record),
        structures: structures.clone(),
        runs,
        config: config.clone(),
        grid: all.clone(),
    };
    write_or_check_manifest(dir, &manifest)?;
    let mine: Vec<(GridRun, RunSpec)> = shard_runs(all, shard, shards)
        .into_iter()
        .map(|r| {
            let record = if r.method == Method::Heuristic {
                args.heuristic_record
            } else {
                args.record
            };
            let group = (r.method == Method::Heuristic).then_some(r.group.as_str());
            let spec = RunSpec::new(
                r.method,
                group,
                r.structure,
                r.seed,
                config.clone(),
                record,
                1,
                None,
            )?;
            Ok((r, spec))
        })
        .collect::<Result<_, UsageError>>()?;
    // Decide what to do with each run before starting any.
    let mut todo = Vec::new();
    let mut skipped = 0usize;
    for (r, spec) in mine {
        let out = dir.join(&r.file);
        let partial = redrock_schemas::partial_path(&out);
        if out.exists() || partial.exists() {
            if !args.resume {
                return Err(UsageError(format!(
                    "{} already exists; add --resume to continue this experiment",
                    if out.exists() {
                        out.display()
                    } else {
                        partial.display()
                    }
                ))
                .into());
            }
            if out.exists() {
                skipped += 1;
                continue;
            }
        }
        todo.push((r, spec, out));
    }
    let jobs = args
        .jobs
        .map_or_else(
            || std::thread::available_parallelism().map_or(1, std::num::NonZero::get),
            |j| j as usize,
        )
        .min(todo.len().max(1));
    let total: u64 = todo.iter().map(|(_, s, _)| s.total_work()).sum();
    eprintln!(
        "experiment {}: {} runs in this shard ({} already finished), {} jobs",
        dir.display(),
        todo.len() + skipped,
        skipped,
        jobs
    );
    let bar = progress_bar(total, format!("{} runs", todo.len()));
    let done = AtomicU64::new(0);
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(Vec::new());
    let started = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some((r, spec, out)) = todo.get(k) else {
                        break;
                    };
                    let run_started = Instant::now();
                    let mut last = 0u64;
                    let result = execute_one(spec, out, args.resume, &mut |d, _| {
                        done.fetch_add(d.saturating_sub(last), Ordering::Relaxed);
                        last = d;
                        bar.set_position(done.load(Ordering::Relaxed));
                    });
                    done.fetch_add(spec.total_work().saturating_sub(last), Ordering::Relaxed);
                    bar.set_position(done.load(Ordering::Relaxed));
                    match result {
                        Ok(o) => bar.println(format!(
                            "{} rrvg={} iterations={} wall={:.3}s",
                            o.path.display(),
                            o.rrvg,
                            o.iterations,
                            run_started.elapsed().as_secs_f64()
                        )),
                        Err(e) => failures
                            .lock()
                            .expect("no poisoning")
                            .push(format!("{}: {e:#}", r.file)),
                    }
                }
            });
        }
    });
    bar.finish_and_clear();
    let failures = failures.into_inner().expect("no poisoning");
    for f in &failures {
        eprintln!("error: {f}");
    }
    eprintln!(
        "experiment {}: {} runs done, {} failed, wall {:.1}s",
        dir.display(),
        todo.len() - failures.len(),
        failures.len(),
        started.elapsed().as_secs_f64()
    );
    Ok(if failures.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

fn execute_one(
    spec: &RunSpec,
    out: &Path,
    resume: bool,
    progress: &mut dyn FnMut(u64, u64),
) -> anyhow::Result<crate::record::RunOutcome> {
    let partial = redrock_schemas::partial_path(out);
    if resume && partial.exists() && matches!(spec, RunSpec::Ne(_)) {
        match super::resume::resume_quiet(&partial, progress) {
            Ok(o) => return Ok(o),
            // No usable checkpoint: start the run again below.
            Err(e) => eprintln!("note: restarting {}: {e:#}", out.display()),
        }
    }
    spec.execute(out, progress)
        .with_context(|| format!("recording {}", out.display()))
}

/// Counts of runs per method in a grid (for messages).
#[must_use]
pub fn counts(grid: &[GridRun]) -> BTreeMap<String, usize> {
    let mut c = BTreeMap::new();
    for r in grid {
        *c.entry(format!("{:?}", r.method).to_lowercase())
            .or_default() += 1;
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_shards_and_parsing() {
        let g = grid(
            &[Method::Heuristic, Method::Conventional, Method::Cone],
            &[0, 1],
            2,
            7,
        );
        assert_eq!(g.len(), (27 + 2) * 2 * 2);
        assert_eq!(counts(&g)["heuristic"], 27 * 4);
        // Same (structure, run): same seed for every method and group.
        let q = g
            .iter()
            .find(|r| r.group == "Q" && r.structure == 1 && r.run == 1)
            .unwrap();
        let c = g
            .iter()
            .find(|r| r.method == Method::Cone && r.structure == 1 && r.run == 1)
            .unwrap();
        assert_eq!(q.seed, c.seed);
        assert_eq!(c.file, "cone-s1-r01.mcap");
        let mut names: Vec<_> = g.iter().map(|r| r.file.clone()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), g.len(), "file names are unique");
        // The shards `run` takes are disjoint, cover the grid, and are balanced.
        for n in 1..=5 {
            let mut seen: BTreeMap<String, usize> = BTreeMap::new();
            let mut sizes = Vec::new();
            for s in 0..n {
                let part = shard_runs(g.clone(), s, n);
                sizes.push(part.len());
                for r in part {
                    *seen.entry(r.file).or_default() += 1;
                }
            }
            assert_eq!(seen.len(), g.len(), "{n} shards cover the grid");
            assert!(seen.values().all(|&c| c == 1), "{n} shards are disjoint");
            let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
            assert!(hi - lo <= 1, "{n} shards are balanced: {sizes:?}");
        }
        assert_eq!(parse_structures("0,4,7-9").unwrap(), vec![0, 4, 7, 8, 9]);
        assert!(parse_structures("3-10").is_err());
        assert_eq!(parse_shard("2/4").unwrap(), (1, 4));
        for bad in ["3/2", "0/2", "1/0", "x/2", "2"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
    }
}
