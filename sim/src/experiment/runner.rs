//! Running an experiment: the grid (or this shard of it, or every point of a `--vary`
//! sweep) planned against what is on disk, then run on a pool of threads, one writer per run
//! under its lock. `sim experiment` parses its arguments into a [`Request`] and prints what
//! the [`Observer`] hears; the quickstart makes the same call.

use std::collections::BTreeMap;
use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

use crate::experiment::plan::{
    check_manifest, level_name, shard_runs, sweep_points, write_or_check_manifest,
    write_or_check_sweep,
};
use crate::experiment::{ExperimentFile, GridRun, SweepFile, Varied, grid, lock};
use crate::presets::Preset;
use crate::record::{RecordLevel, RunOutcome};
use crate::spec::{Method, RunSpec};
use redrock_schemas::config::Config;
use redrock_schemas::config::text::ConfigSource;
use redrock_schemas::exit::UsageError;

/// An experiment to run: the typed form of `sim experiment`'s arguments.
#[derive(Debug, Clone)]
pub struct Request {
    /// Evolution lengths and runs per cell.
    pub preset: Preset,
    /// Directory for `experiment.toml` and one MCAP per run (a sweep's: one per point).
    pub out: PathBuf,
    /// Methods to run.
    pub methods: Vec<Method>,
    /// Degrees of structure, sorted.
    pub structures: Vec<u32>,
    /// Runs per cell (`None`: the preset's).
    pub runs: Option<u32>,
    /// Experiment seed; every run's seed is derived from it.
    pub seed: u64,
    /// Parallel runs (`None`: every core over `threads`).
    pub jobs: Option<u32>,
    /// Threads per NE run (its epochs in parallel; a heuristic run uses one).
    pub threads: NonZeroUsize,
    /// This process's shard, 0-based, and the number of shards.
    pub shard: (usize, usize),
    /// Skip finished runs, resume or restart unfinished ones.
    pub resume: bool,
    /// With `resume`: check each finished file fully before trusting it.
    pub verify: bool,
    /// What NE runs record.
    pub record: RecordLevel,
    /// What heuristic runs record.
    pub heuristic_record: RecordLevel,
    /// Keys to sweep, the first outermost (empty: one experiment).
    pub vary: Vec<Varied>,
    /// `--config` and `--set`.
    pub source: ConfigSource,
}

/// What the runner tells as it goes, from its worker threads.
pub trait Observer: Sync {
    /// The runs are decided: `runs` in this shard, `skipped` of them already finished,
    /// `jobs` threads for the rest, `total_agent_steps` of work.
    fn start(&self, runs: usize, skipped: usize, jobs: usize, total_agent_steps: u64);
    /// Agent-steps done so far, over all runs.
    fn advance(&self, done_agent_steps: u64);
    /// A run finished, in `wall_seconds`.
    fn finished(&self, outcome: &RunOutcome, wall_seconds: f64);
    /// A line a log must keep (a run skipped or set aside).
    fn notice(&self, line: &str);
    /// A diagnostic line as it is (a warning, a run restarted).
    fn note(&self, line: &str);
}

/// How the runs went.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Runs this process took on (the shard's, less those already finished).
    pub runs: usize,
    /// Failed runs, one line each (the run's file and why).
    pub failures: Vec<String>,
    /// Runs another process held when this one came to them.
    pub held: Vec<PathBuf>,
    /// Of those, the ones still not finished at the end.
    pub unfinished: Vec<PathBuf>,
    /// Wall seconds from the first run's start.
    pub wall_seconds: f64,
}

impl Report {
    /// Runs this process finished.
    #[must_use]
    pub fn done(&self) -> usize {
        self.runs - self.failures.len() - self.held.len()
    }
}

/// An error and its causes, joined by `: ` (as `anyhow` shows a chain).
fn chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}

/// Parallel jobs: the requested number, or every core over the `threads` each run uses (at
/// least one), and never more than there is work.
#[must_use]
pub fn jobs(requested: Option<u32>, threads: NonZeroUsize, work_items: usize) -> usize {
    requested
        .map_or_else(
            || {
                let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
                (cores / threads.get()).max(1)
            },
            |j| j as usize,
        )
        .min(work_items.max(1))
}

/// One experiment of the command: the whole grid, or one point of a sweep.
struct Point {
    /// Its directory.
    dir: PathBuf,
    /// Its `KEY=VALUE` settings (empty outside a sweep).
    settings: Vec<String>,
    /// Its effective config.
    config: Config,
}

