//! `--threads`: the epochs of a generation run in parallel inside one run, and the file has
//! the same bytes at every thread count; a run killed while its epochs run in parallel
//! resumes to the uninterrupted bytes; an experiment composes `--threads` with `--jobs` and
//! leaves the record `status` counts core time by.

use crate::common;

use std::path::Path;
use std::time::Duration;

use common::{kill_when, s, sim, tmp};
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

fn checkpoints(path: &Path) -> usize {
    RunReader::open(path, TopicSet::ALL).map_or(0, |r| {
        r.filter(|m| matches!(m, Ok(m) if matches!(m.record, Record::Checkpoint(_))))
            .count()
    })
}

/// A conventional run on 3 threads, killed once two checkpoints are on disk, resumes on 2
/// threads to the bytes of the uninterrupted one-thread run.
#[test]
fn a_run_killed_on_threads_resumes_to_the_same_bytes() {
    let dir = tmp();
    let args = |out: &Path, threads: &'static str| -> Vec<String> {
        [
            "sim",
            "run",
            "--method",
            "conventional",
            "--structure",
            "6",
            "--seed",
            "4",
            "--preset",
            "smoke",
            "--generations",
            "12",
            "--record",
            "summary",
            "--threads",
            threads,
            "--out",
        ]
        .iter()
        .map(|&a| a.to_owned())
        .chain(std::iter::once(s(out).to_owned()))
        .collect()
    };
    let whole = dir.path().join("whole.mcap");
    let o = common::redrock().args(args(&whole, "1")).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let whole_bytes = std::fs::read(&whole).unwrap();
    let killed = dir.path().join("killed.mcap");
    let partial = redrock_schemas::partial_path(&killed);
    let attempts = 5;
    let killed_mid_run = (0..attempts).any(|_| {
        let status = kill_when(args(&killed, "3"), Duration::from_millis(10), || {
            checkpoints(&partial) >= 2
        });
        let left = if killed.exists() {
            assert!(!partial.exists(), "both names exist");
            &killed
        } else {
            assert!(status.is_some(), "the run exited 0 without its output");
            &partial
        };
        if std::fs::read(left).unwrap() == whole_bytes {
            std::fs::remove_file(left).unwrap();
            return false;
        }
        assert!(!killed.exists(), "a killed run never looks complete");
        true
    });
    assert!(
        killed_mid_run,
        "the run finished before each of {attempts} kills"
    );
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
