//! What a run file holds, from one cheap pass over its small topics (`/run`, `/world`,
//! `/epochs`, `/generations`; never `/frames`), and the choice of the epoch to replay.

use std::path::PathBuf;

use redrock_schemas::validate::{EpochFacts, Header, SmallTopics};
use redrock_schemas::{Integrity, ReadError, RunSource, proto};

/// Errors of reading the catalog and selecting an epoch.
#[derive(Debug, thiserror::Error)]
pub enum CatalogError {
    /// The file cannot be read at all.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// The file has no `/run` record.
    #[error("{path}: no /run record; not a redrock run")]
    NoRun {
        /// File concerned.
        path: PathBuf,
    },
    /// The run was recorded without frames.
    #[error(
        "{path}: recorded with --record {level}, which has no /frames; replay needs a run \
         recorded with `--record frames` (the default of `redrock-sim run`)"
    )]
    NoFrames {
        /// File concerned.
        path: PathBuf,
        /// The level it was recorded at.
        level: &'static str,
    },
    /// The selection is not in the file.
    #[error("{path}: {wanted} is not in the file; epochs with frames: {available}{lost}")]
    NotInFile {
        /// File concerned.
        path: PathBuf,
        /// What was asked for.
        wanted: String,
        /// What the file has.
        available: String,
        /// Empty, or why epochs may be missing (the file is cut short, or epochs were left
        /// out as invalid).
        lost: String,
    },
}

/// Which epoch to replay.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Selection {
    /// The test simulation if the file has one, else the first epoch with frames.
    Default,
    /// The test simulation.
    Test,
    /// One lifetime or deployed-team epoch of an evolution run.
    Epoch {
        /// Generation.
        generation: u32,
        /// Epoch within the generation.
        epoch: u32,
    },
}

/// One simulated epoch of the file.
#[derive(Debug, Clone)]
pub struct EpochEntry {
    /// Its world (lander, valued rocks, first global iteration).
    pub world: proto::World,
    /// Its summary, if the epoch finished before the file ended.
    pub summary: Option<proto::EpochSummary>,
}

impl EpochEntry {
    /// Whether frames were recorded for this epoch: worlds keep their rocks exactly where
    /// frames and events were recorded.
    #[must_use]
    pub fn has_frames(&self, run: &proto::RunInfo) -> bool {
        run.record_level() == proto::RecordLevel::Frames && !self.world.valued_rocks_omitted
    }

    /// `log_time` range of iterations `first..end` of this epoch (the end of the clock where
    /// it would overflow; a validated world starts early enough that it never does).
    #[must_use]
    pub fn log_time_range(&self, first: u32, end: u32) -> std::ops::Range<u64> {
        let facts = self.facts();
        let at = |i| facts.log_time_nanos(i).unwrap_or(u64::MAX);
        at(first)..at(end)
    }

    /// What the validation step knows of this epoch: its world, and its length once its
    /// summary was read.
    #[must_use]
    pub fn facts(&self) -> EpochFacts {
        EpochFacts {
            iterations: self.summary.as_ref().map(|s| s.iterations),
            ..EpochFacts::of(&self.world)
        }
    }

    /// Iterations of the epoch: from its summary, else the run's configured length.
    #[must_use]
    pub fn iterations(&self, run: &proto::RunInfo) -> u32 {
        self.summary
            .as_ref()
            .map_or(run.iterations_per_epoch, |s| s.iterations)
    }

    /// Human name, e.g. `test simulation` or `generation 3 epoch 10`.
    #[must_use]
    pub fn name(&self) -> String {
        let w = &self.world;
        if w.test {
            "the test simulation".to_owned()
        } else {
            format!("generation {} epoch {}", w.generation, w.epoch)
        }
    }
}

/// What a run file holds.
#[derive(Debug, Clone)]
pub struct Catalog {
    /// The file.
    pub path: PathBuf,
    /// Its `/run` record.
    pub run: proto::RunInfo,
    /// What the validated header says.
    pub header: Header,
    /// Every epoch, in file order.
    pub epochs: Vec<EpochEntry>,
    /// Generation records of evolution runs.
    pub generations: Vec<proto::GenerationSummary>,
    /// Set if the file ended early: what the reader said.
    pub lost: Option<String>,
    /// Messages the validation step left out.
    pub integrity: Integrity,
}

