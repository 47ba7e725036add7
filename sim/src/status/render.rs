//! The status table for people (the JSON is the `Status` value itself).

use std::fmt::Write as _;

use super::{CorruptRun, PartialRun, Status};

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
pub(super) fn figure(x: f64) -> String {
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
