//! Streaming, channel-filtered typed reader. Memory is bounded by one chunk, not the file.
//!
//! A complete file is read through its summary section: the chunk indexes say which chunks
//! hold a wanted channel, and the others (frame-only chunks, for a summaries question) are
//! never read or decompressed. A file without a usable summary (a killed run's `.partial`)
//! is read linearly, as far as it goes; the reader then yields one [`ReadError::Truncated`]
//! saying how much it read.
//!
//! Three jobs sit beside the reader, each in its own file: `guards.rs` (limits and checks
//! against hostile input), `last.rs` (the last-message scanner) and `check.rs` (whether a
//! finished file can be trusted).

use std::collections::HashMap;
use std::fs::File;
use std::io::{Cursor, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use mcap::records::Record as McapRecord;
use mcap::records::op;
use mcap::sans_io::indexed_reader::{
    IndexedReadEvent, IndexedReader, IndexedReaderOptions, ReadOrder,
};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader};

use crate::topic::decode;
use crate::topic::{Record, Topic, TopicSet};
use crate::{SCHEMA_VERSION, proto};

mod check;
mod chunk;
mod findings;
mod guards;
mod last;
mod sections;

pub use check::{check_crcs, check_full, check_structure};
pub use findings::{Damage, Verified};
pub use guards::{MIN_RECORD_LIMIT, RECORD_BYTES_PER_FILE_BYTE, RECORD_LENGTH_LIMIT, record_limit};
use guards::{
    check_schema_name, fields_fit, framing, linear_source, plausible, read_full, read_summary,
};
pub use last::last_message;

/// Errors of [`RunReader`].
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        source: std::io::Error,
    },
    /// The file does not start with the MCAP magic.
    #[error("{path} is not an MCAP file (no MCAP magic at the start)")]
    NotMcap {
        /// File concerned.
        path: PathBuf,
    },
    /// The file ends early or is corrupt after some point; everything before it was read.
    #[error(
        "{path} is truncated or corrupt after {messages_read} messages ({detail}); the rest is lost"
    )]
    Truncated {
        /// File concerned.
        path: PathBuf,
        /// Messages read (of every topic, filtered or not) before the damage.
        messages_read: u64,
        /// What the MCAP layer reported.
        detail: String,
    },
    /// The file was written with a schema major version this build cannot read.
    #[error(
        "{path} uses redrock schema version {found}, this build reads major version {supported}; \
         use a redrock release of that major version"
    )]
    UnsupportedSchema {
        /// File concerned.
        path: PathBuf,
        /// Version found (`major.minor` or the schema name).
        found: String,
        /// Major version this build reads.
        supported: u32,
    },
    /// The `/run` header breaks a rule of the validation step: nothing in the file can be
    /// checked against it (see [`crate::validate`]).
    #[error(
        "{path}: log integrity: {violation}; nothing in the file can be checked against this header"
    )]
    BadHeader {
        /// File concerned.
        path: PathBuf,
        /// The rule it breaks.
        violation: crate::violation::Violation,
    },
    /// A message did not decode as its schema.
    #[error("{path}: message {sequence} on {topic} does not decode: {source}")]
    Decode {
        /// File concerned.
        path: PathBuf,
        /// Topic of the message.
        topic: String,
        /// MCAP sequence number.
        sequence: u32,
        /// Protobuf error.
        source: prost::DecodeError,
    },
}

impl ReadError {
    /// True when the file is damaged at this point (cut short, or a message that does not
    /// decode): everything before was read and the rest is lost. Readers of damaged files
    /// keep what they have, warn, and exit 3; other errors mean nothing could be read.
    #[must_use]
    pub fn is_damage(&self) -> bool {
        matches!(self, Self::Truncated { .. } | Self::Decode { .. })
    }
}

impl TopicSet {
    /// Only `/run`.
    pub const RUN: Self = Self {
        run: true,
        ..Self::NONE
    };
    /// Everything but `/frames` and `/genomes`: what summary-level questions need.
    pub const SUMMARIES: Self = Self {
        frames: false,
        genomes: false,
        ..Self::ALL
    };

