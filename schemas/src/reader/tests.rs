//! The reader's tests: files written by the writer, cut, corrupted and crafted.

use super::guards::records_within;
use super::last::last_message_counting;
use super::*;
use crate::writer::RunWriter;

fn sample(path: &Path, frames: u32) {
    let mut w = RunWriter::create_with_chunk_size(path, 4096).unwrap();
    w.write_run(&proto::RunInfo {
        schema_version: Some(SCHEMA_VERSION),
        config_toml: "a = 1\n".into(),
        ..Default::default()
    })
    .unwrap();
    for i in 0..frames {
        let frame = proto::Frame {
            iteration: i,
            x_voxels: (0..100).map(|a| (a * 7 + i) % 200).collect(),
            ..Default::default()
        };
        w.write_frame(u64::from(i), &frame).unwrap();
    }
    w.write_epoch(
        u64::from(frames),
        &proto::EpochSummary {
            rrvg: 5,
            ..Default::default()
        },
    )
    .unwrap();
    w.finish().unwrap();
}

#[test]
fn round_trip_and_filter() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.mcap");
    sample(&path, 50);
    let all: Vec<_> = RunReader::open(&path, TopicSet::ALL)
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(all.len(), 52);
    let frames = all
        .iter()
        .filter(|m| matches!(m.record, Record::Frame(_)))
        .count();
    assert_eq!(frames, 50);
    let summaries: Vec<_> = RunReader::open(&path, TopicSet::SUMMARIES)
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(summaries.len(), 2);
    assert!(matches!(&summaries[1].record, Record::Epoch(e) if e.rrvg == 5));
    let times: Vec<u64> = all.iter().map(|m| m.log_time_nanos).collect();
    assert!(times.windows(2).all(|w| w[0] <= w[1]));
}

#[test]
fn summaries_skip_frame_only_chunks() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.mcap");
    sample(&path, 4000);
    let mut all = RunReader::open(&path, TopicSet::ALL).unwrap();
    assert!(all.is_indexed());
    assert_eq!(all.by_ref().count(), 4002);
    let (loaded_all, total) = all.chunks_loaded();
    assert_eq!(loaded_all, total);
    assert!(total > 10, "{total} chunks");
    let mut summaries = RunReader::open(&path, TopicSet::SUMMARIES).unwrap();
    assert!(summaries.is_indexed());
    let records: Vec<_> = summaries.by_ref().map(Result::unwrap).collect();
    assert_eq!(records.len(), 2);
    let (loaded, _) = summaries.chunks_loaded();
    // /run and /epochs are in the first and last chunks; the frame chunks between are
    // skipped.
    assert!(loaded <= 3, "{loaded} of {total} chunks loaded");
    // The linear path (what a .partial gets) yields the same records.
    let partial = dir.path().join("a.mcap.partial");
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&partial, &bytes[..bytes.len() - 40]).unwrap();
    let linear = RunReader::open(&partial, TopicSet::SUMMARIES).unwrap();
    assert!(!linear.is_indexed());
    let again: Vec<_> = linear.filter_map(Result::ok).collect();
    assert_eq!(again, records);
}

#[test]
fn log_time_range_loads_only_overlapping_chunks() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.mcap");
    sample(&path, 4000);
    let nanos = crate::LOG_TIME_NANOS_PER_ITERATION;
    let range = 1000 * nanos..1010 * nanos;
    let mut reader = RunReader::open_range(&path, TopicSet::ALL, Some(range.clone())).unwrap();
    let got: Vec<u32> = reader
        .by_ref()
        .map(|m| match m.unwrap().record {
            Record::Frame(f) => f.iteration,
            other => panic!("unexpected {other:?}"),
        })
        .collect();
    assert_eq!(got, (1000..1010).collect::<Vec<_>>());
    let (loaded, total) = reader.chunks_loaded();
    assert!(loaded <= 2 && total > 10, "{loaded} of {total}");
    // The linear path filters the same way.
    let partial = dir.path().join("a.mcap.partial");
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&partial, &bytes[..bytes.len() - 40]).unwrap();
    let n = RunReader::open_range(&partial, TopicSet::ALL, Some(range))
        .unwrap()
        .filter_map(Result::ok)
        .count();
    assert_eq!(n, 10);
}

