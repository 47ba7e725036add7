//! `redrock sim experiment status DIR` through the real binary: counts of done, partial
//! and missing runs per method and structure, the generation a partial NE run reached, the
//! time estimates, the exit codes (0 complete, 3 not, 2 no experiment). Expected values
//! come from the files each test made or changed, read with the mcap crate and std.

use crate::common;

use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

use common::{s, sim, tmp};

/// Generations of the test experiment's NE runs.
const GENERATIONS: u32 = 4;

/// Runs a small experiment into `dir/e`: 27 group types x 2 runs, 2 conventional, 2 CONE,
/// structure 2, 4 generations. Returns the experiment directory.
fn experiment(dir: &Path) -> PathBuf {
    let out = dir.join("e");
    let generations = format!("evolution.generations={GENERATIONS}");
    let o = common::experiment(
        "smoke --structures 2 --runs 2 --set simulation.iterations=100 --set",
        &out,
        &[&generations],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

fn status(dir: &Path, json: bool) -> (Option<i32>, String, String) {
    let mut args = vec!["experiment", "status", s(dir)];
    if json {
        args.extend(["--format", "json"]);
    }
    let o = sim(&args);
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn json(dir: &Path) -> (Option<i32>, serde_json::Value) {
    let (code, out, err) = status(dir, true);
    let v = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}\n{err}"));
    (code, v)
}

/// Messages on `/generations` in `path`, read with the mcap crate up to the first damage.
fn generation_messages(path: &Path) -> u32 {
    let bytes = std::fs::read(path).unwrap();
    let mut n = 0;
    let Ok(stream) = mcap::MessageStream::new(&bytes) else {
        return 0;
    };
    for m in stream {
        match m {
            Ok(m) if m.channel.topic == "/generations" => n += 1,
            Ok(_) => {}
            Err(_) => break,
        }
    }
    n
}

/// Copies `src` into `dst` message by message up to and including the `k`-th
/// `/generations` message: a run stopped after `k` generations.
fn first_generations(src: &Path, dst: &Path, k: u32) {
    let bytes = std::fs::read(src).unwrap();
    let out = std::io::BufWriter::new(std::fs::File::create(dst).unwrap());
    let mut writer = mcap::WriteOptions::new()
        .profile("redrock")
        .compression(Some(mcap::Compression::Zstd))
        .create(out)
        .unwrap();
    let mut seen = 0;
    for msg in mcap::MessageStream::new(&bytes).unwrap() {
        let msg = msg.unwrap();
        writer.write(&msg).unwrap();
        if msg.channel.topic == "/generations" {
            seen += 1;
            if seen == k {
                break;
            }
        }
    }
    assert_eq!(seen, k, "{} has fewer generations", src.display());
    writer.finish().unwrap();
}

/// (method, structure) -> (runs, done, partial, missing) rows of the table (whose last
/// column, corrupt, must be 0 here: `sim_two_writers` tests damaged files).
fn table_rows(table: &str) -> Vec<(String, u32, [usize; 4])> {
    table
        .lines()
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            let nums: Option<Vec<usize>> = f.get(2..6)?.iter().map(|x| x.parse().ok()).collect();
            (f.len() == 7 && f[6] == "0" && ["heuristic", "conventional", "cone"].contains(&f[0]))
                .then(|| (f[0].to_owned(), f[1].parse().ok(), nums))
                .and_then(|(m, st, n)| Some((m, st?, n?.try_into().ok()?)))
        })
        .collect()
}

/// Counts of run files in `dir` by file-name prefix: (done, partial).
fn listed(dir: &Path, prefix: &str) -> (usize, usize) {
    let names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(prefix))
        .collect();
    (
        names
            .iter()
            .filter(|n| Path::new(n).extension().is_some_and(|x| x == "mcap"))
            .count(),
        names
            .iter()
            .filter(|n| Path::new(n).extension().is_some_and(|x| x == "partial"))
            .count(),
    )
}

