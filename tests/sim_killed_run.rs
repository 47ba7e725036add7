//! A killed run leaves `<out>.partial` whose completed chunks stay readable.

use crate::common;

use std::path::Path;
use std::time::Duration;

use common::{kill_when, redrock, s, tmp};
use redrock_schemas::{ReadError, Record, RunReader, TopicSet};

#[test]
fn killed_run_leaves_readable_partial() {
    let dir = tmp();
    let out = dir.path().join("long.mcap");
    let partial = redrock_schemas::partial_path(&out);
    // Killed once several compressed chunks are on disk: a twentieth of the run.
    let killed = kill_when(
        small_run("2000000", s(&out)),
        Duration::from_millis(20),
        || std::fs::metadata(&partial).map_or(0, |m| m.len()) >= 2_000_000,
    );
    assert!(killed.is_some(), "run ended early");
    assert!(!out.exists(), "a killed run never looks complete");
    let mut frames = 0u32;
    let mut last_iteration = None;
    let mut run_seen = false;
    let mut truncated = None;
    for m in RunReader::open(&partial, TopicSet::ALL).unwrap() {
        match m {
            Ok(m) => match m.record {
                Record::Run(_) => run_seen = true,
                Record::Frame(f) => {
                    frames += 1;
                    assert_eq!(
                        last_iteration.map_or(0, |i: u32| i + 1),
                        f.iteration,
                        "frames are contiguous"
                    );
                    last_iteration = Some(f.iteration);
                }
                _ => {}
            },
            Err(e) => truncated = Some(e),
        }
    }
    assert!(run_seen);
    assert!(frames > 1000, "completed chunks readable: {frames} frames");
    assert!(
        matches!(truncated, Some(ReadError::Truncated { .. })),
        "the reader says the file is truncated: {truncated:?}"
    );
}

/// `SplitMix64`: the kill moments are random but the same on every run of the test.
struct Moments(u64);

impl Moments {
    fn next_below(&mut self, n: u64) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (z ^ (z >> 31)) % n.max(1)
    }
}

/// Messages of the complete `reference` run in chunks that end before its first `len` bytes
/// do: what a `.partial` of that length must give back. A chunk ending exactly at `len` may
/// still be open: the writer streams the chunk's data to the end of the file, then seeks
/// back to fill in its header, so a kill in between leaves the placeholder header.
fn messages_in_complete_chunks(reference: &[u8], len: u64) -> usize {
    let summary = mcap::Summary::read(reference).unwrap().unwrap();
    summary
        .chunk_indexes
        .iter()
        .filter(|c| c.chunk_start_offset + c.chunk_length < len)
        .map(|c| {
            summary
                .read_message_indexes(reference, c)
                .unwrap()
                .values()
                .map(Vec::len)
                .sum::<usize>()
        })
        .sum()
}

/// Where the first chunk of `reference` that does not end before `len` bytes starts (`len`
/// if every chunk there is complete). A chunk ending exactly at `len` counts as open (see
/// [`messages_in_complete_chunks`]).
fn open_chunk_start(reference: &[u8], len: u64) -> usize {
    let summary = mcap::Summary::read(reference).unwrap().unwrap();
    let start = summary
        .chunk_indexes
        .iter()
        .filter(|c| c.chunk_start_offset + c.chunk_length >= len)
        .map(|c| c.chunk_start_offset)
        .min()
        .unwrap_or(len)
        .min(len);
    usize::try_from(start).unwrap()
}

/// Every message the reader gives back from `path`, and the error that ended the read.
fn read_all(path: &std::path::Path) -> (Vec<redrock_schemas::LogMessage>, Option<ReadError>) {
    let mut read = Vec::new();
    let mut cut = None;
    for m in RunReader::open(path, TopicSet::ALL).unwrap() {
        match m {
            Ok(m) => read.push(m),
            Err(e) => cut = Some(e),
        }
    }
    (read, cut)
}

/// The bytes and messages of an uninterrupted [`small_run`] of `iterations`.
fn uninterrupted(
    dir: &std::path::Path,
    iterations: &str,
) -> (Vec<u8>, Vec<redrock_schemas::LogMessage>) {
    let whole = dir.join("whole.mcap");
    let o = redrock()
        .args(small_run(iterations, s(&whole)))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let all = RunReader::open(&whole, TopicSet::ALL)
        .unwrap()
        .map(Result::unwrap)
        .collect();
    (std::fs::read(&whole).unwrap(), all)
}

