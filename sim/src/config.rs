//! Every simulation parameter in one serde struct, with the paper's values as defaults.
//! Loaded from TOML (unknown keys are errors), overridden field by field with `--set`.

use std::path::{Path, PathBuf};

use redrock_schemas::settings::ADDED_SETTINGS;
use serde::{Deserialize, Serialize};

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
    /// fly to the closest one and evaluate it.
    #[default]
    Algorithm,
    /// Detection, evaluation and communication are independent one-iteration activities.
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
    /// Every N generations (and at the last) the deployed team also runs a test simulation
    /// on the run's test world, the final test's, recorded as `test_rrvg` in `/generations`:
    /// a learning curve on one fixed world. 0: only the final test.
    pub test_every: u32,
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
}

/// Heuristic method parameters (Table 3, section 8).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HeuristicConfig {
    /// Field of view of heuristic explorers: 1, 9, 25 or 49.
    pub fov_voxels: u32,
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
        // valued_rocks, structure_sigma_scale and lander_voxels are calibrated on the
        // paper's Tables 7-8 (docs/calibration.md; configs/uncalibrated.toml has the values
        // before: 10 000, 1.0, the centre of the base).
        Self {
            size_voxels: 200,
            valued_rocks: 14_142,
            centroids: 4,
            structure_sigmas_voxels: sigmas,
            structure_sigma_scale: 0.5,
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
            false_positives: true,
        }
    }
}

impl Default for HeuristicConfig {
    fn default() -> Self {
        Self {
            // Calibrated on Tables 7-8 (docs/calibration.md; 9 before).
            fov_voxels: 1,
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
pub const FOV_SIZES: [u32; 4] = redrock_schemas::validate::FOV_VOXELS;

/// Index of a FOV size in [`FOV_SIZES`].
#[must_use]
pub fn fov_index(fov_voxels: u32) -> Option<usize> {
    FOV_SIZES.iter().position(|&f| f == fov_voxels)
}

impl Config {
    /// Loads a TOML file; missing fields take defaults, unknown keys are errors.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text).map_err(|message| ConfigError::Parse {
            path: path.to_path_buf(),
            message,
        })
    }

    fn from_toml_str(text: &str) -> Result<Self, String> {
        toml::from_str(text).map_err(|e| e.to_string().trim().replace('\n', " "))
    }

