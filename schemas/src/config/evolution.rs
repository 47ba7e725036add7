//! `[evolution]`: neuro-evolution (Table 1, sections 2-5) and ESP's burst mutation.

use serde::{Deserialize, Serialize};

use super::settings::{Setting, Valid, added, entry};
use crate::validate::MAX_ITERATIONS_PER_EPOCH;

/// Neuro-evolution parameters (Table 1, sections 2-5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvolutionConfig {
    /// Generations (500).
    pub generations: u32,
    /// Epochs per lifetime (50).
    pub epochs: u32,
    /// Iterations per epoch (1000).
    pub epoch_iterations: u32,
    /// Genotypes per (sub-)population (100).
    pub population: u32,
    /// Fittest share that breeds (0.2).
    pub elite_fraction: f64,
    /// Children per breeding pair (5).
    pub children_per_pair: u32,
    /// Per-gene mutation probability (0.05).
    pub mutation_probability: f64,
    /// Mutation offsets are clipped to [-range, range] (1.0).
    pub mutation_range: f64,
    /// Scale of the Cauchy burst before clipping (most changes small, some large).
    pub cauchy_scale: f64,
    /// Weights are clamped to [-limit, limit] (10).
    pub weight_limit: f64,
    /// Initial weights are uniform in [-limit, limit].
    pub initial_weight_limit: f64,
    /// Initial FOV of neural controllers (9: Table 1's genotype length 18).
    pub initial_fov_voxels: u32,
    /// Write a `/genomes` checkpoint every this many generations (and at the end).
    pub checkpoint_every: u32,
    /// CONE: keep the elite neurons of each slot in the next generation.
    pub cone_elitism: bool,
    /// `elite` (default) or `offspring`: where the deployed team's genotypes come from.
    pub deploy_from: DeployFrom,
    /// Every N generations (and at generation 0 and the last) the deployed team also runs a
    /// test simulation on the run's test world, the final test's, recorded as `test_rrvg` in
    /// `/generations`: a learning curve on one fixed world. 0: only the final test.
    pub test_every: u32,
    /// `raw` (default) or `normalized`: the motor outputs before the action choice, the FOV
    /// and the next iteration's SI0..SI3.
    pub motor_outputs: MotorOutputs,
    /// CONE: `slot` (default) or `subpopulation`, where each slot's parents are selected.
    pub cone_selection: ConeSelection,
    /// `cauchy` (default) or `uniform`: the mutation offset's distribution.
    pub mutation_distribution: MutationDistribution,
    /// `stagnation` (default) or `off`: ESP's burst mutation of a stagnating unit.
    pub burst: Burst,
    /// Generations without improvement of a unit's best (since its last burst) that make it
    /// burst (ESP: 20).
    pub burst_stagnation_generations: u32,
    /// Scale of the Cauchy noise a burst adds to every weight of the best controller (ESP:
    /// 0.3); the weight is then clamped to `weight_limit`.
    pub burst_cauchy_scale: f64,
}

impl Default for EvolutionConfig {
    fn default() -> Self {
        Self {
            generations: 500,
            epochs: 50,
            epoch_iterations: 1000,
            population: 100,
            elite_fraction: 0.2,
            children_per_pair: 5,
            mutation_probability: 0.05,
            mutation_range: 1.0,
            cauchy_scale: 0.1,
            weight_limit: 10.0,
            initial_weight_limit: 10.0,
            initial_fov_voxels: 9,
            checkpoint_every: 25,
            cone_elitism: false,
            deploy_from: DeployFrom::Elite,
            test_every: 0,
            motor_outputs: MotorOutputs::Raw,
            cone_selection: ConeSelection::Slot,
            mutation_distribution: MutationDistribution::Cauchy,
            burst: Burst::Stagnation,
            burst_stagnation_generations: 20,
            burst_cauchy_scale: 0.3,
        }
    }
}

/// Which genotypes a generation's deployed team is decoded from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DeployFrom {
    /// The fittest share of the generation just evaluated (the only genotypes with a fitness).
    #[default]
    Elite,
    /// The newly recombined genotypes (the next generation, not yet evaluated).
    Offspring,
    /// Each unit's best evaluated controller so far (CONE: sub-population i's 10 neurons that
    /// earned the most in one lifetime epoch of agent i, as they were evaluated together).
    /// Conventional NE and random search deploy as with `elite`: their genotypes are whole
    /// controllers, every one evaluated.
    #[serde(rename = "best_controller")]
    BestController,
}

/// Whether a stagnating population is re-seeded around its best evaluated controller (ESP's
/// burst mutation, "delta coding"; docs/model.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Burst {
    /// When a unit's best since its last burst has not improved for
    /// `burst_stagnation_generations` generations, every neuron of its slot k becomes neuron
    /// k of its best evaluated controller plus Cauchy noise of scale `burst_cauchy_scale` on
    /// every weight, and recombination is skipped for that unit in that generation.
    #[default]
    Stagnation,
    /// Never (every generation breeds; the behaviour before the setting existed).
    Off,
}