/// `sim run` of the killed-run tests: group Q, structure 3, seed 5, 10 explorers.
fn small_run(iterations: &str, out: &str) -> Vec<String> {
    [
        "sim",
        "run",
        "--group",
        "Q",
        "--structure",
        "3",
        "--seed",
        "5",
        "--iterations",
        iterations,
        "--set",
        "agents.explorers=10",
        "--out",
        out,
    ]
    .map(str::to_owned)
    .to_vec()
}

/// Starts `sim run` with `args`, kills it once its `.partial` has reached `target` bytes and
/// returns what the kill left there. `None` when the run had finished writing before the
/// signal arrived: it exited, renamed its file, or was killed while syncing its complete
/// `.partial`. Each of those files must then be the whole `reference` run.
fn kill_at_size(args: &[String], out: &Path, target: u64, reference: &[u8]) -> Option<Vec<u8>> {
    let partial = redrock_schemas::partial_path(out);
    let killed = kill_when(args, Duration::from_micros(200), || {
        std::fs::metadata(&partial).map_or(0, |m| m.len()) >= target
    });
    if out.exists() {
        // Renamed: only a finished run may look complete.
        assert!(!partial.exists(), "{}: both names exist", out.display());
        assert_eq!(
            std::fs::read(out).unwrap(),
            reference,
            "{} looks complete but is not the whole run (killed: {killed:?})",
            out.display()
        );
        std::fs::remove_file(out).unwrap();
        return None;
    }
    assert!(killed.is_some(), "the run exited 0 without its output");
    let bytes = std::fs::read(&partial).unwrap();
    if bytes == reference {
        std::fs::remove_file(&partial).unwrap();
        return None;
    }
    Some(bytes)
}

