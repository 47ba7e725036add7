//! The summary section against the data section: its copies of the schemas and channels,
//! every chunk index against its chunk, the statistics against the counts, the summary
//! offsets against the groups.

use std::collections::BTreeMap;

use mcap::records::{self, Record, op};

use super::super::findings::Damage;

use super::{Chunk, DataSection, kind, parse};

/// The summary section's records against the data section, group by group.
pub(super) fn check_summary(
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
                as_in_data(
                    data.schemas.get(&header.id),
                    &value,
                    "Schema",
                    header.id,
                    at,
                )?;
            }
            Record::Channel(c) => as_in_data(data.channels.get(&c.id), &c, "Channel", c.id, at)?,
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

/// A summary's `record` (Schema or Channel, with `id`, at byte `at`) against the data
/// section's record of that id, `in_data`.
fn as_in_data<T: PartialEq>(
    in_data: Option<&T>,
    summary: &T,
    record: &str,
    id: u16,
    at: u64,
) -> Result<(), Damage> {
    if in_data == Some(summary) {
        return Ok(());
    }
    let kind = record.to_lowercase();
    Err(Damage(format!(
        "the summary's {record} at byte {at} ({kind} {id}) is not the data section's {kind} of \
         that id"
    )))
}

/// The statistics against what the data section holds.
fn check_statistics(s: &records::Statistics, data: &DataSection, at: u64) -> Result<(), Damage> {
    // A count of the Statistics record (u16 or u32) and a length here.
    fn count(said: impl Into<u64>, is: usize) -> (u64, u64) {
        (said.into(), is as u64)
    }
    let (first, last) = data.times.unwrap_or((0, 0));
    for (field, (said, is)) in [
        ("message_count", (s.message_count, data.messages)),
        ("schema_count", count(s.schema_count, data.schemas.len())),
        ("channel_count", count(s.channel_count, data.channels.len())),
        (
            "attachment_count",
            count(s.attachment_count, data.attachments.len()),
        ),
        (
            "metadata_count",
            count(s.metadata_count, data.metadata.len()),
        ),
        ("chunk_count", count(s.chunk_count, data.chunks.len())),
        ("message_start_time", (s.message_start_time, first)),
        ("message_end_time", (s.message_end_time, last)),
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
