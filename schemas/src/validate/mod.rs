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
//! `header.rs` holds what a valid `/run` and `/world` say ([`Header`], [`EpochFacts`]),
//! `rules.rs` the checks of every topic, `integrity.rs` what was left out ([`Integrity`]).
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

use crate::reader::{LogMessage, ReadError, RunReader, RunSource};
use crate::topic::{Record, TopicSet};
use crate::{LOG_TIME_NANOS_PER_ITERATION, proto};

/// Returns, from the enclosing function, the violation of `$field` in the message `$ctx`
/// names unless `$ok` holds; the problem (`format!` arguments) is built only when it fails.
macro_rules! ensure {
    ($ctx:expr, $ok:expr, $field:expr, $($problem:tt)+) => {
        if !$ok {
            return Err($ctx.bad($field, format!($($problem)+)));
        }
    };
}

mod header;
mod integrity;
mod rules;
mod small;
#[cfg(test)]
mod tests;

pub use crate::violation::Violation;
pub use header::{EpochFacts, Header};
pub use integrity::{Integrity, ViolationKind};
pub use small::{ScannedEpoch, SmallTopics};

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

/// The non-visual inputs of a neural controller (SI0..SI4): a genotype at FOV f expresses
/// this many plus f input weights (`/generations`' `expressed_input_genes`), and the
/// simulator's networks have them first.
pub const NON_VISUAL_INPUTS: u32 = 5;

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

/// Per-agent fields of `/epochs` that only neuro-evolution's lifetime epochs fill (schema
/// 1.4): empty elsewhere and in older files, else `agent_count` values.
const EPOCH_PER_AGENT_LIFETIME: &[PerAgent<proto::EpochSummary>] = per_agent![genotypes];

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

/// A [`RunReader`] whose messages pass the [`Validator`] before they are yielded: messages
/// that break a rule are left out (see [`ValidatedReader::integrity`]), and a `/run` header
/// that breaks one ends the stream with [`ReadError::BadHeader`].
pub struct ValidatedReader {
    reader: RunReader,
    validator: Validator,
    done: bool,
}

impl RunReader {
    /// Validates the messages before they are yielded (see [`crate::validate`]). Written
    /// here, beside the validation it wraps the reader in, so that the reader names nothing
    /// of the validation.
    #[must_use]
    pub fn validated(self, validator: Validator) -> ValidatedReader {
        ValidatedReader::new(self, validator)
    }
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

/// What [`ValidatedReader::scan`] keeps besides the messages it hands on.
#[derive(Debug)]
pub struct Scan {
    /// The valid `/run` and the header the validator read from it (`None`: no valid `/run`).
    pub run: Option<(proto::RunInfo, Header)>,
    /// The `/generations` records, in order (when the filter reads them).
    pub generations: Vec<proto::GenerationSummary>,
    /// Set if the file ended early: what the reader said.
    pub lost: Option<String>,
    /// Messages the validation step left out.
    pub integrity: Integrity,
}

impl ValidatedReader {
    /// Reads the topics of `filter` from `source`, validated, and hands every message but
    /// `/run` and `/generations` (kept in the [`Scan`]) to `each`. Damage ends the reading, with what it says in [`Scan::lost`];
    /// a file that cannot be opened, or whose header is unusable, is an error.
    ///
    /// # Errors
    /// The file cannot be opened, or its `/run` breaks a rule.
    pub fn scan(
        source: &RunSource,
        filter: TopicSet,
        mut each: impl FnMut(LogMessage),
    ) -> Result<Scan, ReadError> {
        let (mut run, mut lost, mut generations) = (None, None, Vec::new());
        let mut reader = source.open(filter, None)?.validated(Validator::new());
        for msg in reader.by_ref() {
            match msg {
                Ok(LogMessage {
                    record: Record::Run(r),
                    ..
                }) => run = Some(r),
                Ok(LogMessage {
                    record: Record::Generation(g),
                    ..
                }) => generations.push(g),
                Ok(m) => each(m),
                Err(e) if e.is_damage() => {
                    lost = Some(e.to_string());
                    break;
                }
                Err(e) => return Err(e),
            }
        }
        let validator = reader.into_validator();
        Ok(Scan {
            run: run.zip(validator.header().copied()),
            generations,
            lost,
            integrity: validator.into_integrity(),
        })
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
