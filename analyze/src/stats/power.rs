//! What a design can detect: the noncentral t distribution (by integration over the
//! chi-square of its denominator), the power of the one-sided paired t, the smallest
//! standardized effect it detects at a given power, the interval of Cohen's `d_z` by
//! inverting the noncentral t, and the smallest share the one-sided exact binomial test
//! detects.

use statrs::distribution::{ContinuousCDF, Normal, StudentsT};
use statrs::function::gamma::ln_gamma;

/// P(T > t) for T noncentral t with `df` degrees of freedom and noncentrality `nc`
/// (`scipy.stats.nct.sf(t, df, nc)`).
///
/// T = (Z + nc) / sqrt(V / df) with Z standard normal and V chi-square(df), so
/// P(T > t) = E[ Phi(nc - t sqrt(V / df)) ]. With V = u^2 the density of u is
/// 2 u^(df-1) e^(-u^2/2) / (2^(df/2) Gamma(df/2)), smooth for every df >= 1; the
/// expectation is Simpson's rule over u in [0, sqrt(df) + 12] (the density beyond is below
/// 1e-30).
#[must_use]
pub fn nct_sf(t: f64, df: f64, nc: f64) -> f64 {
    let normal = Normal::standard();
    let log_norm =
        std::f64::consts::LN_2 - (df / 2.0) * std::f64::consts::LN_2 - ln_gamma(df / 2.0);
    let density = |u: f64| {
        if u <= 0.0 {
            return if (df - 1.0).abs() < 1e-12 {
                log_norm.exp()
            } else {
                0.0
            };
        }
        (log_norm + (df - 1.0) * u.ln() - u * u / 2.0).exp()
    };
    let f = |u: f64| density(u) * normal.cdf(nc - t * u / df.sqrt());
    let top = df.sqrt() + 12.0;
    let steps = 4000;
    let h = top / f64::from(steps);
    let mut sum = f(0.0) + f(top);
    for k in 1..steps {
        let w = if k % 2 == 1 { 4.0 } else { 2.0 };
        sum += w * f(f64::from(k) * h);
    }
    (sum * h / 3.0).clamp(0.0, 1.0)
}

/// The power of the one-sided (greater) paired t-test at level `alpha` on `n` pairs whose
/// differences have standardized mean `d_z` (`statsmodels` `TTestPower().power(d_z, n,
/// alpha, alternative="larger")`).
#[must_use]
pub fn paired_t_power(n: usize, d_z: f64, alpha: f64) -> f64 {
    let df = n as f64 - 1.0;
    let crit = StudentsT::new(0.0, 1.0, df)
        .expect("df > 0")
        .inverse_cdf(1.0 - alpha);
    nct_sf(crit, df, d_z * (n as f64).sqrt())
}

/// The smallest standardized effect `d_z` that the one-sided paired t-test at `alpha` on `n`
/// pairs detects with probability `power` (`TTestPower().solve_power(nobs=n, alpha=alpha,
/// power=power, alternative="larger")`); `None` below 2 pairs.
#[must_use]
pub fn min_detectable_d_z(n: usize, alpha: f64, power: f64) -> Option<f64> {
    if n < 2 {
        return None;
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    while paired_t_power(n, hi, alpha) < power {
        hi *= 2.0;
        if hi > 1e6 {
            return None;
        }
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if paired_t_power(n, mid, alpha) < power {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// Cohen's `d_z` of `n` paired differences whose paired t statistic is `t`, and its
/// two-sided `level` interval by inverting the noncentral t (the `d_z` whose distribution
/// puts `t` at its upper and lower `(1 - level) / 2` tails). At `level` 0.90 the interval
/// excludes 0 on one side exactly when the one-sided paired t at 0.05 is significant on
/// that side, and it is the interval a paired TOST at 0.05 reads.
#[must_use]
pub fn d_z_interval(t: f64, n: usize, level: f64) -> (f64, f64, f64) {
    let df = n as f64 - 1.0;
    let root = (n as f64).sqrt();
    let tail = (1.0 - level) / 2.0;
    // P(T > t | nc) rises with nc: the nc at which it equals `p`.
    let solve = |p: f64| {
        let (mut lo, mut hi) = (t - 10.0, t + 10.0);
        // The tail moves from 0 to 1 over a few units of nc; a bracket 1000 units wide
        // that still misses `p` means the integral failed: no answer rather than a hang.
        for _ in 0..100 {
            if nct_sf(t, df, lo) <= p {
                break;
            }
            lo -= 10.0;
        }
        for _ in 0..100 {
            if nct_sf(t, df, hi) >= p {
                break;
            }
            hi += 10.0;
        }
        if nct_sf(t, df, lo) > p || nct_sf(t, df, hi) < p {
            return f64::NAN;
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if nct_sf(t, df, mid) < p {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    (t / root, solve(tail) / root, solve(1.0 - tail) / root)
}

/// The smallest share of runs showing a trait that the one-sided exact binomial test
/// against one half, at `alpha`, detects with probability `power` among `n` runs;
/// `None` when no count of `n` is significant (fewer than 5 runs at 0.05).
#[must_use]
pub fn binomial_min_share(n: usize, alpha: f64, power: f64) -> Option<f64> {
    let k_crit =
        (0..=n).find(|&k| super::binomial_test(k, n, 0.5, true).is_some_and(|p| p < alpha))?;
    let reject = |p: f64| -> f64 {
        (k_crit..=n)
            .map(|k| {
                let ln_choose = ln_gamma(n as f64 + 1.0)
                    - ln_gamma(k as f64 + 1.0)
                    - ln_gamma((n - k) as f64 + 1.0);
                let ln_p = if k == 0 { 0.0 } else { k as f64 * p.ln() };
                let ln_q = if k == n {
                    0.0
                } else {
                    (n - k) as f64 * (1.0 - p).ln()
                };
                (ln_choose + ln_p + ln_q).exp()
            })
            .sum()
    };
    let (mut lo, mut hi) = (0.5, 1.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if reject(mid) < power {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}
