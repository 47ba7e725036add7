//! Rank tests: Mann-Whitney U for independent samples, Wilcoxon signed-rank for pairs.

use statrs::distribution::{ContinuousCDF, Normal};

use super::{Alternative, StatsError, TestResult, check, check_paired};

/// Ranks with ties averaged (1-based), and the tie groups' sizes.
pub(super) fn ranks(values: &[f64]) -> (Vec<f64>, Vec<usize>) {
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

fn standard_normal() -> Normal {
    Normal::new(0.0, 1.0).expect("standard normal")
}

/// Two-sided Mann-Whitney U test (`scipy.stats.mannwhitneyu(a, b)`).
pub fn mann_whitney_u(a: &[f64], b: &[f64]) -> Result<TestResult, StatsError> {
    mann_whitney_u_alt(a, b, Alternative::TwoSided)
}

/// Mann-Whitney U test under `alt` (`scipy.stats.mannwhitneyu(a, b, alternative=...)`,
/// method "auto": exact when there are no ties and at least one sample has at most 8
/// values, otherwise the normal approximation with tie and continuity corrections). The
/// statistic is U of `a`.
pub fn mann_whitney_u_alt(
    a: &[f64],
    b: &[f64],
    alt: Alternative,
) -> Result<TestResult, StatsError> {
    check("Mann-Whitney U", 1, &[a, b])?;
    let (n1, n2) = (a.len(), b.len());
    let all: Vec<f64> = a.iter().chain(b).copied().collect();
    let (r, ties) = ranks(&all);
    let r1: f64 = r[..n1].iter().sum();
    let u1 = r1 - (n1 * (n1 + 1)) as f64 / 2.0;
    let (f1, f2) = (n1 as f64, n2 as f64);
    let u2 = f1 * f2 - u1;
    // The tail the alternative points to: P(U >= u) for this u.
    let u = match alt {
        Alternative::TwoSided => u1.max(u2),
        Alternative::Greater => u1,
        Alternative::Less => u2,
    };
    let p = if !(n1 > 8 && n2 > 8) && ties.is_empty() {
        // U's distribution is symmetric in the two sizes; the smaller as n2 keeps the
        // table small.
        let counts = u_counts(n1.max(n2), n1.min(n2));
        let total: f64 = counts.iter().sum();
        counts[u.round() as usize..].iter().sum::<f64>() / total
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
        standard_normal().sf((u - f1 * f2 / 2.0 - 0.5) / s)
    };
    let p = if alt == Alternative::TwoSided {
        2.0 * p
    } else {
        p
    };
    Ok(TestResult {
        statistic: u1,
        p_value: p.clamp(0.0, 1.0),
        df: f64::NAN,
    })
}

/// Number of subsets of {1..n} with each sum 0..=n(n+1)/2: the null distribution of the
/// signed-rank statistic R+ (times 2^n).
fn signed_rank_counts(n: usize) -> Vec<f64> {
    let max = n * (n + 1) / 2;
    let mut c = vec![0.0; max + 1];
    c[0] = 1.0;
    for k in 1..=n {
        for s in (k..=max).rev() {
            c[s] += c[s - k];
        }
    }
    c
}

/// Wilcoxon signed-rank test of the pairs `a - b` under `alt`
/// (`scipy.stats.wilcoxon(a, b, zero_method="wilcox", correction=False, alternative=...)`,
/// method "auto"). Zero differences are dropped. The p-value is exact from the signed-rank
/// distribution when there are no ties and no zeros among at most 50 pairs; exact over all
/// 2^n sign flips of the ranks when there are ties or zeros among at most 13 pairs; else
/// the normal approximation with the tie correction. The statistic is R+ for one-sided
/// alternatives, min(R+, R-) for two-sided.
pub fn wilcoxon_signed_rank(
    a: &[f64],
    b: &[f64],
    alt: Alternative,
) -> Result<TestResult, StatsError> {
    const TEST: &str = "Wilcoxon signed-rank";
    check_paired(TEST, a, b)?;
    check(TEST, 1, &[a, b])?;
    let pairs = a.len();
    let d: Vec<f64> = a
        .iter()
        .zip(b)
        .map(|(x, y)| x - y)
        .filter(|&x| x != 0.0)
        .collect();
    if d.is_empty() {
        return Err(StatsError::ZeroVariance { test: TEST });
    }
    let zeros = pairs - d.len();
    let n = d.len();
    let magnitudes: Vec<f64> = d.iter().map(|x| x.abs()).collect();
    let (r, ties) = ranks(&magnitudes);
    let r_plus: f64 = r
        .iter()
        .zip(&d)
        .filter(|(_, x)| **x > 0.0)
        .map(|(r, _)| r)
        .sum::<f64>()
        + 0.0; // an empty sum is -0.0
    let total = (n * (n + 1)) as f64 / 2.0;
    let statistic = if alt == Alternative::TwoSided {
        r_plus.min(total - r_plus)
    } else {
        r_plus
    };
    let tails = |le: f64, ge: f64| match alt {
        Alternative::Greater => ge,
        Alternative::Less => le,
        Alternative::TwoSided => (2.0 * le.min(ge)).min(1.0),
    };
    let p = if ties.is_empty() && zeros == 0 && pairs <= 50 {
        let c = signed_rank_counts(n);
        let all: f64 = c.iter().sum();
        let k = r_plus.round() as usize;
        tails(
            c[..=k].iter().sum::<f64>() / all,
            c[k..].iter().sum::<f64>() / all,
        )
    } else if pairs <= 13 {
        // Every assignment of signs to the (tied) ranks is equally likely under H0.
        let (mut le, mut ge) = (0u32, 0u32);
        let eps = 1e-9 * total;
        for signs in 0u32..1 << n {
            let t: f64 = (0..n).filter(|&k| signs >> k & 1 == 1).map(|k| r[k]).sum();
            le += u32::from(t <= r_plus + eps);
            ge += u32::from(t >= r_plus - eps);
        }
        let all = f64::from(1u32 << n);
        tails(f64::from(le) / all, f64::from(ge) / all)
    } else {
        let nf = n as f64;
        let tie_term: f64 = ties.iter().map(|&t| (t * t * t - t) as f64).sum::<f64>() / 48.0;
        let se = (nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0 - tie_term).sqrt();
        if se == 0.0 {
            return Err(StatsError::ZeroVariance { test: TEST });
        }
        let z = (r_plus - total / 2.0) / se;
        let normal = standard_normal();
        tails(normal.cdf(z), normal.sf(z))
    };
    Ok(TestResult {
        statistic,
        p_value: p,
        df: f64::NAN,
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
    fn signed_rank_distribution_by_hand() {
        // Subsets of {1, 2, 3}: sums 0, 1, 2, 3, 3, 4, 5, 6.
        assert_eq!(
            signed_rank_counts(3),
            vec![1.0, 1.0, 1.0, 2.0, 1.0, 1.0, 1.0]
        );
        // All ten differences positive: R+ = 55, P(R+ >= 55) = 2^-10.
        let a: Vec<f64> = (1..=10).map(f64::from).collect();
        let b = vec![0.0; 10];
        let t = wilcoxon_signed_rank(&a, &b, Alternative::Greater).unwrap();
        assert_eq!(t.statistic, 55.0);
        assert!((t.p_value - 1.0 / 1024.0).abs() < 1e-15);
        let two = wilcoxon_signed_rank(&a, &b, Alternative::TwoSided).unwrap();
        assert_eq!(two.statistic, 0.0);
        assert!((two.p_value - 2.0 / 1024.0).abs() < 1e-15);
    }
}
