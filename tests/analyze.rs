//! End-to-end: `redrock analyze` on logs recorded by `redrock sim`, through the real binary.

use crate::common;

use common::{analyze, s, tmp};

fn record(dir: &std::path::Path, group: &str, extra: &[&str]) -> std::path::PathBuf {
    let words = format!("--group {group} --structure 4 --seed 2 --iterations 600");
    common::record(dir, group, &words, extra)
}

/// The verdict words of the claims, as a report defines them.
const VERDICT_WORDS: [&str; 6] = [
    "holds",
    "contradicted",
    "not shown",
    "not enough data",
    "at the ceiling",
    "cannot be decided with this design",
];

const CLAIM_IDS: [&str; 7] = ["C1", "C2", "C3", "C4", "C5", "C6", "C7"];

/// The summary row of claim `id` in a report or comparison.
fn claim_row<'a>(md: &'a str, id: &str) -> &'a str {
    md.lines()
        .find(|l| l.starts_with(&format!("| {id}: ")))
        .unwrap_or_else(|| panic!("{id} row: {md}"))
}

#[test]
fn hand_made_castes_are_recognised() {
    let dir = tmp();
    // Under the split reading a hand-made type's activity shares are its Table 3
    // probabilities, so the castes are known in advance. (Under the default reading a
    // detection commits its detector to an evaluation flight, which moves the shares.)
    for (group, caste) in [("U", "detector"), ("F", "evaluator"), ("A", "communicator")] {
        let file = record(dir.path(), group, &["--set", "model.discovery=activities"]);
        let o = analyze(&["roles", s(&file), "--format", "json"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let agents = v["agents"].as_array().unwrap();
        assert_eq!(agents.len(), 100);
        for a in agents {
            let sum: f64 = ["detect", "evaluate", "move", "communicate"]
                .iter()
                .map(|k| a[*k].as_f64().unwrap())
                .sum();
            let idle = a["idle"].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&idle));
            if a["role"] != "inactive" {
                assert!((sum - 1.0).abs() < 1e-9, "lifetime fractions sum to 1: {a}");
            }
        }
        assert_eq!(v["group"]["caste"], caste, "group {group}: {}", v["group"]);
    }
}

#[test]
fn roles_agree_with_frames_and_formats() {
    let dir = tmp();
    let file = record(dir.path(), "Q", &[]);
    let csv = analyze(&["roles", s(&file), "--format", "csv"]);
    assert!(
        csv.status.success(),
        "frames and summaries agree: {}",
        String::from_utf8_lossy(&csv.stderr)
    );
    let text = String::from_utf8(csv.stdout).unwrap();
    assert!(
        text.starts_with("agent,detect,evaluate,move,communicate,idle,role,specialized"),
        "{text}"
    );
    assert_eq!(text.lines().count(), 101);
    let table = analyze(&["roles", s(&file)]);
    assert!(String::from_utf8(table.stdout).unwrap().contains("caste:"));
    let missing = analyze(&["roles", s(&file), "--epoch", "5", "--generation", "2"]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&missing.stderr).contains("epochs: test"),
        "{}",
        String::from_utf8_lossy(&missing.stderr)
    );
}

