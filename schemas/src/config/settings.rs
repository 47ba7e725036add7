//! One entry per setting: its key, the one-line doc with the paper's section, its valid range
//! or options, and the value that recordings made before it existed imply.
//!
//! The type and the default of a setting are its field in the sections of [`super`] (serde
//! needs the struct); everything else about it is here, once. [`super::validate`] checks the
//! ranges from this table, [`super::text::fill_added_settings`] migrates old recordings from
//! its `before` values, `--set` lists its keys, and `redrock-sim config --table` prints it as
//! the settings table of `docs/settings.md` (a test keeps that file equal to the output). A
//! test holds the table to the sections' fields, key for key and in order: a setting added
//! to a section and not here (or here and not there) fails it.

use std::fmt::Write as _;

use crate::validate::{MAX_ITERATIONS_PER_EPOCH, MAX_WORLD_SIZE_VOXELS};

/// What values a setting takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Valid {
    /// An integer in `lo..=hi`.
    Int(u64, u64),
    /// An integer of at least this.
    AtLeast(u64),
    /// A finite number in `lo..=hi`.
    Real(f64, f64),
    /// A finite number above 0.
    Positive,
    /// A finite number above 0 and at most this: `(0, hi]`.
    PositiveAtMost(f64),
    /// A finite number of at least 0.
    NonNegative,
    /// `true` or `false`.
    Bool,
    /// One of these words (a reading; serde refuses any other).
    Options(&'static [&'static str]),
    /// Anything of the field's type.
    Any,
    /// A rule of its own in [`super::validate`] (a list, or a tie to other settings), as
    /// these words say it.
    Rule(&'static str),
}

impl Valid {
    /// The valid values in words, as error messages and the settings table give them.
    #[must_use]
    pub fn describe(&self) -> String {
        match self {
            Self::Int(lo, hi) => format!("{lo}..={hi}"),
            Self::AtLeast(lo) => format!(">= {lo}"),
            Self::Real(lo, hi) => format!("{lo}..={hi}"),
            Self::Positive => "> 0".to_owned(),
            Self::PositiveAtMost(hi) => format!("(0, {hi:e}]"),
            Self::NonNegative => ">= 0".to_owned(),
            Self::Bool => "true or false".to_owned(),
            Self::Options(words) => words
                .iter()
                .map(|w| format!("`{w}`"))
                .collect::<Vec<_>>()
                .join(", "),
            Self::Any => "any".to_owned(),
            Self::Rule(words) => (*words).to_owned(),
        }
    }
}

/// One setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setting {
    /// `section.field`, as in TOML and `--set`.
    pub key: &'static str,
    /// What it is, in one line, with the paper's section or table where it has one.
    pub doc: &'static str,
    /// Its valid values.
    pub valid: Valid,
    /// For a setting added after runs were first recorded: the value (TOML text) that every
    /// build before it ran with, whatever today's default is. A recording that lacks the
    /// setting is read back with this value.
    pub before: Option<&'static str>,
}

impl Setting {
    /// The key's section and field.
    #[must_use]
    pub fn section_and_field(&self) -> (&'static str, &'static str) {
        self.key
            .split_once('.')
            .expect("every key is section.field")
    }
}

/// The setting `key`, if there is one.
#[must_use]
pub fn setting(key: &str) -> Option<&'static Setting> {
    SETTINGS.iter().find(|s| s.key == key)
}

/// Every key, in the order of the sections and their fields.
pub fn keys() -> impl Iterator<Item = &'static str> {
    SETTINGS.iter().map(|s| s.key)
}

const fn entry(key: &'static str, doc: &'static str, valid: Valid) -> Setting {
    Setting {
        key,
        doc,
        valid,
        before: None,
    }
}

const fn added(
    key: &'static str,
    doc: &'static str,
    valid: Valid,
    before: &'static str,
) -> Setting {
    Setting {
        key,
        doc,
        valid,
        before: Some(before),
    }
}

const GENERATIONS: Valid = Valid::Int(1, 100_000);
const PROBABILITY: Valid = Valid::Real(0.0, 1.0);
const SCALE: Valid = Valid::PositiveAtMost(1e6);
const FOUR_PROBABILITIES: Valid = Valid::Rule("four probabilities in 0..=1 summing to 1");

