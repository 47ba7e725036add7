//! `redrock-analyze sensitivity SWEEP_DIR... --out OUT`: how the result sets and every
//! claim's verdict move over the points of a `--vary` sweep (`sensitivity.md`, tables as
//! CSV and Parquet, plots).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use polars::prelude::{Column, DataFrame};

use super::write_table;

use crate::claims::Options;
use crate::error::{Exit, UsageError};
use crate::plots::{Series, category_chart, verdict_map};
use crate::runs::read_rows;
use crate::sensitivity::{self, PointResult, SETS};
use crate::sweep;

/// Arguments of `sensitivity`.
#[derive(Debug, clap::Args)]
pub struct SensitivityArgs {
    /// Sweep directories (`sim experiment --vary ... --out DIR`) over the same points, e.g.
    /// one of heuristic runs and one of NE runs; a point's runs are those of all of them.
    #[arg(required = true, num_args = 1..)]
    dirs: Vec<PathBuf>,
    /// Directory for sensitivity.md, tables/ and plots/.
    #[arg(long)]
    out: PathBuf,
    /// An experiment directory (not a sweep) whose runs join every point, repeatable: e.g.
    /// random search run once beside a sweep of NE readings that do not touch it, so that
    /// every point's learning verdict is paired with it by seed.
    #[arg(long, value_name = "EXPERIMENT_DIR")]
    baseline: Vec<PathBuf>,
    /// C3's equivalence margin (TOST), as a fraction of the specialized heuristic's mean.
    #[arg(long, default_value_t = 0.1, value_parser = super::report::margin)]
    equivalence_margin: f64,
}

/// One column per varied key: each row's point's value.
fn key_columns(keys: &[String], rows: &[&PointResult]) -> Vec<Column> {
    keys.iter()
        .enumerate()
        .map(|(i, key)| {
            Column::new(
                key.as_str().into(),
                rows.iter().map(|p| p.values[i].clone()).collect::<Vec<_>>(),
            )
        })
        .collect()
}

/// One row per (point, result set).
fn points_frame(keys: &[String], points: &[PointResult]) -> anyhow::Result<DataFrame> {
    let rows: Vec<(&PointResult, usize)> = points
        .iter()
        .flat_map(|p| {
            (0..SETS.len())
                .filter(|&k| p.sets[k].is_some())
                .map(move |k| (p, k))
        })
        .collect();
    let mut cols = key_columns(keys, &rows.iter().map(|(p, _)| *p).collect::<Vec<_>>());
    let set = |f: &dyn Fn(&sensitivity::SetSummary) -> Option<f64>| -> Vec<Option<f64>> {
        rows.iter()
            .map(|(p, k)| p.sets[*k].as_ref().and_then(f))
            .collect()
    };
    cols.push(Column::new(
        "set".into(),
        rows.iter().map(|(_, k)| SETS[*k]).collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "runs".into(),
        rows.iter()
            .map(|(p, k)| p.sets[*k].map_or(0, |s| s.runs as u64))
            .collect::<Vec<_>>(),
    ));
    cols.push(Column::new("mean_rrvg".into(), set(&|s| Some(s.mean))));
    cols.push(Column::new(
        "sd_rrvg".into(),
        set(&|s| s.sd.is_finite().then_some(s.sd)),
    ));
    cols.push(Column::new("supply_fraction".into(), set(&|s| s.supply)));
    Ok(DataFrame::new(rows.len(), cols)?)
}

/// One row per (point, claim).
fn verdicts_frame(keys: &[String], points: &[PointResult]) -> anyhow::Result<DataFrame> {
    let rows: Vec<(&PointResult, usize)> = points
        .iter()
        .flat_map(|p| (0..p.claims.len()).map(move |c| (p, c)))
        .collect();
    let mut cols = key_columns(keys, &rows.iter().map(|(p, _)| *p).collect::<Vec<_>>());
    let num = |f: &dyn Fn(&crate::claims::ClaimResult) -> Option<f64>| -> Vec<Option<f64>> {
        rows.iter().map(|(p, c)| f(&p.claims[*c])).collect()
    };
    cols.push(Column::new(
        "claim".into(),
        rows.iter()
            .map(|(p, c)| p.claims[*c].id)
            .collect::<Vec<_>>(),
    ));
    cols.push(Column::new(
        "verdict".into(),
        rows.iter()
            .map(|(p, c)| p.claims[*c].verdict.word())
            .collect::<Vec<_>>(),
    ));
    cols.push(Column::new("d_z".into(), num(&|c| c.effect.map(|e| e.d_z))));
    cols.push(Column::new(
        "d_z_low_90".into(),
        num(&|c| c.effect.map(|e| e.d_z_interval.0)),
    ));
    cols.push(Column::new(
        "d_z_high_90".into(),
        num(&|c| c.effect.map(|e| e.d_z_interval.1)),
    ));
    cols.push(Column::new("p_value".into(), num(&|c| c.p_value)));
    Ok(DataFrame::new(rows.len(), cols)?)
}

