//! C5 and C6, the caste claims: decided on the runs at the structure each names, by the
//! share of them whose test team shows the caste, with its exact 95% interval.

use std::fmt::Write as _;

use super::{ClaimResult, ResultSets, Team, TestLine, Verdict};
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
