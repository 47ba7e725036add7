//! `--threads`: the epochs of a generation run in parallel inside one run, and the file has
//! the same bytes at every thread count; a run killed while its epochs run in parallel
//! resumes to the uninterrupted bytes; an experiment composes `--threads` with `--jobs` and
//! leaves the record `status` counts core time by.

use crate::common;

use std::path::Path;

use common::{conventional_run_args, s, sim, tmp};
use redrock_schemas::{Record, RunReader, TopicSet};

/// `sim run` of a smoke NE run recording frames and events of every generation (so that
/// every epoch writes many records and a misordered one changes the bytes).
fn run_args<'a>(method: &'a str, structure: &'a str, seed: &'a str, out: &'a str) -> Vec<&'a str> {
    vec![
        "run",
        "--method",
        method,
        "--structure",
        structure,
        "--seed",
        seed,
        "--preset",
        "smoke",
        "--record",
        "frames",
        "--frame-generations",
        "1",
        "--frame-stride",
        "7",
        "--out",
        out,
    ]
}

/// At 2, 3 and 7 threads every NE method writes the file it writes on one thread, byte for
/// byte, on two (structure, seed) pairs; and the file really has every generation's epochs
/// in order (so the comparison is of whole runs, not of empty ones).
#[test]
fn every_thread_count_writes_the_same_bytes() {
    let dir = tmp();
    for method in ["conventional", "cone", "random-search"] {
        for (structure, seed) in [("2", "11"), ("8", "4")] {
            let one = dir.path().join(format!("{method}-{structure}-1.mcap"));
            let mut args = run_args(method, structure, seed, s(&one));
            args.extend(["--threads", "1"]);
            let o = sim(&args);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let reference = std::fs::read(&one).unwrap();
            // Epoch summaries in (generation, epoch) order, the test's last.
            let epochs: Vec<(u32, u32, bool)> = RunReader::open(&one, TopicSet::ALL)
                .unwrap()
                .filter_map(|m| match m.unwrap().record {
                    Record::Epoch(e) => Some((e.generation, e.epoch, e.test)),
                    _ => None,
                })
                .collect();
            let mut sorted = epochs.clone();
            sorted.sort_by_key(|&(g, e, test)| (test, g, e));
            assert_eq!(epochs, sorted, "{method}: epochs out of order");
            assert!(epochs.len() > 20, "{method}: {} epochs", epochs.len());
            for threads in ["2", "3", "7"] {
                let out = dir
                    .path()
                    .join(format!("{method}-{structure}-{threads}.mcap"));
                let mut args = run_args(method, structure, seed, s(&out));
                args.extend(["--threads", threads]);
                let o = sim(&args);
                assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
                assert!(
                    std::fs::read(&out).unwrap() == reference,
                    "{method} structure {structure} seed {seed}: {threads} threads differ from one"
                );
            }
        }
    }
}

/// A conventional run on 3 threads, killed once two checkpoints are on disk, resumes on 2
/// threads to the bytes of the uninterrupted one-thread run.
#[test]
fn a_run_killed_on_threads_resumes_to_the_same_bytes() {
    let dir = tmp();
    let args = |out: &Path, threads: &'static str| {
        let mut v = vec!["sim"];
        v.extend(conventional_run_args(s(out), "12"));
        v.extend(["--threads", threads]);
        v.into_iter().map(str::to_owned).collect::<Vec<_>>()
    };
    let whole = dir.path().join("whole.mcap");
    let o = common::redrock().args(args(&whole, "1")).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let whole_bytes = std::fs::read(&whole).unwrap();
    let killed = dir.path().join("killed.mcap");
    let partial = redrock_schemas::partial_path(&killed);
    common::kill_after_two_checkpoints(|| args(&killed, "3"), &killed, &whole_bytes);
    let o = sim(&["run", "--resume", s(&partial), "--threads", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(killed.exists() && !partial.exists());
    assert!(
        std::fs::read(&killed).unwrap() == whole_bytes,
        "the resumed file differs from the uninterrupted one"
    );
}

/// `experiment --jobs 1 --threads 2` writes the files `--jobs 2` writes, and beside each NE
/// run the record of its threads that `status` counts core time by (none beside the
/// heuristic runs, which use one).
#[test]
fn an_experiment_on_threads_writes_the_same_files_and_records_its_threads() {
    let dir = tmp();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for (out, extra) in [
        (&a, ["--jobs", "2", "--threads", "1"]),
        (&b, ["--jobs", "1", "--threads", "2"]),
    ] {
        let o = common::experiment(
            "smoke --structures 3 --runs 1 --methods heuristic,conventional,cone --set simulation.iterations=200",
            out,
            &extra,
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let files = common::files(&a);
    assert_eq!(
        files.len(),
        1 + 27 + 2,
        "experiment.toml and one file per run"
    );
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            std::fs::read(f).unwrap() == std::fs::read(b.join(&name)).unwrap(),
            "{name} differs"
        );
        let record = b.join(format!(".{name}.threads"));
        if name.starts_with("conventional") || name.starts_with("cone") {
            assert_eq!(
                std::fs::read_to_string(&record).unwrap(),
                "threads = 2\n",
                "{name}"
            );
        } else {
            assert!(!record.exists(), "{name}: a heuristic run uses one thread");
        }
        assert!(
            !a.join(format!(".{name}.threads")).exists(),
            "{name}: one thread, no record"
        );
    }
}
