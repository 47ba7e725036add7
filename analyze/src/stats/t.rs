//! t-tests: Student's and Welch's independent two-sample tests, the paired test, and the
//! paired two one-sided tests (TOST) of equivalence.

use statrs::distribution::{ContinuousCDF, StudentsT};

use super::{Alternative, StatsError, TestResult, check, check_paired, mean, variance};

/// The p-value of `t` with `df` degrees of freedom under `alt`.
pub(super) fn t_p_value(t: f64, df: f64, alt: Alternative) -> f64 {
    let dist = StudentsT::new(0.0, 1.0, df).expect("df > 0");
    match alt {
        Alternative::TwoSided => (2.0 * dist.sf(t.abs())).min(1.0),
        Alternative::Greater => dist.sf(t),
        Alternative::Less => dist.cdf(t),
    }
}

/// Student's independent two-sample t-test with pooled variance, two-sided
/// (`scipy.stats.ttest_ind(a, b)`).
pub fn student_t(a: &[f64], b: &[f64]) -> Result<TestResult, StatsError> {
    student_t_alt(a, b, Alternative::TwoSided)
}

/// Student's t-test under `alt` (`scipy.stats.ttest_ind(a, b, alternative=...)`).
pub fn student_t_alt(a: &[f64], b: &[f64], alt: Alternative) -> Result<TestResult, StatsError> {
    check("Student's t-test", 2, &[a, b])?;
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let df = na + nb - 2.0;
    let pooled = ((na - 1.0) * variance(a) + (nb - 1.0) * variance(b)) / df;
    if pooled == 0.0 {
        return Err(StatsError::ZeroVariance {
            test: "Student's t-test",
        });
    }
    let t = (mean(a) - mean(b)) / (pooled * (1.0 / na + 1.0 / nb)).sqrt();
    Ok(TestResult {
        statistic: t,
        p_value: t_p_value(t, df, alt),
        df,
    })
}

/// Welch's unequal-variance t-test, two-sided (`scipy.stats.ttest_ind(a, b,
/// equal_var=False)`).
pub fn welch_t(a: &[f64], b: &[f64]) -> Result<TestResult, StatsError> {
    check("Welch's t-test", 2, &[a, b])?;
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let (va, vb) = (variance(a) / na, variance(b) / nb);
    if va + vb == 0.0 {
        return Err(StatsError::ZeroVariance {
            test: "Welch's t-test",
        });
    }
    let t = (mean(a) - mean(b)) / (va + vb).sqrt();
    let df = (va + vb).powi(2) / (va * va / (na - 1.0) + vb * vb / (nb - 1.0));
    Ok(TestResult {
        statistic: t,
        p_value: t_p_value(t, df, Alternative::TwoSided),
        df,
    })
}

/// The paired differences `a - b`, their mean and standard error.
fn differences(test: &'static str, a: &[f64], b: &[f64]) -> Result<(f64, f64, f64), StatsError> {
    check_paired(test, a, b)?;
    check(test, 2, &[a, b])?;
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let n = d.len() as f64;
    let se = (variance(&d) / n).sqrt();
    if se == 0.0 {
        return Err(StatsError::ZeroVariance { test });
    }
    Ok((mean(&d), se, n - 1.0))
}

/// Paired t-test of `a - b` under `alt` (`scipy.stats.ttest_rel(a, b, alternative=...)`).
pub fn paired_t(a: &[f64], b: &[f64], alt: Alternative) -> Result<TestResult, StatsError> {
    let (m, se, df) = differences("paired t-test", a, b)?;
    let t = m / se;
    Ok(TestResult {
        statistic: t,
        p_value: t_p_value(t, df, alt),
        df,
    })
}

/// The paired differences `a - b` summarised for a one-sided paired t: their mean, its
/// one-sided confidence bounds, and the standardized mean difference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedDifference {
    /// Mean of `a - b`.
    pub mean: f64,
    /// One-sided lower bound: the mean exceeds it with the given confidence
    /// (`scipy.stats.ttest_rel(a, b, alternative="greater").confidence_interval(level).low`).
    pub lower: f64,
    /// One-sided upper bound (`alternative="less"`, `.high`).
    pub upper: f64,
    /// Cohen's `d_z`: the mean over the differences' standard deviation (n - 1).
    pub d_z: f64,
}

/// [`PairedDifference`] at confidence `level` (e.g. 0.95).
pub fn paired_difference(a: &[f64], b: &[f64], level: f64) -> Result<PairedDifference, StatsError> {
    let (m, se, df) = differences("paired t-test", a, b)?;
    let crit = StudentsT::new(0.0, 1.0, df)
        .expect("df > 0")
        .inverse_cdf(level);
    Ok(PairedDifference {
        mean: m,
        lower: m - crit * se,
        upper: m + crit * se,
        d_z: m / (se * (df + 1.0).sqrt()),
    })
}

/// The two one-sided tests of a paired equivalence test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tost {
    /// The equivalence p-value: the larger of the two one-sided p-values.
    pub p_value: f64,
    /// H0: mean(a - b) <= low, against "greater".
    pub lower: TestResult,
    /// H0: mean(a - b) >= high, against "less".
    pub upper: TestResult,
}

/// Paired TOST: is the mean of `a - b` inside `(low, high)`?
/// (`statsmodels.stats.weightstats.ttost_paired(a, b, low, high)`).
pub fn tost_paired(a: &[f64], b: &[f64], low: f64, high: f64) -> Result<Tost, StatsError> {
    let (m, se, df) = differences("paired TOST", a, b)?;
    let t_low = (m - low) / se;
    let t_high = (m - high) / se;
    let lower = TestResult {
        statistic: t_low,
        p_value: t_p_value(t_low, df, Alternative::Greater),
        df,
    };
    let upper = TestResult {
        statistic: t_high,
        p_value: t_p_value(t_high, df, Alternative::Less),
        df,
    };
    Ok(Tost {
        p_value: lower.p_value.max(upper.p_value),
        lower,
        upper,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_sided_p_values_split_the_two_sided_one() {
        let a = [5.1, 4.9, 6.2, 5.8, 6.0];
        let b = [4.0, 4.4, 5.1, 4.2, 5.5];
        let two = paired_t(&a, &b, Alternative::TwoSided).unwrap();
        let greater = paired_t(&a, &b, Alternative::Greater).unwrap();
        let less = paired_t(&a, &b, Alternative::Less).unwrap();
        assert!(two.statistic > 0.0);
        assert!((greater.p_value * 2.0 - two.p_value).abs() < 1e-12);
        assert!((greater.p_value + less.p_value - 1.0).abs() < 1e-12);
        // By hand: differences 1.1 0.5 1.1 1.6 0.5, mean 0.96, sd 0.4669, t = 4.598.
        assert!((two.statistic - 4.5979).abs() < 1e-3, "{}", two.statistic);
    }

    #[test]
    fn tost_is_the_worse_of_its_two_tests() {
        let a = [10.0, 11.0, 9.5, 10.5, 10.2, 9.8];
        let b = [10.1, 10.8, 9.7, 10.4, 10.0, 9.9];
        let t = tost_paired(&a, &b, -1.0, 1.0).unwrap();
        assert!(t.p_value < 0.01, "tiny differences are equivalent within 1");
        assert!((t.p_value - t.lower.p_value.max(t.upper.p_value)).abs() < 1e-15);
        let wide = tost_paired(&a, &b, -0.01, 0.01).unwrap();
        assert!(wide.p_value > 0.3, "not equivalent within 0.01");
    }
}
