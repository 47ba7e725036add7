//! `redrock-sim experiment status DIR`: how far an experiment is, from its files alone
//! (`experiment.toml`, the finished `*.mcap`, the `*.mcap.partial` of runs in progress or
//! killed), so it can run on a login node while the shards run. Exit code 0 when every run
//! of the grid is finished, 3 when not, 2 when DIR holds no readable experiment.
//!
//! The files hold no wall-clock time (so that they are byte-identical), so time comes from
//! the file system: a run's file is created when the run starts (as `.partial`, renamed
//! when it finishes, which keeps the inode) and last written when it ends, so its creation
//! time to its modification time is the run's wall time. A run holds one core (experiments
//! run one run per thread), so that is its core time.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::SystemTime;

use redrock_schemas::{ReadError, Record, RunReader, TopicSet};
use serde::Serialize;

use crate::error::{Exit, UsageError};
use crate::experiment::{ExperimentFile, GridRun};
use crate::record::RecordLevel;
use crate::spec::{Method, RunSpec};

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// A table for people.
    Table,
    /// One JSON object for tools.
    Json,
}

/// Arguments of `experiment status`.
#[derive(Debug, clap::Args)]
pub struct StatusArgs {
    /// Experiment directory: the `--out` of `experiment`, holding `experiment.toml`.
    dir: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// Where one run of the grid stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RunState {
    /// The finished file exists and passes the structural check.
    Done,
    /// The finished file exists but fails the structural check (magic at both ends,
    /// footer, summary offsets): not done, and `--resume` runs it again.
    Corrupt,
    /// Only `<file>.partial` exists: running, or killed.
    Partial,
    /// Neither exists.
    Missing,
}

/// What the files say about one run of the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct RunObservation {
    /// Method of the run.
    pub method: Method,
    /// Done, partial or missing.
    pub state: RunState,
    /// Agent-steps of the whole run.
    pub work_total_agent_steps: u64,
    /// Agent-steps in the file (all of them when done; the completed generations of a
    /// partial NE run; none of a partial heuristic run).
    pub work_done_agent_steps: u64,
    /// When the file was created (the run started), if the file system records it.
    pub created: Option<SystemTime>,
    /// When the file was last written.
    pub modified: Option<SystemTime>,
}

impl RunObservation {
    /// Wall seconds from creation to the last write, when both are known and in order (a
    /// copied directory has creation times after its preserved modification times).
    #[must_use]
    pub fn seconds(&self) -> Option<f64> {
        let (c, m) = (self.created?, self.modified?);
        m.duration_since(c).ok().map(|d| d.as_secs_f64())
    }

    fn work_left(&self) -> u64 {
        match self.state {
            RunState::Done => 0,
            RunState::Partial => self
                .work_total_agent_steps
                .saturating_sub(self.work_done_agent_steps),
            // A corrupt file is run again whole.
            RunState::Missing | RunState::Corrupt => self.work_total_agent_steps,
        }
    }
}

/// Core seconds per million agent-steps for one method, and what it was measured on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rate {
    /// Core seconds per million agent-steps.
    pub core_seconds_per_million_agent_steps: f64,
    /// The finished runs it was measured on: this method's, the other NE method's
    /// (`conventional` for `cone` and back), `all` finished runs, or `partial` NE runs.
    pub measured_on: String,
    /// How many runs that is.
    pub runs: usize,
}

/// Time spent and time left.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Estimate {
    /// How the figures were measured.
    pub basis: String,
    /// Core hours of the finished and partial runs so far (creation to last write).
    pub core_hours_spent: Option<f64>,
    /// Core hours the missing runs and the rest of the partial ones need at the rates.
    pub core_hours_left: Option<f64>,
    /// Cores in use: the run time inside the last hour of activity (up to the last write;
    /// the whole span if shorter) over that hour.
    pub cores: Option<f64>,
    /// Length of that window, in seconds.
    pub cores_window_seconds: Option<f64>,
    /// Wall seconds left at that many cores (at least the longest single run left, which
    /// runs on one core).
    pub wall_seconds_left: Option<f64>,
    /// Rates per method that has work left.
    pub rates: BTreeMap<String, Rate>,
    /// Runs whose files gave a duration.
    pub timed_runs: usize,
}

