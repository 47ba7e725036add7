//! One byte flipped anywhere in a finished run file is found: `experiment verify` (the full
//! check) and analyze's reading of a finished file (the CRCs) flag a flip in every kind of
//! record of real runs (header, attachment, metadata, chunk, message index, `DataEnd`, schema,
//! channel, chunk index, attachment index, metadata index, statistics, summary offset,
//! footer) and at 210 random offsets over three runs;
//! `verify` names the file, the record kind and its offset, and `--resume --verify` runs
//! such a file again to the reference bytes, keeping the damaged copy.
//!
//! No byte is exempt: the two CRCs (the data section's in `DataEnd`, the summary section's in
//! the footer) cover every byte but the magic at either end and the two CRC fields, which
//! the structural check and the comparisons themselves read. MCAP has no padding.

use crate::common;

use std::collections::BTreeMap;
use std::path::Path;

use common::{record, s, sim, tmp};
use mcap::records::op;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Every top-level record of an MCAP file: (opcode, start, end), the magic excluded.
fn records(bytes: &[u8]) -> Vec<(u8, usize, usize)> {
    let mut out = Vec::new();
    let mut pos = 8;
    while pos + 9 <= bytes.len() - 8 {
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        out.push((bytes[pos], pos, pos + 9 + len));
        pos += 9 + len;
    }
    assert_eq!(
        pos,
        bytes.len() - 8,
        "the records fill the file up to the end magic"
    );
    out
}

fn flipped(bytes: &[u8], at: usize, mask: u8) -> Vec<u8> {
    let mut b = bytes.to_vec();
    b[at] ^= mask;
    b
}

/// Writes `bytes` to `dir/name` and runs both checks; `Err` for each that flags it.
fn checks(dir: &Path, name: &str, bytes: &[u8]) -> (Result<(), String>, Result<(), String>) {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    let full = redrock_schemas::check_full(&path)
        .map(|_| ())
        .map_err(|d| d.0);
    let crcs = redrock_schemas::check_crcs(&path).map_err(|d| d.0);
    std::fs::remove_file(&path).unwrap();
    (full, crcs)
}

#[test]
fn a_flipped_byte_in_any_record_or_at_any_offset_is_found() {
    let dir = tmp();
    let runs = [
        record(
            dir.path(),
            "heuristic",
            "--method heuristic --group Q --structure 7 --seed 1 --iterations 400 --record events",
            &[],
        ),
        record(
            dir.path(),
            "conventional",
            "--method conventional --structure 4 --seed 3 --preset smoke --record summary",
            &[],
        ),
        record(
            dir.path(),
            "cone",
            "--method cone --structure 2 --seed 5 --preset smoke --record summary \
             --set evolution.generations=2",
            &[],
        ),
    ];
    // The offsets and masks: a fixed stream, so a failure can be run again.
    let mut draws = Xoshiro256PlusPlus::seed_from_u64(40);
    let mut kinds_flipped: BTreeMap<u8, usize> = BTreeMap::new();
    for run in &runs {
        let bytes = std::fs::read(run).unwrap();
        let name = run.file_name().unwrap().to_str().unwrap();
        let (full, crcs) = checks(dir.path(), "clean.mcap", &bytes);
        assert_eq!(
            (full, crcs),
            (Ok(()), Ok(())),
            "{name}: the clean file passes"
        );
        let recs = records(&bytes);
        // In each record: its opcode, a byte of its length, and its middle.
        let mut offsets: Vec<(usize, String)> = Vec::new();
        let mut seen: BTreeMap<u8, usize> = BTreeMap::new();
        for &(opcode, start, end) in &recs {
            let n = seen.entry(opcode).or_default();
            *n += 1;
            // Two records of each kind (the first and one more), every byte class of them.
            if *n > 2 {
                continue;
            }
            *kinds_flipped.entry(opcode).or_default() += 1;
            for at in [start, start + 1, start + 8, (start + 9 + end) / 2, end - 1] {
                offsets.push((at, format!("opcode {opcode:#04x} record at byte {start}")));
            }
        }
        for k in 0..70 {
            let at = draws.random_range(0..bytes.len());
            offsets.push((at, format!("random offset {k}")));
        }
        // The magic at either end.
        for at in [0, 7, bytes.len() - 8, bytes.len() - 1] {
            offsets.push((at, "the magic".to_owned()));
        }
        for (at, what) in offsets {
            let mask: u8 = draws.random_range(1..=255);
            let damaged = flipped(&bytes, at, mask);
            let (full, crcs) = checks(dir.path(), "damaged.mcap", &damaged);
            assert!(
                full.is_err(),
                "{name}: a flip at byte {at} ({what}, mask {mask:#04x}) passes the full check"
            );
            assert!(
                crcs.is_err(),
                "{name}: a flip at byte {at} ({what}, mask {mask:#04x}) passes the CRC check"
            );
        }
    }
    for opcode in [
        op::HEADER,
        op::CHUNK,
        op::MESSAGE_INDEX,
        op::DATA_END,
        op::SCHEMA,
        op::CHANNEL,
        op::CHUNK_INDEX,
        op::STATISTICS,
        op::SUMMARY_OFFSET,
        op::FOOTER,
        op::ATTACHMENT,
        op::METADATA,
        op::ATTACHMENT_INDEX,
        op::METADATA_INDEX,
    ] {
        assert!(
            kinds_flipped.contains_key(&opcode),
            "no record of opcode {opcode:#04x} in the runs: {kinds_flipped:?}"
        );
    }
}

