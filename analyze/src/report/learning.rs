//! The report's learning curves: where each NE method stands when its runs stop, from its
//! random team on; what the population is doing (gene spread, fitness repeatability, the
//! deployed team's FOV and actions); and the learning verdict against the baselines.

use std::fmt::Write as _;

use crate::baselines::{Comparison, LearningResult};
use crate::claims;
use crate::runs::Row;
use crate::stats;

/// The mean of the finite values of `v` and how many there were.
fn finite_mean(v: impl IntoIterator<Item = f64>) -> Option<(f64, usize)> {
    let f: Vec<f64> = v.into_iter().filter(|x| x.is_finite()).collect();
    (!f.is_empty()).then(|| (stats::mean(&f), f.len()))
}

/// Where each NE method stands when its runs stop: the random team's RRVG, the deployed
/// team's RRVG on the run's fixed test world at the first and last tested generations, the
/// share of the supply the last one evaluated and how fast (the iteration by which 90% was
/// evaluated, first and last), and the least-squares slope over the last half of the tested
/// generations (all runs' points) with its 95% interval.
pub(super) fn learning_curves(rows: &[Row]) -> String {
    let mut md = String::from(
        "\n## Learning curves\n\nThe deployed team of every tested generation \
         (`evolution.test_every`) runs a test simulation on its run's test world, the same \
         world each generation and the final test's; the curve starts from the random team, \
         drawn from the random initial population before any selection. A method is still \
         improving where the run stops when the slope over the last half of its tested \
         generations is above zero with 95% confidence; it is at the ceiling when its last \
         tested generation delivers, or evaluates, 90% or more of the valued rocks, where a \
         flat total says nothing about learning: the iteration by which 90% of the supply \
         was evaluated can still show a team getting faster.\n\n\
         | method | runs | random team: mean test RRVG | tested generations | first: mean test RRVG | last: mean test RRVG | \
         last: evaluated | 90% evaluated by iteration (first, last) | \
         slope, last half (RRVG per generation) [95% CI] | at the end |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut any = false;
    let mut notes = Vec::new();
    for (method, label) in [
        ("conventional", "conventional NE"),
        ("cone", "CONE"),
        ("random-search", "random search"),
    ] {
        let with_curve: Vec<&Row> = rows
            .iter()
            .filter(|r| r.method == method && r.test_rrvg.iter().any(|v| v.is_finite()))
            .collect();
        // A mean curve needs every run at every generation: once some runs have finished,
        // the curve is theirs, and a run still going (or killed) is named with where it is,
        // instead of cutting every curve short at its last generation.
        let (with_curve, unfinished): (Vec<&Row>, Vec<&Row>) =
            if with_curve.iter().any(|r| r.complete) {
                with_curve.into_iter().partition(|r| r.complete)
            } else {
                (with_curve, Vec::new())
            };
        let runs: Vec<&Vec<f64>> = with_curve.iter().map(|r| &r.test_rrvg).collect();
        // The test world's valued rocks, the most a tested generation can reach.
        let supply: Option<Vec<f64>> = with_curve
            .iter()
            .map(|r| r.valued_rocks.filter(|&v| v > 0).map(f64::from))
            .collect();
        let generations = runs.iter().map(|v| v.len()).min().unwrap_or(0);
        let tested: Vec<usize> = (0..generations)
            .filter(|&g| runs.iter().all(|r| r[g].is_finite()))
            .collect();
        let (Some(&first), Some(&last)) = (tested.first(), tested.last()) else {
            continue;
        };
        any = true;
        let mean_at = |g: usize| stats::mean(&runs.iter().map(|r| r[g]).collect::<Vec<_>>());
        let half: Vec<usize> = tested[tested.len() / 2..].to_vec();
        let (x, y): (Vec<f64>, Vec<f64>) = half
            .iter()
            .flat_map(|&g| runs.iter().map(move |r| (g as f64, r[g])))
            .unzip();
        let (slope, verdict) = match stats::linear_regression(&x, &y) {
            Ok(s) => (
                format!("{:.1} [{:.1}, {:.1}]", s.slope, s.ci_low, s.ci_high),
                if s.ci_low > 0.0 {
                    "still improving"
                } else if s.ci_high < 0.0 {
                    "declining"
                } else {
                    "no trend shown"
                },
            ),
            Err(_) => ("-".to_owned(), "too few tested generations"),
        };
        // Within 10% of the supply, a flat curve says nothing about learning.
        let last_share = supply.as_ref().map(|v| {
            let shares: Vec<f64> = runs.iter().zip(v).map(|(r, s)| r[last] / s).collect();
            stats::mean(&shares)
        });
        // Evaluated shares: known only where every run recorded them (schema 1.3).
        let evaluated_at = |g: usize| -> Option<f64> {
            let v: Vec<f64> = with_curve
                .iter()
                .map(|r| {
                    r.test_evaluated_fraction
                        .get(g)
                        .copied()
                        .unwrap_or(f64::NAN)
                })
                .collect();
            v.iter().all(|x| x.is_finite()).then(|| stats::mean(&v))
        };
        let last_evaluated = evaluated_at(last);
        let ninety = |g: usize| -> String {
            let known = with_curve.iter().all(|r| {
                r.test_evaluated_fraction
                    .get(g)
                    .is_some_and(|x| x.is_finite())
            });
            if !known {
                return "-".to_owned();
            }
            let its = with_curve
                .iter()
                .map(|r| r.test_ninety_iteration.get(g).copied().unwrap_or(f64::NAN));
            match finite_mean(its) {
                None => "never".to_owned(),
                Some((m, n)) if n == with_curve.len() => format!("{m:.0}"),
                Some((m, n)) => format!("{m:.0} ({n} of {} runs)", with_curve.len()),
            }
        };
        let verdict = match (last_share, last_evaluated) {
            (Some(f), _) if f >= claims::CEILING => format!(
                "at the ceiling: {:.1}% of the valued rocks delivered (>= {:.0}%), nothing left to learn",
                100.0 * f,
                100.0 * claims::CEILING
            ),
            (Some(f), Some(e)) if e >= claims::CEILING => format!(
                "at the ceiling: {:.1}% of the valued rocks evaluated (>= {:.0}%; {:.1}% delivered), \
                 a flat total says nothing about learning",
                100.0 * e,
                100.0 * claims::CEILING,
                100.0 * f
            ),
            (Some(f), _) => format!("{verdict} ({:.1}% of the valued rocks)", 100.0 * f),
            _ => verdict.to_owned(),
        };
        let random = finite_mean(
            with_curve
                .iter()
                .filter_map(|r| r.random_team_rrvg.map(f64::from)),
        )
        .map_or_else(|| "-".to_owned(), |(m, _)| format!("{m:.0}"));
        let _ = writeln!(
            md,
            "| {label} | {} | {random} | {} ({first}..{last}) | {:.0} (generation {first}) | {:.0} (generation {last}) | {} | {}, {} | {slope} | {verdict} |",
            runs.len(),
            tested.len(),
            mean_at(first),
            mean_at(last),
            last_evaluated.map_or_else(|| "-".to_owned(), |e| format!("{:.1}%", 100.0 * e)),
            ninety(first),
            ninety(last),
        );
        for r in unfinished {
            let reached = r.test_rrvg.iter().rposition(|v| v.is_finite());
            notes.push(format!(
                "{label}: `{}` has not finished (last tested generation {}) and is left out of \
                 the row above.",
                r.file,
                reached.map_or_else(|| "-".to_owned(), |g| g.to_string())
            ));
        }
    }
    for note in &notes {
        let _ = writeln!(md, "\n{note}");
    }
    if any {
        md.push_str(
            "\n![Test RRVG per generation](plots/evolution_test_rrvg.svg)\n\n\
             ![Evaluated share per tested generation](plots/evolution_test_evaluated.svg)\n",
        );
        md
    } else {
        String::new()
    }
}

/// The plots of what the populations are doing, where any run recorded it (schema 1.3).
pub(super) fn population_plots(rows: &[Row]) -> String {
    let recorded = rows
        .iter()
        .any(|r| r.gene_spread.iter().any(|v| v.is_finite()));
    if !recorded {
        return String::new();
    }
    let mut md = String::from(
        "\n## What the populations are doing\n\nWhether selection can see anything: the \
         gene spread of the population evaluated each generation (per gene position the \
         standard deviation over genotypes, averaged over the positions: 5.77 for weights \
         uniform in [-10, 10]; CONE also within each slot portion, the neurons one slot's \
         children come from under `cone_selection = \"slot\"`), and the fitness repeatability \
         (the correlation, over genotypes tested at least twice in a lifetime, between the \
         mean credit of their odd-numbered and even-numbered tests: near 0, fitness is noise \
         to selection; undefined where each genotype is tested once, as a CONE neuron of the \
         quick preset; CONE also within slots, each slot's mean taken off, and between \
         agents, one pair per sub-population).\n\n\
         ![Gene spread per generation](plots/evolution_gene_spread.svg)\n\n\
         ![Fitness repeatability per generation](plots/evolution_repeatability.svg)\n\n",
    );
    if rows.iter().any(|r| r.bursts.is_some()) {
        let per_run = |m: &str| -> String {
            let b: Vec<f64> = rows
                .iter()
                .filter(|r| r.method == m)
                .filter_map(|r| r.bursts.map(f64::from))
                .collect();
            if b.is_empty() {
                "-".to_owned()
            } else {
                format!("{:.1}", b.iter().sum::<f64>() / b.len() as f64)
            }
        };
        let _ = write!(
            md,
            "Burst mutation (`evolution.burst`): the share of units (conventional NE: the \
             population; CONE: the sub-populations) that stagnated after each generation and \
             were re-seeded around their best evaluated controller. Burst events per run \
             (a unit bursting after a generation counts once): conventional NE {}, CONE {}. \
             The learning curves above mark the generations after which some run's unit \
             burst.\n\n![Bursts per generation](plots/evolution_bursts.svg)\n\n",
            per_run("conventional"),
            per_run("cone")
        );
    }
    for (method, label) in [
        ("conventional", "Conventional NE"),
        ("cone", "CONE"),
        ("random-search", "Random search"),
    ] {
        if rows
            .iter()
            .any(|r| r.method == method && !r.deployed_actions.is_empty())
        {
            let _ = writeln!(md, "![{label} actions](plots/actions_{method}.svg)\n");
        }
    }
    md
}

fn fmt_comparison(c: &Comparison) -> String {
    let pct = |x: Option<f64>| x.map_or("-".to_owned(), |f| format!("{:.0}%", 100.0 * f));
    let difference = c.difference.map_or_else(
        || "-".to_owned(),
        |d| format!("{:+.0} (> {:+.0}), d_z {:.2}", d.mean, d.lower, d.d_z),
    );
    format!(
        "{} | {} | {:.0} vs {:.0} | {} / {} vs {} / {} | {difference} | {} | {} | {} |",
        c.baseline,
        c.pairs,
        c.means.0,
        c.means.1,
        pct(c.shares.0.delivered),
        pct(c.shares.0.evaluated),
        pct(c.shares.1.delivered),
        pct(c.shares.1.evaluated),
        c.test,
        super::fmt_p(c.p_greater),
        super::fmt_p(c.p_less)
    )
}

/// The learning verdict of each NE method (`crate::baselines`).
pub(super) fn learning_verdicts(results: &[LearningResult]) -> String {
    if results.is_empty() {
        return String::new();
    }
    let mut md = format!(
        "\n## Does evolution learn? (our question, not the paper's)\n\nThe final deployed \
         team of each run against two baselines on the same test world: its own run's random \
         team (drawn before any selection) and the random-search run at the same seed (the \
         same evaluation budget and deployment rule, fresh random genotypes every \
         generation). Runs are paired by seed; the one-sided paired t on the test RRVG \
         decides (alpha {alpha}; the signed-rank test where every difference is the same, \
         and the table names it). The verdict **holds** when the final teams are \
         significantly above both baselines, is **contradicted** when they are significantly \
         below either, is **at the ceiling** when they and a baseline both deliver or both \
         evaluate 90% of the supply, and is otherwise **not shown**. The difference is the \
         mean paired difference with its one-sided 95% lower bound (above 0 exactly when \
         the t-test is significant) and Cohen's d_z (mean over sd of the differences).\n\n\
         | method | verdict | against | pairs | mean test RRVG (final vs baseline) | delivered / evaluated (final vs baseline) | difference (> 95% bound), d_z | deciding test | p (above) | p (below) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
        alpha = claims::ALPHA
    );
    for r in results {
        let label = if r.method == "cone" {
            "CONE"
        } else {
            "conventional NE"
        };
        for c in [&r.random_team, &r.random_search].into_iter().flatten() {
            let _ = writeln!(md, "| {label} | **{}** | {}", r.verdict, fmt_comparison(c));
        }
        if r.random_team.is_none() && r.random_search.is_none() {
            let _ = writeln!(
                md,
                "| {label} | **{}** | - | 0 | - | - | - | - | - | - |",
                r.verdict
            );
        }
    }
    for r in results {
        let label = if r.method == "cone" {
            "CONE"
        } else {
            "conventional NE"
        };
        let _ = writeln!(md, "\n**{label}: {}.** {}.", r.verdict, r.reason);
    }
    md
}
