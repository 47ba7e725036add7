//! Validation of a configuration: every setting's range from its entry in
//! [`super::settings::all`], and the rules of the settings whose entry says
//! [`Valid::Rule`] (a list, or a tie to other settings). Errors name the setting and its valid
//! values.

use super::settings::{Setting, Valid, all};
use super::{Config, ConfigError, NEURAL_INITIAL, fov_index};
use crate::validate::MAX_AGENTS;

fn out_of_range(field: &'static str, value: impl std::fmt::Display, valid: String) -> ConfigError {
    ConfigError::OutOfRange {
        field,
        value: value.to_string(),
        valid,
    }
}

fn check(
    ok: bool,
    field: &'static str,
    value: impl std::fmt::Display,
    valid: &str,
) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(out_of_range(field, value, valid.to_owned()))
    }
}

/// A number's check against a range of the table.
fn check_number(s: &Setting, value: &toml::Value) -> Result<(), ConfigError> {
    let as_f64 = || match value {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(f) => Some(*f),
        _ => None,
    };
    let ok = match s.valid {
        Valid::Int(lo, hi) => value
            .as_integer()
            .and_then(|v| u64::try_from(v).ok())
            .is_some_and(|v| (lo..=hi).contains(&v)),
        Valid::AtLeast(lo) => value
            .as_integer()
            .and_then(|v| u64::try_from(v).ok())
            .is_some_and(|v| v >= lo),
        Valid::Real(lo, hi) => as_f64().is_some_and(|v| v.is_finite() && (lo..=hi).contains(&v)),
        Valid::Positive => as_f64().is_some_and(|v| v.is_finite() && v > 0.0),
        Valid::PositiveAtMost(hi) => as_f64().is_some_and(|v| v.is_finite() && v > 0.0 && v <= hi),
        Valid::NonNegative => as_f64().is_some_and(|v| v.is_finite() && v >= 0.0),
        // The field's type (serde) decides these.
        Valid::Bool | Valid::Options(_) | Valid::Any | Valid::Rule(_) => true,
    };
    if ok {
        Ok(())
    } else {
        // As the value reads in Rust (`1` for a float 1.0), the form the messages always had.
        let shown = as_f64().map_or_else(|| value.to_string(), |v| v.to_string());
        Err(out_of_range(s.key, shown, s.valid.describe()))
    }
}

impl Config {
    /// Checks every setting's range, in the table's order. Errors name the setting and its
    /// valid values.
    ///
    /// # Errors
    /// The first setting out of its range.
    ///
    /// # Panics
    /// If a setting's entry says it has a rule of its own and none is written here (a test
    /// of the defaults reaches every rule).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let doc: toml::Table = toml::from_str(&self.to_toml()).expect("own TOML parses");
        for s in all() {
            let (section, field) = s.section_and_field();
            let value = doc
                .get(section)
                .and_then(|t| t.get(field))
                .expect("every setting is a field (a test holds the table to the sections)");
            check_number(s, value)?;
            if let Valid::Rule(_) = s.valid {
                self.rule(s)?;
            }
        }
        Ok(())
    }

    /// The rule of a setting whose entry says [`Valid::Rule`].
    fn rule(&self, s: &Setting) -> Result<(), ConfigError> {
        let (w, a, e) = (&self.world, &self.agents, &self.evolution);
        let key = s.key;
        let valid = s.valid.describe();
        match key {
            "world.valued_rocks" => {
                let base = u64::from(w.size_voxels).pow(2);
                check(
                    u64::from(w.valued_rocks) <= base,
                    key,
                    w.valued_rocks,
                    &format!("0..={base} (the base's rock count)"),
                )
            }
            "world.structure_sigmas_voxels" => {
                check(
                    w.structure_sigmas_voxels.len() == 10,
                    key,
                    format!("{} entries", w.structure_sigmas_voxels.len()),
                    "exactly 10 entries (structures 0..9)",
                )?;
                check(
                    w.structure_sigmas_voxels
                        .iter()
                        .all(|s| s.is_finite() && *s >= 0.0),
                    key,
                    format!("{:?}", w.structure_sigmas_voxels),
                    "finite values >= 0 (0 = uniform)",
                )
            }
            "world.lander_voxels" => check(
                w.lander_voxels.iter().all(|&c| c < w.size_voxels),
                key,
                format!("{:?}", w.lander_voxels),
                &format!("each coordinate in 0..{}", w.size_voxels),
            ),
            "agents.explorers" => {
                let capacity = u64::from(w.size_voxels).pow(3) * u64::from(w.max_agents_per_voxel);
                check(
                    a.explorers >= 1
                        && u64::from(a.explorers) <= capacity.min(u64::from(MAX_AGENTS)),
                    key,
                    a.explorers,
                    &format!("1..={MAX_AGENTS} (and at most the world's voxel capacity)"),
                )
            }
            "agents.memory_targets" | "agents.memory_evaluations" => {
                let (n, what) = if key == "agents.memory_targets" {
                    (a.memory_targets, "the target memory of all explorers")
                } else {
                    (
                        a.memory_evaluations,
                        "the evaluation cells of all explorers, kept flat",
                    )
                };
                check((1..=4096).contains(&n), key, n, "1..=4096")?;
                check(
                    u64::from(a.explorers) * u64::from(n) <= 1 << 27,
                    key,
                    n,
                    &format!("at most 2^27 / agents.explorers ({what})"),
                )
            }
            "detection.pods" => check(
                self.detection.pods.iter().all(|p| (0.0..=1.0).contains(p)),
                key,
                format!("{:?}", self.detection.pods),
                "each in 0..=1",
            ),
            "heuristic.fov_voxels" => check(
                fov_index(self.heuristic_fov_voxels()).is_some(),
                key,
                self.heuristic.fov_voxels,
                &format!("one of 1, 9, 25, 49, or \"{NEURAL_INITIAL}\""),
            ),
            "heuristic.detector" | "heuristic.evaluator" | "heuristic.communicator" => {
                let h = &self.heuristic;
                let p = match key {
                    "heuristic.detector" => &h.detector,
                    "heuristic.evaluator" => &h.evaluator,
                    _ => &h.communicator,
                };
                let sum: f64 = p.iter().sum();
                check(
                    p.iter().all(|x| (0.0..=1.0).contains(x)) && (sum - 1.0).abs() < 1e-9,
                    key,
                    format!("{p:?}"),
                    &valid,
                )
            }
            "evolution.population" => check(
                (10..=100_000).contains(&e.population) && e.population.is_multiple_of(10),
                key,
                e.population,
                &valid,
            ),
            "evolution.elite_fraction" => check(
                e.elite_fraction > 0.0 && e.elite_fraction <= 1.0,
                key,
                e.elite_fraction,
                &valid,
            ),
            "evolution.initial_fov_voxels" => check(
                fov_index(e.initial_fov_voxels).is_some(),
                key,
                e.initial_fov_voxels,
                &valid,
            ),
            other => panic!("{other}: its entry names a rule and none is written"),
        }
    }
}
