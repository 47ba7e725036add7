//! Reading runs for analysis: only the channels a question needs, streaming, through the
//! typed reader of `redrock-schemas`. A damaged file is read as far as it goes and says
//! what was lost.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use redrock_schemas::{ReadError, Record, RunReader, TopicSet, proto};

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
    /// Every generation record (NE runs), in file order.
    pub generations: Vec<proto::GenerationSummary>,
    /// Per-agent activity counts computed from `/frames` for `frames_for`, if frames were
    /// read, with the number of frames seen.
    pub frame_counts: Option<(Vec<Iterations>, u32)>,
    /// Set if the file ended early: what the reader said.
    pub lost: Option<String>,
}

impl RunData {
    /// The epoch summary of `key`.
    #[must_use]
    pub fn epoch(&self, key: EpochKey) -> Option<&proto::EpochSummary> {
        self.epochs.iter().find(|e| key_of(e) == key)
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

/// Reads `/run` and `/epochs` of `path`; with `frames_for`, also counts that epoch's
/// activities from `/frames` (decoding no other frames' payload beyond what the reader must).
pub fn read_run(path: &Path, frames_for: Option<EpochKey>) -> Result<RunData, IngestError> {
    let filter = TopicSet {
        run: true,
        world: false,
        frames: frames_for.is_some(),
        epochs: true,
        events: false,
        generations: true,
        genomes: false,
    };
    let mut run = None;
    let mut epochs = Vec::new();
    let mut generations = Vec::new();
    let mut counts: BTreeMap<u32, Iterations> = BTreeMap::new();
    let mut frames_seen = 0u32;
    let mut lost = None;
    for msg in RunReader::open(path, filter)? {
        match msg {
            Ok(m) => match m.record {
                Record::Run(r) => run = Some(r),
                Record::Epoch(e) => epochs.push(e),
                Record::Generation(g) => generations.push(g),
                Record::Frame(f) => {
                    let key = EpochKey {
                        generation: f.generation,
                        epoch: f.epoch,
                        test: f.test,
                    };
                    if Some(key) == frames_for {
                        frames_seen += 1;
                        for (a, &act) in f.activity.iter().enumerate() {
                            let row = counts.entry(a as u32).or_insert([0; 6]);
                            if let Some(slot) = usize::try_from(act).ok().filter(|&k| k < 6) {
                                row[slot] += 1;
                            }
                        }
                    }
                }
                _ => {}
            },
            Err(e @ ReadError::Truncated { .. }) => {
                lost = Some(e.to_string());
                break;
            }
            Err(e) => return Err(e.into()),
        }
    }
    let run = run.ok_or_else(|| IngestError::NoRun {
        path: path.to_path_buf(),
    })?;
    let frame_counts = frames_for
        .filter(|_| frames_seen > 0)
        .map(|_| (counts.into_values().collect(), frames_seen));
    Ok(RunData {
        path: path.to_path_buf(),
        run,
        epochs,
        generations,
        frame_counts,
        lost,
    })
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
