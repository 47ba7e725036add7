//! Streaming, channel-filtered typed reader. Memory is bounded by one chunk, not the file.
//!
//! A complete file is read through its summary section: the chunk indexes say which chunks
//! hold a wanted channel, and the others (frame-only chunks, for a summaries question) are
//! never read or decompressed. A file without a usable summary (a killed run's `.partial`)
//! is read linearly, as far as it goes; the reader then yields one [`ReadError::Truncated`]
//! saying how much it read.

use std::collections::HashMap;
use std::fs::File;
use std::io::{Cursor, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use mcap::records::Record as McapRecord;
use mcap::sans_io::indexed_reader::{
    IndexedReadEvent, IndexedReader, IndexedReaderOptions, ReadOrder,
};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader};
use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};
use prost::Message;

use crate::{SCHEMA_VERSION, proto, topics};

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
        violation: crate::validate::Violation,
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

/// Which topics to decode. Messages of other topics are skipped without decoding.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(clippy::struct_excessive_bools)]
pub struct TopicSet {
    /// `/run`.
    pub run: bool,
    /// `/world`.
    pub world: bool,
    /// `/frames`.
    pub frames: bool,
    /// `/epochs`.
    pub epochs: bool,
    /// `/events`.
    pub events: bool,
    /// `/generations`.
    pub generations: bool,
    /// `/genomes`.
    pub genomes: bool,
}

impl TopicSet {
    /// No topic: a start for `TopicSet { frames: true, ..TopicSet::NONE }`.
    pub const NONE: Self = Self {
        run: false,
        world: false,
        frames: false,
        epochs: false,
        events: false,
        generations: false,
        genomes: false,
    };
    /// Every topic.
    pub const ALL: Self = Self {
        run: true,
        world: true,
        frames: true,
        epochs: true,
        events: true,
        generations: true,
        genomes: true,
    };
    /// Only `/run`.
    pub const RUN: Self = Self {
        run: true,
        ..Self::NONE
    };
    /// Everything but `/frames` and `/genomes`: what summary-level questions need.
    pub const SUMMARIES: Self = Self {
        run: true,
        world: true,
        frames: false,
        epochs: true,
        events: true,
        generations: true,
        genomes: false,
    };

    fn topic_names(self) -> Vec<&'static str> {
        [
            (topics::RUN, self.run),
            (topics::WORLD, self.world),
            (topics::FRAMES, self.frames),
            (topics::EPOCHS, self.epochs),
            (topics::EVENTS, self.events),
            (topics::GENERATIONS, self.generations),
            (topics::GENOMES, self.genomes),
        ]
        .into_iter()
        .filter_map(|(t, wanted)| wanted.then_some(t))
        .collect()
    }

    fn kind(self, topic: &str) -> Option<TopicKind> {
        let (kind, wanted) = match topic {
            topics::RUN => (TopicKind::Run, self.run),
            topics::WORLD => (TopicKind::World, self.world),
            topics::FRAMES => (TopicKind::Frames, self.frames),
            topics::EPOCHS => (TopicKind::Epochs, self.epochs),
            topics::EVENTS => (TopicKind::Events, self.events),
            topics::GENERATIONS => (TopicKind::Generations, self.generations),
            topics::GENOMES => (TopicKind::Genomes, self.genomes),
            _ => return None,
        };
        wanted.then_some(kind)
    }
}

#[derive(Debug, Clone, Copy)]
enum TopicKind {
    Run,
    World,
    Frames,
    Epochs,
    Events,
    Generations,
    Genomes,
}

/// A decoded message.
#[derive(Debug, Clone, PartialEq)]
#[allow(
    clippy::large_enum_variant,
    reason = "an epoch summary (23 per-agent columns) is the largest; moving 416 instead of \
              168 bytes per frame is noise beside decoding it, and a box would allocate"
)]
pub enum Record {
    /// `/run`.
    Run(proto::RunInfo),
    /// `/world`.
    World(proto::World),
    /// `/frames`.
    Frame(proto::Frame),
    /// `/epochs`.
    Epoch(proto::EpochSummary),
    /// `/events`.
    Event(proto::Event),
    /// `/generations`.
    Generation(proto::GenerationSummary),
    /// `/genomes`.
    Checkpoint(proto::Checkpoint),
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
        match self.record {
            Record::Run(_) => topics::RUN,
            Record::World(_) => topics::WORLD,
            Record::Frame(_) => topics::FRAMES,
            Record::Epoch(_) => topics::EPOCHS,
            Record::Event(_) => topics::EVENTS,
            Record::Generation(_) => topics::GENERATIONS,
            Record::Checkpoint(_) => topics::GENOMES,
        }
    }
}

struct ChannelInfo {
    topic: String,
    kind: Option<TopicKind>,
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

