//! Reading runs for analysis: only the channels a question needs, streaming, through the
//! typed reader of `redrock-schemas`. A damaged file is read as far as it goes and says
//! what was lost.

use std::path::PathBuf;

use redrock_schemas::validate::{EpochFacts, Header, MAX_ITERATIONS_PER_EPOCH, SmallTopics};
use redrock_schemas::{
    Integrity, LOG_TIME_NANOS_PER_ITERATION, LogMessage, ReadError, Record, RunSource, TopicSet,
    Validator, proto,
};

use crate::roles::Iterations;

/// Errors of reading runs for analysis.
#[derive(Debug, thiserror::Error)]
pub enum IngestError {
    /// The file cannot be read at all (missing, not MCAP, foreign schema version, a `/run`
    /// header that breaks the validation rules).
    #[error(transparent)]
    Read(#[from] ReadError),
    /// The file has no `/run` record.
    #[error("{path}: no /run record; not a redrock run")]
    NoRun {
        /// File concerned.
        path: PathBuf,
    },
}

/// Which simulated epoch to analyze.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct EpochKey {
    /// Generation (0 for heuristic runs).
    pub generation: u32,
    /// Epoch within the generation.
    pub epoch: u32,
    /// The measured simulation.
    pub test: bool,
}

impl std::fmt::Display for EpochKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.test {
            write!(
                f,
                "test (generation {}, epoch {})",
                self.generation, self.epoch
            )
        } else {
            write!(f, "generation {} epoch {}", self.generation, self.epoch)
        }
    }
}

impl From<&EpochFacts> for EpochKey {
    fn from(f: &EpochFacts) -> Self {
        Self {
            generation: f.generation,
            epoch: f.epoch,
            test: f.test,
        }
    }
}

/// What one file holds for analysis: only messages that passed the validation step of
/// `redrock-schemas` ([`redrock_schemas::validate`]); what it left out is in `integrity`.
#[derive(Debug, Clone)]
pub struct RunData {
    /// The file.
    pub path: PathBuf,
    /// Its `/run` record.
    pub run: proto::RunInfo,
    /// What the validated header says.
    pub header: Header,
    /// Every epoch summary, in file order.
    pub epochs: Vec<proto::EpochSummary>,
    /// The `log_time` of each summary (its epoch's last iteration), parallel to `epochs`.
    pub epoch_log_time_nanos: Vec<u64>,
    /// Every world (one per simulated epoch, finished or not), in file order; `iterations`
    /// is set where the epoch's summary was read.
    pub worlds: Vec<EpochFacts>,
    /// Every generation record (NE runs), in file order.
    pub generations: Vec<proto::GenerationSummary>,
    /// Set if the file ended early: what the reader said.
    pub lost: Option<String>,
    /// Messages the validation step left out.
    pub integrity: Integrity,
}

impl RunData {
    /// The epoch summary of `key`.
    #[must_use]
    pub fn epoch(&self, key: EpochKey) -> Option<&proto::EpochSummary> {
        self.epochs.iter().find(|e| key_of(e) == key)
    }

    /// The world of `key` (the last one, should a file repeat a key).
    #[must_use]
    pub fn world(&self, key: EpochKey) -> Option<&EpochFacts> {
        self.worlds.iter().rev().find(|w| EpochKey::from(*w) == key)
    }

    /// The `log_time` range holding the frames of epoch `key`: a summary is logged at its
    /// epoch's last iteration, and each iteration is one step of the simulated clock.
    #[must_use]
    pub fn frames_log_time_nanos(&self, key: EpochKey) -> Option<std::ops::Range<u64>> {
        let i = self.epochs.iter().position(|e| key_of(e) == key)?;
        let last = self.epoch_log_time_nanos[i];
        let span = u64::from(self.epochs[i].iterations.saturating_sub(1))
            .checked_mul(LOG_TIME_NANOS_PER_ITERATION)?;
        Some(last.saturating_sub(span)..last.saturating_add(1))
    }

