//! C1 to C3: two result sets compared on their per-structure means, paired by structure
//! (paired t, or the signed-rank test where it is undefined; C3's equivalence by paired
//! TOST), the runs per structure beside them, and the ceiling that turns a verdict into
//! "at the ceiling" when both sets use up the supply.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::{
    ALPHA, CEILING, ClaimResult, Options, PairedEffect, Power, ResultSets, TestLine, Verdict,
    mean_supply, per_structure, write_missing,
};
use crate::stats::{self, Alternative};

/// Values of a result set's runs by structure.
type BySet = BTreeMap<u32, Vec<f64>>;

/// One result set as the ceiling reads it: its delivered and evaluated fractions and its
/// RRVG values (which say how many runs there are), by structure.
type CeilingSet<'a> = (&'a BySet, &'a BySet, &'a BySet);

/// Turns a two-set claim's verdict into [`Verdict::AtCeiling`] when both sets' mean supply
/// fractions over the claim's structures reach [`CEILING`], or failing that both sets'
/// mean evaluated fractions do (the supply is used up though not all delivered); the
/// test's p and g stay, and the reason names which share and keeps what the test alone
/// would say.
fn ceiling(c: &mut ClaimResult, a: CeilingSet, b: CeilingSet, names: (&str, &str)) {
    if c.verdict == Verdict::NotEnoughData {
        return;
    }
    // A share known for only some runs decides nothing (as the report's tables show "-").
    let known = |f: &BySet, r: &BySet| {
        c.structures
            .iter()
            .all(|s| f.get(s).map_or(0, Vec::len) == r.get(s).map_or(0, Vec::len))
    };
    // A mean of fractions that are exactly 0.9 can round below it.
    let reaches = |f: f64| f >= CEILING - 1e-12;
    for (pick, verb) in [(0, "deliver"), (1, "evaluate")] {
        let (fa, fb) = if pick == 0 { (a.0, b.0) } else { (a.1, b.1) };
        if !known(fa, a.2) || !known(fb, b.2) {
            continue;
        }
        let (Some(ma), Some(mb)) = (
            mean_supply(fa, &c.structures),
            mean_supply(fb, &c.structures),
        ) else {
            continue;
        };
        if reaches(ma) && reaches(mb) {
            c.reason = format!(
                "both sets {verb} >= {:.0}% of the valued rocks ({} {:.1}%, {} {:.1}%){}; the test \
                 cannot separate them. The test alone: {}, {}",
                100.0 * CEILING,
                names.0,
                100.0 * ma,
                names.1,
                100.0 * mb,
                if pick == 1 {
                    ": the supply is used up, what is not delivered is stranded"
                } else {
                    ""
                },
                c.verdict,
                c.reason
            );
            c.verdict = Verdict::AtCeiling;
            return;
        }
    }
}

/// Structures (of 0..9) both sets have runs in, those missing from either, and the paired
/// means.
fn aligned(
    a: &BTreeMap<u32, Vec<f64>>,
    b: &BTreeMap<u32, Vec<f64>>,
) -> (Vec<u32>, Vec<u32>, Vec<f64>, Vec<f64>) {
    let has = |m: &BTreeMap<u32, Vec<f64>>, s: u32| m.get(&s).is_some_and(|v| !v.is_empty());
    let (both, missing): (Vec<u32>, Vec<u32>) = (0..10).partition(|&s| has(a, s) && has(b, s));
    let ma = both.iter().map(|s| stats::mean(&a[s])).collect();
    let mb = both.iter().map(|s| stats::mean(&b[s])).collect();
    (both, missing, ma, mb)
}

/// Fewest structures a paired test of per-structure means is run on.
const MIN_STRUCTURES: usize = 3;

/// The test name the paired claims' reasons use when the signed-rank test decides.
const WILCOXON_FALLBACK: &str =
    "Wilcoxon signed-rank (the paired t is undefined: every per-structure difference is the same)";

/// The paired effect and power of per-structure means `ma` against `mb`, where the paired
/// t is defined.
fn paired_effect(ma: &[f64], mb: &[f64]) -> (Option<PairedEffect>, Option<Power>) {
    let n = ma.len();
    let effect = stats::paired_t(ma, mb, Alternative::Greater)
        .ok()
        .and_then(|t| {
            let d = stats::paired_difference(ma, mb, 0.95).ok()?;
            let (d_z, lo, hi) = stats::d_z_interval(t.statistic, n, 0.90);
            Some(PairedEffect {
                d_z,
                d_z_interval: (lo, hi),
                mean: d.mean,
                mean_interval: (d.lower, d.upper),
            })
        });
    let power = stats::min_detectable_d_z(n, ALPHA, 0.8).map(|d_z| {
        let diffs: Vec<f64> = ma.iter().zip(mb).map(|(a, b)| a - b).collect();
        let sd = stats::variance(&diffs).sqrt();
        Power::PairedT {
            pairs: n,
            d_z,
            rrvg: (sd > 0.0).then_some(d_z * sd),
        }
    });
    (effect, power)
}