    /// Validates the messages before they are yielded (see [`crate::validate`]).
    #[must_use]
    pub fn validated(self, validator: crate::validate::Validator) -> crate::ValidatedReader {
        crate::ValidatedReader::new(self, validator)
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

/// Largest record the reader accepts (a message, or a chunk's compressed or decompressed
/// data): a corrupt length field must not allocate gigabytes. redrock's chunks are 1 MiB and
/// its largest messages (a 4096^2 world's rock cells) tens of MiB.
pub const RECORD_LENGTH_LIMIT: usize = 256 << 20;

/// Largest record a file of `size` bytes may hold: [`RECORD_LENGTH_LIMIT`], and at most
/// [`RECORD_BYTES_PER_FILE_BYTE`] times the file (at least [`MIN_RECORD_LIMIT`]). The mcap
/// readers allocate a record's claimed length before reading it; this keeps a small file's
/// claims small. A redrock record is at most a few times its compressed size.
#[must_use]
pub fn record_limit(size: u64) -> usize {
    let by_size =
        usize::try_from(size.saturating_mul(RECORD_BYTES_PER_FILE_BYTE)).unwrap_or(usize::MAX);
    by_size.clamp(MIN_RECORD_LIMIT, RECORD_LENGTH_LIMIT)
}

/// See [`record_limit`].
pub const RECORD_BYTES_PER_FILE_BYTE: u64 = 16;

/// See [`record_limit`]: a 1 MiB chunk of idle agents compresses 50x, so a tiny file may
/// still hold one.
pub const MIN_RECORD_LIMIT: usize = 4 << 20;

/// How far the top-level records of a file are soundly framed, and why not further: an
/// uncompressed chunk whose records overrun it (mcap's linear reader would then read past
/// the chunk, and its arithmetic underflow). redrock writes zstd chunks; other tools may
/// rewrite a file without compression.
fn framing(file: &mut dyn ReadSeek, size: u64) -> std::io::Result<(u64, Option<String>)> {
    // Opcode and length of a record, then a chunk's fixed header up to its compression name.
    const RECORD_HEAD: u64 = 9;
    const CHUNK_HEAD: u64 = 8 + 8 + 8 + 4 + 4;
    let mut pos = mcap::MAGIC.len() as u64;
    while pos + RECORD_HEAD <= size {
        let mut head = [0u8; RECORD_HEAD as usize];
        file.seek(SeekFrom::Start(pos))?;
        file.read_exact(&mut head)?;
        let len = u64::from_le_bytes(head[1..].try_into().unwrap_or([0xff; 8]));
        let end = (pos + RECORD_HEAD).checked_add(len);
        // A chunk is checked even if the file ends inside it: the reader streams its records.
        let body_at = pos + RECORD_HEAD + CHUNK_HEAD + 8;
        if head[0] == CHUNK && len >= CHUNK_HEAD + 8 && body_at <= size {
            let mut fixed = [0u8; CHUNK_HEAD as usize + 8];
            file.read_exact(&mut fixed)?;
            let name_len = u32::from_le_bytes(fixed[28..32].try_into().unwrap_or([0xff; 4]));
            if name_len == 0 {
                let declared = u64::from_le_bytes(fixed[32..40].try_into().unwrap_or([0xff; 8]));
                let in_record = len - CHUNK_HEAD - 8;
                // The reader takes a record's header from the file even where it runs past
                // the chunk: look that far too.
                let available = declared
                    .min(in_record)
                    .saturating_add(RECORD_HEAD)
                    .min(size - body_at);
                let mut body = vec![0u8; usize::try_from(available).unwrap_or(0)];
                file.read_exact(&mut body)?;
                if declared > in_record || !records_within(&body, declared) {
                    let cut = format!(
                        "the uncompressed chunk at byte {pos} holds records that overrun it"
                    );
                    return Ok((pos, Some(cut)));
                }
            }
        }
        match end.filter(|&end| end <= size) {
            Some(end) => pos = end,
            // Cut short: the MCAP layer says so itself.
            None => break,
        }
    }
    Ok((size, None))
}

/// Whether the records in `data` (the first bytes of a chunk's `declared` bytes of records;
/// the file may end before the rest) each end within `declared`: a record the file holds
/// whole but that ends past its chunk is what mcap's linear reader mishandles.
fn records_within(data: &[u8], declared: u64) -> bool {
    let mut at = 0u64;
    while at < declared {
        let Some(head) = usize::try_from(at)
            .ok()
            .and_then(|i| data.get(i..i.checked_add(9)?))
        else {
            // The file ends here: the reader stops at its end before it could overrun.
            return true;
        };
        let len = u64::from_le_bytes(head[1..].try_into().unwrap_or([0xff; 8]));
        match (at + 9).checked_add(len) {
            Some(next) if next <= declared => at = next,
            _ => return false,
        }
    }
    true
}

/// The opcode of a chunk record.
const CHUNK: u8 = 0x06;

fn linear_source(file: &mut dyn ReadSeek, size: u64) -> std::io::Result<Source> {
    file.seek(SeekFrom::Start(mcap::MAGIC.len() as u64))?;
    let options = mcap::sans_io::linear_reader::LinearReaderOptions::default()
        .with_skip_start_magic(true)
        .with_record_length_limit(record_limit(size));
    Ok(Source::Linear(Box::new(LinearReader::new_with_options(
        options,
    ))))
}

/// MCAP record opcodes.
mod op {
    pub const HEADER: u8 = 0x01;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const CHUNK_INDEX: u8 = 0x08;
    pub const ATTACHMENT: u8 = 0x09;
    pub const ATTACHMENT_INDEX: u8 = 0x0A;
    pub const STATISTICS: u8 = 0x0B;
    pub const METADATA: u8 = 0x0C;
    pub const METADATA_INDEX: u8 = 0x0D;
    pub const FOOTER: u8 = 0x02;
}

/// A cursor over a record's fields that checks each length prefix against what is left.
struct Fields<'a>(&'a [u8]);

impl Fields<'_> {
    fn skip(&mut self, n: u64) -> Option<()> {
        self.0 = self.0.get(usize::try_from(n).ok()?..)?;
        Some(())
    }

    fn len32(&mut self) -> Option<u64> {
        let b: [u8; 4] = self.0.get(..4)?.try_into().ok()?;
        self.0 = &self.0[4..];
        Some(u64::from(u32::from_le_bytes(b)))
    }

    fn len64(&mut self) -> Option<u64> {
        let b: [u8; 8] = self.0.get(..8)?.try_into().ok()?;
        self.0 = &self.0[8..];
        Some(u64::from_le_bytes(b))
    }

    /// A string or byte array with a u32 length prefix.
    fn bytes(&mut self) -> Option<()> {
        let n = self.len32()?;
        self.skip(n)
    }

    /// A map of strings, with a u32 length prefix in bytes.
    fn string_map(&mut self) -> Option<()> {
        let n = self.len32()?;
        let mut map = Fields(self.0.get(..usize::try_from(n).ok()?)?);
        self.skip(n)?;
        while !map.0.is_empty() {
            map.bytes()?;
            map.bytes()?;
        }
        Some(())
    }
}

/// Whether every length-prefixed field of an MCAP record fits in the record: mcap's parser
/// reserves a string's claimed length before reading it, so a 100-byte record claiming a
/// 4 GB topic would allocate 4 GB.
fn fields_fit(opcode: u8, data: &[u8]) -> bool {
    let mut f = Fields(data);
    let fits = match opcode {
        op::HEADER => f.bytes().and_then(|()| f.bytes()),
        op::SCHEMA => f
            .skip(2)
            .and_then(|()| f.bytes())
            .and_then(|()| f.bytes())
            .and_then(|()| f.bytes()),
        op::CHANNEL => f
            .skip(4)
            .and_then(|()| f.bytes())
            .and_then(|()| f.bytes())
            .and_then(|()| f.string_map()),
        op::MESSAGE_INDEX => f.skip(2).and_then(|()| f.bytes()),
        op::CHUNK_INDEX => f
            .skip(32)
            .and_then(|()| f.bytes())
            .and_then(|()| f.skip(8))
            .and_then(|()| f.bytes()),
        op::ATTACHMENT => f
            .skip(16)
            .and_then(|()| f.bytes())
            .and_then(|()| f.bytes())
            .and_then(|()| f.len64())
            .and_then(|n| f.skip(n)),
        op::ATTACHMENT_INDEX => f.skip(40).and_then(|()| f.bytes()).and_then(|()| f.bytes()),
        op::STATISTICS => f.skip(42).and_then(|()| f.bytes()),
        op::METADATA => f.bytes().and_then(|()| f.string_map()),
        op::METADATA_INDEX => f.skip(16).and_then(|()| f.bytes()),
        // Fixed-size records, and records no parser sizes by a prefix.
        _ => Some(()),
    };
    fits.is_some()
}

/// Whether every record of the summary section (from the footer's `summary_start` to the
/// footer) is whole and its fields fit (see [`fields_fit`]); read before mcap's summary
/// reader parses them.
fn summary_fits(file: &mut dyn ReadSeek, size: u64) -> Option<bool> {
    // Footer record (opcode, length, 20 bytes) and the closing magic.
    const FOOTER_BYTES: u64 = 1 + 8 + 20;
    let footer_at = size.checked_sub(FOOTER_BYTES + mcap::MAGIC.len() as u64)?;
    let mut footer = [0u8; FOOTER_BYTES as usize];
    file.seek(SeekFrom::Start(footer_at)).ok()?;
    file.read_exact(&mut footer).ok()?;
    if footer[0] != op::FOOTER {
        return Some(false);
    }
    let summary_start = u64::from_le_bytes(footer[9..17].try_into().ok()?);
    if summary_start == 0 {
        return Some(true);
    }
    let len = footer_at.checked_sub(summary_start)?;
    if len > RECORD_LENGTH_LIMIT as u64 {
        return Some(false);
    }
    let mut section = vec![0u8; usize::try_from(len).ok()?];
    file.seek(SeekFrom::Start(summary_start)).ok()?;
    file.read_exact(&mut section).ok()?;
    let mut rest = Fields(&section);
    while !rest.0.is_empty() {
        let opcode = *rest.0.first()?;
        rest.skip(1)?;
        let n = rest.len64()?;
        let data = rest.0.get(..usize::try_from(n).ok()?)?;
        if !fields_fit(opcode, data) {
            return Some(false);
        }
        rest.skip(n)?;
    }
    Some(true)
}

