//! `redrock replay RUN.mcap --foxglove OUT.mcap`: the replayed epoch as an MCAP file of
//! Foxglove's well-known schemas, written by the official `foxglove` crate (its message types
//! and its MCAP writer), so that Foxglove's 3D, Plot and Log panels draw it with no extension.
//!
//! The topics are a contract, like the run files' ([`topics`]); the clock is fixed: iteration
//! `i` of the epoch is at `i` seconds after the Unix epoch ([`NANOS_PER_ITERATION`]), the
//! run files' own rate. Every message of a topic is a whole snapshot of what it draws, because
//! Foxglove's 3D panel clears itself on a seek and then shows the latest message per topic.
//! Colours come from the tables the rerun replay uses ([`crate::display::ACTIVITIES`],
//! [`crate::display::ROCK_STATES`]).

use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;
use std::sync::mpsc::sync_channel;
use std::sync::{Arc, Mutex, PoisonError};

use foxglove::{Context, Encode, McapCompression, McapWriteOptions, PartialMetadata, Schema};

use crate::catalog::{Catalog, EpochEntry};
use crate::epoch::{EpochRecord, Streamed, read_epoch};
use crate::error::UsageError;
use crate::scene::SceneOptions;

mod channels;
mod geometry;
mod writer;

use channels::{Channels, Encoded, Latched};
use writer::Writer;

/// Log time of one iteration: one simulated second, as in the run files.
pub const NANOS_PER_ITERATION: u64 = 1_000_000_000;

/// The rock clouds are sent again at most this many times over the replayed iterations (and
/// at the first and last frame): a cloud holds every rock of its state, so sending it at each
/// of 2 500 frames would outweigh the swarm ten times. Between two sends the colours lag by at
/// most the period, 1% of the range (25 iterations of 2 500).
pub const ROCK_SENDS: u32 = 100;

/// Iterations between two sends of the rock clouds over the range `first..end`.
#[must_use]
pub fn rock_period_iterations(first: u32, end: u32) -> u32 {
    end.saturating_sub(first).div_ceil(ROCK_SENDS).max(1)
}

/// Topics of the Foxglove output: a public contract (the committed layout names them).
pub mod topics {
    /// `foxglove.FrameTransform`: `world` -> `lander`, once.
    pub const TF: &str = "/tf";
    /// `foxglove.SceneUpdate`: world bounds, base, lander and its communication range, once.
    pub const WORLD: &str = "/scene/world";
    /// `foxglove.SceneUpdate`: one entity per explorer (`agent-N`), every replayed frame.
    pub const AGENTS: &str = "/scene/agents";
    /// `foxglove.SceneUpdate`: the delivery chains of a frame (entity `links`), shown for one
    /// replayed frame.
    pub const LINKS: &str = "/scene/links";
    /// `foxglove.PointCloud` of the valued rocks in each state (`ROCK_STATES` order):
    /// not evaluated, evaluated (not delivered), delivered.
    pub const ROCKS: [&str; 3] = ["/rocks/unseen", "/rocks/evaluated", "/rocks/delivered"];
    /// `redrock.foxglove.v1.SwarmStats`: RRVG, energy, activity and role shares, rock counts.
    pub const STATS: &str = "/stats";
    /// `foxglove.Log`: the run's events.
    pub const EVENTS: &str = "/events";
}

/// Name of the MCAP metadata record that says what was replayed: `source` (the run file's
/// name), `redrock_version`, `generation`, `epoch`, `test`, `first_iteration`,
/// `end_iteration`, `stride`, `nanos_per_iteration`, `rock_period_iterations`.
pub const METADATA_NAME: &str = "redrock.replay";

fn file_name(path: &Path) -> String {
    path.file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
}

/// Frame ids of the transforms.
pub mod frames {
    /// The world (voxel coordinates, Z up); every entity is in it.
    pub const WORLD: &str = "world";
    /// The lander.
    pub const LANDER: &str = "lander";
}

#[allow(missing_docs, clippy::pedantic, clippy::all)]
mod generated {
    include!(concat!(env!("OUT_DIR"), "/redrock.foxglove.v1.rs"));
}
pub use generated::{ActivityShares, RoleShares, SwarmStats};

/// The `FileDescriptorSet` of `redrock.foxglove.v1` (`replay/proto`), embedded as the schema
/// of [`topics::STATS`].
pub const STATS_DESCRIPTOR: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/foxglove_stats_descriptor.bin"));

/// Schema name of [`SwarmStats`].
pub const STATS_SCHEMA: &str = "redrock.foxglove.v1.SwarmStats";

impl Encode for SwarmStats {
    type Error = prost::EncodeError;

    fn get_schema() -> Option<Schema> {
        Some(Schema::new(STATS_SCHEMA, "protobuf", STATS_DESCRIPTOR))
    }

    fn get_message_encoding() -> String {
        "protobuf".to_owned()
    }

    fn encode(&self, buf: &mut impl prost::bytes::BufMut) -> Result<(), Self::Error> {
        prost::Message::encode(self, buf)
    }

    fn encoded_len(&self) -> Option<usize> {
        Some(prost::Message::encoded_len(self))
    }
}

