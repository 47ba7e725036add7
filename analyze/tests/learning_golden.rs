//! The learning verdict (`baselines`) against scipy: each fixture of
//! `golden/learning_golden.json` (made by `golden/make_learning_golden.py`) gives nine runs,
//! their random teams and the random-search runs at the same seeds; the one-sided paired t
//! p-values, the one-sided 95% bounds of the mean difference and Cohen's `d_z` of each
//! comparison, and the verdict of the stated rule, all computed by scipy and numpy.

use redrock_analyze::baselines::{self, Comparison, Run, Shares};
use redrock_analyze::claims::Verdict;
use serde_json::Value;

fn close(what: &str, got: f64, want: f64) {
    let scale = want.abs().max(1e-300);
    assert!(
        (got - want).abs() <= 1e-9 * scale.max(1e-6) || (got - want).abs() <= 1e-12,
        "{what}: got {got}, scipy {want}"
    );
}

fn team(v: &Value) -> (Vec<f64>, Shares) {
    let rrvg = v["rrvg"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let shares = Shares {
        delivered: v["delivered"].as_f64(),
        evaluated: v["evaluated"].as_f64(),
    };
    (rrvg, shares)
}

fn check(name: &str, c: &Comparison, want: &Value) {
    close(
        &format!("{name}: p above"),
        c.p_greater,
        want["p_greater"].as_f64().unwrap(),
    );
    close(
        &format!("{name}: p below"),
        c.p_less,
        want["p_less"].as_f64().unwrap(),
    );
    let d = c.difference.expect("the differences have spread");
    close(
        &format!("{name}: mean"),
        d.mean,
        want["mean_difference"].as_f64().unwrap(),
    );
    close(
        &format!("{name}: lower bound"),
        d.lower,
        want["lower"].as_f64().unwrap(),
    );
    close(
        &format!("{name}: upper bound"),
        d.upper,
        want["upper"].as_f64().unwrap(),
    );
    close(
        &format!("{name}: d_z"),
        d.d_z,
        want["d_z"].as_f64().unwrap(),
    );
    assert_eq!(c.pairs, 9, "{name}");
    assert_eq!(c.test, "paired t, one-sided", "{name}: the t decides");
}

#[test]
fn learning_verdicts_agree_with_scipy() {
    let golden: Value = serde_json::from_str(include_str!("golden/learning_golden.json")).unwrap();
    let mut seen = Vec::new();
    for f in golden["fixtures"].as_array().unwrap() {
        let name = f["name"].as_str().unwrap();
        let structures: Vec<u32> = f["structures"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap() as u32)
            .collect();
        let seeds: Vec<u64> = f["seeds"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap())
            .collect();
        let (finals, final_shares) = team(&f["final"]);
        let (teams, team_shares) = team(&f["random_team"]);
        let (search, search_shares) = team(&f["random_search"]);
        let runs: Vec<Run> = (0..finals.len())
            .map(|i| Run {
                structure: structures[i],
                seed: seeds[i],
                rrvg: finals[i],
                shares: final_shares,
                random_team: Some((teams[i], team_shares)),
            })
            .collect();
        // Random search in another order: pairs are found by (structure, seed).
        let searches: Vec<Run> = (0..search.len())
            .rev()
            .map(|i| Run {
                structure: structures[i],
                seed: seeds[i],
                rrvg: search[i],
                shares: search_shares,
                random_team: None,
            })
            .collect();
        let r = baselines::verdict("conventional", &runs, &searches);
        check(
            &format!("{name}, random team"),
            r.random_team.as_ref().unwrap(),
            &f["against_random_team"],
        );
        check(
            &format!("{name}, random search"),
            r.random_search.as_ref().unwrap(),
            &f["against_random_search"],
        );
        assert_eq!(
            r.verdict.word(),
            f["verdict"].as_str().unwrap(),
            "{name}: {}",
            r.reason
        );
        seen.push(r.verdict);
    }
    for v in [
        Verdict::Holds,
        Verdict::NotShown,
        Verdict::Contradicted,
        Verdict::AtCeiling,
    ] {
        assert!(seen.contains(&v), "no fixture reaches {v}");
    }
}

/// Without random-search runs at the runs' seeds, or with fewer than three pairs, there is
/// not enough data, and the reason says what is missing.
#[test]
fn a_missing_baseline_is_not_enough_data() {
    let run = |seed: u64, rrvg: f64| Run {
        structure: 5,
        seed,
        rrvg,
        shares: Shares::default(),
        random_team: Some((rrvg - 1000.0, Shares::default())),
    };
    let runs: Vec<Run> = (0..5).map(|s| run(s, 5000.0 + 10.0 * s as f64)).collect();
    let r = baselines::verdict("cone", &runs, &[]);
    assert_eq!(r.verdict, Verdict::NotEnoughData);
    assert!(r.reason.contains("no random-search runs"), "{}", r.reason);
    // Two random-search runs at the seeds, one at another seed: two pairs.
    let search = [run(0, 4000.0), run(1, 4100.0), run(99, 1.0)];
    let r = baselines::verdict("cone", &runs, &search);
    assert_eq!(r.random_search.as_ref().unwrap().pairs, 2);
    assert_eq!(r.verdict, Verdict::NotEnoughData, "{}", r.reason);
    // Every difference from the random team is 1000: the t is undefined, the signed-rank
    // test decides and is named (exact p for 5 pairs all above: 1/32).
    let c = r.random_team.as_ref().unwrap();
    assert!(c.test.starts_with("Wilcoxon signed-rank"), "{}", c.test);
    assert!((c.p_greater - 1.0 / 32.0).abs() < 1e-12, "{}", c.p_greater);
    assert!(c.difference.is_none());
}