fn method_name(m: Method) -> &'static str {
    match m {
        Method::Heuristic => "heuristic",
        Method::Conventional => "conventional",
        Method::Cone => "cone",
    }
}

/// The rate of `method`: its own finished runs, else the other NE method's, else all
/// finished runs, else the completed generations of partial NE runs.
fn rate_for(runs: &[RunObservation], method: Method) -> Option<Rate> {
    let measure = |label: &str, pick: &dyn Fn(&RunObservation) -> bool, partial: bool| {
        let (mut seconds, mut work, mut n) = (0.0, 0u64, 0usize);
        for r in runs.iter().filter(|r| pick(r)) {
            let wanted = if partial {
                r.state == RunState::Partial && r.work_done_agent_steps > 0
            } else {
                r.state == RunState::Done
            };
            if let (true, Some(s)) = (wanted, r.seconds()) {
                seconds += s;
                work += r.work_done_agent_steps;
                n += 1;
            }
        }
        (n > 0 && work > 0).then(|| Rate {
            core_seconds_per_million_agent_steps: seconds / work as f64 * 1e6,
            measured_on: label.to_owned(),
            runs: n,
        })
    };
    let other_ne = match method {
        Method::Conventional => Some(Method::Cone),
        Method::Cone => Some(Method::Conventional),
        Method::Heuristic => None,
    };
    measure(method_name(method), &|r| r.method == method, false)
        .or_else(|| other_ne.and_then(|o| measure(method_name(o), &|r| r.method == o, false)))
        .or_else(|| measure("all", &|_| true, false))
        .or_else(|| measure("partial", &|r| r.method != Method::Heuristic, true))
}

/// Time spent and left from the runs' file times. `started` is when `experiment.toml` was
/// written (the first shard's start): the fallback clock when the file system records no
/// creation times.
#[must_use]
pub fn estimate(runs: &[RunObservation], started: Option<SystemTime>) -> Estimate {
    let timed: Vec<&RunObservation> = runs
        .iter()
        .filter(|r| r.state != RunState::Missing && r.seconds().is_some())
        .collect();
    let work_left: u64 = runs.iter().map(RunObservation::work_left).sum();
    let mut rates = BTreeMap::new();
    for m in [Method::Heuristic, Method::Conventional, Method::Cone] {
        if runs.iter().any(|r| r.method == m && r.work_left() > 0)
            && let Some(rate) = rate_for(runs, m)
        {
            rates.insert(method_name(m).to_owned(), rate);
        }
    }
    if timed.is_empty() {
        // No durations: the experiment's throughput since it started, in agent-steps.
        let latest = runs.iter().filter_map(|r| r.modified).max();
        let done: u64 = runs.iter().map(|r| r.work_done_agent_steps).sum();
        let span = started
            .zip(latest)
            .and_then(|(s, l)| l.duration_since(s).ok())
            .map(|d| d.as_secs_f64());
        let wall = match span {
            Some(span) if span > 0.0 && done > 0 => Some(work_left as f64 * span / done as f64),
            _ => (work_left == 0).then_some(0.0),
        };
        return Estimate {
            basis: "no file creation times: wall time left from the agent-steps done per wall second since experiment.toml was written; core time unknown".to_owned(),
            core_hours_spent: None,
            core_hours_left: None,
            cores: None,
            cores_window_seconds: None,
            wall_seconds_left: wall,
            rates: BTreeMap::new(),
            timed_runs: 0,
        };
    }
    let spent: f64 = timed.iter().filter_map(|r| r.seconds()).sum();
    // Core seconds left, and the longest single run left (a run uses one core, so the
    // wall time left is at least that).
    let (mut left, mut longest) = (Some(0.0), 0.0f64);
    for r in runs.iter().filter(|r| r.work_left() > 0) {
        left = match (left, rates.get(method_name(r.method))) {
            (Some(l), Some(rate)) => {
                let run = r.work_left() as f64 * rate.core_seconds_per_million_agent_steps / 1e6;
                longest = longest.max(run);
                Some(l + run)
            }
            _ => None,
        };
    }
    // Cores in use: over the last hour of activity, so that the pause between a killed
    // array and its resubmission does not count, nor the speed of an earlier allocation.
    let first = timed.iter().filter_map(|r| r.created).min();
    let last = timed.iter().filter_map(|r| r.modified).max();
    let (mut cores, mut window) = (None, None);
    if let (Some(first), Some(last)) = (first, last) {
        let span = last.duration_since(first).map_or(0.0, |d| d.as_secs_f64());
        let w = span.min(CORES_WINDOW_SECONDS);
        if w > 0.0 {
            let start = last - std::time::Duration::from_secs_f64(w);
            let busy: f64 = timed
                .iter()
                .filter_map(|r| {
                    let from = r.created?.max(start);
                    r.modified?
                        .duration_since(from)
                        .ok()
                        .map(|d| d.as_secs_f64())
                })
                .sum();
            cores = Some(busy / w);
            window = Some(w);
        }
    }
    let wall = match (left, cores) {
        (Some(l), _) if l <= 0.0 => Some(0.0),
        (Some(l), Some(c)) => Some((l / c).max(longest)),
        _ => None,
    };
    Estimate {
        basis: "run files: creation to last write is a run's wall time, on one core".to_owned(),
        core_hours_spent: Some(spent / 3600.0),
        core_hours_left: left.map(|s| s / 3600.0),
        cores,
        cores_window_seconds: window,
        wall_seconds_left: wall,
        rates,
        timed_runs: timed.len(),
    }
}

