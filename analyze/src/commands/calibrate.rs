//! `redrock-analyze calibrate SWEEP_DIR... [--headroom NE_SWEEP_DIR...] --out OUT`: ranks the
//! points of heuristic sweeps by the pre-registered objective of `docs/calibration.md`
//! (`calibration.md`, tables as CSV and Parquet, the objective plotted against each varied
//! key), and with `--headroom` the headroom condition of `docs/calibration-2.md` at each point
//! of generation-0 NE sweeps, matched with the heuristic points by task mechanics.

mod headroom;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use polars::prelude::{Column, DataFrame, NamedFrom, Series as PlSeries};

use super::write_table;

use crate::calibrate::{self, Fit, TABLE8_SETS, fit_word};
use crate::claims::Options;
use crate::error::{Exit, UsageError};
use crate::plots::{Series, category_chart};
use crate::report::result_sets;
use crate::runs::{Row, read_rows};
use crate::sweep;

/// Arguments of `calibrate`.
#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    /// Sweep directories (`sim experiment --vary ... --out DIR`) of heuristic runs, ranked
    /// together (say a coarse and a fine sweep), or plain experiment directories (one point
    /// each, e.g. today's defaults).
    #[arg(required_unless_present = "headroom", num_args = 0..)]
    dirs: Vec<PathBuf>,
    /// Sweep or experiment directories of generation-0 NE runs (conventional and CONE,
    /// structures 1, 5, 9, `--set evolution.generations=1`): the headroom condition of
    /// docs/calibration-2.md at each of their points, and at each heuristic point the first
    /// reading, in the pre-registered order, that meets it at the same task mechanics.
    #[arg(long, num_args = 1..)]
    headroom: Vec<PathBuf>,
    /// Directory for calibration.md, tables/ and plots/.
    #[arg(long)]
    out: PathBuf,
}

/// One point of one input directory.
struct Point {
    /// The input directory it came from.
    source: String,
    /// Its directory.
    dir: PathBuf,
    /// `KEY=VALUE` per varied key (empty for a plain experiment).
    settings: Vec<String>,
    fit: Fit,
    /// Its heuristic runs read.
    tally: Tally,
    /// Its task mechanics, from its runs' configuration.
    mechanics: Option<toml::Table>,
    /// With `--headroom`: the condition at its mechanics, and the reading that meets it.
    headroom: Option<(&'static str, Option<(String, f64)>)>,
}

impl Point {
    fn label(&self) -> String {
        point_label(&self.source, &self.settings)
    }
}

/// How many of a point's runs (of the methods it is read for) were read.
pub(super) struct Tally {
    /// Runs read with a test simulation.
    pub(super) runs: usize,
    /// Runs its grid holds, if its `experiment.toml` could be read.
    pub(super) expected: Option<usize>,
    /// Files that could not be read whole.
    pub(super) bad: usize,
}

impl Tally {
    /// Every run of the grid read, and nothing damaged.
    pub(super) fn whole(&self) -> bool {
        self.bad == 0 && self.expected.is_some_and(|n| n == self.runs)
    }

