//! Streaming, channel-filtered typed reader. Memory is bounded by one chunk, not the file.
//! A truncated file (a killed run's `.partial`) is read as far as it goes; the reader then
//! yields one [`ReadError::Truncated`] saying how much it read.

use std::collections::HashMap;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use mcap::records::Record as McapRecord;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader};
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
        world: false,
        frames: false,
        epochs: false,
        events: false,
        generations: false,
        genomes: false,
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

/// Streams the messages of one run file, in file order.
pub struct RunReader {
    path: PathBuf,
    file: File,
    linear: LinearReader,
    channels: HashMap<u16, ChannelInfo>,
    /// Schema names seen, by schema id, to refuse foreign major versions early.
    filter: TopicSet,
    messages_read: u64,
    done: bool,
    saw_any_record: bool,
}

impl RunReader {
    /// Opens `path`, decoding only the topics in `filter`.
    pub fn open(path: &Path, filter: TopicSet) -> Result<Self, ReadError> {
        let mut file = File::open(path).map_err(|source| ReadError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut magic = [0u8; 8];
        let n = read_full(&mut file, &mut magic).map_err(|source| ReadError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        if n < magic.len() || magic != *mcap::MAGIC {
            return Err(ReadError::NotMcap {
                path: path.to_path_buf(),
            });
        }
        let options = mcap::sans_io::linear_reader::LinearReaderOptions::default()
            .with_skip_start_magic(true)
            .with_record_length_limit(1 << 30);
        Ok(Self {
            path: path.to_path_buf(),
            file,
            linear: LinearReader::new_with_options(options),
            channels: HashMap::new(),
            filter,
            messages_read: 0,
            done: false,
            saw_any_record: false,
        })
    }

    /// The file being read.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Messages read so far (all topics).
    #[must_use]
    pub fn messages_read(&self) -> u64 {
        self.messages_read
    }

    fn truncated(&mut self, detail: impl Into<String>) -> Result<LogMessage, ReadError> {
        self.done = true;
        Err(ReadError::Truncated {
            path: self.path.clone(),
            messages_read: self.messages_read,
            detail: detail.into(),
        })
    }

    fn fail(&mut self, err: ReadError) -> Result<LogMessage, ReadError> {
        self.done = true;
        Err(err)
    }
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
        loop {
            let event = match self.linear.next_event() {
                None => {
                    self.done = true;
                    return None;
                }
                Some(Err(e)) => return Some(self.truncated(e.to_string())),
                Some(Ok(event)) => event,
            };
            match event {
                LinearReadEvent::ReadRequest(need) => {
                    let buf = self.linear.insert(need);
                    match self.file.read(buf) {
                        Ok(n) => self.linear.notify_read(n),
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {
                            self.linear.notify_read(0);
                        }
                        Err(source) => {
                            let path = self.path.clone();
                            return Some(self.fail(ReadError::Io { path, source }));
                        }
                    }
                }
                LinearReadEvent::Record { data, opcode } => {
                    let record = match mcap::parse_record(opcode, data) {
                        Ok(r) => r,
                        Err(e) => return Some(self.truncated(e.to_string())),
                    };
                    self.saw_any_record = true;
                    match record {
                        McapRecord::Schema { header, .. } => {
                            if let Err(found) = check_schema_name(&header.name) {
                                let path = self.path.clone();
                                return Some(self.fail(ReadError::UnsupportedSchema {
                                    path,
                                    found,
                                    supported: SCHEMA_VERSION.major,
                                }));
                            }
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
                        }
                        McapRecord::Message { header, data } => {
                            self.messages_read += 1;
                            let Some(info) = self.channels.get(&header.channel_id) else {
                                continue;
                            };
                            let Some(kind) = info.kind else { continue };
                            let decoded = decode(kind, &data);
                            let record = match decoded {
                                Ok(r) => r,
                                Err(source) => {
                                    let err = ReadError::Decode {
                                        path: self.path.clone(),
                                        topic: info.topic.clone(),
                                        sequence: header.sequence,
                                        source,
                                    };
                                    return Some(self.fail(err));
                                }
                            };
                            if let Record::Run(run) = &record {
                                let version = run.schema_version.unwrap_or_default();
                                if version.major != SCHEMA_VERSION.major {
                                    let path = self.path.clone();
                                    return Some(self.fail(ReadError::UnsupportedSchema {
                                        path,
                                        found: format!("{}.{}", version.major, version.minor),
                                        supported: SCHEMA_VERSION.major,
                                    }));
                                }
                            }
                            return Some(Ok(LogMessage {
                                log_time_nanos: header.log_time,
                                sequence: header.sequence,
                                record,
                            }));
                        }
                        _ => {}
                    }
                }
            }
        }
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

    #[test]
    fn foreign_schema_name_is_refused() {
        assert!(check_schema_name("redrock.v1.Frame").is_ok());
        assert!(check_schema_name("redrock.v2.Frame").is_err());
        assert!(check_schema_name("other.Thing").is_ok());
    }
}
