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

use super::findings::{Damage, Verified};
use super::guards::Fields;

mod data;
mod summary;

use data::walk_data;
use summary::check_summary;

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

/// The file at `path`, buffered for a streaming pass, and its size in bytes.
fn open_buffered(path: &std::path::Path) -> Result<(BufReader<File>, u64), Damage> {
    let file = File::open(path).map_err(|e| Damage(format!("cannot open: {e}")))?;
    let size = file
        .metadata()
        .map_err(|e| Damage(format!("cannot stat: {e}")))?
        .len();
    Ok((BufReader::with_capacity(1 << 16, file), size))
}

/// The full check of a finished file (`experiment verify`, `--resume --verify`): see the
/// module. `check_structure` has passed.
pub(super) fn check_sections(path: &std::path::Path) -> Result<Verified, Damage> {
    let (mut file, size) = open_buffered(path)?;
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

/// The two CRCs alone (analyze's reading of a finished file): the data section's against
/// `DataEnd`, the summary section's against the footer, each in one streaming pass. A
/// finished redrock file always records both.
pub(super) fn check_crcs(path: &std::path::Path) -> Result<(), Damage> {
    let (mut file, size) = open_buffered(path)?;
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
