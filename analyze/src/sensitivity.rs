//! Sweeps (`redrock sim experiment --vary`): each point's result sets (mean RRVG, sd, supply
//! fraction) and every claim's verdict, and which verdicts change along each varied key.
//!
//! Several sweep directories over the same points (say heuristic runs in one, NE runs in
//! another) are read as one: a point's runs are those of every directory ([`crate::sweep`]
//! reads them).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::claims::{self, ClaimResult, Options};
use crate::report::result_sets;
use crate::runs::Row;
use crate::stats;
use crate::sweep::Varied;

/// The result sets, in the report's order.
pub const SETS: [&str; 4] = ["specialized", "non-specialized", "conventional NE", "CONE"];

/// One result set at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetSummary {
    /// Runs with a test simulation.
    pub runs: usize,
    /// Mean test RRVG over the runs.
    pub mean: f64,
    /// Its sd over the runs.
    pub sd: f64,
    /// Mean supply fraction, where every run's supply is known.
    pub supply: Option<f64>,
    /// Mean evaluated fraction, where every run's is known.
    pub evaluated: Option<f64>,
}

/// One NE method at one point, against the baselines: what part 6 of the exhaustion issue
/// asks of each point.
#[derive(Debug, Clone, PartialEq)]
pub struct LearningPoint {
    /// "conventional" or "cone".
    pub method: &'static str,
    /// Mean test RRVG of the random teams, the generation-0 teams (the fittest fifth of the
    /// random population, tested on the same world), the final teams and the random-search
    /// final teams at the point.
    pub rrvg: [Option<f64>; 4],
    /// The final teams' mean delivered and evaluated shares, and the random teams'
    /// evaluated share.
    pub shares: [Option<f64>; 3],
    /// Mean iteration of the final tests by which 90% of the supply was evaluated, over the
    /// runs that reached it, and how many of how many did.
    pub ninety: (Option<f64>, usize, usize),
    /// The learning verdict.
    pub verdict: crate::baselines::LearningResult,
    /// Mean fitness repeatability and gene spread (CONE: within slots) of the last
    /// generation.
    pub repeatability: Option<f64>,
    /// CONE: mean fitness repeatability within slots and between agents of the last
    /// generation.
    pub repeatability_cone: [Option<f64>; 2],
    /// Mean burst events per run (`None` where no run records bursts).
    pub bursts: Option<f64>,
    /// See `repeatability`.
    pub spread: Option<f64>,
}

fn finite_mean(v: impl IntoIterator<Item = f64>) -> Option<f64> {
    let f: Vec<f64> = v.into_iter().filter(|x| x.is_finite()).collect();
    (!f.is_empty()).then(|| stats::mean(&f))
}

/// Each NE method's [`LearningPoint`] at a point.
#[must_use]
pub fn learning_points(rows: &[Row]) -> Vec<LearningPoint> {
    let verdicts = crate::baselines::verdicts(rows);
    let done = |m: &str| -> Vec<&Row> {
        rows.iter()
            .filter(|r| r.method == m && r.rrvg.is_some())
            .collect()
    };
    let search = done("random-search");
    verdicts
        .into_iter()
        .map(|verdict| {
            let runs = done(verdict.method);
            let mean =
                |f: &dyn Fn(&Row) -> Option<f64>| finite_mean(runs.iter().filter_map(|r| f(r)));
            let reached: Vec<f64> = runs
                .iter()
                .filter_map(|r| r.iteration_ninety_evaluated.map(f64::from))
                .collect();
            let last = |v: &[f64]| v.last().copied().filter(|x| x.is_finite());
            LearningPoint {
                method: verdict.method,
                rrvg: [
                    mean(&|r| r.random_team_rrvg.map(f64::from)),
                    mean(&|r| r.test_rrvg.first().copied()),
                    mean(&|r| r.rrvg.map(f64::from)),
                    finite_mean(search.iter().filter_map(|r| r.rrvg.map(f64::from))),
                ],
                shares: [
                    mean(&|r| r.supply_fraction),
                    mean(&|r| r.evaluated_fraction),
                    mean(&|r| r.random_team_evaluated_fraction),
                ],
                ninety: (
                    finite_mean(reached.iter().copied()),
                    reached.len(),
                    runs.len(),
                ),
                repeatability: mean(&|r| last(&r.repeatability)),
                repeatability_cone: [
                    mean(&|r| last(&r.repeatability_within_slots)),
                    mean(&|r| last(&r.repeatability_between_agents)),
                ],
                bursts: mean(&|r| r.bursts.map(f64::from)),
                spread: if verdict.method == "cone" {
                    mean(&|r| last(&r.slot_gene_spread))
                } else {
                    mean(&|r| last(&r.gene_spread))
                },
                verdict,
            }
        })
        .collect()
}

