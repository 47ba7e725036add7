//! `[heuristic]`, `[credit]` and `[simulation]`: the heuristic method (Table 3, section 8),
//! credit assignment and the simulation's length.

use serde::{Deserialize, Serialize};

use super::settings::{Setting, Valid, entry};
use crate::validate::MAX_ITERATIONS_PER_EPOCH;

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

/// Credit assignment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CreditConfig {
    /// `chain`, `evaluator` or `group`.
    pub mode: CreditMode,
}

impl Default for CreditConfig {
    fn default() -> Self {
        Self {
            mode: CreditMode::Chain,
        }
    }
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

/// Simulation length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationConfig {
    /// Iterations of a heuristic run or test simulation (Table 6: 2500).
    pub iterations: u32,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        Self { iterations: 2500 }
    }
}

/// The `heuristic` settings, in the order of the fields.
pub(super) const HEURISTIC_ENTRIES: &[Setting] = &[
    entry(
        "heuristic.fov_voxels",
        "Field of view of heuristic explorers, or tied to evolution.initial_fov_voxels (Table 3)",
        Valid::Rule("one of 1, 9, 25, 49, or \"neural_initial\""),
    ),
    entry(
        "heuristic.detector",
        "Detector caste's action probabilities detect/evaluate/move/communicate (Table 3)",
        Valid::FOUR_PROBABILITIES,
    ),
    entry(
        "heuristic.evaluator",
        "Evaluator caste's action probabilities (Table 3)",
        Valid::FOUR_PROBABILITIES,
    ),
    entry(
        "heuristic.communicator",
        "Communicator caste's action probabilities (Table 3)",
        Valid::FOUR_PROBABILITIES,
    ),
];

/// The `credit` settings, in the order of the fields.
pub(super) const CREDIT_ENTRIES: &[Setting] = &[entry(
    "credit.mode",
    "How delivered red rock value is credited (section 8; docs/model.md)",
    Valid::Options(&["chain", "evaluator", "group"]),
)];

/// The `simulation` settings, in the order of the fields.
pub(super) const SIMULATION_ENTRIES: &[Setting] = &[entry(
    "simulation.iterations",
    "Iterations of a heuristic run or a test simulation (Table 6: 2500)",
    Valid::Int(1, MAX_ITERATIONS_PER_EPOCH as u64),
)];
