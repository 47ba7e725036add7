//! `redrock analyze cycle` on recorded runs, checked against what the raw `/events`,
//! `/frames` and `/world` of the same files say, read with the schemas' reader.

use crate::common;

use std::collections::BTreeMap;
use std::path::Path;

use common::{redrock, s, sim, sim_with, tmp};
use redrock_schemas::{Record, RunReader, TopicSet, proto};

/// Nearest-rank quantile of `v` (sorted here).
fn quantile(mut v: Vec<u32>, q: f64) -> u32 {
    v.sort_unstable();
    let k = (q * v.len() as f64).ceil() as usize;
    v[k.max(1) - 1]
}

struct Raw {
    to_delivery: Vec<u32>,
    /// From the frames: the first detect of the detector whose patch held the rock (an
    /// upper bound on the latency).
    to_evaluation: Vec<u32>,
    /// From the detection events: the detection of the rock by its detector (exact).
    to_evaluation_events: Vec<u32>,
    direct: usize,
    not_found: usize,
    delivered: usize,
    detect_iterations: u64,
    valued: Vec<(u32, u32)>,
}

/// The test simulation's raw facts.
fn raw(path: &Path) -> Raw {
    let all = TopicSet {
        world: true,
        events: true,
        frames: true,
        ..TopicSet::NONE
    };
    let mut evaluated: BTreeMap<(u32, u32), proto::Event> = BTreeMap::new();
    let mut deliveries = Vec::new();
    // Per agent: (iteration, x, y, fov) of its detect frames.
    let mut detects: BTreeMap<u32, Vec<(u32, u32, u32, u32)>> = BTreeMap::new();
    let mut detect_iterations = 0;
    let mut previous_fov: Option<Vec<u32>> = None;
    let mut valued = Vec::new();
    let mut detections: BTreeMap<(u32, u32, u32), u32> = BTreeMap::new();
    for m in RunReader::open(path, all).unwrap() {
        match m.unwrap().record {
            Record::World(w) if w.test => {
                let size = w.size_voxels;
                valued = w
                    .valued_rock_cells
                    .iter()
                    .map(|c| (c % size, c / size))
                    .collect();
            }
            Record::Event(e) if e.test && e.kind() == proto::EventKind::Evaluation => {
                evaluated.insert((e.rock_x_voxels, e.rock_y_voxels), e);
            }
            Record::Event(e) if e.test && e.kind() == proto::EventKind::Delivery => {
                deliveries.push(e);
            }
            Record::Event(e) if e.test && e.kind() == proto::EventKind::Detection => {
                detections
                    .entry((e.agent, e.rock_x_voxels, e.rock_y_voxels))
                    .or_insert(e.iteration);
            }
            Record::Frame(f) if f.test => {
                // The FOV a detect scanned with is the one the agent had before this
                // iteration's choice: the previous frame's (frames at every iteration).
                let fov_before = previous_fov.clone().unwrap_or_else(|| f.fov_voxels.clone());
                for (a, act) in f.activity.iter().enumerate() {
                    if *act == proto::Activity::Detect as i32 {
                        detects.entry(a as u32).or_default().push((
                            f.iteration,
                            f.x_voxels[a],
                            f.y_voxels[a],
                            fov_before[a],
                        ));
                        detect_iterations += 1;
                    }
                }
                previous_fov = Some(f.fov_voxels.clone());
            }
            _ => {}
        }
    }
    let mut out = Raw {
        to_delivery: Vec::new(),
        to_evaluation: Vec::new(),
        to_evaluation_events: Vec::new(),
        direct: 0,
        not_found: 0,
        delivered: deliveries.len(),
        detect_iterations,
        valued,
    };
    for d in &deliveries {
        if d.relays.is_empty() && d.agent == d.evaluator {
            out.direct += 1;
        }
        let e = &evaluated[&(d.rock_x_voxels, d.rock_y_voxels)];
        out.to_delivery.push(d.iteration - e.iteration);
        // The first detect of the rock's detector whose patch (FOV 1, 9, 25, 49: widths 1,
        // 3, 5, 7) held the rock.
        let half = |fov: u32| match fov {
            1 => 0,
            9 => 1,
            25 => 2,
            49 => 3,
            other => panic!("FOV {other}"),
        };
        let first = detects[&e.detector]
            .iter()
            .filter(|(t, x, y, fov)| {
                *t <= e.iteration
                    && (i64::from(*x) - i64::from(e.rock_x_voxels)).abs() <= half(*fov)
                    && (i64::from(*y) - i64::from(e.rock_y_voxels)).abs() <= half(*fov)
            })
            .map(|d| d.0)
            .min();
        match first {
            Some(t) => out.to_evaluation.push(e.iteration - t),
            None => out.not_found += 1,
        }
        let detected = detections[&(e.detector, e.rock_x_voxels, e.rock_y_voxels)];
        assert!(
            detected <= e.iteration,
            "a rock is detected before it is evaluated"
        );
        out.to_evaluation_events.push(e.iteration - detected);
        // The frames' first covering detect is at or before the detection itself.
        if let Some(t) = first {
            assert!(
                t <= detected,
                "the frames' bound is an upper bound on the latency"
            );
        }
    }
    out
}

