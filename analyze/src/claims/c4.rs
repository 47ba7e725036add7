//! C4, Table 7's best groups: the paper's best group tested against every other group run
//! at the structure, and what a design of runs per group type can reach.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::{
    ALPHA, ClaimResult, PAPER_BEST_GROUPS, ResultSets, StructureTest, Verdict, best_group,
    holm_into, per_structure, write_missing,
};
use crate::stats::{self, Alternative};

pub(super) fn c4(sets: &ResultSets) -> ClaimResult {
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
    let mut reach: Vec<f64> = Vec::new();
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
        // The best this structure's runs could do: the alternative with the most runs
        // entirely above the paper's group, corrected over the alternatives.
        let most = groups
            .iter()
            .filter(|(g, _)| g.as_str() != paper)
            .map(|(_, v)| v.len())
            .max()
            .unwrap_or(0);
        if most > 0 {
            reach.push(mann_whitney_floor(most, theirs.len()) * alternatives.len() as f64);
        }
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
            best_group(g).as_deref() != Some(PAPER_BEST_GROUPS[r.structure as usize])
        })
    });
    c.per_structure = mismatched;
    let n = c.structures.len();
    c.needs = c4_runs_needed(26, 10).map_or_else(
        || "more runs per group type than this build searches".to_owned(),
        |r| format!("all 10 structures and {r} runs per group type (26 alternatives at each)"),
    );
    c.reason = format!("the paper's best group is the best here in {matches} of {n} structures");
    // Whether any structure's rank test could reach significance after both corrections:
    // the smallest one-sided p of its runs (every alternative run above every run of the
    // paper's group) times its alternatives, times the structures.
    let floor = reach.iter().copied().fold(f64::INFINITY, f64::min) * n as f64;
    let can_contradict = floor < ALPHA;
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
    } else if !can_contradict || n < 10 {
        c.verdict = Verdict::CannotDecide;
        write_missing(&mut c);
        if n < 10 {
            c.reason
                .push_str(" (the claim is about all ten structures)");
        }
        if n == 0 {
            // No structure has heuristic runs: there is no floor to give (it would be NaN).
            let _ = write!(
                c.reason,
                "; no structure has heuristic group runs to test (needs {})",
                c.needs
            );
        } else if !can_contradict {
            let _ = write!(
                c.reason,
                "; with these runs no structure can show the paper's group significantly \
                 worse: the smallest one-sided Mann-Whitney p its runs allow, Holm-corrected \
                 over the other groups there and across the {n} structures, is at least \
                 {floor:.3} (needs {})",
                c.needs
            );
        }
    } else {
        c.verdict = Verdict::NotShown;
        c.reason.push_str(
            "; the paper's group is nowhere significantly worse than another (Holm-corrected \
             over every other group run there and across the structures)",
        );
    }
    c
}

/// The smallest one-sided Mann-Whitney U p that `a` runs can reach against `b` runs
/// (every one of the `a` above every one of the `b`), by the test itself.
fn mann_whitney_floor(a: usize, b: usize) -> f64 {
    let x: Vec<f64> = (0..a).map(|k| 1e6 + k as f64).collect();
    let y: Vec<f64> = (0..b).map(|k| k as f64).collect();
    stats::mann_whitney_u_alt(&x, &y, Alternative::Greater).map_or(1.0, |t| t.p_value)
}

/// The fewest runs per group type at which C4 can be contradicted with `alternatives` other
/// groups at each of `structures` structures: the smallest r whose Mann-Whitney floor,
/// times both Holm factors, is below alpha (searched up to 200).
#[must_use]
pub fn c4_runs_needed(alternatives: usize, structures: usize) -> Option<usize> {
    (2..=200).find(|&r| mann_whitney_floor(r, r) * ((alternatives * structures) as f64) < ALPHA)
}
