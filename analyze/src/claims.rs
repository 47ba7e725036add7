//! The paper's claims C1-C7 (`shared/spec/paper-claims.md`) tested on a set of results,
//! with verdicts a reviewer can defend:
//!
//! - a directional claim is tested one-sided in its own direction: it *holds* when that test
//!   is significant, is *contradicted* when the opposite one-sided test is, and is otherwise
//!   *not shown*; with too few structures it has *not enough data*;
//! - the samples are the per-structure means of each result set, over the structures both
//!   sets have, paired by structure (paired t decides; Wilcoxon signed-rank beside it), with
//!   the paper's unpaired t-test on the same means kept and labelled "as in the paper";
//! - a "no better than" claim (C3) holds when the other method is significantly worse, or
//!   equivalent within a stated margin (paired TOST); it is contradicted when it is
//!   significantly better;
//! - run-level evidence: per structure, a one-sided Mann-Whitney U on the runs, Holm-corrected
//!   across structures;
//! - C4 tests the paper's best group against every other group run at the structure (Holm
//!   over those alternatives, then across structures), not against the best one chosen on
//!   the same runs;
//! - C5 and C6 are decided on the runs at the structure they name, by the share showing the
//!   caste and its exact (Clopper-Pearson) 95% interval;
//! - a claim whose two sets both gather 90% or more of the valued rocks, or both evaluate
//!   90% or more of them, is *at the ceiling*.
//!
//! ```
//! use std::collections::BTreeMap;
//! use redrock_analyze::claims::{ResultSets, Verdict, evaluate, Options};
//!
//! let mut sets = ResultSets::default();
//! for s in 0..10u32 {
//!     let base = 3000.0 + 40.0 * f64::from(s);
//!     sets.specialized.insert(s, vec![base + 500.0, base + 520.0, base + 480.0]);
//!     sets.non_specialized.insert(s, vec![base, base + 30.0, base - 20.0]);
//! }
//! let c1 = &evaluate(&sets, Options::default())[0];
//! assert_eq!(c1.verdict, Verdict::Holds);
//! ```

use std::collections::BTreeMap;
use std::fmt::{self, Write as _};

use crate::stats::{self, Alternative};

mod c4;
mod castes;
use c4::c4;
pub use c4::c4_runs_needed;
use castes::{c5, c6};

/// Significance level of every test (section 10: 0.05).
pub const ALPHA: f64 = 0.05;

/// The paper's best heuristic group type per structure 0..9 (Table 7).
pub const PAPER_BEST_GROUPS: [&str; 10] = ["P", "U", "R", "R", "O", "R", "P", "Q", "R", "Q"];

/// A claim's verdict on this data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The data support the claim at alpha = 0.05.
    Holds,
    /// The data show the opposite at alpha = 0.05.
    Contradicted,
    /// Neither: the data do not decide.
    NotShown,
    /// Too few results to test.
    NotEnoughData,
    /// Both result sets gather nearly all the valued rocks there are
    /// ([`CEILING`] of the supply or more): the task saturates, and no test can separate
    /// them. The test is still run and reported.
    AtCeiling,
    /// The design (structures, runs per cell) cannot reach one of the claim's decisive
    /// verdicts, whatever the data: the reason says what it would need.
    CannotDecide,
}

/// The mean supply fraction (RRVG / valued rocks) from which a result set is at the
/// ceiling: at or above it for both sets, a claim's verdict is [`Verdict::AtCeiling`].
pub const CEILING: f64 = 0.9;

impl Verdict {
    /// The verdict as the report spells it.
    #[must_use]
    pub fn word(self) -> &'static str {
        match self {
            Self::Holds => "holds",
            Self::Contradicted => "contradicted",
            Self::NotShown => "not shown",
            Self::NotEnoughData => "not enough data",
            Self::AtCeiling => "at the ceiling",
            Self::CannotDecide => "cannot be decided with this design",
        }
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.word())
    }
}

