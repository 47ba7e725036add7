//! Bit-identical on any machine. The simulation's transcendental functions come from the
//! pure-Rust libm (clippy forbids std's in this crate, `sim/clippy.toml`), and their bits
//! are pinned here on 1 326 fixed inputs: libm's `expf` and the f32 sigmoid, `exp` and `log`
//! of world generation, `tan` and the Cauchy quantile of mutation, `pow` and the default
//! structure sigmas. The golden file was made once and checked against mpmath
//! (`golden/make_libm_bits.py`, which CI runs): every libm value is correctly rounded or
//! within 1 ulp of it, and the composites are their IEEE arithmetic on those values. The
//! Cauchy burst is sampled through its inverse CDF with libm's `tan`; the tests below check
//! it still has the Cauchy distribution. (Integration tests of the library, kept out of
//! `evolution.rs` and `neural.rs`, whose tests cover the operators themselves.)

use rand::RngExt;
use rand_distr::Distribution;
use redrock_schemas::config::EvolutionConfig;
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
#[allow(
    clippy::float_cmp,
    reason = "a clipped offset is exactly the range: clamp copies it"
)]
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

/// The pinned bits: every entry of `golden/libm_bits.json` is (function, input bits, output
/// bits). `make_libm_bits.py` made the inputs and checked the outputs against mpmath.
const GOLDEN: &str = include_str!("golden/libm_bits.json");

fn bits(v: &serde_json::Value) -> u64 {
    let s = v.as_str().expect("hex string");
    u64::from_str_radix(s.trim_start_matches("0x"), 16).expect("hex bits")
}

/// A golden entry's input, as bit patterns.
fn input_bits(e: &serde_json::Value) -> Vec<u64> {
    e["input"]
        .as_array()
        .expect("input")
        .iter()
        .map(bits)
        .collect()
}

fn hex32(x: f32) -> String {
    format!("0x{:08x}", x.to_bits())
}

fn hex64(x: f64) -> String {
    format!("0x{:016x}", x.to_bits())
}

/// What the simulation computes for `function` on `input`, as the golden file writes it.
fn evaluate(function: &str, input: &[u64]) -> serde_json::Value {
    let f32_arg = |k: usize| f32::from_bits(u32::try_from(input[k]).expect("f32 bits"));
    let f64_arg = |k: usize| f64::from_bits(input[k]);
    let one = match function {
        "expf" => hex32(libm::expf(f32_arg(0))),
        "sigmoid" => hex32(redrock_sim::neural::sigmoid(f32_arg(0))),
        "exp" => hex64(libm::exp(f64_arg(0))),
        "log" => hex64(libm::log(f64_arg(0))),
        "tan" => hex64(libm::tan(f64_arg(0))),
        "pow" => hex64(libm::pow(f64_arg(0), f64_arg(1))),
        "cauchy_quantile" => hex64(cauchy_quantile(f64_arg(0), f64_arg(1))),
        "default_sigmas" => {
            let sigmas = redrock_schemas::config::WorldConfig::default().structure_sigmas_voxels;
            return sigmas.into_iter().map(hex64).collect();
        }
        other => panic!("golden file names an unknown function {other}"),
    };
    serde_json::Value::String(one)
}

fn golden_entries(text: &str) -> Vec<serde_json::Value> {
    let doc: serde_json::Value = serde_json::from_str(text).expect("golden file is JSON");
    doc["entries"].as_array().expect("entries").clone()
}

#[test]
fn transcendental_bits_are_pinned() {
    let entries = golden_entries(GOLDEN);
    assert!(entries.len() > 1000, "{} golden entries", entries.len());
    let mut wrong = Vec::new();
    for e in &entries {
        let function = e["function"].as_str().expect("function");
        let input = input_bits(e);
        let got = evaluate(function, &input);
        if got != e["output"] {
            wrong.push(format!(
                "{function}({}): {got} != pinned {}",
                e["input"], e["output"]
            ));
        }
        // The Python check ran on this file: every output is within 1 ulp of the correctly
        // rounded value (libm functions) or exactly the recomputed IEEE value (composites).
        let ulps = e["ulp_error"]
            .as_u64()
            .expect("annotated by make_libm_bits.py annotate");
        assert!(ulps <= 1, "{function}({}): {ulps} ulp", e["input"]);
    }
    assert!(
        wrong.is_empty(),
        "{} of {} pinned values differ, e.g.:\n{}",
        wrong.len(),
        entries.len(),
        wrong[..wrong.len().min(10)].join("\n")
    );
}