/// A file-name part from settings: `discovery=algorithm`, joined by `__`.
fn file_part(settings: &[String]) -> String {
    settings
        .iter()
        .map(|kv| {
            let (key, value) = kv.split_once('=').unwrap_or((kv.as_str(), ""));
            let short = key.rsplit('.').next().unwrap_or(key);
            format!("{short}={value}")
                .chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || "=._-".contains(c) {
                        c
                    } else {
                        '-'
                    }
                })
                .collect::<String>()
        })
        .collect::<Vec<_>>()
        .join("__")
}

/// Mean RRVG and supply fraction against each varied key (one line per result set; one
/// plot per combination of the other keys' values), and the verdict map. Returns the
/// plots' file names.
fn plots(
    dir: &std::path::Path,
    vary: &[sweep::Varied],
    points: &[PointResult],
) -> anyhow::Result<Vec<String>> {
    let mut names = Vec::new();
    for (k, v) in vary.iter().enumerate() {
        let short = v.key.rsplit('.').next().unwrap_or(&v.key);
        for (rest, along) in sensitivity::along_key(points, k) {
            let labels: Vec<String> = along.iter().map(|p| p.values[k].clone()).collect();
            let at = if rest.is_empty() {
                String::new()
            } else {
                format!(" ({})", rest.join(", "))
            };
            let suffix = if rest.is_empty() {
                String::new()
            } else {
                format!("__{}", file_part(&rest))
            };
            for (what, y_desc, pick) in [
                (
                    "rrvg",
                    "mean test RRVG (+-1 sd)",
                    (|s: &sensitivity::SetSummary| (s.mean, s.sd)) as fn(&_) -> (f64, f64),
                ),
                ("supply", "supply fraction (RRVG / valued rocks)", |s| {
                    (s.supply.unwrap_or(f64::NAN), f64::NAN)
                }),
            ] {
                let series: Vec<Series> = SETS
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| along.iter().any(|p| p.sets[*j].is_some()))
                    .map(|(j, name)| Series {
                        name: (*name).to_owned(),
                        points: along
                            .iter()
                            .enumerate()
                            .filter_map(|(x, p)| {
                                p.sets[j].as_ref().map(|s| {
                                    let (y, sd) = pick(s);
                                    (x as f64, y, sd)
                                })
                            })
                            .collect(),
                    })
                    .collect();
                let name = format!("{what}_vs_{short}{suffix}.svg");
                category_chart(
                    &dir.join(&name),
                    &format!(
                        "{} against {}{at}",
                        if what == "rrvg" {
                            "Mean RRVG"
                        } else {
                            "Supply fraction"
                        },
                        v.key
                    ),
                    &v.key,
                    &labels,
                    y_desc,
                    &series,
                )?;
                names.push(name);
            }
        }
    }
    let claims: Vec<String> = points
        .first()
        .map(|p| p.claims.iter().map(|c| c.id.to_owned()).collect())
        .unwrap_or_default();
    let headings: Vec<Vec<String>> = points.iter().map(|p| p.values.clone()).collect();
    let verdicts: Vec<Vec<String>> = (0..claims.len())
        .map(|c| {
            points
                .iter()
                .map(|p| p.claims[c].verdict.word().to_owned())
                .collect()
        })
        .collect();
    verdict_map(
        &dir.join("verdicts.svg"),
        "Verdicts of the paper's claims at each point",
        &claims,
        &headings,
        &verdicts,
    )?;
    names.push("verdicts.svg".to_owned());
    Ok(names)
}

