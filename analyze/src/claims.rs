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
mod normality;
mod two_sets;
use c4::c4;
pub use c4::c4_runs_needed;
use castes::{c5, c6};
use normality::c7;
use two_sets::{c1, c2, c3};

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

/// Appends to the reason the structures missing from one set or both.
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