/// Fills the common parts of a two-set claim: alignment, the paper's unpaired t, the paired
/// tests in both directions, the test that decides, the effect, the power and the run-level
/// table. Returns the deciding test's one-sided p-values (a > b, a < b), or `None` if the
/// design or the data leave nothing to decide.
fn two_sets(
    c: &mut ClaimResult,
    a: &BTreeMap<u32, Vec<f64>>,
    b: &BTreeMap<u32, Vec<f64>>,
    names: (&str, &str),
) -> Option<(f64, f64, Vec<f64>, Vec<f64>)> {
    let (both, missing, ma, mb) = aligned(a, b);
    c.structures.clone_from(&both);
    c.missing = missing;
    if both.len() < MIN_STRUCTURES {
        c.verdict = Verdict::CannotDecide;
        c.reason = format!(
            "{} structures have runs of both {} and {}; the paired test needs {MIN_STRUCTURES}",
            both.len(),
            names.0,
            names.1
        );
        return None;
    }
    let t = [Alternative::Greater, Alternative::Less].map(|alt| stats::paired_t(&ma, &mb, alt));
    let w = [Alternative::Greater, Alternative::Less]
        .map(|alt| stats::wilcoxon_signed_rank(&ma, &mb, alt));
    for (label, r) in [
        ("paired t, one-sided (greater)", &t[0]),
        ("paired t, one-sided (less)", &t[1]),
        ("Wilcoxon signed-rank, one-sided (greater)", &w[0]),
        ("Wilcoxon signed-rank, one-sided (less)", &w[1]),
    ] {
        if let Ok(r) = r {
            c.line(label, r);
        }
    }
    // The paired t decides; when the differences have no spread (t undefined) the
    // signed-rank test, which only needs their signs, does, and is named.
    let decide = match (&t, &w) {
        ([Ok(g), Ok(l)], _) => Some(("paired t", g.p_value, l.p_value)),
        (_, [Ok(g), Ok(l)]) => Some((WILCOXON_FALLBACK, g.p_value, l.p_value)),
        _ => None,
    };
    let Some((test, p_greater, p_less)) = decide else {
        c.verdict = Verdict::NotEnoughData;
        "every per-structure difference is zero: there is nothing to test"
            .clone_into(&mut c.reason);
        return None;
    };
    c.decided_by = Some(test.to_owned());
    if let Ok(t) = stats::student_t(&ma, &mb) {
        c.line("as in the paper: independent t (pooled), two-sided", &t);
    }
    (c.effect, c.power) = paired_effect(&ma, &mb);
    c.per_structure = per_structure(&both, a, b, Alternative::Greater);
    Some((p_greater, p_less, ma, mb))
}

fn directional(
    c: &mut ClaimResult,
    a: &BTreeMap<u32, Vec<f64>>,
    b: &BTreeMap<u32, Vec<f64>>,
    names: (&str, &str),
) -> Option<usize> {
    let (p_greater, p_less, ma, mb) = two_sets(c, a, b, names)?;
    let test = c.decided_by.clone().unwrap_or_default();
    let ahead = ma.iter().zip(&mb).filter(|(x, y)| x > y).count();
    if p_greater < ALPHA {
        c.verdict = Verdict::Holds;
        c.p_value = Some(p_greater);
        c.reason = format!(
            "{} gather more than {} ({test}, one-sided p = {p_greater:.2e} < {ALPHA})",
            names.0, names.1
        );
    } else if p_less < ALPHA {
        c.verdict = Verdict::Contradicted;
        c.p_value = Some(p_less);
        c.reason = format!(
            "{} gather less than {} ({test}, one-sided p = {p_less:.2e} < {ALPHA})",
            names.0, names.1
        );
    } else {
        c.verdict = Verdict::NotShown;
        c.p_value = Some(p_greater);
        c.reason = format!(
            "no significant difference either way ({test}, one-sided p = {p_greater:.3} \
             for more, {p_less:.3} for less)"
        );
    }
    write_missing(c);
    Some(ahead)
}

pub(super) fn c1(sets: &ResultSets) -> ClaimResult {
    let mut c = ClaimResult::new(
        "C1",
        "specialized heuristic groups gather more than non-specialized ones",
        "Table 8; t-test p = 0.00003",
    );
    let names = ("specialized groups", "non-specialized groups");
    c.needs = format!("{MIN_STRUCTURES} structures with runs of both sets");
    directional(&mut c, &sets.specialized, &sets.non_specialized, names);
    ceiling(
        &mut c,
        (
            &sets.supply.specialized,
            &sets.evaluated.specialized,
            &sets.specialized,
        ),
        (
            &sets.supply.non_specialized,
            &sets.evaluated.non_specialized,
            &sets.non_specialized,
        ),
        names,
    );
    c
}

