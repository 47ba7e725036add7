//! The model's physical invariants, checked from recorded files only, as an outside reader
//! of `/frames`, `/events` and `/epochs` would: step lengths, free-heading exploration,
//! energy, voxel capacity, contact evaluation, and what distinguishes the two readings of
//! the section 8.2 discovery algorithm (`model.discovery`).

use crate::common;

use std::collections::HashMap;

use common::{s, sim, sim_with, tmp};
use redrock_schemas::{Record, RunReader, TopicSet, proto};

/// What an outside reader gets from one heuristic run's file.
struct Log {
    frames: Vec<proto::Frame>,
    events: Vec<proto::Event>,
    epoch: proto::EpochSummary,
    world: proto::World,
}

fn read(path: &std::path::Path) -> Log {
    let mut frames = Vec::new();
    let mut events = Vec::new();
    let mut epoch = None;
    let mut world = None;
    for m in RunReader::open(path, TopicSet::ALL).unwrap() {
        match m.unwrap().record {
            Record::Frame(f) => frames.push(f),
            Record::Event(e) => events.push(e),
            Record::Epoch(e) => epoch = Some(e),
            Record::World(w) => world = Some(w),
            _ => {}
        }
    }
    Log {
        frames,
        events,
        epoch: epoch.expect("/epochs"),
        world: world.expect("/world"),
    }
}

fn record(dir: &std::path::Path, group: &str, seed: u32, discovery: &str) -> Log {
    let words =
        format!("--group {group} --structure 7 --seed {seed} --set model.discovery={discovery}");
    // FOV 9 and the rest of the settings these readings were compared under.
    let extra = ["--config", common::UNCALIBRATED];
    read(&common::record(
        dir,
        &format!("{group}-{seed}-{discovery}"),
        &words,
        &extra,
    ))
}

const MOVE: i32 = proto::Activity::Move as i32;
const DETECT: i32 = proto::Activity::Detect as i32;
const EVALUATE: i32 = proto::Activity::Evaluate as i32;
const COMMUNICATE: i32 = proto::Activity::Communicate as i32;
const IDLE: i32 = proto::Activity::Idle as i32;

fn position(f: &proto::Frame, a: usize) -> [i64; 3] {
    [f.x_voxels[a], f.y_voxels[a], f.z_voxels[a]].map(i64::from)
}

/// Every step is at most 3 voxels; no voxel but the lander's holds more than 4 agents.
fn check_steps_and_capacity(log: &Log) {
    let lander = [
        log.world.lander_x_voxels,
        log.world.lander_y_voxels,
        log.world.lander_z_voxels,
    ]
    .map(i64::from);
    for w in log.frames.windows(2) {
        let mut occupied: HashMap<[i64; 3], u32> = HashMap::new();
        for a in 0..w[1].x_voxels.len() {
            let (p, q) = (position(&w[0], a), position(&w[1], a));
            let d2: i64 = (0..3).map(|k| (q[k] - p[k]).pow(2)).sum();
            assert!(
                d2 <= 9,
                "iteration {}: agent {a} {p:?} -> {q:?}",
                w[1].iteration
            );
            if w[1].activity[a] != IDLE && q != lander {
                *occupied.entry(q).or_default() += 1;
            }
        }
        assert!(
            occupied.values().all(|&c| c <= 4),
            "iteration {}",
            w[1].iteration
        );
    }
}

/// Per agent, the displacements of its Move iterations (frame t minus frame t - 1).
fn move_steps(log: &Log) -> Vec<Vec<[i64; 3]>> {
    let n = log.frames[0].x_voxels.len();
    let mut steps = vec![Vec::new(); n];
    for w in log.frames.windows(2) {
        for (a, s) in steps.iter_mut().enumerate() {
            if w[1].activity[a] == MOVE {
                let (p, q) = (position(&w[0], a), position(&w[1], a));
                s.push([0, 1, 2].map(|k| q[k] - p[k]));
            }
        }
    }
    steps
}

