//! One chunk record checked and opened, and one message decoded: what the full check of a
//! finished file (`sections.rs`) does to every chunk it walks.

use mcap::records::op;

use super::{MAX_EXPANSION, MIN_BYTES_ALLOWED, RECORD_LENGTH_LIMIT};
use crate::topic::Topic;
use crate::topic::decode;

/// Decodes one message's bytes by its topic's schema.
pub(super) fn decode_message(kind: Topic, data: &[u8]) -> Result<(), String> {
    decode(kind, data).map(|_| ()).map_err(|e| e.to_string())
}

/// One chunk record (opcode, length and body): its header, and its records decompressed
/// within its recorded size, their CRC compared.
pub(super) fn chunk_records(
    record: &[u8],
) -> Result<(mcap::records::ChunkHeader, Vec<u8>), String> {
    if record.len() > RECORD_LENGTH_LIMIT {
        return Err(format!("{} bytes, over the record limit", record.len()));
    }
    let (Some(&opcode), Some(body)) = (record.first(), record.get(9..)) else {
        return Err("cut in its head".to_owned());
    };
    if opcode != op::CHUNK {
        return Err(format!("opcode {opcode:#04x}, not a chunk"));
    }
    let (header, data) = match mcap::parse_record(op::CHUNK, body) {
        Ok(mcap::records::Record::Chunk { header, data }) => (header, data),
        Ok(_) => unreachable!("a chunk opcode parses as a chunk"),
        Err(e) => return Err(format!("does not parse: {e}")),
    };
    let uncompressed = header.uncompressed_size;
    if uncompressed
        > (record.len() as u64)
            .saturating_mul(MAX_EXPANSION)
            .max(MIN_BYTES_ALLOWED)
    {
        return Err(format!("{uncompressed} bytes uncompressed: implausible"));
    }
    if data.len() as u64 != header.compressed_size {
        return Err(format!(
            "{} bytes of records, its header says {}",
            data.len(),
            header.compressed_size
        ));
    }
    let bound = usize::try_from(uncompressed).map_err(|_| "too large".to_owned())?;
    let records = match header.compression.as_str() {
        "" => data.to_vec(),
        "zstd" => {
            zstd::bulk::decompress(&data, bound).map_err(|e| format!("does not decompress: {e}"))?
        }
        other => {
            return Err(format!("compression {other:?}, not one redrock writes"));
        }
    };
    if records.len() != bound {
        return Err(format!(
            "decompresses to {} bytes, not {uncompressed}",
            records.len()
        ));
    }
    let crc = header.uncompressed_crc;
    let computed = crc32fast::hash(&records);
    if crc != computed {
        return Err(format!(
            "CRC mismatch: recorded {crc:#010x}, computed {computed:#010x}{}",
            if crc == 0 {
                " (0: no CRC recorded; redrock always records one)"
            } else {
                ""
            }
        ));
    }
    Ok((header, records))
}