/// zstd level of the chunks: the run files' (fast; the frames compress well at any level).
const ZSTD_LEVEL: u32 = 1;
/// The output could not be written (what the system said).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct WriteError(String);

/// Writes epoch `entry` of `catalog` (iterations `first..end`) to `partial` as a Foxglove
/// MCAP file; `out` names it in errors. `progress` is called with each frame's iteration.
///
/// # Errors
/// [`UsageError`] when the file cannot be written (with what the system said); read errors
/// of the input as [`read_epoch`] gives them.
pub fn write_epoch(
    catalog: &Catalog,
    entry: &EpochEntry,
    source: &redrock_schemas::RunSource,
    range: (u32, u32),
    options: SceneOptions,
    (partial, out): (&Path, &Path),
    progress: &mut dyn FnMut(u32),
) -> anyhow::Result<Streamed> {
    let cannot =
        |e: &dyn std::fmt::Display| UsageError(format!("cannot write {}: {e}", out.display()));
    let file = File::create(partial).map_err(|e| cannot(&e))?;
    let written = write_epoch_to(
        catalog,
        entry,
        source,
        range,
        options,
        BufWriter::new(file),
        progress,
    );
    let (streamed, file) = match written {
        Ok(ok) => ok,
        Err(e) => {
            return Err(match e.downcast::<WriteError>() {
                Ok(w) => cannot(&w).into(),
                Err(e) => e,
            });
        }
    };
    file.into_inner()
        .map_err(|e| cannot(&e.into_error()))?
        .sync_all()
        .map_err(|e| cannot(&e))?;
    Ok(streamed)
}

/// [`write_epoch`] into any seekable writer, which is handed back flushed.
///
/// # Errors
/// [`WriteError`] when `sink` fails; read errors of the input as [`read_epoch`] gives them.
pub fn write_epoch_to<W: Write + Seek + Send + 'static>(
    catalog: &Catalog,
    entry: &EpochEntry,
    source: &redrock_schemas::RunSource,
    (first, end): (u32, u32),
    options: SceneOptions,
    sink: W,
    progress: &mut dyn FnMut(u32),
) -> anyhow::Result<(Streamed, W)> {
    let error = Arc::new(Mutex::new(None));
    let latched = Latched {
        inner: sink,
        error: Arc::clone(&error),
    };
    let failed = |e: &dyn std::fmt::Display| WriteError(e.to_string());
    let ctx = Context::new();
    let write_options = McapWriteOptions::new()
        .compression(Some(McapCompression::Zstd))
        // One thread: the bytes must not depend on the machine.
        .compression_threads(0)
        .compression_level(ZSTD_LEVEL)
        .profile("");
    let handle = ctx
        .mcap_writer_with_options(write_options)
        .create(latched)
        .map_err(|e| failed(&e))?;
    // What was replayed, for readers of the file (and the independent check).
    let w = &entry.world;
    let metadata = [
        ("source", file_name(&catalog.path)),
        ("redrock_version", catalog.run.redrock_version.clone()),
        ("generation", w.generation.to_string()),
        ("epoch", w.epoch.to_string()),
        ("test", w.test.to_string()),
        ("first_iteration", first.to_string()),
        ("end_iteration", end.to_string()),
        ("stride", options.stride.max(1).to_string()),
        ("nanos_per_iteration", NANOS_PER_ITERATION.to_string()),
        (
            "rock_period_iterations",
            rock_period_iterations(first, end).to_string(),
        ),
    ];
    handle
        .write_metadata(
            METADATA_NAME,
            metadata
                .into_iter()
                .map(|(k, v)| (k.to_owned(), v))
                .collect(),
        )
        .map_err(|e| failed(&e))?;
    // Messages in flight between the two threads: enough to keep both busy, few enough
    // that memory holds a handful of frames.
    let (tx, rx) = sync_channel::<Encoded>(256);
    let (channels, raws) = Channels::new(&ctx, tx).map_err(|e| failed(&e))?;
    let writing = std::thread::spawn(move || {
        for (index, bytes, log_time) in rx {
            raws[index].log_with_meta(
                &bytes,
                PartialMetadata {
                    log_time: Some(log_time),
                },
            );
        }
    });
    let period = rock_period_iterations(first, end);
    let mut writer = Writer::new(channels, catalog, entry, first, options, period);
    let (lost, integrity) = read_epoch(catalog, entry, source, end, &mut |record| {
        match record {
            EpochRecord::Frame(f) => {
                writer.push_frame(f);
                progress(f.iteration);
            }
            EpochRecord::Event(e) => writer.push_event(e),
        }
        Ok(())
    })?;
    // The writer holds the senders: once it is done, the writing thread drains and ends.
    let logged = writer.finish();
    writing
        .join()
        .map_err(|_| failed(&"the writing thread panicked"))?;
    let mut latched = handle.close().map_err(|e| failed(&e))?;
    latched.flush().map_err(|e| failed(&e))?;
    if let Some(e) = error.lock().unwrap_or_else(PoisonError::into_inner).take() {
        return Err(failed(&e).into());
    }
    Ok((
        Streamed {
            logged,
            lost,
            integrity,
        },
        latched.inner,
    ))
}

#[cfg(test)]
mod tests;