/// One point's results.
#[derive(Debug, Clone)]
pub struct PointResult {
    /// `KEY=VALUE` per varied key.
    pub settings: Vec<String>,
    /// The value per varied key (the part after `=`).
    pub values: Vec<String>,
    /// Per set of [`SETS`]: its summary, if it has runs.
    pub sets: [Option<SetSummary>; 4],
    /// Every claim, C1 to C7.
    pub claims: Vec<ClaimResult>,
    /// Each NE method against the baselines.
    pub learning: Vec<LearningPoint>,
    /// Runs read with a test simulation.
    pub runs: usize,
    /// Runs the point's grids hold (all its directories).
    pub expected_runs: usize,
    /// Whether every run is there and was read whole.
    pub complete: bool,
}

fn summary(
    rrvg: &BTreeMap<u32, Vec<f64>>,
    supply: &BTreeMap<u32, Vec<f64>>,
    evaluated: &BTreeMap<u32, Vec<f64>>,
) -> Option<SetSummary> {
    let all: Vec<f64> = rrvg.values().flatten().copied().collect();
    if all.is_empty() {
        return None;
    }
    let fractions: Vec<f64> = supply.values().flatten().copied().collect();
    let used: Vec<f64> = evaluated.values().flatten().copied().collect();
    Some(SetSummary {
        runs: all.len(),
        mean: stats::mean(&all),
        sd: if all.len() > 1 {
            stats::variance(&all).sqrt()
        } else {
            f64::NAN
        },
        supply: (fractions.len() == all.len()).then(|| stats::mean(&fractions)),
        evaluated: (used.len() == all.len()).then(|| stats::mean(&used)),
    })
}

/// A point's results from its rows.
#[must_use]
pub fn point(
    settings: &[String],
    rows: &[Row],
    options: Options,
    expected_runs: usize,
    whole: bool,
) -> PointResult {
    let sets = result_sets(rows);
    let (s, e) = (&sets.supply, &sets.evaluated);
    let runs = rows.iter().filter(|r| r.rrvg.is_some()).count();
    PointResult {
        settings: settings.to_vec(),
        values: settings
            .iter()
            .map(|kv| kv.split_once('=').map_or(kv.clone(), |(_, v)| v.to_owned()))
            .collect(),
        sets: [
            summary(&sets.specialized, &s.specialized, &e.specialized),
            summary(
                &sets.non_specialized,
                &s.non_specialized,
                &e.non_specialized,
            ),
            summary(&sets.conventional, &s.conventional, &e.conventional),
            summary(&sets.cone, &s.cone, &e.cone),
        ],
        claims: claims::evaluate(&sets, options),
        learning: learning_points(rows),
        runs,
        expected_runs,
        complete: whole && runs == expected_runs,
    }
}

fn label(p: &PointResult) -> String {
    p.values.join(", ")
}

fn fmt_p(p: f64) -> String {
    if p < 1e-3 {
        format!("{p:.1e}")
    } else {
        format!("{p:.3}")
    }
}

fn cell(c: &ClaimResult) -> String {
    let g = c
        .effect
        .map_or(String::new(), |e| format!(", d_z = {:.2}", e.d_z));
    let p = c
        .p_value
        .map_or(String::new(), |p| format!(", p = {}", fmt_p(p)));
    format!("**{}**{g}{p}", c.verdict)
}

/// The points grouped by the values of every key but the `k`-th (in sweep order): each
/// group is a line along key `k`.
#[must_use]
pub fn along_key(points: &[PointResult], k: usize) -> Vec<(Vec<String>, Vec<&PointResult>)> {
    let mut groups: Vec<(Vec<String>, Vec<&PointResult>)> = Vec::new();
    for p in points {
        let mut rest = p.settings.clone();
        if k < rest.len() {
            rest.remove(k);
        }
        match groups.iter_mut().find(|(r, _)| *r == rest) {
            Some((_, v)) => v.push(p),
            None => groups.push((rest, vec![p])),
        }
    }
    groups
}

