//! Experiment presets: how long evolution runs and how many runs per cell of the grid.
//! Agent count and world are never scaled down by a preset.

use crate::config::Config;

/// A named preset.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The whole grid in under a minute: for tests.
    Smoke,
    /// The whole grid, all structures, 5 runs each, evolution shortened: ~15 minutes on 2 cores.
    Quick,
    /// Every Table 1 and Table 6 value: 500 generations, 50 epochs of 1000 iterations, 20 runs.
    Paper,
}

impl Preset {
    /// Sets the preset's evolution and simulation lengths in `cfg`.
    pub fn apply(self, cfg: &mut Config) {
        let e = &mut cfg.evolution;
        let (generations, epochs, epoch_iterations, test_iterations, checkpoint_every) = match self
        {
            Self::Smoke => (3, 10, 100, 500, 1),
            Self::Quick => (QUICK_GENERATIONS, 10, QUICK_EPOCH_ITERATIONS, 2500, 5),
            Self::Paper => (500, 50, 1000, 2500, 25),
        };
        e.generations = generations;
        e.epochs = epochs;
        e.epoch_iterations = epoch_iterations;
        e.checkpoint_every = checkpoint_every;
        cfg.simulation.iterations = test_iterations;
    }

    /// Runs per (method, group, structure) cell.
    #[must_use]
    pub fn runs(self) -> u32 {
        match self {
            Self::Smoke => 1,
            Self::Quick => 5,
            Self::Paper => 20,
        }
    }
}

/// Generations of the `quick` preset (sized to fit 15 minutes on 2 cores; see BENCHMARKS.md).
pub const QUICK_GENERATIONS: u32 = 30;
/// Epoch length of the `quick` preset.
pub const QUICK_EPOCH_ITERATIONS: u32 = 500;
