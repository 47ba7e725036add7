//! The report's learning curves: where each NE method stands when its runs stop.

use std::fmt::Write as _;

use crate::claims;
use crate::runs::Row;
use crate::stats;

/// Where each NE method stands when its runs stop: the deployed team's RRVG on the run's
/// fixed test world at the first and last tested generations, and the least-squares slope
/// over the last half of the tested generations (all runs' points) with its 95% interval.
pub(super) fn learning_curves(rows: &[Row]) -> String {
    let mut md = String::from(
        "\n## Learning curves\n\nThe deployed team of every tested generation \
         (`evolution.test_every`) runs a test simulation on its run's test world, the same \
         world each generation and the final test's. A method is still improving where the \
         run stops when the slope over the last half of its tested generations is above zero \
         with 95% confidence; it is at the ceiling when its last tested generation gathers \
         90% or more of the valued rocks, where a flat curve says nothing about learning.\n\n\
         | method | runs | tested generations | first: mean test RRVG | last: mean test RRVG | \
         slope, last half (RRVG per generation) [95% CI] | at the end |\n|---|---|---|---|---|---|---|\n",
    );
    let mut any = false;
    let mut notes = Vec::new();
    for (method, label) in [("conventional", "conventional NE"), ("cone", "CONE")] {
        let with_curve: Vec<&Row> = rows
            .iter()
            .filter(|r| r.method == method && r.test_rrvg.iter().any(|v| v.is_finite()))
            .collect();
        // A mean curve needs every run at every generation: once some runs have finished,
        // the curve is theirs, and a run still going (or killed) is named with where it is,
        // instead of cutting every curve short at its last generation.
        let (with_curve, unfinished): (Vec<&Row>, Vec<&Row>) =
            if with_curve.iter().any(|r| r.complete) {
                with_curve.into_iter().partition(|r| r.complete)
            } else {
                (with_curve, Vec::new())
            };
        let runs: Vec<&Vec<f64>> = with_curve.iter().map(|r| &r.test_rrvg).collect();
        // The test world's valued rocks, the most a tested generation can reach.
        let supply: Option<Vec<f64>> = with_curve
            .iter()
            .map(|r| r.valued_rocks.filter(|&v| v > 0).map(f64::from))
            .collect();
        let generations = runs.iter().map(|v| v.len()).min().unwrap_or(0);
        let tested: Vec<usize> = (0..generations)
            .filter(|&g| runs.iter().all(|r| r[g].is_finite()))
            .collect();
        let (Some(&first), Some(&last)) = (tested.first(), tested.last()) else {
            continue;
        };
        any = true;
        let mean_at = |g: usize| stats::mean(&runs.iter().map(|r| r[g]).collect::<Vec<_>>());
        let half: Vec<usize> = tested[tested.len() / 2..].to_vec();
        let (x, y): (Vec<f64>, Vec<f64>) = half
            .iter()
            .flat_map(|&g| runs.iter().map(move |r| (g as f64, r[g])))
            .unzip();
        let (slope, verdict) = match stats::linear_regression(&x, &y) {
            Ok(s) => (
                format!("{:.1} [{:.1}, {:.1}]", s.slope, s.ci_low, s.ci_high),
                if s.ci_low > 0.0 {
                    "still improving"
                } else if s.ci_high < 0.0 {
                    "declining"
                } else {
                    "no trend shown"
                },
            ),
            Err(_) => ("-".to_owned(), "too few tested generations"),
        };
        // Within 10% of the supply, a flat curve says nothing about learning.
        let last_share = supply.as_ref().map(|v| {
            let shares: Vec<f64> = runs.iter().zip(v).map(|(r, s)| r[last] / s).collect();
            stats::mean(&shares)
        });
        let verdict = match last_share {
            Some(f) if f >= claims::CEILING => format!(
                "at the ceiling: {:.1}% of the valued rocks (>= {:.0}%), nothing left to learn",
                100.0 * f,
                100.0 * claims::CEILING
            ),
            Some(f) => format!("{verdict} ({:.1}% of the valued rocks)", 100.0 * f),
            None => verdict.to_owned(),
        };
        let _ = writeln!(
            md,
            "| {label} | {} | {} ({first}..{last}) | {:.0} (generation {first}) | {:.0} (generation {last}) | {slope} | {verdict} |",
            runs.len(),
            tested.len(),
            mean_at(first),
            mean_at(last)
        );
        for r in unfinished {
            let reached = r.test_rrvg.iter().rposition(|v| v.is_finite());
            notes.push(format!(
                "{label}: `{}` has not finished (last tested generation {}) and is left out of \
                 the row above.",
                r.file,
                reached.map_or_else(|| "-".to_owned(), |g| g.to_string())
            ));
        }
    }
    for note in &notes {
        let _ = writeln!(md, "\n{note}");
    }
    if any {
        md.push_str("\n![Test RRVG per generation](plots/evolution_test_rrvg.svg)\n");
        md
    } else {
        String::new()
    }
}
