//! `[model]`: the readings of the paper's task that change the model itself.

use serde::{Deserialize, Serialize};

use super::settings::{Setting, Valid, added};

/// Readings of the paper's task that change the model itself.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelConfig {
    /// `algorithm` (default) or `activities`.
    pub discovery: Discovery,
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

/// The `model` settings, in the order of the fields.
pub(super) const ENTRIES: &[Setting] = &[added(
    "model.discovery",
    "The reading of the red rock discovery algorithm (section 8.2; docs/model.md)",
    Valid::Options(&["algorithm", "activities"]),
    "\"activities\"",
)];
