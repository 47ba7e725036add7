//! `redrock sim experiment --vary`: a sweep is one experiment per point of the cartesian
//! product, each byte-identical to the experiment run alone with the point's `--set`s, for
//! any job or shard count; bad sweeps are usage errors that write nothing. And the valued
//! supply `analyze summary` reports is the one in each run's `/world`.

use crate::common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::{s, sim, tmp};

/// The experiment every point of the sweep is: heuristic runs on two structures, smoke.
const BASE: [&str; 9] = [
    "experiment",
    "--preset",
    "smoke",
    "--methods",
    "heuristic",
    "--structures",
    "2,6",
    "--runs",
    "1",
];

/// The sweep's arguments: [`BASE`] over 2 x 2 points, into `out`.
fn sweep_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = BASE.to_vec();
    v.extend([
        "--out",
        out,
        "--vary",
        "world.valued_rocks=800,3000",
        "--vary",
        "model.discovery=algorithm,activities",
    ]);
    v.extend_from_slice(extra);
    v
}

/// Every file under `dir` (relative path -> bytes), but the sweep's and experiments' own
/// manifests, which are compared separately.
fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

/// The two trees hold the same files with the same bytes (named, not dumped, when not).
fn same_tree(a: &BTreeMap<PathBuf, Vec<u8>>, b: &BTreeMap<PathBuf, Vec<u8>>, what: &str) {
    let names = |t: &BTreeMap<PathBuf, Vec<u8>>| t.keys().cloned().collect::<Vec<_>>();
    assert_eq!(names(a), names(b), "{what}: the same files");
    for (k, v) in a {
        assert!(b[k] == *v, "{what}: {} differs", k.display());
    }
}

