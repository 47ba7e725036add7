//! Experiments side by side: the same claims tested on each, so a reader sees which
//! conclusions depend on which reading of the paper's text (`redrock-analyze compare`).
//!
//! Each experiment is named by the settings in which its configuration differs from the
//! others' (for example `model.discovery=activities`), never by a hash.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use crate::claims::{self, ClaimResult, Options};
use crate::config_diff;
use crate::report;
use crate::runs::Row;
use crate::stats;

/// One experiment of a comparison.
#[derive(Debug, Clone)]
pub struct Experiment {
    /// Its name: the settings that set it apart, or its source if none do.
    pub name: String,
    /// Where its runs were read from.
    pub source: String,
    /// Its runs.
    pub rows: Vec<Row>,
    /// The claims tested on it.
    pub claims: Vec<ClaimResult>,
}

/// Names experiments by the settings whose values differ between them. `configs` are the
/// experiments' configurations (TOML); `fallback` names an experiment whose settings are
/// all shared (e.g. two seeds of one configuration).
#[must_use]
pub fn names(configs: &[&str], fallback: &[String]) -> Vec<String> {
    let flat: Vec<BTreeMap<String, String>> = configs
        .iter()
        .map(|c| config_diff::settings(c).unwrap_or_default())
        .collect();
    let keys: BTreeSet<&String> = flat.iter().flat_map(BTreeMap::keys).collect();
    let differing: Vec<&String> = keys
        .into_iter()
        .filter(|k| {
            let first = flat[0].get(*k);
            flat.iter().any(|f| f.get(*k) != first)
        })
        .collect();
    flat.iter()
        .zip(fallback)
        .map(|(f, fb)| {
            let parts: Vec<String> = differing
                .iter()
                .map(|k| {
                    let v = f.get(*k).map_or("(unset)", String::as_str);
                    format!("{k}={}", v.trim_matches('"'))
                })
                .collect();
            if parts.is_empty() {
                fb.clone()
            } else {
                parts.join(", ")
            }
        })
        .collect()
}

/// Splits runs into experiments (one per configuration), names them and tests the claims.
#[must_use]
pub fn experiments(sources: Vec<(String, Vec<Row>)>, options: Options) -> Vec<Experiment> {
    let mut groups: Vec<(String, Vec<Row>)> = Vec::new();
    for (source, rows) in sources {
        let mut by_id: BTreeMap<String, Vec<Row>> = BTreeMap::new();
        for r in rows {
            by_id.entry(r.experiment.clone()).or_default().push(r);
        }
        let several = by_id.len() > 1;
        for (id, rows) in by_id {
            let label = if several {
                format!("{source} (experiment {id})")
            } else {
                source.clone()
            };
            groups.push((label, rows));
        }
    }
    let configs: Vec<&str> = groups
        .iter()
        .map(|(_, rows)| rows.first().map_or("", |r| r.config_toml.as_str()))
        .collect();
    let labels: Vec<String> = groups.iter().map(|(l, _)| l.clone()).collect();
    let names = names(&configs, &labels);
    groups
        .into_iter()
        .zip(names)
        .map(|((source, rows), name)| {
            let claims = claims::evaluate(&report::result_sets(&rows), options);
            Experiment {
                name,
                source,
                rows,
                claims,
            }
        })
        .collect()
}

fn cell(c: &ClaimResult) -> String {
    let p = c
        .p_value
        .map_or(String::new(), |p| format!(", p = {}", fmt_p(p)));
    let g = c.effect.map_or(String::new(), |e| {
        format!(
            ", d_z = {:.2} [{:.2}, {:.2}]",
            e.d_z, e.d_z_interval.0, e.d_z_interval.1
        )
    });
    format!("**{}**{g}{p}", c.verdict)
}

fn fmt_p(p: f64) -> String {
    if p < 1e-3 {
        format!("{p:.1e}")
    } else {
        format!("{p:.3}")
    }
}