/// The window over which the cores in use are measured.
pub const CORES_WINDOW_SECONDS: f64 = 3600.0;

/// One partial run, as listed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartialRun {
    /// File name (without `.partial`).
    pub file: String,
    /// NE: generations completed in the file (its last `/generations` record + 1).
    pub generations_done: Option<u32>,
    /// NE: generations of the run.
    pub generations: Option<u32>,
    /// Why the file could not be read, if it could not.
    pub unreadable: Option<String>,
}

/// One finished file that fails the structural check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CorruptRun {
    /// File name.
    pub file: String,
    /// What the check found.
    pub why: String,
}

/// Runs of one (method, structure) cell.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cell {
    /// Method.
    pub method: &'static str,
    /// Degree of structure.
    pub structure: u32,
    /// Runs of the grid in this cell (every heuristic group type counts).
    pub runs: usize,
    /// Finished.
    pub done: usize,
    /// Partial.
    pub partial: usize,
    /// Neither.
    pub missing: usize,
    /// Finished files that fail the structural check.
    pub corrupt: usize,
    /// The partial runs.
    pub partial_runs: Vec<PartialRun>,
    /// The corrupt runs.
    pub corrupt_runs: Vec<CorruptRun>,
}

/// The whole report (`--format json` prints it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Status {
    /// The experiment directory.
    pub dir: String,
    /// Preset name.
    pub preset: String,
    /// True when every run of the grid is finished.
    pub complete: bool,
    /// Runs of the grid.
    pub runs: usize,
    /// Finished runs.
    pub done: usize,
    /// Partial runs.
    pub partial: usize,
    /// Missing runs.
    pub missing: usize,
    /// Finished files that fail the structural check (not done).
    pub corrupt: usize,
    /// Agent-steps of the whole grid.
    pub work_total_agent_steps: u64,
    /// Agent-steps in the files.
    pub work_done_agent_steps: u64,
    /// Per method and structure, in grid order.
    pub cells: Vec<Cell>,
    /// Time spent and left.
    pub estimate: Estimate,
    /// Files in the directory that are not runs of this grid.
    pub foreign_files: Vec<String>,
}

fn usage(path: &Path, what: impl std::fmt::Display) -> UsageError {
    UsageError(format!("{}: {what}", path.display()))
}

/// Reads `DIR/experiment.toml`.
pub fn read_manifest(dir: &Path) -> Result<ExperimentFile, UsageError> {
    let path = dir.join("experiment.toml");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound && dir.is_dir() {
            usage(
                &path,
                "not found: not an experiment directory (`experiment --out DIR` writes it when it starts)",
            )
        } else {
            usage(&path, e)
        }
    })?;
    toml::from_str(&text).map_err(|e| usage(&path, format!("not a readable experiment file: {e}")))
}

