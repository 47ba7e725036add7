//! Whether a finished run file can be trusted: [`check_structure`] (magic at both ends,
//! footer, summary, chunk indexes; reads the head, tail and summary only), [`check_crcs`]
//! (the data and summary sections' CRCs: every byte read, nothing decompressed) and
//! [`check_full`] (every integrity field the file carries, record by record: `sections.rs`).

use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use mcap::records::op;

use super::findings::{Damage, Verified};
use super::guards::{plausible, read_summary, summary_check};
use super::sections::record_kind;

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
    match summary_check(&mut file, size) {
        None => return Err(Damage("no footer record before the end magic".to_owned())),
        Some(Err(f)) if f.opcode == op::FOOTER && f.at == f.footer_at => {
            return Err(Damage(format!(
                "the Footer at byte {} puts the summary at byte {}, outside the file's sections",
                f.footer_at, f.summary_start
            )));
        }
        Some(Err(f)) if f.at == f.footer_at => {
            return Err(Damage(format!(
                "no Footer at byte {}, before the end magic: found {}",
                f.footer_at,
                record_kind(f.opcode)
            )));
        }
        Some(Err(f)) => {
            return Err(Damage(format!(
                "the summary section is damaged: the {} at byte {} does not hold its fields (the \
                 Footer at byte {} puts the summary at byte {})",
                record_kind(f.opcode),
                f.at,
                f.footer_at,
                f.summary_start
            )));
        }
        Some(Ok(())) => {}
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

/// The full check (`experiment verify`, `--resume --verify`): [`check_structure`], then every
/// integrity field the file carries, in one pass over it (`sections.rs`): every record of the
/// data section framed, every chunk decompressed within its recorded size with its CRC
/// compared and every message in it decoded by its channel's schema, every message index
/// against its chunk, the data section's CRC against `DataEnd`; then the summary's schemas,
/// channels, chunk indexes, statistics and summary offsets against the data section, and its
/// CRC against the footer. A byte flipped anywhere is found.
pub fn check_full(path: &Path) -> Result<Verified, Damage> {
    check_structure(path)?;
    super::sections::check_sections(path)
}

/// The cheaper check of a finished file's bytes (analyze's reading of a finished file):
/// [`check_structure`], then the data section's CRC against `DataEnd` and the summary's
/// against the footer, in one streaming pass, without decompressing anything. A byte flipped
/// anywhere is found; [`check_full`] names its record.
pub fn check_crcs(path: &Path) -> Result<(), Damage> {
    check_structure(path)?;
    super::sections::check_crcs(path)
}