/// Energy, from frames alone: an active iteration costs 0.5, or 1.0 when evaluation data
/// was also sent at its top; a recharge adds the reward of its event. Returns the sends
/// seen per agent.
fn check_energy(log: &Log) -> Vec<u32> {
    let n = log.frames[0].x_voxels.len();
    let mut rewards: HashMap<(u32, u32), i64> = HashMap::new();
    for e in &log.events {
        if e.kind() == proto::EventKind::Recharge {
            let deci = (e.energy_reward_units * 10.0).round() as i64;
            *rewards.entry((e.iteration, e.agent)).or_default() += deci;
        }
    }
    let mut sends = vec![0u32; n];
    for w in log.frames.windows(2) {
        for (a, sent) in sends.iter_mut().enumerate() {
            let before = i64::from(w[0].energy_deciunits[a]);
            let after = i64::from(w[1].energy_deciunits[a]);
            let reward = rewards
                .get(&(w[1].iteration, a as u32))
                .copied()
                .unwrap_or(0);
            let spent = before + reward - after;
            if w[1].activity[a] == IDLE {
                // Docking or depletion happens inside an active iteration; idle costs nothing.
                assert!(spent == 0 || after == 0, "idle agent {a} spent {spent}");
                continue;
            }
            // Rewards (100 per unit of credit, a third under chain credit) are not whole
            // tenths: where one was paid, the rounding of the two frames may differ by one.
            let slack = i64::from(rewards.contains_key(&(w[1].iteration, a as u32)));
            if (spent - 5).abs() <= slack {
                continue;
            }
            if (spent - 10).abs() <= slack {
                *sent += 1;
                continue;
            }
            assert!(
                after == 0,
                "iteration {}: agent {a} spent {spent} deciunits",
                w[1].iteration
            );
        }
    }
    sends
}

/// An evaluation happens with the contact sensor: its agent is at the rock's voxel.
fn check_contact(log: &Log) {
    let at: HashMap<u32, &proto::Frame> = log.frames.iter().map(|f| (f.iteration, f)).collect();
    let mut n = 0;
    for e in &log.events {
        if e.kind() == proto::EventKind::Evaluation {
            let f = at[&e.iteration];
            let a = e.agent as usize;
            assert_eq!(
                position(f, a),
                [i64::from(e.rock_x_voxels), i64::from(e.rock_y_voxels), 0],
                "evaluation at iteration {} by agent {a}",
                e.iteration
            );
            assert_eq!(f.activity[a], EVALUATE);
            n += 1;
        }
    }
    assert!(n > 0, "some rock was evaluated");
}

#[test]
fn flight_energy_capacity_and_contact_hold_in_recorded_frames() {
    let dir = tmp();
    let mut explorers = 0;
    let mut on_a_line = 0;
    let mut in_a_patch = 0;
    for (group, seed, discovery) in [
        ("Q", 1, "algorithm"),
        ("ZA", 2, "algorithm"),
        ("T", 3, "algorithm"),
        ("Q", 1, "activities"),
        ("P", 4, "activities"),
    ] {
        let log = record(dir.path(), group, seed, discovery);
        assert_eq!(log.frames.len(), 2500);
        check_steps_and_capacity(&log);
        check_contact(&log);
        let sends = check_energy(&log);
        // The sends seen in the energy are the ones the summary counts.
        assert_eq!(sends, log.epoch.auto_communications, "{group} {discovery}");
        assert_eq!(sends.iter().sum::<u32>() > 0, discovery == "algorithm");
        // Free-heading exploration: a path of 50 or more exploring moves changes both x
        // and y, and covers ground (no bouncing over one patch of the base).
        for steps in move_steps(&log) {
            if steps.len() < 50 {
                continue;
            }
            explorers += 1;
            let changes = |k: usize| steps.iter().any(|s| s[k] != 0);
            if !changes(0) || !changes(1) {
                on_a_line += 1;
            }
            let horizontal: f64 = steps
                .iter()
                .map(|s| ((s[0] * s[0] + s[1] * s[1]) as f64).sqrt())
                .sum();
            if horizontal < 0.2 * steps.len() as f64 {
                in_a_patch += 1;
            }
        }
    }
    // Under uniform random headings, a path stays on a line only if a heading component
    // is below ~1/150 (about 1.3% of explorers) and over a patch if |h_z| > 0.998 (0.2%).
    assert!(explorers >= 100, "{explorers} explorers with 50 moves");
    assert!(
        on_a_line * 100 <= explorers * 3,
        "{on_a_line} of {explorers} exploring paths never change x or y"
    );
    assert!(
        in_a_patch * 100 <= explorers,
        "{in_a_patch} of {explorers} exploring paths stay over one patch"
    );
}