/// One neuro-evolution run's test team, as the caste claims read it.
#[derive(Debug, Clone, PartialEq)]
pub struct Team {
    /// The run's degree of structure.
    pub structure: u32,
    /// Its test RRVG.
    pub rrvg: f64,
    /// The test team's caste by the > 50% rule (`None`: no caste).
    pub caste: Option<String>,
}

/// The results a claim is tested on: test-simulation RRVG of every run, by structure.
#[derive(Debug, Clone, Default)]
pub struct ResultSets {
    /// Runs of specialized heuristic group types.
    pub specialized: BTreeMap<u32, Vec<f64>>,
    /// Runs of non-specialized heuristic group types.
    pub non_specialized: BTreeMap<u32, Vec<f64>>,
    /// Conventional NE runs.
    pub conventional: BTreeMap<u32, Vec<f64>>,
    /// CONE runs.
    pub cone: BTreeMap<u32, Vec<f64>>,
    /// Heuristic runs by structure and group type.
    pub groups: BTreeMap<u32, BTreeMap<String, Vec<f64>>>,
    /// Conventional NE runs' test teams.
    pub conventional_teams: Vec<Team>,
    /// CONE runs' test teams.
    pub cone_teams: Vec<Team>,
    /// The supply fraction (RRVG / valued rocks) of each run of the four sets above, by
    /// structure; a run whose supply is unknown is not in it.
    pub supply: SupplyFractions,
    /// The evaluated fraction (distinct valued rocks evaluated / valued rocks) of each run,
    /// by structure; a run whose count is unknown is not in it.
    pub evaluated: SupplyFractions,
}

/// Supply fractions of the runs of each result set, by structure.
#[derive(Debug, Clone, Default)]
pub struct SupplyFractions {
    /// Specialized heuristic groups.
    pub specialized: BTreeMap<u32, Vec<f64>>,
    /// Non-specialized heuristic groups.
    pub non_specialized: BTreeMap<u32, Vec<f64>>,
    /// Conventional NE.
    pub conventional: BTreeMap<u32, Vec<f64>>,
    /// CONE.
    pub cone: BTreeMap<u32, Vec<f64>>,
}

/// The mean supply fraction of the runs of `set` at `structures`; `None` when any of those
/// structures has none (a supply unknown for part of the set decides nothing).
#[must_use]
pub fn mean_supply(set: &BTreeMap<u32, Vec<f64>>, structures: &[u32]) -> Option<f64> {
    let mut all = Vec::new();
    for s in structures {
        let v = set.get(s).filter(|v| !v.is_empty())?;
        all.extend_from_slice(v);
    }
    (!all.is_empty()).then(|| stats::mean(&all))
}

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

/// The group type with the highest mean RRVG among `groups` (ties to the alphabetically
/// first): Table 7's best group at one structure.
#[must_use]
pub fn best_group(groups: &BTreeMap<String, Vec<f64>>) -> Option<String> {
    groups
        .iter()
        .filter(|(_, v)| !v.is_empty())
        .map(|(g, v)| (g.as_str(), stats::mean(v)))
        .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(a.0)))
        .map(|(g, _)| g.to_owned())
}

/// Settings of the claim tests.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// C3's equivalence margin, as a fraction of the specialized heuristic's mean RRVG.
    pub equivalence_margin: f64,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            equivalence_margin: 0.1,
        }
    }
}

/// One named test's result, for the report.
#[derive(Debug, Clone, PartialEq)]
pub struct TestLine {
    /// What was tested, e.g. "paired t, one-sided (greater)".
    pub name: String,
    /// The statistic.
    pub statistic: f64,
    /// Its p-value.
    pub p_value: f64,
}

/// Run-level evidence in one structure.
#[derive(Debug, Clone, PartialEq)]
pub struct StructureTest {
    /// Degree of structure.
    pub structure: u32,
    /// Runs in each set.
    pub runs: (usize, usize),
    /// Mean RRVG of each set.
    pub means: (f64, f64),
    /// One-sided Mann-Whitney U in the claim's direction.
    pub u: f64,
    /// Its p-value.
    pub p_value: f64,
    /// Holm-adjusted across the structures of the table.
    pub p_holm: f64,
}