    fn topic_names(self) -> Vec<&'static str> {
        Topic::ALL
            .into_iter()
            .filter(|&t| self.wants(t))
            .map(Topic::name)
            .collect()
    }

    fn kind(self, topic: &str) -> Option<Topic> {
        Topic::from_name(topic).filter(|&t| self.wants(t))
    }
}

/// A decoded message with its MCAP envelope.
#[derive(Debug, Clone, PartialEq)]
pub struct LogMessage {
    /// MCAP `log_time` (simulated clock, see [`crate::LOG_TIME_NANOS_PER_ITERATION`]).
    pub log_time_nanos: u64,
    /// MCAP sequence number.
    pub sequence: u32,
    /// The message.
    pub record: Record,
}

impl LogMessage {
    /// Topic the message was read from.
    #[must_use]
    pub fn topic(&self) -> &'static str {
        self.record.topic().name()
    }
}

struct ChannelInfo {
    topic: String,
    kind: Option<Topic>,
}

/// How the file is being read.
enum Source {
    /// Record by record from the start: files without a usable summary (killed runs).
    Linear(Box<LinearReader>),
    /// Through the chunk indexes: only chunks holding a wanted channel are read.
    Indexed {
        reader: Box<IndexedReader>,
        /// Compressed bytes of the chunk being loaded (reused).
        buf: Vec<u8>,
    },
}

/// Where a run is read from: a file, or its bytes in memory (tests, fuzzing).
#[derive(Debug, Clone)]
pub enum RunSource {
    /// A file on disk.
    File(PathBuf),
    /// Bytes in memory, named `name` in messages.
    Memory {
        /// Name used in messages, as a path would be.
        name: PathBuf,
        /// The file's bytes.
        bytes: Arc<[u8]>,
    },
}

impl RunSource {
    /// The file's path (or the name of bytes in memory), for messages.
    #[must_use]
    pub fn path(&self) -> &Path {
        match self {
            Self::File(path) | Self::Memory { name: path, .. } => path,
        }
    }

    /// Opens the source, decoding only the topics in `filter` (and, with `log_time_nanos`,
    /// only that range; see [`RunReader::open_range`]).
    pub fn open(
        &self,
        filter: TopicSet,
        log_time_nanos: Option<std::ops::Range<u64>>,
    ) -> Result<RunReader, ReadError> {
        RunReader::open_source(self, filter, log_time_nanos, Mode::Auto)
    }

    /// Opens the source and reads it record by record from its start, ignoring any summary
    /// section: what a killed run's `.partial` gets (for tests and fuzzing of that path).
    pub fn open_linear(&self, filter: TopicSet) -> Result<RunReader, ReadError> {
        RunReader::open_source(self, filter, None, Mode::Linear)
    }
}

impl From<&Path> for RunSource {
    fn from(path: &Path) -> Self {
        Self::File(path.to_path_buf())
    }
}

impl From<&PathBuf> for RunSource {
    fn from(path: &PathBuf) -> Self {
        Self::File(path.clone())
    }
}

impl From<PathBuf> for RunSource {
    fn from(path: PathBuf) -> Self {
        Self::File(path)
    }
}

impl From<&RunSource> for RunSource {
    fn from(source: &RunSource) -> Self {
        source.clone()
    }
}

/// How to read: through the summary when the file has a usable one, or linearly.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Auto,
    Linear,
}

/// What a reader reads bytes from.
trait ReadSeek: Read + Seek + Send {}
impl<T: Read + Seek + Send> ReadSeek for T {}

/// Streams the messages of one run file, in file order.
pub struct RunReader {
    file: Box<dyn ReadSeek>,
    source: Source,
    state: State,
    done: bool,
}

/// What decoding needs, apart from the source (so both can be borrowed at once).
struct State {
    path: PathBuf,
    channels: HashMap<u16, ChannelInfo>,
    filter: TopicSet,
    log_time_nanos: Option<std::ops::Range<u64>>,
    messages_read: u64,
    chunks_loaded: u64,
    chunks_total: u64,
    /// Record bytes the linear reader has produced (decompressed chunks included), and how
    /// many it may produce: a crafted chunk must not make a small file decompress for ever.
    bytes_produced: u64,
    bytes_allowed: u64,
    /// Bytes the linear reader may read (the file's size, or where its framing stops being
    /// sound), and its position in them.
    file_size: u64,
    position: u64,
    /// Why the linear reader stops before the end of the file, if it does.
    framing_cut: Option<String>,
}