/// Generations completed in an NE `.partial`: its last `/generations` record + 1. The
/// cut tail of a killed or running file is expected. The record is found through the
/// chunks' message indexes (a few chunks read, whatever the file's size); a chunk that does
/// not decompress sends the file to a linear read, which keeps what comes before it.
fn generations_in(partial: &Path) -> Result<u32, ReadError> {
    let filter = TopicSet {
        generations: true,
        ..TopicSet::NONE
    };
    let generation = |m: Option<redrock_schemas::LogMessage>| match m {
        Some(redrock_schemas::LogMessage {
            record: Record::Generation(g),
            ..
        }) => g.generation + 1,
        _ => 0,
    };
    match redrock_schemas::last_message(partial, filter) {
        Ok(m) => Ok(generation(m)),
        // A run that just started may not have flushed its header yet.
        Err(ReadError::NotMcap { .. }) if std::fs::metadata(partial).is_ok_and(|m| m.len() < 8) => {
            Ok(0)
        }
        Err(e) if e.is_damage() => {
            let mut done = 0;
            for msg in RunReader::open(partial, filter)? {
                match msg {
                    Ok(m) => done = done.max(generation(Some(m))),
                    Err(e) if e.is_damage() => break,
                    Err(e) => return Err(e),
                }
            }
            Ok(done)
        }
        Err(e) => Err(e),
    }
}

fn times(path: &Path) -> (Option<SystemTime>, Option<SystemTime>) {
    match std::fs::metadata(path) {
        Ok(m) => (m.created().ok(), m.modified().ok()),
        Err(_) => (None, None),
    }
}

/// What the files in `dir` say about `run`.
fn observe(
    dir: &Path,
    run: &GridRun,
    m: &ExperimentFile,
) -> (RunObservation, Option<PartialRun>, Option<CorruptRun>) {
    let group = (run.method == Method::Heuristic).then_some(run.group.as_str());
    let spec = RunSpec::new(
        run.method,
        group,
        run.structure,
        run.seed,
        m.config.clone(),
        RecordLevel::Summary,
        1,
        None,
    )
    .ok();
    let work_total = spec.as_ref().map_or(0, RunSpec::total_work);
    let out = dir.join(&run.file);
    let partial = redrock_schemas::partial_path(&out);
    let mut obs = RunObservation {
        method: run.method,
        state: RunState::Missing,
        work_total_agent_steps: work_total,
        work_done_agent_steps: 0,
        created: None,
        modified: None,
    };
    if out.is_file() {
        (obs.created, obs.modified) = times(&out);
        if let Err(damage) = redrock_schemas::check_structure(&out) {
            obs.state = RunState::Corrupt;
            let corrupt = CorruptRun {
                file: run.file.clone(),
                why: damage.0,
            };
            return (obs, None, Some(corrupt));
        }
        obs.state = RunState::Done;
        obs.work_done_agent_steps = work_total;
        return (obs, None, None);
    }
    if !partial.is_file() {
        return (obs, None, None);
    }
    obs.state = RunState::Partial;
    (obs.created, obs.modified) = times(&partial);
    let mut listed = PartialRun {
        file: run.file.clone(),
        generations_done: None,
        generations: None,
        unreadable: None,
    };
    if let Some(RunSpec::Ne(ne)) = &spec {
        let e = &m.config.evolution;
        listed.generations = Some(e.generations);
        match generations_in(&partial) {
            Ok(g) => {
                let g = g.min(e.generations);
                listed.generations_done = Some(g);
                obs.work_done_agent_steps = ne.work_through(g);
            }
            Err(err) => listed.unreadable = Some(err.to_string()),
        }
    }
    (obs, Some(listed), None)
}

