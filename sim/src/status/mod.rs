//! Where an experiment stands, from its files alone (`experiment.toml`, the finished
//! `*.mcap`, the `*.mcap.partial` of runs in progress or killed): what `experiment status`
//! prints, computed so that it can run on a login node while the shards run.
//!
//! The files hold no wall-clock time (so that they are byte-identical), so time comes from
//! the file system: a run's file is created when the run starts (as `.partial`, renamed
//! when it finishes, which keeps the inode) and last written when it ends, so its creation
//! time to its modification time is the run's wall time. A run holds one core (experiments
//! run one run per thread), so that is its core time. `estimate.rs` turns those times into
//! rates and time left; `render.rs` writes the table. A resumed run's file is made
//! again when it resumes; `crate::sidecar::earlier` keeps the time of its segments before, and
//! `crate::sidecar::threads` the threads it runs on.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::time::SystemTime;

use redrock_schemas::{ReadError, Record, RunReader, TopicSet};
use serde::Serialize;

use crate::experiment::{ExperimentFile, GridRun};
use crate::record::RecordLevel;
use crate::spec::{Method, RunSpec};
use redrock_schemas::exit::UsageError;

mod estimate;
mod render;
#[cfg(test)]
mod tests;

use estimate::method_name;
pub use estimate::{Estimate, Rate, estimate};
pub use render::{human_duration, table};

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
    /// Wall seconds of the run's segments before this file, when it was resumed
    /// ([`crate::sidecar::earlier`]).
    pub earlier_seconds: f64,
    /// Threads the run ran on ([`crate::sidecar::threads`]): its core time is its wall time times this.
    pub threads: u32,
}

impl RunObservation {
    /// Wall seconds from creation to the last write, when both are known and in order (a
    /// copied directory has creation times after its preserved modification times), plus
    /// the segments before a resume.
    #[must_use]
    pub fn seconds(&self) -> Option<f64> {
        let (c, m) = (self.created?, self.modified?);
        m.duration_since(c)
            .ok()
            .map(|d| d.as_secs_f64() + self.earlier_seconds)
    }

    /// Core seconds: [`Self::seconds`] times the run's threads.
    #[must_use]
    pub fn core_seconds(&self) -> Option<f64> {
        self.seconds().map(|s| s * f64::from(self.threads.max(1)))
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
    let spec = run.spec(m.config.clone(), RecordLevel::Summary).ok();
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
        earlier_seconds: crate::sidecar::earlier::seconds(&out),
        threads: crate::sidecar::threads::threads(&out),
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
