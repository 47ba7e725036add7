//! Replay benchmark: frames per second written to `.rrd`, and to a Foxglove MCAP file
//! (`--foxglove`), for 100 agents (a 2500-iteration run with frames and two events per
//! iteration), and each output's bytes per frame.
//! Run with `cargo bench -p redrock-replay --bench replay`; results in BENCHMARKS.md.

use clap::Parser;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use redrock_replay::export::replay;
use redrock_schemas::synthetic::{SyntheticRun, write};

#[derive(Parser)]
struct Args {
    #[command(flatten)]
    args: redrock_replay::commands::replay::ReplayArgs,
}

fn frames_to_rrd(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temp dir");
    let mcap = write(&dir.path().join("run.mcap"), &SyntheticRun::default()).expect("writes");
    let rrd = dir.path().join("run.rrd");
    let args = Args::parse_from([
        "bench",
        mcap.to_str().expect("utf-8"),
        "-o",
        rrd.to_str().expect("utf-8"),
    ])
    .args
    .request();
    let mut group = c.benchmark_group("replay_100_agents");
    group.sample_size(10);
    group.throughput(Throughput::Elements(2500));
    group.bench_function("frames_to_rrd", |b| {
        b.iter(|| {
            let outcome = replay(&args).expect("replays");
            assert_eq!(outcome.logged.frames, 2500);
        });
    });
    group.finish();
    // Absent when a filter left the function out.
    if let Ok(m) = std::fs::metadata(&rrd) {
        eprintln!(
            ".rrd: {} bytes for 2500 frames = {:.0} bytes per frame",
            m.len(),
            m.len() as f64 / 2500.0
        );
    }
}

fn frames_to_foxglove(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temp dir");
    let mcap = write(&dir.path().join("run.mcap"), &SyntheticRun::default()).expect("writes");
    let out = dir.path().join("run-foxglove.mcap");
    let args = Args::parse_from([
        "bench",
        mcap.to_str().expect("utf-8"),
        "--foxglove",
        out.to_str().expect("utf-8"),
    ])
    .args
    .request();
    let mut group = c.benchmark_group("replay_100_agents");
    group.sample_size(10);
    group.throughput(Throughput::Elements(2500));
    group.bench_function("frames_to_foxglove", |b| {
        b.iter(|| {
            let outcome = replay(&args).expect("replays");
            assert_eq!(outcome.logged.frames, 2500);
        });
    });
    group.finish();
    if let Ok(m) = std::fs::metadata(&out) {
        eprintln!(
            "Foxglove MCAP: {} bytes for 2500 frames = {:.0} bytes per frame",
            m.len(),
            m.len() as f64 / 2500.0
        );
    }
}

criterion_group!(benches, frames_to_rrd, frames_to_foxglove);
criterion_main!(benches);
