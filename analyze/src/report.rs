//! The report: the paper's Tables 7-10 recomputed from stored runs beside the paper's own
//! figures, and every claim of `shared/spec/paper-claims.md` tested on this data.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use polars::prelude::{ParquetWriter, SerWriter};

use crate::claims::{self, ClaimResult, Options, ResultSets};
use crate::error::UsageError;
use crate::runs::{Row, frame};
use crate::stats;

/// The paper's Tables 7, 8 and 9 (`shared/spec/paper-results.csv`, copied as data).
pub const PAPER_RESULTS: &str = include_str!("../data/paper-results.csv");

/// A paper figure: (table, structure, series) -> (mean, sd, best group).
type Paper = BTreeMap<(String, u32, String), (Option<f64>, Option<f64>, String)>;

fn paper() -> Paper {
    let mut out = BTreeMap::new();
    for line in PAPER_RESULTS
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() < 6 {
            continue;
        }
        let num = |s: &str| s.trim().parse::<f64>().ok();
        if let Ok(s) = f[1].trim().parse::<u32>() {
            out.insert(
                (f[0].to_owned(), s, f[2].to_owned()),
                (num(f[3]), num(f[4]), f[5].trim().to_owned()),
            );
        }
    }
    out
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let m = stats::mean(v);
    let sd = if v.len() > 1 {
        stats::variance(v).sqrt()
    } else {
        f64::NAN
    };
    (m, sd)
}

fn fmt_ms(v: &[f64]) -> String {
    if v.is_empty() {
        return "-".to_owned();
    }
    let (m, sd) = mean_sd(v);
    if sd.is_nan() {
        format!("{m:.0}")
    } else {
        format!("{m:.0} ({sd:.0})")
    }
}

/// What the supply columns mean, before the tables that have them.
const SUPPLY_NOTE: &str = "\"Of supply\" is the mean share of the valued rocks on the test \
    world's base that the runs gathered (RRVG / valued rocks); \"evaluated\" the mean share \
    that they evaluated, delivered or not (the gap between the two is data stranded away \
    from the lander, not rocks left to find). Where two sets both deliver 90%, or both \
    evaluate 90%, the task is used up and a claim comparing them is **at the ceiling**: no \
    test can separate them.\n\n";

/// The mean supply fraction of runs, or "-" when any run's supply is unknown.
pub(crate) fn fmt_supply(fractions: &[Option<f64>]) -> String {
    let known: Option<Vec<f64>> = fractions.iter().copied().collect();
    match known {
        Some(v) if !v.is_empty() => format!("{:.2}", stats::mean(&v)),
        _ => "-".to_owned(),
    }
}

fn fmt_paper(p: Option<&(Option<f64>, Option<f64>, String)>) -> String {
    match p {
        Some((Some(m), Some(sd), _)) => format!("{m:.0} ({sd:.0})"),
        Some((_, _, g)) if !g.is_empty() => g.clone(),
        _ => "-".to_owned(),
    }
}

/// The configuration section: the credit mode and every setting that differs from the
/// defaults. All rows of one experiment share one configuration (that is what the
/// experiment id hashes), so the first row speaks for all.
fn config_section(rows: &[Row]) -> String {
    let mut md = String::from(
        "## Configuration

",
    );
    let Some(first) = rows.first() else {
        md.push_str(
            "No runs.

",
        );
        return md;
    };
    let text = &first.config_toml;
    let setting = |section, key| crate::config_diff::setting(text, section, key);
    let mode = setting("credit", "mode").unwrap_or_else(|| "not recorded".into());
    // Logs written before the reading was a setting ran the split reading.
    let discovery = setting("model", "discovery")
        .unwrap_or_else(|| "activities (not recorded: a build before the setting)".into());
    let _ = writeln!(
        md,
        "Experiment `{}`. Credit mode: `{mode}` (how a delivered rock's value is credited \
         to the agents that found, evaluated and carried it). Discovery reading \
         (`model.discovery`): `{discovery}` (`algorithm`: the section 8.2 loop as written, \
         evaluation data sent at the top of every iteration and a detection committing its \
         detector to evaluate the closest rock it saw; `activities`: detection, evaluation \
         and communication as independent one-iteration activities). See docs/model.md.\n",
        first.experiment
    );
    md.push_str(&evaluation_budget(text, rows));
    match crate::config_diff::differences(text) {
        Err(e) => {
            let _ = writeln!(md, "The configuration could not be compared: {e}.\n");
        }
        Ok(diffs) if diffs.is_empty() => {
            md.push_str(
                "Every setting is the default (`redrock-sim config`: the paper's values, the \
                 interpretations of docs/model.md, and the four values calibrated on the \
                 paper's Tables 7-8 in docs/calibration.md).\n\n",
            );
        }
        Ok(diffs) => {
            let _ = writeln!(
                md,
                "{} settings differ from the defaults (`redrock-sim config`: the paper's \
                 values, the interpretations of docs/model.md and four values calibrated on \
                 Tables 7-8, docs/calibration.md):\n\n\
                 | setting | this experiment | default |\n|---|---|---|",
                diffs.len()
            );
            let show = |v: &Option<String>| {
                v.as_deref()
                    .map_or_else(|| "(not set)".to_owned(), |v| format!("`{v}`"))
            };
            for d in &diffs {
                let _ = writeln!(
                    md,
                    "| `{}` | {} | {} |",
                    d.key,
                    show(&d.value),
                    show(&d.default)
                );
            }
            md.push('\n');
        }
    }
    md
}

