//! The learning verdict: does a neuro-evolution method's final team beat what no selection
//! made? Our own question, not one of the paper's claims.
//!
//! Two baselines, both on the run's test world:
//! - **the random team** of the same run, drawn from its whole random initial population
//!   before any selection (recorded in generation 0);
//! - **random search** at the same seed (the same structure and run index of the same
//!   experiment, so the same test world and, for conventional NE, the same initial
//!   population), with the same evaluation budget and deployment rule but fresh random
//!   genotypes every generation.
//!
//! Each comparison pairs runs by seed and decides by the one-sided paired t on the test
//! RRVG (the signed-rank test when every difference is the same, where t is undefined). The
//! verdict **holds** when the final team is significantly above both baselines (each at
//! alpha: the claim is the intersection, so no correction is needed), is **contradicted**
//! when it is significantly below either, is **at the ceiling** when the final team and a
//! baseline both evaluate, or both deliver, 90% or more of the supply on average (no test
//! can separate them), and is otherwise **not shown**; fewer than three pairs of either
//! kind is **not enough data**.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::claims::{ALPHA, CEILING, Verdict};
use crate::runs::Row;
use crate::stats::{self, Alternative};

/// Fewest pairs a comparison is decided on.
pub const MIN_PAIRS: usize = 3;

/// One run's result and baseline, as the learning verdict reads it.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Degree of structure.
    pub structure: u32,
    /// Run seed (with the structure, what pairs runs of two methods).
    pub seed: u64,
    /// The final team's test RRVG.
    pub rrvg: f64,
    /// Its delivered and evaluated shares of the supply.
    pub shares: Shares,
    /// The random team's test RRVG and shares (`None`: not recorded, a file before
    /// schema 1.3).
    pub random_team: Option<(f64, Shares)>,
}

/// A test simulation's delivered and evaluated shares of the valued supply.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Shares {
    /// RRVG / valued rocks.
    pub delivered: Option<f64>,
    /// Distinct valued rocks evaluated / valued rocks.
    pub evaluated: Option<f64>,
}

impl Run {
    /// The run of `row`, if it has a test simulation.
    #[must_use]
    pub fn of(row: &Row) -> Option<Self> {
        let rrvg = f64::from(row.rrvg?);
        let random_team = row.random_team_rrvg.map(|r| {
            let delivered = crate::runs::supply_fraction(Some(r), row.valued_rocks);
            (
                f64::from(r),
                Shares {
                    delivered,
                    evaluated: row.random_team_evaluated_fraction,
                },
            )
        });
        Some(Self {
            structure: row.structure,
            seed: row.seed,
            rrvg,
            shares: Shares {
                delivered: row.supply_fraction,
                evaluated: row.evaluated_fraction,
            },
            random_team,
        })
    }
}

/// One comparison of the final teams with a baseline, paired by run.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// "the random team" or "random search".
    pub baseline: &'static str,
    /// Pairs compared.
    pub pairs: usize,
    /// Mean test RRVG of the final teams and of the baseline.
    pub means: (f64, f64),
    /// The test that decided: "paired t, one-sided" or the signed-rank fallback.
    pub test: String,
    /// One-sided p that the final teams are above the baseline, and below it.
    pub p_greater: f64,
    /// See `p_greater`.
    pub p_less: f64,
    /// The mean paired difference (final - baseline), its one-sided 95% lower bound (the
    /// bound the one-sided paired t decides by: above 0 exactly when `p_greater` < 0.05) and
    /// Cohen's `d_z`; `None` when the differences have no spread.
    pub difference: Option<stats::PairedDifference>,
    /// Mean delivered and evaluated shares of the final teams and of the baseline.
    pub shares: (Shares, Shares),
    /// Why the comparison is at the ceiling, if it is.
    pub ceiling: Option<String>,
}

/// The learning verdict of one NE method.
#[derive(Debug, Clone, PartialEq)]
pub struct LearningResult {
    /// "conventional" or "cone".
    pub method: &'static str,
    /// The verdict.
    pub verdict: Verdict,
    /// Why, in words.
    pub reason: String,
    /// Against the random team, where there are pairs.
    pub random_team: Option<Comparison>,
    /// Against random search at the same seeds, where there are pairs.
    pub random_search: Option<Comparison>,
}

fn mean_of(v: &[Option<f64>]) -> Option<f64> {
    let known: Option<Vec<f64>> = v.iter().copied().collect();
    known.filter(|k| !k.is_empty()).map(|k| stats::mean(&k))
}

fn mean_shares(v: &[Shares]) -> Shares {
    Shares {
        delivered: mean_of(&v.iter().map(|s| s.delivered).collect::<Vec<_>>()),
        evaluated: mean_of(&v.iter().map(|s| s.evaluated).collect::<Vec<_>>()),
    }
}