/// The effect of a paired claim: the per-structure differences (claim direction first)
/// as Cohen's `d_z` and as a mean, each with its two-sided 90% interval. 90% because the
/// claims' tests are one-sided at 0.05: the interval excludes 0 on one side exactly when the
/// one-sided paired t on that side is significant, and it is the interval a paired TOST
/// at 0.05 reads (C3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedEffect {
    /// Cohen's `d_z`: the mean difference over the differences' sd.
    pub d_z: f64,
    /// Its 90% interval, by inverting the noncentral t.
    pub d_z_interval: (f64, f64),
    /// The mean difference, RRVG.
    pub mean: f64,
    /// Its 90% interval (the t interval).
    pub mean_interval: (f64, f64),
}

/// What a design detects with 80% power at alpha 0.05, one-sided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Power {
    /// The paired t on `pairs` pairs: the smallest `d_z`, and what that is in RRVG at the
    /// observed sd of the differences (`None` without spread).
    PairedT {
        /// Pairs (structures).
        pairs: usize,
        /// The smallest `d_z` detected with 80% power.
        d_z: f64,
        /// `d_z` times the observed sd of the differences.
        rrvg: Option<f64>,
    },
    /// The exact binomial test on `runs` runs: the smallest share of runs showing the
    /// caste that it detects with 80% power.
    Binomial {
        /// Runs at the claim's structure.
        runs: usize,
        /// The smallest share.
        share: f64,
    },
}

impl fmt::Display for Power {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::PairedT { pairs, d_z, rrvg } => {
                write!(f, "d_z >= {d_z:.2} over {pairs} structures")?;
                if let Some(r) = rrvg {
                    write!(f, " (about {r:.0} RRVG at the observed spread)")?;
                }
                Ok(())
            }
            Self::Binomial { runs, share } => {
                write!(f, "a share >= {share:.2} of {runs} runs")
            }
        }
    }
}

/// One claim tested.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimResult {
    /// C1..C7.
    pub id: &'static str,
    /// The claim in testable form.
    pub statement: &'static str,
    /// The paper's own evidence for it.
    pub paper: &'static str,
    /// The verdict on this data.
    pub verdict: Verdict,
    /// Why: the deciding test and what it found, in words.
    pub reason: String,
    /// Structures in the test (both sets have runs there).
    pub structures: Vec<u32>,
    /// Structures missing from one set or the other.
    pub missing: Vec<u32>,
    /// The deciding p-value.
    pub p_value: Option<f64>,
    /// The test that decided (its p is `p_value`).
    pub decided_by: Option<String>,
    /// The paired effect of the per-structure means (claim direction first), where the
    /// paired t is defined.
    pub effect: Option<PairedEffect>,
    /// What the design can detect at 80% power, where that has a closed form.
    pub power: Option<Power>,
    /// The smallest design that can decide the claim (structures, runs per cell).
    pub needs: String,
    /// Every test reported.
    pub tests: Vec<TestLine>,
    /// Run-level evidence per structure.
    pub per_structure: Vec<StructureTest>,
}

impl ClaimResult {
    fn new(id: &'static str, statement: &'static str, paper: &'static str) -> Self {
        Self {
            id,
            statement,
            paper,
            verdict: Verdict::NotEnoughData,
            reason: String::new(),
            structures: Vec::new(),
            missing: Vec::new(),
            p_value: None,
            decided_by: None,
            effect: None,
            power: None,
            needs: String::new(),
            tests: Vec::new(),
            per_structure: Vec::new(),
        }
    }

