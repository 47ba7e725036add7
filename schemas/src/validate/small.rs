//! A run file's small topics (`/run`, `/world`, `/epochs`, `/generations`), read once and
//! validated: what the analyzer's ingest and the replay's catalog both start from. A
//! complete file's frame-only chunks are never decompressed.

use super::{Header, Integrity, ValidatedReader};
use crate::proto;
use crate::reader::{ReadError, RunSource};
use crate::topic::{Record, TopicSet};

/// One simulated epoch: its world and the summaries written after it, each with its
/// `log_time` (its epoch's last iteration). The validator checked that each belongs to it;
/// a killed run's last world may have none.
#[derive(Debug, Clone)]
pub struct ScannedEpoch {
    /// The epoch's `/world`.
    pub world: proto::World,
    /// Its `/epochs` summaries with their log times, in file order.
    pub summaries: Vec<(proto::EpochSummary, u64)>,
}

/// What the small topics of a run file hold.
#[derive(Debug, Clone)]
pub struct SmallTopics {
    /// The valid `/run` and the header the validator read from it (`None`: no valid `/run`).
    pub run: Option<(proto::RunInfo, Header)>,
    /// Every epoch, in file order.
    pub epochs: Vec<ScannedEpoch>,
    /// The `/generations` records, in order.
    pub generations: Vec<proto::GenerationSummary>,
    /// Set if the file ended early: what the reader said.
    pub lost: Option<String>,
    /// Messages the validation step left out.
    pub integrity: Integrity,
}

impl SmallTopics {
    /// Reads the small topics of `source`, validated.
    ///
    /// # Errors
    /// The file cannot be opened, or its `/run` breaks a rule.
    pub fn read(source: &RunSource) -> Result<Self, ReadError> {
        let filter = TopicSet {
            run: true,
            world: true,
            epochs: true,
            generations: true,
            ..TopicSet::NONE
        };
        let mut epochs: Vec<ScannedEpoch> = Vec::new();
        let scan = ValidatedReader::scan(source, filter, |m| match m.record {
            Record::World(world) => epochs.push(ScannedEpoch {
                world,
                summaries: Vec::new(),
            }),
            Record::Epoch(e) => {
                // The validator checked that it belongs to the last world read.
                if let Some(last) = epochs.last_mut() {
                    last.summaries.push((e, m.log_time_nanos));
                }
            }
            _ => {}
        })?;
        Ok(Self {
            run: scan.run,
            epochs,
            generations: scan.generations,
            lost: scan.lost,
            integrity: scan.integrity,
        })
    }
}
