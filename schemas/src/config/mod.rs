//! The configuration: every simulation parameter in one serde struct, with the paper's
//! values (and the calibrated ones) as defaults. It is part of the file format (every run
//! records it in `/run`, its Metadata and its `config.toml` attachment), so it lives here,
//! where the simulator, the analyzer and the replay all read it.
//!
//! - this module: the sections, their fields and defaults, and the readings' enums;
//! - [`settings`]: one entry per setting (key, the one-line doc with the paper's section,
//!   its valid range or options, the value recordings made before it existed imply), from
//!   which validation, the migration of old files, the `--set` key list and the settings
//!   table of `docs/settings.md` come; a test holds it to the sections' fields;
//! - [`validate`]: the range of every setting, and the rules that tie settings together;
//! - [`text`]: TOML in and out, `--set`, a recorded configuration read back, and
//!   [`text::ConfigSource`] (a `--config` file and `--set` overrides, loaded).

pub mod settings;
pub mod text;
pub mod validate;

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::validate::FOV_VOXELS;

/// Errors of configuration loading, overriding and validation.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The config file could not be read.
    #[error("cannot read config file {path}: {source}")]
    Read {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The config file is not valid TOML for this schema.
    #[error("invalid config file {path}: {message}")]
    Parse {
        /// File concerned.
        path: PathBuf,
        /// What the parser said (names the key).
        message: String,
    },
    /// A `--set` argument is not `key=value`.
    #[error("--set {arg:?}: expected key=value, e.g. --set agents.comm_range_voxels=50")]
    SetSyntax {
        /// The argument.
        arg: String,
    },
    /// A `--set` key names no config field.
    #[error("--set {key}: unknown key; valid keys are: {valid}")]
    UnknownKey {
        /// The key.
        key: String,
        /// The valid keys.
        valid: String,
    },
    /// A `--set` value does not fit its field.
    #[error("--set {key}={value}: {message}")]
    BadValue {
        /// The key.
        key: String,
        /// The value given.
        value: String,
        /// Why it does not fit.
        message: String,
    },
    /// A field is outside its valid range.
    #[error("config field {field} = {value} is out of range: {valid}")]
    OutOfRange {
        /// Dotted field name.
        field: &'static str,
        /// The value.
        value: String,
        /// The valid range.
        valid: String,
    },
}

/// How credit (fitness) and energy rewards are assigned for delivered red rock value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CreditMode {
    /// Each delivered valued rock credits 1/3 to its detector, evaluator and deliverer.
    Chain,
    /// The evaluating agent is credited 1 at evaluation (the paper's literal reward).
    Evaluator,
    /// Every agent is credited with each unit the group delivers.
    Group,
}

/// How the red rock discovery algorithm of section 8.2 is read (see `docs/model.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Discovery {
    /// The loop as written: evaluation data not yet communicated goes out at the top of every
    /// active iteration, and a detect that sees a valued-looking rock commits the detector to
    /// fly to the closest one and evaluate it (the default of the first calibration,
    /// `configs/calibrated-1.toml`).
    Algorithm,
    /// Detection, evaluation and communication are independent one-iteration activities
    /// (calibrated (2): the default since the second calibration's point became it).
    #[default]
    Activities,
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

/// The heuristic explorers' field of view: a size, or tied to the neural controllers'
/// initial FOV (`evolution.initial_fov_voxels`), so that a calibration cannot move it
/// alone. In TOML: `fov_voxels = 9` or `fov_voxels = "neural_initial"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeuristicFov {
    /// A FOV in voxels (1, 9, 25 or 49).
    Voxels(u32),
    /// `evolution.initial_fov_voxels`.
    NeuralInitial,
}

/// The TOML word of [`HeuristicFov::NeuralInitial`].
pub const NEURAL_INITIAL: &str = "neural_initial";

impl Serialize for HeuristicFov {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Voxels(v) => s.serialize_u32(*v),
            Self::NeuralInitial => s.serialize_str(NEURAL_INITIAL),
        }
    }
}

impl<'de> Deserialize<'de> for HeuristicFov {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = HeuristicFov;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "one of 1, 9, 25, 49, or \"{NEURAL_INITIAL}\"")
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<HeuristicFov, E> {
                u32::try_from(v)
                    .map(HeuristicFov::Voxels)
                    .map_err(|_| E::invalid_value(serde::de::Unexpected::Signed(v), &self))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<HeuristicFov, E> {
                u32::try_from(v)
                    .map(HeuristicFov::Voxels)
                    .map_err(|_| E::invalid_value(serde::de::Unexpected::Unsigned(v), &self))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<HeuristicFov, E> {
                if v == NEURAL_INITIAL {
                    Ok(HeuristicFov::NeuralInitial)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
        }
        d.deserialize_any(Visitor)
    }
}

impl std::fmt::Display for HeuristicFov {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Voxels(v) => write!(f, "{v}"),
            Self::NeuralInitial => write!(f, "\"{NEURAL_INITIAL}\""),
        }
    }
}