/// Fills in the outputs of `golden/libm_bits.json` (after `make_libm_bits.py inputs`; then
/// run `make_libm_bits.py annotate`). Not part of the test suite.
#[test]
#[ignore = "regenerates the golden file"]
fn regenerate_libm_bits() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden/libm_bits.json");
    let text = std::fs::read_to_string(path).expect("golden file");
    let doc: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let mut lines = Vec::new();
    for mut e in golden_entries(&text) {
        let function = e["function"].as_str().expect("function").to_owned();
        let input = input_bits(&e);
        e["output"] = evaluate(&function, &input);
        let obj = e.as_object_mut().expect("entry");
        obj.remove("ulp_error");
        obj.remove("correctly_rounded");
        obj.remove("recomputed");
        lines.push(serde_json::to_string(&e).expect("serializes"));
    }
    let about = serde_json::to_string(&doc["about"]).expect("serializes");
    let out = format!(
        "{{\"about\":{about},\n\"entries\":[\n{}\n]}}\n",
        lines.join(",\n")
    );
    std::fs::write(path, out).expect("writes the golden file");
}

/// The sigmoid returns 1.0 from 17 on without calling `expf`: that is exactly the full
/// formula's result, because `1 + expf(-x)` rounds to 1.0 there. Checked on every f32 in
/// [17, 18) and a sweep up to overflow.
#[test]
#[allow(clippy::float_cmp, reason = "the claim is exact equality of bits")]
fn sigmoid_saturation_is_exact() {
    let full = |x: f32| 1.0 / (1.0 + libm::expf(-x));
    let mut x = 17.0f32;
    while x < 18.0 {
        assert_eq!(full(x).to_bits(), 1.0f32.to_bits(), "x = {x}");
        assert_eq!(redrock_sim::neural::sigmoid(x), 1.0);
        x = f32::from_bits(x.to_bits() + 1);
    }
    for k in 0..100_000 {
        let x = 18.0 + k as f32 * 0.01;
        assert_eq!(
            full(x).to_bits(),
            redrock_sim::neural::sigmoid(x).to_bits(),
            "x = {x}"
        );
    }
    // Below 17 the sigmoid is the full formula, and not yet 1.0 at 16.5.
    for k in 0..200_000 {
        let x = -120.0 + k as f32 * (137.0 / 200_000.0);
        if x < 17.0 {
            assert_eq!(
                full(x).to_bits(),
                redrock_sim::neural::sigmoid(x).to_bits(),
                "x = {x}"
            );
        }
    }
    assert!(full(16.5) < 1.0);
}

/// World generation skips `exp` below -746, where libm returns exactly 0: `exp_or_zero`
/// is libm's `exp`, bit for bit, over the range the Gaussian weights take.
#[test]
fn world_exp_shortcut_is_exact() {
    use redrock_sim::world::exp_or_zero;
    for k in 0..400_000 {
        let x = -1500.0 + f64::from(k) * (1500.0 / 400_000.0);
        assert_eq!(exp_or_zero(x).to_bits(), libm::exp(x).to_bits(), "x = {x}");
    }
    for x in [-746.0, -745.5, -745.1, -708.4, -700.0, 0.0] {
        assert_eq!(exp_or_zero(x).to_bits(), libm::exp(x).to_bits(), "x = {x}");
    }
    assert!(libm::exp(-745.0) > 0.0, "subnormal, not zero, just above");
}

/// FNV-1a over the centroids' bits and the valued cells of a world.
fn world_fingerprint(structure: u32) -> u64 {
    let cfg = redrock_schemas::config::Config::uncalibrated().world;
    let mut rng = rng_for(1, 0, 0, redrock_sim::rng::stream::WORLD);
    let w = redrock_sim::world::World::generate(&cfg, structure, &mut rng);
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let mut eat = |x: u64| {
        for b in x.to_le_bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    };
    for c in &w.centroids {
        eat(c.x_voxels.to_bits());
        eat(c.y_voxels.to_bits());
        eat(c.sigma_voxels.to_bits());
    }
    for cell in w.valued_cells() {
        eat(u64::from(cell));
    }
    h
}

/// Worlds of seed 1 at structures 0, 5 and 9, pinned: world generation (libm's `exp` and
/// `log`, the zero shortcut below -746, the weighted draw) gives these bits on any
/// machine. Pinned from the first libm build, before the shortcut.
#[test]
fn world_bits_are_pinned() {
    let got: Vec<(u32, u64)> = [0, 5, 9].map(|s| (s, world_fingerprint(s))).to_vec();
    assert_eq!(got, PINNED_WORLDS.to_vec(), "worlds changed: {got:x?}");
}

const PINNED_WORLDS: [(u32, u64); 3] = [
    (0, 0xf207_fef6_d079_2934),
    (5, 0x39ec_b206_b65e_6f23),
    (9, 0xc79e_cae4_c283_fcec),
];
