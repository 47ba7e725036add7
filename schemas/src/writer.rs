//! Typed MCAP writer. Writes to `<out>.partial` and renames to `<out>` on [`RunWriter::finish`],
//! so a killed run never leaves a file that looks complete; its finished chunks stay readable.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::MessageHeader;
use prost::Message;

use crate::topic::Topic;
use crate::{LOG_TIME_NANOS_PER_ITERATION, proto};

/// Errors of [`RunWriter`].
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The output (or its `.partial` sibling) could not be created or renamed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// A message's global iteration is past the end of the simulated clock (its log time in
    /// nanoseconds would not fit 64 bits).
    #[error(
        "cannot write {path}: global iteration {global_iteration} is past the end of the clock"
    )]
    Clock {
        /// File concerned.
        path: PathBuf,
        /// The iteration.
        global_iteration: u64,
    },
    /// The MCAP layer failed.
    #[error("MCAP error writing {path}: {source}")]
    Mcap {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        source: mcap::McapError,
    },
}

/// zstd level of the chunks: level 1 keeps recording cheap next to simulation (frames of
/// 100 agents compress to under 3 bytes per agent-iteration, see BENCHMARKS.md).
pub const ZSTD_LEVEL: u32 = 1;

/// `<out>.partial`: where a run is written until it finishes.
#[must_use]
pub fn partial_path(out: &Path) -> PathBuf {
    let mut name = out.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
}

/// Channel ids by topic, indexed by `Topic as usize`.
struct Channels([u16; Topic::ALL.len()]);

impl std::ops::Index<Topic> for Channels {
    type Output = u16;
    fn index(&self, topic: Topic) -> &u16 {
        &self.0[topic as usize]
    }
}

/// Writes one run's MCAP file (zstd chunks, schemas embedded, summary and indexes).
pub struct RunWriter {
    out: PathBuf,
    partial: PathBuf,
    inner: mcap::Writer<BufWriter<File>>,
    channels: Channels,
    sequence: u32,
    worlds_written: u64,
    buf: Vec<u8>,
    scratch: Vec<u8>,
}

impl RunWriter {
    /// Creates `<out>.partial` with default chunking (zstd, 1 MiB chunks).
    pub fn create(out: &Path) -> Result<Self, WriteError> {
        Self::create_with_chunk_size(out, 1 << 20)
    }

    /// Creates `<out>.partial`; `chunk_size_bytes` bounds the uncompressed chunk size and so
    /// how much a killed run can lose.
    pub fn create_with_chunk_size(out: &Path, chunk_size_bytes: u64) -> Result<Self, WriteError> {
        Self::create_at(out, &partial_path(out), chunk_size_bytes)
    }

    /// Creates the file at `partial`, to be renamed to `out` on [`Self::finish`]. The file
    /// is created exclusively: if `partial` exists (another writer's, or a killed one's that
    /// the caller has not removed), this fails instead of writing into it.
    pub fn create_at(
        out: &Path,
        partial: &Path,
        chunk_size_bytes: u64,
    ) -> Result<Self, WriteError> {
        let partial = partial.to_path_buf();
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&partial)
            .map_err(|source| WriteError::Io {
                path: partial.clone(),
                source,
            })?;
        let mcap_err = |source| WriteError::Mcap {
            path: partial.clone(),
            source,
        };
        let mut inner = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            // Single-threaded compression: output bytes must not depend on the machine's core
            // count, and experiments already run one file per core.
            .compression_threads(0)
            .compression_level(ZSTD_LEVEL)
            .chunk_size(Some(chunk_size_bytes))
            .profile(crate::MCAP_PROFILE)
            .library(concat!("redrock-schemas ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::with_capacity(1 << 16, file))
            .map_err(mcap_err)?;
        let mut channel = |topic: &str, schema: &str| -> Result<u16, WriteError> {
            let schema_id = inner
                .add_schema(schema, "protobuf", crate::FILE_DESCRIPTOR_SET)
                .map_err(mcap_err)?;
            inner
                .add_channel(schema_id, topic, "protobuf", &BTreeMap::new())
                .map_err(mcap_err)
        };
        // One channel per topic, in the table's order: it fixes the ids every file records.
        let mut ids = [0u16; Topic::ALL.len()];
        for topic in Topic::ALL {
            ids[topic as usize] = channel(topic.name(), topic.schema_name())?;
        }
        let channels = Channels(ids);
        Ok(Self {
            out: out.to_path_buf(),
            partial,
            inner,
            channels,
            sequence: 0,
            worlds_written: 0,
            buf: Vec::with_capacity(1 << 12),
            scratch: Vec::new(),
        })
    }

    fn mcap_err(&self, source: mcap::McapError) -> WriteError {
        WriteError::Mcap {
            path: self.partial.clone(),
            source,
        }
    }

    fn write(
        &mut self,
        channel_id: u16,
        global_iteration: u64,
        msg: &impl Message,
    ) -> Result<(), WriteError> {
        self.buf.clear();
        // Encoding into a Vec cannot fail: it grows as needed.
        msg.encode(&mut self.buf)
            .expect("Vec<u8> has unbounded capacity");
        self.write_encoded(channel_id, global_iteration)
    }

    /// Writes the message already encoded in `self.buf`.
    fn write_encoded(&mut self, channel_id: u16, global_iteration: u64) -> Result<(), WriteError> {
        let log_time = global_iteration
            .checked_mul(LOG_TIME_NANOS_PER_ITERATION)
            .ok_or_else(|| WriteError::Clock {
                path: self.partial.clone(),
                global_iteration,
            })?;
        let header = MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time,
            publish_time: log_time,
        };
        self.sequence = self.sequence.wrapping_add(1);
        let buf = std::mem::take(&mut self.buf);
        let result = self.inner.write_to_known_channel(&header, &buf);
        self.buf = buf;
        result.map_err(|e| self.mcap_err(e))
    }