/// Readings of the paper's task that change the model itself.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelConfig {
    /// `algorithm` (default) or `activities`.
    pub discovery: Discovery,
}

/// The whole configuration.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Readings of the task model.
    pub model: ModelConfig,
    /// World and rocks.
    pub world: WorldConfig,
    /// Explorers and lander.
    pub agents: AgentConfig,
    /// Detection sensor.
    pub detection: DetectionConfig,
    /// Heuristic method.
    pub heuristic: HeuristicConfig,
    /// Credit assignment.
    pub credit: CreditConfig,
    /// Simulation length.
    pub simulation: SimulationConfig,
    /// Neuro-evolution (Table 1).
    pub evolution: EvolutionConfig,
}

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

/// World parameters (section 6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldConfig {
    /// Edge of the cubic world (section 6.1: 200).
    pub size_voxels: u32,
    /// Rocks of value 1 among the `size_voxels^2` base rocks.
    pub valued_rocks: u32,
    /// Gaussian-mixture centroids (section 6.3: 4).
    pub centroids: u32,
    /// Isotropic sigma per degree of structure 0..9; 0 means uniform.
    pub structure_sigmas_voxels: Vec<f64>,
    /// Factor on every sigma of `structure_sigmas_voxels` (1 = the table as written): one
    /// knob for the structure radii, which the paper does not give, so a sweep can scale
    /// them all without restating the table.
    pub structure_sigma_scale: f64,
    /// Lander position (x, y, z).
    pub lander_voxels: [u32; 3],
    /// Explorers that may share one voxel (section 7: 4).
    pub max_agents_per_voxel: u32,
}

/// Agent parameters (Table 6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AgentConfig {
    /// Number of explorers (100).
    pub explorers: u32,
    /// Initial explorer battery (1000).
    pub battery_units: f64,
    /// Lander battery, the source of recharge energy (100 000).
    pub lander_battery_units: f64,
    /// Energy cost of every action (0.5).
    pub action_cost_units: f64,
    /// Maximum Euclidean move per iteration (3).
    pub max_move_voxels: f64,
    /// Broadcast range (100).
    pub comm_range_voxels: f64,
    /// Below this energy an explorer flies to the lander (500).
    pub recharge_threshold_units: f64,
    /// Energy per unit of red rock value credited since the last recharge (100).
    pub energy_reward_per_value: f64,
    /// Known targets an explorer remembers; a new one replaces the farthest.
    pub memory_targets: u32,
    /// Evaluation data items an explorer carries; a new one replaces the oldest.
    pub memory_evaluations: u32,
    /// Deliver carried evaluation data when docking at the lander (not in the spec's default).
    pub deliver_on_dock: bool,
    /// Chance per exploration move of drawing a new random heading (0: persistent).
    pub heading_change_probability: f64,
    /// Whether received targets are broadcast on again (gossip). Off by default: a target
    /// is broadcast once, by the agent that detected it, to everyone in range.
    pub relay_targets: bool,
}

/// Detection sensor parameters (Table 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectionConfig {
    /// Probability of detection success for FOV 1, 9, 25, 49.
    pub pods: [f64; 4],
    /// If true, each unevaluated rock in view is classified correctly with probability PODS
    /// (so unvalued rocks are misreported as valued with 1 - PODS); if false, PODS is only the
    /// chance of seeing a valued rock and unvalued rocks are never reported.
    pub false_positives: bool,
    /// The highest altitude (z, voxels above the base) from which the sensor sees the base;
    /// above it the view is empty. The default, 4096 (the largest world), is every altitude.
    pub max_altitude_voxels: u32,
}

/// Heuristic method parameters (Table 3, section 8).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HeuristicConfig {
    /// Field of view of heuristic explorers: 1, 9, 25, 49, or `"neural_initial"`
    /// (`evolution.initial_fov_voxels`).
    pub fov_voxels: HeuristicFov,
    /// Detector action probabilities detect/evaluate/move/communicate.
    pub detector: [f64; 4],
    /// Evaluator action probabilities.
    pub evaluator: [f64; 4],
    /// Communicator action probabilities.
    pub communicator: [f64; 4],
}

/// Credit assignment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CreditConfig {
    /// `chain`, `evaluator` or `group`.
    pub mode: CreditMode,
}

/// Simulation length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationConfig {
    /// Iterations of a heuristic run or test simulation (Table 6: 2500).
    pub iterations: u32,
}

impl WorldConfig {
    /// The mixture's sigma at `structure`: the table's entry times `structure_sigma_scale`
    /// (0 stays 0, uniform).
    #[must_use]
    pub fn structure_sigma_voxels(&self, structure: u32) -> f64 {
        self.structure_sigmas_voxels[structure as usize] * self.structure_sigma_scale
    }
}

