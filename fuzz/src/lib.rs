//! Fuzz entry points of redrock's readers. Each takes the bytes of a would-be run file and
//! drives one reader through it as the tools do; none may panic, hang or allocate without
//! bound, whatever the bytes. The cargo-fuzz targets (`fuzz_targets/`, nightly) call them,
//! and so does the stable corpus replay (`tests/schemas_fuzz_corpus.rs` includes this file), so CI
//! replays every committed input without nightly.
//!
//! Beyond "does not panic", the entries check what the validation step promises: every
//! message it lets through agrees with the file's own header.

use std::sync::Arc;

use redrock_replay::catalog::{Catalog, Selection};
use redrock_schemas::validate::{FOV_VOXELS, Header};
use redrock_schemas::{LogMessage, ReadError, Record, RunReader, RunSource, TopicSet, Validator};

/// The bytes as a run in memory.
fn source(data: &[u8]) -> RunSource {
    RunSource::Memory {
        name: "fuzz.mcap".into(),
        bytes: Arc::from(data),
    }
}

/// Asserts what a validated message promises about its fields.
fn assert_valid(h: &Header, m: &LogMessage) {
    let n = h.agent_count as usize;
    let size = h.world_size_voxels;
    match &m.record {
        Record::Frame(f) => {
            for column in [&f.x_voxels, &f.y_voxels, &f.z_voxels] {
                assert_eq!(column.len(), n);
                assert!(column.iter().all(|&v| v < size));
            }
            assert_eq!(f.activity.len(), n);
            assert!(f.activity.iter().all(|a| (0..=5).contains(a)));
            assert!(f.fov_voxels.iter().all(|v| FOV_VOXELS.contains(v)));
        }
        Record::Epoch(e) => {
            assert_eq!(e.iterations_detect.len(), n);
            assert_eq!(e.fov_final_voxels.len(), n);
            for a in 0..n {
                let counts = redrock_schemas::roles::iterations_of(e, a);
                let sum: u64 = counts.iter().map(|&c| u64::from(c)).sum();
                assert_eq!(sum, u64::from(e.iterations));
            }
        }
        Record::Event(e) => {
            assert!(e.agent < h.agent_count);
            assert!(e.relays.iter().all(|&r| r < h.agent_count));
        }
        Record::World(w) => {
            assert_eq!(w.size_voxels, size);
            let base = u64::from(size) * u64::from(size);
            assert!(w.valued_rock_cells.iter().all(|&c| u64::from(c) < base));
        }
        Record::Run(_) | Record::Generation(_) | Record::Checkpoint(_) => {}
    }
}

/// Reads every message of `reader` through the validation step.
fn drain(reader: Result<RunReader, ReadError>) {
    let Ok(reader) = reader else { return };
    let mut validated = reader.validated(Validator::new());
    let mut errors = 0;
    while let Some(item) = validated.next() {
        match item {
            Ok(m) => {
                if let Some(h) = validated.validator().header() {
                    assert_valid(h, &m);
                }
            }
            Err(_) => errors += 1,
        }
    }
    assert!(errors <= 1, "a stream ends at its first error");
}

/// A log-time range drawn from the input, so range reads are fuzzed too.
fn range_of(data: &[u8]) -> std::ops::Range<u64> {
    let word = |at: usize| {
        let mut b = [0u8; 8];
        for (i, byte) in b.iter_mut().enumerate() {
            *byte = data.get(at + i).copied().unwrap_or(0);
        }
        u64::from_le_bytes(b) % (1 << 40)
    };
    let nanos = redrock_schemas::LOG_TIME_NANOS_PER_ITERATION;
    let start = word(data.len() / 3).saturating_mul(nanos);
    start..start.saturating_add(word(data.len() / 2).saturating_mul(nanos))
}

