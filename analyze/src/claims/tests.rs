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

/// `c` has `verdict` and its reason says `words`.
#[track_caller]
fn assert_says(c: &ClaimResult, verdict: Verdict, words: &str) {
    assert_eq!(c.verdict, verdict, "{}", c.reason);
    assert!(c.reason.contains(words), "{}", c.reason);
}

#[test]
fn directional_claims_hold_contradict_or_are_not_shown() {
    let all = 0..10;
    // Differences of 400 plus the wobble: spread, so the paired t decides.
    let mut sets = ResultSets {
        specialized: set(all.clone(), |s| {
            3000.0 + 10.0 * wobble(s) + 400.0 + wobble(s)
        }),
        non_specialized: set(all.clone(), |s| 3000.0 + 10.0 * wobble(s)),
        ..ResultSets::default()
    };
    let c = claim(&sets, "C1");
    assert_eq!(c.verdict, Verdict::Holds, "{}", c.reason);
    assert_eq!(c.decided_by.as_deref(), Some("paired t"));
    assert!(
        c.reason.contains("(paired t, one-sided p ="),
        "{}",
        c.reason
    );
    std::mem::swap(&mut sets.specialized, &mut sets.non_specialized);
    let c = claim(&sets, "C1");
    assert_eq!(c.verdict, Verdict::Contradicted, "{}", c.reason);
    assert_eq!(c.decided_by.as_deref(), Some("paired t"));
    // Differences that change sign from structure to structure: no direction.
    sets.specialized = set(all.clone(), |s| 3000.0 + 10.0 * wobble(s) + wobble(s));
    sets.non_specialized = set(all.clone(), |s| 3000.0 + 10.0 * wobble(s));
    let c = claim(&sets, "C1");
    assert_eq!(c.verdict, Verdict::NotShown, "{}", c.reason);
    // Two structures are too few: the design cannot decide it.
    sets.specialized = set([1, 2], |s| 4000.0 + wobble(s));
    let c = claim(&sets, "C1");
    assert_eq!(c.verdict, Verdict::CannotDecide, "{}", c.reason);
    assert_eq!(c.verdict.word(), "cannot be decided with this design");
}

/// Every per-structure difference exactly 400: the paired t is undefined and the
/// signed-rank test decides, named as such in the reason and `decided_by` (exact p of ten
/// positive differences: 1/1024).
#[test]
fn constant_differences_are_decided_by_the_signed_rank_test_and_say_so() {
    let sets = ResultSets {
        specialized: set(0..10, |s| 3000.0 + 10.0 * wobble(s) + 400.0),
        non_specialized: set(0..10, |s| 3000.0 + 10.0 * wobble(s)),
        ..ResultSets::default()
    };
    let c = claim(&sets, "C1");
    assert_eq!(c.verdict, Verdict::Holds, "{}", c.reason);
    assert!(
        c.decided_by
            .as_deref()
            .is_some_and(|t| t.starts_with("Wilcoxon signed-rank")),
        "{:?}",
        c.decided_by
    );
    assert!(c.reason.contains("(Wilcoxon signed-rank"), "{}", c.reason);
    assert!(!c.reason.contains("paired t,"), "{}", c.reason);
    assert!((c.p_value.unwrap() - 1.0 / 1024.0).abs() < 1e-12);
    assert!(c.effect.is_none(), "no spread: no d_z");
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
    assert_says(&c, Verdict::NotShown, "ahead in 9 of 10");
    // Ahead everywhere, but only nine structures were run: nine can contradict the claim
    // but never show it.
    sets.conventional.insert(3, runs(3500.0, 50.0));
    sets.cone.remove(&9);
    let c = claim(&sets, "C2");
    assert_eq!(c.verdict, Verdict::CannotDecide, "{}", c.reason);
    assert_eq!(c.missing, vec![9]);
    // Behind everywhere on nine structures: contradicted all the same.
    sets.cone = set(0..9, |s| 2500.0 + 10.0 * wobble(s) + wobble(s));
    assert_eq!(claim(&sets, "C2").verdict, Verdict::Contradicted);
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
    assert_says(&c, Verdict::Holds, "equivalent");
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
    assert_says(&wide, Verdict::Holds, "+-330");
    let narrow = at(0.005);
    assert_says(&narrow, Verdict::NotShown, "nor equivalent within +-17");
}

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
    for name in ALL_GROUPS {
        g4.entry(name.to_owned())
            .or_insert_with(|| runs(3000.0, 50.0));
    }
    assert_eq!(g4.len(), 27);
    // Six runs against 26 alternatives at structure 4: its smallest possible p, 26 x 10 /
    // 924 = 0.28, can never be significant; the other structures have one alternative of
    // five runs each, whose smallest p (1/252, times 10 structures: 0.04) could: the design
    // can decide it, and this data does not.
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
    assert_eq!(c.verdict, Verdict::CannotDecide, "{}", c.reason);
    // Structures missing, and nothing contradicts: the design cannot decide it.
    sets.groups.retain(|s, _| *s < 5 && *s != 4);
    let c = claim(&sets, "C4");
    assert_eq!(c.verdict, Verdict::CannotDecide, "{}", c.reason);
}

