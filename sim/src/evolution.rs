//! Genetic operators of sections 4.1 and 7.2: single-point crossover applied separately to a
//! neuron's input part and output part, Cauchy burst mutation clipped to the mutation range,
//! weights clamped to the weight range, and breeding from the fittest share in pairs.

use rand::RngExt;

use crate::neural::{GENES, INPUTS, NON_VISUAL, Neuron, OUTPUTS};
use crate::rng::SimRng;
use redrock_schemas::config::FOV_SIZES;
use redrock_schemas::config::{EvolutionConfig, MutationDistribution};

/// Mutation and crossover with the configured parameters.
#[derive(Debug, Clone)]
pub struct Operators {
    mutation_probability: f64,
    mutation_range: f64,
    weight_limit: f32,
    cauchy_scale: f64,
    distribution: MutationDistribution,
}

impl Operators {
    /// Operators from the evolution config (validated: positive scale and limits).
    #[must_use]
    pub fn new(cfg: &EvolutionConfig) -> Self {
        Self {
            mutation_probability: cfg.mutation_probability,
            mutation_range: cfg.mutation_range,
            weight_limit: cfg.weight_limit as f32,
            cauchy_scale: cfg.cauchy_scale,
            distribution: cfg.mutation_distribution,
        }
    }

    /// Each gene with probability p gets an offset (a Cauchy burst clipped to [-range,
    /// range], or uniform in it), then the weight is clamped to [-limit, limit]. Returns how
    /// many genes mutated.
    pub fn mutate(&self, n: &mut Neuron, rng: &mut SimRng) -> usize {
        let mut count = 0;
        for g in n.iter_mut() {
            if rng.random_bool(self.mutation_probability) {
                let r = self.mutation_range;
                let offset = match self.distribution {
                    MutationDistribution::Cauchy => {
                        cauchy_quantile(rng.random::<f64>(), self.cauchy_scale).clamp(-r, r)
                    }
                    MutationDistribution::Uniform => rng.random_range(-r..=r),
                };
                *g = (*g + offset as f32).clamp(-self.weight_limit, self.weight_limit);
                count += 1;
            }
        }
        count
    }
}

/// The quantile function (inverse CDF) of the Cauchy distribution with location 0 and
/// `scale`: `scale * tan(pi * (u - 1/2))`. With `u` uniform in [0, 1) it is a Cauchy draw;
/// libm's `tan` gives the same bits on every machine (`rand_distr`'s sampler used the
/// platform's).
#[must_use]
pub fn cauchy_quantile(u: f64, scale: f64) -> f64 {
    scale * libm::tan(std::f64::consts::PI * (u - 0.5))
}

/// A uniform random neuron with weights in [-limit, limit] (Table 1: initial weights random).
#[must_use]
pub fn random_neuron(rng: &mut SimRng, limit: f64) -> Neuron {
    std::array::from_fn(|_| rng.random_range(-limit..=limit) as f32)
}

/// Cut points of a crossover: inside the expressed input part (1..`expressed_inputs`, the
/// `5 + FOV` input weights the genotype's controller uses) and inside the output part
/// (1..OUTPUTS), so each part mixes both parents wherever the genes are expressed and the
/// parts never mix each other. The carried, unexpressed input weights beyond the cut come
/// from the second parent.
#[must_use]
pub fn cut_points(rng: &mut SimRng, expressed_inputs: usize) -> (usize, usize) {
    let e = expressed_inputs.clamp(2, INPUTS);
    (rng.random_range(1..e), rng.random_range(1..OUTPUTS))
}

/// Single-point crossover of the input part and, separately, of the output part:
/// the child has `a` before each cut and `b` from it on.
#[must_use]
pub fn crossover_at(a: &Neuron, b: &Neuron, cut_in: usize, cut_out: usize) -> Neuron {
    std::array::from_fn(|k| {
        let from_a = if k < INPUTS {
            k < cut_in
        } else {
            k - INPUTS < cut_out
        };
        if from_a { a[k] } else { b[k] }
    })
}

/// [`crossover_at`] at random cut points within `expressed_inputs` input genes.
#[must_use]
pub fn crossover(a: &Neuron, b: &Neuron, expressed_inputs: usize, rng: &mut SimRng) -> Neuron {
    let (i, o) = cut_points(rng, expressed_inputs);
    crossover_at(a, b, i, o)
}

/// Input genes expressed at the FOV a genotype's controllers used most: `5 + FOV` for the
/// FOV index with the most active iterations in `fov_iterations` (ties to the larger FOV,
/// whose expressed genes include the smaller's); `initial_fov_index` if there were none.
#[must_use]
pub fn expressed_inputs(fov_iterations: &[u64; 4], initial_fov_index: usize) -> usize {
    let mut best = initial_fov_index;
    let mut most = 0;
    for (k, &n) in fov_iterations.iter().enumerate() {
        if n > 0 && n >= most {
            best = k;
            most = n;
        }
    }
    NON_VISUAL + FOV_SIZES[best] as usize
}