/// How often each genotype is tested per generation, per NE method in the rows (Table 1:
/// 50 epochs test a CONE neuron 5 times and a conventional genotype 50 times).
fn evaluation_budget(config_toml: &str, rows: &[Row]) -> String {
    let Ok(value) = toml::from_str::<toml::Value>(config_toml) else {
        return String::new();
    };
    let int = |section: &str, key: &str| {
        value
            .get(section)
            .and_then(|s| s.get(key))
            .and_then(toml::Value::as_integer)
            .and_then(|v| u32::try_from(v).ok())
            .filter(|&v| v > 0)
    };
    let (Some(epochs), Some(population), Some(explorers)) = (
        int("evolution", "epochs"),
        int("evolution", "population"),
        int("agents", "explorers"),
    ) else {
        return String::new();
    };
    let has = |m: &str| rows.iter().any(|r| r.method == m);
    let mut lines = Vec::new();
    if has("conventional") {
        let tests = f64::from(epochs) * f64::from(explorers) / f64::from(population);
        lines.push(format!(
            "conventional NE: each of {population} genotypes (whole controllers) is tested \
             {tests:.1} times ({epochs} epochs x {explorers} agents; the paper: 50)"
        ));
    }
    if has("cone") {
        let per_slot = f64::from(population) / 10.0;
        lines.push(format!(
            "CONE: each neuron is tested {:.1} times ({epochs} epochs over {per_slot:.0} \
             neurons per hidden slot; the paper: 5)",
            f64::from(epochs) / per_slot
        ));
    }
    if lines.is_empty() {
        return String::new();
    }
    format!(
        "Evaluation budget per generation: {}.\n\n",
        lines.join("; ")
    )
}

/// The result sets the claims are tested on, from the runs with a test simulation.
#[must_use]
pub fn result_sets(rows: &[Row]) -> ResultSets {
    type BySet = BTreeMap<u32, Vec<f64>>;
    let team = |r: &Row, rrvg: f64| claims::Team {
        structure: r.structure,
        rrvg,
        caste: r.caste.clone(),
    };
    let mut sets = ResultSets::default();
    for r in rows {
        let Some(rrvg) = r.rrvg.map(f64::from) else {
            continue;
        };
        let push = |m: &mut BySet, supply: &mut BySet, evaluated: &mut BySet| {
            m.entry(r.structure).or_default().push(rrvg);
            if let Some(f) = r.supply_fraction {
                supply.entry(r.structure).or_default().push(f);
            }
            if let Some(f) = r.evaluated_fraction {
                evaluated.entry(r.structure).or_default().push(f);
            }
        };
        let (supply, evaluated) = (&mut sets.supply, &mut sets.evaluated);
        match (r.method.as_str(), r.specialized_group) {
            ("heuristic", Some(true)) => push(
                &mut sets.specialized,
                &mut supply.specialized,
                &mut evaluated.specialized,
            ),
            ("heuristic", Some(false)) => push(
                &mut sets.non_specialized,
                &mut supply.non_specialized,
                &mut evaluated.non_specialized,
            ),
            ("conventional", _) => {
                push(
                    &mut sets.conventional,
                    &mut supply.conventional,
                    &mut evaluated.conventional,
                );
                sets.conventional_teams.push(team(r, rrvg));
            }
            ("cone", _) => {
                push(&mut sets.cone, &mut supply.cone, &mut evaluated.cone);
                sets.cone_teams.push(team(r, rrvg));
            }
            _ => {}
        }
        if r.method == "heuristic" {
            sets.groups
                .entry(r.structure)
                .or_default()
                .entry(r.group.clone())
                .or_default()
                .push(rrvg);
        }
    }
    sets
}