#[test]
fn caste_claims_are_decided_on_the_runs_at_their_structure() {
    let mut sets = ResultSets::default();
    assert_eq!(claim(&sets, "C5").verdict, Verdict::CannotDecide);
    assert_eq!(claim(&sets, "C6").verdict, Verdict::CannotDecide);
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
    // 9 of 10 CONE runs at structure 7 are detector castes: one-sided p = 11/1024, with
    // the exact 90% interval [0.606, 0.995]. The best run elsewhere, an evaluator caste,
    // changes nothing: it is the illustration.
    sets.cone_teams = teams(7, Some("detector"), 9, 4000.0);
    sets.cone_teams.extend(teams(7, None, 1, 3000.0));
    sets.cone_teams
        .extend(teams(2, Some("evaluator"), 3, 6000.0));
    let c = claim(&sets, "C5");
    assert_says(&c, Verdict::Holds, "9 of 10 CONE runs at structure 7");
    assert!(c.reason.contains("[0.61, 0.99]"), "{}", c.reason);
    assert!(
        c.reason
            .contains("(structure 2, RRVG 6000), is a evaluator caste"),
        "{}",
        c.reason
    );
    // p = P(X >= 9 | 10, 1/2) = 11/1024.
    assert!((c.p_value.unwrap() - 11.0 / 1024.0).abs() < 1e-12);
    // 5 of 5: p = 1/32, holds (the decision and its p are the one test).
    sets.cone_teams = teams(7, Some("detector"), 5, 4000.0);
    let c = claim(&sets, "C5");
    assert_eq!(c.verdict, Verdict::Holds, "{}", c.reason);
    assert!((c.p_value.unwrap() - 1.0 / 32.0).abs() < 1e-12);
    // 4 of 4: p = 1/16, and no count of 4 can be significant: the design cannot decide.
    sets.cone_teams = teams(7, Some("detector"), 4, 4000.0);
    let c = claim(&sets, "C5");
    assert_says(&c, Verdict::CannotDecide, "needs 5 runs at structure 7");
    // 1 of 10: [0.003, 0.445], below one half.
    sets.cone_teams = teams(7, Some("detector"), 1, 4000.0);
    sets.cone_teams
        .extend(teams(7, Some("communicator"), 9, 4000.0));
    let c = claim(&sets, "C5");
    assert_eq!(c.verdict, Verdict::Contradicted, "{}", c.reason);
    // No runs at structure 7, many elsewhere: the design cannot decide it.
    sets.cone_teams = teams(3, Some("detector"), 10, 4000.0);
    assert_eq!(claim(&sets, "C5").verdict, Verdict::CannotDecide);

    // C6 counts the runs at structure 4 with no caste: 10 of 10 hold (p = 1/1024); 8 of
    // 10 do too (p = 56/1024 = 0.055: not shown); 2 of 10 are contradicted (p = 0.055: not
    // shown either), 1 of 10 is (p = 11/1024).
    sets.conventional_teams = teams(4, None, 10, 3000.0);
    sets.conventional_teams
        .extend(teams(5, Some("detector"), 10, 9000.0));
    assert_eq!(claim(&sets, "C6").verdict, Verdict::Holds);
    sets.conventional_teams = teams(4, None, 8, 3000.0);
    sets.conventional_teams
        .extend(teams(4, Some("evaluator"), 2, 3000.0));
    assert_eq!(claim(&sets, "C6").verdict, Verdict::NotShown);
    sets.conventional_teams = teams(4, None, 1, 3000.0);
    sets.conventional_teams
        .extend(teams(4, Some("evaluator"), 9, 3000.0));
    let c = claim(&sets, "C6");
    assert_eq!(c.verdict, Verdict::Contradicted, "{}", c.reason);
    assert!((c.p_value.unwrap() - 11.0 / 1024.0).abs() < 1e-12);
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
    assert_eq!(claim(&sets, "C7").verdict, Verdict::CannotDecide);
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
        specialized: set(all.clone(), |s| 4700.0 + wobble(s) + wobble(s) / 5.0),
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
    assert!(c.effect.is_some(), "and its d_z");
    assert!(
        c.reason
            .starts_with("both sets deliver >= 90% of the valued rocks")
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
    assert_says(&c2, Verdict::AtCeiling, "The test alone: contradicted");
    // Conventional NE at 98%, the heuristic at 40%: C3 is decided by its test.
    let c3 = claim(&sets, "C3");
    assert_eq!(c3.verdict, Verdict::Contradicted, "{}", c3.reason);
    sets.specialized = set(all, |s| 4600.0 + wobble(s));
    sets.supply.specialized = fractions(&sets.specialized, 5000.0);
    let c3 = claim(&sets, "C3");
    assert_eq!(c3.verdict, Verdict::AtCeiling, "{}", c3.reason);
}

/// A claim whose sets deliver well under 90% but both evaluate 90% or more of the supply is
/// at the ceiling too, and says it is the evaluated share: 3000 and 2800 of 5000 delivered
/// (60% and 56%), 4750 and 4600 evaluated (95% and 92%). One set at 88% evaluated: the
/// test decides.
#[test]
fn used_up_sets_are_at_the_ceiling_though_not_all_delivered() {
    let all = 0..10;
    let mut sets = ResultSets {
        specialized: set(all.clone(), |s| 3000.0 + wobble(s)),
        non_specialized: set(all.clone(), |s| 2800.0 + wobble(s)),
        ..ResultSets::default()
    };
    sets.supply.specialized = fractions(&sets.specialized, 5000.0);
    sets.supply.non_specialized = fractions(&sets.non_specialized, 5000.0);
    assert_eq!(claim(&sets, "C1").verdict, Verdict::Holds);
    sets.evaluated.specialized = (0..10).map(|s| (s, vec![0.95; 5])).collect();
    sets.evaluated.non_specialized = (0..10).map(|s| (s, vec![0.92; 5])).collect();
    let c = claim(&sets, "C1");
    assert_eq!(c.verdict, Verdict::AtCeiling, "{}", c.reason);
    assert!(
        c.reason
            .starts_with("both sets evaluate >= 90% of the valued rocks (specialized groups 95.0%, non-specialized groups 92.0%)")
            && c.reason.contains("stranded")
            && c.reason.contains("The test alone: holds"),
        "{}",
        c.reason
    );
    sets.evaluated.non_specialized = (0..10).map(|s| (s, vec![0.88; 5])).collect();
    assert_eq!(claim(&sets, "C1").verdict, Verdict::Holds);
}

/// The quick preset's design, 27 group types of 5 runs at every structure: the smallest
/// one-sided Mann-Whitney p of 5 against 5 is 1/252, and Holm over 26 alternatives and 10
/// structures makes it at least 260/252 = 1.03: C4 can never be contradicted, and unless
/// the paper's group is the best everywhere it cannot be decided. The smallest design that
/// can: 8 runs per group type (exact U: 260 / C(16, 8) = 260 / 12870 = 0.020; 7 runs give
/// 260 / 3432 = 0.076).
#[test]
fn c4_at_five_runs_per_group_cannot_be_decided() {
    let mut sets = ResultSets::default();
    for (s, best) in PAPER_BEST_GROUPS.iter().enumerate() {
        let mut g: BTreeMap<String, Vec<f64>> = crate::claims::tests::ALL_GROUPS
            .iter()
            .map(|name| {
                (
                    (*name).to_owned(),
                    runs(3000.0 + 37.0 * (name.len() as f64), 50.0),
                )
            })
            .collect();
        // The paper's group second best, and its rival far above it.
        g.insert((*best).to_owned(), runs(3500.0, 50.0));
        g.insert(
            if *best == "A" { "B" } else { "A" }.to_owned(),
            runs(9000.0, 50.0),
        );
        sets.groups.insert(s as u32, g);
    }
    assert!(sets.groups.values().all(|g| g.len() == 27));
    let c = claim(&sets, "C4");
    assert_says(&c, Verdict::CannotDecide, "is at least 1.032");
    assert_eq!(c4_runs_needed(26, 10), Some(8));
    assert!(c.needs.contains("8 runs per group type"), "{}", c.needs);
}

/// An experiment without heuristic runs (an NE-only slice): C4 cannot be decided, and the
/// reason says why without a floor computed over no structures (it was "at least NaN").
#[test]
fn c4_without_heuristic_runs_says_so() {
    let c = claim(&ResultSets::default(), "C4");
    assert_eq!(c.verdict, Verdict::CannotDecide, "{}", c.reason);
    assert!(!c.reason.contains("NaN"), "{}", c.reason);
    assert!(
        c.reason.contains("no structure has heuristic group runs"),
        "{}",
        c.reason
    );
}

/// The 27 group types of Tables 4 and 5.
const ALL_GROUPS: [&str; 27] = [
    "A", "B", "C", "D", "E", "F", "G", "H", "I", "J", "K", "L", "M", "N", "O", "P", "Q", "R", "S",
    "T", "U", "V", "W", "X", "Y", "Z", "ZA",
];
