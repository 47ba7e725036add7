//! The statistics of section 10 and the report: t-tests (Student, Welch, paired, and TOST
//! equivalence), rank tests (Mann-Whitney U, Wilcoxon signed-rank), normality (the paper's
//! plain Kolmogorov-Smirnov, Lilliefors, Shapiro-Wilk), Hedges' g with a confidence
//! interval, Holm's correction, and the exact (Clopper-Pearson) interval of a proportion. Distribution functions come from statrs; the tests are
//! here, following the definitions of scipy and statsmodels so results can be checked
//! against them (golden tests in `tests/stats_golden.rs`, values made by
//! `tests/golden/make_stats_golden.py`).

mod binomial;
mod effect;
mod normality;
mod power;
mod rank;
mod t;

pub use binomial::{Proportion, binomial_test, clopper_pearson};
pub use effect::hedges_g;
pub use normality::{kolmogorov_cdf, ks_normal, lilliefors, shapiro_wilk};
pub use power::{binomial_min_share, d_z_interval, min_detectable_d_z, nct_sf, paired_t_power};
pub use rank::{mann_whitney_u, mann_whitney_u_alt, wilcoxon_signed_rank};
pub use t::{
    PairedDifference, paired_difference, paired_t, student_t, student_t_alt, tost_paired, welch_t,
};

/// Errors of the tests.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StatsError {
    /// A sample is too small for the test.
    #[error("{test} needs at least {needed} values per sample, got {got}")]
    TooFew {
        /// Test name.
        test: &'static str,
        /// Minimum size.
        needed: usize,
        /// Size given.
        got: usize,
    },
    /// A sample contains NaN or infinity.
    #[error("{test}: samples must be finite")]
    NotFinite {
        /// Test name.
        test: &'static str,
    },
    /// The samples have no spread: the statistic is undefined.
    #[error("{test}: zero variance")]
    ZeroVariance {
        /// Test name.
        test: &'static str,
    },
    /// Paired samples of different lengths.
    #[error("{test}: paired samples must have equal lengths, got {a} and {b}")]
    Unpaired {
        /// Test name.
        test: &'static str,
        /// First length.
        a: usize,
        /// Second length.
        b: usize,
    },
}

/// The alternative hypothesis of a test of `a` against `b`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Alternative {
    /// `a` and `b` differ.
    TwoSided,
    /// `a` is larger than `b`.
    Greater,
    /// `a` is smaller than `b`.
    Less,
}

/// A test statistic and its p-value (two-sided unless the function says otherwise).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TestResult {
    /// The statistic (t, U, W, D).
    pub statistic: f64,
    /// The p-value under the test's alternative.
    pub p_value: f64,
    /// Degrees of freedom (t-tests; NaN otherwise).
    pub df: f64,
}

/// Hedges' g with a 95% confidence interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EffectSize {
    /// Bias-corrected standardized mean difference (a - b).
    pub g: f64,
    /// Lower bound of the 95% interval.
    pub ci_low: f64,
    /// Upper bound of the 95% interval.
    pub ci_high: f64,
}

fn check(test: &'static str, needed: usize, samples: &[&[f64]]) -> Result<(), StatsError> {
    for s in samples {
        if s.len() < needed {
            return Err(StatsError::TooFew {
                test,
                needed,
                got: s.len(),
            });
        }
        if s.iter().any(|x| !x.is_finite()) {
            return Err(StatsError::NotFinite { test });
        }
    }
    Ok(())
}

fn check_paired(test: &'static str, a: &[f64], b: &[f64]) -> Result<(), StatsError> {
    if a.len() == b.len() {
        Ok(())
    } else {
        Err(StatsError::Unpaired {
            test,
            a: a.len(),
            b: b.len(),
        })
    }
}

/// Arithmetic mean.
#[must_use]
pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Sample variance (n - 1 in the denominator).
#[must_use]
pub fn variance(x: &[f64]) -> f64 {
    let m = mean(x);
    x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() as f64 - 1.0)
}

/// An ordinary least-squares line and its slope's 95% confidence interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slope {
    /// Slope of y on x.
    pub slope: f64,
    /// Intercept.
    pub intercept: f64,
    /// Standard error of the slope.
    pub stderr: f64,
    /// 95% interval of the slope (t with n - 2 degrees of freedom).
    pub ci_low: f64,
    /// Upper bound.
    pub ci_high: f64,
}

/// Least-squares regression of `y` on `x` (`scipy.stats.linregress(x, y)`: slope,
/// intercept, stderr), with the slope's 95% interval.
pub fn linear_regression(x: &[f64], y: &[f64]) -> Result<Slope, StatsError> {
    const TEST: &str = "linear regression";
    check_paired(TEST, x, y)?;
    check(TEST, 3, &[x, y])?;
    let n = x.len() as f64;
    let (mx, my) = (mean(x), mean(y));
    let sxx: f64 = x.iter().map(|v| (v - mx) * (v - mx)).sum();
    if sxx == 0.0 {
        return Err(StatsError::ZeroVariance { test: TEST });
    }
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let sse: f64 = x
        .iter()
        .zip(y)
        .map(|(a, b)| (b - intercept - slope * a).powi(2))
        .sum();
    let stderr = (sse / (n - 2.0) / sxx).sqrt();
    let crit = {
        use statrs::distribution::{ContinuousCDF, StudentsT};
        StudentsT::new(0.0, 1.0, n - 2.0)
            .expect("n > 2")
            .inverse_cdf(0.975)
    };
    Ok(Slope {
        slope,
        intercept,
        stderr,
        ci_low: slope - crit * stderr,
        ci_high: slope + crit * stderr,
    })
}

/// Holm's step-down adjusted p-values, in the input order
/// (`statsmodels.stats.multitest.multipletests(p, method="holm")[1]`).
#[must_use]
pub fn holm(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&i, &j| p[i].total_cmp(&p[j]).then(i.cmp(&j)));
    let mut adjusted = vec![0.0; m];
    let mut running = 0.0f64;
    for (k, &i) in order.iter().enumerate() {
        running = running.max(((m - k) as f64 * p[i]).min(1.0));
        adjusted[i] = running;
    }
    adjusted
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holm_by_hand() {
        // Sorted 0.01, 0.02, 0.04, 0.30 -> 4 x 0.01, 3 x 0.02, 2 x 0.04, 1 x 0.30, made
        // monotone: 0.04, 0.06, 0.08, 0.30.
        let adj = holm(&[0.04, 0.01, 0.30, 0.02]);
        let want = [0.08, 0.04, 0.30, 0.06];
        for (a, w) in adj.iter().zip(want) {
            assert!((a - w).abs() < 1e-12, "{adj:?}");
        }
        assert_eq!(holm(&[0.9, 0.8]), vec![1.0, 1.0]);
    }

    #[test]
    fn bad_samples_are_errors() {
        assert!(matches!(
            student_t(&[1.0], &[1.0, 2.0]),
            Err(StatsError::TooFew { .. })
        ));
        assert!(matches!(
            welch_t(&[1.0, f64::NAN], &[1.0, 2.0]),
            Err(StatsError::NotFinite { .. })
        ));
        assert!(matches!(
            student_t(&[1.0, 1.0], &[1.0, 1.0]),
            Err(StatsError::ZeroVariance { .. })
        ));
        assert!(matches!(
            paired_t(&[1.0, 2.0], &[1.0, 2.0, 3.0], Alternative::TwoSided),
            Err(StatsError::Unpaired { .. })
        ));
    }
}