/// How the motor outputs are read before the action choice and the FOV (section 7.2: "All
/// values generated by motor output nodes were normalized"; see `docs/model.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MotorOutputs {
    /// The output neurons' sigmoids as they are, each in (0, 1).
    #[default]
    Raw,
    /// Each sigmoid divided by the four's sum: shares that sum to 1. The winner is the same;
    /// when detect wins its share is at least 1/4, so Table 2's FOV 1 band is reached only on
    /// an exact four-way tie, and FOV 49 needs MO0 above three times the other three.
    Normalized,
}

/// Where CONE selects the parents of a slot's neurons.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ConeSelection {
    /// Inside each slot portion: the portion's fittest share breeds the portion's children.
    #[default]
    Slot,
    /// Over the whole sub-population (section 2, step 5): its fittest share breeds every
    /// child; children fill the slot portions in order of birth.
    Subpopulation,
}

/// The distribution of a mutation's offset before it is clipped to `mutation_range`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MutationDistribution {
    /// A Cauchy burst of scale `cauchy_scale` (section 4.1).
    #[default]
    Cauchy,
    /// Uniform in [-`mutation_range`, `mutation_range`] (Table 1's mutation range read as the
    /// offset's distribution).
    Uniform,
}

/// The `evolution` settings, in the order of the fields.
pub(super) const ENTRIES: &[Setting] = &[
    entry(
        "evolution.generations",
        "Generations (Table 1: 500)",
        Valid::GENERATIONS,
    ),
    entry(
        "evolution.epochs",
        "Epochs per lifetime (Table 1: 50)",
        Valid::Int(1, 100_000),
    ),
    entry(
        "evolution.epoch_iterations",
        "Iterations per epoch (Table 1: 1000)",
        Valid::Int(1, MAX_ITERATIONS_PER_EPOCH as u64),
    ),
    entry(
        "evolution.population",
        "Genotypes per population, or neurons per CONE sub-population (Table 1: 100)",
        Valid::Rule("a multiple of 10 (the hidden slots) in 10..=100000"),
    ),
    entry(
        "evolution.elite_fraction",
        "Fittest share that breeds (Table 1: 0.2)",
        Valid::Rule("(0, 1]"),
    ),
    entry(
        "evolution.children_per_pair",
        "Children per breeding pair (Table 1: 5)",
        Valid::Int(1, 1000),
    ),
    entry(
        "evolution.mutation_probability",
        "Per-gene mutation probability (Table 1: 0.05)",
        Valid::PROBABILITY,
    ),
    entry(
        "evolution.mutation_range",
        "Mutation offsets are clipped to [-range, range] (Table 1: 1.0)",
        Valid::SCALE,
    ),
    entry(
        "evolution.cauchy_scale",
        "Scale of the Cauchy mutation before clipping (section 4.1)",
        Valid::SCALE,
    ),
    entry(
        "evolution.weight_limit",
        "Weights are clamped to [-limit, limit] (Table 1: 10)",
        Valid::SCALE,
    ),
    entry(
        "evolution.initial_weight_limit",
        "Initial weights are uniform in [-limit, limit] (Table 1: 10)",
        Valid::SCALE,
    ),
    entry(
        "evolution.initial_fov_voxels",
        "Initial FOV of neural controllers (Table 1's genotype length 18: 9)",
        Valid::Rule("one of 1, 9, 25, 49"),
    ),
    entry(
        "evolution.checkpoint_every",
        "Write a /genomes checkpoint every this many generations (and at the end)",
        Valid::AtLeast(1),
    ),
    entry(
        "evolution.cone_elitism",
        "CONE: keep the elite neurons of each slot in the next generation",
        Valid::Bool,
    ),
    entry(
        "evolution.deploy_from",
        "Where a generation's deployed team's genotypes come from (docs/model.md)",
        Valid::Options(&["elite", "offspring", "best_controller"]),
    ),
    entry(
        "evolution.test_every",
        "Every N generations the deployed team also runs the test simulation (0: the final only)",
        Valid::Any,
    ),
    added(
        "evolution.motor_outputs",
        "The motor outputs before the action choice: as they are, or normalized (section 7.2)",
        Valid::Options(&["raw", "normalized"]),
        "\"raw\"",
    ),
    added(
        "evolution.cone_selection",
        "CONE: where each slot's parents are selected (section 2, step 5)",
        Valid::Options(&["slot", "subpopulation"]),
        "\"slot\"",
    ),
    added(
        "evolution.mutation_distribution",
        "The mutation offset's distribution (section 4.1; Table 1)",
        Valid::Options(&["cauchy", "uniform"]),
        "\"cauchy\"",
    ),
    added(
        "evolution.burst",
        "ESP's burst mutation of a stagnating unit (section 4.1; docs/model.md)",
        Valid::Options(&["stagnation", "off"]),
        "\"off\"",
    ),
    added(
        "evolution.burst_stagnation_generations",
        "Generations without improvement of a unit's best that make it burst (ESP: 20)",
        Valid::GENERATIONS,
        "20",
    ),
    added(
        "evolution.burst_cauchy_scale",
        "Scale of the Cauchy noise a burst adds to the best controller's weights (ESP: 0.3)",
        Valid::SCALE,
        "0.3",
    ),
];