#[test]
fn damaged_or_missing_frames_are_reported() {
    let dir = tmp();
    let file = record(dir.path(), "Q", &[]);
    // A frame that does not decode: the summaries give the roles, the frames could not be
    // checked, and the exit code says the file is damaged.
    let bad = dir.path().join("bad.mcap");
    common::with_bad_message(&file, &bad, "/frames", 300);
    let o = analyze(&["roles", s(&bad), "--format", "json"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("does not decode") && err.contains("not cross-checked"),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["agents"].as_array().unwrap().len(), 100);
    // A frame left out of a stride-1 record is a log integrity error.
    let short = dir.path().join("short.mcap");
    common::without_message(&file, &short, "/frames", 10);
    let o = analyze(&["roles", s(&short)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("log integrity") && err.contains("599 frames"),
        "{err}"
    );
}

#[test]
fn summary_rows_and_bad_input() {
    let dir = tmp();
    record(dir.path(), "Q", &["--record", "summary"]);
    record(
        dir.path(),
        "U",
        &[
            "--record",
            "summary",
            "--set",
            "agents.comm_range_voxels=50",
        ],
    );
    let o = analyze(&["summary", s(dir.path()), "--format", "json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(rows.as_array().unwrap().len(), 2);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("2 different configs"),
        "mixed configs are named"
    );
    let csv = analyze(&["summary", s(dir.path()), "--format", "csv"]);
    assert!(
        String::from_utf8(csv.stdout)
            .unwrap()
            .starts_with("file,experiment,method,group,structure,seed,rrvg")
    );

    // A truncated file (a killed run) and a file that is not MCAP: what can be read is,
    // with a warning, and exit code 3.
    let q = dir.path().join("Q.mcap");
    let bytes = std::fs::read(&q).unwrap();
    std::fs::write(
        dir.path().join("cut.mcap.partial"),
        &bytes[..bytes.len() / 2],
    )
    .unwrap();
    std::fs::write(dir.path().join("junk.mcap"), b"definitely not mcap").unwrap();
    let o = analyze(&["summary", s(dir.path()), "--format", "json"]);
    assert_eq!(o.status.code(), Some(3));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("junk.mcap is not an MCAP file"), "{err}");
    assert!(err.contains("cut.mcap.partial"), "{err}");
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(rows.as_array().unwrap().len() >= 2);

    let o = analyze(&["roles", s(&dir.path().join("junk.mcap"))]);
    assert_eq!(o.status.code(), Some(2));
    let o = analyze(&["summary", "/nonexistent/dir"]);
    assert_eq!(o.status.code(), Some(2));

    // Missing channels say which --record level has them.
    let o = analyze(&["roles", s(&q)]);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--record summary") && err.contains("--record frames records them"),
        "{err}"
    );
    let bare = dir.path().join("bare.mcap");
    let mut w = redrock_schemas::RunWriter::create(&bare).unwrap();
    w.write_run(&common::valid_run_info(2, 4)).unwrap();
    w.finish().unwrap();
    let o = analyze(&["roles", s(&bare)]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bare.mcap: no /epochs record") && err.contains("every --record level"),
        "{err}"
    );
}

#[test]
fn frames_disagreeing_with_summaries_are_an_integrity_error() {
    use redrock_schemas::{RunWriter, proto};
    let dir = tmp();
    let path = dir.path().join("forged.mcap");
    let mut w = RunWriter::create(&path).unwrap();
    w.write_run(&common::valid_run_info(2, 4)).unwrap();
    w.write_world(&common::valid_world()).unwrap();
    // Two agents, 4 iterations: agent 0 detected 4 times, agent 1 communicated 4 times.
    for i in 0..4u32 {
        let frame = proto::Frame {
            test: true,
            iteration: i,
            x_voxels: vec![0, 0],
            y_voxels: vec![0, 0],
            z_voxels: vec![0, 0],
            // The frames say agent 1 detected in iteration 3: the summary says otherwise.
            activity: vec![0, if i == 3 { 0 } else { 3 }],
            energy_deciunits: vec![0, 0],
            fov_voxels: vec![9, 9],
            rrvg: 0,
            ..Default::default()
        };
        w.write_frame(u64::from(i), &frame).unwrap();
    }
    w.write_epoch(
        3,
        &proto::EpochSummary {
            test: true,
            iterations: 4,
            iterations_detect: vec![4, 0],
            iterations_evaluate: vec![0, 0],
            iterations_move: vec![0, 0],
            iterations_communicate: vec![0, 4],
            iterations_recharge: vec![0, 0],
            iterations_idle: vec![0, 0],
            energy_final_units: vec![0.0; 2],
            credit: vec![0.0; 2],
            rocks_detected: vec![0; 2],
            rocks_evaluated: vec![0; 2],
            rocks_delivered: vec![0; 2],
            rocks_rejected: vec![0; 2],
            recharges: vec![0; 2],
            fov_final_voxels: vec![9; 2],
            ..Default::default()
        },
    )
    .unwrap();
    w.finish().unwrap();
    let o = analyze(&["roles", s(&path), "--format", "json"]);
    common::expect_code(&o, 3);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("log integrity") && err.contains("agent 1"),
        "{err}"
    );
    // The analysis is still printed, from the summaries.
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["agents"][1]["role"], "communicator");
}