#[test]
fn a_complete_experiment_exits_0() {
    let dir = tmp();
    let e = experiment(dir.path());
    let (done, partial) = listed(&e, "");
    assert_eq!((done, partial), (27 * 2 + 2 + 2, 0));
    let (code, out, err) = status(&e, false);
    assert_eq!(code, Some(0), "{out}\n{err}");
    assert!(
        out.contains(&format!("{done} runs, {done} done, 0 partial, 0 missing")),
        "{out}"
    );
    assert_eq!(
        table_rows(&out),
        vec![
            ("heuristic".to_owned(), 2, [54, 54, 0, 0]),
            ("conventional".to_owned(), 2, [2, 2, 0, 0]),
            ("cone".to_owned(), 2, [2, 2, 0, 0]),
        ]
    );
    assert!(out.contains("core-hours: "), "{out}");
    let (code, v) = json(&e);
    assert_eq!(code, Some(0));
    assert_eq!(v["complete"], true);
    assert_eq!(v["done"], done);
    assert_eq!(v["work_done_agent_steps"], v["work_total_agent_steps"]);
    assert_eq!(v["estimate"]["wall_seconds_left"], 0.0);
}

#[test]
fn partial_and_missing_runs_are_counted_per_method_and_structure() {
    let dir = tmp();
    let e = experiment(dir.path());
    // Missing: two heuristic runs. Partial: a heuristic run, a conventional run cut at 60%
    // of its bytes, a CONE run stopped after 2 generations.
    std::fs::remove_file(e.join("heuristic-A-s2-r00.mcap")).unwrap();
    std::fs::remove_file(e.join("heuristic-Q-s2-r01.mcap")).unwrap();
    std::fs::rename(
        e.join("heuristic-B-s2-r00.mcap"),
        e.join("heuristic-B-s2-r00.mcap.partial"),
    )
    .unwrap();
    let conventional = e.join("conventional-s2-r01.mcap");
    let bytes = std::fs::read(&conventional).unwrap();
    let cut = e.join("conventional-s2-r01.mcap.partial");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).unwrap();
    std::fs::remove_file(&conventional).unwrap();
    let cone_file = e.join("cone-s2-r00.mcap");
    first_generations(&cone_file, &e.join("cone-s2-r00.mcap.partial"), 2);
    std::fs::remove_file(&cone_file).unwrap();
    // A file of some other experiment is reported, not counted.
    std::fs::copy(e.join("cone-s2-r01.mcap"), e.join("stray.mcap")).unwrap();

    let (code, out, err) = status(&e, false);
    assert_eq!(code, Some(3), "not complete: {out}\n{err}");
    let mut expected = Vec::new();
    for (method, prefix, runs) in [
        ("heuristic", "heuristic-", 54),
        ("conventional", "conventional-", 2),
        ("cone", "cone-", 2),
    ] {
        let (done, partial) = listed(&e, prefix);
        expected.push((
            method.to_owned(),
            2,
            [runs, done, partial, runs - done - partial],
        ));
    }
    assert_eq!(table_rows(&out), expected, "{out}");
    assert_eq!(
        expected[0].2,
        [54, 51, 1, 2],
        "the test changed what it meant to"
    );
    let cut_generations = generation_messages(&cut);
    assert!(
        (1..GENERATIONS).contains(&cut_generations),
        "the cut keeps some generations: {cut_generations}"
    );
    assert!(
        out.contains(&format!(
            "conventional-s2-r01.mcap  {cut_generations} of {GENERATIONS} generations done"
        )),
        "{out}"
    );
    assert!(
        out.contains(&format!(
            "cone-s2-r00.mcap  2 of {GENERATIONS} generations done"
        )),
        "{out}"
    );
    assert!(
        out.contains("heuristic-B-s2-r00.mcap  heuristic run"),
        "{out}"
    );
    assert!(
        err.contains("1 MCAP file(s) not in this experiment's grid") && err.contains("stray.mcap"),
        "{err}"
    );

    let (code, v) = json(&e);
    assert_eq!(code, Some(3));
    assert_eq!(v["complete"], false);
    assert_eq!(
        (&v["runs"], &v["done"], &v["partial"], &v["missing"]),
        (&58.into(), &53.into(), &3.into(), &2.into()),
        "{v:#}"
    );
    let cells = v["cells"].as_array().unwrap();
    let cone_cell = cells.iter().find(|c| c["method"] == "cone").unwrap();
    assert_eq!(cone_cell["partial_runs"][0]["file"], "cone-s2-r00.mcap");
    assert_eq!(cone_cell["partial_runs"][0]["generations_done"], 2);
    assert_eq!(cone_cell["partial_runs"][0]["generations"], GENERATIONS);
    let conventional_cell = cells
        .iter()
        .find(|c| c["method"] == "conventional")
        .unwrap();
    assert_eq!(
        conventional_cell["partial_runs"][0]["generations_done"],
        cut_generations
    );
    assert_eq!(v["foreign_files"], serde_json::json!(["stray.mcap"]));
}

