//! `redrock analyze calibrate` on a real heuristic `--vary` sweep: every point's objective
//! against one computed here from the run files (RRVG read from the raw messages, sets from
//! the group letters of Tables 4-5, the paper's Table 8 typed from the paper), the missing
//! cells named, the ranking's order, a plain experiment directory as a point, and exit codes
//! 3 (a run missing) and 2 (bad arguments).

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::{redrock, s, tmp};

/// Table 8 of the paper at structures 2 and 7: (specialized, non-specialized) means.
const PAPER: [(u32, f64, f64); 2] = [(2, 3178.0, 2723.0), (7, 3636.0, 2538.0)];

/// Group types with no caste by the > 50% rule (Table 4's I, M, N; Table 5's V-ZA).
const NON_SPECIALIZED: [&str; 9] = ["I", "M", "N", "V", "W", "X", "Y", "Z", "ZA"];

/// The objective of a point directory, from its files: RMS of ln(mean / paper) over the
/// 4 cells (2 sets x structures 2 and 7).
fn objective_from_files(dir: &Path) -> f64 {
    let mut cells: BTreeMap<(bool, u32), Vec<f64>> = BTreeMap::new();
    for f in common::files(dir) {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        if f.extension().is_none_or(|e| e != "mcap") {
            continue;
        }
        // heuristic-<G>-s<S>-r<R>.mcap
        let parts: Vec<&str> = name.trim_end_matches(".mcap").split('-').collect();
        assert_eq!(parts[0], "heuristic", "{name}");
        let group = parts[1];
        let structure: u32 = parts[2][1..].parse().unwrap();
        let (rrvg, _) = common::test_rrvg_and_supply(&f);
        cells
            .entry((!NON_SPECIALIZED.contains(&group), structure))
            .or_default()
            .push(rrvg);
    }
    assert_eq!(cells.len(), 4, "{cells:?}");
    let mut squares = Vec::new();
    for (structure, spec, nonspec) in PAPER {
        for (set, paper) in [(true, spec), (false, nonspec)] {
            let v = &cells[&(set, structure)];
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            squares.push((mean / paper).ln().powi(2));
        }
    }
    (squares.iter().sum::<f64>() / squares.len() as f64).sqrt()
}

/// `tables/points.csv` as (`point_dir`, objective, rank) rows.
fn ranked(out: &Path) -> Vec<(String, f64, u32)> {
    let text = std::fs::read_to_string(out.join("tables/points.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (dir, objective, rank) = (col("point_dir"), col("objective"), col("rank"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[dir].to_owned(),
                f[objective].parse().unwrap(),
                f[rank].parse().unwrap(),
            )
        })
        .collect()
}

fn sweep(out: &Path, extra: &[&str]) {
    let mut args = vec![
        "--methods",
        "heuristic",
        "--structures",
        "2,7",
        "--runs",
        "2",
        "--heuristic-record",
        "summary",
    ];
    args.extend_from_slice(extra);
    let o = common::experiment("smoke", out, &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn calibrate_ranks_points_by_the_objective() {
    let dir = tmp();
    let coarse = dir.path().join("coarse");
    sweep(&coarse, &["--vary", "world.valued_rocks=200,3000,30000"]);
    let plain = dir.path().join("plain");
    sweep(&plain, &["--set", "heuristic.fov_voxels=49"]);
    let out = dir.path().join("cal");
    let o = redrock()
        .args([
            "analyze",
            "calibrate",
            s(&coarse),
            s(&plain),
            "--out",
            s(&out),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = ranked(&out);
    assert_eq!(rows.len(), 4);
    for (point_dir, objective, _) in &rows {
        let want = objective_from_files(Path::new(point_dir));
        assert!(
            (objective - want).abs() < 1e-9 * want.max(1.0),
            "{point_dir}: {objective} against {want} from the files"
        );
    }
    // Ranked by the objective, lowest first.
    let objectives: Vec<f64> = rows.iter().map(|r| r.1).collect();
    assert!(
        objectives.windows(2).all(|w| w[0] <= w[1]),
        "{objectives:?}"
    );
    assert_eq!(rows.iter().map(|r| r.2).collect::<Vec<_>>(), [1, 2, 3, 4]);
    // The cells table holds 4 cells per point; the report names the 16 missing ones.
    let cells = std::fs::read_to_string(out.join("tables/cells.csv")).unwrap();
    assert_eq!(cells.lines().count(), 1 + 4 * 4);
    let md = std::fs::read_to_string(out.join("calibration.md")).unwrap();
    assert!(
        md.contains("specialized at 0, specialized at 1, specialized at 3"),
        "{md}"
    );
    assert!(md.contains("non-specialized at 9"), "{md}");
    assert!(out.join("tables/points.parquet").is_file());
    assert!(out.join("plots/objective_vs_valued_rocks__1.svg").is_file());
    // The ranking goes to stdout as well.
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        stdout.lines().filter(|l| l.starts_with("| 1 |")).count(),
        1,
        "{stdout}"
    );

    // A run missing: still ranked, with a warning naming the point, exit 3.
    let victim = coarse.join("valued_rocks=3000/heuristic-Q-s7-r01.mcap");
    std::fs::remove_file(&victim).unwrap();
    let o = redrock()
        .args(["analyze", "calibrate", s(&coarse), "--out", s(&out)])
        .output()
        .unwrap();
    common::expect_code(&o, 3);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("world.valued_rocks=3000") && stderr.contains("107 of 108"),
        "{stderr}"
    );

    // Usage errors: exit 2.
    for args in [
        vec![
            "analyze",
            "calibrate",
            s(&coarse),
            s(&coarse),
            "--out",
            s(&out),
        ],
        vec!["analyze", "calibrate", s(dir.path()), "--out", s(&out)],
    ] {
        let o = redrock().args(&args).output().unwrap();
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}