/// Builds `report.md` from the rows of one experiment.
#[must_use]
pub fn render(rows: &[Row], options: Options) -> (String, Vec<ClaimResult>) {
    let paper = paper();
    let done: Vec<&Row> = rows.iter().filter(|r| r.rrvg.is_some()).collect();
    let structures: Vec<u32> = {
        let mut s: Vec<u32> = done.iter().map(|r| r.structure).collect();
        s.sort_unstable();
        s.dedup();
        s
    };
    let rrvg = |pred: &dyn Fn(&Row) -> bool, s: u32| -> Vec<f64> {
        done.iter()
            .filter(|r| r.structure == s && pred(r))
            .map(|r| f64::from(r.rrvg.unwrap_or(0)))
            .collect()
    };
    let supply = |pred: &dyn Fn(&Row) -> bool, s: u32| -> Vec<Option<f64>> {
        done.iter()
            .filter(|r| r.structure == s && pred(r))
            .map(|r| r.supply_fraction)
            .collect()
    };
    let evaluated = |pred: &dyn Fn(&Row) -> bool, s: u32| -> Vec<Option<f64>> {
        done.iter()
            .filter(|r| r.structure == s && pred(r))
            .map(|r| r.evaluated_fraction)
            .collect()
    };
    let heuristic = |r: &Row| r.method == "heuristic";
    let spec = |r: &Row| heuristic(r) && r.specialized_group == Some(true);
    let nonspec = |r: &Row| heuristic(r) && r.specialized_group == Some(false);
    let conventional = |r: &Row| r.method == "conventional";
    let collective = |r: &Row| r.method == "cone";
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# redrock report\n\n{} runs with a test simulation ({} files read).\n",
        done.len(),
        rows.len()
    );
    let _ = writeln!(
        md,
        "Heuristic group types are classified by the > 50% rule of section 1.2, applied to \
         the agent types each run records in `/run`: that calls group I (1/5, 2/5, 2/5) \
         non-specialized, where the paper lists it as specialized; all other labels agree.\n"
    );
    md.push_str(&config_section(rows));
    // Table 7.
    let _ = writeln!(
        md,
        "{SUPPLY_NOTE}## Table 7: best heuristic group type per structure\n\n| structure | best here | mean RRVG | of supply | paper |\n|---|---|---|---|---|"
    );
    for &s in &structures {
        let mut by_group: BTreeMap<&str, (Vec<f64>, Vec<Option<f64>>)> = BTreeMap::new();
        for r in done.iter().filter(|r| r.structure == s && heuristic(r)) {
            let g = by_group.entry(r.group.as_str()).or_default();
            g.0.push(f64::from(r.rrvg.unwrap_or(0)));
            g.1.push(r.supply_fraction);
        }
        let best = by_group
            .iter()
            .map(|(g, (v, f))| (*g, stats::mean(v), f))
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(a.0)));
        let p = paper.get(&("table7".to_owned(), s, "heuristic_best".to_owned()));
        if let Some((g, m, f)) = best {
            let _ = writeln!(
                md,
                "| {s} | {g} | {m:.0} | {} | {} |",
                fmt_supply(f),
                fmt_paper(p)
            );
        }
    }
    // Table 8 and 9.
    let _ = writeln!(
        md,
        "\n## Tables 8 and 9: mean RRVG (sd) per structure\n\n| structure | specialized | of supply | evaluated | paper | non-specialized | of supply | evaluated | paper | conventional NE | of supply | evaluated | paper | CONE | of supply | evaluated | paper |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for &s in &structures {
        type Set<'a> = (&'a dyn Fn(&Row) -> bool, &'a str, &'a str);
        let sets: [Set; 4] = [
            (&spec, "table8", "heuristic_specialized"),
            (&nonspec, "table8", "heuristic_nonspecialized"),
            (&conventional, "table9", "conventional_ne"),
            (&collective, "table9", "cone"),
        ];
        let _ = write!(md, "| {s} |");
        for (pred, table, series) in sets {
            let _ = write!(
                md,
                " {} | {} | {} | {} |",
                fmt_ms(&rrvg(pred, s)),
                fmt_supply(&supply(pred, s)),
                fmt_supply(&evaluated(pred, s)),
                fmt_paper(paper.get(&(table.to_owned(), s, series.to_owned())))
            );
        }
        md.push('\n');
    }
    md.push_str(&baselines_table(&done, &structures));
    // Table 10.
    let _ = writeln!(
        md,
        "\n## Table 10: composition of each NE method's best run\n\n| method | detectors | evaluators | communicators | unspecialized | caste | structure | RRVG |\n|---|---|---|---|---|---|---|---|"
    );
    for method in ["conventional", "cone"] {
        if let Some(r) = done
            .iter()
            .filter(|r| r.method == method)
            .max_by_key(|r| r.rrvg)
        {
            let f = |v: Option<f64>| v.map_or("-".to_owned(), |x| format!("{x:.2}"));
            let _ = writeln!(
                md,
                "| {method} | {} | {} | {} | {} | {} | {} | {} |",
                f(r.detectors),
                f(r.evaluators),
                f(r.communicators),
                f(r.unspecialized),
                r.caste.as_deref().unwrap_or("none"),
                r.structure,
                r.rrvg.unwrap_or(0)
            );
        }
    }
    let _ = writeln!(
        md,
        "| paper: conventional | 0.37 | 0.36 | 0.15 | 0.12 | none | 4 | 3988 |\n| paper: CONE | 0.52 | 0.25 | 0.22 | 0.01 | detector | 7 | 4907 |"
    );
    let _ = writeln!(
        md,
        "\n## Plots\n\n![RRVG by structure](plots/rrvg_by_structure.svg)\n\n\
         ![Deployed RRVG per generation](plots/evolution_deployed_rrvg.svg)\n\n\
         ![Fitness per generation](plots/evolution_fitness.svg)\n\n\
         ![Test RRVG per generation](plots/evolution_test_rrvg.svg)\n\n\
         ![CONE roles](plots/roles_cone.svg)\n\n![Conventional NE roles](plots/roles_conventional.svg)\n\n\
         ![CONE FOV](plots/fov_cone.svg)\n\n![Conventional NE FOV](plots/fov_conventional.svg)"
    );
    md.push_str(&learning::learning_curves(rows));
    md.push_str(&learning::population_plots(rows));
    md.push_str(&learning::learning_verdicts(&crate::baselines::verdicts(
        rows,
    )));
    let claims = claims::evaluate(&result_sets(rows), options);
    md.push_str(&claims_section(&claims, options));
    (md, claims)
}