fn set_modified(path: &Path, t: SystemTime) {
    std::fs::File::options()
        .write(true)
        .open(path)
        .unwrap()
        .set_modified(t)
        .unwrap();
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * b.abs().max(1e-9)
}

#[test]
fn time_spent_and_left_come_from_the_files_times() {
    let dir = tmp();
    let e = experiment(dir.path());
    // The work of a run in agent-steps, from the config the experiment recorded.
    let manifest: toml::Value =
        toml::from_str(&std::fs::read_to_string(e.join("experiment.toml")).unwrap()).unwrap();
    let cfg = &manifest["config"];
    let int = |v: &toml::Value| v.as_integer().unwrap() as f64;
    let agents = int(&cfg["agents"]["explorers"]);
    let ev = &cfg["evolution"];
    let heuristic_work = agents * int(&cfg["simulation"]["iterations"]);
    // A generation: its epochs and the deployed team's, plus a test simulation when it is
    // tested (the smoke preset tests every generation).
    assert_eq!(ev["test_every"].as_integer(), Some(1));
    let generation_work =
        agents * (int(&ev["epochs"]) + 1.0) * int(&ev["epoch_iterations"]) + heuristic_work;
    // The final test, and the random team's test before generation 0.
    let ne_work = int(&ev["generations"]) * generation_work + 2.0 * heuristic_work;
    assert_eq!(ev["generations"].as_integer(), Some(i64::from(GENERATIONS)));

    // Four heuristic runs missing, CONE r01 stopped after 3 generations.
    for g in ["A", "B", "C", "D"] {
        std::fs::remove_file(e.join(format!("heuristic-{g}-s2-r01.mcap"))).unwrap();
    }
    let cone_file = e.join("cone-s2-r01.mcap");
    let partial = e.join("cone-s2-r01.mcap.partial");
    first_generations(&cone_file, &partial, 3);
    std::fs::remove_file(&cone_file).unwrap();

    // Durations set through the modification times: heuristic runs 10 s, NE runs 100 s,
    // the partial 30 s so far.
    let mut spans = Vec::new();
    let mut timed = true;
    for entry in std::fs::read_dir(&e).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if !name.contains(".mcap") {
            continue;
        }
        let seconds = if name.ends_with(".partial") {
            30.0
        } else if name.starts_with("heuristic-") {
            10.0
        } else {
            100.0
        };
        match std::fs::metadata(&path).unwrap().created() {
            Ok(created) => {
                set_modified(&path, created + Duration::from_secs_f64(seconds));
                spans.push((created, seconds));
            }
            Err(_) => timed = false,
        }
    }
    let (code, v) = json(&e);
    assert_eq!(code, Some(3));
    let est = &v["estimate"];
    if !timed {
        // This file system records no creation times: no core time, said so. The timing
        // assertions below cannot run here, so the test fails unless told that this is
        // expected (it must not pass silently with half its checks skipped).
        assert!(est["core_hours_spent"].is_null(), "{est:#}");
        assert!(
            est["basis"]
                .as_str()
                .unwrap()
                .contains("no file creation times")
        );
        assert!(
            std::env::var_os("REDROCK_TEST_NO_CREATION_TIMES").is_some(),
            "the temporary directory's file system ({}) records no file creation times, so \
             the core-time, rate, cores and wall-time assertions cannot run; run the tests on \
             one that does (ext4, xfs, btrfs, tmpfs), or set REDROCK_TEST_NO_CREATION_TIMES=1 \
             to accept only the fallback checks",
            e.display()
        );
        return;
    }
    let spent: f64 = spans.iter().map(|(_, s)| s).sum();
    assert!(
        close(est["core_hours_spent"].as_f64().unwrap(), spent / 3600.0),
        "{est:#}"
    );
    // Rates: heuristic 10 s per run, CONE 100 s per run (its finished run r00).
    let heuristic_rate = 10.0 / heuristic_work * 1e6;
    let cone_rate = 100.0 / ne_work * 1e6;
    let rates = &est["rates"];
    assert!(close(
        rates["heuristic"]["core_seconds_per_million_agent_steps"]
            .as_f64()
            .unwrap(),
        heuristic_rate
    ));
    assert!(close(
        rates["cone"]["core_seconds_per_million_agent_steps"]
            .as_f64()
            .unwrap(),
        cone_rate
    ));
    assert_eq!(rates["cone"]["measured_on"], "cone");
    assert_eq!(rates["cone"]["runs"], 1);
    assert!(
        rates.get("conventional").is_none(),
        "no conventional work left"
    );
    // The partial run has done three generations and the random team's test.
    let partial_done = 3.0 * generation_work + heuristic_work;
    let left = 4.0 * 10.0 + (ne_work - partial_done) / ne_work * 100.0;
    assert!(
        close(est["core_hours_left"].as_f64().unwrap(), left / 3600.0),
        "{est:#}"
    );
    // Cores: all runs lie in [first start, last end] (well under the hour), so the run
    // time over that span.
    let first = spans.iter().map(|(c, _)| *c).min().unwrap();
    let last = spans
        .iter()
        .map(|(c, s)| *c + Duration::from_secs_f64(*s))
        .max()
        .unwrap();
    let window = last.duration_since(first).unwrap().as_secs_f64();
    assert!(window < 3600.0);
    let cores = spent / window;
    assert!(close(est["cores"].as_f64().unwrap(), cores), "{est:#}");
    // Wall time left: at that many cores, but at least the longest run left (one core).
    let longest = (ne_work - partial_done) / ne_work * 100.0;
    assert!(
        longest > 10.0,
        "the partial CONE run is the longest run left"
    );
    let wall = (left / cores).max(longest);
    assert!(
        close(est["wall_seconds_left"].as_f64().unwrap(), wall),
        "{est:#}"
    );
    // The table says the same.
    let (_, table, _) = status(&e, false);
    assert!(table.contains("core-hours: "), "{table}");
    assert!(table.contains("3 of 4 generations done"), "{table}");
}

#[test]
fn a_directory_without_an_experiment_is_a_usage_error() {
    let dir = tmp();
    let (code, _, err) = status(dir.path(), false);
    assert_eq!(code, Some(2));
    assert!(err.contains("experiment.toml: not found"), "{err}");
    std::fs::write(dir.path().join("experiment.toml"), "preset = 7\n").unwrap();
    let (code, _, err) = status(dir.path(), true);
    assert_eq!(code, Some(2));
    assert!(err.contains("not a readable experiment file"), "{err}");
    let (code, _, err) = status(&dir.path().join("nowhere"), false);
    assert_eq!(code, Some(2));
    assert!(err.contains("nowhere"), "{err}");
    // `status` takes no experiment options.
    let o = sim(&["experiment", "status", s(dir.path()), "--preset", "smoke"]);
    assert_eq!(o.status.code(), Some(2));
}
