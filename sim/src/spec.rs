//! One fully specified run: its method, group, structure, seed, configuration and record
//! level, validated, ready to execute (what `run`, `experiment` and `experiment status`
//! build from their arguments or from `experiment.toml`).

use std::num::NonZeroUsize;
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

/// What a run is, by name: the arguments of [`RunSpec::new`].
#[derive(Debug, Clone)]
pub struct Request<'a> {
    /// Control method.
    pub method: Method,
    /// Heuristic group type (required for a heuristic run).
    pub group: Option<&'a str>,
    /// Degree of structure 0..=9.
    pub structure: u32,
    /// Run seed.
    pub seed: u64,
    /// The configuration, validated.
    pub config: Config,
    /// What to record.
    pub record: RecordLevel,
    /// Record every N-th iteration's frame.
    pub frame_stride: u32,
    /// NE: record frames and events of every N-th generation (and the last); `None`: the
    /// first and the last.
    pub frame_generations: Option<u32>,
}

impl RunSpec {
    /// Builds and validates a run; a failure says which argument or setting is wrong.
    pub fn new(
        Request {
            method,
            group,
            structure,
            seed,
            config,
            record,
            frame_stride,
            frame_generations,
        }: Request<'_>,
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

    /// Runs it with its epochs on `threads` threads (NE; a heuristic run is one simulation
    /// and uses one; the output does not depend on it), reporting progress in
    /// agent-iterations.
    pub fn execute(
        &self,
        out: &Path,
        threads: NonZeroUsize,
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
            Self::Ne(n) => n.execute(out, None, threads, progress),
        }
    }
}