#[test]
fn truncated_file_reads_completed_chunks() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.mcap");
    sample(&path, 4000);
    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let mut ok = 0;
    let mut errors = Vec::new();
    for m in RunReader::open(&cut, TopicSet::ALL).unwrap() {
        match m {
            Ok(_) => ok += 1,
            Err(e) => errors.push(e),
        }
    }
    assert!(ok > 50, "read {ok} messages");
    assert!(ok < 4001, "read {ok} messages of 4002");
    assert_eq!(errors.len(), 1);
    assert!(
        matches!(errors[0], ReadError::Truncated { .. }),
        "{:?}",
        errors[0]
    );
}

#[test]
fn not_mcap_and_unknown_major() {
    let dir = tempfile::tempdir().unwrap();
    let junk = dir.path().join("junk.mcap");
    std::fs::write(&junk, b"hello, this is not an mcap file").unwrap();
    assert!(matches!(
        RunReader::open(&junk, TopicSet::ALL),
        Err(ReadError::NotMcap { .. })
    ));

    let future = dir.path().join("future.mcap");
    let mut w = RunWriter::create(&future).unwrap();
    w.write_run(&proto::RunInfo {
        schema_version: Some(proto::SchemaVersion { major: 2, minor: 0 }),
        ..Default::default()
    })
    .unwrap();
    w.finish().unwrap();
    let err = read_run_info(&future).unwrap_err();
    assert!(matches!(err, ReadError::UnsupportedSchema { .. }), "{err}");
    assert!(err.to_string().contains("2.0"));
}

/// An evolution-like run: frames of `agents` agents, epoch summaries, a `/generations`
/// record per generation and a checkpoint every 5, in chunks of `chunk_bytes`.
fn evolution_like(path: &Path, generations: u32, agents: u32, chunk_bytes: u64) {
    let mut w = RunWriter::create_with_chunk_size(path, chunk_bytes).unwrap();
    w.write_run(&proto::RunInfo {
        schema_version: Some(SCHEMA_VERSION),
        ..Default::default()
    })
    .unwrap();
    let mut t = 0u64;
    for g in 0..generations {
        for i in 0..30u32 {
            let frame = proto::Frame {
                iteration: i,
                x_voxels: (0..agents).map(|a| (a * 7 + i + g) % 200).collect(),
                // Noise, so that 1 MiB chunks span several zstd blocks.
                y_voxels: (0..agents)
                    .map(|a| a.wrapping_mul(2_654_435_761) ^ (i * 40_503 + g * 7919))
                    .collect(),
                ..Default::default()
            };
            w.write_frame(t, &frame).unwrap();
            t += 1;
        }
        let epoch = proto::EpochSummary {
            generation: g,
            ..Default::default()
        };
        w.write_epoch(t, &epoch).unwrap();
        let summary = proto::GenerationSummary {
            generation: g,
            ..Default::default()
        };
        w.write_generation(t, &summary).unwrap();
        if g % 5 == 4 {
            let c = proto::Checkpoint {
                generation: g + 1,
                genes: vec![0.5; 2000],
                ..Default::default()
            };
            w.write_checkpoint(t, &c).unwrap();
        }
    }
    w.finish().unwrap();
}

/// The last `/generations` message as the linear reader finds it (the reference).
fn last_generation_linear(path: &Path) -> Option<u32> {
    let filter = TopicSet {
        generations: true,
        ..TopicSet::NONE
    };
    let mut last = None;
    for m in RunReader::open(path, filter).unwrap() {
        match m {
            Ok(LogMessage {
                record: Record::Generation(g),
                ..
            }) => last = Some(g.generation),
            Ok(_) => {}
            Err(e) => {
                assert!(e.is_damage(), "{e}");
                break;
            }
        }
    }
    last
}