impl Default for WorldConfig {
    fn default() -> Self {
        // s = 0 uniform; s = 1..9 geometric from 100 down to 6 voxels.
        // libm's pow: the same bits on every machine (the sigmas are recorded in every file).
        let ratio = libm::pow(6.0f64 / 100.0, 1.0 / 8.0);
        let mut sigmas = vec![0.0];
        sigmas.extend((0..9).map(|k| round3(100.0 * ratio.powi(k))));
        // valued_rocks, structure_sigma_scale and lander_voxels are calibrated: first on the
        // paper's Tables 7-8 (docs/calibration.md: 14 142, 0.5, the corner; the values before
        // are in configs/uncalibrated.toml), then with headroom for evolution
        // (docs/calibration-2.md: 7 071, 2; configs/calibrated-1.toml keeps the first point).
        Self {
            size_voxels: 200,
            valued_rocks: 7071,
            centroids: 4,
            structure_sigmas_voxels: sigmas,
            structure_sigma_scale: 2.0,
            lander_voxels: [0, 0, 0],
            max_agents_per_voxel: 4,
        }
    }
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

impl Default for AgentConfig {
    fn default() -> Self {
        Self {
            explorers: 100,
            battery_units: 1000.0,
            lander_battery_units: 100_000.0,
            action_cost_units: 0.5,
            max_move_voxels: 3.0,
            comm_range_voxels: 100.0,
            recharge_threshold_units: 500.0,
            energy_reward_per_value: 100.0,
            memory_targets: 32,
            memory_evaluations: 32,
            deliver_on_dock: false,
            heading_change_probability: 0.0,
            relay_targets: false,
        }
    }
}

impl Default for DetectionConfig {
    fn default() -> Self {
        Self {
            pods: [0.69, 0.79, 0.89, 0.99],
            // Calibrated (2) (docs/calibration-2.md; true and every altitude before).
            false_positives: false,
            max_altitude_voxels: 25,
        }
    }
}

impl Default for HeuristicConfig {
    fn default() -> Self {
        Self {
            // Calibrated (2): tied to the networks' initial FOV (docs/calibration-2.md; 1 by
            // the first calibration, 9 before it).
            fov_voxels: HeuristicFov::NeuralInitial,
            detector: [0.6, 0.1, 0.2, 0.1],
            evaluator: [0.1, 0.6, 0.2, 0.1],
            communicator: [0.1, 0.1, 0.2, 0.6],
        }
    }
}

impl Default for CreditConfig {
    fn default() -> Self {
        Self {
            mode: CreditMode::Chain,
        }
    }
}

impl Default for SimulationConfig {
    fn default() -> Self {
        Self { iterations: 2500 }
    }
}

/// Valid FOV sizes and their index into `detection.pods`: the schema's one table (a
/// recorded FOV outside it is invalid input for every reader).
pub const FOV_SIZES: [u32; 4] = FOV_VOXELS;

/// Index of a FOV size in [`FOV_SIZES`].
#[must_use]
pub fn fov_index(fov_voxels: u32) -> Option<usize> {
    FOV_SIZES.iter().position(|&f| f == fov_voxels)
}

impl Config {
    /// The heuristic explorers' FOV in voxels, with `"neural_initial"` resolved.
    #[must_use]
    pub fn heuristic_fov_voxels(&self) -> u32 {
        match self.heuristic.fov_voxels {
            HeuristicFov::Voxels(v) => v,
            HeuristicFov::NeuralInitial => self.evolution.initial_fov_voxels,
        }
    }
}

impl Config {
    /// The defaults of the first calibration (docs/calibration.md), before the second
    /// calibration's point became the defaults: 14 142 valued rocks, sigma scale 0.5, the
    /// algorithm reading, false positives, every altitude, heuristic FOV 1, no burst
    /// mutation. `configs/calibrated-1.toml` holds the same (a test checks it against the
    /// `redrock-sim config` of that time); tests of mechanics that were written for these
    /// settings name them.
    #[must_use]
    pub fn calibrated_1() -> Self {
        let mut c = Self::default();
        c.world.valued_rocks = 14_142;
        c.world.structure_sigma_scale = 0.5;
        c.world.lander_voxels = [0, 0, 0];
        c.model.discovery = Discovery::Algorithm;
        c.detection.false_positives = true;
        c.detection.max_altitude_voxels = crate::validate::MAX_WORLD_SIZE_VOXELS;
        c.heuristic.fov_voxels = HeuristicFov::Voxels(1);
        c.evolution.burst = Burst::Off;
        c
    }

    /// The defaults before the calibration of docs/calibration.md: the first calibration's
    /// defaults ([`Config::calibrated_1`]) with 10 000 valued rocks, the structure table as
    /// written (scale 1), the lander at the centre of the base and heuristic explorers with
    /// FOV 9. `configs/uncalibrated.toml` holds the same (a test checks); tests of mechanics
    /// that were written for these settings name them.
    #[must_use]
    pub fn uncalibrated() -> Self {
        let mut c = Self::calibrated_1();
        c.world.valued_rocks = 10_000;
        c.world.structure_sigma_scale = 1.0;
        c.world.lander_voxels = [100, 100, 0];
        c.heuristic.fov_voxels = HeuristicFov::Voxels(9);
        c
    }
}

#[cfg(test)]
mod tests;
