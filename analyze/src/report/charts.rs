//! The report's SVG plots: RRVG by structure, the per-generation curves of each NE method
//! (from the random team on, where there is one), the deployed team's roles, FOV and
//! actions.

use super::mean_sd;
use crate::runs::Row;
use crate::stats;

/// One run's values per generation, for a curve.
type Pick = fn(&Row) -> &Vec<f64>;
/// A curve's file, title, y label, values, and the random team's value drawn before it.
type Curve = (
    &'static str,
    &'static str,
    &'static str,
    Pick,
    Option<fn(&Row) -> Option<f64>>,
);

/// A predicate selecting rows of one result set.
type RowFilter = dyn Fn(&Row) -> bool;

/// Writes the report's SVG plots into `dir`.
pub fn plots(dir: &std::path::Path, rows: &[Row]) -> anyhow::Result<()> {
    use crate::plots::{Series, Spread, mean_sd_chart};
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
        ("degree of structure", "RRVG"),
        &by_structure,
        &Spread::Bars,
    )?;
    // Per-generation curves of each NE method (mean, band +- sd over the runs that have a
    // value there). The test curves start from the random team, at generation -1.
    let curves: [Curve; 7] = [
        (
            "evolution_deployed_rrvg.svg",
            "Deployed team's RRVG per generation (mean, band +- sd over runs)",
            "RRVG in one epoch",
            |r| &r.deployed_rrvg,
            None,
        ),
        (
            "evolution_fitness.svg",
            "Mean fitness per generation (mean, band +- sd over runs)",
            "fitness",
            |r| &r.fitness_mean,
            None,
        ),
        (
            "evolution_test_rrvg.svg",
            "Deployed team's test RRVG on the run's test world; generation -1: the random team",
            "RRVG in a test simulation",
            |r| &r.test_rrvg,
            Some(|r| r.random_team_rrvg.map(f64::from)),
        ),
        (
            "evolution_test_evaluated.svg",
            "Share of the supply the tested team evaluated; generation -1: the random team",
            "evaluated share of the valued rocks",
            |r| &r.test_evaluated_fraction,
            Some(|r| r.random_team_evaluated_fraction),
        ),
        (
            "evolution_gene_spread.svg",
            "Gene spread of the evaluated population (mean sd per gene position)",
            "gene spread",
            |r| &r.gene_spread,
            None,
        ),
        (
            "evolution_repeatability.svg",
            "Fitness repeatability: odd against even tests of each genotype (Pearson r)",
            "r",
            |r| &r.repeatability,
            None,
        ),
        (
            "evolution_bursts.svg",
            "Share of units that burst after each generation (conventional NE: the population; CONE: sub-populations)",
            "share of units",
            |r| &r.burst_share,
            None,
        ),
    ];
    // The learning curves mark, per method, the generations after which some run's unit
    // burst (evolution.burst), on a row of triangles along the bottom.
    let marked = [
        "evolution_test_rrvg.svg",
        "evolution_fitness.svg",
        "evolution_deployed_rrvg.svg",
    ];
    for (file, title, y, pick, before) in curves {
        let mut series = Vec::new();
        let mut methods: Vec<(String, &str, Pick)> = [
            ("conventional NE", "conventional"),
            ("CONE", "cone"),
            ("random search", "random-search"),
        ]
        .into_iter()
        .map(|(n, m)| (n.to_owned(), m, pick))
        .collect();
        if file == "evolution_gene_spread.svg" {
            methods.push(("CONE, within slots".to_owned(), "cone", |r| {
                &r.slot_gene_spread
            }));
        }
        if file == "evolution_repeatability.svg" {
            methods.push(("CONE, within slots".to_owned(), "cone", |r| {
                &r.repeatability_within_slots
            }));
            methods.push(("CONE, between agents".to_owned(), "cone", |r| {
                &r.repeatability_between_agents
            }));
        }
        let mut marks = Vec::new();
        for (name, method, pick) in methods {
            let chosen: Vec<&Row> = rows
                .iter()
                .filter(|r| r.method == method && !pick(r).is_empty())
                .collect();
            let runs: Vec<&Vec<f64>> = chosen.iter().map(|r| pick(r)).collect();
            let generations = runs.iter().map(|v| v.len()).min().unwrap_or(0);
            let mut points = Vec::new();
            if let Some(f) = before {
                let v: Vec<f64> = chosen.iter().filter_map(|r| f(r)).collect();
                if !v.is_empty() {
                    let (m, sd) = mean_sd(&v);
                    points.push((-1.0, m, sd));
                }
            }
            // Generations without a value (test RRVG: not tested) are left out.
            points.extend((0..generations).filter_map(|g| {
                let v: Vec<f64> = runs
                    .iter()
                    .map(|r| r[g])
                    .filter(|x| x.is_finite())
                    .collect();
                (!v.is_empty()).then(|| {
                    let (m, sd) = mean_sd(&v);
                    (g as f64, m, sd)
                })
            }));
            if points.len() > usize::from(before.is_some()) {
                if marked.contains(&file) {
                    let bursts: Vec<f64> = (0..generations)
                        .filter(|&g| {
                            chosen
                                .iter()
                                .any(|r| r.burst_share.get(g).is_some_and(|&b| b > 0.0))
                        })
                        .map(|g| g as f64)
                        .collect();
                    if !bursts.is_empty() {
                        marks.push((series.len(), bursts));
                    }
                }
                series.push(Series { name, points });
            }
        }
        let title = if marks.is_empty() {
            title.to_owned()
        } else {
            format!("{title} (triangles: bursts)")
        };
        mean_sd_chart(
            &dir.join(file),
            &title,
            ("generation", y),
            &series,
            &Spread::Band(&marks),
        )?;
    }
    // The deployed team's actions per generation, per method.
    for (method, label) in [
        ("conventional", "conventional NE"),
        ("cone", "CONE"),
        ("random-search", "random search"),
    ] {
        let runs: Vec<&Row> = rows
            .iter()
            .filter(|r| r.method == method && !r.deployed_actions.is_empty())
            .collect();
        let generations = runs
            .iter()
            .map(|r| r.deployed_actions.len())
            .min()
            .unwrap_or(0);
        if generations == 0 {
            continue;
        }
        let names = [
            "detect",
            "evaluate",
            "move",
            "communicate",
            "recharge",
            "idle",
        ];
        let series: Vec<Series> = (0..6)
            .map(|k| Series {
                name: names[k].to_owned(),
                points: (0..generations)
                    .map(|g| {
                        let v: Vec<f64> = runs.iter().map(|r| r.deployed_actions[g][k]).collect();
                        (g as f64, stats::mean(&v), f64::NAN)
                    })
                    .collect(),
            })
            .collect();
        mean_sd_chart(
            &dir.join(format!("actions_{method}.svg")),
            &format!("{label}: deployed team's share of iterations per action (mean over runs)"),
            ("generation", "share"),
            &series,
            &Spread::Band(&[]),
        )?;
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
                    ("generation", "share"),
                    &series,
                    &Spread::Band(&[]),
                )?;
            }
        }
    }
    Ok(())
}