impl Catalog {
    /// Reads the catalog of `source`; every message passes the validation step of
    /// `redrock-schemas` first.
    pub fn read(source: impl Into<RunSource>) -> Result<Self, CatalogError> {
        let source = source.into();
        let scan = SmallTopics::read(&source)?;
        let path = source.path().to_path_buf();
        let (run, header) = scan
            .run
            .ok_or_else(|| CatalogError::NoRun { path: path.clone() })?;
        let epochs = scan
            .epochs
            .into_iter()
            .map(|e| EpochEntry {
                world: e.world,
                // The last summary written for the world (the validator allows one).
                summary: e.summaries.into_iter().last().map(|(s, _)| s),
            })
            .collect();
        Ok(Self {
            path,
            run,
            header,
            epochs,
            generations: scan.generations,
            lost: scan.lost,
            integrity: scan.integrity,
        })
    }

    /// What was lost reading the catalog, one line each (empty for a whole, valid file).
    #[must_use]
    pub fn warnings(&self) -> Vec<String> {
        let mut w = self.integrity.warnings(&self.path);
        w.extend(self.lost.clone());
        w
    }

    /// The epochs that have frames, for messages.
    #[must_use]
    pub fn available(&self) -> String {
        let names: Vec<String> = self
            .epochs
            .iter()
            .filter(|e| e.has_frames(&self.run))
            .map(EpochEntry::name)
            .collect();
        match names.len() {
            0 => "none".to_owned(),
            n if n <= 8 => names.join(", "),
            n => format!(
                "{}, ..., {} ({n} epochs)",
                names[..4].join(", "),
                names[n - 1]
            ),
        }
    }

    /// The epoch `selection` names.
    pub fn select(&self, selection: Selection) -> Result<&EpochEntry, CatalogError> {
        let level = self.header.record_level;
        if level != proto::RecordLevel::Frames {
            return Err(CatalogError::NoFrames {
                path: self.path.clone(),
                level: redrock_schemas::record_level_flag(level),
            });
        }
        let with_frames = |e: &&EpochEntry| e.has_frames(&self.run);
        let found = match selection {
            Selection::Default => self
                .epochs
                .iter()
                .filter(with_frames)
                .find(|e| e.world.test)
                .or_else(|| self.epochs.iter().find(with_frames)),
            Selection::Test => self
                .epochs
                .iter()
                .filter(with_frames)
                .find(|e| e.world.test),
            Selection::Epoch { generation, epoch } => {
                self.epochs.iter().filter(with_frames).find(|e| {
                    !e.world.test && e.world.generation == generation && e.world.epoch == epoch
                })
            }
        };
        found.ok_or_else(|| CatalogError::NotInFile {
            path: self.path.clone(),
            lost: match (&self.lost, self.integrity.is_clean()) {
                (_, false) => format!(
                    " ({} messages were left out as invalid, see the warnings above)",
                    self.integrity.messages_left_out()
                ),
                (Some(_), true) => " (the file is cut short, see the warning above)".to_owned(),
                (None, true) => String::new(),
            },
            wanted: match selection {
                Selection::Default => "an epoch with frames".to_owned(),
                Selection::Test => "the test simulation".to_owned(),
                Selection::Epoch { generation, epoch } => {
                    format!("generation {generation} epoch {epoch}")
                }
            },
            available: self.available(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_times_of_a_world_at_the_end_of_the_clock_saturate() {
        // first_global_iteration times the clock used to overflow (a panic in debug builds).
        let entry = EpochEntry {
            world: proto::World {
                first_global_iteration: u64::MAX,
                ..Default::default()
            },
            summary: None,
        };
        assert_eq!(entry.log_time_range(0, 10), u64::MAX..u64::MAX);
        let entry = EpochEntry {
            world: proto::World {
                first_global_iteration: 7,
                ..Default::default()
            },
            summary: None,
        };
        let nanos = redrock_schemas::LOG_TIME_NANOS_PER_ITERATION;
        assert_eq!(entry.log_time_range(1, 3), 8 * nanos..10 * nanos);
    }
}
