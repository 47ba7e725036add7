//! Tests of the report's sections on hand-made rows whose answers are worked out here.

use super::learning::learning_curves;
use super::*;

/// An NE run whose test RRVG per generation is `curve`, on a world of `valued` rocks.
fn ne_run(method: &str, curve: Vec<f64>, valued: u32) -> Row {
    Row {
        file: format!("{method}.mcap"),
        experiment: "e".to_owned(),
        method: method.to_owned(),
        group: String::new(),
        structure: 1,
        seed: 1,
        rrvg: curve.last().map(|&v| v as u32),
        valued_rocks: Some(valued),
        supply_fraction: None,
        detectors: None,
        evaluators: None,
        communicators: None,
        unspecialized: None,
        caste: None,
        specialized_group: None,
        complete: true,
        config_toml: String::new(),
        deployed_rrvg: Vec::new(),
        fitness_mean: Vec::new(),
        test_rrvg: curve,
        deployed_roles: Vec::new(),
        deployed_fov: Vec::new(),
        ..Row::default()
    }
}

/// The verdict in the learning-curve row of `label`.
fn verdict(md: &str, label: &str) -> String {
    md.lines()
        .find(|l| l.starts_with(&format!("| {label} |")))
        .and_then(|l| l.trim_end_matches(" |").rsplit(" | ").next())
        .unwrap_or_default()
        .to_owned()
}

/// Each verdict reached by a curve shaped for it: rising by 10 per generation, falling by
/// 10, flat with +-50 alternating noise, and flat at 95% of the supply. Three runs each,
/// offset by -20, 0, +20.
#[test]
fn learning_curve_verdicts() {
    let runs = |method: &str, f: &dyn Fn(f64) -> f64, valued: u32| -> Vec<Row> {
        [-20.0, 0.0, 20.0]
            .iter()
            .map(|&o| {
                ne_run(
                    method,
                    (0..30).map(|g| f(f64::from(g)) + o).collect(),
                    valued,
                )
            })
            .collect()
    };
    let case = |f: &dyn Fn(f64) -> f64, valued: u32| {
        let md = learning_curves(&runs("cone", f, valued));
        verdict(&md, "CONE")
    };
    let rising = case(&|g| 1000.0 + 10.0 * g, 10_000);
    assert!(rising.starts_with("still improving"), "{rising}");
    let falling = case(&|g| 3000.0 - 10.0 * g, 10_000);
    assert!(falling.starts_with("declining"), "{falling}");
    let flat = case(
        &|g| {
            2000.0
                + if (g as u32).is_multiple_of(2) {
                    50.0
                } else {
                    -50.0
                }
        },
        10_000,
    );
    assert!(flat.starts_with("no trend shown"), "{flat}");
    let ceiling = case(&|g| 9500.0 + 10.0 * g, 10_000);
    assert!(ceiling.starts_with("at the ceiling"), "{ceiling}");
    // Both methods get a row.
    let mut both = runs("cone", &|g| 1000.0 + g, 10_000);
    both.extend(runs("conventional", &|g| 1000.0 + g, 10_000));
    let md = learning_curves(&both);
    assert!(!verdict(&md, "CONE").is_empty() && !verdict(&md, "conventional NE").is_empty());
}

