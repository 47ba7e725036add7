//! The report: the paper's Tables 7-10 recomputed from stored runs beside the paper's own
//! figures, and every claim of `shared/spec/paper-claims.md` tested on this data.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::commands::summary::Row;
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

fn fmt_paper(p: Option<&(Option<f64>, Option<f64>, String)>) -> String {
    match p {
        Some((Some(m), Some(sd), _)) => format!("{m:.0} ({sd:.0})"),
        Some((_, _, g)) if !g.is_empty() => g.clone(),
        _ => "-".to_owned(),
    }
}

/// A predicate selecting rows of one result set.
type RowFilter = dyn Fn(&Row) -> bool;

/// Writes the report's SVG plots into `dir`.
pub fn plots(dir: &std::path::Path, rows: &[Row]) -> anyhow::Result<()> {
    use crate::plots::{Series, mean_sd_chart};
    let done: Vec<&Row> = rows.iter().filter(|r| r.rrvg.is_some()).collect();
    let classes: [(&str, &RowFilter); 4] = [
        ("specialized heuristic", &|r| {
            r.method == "heuristic" && r.specialized_group == Some(true)
        }),
        ("non-specialized heuristic", &|r| {
            r.method == "heuristic" && r.specialized_group == Some(false)
        }),
        ("conventional NE", &|r| r.method == "conventional"),
        ("CONE", &|r| r.method == "cone"),
    ];
    let mut by_structure = Vec::new();
    for (name, pred) in classes {
        let mut points = Vec::new();
        for s in 0..10u32 {
            let v: Vec<f64> = done
                .iter()
                .filter(|r| r.structure == s && pred(r))
                .map(|r| f64::from(r.rrvg.unwrap_or(0)))
                .collect();
            if !v.is_empty() {
                let (m, sd) = mean_sd(&v);
                points.push((f64::from(s), m, sd));
            }
        }
        if !points.is_empty() {
            by_structure.push(Series {
                name: name.to_owned(),
                points,
            });
        }
    }
    mean_sd_chart(
        &dir.join("rrvg_by_structure.svg"),
        "Test-simulation RRVG by degree of structure (mean +- sd over runs)",
        "degree of structure",
        "RRVG",
        &by_structure,
        true,
    )?;
    for (file, title, y, pick) in [
        (
            "evolution_deployed_rrvg.svg",
            "Deployed team's RRVG per generation (mean, band +- sd over runs)",
            "RRVG in one epoch",
            0,
        ),
        (
            "evolution_fitness.svg",
            "Mean fitness per generation (mean, band +- sd over runs)",
            "fitness",
            1,
        ),
    ] {
        let mut series = Vec::new();
        for (name, method) in [("conventional NE", "conventional"), ("CONE", "cone")] {
            let runs: Vec<&Vec<f64>> = rows
                .iter()
                .filter(|r| r.method == method)
                .map(|r| {
                    if pick == 0 {
                        &r.deployed_rrvg
                    } else {
                        &r.fitness_mean
                    }
                })
                .filter(|v| !v.is_empty())
                .collect();
            let generations = runs.iter().map(|v| v.len()).min().unwrap_or(0);
            let points: Vec<(f64, f64, f64)> = (0..generations)
                .map(|g| {
                    let v: Vec<f64> = runs.iter().map(|r| r[g]).collect();
                    let (m, sd) = mean_sd(&v);
                    (g as f64, m, sd)
                })
                .collect();
            if !points.is_empty() {
                series.push(Series {
                    name: name.to_owned(),
                    points,
                });
            }
        }
        mean_sd_chart(&dir.join(file), title, "generation", y, &series, false)?;
    }
    // Composition over generations, per method: roles and FOV of the deployed team.
    for (method, label) in [("conventional", "conventional NE"), ("cone", "CONE")] {
        let runs: Vec<&Row> = rows
            .iter()
            .filter(|r| r.method == method && !r.deployed_roles.is_empty())
            .collect();
        let generations = runs
            .iter()
            .map(|r| r.deployed_roles.len())
            .min()
            .unwrap_or(0);
        for (file, title, names, pick) in [
            (
                format!("roles_{method}.svg"),
                format!(
                    "{label}: deployed team's roles per generation (share of active agents, mean over runs)"
                ),
                ["detectors", "evaluators", "communicators", "unspecialized"],
                0,
            ),
            (
                format!("fov_{method}.svg"),
                format!(
                    "{label}: deployed team's FOV per generation (share of agents, mean over runs)"
                ),
                ["FOV 1", "FOV 9", "FOV 25", "FOV 49"],
                1,
            ),
        ] {
            let series: Vec<Series> = (0..4)
                .map(|k| Series {
                    name: names[k].to_owned(),
                    points: (0..generations)
                        .map(|g| {
                            let v: Vec<f64> = runs
                                .iter()
                                .map(|r| {
                                    if pick == 0 {
                                        r.deployed_roles[g][k]
                                    } else {
                                        r.deployed_fov[g][k]
                                    }
                                })
                                .collect();
                            (g as f64, stats::mean(&v), f64::NAN)
                        })
                        .collect(),
                })
                .collect();
            if generations > 0 {
                mean_sd_chart(
                    &dir.join(file),
                    &title,
                    "generation",
                    "share",
                    &series,
                    false,
                )?;
            }
        }
    }
    Ok(())
}