    /// Writes `/run` (log time 0), the configuration attachment and the run metadata record,
    /// and flushes them to disk. Call first: readers check the schema version from it.
    pub fn write_run(&mut self, run: &proto::RunInfo) -> Result<(), WriteError> {
        self.write(self.channels[Topic::Run], 0, run)?;
        let attachment = mcap::Attachment {
            log_time: 0,
            create_time: 0,
            name: crate::CONFIG_ATTACHMENT.to_owned(),
            media_type: "application/toml".to_owned(),
            data: std::borrow::Cow::Borrowed(run.config_toml.as_bytes()),
        };
        self.inner
            .attach(&attachment)
            .map_err(|e| self.mcap_err(e))?;
        let version = run.schema_version.unwrap_or_default();
        let metadata = mcap::records::Metadata {
            name: crate::RUN_METADATA.to_owned(),
            metadata: BTreeMap::from([
                (
                    "schema_version".to_owned(),
                    format!("{}.{}", version.major, version.minor),
                ),
                ("redrock_version".to_owned(), run.redrock_version.clone()),
                ("method".to_owned(), run.method().as_str_name().to_owned()),
                ("group_type".to_owned(), run.group_type.clone()),
                ("structure".to_owned(), run.structure.to_string()),
                ("seed".to_owned(), run.seed.to_string()),
                ("config_toml".to_owned(), run.config_toml.clone()),
            ]),
        };
        self.inner
            .write_metadata(&metadata)
            .map_err(|e| self.mcap_err(e))?;
        // On disk at once: a run killed at any later moment leaves a `.partial` that says
        // what it is (its /run header), not an empty file.
        self.inner.flush().map_err(|e| self.mcap_err(e))
    }

    /// Writes a `/world` record at the world's first global iteration. The first world is
    /// flushed to disk at once, in a chunk of its own: a killed run's `.partial` says where
    /// it ran, and the summaries of a run are read without decompressing its first frames.
    pub fn write_world(&mut self, world: &proto::World) -> Result<(), WriteError> {
        self.world_at(world.first_global_iteration, world)
    }

    fn world_at(&mut self, global_iteration: u64, world: &proto::World) -> Result<(), WriteError> {
        self.write(self.channels[Topic::World], global_iteration, world)?;
        self.worlds_written += 1;
        if self.worlds_written == 1 {
            self.inner.flush().map_err(|e| self.mcap_err(e))?;
        }
        Ok(())
    }

    /// Writes a `/frames` record.
    pub fn write_frame(
        &mut self,
        global_iteration: u64,
        frame: &proto::Frame,
    ) -> Result<(), WriteError> {
        self.buf.clear();
        crate::fast::encode_frame(frame, &mut self.buf, &mut self.scratch);
        self.write_encoded(self.channels[Topic::Frames], global_iteration)
    }

