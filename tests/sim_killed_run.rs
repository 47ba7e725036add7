//! A killed run leaves `<out>.partial` whose completed chunks stay readable.

mod common;

use std::time::{Duration, Instant};

use common::{redrock, s, tmp};
use redrock_schemas::{ReadError, Record, RunReader, TopicSet};

#[test]
fn killed_run_leaves_readable_partial() {
    let dir = tmp();
    let out = dir.path().join("long.mcap");
    let partial = redrock_schemas::partial_path(&out);
    let mut child = redrock()
        .args([
            "sim",
            "run",
            "--group",
            "Q",
            "--structure",
            "3",
            "--out",
            s(&out),
            "--iterations",
            "2000000",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    // Wait until several compressed chunks are on disk.
    while std::fs::metadata(&partial).map_or(0, |m| m.len()) < 2_000_000 {
        assert!(
            started.elapsed() < Duration::from_mins(2),
            "run made no progress"
        );
        assert!(child.try_wait().unwrap().is_none(), "run ended early");
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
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