/// For each varied key, the claims whose verdict changes along it (the other keys held at
/// each of their combinations): one line each, with the verdict at every value.
#[must_use]
pub fn changes(vary: &[Varied], points: &[PointResult]) -> Vec<(String, Vec<String>)> {
    let mut out = Vec::new();
    let ids: Vec<&str> = points
        .first()
        .map(|p| p.claims.iter().map(|c| c.id).collect())
        .unwrap_or_default();
    for (k, v) in vary.iter().enumerate() {
        let mut lines = Vec::new();
        for (rest, along) in &along_key(points, k) {
            let at = if rest.is_empty() {
                String::new()
            } else {
                format!(" (at {})", rest.join(", "))
            };
            for (c, id) in ids.iter().enumerate() {
                let words: Vec<&str> = along.iter().map(|p| p.claims[c].verdict.word()).collect();
                if words.windows(2).any(|w| w[0] != w[1]) {
                    let steps: Vec<String> = along
                        .iter()
                        .zip(&words)
                        .map(|(p, w)| format!("{} {w}", p.values[k]))
                        .collect();
                    lines.push(format!("{id}{at}: {}", steps.join("; ")));
                }
            }
        }
        out.push((v.key.clone(), lines));
    }
    out
}

/// `sensitivity.md`.
#[must_use]
pub fn markdown(vary: &[Varied], points: &[PointResult], sources: &[String]) -> String {
    let mut md = String::from("# redrock sensitivity\n\n");
    let keys: Vec<String> = vary
        .iter()
        .map(|v| format!("`{}` ({})", v.key, v.values.join(", ")))
        .collect();
    let _ = writeln!(
        md,
        "A sweep of {}: {} points, read from {}. Every point runs the same seeds, so its runs \
         face the same worlds. \"Of supply\" is the mean share of the valued rocks gathered \
         (RRVG / valued rocks), \"evaluated\" the mean share evaluated, delivered or not; \
         where both sets of a claim reach 0.90 of either it is **at the ceiling**.\n",
        keys.join(" x "),
        points.len(),
        sources.join(", ")
    );
    let incomplete: Vec<String> = points
        .iter()
        .filter(|p| !p.complete)
        .map(|p| format!("{} ({} of {} runs)", label(p), p.runs, p.expected_runs))
        .collect();
    if !incomplete.is_empty() {
        let _ = writeln!(
            md,
            "**Incomplete points** (their figures are partial): {}.\n",
            incomplete.join("; ")
        );
    }
    let _ = writeln!(
        md,
        "## Results per point\n\nMean test RRVG (sd over runs), supply fraction and evaluated \
         fraction, per result set.\n"
    );
    let names: Vec<String> = vary
        .iter()
        .map(|v| v.key.rsplit('.').next().unwrap_or(&v.key).to_owned())
        .collect();
    let _ = writeln!(
        md,
        "| {} | runs | {} |\n|{}---|{}",
        names.join(" | "),
        SETS.join(" | "),
        "---|".repeat(names.len()),
        "---|".repeat(SETS.len())
    );
    for p in points {
        let sets: Vec<String> = p
            .sets
            .iter()
            .map(|s| {
                s.map_or("-".to_owned(), |s| {
                    format!(
                        "{:.0} ({}), {}, {}",
                        s.mean,
                        if s.sd.is_finite() {
                            format!("{:.0}", s.sd)
                        } else {
                            "-".to_owned()
                        },
                        s.supply.map_or("-".to_owned(), |f| format!("{f:.2}")),
                        s.evaluated.map_or("-".to_owned(), |f| format!("{f:.2}"))
                    )
                })
            })
            .collect();
        let _ = writeln!(
            md,
            "| {} | {} | {} |",
            p.values.join(" | "),
            p.runs,
            sets.join(" | ")
        );
    }
    let _ = writeln!(
        md,
        "\n## Verdicts\n\nEach claim at each point, with the paired effect (Cohen's d_z of \
         the per-structure differences, claim direction first) and the deciding p (the \
         report's tests; see a report's claims section).\n"
    );
    let _ = write!(md, "| claim |");
    for p in points {
        let _ = write!(md, " {} |", label(p));
    }
    let _ = writeln!(md, "\n|---|{}", "---|".repeat(points.len()));
    if let Some(first) = points.first() {
        for (c, claim) in first.claims.iter().enumerate() {
            let _ = write!(md, "| {}: {} |", claim.id, claim.statement);
            for p in points {
                let _ = write!(md, " {} |", cell(&p.claims[c]));
            }
            md.push('\n');
        }
    }
    md.push_str(&learning_markdown(&names, points));
    md.push_str("\n## What changes along each key\n");
    for (key, lines) in changes(vary, points) {
        let _ = writeln!(md, "\n### `{key}`\n");
        if lines.is_empty() {
            md.push_str("No verdict changes along it.\n");
        }
        for l in lines {
            let _ = writeln!(md, "- {l}");
        }
    }
    md
}