/// One claim's evaluation.
#[derive(Debug, Clone)]
pub struct Verdict {
    /// C1..C7.
    pub claim: &'static str,
    /// What was tested.
    pub test: String,
    /// holds / does not hold / not enough runs.
    pub verdict: &'static str,
}

fn compare(a: &[f64], b: &[f64]) -> Option<String> {
    let t = stats::student_t(a, b).ok()?;
    let w = stats::welch_t(a, b).ok()?;
    let u = stats::mann_whitney_u(a, b).ok()?;
    let g = stats::hedges_g(a, b).ok()?;
    Some(format!(
        "Student t = {:.3} (df {:.0}), p = {:.3e}; Welch p = {:.3e}; Mann-Whitney U = {:.1}, p = {:.3e}; Hedges' g = {:.2} [{:.2}, {:.2}]",
        t.statistic, t.df, t.p_value, w.p_value, u.statistic, u.p_value, g.g, g.ci_low, g.ci_high
    ))
}

/// The configuration section: the credit mode and every setting that differs from the
/// paper's defaults. All rows of one experiment share one configuration (that is what the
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
    match crate::config_diff::differences(text) {
        Err(e) => {
            let _ = writeln!(md, "The configuration could not be compared: {e}.\n");
        }
        Ok(diffs) if diffs.is_empty() => {
            md.push_str("Every setting is the paper's default.\n\n");
        }
        Ok(diffs) => {
            let _ = writeln!(
                md,
                "{} settings differ from the paper's defaults (`redrock-sim config`):\n\n\
                 | setting | this experiment | paper default |\n|---|---|---|",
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
                    show(&d.paper_default)
                );
            }
            md.push('\n');
        }
    }
    md
}

