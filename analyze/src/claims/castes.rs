//! C5 and C6, the caste claims: decided on the runs at the structure each names by the
//! one-sided exact binomial test against one half on the number whose test team shows the
//! caste, with the exact 90% interval beside (the one the one-sided tests at 0.05 read).

use std::fmt::Write as _;

use super::{ALPHA, ClaimResult, Power, ResultSets, Team, TestLine, Verdict};
use crate::stats;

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

/// The fewest runs at which the one-sided exact binomial test against one half can be
/// significant at alpha (all of them showing the trait, or none).
#[must_use]
pub fn runs_needed() -> usize {
    (1..=64)
        .find(|&n| stats::binomial_test(n, n, 0.5, true).is_some_and(|p| p < ALPHA))
        .unwrap_or(64)
}

/// A caste claim, decided on the runs at the structure its statement names: the number of
/// them whose test team is `caste` (`None`: no caste), by the one-sided exact binomial test
/// against one half. It holds when more than half is significant, is contradicted when
/// fewer than half is, is otherwise not shown; below [`runs_needed`] runs (or with none at
/// the structure) it cannot be decided with the design. The single best run at any
/// structure, the paper's illustration, is reported beside.
fn caste_claim(
    c: &mut ClaimResult,
    teams: &[Team],
    structure: u32,
    caste: Option<&str>,
    method: &str,
) {
    let needed = runs_needed();
    c.needs = format!("{needed} {method} runs at structure {structure}");
    let at: Vec<_> = teams
        .iter()
        .filter(|t| t.structure == structure)
        .cloned()
        .collect();
    let (k, n) = castes_among(&at, caste);
    let shows = caste_words(caste);
    let Some(share) = stats::clopper_pearson(k, n, 0.90) else {
        c.verdict = Verdict::CannotDecide;
        c.missing.push(structure);
        c.reason = format!("no {method} runs at structure {structure} (needs {needed})");
        return;
    };
    c.structures.push(structure);
    c.power =
        stats::binomial_min_share(n, ALPHA, 0.8).map(|share| Power::Binomial { runs: n, share });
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
    c.decided_by = Some("exact binomial, one-sided".to_owned());
    let interval = format!(
        "{k} of {n} {method} runs at structure {structure} show {shows} ({:.0}%, exact 90% \
         interval [{:.2}, {:.2}])",
        100.0 * share.share,
        share.ci_low,
        share.ci_high
    );
    if greater < ALPHA {
        c.verdict = Verdict::Holds;
        c.p_value = Some(greater);
        c.reason = format!("{interval}: more than half (one-sided p = {greater:.3})");
    } else if less < ALPHA {
        c.verdict = Verdict::Contradicted;
        c.p_value = Some(less);
        c.reason = format!("{interval}: fewer than half (one-sided p = {less:.3})");
    } else if n < needed {
        c.verdict = Verdict::CannotDecide;
        c.p_value = Some(greater);
        c.reason = format!(
            "{interval}: with fewer than {needed} runs no count is significant either way \
             (even {n} of {n} gives p = {:.3}); needs {needed} runs at structure {structure}",
            stats::binomial_test(n, n, 0.5, true).unwrap_or(1.0)
        );
    } else {
        c.verdict = Verdict::NotShown;
        c.p_value = Some(greater);
        c.reason = format!(
            "{interval}: neither more nor fewer than half is shown (one-sided p = {greater:.3} \
             and {less:.3})"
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

pub(super) fn c5(sets: &ResultSets) -> ClaimResult {
    let mut c = ClaimResult::new(
        "C5",
        "CONE's best team (structure 7) is a caste of detectors, like group type Q",
        "Table 10: 52% detectors, 25% evaluators, 22% communicators, 1% unspecialized",
    );
    caste_claim(&mut c, &sets.cone_teams, 7, Some("detector"), "CONE");
    c
}

pub(super) fn c6(sets: &ResultSets) -> ClaimResult {
    let mut c = ClaimResult::new(
        "C6",
        "conventional NE's best team (structure 4) is no caste",
        "Table 10: 37% / 36% / 15% / 12%",
    );
    caste_claim(&mut c, &sets.conventional_teams, 4, None, "conventional NE");
    c
}
