//! Normality tests: the paper's plain Kolmogorov-Smirnov test with the sample's own mean
//! and sd, Lilliefors' correction of it, and Shapiro-Wilk.

use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use statrs::distribution::{ContinuousCDF, Normal};

use super::{StatsError, TestResult, check, mean, variance};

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

fn standard_normal() -> Normal {
    Normal::new(0.0, 1.0).expect("standard normal")
}

/// The KS distance between the sample, standardized by its own mean and sd (n - 1), and
/// the standard normal.
fn ks_distance_standardized(x: &[f64]) -> Option<f64> {
    let (m, sd) = (mean(x), variance(x).sqrt());
    if sd == 0.0 || !sd.is_finite() {
        return None;
    }
    let normal = standard_normal();
    let mut z: Vec<f64> = x.iter().map(|v| (v - m) / sd).collect();
    z.sort_by(f64::total_cmp);
    let n = z.len() as f64;
    Some(
        z.iter()
            .enumerate()
            .map(|(i, &v)| {
                let c = normal.cdf(v);
                ((i as f64 + 1.0) / n - c).max(c - i as f64 / n)
            })
            .fold(0.0, f64::max),
    )
}

/// The paper's test: Kolmogorov-Smirnov against a normal with the sample's own mean and sd
/// (n - 1), as `scipy.stats.kstest(x, "norm", args=(mean, sd))`, with the exact two-sided
/// p-value of the Kolmogorov distribution. Estimating the parameters from the same sample
/// makes this p-value far too large: [`lilliefors`] corrects it.
pub fn ks_normal(x: &[f64]) -> Result<TestResult, StatsError> {
    check("Kolmogorov-Smirnov", 2, &[x])?;
    let d = ks_distance_standardized(x).ok_or(StatsError::ZeroVariance {
        test: "Kolmogorov-Smirnov",
    })?;
    Ok(TestResult {
        statistic: d,
        p_value: (1.0 - kolmogorov_cdf(x.len(), d)).clamp(0.0, 1.0),
        df: f64::NAN,
    })
}

/// Samples of the Lilliefors null distribution per sample size.
const LILLIEFORS_SAMPLES: usize = 50_000;

/// The sorted null distribution of the standardized KS distance for samples of size `n`
/// from a normal, by simulation (Lilliefors' own method), seeded so results repeat.
fn lilliefors_null(n: usize) -> std::sync::Arc<Vec<f64>> {
    static CACHE: OnceLock<Mutex<HashMap<usize, std::sync::Arc<Vec<f64>>>>> = OnceLock::new();
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(d) = cache.lock().expect("cache lock").get(&n) {
        return d.clone();
    }
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(0x4c49_4c4c ^ n as u64);
    let mut sample = vec![0.0; n];
    let mut d: Vec<f64> = (0..LILLIEFORS_SAMPLES)
        .map(|_| {
            for v in &mut sample {
                *v = StandardNormal.sample(&mut rng);
            }
            ks_distance_standardized(&sample).unwrap_or(0.0)
        })
        .collect();
    d.sort_by(f64::total_cmp);
    let d = std::sync::Arc::new(d);
    cache
        .lock()
        .expect("cache lock")
        .insert(n, std::sync::Arc::clone(&d));
    d
}

/// Lilliefors' test of normality: the KS distance to a normal with the sample's mean and
/// sd, judged against its own null distribution (the parameters being estimated), as
/// `statsmodels.stats.diagnostic.lilliefors(x, dist="norm")`. The p-value is
/// `(1 + #{D* >= D}) / (1 + N)` over N = 50 000 simulated samples of the same size:
/// within about 0.005 of statsmodels' tabulated values.
pub fn lilliefors(x: &[f64]) -> Result<TestResult, StatsError> {
    check("Lilliefors", 4, &[x])?;
    let d = ks_distance_standardized(x).ok_or(StatsError::ZeroVariance { test: "Lilliefors" })?;
    let null = lilliefors_null(x.len());
    let below = null.partition_point(|&v| v < d);
    let at_least = (null.len() - below) as f64;
    Ok(TestResult {
        statistic: d,
        p_value: (1.0 + at_least) / (1.0 + null.len() as f64),
        df: f64::NAN,
    })
}

fn poly(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &k| acc * x + k)
}