/// `RunReader` as the tools open it: through the summary when the file has one (else
/// linearly), every topic, then the summaries' topics in a log-time range.
pub fn reader_indexed(data: &[u8]) {
    let src = source(data);
    drain(src.open(TopicSet::ALL, None));
    drain(src.open(TopicSet::SUMMARIES, Some(range_of(data))));
}

/// `RunReader` as a killed run's `.partial` gets it: record by record, summary ignored.
pub fn reader_linear(data: &[u8]) {
    let src = source(data);
    drain(src.open_linear(TopicSet::ALL));
}

/// The replay catalogue: the small topics, then every selection.
pub fn catalog(data: &[u8]) {
    let Ok(catalog) = Catalog::read(source(data)) else {
        return;
    };
    let _ = catalog.available();
    let _ = catalog.warnings();
    for selection in [
        Selection::Default,
        Selection::Test,
        Selection::Epoch {
            generation: 0,
            epoch: 0,
        },
    ] {
        if let Ok(entry) = catalog.select(selection) {
            let n = entry.iterations(&catalog.run);
            let range = entry.log_time_range(0, n);
            assert!(range.start <= range.end);
            let _ = entry.name();
        }
    }
}

/// The replay scene builder: the default epoch's world, frames and events into an
/// in-memory recording, with field-of-view footprints.
pub fn scene(data: &[u8]) {
    let src = source(data);
    let Ok(catalog) = Catalog::read(&src) else {
        return;
    };
    let Ok(entry) = catalog.select(Selection::Default) else {
        return;
    };
    // A disabled stream: the scene builder does all its work (state, arithmetic, the
    // archetypes and columns it serializes) and rerun's own pipeline, which costs ~50 ms an
    // input, is skipped; `tests/replay.rs` decodes real `.rrd` output instead.
    let rec = rerun::RecordingStream::disabled();
    let end = entry.iterations(&catalog.run);
    let options = redrock_replay::scene::SceneOptions {
        fov_footprint: true,
        stride: 1,
    };
    let _ = redrock_replay::export::log_epoch(
        &rec,
        &catalog,
        entry,
        &src,
        (0, end),
        options,
        &mut |_| {},
    );
}

/// The Foxglove writer (`replay --foxglove`): the default epoch into an in-memory MCAP file,
/// with field-of-view footprints and a stride, which must then read back as MCAP.
pub fn foxglove(data: &[u8]) {
    let src = source(data);
    let Ok(catalog) = Catalog::read(&src) else {
        return;
    };
    let Ok(entry) = catalog.select(Selection::Default) else {
        return;
    };
    let end = entry.iterations(&catalog.run);
    let options = redrock_replay::scene::SceneOptions {
        fov_footprint: true,
        stride: 3,
    };
    if let Ok((_, out)) = redrock_replay::foxglove::write_epoch_to(
        &catalog,
        entry,
        &src,
        (0, end),
        options,
        std::io::Cursor::new(Vec::new()),
        &mut |_| {},
    ) {
        let bytes = out.into_inner();
        for m in mcap::MessageStream::new(&bytes).expect("the output is MCAP") {
            m.expect("every message of the output reads back");
        }
    }
}

/// The analyze ingest: `roles` of the default epoch (its summary and frames, or its frames
/// alone), and the `summary` row and report of the file.
pub fn ingest(data: &[u8]) {
    use redrock_analyze::commands::roles;
    use redrock_analyze::runs;
    let src = source(data);
    if let Ok(r) = roles::analyze(&src, roles::Selection::default()) {
        let active = r.agents.len() - r.group.inactive as usize;
        let sum =
            r.group.detectors + r.group.evaluators + r.group.communicators + r.group.unspecialized;
        assert!(
            active == 0 || (sum - 1.0).abs() < 1e-9,
            "shares sum to 1: {sum}"
        );
    }
    if let Ok((row, _)) = runs::row(&src) {
        let _ = redrock_analyze::report::render(
            std::slice::from_ref(&row),
            redrock_analyze::claims::Options::default(),
        );
    }
}
