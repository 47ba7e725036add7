//! The integrity fields of a finished file, checked record by record: one pass over the data
//! section (every record framed, every chunk decompressed, its CRC compared and its messages
//! decoded, every message index against the chunk before it, the data section's CRC against
//! `DataEnd`), then the summary section (its copies of the schemas and channels against the
//! data section's, every chunk index against its chunk, the statistics against the counts,
//! the summary offsets against the groups, its CRC against the footer). Between them the
//! two CRCs cover every byte but the magic at either end (which `check_structure` reads):
//! a flipped byte anywhere is found, and the finer checks run first so that the damage is
//! named by its record where one says so.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};

use mcap::records::{self, Record, op};

use super::RECORD_LENGTH_LIMIT;
use super::chunk::{chunk_records, decode_message};
use super::findings::{Damage, Verified};
use super::guards::Fields;
use crate::topic::{Topic, TopicSet};

/// Opcode and length of a record.
const HEAD: u64 = 9;
/// A `DataEnd` record: its head and the CRC.
const DATA_END_BYTES: u64 = HEAD + 4;
/// A footer record: its head and summary start, summary offset start, summary CRC.
const FOOTER_BYTES: u64 = HEAD + 20;

/// The name of a record kind, for messages.
pub(super) fn record_kind(opcode: u8) -> String {
    kind(opcode)
}

fn kind(opcode: u8) -> String {
    match opcode {
        op::HEADER => "Header".to_owned(),
        op::FOOTER => "Footer".to_owned(),
        op::SCHEMA => "Schema".to_owned(),
        op::CHANNEL => "Channel".to_owned(),
        op::MESSAGE => "Message".to_owned(),
        op::CHUNK => "Chunk".to_owned(),
        op::MESSAGE_INDEX => "MessageIndex".to_owned(),
        op::CHUNK_INDEX => "ChunkIndex".to_owned(),
        op::ATTACHMENT => "Attachment".to_owned(),
        op::ATTACHMENT_INDEX => "AttachmentIndex".to_owned(),
        op::STATISTICS => "Statistics".to_owned(),
        op::METADATA => "Metadata".to_owned(),
        op::METADATA_INDEX => "MetadataIndex".to_owned(),
        op::SUMMARY_OFFSET => "SummaryOffset".to_owned(),
        op::DATA_END => "DataEnd".to_owned(),
        other => format!("a record of unknown opcode {other:#04x}"),
    }
}

/// A chunk as the data section holds it, for its message indexes and its chunk index.
struct Chunk {
    offset: u64,
    length: u64,
    header: records::ChunkHeader,
    /// Per channel, its messages' (offset in the decompressed records, log time), in order.
    messages: BTreeMap<u16, Vec<(u64, u64)>>,
    /// Per channel, where its message index record lies (offset, record length).
    indexes: BTreeMap<u16, (u64, u64)>,
}

/// A schema as a record holds it (id, name, encoding, data).
type SchemaRecord = (String, String, Vec<u8>);

/// The keys of the run metadata record redrock writes (`RunWriter::write_run`), in order.
const RUN_METADATA_KEYS: [&str; 7] = [
    "config_toml",
    "group_type",
    "method",
    "redrock_version",
    "schema_version",
    "seed",
    "structure",
];

/// An attachment as the data section holds it, for its index.
struct Attachment {
    offset: u64,
    length: u64,
    header: records::AttachmentHeader,
    data_size: u64,
    /// The data, when it is the run's configuration (`CONFIG_ATTACHMENT`).
    config: Option<Vec<u8>>,
}

/// What the data section holds, for the summary's checks.
#[derive(Default)]
struct DataSection {
    schemas: BTreeMap<u16, SchemaRecord>,
    channels: BTreeMap<u16, records::Channel>,
    chunks: Vec<Chunk>,
    attachments: Vec<Attachment>,
    /// Metadata records: offset, record length, name.
    metadata: Vec<(u64, u64, String)>,
    messages: u64,
    per_channel: BTreeMap<u16, u64>,
    times: Option<(u64, u64)>,
}

