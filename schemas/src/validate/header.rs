//! What a valid `/run` header and a valid `/world` say, as the rest of the file is checked
//! against them.

use super::rules::Ctx;
use super::{MAX_AGENTS, MAX_ITERATIONS_PER_EPOCH, MAX_WORLD_SIZE_VOXELS};
use crate::topic::topics;
use crate::violation::Violation;
use crate::{LOG_TIME_NANOS_PER_ITERATION, proto};

/// What a valid `/run` header says, as the rest of the file is checked against it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    /// Explorers (1..=[`MAX_AGENTS`]).
    pub agent_count: u32,
    /// World side in voxels (1..=[`MAX_WORLD_SIZE_VOXELS`]).
    pub world_size_voxels: u32,
    /// Configured iterations per epoch (1..=[`MAX_ITERATIONS_PER_EPOCH`]; an NE run's test
    /// simulation may have another length, given by its summary).
    pub iterations_per_epoch: u32,
    /// Frames were recorded every `frame_stride` iterations (>= 1).
    pub frame_stride: u32,
    /// How the explorers were controlled.
    pub method: proto::Method,
    /// What the recorder kept.
    pub record_level: proto::RecordLevel,
    /// Run seed.
    pub seed: u64,
}

impl Header {
    /// Checks `run` (the `/run` message with sequence `sequence`) and returns what it says.
    pub fn of(run: &proto::RunInfo, sequence: u32) -> Result<Self, Violation> {
        let c = Ctx::new(topics::RUN, sequence);
        let within = |field, value: u64, lo: u64, hi: u64, what: &str| {
            ensure!(
                c,
                (lo..=hi).contains(&value),
                field,
                "{value}; valid {lo}..={hi} {what}"
            );
            Ok(())
        };
        within(
            "agent_count",
            run.agent_count.into(),
            1,
            MAX_AGENTS.into(),
            "(explorers; MAX_AGENTS is this build's ceiling)",
        )?;
        within(
            "world_size_voxels",
            run.world_size_voxels.into(),
            1,
            MAX_WORLD_SIZE_VOXELS.into(),
            "(MAX_WORLD_SIZE_VOXELS is this build's ceiling)",
        )?;
        within(
            "iterations_per_epoch",
            run.iterations_per_epoch.into(),
            1,
            MAX_ITERATIONS_PER_EPOCH.into(),
            "(MAX_ITERATIONS_PER_EPOCH is this build's ceiling)",
        )?;
        within(
            "frame_stride",
            run.frame_stride.into(),
            1,
            MAX_ITERATIONS_PER_EPOCH.into(),
            "(iterations between frames)",
        )?;
        within(
            "structure",
            run.structure.into(),
            0,
            9,
            "(degree of structure)",
        )?;
        ensure!(
            c,
            run.log_time_nanos_per_iteration == LOG_TIME_NANOS_PER_ITERATION,
            "log_time_nanos_per_iteration",
            "{}; redrock logs use {LOG_TIME_NANOS_PER_ITERATION} (one iteration per simulated second)",
            run.log_time_nanos_per_iteration
        );
        let method = proto::Method::try_from(run.method)
            .ok()
            .filter(|&m| m != proto::Method::Unspecified)
            .ok_or_else(|| {
                c.bad(
                    "method",
                    format!(
                        "code {}; valid 1 (heuristic), 2 (conventional), 3 (cone), 4 (random search)",
                        run.method
                    ),
                )
            })?;
        let record_level = proto::RecordLevel::try_from(run.record_level)
            .ok()
            .filter(|&l| l != proto::RecordLevel::Unspecified)
            .ok_or_else(|| {
                c.bad(
                    "record_level",
                    format!(
                        "code {}; valid 1 (summary), 2 (events), 3 (frames)",
                        run.record_level
                    ),
                )
            })?;
        let types = run.agent_types.len();
        ensure!(
            c,
            types == 0 || types == run.agent_count as usize,
            "agent_types",
            "{types} values; agent_count is {}",
            run.agent_count
        );
        if let Some((agent, &code)) = run.agent_types.iter().enumerate().find(|&(_, &t)| {
            proto::AgentType::try_from(t).map_or(true, |t| t == proto::AgentType::Unspecified)
        }) {
            return Err(c.bad(
                "agent_types",
                format!("agent {agent} has type code {code}; valid 1..=4"),
            ));
        }
        Ok(Self {
            agent_count: run.agent_count,
            world_size_voxels: run.world_size_voxels,
            iterations_per_epoch: run.iterations_per_epoch,
            frame_stride: run.frame_stride,
            method,
            record_level,
            seed: run.seed,
        })
    }

    pub(super) fn agents(&self) -> usize {
        self.agent_count as usize
    }
}

/// What the validator keeps of a valid `/world`: which epoch it is and where its clock starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EpochFacts {
    /// Generation.
    pub generation: u32,
    /// Epoch within the generation.
    pub epoch: u32,
    /// The measured simulation.
    pub test: bool,
    /// First global iteration of the epoch (<= [`MAX_FIRST_GLOBAL_ITERATION`](super::MAX_FIRST_GLOBAL_ITERATION) once valid).
    pub first_global_iteration: u64,
    /// Iterations of the epoch, once its summary has been read.
    pub iterations: Option<u32>,
    /// Whether frames and events were recorded for the epoch (within the record level):
    /// its world lists its valued rocks.
    pub detail: bool,
    /// Valued rocks on the base (the world's `valued_rock_count`): the most RRVG the epoch
    /// can reach, its valued supply.
    pub valued_rocks: u32,
}

impl EpochFacts {
    /// The facts of `world` (a world that passed validation).
    #[must_use]
    pub fn of(world: &proto::World) -> Self {
        Self {
            generation: world.generation,
            epoch: world.epoch,
            test: world.test,
            first_global_iteration: world.first_global_iteration,
            iterations: None,
            detail: !world.valued_rocks_omitted,
            valued_rocks: world.valued_rock_count,
        }
    }

    pub(super) fn key(&self) -> (u32, u32, bool) {
        (self.generation, self.epoch, self.test)
    }

    /// `log_time` of iteration `iteration` of this epoch; `None` if it would overflow.
    #[must_use]
    pub fn log_time_nanos(&self, iteration: u32) -> Option<u64> {
        self.first_global_iteration
            .checked_add(iteration.into())?
            .checked_mul(LOG_TIME_NANOS_PER_ITERATION)
    }
}