    /// Warns on stderr when the point (`label`) has no `kind` runs yet, or is not whole
    /// (`partial` says what that makes partial).
    pub(super) fn warn(&self, label: &str, kind: &str, partial: &str) {
        if self.runs == 0 {
            eprintln!("warning: {label}: no {kind} runs yet");
        } else if !self.whole() {
            eprintln!(
                "warning: {label}: {} of {} {kind} runs read ({partial})",
                self.runs,
                self.expected.map_or("?".to_owned(), |n| n.to_string())
            );
        }
    }
}

/// The points of `dir`: those of its `sweep.toml`, or the directory itself when it is an
/// experiment.
fn points_of(dir: &Path) -> anyhow::Result<Vec<(PathBuf, Vec<String>)>> {
    if dir.join("sweep.toml").exists() {
        let m = sweep::read_manifest(dir).map_err(|e| UsageError(e.to_string()))?;
        Ok(m.points
            .into_iter()
            .map(|p| (dir.join(p.dir), p.settings))
            .collect())
    } else if dir.join("experiment.toml").exists() {
        Ok(vec![(dir.to_path_buf(), Vec::new())])
    } else {
        Err(UsageError(format!(
            "{}: neither a sweep (sweep.toml) nor an experiment (experiment.toml) directory",
            dir.display()
        ))
        .into())
    }
}

/// The runs of `dir` of the given `methods`, and how many of its grid's runs of those
/// methods were read (a directory with no run file yet counts one file unread).
pub(super) fn rows_of(dir: &Path, methods: &[&str]) -> anyhow::Result<(Vec<Row>, Tally)> {
    let has_runs = std::fs::read_dir(dir).is_ok_and(|mut it| {
        it.any(|e| e.is_ok_and(|e| e.file_name().to_string_lossy().ends_with(".mcap")))
    });
    let (rows, bad) = if has_runs {
        read_rows(&[dir.to_path_buf()], None)?
    } else {
        (Vec::new(), 1)
    };
    let rows: Vec<Row> = rows
        .into_iter()
        .filter(|r| methods.contains(&r.method.as_str()))
        .collect();
    let tally = Tally {
        runs: rows.iter().filter(|r| r.rrvg.is_some()).count(),
        expected: methods
            .iter()
            .map(|m| sweep::expected_runs_of_method(dir, m))
            .sum(),
        bad,
    };
    Ok((rows, tally))
}

fn read_point(source: &str, dir: PathBuf, settings: Vec<String>) -> anyhow::Result<Point> {
    // Only heuristic runs count: the neuro-evolution results are held out.
    let (rows, tally) = rows_of(&dir, &["heuristic"])?;
    let mechanics = rows
        .first()
        .and_then(|r| crate::headroom::mechanics(&r.config_toml));
    let fit = calibrate::fit(
        &result_sets(&rows),
        &calibrate::paper_table8(),
        Options::default(),
    );
    Ok(Point {
        source: source.to_owned(),
        dir,
        settings,
        fit,
        tally,
        mechanics,
        headroom: None,
    })
}

fn num(x: Option<f64>, digits: usize) -> String {
    x.map_or_else(|| "-".to_owned(), |v| format!("{v:.digits$}"))
}

fn fmt_p(p: Option<f64>) -> String {
    match p {
        None => String::new(),
        Some(p) if p < 1e-3 => format!(", p = {p:.1e}"),
        Some(p) => format!(", p = {p:.3}"),
    }
}

fn objective_cell(f: &Fit) -> String {
    match f.objective {
        None => "-".to_owned(),
        Some(o) if o.is_infinite() => "inf (a mean of 0)".to_owned(),
        Some(o) => format!("{o:.3} ({})", fit_word(o)),
    }
}

/// The ranking as a markdown table.
fn ranking_table(points: &[&Point]) -> String {
    let with_headroom = points.iter().any(|p| p.headroom.is_some());
    let mut md = String::from(
        "| rank | objective | cells | Table 7 matches | C1 | sd ratio | of supply (spec. / non-spec.) | evaluated (spec. / non-spec.) |",
    );
    md.push_str(if with_headroom {
        " headroom | point |\n|---|---|---|---|---|---|---|---|---|---|\n"
    } else {
        " point |\n|---|---|---|---|---|---|---|---|---|\n"
    });
    for (k, p) in points.iter().enumerate() {
        let f = &p.fit;
        let headroom = match &p.headroom {
            None => String::new(),
            Some((word, None)) => format!(" {word} |"),
            Some((word, Some(r))) => format!(" {word} ({}) |", headroom::reading_label(r)),
        };
        let _ = writeln!(
            md,
            "| {} | {} | {} of 20 | {} of {} | **{}**{} | {} | {} / {} | {} / {} |{headroom} {} |",
            k + 1,
            objective_cell(f),
            f.cells.len(),
            f.table7_matches,
            f.best_groups.len(),
            f.c1.0,
            fmt_p(f.c1.1),
            num(f.sd_ratio, 2),
            num(f.supply[0], 2),
            num(f.supply[1], 2),
            num(f.evaluated[0], 2),
            num(f.evaluated[1], 2),
            p.label(),
        );
    }
    md
}

/// Table 8 at one point, ours against the paper's, and Table 7.
fn table8(p: &Point) -> String {
    let mut md = String::from(
        "| structure | specialized | paper | ln(ours / paper) | non-specialized | paper | ln(ours / paper) | best group | paper |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for s in 0..10u32 {
        let cell = |set: usize| {
            p.fit
                .cells
                .iter()
                .find(|c| c.set == set && c.structure == s)
                .map_or_else(
                    || "missing | - | -".to_owned(),
                    |c| {
                        format!(
                            "{:.0} ({}) | {:.0} ({:.0}) | {:+.3}",
                            c.mean,
                            if c.sd.is_finite() {
                                format!("{:.0}", c.sd)
                            } else {
                                "-".to_owned()
                            },
                            c.paper_mean,
                            c.paper_sd,
                            c.log_ratio()
                        )
                    },
                )
        };
        let _ = writeln!(
            md,
            "| {s} | {} | {} | {} | {} |",
            cell(0),
            cell(1),
            p.fit.best_groups.get(&s).map_or("-", String::as_str),
            crate::claims::PAPER_BEST_GROUPS[s as usize]
        );
    }
    md
}

/// The value of `key` at a point, if it varies it.
fn value_of<'a>(p: &'a Point, key: &str) -> Option<&'a str> {
    setting(&p.settings, key)
}

