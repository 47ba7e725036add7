//! The statistics of section 10 and the report: Kolmogorov-Smirnov normality, Student's and
//! Welch's t-tests, Mann-Whitney U, Hedges' g with a confidence interval. Distribution
//! functions come from statrs; what it lacks (the exact Kolmogorov distribution, the exact
//! Mann-Whitney distribution, the tests themselves) is here, following scipy's definitions
//! so results can be checked against it (golden tests in `tests/stats_golden.rs`).

use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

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
    /// Both samples are constant: the statistic is undefined.
    #[error("{test}: zero variance in both samples")]
    ZeroVariance {
        /// Test name.
        test: &'static str,
    },
}

/// A test statistic and its two-sided p-value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TestResult {
    /// The statistic (t, U or D).
    pub statistic: f64,
    /// Two-sided p-value.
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

fn t_p_value(t: f64, df: f64) -> f64 {
    let dist = StudentsT::new(0.0, 1.0, df).expect("df > 0");
    (2.0 * dist.sf(t.abs())).min(1.0)
}

/// Student's independent two-sample t-test with pooled variance
/// (`scipy.stats.ttest_ind(a, b)`).
pub fn student_t(a: &[f64], b: &[f64]) -> Result<TestResult, StatsError> {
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
        p_value: t_p_value(t, df),
        df,
    })
}

/// Welch's unequal-variance t-test (`scipy.stats.ttest_ind(a, b, equal_var=False)`).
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
        p_value: t_p_value(t, df),
        df,
    })
}

/// Ranks with ties averaged (1-based), and the tie groups' sizes.
fn ranks(values: &[f64]) -> (Vec<f64>, Vec<usize>) {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&i, &j| values[i].total_cmp(&values[j]));
    let mut r = vec![0.0; values.len()];
    let mut ties = Vec::new();
    let mut k = 0;
    while k < order.len() {
        let mut end = k + 1;
        // Ties are exact equality by definition of a rank test.
        while end < order.len() && values[order[end]].total_cmp(&values[order[k]]).is_eq() {
            end += 1;
        }
        let avg = (k + end + 1) as f64 / 2.0;
        for &i in &order[k..end] {
            r[i] = avg;
        }
        if end - k > 1 {
            ties.push(end - k);
        }
        k = end;
    }
    (r, ties)
}

/// Number of ways to reach each U (0..=n1*n2) for samples of sizes n1, n2 without ties.
fn u_counts(n1: usize, n2: usize) -> Vec<f64> {
    // f[i][j][u]: arrangements of i from the first sample and j from the second with U = u,
    // by the recurrence f(i, j, u) = f(i - 1, j, u - j) + f(i, j - 1, u).
    let max = n1 * n2;
    let mut prev: Vec<Vec<f64>> = vec![vec![0.0; max + 1]; n2 + 1];
    for row in &mut prev {
        row[0] = 1.0;
    }
    for _ in 1..=n1 {
        let mut cur: Vec<Vec<f64>> = vec![vec![0.0; max + 1]; n2 + 1];
        cur[0][0] = 1.0;
        for j in 1..=n2 {
            for u in 0..=max {
                let a = if u >= j { prev[j][u - j] } else { 0.0 };
                cur[j][u] = a + cur[j - 1][u];
            }
        }
        prev = cur;
    }
    prev.swap_remove(n2)
}

