//! Rates and time left: core-seconds per million agent-steps measured on the runs' own file
//! times, per method, and the cores in use over the last hour of activity.

use std::collections::BTreeMap;
use std::time::SystemTime;

use serde::Serialize;

use super::{CORES_WINDOW_SECONDS, RunObservation, RunState};
use crate::spec::Method;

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
    /// Wall seconds left at that many cores (at least the longest single run left, on its
    /// threads).
    pub wall_seconds_left: Option<f64>,
    /// Rates per method that has work left.
    pub rates: BTreeMap<String, Rate>,
    /// Runs whose files gave a duration.
    pub timed_runs: usize,
}

pub(super) fn method_name(m: Method) -> &'static str {
    m.name()
}

/// The rate of `method`: its own finished runs, else the other NE methods' (random search
/// and conventional NE first for each other: the same teams' shape), else all finished
/// runs, else the completed generations of partial NE runs.
fn rate_for(runs: &[RunObservation], method: Method) -> Option<Rate> {
    let measure = |label: &str, pick: &dyn Fn(&RunObservation) -> bool, partial: bool| {
        let (mut seconds, mut work, mut n) = (0.0, 0u64, 0usize);
        for r in runs.iter().filter(|r| pick(r)) {
            let wanted = if partial {
                r.state == RunState::Partial && r.work_done_agent_steps > 0
            } else {
                r.state == RunState::Done
            };
            if let (true, Some(s)) = (wanted, r.core_seconds()) {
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
    let other_ne: &[Method] = match method {
        Method::Conventional => &[Method::RandomSearch, Method::Cone],
        Method::RandomSearch => &[Method::Conventional, Method::Cone],
        Method::Cone => &[Method::Conventional, Method::RandomSearch],
        Method::Heuristic => &[],
    };
    measure(method_name(method), &|r| r.method == method, false)
        .or_else(|| {
            other_ne
                .iter()
                .find_map(|&o| measure(method_name(o), &|r| r.method == o, false))
        })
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
    for m in Method::ALL {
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
    let spent: f64 = timed.iter().filter_map(|r| r.core_seconds()).sum();
    // Core seconds left, and the longest single run left (a run uses its threads' cores,
    // so the wall time left is at least its core time over them; a run not started yet
    // is taken to use as many as the most any run here used).
    let most_threads = runs.iter().map(|r| r.threads.max(1)).max().unwrap_or(1);
    let (mut left, mut longest) = (Some(0.0), 0.0f64);
    for r in runs.iter().filter(|r| r.work_left() > 0) {
        left = match (left, rates.get(method_name(r.method))) {
            (Some(l), Some(rate)) => {
                let run = r.work_left() as f64 * rate.core_seconds_per_million_agent_steps / 1e6;
                let threads = if r.state == RunState::Partial {
                    r.threads.max(1)
                } else {
                    most_threads
                };
                longest = longest.max(run / f64::from(threads));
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
                        .map(|d| d.as_secs_f64() * f64::from(r.threads.max(1)))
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
        basis: "run files: creation to last write is a run's wall time, on as many cores as its threads (.NAME.mcap.threads; one without)".to_owned(),
        core_hours_spent: Some(spent / 3600.0),
        core_hours_left: left.map(|s| s / 3600.0),
        cores,
        cores_window_seconds: window,
        wall_seconds_left: wall,
        rates,
        timed_runs: timed.len(),
    }
}
