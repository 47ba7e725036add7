//! `[agents]` and `[detection]`: the explorers and the lander (Table 6), and the detection
//! sensor (Table 2).

use serde::{Deserialize, Serialize};

use super::settings::{Setting, Valid, added, entry};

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

/// The `agents` settings, in the order of the fields.
pub(super) const AGENT_ENTRIES: &[Setting] = &[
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
        Valid::PROBABILITY,
    ),
    entry(
        "agents.relay_targets",
        "Whether received targets are broadcast on again (gossip; off: once, by the detector)",
        Valid::Bool,
    ),
];

/// The `detection` settings, in the order of the fields.
pub(super) const DETECTION_ENTRIES: &[Setting] = &[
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
];