#[test]
fn the_two_readings_differ_where_the_algorithm_says() {
    let dir = tmp();
    // Detectors (group U: detect 0.6, evaluate 0.1). Under the algorithm a detect that sees
    // a valued-looking rock is followed by forced evaluate iterations; under the split
    // reading the next activity is an independent draw (evaluate with probability 0.1).
    let follows = |log: &Log| {
        let (mut detects, mut then_evaluate) = (0u32, 0u32);
        for w in log.frames.windows(2) {
            for a in 0..w[0].activity.len() {
                if w[0].activity[a] == DETECT && w[1].activity[a] != IDLE {
                    detects += 1;
                    then_evaluate += u32::from(w[1].activity[a] == EVALUATE);
                }
            }
        }
        f64::from(then_evaluate) / f64::from(detects)
    };
    // Deliveries: under the split reading only a chosen Communicate delivers; under the
    // algorithm evaluation data goes out at the top of any active iteration.
    let by_communicate = |log: &Log| {
        let at: HashMap<u32, &proto::Frame> = log.frames.iter().map(|f| (f.iteration, f)).collect();
        let deliveries: Vec<&proto::Event> = log
            .events
            .iter()
            .filter(|e| e.kind() == proto::EventKind::Delivery)
            .collect();
        let communicating = deliveries
            .iter()
            .filter(|e| at[&e.iteration].activity[e.agent as usize] == COMMUNICATE)
            .count();
        (communicating, deliveries.len())
    };
    for seed in [1, 2] {
        let literal = record(dir.path(), "U", seed, "algorithm");
        let split = record(dir.path(), "U", seed, "activities");
        let (fl, fs) = (follows(&literal), follows(&split));
        assert!(
            fl > 0.5,
            "algorithm: {fl:.2} of detects followed by evaluate"
        );
        assert!(
            (fs - 0.1).abs() < 0.03,
            "activities: {fs:.3} (Table 3: 0.1)"
        );
        let (c, n) = by_communicate(&split);
        assert!(
            n > 0 && c == n,
            "activities: {c} of {n} deliveries on a Communicate"
        );
        let (c, n) = by_communicate(&literal);
        assert!(
            n > 0 && c * 2 < n,
            "algorithm: {c} of {n} deliveries on a Communicate"
        );
        // Forced evaluate iterations are counted apart, within the evaluate time.
        let e = &literal.epoch;
        let committed: u32 = e.iterations_evaluate_committed.iter().sum();
        let evaluate: u32 = e.iterations_evaluate.iter().sum();
        assert!(committed > 0 && committed <= evaluate);
        assert!(
            split
                .epoch
                .iterations_evaluate_committed
                .iter()
                .all(|&c| c == 0)
        );
    }
}

