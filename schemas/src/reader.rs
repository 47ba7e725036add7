//! Streaming, channel-filtered typed reader. Memory is bounded by one chunk, not the file.
//!
//! A complete file is read through its summary section: the chunk indexes say which chunks
//! hold a wanted channel, and the others (frame-only chunks, for a summaries question) are
//! never read or decompressed. A file without a usable summary (a killed run's `.partial`)
//! is read linearly, as far as it goes; the reader then yields one [`ReadError::Truncated`]
//! saying how much it read.

use std::collections::HashMap;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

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

/// Streams the messages of one run file, in file order.
pub struct RunReader {
    file: File,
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
}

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
        let io_err = |source| ReadError::Io {
            path: path.to_path_buf(),
            source,
        };
        let mut file = File::open(path).map_err(io_err)?;
        let mut magic = [0u8; 8];
        let n = read_full(&mut file, &mut magic).map_err(io_err)?;
        if n < magic.len() || magic != *mcap::MAGIC {
            return Err(ReadError::NotMcap {
                path: path.to_path_buf(),
            });
        }
        let mut channels = HashMap::new();
        let mut chunks_total = 0;
        let source = match read_summary(&mut file) {
            Some(summary) if !summary.chunk_indexes.is_empty() => {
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
                    .with_record_length_limit(RECORD_LENGTH_LIMIT);
                if let Some(range) = &log_time_nanos {
                    options = options.starting_at(range.start).ending_before(range.end);
                }
                match IndexedReader::new_with_options(&summary, options) {
                    Ok(reader) => Source::Indexed {
                        reader: Box::new(reader),
                        buf: Vec::new(),
                    },
                    Err(_) => linear_source(&mut file).map_err(io_err)?,
                }
            }
            _ => linear_source(&mut file).map_err(io_err)?,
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
        file: &mut File,
    ) -> Option<Result<LogMessage, ReadError>> {
        loop {
            let event = match linear.next_event()? {
                Err(e) => return Some(Err(self.truncated(e.to_string()))),
                Ok(event) => event,
            };
            match event {
                LinearReadEvent::ReadRequest(need) => {
                    let buf = linear.insert(need);
                    match file.read(buf) {
                        Ok(n) => linear.notify_read(n),
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {
                            linear.notify_read(0);
                        }
                        Err(source) => {
                            let path = self.path.clone();
                            return Some(Err(ReadError::Io { path, source }));
                        }
                    }
                }
                LinearReadEvent::Record { data, opcode } => {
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
        file: &mut File,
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

/// Largest record the reader accepts: a corrupt length field must not allocate gigabytes.
const RECORD_LENGTH_LIMIT: usize = 1 << 30;

fn linear_source(file: &mut File) -> std::io::Result<Source> {
    file.seek(SeekFrom::Start(mcap::MAGIC.len() as u64))?;
    let options = mcap::sans_io::linear_reader::LinearReaderOptions::default()
        .with_skip_start_magic(true)
        .with_record_length_limit(RECORD_LENGTH_LIMIT);
    Ok(Source::Linear(Box::new(LinearReader::new_with_options(
        options,
    ))))
}

/// The summary section of a complete file; `None` when there is none or it is damaged
/// (the caller then reads linearly, which finds and reports any damage itself).
fn read_summary(file: &mut File) -> Option<mcap::Summary> {
    let size = file.metadata().ok()?.len();
    let options = SummaryReaderOptions::default()
        .with_file_size(size)
        .with_record_length_limit(RECORD_LENGTH_LIMIT);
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

fn read_full(file: &mut File, buf: &mut [u8]) -> std::io::Result<usize> {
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
            Source::Linear(linear) => self.state.next_linear(linear, &mut self.file),
            Source::Indexed { reader, buf } => self.state.next_indexed(reader, buf, &mut self.file),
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
    };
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
                if length > RECORD_LENGTH_LIMIT {
                    break;
                }
                let mut buf = vec![0u8; length];
                file.read_exact(&mut buf).map_err(io_err)?;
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
        for record in chunk_records(path, &mut file, &mut buf, chunk)? {
            state.top_level(record)?;
        }
    }
    let wanted = |state: &State, id: u16| state.channels.get(&id).is_some_and(|c| c.kind.is_some());
    // Pass 3: the cut chunk at the end, if any, then from the last complete chunk back, the
    // first holding a wanted channel (or not saying).
    if let Some(from) = cut_chunk {
        decompressed += 1;
        let mut last = None;
        for record in cut_chunk_records(path, &mut file, from)? {
            match record {
                McapRecord::Message { header, data } if wanted(&state, header.channel_id) => {
                    last = Some((header, data));
                }
                other => state.top_level(other)?,
            }
        }
        if let Some((header, data)) = last {
            let message = state.message(&header, &data).transpose()?;
            return Ok((message, decompressed));
        }
    }
    for chunk in chunks.iter().rev() {
        let holds =
            chunk.channels.is_empty() || chunk.channels.iter().any(|&id| wanted(&state, id));
        if !holds {
            continue;
        }
        decompressed += 1;
        let mut last = None;
        for record in chunk_records(path, &mut file, &mut buf, chunk)? {
            match record {
                McapRecord::Message { header, data } if wanted(&state, header.channel_id) => {
                    last = Some((header, data));
                }
                other => state.top_level(other)?,
            }
        }
        if let Some((header, data)) = last {
            let message = state.message(&header, &data).transpose()?;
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
) -> Result<Vec<McapRecord<'static>>, ReadError> {
    let io_err = |source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    };
    file.seek(SeekFrom::Start(from)).map_err(io_err)?;
    let options = mcap::sans_io::linear_reader::LinearReaderOptions::default()
        .with_skip_start_magic(true)
        .with_record_length_limit(RECORD_LENGTH_LIMIT);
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
) -> Result<Vec<McapRecord<'static>>, ReadError> {
    let at = chunk.body_offset;
    let bad = |detail: String| ReadError::Truncated {
        path: path.to_path_buf(),
        messages_read: 0,
        detail: format!("chunk at byte {at}: {detail}"),
    };
    let length = usize::try_from(chunk.body_length).unwrap_or(usize::MAX);
    if length > RECORD_LENGTH_LIMIT {
        return Err(bad(format!("{length} bytes, over the record limit")));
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
    mcap::read::ChunkReader::new(header, &data)
        .map_err(|e| bad(e.to_string()))?
        .map(|r| {
            r.map(McapRecord::into_owned)
                .map_err(|e| bad(e.to_string()))
        })
        .collect()
}

impl State {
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
    fn foreign_schema_name_is_refused() {
        assert!(check_schema_name("redrock.v1.Frame").is_ok());
        assert!(check_schema_name("redrock.v2.Frame").is_err());
        assert!(check_schema_name("other.Thing").is_ok());
    }
}