    /// The effective configuration as TOML (what `redrock-sim config` prints).
    #[must_use]
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("config serializes to TOML")
    }

    /// Applies one `key=value` override, e.g. `agents.comm_range_voxels=50`.
    pub fn set(&mut self, arg: &str) -> Result<(), ConfigError> {
        let (key, value) = arg.split_once('=').ok_or_else(|| ConfigError::SetSyntax {
            arg: arg.to_owned(),
        })?;
        let key = key.trim();
        let value = value.trim();
        let mut doc: toml::Table = toml::from_str(&self.to_toml()).expect("own TOML parses");
        let unknown = || ConfigError::UnknownKey {
            key: key.to_owned(),
            valid: all_keys().join(", "),
        };
        let (section, field) = key.split_once('.').ok_or_else(unknown)?;
        let table = doc
            .get_mut(section)
            .and_then(toml::Value::as_table_mut)
            .ok_or_else(unknown)?;
        let slot = table.get_mut(field).ok_or_else(unknown)?;
        // Parse the value as TOML; a bare word is taken as a string (e.g. mode=group).
        let parsed: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(value.to_owned()));
        // TOML integers are accepted where the field is a float.
        let parsed = match (&*slot, parsed) {
            (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
            (_, p) => p,
        };
        *slot = parsed;
        let text = toml::to_string(&doc).expect("table serializes");
        *self = Self::from_toml_str(&text).map_err(|message| ConfigError::BadValue {
            key: key.to_owned(),
            value: value.to_owned(),
            message,
        })?;
        Ok(())
    }

    /// Checks every field's range. Errors name the field and the valid range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        use redrock_schemas::validate::{
            MAX_AGENTS, MAX_ITERATIONS_PER_EPOCH, MAX_WORLD_SIZE_VOXELS,
        };
        fn check(
            ok: bool,
            field: &'static str,
            value: impl std::fmt::Display,
            valid: &str,
        ) -> Result<(), ConfigError> {
            if ok {
                Ok(())
            } else {
                Err(ConfigError::OutOfRange {
                    field,
                    value: value.to_string(),
                    valid: valid.to_owned(),
                })
            }
        }
        /// One field's check, the field named once: `in RANGE` (inclusive; the message
        /// states the range's values), `> 0` or `>= 0` (finite).
        macro_rules! ensure_field {
            ($cfg:ident . $section:ident . $field:ident in $range:expr) => {{
                let (range, value) = ($range, $cfg.$section.$field);
                check(
                    range.contains(&value),
                    concat!(stringify!($section), ".", stringify!($field)),
                    value,
                    &format!("{}..={}", range.start(), range.end()),
                )?;
            }};
            ($cfg:ident . $section:ident . $field:ident > 0) => {{
                let value = $cfg.$section.$field;
                check(
                    value > 0.0 && value.is_finite(),
                    concat!(stringify!($section), ".", stringify!($field)),
                    value,
                    "> 0",
                )?;
            }};
            ($cfg:ident . $section:ident . $field:ident >= 0) => {{
                let value = $cfg.$section.$field;
                check(
                    value >= 0.0 && value.is_finite(),
                    concat!(stringify!($section), ".", stringify!($field)),
                    value,
                    ">= 0",
                )?;
            }};
        }
        let w = &self.world;
        ensure_field!(self.world.size_voxels in 8..=MAX_WORLD_SIZE_VOXELS);
        let base = u64::from(w.size_voxels).pow(2);
        check(
            u64::from(w.valued_rocks) <= base,
            "world.valued_rocks",
            w.valued_rocks,
            &format!("0..={base} (the base's rock count)"),
        )?;
        ensure_field!(self.world.centroids in 1..=64);
        check(
            w.structure_sigmas_voxels.len() == 10,
            "world.structure_sigmas_voxels",
            format!("{} entries", w.structure_sigmas_voxels.len()),
            "exactly 10 entries (structures 0..9)",
        )?;
        check(
            w.structure_sigmas_voxels
                .iter()
                .all(|s| s.is_finite() && *s >= 0.0),
            "world.structure_sigmas_voxels",
            format!("{:?}", w.structure_sigmas_voxels),
            "finite values >= 0 (0 = uniform)",
        )?;
        check(
            w.structure_sigma_scale.is_finite()
                && (0.01..=100.0).contains(&w.structure_sigma_scale),
            "world.structure_sigma_scale",
            w.structure_sigma_scale,
            "0.01..=100",
        )?;
        check(
            w.lander_voxels.iter().all(|&c| c < w.size_voxels),
            "world.lander_voxels",
            format!("{:?}", w.lander_voxels),
            &format!("each coordinate in 0..{}", w.size_voxels),
        )?;
        check(
            w.max_agents_per_voxel >= 1,
            "world.max_agents_per_voxel",
            w.max_agents_per_voxel,
            ">= 1",
        )?;
        let a = &self.agents;
        let capacity = u64::from(w.size_voxels).pow(3) * u64::from(w.max_agents_per_voxel);
        check(
            a.explorers >= 1 && u64::from(a.explorers) <= capacity.min(u64::from(MAX_AGENTS)),
            "agents.explorers",
            a.explorers,
            &format!("1..={MAX_AGENTS} (and at most the world's voxel capacity)"),
        )?;
        ensure_field!(self.agents.battery_units > 0);
        ensure_field!(self.agents.lander_battery_units >= 0);
        ensure_field!(self.agents.action_cost_units >= 0);
        ensure_field!(self.agents.max_move_voxels in 1.0..=1000.0);
        ensure_field!(self.agents.comm_range_voxels > 0);
        ensure_field!(self.agents.recharge_threshold_units >= 0);
        ensure_field!(self.agents.energy_reward_per_value >= 0);
        ensure_field!(self.agents.memory_targets in 1..=4096);
        check(
            u64::from(a.explorers) * u64::from(a.memory_targets) <= 1 << 27,
            "agents.memory_targets",
            a.memory_targets,
            "at most 2^27 / agents.explorers (the target memory of all explorers)",
        )?;
        ensure_field!(self.agents.memory_evaluations in 1..=4096);
        check(
            u64::from(a.explorers) * u64::from(a.memory_evaluations) <= 1 << 27,
            "agents.memory_evaluations",
            a.memory_evaluations,
            "at most 2^27 / agents.explorers (the evaluation cells of all explorers, kept flat)",
        )?;
        ensure_field!(self.agents.heading_change_probability in 0.0..=1.0);
        check(
            self.detection.pods.iter().all(|p| (0.0..=1.0).contains(p)),
            "detection.pods",
            format!("{:?}", self.detection.pods),
            "each in 0..=1",
        )?;
        let h = &self.heuristic;
        check(
            fov_index(h.fov_voxels).is_some(),
            "heuristic.fov_voxels",
            h.fov_voxels,
            "one of 1, 9, 25, 49",
        )?;
        for (field, p) in [
            ("heuristic.detector", &h.detector),
            ("heuristic.evaluator", &h.evaluator),
            ("heuristic.communicator", &h.communicator),
        ] {
            let sum: f64 = p.iter().sum();
            check(
                p.iter().all(|x| (0.0..=1.0).contains(x)) && (sum - 1.0).abs() < 1e-9,
                field,
                format!("{p:?}"),
                "four probabilities in 0..=1 summing to 1",
            )?;
        }
        ensure_field!(self.simulation.iterations in 1..=MAX_ITERATIONS_PER_EPOCH);
        let e = &self.evolution;
        ensure_field!(self.evolution.generations in 1..=100_000);
        ensure_field!(self.evolution.epochs in 1..=100_000);
        ensure_field!(self.evolution.epoch_iterations in 1..=MAX_ITERATIONS_PER_EPOCH);
        check(
            (10..=100_000).contains(&e.population) && e.population.is_multiple_of(10),
            "evolution.population",
            e.population,
            "a multiple of 10 (the hidden slots) in 10..=100000",
        )?;
        check(
            e.elite_fraction > 0.0 && e.elite_fraction <= 1.0,
            "evolution.elite_fraction",
            e.elite_fraction,
            "(0, 1]",
        )?;
        ensure_field!(self.evolution.children_per_pair in 1..=1000);
        ensure_field!(self.evolution.mutation_probability in 0.0..=1.0);
        for (field, v) in [
            ("evolution.mutation_range", e.mutation_range),
            ("evolution.cauchy_scale", e.cauchy_scale),
            ("evolution.weight_limit", e.weight_limit),
            ("evolution.initial_weight_limit", e.initial_weight_limit),
        ] {
            check(v > 0.0 && v.is_finite() && v <= 1e6, field, v, "(0, 1e6]")?;
        }
        check(
            fov_index(e.initial_fov_voxels).is_some(),
            "evolution.initial_fov_voxels",
            e.initial_fov_voxels,
            "one of 1, 9, 25, 49",
        )?;
        check(
            e.checkpoint_every >= 1,
            "evolution.checkpoint_every",
            e.checkpoint_every,
            ">= 1",
        )?;
        Ok(())
    }
}