/// The summary section of a complete file; `None` when there is none or it is damaged
/// (the caller then reads linearly, which finds and reports any damage itself).
fn read_summary(file: &mut dyn ReadSeek, size: u64) -> Option<mcap::Summary> {
    if summary_fits(file, size) != Some(true) {
        return None;
    }
    file.seek(SeekFrom::Start(mcap::MAGIC.len() as u64)).ok()?;
    let options = SummaryReaderOptions::default()
        .with_file_size(size)
        .with_record_length_limit(record_limit(size));
    let mut reader = SummaryReader::new_with_options(options);
    while let Some(event) = reader.next_event() {
        match event.ok()? {
            SummaryReadEvent::ReadRequest(need) => {
                let n = file.read(reader.insert(need)).ok()?;
                reader.notify_read(n);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let pos = file.seek(to).ok()?;
                reader.notify_seeked(pos);
            }
        }
    }
    reader.finish()
}

/// Whether the summary's chunk indexes describe chunks that can be in this file: each lies
/// inside it, none overlaps another, and together they decompress to at most
/// [`MAX_EXPANSION`] times the file. A crafted index could otherwise make the indexed reader
/// load one chunk millions of times, or allocate what a chunk claims to expand to; the
/// linear reader, which reads what is there, is used instead.
fn plausible(summary: &mcap::Summary, size: u64) -> bool {
    if summary.chunk_indexes.is_empty() {
        return false;
    }
    let mut spans: Vec<(u64, u64)> = Vec::with_capacity(summary.chunk_indexes.len());
    let mut decompressed = 0u64;
    for c in &summary.chunk_indexes {
        let Some(end) = c.chunk_start_offset.checked_add(c.chunk_length) else {
            return false;
        };
        if end > size || c.compressed_size > c.chunk_length {
            return false;
        }
        decompressed = decompressed.saturating_add(c.uncompressed_size);
        spans.push((c.chunk_start_offset, end));
    }
    spans.sort_unstable();
    let disjoint = spans.windows(2).all(|w| w[0].1 <= w[1].0);
    disjoint && decompressed <= size.saturating_mul(MAX_EXPANSION).max(MIN_BYTES_ALLOWED)
}

