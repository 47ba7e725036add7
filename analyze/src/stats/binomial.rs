//! The exact (Clopper-Pearson) confidence interval of a binomial proportion, as scipy's
//! `binomtest(k, n).proportion_ci(method="exact")`.

use statrs::distribution::{Beta, ContinuousCDF};

/// A proportion `k / n` with its exact two-sided interval at `level` (e.g. 0.95).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Proportion {
    /// Successes.
    pub k: usize,
    /// Trials.
    pub n: usize,
    /// `k / n`.
    pub share: f64,
    /// Lower end: the `(1 - level) / 2` quantile of Beta(k, n - k + 1) (0 when k = 0).
    pub ci_low: f64,
    /// Upper end: the `(1 + level) / 2` quantile of Beta(k + 1, n - k) (1 when k = n).
    pub ci_high: f64,
}

/// `k` successes of `n` trials with the exact interval at `level`; `None` when `n` is 0,
/// `k > n`, or `level` is not strictly between 0 and 1.
#[must_use]
pub fn clopper_pearson(k: usize, n: usize, level: f64) -> Option<Proportion> {
    if n == 0 || k > n || !(level > 0.0 && level < 1.0) {
        return None;
    }
    let alpha = 1.0 - level;
    let (kf, nf) = (k as f64, n as f64);
    let ci_low = if k == 0 {
        0.0
    } else {
        Beta::new(kf, nf - kf + 1.0).ok()?.inverse_cdf(alpha / 2.0)
    };
    let ci_high = if k == n {
        1.0
    } else {
        Beta::new(kf + 1.0, nf - kf)
            .ok()?
            .inverse_cdf(1.0 - alpha / 2.0)
    };
    Some(Proportion {
        k,
        n,
        share: kf / nf,
        ci_low,
        ci_high,
    })
}

/// One-sided exact binomial test of `k` successes in `n` trials against the proportion
/// `p0`: the p-value of "more than `p0`" (`greater`) or "less than `p0`", as scipy's
/// `binomtest(k, n, p0, alternative=...)`. `None` when `n` is 0 or `k > n`.
#[must_use]
pub fn binomial_test(k: usize, n: usize, p0: f64, greater: bool) -> Option<f64> {
    use statrs::distribution::{Binomial, DiscreteCDF};
    if n == 0 || k > n {
        return None;
    }
    let b = Binomial::new(p0, n as u64).ok()?;
    Some(if greater {
        if k == 0 { 1.0 } else { b.sf(k as u64 - 1) }
    } else {
        b.cdf(k as u64)
    })
}