    fn line(&mut self, name: impl Into<String>, r: &stats::TestResult) {
        self.tests.push(TestLine {
            name: name.into(),
            statistic: r.statistic,
            p_value: r.p_value,
        });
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

/// Per structure, one-sided Mann-Whitney U (`a` against `b` under `alt`) on the runs, with
/// Holm's correction across the structures tested.
fn per_structure(
    structures: &[u32],
    a: &BTreeMap<u32, Vec<f64>>,
    b: &BTreeMap<u32, Vec<f64>>,
    alt: Alternative,
) -> Vec<StructureTest> {
    let mut rows: Vec<StructureTest> = structures
        .iter()
        .filter_map(|s| {
            let (x, y) = (&a[s], &b[s]);
            let u = stats::mann_whitney_u_alt(x, y, alt).ok()?;
            Some(StructureTest {
                structure: *s,
                runs: (x.len(), y.len()),
                means: (stats::mean(x), stats::mean(y)),
                u: u.statistic,
                p_value: u.p_value,
                p_holm: f64::NAN,
            })
        })
        .collect();
    holm_into(&mut rows, |r| r.p_value);
    rows
}

/// Holm's correction over one family of tests: each row's `p` (its raw p, or a p already
/// adjusted within a smaller family) adjusted over `rows`, into `p_holm`.
fn holm_into(rows: &mut [StructureTest], p: fn(&StructureTest) -> f64) {
    let adjusted = stats::holm(&rows.iter().map(p).collect::<Vec<_>>());
    for (r, q) in rows.iter_mut().zip(adjusted) {
        r.p_holm = q;
    }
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

fn write_missing(c: &mut ClaimResult) {
    if c.missing.is_empty() {
        return;
    }
    let list: Vec<String> = c.missing.iter().map(u32::to_string).collect();
    let _ = write!(
        c.reason,
        "; structures {} are missing from one set or both",
        list.join(", ")
    );
}

fn c1(sets: &ResultSets) -> ClaimResult {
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

fn c2(sets: &ResultSets) -> ClaimResult {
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

fn c3(sets: &ResultSets, options: Options) -> ClaimResult {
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

fn c7(sets: &ResultSets) -> ClaimResult {
    let mut c = ClaimResult::new(
        "C7",
        "all four result sets (per-structure means) pass a normality test",
        "Kolmogorov-Smirnov P = 0.72, 0.99, 1.0, 0.98",
    );
    let names = ["specialized", "non-specialized", "conventional NE", "CONE"];
    let mut rejected = Vec::new();
    let mut tested = 0;
    for (name, set) in names.iter().zip([
        &sets.specialized,
        &sets.non_specialized,
        &sets.conventional,
        &sets.cone,
    ]) {
        let means: Vec<f64> = set
            .values()
            .filter(|v| !v.is_empty())
            .map(|v| stats::mean(v))
            .collect();
        let (Ok(sw), Ok(lf)) = (stats::shapiro_wilk(&means), stats::lilliefors(&means)) else {
            continue;
        };
        tested += 1;
        if let Ok(ks) = stats::ks_normal(&means) {
            c.line(
                format!("{name}: as in the paper: Kolmogorov-Smirnov, parameters from the sample"),
                &ks,
            );
        }
        c.line(format!("{name}: Lilliefors"), &lf);
        c.line(format!("{name}: Shapiro-Wilk"), &sw);
        if sw.p_value < ALPHA || lf.p_value < ALPHA {
            rejected.push(*name);
        }
    }
    "4 structures in each of the four result sets".clone_into(&mut c.needs);
    if tested < 4 {
        c.verdict = Verdict::CannotDecide;
        c.reason =
            format!("{tested} of the 4 sets have the 4 or more per-structure means the tests need");
    } else if rejected.is_empty() {
        c.verdict = Verdict::Holds;
        "no set is rejected by Shapiro-Wilk or Lilliefors at 0.05 (which does not \
                    prove normality)"
            .clone_into(&mut c.reason);
    } else {
        c.verdict = Verdict::Contradicted;
        c.reason = format!("rejected at 0.05: {}", rejected.join(", "));
    }
    c
}

/// Every claim, C1 to C7, tested on `sets`.
#[must_use]
pub fn evaluate(sets: &ResultSets, options: Options) -> Vec<ClaimResult> {
    vec![
        c1(sets),
        c2(sets),
        c3(sets, options),
        c4(sets),
        c5(sets),
        c6(sets),
        c7(sets),
    ]
}

#[cfg(test)]
mod tests;
