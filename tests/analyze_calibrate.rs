//! `redrock analyze calibrate` on a real heuristic `--vary` sweep: every point's objective
//! against one computed here from the run files (RRVG read from the raw messages, sets from
//! the group letters of Tables 4-5, the paper's Table 8 typed from the paper), the missing
//! cells named, the ranking's order, a plain experiment directory as a point, and exit codes
//! 3 (a run missing) and 2 (bad arguments).

use crate::common;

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
    let o = common::analyze(&["calibrate", s(&coarse), s(&plain), "--out", s(&out)]);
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
    let o = common::analyze(&["calibrate", s(&coarse), "--out", s(&out)]);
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

/// A CSV file's rows as header -> value maps (double-quoted fields may hold commas).
fn csv_rows(path: &Path) -> Vec<BTreeMap<String, String>> {
    fn split(line: &str) -> Vec<String> {
        let (mut fields, mut field, mut quoted) = (Vec::new(), String::new(), false);
        for c in line.chars() {
            match c {
                '"' => quoted = !quoted,
                ',' if !quoted => fields.push(std::mem::take(&mut field)),
                c => field.push(c),
            }
        }
        fields.push(field);
        fields
    }
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = split(lines.next().unwrap());
    lines
        .map(|l| header.iter().cloned().zip(split(l)).collect())
        .collect()
}

/// Generation 0's evaluated shares of a point's runs, by (method, structure).
type Shares = BTreeMap<(String, u32), Vec<f64>>;

/// The share of the valued supply that a run's recorded test simulation evaluates, from its
/// raw `/world` and `/events`: distinct valued cells with an evaluation event, over the
/// valued cells.
fn test_evaluated_share(path: &Path) -> f64 {
    use redrock_schemas::{Record, RunReader, TopicSet, proto};
    let (mut valued, mut evaluated) = (None::<std::collections::BTreeSet<u32>>, Vec::new());
    let mut size = 0;
    for m in RunReader::open(path, TopicSet::ALL).unwrap() {
        match m.unwrap().record {
            Record::World(w) if w.test => {
                assert!(valued.is_none(), "{}: one test simulation", path.display());
                size = w.size_voxels;
                valued = Some(w.valued_rock_cells.iter().copied().collect());
            }
            Record::Event(e) if e.test && e.kind == proto::EventKind::Evaluation as i32 => {
                evaluated.push((e.rock_x_voxels, e.rock_y_voxels));
            }
            _ => {}
        }
    }
    let valued = valued.expect("a test world");
    let hit: std::collections::BTreeSet<u32> = evaluated
        .into_iter()
        .map(|(x, y)| x + y * size)
        .filter(|c| valued.contains(c))
        .collect();
    hit.len() as f64 / valued.len() as f64
}

