//! `redrock quickstart` end to end: the slice runs, the report is written, and the replayed
//! run is the best CONE run, checked against the raw messages of every CONE file.

use crate::common;

use common::rrd::{count, rows};
use common::{s, tmp};

#[test]
fn quickstart_runs_reports_and_replays() {
    let dir = tmp();
    let out = dir.path().join("qs");
    let o = common::redrock()
        .args(["quickstart", "--out", s(&out), "--preset", "smoke"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    for line in ["runs:", "report:", "replay:", "view it: rerun"] {
        assert!(stdout.contains(line), "{line} in {stdout}");
    }
    let report = std::fs::read_to_string(out.join("report/report.md")).unwrap();
    // Random search ran at the NE runs' seeds: the learning section gives each method a
    // verdict against it, not "not enough data" for the want of it.
    let learning = report
        .split("## Does evolution learn?")
        .nth(1)
        .expect("the learning section");
    assert!(
        !learning.contains("no random-search runs"),
        "random search is missing: {learning}"
    );
    assert!(
        learning
            .lines()
            .filter(|l| l.contains("| random search |"))
            .count()
            >= 2,
        "both methods against random search: {learning}"
    );
    let searched = common::files(&out.join("runs"))
        .iter()
        .filter(|f| f.to_string_lossy().contains("random-search-s"))
        .count();
    assert_eq!(searched, 9, "random search on 3 structures x 3 runs");
    // The replayed run is the best CONE run: its test RRVG (from the summary line) is the
    // highest read from the raw messages of every CONE file, at the structure it names.
    let line = stdout.lines().find(|l| l.starts_with("replay:")).unwrap();
    let field = |name: &str| -> u32 {
        line.split(name)
            .nth(1)
            .and_then(|rest| {
                rest.trim_start()
                    .split(|c: char| !c.is_ascii_digit())
                    .next()
            })
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("{name} in {line}"))
    };
    let (structure, rrvg) = (field("structure"), field("test RRVG"));
    let cone: Vec<(u32, u32)> = common::files(&out.join("runs"))
        .into_iter()
        .filter_map(|f| {
            let name = f.file_name()?.to_string_lossy().into_owned();
            let s: u32 = name
                .strip_prefix("cone-s")?
                .split('-')
                .next()?
                .parse()
                .ok()?;
            // RRVG is a count: exact in f64.
            Some((s, common::test_rrvg_and_supply(&f).0 as u32))
        })
        .collect();
    assert!(cone.len() > 1, "several CONE runs to choose from: {cone:?}");
    let best = cone.iter().map(|c| c.1).max().unwrap();
    assert_eq!(rrvg, best, "{line} against {cone:?}");
    assert!(
        cone.iter().any(|&(s, v)| s == structure && v == best),
        "{line} against {cone:?}"
    );
    let r = rows(&out.join("best-cone.rrd"));
    assert!(count(&r, "world/agents", "iteration") > 0);
    assert!(count(&r, "evolution/composition/evaluators", "generation") > 0);
}
