//! `calibrate --headroom`: the headroom condition of `docs/calibration-2.md` at each point of
//! generation-0 NE sweeps, and the match of heuristic points with them by task mechanics.

use std::fmt::Write as _;
use std::path::PathBuf;

use polars::prelude::DataFrame;

use crate::headroom::{self, ByMechanics, HEADROOM_SHARE, Headroom, METHODS, STRUCTURES, Verdict};

use super::{Tally, column, point_columns, point_label, points_of, rows_of};

/// One point of a headroom sweep.
pub(super) struct HeadroomPoint {
    source: String,
    dir: PathBuf,
    settings: Vec<String>,
    /// (motor outputs, initial weight limit) of its runs' configuration.
    pub(super) reading: Option<(String, f64)>,
    /// Its task mechanics, from its runs' configuration.
    pub(super) mechanics: Option<toml::Table>,
    pub(super) headroom: Headroom,
    /// Its NE runs read.
    pub(super) tally: Tally,
}

impl HeadroomPoint {
    pub(super) fn label(&self) -> String {
        point_label(&self.source, &self.settings)
    }

    /// `KEY=VALUE` per varied key.
    pub(super) fn settings(&self) -> &[String] {
        &self.settings
    }
}

/// A reading as the tables spell it.
pub(super) fn reading_label(r: &(String, f64)) -> String {
    format!("motor_outputs={}, initial_weight_limit={}", r.0, r.1)
}

/// Reads every point of the headroom sweeps `dirs`, warning about partial ones.
pub(super) fn read_points(dirs: &[PathBuf]) -> anyhow::Result<Vec<HeadroomPoint>> {
    let mut out = Vec::new();
    for d in dirs {
        let source = d.display().to_string();
        for (dir, settings) in points_of(d)? {
            let (rows, tally) = rows_of(&dir, &METHODS)?;
            let config = rows.first().map(|r| r.config_toml.as_str());
            let p = HeadroomPoint {
                source: source.clone(),
                reading: config.and_then(headroom::reading),
                mechanics: config.and_then(headroom::mechanics),
                headroom: headroom::headroom(&rows),
                dir,
                settings,
                tally,
            };
            p.tally.warn(&p.label(), "NE", "its headroom is partial");
            out.push(p);
        }
    }
    Ok(out)
}

/// The points grouped by mechanics, for matching heuristic points.
pub(super) fn by_mechanics(points: &[HeadroomPoint]) -> ByMechanics {
    let mut by = ByMechanics::default();
    for p in points {
        if let (Some(m), Some(r)) = (&p.mechanics, &p.reading) {
            by.add(m.clone(), r.clone(), p.headroom.verdict);
        }
    }
    by
}

/// What the condition says at a heuristic point's mechanics: the verdict word and the
/// first reading, in the order of preference, that meets it.
pub(super) fn at_point(
    by: &ByMechanics,
    mechanics: Option<&toml::Table>,
) -> (&'static str, Option<(String, f64)>) {
    let measured = mechanics.map_or(&[][..], |m| by.at(m));
    if measured.is_empty() {
        return (Verdict::Unknown.word(), None);
    }
    match headroom::first_meeting(measured) {
        Some(r) => (Verdict::Meets.word(), Some(r)),
        None if measured.iter().all(|(_, v)| *v == Verdict::Fails) => (Verdict::Fails.word(), None),
        None => (Verdict::Unknown.word(), None),
    }
}

fn pct(x: f64) -> String {
    format!("{x:.2}")
}