/// The baselines per structure: each NE method's random teams (drawn from its runs' random
/// initial populations before selection) and random search's final teams, with their
/// delivered and evaluated shares. Empty when no run has a baseline.
fn baselines_table(done: &[&Row], structures: &[u32]) -> String {
    let random_team = |method: &str, s: u32| -> (Vec<f64>, Vec<Option<f64>>, Vec<Option<f64>>) {
        let runs: Vec<&&Row> = done
            .iter()
            .filter(|r| r.method == method && r.structure == s && r.random_team_rrvg.is_some())
            .collect();
        (
            runs.iter()
                .filter_map(|r| r.random_team_rrvg.map(f64::from))
                .collect(),
            runs.iter()
                .map(|r| crate::runs::supply_fraction(r.random_team_rrvg, r.valued_rocks))
                .collect(),
            runs.iter()
                .map(|r| r.random_team_evaluated_fraction)
                .collect(),
        )
    };
    let search = |s: u32| -> (Vec<f64>, Vec<Option<f64>>, Vec<Option<f64>>) {
        let runs: Vec<&&Row> = done
            .iter()
            .filter(|r| r.method == "random-search" && r.structure == s)
            .collect();
        (
            runs.iter().filter_map(|r| r.rrvg.map(f64::from)).collect(),
            runs.iter().map(|r| r.supply_fraction).collect(),
            runs.iter().map(|r| r.evaluated_fraction).collect(),
        )
    };
    let any = done
        .iter()
        .any(|r| r.random_team_rrvg.is_some() || r.method == "random-search");
    if !any {
        return String::new();
    }
    let mut md = String::from(
        "\n## Baselines: what no selection made\n\nThe random team of each NE run is drawn \
         from its whole random initial population before any selection and tested on the \
         run's test world; random search runs conventional NE's budget with fresh random \
         genotypes every generation and deploys the fittest seen (docs/model.md). Mean test \
         RRVG (sd), delivered and evaluated shares of the supply.\n\n\
         | structure | random team (conventional NE's) | of supply | evaluated | random team (CONE's) | of supply | evaluated | random search | of supply | evaluated |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for &s in structures {
        let _ = write!(md, "| {s} |");
        for (v, f, e) in [
            random_team("conventional", s),
            random_team("cone", s),
            search(s),
        ] {
            let _ = write!(
                md,
                " {} | {} | {} |",
                fmt_ms(&v),
                fmt_supply(&f),
                fmt_supply(&e)
            );
        }
        md.push('\n');
    }
    md
}