/// The columns every table of points starts with (after its own): the input directory it
/// came from (`source`), its directory (`point_dir`) and its value of each varied key, from
/// each point's (source, directory, `KEY=VALUE` settings).
pub(super) fn point_columns(
    keys: &[String],
    points: &[(&str, &PathBuf, &[String])],
) -> Vec<Column> {
    let mut cols = vec![
        column("source", points, |p| p.0.to_owned()),
        column("point_dir", points, |p| p.1.display().to_string()),
    ];
    for k in keys {
        cols.push(column(k, points, |p| setting(p.2, k).map(str::to_owned)));
    }
    cols
}

/// A point as warnings name it: its input directory, and its settings if it has any.
pub(super) fn point_label(source: &str, settings: &[String]) -> String {
    if settings.is_empty() {
        source.to_owned()
    } else {
        format!("{source}: {}", settings.join(", "))
    }
}

/// A table column named `name` with `value` of each row.
pub(super) fn column<R, T>(name: &str, rows: &[R], value: impl Fn(&R) -> T) -> Column
where
    PlSeries: NamedFrom<Vec<T>, [T]>,
{
    Column::new(name.into(), rows.iter().map(value).collect::<Vec<_>>())
}

/// The value of `key` in `KEY=VALUE` settings, if they name it.
fn setting<'a>(settings: &'a [String], key: &str) -> Option<&'a str> {
    settings.iter().find_map(|kv| {
        kv.split_once('=')
            .filter(|(k, _)| *k == key)
            .map(|(_, v)| v)
    })
}

/// Every varied key, in first-seen order.
fn keys(points: &[Point]) -> Vec<String> {
    keys_of(points.iter().map(|p| p.settings.as_slice()))
}

/// Every key of the `KEY=VALUE` settings lists, in first-seen order.
fn keys_of<'a>(settings: impl Iterator<Item = &'a [String]>) -> Vec<String> {
    let mut keys: Vec<String> = Vec::new();
    for list in settings {
        for kv in list {
            let k = kv.split_once('=').map_or(kv.as_str(), |(k, _)| k);
            if !keys.iter().any(|e| e == k) {
                keys.push(k.to_owned());
            }
        }
    }
    keys
}

fn points_frame(keys: &[String], ranked: &[&Point]) -> anyhow::Result<DataFrame> {
    let chosen = choice(ranked).1.map(|p| p.dir.clone());
    let mut cols = vec![Column::new(
        "rank".into(),
        (1..=ranked.len() as u64).collect::<Vec<_>>(),
    )];
    let named: Vec<_> = ranked
        .iter()
        .map(|p| (p.source.as_str(), &p.dir, p.settings.as_slice()))
        .collect();
    cols.extend(point_columns(keys, &named));
    cols.extend([
        column("objective", ranked, |p| p.fit.objective),
        column("fit", ranked, |p| p.fit.objective.map(fit_word)),
        column("cells", ranked, |p| p.fit.cells.len() as u64),
        column("table7_matches", ranked, |p| p.fit.table7_matches as u64),
        column("c1_verdict", ranked, |p| p.fit.c1.0),
        column("c1_p", ranked, |p| p.fit.c1.1),
        column("sd_ratio", ranked, |p| p.fit.sd_ratio),
        column("supply_specialized", ranked, |p| p.fit.supply[0]),
        column("supply_non_specialized", ranked, |p| p.fit.supply[1]),
        column("evaluated_specialized", ranked, |p| p.fit.evaluated[0]),
        column("evaluated_non_specialized", ranked, |p| p.fit.evaluated[1]),
        column("heuristic_runs", ranked, |p| p.tally.runs as u64),
    ]);
    if ranked.iter().any(|p| p.headroom.is_some()) {
        cols.extend([
            column("headroom", ranked, |p| p.headroom.as_ref().map(|h| h.0)),
            column("headroom_reading", ranked, |p| {
                p.headroom
                    .as_ref()
                    .and_then(|h| h.1.as_ref())
                    .map(headroom::reading_label)
            }),
            column("chosen", ranked, |p| chosen.as_ref() == Some(&p.dir)),
        ]);
    }
    Ok(DataFrame::new(ranked.len(), cols)?)
}