/// Shapiro-Wilk W test of normality (`scipy.stats.shapiro`): Royston's algorithm AS R94
/// (1995) for the coefficients and the p-value, for 3 <= n <= 5000.
pub fn shapiro_wilk(x: &[f64]) -> Result<TestResult, StatsError> {
    const TEST: &str = "Shapiro-Wilk";
    check(TEST, 3, &[x])?;
    let n = x.len();
    if n > 5000 {
        return Err(StatsError::TooFew {
            test: "Shapiro-Wilk (at most 5000 values)",
            needed: 5000,
            got: n,
        });
    }
    let mut sorted = x.to_vec();
    sorted.sort_by(f64::total_cmp);
    if sorted[n - 1] - sorted[0] <= 1e-19 * sorted[0].abs().max(1.0) {
        return Err(StatsError::ZeroVariance { test: TEST });
    }
    let an = n as f64;
    let half = n / 2;
    // Coefficients of the lower half (positive; the upper half mirrors them).
    let mut a = vec![0.0; half];
    if n == 3 {
        a[0] = 0.5f64.sqrt();
    } else {
        let normal = standard_normal();
        let m: Vec<f64> = (1..=half)
            .map(|i| normal.inverse_cdf((i as f64 - 0.375) / (an + 0.25)))
            .collect();
        let summ2 = 2.0 * m.iter().map(|v| v * v).sum::<f64>();
        let norm_m = summ2.sqrt();
        let rsn = 1.0 / an.sqrt();
        let c1 = [0.0, 0.221_157, -0.147_981, -2.071_19, 4.434_685, -2.706_056];
        let c2 = [
            0.0, 0.042_981, -0.293_762, -1.752_461, 5.682_633, -3.582_633,
        ];
        let a1 = poly(&c1, rsn) - m[0] / norm_m;
        let (first, fac) = if n > 5 {
            let a2 = -m[1] / norm_m + poly(&c2, rsn);
            let fac = ((summ2 - 2.0 * m[0] * m[0] - 2.0 * m[1] * m[1])
                / (1.0 - 2.0 * a1 * a1 - 2.0 * a2 * a2))
                .sqrt();
            a[1] = a2;
            (2, fac)
        } else {
            let fac = ((summ2 - 2.0 * m[0] * m[0]) / (1.0 - 2.0 * a1 * a1)).sqrt();
            (1, fac)
        };
        a[0] = a1;
        for i in first..half {
            a[i] = -m[i] / fac;
        }
    }
    let xm = mean(&sorted);
    let ss: f64 = sorted.iter().map(|v| (v - xm) * (v - xm)).sum();
    let b: f64 = (0..half)
        .map(|i| a[i] * (sorted[n - 1 - i] - sorted[i]))
        .sum();
    let w = (b * b / ss).min(1.0);
    let p = if n == 3 {
        // Exact for n = 3: 6/pi (asin(sqrt(W)) - asin(sqrt(3/4))).
        (6.0 / std::f64::consts::PI * (w.sqrt().asin() - (0.75f64).sqrt().asin())).max(0.0)
    } else {
        let w1 = (1.0 - w).max(f64::MIN_POSITIVE);
        let mut y = w1.ln();
        let (m, s) = if n <= 11 {
            let gamma = poly(&[-2.273, 0.459], an);
            if y >= gamma {
                return Ok(TestResult {
                    statistic: w,
                    p_value: 1e-99,
                    df: f64::NAN,
                });
            }
            y = -(gamma - y).ln();
            (
                poly(&[0.544, -0.399_78, 0.025_054, -6.714e-4], an),
                poly(&[1.3822, -0.778_57, 0.062_767, -0.002_032_2], an).exp(),
            )
        } else {
            let ln_n = an.ln();
            (
                poly(&[-1.5861, -0.310_82, -0.083_751, 0.003_891_5], ln_n),
                poly(&[-0.4803, -0.082_676, 0.003_030_2], ln_n).exp(),
            )
        };
        standard_normal().sf((y - m) / s)
    };
    Ok(TestResult {
        statistic: w,
        p_value: p.clamp(0.0, 1.0),
        df: f64::NAN,
    })
}

#[cfg(test)]
#[allow(clippy::float_cmp, reason = "edge values are exact")]
mod tests {
    use super::*;

    #[test]
    fn kolmogorov_cdf_edges() {
        assert_eq!(kolmogorov_cdf(10, 0.01), 0.0);
        assert_eq!(kolmogorov_cdf(10, 1.0), 1.0);
        let mid = kolmogorov_cdf(10, 0.3);
        assert!(mid > 0.5 && mid < 1.0);
    }

    #[test]
    fn lilliefors_is_stricter_than_the_plain_ks() {
        // Skewed data: the plain KS with estimated parameters does not reject, the
        // corrected test does (it knows D is smaller when the parameters are fitted).
        let x = [1.0, 1.1, 1.2, 1.3, 1.5, 1.7, 2.0, 2.6, 3.9, 7.5];
        let plain = ks_normal(&x).unwrap();
        let corrected = lilliefors(&x).unwrap();
        assert_eq!(plain.statistic, corrected.statistic);
        assert!(plain.p_value > 0.05 && corrected.p_value < 0.05);
    }
}
