//! The data section, record by record: every record framed, every chunk decompressed, its
//! CRC compared and its messages decoded, every message index against the chunk before it.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufReader;

use mcap::records::{self, Record, op};

use super::super::RECORD_LENGTH_LIMIT;
use super::super::chunk::{chunk_records, decode_message};
use super::super::findings::Damage;
use crate::topic::{Topic, TopicSet};

use super::{
    Attachment, Chunk, DataSection, HEAD, Place, RUN_METADATA_KEYS, kind, parse, read_exact,
};

/// One pass over the data section's records, from `start` to `end`, each hashed into `crc`.
pub(super) fn walk_data(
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
