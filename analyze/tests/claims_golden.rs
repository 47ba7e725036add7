//! The claims' verdicts on fixtures whose per-structure differences have spread, so the
//! paired t (or, for C3's equivalence, the paired TOST) decides: the verdict, the deciding
//! test, its p and Hedges' g against `golden/claims_golden.json`, made by
//! `golden/make_claims_golden.py` with scipy, statsmodels and pingouin. For C5 and C6 only
//! their building blocks are checked here, the exact binomial interval and test against
//! scipy's `binomtest`; their verdicts on hand-computed shares are unit tests in claims.rs.

use std::collections::BTreeMap;

use redrock_analyze::claims::{Options, ResultSets, evaluate};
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
        let c = evaluate(&sets, Options::default())
            .into_iter()
            .find(|c| c.id == claim)
            .unwrap();
        let what = format!("{claim} {name}");
        assert_eq!(
            c.verdict.word(),
            f["verdict"].as_str().unwrap(),
            "{what}: {}",
            c.reason
        );
        close(
            &format!("{what}: deciding p"),
            c.p_value.unwrap(),
            f["deciding_p"].as_f64().unwrap(),
            1e-6,
        );
        let test = f["deciding_test"].as_str().unwrap();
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
        let e = c.effect.unwrap();
        close(
            &format!("{what}: g"),
            e.g,
            f["hedges_g"].as_f64().unwrap(),
            1e-9,
        );
        close(
            &format!("{what}: g's interval"),
            e.ci_low,
            f["hedges_ci"][0].as_f64().unwrap(),
            1e-9,
        );
        close(
            &format!("{what}: g's interval"),
            e.ci_high,
            f["hedges_ci"][1].as_f64().unwrap(),
            1e-9,
        );
        seen.push((claim.to_owned(), c.verdict.word()));
    }
    // Every outcome of every claim is among the fixtures.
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