/// Reads `len` bytes at the reader's position.
fn read_exact(file: &mut impl Read, len: u64, what: &str, at: u64) -> Result<Vec<u8>, Damage> {
    let n = usize::try_from(len).map_err(|_| Damage(format!("{what} at byte {at}: too long")))?;
    let mut buf = vec![0u8; n];
    file.read_exact(&mut buf)
        .map_err(|e| Damage(format!("{what} at byte {at}: cannot read: {e}")))?;
    Ok(buf)
}

/// Whether an attachment record's body holds its fields exactly (mcap's parser slices it by
/// its lengths without checking that its header fits).
fn attachment_fits(body: &[u8]) -> bool {
    fn fits(mut f: Fields<'_>) -> Option<bool> {
        f.skip(16)?;
        f.bytes()?;
        f.bytes()?;
        let data = f.len64()?;
        Some(f.0.len() as u64 == data.checked_add(4)?)
    }
    fits(Fields(body)).unwrap_or(false)
}

/// Where a record lies: at a byte of the file, or at a byte of a chunk's decompressed records.
#[derive(Clone, Copy)]
enum Place {
    File(u64),
    InChunk { chunk: u64, offset: u64 },
}

impl std::fmt::Display for Place {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::File(at) => write!(f, "at byte {at}"),
            Self::InChunk { chunk, offset } => {
                write!(
                    f,
                    "at byte {offset} of the records of the Chunk at byte {chunk}"
                )
            }
        }
    }
}

impl From<u64> for Place {
    fn from(at: u64) -> Self {
        Self::File(at)
    }
}

fn parse(opcode: u8, body: &[u8], at: impl Into<Place>) -> Result<Record<'_>, Damage> {
    let at = at.into();
    if opcode == op::ATTACHMENT && !attachment_fits(body) {
        return Err(Damage(format!(
            "Attachment {at}: its fields do not fill its record"
        )));
    }
    mcap::parse_record(opcode, body)
        .map_err(|e| Damage(format!("{} {at} does not parse: {e}", kind(opcode))))
}

/// The full check of a finished file (`experiment verify`, `--resume --verify`): see the
/// module. `check_structure` has passed.
pub(super) fn check_sections(path: &std::path::Path) -> Result<Verified, Damage> {
    let file = File::open(path).map_err(|e| Damage(format!("cannot open: {e}")))?;
    let size = file
        .metadata()
        .map_err(|e| Damage(format!("cannot stat: {e}")))?
        .len();
    let mut file = BufReader::with_capacity(1 << 16, file);
    let magic = mcap::MAGIC.len() as u64;
    let footer_at = size - magic - FOOTER_BYTES;
    file.seek(SeekFrom::Start(footer_at))
        .map_err(|e| Damage(format!("cannot seek: {e}")))?;
    let footer_bytes = read_exact(&mut file, FOOTER_BYTES, "the Footer", footer_at)?;
    let Record::Footer(footer) = parse(op::FOOTER, &footer_bytes[HEAD as usize..], footer_at)?
    else {
        // parse() of the Footer opcode only ever yields a Footer; say so rather than panic.
        return Err(Damage(format!(
            "the Footer at byte {footer_at} did not parse as a Footer"
        )));
    };
    let summary_start = footer.summary_start;
    if summary_start < magic + DATA_END_BYTES || summary_start > footer_at {
        return Err(Damage(format!(
            "the Footer at byte {footer_at} puts the summary at byte {summary_start}, outside the \
             file's sections"
        )));
    }
    let data_end_at = summary_start - DATA_END_BYTES;
    let mut crc = crc32fast::Hasher::new();
    crc.update(mcap::MAGIC);
    file.seek(SeekFrom::Start(magic))
        .map_err(|e| Damage(format!("cannot seek: {e}")))?;
    let data = walk_data(&mut file, magic, data_end_at, &mut crc)?;
    let computed = crc.finalize();

    let end = read_exact(&mut file, DATA_END_BYTES, "the DataEnd record", data_end_at)?;
    if end[0] != op::DATA_END || end[1..9] != 4u64.to_le_bytes() {
        return Err(Damage(format!(
            "no DataEnd record at byte {data_end_at}, where the data section ends (the Footer \
             puts the summary at byte {summary_start}): found {} of {} bytes",
            kind(end[0]),
            u64::from_le_bytes(end[1..9].try_into().unwrap_or([0; 8]))
        )));
    }
    let recorded = u32::from_le_bytes(end[9..13].try_into().unwrap_or([0; 4]));
    if recorded != computed {
        return Err(Damage(format!(
            "the data section's CRC does not match: DataEnd at byte {data_end_at} records \
             {recorded:#010x}, bytes 0..{data_end_at} hash to {computed:#010x}{}",
            if recorded == 0 {
                " (0: no CRC recorded; redrock always records one)"
            } else {
                ""
            }
        )));
    }

    let summary = read_exact(
        &mut file,
        footer_at - summary_start,
        "the summary section",
        summary_start,
    )?;
    check_summary(&summary, summary_start, &footer, &data)?;
    let mut crc = crc32fast::Hasher::new();
    crc.update(&summary);
    crc.update(&footer_bytes[..FOOTER_BYTES as usize - 4]);
    let computed = crc.finalize();
    if footer.summary_crc != computed {
        return Err(Damage(format!(
            "the summary section's CRC does not match: the Footer at byte {footer_at} records \
             {:#010x}, bytes {summary_start}..{} hash to {computed:#010x}{}",
            footer.summary_crc,
            footer_at + FOOTER_BYTES - 4,
            if footer.summary_crc == 0 {
                " (0: no CRC recorded; redrock always records one)"
            } else {
                ""
            }
        )));
    }
    Ok(Verified {
        bytes: size,
        chunks: data.chunks.len() as u64,
        messages: data.messages,
    })
}

