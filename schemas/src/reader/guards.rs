//! The guards against hostile input: record-length limits scaled to the file, the framing
//! and field checks that run before the mcap crate parses anything, and the summary's
//! plausibility (a crafted length must not make the reader allocate or loop).

use std::io::SeekFrom;

use mcap::records::op;
use mcap::sans_io::linear_reader::LinearReader;
use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};

use super::{MAX_EXPANSION, MIN_BYTES_ALLOWED, ReadSeek, Source};
use crate::SCHEMA_VERSION;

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
pub(super) fn framing(
    file: &mut dyn ReadSeek,
    size: u64,
) -> std::io::Result<(u64, Option<String>)> {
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
        if head[0] == op::CHUNK && len >= CHUNK_HEAD + 8 && body_at <= size {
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
pub(super) fn records_within(data: &[u8], declared: u64) -> bool {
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

pub(super) fn linear_source(file: &mut dyn ReadSeek, size: u64) -> std::io::Result<Source> {
    file.seek(SeekFrom::Start(mcap::MAGIC.len() as u64))?;
    let options = mcap::sans_io::linear_reader::LinearReaderOptions::default()
        .with_skip_start_magic(true)
        .with_record_length_limit(record_limit(size));
    Ok(Source::Linear(Box::new(LinearReader::new_with_options(
        options,
    ))))
}

/// A cursor over a record's fields that checks each length prefix against what is left.
pub(super) struct Fields<'a>(pub(super) &'a [u8]);

impl Fields<'_> {
    pub(super) fn skip(&mut self, n: u64) -> Option<()> {
        self.0 = self.0.get(usize::try_from(n).ok()?..)?;
        Some(())
    }

    pub(super) fn len32(&mut self) -> Option<u64> {
        let b: [u8; 4] = self.0.get(..4)?.try_into().ok()?;
        self.0 = &self.0[4..];
        Some(u64::from(u32::from_le_bytes(b)))
    }

    pub(super) fn len64(&mut self) -> Option<u64> {
        let b: [u8; 8] = self.0.get(..8)?.try_into().ok()?;
        self.0 = &self.0[8..];
        Some(u64::from_le_bytes(b))
    }

    /// A string or byte array with a u32 length prefix.
    pub(super) fn bytes(&mut self) -> Option<()> {
        let n = self.len32()?;
        self.skip(n)
    }

    /// A map of strings, with a u32 length prefix in bytes.
    pub(super) fn string_map(&mut self) -> Option<()> {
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
pub(super) fn fields_fit(opcode: u8, data: &[u8]) -> bool {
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
pub(super) fn summary_fits(file: &mut dyn ReadSeek, size: u64) -> Option<bool> {
    summary_check(file, size).map(|r| r.is_ok())
}

/// What is wrong with a file's summary section: the first record whose fields do not fit
/// (its opcode and offset; the footer's own when the footer is damaged or points outside the
/// file), and where the footer is and puts the summary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct SummaryFault {
    pub(super) opcode: u8,
    pub(super) at: u64,
    pub(super) footer_at: u64,
    pub(super) summary_start: u64,
}

/// As [`summary_fits`], naming what is wrong (`None`: the file is too short for a footer, or
/// cannot be read).
pub(super) fn summary_check(
    file: &mut dyn ReadSeek,
    size: u64,
) -> Option<Result<(), SummaryFault>> {
    // Footer record (opcode, length, 20 bytes) and the closing magic.
    const FOOTER_BYTES: u64 = 1 + 8 + 20;
    let footer_at = size.checked_sub(FOOTER_BYTES + mcap::MAGIC.len() as u64)?;
    let mut footer = [0u8; FOOTER_BYTES as usize];
    file.seek(SeekFrom::Start(footer_at)).ok()?;
    file.read_exact(&mut footer).ok()?;
    let summary_start = u64::from_le_bytes(footer[9..17].try_into().ok()?);
    let fault = |opcode: u8, at: u64| {
        Some(Err(SummaryFault {
            opcode,
            at,
            footer_at,
            summary_start,
        }))
    };
    if footer[0] != op::FOOTER || footer[1..9] != 20u64.to_le_bytes() {
        return fault(footer[0], footer_at);
    }
    if summary_start == 0 {
        return Some(Ok(()));
    }
    let Some(len) = footer_at.checked_sub(summary_start).filter(|&len| {
        summary_start >= mcap::MAGIC.len() as u64 && len <= RECORD_LENGTH_LIMIT as u64
    }) else {
        return fault(op::FOOTER, footer_at);
    };
    let mut section = vec![0u8; usize::try_from(len).ok()?];
    file.seek(SeekFrom::Start(summary_start)).ok()?;
    file.read_exact(&mut section).ok()?;
    let mut rest = Fields(&section);
    while let Some(&opcode) = rest.0.first() {
        let at = summary_start + (section.len() - rest.0.len()) as u64;
        let mut record = Fields(&rest.0[1..]);
        let whole = record.len64().and_then(|n| {
            let data = record.0.get(..usize::try_from(n).ok()?)?;
            Some((n, data))
        });
        match whole {
            Some((n, data)) if fields_fit(opcode, data) => {
                rest.skip(9 + n)?;
            }
            _ => return fault(opcode, at),
        }
    }
    Some(Ok(()))
}

/// The summary section of a complete file; `None` when there is none or it is damaged
/// (the caller then reads linearly, which finds and reports any damage itself).
pub(super) fn read_summary(file: &mut dyn ReadSeek, size: u64) -> Option<mcap::Summary> {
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
pub(super) fn plausible(summary: &mcap::Summary, size: u64) -> bool {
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

pub(super) fn read_full(file: &mut dyn ReadSeek, buf: &mut [u8]) -> std::io::Result<usize> {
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

pub(super) fn check_schema_name(name: &str) -> Result<(), String> {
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