/// A copy of `src` without its detection events: a file as a build before schema 1.3
/// recorded it, for which `cycle` falls back to the frames' bound.
fn without_detections(src: &Path, dst: &Path) {
    let mut w = redrock_schemas::RunWriter::create(dst).unwrap();
    for m in RunReader::open(src, TopicSet::ALL).unwrap() {
        let m = m.unwrap();
        if matches!(&m.record, Record::Event(e) if e.kind() == proto::EventKind::Detection) {
            continue;
        }
        w.copy(&m).unwrap();
    }
    w.finish().unwrap();
}

/// Base cells (x, y) of a `size`^2 base within `range` of a lander at (lx, ly, 0), counted
/// column by column: y runs over ly +- floor(sqrt(range^2 - dx^2)).
fn cells_in_range(size: i64, (lx, ly): (i64, i64), range: i64) -> i64 {
    (0..size)
        .map(|x| {
            let dx = x - lx;
            if dx * dx > range * range {
                return 0;
            }
            let h = ((range * range - dx * dx) as f64).sqrt().floor() as i64;
            (ly - h).max(0).min(size) - (ly + h + 1).min(size).max(0)
        })
        .map(|neg| -neg)
        .sum()
}

#[test]
fn cycle_agrees_with_the_raw_log() {
    let dir = tmp();
    let heuristic = dir.path().join("q.mcap");
    let cone = dir.path().join("cone.mcap");
    let corner = dir.path().join("corner.mcap");
    for (out, extra) in [
        (&heuristic, vec!["--group", "Q", "--iterations", "800"]),
        (&cone, vec!["--method", "cone", "--preset", "smoke"]),
        (
            &corner,
            vec![
                "--group",
                "U",
                "--iterations",
                "800",
                "--set",
                "world.lander_voxels=[0,0,0]",
            ],
        ),
    ] {
        let mut args = vec![
            "run",
            "--structure",
            "5",
            "--seed",
            "3",
            "--record",
            "frames",
        ];
        args.extend(extra);
        // The lander at the centre (100, 100), as before the calibration, unless set.
        args.extend(["--config", common::UNCALIBRATED, "--out", s(out)]);
        let o = sim(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let o = redrock()
        .args([
            "analyze",
            "cycle",
            s(&heuristic),
            s(&cone),
            s(&corner),
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let got: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for (k, (path, lander)) in [
        (&heuristic, (100, 100)),
        (&cone, (100, 100)),
        (&corner, (0, 0)),
    ]
    .into_iter()
    .enumerate()
    {
        let c = &got[k];
        let r = raw(path);
        let what = path.display().to_string();
        assert!(
            r.delivered > 100,
            "{what}: enough deliveries to mean something"
        );
        assert_eq!(c["delivered"], r.delivered, "{what}");
        assert_eq!(
            c["rrvg"], r.delivered,
            "{what}: one delivery per unit of RRVG"
        );
        assert_eq!(c["direct"], r.direct, "{what}");
        assert_eq!(c["relayed"], r.delivered - r.direct, "{what}");
        let d = &c["evaluation_to_delivery"];
        assert_eq!(d["median"], quantile(r.to_delivery.clone(), 0.5), "{what}");
        assert_eq!(d["p90"], quantile(r.to_delivery.clone(), 0.9), "{what}");
        // Detection events: every delivered rock's detection is known, exactly.
        assert_eq!(c["detection_source"], "detection events", "{what}");
        assert_eq!(c["detection_not_found"], 0, "{what}");
        let e = &c["detection_to_evaluation"];
        assert_eq!(e["n"], r.to_evaluation_events.len(), "{what}");
        assert_eq!(
            e["median"],
            quantile(r.to_evaluation_events.clone(), 0.5),
            "{what}"
        );
        assert_eq!(
            e["p90"],
            quantile(r.to_evaluation_events.clone(), 0.9),
            "{what}"
        );
        // Without them (an older file), the frames' upper bound.
        let old = dir.path().join(format!("old-{k}.mcap"));
        without_detections(path, &old);
        let o = redrock()
            .args(["analyze", "cycle", s(&old), "--format", "json"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let old_c: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let old_c = &old_c[0];
        assert_eq!(old_c["detection_source"], "frames", "{what}");
        assert_eq!(old_c["detection_not_found"], r.not_found, "{what}");
        assert!(
            r.not_found * 20 < r.delivered,
            "{what}: nearly every detection is in the frames"
        );
        let e = &old_c["detection_to_evaluation"];
        assert_eq!(e["n"], r.to_evaluation.len(), "{what}");
        assert_eq!(
            e["median"],
            quantile(r.to_evaluation.clone(), 0.5),
            "{what}"
        );
        assert_eq!(e["p90"], quantile(r.to_evaluation.clone(), 0.9), "{what}");
        // Detect iterations per delivered rock, from the frames.
        let per = c["per_rock"]["detect"].as_f64().unwrap();
        let want = r.detect_iterations as f64 / r.delivered as f64;
        assert!((per - want).abs() < 1e-9, "{what}: {per} vs {want}");
        // The base within range 100 of the lander, by columns.
        let cells = cells_in_range(200, lander, 100);
        let share = c["base_in_range"].as_f64().unwrap();
        assert!(
            (share - cells as f64 / 40_000.0).abs() < 1e-12,
            "{what}: {share}"
        );
        let valued_in = r
            .valued
            .iter()
            .filter(|(x, y)| {
                let (dx, dy) = (i64::from(*x) - lander.0, i64::from(*y) - lander.1);
                dx * dx + dy * dy <= 100 * 100
            })
            .count();
        let v = c["valued_in_range"].as_f64().unwrap();
        assert!(
            (v - valued_in as f64 / r.valued.len() as f64).abs() < 1e-12,
            "{what}"
        );
    }
    // The lander at the centre reaches a disc of radius 100: Gauss's count of 31 417 lattice
    // points, less the two at x = 200 and y = 200, off the base (78.5%); in a corner a
    // quarter of it.
    assert_eq!(cells_in_range(200, (100, 100), 100), 31_415);
    assert!((got[0]["base_in_range"].as_f64().unwrap() - 0.785_375).abs() < 1e-9);
    assert!(got[2]["base_in_range"].as_f64().unwrap() < 0.21);

    // The table names the parts.
    let o = redrock()
        .args(["analyze", "cycle", s(&heuristic)])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    for part in [
        "detection -> evaluation",
        "evaluation -> delivery",
        "relayed",
        "base within the lander's range",
        "agent-iterations per delivered rock",
        "evaluate (committed flight)",
    ] {
        assert!(text.contains(part), "{part} in\n{text}");
    }

    // A run recorded without events cannot be decomposed: exit 2, saying why.
    let bare = dir.path().join("bare.mcap");
    let o = sim_with(
        "run --group Q --structure 5 --seed 3 --iterations 300 --record summary",
        &["--out", s(&bare)],
    );
    assert!(o.status.success());
    let o = redrock()
        .args(["analyze", "cycle", s(&bare)])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--record events"));
}

/// A hand-built test simulation: the lander at the corner, four valued rocks evaluated at
/// (30, 0), (100, 50), (60, 80) and (199, 199), 30, 111.8, 100.0 and 281.4 voxels from it,
/// and only the first delivered. `cycle` must count three evaluated and never delivered,
/// one of them within the 100-voxel range, two in the 100-150 bin and one in 250-300, in
/// the table and the JSON.
/// The summary of a 100-iteration test epoch of `agents` agents, each idle throughout with
/// a FOV of 9 voxels, that delivered `rrvg` rocks.
fn test_epoch(agents: usize, rrvg: u32) -> proto::EpochSummary {
    let mut summary = redrock_schemas::synthetic::per_agent_summary(agents);
    summary.test = true;
    summary.iterations = 100;
    summary.rrvg = rrvg;
    summary.iterations_idle = vec![100; agents];
    summary.fov_final_voxels = vec![9; agents];
    summary
}

/// `redrock analyze cycle --format json FILE`, which must succeed.
fn cycle_json(path: &Path) -> serde_json::Value {
    let o = redrock()
        .args(["analyze", "cycle", "--format", "json", s(path)])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn evaluated_rocks_never_delivered_are_counted_by_distance() {
    use redrock_schemas::RunWriter;
    let dir = tmp();
    let path = dir.path().join("hand.mcap");
    let size = 200;
    let rocks = [(30u32, 0u32), (100, 50), (60, 80), (199, 199)];
    let mut w = RunWriter::create(&path).unwrap();
    let mut run = common::valid_run_info(2, 100);
    run.world_size_voxels = size;
    run.record_level = proto::RecordLevel::Events as i32;
    run.config_toml = "[agents]\ncomm_range_voxels = 100.0\n".to_owned();
    w.write_run(&run).unwrap();
    let mut cells: Vec<u32> = rocks.iter().map(|(x, y)| x + y * size).collect();
    cells.sort_unstable();
    w.write_world(&proto::World {
        test: true,
        size_voxels: size,
        rock_count: size * size,
        valued_rock_count: 4,
        valued_rock_cells: cells,
        ..Default::default()
    })
    .unwrap();
    let event = |iteration: u32, kind: proto::EventKind, (x, y): (u32, u32)| proto::Event {
        test: true,
        iteration,
        kind: kind as i32,
        rock_x_voxels: x,
        rock_y_voxels: y,
        rock_value: 1,
        ..Default::default()
    };
    for (k, &rock) in rocks.iter().enumerate() {
        let it = k as u32 + 1;
        w.write_event(
            u64::from(it),
            &event(it, proto::EventKind::Evaluation, rock),
        )
        .unwrap();
    }
    w.write_event(10, &event(10, proto::EventKind::Delivery, rocks[0]))
        .unwrap();
    w.write_epoch(99, &test_epoch(2, 1)).unwrap();
    w.finish().unwrap();

    let v = cycle_json(&path);
    let st = &v[0]["stranded"];
    assert_eq!(st["evaluated"], 4);
    assert_eq!(st["never_delivered"], 3);
    assert_eq!(st["within_range"], 1, "(60, 80) is exactly 100 voxels away");
    let bins: Vec<(u64, u64)> = st["by_distance"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| {
            (
                b["from_voxels"].as_u64().unwrap(),
                b["rocks"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        bins,
        [(0, 0), (50, 0), (100, 2), (150, 0), (200, 0), (250, 1)],
        "{st:#}"
    );
    let o = redrock()
        .args(["analyze", "cycle", s(&path)])
        .output()
        .unwrap();
    let table = String::from_utf8(o.stdout).unwrap();
    assert!(
        table
            .contains("3 of 4 evaluated valued rocks (75.0%), 1 of them within the lander's range")
            && table.contains("100-150: 2")
            && table.contains("250-300: 1"),
        "{table}"
    );
}

/// Hand-built events with known latencies and relays: rock A detected by agent 0 at 5,
/// evaluated by it at 12 and delivered at 20 by agent 2 through agent 1; rock B detected by
/// agent 1 at 3, evaluated by agent 3 at 30 (another agent than its detector) and delivered
/// by agent 3 itself at 31. By hand: detection -> evaluation 7 and 27 (median 7, p90 27),
/// evaluation -> delivery 8 and 1 (median 1, p90 8), one direct and one relayed delivery,
/// hops 2 (agent 1, and agent 2 is not the evaluator) and 0: mean 1.
#[test]
fn known_latencies_and_relays_from_hand_built_events() {
    use proto::EventKind::{Delivery, Detection, Evaluation};
    use redrock_schemas::RunWriter;
    let dir = tmp();
    let path = dir.path().join("hand.mcap");
    let size = 200;
    let (a, b) = ((40u32, 10u32), (150u32, 160u32));
    let mut w = RunWriter::create(&path).unwrap();
    let mut run = common::valid_run_info(4, 100);
    run.world_size_voxels = size;
    run.record_level = proto::RecordLevel::Events as i32;
    run.config_toml = "[agents]\ncomm_range_voxels = 100.0\n".to_owned();
    w.write_run(&run).unwrap();
    let mut cells = vec![a.0 + a.1 * size, b.0 + b.1 * size];
    cells.sort_unstable();
    w.write_world(&proto::World {
        test: true,
        size_voxels: size,
        rock_count: size * size,
        valued_rock_count: 2,
        valued_rock_cells: cells,
        ..Default::default()
    })
    .unwrap();
    let event = |iteration: u32,
                 kind: proto::EventKind,
                 (x, y): (u32, u32),
                 agent: u32,
                 detector: u32,
                 evaluator: u32,
                 relays: Vec<u32>| proto::Event {
        test: true,
        iteration,
        kind: kind as i32,
        agent,
        rock_x_voxels: x,
        rock_y_voxels: y,
        rock_value: 1,
        detector,
        evaluator,
        relays,
        ..Default::default()
    };
    for e in [
        event(3, Detection, b, 1, 1, 1, vec![]),
        event(5, Detection, a, 0, 0, 0, vec![]),
        event(12, Evaluation, a, 0, 0, 0, vec![]),
        event(20, Delivery, a, 2, 0, 0, vec![1]),
        event(30, Evaluation, b, 3, 1, 3, vec![]),
        event(31, Delivery, b, 3, 1, 3, vec![]),
    ] {
        w.write_event(u64::from(e.iteration), &e).unwrap();
    }
    w.write_epoch(99, &test_epoch(4, 2)).unwrap();
    w.finish().unwrap();
    let v = cycle_json(&path);
    let c = &v[0];
    assert_eq!(c["detection_source"], "detection events");
    let spread = |k: &str| {
        (
            c[k]["n"].clone(),
            c[k]["median"].clone(),
            c[k]["p90"].clone(),
        )
    };
    assert_eq!(
        spread("detection_to_evaluation"),
        (2.into(), 7.into(), 27.into())
    );
    assert_eq!(
        spread("evaluation_to_delivery"),
        (2.into(), 1.into(), 8.into())
    );
    assert_eq!(
        (c["direct"].clone(), c["relayed"].clone()),
        (1.into(), 1.into())
    );
    assert_eq!(c["mean_hops"], 1.0);
    assert_eq!(c["evaluated_by_another"], 1);
    assert_eq!(c["stranded"]["never_delivered"], 0);
}