/// One pass over the data section's records, from `start` to `end`, each hashed into `crc`.
fn walk_data(
    file: &mut BufReader<File>,
    start: u64,
    end: u64,
    crc: &mut crc32fast::Hasher,
) -> Result<DataSection, Damage> {
    let mut data = DataSection::default();
    let mut kinds: BTreeMap<u16, Option<Topic>> = BTreeMap::new();
    let mut pos = start;
    while pos < end {
        if pos + HEAD > end {
            return Err(Damage(format!(
                "{} bytes at byte {pos} before the DataEnd record at byte {end}: too few for a \
                 record",
                end - pos
            )));
        }
        let head = read_exact(file, HEAD, "a record", pos)?;
        let opcode = head[0];
        let len = u64::from_le_bytes(head[1..9].try_into().unwrap_or([0xff; 8]));
        let record_end = (pos + HEAD).checked_add(len).filter(|&e| e <= end);
        let Some(record_end) = record_end.filter(|_| len <= RECORD_LENGTH_LIMIT as u64) else {
            return Err(Damage(format!(
                "the {} record at byte {pos} claims {len} bytes, past the data section's end at \
                 byte {end}",
                kind(opcode)
            )));
        };
        let body = read_exact(file, len, &kind(opcode), pos)?;
        crc.update(&head);
        crc.update(&body);
        if pos == start && opcode != op::HEADER {
            return Err(Damage(format!(
                "the data section starts with {} at byte {pos}, not a Header",
                kind(opcode)
            )));
        }
        match opcode {
            op::HEADER if pos == start => {
                let Record::Header(h) = parse(opcode, &body, pos)? else {
                    unreachable!("a header opcode parses as one");
                };
                if h.profile != crate::MCAP_PROFILE || !h.library.starts_with("redrock-schemas ") {
                    return Err(Damage(format!(
                        "the Header at byte {pos} names profile {:?} and library {:?}; a \
                         redrock run file's are {:?} and \"redrock-schemas VERSION\"",
                        h.profile,
                        h.library,
                        crate::MCAP_PROFILE
                    )));
                }
            }
            op::SCHEMA | op::CHANNEL => {
                define(&mut data, &mut kinds, opcode, &body, Place::File(pos))?;
            }
            op::CHUNK => {
                let chunk = walk_chunk(&mut data, &mut kinds, &head, &body, pos)?;
                data.chunks.push(chunk);
            }
            op::ATTACHMENT => {
                // The parser compares the attachment's own CRC.
                let Record::Attachment {
                    header, data: d, ..
                } = parse(opcode, &body, pos)?
                else {
                    unreachable!("an attachment opcode parses as one");
                };
                let config = (header.name == crate::CONFIG_ATTACHMENT).then(|| d.to_vec());
                data.attachments.push(Attachment {
                    offset: pos,
                    length: HEAD + len,
                    header,
                    data_size: d.len() as u64,
                    config,
                });
            }
            op::METADATA => {
                let Record::Metadata(m) = parse(opcode, &body, pos)? else {
                    unreachable!("a metadata opcode parses as one");
                };
                // The run metadata: redrock's keys, and the configuration the attachment
                // holds.
                let keys: Vec<&str> = m.metadata.keys().map(String::as_str).collect();
                if m.name != crate::RUN_METADATA || keys != RUN_METADATA_KEYS {
                    return Err(Damage(format!(
                        "the Metadata at byte {pos} is {:?} with keys {keys:?}; a redrock run \
                         file's is {:?} with {RUN_METADATA_KEYS:?}",
                        m.name,
                        crate::RUN_METADATA
                    )));
                }
                if let Some(a) = data.attachments.last()
                    && a.config.as_deref() != m.metadata.get("config_toml").map(String::as_bytes)
                {
                    return Err(Damage(format!(
                        "the Metadata at byte {pos} and the Attachment at byte {} hold different \
                         configurations (each records the run's)",
                        a.offset
                    )));
                }
                data.metadata.push((pos, HEAD + len, m.name));
            }
            op::MESSAGE_INDEX => {
                let Record::MessageIndex(index) = parse(opcode, &body, pos)? else {
                    unreachable!("a message index opcode parses as one");
                };
                let Some(chunk) = data.chunks.last_mut() else {
                    return Err(Damage(format!(
                        "the MessageIndex at byte {pos} comes before any chunk"
                    )));
                };
                check_message_index(chunk, &index, pos, HEAD + len)?;
            }
            other => {
                return Err(Damage(format!(
                    "{} at byte {pos} in the data section: not a record a redrock run file holds \
                     there",
                    kind(other)
                )));
            }
        }
        pos = record_end;
    }
    for chunk in &data.chunks {
        if let Some(channel) = chunk
            .messages
            .keys()
            .find(|c| !chunk.indexes.contains_key(c))
        {
            return Err(Damage(format!(
                "the Chunk at byte {} has no MessageIndex for its messages on channel {channel}",
                chunk.offset
            )));
        }
    }
    Ok(data)
}

