//! One module per subcommand.

pub mod config;
pub mod experiment;
pub mod groups;
pub mod resume;
pub mod run;
pub mod status;
pub mod verify;

use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressStyle};

use crate::config::Config;
use crate::error::UsageError;

/// `--config` and `--set`, shared by `run` and `config`.
#[derive(Debug, Clone, clap::Args)]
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
    pub fn load(&self) -> Result<Config, UsageError> {
        self.load_with_preset(None)
    }

    /// The config with `preset` applied between the base (defaults or `--config`) and the
    /// `--set` overrides: the most explicit setting wins.
    pub fn load_with_preset(
        &self,
        preset: Option<crate::presets::Preset>,
    ) -> Result<Config, UsageError> {
        let mut cfg = match &self.config {
            Some(path) => Config::from_file(path).map_err(|e| UsageError(e.to_string()))?,
            None => Config::default(),
        };
        if let Some(preset) = preset {
            preset.apply(&mut cfg);
        }
        for arg in &self.set {
            cfg.set(arg).map_err(|e| UsageError(e.to_string()))?;
        }
        cfg.validate().map_err(|e| UsageError(e.to_string()))?;
        Ok(cfg)
    }
}

/// A progress bar on stderr (hidden when stderr is not a terminal).
#[must_use]
pub fn progress_bar(total: u64, message: String) -> ProgressBar {
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template("{spinner} {msg} [{bar:40}] {percent}% ETA {eta}")
            .expect("static template")
            .progress_chars("=> "),
    );
    bar.set_message(message);
    bar
}

/// Parallel jobs: the requested number, or every core, and never more than there is work.
#[must_use]
pub fn jobs(requested: Option<u32>, work_items: usize) -> usize {
    requested
        .map_or_else(
            || std::thread::available_parallelism().map_or(1, std::num::NonZero::get),
            |j| j as usize,
        )
        .min(work_items.max(1))
}