/// Decompressed bytes a file may produce per byte of its size (any file may produce
/// [`MIN_BYTES_ALLOWED`]). redrock's zstd chunks expand 2-11x, 50x for a run of idle agents
/// (docs/robustness.md); a file that expands 1024x is a zstd bomb, not a run.
pub const MAX_EXPANSION: u64 = 1024;

/// Decompressed bytes any file may produce, however small.
pub const MIN_BYTES_ALLOWED: u64 = 1 << 20;

impl RunReader {
    /// Opens `path`, decoding only the topics in `filter`.
    pub fn open(path: &Path, filter: TopicSet) -> Result<Self, ReadError> {
        Self::open_range(path, filter, None)
    }

    /// Opens `path`, decoding only the topics in `filter` and, with `log_time_nanos`, only
    /// messages whose `log_time` is in that range. A complete file then loads only the chunks
    /// overlapping the range, so one epoch of a multi-gigabyte file is read in
    /// proportion to the epoch, not the file.
    pub fn open_range(
        path: &Path,
        filter: TopicSet,
        log_time_nanos: Option<std::ops::Range<u64>>,
    ) -> Result<Self, ReadError> {
        Self::open_source(
            &RunSource::File(path.to_path_buf()),
            filter,
            log_time_nanos,
            Mode::Auto,
        )
    }

    fn open_source(
        source: &RunSource,
        filter: TopicSet,
        log_time_nanos: Option<std::ops::Range<u64>>,
        mode: Mode,
    ) -> Result<Self, ReadError> {
        let path = source.path();
        let io_err = |source| ReadError::Io {
            path: path.to_path_buf(),
            source,
        };
        let (mut file, size): (Box<dyn ReadSeek>, u64) = match source {
            RunSource::File(p) => {
                let file = File::open(p).map_err(io_err)?;
                let size = file.metadata().map_err(io_err)?.len();
                (Box::new(file), size)
            }
            RunSource::Memory { bytes, .. } => {
                (Box::new(Cursor::new(Arc::clone(bytes))), bytes.len() as u64)
            }
        };
        let mut magic = [0u8; 8];
        let n = read_full(&mut file, &mut magic).map_err(io_err)?;
        if n < magic.len() || magic != *mcap::MAGIC {
            return Err(ReadError::NotMcap {
                path: path.to_path_buf(),
            });
        }
        let mut channels = HashMap::new();
        let mut chunks_total = 0;
        let summary = match mode {
            Mode::Auto => read_summary(&mut file, size).filter(|s| plausible(s, size)),
            Mode::Linear => None,
        };
        let source = match summary {
            Some(summary) => {
                chunks_total = summary.chunk_indexes.len() as u64;
                for schema in summary.schemas.values() {
                    check_schema_name(&schema.name).map_err(|found| {
                        ReadError::UnsupportedSchema {
                            path: path.to_path_buf(),
                            found,
                            supported: SCHEMA_VERSION.major,
                        }
                    })?;
                }
                for (&id, channel) in &summary.channels {
                    let info = ChannelInfo {
                        topic: channel.topic.clone(),
                        kind: filter.kind(&channel.topic),
                    };
                    channels.insert(id, info);
                }
                let mut options = IndexedReaderOptions::new()
                    .with_order(ReadOrder::File)
                    .include_topics(filter.topic_names())
                    .with_record_length_limit(record_limit(size));
                if let Some(range) = &log_time_nanos {
                    options = options.starting_at(range.start).ending_before(range.end);
                }
                match IndexedReader::new_with_options(&summary, options) {
                    Ok(reader) => Source::Indexed {
                        reader: Box::new(reader),
                        buf: Vec::new(),
                    },
                    Err(_) => {
                        channels.clear();
                        chunks_total = 0;
                        linear_source(&mut file, size).map_err(io_err)?
                    }
                }
            }
            None => linear_source(&mut file, size).map_err(io_err)?,
        };
        let (readable, framing_cut) = match source {
            Source::Linear(_) => {
                let framed = framing(file.as_mut(), size).map_err(io_err)?;
                file.seek(SeekFrom::Start(mcap::MAGIC.len() as u64))
                    .map_err(io_err)?;
                framed
            }
            Source::Indexed { .. } => (size, None),
        };
        Ok(Self {
            file,
            source,
            state: State {
                path: path.to_path_buf(),
                channels,
                filter,
                log_time_nanos,
                messages_read: 0,
                chunks_loaded: 0,
                chunks_total,
                bytes_produced: 0,
                bytes_allowed: size.saturating_mul(MAX_EXPANSION).max(MIN_BYTES_ALLOWED),
                file_size: readable,
                position: mcap::MAGIC.len() as u64,
                framing_cut,
            },
            done: false,
        })
    }

