//! The configuration as text: TOML files in and out, `--set key=value` overrides, a recorded
//! configuration read back as it ran, and [`ConfigSource`], a `--config` file with its
//! `--set` overrides, loaded and validated (the command lines' flags fill it in).

use std::path::{Path, PathBuf};

use super::settings::{all, keys};
use super::{Config, ConfigError};
use crate::exit::UsageError;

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

    pub(crate) fn from_toml_str(text: &str) -> Result<Self, String> {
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
            valid: keys().collect::<Vec<_>>().join(", "),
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
}

/// Gives a recorded configuration (a TOML table of sections) the value from before each
/// setting added since runs were first recorded ([`super::settings::Setting::before`]) it
/// lacks, so that reading it back with today's defaults for the rest gives the configuration
/// it ran with.
pub fn fill_added_settings(config: &mut toml::Table) {
    for setting in all() {
        let Some(before) = setting.before else {
            continue;
        };
        let (section, key) = setting.section_and_field();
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

/// A `--config` file and `--set` overrides (the default: neither), as `run`, `config` and
/// `experiment` take them; the flags themselves are the commands' (`redrock-sim`'s
/// `commands::ConfigFlags`).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ConfigSource {
    /// TOML file with parameters (missing fields take the defaults).
    pub config: Option<PathBuf>,
    /// `key=value` overrides, applied in order.
    pub set: Vec<String>,
}

impl ConfigSource {
    /// Loads, overrides and validates; every failure is a usage error.
    ///
    /// # Errors
    /// The file, a `--set` or the result is not a valid configuration.
    pub fn load(&self) -> Result<Config, UsageError> {
        self.load_with(|_| {})
    }

    /// The config with `between` applied between the base (defaults or `--config`) and the
    /// `--set` overrides (a preset, in the simulator), so that the most explicit setting wins.
    ///
    /// # Errors
    /// The file, a `--set` or the result is not a valid configuration.
    pub fn load_with(&self, between: impl FnOnce(&mut Config)) -> Result<Config, UsageError> {
        let mut cfg = match &self.config {
            Some(path) => Config::from_file(path).map_err(|e| UsageError(e.to_string()))?,
            None => Config::default(),
        };
        between(&mut cfg);
        for arg in &self.set {
            cfg.set(arg).map_err(|e| UsageError(e.to_string()))?;
        }
        cfg.validate().map_err(|e| UsageError(e.to_string()))?;
        Ok(cfg)
    }
}