/// A run still going does not cut the finished runs' curve short: 30 generations
/// finished twice, 5 in a third run, partial. The finished runs' mean at generation 29
/// is (1000 + 29 + 1020 + 29) / 2 = 1039, by hand.
#[test]
fn an_unfinished_run_is_named_not_averaged() {
    let mut rows = vec![
        ne_run(
            "cone",
            (0..30).map(|g| 1000.0 + f64::from(g)).collect(),
            10_000,
        ),
        ne_run(
            "cone",
            (0..30).map(|g| 1020.0 + f64::from(g)).collect(),
            10_000,
        ),
        ne_run(
            "cone",
            (0..5).map(|g| 5000.0 + f64::from(g)).collect(),
            10_000,
        ),
    ];
    rows[2].complete = false;
    rows[2].file = "cone-s1-r02.mcap.partial".to_owned();
    let md = learning_curves(&rows);
    let row = md.lines().find(|l| l.starts_with("| CONE |")).unwrap();
    assert!(
        row.starts_with(
            "| CONE | 2 | - | 30 (0..29) | 1010 (generation 0) | 1039 (generation 29) |"
        ),
        "{row}"
    );
    assert!(
        md.contains("`cone-s1-r02.mcap.partial` has not finished (last tested generation 4)"),
        "{md}"
    );
    // With no run finished, the curve is every run's, as far as all of them go.
    for r in &mut rows {
        r.complete = false;
    }
    let md = learning_curves(&rows);
    let row = md.lines().find(|l| l.starts_with("| CONE |")).unwrap();
    assert!(row.starts_with("| CONE | 3 | - | 5 (0..4) |"), "{row}");
}

/// A curve that delivers 60% of the supply but evaluates 95% of it at its last tested
/// generation is at the ceiling, and says it is the evaluated share; the random team and
/// the 90% iterations (first and last tested generations) are in the row.
#[test]
fn a_used_up_curve_is_at_the_ceiling_on_the_evaluated_share() {
    let rows: Vec<Row> = [-20.0, 0.0, 20.0]
        .iter()
        .map(|&o| {
            let mut r = ne_run(
                "conventional",
                (0..10).map(|g| 6000.0 + o + f64::from(g)).collect(),
                10_000,
            );
            r.random_team_rrvg = Some(3000);
            r.test_evaluated_fraction = vec![0.95; 10];
            r.test_ninety_iteration = (0..10).map(|g| f64::from(900 - 10 * g)).collect();
            r
        })
        .collect();
    let md = learning_curves(&rows);
    let row = md
        .lines()
        .find(|l| l.starts_with("| conventional NE |"))
        .unwrap();
    assert!(
        row.starts_with("| conventional NE | 3 | 3000 | 10 (0..9) |"),
        "{row}"
    );
    assert!(row.contains("| 95.0% | 900, 810 |"), "{row}");
    assert!(
        verdict(&md, "conventional NE")
            .starts_with("at the ceiling: 95.0% of the valued rocks evaluated"),
        "{row}"
    );
    // Evaluated at 80%: no ceiling, the trend decides.
    let rows: Vec<Row> = rows
        .into_iter()
        .map(|mut r| {
            r.test_evaluated_fraction = vec![0.8; 10];
            r
        })
        .collect();
    assert!(
        !verdict(&learning_curves(&rows), "conventional NE").starts_with("at the ceiling"),
        "{md}"
    );
}

/// The learning verdict section: a row per baseline with the verdict, and the reason.
#[test]
fn the_learning_verdict_section_names_both_baselines() {
    let run = |method: &str, seed: u64, rrvg: u32, random: u32| {
        let mut r = ne_run(method, vec![f64::from(rrvg)], 10_000);
        r.seed = seed;
        r.structure = 1 + (seed % 3) as u32;
        r.rrvg = Some(rrvg);
        r.random_team_rrvg = Some(random);
        r
    };
    let mut rows = Vec::new();
    for seed in 0..6 {
        let s = seed as u32;
        rows.push(run("conventional", seed, 5000 + 37 * s, 2000 + 11 * s * s));
        rows.push(run(
            "random-search",
            seed,
            4000 + 23 * s * s,
            2000 + 11 * s * s,
        ));
    }
    let md = learning::learning_verdicts(&crate::baselines::verdicts(&rows));
    assert!(md.contains("## Does evolution learn? (our question, not the paper's)"));
    let rows: Vec<&str> = md
        .lines()
        .filter(|l| l.starts_with("| conventional NE |"))
        .collect();
    assert_eq!(rows.len(), 2, "{md}");
    for (row, against) in rows.iter().zip(["the random team", "random search"]) {
        let want = format!("| **holds** | {against} | 6 |");
        assert!(row.contains(&want), "{row}");
    }
    assert!(md.contains("**conventional NE: holds.** the final teams beat both baselines"));
}
