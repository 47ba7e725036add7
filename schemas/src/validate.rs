//! The one validation step every reader of a run applies before it uses a message: each
//! message is checked against the run's own `/run` header and the `/world` of its epoch.
//!
//! A log is data from outside. Every value that sizes an allocation, indexes an array, or
//! enters arithmetic is checked here first, so the tools downstream (analysis, replay,
//! resume) work only on messages that agree with the header and with each other:
//!
//! - per-agent arrays hold exactly `agent_count` values, and agent ids are below it;
//! - coordinates lie inside the world, and `/run` and `/world` agree on its size;
//! - iterations lie inside their epoch and agree with the simulated clock (`log_time`);
//! - per-agent activity counts sum to the epoch's iterations;
//! - enum codes, fields of view, energies and the neuro-evolution records are what the schema
//!   says they are;
//! - the header itself stays below documented ceilings ([`MAX_AGENTS`],
//!   [`MAX_WORLD_SIZE_VOXELS`], [`MAX_ITERATIONS_PER_EPOCH`]).
//!
//! A message that breaks a rule is a log integrity error: it is left out, the violation is
//! recorded once per kind (topic and field) with the first message's sequence number, and the
//! reading goes on over the valid messages ([`Integrity`]; tools exit with code 3). A `/run`
//! header that breaks a rule leaves nothing to check the rest against: that is fatal
//! ([`Verdict::Fatal`], [`crate::ReadError::BadHeader`]).
//!
//! ```
//! use redrock_schemas::{proto, validate::{Validator, Verdict}, LogMessage, Record, SCHEMA_VERSION};
//!
//! let run = proto::RunInfo {
//!     schema_version: Some(SCHEMA_VERSION),
//!     method: proto::Method::Heuristic as i32,
//!     record_level: proto::RecordLevel::Frames as i32,
//!     frame_stride: 1,
//!     agent_count: 4294967295,
//!     world_size_voxels: 200,
//!     iterations_per_epoch: 100,
//!     log_time_nanos_per_iteration: redrock_schemas::LOG_TIME_NANOS_PER_ITERATION,
//!     ..Default::default()
//! };
//! let msg = LogMessage { log_time_nanos: 0, sequence: 0, record: Record::Run(run) };
//! let Verdict::Fatal(v) = Validator::new().check(&msg) else { panic!("accepted") };
//! assert_eq!(v.field, "agent_count");
//! assert!(v.to_string().contains("1..=1000000"), "{v}");
//! ```

use std::path::Path;

use crate::{
    LOG_TIME_NANOS_PER_ITERATION, LogMessage, ReadError, Record, RunReader, proto, topics,
};

/// Most explorers a run may have: the simulator's own limit (`agents.explorers`). A header
/// above it is refused before anything is allocated for its agents.
pub const MAX_AGENTS: u32 = 1_000_000;

/// Largest world side in voxels: the simulator's own limit (`world.size_voxels`).
pub const MAX_WORLD_SIZE_VOXELS: u32 = 4096;

/// Most iterations one epoch may have: the simulator's own limit (`simulation.iterations`,
/// `evolution.epoch_iterations`).
pub const MAX_ITERATIONS_PER_EPOCH: u32 = 10_000_000;

/// The fields of view an explorer can have, in voxels (`Frame.fov_voxels`).
pub const FOV_VOXELS: [u32; 4] = [1, 9, 25, 49];

/// Largest global iteration a world may start at: log times (nanoseconds) of a whole epoch
/// after it still fit in `u64`, so no reader's clock arithmetic can overflow.
pub const MAX_FIRST_GLOBAL_ITERATION: u64 =
    u64::MAX / LOG_TIME_NANOS_PER_ITERATION - MAX_ITERATIONS_PER_EPOCH as u64;

/// A per-agent repeated field: its name and how many values a message holds.
struct PerAgent<M> {
    name: &'static str,
    len: fn(&M) -> usize,
}

macro_rules! per_agent {
    ($($field:ident),* $(,)?) => {
        &[$(PerAgent { name: stringify!($field), len: |m| m.$field.len() }),*]
    };
}

/// The per-agent fields of `/epochs` (index = agent id): each holds `agent_count` values.
/// A new per-agent field of `EpochSummary` is one more name here; a test over the compiled
/// schema fails until it is listed.
const EPOCH_PER_AGENT: &[PerAgent<proto::EpochSummary>] = per_agent![
    iterations_detect,
    iterations_evaluate,
    iterations_move,
    iterations_communicate,
    iterations_recharge,
    iterations_idle,
    energy_final_units,
    credit,
    rocks_detected,
    rocks_evaluated,
    rocks_delivered,
    rocks_rejected,
    recharges,
    fov_final_voxels,
];

/// Per-agent fields of `/epochs` added in schema 1.2 (`model.discovery`): empty in a file
/// written before them, else `agent_count` values.
const EPOCH_PER_AGENT_SINCE_1_2: &[PerAgent<proto::EpochSummary>] =
    per_agent![auto_communications, iterations_evaluate_committed];

/// The per-agent fields of `/frames`: each holds `agent_count` values. A new per-agent field
/// of `Frame` is one more name here (the same test keeps the list complete).
const FRAME_PER_AGENT: &[PerAgent<proto::Frame>] = per_agent![
    x_voxels,
    y_voxels,
    z_voxels,
    activity,
    energy_deciunits,
    fov_voxels,
];

/// One broken rule: which message, which field, and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{topic} message {sequence}, field {field}: {problem}")]
pub struct Violation {
    /// Topic of the message.
    pub topic: &'static str,
    /// Its MCAP sequence number.
    pub sequence: u32,
    /// The field (protobuf name; `log_time` for the MCAP envelope).
    pub field: &'static str,
    /// What is wrong, with the valid range.
    pub problem: String,
}

/// Violations of one kind (topic and field): the first one and how many messages had it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ViolationKind {
    /// The first message found with this problem.
    pub first: Violation,
    /// Messages left out for it.
    pub messages: u64,
}

/// What the validation left out of a file, one entry per kind of violation.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Integrity {
    kinds: Vec<ViolationKind>,
}

impl Integrity {
    /// True when no message was left out.
    #[must_use]
    pub fn is_clean(&self) -> bool {
        self.kinds.is_empty()
    }

    /// The kinds of violation, in the order they were first met.
    #[must_use]
    pub fn kinds(&self) -> &[ViolationKind] {
        &self.kinds
    }

    /// Messages left out, of every kind.
    #[must_use]
    pub fn messages_left_out(&self) -> u64 {
        self.kinds.iter().map(|k| k.messages).sum()
    }

