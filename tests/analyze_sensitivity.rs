//! `redrock analyze sensitivity` on a real `--vary` sweep: each point's means and supply
//! fractions against the run files themselves, its verdicts against `analyze report` on the
//! point's directory alone, the changes along the varied key, and an incomplete sweep's
//! exit code 3.

use crate::common;

use std::collections::BTreeMap;
use std::path::Path;

use common::{analyze, s, sim_with, tmp};

const POINTS: [&str; 2] = ["valued_rocks=300", "valued_rocks=30000"];

/// Per result set of a point directory: (RRVG, supply fraction) of every run.
fn by_set(dir: &Path) -> BTreeMap<String, Vec<(f64, f64)>> {
    let o = analyze(&["summary", s(dir), "--format", "json"]);
    assert!(o.status.success());
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let mut out: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for r in rows.as_array().unwrap() {
        let (rrvg, valued) = common::test_rrvg_and_supply(Path::new(r["file"].as_str().unwrap()));
        let set = match (
            r["method"].as_str().unwrap(),
            r["specialized_group"].as_bool(),
        ) {
            ("heuristic", Some(true)) => "specialized",
            ("heuristic", _) => "non-specialized",
            ("conventional", _) => "conventional NE",
            _ => "CONE",
        };
        out.entry(set.to_owned())
            .or_default()
            .push((rrvg, rrvg / valued));
    }
    out
}

/// The verdict word of each claim row of a markdown table (`| C1: ... | ... | **w** |`).
fn report_verdicts(md: &str) -> Vec<(String, String)> {
    md.lines()
        .filter(|l| l.starts_with("| C") && l.as_bytes().get(4) == Some(&b':'))
        .map(|l| {
            let id = l[2..4].to_owned();
            let w = l.split("**").nth(1).unwrap_or_default().to_owned();
            (id, w)
        })
        .collect()
}

#[test]
fn sensitivity_of_a_sweep() {
    let dir = tmp();
    let sweep = dir.path().join("sweep");
    let o = sim_with(
        "experiment --preset smoke --structures 1,4,7 --runs 1 --set simulation.iterations=2500 \
         --vary world.valued_rocks=300,30000",
        &[
            // The lander at the centre, as before the calibration: 300 rocks saturate.
            "--config",
            common::UNCALIBRATED,
            "--out",
            s(&sweep),
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = dir.path().join("sens");
    let o = analyze(&["sensitivity", s(&sweep), "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("sensitivity.md")).unwrap();

    // tables/points.csv: every (point, set) mean and supply fraction, from the files.
    let csv = std::fs::read_to_string(out.join("tables/points.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "world.valued_rocks,set,runs,mean_rrvg,sd_rrvg,supply_fraction"
    );
    let table: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect();
    assert_eq!(table.len(), 2 * 4, "four sets at each of two points");
    for p in POINTS {
        let value = p.split_once('=').unwrap().1;
        let want = by_set(&sweep.join(p));
        for (set, runs) in &want {
            let row = table
                .iter()
                .find(|r| r[0] == value && r[1] == *set)
                .unwrap_or_else(|| panic!("{p} {set} in {csv}"));
            let n = runs.len() as f64;
            let mean = runs.iter().map(|r| r.0).sum::<f64>() / n;
            let supply = runs.iter().map(|r| r.1).sum::<f64>() / n;
            assert_eq!(row[2], runs.len().to_string(), "{p} {set} runs");
            let got = |k: usize| row[k].parse::<f64>().unwrap();
            assert!(
                (got(3) - mean).abs() < 1e-9 * mean.max(1.0),
                "{p} {set} mean: {row:?}"
            );
            assert!(
                (got(5) - supply).abs() < 1e-9,
                "{p} {set} supply: {row:?} vs {supply}"
            );
        }
    }
    assert!(
        std::fs::read(out.join("tables/points.parquet"))
            .unwrap()
            .starts_with(b"PAR1")
    );
    assert!(
        std::fs::read(out.join("tables/verdicts.parquet"))
            .unwrap()
            .starts_with(b"PAR1")
    );

    // The verdicts at each point are the report's on that point's directory alone.
    let verdicts = std::fs::read_to_string(out.join("tables/verdicts.csv")).unwrap();
    let mut per_point = Vec::new();
    for p in POINTS {
        let value = p.split_once('=').unwrap().1;
        let rep = dir.path().join(format!("report-{p}"));
        let o = analyze(&["report", s(&sweep.join(p)), "--out", s(&rep)]);
        assert!(o.status.success());
        let want = report_verdicts(&std::fs::read_to_string(rep.join("report.md")).unwrap());
        assert_eq!(want.len(), 7);
        for (id, word) in &want {
            let line = format!("{value},{id},{word},");
            assert!(verdicts.contains(&line), "{line} in {verdicts}");
        }
        per_point.push(want);
    }
    // At 300 valued rocks both NE methods saturate (C2 at the ceiling), at 30 000 not: the
    // change is listed under the key.
    assert_eq!(
        per_point[0][1],
        ("C2".to_owned(), "at the ceiling".to_owned())
    );
    assert_ne!(per_point[1][1].1, "at the ceiling");
    let section = md.split("### `world.valued_rocks`").nth(1).unwrap();
    for (a, b) in per_point[0].iter().zip(&per_point[1]) {
        let listed = section
            .lines()
            .any(|l| l.starts_with(&format!("- {}: 300 {}; 30000 {}", a.0, a.1, b.1)));
        assert_eq!(listed, a.1 != b.1, "{a:?} -> {b:?} in\n{section}");
    }
    for plot in [
        "rrvg_vs_valued_rocks.svg",
        "supply_vs_valued_rocks.svg",
        "verdicts.svg",
    ] {
        let svg = std::fs::read_to_string(out.join("plots").join(plot)).unwrap();
        assert!(svg.starts_with("<svg"), "{plot}");
        assert!(md.contains(&format!("plots/{plot}")), "{plot} linked");
    }

    // One run gone: the partial answer, exit 3, the point named.
    std::fs::remove_file(sweep.join(POINTS[1]).join("heuristic-Q-s4-r00.mcap")).unwrap();
    let o = analyze(&["sensitivity", s(&sweep), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(3));
    let md = std::fs::read_to_string(out.join("sensitivity.md")).unwrap();
    assert!(
        md.contains("**Incomplete points**") && md.contains("30000 (86 of 87 runs)"),
        "{md}"
    );

    // Not a sweep: a usage error naming the file it looked for.
    let o = analyze(&["sensitivity", s(&sweep.join(POINTS[0])), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("sweep.toml"));
}