/// The final teams `a` against baseline `b`, pair by pair.
fn compare(baseline: &'static str, pairs: &[(f64, Shares, f64, Shares)]) -> Option<Comparison> {
    if pairs.is_empty() {
        return None;
    }
    let a: Vec<f64> = pairs.iter().map(|p| p.0).collect();
    let b: Vec<f64> = pairs.iter().map(|p| p.2).collect();
    let sa = mean_shares(&pairs.iter().map(|p| p.1).collect::<Vec<_>>());
    let sb = mean_shares(&pairs.iter().map(|p| p.3).collect::<Vec<_>>());
    let t = [Alternative::Greater, Alternative::Less].map(|alt| stats::paired_t(&a, &b, alt));
    let (test, p_greater, p_less) = match &t {
        [Ok(g), Ok(l)] => ("paired t, one-sided".to_owned(), g.p_value, l.p_value),
        _ => {
            let w = [Alternative::Greater, Alternative::Less]
                .map(|alt| stats::wilcoxon_signed_rank(&a, &b, alt));
            match &w {
                [Ok(g), Ok(l)] => (
                    "Wilcoxon signed-rank, one-sided (the paired t is undefined: every \
                     difference is the same)"
                        .to_owned(),
                    g.p_value,
                    l.p_value,
                ),
                // Every difference zero: nothing to test.
                _ => ("none (every difference is zero)".to_owned(), 1.0, 1.0),
            }
        }
    };
    let reaches = |x: Option<f64>| x.is_some_and(|f| f >= CEILING - 1e-12);
    let ceiling = if reaches(sa.delivered) && reaches(sb.delivered) {
        Some("deliver")
    } else if reaches(sa.evaluated) && reaches(sb.evaluated) {
        Some("evaluate")
    } else {
        None
    }
    .map(|how| {
        let pct = |x: Option<f64>| x.map_or("-".to_owned(), |f| format!("{:.1}%", 100.0 * f));
        let (x, y) = if how == "deliver" {
            (sa.delivered, sb.delivered)
        } else {
            (sa.evaluated, sb.evaluated)
        };
        format!(
            "the final teams and {baseline} both {how} >= {:.0}% of the valued rocks ({} and {})",
            100.0 * CEILING,
            pct(x),
            pct(y)
        )
    });
    Some(Comparison {
        baseline,
        pairs: pairs.len(),
        means: (stats::mean(&a), stats::mean(&b)),
        test,
        p_greater,
        p_less,
        difference: stats::paired_difference(&a, &b, 1.0 - ALPHA).ok(),
        shares: (sa, sb),
        ceiling,
    })
}

/// The learning verdict of `method`'s runs against their random teams and against the
/// random-search runs at the same (structure, seed).
#[must_use]
pub fn verdict(method: &'static str, runs: &[Run], random_search: &[Run]) -> LearningResult {
    let search: BTreeMap<(u32, u64), &Run> = random_search
        .iter()
        .map(|r| ((r.structure, r.seed), r))
        .collect();
    let team_pairs: Vec<_> = runs
        .iter()
        .filter_map(|r| r.random_team.map(|(rrvg, s)| (r.rrvg, r.shares, rrvg, s)))
        .collect();
    let search_pairs: Vec<_> = runs
        .iter()
        .filter_map(|r| {
            search
                .get(&(r.structure, r.seed))
                .map(|s| (r.rrvg, r.shares, s.rrvg, s.shares))
        })
        .collect();
    let random_team = compare("the random team", &team_pairs);
    let random_search = compare("random search", &search_pairs);
    let (verdict, reason) = decide(random_team.as_ref(), random_search.as_ref());
    LearningResult {
        method,
        verdict,
        reason,
        random_team,
        random_search,
    }
}

/// A p value as the reasons print it (as the report's tables do).
fn fmt_p(p: f64) -> String {
    if p < 1e-3 {
        format!("{p:.1e}")
    } else {
        format!("{p:.3}")
    }
}

fn decide(team: Option<&Comparison>, search: Option<&Comparison>) -> (Verdict, String) {
    let few = |c: Option<&Comparison>, what: &str| match c {
        None => Some(format!("no {what} to pair with the runs")),
        Some(c) if c.pairs < MIN_PAIRS => Some(format!(
            "{} pairs with {what}; a comparison needs {MIN_PAIRS}",
            c.pairs
        )),
        _ => None,
    };
    let missing: Vec<String> = [
        few(
            team,
            "random team (files before schema 1.3 do not record it)",
        ),
        few(search, "random-search runs at the same seeds"),
    ]
    .into_iter()
    .flatten()
    .collect();
    if !missing.is_empty() {
        return (Verdict::NotEnoughData, missing.join("; "));
    }
    let (Some(team), Some(search)) = (team, search) else {
        unreachable!("both present once none is missing")
    };
    let line = |c: &Comparison| {
        format!(
            "against {}: {:.0} vs {:.0} over {} pairs, {} p = {} (above) / {} (below)",
            c.baseline,
            c.means.0,
            c.means.1,
            c.pairs,
            c.test,
            fmt_p(c.p_greater),
            fmt_p(c.p_less)
        )
    };
    let both = format!("{}; {}", line(team), line(search));
    let at_ceiling: Vec<&String> = [team, search]
        .iter()
        .filter_map(|c| c.ceiling.as_ref())
        .collect();
    let test_alone = if team.p_greater < ALPHA && search.p_greater < ALPHA {
        Verdict::Holds
    } else if team.p_less < ALPHA || search.p_less < ALPHA {
        Verdict::Contradicted
    } else {
        Verdict::NotShown
    };
    if !at_ceiling.is_empty() {
        let mut reason = String::new();
        let _ = write!(
            reason,
            "{}: the test cannot separate them. The test alone: {test_alone}; {both}",
            at_ceiling
                .iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>()
                .join("; ")
        );
        return (Verdict::AtCeiling, reason);
    }
    let reason = match test_alone {
        Verdict::Holds => format!("the final teams beat both baselines: {both}"),
        Verdict::Contradicted => format!("the final teams do worse than a baseline: {both}"),
        _ => format!("the final teams do not beat both baselines significantly: {both}"),
    };
    (test_alone, reason)
}

/// The learning verdict of each NE method with runs in `rows`.
#[must_use]
pub fn verdicts(rows: &[Row]) -> Vec<LearningResult> {
    let runs = |method: &str| -> Vec<Run> {
        rows.iter()
            .filter(|r| r.method == method)
            .filter_map(Run::of)
            .collect()
    };
    let search = runs("random-search");
    ["conventional", "cone"]
        .into_iter()
        .filter(|m| rows.iter().any(|r| r.method == *m))
        .map(|m| verdict(m, &runs(m), &search))
        .collect()
}