    /// The `log_time` range of epoch `key`'s world, finished or not: from its first
    /// iteration to its last (if its summary was read), else to the next world's start.
    #[must_use]
    pub fn world_log_time_nanos(&self, key: EpochKey) -> Option<std::ops::Range<u64>> {
        let i = self.worlds.iter().rposition(|w| EpochKey::from(w) == key)?;
        let w = &self.worlds[i];
        let start = w.log_time_nanos(0)?;
        let end = match (w.iterations, self.worlds.get(i + 1)) {
            (Some(n), _) => w.log_time_nanos(n),
            (None, Some(next)) => next.log_time_nanos(0),
            (None, None) => w.log_time_nanos(MAX_ITERATIONS_PER_EPOCH),
        }?;
        Some(start..end)
    }

    /// The test simulation's summary, if the file has one.
    #[must_use]
    pub fn test(&self) -> Option<&proto::EpochSummary> {
        self.epochs.iter().find(|e| e.test)
    }

    /// Whether the file is complete and every message passed validation.
    #[must_use]
    pub fn is_whole(&self) -> bool {
        self.lost.is_none() && self.integrity.is_clean()
    }

    /// Epochs present, for messages.
    #[must_use]
    pub fn available(&self) -> String {
        let keys: Vec<String> = self.epochs.iter().map(|e| key_of(e).to_string()).collect();
        match keys.len() {
            0 => "none".to_owned(),
            n if n <= 6 => keys.join(", "),
            n => format!(
                "{}, ..., {} ({n} epochs)",
                keys[..3].join(", "),
                keys[n - 1]
            ),
        }
    }
}

/// The key of an epoch summary.
#[must_use]
pub fn key_of(e: &proto::EpochSummary) -> EpochKey {
    EpochKey {
        generation: e.generation,
        epoch: e.epoch,
        test: e.test,
    }
}

/// Reads `/run`, `/world`, `/epochs` and `/generations` of `source`, validated; a complete
/// file's frame-only chunks are never decompressed.
pub fn read_run(source: impl Into<RunSource>) -> Result<RunData, IngestError> {
    let source = source.into();
    let scan = SmallTopics::read(&source)?;
    let path = source.path().to_path_buf();
    let (run, header) = scan
        .run
        .ok_or_else(|| IngestError::NoRun { path: path.clone() })?;
    let mut epochs = Vec::new();
    let mut epoch_log_time_nanos = Vec::new();
    let mut worlds: Vec<EpochFacts> = Vec::new();
    for e in scan.epochs {
        let mut facts = EpochFacts::of(&e.world);
        facts.iterations = e.summaries.last().map(|(s, _)| s.iterations);
        worlds.push(facts);
        for (summary, log_time) in e.summaries {
            epochs.push(summary);
            epoch_log_time_nanos.push(log_time);
        }
    }
    // A finished file (one that passes the structural check) must also hold the bytes its
    // run wrote: its two CRCs cover every byte, so a flip the messages survive (a message
    // index, the summary's copy of a schema) is still found, and the answer is partial.
    let mut lost = scan.lost;
    if lost.is_none()
        && let RunSource::File(file) = &source
        && redrock_schemas::check_structure(file).is_ok()
        && let Err(damage) = redrock_schemas::check_crcs(file)
    {
        lost = Some(format!(
            "the file is not the one its run wrote ({damage}); its messages decoded and are \
             used, but an index or a copy in it may mislead another reader: rerun it or \
             restore it"
        ));
    }
    Ok(RunData {
        path,
        run,
        header,
        epochs,
        epoch_log_time_nanos,
        worlds,
        generations: scan.generations,
        lost,
        integrity: scan.integrity,
    })
}

/// Activity counts of one epoch computed from its `/frames`.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameCounts {
    /// Per agent (index = agent id), iterations per activity.
    pub iterations: Vec<Iterations>,
    /// Frames of the epoch seen.
    pub frames: u32,
    /// Iterations of the first and last frame seen.
    pub first_iteration: Option<u32>,
    /// See `first_iteration`.
    pub last_iteration: Option<u32>,
    /// Set if the frames are damaged: what the reader said. A summaries read of a complete
    /// file never opens the frame chunks, so this is where their damage shows.
    pub lost: Option<String>,
    /// Frames the validation step left out.
    pub integrity: Integrity,
}