/// Best heuristic group type per structure (highest mean test RRVG), with its mean RRVG
/// and mean supply fraction.
fn best_groups(rows: &[Row]) -> BTreeMap<u32, (String, f64, String)> {
    type Runs = (Vec<f64>, Vec<Option<f64>>);
    let mut by: BTreeMap<u32, BTreeMap<&str, Runs>> = BTreeMap::new();
    for r in rows.iter().filter(|r| r.method == "heuristic") {
        if let Some(v) = r.rrvg {
            let g = by
                .entry(r.structure)
                .or_default()
                .entry(r.group.as_str())
                .or_default();
            g.0.push(f64::from(v));
            g.1.push(r.supply_fraction);
        }
    }
    by.into_iter()
        .filter_map(|(s, groups)| {
            groups
                .into_iter()
                .map(|(g, (v, f))| (g.to_owned(), stats::mean(&v), crate::report::fmt_supply(&f)))
                .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
                .map(|best| (s, best))
        })
        .collect()
}

/// Mean RRVG, mean supply fraction and mean evaluated fraction of each result set over
/// all its runs (random search last).
fn set_means(rows: &[Row]) -> Vec<String> {
    let sets: [&dyn Fn(&Row) -> bool; 5] = [
        &|r| r.method == "heuristic" && r.specialized_group == Some(true),
        &|r| r.method == "heuristic" && r.specialized_group == Some(false),
        &|r| r.method == "conventional",
        &|r| r.method == "cone",
        &|r| r.method == "random-search",
    ];
    sets.iter()
        .map(|pred| {
            let runs: Vec<&Row> = rows
                .iter()
                .filter(|r| r.rrvg.is_some() && pred(r))
                .collect();
            if runs.is_empty() {
                return "-".to_owned();
            }
            let rrvg: Vec<f64> = runs
                .iter()
                .map(|r| f64::from(r.rrvg.unwrap_or(0)))
                .collect();
            let f: Vec<Option<f64>> = runs.iter().map(|r| r.supply_fraction).collect();
            let e: Vec<Option<f64>> = runs.iter().map(|r| r.evaluated_fraction).collect();
            format!(
                "{:.0} ({}, {})",
                stats::mean(&rrvg),
                crate::report::fmt_supply(&f),
                crate::report::fmt_supply(&e)
            )
        })
        .collect()
}

/// The best run of a method: its structure, RRVG and composition.
fn best_team(rows: &[Row], method: &str) -> String {
    rows.iter()
        .filter(|r| r.method == method && r.rrvg.is_some())
        .max_by_key(|r| r.rrvg)
        .map_or("-".to_owned(), |r| {
            let f = |v: Option<f64>| v.map_or("-".to_owned(), |x| format!("{x:.2}"));
            format!(
                "{} (structure {}, RRVG {}; D {} / E {} / C {} / U {})",
                r.caste.as_deref().unwrap_or("no caste"),
                r.structure,
                r.rrvg.unwrap_or(0),
                f(r.detectors),
                f(r.evaluators),
                f(r.communicators),
                f(r.unspecialized)
            )
        })
}

/// The learning verdict of each NE method in each experiment (`crate::baselines`): the
/// verdict, and each baseline's mean against the final teams' with the deciding p.
fn learning_table(experiments: &[Experiment]) -> String {
    let all: Vec<Vec<crate::baselines::LearningResult>> = experiments
        .iter()
        .map(|e| crate::baselines::verdicts(&e.rows))
        .collect();
    if all.iter().all(Vec::is_empty) {
        return String::new();
    }
    let mut md = String::from(
        "\n## Does evolution learn? (our question, not the paper's)\n\nThe final teams \
         against their runs' random teams and the random-search runs at the same seeds, \
         paired by seed (one-sided paired t; a report's section of the same name has the \
         rule): the verdict, then final vs baseline mean test RRVG and the one-sided p that \
         the final teams are above.\n\n| experiment | method | verdict | against the random \
         team | against random search |\n|---|---|---|---|---|\n",
    );
    let against = |c: Option<&crate::baselines::Comparison>| {
        c.map_or("-".to_owned(), |c| {
            format!(
                "{:.0} vs {:.0}, p = {} ({} pairs)",
                c.means.0,
                c.means.1,
                fmt_p(c.p_greater),
                c.pairs
            )
        })
    };
    for (e, results) in experiments.iter().zip(&all) {
        for r in results {
            let _ = writeln!(
                md,
                "| `{}` | {} | **{}** | {} | {} |",
                e.name,
                if r.method == "cone" {
                    "CONE"
                } else {
                    "conventional NE"
                },
                r.verdict,
                against(r.random_team.as_ref()),
                against(r.random_search.as_ref())
            );
        }
    }
    md
}