    /// Writes an `/epochs` record.
    pub fn write_epoch(
        &mut self,
        global_iteration: u64,
        epoch: &proto::EpochSummary,
    ) -> Result<(), WriteError> {
        self.write(self.channels[Topic::Epochs], global_iteration, epoch)
    }

    /// Writes an `/events` record.
    pub fn write_event(
        &mut self,
        global_iteration: u64,
        event: &proto::Event,
    ) -> Result<(), WriteError> {
        self.write(self.channels[Topic::Events], global_iteration, event)
    }

    /// Writes a `/generations` record.
    pub fn write_generation(
        &mut self,
        global_iteration: u64,
        g: &proto::GenerationSummary,
    ) -> Result<(), WriteError> {
        self.write(self.channels[Topic::Generations], global_iteration, g)
    }

    /// Writes a `/genomes` checkpoint and finishes the chunk, so that a run killed later
    /// can resume from it.
    pub fn write_checkpoint(
        &mut self,
        global_iteration: u64,
        c: &proto::Checkpoint,
    ) -> Result<(), WriteError> {
        self.write(self.channels[Topic::Genomes], global_iteration, c)?;
        self.inner.flush().map_err(|e| self.mcap_err(e))
    }

    /// Completes the file (summary, indexes, footer), flushes it and renames it from
    /// `<out>.partial` to `<out>`. Returns the final path.
    pub fn finish(mut self) -> Result<PathBuf, WriteError> {
        self.inner.finish().map_err(|e| self.mcap_err(e))?;
        let buf = self.inner.into_inner();
        let file = buf.into_inner().map_err(|e| WriteError::Io {
            path: self.partial.clone(),
            source: e.into_error(),
        })?;
        file.sync_all().map_err(|source| WriteError::Io {
            path: self.partial.clone(),
            source,
        })?;
        drop(file);
        std::fs::rename(&self.partial, &self.out).map_err(|source| WriteError::Io {
            path: self.out.clone(),
            source,
        })?;
        Ok(self.out)
    }

    /// Renames the file being written (it stays open), e.g. once a resumed copy has caught up.
    pub fn rename_partial(&mut self, to: &Path) -> Result<(), WriteError> {
        std::fs::rename(&self.partial, to).map_err(|source| WriteError::Io {
            path: to.to_path_buf(),
            source,
        })?;
        self.partial = to.to_path_buf();
        Ok(())
    }

    /// Copies a message read from another run file, with its log time.
    pub fn copy(&mut self, msg: &crate::reader::LogMessage) -> Result<(), WriteError> {
        let at = msg.log_time_nanos / LOG_TIME_NANOS_PER_ITERATION;
        match &msg.record {
            crate::topic::Record::Run(r) => self.write_run(r),
            // At the message's own time (a copy keeps it as it was).
            crate::topic::Record::World(m) => self.world_at(at, m),
            crate::topic::Record::Frame(m) => self.write_frame(at, m),
            crate::topic::Record::Epoch(m) => self.write_epoch(at, m),
            crate::topic::Record::Event(m) => self.write_event(at, m),
            crate::topic::Record::Generation(m) => self.write_generation(at, m),
            crate::topic::Record::Checkpoint(m) => self.write_checkpoint(at, m),
        }
    }

    /// Path being written (`<out>.partial`).
    #[must_use]
    pub fn partial(&self) -> &Path {
        &self.partial
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reader::RunReader;
    use crate::topic::{Record, TopicSet};

    #[test]
    fn header_and_first_world_are_on_disk_before_the_run_ends() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("run.mcap");
        let mut w = RunWriter::create(&out).unwrap();
        w.write_run(&proto::RunInfo {
            schema_version: Some(crate::SCHEMA_VERSION),
            seed: 42,
            ..Default::default()
        })
        .unwrap();
        w.write_world(&proto::World {
            epoch: 3,
            ..Default::default()
        })
        .unwrap();
        // A frame that stays in the open chunk, as if the run were killed now.
        w.write_frame(0, &proto::Frame::default()).unwrap();
        let read: Vec<Record> = RunReader::open(w.partial(), TopicSet::ALL)
            .unwrap()
            .filter_map(Result::ok)
            .map(|m| m.record)
            .collect();
        assert!(
            matches!(&read[..], [Record::Run(r), Record::World(world)] if r.seed == 42 && world.epoch == 3),
            "{read:?}"
        );
        w.finish().unwrap();
    }
}
