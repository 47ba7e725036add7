//! C7: the normality of the four result sets' per-structure means.

use super::{ALPHA, ClaimResult, ResultSets, Verdict};
use crate::stats;

pub(super) fn c7(sets: &ResultSets) -> ClaimResult {
    let mut c = ClaimResult::new(
        "C7",
        "all four result sets (per-structure means) pass a normality test",
        "Kolmogorov-Smirnov P = 0.72, 0.99, 1.0, 0.98",
    );
    let names = ["specialized", "non-specialized", "conventional NE", "CONE"];
    let mut rejected = Vec::new();
    let mut tested = 0;
    for (name, set) in names.iter().zip([
        &sets.specialized,
        &sets.non_specialized,
        &sets.conventional,
        &sets.cone,
    ]) {
        let means: Vec<f64> = set
            .values()
            .filter(|v| !v.is_empty())
            .map(|v| stats::mean(v))
            .collect();
        let (Ok(sw), Ok(lf)) = (stats::shapiro_wilk(&means), stats::lilliefors(&means)) else {
            continue;
        };
        tested += 1;
        if let Ok(ks) = stats::ks_normal(&means) {
            c.line(
                format!("{name}: as in the paper: Kolmogorov-Smirnov, parameters from the sample"),
                &ks,
            );
        }
        c.line(format!("{name}: Lilliefors"), &lf);
        c.line(format!("{name}: Shapiro-Wilk"), &sw);
        if sw.p_value < ALPHA || lf.p_value < ALPHA {
            rejected.push(*name);
        }
    }
    "4 structures in each of the four result sets".clone_into(&mut c.needs);
    if tested < 4 {
        c.verdict = Verdict::CannotDecide;
        c.reason =
            format!("{tested} of the 4 sets have the 4 or more per-structure means the tests need");
    } else if rejected.is_empty() {
        c.verdict = Verdict::Holds;
        "no set is rejected by Shapiro-Wilk or Lilliefors at 0.05 (which does not \
                    prove normality)"
            .clone_into(&mut c.reason);
    } else {
        c.verdict = Verdict::Contradicted;
        c.reason = format!("rejected at 0.05: {}", rejected.join(", "));
    }
    c
}