pub(crate) fn fmt_p(p: f64) -> String {
    if p < 1e-3 {
        format!("{p:.1e}")
    } else {
        format!("{p:.3}")
    }
}

fn fmt_structures(s: &[u32]) -> String {
    if s.is_empty() {
        return "none".to_owned();
    }
    let list: Vec<String> = s.iter().map(u32::to_string).collect();
    format!("{} ({})", list.join(", "), s.len())
}

/// The claims: a summary table, what each design can decide and detect, then each claim
/// with every test and the run-level table.
fn claims_section(claims: &[ClaimResult], options: Options) -> String {
    let mut md = format!(
        "\n## The paper's claims on this data\n\n\
         Each claim is tested on the per-structure mean RRVG of each result set, over the \
         structures both sets have, paired by structure (alpha {alpha}). A directional claim \
         **holds** when the one-sided paired t-test in its direction is significant, is \
         **contradicted** when the one in the other direction is, and is otherwise **not \
         shown**. When every per-structure difference is the same the paired t is undefined \
         (no spread), and the Wilcoxon signed-rank test, which needs only the differences' \
         signs, decides instead; the claim's reason and the table name the test that decided. \
         **Cannot be decided with this design** when the experiment's structures or runs per \
         cell cannot reach one of the claim's decisive verdicts whatever the data (the \
         reason says what it would need; the table below gives each claim's smallest \
         design); **not enough data** when the data leave nothing to test; **at the ceiling** \
         when both sets gather 90% or more of the valued rocks on average, or both evaluate \
         90% or more of them (the task is used up: no test can separate them; its p and \
         effect are still shown). C3 (\"no better than\") holds when conventional NE is \
         significantly worse, or equivalent within +-{margin:.0}% of the specialized \
         heuristic's mean (paired TOST). C4 asks whether the paper's best group gathers \
         significantly less than any other group run at the structure (one-sided Mann-Whitney \
         U on the runs, Holm-corrected over those alternatives, 26 in the full grid, and \
         across the structures: choosing the best group and testing it on the same runs would \
         favour \"contradicted\"). C5 and C6 are decided on the runs at the structure they \
         name by the one-sided exact binomial test against one half (holds: most runs show \
         the caste; contradicted: fewer than half do), the 90% exact interval beside it (the \
         interval the one-sided tests at 0.05 read); the best run, the paper's illustration, \
         is reported beside. The effect of a paired claim is Cohen's d_z of the per-structure \
         differences (mean over sd, claim direction first) with its 90% interval, by \
         inverting the noncentral t: it excludes 0 on one side exactly when the one-sided \
         paired t on that side is significant, and it is the interval the TOST reads. The \
         paper's own test (independent t on the per-structure means) is reported beside, \
         labelled \"as in the paper\".\n\n\
         | claim | the paper | verdict here | deciding test | deciding p | d_z [90% CI] |\n|---|---|---|---|---|---|\n",
        alpha = claims::ALPHA,
        margin = 100.0 * options.equivalence_margin
    );
    for c in claims {
        let _ = writeln!(
            md,
            "| {}: {} | {} | **{}** | {} | {} | {} |",
            c.id,
            c.statement,
            c.paper,
            c.verdict,
            c.decided_by.as_deref().unwrap_or("-"),
            c.p_value.map_or("-".to_owned(), fmt_p),
            c.effect.map_or("-".to_owned(), |e| format!(
                "{:.2} [{:.2}, {:.2}]",
                e.d_z, e.d_z_interval.0, e.d_z_interval.1
            ))
        );
    }
    md.push_str(
        "\n### What this design can decide and detect\n\nThe smallest design that can reach \
         each claim's decisive verdicts, whether this experiment's does, and what its tests \
         detect with 80% power at alpha 0.05 (one-sided): for the paired claims the smallest \
         d_z of the per-structure differences (and what that is in RRVG at the spread \
         observed here), for C5 and C6 the smallest share of runs showing the caste. C4's \
         rank tests over 26 alternatives and C7's normality tests have no closed form: their \
         row gives the design's reach only.\n\n\
         | claim | smallest design that can decide it | this design | detects with 80% power |\n|---|---|---|---|\n",
    );
    for c in claims {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} |",
            c.id,
            c.needs,
            if c.verdict == claims::Verdict::CannotDecide {
                "cannot decide it"
            } else {
                "can decide it"
            },
            c.power.map_or("-".to_owned(), |p| p.to_string())
        );
    }
    for c in claims {
        let _ = writeln!(
            md,
            "\n### {}: {}\n\n**{}**: {}.\n\nThe paper: {}. Structures in the test: {}.",
            c.id,
            c.statement,
            c.verdict,
            c.reason,
            c.paper,
            fmt_structures(&c.structures)
        );
        if !c.tests.is_empty() {
            md.push_str("\n| test | statistic | p |\n|---|---|---|\n");
            for t in &c.tests {
                let _ = writeln!(
                    md,
                    "| {} | {:.3} | {} |",
                    t.name,
                    t.statistic,
                    fmt_p(t.p_value)
                );
            }
        }
        if !c.per_structure.is_empty() {
            md.push_str(if c.id == "C4" {
                "\nRun-level evidence where the paper's group is not the best here: the other \
                 group that gathers the most significantly more (Mann-Whitney U on the runs, \
                 one-sided), its p, and p adjusted over every other group at the structure and \
                 then across every structure with the paper's group (Holm).\n\n\
                 | structure | runs | mean RRVG (that group vs the paper's) | U | p | p (Holm) |\n|---|---|---|---|---|---|\n"
            } else {
                "\nRun-level evidence: per structure, Mann-Whitney U on the runs (one-sided, in \
                 the claim's direction), Holm-corrected across the structures listed.\n\n\
                 | structure | runs | mean RRVG | U | p | p (Holm) |\n|---|---|---|---|---|---|\n"
            });
            for r in &c.per_structure {
                let _ = writeln!(
                    md,
                    "| {} | {} vs {} | {:.0} vs {:.0} | {:.1} | {} | {} |",
                    r.structure,
                    r.runs.0,
                    r.runs.1,
                    r.means.0,
                    r.means.1,
                    r.u,
                    fmt_p(r.p_value),
                    fmt_p(r.p_holm)
                );
            }
        }
    }
    md
}