/// Counts the activities of `data`'s epoch `key` from its frames, reading only the chunks
/// that overlap `log_time_nanos` (see [`RunData::frames_log_time_nanos`] and
/// [`RunData::world_log_time_nanos`]); each frame is validated against the header and the
/// epoch's world.
pub fn count_frames(
    source: impl Into<RunSource>,
    data: &RunData,
    key: EpochKey,
    log_time_nanos: std::ops::Range<u64>,
) -> Result<FrameCounts, IngestError> {
    let source = source.into();
    let filter = TopicSet {
        frames: true,
        ..TopicSet::NONE
    };
    let mut counted = FrameCounts {
        iterations: Vec::new(),
        frames: 0,
        first_iteration: None,
        last_iteration: None,
        lost: None,
        integrity: Integrity::default(),
    };
    // Frames are checked against their world; without one (it was left out) there is
    // nothing they could be checked against, and nothing is counted.
    let Some(&world) = data.world(key) else {
        return Ok(counted);
    };
    let world = EpochFacts {
        iterations: data.epoch(key).map(|e| e.iterations),
        ..world
    };
    let mut reader = source
        .open(filter, Some(log_time_nanos))?
        .validated(Validator::for_epoch(data.header, world));
    for msg in reader.by_ref() {
        match msg {
            Ok(LogMessage {
                record: Record::Frame(f),
                ..
            }) if key_of_frame(&f) == key => {
                counted.frames = counted.frames.saturating_add(1);
                counted.first_iteration.get_or_insert(f.iteration);
                counted.last_iteration = Some(f.iteration);
                redrock_schemas::roles::count_frame(&mut counted.iterations, &f);
            }
            Ok(_) => {}
            Err(e) if e.is_damage() => {
                counted.lost = Some(e.to_string());
                break;
            }
            Err(e) => return Err(e.into()),
        }
    }
    counted.integrity = reader.into_validator().into_integrity();
    Ok(counted)
}

fn key_of_frame(f: &proto::Frame) -> EpochKey {
    EpochKey {
        generation: f.generation,
        epoch: f.epoch,
        test: f.test,
    }
}

/// The MCAP files named by `inputs` (files as given; directories: their `*.mcap` and
/// `*.mcap.partial` files, sorted).
pub fn collect_inputs(inputs: &[PathBuf]) -> std::io::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)?
                .filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|f| {
                    let name = f.to_string_lossy();
                    name.ends_with(".mcap") || name.ends_with(".mcap.partial")
                })
                .collect();
            found.sort();
            out.extend(found);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use redrock_schemas::synthetic::{SyntheticRun, write};

    use super::*;

    #[test]
    fn each_epochs_frames_are_found_in_its_log_time_range() {
        let dir = tempfile::tempdir().unwrap();
        let path = write(
            &dir.path().join("run.mcap"),
            &SyntheticRun {
                agents: 7,
                iterations: 40,
                epochs: 12,
                frames: true,
                seed: 3,
            },
        )
        .unwrap();
        let data = read_run(&path).unwrap();
        assert_eq!(data.epochs.len(), 12);
        for e in &data.epochs {
            let key = key_of(e);
            let range = data.frames_log_time_nanos(key).unwrap();
            let world = data.world_log_time_nanos(key).unwrap();
            assert!(
                world.start == range.start && world.end > range.end - 1,
                "{key}"
            );
            let counts = count_frames(&path, &data, key, range).unwrap();
            // Every frame of the epoch and none of its neighbours (an off-by-one in the range
            // would lose the first frame or count a neighbour's).
            assert_eq!(counts.frames, e.iterations, "{key}");
            assert_eq!(counts.iterations, crate::roles::iterations_of(e), "{key}");
            assert_eq!(counts.lost, None);
            assert!(counts.integrity.is_clean());
        }
        assert!(data.is_whole());
    }
}
