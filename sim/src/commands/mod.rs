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
use redrock_schemas::config::text::ConfigSource;

pub use crate::experiment::runner::jobs;

/// `--config` and `--set`, shared by `run`, `config` and `experiment` (the default: neither).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ConfigFlags {
    /// TOML file with parameters (missing fields take the paper's defaults).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Override one field, e.g. `--set agents.comm_range_voxels=50` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

impl ConfigFlags {
    /// The file and the overrides, for the library to load.
    #[must_use]
    pub fn source(&self) -> ConfigSource {
        ConfigSource {
            config: self.config.clone(),
            set: self.set.clone(),
        }
    }
}

/// `--threads`: a thread count of at least 1.
///
/// # Errors
/// Not a whole number of at least 1.
pub fn parse_threads(text: &str) -> Result<std::num::NonZeroUsize, String> {
    text.parse()
        .map_err(|_| format!("{text:?}: expected a thread count of at least 1"))
}

/// The one line `run` prints, for a run and a resumed one.
pub fn print_outcome(
    outcome: &crate::record::RunOutcome,
    started: std::time::Instant,
) -> std::io::Result<()> {
    redrock_schemas::outln!(
        "{} rrvg={} iterations={} wall={:.3}s",
        outcome.path.display(),
        outcome.rrvg,
        outcome.iterations,
        started.elapsed().as_secs_f64()
    )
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