/// The learning table: per point and NE method, the baselines, the final teams, their
/// shares, exhaustion, the learning verdict, repeatability and spread at the end.
fn learning_markdown(names: &[String], points: &[PointResult]) -> String {
    if points.iter().all(|p| p.learning.is_empty()) {
        return String::new();
    }
    let mut md = format!(
        "\n## Does evolution learn? (per point)\n\nPer NE method: mean test RRVG on the runs' \
         test worlds of the random team (drawn before any selection), generation 0's team \
         (the fittest fifth of the random population), the final team and random search's \
         final team at the same seeds; the final teams' delivered and evaluated shares and \
         the random teams' evaluated share; the mean iteration by which the final test had \
         evaluated 90% of the supply (runs that reached it); the learning verdict with the \
         one-sided paired-t p that the final teams beat the random team and random search \
         (a report's section of the same name has the rule); the last generation's fitness \
         repeatability (CONE: over neurons / within slots / between agents) and gene spread \
         (CONE: within slots); and the mean burst events per run (a unit bursting after a \
         generation counts once).\n\n\
         | {} | method | random team | generation 0 | final | random search | delivered / evaluated (random team evaluated) | 90% evaluated by | verdict (p vs random team, vs random search) | repeatability | spread | bursts per run |\n|{}---|---|---|---|---|---|---|---|---|---|---|\n",
        names.join(" | "),
        "---|".repeat(names.len())
    );
    let f0 = |x: Option<f64>| x.map_or("-".to_owned(), |v| format!("{v:.0}"));
    let f2 = |x: Option<f64>| x.map_or("-".to_owned(), |v| format!("{v:.2}"));
    for p in points {
        for l in &p.learning {
            let pv = |c: Option<&crate::baselines::Comparison>| {
                c.map_or("-".to_owned(), |c| fmt_p(c.p_greater))
            };
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} / {} ({}) | {} | **{}** ({}, {}) | {} | {} | {} |",
                p.values.join(" | "),
                if l.method == "cone" {
                    "CONE"
                } else {
                    "conventional NE"
                },
                f0(l.rrvg[0]),
                f0(l.rrvg[1]),
                f0(l.rrvg[2]),
                f0(l.rrvg[3]),
                f2(l.shares[0]),
                f2(l.shares[1]),
                f2(l.shares[2]),
                match l.ninety {
                    (Some(m), n, of) if n == of => format!("{m:.0}"),
                    (Some(m), n, of) => format!("{m:.0} ({n} of {of})"),
                    (None, _, _) => "never".to_owned(),
                },
                l.verdict.verdict,
                pv(l.verdict.random_team.as_ref()),
                pv(l.verdict.random_search.as_ref()),
                if l.method == "cone" {
                    format!(
                        "{} / {} / {}",
                        f2(l.repeatability),
                        f2(l.repeatability_cone[0]),
                        f2(l.repeatability_cone[1])
                    )
                } else {
                    f2(l.repeatability)
                },
                f2(l.spread),
                l.bursts.map_or("-".to_owned(), |b| format!("{b:.1}"))
            );
        }
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::claims::Verdict;

    fn fake(settings: &[&str], words: &[Verdict]) -> PointResult {
        let sets = crate::claims::ResultSets::default();
        let mut claims = claims::evaluate(&sets, Options::default());
        for (c, w) in claims.iter_mut().zip(words) {
            c.verdict = *w;
        }
        PointResult {
            settings: settings.iter().map(|s| (*s).to_owned()).collect(),
            values: settings
                .iter()
                .map(|s| s.split_once('=').unwrap().1.to_owned())
                .collect(),
            sets: [None; 4],
            claims,
            learning: Vec::new(),
            runs: 0,
            expected_runs: 0,
            complete: true,
        }
    }

    #[test]
    fn changes_are_listed_along_each_key_at_each_combination_of_the_others() {
        use Verdict::{AtCeiling, Contradicted, Holds, NotShown};
        let vary = vec![
            Varied {
                key: "world.valued_rocks".into(),
                values: vec!["1000".into(), "9000".into()],
            },
            Varied {
                key: "model.discovery".into(),
                values: vec!["algorithm".into(), "activities".into()],
            },
        ];
        let points = vec![
            fake(
                &["world.valued_rocks=1000", "model.discovery=algorithm"],
                &[Contradicted, Holds],
            ),
            fake(
                &["world.valued_rocks=1000", "model.discovery=activities"],
                &[Contradicted, NotShown],
            ),
            fake(
                &["world.valued_rocks=9000", "model.discovery=algorithm"],
                &[AtCeiling, Holds],
            ),
            fake(
                &["world.valued_rocks=9000", "model.discovery=activities"],
                &[Contradicted, NotShown],
            ),
        ];
        let ch = changes(&vary, &points);
        assert_eq!(ch[0].0, "world.valued_rocks");
        assert_eq!(
            ch[0].1,
            vec!["C1 (at model.discovery=algorithm): 1000 contradicted; 9000 at the ceiling"]
        );
        assert_eq!(ch[1].0, "model.discovery");
        assert_eq!(
            ch[1].1,
            vec![
                "C2 (at world.valued_rocks=1000): algorithm holds; activities not shown",
                "C1 (at world.valued_rocks=9000): algorithm at the ceiling; activities contradicted",
                "C2 (at world.valued_rocks=9000): algorithm holds; activities not shown",
            ]
        );
    }

    /// The learning table's header, separator and rows have the same number of columns,
    /// and a row shows the point's values, the baselines and the verdict.
    #[test]
    fn the_learning_table_is_a_well_formed_markdown_table() {
        use crate::baselines::{LearningResult, Run, Shares};
        let run = |seed: u64, rrvg: f64| Run {
            structure: 1,
            seed,
            rrvg,
            shares: Shares::default(),
            random_team: Some((rrvg / 2.0, Shares::default())),
        };
        let runs: Vec<Run> = (0..4)
            .map(|s| run(s, 100.0 + 7.0 * (s * s) as f64))
            .collect();
        let verdict: LearningResult = crate::baselines::verdict("cone", &runs, &runs);
        let mut p = fake(&["a.x=1"], &[]);
        p.learning = vec![LearningPoint {
            method: "cone",
            rrvg: [Some(50.0), Some(80.0), Some(120.0), Some(110.0)],
            shares: [Some(0.5), Some(0.7), Some(0.3)],
            ninety: (Some(400.0), 2, 4),
            verdict,
            repeatability: None,
            repeatability_cone: [Some(0.1), None],
            bursts: Some(2.5),
            spread: Some(0.04),
        }];
        let md = learning_markdown(&["x".to_owned()], &[p]);
        let table: Vec<&str> = md.lines().filter(|l| l.starts_with('|')).collect();
        assert_eq!(table.len(), 3, "{md}");
        let columns = |l: &str| l.matches('|').count();
        assert_eq!(columns(table[0]), columns(table[1]), "{md}");
        assert_eq!(columns(table[0]), columns(table[2]), "{md}");
        assert!(
            table[2].starts_with(
                "| 1 | CONE | 50 | 80 | 120 | 110 | 0.50 / 0.70 (0.30) | 400 (2 of 4) |"
            ),
            "{}",
            table[2]
        );
        assert!(
            table[2].ends_with("| - / 0.10 / - | 0.04 | 2.5 |"),
            "CONE's three repeatabilities, the spread and the bursts per run: {}",
            table[2]
        );
    }
}
