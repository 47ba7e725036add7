//! One fully specified run: its method, group, structure, seed, configuration and record
//! level, validated, ready to execute (what `run`, `experiment` and `experiment status`
//! build from their arguments or from `experiment.toml`).

use std::path::Path;

use crate::groups::{group_names, group_type};
use crate::ne::{NeMethod, NeRun};
use crate::record::{HeuristicRun, RecordLevel, RunOutcome};
use redrock_schemas::config::Config;

/// A run that cannot be built: the message names the argument or setting and its valid
/// range (the command line reports it as a usage error, exit code 2).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct SpecError(pub String);

/// Control method.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Hand-made castes (Tables 3-5).
    Heuristic,
    /// Conventional neuro-evolution (section 3).
    Conventional,
    /// Collective neuro-evolution (sections 2, 5).
    Cone,
    /// Random search: conventional NE's budget and deployment rule, fresh random genotypes
    /// every generation (the baseline of what selection adds).
    #[value(name = "random-search")]
    #[serde(rename = "random-search")]
    RandomSearch,
}

impl Method {
    /// The method as file names, tables and `--methods` spell it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Heuristic => "heuristic",
            Self::Conventional => "conventional",
            Self::Cone => "cone",
            Self::RandomSearch => "random-search",
        }
    }

    /// Every method, in grid order.
    pub const ALL: [Self; 4] = [
        Self::Heuristic,
        Self::Conventional,
        Self::Cone,
        Self::RandomSearch,
    ];
}

/// One fully specified run, as `run` and `experiment` build it.
#[derive(Debug, Clone)]
pub enum RunSpec {
    /// A heuristic run.
    Heuristic(HeuristicRun),
    /// A neuro-evolution run.
    Ne(NeRun),
}

impl RunSpec {
    /// Builds and validates a run; a failure says which argument or setting is wrong.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        method: Method,
        group: Option<&str>,
        structure: u32,
        seed: u64,
        config: Config,
        record: RecordLevel,
        frame_stride: u32,
        frame_generations: Option<u32>,
    ) -> Result<Self, SpecError> {
        if structure > 9 {
            return Err(SpecError(format!(
                "--structure {structure}: out of range; valid: 0..=9"
            )));
        }
        let ne = |m| {
            let e = &config.evolution;
            let tests = u64::from(e.epochs) * u64::from(config.agents.explorers);
            if m != NeMethod::Cone && tests < u64::from(e.population) {
                return Err(SpecError(format!(
                    "evolution.population = {}: conventional NE and random search test agents.explorers = {} genotypes per epoch, so {} epochs test at most {tests}; every genotype must be tested (population <= epochs x explorers)",
                    e.population, config.agents.explorers, e.epochs
                )));
            }
            if m == NeMethod::Cone {
                let slot = config.evolution.population / crate::neural::HIDDEN as u32;
                if config.evolution.epochs < slot {
                    return Err(SpecError(format!(
                        "evolution.epochs = {}: CONE needs at least population / 10 = {slot} epochs so every neuron is tested",
                        config.evolution.epochs
                    )));
                }
            }
            Ok(Self::Ne(NeRun {
                config: config.clone(),
                method: m,
                structure,
                seed,
                record,
                frame_stride,
                frame_generations,
                threads: 1,
            }))
        };
        match method {
            Method::Heuristic => {
                let name = group.unwrap_or_default();
                let Some(group) = group_type(name) else {
                    return Err(SpecError(format!(
                        "--group {name}: unknown group type; valid: {}",
                        group_names()
                    )));
                };
                Ok(Self::Heuristic(HeuristicRun {
                    config,
                    group,
                    structure,
                    seed,
                    record,
                    frame_stride,
                }))
            }
            Method::Conventional => ne(NeMethod::Conventional),
            Method::Cone => ne(NeMethod::Cone),
            Method::RandomSearch => ne(NeMethod::RandomSearch),
        }
    }

    /// The same run with its epochs on `threads` threads (NE; a heuristic run is one
    /// simulation and uses one). The output does not depend on it.
    #[must_use]
    pub fn with_threads(self, threads: usize) -> Self {
        match self {
            Self::Ne(mut n) => {
                n.threads = threads.max(1);
                Self::Ne(n)
            }
            h @ Self::Heuristic(_) => h,
        }
    }

    /// Total agent-iterations (for progress).
    #[must_use]
    pub fn total_work(&self) -> u64 {
        match self {
            Self::Heuristic(h) => {
                u64::from(h.config.agents.explorers) * u64::from(h.config.simulation.iterations)
            }
            Self::Ne(n) => n.total_work(),
        }
    }

    /// Runs it, reporting progress in agent-iterations.
    pub fn execute(
        &self,
        out: &Path,
        progress: &mut dyn FnMut(u64, u64),
    ) -> Result<RunOutcome, redrock_schemas::WriteError> {
        // From scratch: no earlier segments (a resumed run's, at this path before).
        crate::sidecar::earlier::clear(out);
        match self {
            Self::Heuristic(h) => {
                let n = u64::from(h.config.agents.explorers);
                let total = self.total_work();
                h.execute(out, |i| progress(n * u64::from(i), total))
            }
            Self::Ne(n) => n.execute(out, None, progress),
        }
    }
}