/// Two-sided Mann-Whitney U test (`scipy.stats.mannwhitneyu(a, b)`, method "auto": exact
/// when there are no ties and at least one sample has at most 8 values, otherwise the
/// normal approximation with tie and continuity corrections). The statistic is U of `a`.
pub fn mann_whitney_u(a: &[f64], b: &[f64]) -> Result<TestResult, StatsError> {
    check("Mann-Whitney U", 1, &[a, b])?;
    let (n1, n2) = (a.len(), b.len());
    let all: Vec<f64> = a.iter().chain(b).copied().collect();
    let (r, ties) = ranks(&all);
    let r1: f64 = r[..n1].iter().sum();
    let u1 = r1 - (n1 * (n1 + 1)) as f64 / 2.0;
    let (f1, f2) = (n1 as f64, n2 as f64);
    let u2 = f1 * f2 - u1;
    let u = u1.max(u2);
    let p = if !(n1 > 8 && n2 > 8) && ties.is_empty() {
        // U's distribution is symmetric in the two sizes; the smaller as n2 keeps the
        // table small.
        let counts = u_counts(n1.max(n2), n1.min(n2));
        let total: f64 = counts.iter().sum();
        // P(U >= u), U integral here.
        let sf: f64 = counts[u.round() as usize..].iter().sum::<f64>() / total;
        (2.0 * sf).min(1.0)
    } else {
        let n = f1 + f2;
        let tie_term: f64 =
            ties.iter().map(|&t| (t * t * t - t) as f64).sum::<f64>() / (n * (n - 1.0));
        let s = (f1 * f2 / 12.0 * ((n + 1.0) - tie_term)).sqrt();
        if s == 0.0 {
            return Err(StatsError::ZeroVariance {
                test: "Mann-Whitney U",
            });
        }
        let z = (u - f1 * f2 / 2.0 - 0.5) / s;
        let normal = Normal::new(0.0, 1.0).expect("standard normal");
        (2.0 * normal.sf(z)).min(1.0)
    };
    Ok(TestResult {
        statistic: u1,
        p_value: p,
        df: f64::NAN,
    })
}

/// Exact CDF of the two-sided one-sample Kolmogorov-Smirnov statistic, `P(D_n < d)`
/// (Marsaglia, Tsang and Wang 2003, "Evaluating Kolmogorov's distribution").
#[must_use]
pub fn kolmogorov_cdf(n: usize, d: f64) -> f64 {
    let nf = n as f64;
    if d <= 0.5 / nf {
        return 0.0;
    }
    if d >= 1.0 {
        return 1.0;
    }
    let k = (nf * d) as usize + 1;
    let m = 2 * k - 1;
    let h = k as f64 - nf * d;
    let mut hm = vec![0.0f64; m * m];
    for i in 0..m {
        for j in 0..m {
            hm[i * m + j] = if i + 1 >= j { 1.0 } else { 0.0 };
        }
    }
    for i in 0..m {
        hm[i * m] -= h.powi(i as i32 + 1);
        hm[(m - 1) * m + i] -= h.powi((m - i) as i32);
    }
    hm[(m - 1) * m] += if 2.0 * h - 1.0 > 0.0 {
        (2.0 * h - 1.0).powi(m as i32)
    } else {
        0.0
    };
    for i in 0..m {
        for j in 0..m {
            if i + 1 > j {
                for g in 1..=(i + 1 - j) {
                    hm[i * m + j] /= g as f64;
                }
            }
        }
    }
    // Q = H^n, with exponent tracking to avoid overflow.
    let (q, mut exp) = matrix_power(&hm, m, n);
    let mut s = q[(k - 1) * m + k - 1];
    for i in 1..=n {
        s *= i as f64 / nf;
        if s < 1e-140 {
            s *= 1e140;
            exp -= 140;
        }
    }
    s * 10f64.powi(exp)
}

fn matrix_mul(a: &[f64], b: &[f64], m: usize) -> Vec<f64> {
    let mut c = vec![0.0; m * m];
    for i in 0..m {
        for k in 0..m {
            let aik = a[i * m + k];
            if aik == 0.0 {
                continue;
            }
            for j in 0..m {
                c[i * m + j] += aik * b[k * m + j];
            }
        }
    }
    c
}