/// Builds the report for `dir`.
pub fn status(dir: &Path) -> Result<Status, UsageError> {
    let manifest = read_manifest(dir)?;
    let mut cells: Vec<Cell> = Vec::new();
    let mut observations = Vec::with_capacity(manifest.grid.len());
    let mut index: BTreeMap<(&str, u32), usize> = BTreeMap::new();
    for run in &manifest.grid {
        let (obs, partial, corrupt) = observe(dir, run, &manifest);
        let k = *index
            .entry((method_name(run.method), run.structure))
            .or_insert_with(|| {
                cells.push(Cell {
                    method: method_name(run.method),
                    structure: run.structure,
                    runs: 0,
                    done: 0,
                    partial: 0,
                    missing: 0,
                    corrupt: 0,
                    partial_runs: Vec::new(),
                    corrupt_runs: Vec::new(),
                });
                cells.len() - 1
            });
        let cell = &mut cells[k];
        cell.runs += 1;
        match obs.state {
            RunState::Done => cell.done += 1,
            RunState::Partial => cell.partial += 1,
            RunState::Missing => cell.missing += 1,
            RunState::Corrupt => cell.corrupt += 1,
        }
        cell.partial_runs.extend(partial);
        cell.corrupt_runs.extend(corrupt);
        observations.push(obs);
    }
    let known: BTreeSet<String> = manifest
        .grid
        .iter()
        .flat_map(|r| [r.file.clone(), format!("{}.partial", r.file)])
        .collect();
    let mut foreign_files: Vec<String> = std::fs::read_dir(dir)
        .map_err(|e| usage(dir, e))?
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| {
            let run = n.strip_suffix(".partial").unwrap_or(n);
            Path::new(run)
                .extension()
                .is_some_and(|x| x.eq_ignore_ascii_case("mcap"))
                && !known.contains(n.as_str())
        })
        .collect();
    foreign_files.sort();
    let started = std::fs::metadata(dir.join("experiment.toml"))
        .and_then(|m| m.modified())
        .ok();
    let count = |s: RunState| observations.iter().filter(|o| o.state == s).count();
    let done = count(RunState::Done);
    Ok(Status {
        dir: dir.display().to_string(),
        preset: format!("{:?}", manifest.preset).to_lowercase(),
        complete: done == observations.len(),
        runs: observations.len(),
        done,
        partial: count(RunState::Partial),
        missing: count(RunState::Missing),
        corrupt: count(RunState::Corrupt),
        work_total_agent_steps: observations.iter().map(|o| o.work_total_agent_steps).sum(),
        work_done_agent_steps: observations.iter().map(|o| o.work_done_agent_steps).sum(),
        cells,
        estimate: estimate(&observations, started),
        foreign_files,
    })
}

/// A duration for people: `45 s`, `12 min 5 s`, `3 h 20 min`, `2 d 4 h`.
#[must_use]
pub fn human_duration(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {} s", s / 60, s % 60),
        3600..86_400 => format!("{} h {} min", s / 3600, s % 3600 / 60),
        _ => format!("{} d {} h", s / 86_400, s % 86_400 / 3600),
    }
}

/// Three significant digits (two decimals from 10 on).
fn figure(x: f64) -> String {
    if x == 0.0 {
        return "0".to_owned();
    }
    match [(10.0, 2), (1.0, 2), (0.1, 3), (0.01, 4), (0.001, 5)]
        .iter()
        .find(|(at, _)| x.abs() >= *at)
    {
        Some(&(_, decimals)) => format!("{x:.decimals$}"),
        None => format!("{x:.2e}"),
    }
}

fn hours(h: Option<f64>) -> String {
    h.map_or_else(|| "unknown".to_owned(), figure)
}