/// Indices of the fittest `fraction` (at least one, at least two where possible), best
/// first; ties go to the lower index so the order is deterministic.
#[must_use]
pub fn elite(fitness: &[f64], fraction: f64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..fitness.len()).collect();
    order.sort_by(|&a, &b| fitness[b].total_cmp(&fitness[a]).then(a.cmp(&b)));
    let n = ((fitness.len() as f64 * fraction).round() as usize)
        .clamp(2.min(fitness.len()), fitness.len());
    order.truncate(n.max(1));
    order
}

/// The next generation of `parents`: pairs of two different elite members drawn at random
/// make `children_per_pair` children each until `size` children exist. With `keep_elite`,
/// the elite themselves come first (elitism).
pub fn breed<G: Clone>(
    parents: &[G],
    elite: &[usize],
    children_per_pair: usize,
    size: usize,
    keep_elite: bool,
    rng: &mut SimRng,
    mut child: impl FnMut(&G, &G, &mut SimRng) -> G,
) -> Vec<G> {
    let mut next = Vec::with_capacity(size);
    if keep_elite {
        next.extend(elite.iter().take(size).map(|&i| parents[i].clone()));
    }
    while next.len() < size {
        let a = elite[rng.random_range(0..elite.len())];
        let b = if elite.len() > 1 {
            // A different partner: draw from the others.
            let k = rng.random_range(0..elite.len() - 1);
            let idx = elite.iter().position(|&e| e == a).expect("a is elite");
            elite[if k >= idx { k + 1 } else { k }]
        } else {
            a
        };
        for _ in 0..children_per_pair {
            if next.len() == size {
                break;
            }
            next.push(child(&parents[a], &parents[b], rng));
        }
    }
    next
}

/// Flattens neurons into genes.
#[must_use]
pub fn flatten(neurons: &[Neuron]) -> Vec<f32> {
    neurons.iter().flatten().copied().collect()
}

/// Splits genes into neurons; `None` if the length is not a multiple of [`GENES`].
#[must_use]
pub fn unflatten(genes: &[f32]) -> Option<Vec<Neuron>> {
    if !genes.len().is_multiple_of(GENES) {
        return None;
    }
    Some(
        genes
            .chunks_exact(GENES)
            .map(|c| c.try_into().expect("chunk of GENES"))
            .collect(),
    )
}

#[cfg(test)]
#[allow(
    clippy::float_cmp,
    reason = "genes are copied, not computed: exact equality is the claim"
)]
mod tests {
    use super::*;
    use crate::rng::rng_for;

    #[test]
    fn crossover_mixes_both_parents_inside_the_expressed_genes() {
        // Parents with distinct genes: a's are 1.0, b's 2.0. At every FOV, the child's
        // expressed input genes (5 + FOV) hold genes of both parents, every cut in the
        // expressed part occurs, and the output part mixes too.
        let a = [1.0f32; GENES];
        let b = [2.0f32; GENES];
        let mut rng = rng_for(1, 0, 0, 0);
        for fov in FOV_SIZES {
            let e = NON_VISUAL + fov as usize;
            let mut cuts = vec![0u32; INPUTS];
            for _ in 0..4000 {
                let c = crossover(&a, &b, e, &mut rng);
                let expressed = &c[..e];
                assert!(
                    expressed.contains(&1.0) && expressed.contains(&2.0),
                    "FOV {fov}: expressed genes from one parent only: {expressed:?}"
                );
                assert!(c[e..INPUTS].iter().all(|&g| g == 2.0), "FOV {fov}");
                let outputs = &c[INPUTS..];
                assert!(outputs.contains(&1.0) && outputs.contains(&2.0));
                let cut = expressed.iter().filter(|&&g| g == 1.0).count();
                cuts[cut] += 1;
            }
            assert!(
                (1..e).all(|k| cuts[k] > 0) && cuts[e..].iter().all(|&n| n == 0),
                "FOV {fov}: cuts {cuts:?}"
            );
        }
        let c = crossover_at(&a, &b, 10, 2);
        assert!(c[..10].iter().all(|&g| g == 1.0) && c[10..INPUTS].iter().all(|&g| g == 2.0));
        assert!(
            c[INPUTS..INPUTS + 2].iter().all(|&g| g == 1.0)
                && c[INPUTS + 2..].iter().all(|&g| g == 2.0)
        );
    }

    #[test]
    fn the_most_used_fov_sets_the_expressed_length() {
        assert_eq!(
            expressed_inputs(&[0, 0, 0, 0], 1),
            14,
            "none: the initial FOV 9"
        );
        assert_eq!(expressed_inputs(&[10, 3, 0, 0], 1), 6);
        assert_eq!(expressed_inputs(&[10, 3, 0, 11], 1), 54);
        assert_eq!(
            expressed_inputs(&[0, 7, 7, 0], 3),
            30,
            "ties to the larger FOV"
        );
    }