/// The experiments this command runs: `DIR` itself, or one per point of the `--vary`
/// sweep under it. Every point's config is loaded and validated here, before anything is
/// written.
fn points(request: &Request) -> Result<(Vec<Point>, Option<SweepFile>), UsageError> {
    let (preset, dir) = (request.preset, request.out.as_path());
    if request.vary.is_empty() {
        if dir.join("sweep.toml").exists() {
            return Err(UsageError(format!(
                "{}: this directory holds a sweep; run it with the same --vary, or use a new --out",
                dir.display()
            )));
        }
        let config = crate::presets::load(&request.source, Some(preset))?;
        return Ok((
            vec![Point {
                dir: dir.to_path_buf(),
                settings: Vec::new(),
                config,
            }],
            None,
        ));
    }
    let vary = request.vary.clone();
    for v in &vary {
        let set_key = |s: &String| s.split_once('=').map(|(k, _)| k.trim().to_owned());
        if request
            .source
            .set
            .iter()
            .filter_map(set_key)
            .any(|k| k == v.key)
        {
            return Err(UsageError(format!(
                "--vary {}: the key is also given with --set; give it once",
                v.key
            )));
        }
    }
    let sweep_points = sweep_points(&vary)?;
    let mut out = Vec::new();
    for p in &sweep_points {
        let mut source = request.source.clone();
        source.set.extend(p.settings.iter().cloned());
        let config = crate::presets::load(&source, Some(preset))
            .map_err(|e| UsageError(format!("--vary point {}: {}", p.settings.join(" "), e.0)))?;
        out.push(Point {
            dir: dir.join(&p.dir),
            settings: p.settings.clone(),
            config,
        });
    }
    let sweep = SweepFile {
        preset,
        seed: request.seed,
        vary,
        points: sweep_points,
    };
    Ok((out, Some(sweep)))
}

