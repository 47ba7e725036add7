//! The claims' verdicts against `golden/claims_golden.json`, made by
//! `golden/make_claims_golden.py` with scipy and statsmodels: on fixtures whose
//! per-structure differences have spread, so the paired t (or, for C3's equivalence, the
//! paired TOST) decides, the verdict, the deciding test, its p, the paired effect (`d_z` and
//! the mean difference with their 90% intervals) and the smallest `d_z` detected with 80%
//! power; a fixture of constant differences, decided by the signed-rank test and named so;
//! designs that cannot decide (two structures, C2 on nine, C5 on four runs); C5 and C6 by
//! the one-sided exact binomial test; and the runs per group type C4 needs.

use std::collections::BTreeMap;

use redrock_analyze::claims::{self, ClaimResult, Options, Power, ResultSets, Team, evaluate};
use redrock_analyze::stats;
use serde_json::Value;

fn golden() -> Value {
    serde_json::from_str(include_str!("golden/claims_golden.json")).unwrap()
}

fn close(what: &str, got: f64, want: f64, rel: f64) {
    let scale = want.abs().max(1e-300);
    assert!(
        (got - want).abs() <= rel * scale,
        "{what}: got {got}, reference {want}"
    );
}

/// Claim `claim` evaluated on `sets`, its verdict and deciding p checked against the fixture
/// `f` (within `rel`), `what` naming it in a failure.
fn decided_as_fixture(
    sets: &ResultSets,
    claim: &str,
    what: &str,
    f: &Value,
    rel: f64,
) -> ClaimResult {
    let c = evaluate(sets, Options::default())
        .into_iter()
        .find(|c| c.id == claim)
        .unwrap();
    assert_verdict(&c, f, what);
    close(
        &format!("{what}: deciding p"),
        c.p_value.unwrap(),
        f["deciding_p"].as_f64().unwrap(),
        rel,
    );
    c
}

/// `c`'s verdict is the fixture `f`'s.
#[track_caller]
fn assert_verdict(c: &ClaimResult, f: &Value, what: &str) {
    assert_eq!(
        c.verdict.word(),
        f["verdict"].as_str().unwrap(),
        "{what}: {}",
        c.reason
    );
}

/// A fixture's set: structure -> runs.
fn set(v: &Value) -> BTreeMap<u32, Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .zip(0u32..)
        .map(|(runs, s)| {
            (
                s,
                runs.as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect(),
            )
        })
        .collect()
}

#[test]
fn every_outcome_of_c1_to_c3_is_decided_as_scipy_says() {
    let g = golden();
    let mut seen = Vec::new();
    for f in g["fixtures"].as_array().unwrap() {
        let claim = f["claim"].as_str().unwrap();
        let name = f["name"].as_str().unwrap();
        let (a, b) = (set(&f["a"]), set(&f["b"]));
        let sets = match claim {
            "C1" => ResultSets {
                specialized: a,
                non_specialized: b,
                ..ResultSets::default()
            },
            "C2" => ResultSets {
                cone: a,
                conventional: b,
                ..ResultSets::default()
            },
            "C3" => ResultSets {
                conventional: a,
                specialized: b,
                ..ResultSets::default()
            },
            other => panic!("no fixture kind {other}"),
        };
        let what = format!("{claim} {name}");
        let c = decided_as_fixture(&sets, claim, &what, f, 1e-6);
        let test = f["deciding_test"].as_str().unwrap();
        assert_eq!(c.decided_by.as_deref(), Some(test), "{what}");
        assert!(
            c.reason.contains(test),
            "{what}: decided by {test}: {}",
            c.reason
        );
        // Both one-sided paired t-tests are reported, with scipy's p.
        for (label, key) in [
            ("paired t, one-sided (greater)", "p_greater"),
            ("paired t, one-sided (less)", "p_less"),
        ] {
            let line = c.tests.iter().find(|t| t.name == label).unwrap();
            close(
                &format!("{what}: {label}"),
                line.p_value,
                f[key].as_f64().unwrap(),
                1e-6,
            );
        }
        let want = &f["effect"];
        let e = c.effect.unwrap();
        let num = |k: &str| want[k].as_f64().unwrap();
        let pair = |k: &str, i: usize| want[k][i].as_f64().unwrap();
        close(&format!("{what}: d_z"), e.d_z, num("d_z"), 1e-9);
        close(
            &format!("{what}: d_z low"),
            e.d_z_interval.0,
            pair("d_z_ci", 0),
            1e-6,
        );
        close(
            &format!("{what}: d_z high"),
            e.d_z_interval.1,
            pair("d_z_ci", 1),
            1e-6,
        );
        close(&format!("{what}: mean"), e.mean, num("mean"), 1e-9);
        close(
            &format!("{what}: mean low"),
            e.mean_interval.0,
            pair("mean_ci", 0),
            1e-9,
        );
        close(
            &format!("{what}: mean high"),
            e.mean_interval.1,
            pair("mean_ci", 1),
            1e-9,
        );
        let Some(Power::PairedT { d_z, .. }) = c.power else {
            panic!("{what}: no power")
        };
        close(
            &format!("{what}: detectable d_z"),
            d_z,
            num("power_d_z"),
            1e-6,
        );
        seen.push((claim.to_owned(), c.verdict.word()));
    }
    // Every outcome of every claim is among the fixtures.
    assert!(
        seen.iter()
            .any(|(c, w)| c == "C2" && *w == "cannot be decided with this design")
    );
    for claim in ["C1", "C2", "C3"] {
        for word in ["holds", "contradicted", "not shown"] {
            assert!(
                seen.iter().any(|(c, w)| c == claim && *w == word),
                "a fixture where {claim} {word}"
            );
        }
    }
}