/// `compare.md`.
#[must_use]
pub fn markdown(experiments: &[Experiment], options: Options) -> String {
    let mut md = String::from(
        "# redrock comparison\n\nThe paper's claims tested on each experiment with the same \
         tests (see a report's claims section for their definitions); the experiments are \
         named by the settings in which they differ.\n\n| experiment | read from | runs with a \
         test |\n|---|---|---|\n",
    );
    for e in experiments {
        let done = e.rows.iter().filter(|r| r.rrvg.is_some()).count();
        let _ = writeln!(md, "| `{}` | {} | {done} |", e.name, e.source);
    }
    let _ = writeln!(
        md,
        "\n## Claims\n\nVerdict, the paired effect (Cohen's d_z of the per-structure \
         differences, claim direction first, with its 90% interval: the one the one-sided \
         paired t and the TOST read) and the deciding p (alpha {}; C3's equivalence margin \
         +-{:.0}% of the specialized heuristic's mean).\n",
        claims::ALPHA,
        100.0 * options.equivalence_margin
    );
    md.push_str("| claim |");
    for e in experiments {
        let _ = write!(md, " `{}` |", e.name);
    }
    md.push_str("\n|---|");
    md.push_str(&"---|".repeat(experiments.len()));
    md.push('\n');
    let ids: Vec<&'static str> = experiments
        .first()
        .map(|e| e.claims.iter().map(|c| c.id).collect())
        .unwrap_or_default();
    for (k, id) in ids.iter().enumerate() {
        let statement = experiments[0].claims[k].statement;
        let _ = write!(md, "| {id}: {statement} |");
        for e in experiments {
            let _ = write!(md, " {} |", cell(&e.claims[k]));
        }
        md.push('\n');
    }
    md.push_str(
        "\n## Mean RRVG and supply fraction per result set\n\nMean test RRVG over all runs of \
         the set, and in brackets the mean share of the valued rocks they gathered (RRVG / \
         valued rocks on the test world's base) and the mean share they evaluated, delivered \
         or not: where two sets both reach 0.90 of either, a claim comparing them is at the \
         ceiling.\n\n| experiment | specialized | non-specialized | \
         conventional NE | CONE | random search |\n|---|---|---|---|---|---|\n",
    );
    for e in experiments {
        let _ = writeln!(md, "| `{}` | {} |", e.name, set_means(&e.rows).join(" | "));
    }
    md.push_str(&learning_table(experiments));
    md.push_str(
        "\n## Best heuristic group type per structure\n\nThe best group here, its mean RRVG \
         and its supply fraction.\n\n| structure | paper |",
    );
    for e in experiments {
        let _ = write!(md, " `{}` |", e.name);
    }
    md.push_str("\n|---|---|");
    md.push_str(&"---|".repeat(experiments.len()));
    md.push('\n');
    let best: Vec<BTreeMap<u32, (String, f64, String)>> =
        experiments.iter().map(|e| best_groups(&e.rows)).collect();
    for s in 0..10u32 {
        let _ = write!(md, "| {s} | {} |", claims::PAPER_BEST_GROUPS[s as usize]);
        for b in &best {
            let _ = write!(
                md,
                " {} |",
                b.get(&s)
                    .map_or("-".to_owned(), |(g, m, f)| format!("{g} ({m:.0}, {f})"))
            );
        }
        md.push('\n');
    }
    md.push_str("\n## Best teams' castes\n\n| experiment | best CONE run | best conventional NE run |\n|---|---|---|\n");
    for e in experiments {
        let _ = writeln!(
            md,
            "| `{}` | {} | {} |",
            e.name,
            best_team(&e.rows, "cone"),
            best_team(&e.rows, "conventional")
        );
    }
    md.push_str(
        "| paper | detector (structure 7, RRVG 4907; D 0.52 / E 0.25 / C 0.22 / U 0.01) | no \
         caste (structure 4, RRVG 3988; D 0.37 / E 0.36 / C 0.15 / U 0.12) |\n",
    );
    md.push_str("\n![Effect sizes](compare.svg)\n");
    md
}
