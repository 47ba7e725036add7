//! Whether a finished run file can be trusted: [`check_structure`] (magic at both ends,
//! footer, summary, chunk indexes; reads the head, tail and summary only) and [`check_full`]
//! (every chunk decompressed within its recorded size, its CRC compared, every message
//! decoded).

use std::collections::HashMap;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use mcap::records::op;

use super::guards::{Fields, plausible, read_summary, summary_fits};
use super::{MAX_EXPANSION, MIN_BYTES_ALLOWED, RECORD_LENGTH_LIMIT};
use crate::topic::decode;
use crate::{Topic, TopicSet};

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
    let kinds: HashMap<u16, Option<Topic>> = summary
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
pub(super) fn decode_chunk(
    records: &[u8],
    kinds: &HashMap<u16, Option<Topic>>,
) -> Result<u64, String> {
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
pub(super) fn check_chunk(
    file: &mut File,
    c: &mcap::records::ChunkIndex,
) -> Result<Vec<u8>, String> {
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
    if opcode != op::CHUNK {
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