fn ok(o: &std::process::Output) {
    assert!(
        o.status.success(),
        "{:?}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn a_sweep_is_its_points_run_alone() {
    let dir = tmp();
    let sweep = dir.path().join("sweep");
    ok(&sim(&sweep_args(s(&sweep), &["--jobs", "2"])));

    // The points, in order (first --vary outermost), with readable names.
    let manifest = std::fs::read_to_string(sweep.join("sweep.toml")).unwrap();
    let points = [
        "valued_rocks=800,discovery=algorithm",
        "valued_rocks=800,discovery=activities",
        "valued_rocks=3000,discovery=algorithm",
        "valued_rocks=3000,discovery=activities",
    ];
    let mut at = 0;
    for p in points {
        let k = manifest[at..]
            .find(&format!("dir = \"{p}\""))
            .unwrap_or_else(|| panic!("{p} after byte {at} in:\n{manifest}"));
        at += k + 1;
    }
    let got = tree(&sweep);

    for p in points {
        // Each point's experiment.toml names its settings.
        let exp = std::fs::read_to_string(sweep.join(p).join("experiment.toml")).unwrap();
        let (n, d) = {
            let rest = p.strip_prefix("valued_rocks=").unwrap();
            rest.split_once(",discovery=").unwrap()
        };
        let point_line = format!("point = [\"world.valued_rocks={n}\", \"model.discovery={d}\"]");
        assert!(exp.contains(&point_line), "{point_line} in\n{exp}");

        // The point alone, as a plain experiment with its settings as --set.
        let alone = dir.path().join(format!("alone-{p}"));
        let (set_n, set_d) = (
            format!("world.valued_rocks={n}"),
            format!("model.discovery={d}"),
        );
        let mut args = BASE.to_vec();
        args.extend([
            "--out",
            s(&alone),
            "--jobs",
            "1",
            "--set",
            &set_n,
            "--set",
            &set_d,
        ]);
        ok(&sim(&args));
        let reference = tree(&alone);
        let runs: Vec<_> = reference
            .keys()
            .filter(|k| k.extension().is_some_and(|e| e == "mcap"))
            .collect();
        assert_eq!(runs.len(), 27 * 2, "27 groups x 2 structures");
        for k in runs {
            assert!(
                got.get(&Path::new(p).join(k)) == reference.get(k),
                "{p}/{} differs from the point run alone",
                k.display()
            );
        }
        // The supply is the point's: in /world, and as analyze reports it.
        let one = sweep.join(p).join("heuristic-Q-s2-r00.mcap");
        // Counts of cells, exact in f64.
        let valued_cells = common::test_rrvg_and_supply(&one).1 as u64;
        assert_eq!(valued_cells, n.parse::<u64>().unwrap());
        let o = common::redrock()
            .args(["analyze", "summary", s(&one), "--format", "json"])
            .output()
            .unwrap();
        ok(&o);
        let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let row = &rows[0];
        let valued = row["valued_rocks"].as_u64().unwrap();
        assert_eq!(valued, n.parse::<u64>().unwrap());
        let rrvg = row["rrvg"].as_f64().unwrap();
        let fraction = row["supply_fraction"].as_f64().unwrap();
        assert!((fraction - rrvg / valued as f64).abs() < 1e-12, "{row}");
    }
    let runs_in_sweep = got
        .keys()
        .filter(|k| k.extension().is_some_and(|e| e == "mcap"))
        .count();
    assert_eq!(runs_in_sweep, 4 * 27 * 2);

    // Status over the whole sweep: complete, then one run missing (exit 3).
    let o = sim(&["experiment", "status", s(&sweep)]);
    ok(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.starts_with(&format!(
            "sweep {}: 4 points, 216 runs, 216 done",
            sweep.display()
        )),
        "{text}"
    );
    let gone = sweep.join(points[2]).join("heuristic-U-s6-r00.mcap");
    std::fs::remove_file(&gone).unwrap();
    let o = sim(&["experiment", "status", s(&sweep), "--format", "json"]);
    assert_eq!(o.status.code(), Some(3));
    let st: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(st["complete"], false);
    assert_eq!(st["missing"], 1);
    assert_eq!(st["points"][2]["status"]["missing"], 1);
    assert_eq!(st["points"][1]["status"]["missing"], 0);
    // --resume brings back exactly that run.
    ok(&sim(&sweep_args(s(&sweep), &["--resume", "--jobs", "1"])));
    same_tree(&tree(&sweep), &got, "after --resume");

    // Three shards, one after another, split all runs of all points: disjoint, and
    // together the same bytes.
    let sharded = dir.path().join("sharded");
    let mut before = 0;
    for i in 1..=3 {
        let shard = format!("{i}/3");
        ok(&sim(&sweep_args(
            s(&sharded),
            &["--shard", &shard, "--resume", "--jobs", "1"],
        )));
        let now = tree(&sharded)
            .keys()
            .filter(|k| k.extension().is_some_and(|e| e == "mcap"))
            .count();
        assert_eq!(now - before, 72, "shard {i} ran a third of the 216 runs");
        if i == 1 {
            for p in points {
                let in_point = std::fs::read_dir(sharded.join(p))
                    .unwrap()
                    .filter(|e| {
                        e.as_ref()
                            .unwrap()
                            .path()
                            .extension()
                            .is_some_and(|x| x == "mcap")
                    })
                    .count();
                assert_eq!(in_point, 18, "the first shard has a third of {p}'s runs");
            }
        }
        before = now;
    }
    same_tree(
        &tree(&sharded),
        &got,
        "shards together against the one-process sweep",
    );
}

#[test]
fn bad_sweeps_are_usage_errors_and_write_nothing() {
    let dir = tmp();
    for (vary, says) in [
        (vec!["world.no_such_key=1,2"], "world.no_such_key"),
        (vec!["world.valued_rocks=800,lots"], "lots"),
        (vec!["world.valued_rocks=800,99999999"], "valued_rocks"),
        (
            vec!["world.valued_rocks=800", "world.valued_rocks=3000"],
            "varied twice",
        ),
        (vec!["world.valued_rocks=800,800"], "given twice"),
        (vec!["world.valued_rocks="], "empty value"),
        (vec!["world.lander_voxels=[1,2"], "unbalanced"),
    ] {
        let out = dir.path().join("never");
        let mut args = vec![
            "experiment",
            "--preset",
            "smoke",
            "--methods",
            "heuristic",
            "--out",
            s(&out),
        ];
        for v in &vary {
            args.extend(["--vary", v]);
        }
        let o = sim(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{vary:?}: {err}");
        assert!(err.contains(says), "{vary:?} names {says}: {err}");
        assert!(!out.exists(), "{vary:?}: nothing written");
    }
    // A key both set and varied.
    let out = dir.path().join("never");
    let o = common::experiment(
        "smoke --set world.valued_rocks=900 --vary world.valued_rocks=800,3000",
        &out,
        &[],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("also given with --set"));
    assert!(!out.exists());
}