/// Cuts `whole` at every `step` bytes (and near its ends) and compares
/// [`last_message`] with a linear read; returns the most chunks it decompressed.
fn compare_cuts(dir: &Path, whole: &Path, step: usize) -> usize {
    let bytes = std::fs::read(whole).unwrap();
    let filter = TopicSet {
        generations: true,
        ..TopicSet::NONE
    };
    let cut = dir.join("cut.mcap.partial");
    let (mut compared, mut most) = (0, 0);
    for end in (8..bytes.len())
        .step_by(step)
        .chain([9, 100, bytes.len() - 1])
    {
        std::fs::write(&cut, &bytes[..end]).unwrap();
        let expected = last_generation_linear(&cut);
        let (m, chunks) = last_message_counting(&cut, filter).unwrap();
        let g = m.map(|m| match m.record {
            Record::Generation(g) => g.generation,
            other => panic!("not a generation: {other:?}"),
        });
        assert_eq!(g, expected, "cut at {end} of {}", bytes.len());
        most = most.max(chunks);
        compared += usize::from(expected.is_some());
    }
    assert!(compared > 50, "{compared} cuts held a generation");
    most
}

#[test]
fn last_message_of_files_cut_inside_a_large_chunk() {
    // 1 MiB chunks, as the simulator writes them: a linear read decodes a cut chunk as
    // far as its complete zstd blocks go, and so must last_message.
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("big.mcap");
    evolution_like(&whole, 14, 2000, 1 << 20);
    let size = std::fs::metadata(&whole).unwrap().len() as usize;
    assert!(size > 3 << 20, "{size} bytes: several chunks");
    let most = compare_cuts(dir.path(), &whole, size / 150);
    assert!(most <= 4, "{most} chunks decompressed");
}

#[test]
fn last_message_of_cut_files_matches_a_linear_read_and_reads_few_chunks() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("e.mcap");
    evolution_like(&whole, 60, 100, 4096);
    let filter = TopicSet {
        generations: true,
        ..TopicSet::NONE
    };
    // The complete file (the scan stops at the summary section).
    let (m, chunks) = last_message_counting(&whole, filter).unwrap();
    assert!(matches!(m.unwrap().record, Record::Generation(g) if g.generation == 59));
    assert!(chunks <= 2, "{chunks} chunks decompressed");
    // Cut anywhere, what a killed run leaves: the chunk that defines the channels, the
    // cut one at the end, the one holding the answer (and one more when the answer's
    // chunk has not all its message indexes), not the hundreds of the file.
    let size = std::fs::metadata(&whole).unwrap().len() as usize;
    let most = compare_cuts(dir.path(), &whole, size / 400);
    assert!(most <= 4, "{most} chunks decompressed");
    // No topic wanted: nothing. Not MCAP: the same error as RunReader.
    assert!(last_message(&whole, TopicSet::NONE).unwrap().is_none());
    let junk = dir.path().join("junk.mcap.partial");
    std::fs::write(&junk, b"nope").unwrap();
    assert!(matches!(
        last_message(&junk, filter),
        Err(ReadError::NotMcap { .. })
    ));
}

#[test]
fn last_message_refuses_a_chunk_that_claims_more_than_the_file_can_hold() {
    // A chunk header is a claim from the file: ChunkReader reserves the claimed
    // uncompressed size, so an unbounded claim is an allocation failure (abort).
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("e.mcap");
    evolution_like(&whole, 20, 100, 4096);
    let mut bytes = std::fs::read(&whole).unwrap();
    // Every top-level chunk's uncompressed_size (body offset 16) set to u64::MAX.
    let mut pos = mcap::MAGIC.len();
    let mut chunks = 0;
    while pos + 9 <= bytes.len() {
        let opcode = bytes[pos];
        let length = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap());
        if opcode == mcap::records::op::DATA_END {
            break;
        }
        if opcode == mcap::records::op::CHUNK {
            bytes[pos + 9 + 16..pos + 9 + 24].copy_from_slice(&u64::MAX.to_le_bytes());
            chunks += 1;
        }
        pos += 9 + usize::try_from(length).unwrap();
    }
    assert!(chunks > 2, "{chunks} chunks");
    let hostile = dir.path().join("hostile.mcap.partial");
    std::fs::write(&hostile, &bytes).unwrap();
    let filter = TopicSet {
        generations: true,
        ..TopicSet::NONE
    };
    match last_message(&hostile, filter) {
        Err(ReadError::Truncated { detail, .. }) => {
            assert!(detail.contains("uncompressed"), "{detail}");
        }
        other => panic!("expected a refused chunk, got {other:?}"),
    }
}