#[test]
fn exact_binomial_intervals_and_tests_are_scipys() {
    for p in golden()["proportions"].as_array().unwrap() {
        let (k, n) = (
            p["k"].as_u64().unwrap() as usize,
            p["n"].as_u64().unwrap() as usize,
        );
        let got = stats::clopper_pearson(k, n, 0.95).unwrap();
        let what = format!("{k} of {n}");
        close(&what, got.ci_low, p["ci_low"].as_f64().unwrap(), 1e-9);
        close(&what, got.ci_high, p["ci_high"].as_f64().unwrap(), 1e-9);
        for (greater, key) in [(true, "p_greater"), (false, "p_less")] {
            close(
                &format!("{what}: {key}"),
                stats::binomial_test(k, n, 0.5, greater).unwrap(),
                p[key].as_f64().unwrap(),
                1e-9,
            );
        }
    }
    assert!(stats::clopper_pearson(1, 0, 0.95).is_none());
    assert!(stats::clopper_pearson(3, 2, 0.95).is_none());
    assert!(stats::clopper_pearson(3, 5, 1.5).is_none());
}

fn c1(a: &Value, b: &Value) -> ClaimResult {
    let sets = ResultSets {
        specialized: set(a),
        non_specialized: set(b),
        ..ResultSets::default()
    };
    evaluate(&sets, Options::default()).swap_remove(0)
}

/// Constant per-structure differences: the signed-rank test decides, with scipy's p, and
/// both the reason and `decided_by` name it; two structures cannot be decided.
#[test]
fn the_fallback_and_a_design_too_small_are_named() {
    let g = golden();
    let f = &g["fallback"];
    let c = c1(&f["a"], &f["b"]);
    assert_verdict(&c, f, "C1");
    let test = c.decided_by.clone().unwrap();
    assert!(
        test.starts_with(f["deciding_test"].as_str().unwrap()),
        "{test}"
    );
    assert!(c.reason.contains("Wilcoxon signed-rank") && !c.reason.contains("paired t,"));
    close(
        "fallback p",
        c.p_value.unwrap(),
        f["deciding_p"].as_f64().unwrap(),
        1e-9,
    );
    let f = &g["two_structures"];
    let c = c1(&f["a"], &f["b"]);
    assert_verdict(&c, f, "C1");
}

/// C5 and C6 on counts of castes among the runs at their structure: verdict, deciding p and
/// the exact 90% interval, as scipy's one-sided `binomtest` gives them; C4's runs needed.
#[test]
fn caste_claims_and_c4s_design_agree_with_scipy() {
    let g = golden();
    for f in g["castes"].as_array().unwrap() {
        let claim = f["claim"].as_str().unwrap();
        let (k, n) = (
            f["k"].as_u64().unwrap() as usize,
            f["n"].as_u64().unwrap() as usize,
        );
        let (structure, caste) = if claim == "C5" {
            (7, Some("detector".to_owned()))
        } else {
            (4, None)
        };
        let other = if claim == "C5" {
            None
        } else {
            Some("evaluator".to_owned())
        };
        let teams: Vec<Team> = (0..n)
            .map(|i| Team {
                structure,
                rrvg: 1000.0 + i as f64,
                caste: if i < k { caste.clone() } else { other.clone() },
            })
            .collect();
        let sets = if claim == "C5" {
            ResultSets {
                cone_teams: teams,
                ..ResultSets::default()
            }
        } else {
            ResultSets {
                conventional_teams: teams,
                ..ResultSets::default()
            }
        };
        let what = format!("{claim} {k} of {n}");
        let c = decided_as_fixture(&sets, claim, &what, f, 1e-9);
        let ci = stats::clopper_pearson(k, n, 0.90).unwrap();
        close(&what, ci.ci_low, f["ci90"][0].as_f64().unwrap(), 1e-9);
        close(&what, ci.ci_high, f["ci90"][1].as_f64().unwrap(), 1e-9);
        assert!(
            c.reason
                .contains(&format!("[{:.2}, {:.2}]", ci.ci_low, ci.ci_high)),
            "{what}: {}",
            c.reason
        );
    }
    assert_eq!(
        claims::c4_runs_needed(26, 10),
        g["c4_runs_needed"].as_u64().map(|r| r as usize)
    );
}