/// Writes `DIR/report.md`, `tables/runs.{csv,parquet}` and `plots/` for the runs of one
/// experiment.
fn write_report(dir: &Path, rows: &[Row], options: Options) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir.join("tables"))
        .map_err(|e| UsageError(format!("--out {}: {e}", dir.display())))?;
    let (md, _) = crate::report::render(rows, options);
    std::fs::write(dir.join("report.md"), md)?;
    let mut df = frame(rows)?;
    let mut csv = std::fs::File::create(dir.join("tables/runs.csv"))?;
    polars::prelude::CsvWriter::new(&mut csv)
        .include_header(true)
        .finish(&mut df)?;
    ParquetWriter::new(std::fs::File::create(dir.join("tables/runs.parquet"))?).finish(&mut df)?;
    std::fs::create_dir_all(dir.join("plots"))?;
    crate::report::plots(&dir.join("plots"), rows)?;
    Ok(())
}

/// Writes one report per experiment in `rows` (runs of different configs are never
/// averaged together): into `out` when there is one, else into `out/experiment-ID/`.
/// Returns the `report.md` paths written.
///
/// # Errors
/// A [`UsageError`] when `out` cannot be created; write and plot errors otherwise.
pub fn write_reports(out: &Path, rows: Vec<Row>, options: Options) -> anyhow::Result<Vec<PathBuf>> {
    let mut by_experiment: BTreeMap<String, Vec<Row>> = BTreeMap::new();
    for r in rows {
        by_experiment
            .entry(r.experiment.clone())
            .or_default()
            .push(r);
    }
    let mut written = Vec::new();
    if let [(_, rows)] = &by_experiment.iter().collect::<Vec<_>>()[..] {
        write_report(out, rows, options)?;
        written.push(out.join("report.md"));
    } else {
        for (id, rows) in &by_experiment {
            let dir = out.join(format!("experiment-{id}"));
            write_report(&dir, rows, options)?;
            written.push(dir.join("report.md"));
        }
    }
    Ok(written)
}

mod charts;
mod learning;
#[cfg(test)]
mod tests;

pub use charts::plots;