#[test]
fn foreign_schema_name_is_refused() {
    assert!(check_schema_name("redrock.v1.Frame").is_ok());
    assert!(check_schema_name("redrock.v2.Frame").is_err());
    assert!(check_schema_name("other.Thing").is_ok());
}

/// An MCAP record: opcode, length, body.
fn record(opcode: u8, body: &[u8]) -> Vec<u8> {
    let mut v = vec![opcode];
    v.extend_from_slice(&(body.len() as u64).to_le_bytes());
    v.extend_from_slice(body);
    v
}

fn string(s: &[u8]) -> Vec<u8> {
    let mut v = (s.len() as u32).to_le_bytes().to_vec();
    v.extend_from_slice(s);
    v
}

/// A finished file passes both checks; a byte flipped inside a chunk passes the
/// structural one and fails the full one (its CRC); a cut footer fails both.
#[test]
fn structural_and_full_checks() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    crate::synthetic::write(
        &path,
        &crate::synthetic::SyntheticRun {
            frames: true,
            ..crate::synthetic::SyntheticRun::default()
        },
    )
    .unwrap();
    check_structure(&path).unwrap();
    let whole = check_full(&path).unwrap();
    assert!(whole.messages > 0 && whole.chunks > 0, "{whole:?}");
    let bytes = std::fs::read(&path).unwrap();

    // A byte in the middle of the first chunk's compressed data.
    let mut file = File::open(&path).unwrap();
    let summary = read_summary(&mut file, bytes.len() as u64).unwrap();
    let c = &summary.chunk_indexes[0];
    let at = usize::try_from(c.chunk_start_offset + c.chunk_length / 2).unwrap();
    let mut flipped = bytes.clone();
    flipped[at] ^= 0x40;
    let f = dir.path().join("flipped.mcap");
    std::fs::write(&f, &flipped).unwrap();
    check_structure(&f).unwrap();
    let err = check_full(&f).unwrap_err();
    assert!(
        err.0.to_lowercase().contains("crc") || err.0.contains("decompress"),
        "{err}"
    );

    // The footer cut off (the last 20 bytes).
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() - 20]).unwrap();
    assert!(check_structure(&cut).is_err());
    assert!(check_full(&cut).is_err());
}

#[test]
fn fields_claiming_more_than_their_record_are_not_parsed() {
    // Found by fuzzing: a Metadata record whose name claims 4 GB made mcap's parser
    // reserve 4 GB before reading it.
    let mut metadata = (0xF8FF_FFFFu32).to_le_bytes().to_vec();
    metadata.extend_from_slice(b"name");
    assert!(!fields_fit(op::METADATA, &metadata));
    let fine = [string(b"redrock.run"), 0u32.to_le_bytes().to_vec()].concat();
    assert!(fields_fit(op::METADATA, &fine));
    // A channel: id, schema id, topic, encoding, and a metadata map whose value overruns.
    let mut channel = vec![1, 0, 1, 0];
    channel.extend(string(b"/frames"));
    channel.extend(string(b"protobuf"));
    let map = [string(b"k"), (1000u32).to_le_bytes().to_vec()].concat();
    channel.extend(string(&map));
    assert!(!fields_fit(op::CHANNEL, &channel));
    // Fixed-size records are not inspected.
    assert!(fields_fit(op::MESSAGE, &[0; 3]));
}