impl Config {
    /// The defaults before the calibration of docs/calibration.md: 10 000 valued rocks, the
    /// structure table as written (scale 1), the lander at the centre of the base and
    /// heuristic explorers with FOV 9. `configs/uncalibrated.toml` holds the same (a test
    /// checks); tests of mechanics that were written for these settings name them.
    #[must_use]
    pub fn uncalibrated() -> Self {
        let mut c = Self::default();
        c.world.valued_rocks = 10_000;
        c.world.structure_sigma_scale = 1.0;
        c.world.lander_voxels = [100, 100, 0];
        c.heuristic.fov_voxels = 9;
        c
    }
}

/// Gives a recorded configuration (a TOML table of sections) the value from before each of
/// [`ADDED_SETTINGS`] it lacks, so that reading it back with today's defaults for the rest
/// gives the configuration it ran with.
pub fn fill_added_settings(config: &mut toml::Table) {
    for (section, key, before) in ADDED_SETTINGS {
        let table = config
            .entry(section)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let Some(table) = table.as_table_mut()
            && !table.contains_key(key)
        {
            let value: toml::Table =
                toml::from_str(&format!("v = {before}")).expect("a TOML value");
            table.insert(key.to_owned(), value["v"].clone());
        }
    }
}

impl Config {
    /// A configuration as a run recorded it (TOML): see [`fill_added_settings`].
    ///
    /// # Errors
    /// Text that is not TOML, or not a configuration.
    pub fn from_recorded_toml(text: &str) -> Result<Self, toml::de::Error> {
        let mut table: toml::Table = toml::from_str(text)?;
        fill_added_settings(&mut table);
        table.try_into()
    }
}

/// Every `section.field` key, for error messages.
#[must_use]
pub fn all_keys() -> Vec<String> {
    let doc: toml::Table = toml::from_str(&Config::default().to_toml()).expect("own TOML parses");
    let mut keys = Vec::new();
    for (section, value) in &doc {
        if let Some(table) = value.as_table() {
            keys.extend(table.keys().map(|k| format!("{section}.{k}")));
        }
    }
    keys
}

/// `--config` and `--set`, shared by `run`, `config` and `experiment` (the default: neither).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ConfigSource {
    /// TOML file with parameters (missing fields take the paper's defaults).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Override one field, e.g. `--set agents.comm_range_voxels=50` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

impl ConfigSource {
    /// Loads, overrides and validates; every failure is a usage error.
    ///
    /// # Errors
    /// The file, a `--set` or the result is not a valid configuration.
    pub fn load(&self) -> Result<Config, crate::error::UsageError> {
        self.load_with_preset(None)
    }

    /// The config with `preset` applied between the base (defaults or `--config`) and the
    /// `--set` overrides: the most explicit setting wins.
    pub fn load_with_preset(
        &self,
        preset: Option<crate::presets::Preset>,
    ) -> Result<Config, crate::error::UsageError> {
        let mut cfg = match &self.config {
            Some(path) => {
                Config::from_file(path).map_err(|e| crate::error::UsageError(e.to_string()))?
            }
            None => Config::default(),
        };
        if let Some(preset) = preset {
            preset.apply(&mut cfg);
        }
        for arg in &self.set {
            cfg.set(arg)
                .map_err(|e| crate::error::UsageError(e.to_string()))?;
        }
        cfg.validate()
            .map_err(|e| crate::error::UsageError(e.to_string()))?;
        Ok(cfg)
    }
}

#[cfg(test)]
mod tests;