/// Runs the experiment (or this shard of it), or every point of a sweep: every point's
/// configuration and directory is checked before anything is written, then the runs go to
/// `jobs` threads.
///
/// # Errors
/// A usage error (a bad setting, a directory that holds another experiment, a finished
/// run without `resume`), before any run starts.
pub fn run(request: &Request, observer: &dyn Observer) -> Result<Report, UsageError> {
    let (preset, dir) = (request.preset, request.out.as_path());
    let (shard, shards) = request.shard;
    let (points, sweep) = points(request)?;
    let runs = request.runs.unwrap_or_else(|| preset.runs());
    let all = grid(&request.methods, &request.structures, runs, request.seed);
    let manifests: Vec<ExperimentFile> = points
        .iter()
        .map(|p| ExperimentFile {
            preset,
            seed: request.seed,
            record: level_name(request.record),
            heuristic_record: level_name(request.heuristic_record),
            structures: request.structures.clone(),
            runs,
            point: p.settings.clone(),
            config: p.config.clone(),
            grid: all.clone(),
        })
        .collect();
    // Every point's directory is checked before anything is written.
    for (p, m) in points.iter().zip(&manifests) {
        check_manifest(&p.dir, m)?;
    }
    if let Some(sweep) = &sweep {
        write_or_check_sweep(dir, sweep)?;
    }
    // Every run of every point, point by point; shards split this whole list, so the
    // points' runs spread over all shards.
    let mut every = Vec::new();
    for (p, m) in points.iter().zip(&manifests) {
        write_or_check_manifest(&p.dir, m)?;
        every.extend(all.iter().map(|r| (p, r.clone())));
    }
    let mine: Vec<(GridRun, RunSpec, PathBuf)> = shard_runs(every, shard, shards)
        .into_iter()
        .map(|(p, r)| {
            let record = if r.method == Method::Heuristic {
                request.heuristic_record
            } else {
                request.record
            };
            let spec = r.spec(p.config.clone(), record)?;
            let out = p.dir.join(&r.file);
            Ok((r, spec, out))
        })
        .collect::<Result<_, UsageError>>()?;
    // Decide what to do with each run before starting any.
    let mut todo = Vec::new();
    let mut skipped = 0usize;
    for (r, spec, out) in mine {
        let partial = redrock_schemas::partial_path(&out);
        if out.exists() || partial.exists() {
            if !request.resume {
                return Err(UsageError(format!(
                    "{} already exists; add --resume to continue this experiment",
                    if out.exists() {
                        out.display()
                    } else {
                        partial.display()
                    }
                )));
            }
            if out.exists() {
                match lock::trusted(&out, request.verify) {
                    Ok(()) => {
                        skipped += 1;
                        continue;
                    }
                    Err(damage) => observer.note(&format!(
                        "warning: {}: corrupt ({damage}); it will be moved to {} and run again",
                        out.display(),
                        lock::CORRUPT_SUFFIX
                    )),
                }
            }
        }
        todo.push((r, spec, out));
    }
    let jobs = jobs(request.jobs, request.threads, todo.len());
    let total: u64 = todo.iter().map(|(_, s, _)| s.total_work()).sum();
    observer.start(todo.len() + skipped, skipped, jobs, total);
    let done = AtomicU64::new(0);
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(Vec::new());
    let held: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
    let started = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some((_, spec, out)) = todo.get(k) else {
                        break;
                    };
                    // One writer per run, whichever process or shard gets there first.
                    let lock = match lock::lock_run(out) {
                        Ok(Some(lock)) => lock,
                        Ok(None) => {
                            observer.notice(&format!(
                                "{}: held by another process, skipped",
                                out.display()
                            ));
                            held.lock().expect("no poisoning").push(out.clone());
                            continue;
                        }
                        Err(e) => {
                            failures
                                .lock()
                                .expect("no poisoning")
                                .push(format!("{}: cannot lock the run: {e}", out.display()));
                            continue;
                        }
                    };
                    // Finished by another process between the first look and the lock, or
                    // a damaged finished file to set aside (under the lock: one mover).
                    if out.exists() {
                        if lock::trusted(out, request.verify).is_ok() {
                            held.lock().expect("no poisoning").push(out.clone());
                            continue;
                        }
                        match lock::set_aside(out) {
                            Ok(to) => observer.notice(&format!(
                                "{}: corrupt, moved to {}; running it again",
                                out.display(),
                                to.display()
                            )),
                            Err(e) => {
                                failures.lock().expect("no poisoning").push(format!(
                                    "{}: corrupt, and cannot be moved aside: {e}",
                                    out.display()
                                ));
                                continue;
                            }
                        }
                    }
                    let run_started = Instant::now();
                    let mut last = 0u64;
                    let result = execute_one(
                        spec,
                        request.threads,
                        out,
                        request.resume,
                        observer,
                        &mut |d, _| {
                            done.fetch_add(d.saturating_sub(last), Ordering::Relaxed);
                            last = d;
                            observer.advance(done.load(Ordering::Relaxed));
                        },
                    );
                    done.fetch_add(spec.total_work().saturating_sub(last), Ordering::Relaxed);
                    observer.advance(done.load(Ordering::Relaxed));
                    match result {
                        Ok(o) => observer.finished(&o, run_started.elapsed().as_secs_f64()),
                        Err(e) => failures
                            .lock()
                            .expect("no poisoning")
                            .push(format!("{}: {e}", out.display())),
                    }
                    // The finished name is in place (or the run failed): release it.
                    drop(lock);
                }
            });
        }
    });
    let held = held.into_inner().expect("no poisoning");
    let unfinished = held.iter().filter(|o| !o.exists()).cloned().collect();
    Ok(Report {
        runs: todo.len(),
        failures: failures.into_inner().expect("no poisoning"),
        held,
        unfinished,
        wall_seconds: started.elapsed().as_secs_f64(),
    })
}

/// Runs one run of the grid into `out`: resumed from its partial file when asked and it
/// can, else from scratch. The error is the failure line's text (its causes joined by `: `).
fn execute_one(
    spec: &RunSpec,
    threads: NonZeroUsize,
    out: &Path,
    resume: bool,
    observer: &dyn Observer,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<RunOutcome, String> {
    let partial = redrock_schemas::partial_path(out);
    // A heuristic run is one simulation on one thread.
    let threads = match spec {
        RunSpec::Ne(_) => threads,
        RunSpec::Heuristic(_) => NonZeroUsize::MIN,
    };
    // For `status`'s core time only: a run without the record counts one core.
    let _ = crate::sidecar::threads::record(out, threads);
    if resume && partial.exists() && matches!(spec, RunSpec::Ne(_)) {
        match crate::resume::resume(&partial, threads, progress) {
            Ok(o) => return Ok(o),
            // No usable checkpoint: start the run again below.
            Err(e) => observer.note(&format!(
                "note: restarting {}: {}",
                out.display(),
                chain(&e)
            )),
        }
    }
    // A killed writer's `.partial` (its lock died with it; the caller holds the run now):
    // the writer creates the file exclusively, so the stale one goes first.
    match std::fs::remove_file(&partial) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(format!(
                "removing the stale {}: {}",
                partial.display(),
                chain(&e)
            ));
        }
        _ => {}
    }
    spec.execute(out, threads, progress)
        .map_err(|e| format!("recording {}: {}", out.display(), chain(&e)))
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
    use crate::experiment::plan::{parse_shard, parse_structures};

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
