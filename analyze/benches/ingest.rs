//! Ingest benchmarks: reading run files for analysis, in MB/s of file and rows/s, for a
//! summaries read (the `/epochs` answer; frame chunks are skipped through the MCAP chunk
//! indexes) and a frames read (the summaries, then activities counted from every `/frames`
//! message of the selected epoch, as `roles` does).
//! Also the two checks a finished file gets before it is trusted (`experiment status` and
//! `--resume`: structure; `experiment verify`: every chunk's CRC and every message).
//! Run with `cargo bench -p redrock-analyze --bench ingest`; results in BENCHMARKS.md.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use redrock_analyze::ingest::{EpochKey, count_frames, read_run};
use redrock_schemas::synthetic::{SyntheticRun, write};

fn ingest(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temp dir");
    // A heuristic run recorded with frames: 100 agents x 2500 iterations.
    let frames = write(&dir.path().join("frames.mcap"), &SyntheticRun::default()).expect("writes");
    // An evolution-like run recorded as summaries: 300 epochs of 500 iterations.
    let summaries = write(
        &dir.path().join("summaries.mcap"),
        &SyntheticRun {
            iterations: 500,
            epochs: 300,
            frames: false,
            ..SyntheticRun::default()
        },
    )
    .expect("writes");
    let size = |p: &std::path::Path| std::fs::metadata(p).expect("written").len();
    let test = EpochKey {
        generation: 0,
        epoch: 0,
        test: true,
    };
    let mut group = c.benchmark_group("ingest");
    group.sample_size(20);
    group.throughput(Throughput::Bytes(size(&frames)));
    group.bench_function("frames_file_summaries_read", |b| {
        b.iter(|| read_run(&frames).expect("reads"));
    });
    group.bench_function("frames_file_frames_read", |b| {
        b.iter(|| {
            // As `roles` does it: the summaries, then the selected epoch's frames.
            let data = read_run(&frames).expect("reads");
            let range = data.frames_log_time_nanos(test).expect("the test epoch");
            let counts = count_frames(&frames, &data, test, range).expect("reads");
            assert_eq!(counts.frames, 2500);
        });
    });
    group.bench_function("frames_file_check_structure", |b| {
        b.iter(|| redrock_schemas::check_structure(&frames).expect("whole"));
    });
    group.bench_function("frames_file_check_full", |b| {
        b.iter(|| redrock_schemas::check_full(&frames).expect("whole"));
    });
    group.throughput(Throughput::Bytes(size(&summaries)));
    group.bench_function("summaries_file_300_epochs", |b| {
        b.iter(|| {
            let data = read_run(&summaries).expect("reads");
            assert_eq!(data.epochs.len(), 300);
        });
    });
    group.finish();
    eprintln!(
        "frames file {} bytes (250 000 agent-frame rows); summaries file {} bytes (30 000 agent-epoch rows)",
        size(&frames),
        size(&summaries)
    );
}

criterion_group!(benches, ingest);
criterion_main!(benches);