fn cells_frame(ranked: &[&Point]) -> anyhow::Result<DataFrame> {
    let rows: Vec<(usize, &calibrate::Cell)> = ranked
        .iter()
        .enumerate()
        .flat_map(|(k, p)| p.fit.cells.iter().map(move |c| (k, c)))
        .collect();
    let finite = |name: &str, f: fn(&calibrate::Cell) -> f64| {
        column(name, &rows, |(_, c)| Some(f(c)).filter(|v| v.is_finite()))
    };
    let cols = vec![
        column("rank", &rows, |(k, _)| *k as u64 + 1),
        column("point_dir", &rows, |(k, _)| {
            ranked[*k].dir.display().to_string()
        }),
        column("set", &rows, |(_, c)| TABLE8_SETS[c.set]),
        column("structure", &rows, |(_, c)| c.structure),
        column("runs", &rows, |(_, c)| c.runs as u64),
        finite("mean_rrvg", |c| c.mean),
        finite("sd_rrvg", |c| c.sd),
        finite("paper_mean_rrvg", |c| c.paper_mean),
        finite("paper_sd_rrvg", |c| c.paper_sd),
        finite("log_ratio", calibrate::Cell::log_ratio),
    ];
    Ok(DataFrame::new(rows.len(), cols)?)
}

fn safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "=._-".contains(c) {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// For each input directory and each key it varies: the objective at each value of the
/// key, the best and the median over the other keys' combinations (points with a finite
/// objective over the most cells any point of the directory has). Returns the plots' file
/// names.
fn plots(dir: &Path, points: &[Point]) -> anyhow::Result<Vec<String>> {
    let mut names = Vec::new();
    let mut sources: Vec<&str> = Vec::new();
    for p in points {
        if !sources.contains(&p.source.as_str()) {
            sources.push(&p.source);
        }
    }
    for (si, source) in sources.iter().enumerate() {
        let here: Vec<&Point> = points.iter().filter(|p| p.source == *source).collect();
        // Objectives over different cells are not comparable: plot the points with the most.
        let most = here.iter().map(|p| p.fit.cells.len()).max().unwrap_or(0);
        for key in keys(points) {
            let mut values: Vec<&str> = Vec::new();
            for p in &here {
                if let Some(v) = value_of(p, &key)
                    && !values.contains(&v)
                {
                    values.push(v);
                }
            }
            if values.len() < 2 {
                continue;
            }
            let at = |v: &str| -> Vec<f64> {
                let mut o: Vec<f64> = here
                    .iter()
                    .filter(|p| value_of(p, &key) == Some(v) && p.fit.cells.len() == most)
                    .filter_map(|p| p.fit.objective.filter(|o| o.is_finite()))
                    .collect();
                o.sort_by(f64::total_cmp);
                o
            };
            let line = |name: &str, pick: &dyn Fn(&[f64]) -> f64| Series {
                name: name.to_owned(),
                points: values
                    .iter()
                    .enumerate()
                    .filter_map(|(x, v)| {
                        let o = at(v);
                        (!o.is_empty()).then(|| (x as f64, pick(&o), f64::NAN))
                    })
                    .collect(),
            };
            let series = vec![
                line("best over the other keys", &|o| o[0]),
                line("median over the other keys", &|o| {
                    let n = o.len();
                    if n % 2 == 1 {
                        o[n / 2]
                    } else {
                        0.5 * (o[n / 2 - 1] + o[n / 2])
                    }
                }),
            ];
            if series.iter().all(|s| s.points.is_empty()) {
                continue;
            }
            let short = key.rsplit('.').next().unwrap_or(&key);
            let name = format!("objective_vs_{}__{}.svg", safe(short), si + 1);
            let labels: Vec<String> = values.iter().map(|v| (*v).to_owned()).collect();
            category_chart(
                &dir.join(&name),
                &format!("Calibration objective against {key} ({source})"),
                &key,
                &labels,
                "RMS of ln(ours / paper), Table 8",
                &series,
            )?;
            names.push(name);
        }
    }
    Ok(names)
}

/// The heuristic points that meet the headroom condition, in rank order (of those, the ones
/// over the most Table 8 cells: objectives over different cells do not compare), the one the
/// rule of docs/calibration-2.md picks among them (the tie-break on Table 7), and that count
/// of cells.
fn choice<'a>(ranked: &[&'a Point]) -> (Vec<&'a Point>, Option<&'a Point>, usize) {
    let meeting = |p: &Point| {
        matches!(&p.headroom, Some((_, Some(_)))) && p.fit.objective.is_some_and(f64::is_finite)
    };
    let most = ranked
        .iter()
        .filter(|p| meeting(p))
        .map(|p| p.fit.cells.len())
        .max()
        .unwrap_or(0);
    let eligible: Vec<&Point> = ranked
        .iter()
        .copied()
        .filter(|p| meeting(p) && p.fit.cells.len() == most)
        .collect();
    let candidates: Vec<(f64, usize)> = eligible
        .iter()
        .map(|p| {
            (
                p.fit.objective.unwrap_or(f64::INFINITY),
                p.fit.table7_matches,
            )
        })
        .collect();
    let chosen = crate::headroom::choose(&candidates).map(|k| eligible[k]);
    (eligible, chosen, most)
}

