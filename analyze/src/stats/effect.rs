//! Effect sizes.

use statrs::distribution::{ContinuousCDF, StudentsT};

use super::{EffectSize, StatsError, check, mean, variance};

/// Hedges' g (a - b): Cohen's d on the pooled sd, times the small-sample correction
/// J = 1 - 3 / (4 (na + nb) - 9), with a 95% interval g +- t(0.975, na + nb - 2) SE,
/// SE = sqrt((na + nb) / (na nb) + g^2 / (2 (na + nb))), as `pingouin.compute_effsize(a, b,
/// eftype="hedges")` and `pingouin.compute_esci(g, na, nb, eftype="hedges")` (and R's
/// `effsize::cohen.d(hedges.correction = TRUE, noncentral = FALSE)`).
pub fn hedges_g(a: &[f64], b: &[f64]) -> Result<EffectSize, StatsError> {
    check("Hedges' g", 2, &[a, b])?;
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let df = na + nb - 2.0;
    let pooled = (((na - 1.0) * variance(a) + (nb - 1.0) * variance(b)) / df).sqrt();
    if pooled == 0.0 {
        return Err(StatsError::ZeroVariance { test: "Hedges' g" });
    }
    let j = 1.0 - 3.0 / (4.0 * (na + nb) - 9.0);
    let g = j * (mean(a) - mean(b)) / pooled;
    let se = ((na + nb) / (na * nb) + g * g / (2.0 * (na + nb))).sqrt();
    let crit = StudentsT::new(0.0, 1.0, df)
        .expect("df > 0")
        .inverse_cdf(0.975);
    Ok(EffectSize {
        g,
        ci_low: g - crit * se,
        ci_high: g + crit * se,
    })
}
