//! How a run's configuration differs from the defaults.
//!
//! The defaults are the configuration's own (`redrock_schemas::config`, the one definition
//! the simulator runs with): `redrock-sim config` with no options prints the same text.

use std::collections::BTreeMap;
use std::sync::LazyLock;

use redrock_schemas::config::Config;
use redrock_schemas::config::settings;

/// The default configuration, as TOML (what `redrock-sim config` prints).
pub static DEFAULTS_TOML: LazyLock<String> = LazyLock::new(|| Config::default().to_toml());

/// One setting whose value differs from its default.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Difference {
    /// Dotted key, e.g. `evolution.generations`.
    pub key: String,
    /// Value in this run's configuration (`None`: the run does not set it, an older build).
    pub value: Option<String>,
    /// The default (`None`: the setting is not in the defaults, a newer build).
    pub default: Option<String>,
}

/// Errors of [`differences`].
#[derive(Debug, thiserror::Error)]
pub enum ConfigDiffError {
    /// A configuration text is not TOML.
    #[error("{which} configuration is not valid TOML: {source}")]
    Parse {
        /// `run` or `default`.
        which: &'static str,
        /// The TOML error.
        source: toml::de::Error,
    },
}

fn flatten(prefix: &str, value: &toml::Value, out: &mut BTreeMap<String, String>) {
    match value {
        toml::Value::Table(table) => {
            for (k, v) in table {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, v, out);
            }
        }
        other => {
            out.insert(prefix.to_owned(), other.to_string());
        }
    }
}

fn parse(which: &'static str, text: &str) -> Result<BTreeMap<String, String>, ConfigDiffError> {
    let value: toml::Value =
        toml::from_str(text).map_err(|source| ConfigDiffError::Parse { which, source })?;
    let mut out = BTreeMap::new();
    flatten("", &value, &mut out);
    Ok(out)
}

/// A recorded configuration's settings: those an older build did not record get the value
/// it ran with (each setting's `before`). Only in sections the configuration has, as every
/// recorded one has them all; a partial configuration stays as written.
fn parse_recorded(text: &str) -> Result<BTreeMap<String, String>, ConfigDiffError> {
    let value: toml::Value = toml::from_str(text).map_err(|source| ConfigDiffError::Parse {
        which: "run",
        source,
    })?;
    let mut out = BTreeMap::new();
    flatten("", &value, &mut out);
    for (setting, before) in settings::all().filter_map(|s| Some((s, s.before?))) {
        let (section, key) = setting.section_and_field();
        if value.get(section).is_some_and(toml::Value::is_table) {
            out.entry(format!("{section}.{key}"))
                .or_insert_with(|| before.to_owned());
        }
    }
    Ok(out)
}

/// Every setting of a recorded configuration as `section.key` -> value text, with the
/// settings an older build did not record at the value it ran with.
pub fn settings(config_toml: &str) -> Result<BTreeMap<String, String>, ConfigDiffError> {
    parse_recorded(config_toml)
}

/// Every setting of `config_toml` that differs from [`DEFAULTS_TOML`], by key.
pub fn differences(config_toml: &str) -> Result<Vec<Difference>, ConfigDiffError> {
    differences_from(config_toml, &DEFAULTS_TOML)
}

/// Every setting of `config_toml` that differs from `defaults_toml`, by key.
pub fn differences_from(
    config_toml: &str,
    defaults_toml: &str,
) -> Result<Vec<Difference>, ConfigDiffError> {
    let run = parse_recorded(config_toml)?;
    let defaults = parse("default", defaults_toml)?;
    let mut keys: Vec<&String> = run.keys().chain(defaults.keys()).collect();
    keys.sort();
    keys.dedup();
    Ok(keys
        .into_iter()
        .filter(|k| run.get(*k) != defaults.get(*k))
        .map(|k| Difference {
            key: k.clone(),
            value: run.get(k).cloned(),
            default: defaults.get(k).cloned(),
        })
        .collect())
}

/// The string setting `section.key` of a configuration (`None`: not recorded, or not TOML).
#[must_use]
pub fn setting(config_toml: &str, section: &str, key: &str) -> Option<String> {
    let value: toml::Value = toml::from_str(config_toml).ok()?;
    Some(value.get(section)?.get(key)?.as_str()?.to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_do_not_differ_from_themselves() {
        assert!(differences(&DEFAULTS_TOML).unwrap().is_empty());
        assert_eq!(
            setting(&DEFAULTS_TOML, "credit", "mode").as_deref(),
            Some("chain")
        );
        assert_eq!(
            setting(&DEFAULTS_TOML, "model", "discovery").as_deref(),
            Some("activities"),
            "calibrated (2)"
        );
        assert_eq!(setting("[model]\n", "model", "discovery"), None);
    }

    #[test]
    fn an_older_builds_config_reads_as_it_ran() {
        // Written before world.structure_sigma_scale and model.discovery existed: it ran the
        // structure table as written (scale 1) and the split reading.
        let old = "[world]\nvalued_rocks = 10000\n[model]\n";
        let s = settings(old).unwrap();
        assert_eq!(s["world.structure_sigma_scale"], "1.0");
        assert_eq!(s["model.discovery"], "\"activities\"");
        let d = differences_from(
            old,
            "[world]\nvalued_rocks = 10000\nstructure_sigma_scale = 0.5\n",
        )
        .unwrap();
        assert!(d.iter().any(|d| d.key == "world.structure_sigma_scale"
            && d.value.as_deref() == Some("1.0")
            && d.default.as_deref() == Some("0.5")));
        // A recorded value is kept, and a configuration without the section gains nothing.
        let new = settings("[world]\nstructure_sigma_scale = 0.5\n").unwrap();
        assert_eq!(new["world.structure_sigma_scale"], "0.5");
        assert!(!new.contains_key("model.discovery"));
    }

    #[test]
    fn changed_added_and_missing_keys() {
        // The settings added since runs were first recorded are filled in the run's
        // [evolution] at their values before; the defaults here have them at those values.
        let defaults = "[evolution]\ngenerations = 500\nepochs = 50\nmotor_outputs = \"raw\"\n\
                        cone_selection = \"slot\"\nmutation_distribution = \"cauchy\"\n\
                        burst = \"off\"\nburst_stagnation_generations = 20\n\
                        burst_cauchy_scale = 0.3\n[credit]\nmode = \"chain\"\n";
        let run = "[evolution]\ngenerations = 30\n[credit]\nmode = \"chain\"\n[new]\nx = [1, 2]\n";
        let d = differences_from(run, defaults).unwrap();
        assert_eq!(
            d,
            vec![
                Difference {
                    key: "evolution.epochs".into(),
                    value: None,
                    default: Some("50".into()),
                },
                Difference {
                    key: "evolution.generations".into(),
                    value: Some("30".into()),
                    default: Some("500".into()),
                },
                Difference {
                    key: "new.x".into(),
                    value: Some("[1, 2]".into()),
                    default: None,
                },
            ]
        );
    }

    #[test]
    fn bad_toml_is_an_error_naming_which() {
        let err = differences("[[[").unwrap_err();
        assert!(err.to_string().starts_with("run configuration"), "{err}");
    }
}
