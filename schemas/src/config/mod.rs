//! The configuration: every simulation parameter in one serde struct, with the paper's
//! values (and the calibrated ones) as defaults. It is part of the file format (every run
//! records it in `/run`, its Metadata and its `config.toml` attachment), so it lives here,
//! where the simulator, the analyzer and the replay all read it.
//!
//! - one file per section (`model.rs`, `world.rs`, `agents.rs` with `[detection]`,
//!   `heuristic.rs` with `[credit]` and `[simulation]`, `evolution.rs`): each setting's field,
//!   its default and its entry (key, the one-line doc with the paper's section, its valid
//!   range or options, the value recordings made before it existed imply), side by side, so
//!   that a setting is added in one place;
//! - this module: the whole [`Config`], the points before the calibrations, and
//!   [`all_settings`], every entry in the order of the fields;
//! - [`settings`]: what an entry is, and the settings table of `docs/settings.md`;
//! - [`validate`]: the range of every setting from its entry, and the rules that tie
//!   settings together;
//! - [`text`]: TOML in and out, `--set`, a recorded configuration read back, and
//!   [`text::ConfigSource`] (a `--config` file and `--set` overrides, loaded).

mod agents;
mod evolution;
mod heuristic;
mod model;
pub mod settings;
pub mod text;
pub mod validate;
mod world;

// Each section's types under `config::` (a new enum needs no line here).
pub use agents::*;
pub use evolution::*;
pub use heuristic::*;
pub use model::*;
pub use world::*;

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

/// Every setting, in the order of the sections and their fields (`redrock-sim config`); each
/// section's are written beside its fields (`world.rs`, `evolution.rs`, ...).
///
/// The `before` values: `structure_sigma_scale` came with the calibration (the structure
/// table as written, 1); `model.discovery` with the second reading of section 8.2 (the split
/// reading, `activities`); `motor_outputs`, `cone_selection` and `mutation_distribution` with
/// the exhaustion-and-baselines issue (the raw sigmoids, selection inside each slot, the
/// Cauchy burst); `detection.max_altitude_voxels` with the recalibration's mechanics (every
/// altitude); `evolution.burst` with ESP's burst mutation (off: no run before it re-seeded a
/// population), and its two parameters with ESP's values (which an `off` run never reads).
pub fn all_settings() -> impl Iterator<Item = &'static settings::Setting> {
    [
        model::ENTRIES,
        world::ENTRIES,
        agents::AGENT_ENTRIES,
        agents::DETECTION_ENTRIES,
        heuristic::HEURISTIC_ENTRIES,
        heuristic::CREDIT_ENTRIES,
        heuristic::SIMULATION_ENTRIES,
        evolution::ENTRIES,
    ]
    .into_iter()
    .flatten()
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
