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
//! - a claim whose two sets both gather 90% or more of the valued rocks is *at the ceiling*.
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

use crate::stats::{self, Alternative, EffectSize};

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

/// Turns a two-set claim's verdict into [`Verdict::AtCeiling`] when both sets' mean supply
/// fractions over the claim's structures reach [`CEILING`]; the test's p and g stay, and
/// the reason keeps what the test alone would say.
fn ceiling(
    c: &mut ClaimResult,
    (a, ra): (&BySet, &BySet),
    (b, rb): (&BySet, &BySet),
    names: (&str, &str),
) {
    if c.verdict == Verdict::NotEnoughData {
        return;
    }
    // A supply known for only some runs decides nothing (as the report's tables show "-").
    let known = |f: &BySet, r: &BySet| {
        c.structures
            .iter()
            .all(|s| f.get(s).map_or(0, Vec::len) == r.get(s).map_or(0, Vec::len))
    };
    if !known(a, ra) || !known(b, rb) {
        return;
    }
    let (Some(fa), Some(fb)) = (mean_supply(a, &c.structures), mean_supply(b, &c.structures))
    else {
        return;
    };
    // A mean of fractions that are exactly 0.9 can round below it.
    let reaches = |f: f64| f >= CEILING - 1e-12;
    if reaches(fa) && reaches(fb) {
        c.reason = format!(
            "both sets gather >= {:.0}% of the valued rocks ({} {:.1}%, {} {:.1}%); the test \
             cannot separate them. The test alone: {}, {}",
            100.0 * CEILING,
            names.0,
            100.0 * fa,
            names.1,
            100.0 * fb,
            c.verdict,
            c.reason
        );
        c.verdict = Verdict::AtCeiling;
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
    /// Effect size (Hedges' g of the per-structure means, claim direction first).
    pub effect: Option<EffectSize>,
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
            effect: None,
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

/// Fills the common parts of a two-set claim: alignment, the paper's unpaired t, the paired
/// tests in both directions, the effect size and the run-level table. Returns the paired
/// t-tests' one-sided p-values (a > b, a < b), or `None` if there is too little data.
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
        c.verdict = Verdict::NotEnoughData;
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
    // signed-rank test, which only needs their signs, does.
    let decide = match (&t, &w) {
        ([Ok(g), Ok(l)], _) | (_, [Ok(g), Ok(l)]) => Some((g.p_value, l.p_value)),
        _ => None,
    };
    let Some((p_greater, p_less)) = decide else {
        c.verdict = Verdict::NotEnoughData;
        "every per-structure difference is zero: there is nothing to test"
            .clone_into(&mut c.reason);
        return None;
    };
    if let Ok(t) = stats::student_t(&ma, &mb) {
        c.line("as in the paper: independent t (pooled), two-sided", &t);
    }
    c.effect = stats::hedges_g(&ma, &mb).ok();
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
    let ahead = ma.iter().zip(&mb).filter(|(x, y)| x > y).count();
    if p_greater < ALPHA {
        c.verdict = Verdict::Holds;
        c.p_value = Some(p_greater);
        c.reason = format!(
            "{} gather more than {} (paired t, one-sided p = {p_greater:.2e} < {ALPHA})",
            names.0, names.1
        );
    } else if p_less < ALPHA {
        c.verdict = Verdict::Contradicted;
        c.p_value = Some(p_less);
        c.reason = format!(
            "{} gather less than {} (paired t, one-sided p = {p_less:.2e} < {ALPHA})",
            names.0, names.1
        );
    } else {
        c.verdict = Verdict::NotShown;
        c.p_value = Some(p_greater);
        c.reason = format!(
            "no significant difference either way (paired t, one-sided p = {p_greater:.3} \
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
    directional(&mut c, &sets.specialized, &sets.non_specialized, names);
    ceiling(
        &mut c,
        (&sets.supply.specialized, &sets.specialized),
        (&sets.supply.non_specialized, &sets.non_specialized),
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
    if c.verdict == Verdict::Holds && (n < 10 || ahead < n) {
        // The claim is about every structure: overall significance is not enough.
        c.verdict = Verdict::NotShown;
        c.reason.push_str(if n < 10 {
            " (the claim is about all ten structures)"
        } else {
            " (the claim is about every structure)"
        });
    }
    ceiling(
        &mut c,
        (&sets.supply.cone, &sets.cone),
        (&sets.supply.conventional, &sets.conventional),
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
    let Some((p_better, p_worse, conv, spec)) = two_sets(
        &mut c,
        &sets.conventional,
        &sets.specialized,
        ("conventional NE", "specialized groups"),
    ) else {
        return c;
    };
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
            "conventional NE gathers more than the specialized heuristic (paired t, one-sided \
             p = {p_better:.2e} < {ALPHA})"
        );
    } else if p_worse < ALPHA {
        c.verdict = Verdict::Holds;
        c.p_value = Some(p_worse);
        c.reason = format!(
            "conventional NE gathers less than the specialized heuristic (paired t, one-sided \
             p = {p_worse:.2e} < {ALPHA})"
        );
    } else if let Some(t) = tost.filter(|t| t.p_value < ALPHA) {
        c.verdict = Verdict::Holds;
        c.p_value = Some(t.p_value);
        c.reason = format!(
            "conventional NE and the specialized heuristic are equivalent within +-{margin:.0} \
             RRVG (paired TOST p = {:.2e} < {ALPHA}); not better (one-sided p = {p_better:.3})",
            t.p_value
        );
    } else {
        c.verdict = Verdict::NotShown;
        c.p_value = Some(p_better);
        c.reason = format!(
            "conventional NE is not shown better (paired t, one-sided p = {p_better:.3}), nor worse \
             (p = {p_worse:.3}), nor equivalent within +-{margin:.0} RRVG (TOST p = {}): \
             absence of a difference is not evidence of none",
            tost.map_or("undefined".to_owned(), |t| format!("{:.3}", t.p_value))
        );
    }
    write_missing(&mut c);
    ceiling(
        &mut c,
        (&sets.supply.conventional, &sets.conventional),
        (&sets.supply.specialized, &sets.specialized),
        ("conventional NE", "specialized groups"),
    );
    c
}

fn c4(sets: &ResultSets) -> ClaimResult {
    let mut c = ClaimResult::new(
        "C4",
        "the best heuristic group types are P, U, R, R, O, R, P, Q, R, Q for structures 0..9",
        "Table 7",
    );
    // Per structure: our best group, and whether the paper's group is significantly worse
    // than any of the other 26. Choosing the best group and then testing it against the
    // paper's on the same runs would favour "worse"; instead every alternative is tested
    // (one-sided Mann-Whitney U, alternative > paper's), Holm-corrected over the
    // alternatives at the structure, and the structures' smallest adjusted p again across
    // the structures tested.
    let mut matches = 0;
    let mut mismatched = Vec::new();
    for s in 0..10u32 {
        let Some(groups) = sets.groups.get(&s).filter(|g| !g.is_empty()) else {
            c.missing.push(s);
            continue;
        };
        c.structures.push(s);
        let best = best_group(groups).unwrap_or_default();
        let paper = PAPER_BEST_GROUPS[s as usize];
        let Some(theirs) = groups.get(paper) else {
            // The paper's group was not run here: nothing to test at this structure.
            c.structures.pop();
            c.missing.push(s);
            continue;
        };
        if best == paper {
            matches += 1;
        }
        let mut their = BTreeMap::new();
        their.insert(s, theirs.clone());
        let mut alternatives: Vec<StructureTest> = groups
            .iter()
            .filter(|(g, _)| g.as_str() != paper)
            .filter_map(|(_, v)| {
                let mut ours = BTreeMap::new();
                ours.insert(s, v.clone());
                per_structure(&[s], &ours, &their, Alternative::Greater).pop()
            })
            .collect();
        holm_into(&mut alternatives, |r| r.p_value);
        if let Some(row) = alternatives
            .iter()
            .min_by(|a, b| a.p_holm.total_cmp(&b.p_holm))
        {
            mismatched.push(row.clone());
        }
    }
    // Holm across every structure tested (choosing only those whose best group differs
    // from the paper's would pick the family from the same data).
    holm_into(&mut mismatched, |r| r.p_holm);
    let worse = mismatched.iter().filter(|r| r.p_holm < ALPHA).count();
    // The table lists the structures where the paper's group is not the best here.
    mismatched.retain(|r| {
        sets.groups.get(&r.structure).is_some_and(|g| {
            let best = g
                .iter()
                .map(|(name, v)| (name.as_str(), stats::mean(v)))
                .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(a.0)))
                .map(|(name, _)| name);
            best != Some(PAPER_BEST_GROUPS[r.structure as usize])
        })
    });
    c.per_structure = mismatched;
    let n = c.structures.len();
    c.reason = format!("the paper's best group is the best here in {matches} of {n} structures");
    if worse > 0 {
        c.verdict = Verdict::Contradicted;
        let _ = write!(
            c.reason,
            "; in {worse} the paper's group gathers significantly less than another group \
             (Mann-Whitney U, one-sided, Holm-corrected over every other group run there and \
             across the structures)"
        );
    } else if n == 10 && matches == 10 {
        c.verdict = Verdict::Holds;
    } else if n < 10 {
        c.verdict = Verdict::NotEnoughData;
        write_missing(&mut c);
        c.reason
            .push_str(" (the claim is about all ten structures)");
    } else {
        c.verdict = Verdict::NotShown;
        c.reason.push_str(
            "; the paper's group is nowhere significantly worse than another (Holm-corrected \
             over every other group run there and across the structures)",
        );
    }
    c
}

/// The best team of a method by test RRVG.
fn best_team(teams: &[Team]) -> Option<&Team> {
    teams.iter().max_by(|a, b| a.rrvg.total_cmp(&b.rrvg))
}

fn castes_among(teams: &[Team], caste: Option<&str>) -> (usize, usize) {
    (
        teams.iter().filter(|t| t.caste.as_deref() == caste).count(),
        teams.len(),
    )
}

fn caste_words(caste: Option<&str>) -> String {
    caste.map_or("no caste".to_owned(), |c| format!("a {c} caste"))
}

/// A caste claim, decided on the runs at the structure its statement names: the share of
/// them whose test team is `caste` (`None`: no caste), with its exact 95% interval. It
/// holds when most runs show it with the interval above one half, is contradicted when the
/// interval is below one half, and is otherwise not shown. The single best run at any
/// structure, the paper's illustration, is reported beside.
fn caste_claim(
    c: &mut ClaimResult,
    teams: &[Team],
    structure: u32,
    caste: Option<&str>,
    method: &str,
) {
    let at: Vec<_> = teams
        .iter()
        .filter(|t| t.structure == structure)
        .cloned()
        .collect();
    let (k, n) = castes_among(&at, caste);
    let shows = caste_words(caste);
    let Some(share) = stats::clopper_pearson(k, n, 0.95) else {
        c.verdict = Verdict::NotEnoughData;
        c.missing.push(structure);
        c.reason = format!("no {method} runs at structure {structure}");
        return;
    };
    c.structures.push(structure);
    let greater = stats::binomial_test(k, n, 0.5, true).unwrap_or(1.0);
    let less = stats::binomial_test(k, n, 0.5, false).unwrap_or(1.0);
    c.tests.push(TestLine {
        name: format!(
            "exact binomial, one-sided: more than half of the runs at structure {structure} show {shows}"
        ),
        statistic: share.share,
        p_value: greater,
    });
    c.tests.push(TestLine {
        name: format!(
            "exact binomial, one-sided: fewer than half of the runs at structure {structure} show {shows}"
        ),
        statistic: share.share,
        p_value: less,
    });
    let interval = format!(
        "{k} of {n} {method} runs at structure {structure} show {shows} ({:.0}%, exact 95% \
         interval [{:.2}, {:.2}])",
        100.0 * share.share,
        share.ci_low,
        share.ci_high
    );
    if 2 * k > n && share.ci_low > 0.5 {
        c.verdict = Verdict::Holds;
        c.p_value = Some(greater);
        c.reason = format!("{interval}: most do, the interval above one half");
    } else if share.ci_high < 0.5 {
        c.verdict = Verdict::Contradicted;
        c.p_value = Some(less);
        c.reason = format!("{interval}: the interval is below one half");
    } else {
        c.verdict = Verdict::NotShown;
        c.p_value = Some(greater);
        c.reason = format!(
            "{interval}: the interval holds one half, so neither most nor few are shown{}",
            if n < 6 {
                " (with fewer than 6 runs the interval always holds one half: even 5 of 5 \
                 leave its low end at 0.48)"
            } else {
                ""
            }
        );
    }
    if let Some(Team {
        structure: s,
        rrvg,
        caste: best,
    }) = best_team(teams)
    {
        let (k_all, n_all) = castes_among(teams, caste);
        let _ = write!(
            c.reason,
            ". The paper's illustration, the best {method} run at any structure (structure {s}, \
             RRVG {rrvg:.0}), is {}; {k_all} of {n_all} {method} runs at any structure show {shows}",
            caste_words(best.as_deref())
        );
    }
}

fn c5(sets: &ResultSets) -> ClaimResult {
    let mut c = ClaimResult::new(
        "C5",
        "CONE's best team (structure 7) is a caste of detectors, like group type Q",
        "Table 10: 52% detectors, 25% evaluators, 22% communicators, 1% unspecialized",
    );
    caste_claim(&mut c, &sets.cone_teams, 7, Some("detector"), "CONE");
    c
}

fn c6(sets: &ResultSets) -> ClaimResult {
    let mut c = ClaimResult::new(
        "C6",
        "conventional NE's best team (structure 4) is no caste",
        "Table 10: 37% / 36% / 15% / 12%",
    );
    caste_claim(&mut c, &sets.conventional_teams, 4, None, "conventional NE");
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
    if tested < 4 {
        c.verdict = Verdict::NotEnoughData;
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
mod tests {
    //! Result sets with known answers: each verdict word of each claim kind.
    use super::*;

    /// Runs around `mean` (a fixed, symmetric spread of +-`spread`).
    fn runs(mean: f64, spread: f64) -> Vec<f64> {
        [-1.0, -0.5, 0.0, 0.5, 1.0]
            .iter()
            .map(|k| mean + k * spread)
            .collect()
    }

    /// A set over `structures` whose per-structure mean is `f(s)`.
    fn set(
        structures: impl IntoIterator<Item = u32>,
        f: impl Fn(u32) -> f64,
    ) -> BTreeMap<u32, Vec<f64>> {
        structures
            .into_iter()
            .map(|s| (s, runs(f(s), 50.0)))
            .collect()
    }

    /// Structure-dependent "noise" that is the same for every set built with it.
    fn wobble(s: u32) -> f64 {
        [13.0, -40.0, 27.0, 5.0, -18.0, 33.0, -9.0, 21.0, -30.0, 2.0][s as usize]
    }

    fn claim(sets: &ResultSets, id: &str) -> ClaimResult {
        evaluate(sets, Options::default())
            .into_iter()
            .find(|c| c.id == id)
            .unwrap()
    }

    #[test]
    fn directional_claims_hold_contradict_or_are_not_shown() {
        let all = 0..10;
        let mut sets = ResultSets {
            specialized: set(all.clone(), |s| 3000.0 + 10.0 * wobble(s) + 400.0),
            non_specialized: set(all.clone(), |s| 3000.0 + 10.0 * wobble(s)),
            ..ResultSets::default()
        };
        assert_eq!(claim(&sets, "C1").verdict, Verdict::Holds);
        std::mem::swap(&mut sets.specialized, &mut sets.non_specialized);
        let c = claim(&sets, "C1");
        assert_eq!(c.verdict, Verdict::Contradicted, "{}", c.reason);
        // Differences that change sign from structure to structure: no direction.
        sets.specialized = set(all.clone(), |s| 3000.0 + 10.0 * wobble(s) + wobble(s));
        sets.non_specialized = set(all.clone(), |s| 3000.0 + 10.0 * wobble(s));
        let c = claim(&sets, "C1");
        assert_eq!(c.verdict, Verdict::NotShown, "{}", c.reason);
        // Two structures are too few.
        sets.specialized = set([1, 2], |s| 4000.0 + wobble(s));
        assert_eq!(claim(&sets, "C1").verdict, Verdict::NotEnoughData);
    }

    #[test]
    fn c2_needs_every_structure() {
        let mut sets = ResultSets {
            cone: set(0..10, |s| 4500.0 + 10.0 * wobble(s)),
            conventional: set(0..10, |s| 3500.0 + 10.0 * wobble(s)),
            ..ResultSets::default()
        };
        assert_eq!(claim(&sets, "C2").verdict, Verdict::Holds);
        // Still far ahead overall, but behind in structure 3.
        sets.conventional.insert(3, runs(6000.0, 50.0));
        let c = claim(&sets, "C2");
        assert_eq!(c.verdict, Verdict::NotShown, "{}", c.reason);
        assert!(c.reason.contains("ahead in 9 of 10"), "{}", c.reason);
        // Ahead everywhere, but only nine structures were run.
        sets.conventional.insert(3, runs(3500.0, 50.0));
        sets.cone.remove(&9);
        let c = claim(&sets, "C2");
        assert_eq!(c.verdict, Verdict::NotShown, "{}", c.reason);
        assert_eq!(c.missing, vec![9]);
    }

    #[test]
    fn c3_no_better_than_is_tested_as_such() {
        let spec = set(0..10, |s| 3300.0 + 10.0 * wobble(s));
        let mut sets = ResultSets {
            specialized: spec,
            ..ResultSets::default()
        };
        // Significantly better: contradicted.
        sets.conventional = set(0..10, |s| 3800.0 + 10.0 * wobble(s));
        assert_eq!(claim(&sets, "C3").verdict, Verdict::Contradicted);
        // Significantly worse: holds.
        sets.conventional = set(0..10, |s| 2800.0 + 10.0 * wobble(s));
        assert_eq!(claim(&sets, "C3").verdict, Verdict::Holds);
        // Within a few RRVG of the specialized heuristic everywhere: equivalent, holds.
        sets.conventional = set(0..10, |s| 3300.0 + 10.0 * wobble(s) + wobble(s) / 10.0);
        let c = claim(&sets, "C3");
        assert_eq!(c.verdict, Verdict::Holds, "{}", c.reason);
        assert!(c.reason.contains("equivalent"), "{}", c.reason);
        // Differences of +-800 that cancel: neither better nor worse nor equivalent.
        sets.conventional = set(0..10, |s| {
            3300.0 + 10.0 * wobble(s) + if s % 2 == 0 { 800.0 } else { -800.0 }
        });
        let c = claim(&sets, "C3");
        assert_eq!(c.verdict, Verdict::NotShown, "{}", c.reason);
    }

    /// The equivalence margin decides C3 when neither one-sided test does: paired
    /// differences of +100 and -60 alternating (mean +20, sd 84, t = 0.75) are equivalent
    /// within 10% of 3300 (+-330) but not within 0.5% (+-16.5, less than the mean
    /// difference itself).
    #[test]
    fn c3_equivalence_margin_is_used() {
        let sets = ResultSets {
            specialized: set(0..10, |s| 3300.0 + 10.0 * wobble(s)),
            conventional: set(0..10, |s| {
                3300.0 + 10.0 * wobble(s) + if s % 2 == 0 { 100.0 } else { -60.0 }
            }),
            ..ResultSets::default()
        };
        let at = |margin: f64| {
            evaluate(
                &sets,
                Options {
                    equivalence_margin: margin,
                },
            )
            .into_iter()
            .find(|c| c.id == "C3")
            .unwrap()
        };
        let wide = at(0.1);
        assert_eq!(wide.verdict, Verdict::Holds, "{}", wide.reason);
        assert!(wide.reason.contains("+-330"), "{}", wide.reason);
        let narrow = at(0.005);
        assert_eq!(narrow.verdict, Verdict::NotShown, "{}", narrow.reason);
        assert!(
            narrow.reason.contains("nor equivalent within +-17"),
            "{}",
            narrow.reason
        );
    }

    /// The 24 group types other than A, B and O.
    const OTHER_GROUPS: [&str; 24] = [
        "C", "D", "E", "F", "G", "H", "I", "J", "K", "L", "M", "N", "P", "Q", "R", "S", "T", "U",
        "V", "W", "X", "Y", "Z", "ZA",
    ];

    #[test]
    fn c4_holds_only_over_all_ten_structures() {
        let mut sets = ResultSets::default();
        for (s, best) in PAPER_BEST_GROUPS.iter().enumerate() {
            let mut g = BTreeMap::new();
            g.insert((*best).to_owned(), runs(4000.0, 50.0));
            g.insert("A".to_owned(), runs(2000.0, 50.0));
            sets.groups.insert(s as u32, g);
        }
        assert_eq!(claim(&sets, "C4").verdict, Verdict::Holds);
        // Another group narrowly best in structure 4: a mismatch, not significant.
        sets.groups
            .get_mut(&4)
            .unwrap()
            .insert("B".to_owned(), runs(4010.0, 50.0));
        let c = claim(&sets, "C4");
        assert_eq!(c.verdict, Verdict::NotShown, "{}", c.reason);
        // Far better in structure 4, with many runs: the paper's choice is contradicted.
        sets.groups.get_mut(&4).unwrap().insert(
            "B".to_owned(),
            (0..20).map(|k| 6000.0 + f64::from(k)).collect(),
        );
        sets.groups.get_mut(&4).unwrap().insert(
            "O".to_owned(),
            (0..20).map(|k| 4000.0 + f64::from(k)).collect(),
        );
        assert_eq!(claim(&sets, "C4").verdict, Verdict::Contradicted);
        // Six runs each, B's all above O's: one-sided exact U p = 1/924. Against two
        // alternatives at the structure (Holm: 2/924) and ten structures (Holm: 20/924 =
        // 0.022) that contradicts the paper; against 26 alternatives (260/924 = 0.28) it does
        // not: the correction counts every alternative.
        let six = |base: f64| (0..6).map(|k| base + f64::from(k)).collect::<Vec<f64>>();
        let g4 = sets.groups.get_mut(&4).unwrap();
        g4.insert("B".to_owned(), six(6000.0));
        g4.insert("O".to_owned(), six(4000.0));
        let c = claim(&sets, "C4");
        assert_eq!(c.verdict, Verdict::Contradicted, "{}", c.reason);
        let row = c.per_structure.iter().find(|r| r.structure == 4).unwrap();
        assert!((row.p_value - 1.0 / 924.0).abs() < 1e-12, "{row:?}");
        assert!((row.p_holm - 20.0 / 924.0).abs() < 1e-12, "{row:?}");
        assert_eq!(
            c.per_structure.len(),
            1,
            "only the mismatched structure is listed"
        );
        let g4 = sets.groups.get_mut(&4).unwrap();
        for name in OTHER_GROUPS {
            g4.insert(name.to_owned(), runs(3000.0, 50.0));
        }
        assert_eq!(g4.len(), 27);
        let c = claim(&sets, "C4");
        assert_eq!(c.verdict, Verdict::NotShown, "{}", c.reason);
        let row = c.per_structure.iter().find(|r| r.structure == 4).unwrap();
        assert!((row.p_holm - 260.0 / 924.0).abs() < 1e-12, "{row:?}");
        // The paper's group not run at a structure: that structure is missing, not tested.
        let mut without = sets.clone();
        without.groups.get_mut(&4).unwrap().remove("O");
        let c = claim(&without, "C4");
        assert!(
            c.missing.contains(&4) && !c.structures.contains(&4),
            "{c:?}"
        );
        assert_eq!(c.verdict, Verdict::NotEnoughData, "{}", c.reason);
        // Structures missing, and nothing contradicts: not enough data.
        sets.groups.retain(|s, _| *s < 5 && *s != 4);
        let c = claim(&sets, "C4");
        assert_eq!(c.verdict, Verdict::NotEnoughData, "{}", c.reason);
    }

    #[test]
    fn caste_claims_are_decided_on_the_runs_at_their_structure() {
        let mut sets = ResultSets::default();
        assert_eq!(claim(&sets, "C5").verdict, Verdict::NotEnoughData);
        assert_eq!(claim(&sets, "C6").verdict, Verdict::NotEnoughData);
        let teams = |s: u32, caste: Option<&str>, n: usize, rrvg: f64| {
            vec![
                Team {
                    structure: s,
                    rrvg,
                    caste: caste.map(str::to_owned)
                };
                n
            ]
        };
        // 9 of 10 CONE runs at structure 7 are detector castes: [0.555, 0.997] (9/10's exact
        // interval), above one half. The best run elsewhere, an evaluator caste, changes
        // nothing: it is the illustration.
        sets.cone_teams = teams(7, Some("detector"), 9, 4000.0);
        sets.cone_teams.extend(teams(7, None, 1, 3000.0));
        sets.cone_teams
            .extend(teams(2, Some("evaluator"), 3, 6000.0));
        let c = claim(&sets, "C5");
        assert_eq!(c.verdict, Verdict::Holds, "{}", c.reason);
        assert!(
            c.reason.contains("9 of 10 CONE runs at structure 7"),
            "{}",
            c.reason
        );
        assert!(c.reason.contains("[0.55, 1.00]"), "{}", c.reason);
        assert!(
            c.reason
                .contains("(structure 2, RRVG 6000), is a evaluator caste"),
            "{}",
            c.reason
        );
        // p = P(X >= 9 | 10, 1/2) = 11/1024.
        assert!((c.p_value.unwrap() - 11.0 / 1024.0).abs() < 1e-12);
        // 5 of 5: the interval's low end is 0.025^(1/5) = 0.478: not shown.
        sets.cone_teams = teams(7, Some("detector"), 5, 4000.0);
        let c = claim(&sets, "C5");
        assert_eq!(c.verdict, Verdict::NotShown, "{}", c.reason);
        assert!(c.reason.contains("with fewer than 6 runs"), "{}", c.reason);
        // 1 of 10: [0.003, 0.445], below one half.
        sets.cone_teams = teams(7, Some("detector"), 1, 4000.0);
        sets.cone_teams
            .extend(teams(7, Some("communicator"), 9, 4000.0));
        let c = claim(&sets, "C5");
        assert_eq!(c.verdict, Verdict::Contradicted, "{}", c.reason);
        // No runs at structure 7, many elsewhere: not enough data.
        sets.cone_teams = teams(3, Some("detector"), 10, 4000.0);
        assert_eq!(claim(&sets, "C5").verdict, Verdict::NotEnoughData);

        // C6 counts the runs at structure 4 with no caste: 10 of 10 hold ([0.69, 1]); 8 of
        // 10 do not show it ([0.44, 0.97]).
        sets.conventional_teams = teams(4, None, 10, 3000.0);
        sets.conventional_teams
            .extend(teams(5, Some("detector"), 10, 9000.0));
        assert_eq!(claim(&sets, "C6").verdict, Verdict::Holds);
        sets.conventional_teams = teams(4, None, 8, 3000.0);
        sets.conventional_teams
            .extend(teams(4, Some("evaluator"), 2, 3000.0));
        assert_eq!(claim(&sets, "C6").verdict, Verdict::NotShown);
    }

    #[test]
    fn normality_claim_uses_corrected_tests() {
        // Per-structure means at normal quantiles: no test rejects them.
        let q = [
            -1.55, -1.0, -0.65, -0.39, -0.13, 0.13, 0.39, 0.65, 1.0, 1.55,
        ];
        let normal = |centre: f64| set(0..10, move |s| centre + 300.0 * q[s as usize]);
        let mut sets = ResultSets {
            specialized: normal(3000.0),
            non_specialized: normal(2500.0),
            conventional: normal(3500.0),
            cone: normal(4500.0),
            ..ResultSets::default()
        };
        let c = claim(&sets, "C7");
        assert_eq!(c.verdict, Verdict::Holds, "{}", c.reason);
        assert!(c.tests.iter().any(|t| t.name.contains("as in the paper")));
        // Nine equal means and one far off: rejected.
        sets.cone = set(0..10, |s| {
            if s == 9 {
                9000.0
            } else {
                4500.0 + f64::from(s)
            }
        });
        let c = claim(&sets, "C7");
        assert_eq!(c.verdict, Verdict::Contradicted, "{}", c.reason);
        assert!(c.reason.contains("CONE"));
        sets.cone = set(0..3, |_| 4500.0);
        assert_eq!(claim(&sets, "C7").verdict, Verdict::NotEnoughData);
    }

    /// Supply fractions of a set's runs against `valued` rocks, from their RRVG.
    fn fractions(set: &BTreeMap<u32, Vec<f64>>, valued: f64) -> BTreeMap<u32, Vec<f64>> {
        set.iter()
            .map(|(s, v)| (*s, v.iter().map(|x| x / valued).collect()))
            .collect()
    }

    #[test]
    fn saturated_sets_are_at_the_ceiling_with_the_test_still_shown() {
        // Specialized groups gather 4700 and non-specialized 4550 of 5000 valued rocks on
        // average (94% and 91%): C1's test would say "holds", but the task saturates.
        let all = 0..10;
        let mut sets = ResultSets {
            specialized: set(all.clone(), |s| 4700.0 + wobble(s)),
            non_specialized: set(all.clone(), |s| 4550.0 + wobble(s)),
            ..ResultSets::default()
        };
        let c = claim(&sets, "C1");
        assert_eq!(
            c.verdict,
            Verdict::Holds,
            "no supply known: the test decides"
        );
        let p = c.p_value;
        sets.supply.specialized = fractions(&sets.specialized, 5000.0);
        sets.supply.non_specialized = fractions(&sets.non_specialized, 5000.0);
        let c = claim(&sets, "C1");
        assert_eq!(c.verdict, Verdict::AtCeiling, "{}", c.reason);
        assert_eq!(c.verdict.word(), "at the ceiling");
        assert_eq!(c.p_value, p, "the test's p is kept");
        assert!(c.effect.is_some(), "and its g");
        assert!(
            c.reason
                .starts_with("both sets gather >= 90% of the valued rocks")
                && c.reason.contains("94.0%")
                && c.reason.contains("91.0%")
                && c.reason.contains("the test cannot separate them")
                && c.reason.contains("The test alone: holds"),
            "{}",
            c.reason
        );
        // 4550 of 5100 is 89.2%: one set below the ceiling, the test decides again.
        sets.supply.non_specialized = fractions(&sets.non_specialized, 5100.0);
        assert_eq!(claim(&sets, "C1").verdict, Verdict::Holds);
        // Exactly 90% counts.
        sets.supply.non_specialized = (0..10).map(|s| (s, vec![0.9; 5])).collect();
        let c = claim(&sets, "C1");
        assert_eq!(c.verdict, Verdict::AtCeiling, "{}", c.reason);
        // A structure whose supply is unknown for one set: nothing is decided by the supply.
        sets.supply.non_specialized.remove(&4);
        assert_eq!(claim(&sets, "C1").verdict, Verdict::Holds);

        // C2 and C3 read their own sets' supplies.
        let mut sets = ResultSets {
            cone: set(all.clone(), |s| 4800.0 + wobble(s)),
            conventional: set(all.clone(), |s| 4900.0 + wobble(s)),
            specialized: set(all.clone(), |s| 2000.0 + wobble(s)),
            ..ResultSets::default()
        };
        sets.supply.cone = fractions(&sets.cone, 5000.0);
        sets.supply.conventional = fractions(&sets.conventional, 5000.0);
        sets.supply.specialized = fractions(&sets.specialized, 5000.0);
        let c2 = claim(&sets, "C2");
        assert_eq!(c2.verdict, Verdict::AtCeiling, "{}", c2.reason);
        assert!(
            c2.reason.contains("The test alone: contradicted"),
            "{}",
            c2.reason
        );
        // Conventional NE at 98%, the heuristic at 40%: C3 is decided by its test.
        let c3 = claim(&sets, "C3");
        assert_eq!(c3.verdict, Verdict::Contradicted, "{}", c3.reason);
        sets.specialized = set(all, |s| 4600.0 + wobble(s));
        sets.supply.specialized = fractions(&sets.specialized, 5000.0);
        let c3 = claim(&sets, "C3");
        assert_eq!(c3.verdict, Verdict::AtCeiling, "{}", c3.reason);
    }
}
