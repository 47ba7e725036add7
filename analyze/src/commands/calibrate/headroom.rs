//! `calibrate --headroom`: the headroom condition of `docs/calibration-2.md` at each point of
//! generation-0 NE sweeps, and the match of heuristic points with them by task mechanics.

use std::fmt::Write as _;
use std::path::PathBuf;

use polars::prelude::{Column, DataFrame};

use crate::headroom::{self, ByMechanics, HEADROOM_SHARE, Headroom, METHODS, STRUCTURES, Verdict};
use crate::runs::read_rows;
use crate::sensitivity;

use super::{has_runs, point_columns, points_of};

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
    /// NE runs read.
    runs: usize,
    /// NE runs its grid holds.
    expected: Option<usize>,
    /// Files that could not be read whole.
    bad: usize,
}

impl HeadroomPoint {
    pub(super) fn label(&self) -> String {
        if self.settings.is_empty() {
            self.source.clone()
        } else {
            format!("{}: {}", self.source, self.settings.join(", "))
        }
    }

    /// `KEY=VALUE` per varied key.
    pub(super) fn settings(&self) -> &[String] {
        &self.settings
    }

    pub(super) fn whole(&self) -> bool {
        self.bad == 0 && self.expected.is_some_and(|n| n == self.runs)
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
            let expected = METHODS
                .iter()
                .map(|m| sensitivity::expected_runs_of_method(&dir, m))
                .sum::<Option<usize>>();
            let (rows, bad) = if has_runs(&dir) {
                read_rows(std::slice::from_ref(&dir), None)?
            } else {
                (Vec::new(), 1)
            };
            let rows: Vec<_> = rows
                .into_iter()
                .filter(|r| METHODS.contains(&r.method.as_str()))
                .collect();
            let config = rows.first().map(|r| r.config_toml.as_str());
            let p = HeadroomPoint {
                source: source.clone(),
                reading: config.and_then(headroom::reading),
                mechanics: config.and_then(headroom::mechanics),
                headroom: headroom::headroom(&rows),
                runs: rows.iter().filter(|r| r.rrvg.is_some()).count(),
                dir,
                settings,
                expected,
                bad,
            };
            if p.runs == 0 {
                eprintln!("warning: {}: no NE runs yet (headroom)", p.label());
            } else if !p.whole() {
                eprintln!(
                    "warning: {}: {} of {} NE runs read (its headroom is partial)",
                    p.label(),
                    p.runs,
                    p.expected.map_or("?".to_owned(), |n| n.to_string())
                );
            }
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
    cols.push(Column::new(
        "motor_outputs".into(),
        points
            .iter()
            .map(|p| p.reading.as_ref().map(|r| r.0.clone()))
            .collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "initial_weight_limit".into(),
        points
            .iter()
            .map(|p| p.reading.as_ref().map(|r| r.1))
            .collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "headroom".into(),
        points
            .iter()
            .map(|p| p.headroom.verdict.word())
            .collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "max_share".into(),
        points
            .iter()
            .map(|p| p.headroom.max_share())
            .collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "ne_runs".into(),
        points.iter().map(|p| p.runs as u64).collect::<Vec<_>>(),
    ));
    let points_df = DataFrame::new(points.len(), cols)?;

    let cells: Vec<(&HeadroomPoint, &headroom::Cell)> = points
        .iter()
        .flat_map(|p| p.headroom.cells.iter().map(move |c| (p, c)))
        .collect();
    let cells_df = DataFrame::new(
        cells.len(),
        vec![
            Column::new(
                "point_dir".into(),
                cells
                    .iter()
                    .map(|(p, _)| p.dir.display().to_string())
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "method".into(),
                cells.iter().map(|(_, c)| c.method).collect::<Vec<_>>(),
            ),
            Column::new(
                "structure".into(),
                cells.iter().map(|(_, c)| c.structure).collect::<Vec<_>>(),
            ),
            Column::new(
                "runs".into(),
                cells.iter().map(|(_, c)| c.runs as u64).collect::<Vec<_>>(),
            ),
            Column::new(
                "generation0_evaluated_fraction".into(),
                cells.iter().map(|(_, c)| c.share).collect::<Vec<_>>(),
            ),
            Column::new(
                "random_team_evaluated_fraction".into(),
                cells.iter().map(|(_, c)| c.random_team).collect::<Vec<_>>(),
            ),
        ],
    )?;
    Ok((points_df, cells_df))
}