/// `calibrate --headroom` on a real generation-0 NE sweep (two supplies x two initial weight
/// limits, conventional NE and CONE at structures 1, 5, 9, two runs): each cell's share and
/// each point's verdict against those computed here from the raw test simulations, and each
/// heuristic point matched, by its supply, with the first reading in the order of preference
/// that meets the condition there (or none measured, for a supply no NE point has).
#[test]
fn calibrate_headroom_is_what_generation_0s_test_events_show() {
    let dir = tmp();
    let ne = dir.path().join("ne");
    let o = common::experiment(
        "smoke",
        &ne,
        &[
            "--methods",
            "conventional,cone",
            "--structures",
            "1,5,9",
            "--runs",
            "2",
            "--set",
            "evolution.generations=1",
            "--record",
            "events",
            "--vary",
            "world.valued_rocks=300,40000",
            "--vary",
            "evolution.initial_weight_limit=10,1",
            // The first calibration's mechanics (every altitude, false positives, the
            // algorithm reading), under which a 40 000-rock supply is used up by generation
            // 0 and 300 rocks are not: a sweep with both verdicts. Its heuristic sweeps below
            // share them, so that points match by their mechanics.
            "--config",
            common::CALIBRATED_1,
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let heuristic = dir.path().join("heuristic");
    sweep(
        &heuristic,
        &[
            "--vary",
            "world.valued_rocks=300,40000",
            "--config",
            common::CALIBRATED_1,
        ],
    );
    let unmatched = dir.path().join("unmatched");
    sweep(
        &unmatched,
        &[
            "--set",
            "world.valued_rocks=3000",
            "--config",
            common::CALIBRATED_1,
        ],
    );
    let out = dir.path().join("cal");
    let o = common::analyze(&[
        "calibrate",
        s(&heuristic),
        s(&unmatched),
        "--headroom",
        s(&ne),
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    // From the files: (supply, limit) -> (method, structure) -> shares.
    let mut want: BTreeMap<(u32, String), Shares> = BTreeMap::new();
    for (supply, limit) in [(300, "10"), (300, "1"), (40000, "10"), (40000, "1")] {
        let point = ne.join(format!(
            "valued_rocks={supply},initial_weight_limit={limit}"
        ));
        for f in common::files(&point) {
            let name = f.file_name().unwrap().to_string_lossy().into_owned();
            let Some(stem) = name.strip_suffix(".mcap") else {
                continue;
            };
            // <method>-s<S>-r<R>
            let parts: Vec<&str> = stem.split('-').collect();
            let structure: u32 = parts[1][1..].parse().unwrap();
            want.entry((supply, limit.to_owned()))
                .or_default()
                .entry((parts[0].to_owned(), structure))
                .or_default()
                .push(test_evaluated_share(&f));
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let meets =
        |cells: &Shares| cells.len() == 6 && cells.values().all(|v| v.len() == 2 && mean(v) < 0.5);
    let verdicts: BTreeMap<(u32, String), bool> =
        want.iter().map(|(k, c)| (k.clone(), meets(c))).collect();
    assert!(
        verdicts.values().any(|m| *m) && verdicts.values().any(|m| !*m),
        "the sweep has points that meet the condition and points that fail it: {verdicts:?}"
    );

    let cells = csv_rows(&out.join("tables/headroom_cells.csv"));
    assert_eq!(cells.len(), 4 * 6);
    for c in &cells {
        let point = Path::new(&c["point_dir"])
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let (supply, limit) = point
            .strip_prefix("valued_rocks=")
            .and_then(|p| p.split_once(",initial_weight_limit="))
            .unwrap();
        let key = (supply.parse::<u32>().unwrap(), limit.to_owned());
        let shares = &want[&key][&(c["method"].clone(), c["structure"].parse().unwrap())];
        let got: f64 = c["generation0_evaluated_fraction"].parse().unwrap();
        assert!(
            (got - mean(shares)).abs() < 1e-12,
            "{point} {} s{}: {got} against {} from the events",
            c["method"],
            c["structure"],
            mean(shares)
        );
        assert_eq!(c["runs"], "2");
    }
    for p in csv_rows(&out.join("tables/headroom_points.csv")) {
        let key = (
            p["world.valued_rocks"].parse::<u32>().unwrap(),
            p["evolution.initial_weight_limit"].clone(),
        );
        let word = if verdicts[&key] { "meets" } else { "fails" };
        assert_eq!(p["headroom"], word, "{key:?}");
    }

    // Each heuristic point: the first reading (limit 10 before 1) that meets it at its supply.
    let points = csv_rows(&out.join("tables/points.csv"));
    assert_eq!(points.len(), 3);
    for p in &points {
        let supply: u32 = p
            .get("world.valued_rocks")
            .filter(|v| !v.is_empty())
            .map_or(3000, |v| v.parse().unwrap());
        let first = ["10", "1"]
            .into_iter()
            .find(|l| verdicts.get(&(supply, (*l).to_owned())) == Some(&true));
        let (word, reading) = match first {
            _ if supply == 3000 => ("not measured", String::new()),
            Some(l) => (
                "meets",
                format!("motor_outputs=raw, initial_weight_limit={l}"),
            ),
            None => ("fails", String::new()),
        };
        assert_eq!(
            (p["headroom"].as_str(), p["headroom_reading"].as_str()),
            (word, reading.as_str()),
            "{}",
            p["point_dir"]
        );
    }
    let md = std::fs::read_to_string(out.join("calibration.md")).unwrap();
    assert!(
        md.contains("## Headroom: generation 0's evaluated share"),
        "{md}"
    );
    assert!(md.contains("## Eligible points"), "{md}");

    // A point with a run missing and a point with none: both named, the headroom partial,
    // exit 3. Each point's grid holds 2 methods x 3 structures x 2 runs = 12 NE runs.
    let short = ne.join("valued_rocks=300,initial_weight_limit=10");
    std::fs::remove_file(short.join("cone-s5-r01.mcap")).unwrap();
    let empty = ne.join("valued_rocks=40000,initial_weight_limit=1");
    for f in common::files(&empty) {
        if f.extension().is_some_and(|x| x == "mcap") {
            std::fs::remove_file(f).unwrap();
        }
    }
    let o = common::analyze(&["calibrate", "--headroom", s(&ne), "--out", s(&out)]);
    common::expect_code(&o, 3);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains(
            "world.valued_rocks=300, evolution.initial_weight_limit=10: 11 of 12 NE runs read \
             (its headroom is partial)"
        ),
        "{stderr}"
    );
    assert!(
        stderr
            .contains("world.valued_rocks=40000, evolution.initial_weight_limit=1: no NE runs yet"),
        "{stderr}"
    );
}