    /// Records one left-out message.
    pub fn record(&mut self, v: Violation) {
        self.add(v, 1);
    }

    fn add(&mut self, v: Violation, messages: u64) {
        match self
            .kinds
            .iter_mut()
            .find(|k| k.first.topic == v.topic && k.first.field == v.field)
        {
            Some(k) => k.messages = k.messages.saturating_add(messages),
            None => self.kinds.push(ViolationKind { first: v, messages }),
        }
    }

    /// Adds the violations of another pass over the same file.
    pub fn extend(&mut self, other: &Integrity) {
        for k in &other.kinds {
            self.add(k.first.clone(), k.messages);
        }
    }

    /// One warning per kind of violation, naming the file, the first message and field, and
    /// how many messages were left out for it.
    #[must_use]
    pub fn warnings(&self, path: &Path) -> Vec<String> {
        self.kinds
            .iter()
            .map(|k| {
                let topic = k.first.topic;
                let more = match k.messages {
                    1 => format!("that {topic} message was left out"),
                    n => format!(
                        "{n} {topic} messages with a bad {} were left out",
                        k.first.field
                    ),
                };
                format!("log integrity: {}: {}; {more}", path.display(), k.first)
            })
            .collect()
    }
}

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
            ensure((lo..=hi).contains(&value), || {
                c.bad(field, format!("{value}; valid {lo}..={hi} {what}"))
            })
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
        ensure(
            run.log_time_nanos_per_iteration == LOG_TIME_NANOS_PER_ITERATION,
            || {
                c.bad(
                    "log_time_nanos_per_iteration",
                    format!(
                        "{}; redrock logs use {LOG_TIME_NANOS_PER_ITERATION} (one iteration per simulated second)",
                        run.log_time_nanos_per_iteration
                    ),
                )
            },
        )?;
        let method = proto::Method::try_from(run.method)
            .ok()
            .filter(|&m| m != proto::Method::Unspecified)
            .ok_or_else(|| {
                c.bad(
                    "method",
                    format!(
                        "code {}; valid 1 (heuristic), 2 (conventional), 3 (cone)",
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
        ensure(types == 0 || types == run.agent_count as usize, || {
            c.bad(
                "agent_types",
                format!("{types} values; agent_count is {}", run.agent_count),
            )
        })?;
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

    fn agents(&self) -> usize {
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
    /// First global iteration of the epoch (<= [`MAX_FIRST_GLOBAL_ITERATION`] once valid).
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

    fn key(&self) -> (u32, u32, bool) {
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

/// The epoch being read: its world and what its messages said so far.
#[derive(Debug, Clone, Copy)]
struct EpochState {
    facts: EpochFacts,
    summarized: bool,
    last_frame: Option<u32>,
    last_event: Option<u32>,
}

/// What the validator says of one message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Verdict {
    /// Use it.
    Valid,
    /// It breaks a rule: it was recorded in the [`Integrity`] report; leave it out.
    LeftOut,
    /// The `/run` header breaks a rule: nothing else can be checked.
    Fatal(Violation),
}

/// Checks the messages of one file, fed in file order (see the module docs).
#[derive(Debug, Clone, Default)]
pub struct Validator {
    header: Option<Header>,
    epoch: Option<EpochState>,
    /// Global iteration the next world may start at, at the earliest.
    clock_end: u64,
    last_generation: Option<u32>,
    integrity: Integrity,
}

/// `Ok` when `ok`, else the violation `bad` builds.
fn ensure(ok: bool, bad: impl FnOnce() -> Violation) -> Result<(), Violation> {
    if ok { Ok(()) } else { Err(bad()) }
}

/// The message being checked, for naming violations.
struct Ctx {
    topic: &'static str,
    sequence: u32,
}

impl Ctx {
    fn new(topic: &'static str, sequence: u32) -> Self {
        Self { topic, sequence }
    }

    fn bad(&self, field: &'static str, problem: impl Into<String>) -> Violation {
        Violation {
            topic: self.topic,
            sequence: self.sequence,
            field,
            problem: problem.into(),
        }
    }

    /// Every per-agent field of `fields` holds `n` values.
    fn per_agent<M>(&self, m: &M, fields: &[PerAgent<M>], n: usize) -> Result<(), Violation> {
        for f in fields {
            let len = (f.len)(m);
            ensure(len == n, || {
                self.bad(
                    f.name,
                    format!("{len} values; one per agent: /run agent_count is {n}"),
                )
            })?;
        }
        Ok(())
    }

    /// The first agent whose value fails `ok`, as a violation of `field`.
    fn each<T: Copy + std::fmt::Debug>(
        &self,
        field: &'static str,
        values: &[T],
        ok: impl Fn(T) -> bool,
        valid: impl FnOnce() -> String,
    ) -> Result<(), Violation> {
        match values.iter().position(|&v| !ok(v)) {
            None => Ok(()),
            Some(agent) => Err(self.bad(
                field,
                format!("agent {agent} has {:?}; valid {}", values[agent], valid()),
            )),
        }
    }

    /// `value` (an agent id in `field`) is below `agents`.
    fn agent(&self, field: &'static str, value: u32, agents: u32) -> Result<(), Violation> {
        ensure(value < agents, || {
            self.bad(
                field,
                format!("agent {value}; valid 0..{agents} (/run agent_count)"),
            )
        })
    }

    /// `log_time` of the message is `expected` (the simulated clock).
    fn clock(&self, log_time: u64, expected: Option<u64>, what: &str) -> Result<(), Violation> {
        ensure(expected == Some(log_time), || {
            self.bad(
                "log_time",
                match expected {
                    Some(e) => format!("{log_time} ns; {what} is at {e} ns on the simulated clock"),
                    None => format!("{log_time} ns; {what} is past the end of the clock"),
                },
            )
        })
    }
}

fn finite_nonnegative(x: f64) -> bool {
    x.is_finite() && x >= 0.0
}

impl Validator {
    /// A validator for a whole file, read from its start: `/run` comes first.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// A validator for one epoch's messages read on their own (e.g. its frames and events,
    /// through a log-time range), with the header and world read before.
    #[must_use]
    pub fn for_epoch(header: Header, epoch: EpochFacts) -> Self {
        Self {
            header: Some(header),
            epoch: Some(EpochState {
                facts: epoch,
                summarized: false,
                last_frame: None,
                last_event: None,
            }),
            clock_end: epoch.first_global_iteration,
            ..Self::default()
        }
    }

    /// The header, once a valid `/run` was read (or given).
    #[must_use]
    pub fn header(&self) -> Option<&Header> {
        self.header.as_ref()
    }

    /// What was left out so far.
    #[must_use]
    pub fn integrity(&self) -> &Integrity {
        &self.integrity
    }

    /// What was left out.
    #[must_use]
    pub fn into_integrity(self) -> Integrity {
        self.integrity
    }

    /// Checks one message; a message that breaks a rule is recorded and left out.
    pub fn check(&mut self, msg: &LogMessage) -> Verdict {
        let c = Ctx::new(msg.topic(), msg.sequence);
        let result = match (&msg.record, self.header) {
            (Record::Run(run), None) => match Header::of(run, msg.sequence) {
                Ok(h) => {
                    self.header = Some(h);
                    Ok(())
                }
                Err(v) => return Verdict::Fatal(v),
            },
            (Record::Run(_), Some(_)) => Err(c.bad("(record)", "a second /run header")),
            (_, None) => Err(c.bad("(record)", "comes before the /run header")),
            (Record::World(w), Some(h)) => self.world(&c, &h, w, msg.log_time_nanos),
            (Record::Frame(f), Some(h)) => self.frame(&c, &h, f, msg.log_time_nanos),
            (Record::Event(e), Some(h)) => self.event(&c, &h, e, msg.log_time_nanos),
            (Record::Epoch(e), Some(h)) => self.summary(&c, &h, e, msg.log_time_nanos),
            (Record::Generation(g), Some(h)) => self.generation(&c, &h, g),
            (Record::Checkpoint(k), Some(h)) => self.checkpoint(&c, &h, k),
        };
        match result {
            Ok(()) => Verdict::Valid,
            Err(v) => {
                self.integrity.record(v);
                Verdict::LeftOut
            }
        }
    }

    fn world(
        &mut self,
        c: &Ctx,
        h: &Header,
        w: &proto::World,
        log_time: u64,
    ) -> Result<(), Violation> {
        let size = w.size_voxels;
        ensure(size == h.world_size_voxels, || {
            c.bad(
                "size_voxels",
                format!("{size}; /run world_size_voxels is {}", h.world_size_voxels),
            )
        })?;
        for (field, v) in [
            ("lander_x_voxels", w.lander_x_voxels),
            ("lander_y_voxels", w.lander_y_voxels),
            ("lander_z_voxels", w.lander_z_voxels),
        ] {
            ensure(v < size, || {
                c.bad(field, format!("{v}; the world is 0..{size}"))
            })?;
        }
        let base = u64::from(size) * u64::from(size);
        ensure(u64::from(w.rock_count) == base, || {
            c.bad(
                "rock_count",
                format!("{}; one rock per base voxel: {base}", w.rock_count),
            )
        })?;
        ensure(w.valued_rock_count <= w.rock_count, || {
            c.bad(
                "valued_rock_count",
                format!("{}; valid 0..={}", w.valued_rock_count, w.rock_count),
            )
        })?;
        let cells = &w.valued_rock_cells;
        if w.valued_rocks_omitted {
            ensure(cells.is_empty(), || {
                c.bad(
                    "valued_rock_cells",
                    format!("{} cells, but valued_rocks_omitted is set", cells.len()),
                )
            })?;
        } else {
            ensure(cells.len() == w.valued_rock_count as usize, || {
                c.bad(
                    "valued_rock_cells",
                    format!(
                        "{} cells; valued_rock_count is {}",
                        cells.len(),
                        w.valued_rock_count
                    ),
                )
            })?;
            if let Some(i) = cells.windows(2).position(|p| p[0] >= p[1]) {
                return Err(c.bad(
                    "valued_rock_cells",
                    format!(
                        "cell {} follows {}; cells are distinct and ascending",
                        cells[i + 1],
                        cells[i]
                    ),
                ));
            }
            if let Some(&last) = cells.last() {
                ensure(u64::from(last) < base, || {
                    c.bad(
                        "valued_rock_cells",
                        format!(
                            "cell {last} (x {}, y {}); base cells are 0..{base} (x + y * {size})",
                            last % size,
                            last / size
                        ),
                    )
                })?;
            }
        }
        let inside = |v: f64| v.is_finite() && (0.0..=f64::from(size)).contains(&v);
        if let Some((k, bad)) = w.centroids.iter().enumerate().find(|(_, p)| {
            !inside(p.x_voxels) || !inside(p.y_voxels) || !finite_nonnegative(p.sigma_voxels)
        }) {
            return Err(c.bad(
                "centroids",
                format!(
                    "centroid {k} at ({}, {}) sigma {}; valid: inside 0..={size}, sigma finite >= 0",
                    bad.x_voxels, bad.y_voxels, bad.sigma_voxels
                ),
            ));
        }
        let first = w.first_global_iteration;
        ensure(first <= MAX_FIRST_GLOBAL_ITERATION, || {
            c.bad(
                "first_global_iteration",
                format!(
                    "{first}; valid 0..={MAX_FIRST_GLOBAL_ITERATION} (log times in nanoseconds must fit 64 bits)"
                ),
            )
        })?;
        ensure(first >= self.clock_end, || {
            c.bad(
                "first_global_iteration",
                format!(
                    "{first}; the epochs before end at global iteration {}, and the clock never goes back",
                    self.clock_end
                ),
            )
        })?;
        let facts = EpochFacts::of(w);
        c.clock(
            log_time,
            facts.log_time_nanos(0),
            "the world's first iteration",
        )?;
        self.clock_end = first;
        self.epoch = Some(EpochState {
            facts,
            summarized: false,
            last_frame: None,
            last_event: None,
        });
        Ok(())
    }

    /// The epoch a frame, event or summary with this key belongs to: the current world's.
    fn current(&self, c: &Ctx, key: (u32, u32, bool)) -> Result<EpochState, Violation> {
        let (generation, epoch, test) = key;
        let name = || format!("generation {generation} epoch {epoch} (test {test})");
        let Some(state) = self.epoch else {
            return Err(c.bad("epoch", format!("{} has no /world before it", name())));
        };
        ensure(state.facts.key() == key, || {
            let f = state.facts;
            c.bad(
                "epoch",
                format!(
                    "{}, but the current /world is generation {} epoch {} (test {})",
                    name(),
                    f.generation,
                    f.epoch,
                    f.test
                ),
            )
        })?;
        ensure(!state.summarized, || {
            c.bad(
                "epoch",
                format!("{} comes after its /epochs summary", name()),
            )
        })?;
        Ok(state)
    }

    /// `iteration` lies inside the epoch (as far as it is known).
    fn iteration(c: &Ctx, s: &EpochState, iteration: u32) -> Result<(), Violation> {
        let end = s.facts.iterations.unwrap_or(MAX_ITERATIONS_PER_EPOCH);
        ensure(iteration < end, || {
            c.bad(
                "iteration",
                format!(
                    "{iteration}; the epoch has iterations 0..{end}{}",
                    if s.facts.iterations.is_none() {
                        " at most (MAX_ITERATIONS_PER_EPOCH)"
                    } else {
                        ""
                    }
                ),
            )
        })
    }

    fn frame(
        &mut self,
        c: &Ctx,
        h: &Header,
        f: &proto::Frame,
        log_time: u64,
    ) -> Result<(), Violation> {
        let mut s = self.current(c, (f.generation, f.epoch, f.test))?;
        let it = f.iteration;
        Self::iteration(c, &s, it)?;
        ensure(it.is_multiple_of(h.frame_stride), || {
            c.bad(
                "iteration",
                format!(
                    "{it}; frames are recorded every {} iterations (/run frame_stride)",
                    h.frame_stride
                ),
            )
        })?;
        if let Some(last) = s.last_frame {
            ensure(it > last, || {
                c.bad(
                    "iteration",
                    format!("{it} follows a frame of iteration {last}; frames advance"),
                )
            })?;
        }
        c.clock(
            log_time,
            s.facts.log_time_nanos(it),
            &format!("iteration {it}"),
        )?;
        c.per_agent(f, FRAME_PER_AGENT, h.agents())?;
        let size = h.world_size_voxels;
        for (field, values) in [
            ("x_voxels", &f.x_voxels),
            ("y_voxels", &f.y_voxels),
            ("z_voxels", &f.z_voxels),
        ] {
            c.each(
                field,
                values,
                |v| v < size,
                || format!("0..{size} (the world)"),
            )?;
        }
        c.each(
            "activity",
            &f.activity,
            |a| crate::roles::activity::slot(a).is_some(),
            || "0..=5 (the Activity enum)".to_owned(),
        )?;
        c.each(
            "fov_voxels",
            &f.fov_voxels,
            |v| FOV_VOXELS.contains(&v),
            || format!("{FOV_VOXELS:?}"),
        )?;
        s.last_frame = Some(it);
        self.advance(s, it);
        Ok(())
    }

    /// Keeps `s` as the current epoch, whose clock has reached `iteration`.
    fn advance(&mut self, s: EpochState, iteration: u32) {
        let end = s.facts.first_global_iteration + u64::from(iteration) + 1;
        self.clock_end = self.clock_end.max(end);
        self.epoch = Some(s);
    }

    fn event(
        &mut self,
        c: &Ctx,
        h: &Header,
        e: &proto::Event,
        log_time: u64,
    ) -> Result<(), Violation> {
        let mut s = self.current(c, (e.generation, e.epoch, e.test))?;
        let it = e.iteration;
        Self::iteration(c, &s, it)?;
        if let Some(last) = s.last_event {
            ensure(it >= last, || {
                c.bad(
                    "iteration",
                    format!("{it} follows an event of iteration {last}; events advance"),
                )
            })?;
        }
        c.clock(
            log_time,
            s.facts.log_time_nanos(it),
            &format!("iteration {it}"),
        )?;
        let kind = proto::EventKind::try_from(e.kind)
            .ok()
            .filter(|&k| k != proto::EventKind::Unspecified)
            .ok_or_else(|| {
                c.bad(
                    "kind",
                    format!("code {}; valid 1..=5 (the EventKind enum)", e.kind),
                )
            })?;
        let n = h.agent_count;
        c.agent("agent", e.agent, n)?;
        if matches!(
            kind,
            proto::EventKind::Evaluation | proto::EventKind::Delivery
        ) {
            let size = h.world_size_voxels;
            for (field, v) in [
                ("rock_x_voxels", e.rock_x_voxels),
                ("rock_y_voxels", e.rock_y_voxels),
            ] {
                ensure(v < size, || {
                    c.bad(field, format!("{v}; the world's base is 0..{size}"))
                })?;
            }
            c.agent("detector", e.detector, n)?;
            c.agent("evaluator", e.evaluator, n)?;
            if let Some(&relay) = e.relays.iter().find(|&&r| r >= n) {
                c.agent("relays", relay, n)?;
            }
        }
        for (field, v) in [
            ("energy_units", e.energy_units),
            ("energy_reward_units", e.energy_reward_units),
        ] {
            ensure(finite_nonnegative(v), || {
                c.bad(field, format!("{v}; valid: finite, >= 0"))
            })?;
        }
        s.last_event = Some(it);
        self.advance(s, it);
        Ok(())
    }

    fn summary(
        &mut self,
        c: &Ctx,
        h: &Header,
        e: &proto::EpochSummary,
        log_time: u64,
    ) -> Result<(), Violation> {
        let mut s = self.current(c, (e.generation, e.epoch, e.test))?;
        let its = e.iterations;
        ensure((1..=MAX_ITERATIONS_PER_EPOCH).contains(&its), || {
            c.bad(
                "iterations",
                format!("{its}; valid 1..={MAX_ITERATIONS_PER_EPOCH} (MAX_ITERATIONS_PER_EPOCH)"),
            )
        })?;
        if let Some(known) = s.facts.iterations {
            ensure(its == known, || {
                c.bad(
                    "iterations",
                    format!("{its}; this epoch was read before with {known}"),
                )
            })?;
        }
        let seen = s.last_frame.max(s.last_event);
        if let Some(last) = seen {
            ensure(last < its, || {
                c.bad(
                    "iterations",
                    format!("{its}; the epoch's frames or events reach iteration {last}"),
                )
            })?;
        }
        c.clock(
            log_time,
            s.facts.log_time_nanos(its - 1),
            "the epoch's last iteration",
        )?;
        c.per_agent(e, EPOCH_PER_AGENT, h.agents())?;
        for f in EPOCH_PER_AGENT_SINCE_1_2 {
            let len = (f.len)(e);
            ensure(len == 0 || len == h.agents(), || {
                c.bad(
                    f.name,
                    format!(
                        "{len} values; one per agent (/run agent_count is {}), or none in a file before schema 1.2",
                        h.agents()
                    ),
                )
            })?;
        }
        if !e.iterations_evaluate_committed.is_empty() {
            let committed = &e.iterations_evaluate_committed;
            if let Some(a) = (0..h.agents()).find(|&a| committed[a] > e.iterations_evaluate[a]) {
                return Err(c.bad(
                    "iterations_evaluate_committed",
                    format!(
                        "agent {a} has {}; valid 0..={} (its iterations_evaluate)",
                        committed[a], e.iterations_evaluate[a]
                    ),
                ));
            }
        }
        // At most one automatic send per iteration.
        c.each(
            "auto_communications",
            &e.auto_communications,
            |v| v <= its,
            || format!("0..={its} (the epoch's iterations)"),
        )?;
        for agent in 0..h.agents() {
            let counts = crate::roles::iterations_of(e, agent);
            let sum: u64 = counts.iter().map(|&x| u64::from(x)).sum();
            ensure(sum == u64::from(its), || {
                c.bad(
                    "iterations_detect..iterations_idle",
                    format!(
                        "agent {agent}'s activity counts {counts:?} sum to {sum}; the epoch has {its} iterations"
                    ),
                )
            })?;
        }
        c.each(
            "fov_final_voxels",
            &e.fov_final_voxels,
            |v| FOV_VOXELS.contains(&v),
            || format!("{FOV_VOXELS:?}"),
        )?;
        c.each(
            "energy_final_units",
            &e.energy_final_units,
            finite_nonnegative,
            || "finite, >= 0".to_owned(),
        )?;
        c.each("credit", &e.credit, f64::is_finite, || "finite".to_owned())?;
        ensure(finite_nonnegative(e.lander_energy_given_units), || {
            c.bad(
                "lander_energy_given_units",
                format!("{}; valid: finite, >= 0", e.lander_energy_given_units),
            )
        })?;
        s.facts.iterations = Some(its);
        s.summarized = true;
        self.clock_end = self
            .clock_end
            .max(s.facts.first_global_iteration + u64::from(its));
        self.epoch = Some(s);
        Ok(())
    }

    fn generation(
        &mut self,
        c: &Ctx,
        h: &Header,
        g: &proto::GenerationSummary,
    ) -> Result<(), Violation> {
        ensure(
            g.method == h.method as i32 && h.method != proto::Method::Heuristic,
            || {
                c.bad(
                    "method",
                    format!(
                        "code {}; /run says {} (generations are neuro-evolution records)",
                        g.method,
                        h.method.as_str_name()
                    ),
                )
            },
        )?;
        if let Some(last) = self.last_generation {
            ensure(g.generation > last, || {
                c.bad(
                    "generation",
                    format!("{} follows generation {last}", g.generation),
                )
            })?;
        }
        if let Some(s) = self.epoch {
            ensure(s.summarized && s.facts.generation == g.generation, || {
                c.bad(
                    "generation",
                    format!(
                        "{}; a generation record follows its deployed epoch's summary (the last epoch read is generation {}, {})",
                        g.generation,
                        s.facts.generation,
                        if s.summarized { "finished" } else { "unfinished" }
                    ),
                )
            })?;
        }
        let n = h.agents();
        let subpopulations = if h.method == proto::Method::Cone {
            n
        } else {
            0
        };
        for (field, len) in [
            (
                "subpopulation_fitness_mean",
                g.subpopulation_fitness_mean.len(),
            ),
            (
                "subpopulation_fitness_max",
                g.subpopulation_fitness_max.len(),
            ),
        ] {
            ensure(len == subpopulations, || {
                c.bad(
                    field,
                    format!(
                        "{len} values; {} has {subpopulations} sub-populations",
                        h.method.as_str_name()
                    ),
                )
            })?;
        }
        let fov = &g.deployed_fov_counts;
        ensure(fov.len() == FOV_VOXELS.len(), || {
            c.bad(
                "deployed_fov_counts",
                format!("{} values; one per FOV {FOV_VOXELS:?}", fov.len()),
            )
        })?;
        let agents = u64::from(h.agent_count);
        let fov_sum: u64 = fov.iter().map(|&x| u64::from(x)).sum();
        ensure(fov_sum <= agents, || {
            c.bad(
                "deployed_fov_counts",
                format!("{fov:?} sum to {fov_sum}; the team has {agents} agents"),
            )
        })?;
        let roles = [
            g.deployed_detectors,
            g.deployed_evaluators,
            g.deployed_communicators,
            g.deployed_unspecialized,
            g.deployed_inactive,
        ];
        let role_sum: u64 = roles.iter().map(|&x| u64::from(x)).sum();
        ensure(role_sum == agents, || {
            c.bad(
                "deployed_detectors..deployed_inactive",
                format!("{roles:?} sum to {role_sum}; the team has {agents} agents"),
            )
        })?;
        // Schema 1.2: none in an older file; one per sub-population (CONE) or one.
        let expressed = &g.expressed_input_genes;
        let units = if h.method == proto::Method::Cone {
            n
        } else {
            1
        };
        ensure(expressed.is_empty() || expressed.len() == units, || {
            c.bad(
                "expressed_input_genes",
                format!(
                    "{} values; {} has {units} (or none in a file before schema 1.2)",
                    expressed.len(),
                    h.method.as_str_name()
                ),
            )
        })?;
        let genes = FOV_VOXELS.map(|f| 5 + f);
        if let Some(bad) = expressed.iter().find(|&&x| !genes.contains(&x)) {
            return Err(c.bad(
                "expressed_input_genes",
                format!("{bad}; valid {genes:?} (5 + a field of view)"),
            ));
        }
        if let Some(t) = g.test_rrvg {
            let rocks = u64::from(h.world_size_voxels).pow(2);
            ensure(u64::from(t) <= rocks, || {
                c.bad(
                    "test_rrvg",
                    format!("{t}; valid 0..={rocks} (the rocks of the world)"),
                )
            })?;
        }
        ensure(finite_nonnegative(g.lifetime_rrvg_mean), || {
            c.bad(
                "lifetime_rrvg_mean",
                format!("{}; valid: finite, >= 0", g.lifetime_rrvg_mean),
            )
        })?;
        self.last_generation = Some(g.generation);
        Ok(())
    }

    fn checkpoint(&mut self, c: &Ctx, h: &Header, k: &proto::Checkpoint) -> Result<(), Violation> {
        ensure(k.method == h.method as i32, || {
            c.bad(
                "method",
                format!("code {}; /run says {}", k.method, h.method.as_str_name()),
            )
        })?;
        ensure(k.seed == h.seed, || {
            c.bad("seed", format!("{}; /run says {}", k.seed, h.seed))
        })?;
        ensure(k.shape.len() == 3, || {
            c.bad(
                "shape",
                format!("{:?}; three dimensions (see the schema)", k.shape),
            )
        })?;
        let product = k
            .shape
            .iter()
            .try_fold(1usize, |p, &d| p.checked_mul(d as usize));
        ensure(product == Some(k.genes.len()), || {
            c.bad(
                "shape",
                format!("{:?} does not hold the {} genes", k.shape, k.genes.len()),
            )
        })?;
        if h.method == proto::Method::Cone {
            ensure(k.shape[0] == h.agent_count, || {
                c.bad(
                    "shape",
                    format!(
                        "{:?}; CONE has one sub-population per agent ({})",
                        k.shape, h.agent_count
                    ),
                )
            })?;
        }
        let team = h
            .agents()
            .checked_mul(k.hidden_neurons as usize)
            .and_then(|x| x.checked_mul(k.genes_per_neuron as usize));
        ensure(
            k.team_genes.is_empty() || Some(k.team_genes.len()) == team,
            || {
                c.bad(
                    "team_genes",
                    format!(
                        "{} genes; agents x hidden_neurons x genes_per_neuron is {}",
                        k.team_genes.len(),
                        team.map_or_else(|| "past 64 bits".to_owned(), |t| t.to_string())
                    ),
                )
            },
        )?;
        for (field, genes) in [("genes", &k.genes), ("team_genes", &k.team_genes)] {
            if let Some(i) = genes.iter().position(|g| !g.is_finite()) {
                return Err(c.bad(field, format!("gene {i} is {}; genes are finite", genes[i])));
            }
        }
        if let Some(s) = self.epoch
            && s.summarized
        {
            ensure(k.next_global_iteration == self.clock_end, || {
                c.bad(
                    "next_global_iteration",
                    format!(
                        "{}; the epochs before end at global iteration {}",
                        k.next_global_iteration, self.clock_end
                    ),
                )
            })?;
        }
        Ok(())
    }
}

/// A [`RunReader`] whose messages pass the [`Validator`] before they are yielded: messages
/// that break a rule are left out (see [`ValidatedReader::integrity`]), and a `/run` header
/// that breaks one ends the stream with [`ReadError::BadHeader`].
pub struct ValidatedReader {
    reader: RunReader,
    validator: Validator,
    done: bool,
}

impl ValidatedReader {
    /// Validates the messages of `reader` with `validator`.
    #[must_use]
    pub fn new(reader: RunReader, validator: Validator) -> Self {
        Self {
            reader,
            validator,
            done: false,
        }
    }

    /// What was left out so far.
    #[must_use]
    pub fn integrity(&self) -> &Integrity {
        self.validator.integrity()
    }

    /// The validator (its header, once read).
    #[must_use]
    pub fn validator(&self) -> &Validator {
        &self.validator
    }

    /// The validator, with what it left out.
    #[must_use]
    pub fn into_validator(self) -> Validator {
        self.validator
    }

    /// The underlying reader.
    #[must_use]
    pub fn reader(&self) -> &RunReader {
        &self.reader
    }
}

impl Iterator for ValidatedReader {
    type Item = Result<LogMessage, ReadError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        loop {
            match self.reader.next()? {
                Ok(msg) => match self.validator.check(&msg) {
                    Verdict::Valid => return Some(Ok(msg)),
                    Verdict::LeftOut => {}
                    Verdict::Fatal(violation) => {
                        self.done = true;
                        return Some(Err(ReadError::BadHeader {
                            path: self.reader.path().to_path_buf(),
                            violation,
                        }));
                    }
                },
                Err(e) => return Some(Err(e)),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SCHEMA_VERSION;

    const N: u32 = 3;

    fn run() -> proto::RunInfo {
        proto::RunInfo {
            schema_version: Some(SCHEMA_VERSION),
            method: proto::Method::Heuristic as i32,
            record_level: proto::RecordLevel::Frames as i32,
            frame_stride: 1,
            agent_count: N,
            world_size_voxels: 10,
            iterations_per_epoch: 4,
            log_time_nanos_per_iteration: LOG_TIME_NANOS_PER_ITERATION,
            ..Default::default()
        }
    }

    fn world(first: u64) -> proto::World {
        proto::World {
            test: true,
            size_voxels: 10,
            lander_x_voxels: 5,
            lander_y_voxels: 5,
            rock_count: 100,
            valued_rock_cells: vec![3, 17, 99],
            valued_rock_count: 3,
            first_global_iteration: first,
            ..Default::default()
        }
    }

    fn frame(iteration: u32) -> proto::Frame {
        proto::Frame {
            test: true,
            iteration,
            x_voxels: vec![0, 9, 5],
            y_voxels: vec![1, 2, 3],
            z_voxels: vec![9, 0, 0],
            activity: vec![0, 3, 5],
            energy_deciunits: vec![10, 20, 30],
            fov_voxels: vec![1, 9, 49],
            rrvg: 0,
            ..Default::default()
        }
    }

    fn summary() -> proto::EpochSummary {
        let n = N as usize;
        proto::EpochSummary {
            test: true,
            iterations: 4,
            iterations_detect: vec![4, 0, 1],
            iterations_evaluate: vec![0, 0, 1],
            iterations_move: vec![0, 0, 1],
            iterations_communicate: vec![0, 4, 0],
            iterations_recharge: vec![0, 0, 1],
            iterations_idle: vec![0, 0, 0],
            energy_final_units: vec![1.0; n],
            credit: vec![0.5; n],
            rocks_detected: vec![0; n],
            rocks_evaluated: vec![0; n],
            rocks_delivered: vec![0; n],
            rocks_rejected: vec![0; n],
            recharges: vec![0; n],
            fov_final_voxels: vec![9; n],
            ..Default::default()
        }
    }

    fn msg(at: u64, sequence: u32, record: Record) -> LogMessage {
        LogMessage {
            log_time_nanos: at * LOG_TIME_NANOS_PER_ITERATION,
            sequence,
            record,
        }
    }

    /// A valid epoch starting at global iteration 10: world, 4 frames, summary.
    fn epoch() -> Vec<LogMessage> {
        let mut v = vec![
            msg(0, 0, Record::Run(run())),
            msg(10, 1, Record::World(world(10))),
        ];
        for i in 0..4u32 {
            v.push(msg(10 + u64::from(i), 2 + i, Record::Frame(frame(i))));
        }
        v.push(msg(13, 6, Record::Epoch(summary())));
        v
    }

    fn verdicts(messages: &[LogMessage]) -> (Vec<Verdict>, Integrity) {
        let mut v = Validator::new();
        let out = messages.iter().map(|m| v.check(m)).collect();
        (out, v.into_integrity())
    }

    /// The first violation of `messages` (a left-out world also leaves its epoch out).
    fn violation(messages: &[LogMessage]) -> Violation {
        let (_, integrity) = verdicts(messages);
        let kinds = integrity.kinds();
        assert!(!kinds.is_empty(), "accepted");
        if kinds[0].first.topic != topics::WORLD {
            assert_eq!(kinds.len(), 1, "{integrity:#?}");
        }
        kinds[0].first.clone()
    }

    fn with(
        mut messages: Vec<LogMessage>,
        i: usize,
        f: impl FnOnce(&mut Record),
    ) -> Vec<LogMessage> {
        f(&mut messages[i].record);
        messages
    }

    #[test]
    fn a_valid_epoch_passes() {
        let (v, integrity) = verdicts(&epoch());
        assert!(v.iter().all(|v| *v == Verdict::Valid), "{v:?}");
        assert!(integrity.is_clean());
    }

    #[test]
    fn header_ceilings_are_fatal_and_name_the_field() {
        for (field, f) in [
            (
                "agent_count",
                (|r| r.agent_count = u32::MAX) as fn(&mut proto::RunInfo),
            ),
            ("agent_count", |r| r.agent_count = 0),
            ("world_size_voxels", |r| {
                r.world_size_voxels = MAX_WORLD_SIZE_VOXELS + 1;
            }),
            ("iterations_per_epoch", |r| {
                r.iterations_per_epoch = u32::MAX;
            }),
            ("frame_stride", |r| r.frame_stride = 0),
            ("log_time_nanos_per_iteration", |r| {
                r.log_time_nanos_per_iteration = 0;
            }),
            ("method", |r| r.method = 9),
            ("record_level", |r| r.record_level = 0),
            ("agent_types", |r| r.agent_types = vec![1; 2]),
            ("agent_types", |r| r.agent_types = vec![1, 1, 7]),
            ("structure", |r| r.structure = 10),
        ] {
            let mut r = run();
            f(&mut r);
            match Validator::new().check(&msg(0, 0, Record::Run(r))) {
                Verdict::Fatal(v) => assert_eq!(v.field, field, "{v}"),
                other => panic!("{field}: {other:?}"),
            }
        }
        // At the ceiling is fine.
        let mut r = run();
        r.agent_count = MAX_AGENTS;
        r.agent_types = vec![1; MAX_AGENTS as usize];
        assert_eq!(
            Validator::new().check(&msg(0, 0, Record::Run(r))),
            Verdict::Valid
        );
    }

    #[test]
    fn each_hostile_field_is_left_out_and_named() {
        type Edit = fn(&mut Record);
        let cases: [(usize, &str, Edit); 22] = [
            (1, "size_voxels", |r| {
                if let Record::World(w) = r {
                    w.size_voxels = 11;
                }
            }),
            (1, "valued_rock_cells", |r| {
                if let Record::World(w) = r {
                    w.valued_rock_cells[2] = 100;
                }
            }),
            (1, "valued_rock_cells", |r| {
                if let Record::World(w) = r {
                    w.valued_rock_cells[1] = 3;
                }
            }),
            (1, "lander_x_voxels", |r| {
                if let Record::World(w) = r {
                    w.lander_x_voxels = u32::MAX;
                }
            }),
            (1, "rock_count", |r| {
                if let Record::World(w) = r {
                    w.rock_count = 7;
                }
            }),
            (1, "first_global_iteration", |r| {
                if let Record::World(w) = r {
                    w.first_global_iteration = u64::MAX;
                }
            }),
            (1, "centroids", |r| {
                if let Record::World(w) = r {
                    w.centroids = vec![proto::Centroid {
                        x_voxels: f64::NAN,
                        ..Default::default()
                    }];
                }
            }),
            (3, "x_voxels", |r| {
                if let Record::Frame(f) = r {
                    f.x_voxels[1] = u32::MAX;
                }
            }),
            (3, "z_voxels", |r| {
                if let Record::Frame(f) = r {
                    f.z_voxels[0] = 10;
                }
            }),
            (3, "x_voxels", |r| {
                if let Record::Frame(f) = r {
                    f.x_voxels.clear();
                }
            }),
            (3, "fov_voxels", |r| {
                if let Record::Frame(f) = r {
                    f.fov_voxels.pop();
                }
            }),
            (3, "iteration", |r| {
                if let Record::Frame(f) = r {
                    f.iteration = u32::MAX;
                }
            }),
            (3, "activity", |r| {
                if let Record::Frame(f) = r {
                    f.activity[2] = 6;
                }
            }),
            (3, "activity", |r| {
                if let Record::Frame(f) = r {
                    f.activity[2] = -1;
                }
            }),
            (3, "fov_voxels", |r| {
                if let Record::Frame(f) = r {
                    f.fov_voxels[0] = 4;
                }
            }),
            (3, "epoch", |r| {
                if let Record::Frame(f) = r {
                    f.generation = 7;
                }
            }),
            (6, "iterations_detect", |r| {
                if let Record::Epoch(e) = r {
                    e.iterations_detect.pop();
                }
            }),
            (6, "rocks_rejected", |r| {
                if let Record::Epoch(e) = r {
                    e.rocks_rejected.push(0);
                }
            }),
            (6, "iterations_detect..iterations_idle", |r| {
                if let Record::Epoch(e) = r {
                    e.iterations_move[1] = 1;
                }
            }),
            (6, "iterations", |r| {
                if let Record::Epoch(e) = r {
                    e.iterations = u32::MAX;
                }
            }),
            (6, "energy_final_units", |r| {
                if let Record::Epoch(e) = r {
                    e.energy_final_units[0] = f64::NAN;
                }
            }),
            (6, "fov_final_voxels", |r| {
                if let Record::Epoch(e) = r {
                    e.fov_final_voxels[2] = 0;
                }
            }),
        ];
        for (i, field, edit) in cases {
            let v = violation(&with(epoch(), i, edit));
            assert_eq!(v.field, field, "{v}");
            assert_eq!(v.sequence, u32::try_from(i).unwrap(), "{v}");
        }
    }

    #[test]
    fn frames_and_events_follow_the_clock() {
        // A frame logged at another time than its iteration's.
        let mut m = epoch();
        m[3].log_time_nanos += 1;
        assert_eq!(violation(&m).field, "log_time");
        // A frame off the stride.
        let mut m = epoch();
        if let Record::Run(r) = &mut m[0].record {
            r.frame_stride = 2;
        }
        let (verdicts, integrity) = verdicts(&m);
        assert_eq!(
            verdicts[3],
            Verdict::LeftOut,
            "iteration 1 is off a stride of 2"
        );
        assert_eq!(verdicts[4], Verdict::Valid);
        assert_eq!(integrity.kinds()[0].first.field, "iteration");
        // A repeated frame.
        let mut m = epoch();
        m.insert(4, m[3].clone());
        assert_eq!(violation(&m).field, "iteration");
        // A world before the previous epoch's end.
        let mut m = epoch();
        m.push(msg(12, 7, Record::World(world(12))));
        assert_eq!(violation(&m).field, "first_global_iteration");
        // A summary shorter than its frames.
        let m = with(epoch(), 6, |r| {
            if let Record::Epoch(e) = r {
                e.iterations = 3;
            }
        });
        assert_eq!(violation(&m).field, "iterations");
    }

    #[test]
    fn events_name_agents_and_rocks() {
        let event = |f: fn(&mut proto::Event)| {
            let mut e = proto::Event {
                test: true,
                iteration: 2,
                kind: proto::EventKind::Delivery as i32,
                agent: 1,
                rock_x_voxels: 7,
                rock_y_voxels: 1,
                rock_value: 1,
                detector: 0,
                evaluator: 2,
                relays: vec![0, 2],
                ..Default::default()
            };
            f(&mut e);
            let mut m = epoch();
            m.insert(4, msg(12, 9, Record::Event(e)));
            let (_, integrity) = verdicts(&m);
            integrity.kinds().first().map(|k| k.first.field)
        };
        assert_eq!(event(|_| {}), None);
        assert_eq!(event(|e| e.agent = u32::MAX), Some("agent"));
        assert_eq!(event(|e| e.rock_x_voxels = u32::MAX), Some("rock_x_voxels"));
        assert_eq!(event(|e| e.rock_y_voxels = 10), Some("rock_y_voxels"));
        assert_eq!(event(|e| e.relays = vec![3]), Some("relays"));
        assert_eq!(event(|e| e.detector = N), Some("detector"));
        assert_eq!(event(|e| e.kind = 0), Some("kind"));
        assert_eq!(
            event(|e| e.energy_units = f64::INFINITY),
            Some("energy_units")
        );
        assert_eq!(event(|e| e.iteration = 3), Some("log_time"));
        // A recharge carries no rock: its rock fields are not read.
        assert_eq!(
            event(|e| {
                e.kind = proto::EventKind::Recharge as i32;
                e.rock_x_voxels = u32::MAX;
            }),
            None
        );
    }

    #[test]
    fn a_left_out_world_takes_its_epoch_with_it_and_warns_once_per_kind() {
        let m = with(epoch(), 1, |r| {
            if let Record::World(w) = r {
                w.size_voxels = 12;
            }
        });
        let (verdicts, integrity) = verdicts(&m);
        assert_eq!(verdicts[0], Verdict::Valid);
        assert!(verdicts[1..].iter().all(|v| *v == Verdict::LeftOut));
        let kinds: Vec<(&str, &str, u64)> = integrity
            .kinds()
            .iter()
            .map(|k| (k.first.topic, k.first.field, k.messages))
            .collect();
        assert_eq!(
            kinds,
            [
                ("/world", "size_voxels", 1),
                ("/frames", "epoch", 4),
                ("/epochs", "epoch", 1)
            ]
        );
        let warnings = integrity.warnings(Path::new("run.mcap"));
        assert_eq!(warnings.len(), 3);
        assert!(
            warnings[1].contains("run.mcap: /frames message 2, field epoch")
                && warnings[1].contains("4 /frames messages"),
            "{}",
            warnings[1]
        );
    }

    #[test]
    fn messages_before_or_after_the_header_are_left_out() {
        let mut m = epoch();
        m.swap(0, 1);
        assert_eq!(verdicts(&m).0[0], Verdict::LeftOut);
        let mut m = epoch();
        m.push(msg(0, 8, Record::Run(run())));
        assert_eq!(violation(&m).field, "(record)");
    }

    #[test]
    fn a_seeded_validator_checks_one_epochs_frames() {
        let header = Header::of(&run(), 0).unwrap();
        let mut facts = EpochFacts::of(&world(10));
        facts.iterations = Some(3);
        let mut v = Validator::for_epoch(header, facts);
        assert_eq!(v.check(&epoch()[2]), Verdict::Valid);
        // Iteration 3 is past the summary's 3 iterations.
        assert_eq!(v.check(&epoch()[5]), Verdict::LeftOut);
        assert_eq!(v.integrity().kinds()[0].first.field, "iteration");
    }

    /// Field names of the repeated fields of `message` in the compiled schema.
    fn repeated_fields(message: &str) -> Vec<String> {
        use prost::Message as _;
        #[derive(Clone, PartialEq, prost::Message)]
        struct FileDescriptorSet {
            #[prost(message, repeated, tag = "1")]
            file: Vec<FileDescriptorProto>,
        }
        #[derive(Clone, PartialEq, prost::Message)]
        struct FileDescriptorProto {
            #[prost(message, repeated, tag = "4")]
            message_type: Vec<DescriptorProto>,
        }
        #[derive(Clone, PartialEq, prost::Message)]
        struct DescriptorProto {
            #[prost(string, optional, tag = "1")]
            name: Option<String>,
            #[prost(message, repeated, tag = "2")]
            field: Vec<FieldDescriptorProto>,
        }
        #[derive(Clone, PartialEq, prost::Message)]
        struct FieldDescriptorProto {
            #[prost(string, optional, tag = "1")]
            name: Option<String>,
            #[prost(int32, optional, tag = "4")]
            label: Option<i32>,
        }
        const LABEL_REPEATED: i32 = 3;
        let set = FileDescriptorSet::decode(crate::FILE_DESCRIPTOR_SET).unwrap();
        let found: Vec<&DescriptorProto> = set
            .file
            .iter()
            .flat_map(|f| &f.message_type)
            .filter(|m| m.name.as_deref() == Some(message))
            .collect();
        assert_eq!(found.len(), 1, "{message} in the schema");
        found[0]
            .field
            .iter()
            .filter(|f| f.label == Some(LABEL_REPEATED))
            .filter_map(|f| f.name.clone())
            .collect()
    }

    #[test]
    fn every_per_agent_field_of_the_schema_is_validated() {
        // The schema says: per-agent repeated fields are indexed by agent id. Every repeated
        // field of EpochSummary and Frame is one; a new one must join the lists above.
        for (message, listed) in [
            (
                "EpochSummary",
                EPOCH_PER_AGENT
                    .iter()
                    .chain(EPOCH_PER_AGENT_SINCE_1_2)
                    .map(|f| f.name)
                    .collect::<Vec<_>>(),
            ),
            ("Frame", FRAME_PER_AGENT.iter().map(|f| f.name).collect()),
        ] {
            let schema = repeated_fields(message);
            for field in &schema {
                assert!(
                    listed.contains(&field.as_str()),
                    "{message}.{field} is a per-agent field of the schema: add `{field}` to the \
                     per_agent! list of {message} in schemas/src/validate.rs"
                );
            }
            assert_eq!(
                schema.len(),
                listed.len(),
                "{message}: {listed:?} vs {schema:?}"
            );
        }
    }
}