/// Writes the sensitivity analysis of the sweep(s) in `dirs`.
pub fn run(args: &SensitivityArgs) -> anyhow::Result<ExitCode> {
    let options = Options {
        equivalence_margin: args.equivalence_margin,
    };
    for d in &args.dirs {
        if !d.is_dir() {
            return Err(UsageError(format!("{}: no such directory", d.display())).into());
        }
    }
    for (k, d) in args.dirs.iter().enumerate() {
        let canon = |p: &PathBuf| std::fs::canonicalize(p).unwrap_or_else(|_| p.clone());
        if args.dirs[..k].iter().any(|e| canon(e) == canon(d)) {
            return Err(UsageError(format!(
                "{}: given twice; each sweep directory once",
                d.display()
            ))
            .into());
        }
    }
    let manifest = sweep::same_points(&args.dirs).map_err(|e| UsageError(e.to_string()))?;
    let mut problems = 0usize;
    let mut baseline_rows = Vec::new();
    let mut baseline_expected = Some(0usize);
    for d in &args.baseline {
        if !d.join("experiment.toml").is_file() {
            return Err(UsageError(format!(
                "--baseline {}: not an experiment directory (no experiment.toml)",
                d.display()
            ))
            .into());
        }
        let (rows, bad) = read_rows(std::slice::from_ref(d), None)?;
        problems += bad;
        baseline_rows.extend(rows);
        baseline_expected = baseline_expected
            .zip(sweep::expected_runs(d))
            .map(|(a, b)| a + b);
    }
    let mut points = Vec::new();
    for p in &manifest.points {
        let dirs: Vec<PathBuf> = args
            .dirs
            .iter()
            .map(|d| d.join(&p.dir))
            .filter(|d| d.is_dir())
            .collect();
        let expected: Option<usize> = args
            .dirs
            .iter()
            .map(|d| sweep::expected_runs(&d.join(&p.dir)))
            .chain(std::iter::once(baseline_expected))
            .sum();
        let has_runs = dirs.iter().any(|d| {
            std::fs::read_dir(d).is_ok_and(|mut it| {
                it.any(|e| e.is_ok_and(|e| e.file_name().to_string_lossy().contains(".mcap")))
            })
        });
        let (mut rows, bad) = if has_runs {
            read_rows(&dirs, None)?
        } else {
            eprintln!("warning: point {}: no runs yet", p.settings.join(" "));
            (Vec::new(), 1)
        };
        rows.extend(baseline_rows.iter().cloned());
        problems += bad;
        let result = sensitivity::point(
            &p.settings,
            &rows,
            options,
            expected.unwrap_or(usize::MAX),
            bad == 0 && expected.is_some(),
        );
        if !result.complete {
            eprintln!(
                "warning: point {}: {} of {} runs (its figures are partial)",
                p.settings.join(" "),
                result.runs,
                expected.map_or("?".to_owned(), |n| n.to_string())
            );
        }
        points.push(result);
    }
    let out = &args.out;
    for sub in ["tables", "plots"] {
        std::fs::create_dir_all(out.join(sub))
            .map_err(|e| UsageError(format!("--out {}: {e}", out.display())))?;
    }
    let keys: Vec<String> = manifest.vary.iter().map(|v| v.key.clone()).collect();
    write_table(
        &out.join("tables"),
        "points",
        &mut points_frame(&keys, &points)?,
    )?;
    write_table(
        &out.join("tables"),
        "verdicts",
        &mut verdicts_frame(&keys, &points)?,
    )?;
    let plot_names = plots(&out.join("plots"), &manifest.vary, &points)?;
    let sources: Vec<String> = args
        .dirs
        .iter()
        .map(|d| d.display().to_string())
        .chain(
            args.baseline
                .iter()
                .map(|d| format!("{} (baseline: joins every point)", d.display())),
        )
        .collect();
    let mut md = sensitivity::markdown(&manifest.vary, &points, &sources);
    md.push_str("\n## Plots\n\n");
    for name in &plot_names {
        let _ = write!(md, "![{name}](plots/{name})\n\n");
    }
    std::fs::write(out.join("sensitivity.md"), md)?;
    redrock_schemas::outln!("{}", out.join("sensitivity.md").display())?;
    let incomplete = points.iter().any(|p| !p.complete);
    Ok(if incomplete || problems > 0 {
        ExitCode::from(Exit::Partial)
    } else {
        ExitCode::SUCCESS
    })
}