/// `agents.heading_change_probability`: with 0 (the default) an exploring explorer keeps its
/// heading, so two consecutive exploring steps away from the walls never turn by more than
/// 60 degrees (the lattice approximates one direction); with 0.5 half the steps draw a new
/// uniform heading, three quarters of which turn by more than 60 degrees (the cosine of
/// the angle to a uniform direction is uniform on [-1, 1]): 0.375 of the pairs. Measured
/// from the frames alone (with 1, 0.753 of 1005 pairs turned, against 0.75).
#[test]
fn heading_changes_only_when_asked() {
    let dir = tmp();
    let turn_share = |p: &str| -> (f64, usize) {
        let out = dir.path().join(format!("heading-{p}.mcap"));
        let set = format!("agents.heading_change_probability={p}");
        let o = sim(&[
            "run",
            "--group",
            "V",
            "--structure",
            "3",
            "--seed",
            "2",
            "--iterations",
            "1000",
            "--record",
            "frames",
            // No committed evaluation flights: more exploring steps in a row.
            "--set",
            "model.discovery=activities",
            "--set",
            &set,
            "--out",
            s(&out),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let log = read(&out);
        let inside = |q: [i64; 3]| q.iter().all(|&c| (4..=195).contains(&c));
        let (mut pairs, mut turns) = (0usize, 0usize);
        for w in log.frames.windows(3) {
            for a in 0..w[0].x_voxels.len() {
                if w[1].activity[a] != MOVE || w[2].activity[a] != MOVE {
                    continue;
                }
                let (p0, p1, p2) = (position(&w[0], a), position(&w[1], a), position(&w[2], a));
                if !(inside(p0) && inside(p1) && inside(p2)) {
                    continue;
                }
                let u = [0, 1, 2].map(|k| (p1[k] - p0[k]) as f64);
                let v = [0, 1, 2].map(|k| (p2[k] - p1[k]) as f64);
                let norm = |x: [f64; 3]| x.iter().map(|c| c * c).sum::<f64>().sqrt();
                if norm(u) < 1.5 || norm(v) < 1.5 {
                    continue; // a step shortened by a full voxel
                }
                let cos = (0..3).map(|k| u[k] * v[k]).sum::<f64>() / (norm(u) * norm(v));
                pairs += 1;
                if cos < 0.5 {
                    turns += 1;
                }
            }
        }
        (turns as f64 / pairs as f64, pairs)
    };
    let (still, n0) = turn_share("0");
    let (wander, n1) = turn_share("0.5");
    assert!(
        n0 > 300 && n1 > 300,
        "enough consecutive exploring steps: {n0}, {n1}"
    );
    assert!(
        still < 0.005,
        "heading kept: {still} of {n0} step pairs turn > 60 degrees"
    );
    assert!(
        (0.3..0.45).contains(&wander),
        "heading redrawn half the time: {wander} of {n1} step pairs turn > 60 degrees"
    );
}

/// `agents.deliver_on_dock`: under the split reading evaluation data leaves an explorer only
/// on a chosen Communicate. With communication removed from the detector type (group U: all
/// detectors), nothing is delivered by default; with the setting on, every delivery happens
/// as its deliverer docks at the lander (a recharge or docked event of the same agent in the
/// same iteration), and some value is gathered. From the events alone.
#[test]
fn deliver_on_dock_is_the_only_route_without_communication() {
    let dir = tmp();
    let run = |on: bool| -> Log {
        let out = dir.path().join(format!("dock-{on}.mcap"));
        let dock = format!("agents.deliver_on_dock={on}");
        let o = sim_with(
            "run --group U --structure 5 --seed 3 --record events --set",
            &[
                "model.discovery=activities",
                "--set",
                "heuristic.detector=[0.6, 0.2, 0.2, 0.0]",
                "--set",
                &dock,
                "--out",
                s(&out),
            ],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        read(&out)
    };
    let kind = |e: &proto::Event| e.kind();
    let off = run(false);
    assert_eq!(off.epoch.rrvg, 0, "no communicate, no delivery");
    assert!(
        !off.events
            .iter()
            .any(|e| kind(e) == proto::EventKind::Delivery)
    );
    let on = run(true);
    let deliveries: Vec<&proto::Event> = on
        .events
        .iter()
        .filter(|e| kind(e) == proto::EventKind::Delivery)
        .collect();
    assert!(
        !deliveries.is_empty() && on.epoch.rrvg > 0,
        "value arrives by docking"
    );
    let docks: std::collections::HashSet<(u32, u32)> = on
        .events
        .iter()
        .filter(|e| {
            matches!(
                kind(e),
                proto::EventKind::Recharge | proto::EventKind::Docked
            )
        })
        .map(|e| (e.agent, e.iteration))
        .collect();
    for d in &deliveries {
        assert!(
            docks.contains(&(d.agent, d.iteration)),
            "delivery by agent {} at iteration {} without docking",
            d.agent,
            d.iteration
        );
    }
}