/// A file with an uncompressed chunk holding a schema, a channel and an empty message
/// whose length field is `message_len` (its body is 22 bytes: the message header).
fn uncompressed_chunk_file(message_len: u64) -> Vec<u8> {
    let schema = [
        vec![1, 0],
        string(b"redrock.v1.Frame"),
        string(b"protobuf"),
        string(b""),
    ]
    .concat();
    let channel = [
        vec![1, 0, 1, 0],
        string(b"/frames"),
        string(b"protobuf"),
        0u32.to_le_bytes().to_vec(),
    ]
    .concat();
    let mut message = record(
        op::MESSAGE,
        &[
            1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
        ],
    );
    message[1..9].copy_from_slice(&message_len.to_le_bytes());
    let records = [
        record(op::SCHEMA, &schema),
        record(op::CHANNEL, &channel),
        message,
    ]
    .concat();
    let mut chunk = vec![0; 24];
    chunk.extend_from_slice(&0u32.to_le_bytes()); // no CRC
    chunk.extend(string(b"")); // no compression
    chunk.extend_from_slice(&(records.len() as u64).to_le_bytes());
    chunk.extend(records);
    let header = [string(b"redrock"), string(b"test")].concat();
    [
        mcap::MAGIC.to_vec(),
        record(op::HEADER, &header),
        record(op::CHUNK, &chunk),
        record(0x0F, &[0; 4]), // data end
        record(op::FOOTER, &[0; 20]),
        mcap::MAGIC.to_vec(),
    ]
    .concat()
}

fn read_all(bytes: Vec<u8>) -> (usize, Option<ReadError>) {
    let source = RunSource::Memory {
        name: "test.mcap".into(),
        bytes: bytes.into(),
    };
    let mut ok = 0;
    let mut error = None;
    for m in source.open_linear(TopicSet::ALL).unwrap() {
        match m {
            Ok(_) => ok += 1,
            Err(e) => error = Some(e),
        }
    }
    (ok, error)
}

#[test]
fn an_uncompressed_chunk_whose_records_overrun_it_ends_the_read() {
    // Found by fuzzing: mcap's linear reader read past such a chunk, and its remaining
    // count underflowed (a panic in debug builds, a wrap in release).
    let (ok, error) = read_all(uncompressed_chunk_file(22));
    assert_eq!((ok, error.is_none()), (1, true), "{error:?}");
    let (ok, error) = read_all(uncompressed_chunk_file(23));
    assert_eq!(ok, 0);
    let error = error.expect("the read stops");
    assert!(error.is_damage(), "{error}");
    assert!(
        error.to_string().contains("uncompressed chunk at byte"),
        "{error}"
    );
    // Three empty records fill 27 bytes exactly; a record whose header straddles the end
    // of the chunk overruns it; a file that ends inside the chunk is only cut short.
    assert!(records_within(&[0; 27], 27));
    assert!(!records_within(&[0; 30], 20));
    assert!(records_within(&[0; 12], 27));
}

#[test]
fn records_are_bounded_by_the_file_and_decompression_by_its_size() {
    assert_eq!(record_limit(0), MIN_RECORD_LIMIT);
    assert_eq!(record_limit(1 << 20), 16 << 20);
    assert_eq!(record_limit(u64::MAX), RECORD_LENGTH_LIMIT);
    // 128 messages of 1 MiB of zeros: a file of some 70 kB (most of it the embedded schemas)
    // that decompresses to 128 MiB.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bomb.mcap");
    let mut w = RunWriter::create_with_chunk_size(&path, 1 << 20).unwrap();
    w.write_run(&proto::RunInfo {
        schema_version: Some(SCHEMA_VERSION),
        ..Default::default()
    })
    .unwrap();
    let frame = proto::Frame {
        x_voxels: vec![0; 1 << 20],
        ..Default::default()
    };
    for i in 0..128 {
        w.write_frame(i, &frame).unwrap();
    }
    w.finish().unwrap();
    let size = std::fs::metadata(&path).unwrap().len();
    assert!(size * MAX_EXPANSION < 128 << 20, "{size} bytes");
    let bytes = std::fs::read(&path).unwrap();
    let (ok, error) = read_all(bytes);
    let error = error.expect("the read stops");
    assert!(
        error.to_string().contains("times the file's size"),
        "{error}"
    );
    assert!(ok < 128, "{ok} messages before the bound");
}
