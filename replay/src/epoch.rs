//! One epoch's frames and events as both outputs read them: one loop, validated against the
//! header and the epoch's world (the rerun scene and the Foxglove writer each take the
//! records it hands out).

use redrock_schemas::{Integrity, Record, RunSource, TopicSet, Validator, proto};

use crate::catalog::{Catalog, EpochEntry};
use crate::scene::Logged;

/// What one output logged of an epoch, and what was lost on the way.
#[derive(Debug, Clone)]
pub struct Streamed {
    /// What was logged.
    pub logged: Logged,
    /// The input ended early: what the reader said.
    pub lost: Option<String>,
    /// Frames and events the validation step left out.
    pub integrity: Integrity,
}

/// One record of the replayed epoch, in file order.
#[derive(Debug)]
pub enum EpochRecord<'a> {
    /// A frame (iteration below the end asked for).
    Frame(&'a proto::Frame),
    /// An event (events precede their iteration's frame).
    Event(proto::Event),
}

/// Reads the frames and events of epoch `entry` of `catalog` (from `source`) up to
/// iteration `end`, every one validated against the header and the epoch's world, and
/// hands each to `take` in file order. Returns what the reader said if the input ended
/// early, and what the validation step left out. Both outputs read through this one loop.
pub fn read_epoch(
    catalog: &Catalog,
    entry: &EpochEntry,
    source: &RunSource,
    end: u32,
    take: &mut dyn FnMut(EpochRecord<'_>) -> anyhow::Result<()>,
) -> anyhow::Result<(Option<String>, Integrity)> {
    let filter = TopicSet {
        frames: true,
        events: true,
        ..TopicSet::NONE
    };
    let mut lost = None;
    let key = (entry.world.generation, entry.world.epoch, entry.world.test);
    let mut reader = source
        .open(filter, Some(entry.log_time_range(0, end)))?
        .validated(Validator::for_epoch(catalog.header, entry.facts()));
    for msg in reader.by_ref() {
        match msg {
            Ok(m) => match m.record {
                Record::Frame(f) if (f.generation, f.epoch, f.test) == key => {
                    if f.iteration >= end {
                        break;
                    }
                    take(EpochRecord::Frame(&f))?;
                }
                Record::Event(e) if (e.generation, e.epoch, e.test) == key => {
                    take(EpochRecord::Event(e))?;
                }
                _ => {}
            },
            Err(e) if e.is_damage() => {
                lost = Some(e.to_string());
                break;
            }
            Err(e) => return Err(e.into()),
        }
    }
    Ok((lost, reader.into_validator().into_integrity()))
}
