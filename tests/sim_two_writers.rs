//! Two `redrock sim experiment --resume` processes started at once into one directory (a
//! double `sbatch`, or a resubmission while the first array runs): each run is written by
//! one of them, the other skips it and says so, and the directory ends byte-identical to a
//! single process's.

use crate::common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use common::{redrock, s, sim, tmp};

/// Every `*.mcap` and `experiment.toml` under `dir`, with its bytes.
fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.extension().is_some_and(|x| x == "mcap")
                || p.file_name().is_some_and(|n| n == "experiment.toml")
        })
        .map(|p| {
            (
                p.strip_prefix(dir).unwrap().to_path_buf(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect()
}

/// Starts `redrock sim <args>` twice at once; returns both outputs.
fn twice(args: &[&str]) -> [std::process::Output; 2] {
    let start = || -> std::process::Child {
        let mut c: Command = redrock();
        c.arg("sim")
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (start(), start());
    [a.wait_with_output().unwrap(), b.wait_with_output().unwrap()]
}

/// Runs named as "held by another process, skipped" by either process, over the test.
static NAMED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

fn check(case: &str, args: &[&str], dir: &Path, reference: &Path) -> usize {
    let outs = twice(args);
    let mut skipped = 0;
    for o in &outs {
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            matches!(o.status.code(), Some(0 | 3)),
            "{case}: each process exits 0 or 3, got {:?}:\n{err}",
            o.status
        );
        // The summary line: "... N held by another process, wall ...".
        let held: usize = err
            .lines()
            .filter_map(|l| {
                l.split(" held by another process,")
                    .next()
                    .filter(|_| l.contains(" held by another process,"))
            })
            .filter_map(|head| head.rsplit(' ').next()?.parse::<usize>().ok())
            .sum();
        skipped += held;
        // The runs it found locked are named, also when stderr is not a terminal (a log).
        let named = err
            .lines()
            .filter(|l| l.ends_with(": held by another process, skipped"))
            .count();
        assert!(
            named <= held,
            "{case}: {named} named, {held} counted:\n{err}"
        );
        NAMED.fetch_add(named, std::sync::atomic::Ordering::Relaxed);
        if o.status.code() == Some(3) {
            assert!(
                err.contains("not finished yet"),
                "{case}: exit 3 names the runs: {err}"
            );
        }
    }
    let (got, want) = (tree(dir), tree(reference));
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        want.keys().collect::<Vec<_>>(),
        "{case}: the same files"
    );
    for (k, v) in &want {
        assert!(
            got[k] == *v,
            "{case}: {} differs from the single process's",
            k.display()
        );
    }
    let leftovers: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "lock" || x == "partial"))
        .collect();
    assert!(leftovers.is_empty(), "{case}: left behind {leftovers:?}");
    skipped
}

#[test]
fn two_experiments_at_once_write_each_run_once() {
    let dir = tmp();
    // Three structures of the smoke grid: 87 short runs (every method and heuristic
    // group); the two processes interleave over all of them.
    let single = dir.path().join("single");
    let o = common::experiment("smoke --structures 1,5,9 --jobs 2", &single, &[]);
    assert!(o.status.success());
    let both = dir.path().join("both");
    let args = [
        "experiment",
        "--preset",
        "smoke",
        "--structures",
        "1,5,9",
        "--out",
        s(&both),
        "--jobs",
        "1",
        "--resume",
    ];
    let skipped = check("smoke grid", &args, &both, &single);
    assert!(skipped > 0, "the two processes met on some runs");
    assert!(
        NAMED.load(std::sync::atomic::Ordering::Relaxed) > 0,
        "a locked run was named"
    );

    // One NE run long enough that both processes start while it runs: one writes it, the
    // other skips it and, the run not being finished when it ends, exits 3.
    let single = dir.path().join("ne-single");
    let ne = |out: &Path| -> Vec<String> {
        [
            "experiment",
            "--preset",
            "quick",
            "--methods",
            "conventional",
            "--structures",
            "3",
            "--runs",
            "1",
            "--set",
            "evolution.generations=6",
            "--out",
            s(out),
            "--jobs",
            "1",
            "--resume",
        ]
        .iter()
        .map(|a| (*a).to_owned())
        .collect()
    };
    let a = ne(&single);
    let o = sim(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success());
    let both = dir.path().join("ne-both");
    let a = ne(&both);
    let skipped = check(
        "one NE run",
        &a.iter().map(String::as_str).collect::<Vec<_>>(),
        &both,
        &single,
    );
    assert_eq!(skipped, 1, "exactly one process left the run to the other");
}

/// `sim resume` takes the run's lock too: while another process holds it, the resume is
/// refused (exit 2) and the `.partial` left as it is.
#[test]
fn resume_refuses_a_run_another_process_holds() {
    let dir = tmp();
    let partial = dir.path().join("cone-s1-r00.mcap.partial");
    std::fs::write(&partial, b"being written by someone else").unwrap();
    let lock = std::fs::File::create(dir.path().join(".cone-s1-r00.mcap.lock")).unwrap();
    lock.try_lock().expect("the test holds the lock");
    let o = sim(&["run", "--resume", s(&partial)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("held by another process"), "{err}");
    assert_eq!(
        std::fs::read(&partial).unwrap(),
        b"being written by someone else"
    );
    drop(lock);
}