    #[test]
    fn mutation_rate_clip_and_clamp() {
        let cfg = EvolutionConfig::default();
        let ops = Operators::new(&cfg);
        let mut rng = rng_for(2, 0, 0, 0);
        let mut mutated = 0usize;
        let (mut up, mut down) = (0usize, 0usize);
        let trials = 4000;
        for _ in 0..trials {
            let before = [0.0f32; GENES];
            let mut n = before;
            mutated += ops.mutate(&mut n, &mut rng);
            for (x, y) in n.iter().zip(&before) {
                assert!(
                    (x - y).abs() <= 1.0 + 1e-6,
                    "offset clipped to the mutation range"
                );
            }
            up += n.iter().filter(|&&x| x > 0.0).count();
            down += n.iter().filter(|&&x| x < 0.0).count();
        }
        let rate = mutated as f64 / (trials * GENES) as f64;
        assert!((rate - 0.05).abs() < 0.005, "mutation rate {rate}");
        // The Cauchy burst has median 0: about half the offsets each way (11 600 mutated
        // genes: a share outside 0.45-0.55 is 10 sd from one half).
        let share_up = up as f64 / (up + down) as f64;
        assert!(
            (0.45..=0.55).contains(&share_up),
            "offsets of both signs occur about equally: {up} up, {down} down"
        );
        // Clamped at the weight limit.
        let mut hot = Operators::new(&EvolutionConfig {
            mutation_probability: 1.0,
            ..cfg
        });
        hot.mutation_range = 1.0;
        let mut n = [9.9f32; GENES];
        for _ in 0..100 {
            hot.mutate(&mut n, &mut rng);
        }
        assert!(n.iter().all(|g| (-10.0..=10.0).contains(g)));
        assert!(
            n.contains(&10.0),
            "a gene pushed past the limit is clamped to it"
        );
    }

    /// `evolution.mutation_distribution = "uniform"`: offsets uniform in [-1, 1], so their
    /// mean absolute value is 1/2 (the Cauchy burst of scale 0.1, clipped, has a median
    /// absolute offset of 0.1).
    #[test]
    fn uniform_mutation_offsets_fill_the_range() {
        let cfg = EvolutionConfig {
            mutation_probability: 1.0,
            ..EvolutionConfig::default()
        };
        let mut rng = rng_for(6, 0, 0, 0);
        let offsets = |ops: &Operators, rng: &mut SimRng| {
            let mut all = Vec::new();
            for _ in 0..400 {
                let mut n = [0.0f32; GENES];
                ops.mutate(&mut n, rng);
                all.extend(n.iter().map(|&g| f64::from(g).abs()));
            }
            all.sort_by(f64::total_cmp);
            all
        };
        let uniform = offsets(
            &Operators::new(&EvolutionConfig {
                mutation_distribution: MutationDistribution::Uniform,
                ..cfg.clone()
            }),
            &mut rng,
        );
        let mean = uniform.iter().sum::<f64>() / uniform.len() as f64;
        // 23 200 offsets: the mean of |U(-1, 1)| has sd 0.29 / sqrt(23 200) = 0.002.
        assert!((mean - 0.5).abs() < 0.01, "{mean}");
        assert!(uniform.iter().all(|&x| x <= 1.0));
        let cauchy = offsets(&Operators::new(&cfg), &mut rng);
        let median = cauchy[cauchy.len() / 2];
        assert!(
            (median - 0.1).abs() < 0.01,
            "Cauchy median |offset| {median}"
        );
    }

    #[test]
    fn elite_and_breeding() {
        let fitness = [0.1, 5.0, 3.0, 5.0, -1.0, 0.0, 2.0, 1.0, 4.0, 0.5];
        assert_eq!(elite(&fitness, 0.2), vec![1, 3]);
        assert_eq!(elite(&fitness, 0.01), vec![1, 3], "at least a pair");
        let parents: Vec<u32> = (0..10).collect();
        let mut rng = rng_for(3, 0, 0, 0);
        let mut pairs = Vec::new();
        let next = breed(&parents, &[1, 3], 5, 10, false, &mut rng, |a, b, _| {
            pairs.push((*a, *b));
            a * 100 + b
        });
        assert_eq!(next.len(), 10);
        assert!(
            pairs
                .iter()
                .all(|&(a, b)| a != b && [1, 3].contains(&a) && [1, 3].contains(&b))
        );
        let kept = breed(&parents, &[1, 3], 5, 10, true, &mut rng, |a, _, _| a + 1000);
        assert_eq!(&kept[..2], &[1, 3]);
    }

    #[test]
    fn flatten_round_trips() {
        let mut rng = rng_for(4, 0, 0, 0);
        let ns: Vec<Neuron> = (0..3).map(|_| random_neuron(&mut rng, 10.0)).collect();
        assert_eq!(unflatten(&flatten(&ns)).unwrap(), ns);
        assert!(unflatten(&[0.0; 57]).is_none());
        assert!(ns.iter().flatten().all(|g| (-10.0..=10.0).contains(g)));
    }
}