    /// Chunks read and decompressed so far, and the file's chunk count (indexed reads only;
    /// `(0, 0)` when reading linearly). Chunks holding no wanted topic are never loaded.
    #[must_use]
    pub fn chunks_loaded(&self) -> (u64, u64) {
        (self.state.chunks_loaded, self.state.chunks_total)
    }

    /// True when the file is read through its chunk indexes (a complete file); false when it
    /// is read linearly (no usable summary, e.g. a killed run's `.partial`).
    #[must_use]
    pub fn is_indexed(&self) -> bool {
        matches!(self.source, Source::Indexed { .. })
    }

    /// The file being read.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.state.path
    }

    /// Messages read so far: of every topic when reading linearly, of the wanted topics
    /// when reading through the indexes (other chunks are never opened).
    #[must_use]
    pub fn messages_read(&self) -> u64 {
        self.state.messages_read
    }
}

impl State {
    fn truncated(&self, detail: impl Into<String>) -> ReadError {
        ReadError::Truncated {
            path: self.path.clone(),
            messages_read: self.messages_read,
            detail: detail.into(),
        }
    }

    fn unsupported(&self, found: String) -> ReadError {
        ReadError::UnsupportedSchema {
            path: self.path.clone(),
            found,
            supported: SCHEMA_VERSION.major,
        }
    }

    /// Decodes one message if its topic is wanted; `None` to skip it.
    fn message(
        &mut self,
        header: &mcap::records::MessageHeader,
        data: &[u8],
    ) -> Option<Result<LogMessage, ReadError>> {
        self.messages_read += 1;
        if let Some(range) = &self.log_time_nanos
            && !range.contains(&header.log_time)
        {
            return None;
        }
        let info = self.channels.get(&header.channel_id)?;
        let kind = info.kind?;
        let record = match decode(kind, data) {
            Ok(r) => r,
            Err(source) => {
                return Some(Err(ReadError::Decode {
                    path: self.path.clone(),
                    topic: info.topic.clone(),
                    sequence: header.sequence,
                    source,
                }));
            }
        };
        if let Record::Run(run) = &record {
            let version = run.schema_version.unwrap_or_default();
            if version.major != SCHEMA_VERSION.major {
                return Some(Err(
                    self.unsupported(format!("{}.{}", version.major, version.minor))
                ));
            }
        }
        Some(Ok(LogMessage {
            log_time_nanos: header.log_time,
            sequence: header.sequence,
            record,
        }))
    }

