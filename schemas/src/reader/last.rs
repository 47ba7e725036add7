//! The last-message scanner: finds a file's last message of wanted topics by reading chunks
//! from the end (what `experiment status` and `--resume` ask of a killed run's `.partial`).

use std::collections::HashMap;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use mcap::records::Record as McapRecord;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader};

use super::guards::{check_schema_name, fields_fit, read_full, record_limit};
use super::{
    ChannelInfo, LogMessage, MAX_EXPANSION, MIN_BYTES_ALLOWED, ReadError, State, TopicSet,
};

/// A chunk found by [`last_message`]'s scan: where its record body lies, and the channels
/// its message indexes name (empty: none were written, e.g. the file ends right after it).
pub(super) struct ScannedChunk {
    body_offset: u64,
    body_length: u64,
    channels: Vec<u16>,
}

/// The last message of the topics in `filter`, read without reading the file: a scan of
/// the record headers (seeking past every body) finds the complete chunks, and the message
/// indexes after each say which channels it holds, so only the chunks that define channels
/// and the last chunk holding a wanted one are read and decompressed. For a running or
/// killed run's `.partial` of any size this costs a few chunks, where [`RunReader`](super::RunReader) reads
/// and decompresses everything. The file is taken up to its last complete chunk, as
/// [`RunReader`](super::RunReader) reads a cut file. `Ok(None)` when no complete chunk holds such a message.
/// A chunk that does not decompress is a [`ReadError::Truncated`] (read the file with
/// [`RunReader`](super::RunReader) to get as far as it goes).
pub fn last_message(path: &Path, filter: TopicSet) -> Result<Option<LogMessage>, ReadError> {
    last_message_counting(path, filter).map(|(m, _)| m)
}

/// [`last_message`] and the number of chunks it decompressed.
pub(super) fn last_message_counting(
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
pub(super) fn cut_chunk_records(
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
pub(super) fn chunk_records(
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
    pub(super) fn wanted(&self, id: u16) -> bool {
        self.channels.get(&id).is_some_and(|c| c.kind.is_some())
    }

    /// The last wanted message among `records` (one chunk's), decoded, taking in the
    /// schema and channel records on the way ([`last_message`]). Outer `None`: no wanted
    /// message in these records (look further back); inner: what [`State::message`] gives.
    #[allow(
        clippy::option_option,
        reason = "the two levels mean different things: found here, and decoded"
    )]
    pub(super) fn last_wanted(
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
    pub(super) fn top_level(&mut self, record: McapRecord<'_>) -> Result<(), ReadError> {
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