/// A schema or channel record (in the data section or inside a chunk): the same id always
/// means the same record.
fn define(
    data: &mut DataSection,
    kinds: &mut BTreeMap<u16, Option<Topic>>,
    opcode: u8,
    body: &[u8],
    at: Place,
) -> Result<(), Damage> {
    match parse(opcode, body, at)? {
        Record::Schema { header, data: d } => {
            let value = (header.name, header.encoding, d.into_owned());
            if let Some(old) = data.schemas.insert(header.id, value.clone())
                && old != value
            {
                return Err(Damage(format!(
                    "the Schema {at} redefines schema {} differently",
                    header.id
                )));
            }
        }
        Record::Channel(c) => {
            kinds.insert(c.id, TopicSet::ALL.kind(&c.topic));
            if let Some(old) = data.channels.insert(c.id, c.clone())
                && old != c
            {
                return Err(Damage(format!(
                    "the Channel {at} redefines channel {} differently",
                    c.id
                )));
            }
        }
        _ => unreachable!("called with a schema or channel opcode"),
    }
    Ok(())
}

/// A chunk record: checked and decompressed, its records walked (schemas and channels
/// defined, messages decoded and placed), its times against its messages'.
fn walk_chunk(
    data: &mut DataSection,
    kinds: &mut BTreeMap<u16, Option<Topic>>,
    head: &[u8],
    body: &[u8],
    at: u64,
) -> Result<Chunk, Damage> {
    let named = |why: String| Damage(format!("the Chunk at byte {at}: {why}"));
    let mut record = head.to_vec();
    record.extend_from_slice(body);
    let (header, records) = chunk_records(&record).map_err(named)?;
    let mut chunk = Chunk {
        offset: at,
        length: record.len() as u64,
        header,
        messages: BTreeMap::new(),
        indexes: BTreeMap::new(),
    };
    let mut times: Option<(u64, u64)> = None;
    let mut offset = 0u64;
    while (offset as usize) < records.len() {
        let rest = &records[offset as usize..];
        let (Some(&opcode), Some(len)) = (
            rest.first(),
            rest.get(1..9)
                .map(|b| u64::from_le_bytes(b.try_into().unwrap_or([0xff; 8]))),
        ) else {
            return Err(named(format!(
                "a record cut at byte {offset} of its records"
            )));
        };
        let body = usize::try_from(len)
            .ok()
            .and_then(|n| rest.get(9..9usize.checked_add(n)?))
            .ok_or_else(|| {
                named(format!(
                    "the {} at byte {offset} of its records runs past their end",
                    kind(opcode)
                ))
            })?;
        match opcode {
            op::SCHEMA | op::CHANNEL => define(
                data,
                kinds,
                opcode,
                body,
                Place::InChunk { chunk: at, offset },
            )?,
            op::MESSAGE => {
                let place = Place::InChunk { chunk: at, offset };
                let Record::Message { header, data: msg } = parse(opcode, body, place)? else {
                    unreachable!("a message opcode parses as one");
                };
                let Some(topic) = kinds.get(&header.channel_id) else {
                    return Err(named(format!(
                        "the message at byte {offset} of its records is on channel {}, which no \
                         Channel record defines before it",
                        header.channel_id
                    )));
                };
                if let Some(topic) = topic {
                    decode_message(*topic, &msg).map_err(|e| {
                        named(format!(
                            "the message at byte {offset} of its records does not decode: {e}"
                        ))
                    })?;
                }
                chunk
                    .messages
                    .entry(header.channel_id)
                    .or_default()
                    .push((offset, header.log_time));
                let t = header.log_time;
                times = Some(times.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
                data.messages += 1;
                *data.per_channel.entry(header.channel_id).or_default() += 1;
            }
            other => {
                return Err(named(format!(
                    "{} at byte {offset} of its records: not a record a chunk holds",
                    kind(other)
                )));
            }
        }
        offset += 9 + len;
    }
    let (first, last) = times.unwrap_or((0, 0));
    if (first, last)
        != (
            chunk.header.message_start_time,
            chunk.header.message_end_time,
        )
    {
        return Err(named(format!(
            "it says its messages run from log time {} to {}, they run from {first} to {last}",
            chunk.header.message_start_time, chunk.header.message_end_time
        )));
    }
    if let Some((a, b)) = times {
        data.times = Some(data.times.map_or((a, b), |(x, y)| (x.min(a), y.max(b))));
    }
    Ok(chunk)
}

/// A message index against the chunk before it: it names a channel the chunk has messages
/// on, once, and lists exactly those messages, each by its offset and log time, in order.
fn check_message_index(
    chunk: &mut Chunk,
    index: &records::MessageIndex,
    at: u64,
    length: u64,
) -> Result<(), Damage> {
    let named = |why: String| {
        Damage(format!(
            "the MessageIndex at byte {at} (channel {}, after the Chunk at byte {}): {why}",
            index.channel_id, chunk.offset
        ))
    };
    let Some(messages) = chunk.messages.get(&index.channel_id) else {
        return Err(named("the chunk has no message on that channel".to_owned()));
    };
    if chunk
        .indexes
        .insert(index.channel_id, (at, length))
        .is_some()
    {
        return Err(named("a second index of the same channel".to_owned()));
    }
    let listed: Vec<(u64, u64)> = index
        .records
        .iter()
        .map(|e| (e.offset, e.log_time))
        .collect();
    if listed.len() != messages.len() {
        return Err(named(format!(
            "{} entries; the chunk has {} messages on the channel",
            listed.len(),
            messages.len()
        )));
    }
    if let Some(k) = (0..listed.len()).find(|&k| listed[k] != messages[k]) {
        return Err(named(format!(
            "entry {k} points at offset {} (log time {}), where the chunk's message of that \
             channel is at offset {} (log time {})",
            listed[k].0, listed[k].1, messages[k].0, messages[k].1
        )));
    }
    Ok(())
}

/// The summary section's records against the data section, group by group.
fn check_summary(
    summary: &[u8],
    start: u64,
    footer: &records::Footer,
    data: &DataSection,
) -> Result<(), Damage> {
    let mut pos = 0usize;
    let mut chunk_indexes = 0usize;
    let mut attachment_indexes = 0usize;
    let mut metadata_indexes = 0usize;
    let mut statistics = false;
    // (opcode, start, length) of each group of consecutive records of one kind.
    let mut groups: Vec<(u8, u64, u64)> = Vec::new();
    let mut offsets: Vec<(u64, records::SummaryOffset)> = Vec::new();
    while pos < summary.len() {
        let at = start + pos as u64;
        let rest = &summary[pos..];
        let (Some(&opcode), Some(len)) = (
            rest.first(),
            rest.get(1..9)
                .map(|b| u64::from_le_bytes(b.try_into().unwrap_or([0xff; 8]))),
        ) else {
            return Err(Damage(format!("a summary record cut at byte {at}")));
        };
        let body = usize::try_from(len)
            .ok()
            .and_then(|n| rest.get(9..9usize.checked_add(n)?))
            .ok_or_else(|| {
                Damage(format!(
                    "the {} at byte {at} runs past the summary section's end",
                    kind(opcode)
                ))
            })?;
        let length = 9 + len;
        match groups.last_mut() {
            Some(g) if g.0 == opcode => g.2 += length,
            _ => groups.push((opcode, at, length)),
        }
        match parse(opcode, body, at)? {
            Record::Schema { header, data: d } => {
                let value = (header.name, header.encoding, d.into_owned());
                if data.schemas.get(&header.id) != Some(&value) {
                    return Err(Damage(format!(
                        "the summary's Schema at byte {at} (schema {}) is not the data \
                         section's schema of that id",
                        header.id
                    )));
                }
            }
            Record::Channel(c) => {
                if data.channels.get(&c.id) != Some(&c) {
                    return Err(Damage(format!(
                        "the summary's Channel at byte {at} (channel {}) is not the data \
                         section's channel of that id",
                        c.id
                    )));
                }
            }
            Record::ChunkIndex(index) => {
                let chunk = data.chunks.get(chunk_indexes).ok_or_else(|| {
                    Damage(format!(
                        "the ChunkIndex at byte {at} indexes a chunk the data section does not \
                         have (it has {})",
                        data.chunks.len()
                    ))
                })?;
                check_chunk_index(&index, chunk, at)?;
                chunk_indexes += 1;
            }
            Record::AttachmentIndex(index) => {
                let a = data.attachments.get(attachment_indexes).ok_or_else(|| {
                    Damage(format!(
                        "the AttachmentIndex at byte {at} indexes an attachment the data section \
                         does not have (it has {})",
                        data.attachments.len()
                    ))
                })?;
                let h = &a.header;
                if (
                    index.offset,
                    index.length,
                    index.log_time,
                    index.create_time,
                    index.data_size,
                    &index.name,
                    &index.media_type,
                ) != (
                    a.offset,
                    a.length,
                    h.log_time,
                    h.create_time,
                    a.data_size,
                    &h.name,
                    &h.media_type,
                ) {
                    return Err(Damage(format!(
                        "the AttachmentIndex at byte {at} does not describe the Attachment at \
                         byte {} ({:?}, {} bytes of data)",
                        a.offset, h.name, a.data_size
                    )));
                }
                attachment_indexes += 1;
            }
            Record::MetadataIndex(index) => {
                let m = data.metadata.get(metadata_indexes).ok_or_else(|| {
                    Damage(format!(
                        "the MetadataIndex at byte {at} indexes a metadata record the data \
                         section does not have (it has {})",
                        data.metadata.len()
                    ))
                })?;
                if (index.offset, index.length, &index.name) != (m.0, m.1, &m.2) {
                    return Err(Damage(format!(
                        "the MetadataIndex at byte {at} does not describe the Metadata at byte \
                         {} ({:?})",
                        m.0, m.2
                    )));
                }
                metadata_indexes += 1;
            }
            Record::Statistics(s) => {
                statistics = true;
                check_statistics(&s, data, at)?;
            }
            Record::SummaryOffset(o) => offsets.push((at, o)),
            _ => {
                return Err(Damage(format!(
                    "{} at byte {at} in the summary section: not a record a redrock run file \
                     holds there",
                    kind(opcode)
                )));
            }
        }
        pos += usize::try_from(length).unwrap_or(usize::MAX);
    }
    if chunk_indexes != data.chunks.len() {
        return Err(Damage(format!(
            "the summary indexes {chunk_indexes} chunks; the data section has {}",
            data.chunks.len()
        )));
    }
    if (attachment_indexes, metadata_indexes) != (data.attachments.len(), data.metadata.len()) {
        return Err(Damage(format!(
            "the summary indexes {attachment_indexes} attachments and {metadata_indexes} \
             metadata records; the data section has {} and {}",
            data.attachments.len(),
            data.metadata.len()
        )));
    }
    if !statistics {
        return Err(Damage(
            "the summary section has no Statistics record".to_owned(),
        ));
    }
    // The summary offsets: one per group before them, each naming its group exactly; the
    // footer points at the first.
    let offset_start = offsets.first().map_or(0, |(at, _)| *at);
    if footer.summary_offset_start != offset_start {
        return Err(Damage(format!(
            "the Footer at byte {} puts the summary offsets at byte {}; they start at byte \
             {offset_start}",
            start + summary.len() as u64,
            footer.summary_offset_start
        )));
    }
    let indexed: Vec<(u8, u64, u64)> = groups
        .iter()
        .copied()
        .filter(|g| g.0 != op::SUMMARY_OFFSET)
        .collect();
    for (k, (at, o)) in offsets.iter().enumerate() {
        let group = indexed.get(k);
        if group != Some(&(o.group_opcode, o.group_start, o.group_length)) {
            return Err(Damage(format!(
                "the SummaryOffset at byte {at} names a group of {} at byte {} ({} bytes); the \
                 summary's group {k} is {}",
                kind(o.group_opcode),
                o.group_start,
                o.group_length,
                group.map_or("missing".to_owned(), |g| format!(
                    "{} at byte {} ({} bytes)",
                    kind(g.0),
                    g.1,
                    g.2
                ))
            )));
        }
    }
    if offsets.len() != indexed.len() {
        return Err(Damage(format!(
            "{} summary offsets for {} groups",
            offsets.len(),
            indexed.len()
        )));
    }
    Ok(())
}

/// A chunk index against its chunk: place, length, times, sizes, compression and where its
/// message indexes lie.
fn check_chunk_index(index: &records::ChunkIndex, chunk: &Chunk, at: u64) -> Result<(), Damage> {
    let index_length: u64 = chunk.indexes.values().map(|&(_, len)| len).sum();
    let offsets: BTreeMap<u16, u64> = chunk
        .indexes
        .iter()
        .map(|(&channel, &(offset, _))| (channel, offset))
        .collect();
    let h = &chunk.header;
    for (field, said, is) in [
        ("chunk_start_offset", index.chunk_start_offset, chunk.offset),
        ("chunk_length", index.chunk_length, chunk.length),
        (
            "message_start_time",
            index.message_start_time,
            h.message_start_time,
        ),
        (
            "message_end_time",
            index.message_end_time,
            h.message_end_time,
        ),
        ("compressed_size", index.compressed_size, h.compressed_size),
        (
            "uncompressed_size",
            index.uncompressed_size,
            h.uncompressed_size,
        ),
        (
            "message_index_length",
            index.message_index_length,
            index_length,
        ),
    ] {
        if said != is {
            return Err(Damage(format!(
                "the ChunkIndex at byte {at} says {field} {said}; the Chunk at byte {} has {is}",
                chunk.offset
            )));
        }
    }
    if index.compression != h.compression {
        return Err(Damage(format!(
            "the ChunkIndex at byte {at} says compression {:?}; the Chunk at byte {} has {:?}",
            index.compression, chunk.offset, h.compression
        )));
    }
    if index.message_index_offsets != offsets {
        return Err(Damage(format!(
            "the ChunkIndex at byte {at} puts the message indexes of the Chunk at byte {} at \
             {:?}; they are at {offsets:?}",
            chunk.offset, index.message_index_offsets
        )));
    }
    Ok(())
}

/// The statistics against what the data section holds.
fn check_statistics(s: &records::Statistics, data: &DataSection, at: u64) -> Result<(), Damage> {
    let (first, last) = data.times.unwrap_or((0, 0));
    for (field, said, is) in [
        ("message_count", s.message_count, data.messages),
        (
            "schema_count",
            u64::from(s.schema_count),
            data.schemas.len() as u64,
        ),
        (
            "channel_count",
            u64::from(s.channel_count),
            data.channels.len() as u64,
        ),
        (
            "attachment_count",
            u64::from(s.attachment_count),
            data.attachments.len() as u64,
        ),
        (
            "metadata_count",
            u64::from(s.metadata_count),
            data.metadata.len() as u64,
        ),
        (
            "chunk_count",
            u64::from(s.chunk_count),
            data.chunks.len() as u64,
        ),
        ("message_start_time", s.message_start_time, first),
        ("message_end_time", s.message_end_time, last),
    ] {
        if said != is {
            return Err(Damage(format!(
                "the Statistics at byte {at} say {field} {said}; the data section has {is}"
            )));
        }
    }
    if s.channel_message_counts != data.per_channel {
        return Err(Damage(format!(
            "the Statistics at byte {at} count the channels' messages as {:?}; the data section \
             has {:?}",
            s.channel_message_counts, data.per_channel
        )));
    }
    Ok(())
}

/// The two CRCs alone (analyze's reading of a finished file): the data section's against
/// `DataEnd`, the summary section's against the footer, each in one streaming pass. A
/// finished redrock file always records both.
pub(super) fn check_crcs(path: &std::path::Path) -> Result<(), Damage> {
    let file = File::open(path).map_err(|e| Damage(format!("cannot open: {e}")))?;
    let size = file
        .metadata()
        .map_err(|e| Damage(format!("cannot stat: {e}")))?
        .len();
    let mut file = BufReader::with_capacity(1 << 16, file);
    let magic = mcap::MAGIC.len() as u64;
    let Some(footer_at) = size.checked_sub(magic + FOOTER_BYTES) else {
        return Err(Damage(format!("{size} bytes: too short for an MCAP file")));
    };
    file.seek(SeekFrom::Start(footer_at))
        .map_err(|e| Damage(format!("cannot seek: {e}")))?;
    let footer = read_exact(&mut file, FOOTER_BYTES, "the Footer", footer_at)?;
    if footer[0] != op::FOOTER {
        return Err(Damage(format!("no Footer at byte {footer_at}")));
    }
    let field = |k: usize| u64::from_le_bytes(footer[k..k + 8].try_into().unwrap_or([0; 8]));
    let summary_start = field(9);
    let summary_crc = u32::from_le_bytes(footer[25..29].try_into().unwrap_or([0; 4]));
    let Some(data_end_at) = summary_start
        .checked_sub(DATA_END_BYTES)
        .filter(|&d| d >= magic && summary_start <= footer_at)
    else {
        return Err(Damage(format!(
            "the Footer at byte {footer_at} puts the summary at byte {summary_start}, outside the \
             file's sections"
        )));
    };
    let hash = |file: &mut BufReader<File>,
                crc: &mut crc32fast::Hasher,
                from: u64,
                to: u64|
     -> Result<(), Damage> {
        file.seek(SeekFrom::Start(from))
            .map_err(|e| Damage(format!("cannot seek: {e}")))?;
        let mut left = to - from;
        let mut buf = vec![0u8; 1 << 16];
        while left > 0 {
            let n = usize::try_from(left.min(buf.len() as u64)).unwrap_or(buf.len());
            file.read_exact(&mut buf[..n])
                .map_err(|e| Damage(format!("cannot read: {e}")))?;
            crc.update(&buf[..n]);
            left -= n as u64;
        }
        Ok(())
    };
    let mut crc = crc32fast::Hasher::new();
    hash(&mut file, &mut crc, 0, data_end_at)?;
    let data_crc = crc.finalize();
    let end = read_exact(&mut file, DATA_END_BYTES, "the DataEnd record", data_end_at)?;
    let recorded = u32::from_le_bytes(end[9..13].try_into().unwrap_or([0; 4]));
    if end[0] != op::DATA_END || end[1..9] != 4u64.to_le_bytes() || recorded != data_crc {
        return Err(Damage(format!(
            "the data section's CRC does not match: DataEnd at byte {data_end_at} records \
             {recorded:#010x}, bytes 0..{data_end_at} hash to {data_crc:#010x}"
        )));
    }
    let mut crc = crc32fast::Hasher::new();
    hash(&mut file, &mut crc, summary_start, footer_at)?;
    crc.update(&footer[..FOOTER_BYTES as usize - 4]);
    let summary = crc.finalize();
    if summary != summary_crc {
        return Err(Damage(format!(
            "the summary section's CRC does not match: the Footer at byte {footer_at} records \
             {summary_crc:#010x}, the summary section and footer hash to {summary:#010x}"
        )));
    }
    Ok(())
}