/// The table.
#[must_use]
pub fn table(s: &Status) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "experiment {} (preset {}): {} runs, {} done, {} partial, {} missing, {} corrupt",
        s.dir, s.preset, s.runs, s.done, s.partial, s.missing, s.corrupt
    );
    let _ = writeln!(
        out,
        "{:<13} {:>9} {:>5} {:>5} {:>8} {:>8} {:>8}",
        "method", "structure", "runs", "done", "partial", "missing", "corrupt"
    );
    for c in &s.cells {
        let _ = writeln!(
            out,
            "{:<13} {:>9} {:>5} {:>5} {:>8} {:>8} {:>8}",
            c.method, c.structure, c.runs, c.done, c.partial, c.missing, c.corrupt
        );
    }
    let corrupt: Vec<&CorruptRun> = s.cells.iter().flat_map(|c| &c.corrupt_runs).collect();
    if !corrupt.is_empty() {
        let _ = writeln!(
            out,
            "corrupt runs (finished name, damaged file; --resume moves each to NAME.mcap.corrupt and runs it again):"
        );
        for c in corrupt {
            let _ = writeln!(out, "  {}  {}", c.file, c.why);
        }
    }
    let partial: Vec<&PartialRun> = s.cells.iter().flat_map(|c| &c.partial_runs).collect();
    if !partial.is_empty() {
        let _ = writeln!(out, "partial runs:");
        for p in partial {
            let at = match (p.generations_done, p.generations, &p.unreadable) {
                (_, _, Some(why)) => format!("unreadable: {why}"),
                (Some(g), Some(n), None) if g >= n => {
                    format!("evolution done ({n} generations), test simulation not finished")
                }
                (Some(g), Some(n), None) => format!("{g} of {n} generations done"),
                _ => "heuristic run in progress or killed".to_owned(),
            };
            let _ = writeln!(out, "  {}  {at}", p.file);
        }
    }
    let e = &s.estimate;
    let _ = writeln!(
        out,
        "work: {:.1}% of {} million agent-steps",
        if s.work_total_agent_steps == 0 {
            100.0
        } else {
            s.work_done_agent_steps as f64 / s.work_total_agent_steps as f64 * 100.0
        },
        figure(s.work_total_agent_steps as f64 / 1e6)
    );
    let _ = writeln!(
        out,
        "core-hours: {} spent, {} left",
        hours(e.core_hours_spent),
        hours(e.core_hours_left)
    );
    for (method, r) in &e.rates {
        let _ = writeln!(
            out,
            "  rate {method}: {} core-s per million agent-steps (measured on {} {} run{})",
            figure(r.core_seconds_per_million_agent_steps),
            r.runs,
            match r.measured_on.as_str() {
                "all" => "finished".to_owned(),
                "partial" => "partial NE".to_owned(),
                m => format!("finished {m}"),
            },
            if r.runs == 1 { "" } else { "s" }
        );
    }
    let wall = match (e.wall_seconds_left, e.cores, e.cores_window_seconds) {
        (Some(w), Some(c), Some(window)) if w > 0.0 => format!(
            "{} at {} cores (the runs' average over the last {} of activity)",
            human_duration(w),
            figure(c),
            human_duration(window)
        ),
        (Some(w), _, _) => human_duration(w),
        _ => "unknown (nothing measured yet)".to_owned(),
    };
    let _ = writeln!(out, "wall time left: {wall}");
    let _ = writeln!(out, "measured from: {}", e.basis);
    out
}

/// One point of a sweep and its status.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointStatus {
    /// The point's `KEY=VALUE` settings.
    pub settings: Vec<String>,
    /// Its experiment's status.
    pub status: Status,
}

/// A sweep's status (`--format json` prints it for a sweep directory).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepStatus {
    /// The sweep directory.
    pub dir: String,
    /// True when every run of every point is finished.
    pub complete: bool,
    /// Runs of all points.
    pub runs: usize,
    /// Finished runs.
    pub done: usize,
    /// Partial runs.
    pub partial: usize,
    /// Missing runs.
    pub missing: usize,
    /// Corrupt runs.
    pub corrupt: usize,
    /// Every point, in sweep order.
    pub points: Vec<PointStatus>,
}

/// The status of every point of the sweep in `dir` (which holds `sweep.toml`).
pub fn sweep_status(dir: &Path) -> Result<SweepStatus, UsageError> {
    let path = dir.join("sweep.toml");
    let text = std::fs::read_to_string(&path).map_err(|e| usage(&path, e))?;
    let sweep: crate::experiment::SweepFile = toml::from_str(&text)
        .map_err(|e| usage(&path, format!("not a readable sweep file: {e}")))?;
    let points = sweep
        .points
        .iter()
        .map(|p| {
            Ok(PointStatus {
                settings: p.settings.clone(),
                status: status(&dir.join(&p.dir))?,
            })
        })
        .collect::<Result<Vec<_>, UsageError>>()?;
    let sum = |f: fn(&Status) -> usize| points.iter().map(|p| f(&p.status)).sum();
    Ok(SweepStatus {
        dir: dir.display().to_string(),
        complete: points.iter().all(|p| p.status.complete),
        runs: sum(|s| s.runs),
        done: sum(|s| s.done),
        partial: sum(|s| s.partial),
        missing: sum(|s| s.missing),
        corrupt: sum(|s| s.corrupt),
        points,
    })
}

fn warn_about(dir: &Path, s: &Status) {
    if !s.foreign_files.is_empty() {
        eprintln!(
            "warning: {}: {} MCAP file(s) not in this experiment's grid, not counted (e.g. {})",
            dir.display(),
            s.foreign_files.len(),
            s.foreign_files[0]
        );
    }
    for c in s.cells.iter().flat_map(|c| &c.corrupt_runs) {
        eprintln!(
            "warning: {}: corrupt ({}); not counted as done",
            dir.join(&c.file).display(),
            c.why
        );
    }
    for p in s.cells.iter().flat_map(|c| &c.partial_runs) {
        if let Some(why) = &p.unreadable {
            eprintln!("warning: {}.partial: generation unknown: {why}", p.file);
        }
    }
}

