//! Experiment presets: how long evolution runs and how many runs per cell of the grid.
//! Agent count and world are never scaled down by a preset.

use redrock_schemas::config::Config;
use redrock_schemas::config::text::ConfigSource;

/// A named preset.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The whole grid in under a minute: for tests.
    Smoke,
    /// The whole grid, all structures, 5 runs each, evolution shortened to 10 epochs of 500
    /// iterations (a CONE neuron is tested once per generation): minutes on 2 cores.
    Quick,
    /// The paper's evaluation budget per generation (50 epochs of 1000 iterations: each CONE
    /// neuron tested 5 times, each conventional genotype 50 times) with fewer generations and
    /// 3 runs; meant for a slice of structures (e.g. `--structures 1,5,9`). The deployed team
    /// is tested on the run's test world every generation (learning curves).
    Medium,
    /// Every Table 1 and Table 6 value: 500 generations, 50 epochs of 1000 iterations, 20 runs.
    Paper,
}

impl Preset {
    /// The preset's name, as `--preset` takes it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Smoke => "smoke",
            Self::Quick => "quick",
            Self::Medium => "medium",
            Self::Paper => "paper",
        }
    }

    /// Sets the preset's evolution and simulation lengths in `cfg`.
    pub fn apply(self, cfg: &mut Config) {
        let e = &mut cfg.evolution;
        let (generations, epochs, epoch_iterations, test_iterations, checkpoint_every, test_every) =
            match self {
                Self::Smoke => (3, 10, 100, 500, 1, 1),
                Self::Quick => (QUICK_GENERATIONS, 10, QUICK_EPOCH_ITERATIONS, 2500, 5, 5),
                Self::Medium => (MEDIUM_GENERATIONS, 50, 1000, 2500, 5, 1),
                Self::Paper => (500, 50, 1000, 2500, 25, 10),
            };
        e.generations = generations;
        e.epochs = epochs;
        e.epoch_iterations = epoch_iterations;
        e.checkpoint_every = checkpoint_every;
        e.test_every = test_every;
        cfg.simulation.iterations = test_iterations;
    }

    /// Runs per (method, group, structure) cell.
    #[must_use]
    pub fn runs(self) -> u32 {
        match self {
            Self::Smoke => 1,
            Self::Quick => 5,
            Self::Medium => 3,
            Self::Paper => 20,
        }
    }
}

/// Generations of the `quick` preset (sized to fit 15 minutes on 2 cores; see BENCHMARKS.md).
pub const QUICK_GENERATIONS: u32 = 30;
/// Epoch length of the `quick` preset.
pub const QUICK_EPOCH_ITERATIONS: u32 = 500;
/// Generations of the `medium` preset, sized so that structures 1, 5 and 9 with 3 runs per
/// method take about an hour on 2 cores: 18 NE runs x 130 generations x 5.35 M agent-steps at
/// the 0.50 core-s per million measured on an idle machine (80 generations took 35 min 25 s;
/// BENCHMARKS.md, "The medium slice", has the time of the 130-generation slice).
pub const MEDIUM_GENERATIONS: u32 = 130;

/// The config of `source` with `preset` applied between the base (defaults or `--config`)
/// and the `--set` overrides: the most explicit setting wins.
///
/// # Errors
/// The file, a `--set` or the result is not a valid configuration.
pub fn load(
    source: &ConfigSource,
    preset: Option<Preset>,
) -> Result<Config, redrock_schemas::exit::UsageError> {
    source.load_with(|cfg| {
        if let Some(p) = preset {
            p.apply(cfg);
        }
    })
}