/// The headroom points as a markdown table, points that meet first, then by largest share.
pub(super) fn table(points: &[HeadroomPoint]) -> String {
    let mut order: Vec<&HeadroomPoint> = points.iter().collect();
    order.sort_by(|a, b| {
        let key =
            |p: &HeadroomPoint| (p.headroom.verdict != Verdict::Meets, p.headroom.max_share());
        let (ka, kb) = (key(a), key(b));
        ka.0.cmp(&kb.0)
            .then(
                ka.1.unwrap_or(f64::INFINITY)
                    .total_cmp(&kb.1.unwrap_or(f64::INFINITY)),
            )
            .then(a.label().cmp(&b.label()))
    });
    let mut md = String::from("| condition | largest share |");
    let mut sep = String::from("|---|---|");
    for m in METHODS {
        for s in STRUCTURES {
            let _ = write!(md, " {m} s{s} |");
            sep.push_str("---|");
        }
    }
    md.push_str(" random team (mean) | point |\n");
    sep.push_str("---|---|\n");
    md.push_str(&sep);
    for p in order {
        let h = &p.headroom;
        let _ = write!(
            md,
            "| **{}** | {} |",
            h.verdict.word(),
            h.max_share().map_or("-".to_owned(), pct)
        );
        for m in METHODS {
            for s in STRUCTURES {
                let cell = h.cells.iter().find(|c| c.method == m && c.structure == s);
                let _ = write!(
                    md,
                    " {} |",
                    cell.map_or("-".to_owned(), |c| format!("{} ({})", pct(c.share), c.runs))
                );
            }
        }
        let random: Vec<f64> = h.cells.iter().filter_map(|c| c.random_team).collect();
        let _ = writeln!(
            md,
            " {} | {} |",
            if random.is_empty() {
                "-".to_owned()
            } else {
                pct(random.iter().sum::<f64>() / random.len() as f64)
            },
            p.label()
        );
    }
    md
}

/// The section of calibration.md on the condition.
pub(super) fn section(points: &[HeadroomPoint], dirs: &[PathBuf]) -> String {
    let meets = points
        .iter()
        .filter(|p| p.headroom.verdict == Verdict::Meets)
        .count();
    format!(
        "\n## Headroom: generation 0's evaluated share\n\n{} points from {}; {meets} meet the \
         condition of docs/calibration-2.md: for conventional NE and CONE at structures 1, 5 \
         and 9, the test simulation of generation 0's deployed team (the fittest fifth of the \
         random population) evaluates less than {HEADROOM_SHARE} of the valued supply, on \
         average over the runs. Each cell is that mean share (runs); the random team's \
         (drawn before any selection) is reported beside, never used. It uses no paper \
         data.\n\n{}",
        points.len(),
        dirs.iter()
            .map(|d| format!("`{}`", d.display()))
            .collect::<Vec<_>>()
            .join(", "),
        table(points)
    )
}

/// `tables/headroom_points` (one row per point) and `tables/headroom_cells` (one per point,
/// method and structure).
pub(super) fn frames(
    keys: &[String],
    points: &[HeadroomPoint],
) -> anyhow::Result<(DataFrame, DataFrame)> {
    let named: Vec<_> = points
        .iter()
        .map(|p| (p.source.as_str(), &p.dir, p.settings.as_slice()))
        .collect();
    let mut cols = point_columns(keys, &named);
    cols.extend([
        column("motor_outputs", points, |p| {
            p.reading.as_ref().map(|r| r.0.clone())
        }),
        column("initial_weight_limit", points, |p| {
            p.reading.as_ref().map(|r| r.1)
        }),
        column("headroom", points, |p| p.headroom.verdict.word()),
        column("max_share", points, |p| p.headroom.max_share()),
        column("ne_runs", points, |p| p.tally.runs as u64),
    ]);
    let points_df = DataFrame::new(points.len(), cols)?;

    let cells: Vec<(&HeadroomPoint, &headroom::Cell)> = points
        .iter()
        .flat_map(|p| p.headroom.cells.iter().map(move |c| (p, c)))
        .collect();
    let cells_df = DataFrame::new(
        cells.len(),
        vec![
            column("point_dir", &cells, |(p, _)| p.dir.display().to_string()),
            column("method", &cells, |(_, c)| c.method),
            column("structure", &cells, |(_, c)| c.structure),
            column("runs", &cells, |(_, c)| c.runs as u64),
            column("generation0_evaluated_fraction", &cells, |(_, c)| c.share),
            column("random_team_evaluated_fraction", &cells, |(_, c)| {
                c.random_team
            }),
        ],
    )?;
    Ok((points_df, cells_df))
}
