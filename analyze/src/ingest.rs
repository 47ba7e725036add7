//! Reading runs for analysis: only the channels a question needs, streaming, through the
//! typed reader of `redrock-schemas`. A damaged file is read as far as it goes and says
//! what was lost.

use std::path::{Path, PathBuf};

use redrock_schemas::{
    LOG_TIME_NANOS_PER_ITERATION, LogMessage, ReadError, Record, RunReader, TopicSet, proto,
};

use crate::roles::Iterations;

/// Errors of reading runs for analysis.
#[derive(Debug, thiserror::Error)]
pub enum IngestError {
    /// The file cannot be read at all (missing, not MCAP, foreign schema version).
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

/// What one file holds for analysis.
#[derive(Debug, Clone)]
pub struct RunData {
    /// The file.
    pub path: PathBuf,
    /// Its `/run` record.
    pub run: proto::RunInfo,
    /// Every epoch summary, in file order.
    pub epochs: Vec<proto::EpochSummary>,
    /// The `log_time` of each summary (its epoch's last iteration), parallel to `epochs`.
    pub epoch_log_time_nanos: Vec<u64>,
    /// Every generation record (NE runs), in file order.
    pub generations: Vec<proto::GenerationSummary>,
    /// Set if the file ended early: what the reader said.
    pub lost: Option<String>,
}

impl RunData {
    /// The epoch summary of `key`.
    #[must_use]
    pub fn epoch(&self, key: EpochKey) -> Option<&proto::EpochSummary> {
        self.epochs.iter().find(|e| key_of(e) == key)
    }

    /// The `log_time` range holding the frames of epoch `key`: a summary is logged at its
    /// epoch's last iteration, and each iteration is one step of the simulated clock.
    #[must_use]
    pub fn frames_log_time_nanos(&self, key: EpochKey) -> Option<std::ops::Range<u64>> {
        let i = self.epochs.iter().position(|e| key_of(e) == key)?;
        let last = self.epoch_log_time_nanos[i];
        let span =
            u64::from(self.epochs[i].iterations.saturating_sub(1)) * LOG_TIME_NANOS_PER_ITERATION;
        Some(last.saturating_sub(span)..last.saturating_add(1))
    }

    /// The test simulation's summary, if the file has one.
    #[must_use]
    pub fn test(&self) -> Option<&proto::EpochSummary> {
        self.epochs.iter().find(|e| e.test)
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

/// Reads `/run`, `/epochs` and `/generations` of `path`; a complete file's frame chunks are
/// never decompressed.
pub fn read_run(path: &Path) -> Result<RunData, IngestError> {
    let filter = TopicSet {
        run: true,
        epochs: true,
        generations: true,
        ..TopicSet::NONE
    };
    let mut run = None;
    let mut epochs = Vec::new();
    let mut epoch_log_time_nanos = Vec::new();
    let mut generations = Vec::new();
    let mut lost = None;
    for msg in RunReader::open(path, filter)? {
        match msg {
            Ok(m) => match m.record {
                Record::Run(r) => run = Some(r),
                Record::Epoch(e) => {
                    epochs.push(e);
                    epoch_log_time_nanos.push(m.log_time_nanos);
                }
                Record::Generation(g) => generations.push(g),
                _ => {}
            },
            Err(e) if e.is_damage() => {
                lost = Some(e.to_string());
                break;
            }
            Err(e) => return Err(e.into()),
        }
    }
    let run = run.ok_or_else(|| IngestError::NoRun {
        path: path.to_path_buf(),
    })?;
    Ok(RunData {
        path: path.to_path_buf(),
        run,
        epochs,
        epoch_log_time_nanos,
        generations,
        lost,
    })
}

/// Activity counts of one epoch computed from its `/frames`.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameCounts {
    /// Per agent (index = agent id), iterations per activity.
    pub iterations: Vec<Iterations>,
    /// Frames of the epoch seen.
    pub frames: u32,
    /// Set if the frames are damaged: what the reader said. A summaries read of a complete
    /// file never opens the frame chunks, so this is where their damage shows.
    pub lost: Option<String>,
}

/// Counts epoch `key`'s activities from its frames, reading only the chunks that overlap
/// `log_time_nanos` (see [`RunData::frames_log_time_nanos`]).
pub fn count_frames(
    path: &Path,
    key: EpochKey,
    log_time_nanos: std::ops::Range<u64>,
) -> Result<FrameCounts, IngestError> {
    let filter = TopicSet {
        frames: true,
        ..TopicSet::NONE
    };
    let mut counts: Vec<Iterations> = Vec::new();
    let mut frames = 0u32;
    let mut lost = None;
    for msg in RunReader::open_range(path, filter, Some(log_time_nanos))? {
        match msg {
            Ok(LogMessage {
                record: Record::Frame(f),
                ..
            }) if key_of_frame(&f) == key => {
                frames += 1;
                redrock_schemas::roles::count_frame(&mut counts, &f);
            }
            Ok(_) => {}
            Err(e) if e.is_damage() => {
                lost = Some(e.to_string());
                break;
            }
            Err(e) => return Err(e.into()),
        }
    }
    Ok(FrameCounts {
        iterations: counts,
        frames,
        lost,
    })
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
            let counts = count_frames(&path, key, range).unwrap();
            // Every frame of the epoch and none of its neighbours (an off-by-one in the range
            // would lose the first frame or count a neighbour's).
            assert_eq!(counts.frames, e.iterations, "{key}");
            assert_eq!(counts.iterations, crate::roles::iterations_of(e), "{key}");
            assert_eq!(counts.lost, None);
        }
    }
}