fn output(args: &[&str]) -> (Option<i32>, String, String) {
    let o = redrock().args(args).output().unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn killed_at_twenty_moments_loses_at_most_the_open_chunk() {
    const KILLS: usize = 20;
    const ATTEMPTS: usize = 10;
    const STRIDE: u32 = 250;
    let dir = tmp();
    let args = |out: &str| small_run("100000", out);
    // The uninterrupted run: the writer is deterministic, so every killed run's bytes are a
    // prefix of these.
    let (reference, all) = uninterrupted(dir.path(), "100000");
    // The writer flushes /run to disk at once, in a chunk of its own: a run killed at any
    // later moment says what it is.
    let summary = mcap::Summary::read(&reference).unwrap().unwrap();
    let header_end = summary.chunk_indexes[1].chunk_start_offset;
    let mut moments = Moments(11);
    let mut sizes = Vec::new();
    let mut late = 0;
    for k in 0..KILLS {
        // A moment chosen as the size the file has reached: the first kill right after the
        // header is on disk, the others anywhere up to 90% of the run.
        let target = if k == 0 {
            header_end + 1
        } else {
            header_end + 1 + moments.next_below(reference.len() as u64 * 9 / 10 - header_end)
        };
        let out = dir.path().join(format!("killed-{k}.mcap"));
        let partial = redrock_schemas::partial_path(&out);
        // A kill the busy machine delivered only after the run had written its last byte is
        // no mid-run kill: try the same moment again.
        let bytes = (0..ATTEMPTS)
            .find_map(|_| {
                let bytes = kill_at_size(&args(s(&out)), &out, target, &reference);
                late += usize::from(bytes.is_none());
                bytes
            })
            .unwrap_or_else(|| {
                panic!("kill {k}: the run finished before each of {ATTEMPTS} kills arrived")
            });
        sizes.push(bytes.len());
        // The writer streams a chunk and fills in its header when it closes it, so the
        // .partial is the uninterrupted run's bytes up to the chunk that was open.
        let open = open_chunk_start(&reference, bytes.len() as u64);
        assert_eq!(
            bytes[..open],
            reference[..open],
            "kill {k}: the .partial is the run up to its open chunk"
        );
        // The reader gives back every message of every finished chunk, and nothing else.
        let (read, cut) = read_all(&partial);
        assert!(
            matches!(cut, Some(ReadError::Truncated { .. })),
            "kill {k}: {cut:?}"
        );
        let complete = messages_in_complete_chunks(&reference, bytes.len() as u64);
        assert!(
            read.len() >= complete && !read.is_empty(),
            "kill {k}: {} messages read, {complete} in finished chunks",
            read.len()
        );
        assert_eq!(read[..], all[..read.len()], "kill {k}: the same messages");
        let frames = read
            .iter()
            .filter(|m| matches!(m.record, Record::Frame(_)))
            .count();

        // analyze: the roles over the frames that are there, exit 3.
        let (code, stdout, err) = output(&["analyze", "roles", s(&partial), "--format", "json"]);
        assert_eq!(code, Some(3), "kill {k}: {err}");
        if frames > 0 {
            let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
            assert_eq!(v["counts"]["source"], "frames", "kill {k}");
            assert_eq!(
                v["counts"]["iterations"],
                serde_json::json!([0, frames]),
                "kill {k}: roles over iterations 0..{frames}"
            );
            assert_eq!(v["agents"].as_array().unwrap().len(), 10);
            assert!(
                err.contains(&format!("iterations 0..{frames}")),
                "kill {k}: {err}"
            );
        } else {
            // Killed before its first frame was on disk: nothing to analyze, and it says so.
            assert!(
                err.contains("no /epochs record") || err.contains("no frames yet"),
                "kill {k}: {err}"
            );
        }
        let (code, _, err) = output(&["analyze", "summary", s(&partial)]);
        assert_eq!(code, Some(3), "kill {k}: {err}");
        assert!(err.contains("truncated"), "kill {k}: {err}");

        // replay: what is there, exit 3.
        let rrd = dir.path().join(format!("killed-{k}.rrd"));
        let stride = STRIDE.to_string();
        let (code, _, err) = output(&["replay", s(&partial), "--stride", &stride, "-o", s(&rrd)]);
        assert_eq!(code, Some(3), "kill {k}: {err}");
        if frames > 0 {
            let logged = frames.div_ceil(STRIDE as usize);
            assert!(
                err.contains(&format!("replayed {logged} frames")),
                "kill {k}: {logged} frames expected: {err}"
            );
            assert!(rrd.exists());
        } else {
            // Its world may be on disk (an epoch with no frames yet) or not.
            assert!(
                err.contains("replayed 0 frames") || err.contains("is not in the file"),
                "kill {k}: {err}"
            );
        }
        std::fs::remove_file(&partial).unwrap();
        let _ = std::fs::remove_file(&rrd);
    }
    sizes.sort_unstable();
    sizes.dedup();
    assert!(
        sizes.len() >= KILLS / 2,
        "the kills landed at different moments: {sizes:?} ({late} late kills retried)"
    );
}

/// The moment the twenty random kills can only hit by chance: the writer has streamed a
/// chunk's data to the end of the file and not yet sought back to fill in its header, so the
/// file ends exactly where the chunk does while the chunk still carries the placeholder header
/// (length and sizes all ones). Built from a finished run's bytes, so it is tested every time.
#[test]
fn killed_between_a_chunks_data_and_its_header() {
    let dir = tmp();
    let (reference, all) = uninterrupted(dir.path(), "20000");
    let summary = mcap::Summary::read(&reference).unwrap().unwrap();
    let chunks = &summary.chunk_indexes;
    assert!(chunks.len() >= 4, "{} chunks", chunks.len());
    for chunk in &chunks[1..chunks.len() - 1] {
        let start = usize::try_from(chunk.chunk_start_offset).unwrap();
        let end = usize::try_from(chunk.chunk_start_offset + chunk.chunk_length).unwrap();
        let mut bytes = reference[..end].to_vec();
        // Opcode, record length, then the chunk header: start and end time, uncompressed
        // size, uncompressed CRC, compression name, compressed size (MCAP spec, "Chunk").
        let ones = |b: &mut [u8]| b.fill(0xff);
        ones(&mut bytes[start + 1..start + 9]);
        bytes[start + 9..start + 25].fill(0);
        ones(&mut bytes[start + 25..start + 37]);
        let name_len =
            u32::from_le_bytes(bytes[start + 37..start + 41].try_into().unwrap()) as usize;
        ones(&mut bytes[start + 41 + name_len..start + 49 + name_len]);
        let partial = dir.path().join("window.mcap.partial");
        std::fs::write(&partial, &bytes).unwrap();

        let (read, cut) = read_all(&partial);
        assert!(
            matches!(cut, Some(ReadError::Truncated { .. })),
            "chunk at {start}: {cut:?}"
        );
        // Every message of the chunks before the open one, in order, and nothing else.
        let before = messages_in_complete_chunks(&reference, chunk.chunk_start_offset + 1);
        assert!(before > 0);
        assert_eq!(read.len(), before, "chunk at {start}");
        assert_eq!(read[..], all[..before], "chunk at {start}");
        let (code, _, err) = output(&["analyze", "summary", s(&partial)]);
        assert_eq!(code, Some(3), "chunk at {start}: {err}");
        assert!(err.contains("truncated"), "chunk at {start}: {err}");
    }
}