/// Builds `report.md` from the rows of one experiment.
#[must_use]
pub fn render(rows: &[Row]) -> (String, Vec<Verdict>) {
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
        "## Table 7: best heuristic group type per structure\n\n| structure | best here | mean RRVG | paper |\n|---|---|---|---|"
    );
    let mut t7_match = 0;
    let mut t7_n = 0;
    for &s in &structures {
        let mut by_group: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
        for r in done.iter().filter(|r| r.structure == s && heuristic(r)) {
            by_group
                .entry(r.group.as_str())
                .or_default()
                .push(f64::from(r.rrvg.unwrap_or(0)));
        }
        let best = by_group
            .iter()
            .map(|(g, v)| (*g, stats::mean(v)))
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(a.0)));
        let p = paper.get(&("table7".to_owned(), s, "heuristic_best".to_owned()));
        if let Some((g, m)) = best {
            t7_n += 1;
            if p.is_some_and(|p| p.2 == g) {
                t7_match += 1;
            }
            let _ = writeln!(md, "| {s} | {g} | {m:.0} | {} |", fmt_paper(p));
        }
    }
    // Table 8 and 9.
    let _ = writeln!(
        md,
        "\n## Tables 8 and 9: mean RRVG (sd) per structure\n\n| structure | specialized | paper | non-specialized | paper | conventional NE | paper | CONE | paper |\n|---|---|---|---|---|---|---|---|---|"
    );
    let mut means: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    let mut cone_wins = 0;
    let mut both = 0;
    for &s in &structures {
        let cols = [
            ("spec", rrvg(&spec, s)),
            ("nonspec", rrvg(&nonspec, s)),
            ("conv", rrvg(&conventional, s)),
            ("cone", rrvg(&collective, s)),
        ];
        for (k, v) in &cols {
            if !v.is_empty() {
                means.entry(k).or_default().push(stats::mean(v));
            }
        }
        if !cols[2].1.is_empty() && !cols[3].1.is_empty() {
            both += 1;
            if stats::mean(&cols[3].1) > stats::mean(&cols[2].1) {
                cone_wins += 1;
            }
        }
        let pp =
            |t: &str, series: &str| fmt_paper(paper.get(&(t.to_owned(), s, series.to_owned())));
        let _ = writeln!(
            md,
            "| {s} | {} | {} | {} | {} | {} | {} | {} | {} |",
            fmt_ms(&cols[0].1),
            pp("table8", "heuristic_specialized"),
            fmt_ms(&cols[1].1),
            pp("table8", "heuristic_nonspecialized"),
            fmt_ms(&cols[2].1),
            pp("table9", "conventional_ne"),
            fmt_ms(&cols[3].1),
            pp("table9", "cone")
        );
    }
    // Table 10.
    let _ = writeln!(
        md,
        "\n## Table 10: composition of each NE method's best run\n\n| method | detectors | evaluators | communicators | unspecialized | caste | structure | RRVG |\n|---|---|---|---|---|---|---|---|"
    );
    let mut best_caste: BTreeMap<&str, Option<String>> = BTreeMap::new();
    for method in ["conventional", "cone"] {
        if let Some(r) = done
            .iter()
            .filter(|r| r.method == method)
            .max_by_key(|r| r.rrvg)
        {
            let f = |v: Option<f64>| v.map_or("-".to_owned(), |x| format!("{x:.2}"));
            best_caste.insert(method, r.caste.clone());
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
    // Claims.
    let get = |k: &str| means.get(k).cloned().unwrap_or_default();
    let (sp, ns, cv, cn) = (get("spec"), get("nonspec"), get("conv"), get("cone"));
    let mut verdicts = Vec::new();
    let mut claim = |claim: &'static str, test: Option<String>, holds: Option<bool>| {
        verdicts.push(Verdict {
            claim,
            test: test.unwrap_or_else(|| "too few structures with runs for the test".to_owned()),
            verdict: match holds {
                None => "not enough runs",
                Some(true) => "holds",
                Some(false) => "does not hold",
            },
        });
    };
    let p_of = |a: &[f64], b: &[f64]| {
        stats::student_t(a, b)
            .ok()
            .map(|t| (t.statistic, t.p_value))
    };
    claim(
        "C1: specialized heuristic groups gather more than non-specialized ones",
        compare(&sp, &ns),
        p_of(&sp, &ns).map(|(t, p)| t > 0.0 && p < 0.05),
    );
    claim(
        "C2: CONE gathers more than conventional NE in every structure",
        compare(&cn, &cv).map(|c| format!("CONE ahead in {cone_wins} of {both} structures; {c}")),
        p_of(&cn, &cv).map(|(t, p)| t > 0.0 && p < 0.05 && cone_wins == both),
    );
    claim(
        "C3: conventional NE does no better than the specialized heuristic",
        compare(&cv, &sp),
        p_of(&cv, &sp).map(|(_, p)| p >= 0.05),
    );
    claim(
        "C4: the best heuristic group types are P, U, R, R, O, R, P, Q, R, Q",
        Some(format!(
            "{t7_match} of {t7_n} structures match the paper's best group type"
        )),
        (t7_n > 0).then_some(t7_match == t7_n),
    );
    claim(
        "C5: CONE's best team is a caste of detectors (like Q)",
        best_caste.get("cone").map(|c| {
            format!(
                "caste of the best CONE run: {}",
                c.as_deref().unwrap_or("none")
            )
        }),
        best_caste
            .get("cone")
            .map(|c| c.as_deref() == Some("detector")),
    );
    claim(
        "C6: conventional NE's best team is no caste",
        best_caste.get("conventional").map(|c| {
            format!(
                "caste of the best conventional run: {}",
                c.as_deref().unwrap_or("none")
            )
        }),
        best_caste.get("conventional").map(Option::is_none),
    );
    let ks: Vec<Option<f64>> = [&sp, &ns, &cv, &cn]
        .iter()
        .map(|v| stats::ks_normal(v).ok().map(|k| k.p_value))
        .collect();
    claim(
        "C7: all four result sets pass a Kolmogorov-Smirnov normality test",
        ks.iter().all(Option::is_some).then(|| {
            let list: Vec<String> = ks.iter().flatten().map(|p| format!("{p:.3}")).collect();
            format!(
                "KS p (specialized, non-specialized, conventional, CONE) = {}",
                list.join(", ")
            )
        }),
        ks.iter()
            .all(Option::is_some)
            .then(|| ks.iter().flatten().all(|&p| p > 0.05)),
    );
    let _ = writeln!(
        md,
        "\n## Plots\n\n![RRVG by structure](plots/rrvg_by_structure.svg)\n\n\
         ![Deployed RRVG per generation](plots/evolution_deployed_rrvg.svg)\n\n\
         ![Fitness per generation](plots/evolution_fitness.svg)\n\n\
         ![CONE roles](plots/roles_cone.svg)\n\n![Conventional NE roles](plots/roles_conventional.svg)\n\n\
         ![CONE FOV](plots/fov_cone.svg)\n\n![Conventional NE FOV](plots/fov_conventional.svg)"
    );
    let _ = writeln!(
        md,
        "\n## The paper's claims on this data\n\nTests use the per-structure means of each result set, as the paper's section 10 does (alpha 0.05).\n"
    );
    for v in &verdicts {
        let _ = writeln!(md, "- **{}**: {}. {}.", v.claim, v.verdict, v.test);
    }
    (md, verdicts)
}
