//! Bit-identical on any machine. The simulation's transcendental functions come from the
//! pure-Rust libm (clippy forbids std's in this crate, `sim/clippy.toml`); the Cauchy burst
//! of mutation is sampled through its inverse CDF with libm's `tan`, and the tests below
//! check it still has the Cauchy distribution. (Integration tests of the library, kept out
//! of `evolution.rs` and `neural.rs`, whose tests cover the operators themselves.)

use rand::RngExt;
use rand_distr::Distribution;
use redrock_sim::config::EvolutionConfig;
use redrock_sim::evolution::{Operators, cauchy_quantile};
use redrock_sim::neural::GENES;
use redrock_sim::rng::rng_for;

/// Cauchy CDF with location 0.
fn cauchy_cdf(x: f64, scale: f64) -> f64 {
    0.5 + libm::atan(x / scale) / std::f64::consts::PI
}

/// Kolmogorov-Smirnov statistic of sorted `xs` against `cdf`.
fn ks_statistic(xs: &mut [f64], cdf: impl Fn(f64) -> f64) -> f64 {
    xs.sort_by(f64::total_cmp);
    let n = xs.len() as f64;
    xs.iter()
        .enumerate()
        .map(|(i, &x)| {
            let f = cdf(x);
            (f - i as f64 / n).abs().max(((i + 1) as f64 / n - f).abs())
        })
        .fold(0.0, f64::max)
}

/// Two-sample KS statistic of two samples of equal size (sorted in place).
fn ks_two_sample(a: &mut [f64], b: &mut [f64]) -> f64 {
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let n = a.len() as f64;
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < a.len() && j < b.len() {
        if a[i] <= b[j] {
            i += 1;
        } else {
            j += 1;
        }
        d = d.max((i as f64 / n - j as f64 / n).abs());
    }
    d
}

/// Critical value of the one-sample KS test at level 0.001 (asymptotic: 1.9495 / sqrt(n)).
fn ks_critical(n: usize) -> f64 {
    1.9495 / (n as f64).sqrt()
}

#[test]
fn cauchy_quantile_of_uniform_draws_is_cauchy() {
    let scale = EvolutionConfig::default().cauchy_scale;
    // The quantile function itself: quartiles at -scale, 0, +scale.
    assert!((cauchy_quantile(0.25, scale) + scale).abs() < 1e-15);
    assert!(cauchy_quantile(0.5, scale).abs() < 1e-300);
    assert!((cauchy_quantile(0.75, scale) - scale).abs() < 1e-15);
    let n = 200_000;
    let mut rng = rng_for(11, 0, 0, 0);
    let mut xs: Vec<f64> = (0..n)
        .map(|_| cauchy_quantile(rng.random::<f64>(), scale))
        .collect();
    let d = ks_statistic(&mut xs, |x| cauchy_cdf(x, scale));
    assert!(
        d < ks_critical(n),
        "KS statistic {d} against Cauchy(0, {scale}) exceeds {} (level 0.001)",
        ks_critical(n)
    );
}

#[test]
fn new_sampler_has_the_old_samplers_distribution() {
    // rand_distr's Cauchy (tan(pi u) with the platform's tan) drew the burst before libm.
    let scale = EvolutionConfig::default().cauchy_scale;
    let n = 100_000;
    let old = rand_distr::Cauchy::new(0.0, scale).unwrap();
    let mut rng_old = rng_for(12, 0, 0, 0);
    let mut rng_new = rng_for(13, 0, 0, 0);
    let mut a: Vec<f64> = (0..n).map(|_| old.sample(&mut rng_old)).collect();
    let mut b: Vec<f64> = (0..n)
        .map(|_| cauchy_quantile(rng_new.random::<f64>(), scale))
        .collect();
    let d = ks_two_sample(&mut a, &mut b);
    // Two samples of n each: critical value sqrt(2) times the one-sample one.
    let critical = ks_critical(n) * 2f64.sqrt();
    assert!(
        d < critical,
        "two-sample KS {d} between old and new samplers exceeds {critical} (level 0.001)"
    );
}

#[test]
fn mutation_offsets_are_cauchy_clipped_to_the_mutation_range() {
    let cfg = EvolutionConfig {
        mutation_probability: 1.0,
        ..EvolutionConfig::default()
    };
    let (scale, range) = (cfg.cauchy_scale, cfg.mutation_range);
    let ops = Operators::new(&cfg);
    let mut rng = rng_for(14, 0, 0, 0);
    let mut offsets = Vec::new();
    for _ in 0..4000 {
        let mut neuron = [0.0f32; GENES];
        assert_eq!(ops.mutate(&mut neuron, &mut rng), GENES);
        offsets.extend(neuron.iter().map(|&g| f64::from(g)));
    }
    let n = offsets.len() as f64;
    let range32 = f64::from(range as f32);
    let clipped = offsets.iter().filter(|x| x.abs() == range32).count() as f64;
    // P(|X| > range) for X ~ Cauchy(0, scale).
    let p = 2.0 * (1.0 - cauchy_cdf(range, scale));
    let sd = (p * (1.0 - p) / n).sqrt();
    assert!(
        (clipped / n - p).abs() < 4.0 * sd,
        "clipped share {} vs {p} +- {sd}",
        clipped / n
    );
    // Inside the range: Cauchy conditioned on |X| < range.
    let mut inner: Vec<f64> = offsets.into_iter().filter(|x| x.abs() < range32).collect();
    let (lo, hi) = (cauchy_cdf(-range, scale), cauchy_cdf(range, scale));
    let m = inner.len();
    let d = ks_statistic(&mut inner, |x| (cauchy_cdf(x, scale) - lo) / (hi - lo));
    assert!(d < ks_critical(m), "KS {d} of the unclipped offsets");
}