/// The section on the eligible points and the choice among them.
fn choice_section(ranked: &[&Point]) -> String {
    let (eligible, chosen, most) = choice(ranked);
    let mut md = String::from("\n## Eligible points: the objective among those with headroom\n\n");
    match chosen {
        None => md.push_str(
            "No heuristic point meets the headroom condition with any reading measured at \
             its task mechanics.\n",
        ),
        Some(p) => {
            let _ = write!(
                md,
                "{} of {} points meet it (over {most} of Table 8's 20 cells). By the rule of \
                 docs/calibration-2.md (the lowest objective; points within {} of it ordered \
                 by Table 7 matches) the choice among them is **{}**, objective {}, {} of {} \
                 Table 7 matches, with {} (`chosen` in tables/points).\n\n{}",
                eligible.len(),
                ranked.len(),
                crate::headroom::TIE_OBJECTIVE,
                p.label(),
                objective_cell(&p.fit),
                p.fit.table7_matches,
                p.fit.best_groups.len(),
                p.headroom
                    .as_ref()
                    .and_then(|h| h.1.as_ref())
                    .map_or_else(String::new, headroom::reading_label),
                ranking_table(&eligible)
            );
        }
    }
    md
}

/// Ranks the points of `args.dirs` and writes the calibration report.
pub fn run(args: &CalibrateArgs) -> anyhow::Result<ExitCode> {
    let all: Vec<&PathBuf> = args.dirs.iter().chain(&args.headroom).collect();
    for (k, d) in all.iter().enumerate() {
        if !d.is_dir() {
            return Err(UsageError(format!("{}: no such directory", d.display())).into());
        }
        let canon = |p: &PathBuf| std::fs::canonicalize(p).unwrap_or_else(|_| p.clone());
        if all[..k].iter().any(|e| canon(e) == canon(d)) {
            return Err(
                UsageError(format!("{}: given twice; each directory once", d.display())).into(),
            );
        }
    }
    let mut points = Vec::new();
    for d in &args.dirs {
        let source = d.display().to_string();
        for (dir, settings) in points_of(d)? {
            let p = read_point(&source, dir, settings)?;
            p.tally
                .warn(&p.label(), "heuristic", "its figures are partial");
            points.push(p);
        }
    }
    let headroom_points = headroom::read_points(&args.headroom)?;
    if !args.headroom.is_empty() {
        let by = headroom::by_mechanics(&headroom_points);
        for p in &mut points {
            p.headroom = Some(headroom::at_point(&by, p.mechanics.as_ref()));
        }
    }
    let mut ranked: Vec<&Point> = points.iter().collect();
    ranked.sort_by(|a, b| calibrate::ranking_order((&a.fit, &a.label()), (&b.fit, &b.label())));
    let out = &args.out;
    for sub in ["tables", "plots"] {
        std::fs::create_dir_all(out.join(sub))
            .map_err(|e| UsageError(format!("--out {}: {e}", out.display())))?;
    }
    let keys = keys(&points);
    write_table(
        &out.join("tables"),
        "points",
        &mut points_frame(&keys, &ranked)?,
    )?;
    write_table(&out.join("tables"), "cells", &mut cells_frame(&ranked)?)?;
    if !args.headroom.is_empty() {
        let hkeys = keys_of(
            headroom_points
                .iter()
                .map(headroom::HeadroomPoint::settings),
        );
        let (mut hp, mut hc) = headroom::frames(&hkeys, &headroom_points)?;
        write_table(&out.join("tables"), "headroom_points", &mut hp)?;
        write_table(&out.join("tables"), "headroom_cells", &mut hc)?;
    }
    let plot_names = plots(&out.join("plots"), &points)?;

    let ranking = ranking_table(&ranked);
    let mut md = String::from("# redrock calibration\n\n");
    let _ = writeln!(
        md,
        "{} points from {}, ranked by the objective pre-registered in docs/calibration.md: \
         the root mean square of ln(ours / paper) over Table 8's 20 means (the specialized \
         and non-specialized heuristic sets at structures 0-9). Lower is better; at most \
         {:.2} is a good fit, at most {:.2} a fair one. Beside it, never used to rank: Table \
         7 matches (our best group type is the paper's), C1's verdict by the report's test, \
         the sd ratio (geometric mean of our sd over the paper's) and the mean supply \
         fraction of each set. Only heuristic runs are read: the neuro-evolution results are \
         held out.\n",
        points.len(),
        args.dirs
            .iter()
            .map(|d| format!("`{}`", d.display()))
            .collect::<Vec<_>>()
            .join(", "),
        calibrate::GOOD_FIT,
        calibrate::FAIR_FIT,
    );
    if !points.is_empty() {
        md.push_str("## Ranking\n\n");
        md.push_str(&ranking);
    }
    let missing: Vec<String> = ranked
        .iter()
        .filter(|p| !p.fit.missing.is_empty())
        .map(|p| {
            let cells: Vec<String> = p
                .fit
                .missing
                .iter()
                .map(|(set, s)| format!("{} at {s}", TABLE8_SETS[*set]))
                .collect();
            format!("- {}: {}", p.label(), cells.join(", "))
        })
        .collect();
    if !missing.is_empty() {
        let _ = write!(
            md,
            "\nTable 8 cells missing (the objective covers the cells present; such a point \
             ranks after every complete one):\n\n{}\n",
            missing.join("\n")
        );
    }
    if let Some(best) = ranked.first() {
        let _ = write!(
            md,
            "\n## Table 8 at the first-ranked point\n\n{}, objective {}. Mean RRVG (sd) per \
             structure, the paper's beside, and the best group type against Table 7's.\n\n{}",
            best.label(),
            objective_cell(&best.fit),
            table8(best)
        );
    }
    if !args.headroom.is_empty() {
        md.push_str(&choice_section(&ranked));
        md.push_str(&headroom::section(&headroom_points, &args.headroom));
    }
    if !plot_names.is_empty() {
        md.push_str("\n## The objective against each varied key\n\n");
        for name in &plot_names {
            let _ = write!(md, "![{name}](plots/{name})\n\n");
        }
    }
    std::fs::write(out.join("calibration.md"), &md)?;
    redrock_schemas::exit::print(&if points.is_empty() {
        headroom::table(&headroom_points)
    } else {
        ranking
    })?;
    eprintln!("{}", out.join("calibration.md").display());
    let partial =
        points.iter().any(|p| !p.tally.whole()) || headroom_points.iter().any(|p| !p.tally.whole());
    Ok(if partial {
        ExitCode::from(Exit::Partial)
    } else {
        ExitCode::SUCCESS
    })
}