fn read_full(file: &mut dyn ReadSeek, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut filled = 0;
    while filled < buf.len() {
        match file.read(&mut buf[filled..]) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(filled)
}

fn check_schema_name(name: &str) -> Result<(), String> {
    // Names look like `redrock.v1.Frame`: the package carries the major version.
    match name.strip_prefix("redrock.v") {
        Some(rest) => {
            let major = rest.split('.').next().unwrap_or_default();
            if major == SCHEMA_VERSION.major.to_string() {
                Ok(())
            } else {
                Err(format!("{major} (schema {name})"))
            }
        }
        None => Ok(()),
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

fn decode(kind: TopicKind, data: &[u8]) -> Result<Record, prost::DecodeError> {
    Ok(match kind {
        TopicKind::Run => Record::Run(proto::RunInfo::decode(data)?),
        TopicKind::World => Record::World(proto::World::decode(data)?),
        TopicKind::Frames => Record::Frame(proto::Frame::decode(data)?),
        TopicKind::Epochs => Record::Epoch(proto::EpochSummary::decode(data)?),
        TopicKind::Events => Record::Event(proto::Event::decode(data)?),
        TopicKind::Generations => Record::Generation(proto::GenerationSummary::decode(data)?),
        TopicKind::Genomes => Record::Checkpoint(proto::Checkpoint::decode(data)?),
    })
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

/// A chunk found by [`last_message`]'s scan: where its record body lies, and the channels
/// its message indexes name (empty: none were written, e.g. the file ends right after it).
struct ScannedChunk {
    body_offset: u64,
    body_length: u64,
    channels: Vec<u16>,
}

/// The last message of the topics in `filter`, read without reading the file: a scan of
/// the record headers (seeking past every body) finds the complete chunks, and the message
/// indexes after each say which channels it holds, so only the chunks that define channels
/// and the last chunk holding a wanted one are read and decompressed. For a running or
/// killed run's `.partial` of any size this costs a few chunks, where [`RunReader`] reads
/// and decompresses everything. The file is taken up to its last complete chunk, as
/// [`RunReader`] reads a cut file. `Ok(None)` when no complete chunk holds such a message.
/// A chunk that does not decompress is a [`ReadError::Truncated`] (read the file with
/// [`RunReader`] to get as far as it goes).
pub fn last_message(path: &Path, filter: TopicSet) -> Result<Option<LogMessage>, ReadError> {
    last_message_counting(path, filter).map(|(m, _)| m)
}

/// [`last_message`] and the number of chunks it decompressed.
fn last_message_counting(
    path: &Path,
    filter: TopicSet,
) -> Result<(Option<LogMessage>, usize), ReadError> {
    let io_err = |source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    };
    let truncated = |detail: String| ReadError::Truncated {
        path: path.to_path_buf(),
        messages_read: 0,
        detail,
    };
    let mut file = File::open(path).map_err(io_err)?;
    let size = file.metadata().map_err(io_err)?.len();
    let mut magic = [0u8; 8];
    if read_full(&mut file, &mut magic).map_err(io_err)? < magic.len() || magic != *mcap::MAGIC {
        return Err(ReadError::NotMcap {
            path: path.to_path_buf(),
        });
    }
    let mut state = State {
        path: path.to_path_buf(),
        channels: HashMap::new(),
        filter,
        log_time_nanos: None,
        messages_read: 0,
        chunks_loaded: 0,
        chunks_total: 0,
        bytes_produced: 0,
        bytes_allowed: size.saturating_mul(MAX_EXPANSION).max(MIN_BYTES_ALLOWED),
        file_size: size,
        position: mcap::MAGIC.len() as u64,
        framing_cut: None,
    };
    // Records are bounded as the readers bound them (docs/robustness.md): a crafted header
    // must not make this allocate what the file does not hold.
    let limit = record_limit(size);
    // Pass 1: record headers. Channel and schema records outside chunks are read.
    let mut chunks: Vec<ScannedChunk> = Vec::new();
    // Where a chunk cut by the end of the file starts: the linear reader decompresses such a
    // chunk as far as it goes, and so does this.
    let mut cut_chunk = None;
    // Whether a record other than a message index followed the last chunk: only then are
    // its message indexes all there (a cut can fall between them).
    let mut indexes_closed = true;
    let mut pos = magic.len() as u64;
    let mut head = [0u8; 9];
    loop {
        if pos + 9 > size {
            break;
        }
        file.seek(SeekFrom::Start(pos)).map_err(io_err)?;
        file.read_exact(&mut head).map_err(io_err)?;
        let opcode = head[0];
        let length = u64::from_le_bytes(head[1..9].try_into().expect("8 bytes"));
        let body = pos + 9;
        // A record cut by the end of the file ends the readable part.
        let Some(end) = body.checked_add(length).filter(|&e| e <= size) else {
            if opcode == mcap::records::op::CHUNK {
                cut_chunk = Some(pos);
            }
            if opcode != mcap::records::op::MESSAGE_INDEX {
                indexes_closed = true;
            }
            break;
        };
        if opcode != mcap::records::op::MESSAGE_INDEX {
            indexes_closed = opcode != mcap::records::op::CHUNK;
        }
        match opcode {
            mcap::records::op::CHUNK => chunks.push(ScannedChunk {
                body_offset: body,
                body_length: length,
                channels: Vec::new(),
            }),
            mcap::records::op::MESSAGE_INDEX if length >= 2 => {
                let mut id = [0u8; 2];
                file.read_exact(&mut id).map_err(io_err)?;
                if let Some(c) = chunks.last_mut() {
                    c.channels.push(u16::from_le_bytes(id));
                }
            }
            mcap::records::op::CHANNEL | mcap::records::op::SCHEMA => {
                let length = usize::try_from(length).unwrap_or(usize::MAX);
                if length > limit {
                    break;
                }
                let mut buf = vec![0u8; length];
                file.read_exact(&mut buf).map_err(io_err)?;
                if !fields_fit(opcode, &buf) {
                    return Err(truncated(format!(
                        "record at byte {pos}: a field claims more than its record"
                    )));
                }
                let record =
                    mcap::parse_record(opcode, &buf).map_err(|e| truncated(e.to_string()))?;
                state.top_level(record)?;
            }
            mcap::records::op::DATA_END | mcap::records::op::FOOTER => break,
            _ => {}
        }
        pos = end;
    }
    if !indexes_closed && let Some(c) = chunks.last_mut() {
        // Unknown: pass 3 reads it.
        c.channels.clear();
    }
    let mut decompressed = 0usize;
    let mut buf = Vec::new();
    // Pass 2: the channels, from the first chunks, until every channel a message index
    // names is known (all are usually defined in the first chunk).
    let named: std::collections::BTreeSet<u16> = chunks
        .iter()
        .flat_map(|c| c.channels.iter().copied())
        .collect();
    for chunk in &chunks {
        if named.iter().all(|id| state.channels.contains_key(id)) {
            break;
        }
        decompressed += 1;
        for record in chunk_records(path, &mut file, &mut buf, chunk, limit)? {
            state.top_level(record)?;
        }
    }
    // Pass 3: the cut chunk at the end, if any, then from the last complete chunk back, the
    // first holding a wanted channel (or not saying).
    if let Some(from) = cut_chunk {
        decompressed += 1;
        if let Some(message) =
            state.last_wanted(cut_chunk_records(path, &mut file, from, limit)?)?
        {
            return Ok((message, decompressed));
        }
    }
    for chunk in chunks.iter().rev() {
        let holds = chunk.channels.is_empty() || chunk.channels.iter().any(|&id| state.wanted(id));
        if !holds {
            continue;
        }
        decompressed += 1;
        if let Some(message) =
            state.last_wanted(chunk_records(path, &mut file, &mut buf, chunk, limit)?)?
        {
            return Ok((message, decompressed));
        }
    }
    Ok((None, decompressed))
}

/// The records a linear read finds from byte `from` (a chunk cut by the end of the file) up
/// to the cut.
fn cut_chunk_records(
    path: &Path,
    file: &mut File,
    from: u64,
    limit: usize,
) -> Result<Vec<McapRecord<'static>>, ReadError> {
    let io_err = |source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    };
    file.seek(SeekFrom::Start(from)).map_err(io_err)?;
    let options = mcap::sans_io::linear_reader::LinearReaderOptions::default()
        .with_skip_start_magic(true)
        .with_record_length_limit(limit);
    let mut linear = LinearReader::new_with_options(options);
    let mut records = Vec::new();
    while let Some(event) = linear.next_event() {
        match event {
            // The cut: everything before it was taken.
            Err(_) => break,
            Ok(LinearReadEvent::ReadRequest(need)) => {
                let buf = linear.insert(need);
                match file.read(buf) {
                    Ok(n) => linear.notify_read(n),
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => linear.notify_read(0),
                    Err(source) => return Err(io_err(source)),
                }
            }
            Ok(LinearReadEvent::Record { data, opcode }) => {
                match mcap::parse_record(opcode, data) {
                    Ok(record) => records.push(record.into_owned()),
                    Err(_) => break,
                }
            }
        }
    }
    Ok(records)
}

/// The records of one scanned chunk, read and decompressed.
fn chunk_records(
    path: &Path,
    file: &mut File,
    buf: &mut Vec<u8>,
    chunk: &ScannedChunk,
    limit: usize,
) -> Result<Vec<McapRecord<'static>>, ReadError> {
    let at = chunk.body_offset;
    let bad = |detail: String| ReadError::Truncated {
        path: path.to_path_buf(),
        messages_read: 0,
        detail: format!("chunk at byte {at}: {detail}"),
    };
    let length = usize::try_from(chunk.body_length).unwrap_or(usize::MAX);
    if length > limit {
        return Err(bad(format!(
            "{length} bytes, over the record limit {limit}"
        )));
    }
    buf.resize(length, 0);
    file.seek(SeekFrom::Start(at))
        .and_then(|_| file.read_exact(buf))
        .map_err(|source| ReadError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    let McapRecord::Chunk { header, data } =
        mcap::parse_record(mcap::records::op::CHUNK, buf).map_err(|e| bad(e.to_string()))?
    else {
        return Err(bad("not a chunk".to_owned()));
    };
    if usize::try_from(header.uncompressed_size).map_or(true, |n| n > limit) {
        return Err(bad(format!(
            "claims {} bytes uncompressed, over the record limit {limit}",
            header.uncompressed_size
        )));
    }
    mcap::read::ChunkReader::new(header, &data)
        .map_err(|e| bad(e.to_string()))?
        .map(|r| {
            r.map(McapRecord::into_owned)
                .map_err(|e| bad(e.to_string()))
        })
        .collect()
}

impl State {
    /// Whether channel `id` is known and of a wanted topic.
    fn wanted(&self, id: u16) -> bool {
        self.channels.get(&id).is_some_and(|c| c.kind.is_some())
    }

    /// The last wanted message among `records` (one chunk's), decoded, taking in the
    /// schema and channel records on the way ([`last_message`]). Outer `None`: no wanted
    /// message in these records (look further back); inner: what [`State::message`] gives.
    #[allow(
        clippy::option_option,
        reason = "the two levels mean different things: found here, and decoded"
    )]
    fn last_wanted(
        &mut self,
        records: Vec<McapRecord<'static>>,
    ) -> Result<Option<Option<LogMessage>>, ReadError> {
        let mut last = None;
        for record in records {
            match record {
                McapRecord::Message { header, data } if self.wanted(header.channel_id) => {
                    last = Some((header, data));
                }
                other => self.top_level(other)?,
            }
        }
        last.map(|(header, data)| self.message(&header, &data).transpose())
            .transpose()
    }

    /// Takes in a schema (checked) or channel record; ignores the others.
    fn top_level(&mut self, record: McapRecord<'_>) -> Result<(), ReadError> {
        match record {
            McapRecord::Schema { header, .. } => {
                check_schema_name(&header.name).map_err(|found| self.unsupported(found))
            }
            McapRecord::Channel(channel) => {
                let kind = self.filter.kind(&channel.topic);
                self.channels.insert(
                    channel.id,
                    ChannelInfo {
                        topic: channel.topic,
                        kind,
                    },
                );
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

/// What a check of a finished run file found wrong, in words.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct Damage(pub String);

/// What a full check went through.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Verified {
    /// File size.
    pub bytes: u64,
    /// Chunks whose CRC was checked and which were decompressed.
    pub chunks: u64,
    /// Messages decoded.
    pub messages: u64,
}

/// The cheap structural check of a finished file (`experiment status`, `--resume`): the
/// MCAP magic at both ends, a footer record, a summary section inside the file whose records
/// are whole and parse, and chunk indexes that can describe this file. It reads the first
/// and last bytes and the summary section, never a chunk: a flipped byte inside a chunk
/// passes it ([`check_full`] finds that).
pub fn check_structure(path: &Path) -> Result<(), Damage> {
    let mut file = File::open(path).map_err(|e| Damage(format!("cannot open: {e}")))?;
    let size = file
        .metadata()
        .map_err(|e| Damage(format!("cannot stat: {e}")))?
        .len();
    let magic = mcap::MAGIC.len() as u64;
    if size < 2 * magic {
        return Err(Damage(format!("{size} bytes: too short for an MCAP file")));
    }
    let mut head = [0u8; 8];
    file.read_exact(&mut head)
        .map_err(|e| Damage(format!("cannot read the start: {e}")))?;
    if head != *mcap::MAGIC {
        return Err(Damage("no MCAP magic at the start".to_owned()));
    }
    let mut tail = [0u8; 8];
    file.seek(SeekFrom::Start(size - magic))
        .and_then(|_| file.read_exact(&mut tail))
        .map_err(|e| Damage(format!("cannot read the end: {e}")))?;
    if tail != *mcap::MAGIC {
        return Err(Damage(
            "no MCAP magic at the end (cut short, or written over)".to_owned(),
        ));
    }
    match summary_fits(&mut file, size) {
        None => return Err(Damage("no footer record before the end magic".to_owned())),
        Some(false) => {
            return Err(Damage(
                "the footer or the summary section it points to is damaged".to_owned(),
            ));
        }
        Some(true) => {}
    }
    let summary = read_summary(&mut file, size)
        .ok_or_else(|| Damage("the summary section does not parse".to_owned()))?;
    if !plausible(&summary, size) {
        return Err(Damage(
            "the chunk indexes do not describe this file (missing, outside it, or overlapping)"
                .to_owned(),
        ));
    }
    Ok(())
}

/// The full check (`experiment verify`): [`check_structure`], then every chunk the summary
/// indexes read whole, its size checked against the index and the file, decompressed
/// within that size and its CRC compared, and every message in it decoded by its channel's
/// schema; the messages are counted against the summary's statistics (a message outside
/// the indexed chunks, which redrock never writes, shows as a difference).
pub fn check_full(path: &Path) -> Result<Verified, Damage> {
    check_structure(path)?;
    let mut file = File::open(path).map_err(|e| Damage(format!("cannot open: {e}")))?;
    let size = file
        .metadata()
        .map_err(|e| Damage(format!("cannot stat: {e}")))?
        .len();
    let summary = read_summary(&mut file, size)
        .ok_or_else(|| Damage("the summary section does not parse".to_owned()))?;
    let kinds: HashMap<u16, Option<TopicKind>> = summary
        .channels
        .iter()
        .map(|(&id, c)| (id, TopicSet::ALL.kind(&c.topic)))
        .collect();
    let mut messages = 0u64;
    for (k, c) in summary.chunk_indexes.iter().enumerate() {
        let at = |why: String| {
            Damage(format!(
                "chunk {k} (at byte {}): {why}",
                c.chunk_start_offset
            ))
        };
        let records = check_chunk(&mut file, c).map_err(at)?;
        messages += decode_chunk(&records, &kinds).map_err(at)?;
    }
    if let Some(stats) = &summary.stats
        && stats.message_count != messages
    {
        return Err(Damage(format!(
            "{messages} messages in the indexed chunks, {} in the summary's statistics",
            stats.message_count
        )));
    }
    Ok(Verified {
        bytes: size,
        chunks: summary.chunk_indexes.len() as u64,
        messages,
    })
}

/// Decodes every message record of a decompressed chunk; returns how many there were.
fn decode_chunk(records: &[u8], kinds: &HashMap<u16, Option<TopicKind>>) -> Result<u64, String> {
    let mut rest = Fields(records);
    let mut n = 0u64;
    while !rest.0.is_empty() {
        let opcode = *rest.0.first().ok_or("cut")?;
        rest.skip(1).ok_or("cut")?;
        let len = rest
            .len64()
            .ok_or_else(|| format!("record {n}: cut in its length"))?;
        let body = rest
            .0
            .get(..usize::try_from(len).map_err(|_| "too long".to_owned())?)
            .ok_or_else(|| format!("a record of {len} bytes runs past the chunk's end"))?;
        rest.skip(len).ok_or("cut")?;
        if opcode != op::MESSAGE {
            continue;
        }
        // Channel id (2), sequence (4), log time (8), publish time (8), then the data.
        let (head, data) = body
            .split_at_checked(22)
            .ok_or_else(|| format!("message {n}: {len} bytes, shorter than its header"))?;
        let channel = u16::from_le_bytes([head[0], head[1]]);
        match kinds.get(&channel) {
            None => {
                return Err(format!(
                    "message {n} is on channel {channel}, which the summary does not list"
                ));
            }
            Some(Some(kind)) => {
                decode(*kind, data).map_err(|e| format!("message {n} does not decode: {e}"))?;
            }
            Some(None) => {} // a topic redrock does not define: its bytes are not checked
        }
        n += 1;
    }
    Ok(n)
}

/// Reads one chunk record at its index's offset and checks it: opcode, lengths, the
/// compression, the decompressed size and the CRC of the decompressed records.
fn check_chunk(file: &mut File, c: &mcap::records::ChunkIndex) -> Result<Vec<u8>, String> {
    let len = usize::try_from(c.chunk_length).map_err(|_| "too long".to_owned())?;
    if len > RECORD_LENGTH_LIMIT {
        return Err(format!("{len} bytes, over the record limit"));
    }
    let mut record = vec![0u8; len];
    file.seek(SeekFrom::Start(c.chunk_start_offset))
        .and_then(|_| file.read_exact(&mut record))
        .map_err(|e| format!("cannot read: {e}"))?;
    let mut f = Fields(&record);
    let opcode = *f.0.first().ok_or("empty")?;
    if opcode != CHUNK {
        return Err(format!("opcode {opcode:#04x}, not a chunk"));
    }
    f.skip(1).ok_or("cut")?;
    let body_len = f.len64().ok_or("cut before its length")?;
    if body_len.checked_add(9) != Some(c.chunk_length) {
        return Err(format!(
            "its record says {body_len} bytes, the index {}",
            c.chunk_length
        ));
    }
    f.skip(16).ok_or("cut in its times")?;
    let uncompressed = f.len64().ok_or("cut in its size")?;
    let crc = u32::try_from(f.len32().ok_or("cut in its CRC")?).unwrap_or(0);
    let compression_len = f.len32().ok_or("cut in its compression")?;
    let compression =
        f.0.get(..usize::try_from(compression_len).map_err(|_| "too long".to_owned())?)
            .ok_or("cut in its compression")?;
    f.skip(compression_len).ok_or("cut in its compression")?;
    let data_len = f.len64().ok_or("cut in its records' length")?;
    let data =
        f.0.get(..usize::try_from(data_len).map_err(|_| "too long".to_owned())?)
            .ok_or("its records run past its end")?;
    if uncompressed != c.uncompressed_size {
        return Err(format!(
            "{uncompressed} bytes uncompressed, the index says {}",
            c.uncompressed_size
        ));
    }
    let bound = usize::try_from(uncompressed).map_err(|_| "too large".to_owned())?;
    if uncompressed > (c.chunk_length.saturating_mul(MAX_EXPANSION)).max(MIN_BYTES_ALLOWED) {
        return Err(format!("{uncompressed} bytes uncompressed: implausible"));
    }
    let records = match compression {
        b"" => data.to_vec(),
        b"zstd" => {
            zstd::bulk::decompress(data, bound).map_err(|e| format!("does not decompress: {e}"))?
        }
        other => {
            return Err(format!(
                "compression {:?}, not one redrock writes",
                String::from_utf8_lossy(other)
            ));
        }
    };
    if records.len() != bound {
        return Err(format!(
            "decompresses to {} bytes, not {uncompressed}",
            records.len()
        ));
    }
    if crc != 0 && crc32fast::hash(&records) != crc {
        return Err(format!(
            "CRC mismatch: recorded {crc:#010x}, computed {:#010x}",
            crc32fast::hash(&records)
        ));
    }
    Ok(records)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::RunWriter;

    fn sample(path: &Path, frames: u32) {
        let mut w = RunWriter::create_with_chunk_size(path, 4096).unwrap();
        w.write_run(&proto::RunInfo {
            schema_version: Some(SCHEMA_VERSION),
            config_toml: "a = 1\n".into(),
            ..Default::default()
        })
        .unwrap();
        for i in 0..frames {
            let frame = proto::Frame {
                iteration: i,
                x_voxels: (0..100).map(|a| (a * 7 + i) % 200).collect(),
                ..Default::default()
            };
            w.write_frame(u64::from(i), &frame).unwrap();
        }
        w.write_epoch(
            u64::from(frames),
            &proto::EpochSummary {
                rrvg: 5,
                ..Default::default()
            },
        )
        .unwrap();
        w.finish().unwrap();
    }

    #[test]
    fn round_trip_and_filter() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.mcap");
        sample(&path, 50);
        let all: Vec<_> = RunReader::open(&path, TopicSet::ALL)
            .unwrap()
            .map(Result::unwrap)
            .collect();
        assert_eq!(all.len(), 52);
        let frames = all
            .iter()
            .filter(|m| matches!(m.record, Record::Frame(_)))
            .count();
        assert_eq!(frames, 50);
        let summaries: Vec<_> = RunReader::open(&path, TopicSet::SUMMARIES)
            .unwrap()
            .map(Result::unwrap)
            .collect();
        assert_eq!(summaries.len(), 2);
        assert!(matches!(&summaries[1].record, Record::Epoch(e) if e.rrvg == 5));
        let times: Vec<u64> = all.iter().map(|m| m.log_time_nanos).collect();
        assert!(times.windows(2).all(|w| w[0] <= w[1]));
    }

    #[test]
    fn summaries_skip_frame_only_chunks() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.mcap");
        sample(&path, 4000);
        let mut all = RunReader::open(&path, TopicSet::ALL).unwrap();
        assert!(all.is_indexed());
        assert_eq!(all.by_ref().count(), 4002);
        let (loaded_all, total) = all.chunks_loaded();
        assert_eq!(loaded_all, total);
        assert!(total > 10, "{total} chunks");
        let mut summaries = RunReader::open(&path, TopicSet::SUMMARIES).unwrap();
        assert!(summaries.is_indexed());
        let records: Vec<_> = summaries.by_ref().map(Result::unwrap).collect();
        assert_eq!(records.len(), 2);
        let (loaded, _) = summaries.chunks_loaded();
        // /run and /epochs are in the first and last chunks; the frame chunks between are
        // skipped.
        assert!(loaded <= 3, "{loaded} of {total} chunks loaded");
        // The linear path (what a .partial gets) yields the same records.
        let partial = dir.path().join("a.mcap.partial");
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&partial, &bytes[..bytes.len() - 40]).unwrap();
        let linear = RunReader::open(&partial, TopicSet::SUMMARIES).unwrap();
        assert!(!linear.is_indexed());
        let again: Vec<_> = linear.filter_map(Result::ok).collect();
        assert_eq!(again, records);
    }

    #[test]
    fn log_time_range_loads_only_overlapping_chunks() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.mcap");
        sample(&path, 4000);
        let nanos = crate::LOG_TIME_NANOS_PER_ITERATION;
        let range = 1000 * nanos..1010 * nanos;
        let mut reader = RunReader::open_range(&path, TopicSet::ALL, Some(range.clone())).unwrap();
        let got: Vec<u32> = reader
            .by_ref()
            .map(|m| match m.unwrap().record {
                Record::Frame(f) => f.iteration,
                other => panic!("unexpected {other:?}"),
            })
            .collect();
        assert_eq!(got, (1000..1010).collect::<Vec<_>>());
        let (loaded, total) = reader.chunks_loaded();
        assert!(loaded <= 2 && total > 10, "{loaded} of {total}");
        // The linear path filters the same way.
        let partial = dir.path().join("a.mcap.partial");
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&partial, &bytes[..bytes.len() - 40]).unwrap();
        let n = RunReader::open_range(&partial, TopicSet::ALL, Some(range))
            .unwrap()
            .filter_map(Result::ok)
            .count();
        assert_eq!(n, 10);
    }

    #[test]
    fn truncated_file_reads_completed_chunks() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.mcap");
        sample(&path, 4000);
        let bytes = std::fs::read(&path).unwrap();
        let cut = dir.path().join("cut.mcap");
        std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
        let mut ok = 0;
        let mut errors = Vec::new();
        for m in RunReader::open(&cut, TopicSet::ALL).unwrap() {
            match m {
                Ok(_) => ok += 1,
                Err(e) => errors.push(e),
            }
        }
        assert!(ok > 50, "read {ok} messages");
        assert!(ok < 4001, "read {ok} messages of 4002");
        assert_eq!(errors.len(), 1);
        assert!(
            matches!(errors[0], ReadError::Truncated { .. }),
            "{:?}",
            errors[0]
        );
    }

    #[test]
    fn not_mcap_and_unknown_major() {
        let dir = tempfile::tempdir().unwrap();
        let junk = dir.path().join("junk.mcap");
        std::fs::write(&junk, b"hello, this is not an mcap file").unwrap();
        assert!(matches!(
            RunReader::open(&junk, TopicSet::ALL),
            Err(ReadError::NotMcap { .. })
        ));

        let future = dir.path().join("future.mcap");
        let mut w = RunWriter::create(&future).unwrap();
        w.write_run(&proto::RunInfo {
            schema_version: Some(proto::SchemaVersion { major: 2, minor: 0 }),
            ..Default::default()
        })
        .unwrap();
        w.finish().unwrap();
        let err = read_run_info(&future).unwrap_err();
        assert!(matches!(err, ReadError::UnsupportedSchema { .. }), "{err}");
        assert!(err.to_string().contains("2.0"));
    }

    /// An evolution-like run: frames of `agents` agents, epoch summaries, a `/generations`
    /// record per generation and a checkpoint every 5, in chunks of `chunk_bytes`.
    fn evolution_like(path: &Path, generations: u32, agents: u32, chunk_bytes: u64) {
        let mut w = RunWriter::create_with_chunk_size(path, chunk_bytes).unwrap();
        w.write_run(&proto::RunInfo {
            schema_version: Some(SCHEMA_VERSION),
            ..Default::default()
        })
        .unwrap();
        let mut t = 0u64;
        for g in 0..generations {
            for i in 0..30u32 {
                let frame = proto::Frame {
                    iteration: i,
                    x_voxels: (0..agents).map(|a| (a * 7 + i + g) % 200).collect(),
                    // Noise, so that 1 MiB chunks span several zstd blocks.
                    y_voxels: (0..agents)
                        .map(|a| a.wrapping_mul(2_654_435_761) ^ (i * 40_503 + g * 7919))
                        .collect(),
                    ..Default::default()
                };
                w.write_frame(t, &frame).unwrap();
                t += 1;
            }
            let epoch = proto::EpochSummary {
                generation: g,
                ..Default::default()
            };
            w.write_epoch(t, &epoch).unwrap();
            let summary = proto::GenerationSummary {
                generation: g,
                ..Default::default()
            };
            w.write_generation(t, &summary).unwrap();
            if g % 5 == 4 {
                let c = proto::Checkpoint {
                    generation: g + 1,
                    genes: vec![0.5; 2000],
                    ..Default::default()
                };
                w.write_checkpoint(t, &c).unwrap();
            }
        }
        w.finish().unwrap();
    }

    /// The last `/generations` message as the linear reader finds it (the reference).
    fn last_generation_linear(path: &Path) -> Option<u32> {
        let filter = TopicSet {
            generations: true,
            ..TopicSet::NONE
        };
        let mut last = None;
        for m in RunReader::open(path, filter).unwrap() {
            match m {
                Ok(LogMessage {
                    record: Record::Generation(g),
                    ..
                }) => last = Some(g.generation),
                Ok(_) => {}
                Err(e) => {
                    assert!(e.is_damage(), "{e}");
                    break;
                }
            }
        }
        last
    }

    /// Cuts `whole` at every `step` bytes (and near its ends) and compares
    /// [`last_message`] with a linear read; returns the most chunks it decompressed.
    fn compare_cuts(dir: &Path, whole: &Path, step: usize) -> usize {
        let bytes = std::fs::read(whole).unwrap();
        let filter = TopicSet {
            generations: true,
            ..TopicSet::NONE
        };
        let cut = dir.join("cut.mcap.partial");
        let (mut compared, mut most) = (0, 0);
        for end in (8..bytes.len())
            .step_by(step)
            .chain([9, 100, bytes.len() - 1])
        {
            std::fs::write(&cut, &bytes[..end]).unwrap();
            let expected = last_generation_linear(&cut);
            let (m, chunks) = last_message_counting(&cut, filter).unwrap();
            let g = m.map(|m| match m.record {
                Record::Generation(g) => g.generation,
                other => panic!("not a generation: {other:?}"),
            });
            assert_eq!(g, expected, "cut at {end} of {}", bytes.len());
            most = most.max(chunks);
            compared += usize::from(expected.is_some());
        }
        assert!(compared > 50, "{compared} cuts held a generation");
        most
    }

    #[test]
    fn last_message_of_files_cut_inside_a_large_chunk() {
        // 1 MiB chunks, as the simulator writes them: a linear read decodes a cut chunk as
        // far as its complete zstd blocks go, and so must last_message.
        let dir = tempfile::tempdir().unwrap();
        let whole = dir.path().join("big.mcap");
        evolution_like(&whole, 14, 2000, 1 << 20);
        let size = std::fs::metadata(&whole).unwrap().len() as usize;
        assert!(size > 3 << 20, "{size} bytes: several chunks");
        let most = compare_cuts(dir.path(), &whole, size / 150);
        assert!(most <= 4, "{most} chunks decompressed");
    }

    #[test]
    fn last_message_of_cut_files_matches_a_linear_read_and_reads_few_chunks() {
        let dir = tempfile::tempdir().unwrap();
        let whole = dir.path().join("e.mcap");
        evolution_like(&whole, 60, 100, 4096);
        let filter = TopicSet {
            generations: true,
            ..TopicSet::NONE
        };
        // The complete file (the scan stops at the summary section).
        let (m, chunks) = last_message_counting(&whole, filter).unwrap();
        assert!(matches!(m.unwrap().record, Record::Generation(g) if g.generation == 59));
        assert!(chunks <= 2, "{chunks} chunks decompressed");
        // Cut anywhere, what a killed run leaves: the chunk that defines the channels, the
        // cut one at the end, the one holding the answer (and one more when the answer's
        // chunk has not all its message indexes), not the hundreds of the file.
        let size = std::fs::metadata(&whole).unwrap().len() as usize;
        let most = compare_cuts(dir.path(), &whole, size / 400);
        assert!(most <= 4, "{most} chunks decompressed");
        // No topic wanted: nothing. Not MCAP: the same error as RunReader.
        assert!(last_message(&whole, TopicSet::NONE).unwrap().is_none());
        let junk = dir.path().join("junk.mcap.partial");
        std::fs::write(&junk, b"nope").unwrap();
        assert!(matches!(
            last_message(&junk, filter),
            Err(ReadError::NotMcap { .. })
        ));
    }

    #[test]
    fn last_message_refuses_a_chunk_that_claims_more_than_the_file_can_hold() {
        // A chunk header is a claim from the file: ChunkReader reserves the claimed
        // uncompressed size, so an unbounded claim is an allocation failure (abort).
        let dir = tempfile::tempdir().unwrap();
        let whole = dir.path().join("e.mcap");
        evolution_like(&whole, 20, 100, 4096);
        let mut bytes = std::fs::read(&whole).unwrap();
        // Every top-level chunk's uncompressed_size (body offset 16) set to u64::MAX.
        let mut pos = mcap::MAGIC.len();
        let mut chunks = 0;
        while pos + 9 <= bytes.len() {
            let opcode = bytes[pos];
            let length = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap());
            if opcode == mcap::records::op::DATA_END {
                break;
            }
            if opcode == mcap::records::op::CHUNK {
                bytes[pos + 9 + 16..pos + 9 + 24].copy_from_slice(&u64::MAX.to_le_bytes());
                chunks += 1;
            }
            pos += 9 + usize::try_from(length).unwrap();
        }
        assert!(chunks > 2, "{chunks} chunks");
        let hostile = dir.path().join("hostile.mcap.partial");
        std::fs::write(&hostile, &bytes).unwrap();
        let filter = TopicSet {
            generations: true,
            ..TopicSet::NONE
        };
        match last_message(&hostile, filter) {
            Err(ReadError::Truncated { detail, .. }) => {
                assert!(detail.contains("uncompressed"), "{detail}");
            }
            other => panic!("expected a refused chunk, got {other:?}"),
        }
    }

    #[test]
    fn foreign_schema_name_is_refused() {
        assert!(check_schema_name("redrock.v1.Frame").is_ok());
        assert!(check_schema_name("redrock.v2.Frame").is_err());
        assert!(check_schema_name("other.Thing").is_ok());
    }

    /// An MCAP record: opcode, length, body.
    fn record(opcode: u8, body: &[u8]) -> Vec<u8> {
        let mut v = vec![opcode];
        v.extend_from_slice(&(body.len() as u64).to_le_bytes());
        v.extend_from_slice(body);
        v
    }

    fn string(s: &[u8]) -> Vec<u8> {
        let mut v = (s.len() as u32).to_le_bytes().to_vec();
        v.extend_from_slice(s);
        v
    }

    /// A finished file passes both checks; a byte flipped inside a chunk passes the
    /// structural one and fails the full one (its CRC); a cut footer fails both.
    #[test]
    fn structural_and_full_checks() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.mcap");
        crate::synthetic::write(
            &path,
            &crate::synthetic::SyntheticRun {
                frames: true,
                ..crate::synthetic::SyntheticRun::default()
            },
        )
        .unwrap();
        check_structure(&path).unwrap();
        let whole = check_full(&path).unwrap();
        assert!(whole.messages > 0 && whole.chunks > 0, "{whole:?}");
        let bytes = std::fs::read(&path).unwrap();

        // A byte in the middle of the first chunk's compressed data.
        let mut file = File::open(&path).unwrap();
        let summary = read_summary(&mut file, bytes.len() as u64).unwrap();
        let c = &summary.chunk_indexes[0];
        let at = usize::try_from(c.chunk_start_offset + c.chunk_length / 2).unwrap();
        let mut flipped = bytes.clone();
        flipped[at] ^= 0x40;
        let f = dir.path().join("flipped.mcap");
        std::fs::write(&f, &flipped).unwrap();
        check_structure(&f).unwrap();
        let err = check_full(&f).unwrap_err();
        assert!(
            err.0.to_lowercase().contains("crc") || err.0.contains("decompress"),
            "{err}"
        );

        // The footer cut off (the last 20 bytes).
        let cut = dir.path().join("cut.mcap");
        std::fs::write(&cut, &bytes[..bytes.len() - 20]).unwrap();
        assert!(check_structure(&cut).is_err());
        assert!(check_full(&cut).is_err());
    }

    #[test]
    fn fields_claiming_more_than_their_record_are_not_parsed() {
        // Found by fuzzing: a Metadata record whose name claims 4 GB made mcap's parser
        // reserve 4 GB before reading it.
        let mut metadata = (0xF8FF_FFFFu32).to_le_bytes().to_vec();
        metadata.extend_from_slice(b"name");
        assert!(!fields_fit(op::METADATA, &metadata));
        let fine = [string(b"redrock.run"), 0u32.to_le_bytes().to_vec()].concat();
        assert!(fields_fit(op::METADATA, &fine));
        // A channel: id, schema id, topic, encoding, and a metadata map whose value overruns.
        let mut channel = vec![1, 0, 1, 0];
        channel.extend(string(b"/frames"));
        channel.extend(string(b"protobuf"));
        let map = [string(b"k"), (1000u32).to_le_bytes().to_vec()].concat();
        channel.extend(string(&map));
        assert!(!fields_fit(op::CHANNEL, &channel));
        // Fixed-size records are not inspected.
        assert!(fields_fit(op::MESSAGE, &[0; 3]));
    }

    /// A file with an uncompressed chunk holding a schema, a channel and an empty message
    /// whose length field is `message_len` (its body is 22 bytes: the message header).
    fn uncompressed_chunk_file(message_len: u64) -> Vec<u8> {
        let schema = [
            vec![1, 0],
            string(b"redrock.v1.Frame"),
            string(b"protobuf"),
            string(b""),
        ]
        .concat();
        let channel = [
            vec![1, 0, 1, 0],
            string(b"/frames"),
            string(b"protobuf"),
            0u32.to_le_bytes().to_vec(),
        ]
        .concat();
        let mut message = record(
            op::MESSAGE,
            &[
                1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
            ],
        );
        message[1..9].copy_from_slice(&message_len.to_le_bytes());
        let records = [
            record(op::SCHEMA, &schema),
            record(op::CHANNEL, &channel),
            message,
        ]
        .concat();
        let mut chunk = vec![0; 24];
        chunk.extend_from_slice(&0u32.to_le_bytes()); // no CRC
        chunk.extend(string(b"")); // no compression
        chunk.extend_from_slice(&(records.len() as u64).to_le_bytes());
        chunk.extend(records);
        let header = [string(b"redrock"), string(b"test")].concat();
        [
            mcap::MAGIC.to_vec(),
            record(op::HEADER, &header),
            record(CHUNK, &chunk),
            record(0x0F, &[0; 4]), // data end
            record(op::FOOTER, &[0; 20]),
            mcap::MAGIC.to_vec(),
        ]
        .concat()
    }

    fn read_all(bytes: Vec<u8>) -> (usize, Option<ReadError>) {
        let source = RunSource::Memory {
            name: "test.mcap".into(),
            bytes: bytes.into(),
        };
        let mut ok = 0;
        let mut error = None;
        for m in source.open_linear(TopicSet::ALL).unwrap() {
            match m {
                Ok(_) => ok += 1,
                Err(e) => error = Some(e),
            }
        }
        (ok, error)
    }

    #[test]
    fn an_uncompressed_chunk_whose_records_overrun_it_ends_the_read() {
        // Found by fuzzing: mcap's linear reader read past such a chunk, and its remaining
        // count underflowed (a panic in debug builds, a wrap in release).
        let (ok, error) = read_all(uncompressed_chunk_file(22));
        assert_eq!((ok, error.is_none()), (1, true), "{error:?}");
        let (ok, error) = read_all(uncompressed_chunk_file(23));
        assert_eq!(ok, 0);
        let error = error.expect("the read stops");
        assert!(error.is_damage(), "{error}");
        assert!(
            error.to_string().contains("uncompressed chunk at byte"),
            "{error}"
        );
        // Three empty records fill 27 bytes exactly; a record whose header straddles the end
        // of the chunk overruns it; a file that ends inside the chunk is only cut short.
        assert!(records_within(&[0; 27], 27));
        assert!(!records_within(&[0; 30], 20));
        assert!(records_within(&[0; 12], 27));
    }

    #[test]
    fn records_are_bounded_by_the_file_and_decompression_by_its_size() {
        assert_eq!(record_limit(0), MIN_RECORD_LIMIT);
        assert_eq!(record_limit(1 << 20), 16 << 20);
        assert_eq!(record_limit(u64::MAX), RECORD_LENGTH_LIMIT);
        // 64 messages of 1 MiB of zeros: a file of a few kB that decompresses to 64 MiB.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bomb.mcap");
        let mut w = RunWriter::create_with_chunk_size(&path, 1 << 20).unwrap();
        w.write_run(&proto::RunInfo {
            schema_version: Some(SCHEMA_VERSION),
            ..Default::default()
        })
        .unwrap();
        let frame = proto::Frame {
            x_voxels: vec![0; 1 << 20],
            ..Default::default()
        };
        for i in 0..64 {
            w.write_frame(i, &frame).unwrap();
        }
        w.finish().unwrap();
        let size = std::fs::metadata(&path).unwrap().len();
        assert!(size * MAX_EXPANSION < 64 << 20, "{size} bytes");
        let bytes = std::fs::read(&path).unwrap();
        let (ok, error) = read_all(bytes);
        let error = error.expect("the read stops");
        assert!(
            error.to_string().contains("times the file's size"),
            "{error}"
        );
        assert!(ok < 64, "{ok} messages before the bound");
    }
}