    fn next_linear(
        &mut self,
        linear: &mut LinearReader,
        file: &mut dyn ReadSeek,
    ) -> Option<Result<LogMessage, ReadError>> {
        loop {
            let event = match linear.next_event()? {
                Err(e) => {
                    // Reading stopped where the framing pre-scan found the data unsound: say
                    // why, rather than what the MCAP layer saw at the artificial end.
                    let detail = match &self.framing_cut {
                        Some(cut) if self.position >= self.file_size => cut.clone(),
                        _ => e.to_string(),
                    };
                    return Some(Err(self.truncated(detail)));
                }
                Ok(event) => event,
            };
            match event {
                LinearReadEvent::ReadRequest(need) => {
                    // The reader asks for what a record claims; the file has no more than
                    // what is left of it, and a buffer for more would be zeroed for nothing.
                    let left = self.file_size.saturating_sub(self.position);
                    let need = need.min(usize::try_from(left).unwrap_or(usize::MAX));
                    let buf = linear.insert(need);
                    // A read of 0 bytes is the end of the file: retry interrupted reads.
                    let n = loop {
                        match file.read(buf) {
                            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                            other => break other,
                        }
                    };
                    match n {
                        Ok(n) => {
                            self.position += n as u64;
                            linear.notify_read(n);
                        }
                        Err(source) => {
                            let path = self.path.clone();
                            return Some(Err(ReadError::Io { path, source }));
                        }
                    }
                }
                LinearReadEvent::Record { data, opcode } => {
                    // Opcode and length prefix, then the record.
                    self.bytes_produced = self.bytes_produced.saturating_add(9 + data.len() as u64);
                    if self.bytes_produced > self.bytes_allowed {
                        return Some(Err(self.truncated(format!(
                            "its records expand past {} bytes, {MAX_EXPANSION} times the file's size: \
                             a chunk that decompresses without end",
                            self.bytes_allowed
                        ))));
                    }
                    // Only schemas, channels and messages matter here; other records are
                    // not parsed at all (mcap's parser sizes strings by their length prefix).
                    if !matches!(opcode, op::SCHEMA | op::CHANNEL | op::MESSAGE) {
                        continue;
                    }
                    if !fields_fit(opcode, data) {
                        return Some(Err(self.truncated(format!(
                            "a record (opcode {opcode:#04x}) whose fields claim more bytes than it holds"
                        ))));
                    }
                    let record = match mcap::parse_record(opcode, data) {
                        Ok(r) => r,
                        Err(e) => return Some(Err(self.truncated(e.to_string()))),
                    };
                    match record {
                        McapRecord::Schema { header, .. } => {
                            if let Err(found) = check_schema_name(&header.name) {
                                return Some(Err(self.unsupported(found)));
                            }
                        }
                        McapRecord::Channel(channel) => {
                            let kind = self.filter.kind(&channel.topic);
                            let info = ChannelInfo {
                                topic: channel.topic,
                                kind,
                            };
                            self.channels.insert(channel.id, info);
                        }
                        McapRecord::Message { header, data } => {
                            if let Some(item) = self.message(&header, &data) {
                                return Some(item);
                            }
                        }
                        _ => {}
                    }
                }
            }
        }
    }

    fn next_indexed(
        &mut self,
        reader: &mut IndexedReader,
        buf: &mut Vec<u8>,
        file: &mut dyn ReadSeek,
    ) -> Option<Result<LogMessage, ReadError>> {
        loop {
            let (offset, length) = match reader.next_event()? {
                Err(e) => return Some(Err(self.truncated(e.to_string()))),
                Ok(IndexedReadEvent::Message { header, data }) => {
                    if let Some(item) = self.message(&header, data) {
                        return Some(item);
                    }
                    continue;
                }
                Ok(IndexedReadEvent::ReadChunkRequest { offset, length }) => (offset, length),
            };
            self.chunks_loaded += 1;
            buf.resize(length, 0);
            let read = file
                .seek(SeekFrom::Start(offset))
                .and_then(|_| file.read_exact(buf));
            if let Err(e) = read {
                return Some(Err(self.truncated(format!("chunk at byte {offset}: {e}"))));
            }
            if let Err(e) = reader.insert_chunk_record_data(offset, buf) {
                return Some(Err(self.truncated(format!("chunk at byte {offset}: {e}"))));
            }
        }
    }
}

impl Iterator for RunReader {
    type Item = Result<LogMessage, ReadError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let item = match &mut self.source {
            Source::Linear(linear) => self.state.next_linear(linear, self.file.as_mut()),
            Source::Indexed { reader, buf } => {
                self.state.next_indexed(reader, buf, self.file.as_mut())
            }
        };
        // The stream ends at its end or at its first error.
        if !matches!(item, Some(Ok(_))) {
            self.done = true;
        }
        item
    }
}

/// Reads just the `/run` record of a file (the first message).
pub fn read_run_info(path: &Path) -> Result<proto::RunInfo, ReadError> {
    let reader = RunReader::open(path, TopicSet::RUN)?;
    for msg in reader {
        if let Record::Run(run) = msg?.record {
            return Ok(run);
        }
    }
    Err(ReadError::Truncated {
        path: path.to_path_buf(),
        messages_read: 0,
        detail: "no /run record".to_owned(),
    })
}

#[cfg(test)]
mod tests;