/// Prints the status; exit code 0 when complete, 3 when not.
pub fn run(args: &StatusArgs) -> anyhow::Result<ExitCode> {
    let (text, complete) = if args.dir.join("sweep.toml").is_file() {
        let sw = sweep_status(&args.dir)?;
        for p in &sw.points {
            warn_about(Path::new(&p.status.dir), &p.status);
        }
        let text = match args.format {
            Format::Table => {
                let mut t = format!(
                    "sweep {}: {} points, {} runs, {} done, {} partial, {} missing, {} corrupt\n",
                    sw.dir,
                    sw.points.len(),
                    sw.runs,
                    sw.done,
                    sw.partial,
                    sw.missing,
                    sw.corrupt
                );
                for p in &sw.points {
                    let _ = write!(
                        t,
                        "\n== point {}\n{}",
                        p.settings.join(" "),
                        table(&p.status)
                    );
                }
                t
            }
            Format::Json => serde_json::to_string_pretty(&sw).expect("status serializes") + "\n",
        };
        (text, sw.complete)
    } else {
        let s = status(&args.dir)?;
        warn_about(&args.dir, &s);
        let text = match args.format {
            Format::Table => table(&s),
            Format::Json => serde_json::to_string_pretty(&s).expect("status serializes") + "\n",
        };
        (text, s.complete)
    };
    let code = if complete {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(Exit::Partial)
    };
    anyhow::Context::context(
        redrock_schemas::exit::print(&text),
        "writing the status to stdout",
    )?;
    Ok(code)
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;

    fn obs(
        method: Method,
        state: RunState,
        work: (u64, u64),
        times: Option<(u64, u64)>,
    ) -> RunObservation {
        let t = |s: u64| SystemTime::UNIX_EPOCH + Duration::from_secs(1_000_000 + s);
        RunObservation {
            method,
            state,
            work_total_agent_steps: work.0,
            work_done_agent_steps: work.1,
            created: times.map(|(c, _)| t(c)),
            modified: times.map(|(_, m)| t(m)),
        }
    }

    #[test]
    fn estimate_from_run_durations() {
        use Method::{Cone, Conventional, Heuristic};
        use RunState::{Done, Missing, Partial};
        let runs = [
            // Two heuristic runs of 1e6 agent-steps, 10 s each, one after the other.
            obs(Heuristic, Done, (1_000_000, 1_000_000), Some((0, 10))),
            obs(Heuristic, Done, (1_000_000, 1_000_000), Some((10, 20))),
            obs(Heuristic, Missing, (1_000_000, 0), None),
            // Conventional: 4e6 in 80 s, alongside.
            obs(Conventional, Done, (4_000_000, 4_000_000), Some((0, 80))),
            // CONE: a quarter done in 30 s so far; no finished CONE run, so the rate is
            // conventional's (20 core-s per million).
            obs(Cone, Partial, (4_000_000, 1_000_000), Some((20, 50))),
            obs(Cone, Missing, (4_000_000, 0), None),
        ];
        let e = estimate(&runs, None);
        assert_eq!(e.timed_runs, 4);
        // Spent: 10 + 10 + 80 + 30 = 130 core-s.
        assert!((e.core_hours_spent.unwrap() - 130.0 / 3600.0).abs() < 1e-12);
        assert!((e.rates["heuristic"].core_seconds_per_million_agent_steps - 10.0).abs() < 1e-9);
        assert_eq!(e.rates["cone"].measured_on, "conventional");
        assert!((e.rates["cone"].core_seconds_per_million_agent_steps - 20.0).abs() < 1e-9);
        assert!(!e.rates.contains_key("conventional"), "no work left there");
        // Left: 1e6 heuristic at 10 + (3e6 + 4e6) CONE at 20 = 150 core-s.
        assert!((e.core_hours_left.unwrap() - 150.0 / 3600.0).abs() < 1e-12);
        // 130 core-s over 80 s of wall time: 1.625 cores; 150 / 1.625 s left.
        assert!((e.cores.unwrap() - 1.625).abs() < 1e-12);
        assert_eq!(e.cores_window_seconds, Some(80.0));
        assert!((e.wall_seconds_left.unwrap() - 150.0 / 1.625).abs() < 1e-9);
    }

    #[test]
    fn cores_are_measured_over_the_last_hour_of_activity() {
        use RunState::{Done, Missing};
        let day = 86_400;
        let runs = [
            // Yesterday, one run of 2 h on one core.
            obs(Method::Cone, Done, (4, 4), Some((0, 7200))),
            // Today (a resubmission), 3 runs side by side for the last 30 min, and one that
            // started 90 min ago (only its last hour counts).
            obs(Method::Cone, Done, (4, 4), Some((day, day + 1800))),
            obs(Method::Cone, Done, (4, 4), Some((day, day + 1800))),
            obs(Method::Cone, Done, (4, 4), Some((day, day + 1800))),
            obs(Method::Cone, Done, (4, 4), Some((day - 3600, day + 1800))),
            obs(Method::Cone, Missing, (4, 0), None),
        ];
        let e = estimate(&runs, None);
        assert_eq!(e.cores_window_seconds, Some(3600.0));
        // One run left: 4 agent-steps at 18 000 core-s per 20 finished ones is 3600 s on one
        // core, more than 3600 core-s over 2.5 cores.
        assert!(
            (e.wall_seconds_left.unwrap() - 3600.0).abs() < 1e-6,
            "{e:?}"
        );
        // Busy in [day - 1800, day + 1800]: 3 x 1800 + 3600 = 9000 core-s over 3600 s.
        assert!((e.cores.unwrap() - 2.5).abs() < 1e-9, "{e:?}");
    }

    #[test]
    fn estimate_falls_back_without_creation_times() {
        use RunState::{Done, Missing, Partial};
        let mut runs = vec![
            obs(
                Method::Heuristic,
                Done,
                (3_000_000, 3_000_000),
                Some((0, 60)),
            ),
            obs(
                Method::Conventional,
                Partial,
                (4_000_000, 1_000_000),
                Some((0, 60)),
            ),
            obs(Method::Heuristic, Missing, (2_000_000, 0), None),
        ];
        for r in &mut runs {
            r.created = None;
        }
        // 4e6 agent-steps in the 60 s since experiment.toml: 5e6 left take 75 s.
        let e = estimate(&runs, runs[0].modified.map(|m| m - Duration::from_mins(1)));
        assert_eq!(e.core_hours_spent, None);
        assert_eq!(e.core_hours_left, None);
        assert!((e.wall_seconds_left.unwrap() - 75.0).abs() < 1e-9, "{e:?}");
        // Copied files (created after their preserved modification time) are not timed.
        let copied = [obs(Method::Heuristic, Done, (1, 1), Some((50, 10)))];
        assert_eq!(estimate(&copied, None).timed_runs, 0);
    }

    #[test]
    fn estimate_without_finished_runs_uses_partial_ne_progress() {
        let runs = [
            obs(
                Method::Cone,
                RunState::Partial,
                (4_000_000, 2_000_000),
                Some((0, 40)),
            ),
            obs(Method::Heuristic, RunState::Missing, (1_000_000, 0), None),
        ];
        let e = estimate(&runs, None);
        // 20 core-s per million from the partial run, for both methods.
        assert_eq!(e.rates["heuristic"].measured_on, "partial");
        assert!((e.core_hours_left.unwrap() - (2.0 * 20.0 + 20.0) / 3600.0).abs() < 1e-12);
        // Nothing at all yet: unknown, not zero.
        let none = [obs(Method::Cone, RunState::Missing, (4, 0), None)];
        let e = estimate(&none, None);
        assert_eq!((e.core_hours_left, e.wall_seconds_left), (None, None));
    }

    #[test]
    fn durations_for_people() {
        assert_eq!(human_duration(44.6), "45 s");
        assert_eq!(human_duration(725.0), "12 min 5 s");
        assert_eq!(
            human_duration(3.0 * 3600.0 + 20.0 * 60.0 + 29.0),
            "3 h 20 min"
        );
        assert_eq!(human_duration(2.0 * 86_400.0 + 4.0 * 3600.0), "2 d 4 h");
        assert_eq!(figure(0.0), "0");
        assert_eq!(figure(213.456), "213.46");
        assert_eq!(figure(0.012_34), "0.0123");
        assert_eq!(figure(0.000_007_1), "7.10e-6");
    }
}