/// Every setting, in the order of the sections and their fields (`redrock-sim config`).
///
/// The `before` values: `structure_sigma_scale` came with the calibration (the structure
/// table as written, 1); `model.discovery` with the second reading of section 8.2 (the split
/// reading, `activities`); `motor_outputs`, `cone_selection` and `mutation_distribution` with
/// the exhaustion-and-baselines issue (the raw sigmoids, selection inside each slot, the
/// Cauchy burst); `detection.max_altitude_voxels` with the recalibration's mechanics (every
/// altitude); `evolution.burst` with ESP's burst mutation (off: no run before it re-seeded a
/// population), and its two parameters with ESP's values (which an `off` run never reads).
pub const SETTINGS: &[Setting] = &[
    added(
        "model.discovery",
        "The reading of the red rock discovery algorithm (section 8.2; docs/model.md)",
        Valid::Options(&["algorithm", "activities"]),
        "\"activities\"",
    ),
    entry(
        "world.size_voxels",
        "Edge of the cubic world (section 6.1: 200)",
        Valid::Int(8, MAX_WORLD_SIZE_VOXELS as u64),
    ),
    entry(
        "world.valued_rocks",
        "Rocks of value 1 among the base's size_voxels^2 rocks (calibrated)",
        Valid::Rule("0..=size_voxels^2 (the base's rock count)"),
    ),
    entry(
        "world.centroids",
        "Gaussian-mixture centroids of the valued rocks (section 6.3: 4)",
        Valid::Int(1, 64),
    ),
    entry(
        "world.structure_sigmas_voxels",
        "Isotropic sigma per degree of structure 0..9; 0 means uniform (section 6.3)",
        Valid::Rule("exactly 10 finite values >= 0 (structures 0..9; 0 = uniform)"),
    ),
    added(
        "world.structure_sigma_scale",
        "Factor on every sigma of structure_sigmas_voxels (calibrated; the paper gives no radii)",
        Valid::Real(0.01, 100.0),
        "1.0",
    ),
    entry(
        "world.lander_voxels",
        "Lander position (x, y, z) (calibrated: the corner)",
        Valid::Rule("each coordinate in 0..size_voxels"),
    ),
    entry(
        "world.max_agents_per_voxel",
        "Explorers that may share one voxel (section 7: 4)",
        Valid::AtLeast(1),
    ),
    entry(
        "agents.explorers",
        "Number of explorers (Table 6: 100)",
        Valid::Rule("1..=1000000 (and at most the world's voxel capacity)"),
    ),
    entry(
        "agents.battery_units",
        "Initial explorer battery (Table 6: 1000)",
        Valid::Positive,
    ),
    entry(
        "agents.lander_battery_units",
        "Lander battery, the source of recharge energy (Table 6: 100 000)",
        Valid::NonNegative,
    ),
    entry(
        "agents.action_cost_units",
        "Energy cost of every action (Table 6: 0.5)",
        Valid::NonNegative,
    ),
    entry(
        "agents.max_move_voxels",
        "Maximum Euclidean move per iteration (Table 6: 3)",
        Valid::Real(1.0, 1000.0),
    ),
    entry(
        "agents.comm_range_voxels",
        "Broadcast range (Table 6: 100)",
        Valid::Positive,
    ),
    entry(
        "agents.recharge_threshold_units",
        "Below this energy an explorer flies to the lander (Table 6: 500)",
        Valid::NonNegative,
    ),
    entry(
        "agents.energy_reward_per_value",
        "Energy per unit of red rock value credited since the last recharge (Table 6: 100)",
        Valid::NonNegative,
    ),
    entry(
        "agents.memory_targets",
        "Known targets an explorer remembers; a new one replaces the farthest (docs/model.md)",
        Valid::Rule("1..=4096, and at most 2^27 / agents.explorers"),
    ),
    entry(
        "agents.memory_evaluations",
        "Evaluation data items an explorer carries; a new one replaces the oldest (docs/model.md)",
        Valid::Rule("1..=4096, and at most 2^27 / agents.explorers"),
    ),
    entry(
        "agents.deliver_on_dock",
        "Deliver carried evaluation data when docking at the lander (not in the spec's default)",
        Valid::Bool,
    ),
    entry(
        "agents.heading_change_probability",
        "Chance per exploration move of drawing a new random heading (0: persistent)",
        PROBABILITY,
    ),
    entry(
        "agents.relay_targets",
        "Whether received targets are broadcast on again (gossip; off: once, by the detector)",
        Valid::Bool,
    ),
    entry(
        "detection.pods",
        "Probability of detection success for FOV 1, 9, 25, 49 (Table 2)",
        Valid::Rule("four probabilities, each in 0..=1"),
    ),
    entry(
        "detection.false_positives",
        "Whether unvalued rocks in view can be misreported as valued, with 1 - PODS (Table 2)",
        Valid::Bool,
    ),
    added(
        "detection.max_altitude_voxels",
        "The highest altitude above the base from which the sensor sees it (calibrated)",
        Valid::Any,
        "4096",
    ),
    entry(
        "heuristic.fov_voxels",
        "Field of view of heuristic explorers, or tied to evolution.initial_fov_voxels (Table 3)",
        Valid::Rule("one of 1, 9, 25, 49, or \"neural_initial\""),
    ),
    entry(
        "heuristic.detector",
        "Detector caste's action probabilities detect/evaluate/move/communicate (Table 3)",
        FOUR_PROBABILITIES,
    ),
    entry(
        "heuristic.evaluator",
        "Evaluator caste's action probabilities (Table 3)",
        FOUR_PROBABILITIES,
    ),
    entry(
        "heuristic.communicator",
        "Communicator caste's action probabilities (Table 3)",
        FOUR_PROBABILITIES,
    ),
    entry(
        "credit.mode",
        "How delivered red rock value is credited (section 8; docs/model.md)",
        Valid::Options(&["chain", "evaluator", "group"]),
    ),
    entry(
        "simulation.iterations",
        "Iterations of a heuristic run or a test simulation (Table 6: 2500)",
        Valid::Int(1, MAX_ITERATIONS_PER_EPOCH as u64),
    ),
    entry(
        "evolution.generations",
        "Generations (Table 1: 500)",
        GENERATIONS,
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
        PROBABILITY,
    ),
    entry(
        "evolution.mutation_range",
        "Mutation offsets are clipped to [-range, range] (Table 1: 1.0)",
        SCALE,
    ),
    entry(
        "evolution.cauchy_scale",
        "Scale of the Cauchy mutation before clipping (section 4.1)",
        SCALE,
    ),
    entry(
        "evolution.weight_limit",
        "Weights are clamped to [-limit, limit] (Table 1: 10)",
        SCALE,
    ),
    entry(
        "evolution.initial_weight_limit",
        "Initial weights are uniform in [-limit, limit] (Table 1: 10)",
        SCALE,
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
        GENERATIONS,
        "20",
    ),
    added(
        "evolution.burst_cauchy_scale",
        "Scale of the Cauchy noise a burst adds to the best controller's weights (ESP: 0.3)",
        SCALE,
        "0.3",
    ),
];

/// The settings table of `docs/settings.md`: every setting with its default (from
/// `defaults_toml`, a configuration's TOML), its valid values and its doc, in Markdown.
///
/// # Panics
/// If `defaults_toml` is not TOML.
#[must_use]
pub fn markdown_table(defaults_toml: &str) -> String {
    let defaults: toml::Table = toml::from_str(defaults_toml).expect("the defaults parse");
    let mut out = String::from(
        "| setting | default | valid | what it is | before it existed |\n|---|---|---|---|---|\n",
    );
    for s in SETTINGS {
        let (section, field) = s.section_and_field();
        let default = defaults
            .get(section)
            .and_then(|t| t.get(field))
            .map_or_else(|| "(none)".to_owned(), ToString::to_string);
        let before = s.before.map_or_else(String::new, |b| format!("`{b}`"));
        let _ = writeln!(
            out,
            "| `{}` | `{}` | {} | {} | {} |",
            s.key,
            default,
            s.valid.describe().replace('|', "\\|"),
            s.doc,
            before
        );
    }
    out
}