fn matrix_power(a: &[f64], m: usize, n: usize) -> (Vec<f64>, i32) {
    if n == 1 {
        return (a.to_vec(), 0);
    }
    let (half, e) = matrix_power(a, m, n / 2);
    let mut v = matrix_mul(&half, &half, m);
    let mut exp = 2 * e;
    if n % 2 == 1 {
        v = matrix_mul(a, &v, m);
    }
    if v[(m / 2) * m + m / 2] > 1e140 {
        for x in &mut v {
            *x *= 1e-140;
        }
        exp += 140;
    }
    (v, exp)
}

/// Kolmogorov-Smirnov test of normality as `scipy.stats.kstest(x, "norm", args=(mean, sd))`
/// with the sample's own mean and sd (n - 1): statistic D and the exact two-sided p-value.
/// (Estimating the parameters from the sample makes the test conservative; this is the
/// test the paper's section 10 describes, not Lilliefors'.)
pub fn ks_normal(x: &[f64]) -> Result<TestResult, StatsError> {
    check("Kolmogorov-Smirnov", 2, &[x])?;
    let (m, sd) = (mean(x), variance(x).sqrt());
    if sd == 0.0 {
        return Err(StatsError::ZeroVariance {
            test: "Kolmogorov-Smirnov",
        });
    }
    let normal = Normal::new(m, sd).expect("sd > 0");
    let mut sorted = x.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len() as f64;
    let d = sorted
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let c = normal.cdf(v);
            ((i as f64 + 1.0) / n - c).max(c - i as f64 / n)
        })
        .fold(0.0, f64::max);
    Ok(TestResult {
        statistic: d,
        p_value: (1.0 - kolmogorov_cdf(sorted.len(), d)).clamp(0.0, 1.0),
        df: f64::NAN,
    })
}

/// Hedges' g (a - b) with the small-sample correction J = 1 - 3 / (4 df - 1) and a 95%
/// normal-approximation interval, SE = sqrt((na + nb) / (na nb) + g^2 / (2 (na + nb))).
pub fn hedges_g(a: &[f64], b: &[f64]) -> Result<EffectSize, StatsError> {
    check("Hedges' g", 2, &[a, b])?;
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let df = na + nb - 2.0;
    let pooled = (((na - 1.0) * variance(a) + (nb - 1.0) * variance(b)) / df).sqrt();
    if pooled == 0.0 {
        return Err(StatsError::ZeroVariance { test: "Hedges' g" });
    }
    let j = 1.0 - 3.0 / (4.0 * df - 1.0);
    let g = j * (mean(a) - mean(b)) / pooled;
    let se = ((na + nb) / (na * nb) + g * g / (2.0 * (na + nb))).sqrt();
    let z = Normal::new(0.0, 1.0)
        .expect("standard normal")
        .inverse_cdf(0.975);
    Ok(EffectSize {
        g,
        ci_low: g - z * se,
        ci_high: g + z * se,
    })
}

#[cfg(test)]
#[allow(
    clippy::float_cmp,
    reason = "ranks and counts are exact small integers and halves"
)]
mod tests {
    use super::*;

    #[test]
    fn ranks_average_ties() {
        let (r, ties) = ranks(&[3.0, 1.0, 3.0, 2.0]);
        assert_eq!(r, vec![3.5, 1.0, 3.5, 2.0]);
        assert_eq!(ties, vec![2]);
    }

    #[test]
    fn u_distribution_sums_to_binomial() {
        let c = u_counts(3, 4);
        assert_eq!(c.iter().sum::<f64>(), 35.0, "C(7, 3)");
        // Symmetric around n1 n2 / 2.
        for u in 0..=12 {
            assert_eq!(c[u], c[12 - u]);
        }
    }

    #[test]
    fn kolmogorov_cdf_edges() {
        assert_eq!(kolmogorov_cdf(10, 0.01), 0.0);
        assert_eq!(kolmogorov_cdf(10, 1.0), 1.0);
        let mid = kolmogorov_cdf(10, 0.3);
        assert!(mid > 0.5 && mid < 1.0);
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
    }
}