/// Whether `message` names byte offset `at` exactly ("at byte 123", not "at byte 1234").
fn names_offset(message: &str, at: usize) -> bool {
    let key = format!("at byte {at}");
    message.match_indices(&key).any(|(i, _)| {
        !message[i + key.len()..]
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_digit())
    })
}

/// The kinds of record the full check names: a flip in the header, the configuration
/// attachment, the run metadata, a chunk, a message index, the `DataEnd` CRC, the summary's
/// copies of a schema and a channel, a chunk index, the attachment and metadata indexes, the
/// statistics, a summary offset and the footer each gives a message naming that record and
/// its offset.
#[test]
fn the_full_check_names_the_damaged_record() {
    let dir = tmp();
    let run = record(
        dir.path(),
        "conventional",
        "--method conventional --structure 4 --seed 3 --preset smoke --record summary",
        &[],
    );
    let bytes = std::fs::read(&run).unwrap();
    let recs = records(&bytes);
    let first = |opcode: u8| {
        *recs
            .iter()
            .find(|r| r.0 == opcode)
            .unwrap_or_else(|| panic!("a record of opcode {opcode:#04x}"))
    };
    // (opcode, byte within the record's body, words the message must hold)
    for (opcode, into_body, words) in [
        (op::HEADER, 6, "Header at byte"),
        (op::ATTACHMENT, 40, "Attachment at byte"),
        (op::METADATA, 30, "Metadata at byte"),
        (op::CHANNEL, 4, "Channel at byte"),
        (op::FOOTER, 3, "Footer at byte"),
        (op::MESSAGE_INDEX, 10, "MessageIndex at byte"),
        (op::SCHEMA, 4, "Schema at byte"),
        (op::CHUNK_INDEX, 0, "ChunkIndex at byte"),
        (op::STATISTICS, 0, "Statistics at byte"),
        (op::DATA_END, 0, "DataEnd at byte"),
        (op::CHUNK, 60, "Chunk at byte"),
        (op::ATTACHMENT_INDEX, 0, "AttachmentIndex at byte"),
        (op::METADATA_INDEX, 0, "MetadataIndex at byte"),
        (op::SUMMARY_OFFSET, 1, "SummaryOffset at byte"),
    ] {
        let (_, start, _) = first(opcode);
        let at = start + 9 + into_body;
        let (full, _) = checks(dir.path(), "damaged.mcap", &flipped(&bytes, at, 0x10));
        let message = full.expect_err("flagged");
        assert!(
            message.contains(words) && names_offset(&message, start),
            "a flip at byte {at} of the record of opcode {opcode:#04x} at byte {start}: {message}"
        );
    }
}

/// `experiment verify` flags files whose messages survive the flip (a message index after a
/// chunk, the summary's copy of a schema), naming file, record and offset, exit 3; then
/// `--resume --verify` runs them again to the reference bytes and keeps the damaged copies.
#[test]
fn verify_flags_index_and_summary_flips_and_resume_runs_them_again() {
    let dir = tmp();
    let reference = dir.path().join("reference");
    let args = |out: &Path| {
        vec![
            "experiment".to_owned(),
            "--preset".to_owned(),
            "smoke".to_owned(),
            "--methods".to_owned(),
            "heuristic".to_owned(),
            "--structures".to_owned(),
            "3".to_owned(),
            "--out".to_owned(),
            s(out).to_owned(),
        ]
    };
    let run = |a: Vec<String>| sim(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(run(args(&reference)).status.success());
    let work = dir.path().join("work");
    std::fs::create_dir(&work).unwrap();
    for e in std::fs::read_dir(&reference).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), work.join(e.file_name())).unwrap();
    }
    let files: Vec<String> = ["heuristic-A-s3-r00.mcap", "heuristic-Q-s3-r00.mcap"]
        .map(str::to_owned)
        .to_vec();
    for (file, opcode) in files.iter().zip([op::MESSAGE_INDEX, op::SCHEMA]) {
        let path = work.join(file);
        let bytes = std::fs::read(&path).unwrap();
        let (_, start, end) = *records(&bytes).iter().rfind(|r| r.0 == opcode).unwrap();
        std::fs::write(&path, flipped(&bytes, start.midpoint(end), 0x01)).unwrap();
    }
    let o = sim(&["experiment", "verify", s(&work)]);
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(o.status.code(), Some(3), "{stdout}{stderr}");
    let said = format!("{stdout}{stderr}");
    for (file, words) in files.iter().zip(["MessageIndex at byte", "Schema at byte"]) {
        assert!(
            said.lines()
                .any(|l| l.contains(file.as_str()) && l.contains(words)),
            "{file}: {words} not named in:\n{said}"
        );
    }
    let mut again = args(&work);
    again.extend(["--resume".to_owned(), "--verify".to_owned()]);
    assert!(run(again).status.success());
    for file in &files {
        assert!(
            std::fs::read(work.join(file)).unwrap() == std::fs::read(reference.join(file)).unwrap(),
            "{file}: not run again to the reference bytes"
        );
        let kept = std::fs::read_dir(&work)
            .unwrap()
            .filter_map(Result::ok)
            .any(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.contains(file.trim_end_matches(".mcap")) && n.contains("corrupt")
            });
        assert!(kept, "{file}: the damaged copy is not kept");
    }
    let o = sim(&["experiment", "verify", s(&work)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