#[test]
fn report_tables_and_claims_from_an_experiment() {
    let dir = tmp();
    let exp = dir.path().join("exp");
    let o = common::experiment(
        "smoke --structures 1,6 --set simulation.iterations=300",
        &exp,
        &[],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = dir.path().join("report");
    let o = analyze(&["report", s(&exp), "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for table in ["Table 7", "Tables 8 and 9", "Table 10", "paper: CONE"] {
        assert!(md.contains(table), "{table} in report");
    }
    assert!(md.contains("equivalent within +-10% of the specialized heuristic's mean"));
    // --equivalence-margin reaches the claims (its effect on C3 is a unit test in claims.rs);
    // outside (0, 1) it is a usage error.
    let wide = dir.path().join("report-wide");
    let with_margin = |m: &str| {
        analyze(&[
            "report",
            s(&exp),
            "--out",
            s(&wide),
            "--equivalence-margin",
            m,
        ])
    };
    let o = with_margin("0.25");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let wide_md = std::fs::read_to_string(wide.join("report.md")).unwrap();
    assert!(wide_md.contains("equivalent within +-25% of the specialized heuristic's mean"));
    for bad in ["0", "1.5", "x"] {
        let o = with_margin(bad);
        assert_eq!(o.status.code(), Some(2), "--equivalence-margin {bad}");
    }
    // One summary row per claim, then a section each. Two structures (1 and 6), one run per
    // cell: no claim can be decided with this design, and each says why: C1-C3 need three
    // structures, C4 all ten, C5 and C6 runs at structures 7 and 4, C7 four structures.
    for (id, needs) in [
        ("C1", "3 structures with runs of both sets"),
        ("C2", "all 10 structures with runs of both methods"),
        ("C3", "3 structures with runs of both sets"),
        ("C4", "all 10 structures and 8 runs per group type"),
        ("C5", "5 CONE runs at structure 7"),
        ("C6", "5 conventional NE runs at structure 4"),
        ("C7", "4 structures in each of the four result sets"),
    ] {
        let row = claim_row(&md, id);
        assert!(
            row.contains("| **cannot be decided with this design** |"),
            "{row}"
        );
        assert!(md.contains(&format!("### {id}: ")), "{id} section");
        assert!(
            md.contains(&format!("| {id} | {needs}")),
            "{id}: the design table names what it needs: {needs}"
        );
    }
    // Two structures are too few for the paired tests of C1-C3; the sections say which
    // structures were in.
    assert!(md.contains("Structures in the test: 1, 6 (2)"), "{md}");
    assert!(md.contains("the paired test needs 3"), "{md}");
    // The smoke preset and the --set both differ from the defaults, and say so.
    assert!(md.contains("Credit mode: `chain`"), "{md}");
    // Smoke: 10 epochs of 100 agents test each of 100 genotypes 10 times, each CONE neuron
    // (10 per slot) once.
    assert!(
        md.contains("is tested 10.0 times (10 epochs x 100 agents"),
        "{md}"
    );
    assert!(md.contains("each neuron is tested 1.0 times"), "{md}");
    assert!(
        md.contains("Discovery reading (`model.discovery`): `activities`"),
        "{md}"
    );
    for row in [
        "| `simulation.iterations` | `300` | `2500` |",
        "| `evolution.generations` | `3` | `500` |",
    ] {
        assert!(md.contains(row), "{row} in the configuration section");
    }
    for plot in [
        "rrvg_by_structure",
        "evolution_deployed_rrvg",
        "evolution_fitness",
    ] {
        let svg = std::fs::read_to_string(out.join(format!("plots/{plot}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("<polyline"),
            "{plot} is an SVG with lines"
        );
        assert!(
            md.contains(&format!("plots/{plot}.svg")),
            "report links {plot}"
        );
    }
    let parquet = std::fs::read(out.join("tables/runs.parquet")).unwrap();
    assert_eq!(&parquet[..4], b"PAR1");
    let csv = std::fs::read_to_string(out.join("tables/runs.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + (27 + 2) * 2);
}

#[test]
fn compare_names_experiments_by_their_differences() {
    let dir = tmp();
    let mut inputs = Vec::new();
    for (name, reading) in [("literal", "algorithm"), ("split", "activities")] {
        let exp = dir.path().join(name);
        let set = format!("model.discovery={reading}");
        let o = common::experiment(
            "smoke --structures 1,6,8 --set simulation.iterations=200 --set",
            &exp,
            &[&set],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        inputs.push(exp);
    }
    let out = dir.path().join("cmp");
    let mut args = vec!["compare"];
    args.extend(inputs.iter().map(|p| s(p)));
    args.extend(["--out", s(&out)]);
    let o = analyze(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    // Columns are named by the one setting that differs (the shared --set is not named).
    let header = md
        .lines()
        .find(|l| l.starts_with("| claim |"))
        .expect("claims table");
    assert_eq!(
        header,
        "| claim | `model.discovery=algorithm` | `model.discovery=activities` |"
    );
    assert!(!md.contains("simulation.iterations="), "{md}");
    for id in CLAIM_IDS {
        let row = claim_row(&md, id);
        let cells: Vec<&str> = row.split(" | ").skip(1).collect();
        assert_eq!(cells.len(), 2, "{row}");
        for c in cells {
            assert!(
                VERDICT_WORDS
                    .iter()
                    .any(|w| c.contains(&format!("**{w}**"))),
                "{row}"
            );
            // Three structures, one run per cell: C4 (all ten), C5 and C6 (structures 7 and
            // 4, not run) and C7 (four) cannot be decided with either reading.
            if ["C4", "C5", "C6", "C7"].contains(&id) {
                assert!(
                    c.contains("**cannot be decided with this design**"),
                    "{row}"
                );
            }
        }
    }
    // Best groups per structure for the three structures run, and both teams' castes.
    for s in [1, 6, 8] {
        let row = md
            .lines()
            .find(|l| l.starts_with(&format!("| {s} | ")))
            .unwrap();
        assert!(!row.contains(" - |"), "{row}");
    }
    assert!(md.contains("| `model.discovery=activities` | "), "{md}");
    let csv = std::fs::read_to_string(out.join("compare.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 7 * 2);
    assert!(csv.starts_with(
        "claim,experiment,verdict,d_z,d_z_low_90,d_z_high_90,mean_difference,p_value"
    ));
    let svg = std::fs::read_to_string(out.join("compare.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("C1 · model.discovery=activities"));
    // One experiment is not a comparison.
    let o = analyze(&["compare", s(&inputs[0]), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn a_saturated_experiment_is_at_the_ceiling_with_supply_beside_every_mean() {
    // 300 valued rocks on the base: both NE methods gather nearly all of them within three
    // generations; the heuristic groups, many of them poor at it, do not on average.
    let dir = tmp();
    let exp = dir.path().join("exp");
    let o = common::experiment(
        "smoke --structures 1,4,7 --runs 1 --set world.valued_rocks=300 --set simulation.iterations=2500",
        &exp,
        &[
            // The lander at the centre, as before the calibration: the saturating setting.
            "--config",
            common::UNCALIBRATED,
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = dir.path().join("report");
    let o = analyze(&["report", s(&exp), "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();

    // The sets by the summary; every fraction from the files themselves.
    let o = analyze(&["summary", s(&exp), "--format", "json"]);
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let mut sets = std::collections::BTreeMap::<&str, Vec<f64>>::new();
    let mut used = std::collections::BTreeMap::<&str, Vec<f64>>::new();
    let mut by_cell = std::collections::BTreeMap::<(u64, String), f64>::new();
    for r in rows.as_array().unwrap() {
        let path = std::path::Path::new(r["file"].as_str().unwrap());
        let (rrvg, valued) = common::test_rrvg_and_supply(path);
        assert_eq!(r["valued_rocks"].as_f64(), Some(valued));
        let f = rrvg / valued;
        let e = common::test_evaluated(path) / valued;
        assert!((r["evaluated_fraction"].as_f64().unwrap() - e).abs() < 1e-12);
        let set = match (
            r["method"].as_str().unwrap(),
            r["specialized_group"].as_bool(),
        ) {
            ("heuristic", Some(true)) => "specialized",
            ("heuristic", _) => "non-specialized",
            (m, _) => m,
        };
        sets.entry(set).or_default().push(f);
        used.entry(set).or_default().push(e);
        by_cell.insert(
            (
                r["structure"].as_u64().unwrap(),
                r["group"].as_str().unwrap().to_owned(),
            ),
            f,
        );
    }
    let mean = |set: &str| sets[set].iter().sum::<f64>() / sets[set].len() as f64;
    let mean_used = |set: &str| used[set].iter().sum::<f64>() / used[set].len() as f64;

    // Table 7: the best group's supply fraction, per structure.
    let mut table7 = 0;
    for line in md.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() == 7
            && let (Ok(structure), Some(f)) = (
                cells[1].parse::<u64>(),
                by_cell.get(&(cells[1].parse().unwrap_or(99), cells[2].to_owned())),
            )
        {
            assert_eq!(cells[4], format!("{f:.2}"), "structure {structure}: {line}");
            table7 += 1;
        }
    }
    assert_eq!(table7, 3, "a Table 7 row per structure");
    // A claim is at the ceiling exactly when both its sets deliver 90% on average, or both
    // evaluate 90%.
    for (id, a, b) in [
        ("C1", "specialized", "non-specialized"),
        ("C2", "cone", "conventional"),
        ("C3", "conventional", "specialized"),
    ] {
        let row = md
            .lines()
            .find(|l| l.starts_with(&format!("| {id}: ")))
            .unwrap();
        let saturated =
            (mean(a) >= 0.9 && mean(b) >= 0.9) || (mean_used(a) >= 0.9 && mean_used(b) >= 0.9);
        assert_eq!(
            row.contains("| **at the ceiling** |"),
            saturated,
            "{row}: {a} {}, {b} {}",
            mean(a),
            mean(b)
        );
    }
    assert!(
        mean("cone") >= 0.9 && mean("conventional") >= 0.9,
        "the NE runs saturate"
    );
    assert!(mean("non-specialized") < 0.9, "the heuristic groups do not");
    // The verdicts of this experiment, pinned (its runs' bytes are deterministic): C1 and C3
    // decided by their paired t on three structures, C2 at the ceiling, C4 and C7 without
    // enough structures and C5 and C6 on one run at their structure: none of those four
    // can be decided with this design.
    for (id, word) in [
        ("C1", "contradicted"),
        ("C2", "at the ceiling"),
        ("C3", "contradicted"),
        ("C4", "cannot be decided with this design"),
        ("C5", "cannot be decided with this design"),
        ("C6", "cannot be decided with this design"),
        ("C7", "cannot be decided with this design"),
    ] {
        let row = md
            .lines()
            .find(|l| l.starts_with(&format!("| {id}: ")))
            .unwrap();
        assert!(
            row.contains(&format!("| **{word}** |")),
            "{id} {word}: {row}"
        );
    }
    assert!(
        md.contains("0 of 1 CONE runs at structure 7 show a detector caste"),
        "{md}"
    );
    assert!(
        md.contains("both sets deliver >= 90% of the valued rocks"),
        "{md}"
    );
    // Tables 8 and 9 carry "of supply" and "evaluated" columns beside each mean.
    assert!(md.contains(
        "| structure | specialized | of supply | evaluated | paper | non-specialized | of supply | \
         evaluated | paper | conventional NE | of supply | evaluated | paper | CONE | of supply | \
         evaluated | paper |"
    ));
}

/// `summary` carries each run's exhaustion and random team, checked against the raw log
/// read with the schemas' reader: the distinct valued rocks of the test simulation's
/// evaluation events, the iteration of the one that reached ceil(0.9 supply), and the
/// random team's RRVG in generation 0. A file written before schema 1.3 (its exhaustion and
/// random team removed) reads too: the evaluated count from the agents' `rocks_evaluated`,
/// the iterations and the random team empty.
#[test]
fn summary_has_the_exhaustion_and_random_team_of_each_run() {
    use redrock_schemas::{Record, RunReader, TopicSet, proto};
    let dir = tmp();
    let small = common::record(
        dir.path(),
        "small",
        "--method heuristic --group U --structure 5 --seed 3 --record events",
        &common::USED_UP_WORLD,
    );
    let ne = common::record(
        dir.path(),
        "ne",
        "--method conventional --structure 5 --seed 3 --preset smoke --record events",
        &[],
    );
    // From the raw log: (supply, distinct evaluated, iteration of the ceil(0.9 supply)-th
    // first evaluation, the random team's RRVG).
    let raw = |path: &std::path::Path| {
        let (mut supply, mut size) = (0usize, 0u32);
        let mut seen = std::collections::BTreeSet::new();
        let mut firsts = Vec::new();
        let mut random = None;
        for m in RunReader::open(path, TopicSet::ALL).unwrap() {
            match m.unwrap().record {
                Record::World(w) if w.test => {
                    supply = w.valued_rock_cells.len();
                    size = w.size_voxels;
                }
                Record::Event(e)
                    if e.test
                        && e.kind() == proto::EventKind::Evaluation
                        && seen.insert(e.rock_x_voxels + e.rock_y_voxels * size) =>
                {
                    firsts.push(e.iteration);
                }
                Record::Generation(g) if g.generation == 0 => random = g.random_team_rrvg,
                _ => {}
            }
        }
        let ninety = (9 * supply).div_ceil(10);
        (supply, seen.len(), firsts.get(ninety - 1).copied(), random)
    };
    let old = dir.path().join("old.mcap");
    common::with_edited_message(&small, &old, "/epochs", 0, |r| {
        if let Record::Epoch(e) = r {
            e.exhaustion = None;
        }
        true
    });
    let o = analyze(&["summary", "--format", "json", s(&small), s(&ne), s(&old)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for (k, path) in [&small, &ne].into_iter().enumerate() {
        let (supply, evaluated, ninety, random) = raw(path);
        let row = &rows[k];
        assert_eq!(row["evaluated"], evaluated, "{}", path.display());
        let f = row["evaluated_fraction"].as_f64().unwrap();
        assert!((f - evaluated as f64 / supply as f64).abs() < 1e-12);
        assert_eq!(
            row["iteration_ninety_evaluated"].as_u64(),
            ninety.map(u64::from)
        );
        assert_eq!(row["random_team_rrvg"].as_u64(), random.map(u64::from));
    }
    assert!(
        rows[0]["iteration_ninety_evaluated"].is_u64(),
        "the small world is used up"
    );
    assert!(
        rows[1]["random_team_rrvg"].is_u64(),
        "an NE run has a random team"
    );
    let (_, evaluated, ..) = raw(&small);
    assert_eq!(
        rows[2]["evaluated"], evaluated,
        "an old file: from rocks_evaluated"
    );
    assert!(rows[2]["iteration_ninety_evaluated"].is_null());
    assert!(rows[2]["iteration_half_evaluated"].is_null());
    let csv = analyze(&["summary", "--format", "csv", s(&small)]);
    let text = String::from_utf8(csv.stdout).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    for col in [
        "evaluated",
        "evaluated_fraction",
        "iteration_half_evaluated",
        "iteration_ninety_evaluated",
        "random_team_rrvg",
        "random_team_evaluated_fraction",
    ] {
        assert!(header.contains(&col), "{col} in {header:?}");
    }
}