pub(super) fn c2(sets: &ResultSets) -> ClaimResult {
    let mut c = ClaimResult::new(
        "C2",
        "CONE gathers more than conventional NE in every one of the 10 structures",
        "Table 9; t-test p = 0.00007",
    );
    "all 10 structures with runs of both methods".clone_into(&mut c.needs);
    let Some(ahead) = directional(
        &mut c,
        &sets.cone,
        &sets.conventional,
        ("CONE", "conventional NE"),
    ) else {
        return c;
    };
    let n = c.structures.len();
    let _ = write!(c.reason, "; CONE ahead in {ahead} of {n} structures");
    if c.verdict == Verdict::Holds && n == 10 && ahead < n {
        // The claim is about every structure: overall significance is not enough.
        c.verdict = Verdict::NotShown;
        c.reason.push_str(" (the claim is about every structure)");
    } else if n < 10 && c.verdict != Verdict::Contradicted {
        // Fewer than ten structures can contradict the claim but never show it.
        c.verdict = Verdict::CannotDecide;
        let _ = write!(
            c.reason,
            " (the claim is about all ten structures: {n} can contradict it, never show it)"
        );
    }
    ceiling(
        &mut c,
        (&sets.supply.cone, &sets.evaluated.cone, &sets.cone),
        (
            &sets.supply.conventional,
            &sets.evaluated.conventional,
            &sets.conventional,
        ),
        ("CONE", "conventional NE"),
    );
    c
}

pub(super) fn c3(sets: &ResultSets, options: Options) -> ClaimResult {
    let mut c = ClaimResult::new(
        "C3",
        "conventional NE does no better than the specialized heuristic",
        "t-test p = 0.32 (read by the paper as no difference)",
    );
    c.needs = format!("{MIN_STRUCTURES} structures with runs of both sets");
    let Some((p_better, p_worse, conv, spec)) = two_sets(
        &mut c,
        &sets.conventional,
        &sets.specialized,
        ("conventional NE", "specialized groups"),
    ) else {
        return c;
    };
    let deciding = c.decided_by.clone().unwrap_or_default();
    let margin = options.equivalence_margin * stats::mean(&spec);
    let tost = stats::tost_paired(&conv, &spec, -margin, margin).ok();
    if let Some(t) = &tost {
        c.tests.push(TestLine {
            name: format!(
                "paired TOST, equivalence within +-{margin:.0} ({:.0}% of the specialized mean)",
                100.0 * options.equivalence_margin
            ),
            statistic: t.lower.statistic.min(-t.upper.statistic),
            p_value: t.p_value,
        });
    }
    if p_better < ALPHA {
        c.verdict = Verdict::Contradicted;
        c.p_value = Some(p_better);
        c.reason = format!(
            "conventional NE gathers more than the specialized heuristic ({deciding}, one-sided \
             p = {p_better:.2e} < {ALPHA})"
        );
    } else if p_worse < ALPHA {
        c.verdict = Verdict::Holds;
        c.p_value = Some(p_worse);
        c.reason = format!(
            "conventional NE gathers less than the specialized heuristic ({deciding}, one-sided \
             p = {p_worse:.2e} < {ALPHA})"
        );
    } else if let Some(t) = tost.filter(|t| t.p_value < ALPHA) {
        c.verdict = Verdict::Holds;
        c.p_value = Some(t.p_value);
        c.decided_by = Some("paired TOST".to_owned());
        c.reason = format!(
            "conventional NE and the specialized heuristic are equivalent within +-{margin:.0} \
             RRVG (paired TOST p = {:.2e} < {ALPHA}); not better (one-sided p = {p_better:.3})",
            t.p_value
        );
    } else {
        c.verdict = Verdict::NotShown;
        c.p_value = Some(p_better);
        c.reason = format!(
            "conventional NE is not shown better ({deciding}, one-sided p = {p_better:.3}), nor worse \
             (p = {p_worse:.3}), nor equivalent within +-{margin:.0} RRVG (TOST p = {}): \
             absence of a difference is not evidence of none",
            tost.map_or("undefined".to_owned(), |t| format!("{:.3}", t.p_value))
        );
    }
    write_missing(&mut c);
    ceiling(
        &mut c,
        (
            &sets.supply.conventional,
            &sets.evaluated.conventional,
            &sets.conventional,
        ),
        (
            &sets.supply.specialized,
            &sets.evaluated.specialized,
            &sets.specialized,
        ),
        ("conventional NE", "specialized groups"),
    );
    c
}
