//! Tests of the simulator's mechanics. Expected values are computed here from first
//! principles (brute-force lattice searches, hand-placed agents and rocks), not by calling
//! the code under test twice.

use super::flight::lattice_step;
use super::*;
use crate::heuristic::Heuristic;
use crate::rng::rng_for;
use crate::world::{EVALUATED, VALUED};

#[test]
fn activities_index_the_schema_counts() {
    use redrock_schemas::roles::activity;
    // AgentStats::iterations is read by `redrock_schemas::roles` in this order.
    assert_eq!(Activity::Detect as usize, activity::DETECT);
    assert_eq!(Activity::Evaluate as usize, activity::EVALUATE);
    assert_eq!(Activity::Move as usize, activity::MOVE);
    assert_eq!(Activity::Communicate as usize, activity::COMMUNICATE);
    assert_eq!(Activity::Recharge as usize, activity::RECHARGE);
    assert_eq!(Activity::Idle as usize, activity::IDLE);
}

fn heuristic_sim(cfg: &Config, group: &str, seed: u64) -> (Simulation, Heuristic) {
    let g = crate::groups::group_type(group).unwrap();
    let sim = Simulation::new(cfg, 5, seed, 0, 0, cfg.heuristic.fov_voxels);
    let h = Heuristic::new(&cfg.heuristic, &g.assign(cfg.agents.explorers));
    (sim, h)
}

fn config(discovery: &str) -> Config {
    let mut cfg = Config::uncalibrated();
    cfg.set(&format!("model.discovery={discovery}")).unwrap();
    cfg
}

/// Always chooses the same activity; records the forced iterations it is told about.
struct Always {
    activity: Activity,
    forced: Vec<(u32, Activity)>,
}

impl Always {
    fn new(activity: Activity) -> Self {
        Self {
            activity,
            forced: Vec::new(),
        }
    }
}

impl Controller for Always {
    fn decide(&mut self, _agent: u32, _obs: &Observation<'_>, _rng: &mut SimRng) -> Decision {
        Decision {
            activity: self.activity,
            fov_index: None,
        }
    }
    fn forced(&mut self, agent: u32, activity: Activity) {
        self.forced.push((agent, activity));
    }
}

fn place(sim: &mut Simulation, i: u32, p: [u16; 3]) {
    let old = sim.pos[i as usize];
    sim.occupancy.remove(old);
    sim.occupancy.add(p);
    sim.pos[i as usize] = p;
    sim.carry[i as usize] = [0.0; 3];
    sim.grid.place(i, p);
}

fn pending(cell: u32, detector: u32, evaluator: u32) -> Pending {
    Pending {
        cell,
        detector,
        evaluator,
        relays: smallvec::SmallVec::new(),
        forwarded: false,
    }
}

/// A small world with `n` explorers, certain detection (PODS 1, so no false positives)
/// and no valued rocks until a test sets them.
fn hand_made(discovery: &str, n: u32) -> Simulation {
    hand_made_with(discovery, n, |_| {})
}

/// [`hand_made`] with more settings.
fn hand_made_with(discovery: &str, n: u32, settings: impl FnOnce(&mut Config)) -> Simulation {
    let mut cfg = config(discovery);
    settings(&mut cfg);
    cfg.agents.explorers = n;
    cfg.detection.pods = [1.0; 4];
    let mut sim = Simulation::new(&cfg, 0, 1, 0, 0, 9);
    for cell in 0..sim.world.rocks().len() as u32 {
        sim.world.set_flags(cell, 0);
    }
    sim.set_record_events(true);
    sim
}

#[test]
fn energy_ledger_adds_up() {
    for discovery in ["algorithm", "activities"] {
        for mode in ["chain", "evaluator", "group"] {
            let mut cfg = config(discovery);
            cfg.set(&format!("credit.mode={mode}")).unwrap();
            let (mut sim, mut h) = heuristic_sim(&cfg, "Q", 3);
            sim.run(&mut h, 2500);
            let mut received = 0.0;
            let mut auto = 0;
            for (k, s) in sim.stats().iter().enumerate() {
                let active: u32 = s.iterations[..5].iter().sum();
                // Every non-idle iteration costs the action, and each automatic send of
                // evaluation data one more use of the communication actuator.
                let uses = f64::from(active + s.auto_communications);
                assert!((s.energy_spent_units - uses * 0.5).abs() < 1e-9);
                let expect = 1000.0 - s.energy_spent_units + s.energy_received_units;
                assert!(
                    (sim.energies()[k] - expect).abs() < 1e-6,
                    "{discovery} {mode} agent {k}"
                );
                assert_eq!(s.iterations.iter().sum::<u32>(), 2500);
                assert_eq!(s.fov_iterations.iter().sum::<u32>(), active);
                assert!(s.iterations_evaluate_committed <= s.iterations[1]);
                received += s.energy_received_units;
                auto += s.auto_communications;
            }
            assert!((received - sim.lander_energy_given()).abs() < 1e-6);
            assert!(sim.lander_energy_given() <= 100_000.0 + 1e-9);
            assert_eq!(auto > 0, discovery == "algorithm", "{discovery}");
        }
    }
}

#[test]
fn credit_modes_distribute_as_defined() {
    for discovery in ["algorithm", "activities"] {
        let total = |mode: &str| {
            let mut cfg = config(discovery);
            cfg.set(&format!("credit.mode={mode}")).unwrap();
            let (mut sim, mut h) = heuristic_sim(&cfg, "Q", 11);
            sim.run(&mut h, 1500);
            let credit: f64 = sim.stats().iter().map(|s| s.credit).sum();
            let evaluated: u32 = sim.stats().iter().map(|s| s.rocks_evaluated).sum();
            (credit, sim.rrvg(), evaluated)
        };
        let (c, rrvg, _) = total("chain");
        assert!(rrvg > 0);
        assert!(
            (c - f64::from(rrvg)).abs() < 1e-6,
            "chain: credit {c} = rrvg {rrvg}"
        );
        let (c, _, evaluated) = total("evaluator");
        assert!((c - f64::from(evaluated)).abs() < 1e-9);
        let (c, rrvg, _) = total("group");
        assert!((c - 100.0 * f64::from(rrvg)).abs() < 1e-6);
    }
}

#[test]
fn delivery_by_relay_and_directly() {
    let mut sim = hand_made("activities", 3);
    // Agent 0 far from the lander with data; agent 1 between; agent 2 far away.
    place(&mut sim, 0, [199, 199, 100]);
    place(&mut sim, 1, [150, 150, 50]);
    place(&mut sim, 2, [0, 0, 199]);
    let cell = 7 + 3 * 200;
    sim.world.set_flags(cell, VALUED | EVALUATED);
    sim.store_pending(0, pending(cell, 2, 0), true);
    sim.communicate(0);
    assert_eq!(sim.rrvg(), 0, "lander out of range of agent 0");
    assert_eq!(
        sim.pending[1].len(),
        1,
        "agent 1 in range received the data"
    );
    assert!(sim.pending[2].is_empty(), "agent 2 out of range");
    sim.communicate(1);
    assert_eq!(sim.rrvg(), 1, "agent 1 is within 100 of the lander");
    let deliveries: Vec<_> = sim
        .drain_events()
        .filter(|e| e.kind == EventKind::Delivery)
        .collect();
    assert_eq!(deliveries.len(), 1);
    assert_eq!(
        (
            deliveries[0].agent,
            deliveries[0].evaluator,
            deliveries[0].detector
        ),
        (1, 0, 2)
    );
    assert!(deliveries[0].relays.is_empty());
    // Chain credit: detector 2, evaluator 0, deliverer 1 each a third.
    for a in 0..3 {
        assert!((sim.stats()[a].credit - 1.0 / 3.0).abs() < 1e-12);
    }
    // Delivering again (agent 0 later reaching the lander) adds nothing.
    place(&mut sim, 0, [100, 100, 50]);
    sim.communicate(0);
    assert_eq!(sim.rrvg(), 1);
}

#[test]
fn algorithm_sends_evaluation_data_before_the_chosen_action() {
    for discovery in ["algorithm", "activities"] {
        let mut sim = hand_made(discovery, 3);
        // Agent 0 out of the lander's range, agent 1 within range of both, agent 2 far.
        place(&mut sim, 0, [199, 199, 100]);
        place(&mut sim, 1, [150, 150, 50]);
        place(&mut sim, 2, [0, 0, 199]);
        let cell = 7 + 3 * 200;
        sim.world.set_flags(cell, VALUED | EVALUATED);
        sim.store_pending(0, pending(cell, 0, 0), true);
        // Everyone only ever chooses to explore.
        let mut c = Always::new(Activity::Move);
        sim.step(&mut c);
        sim.step(&mut c);
        if discovery == "activities" {
            assert_eq!(
                sim.rrvg(),
                0,
                "activities: data waits for a chosen Communicate"
            );
            assert!(sim.pending[1].is_empty());
            assert!(sim.stats().iter().all(|s| s.auto_communications == 0));
            continue;
        }
        // Iteration 0: agent 0 relays to agent 1 (whenever in the order agent 1 acts, it
        // holds the data by iteration 1's top), iteration 1: agent 1 delivers.
        assert_eq!(
            sim.rrvg(),
            1,
            "relayed, then delivered at the top of an iteration"
        );
        let d: Vec<_> = sim
            .drain_events()
            .filter(|e| e.kind == EventKind::Delivery)
            .collect();
        assert_eq!((d[0].agent, d[0].evaluator), (1, 0));
        assert_eq!(sim.stats()[0].auto_communications, 1, "sent once");
        assert_eq!(sim.stats()[1].auto_communications, 1);
        assert_eq!(sim.stats()[2].auto_communications, 0);
        // The iterations were still the chosen activity, and the sends cost extra.
        assert_eq!(sim.stats()[0].iterations[Activity::Move as usize], 2);
        assert!((sim.stats()[0].energy_spent_units - 1.5).abs() < 1e-12);
        assert!(c.forced.is_empty());
    }
}

#[test]
fn a_committing_detection_flies_to_the_closest_rock_and_evaluates_it() {
    let mut sim = hand_made("algorithm", 1);
    place(&mut sim, 0, [50, 50, 10]);
    // Three valued rocks in the 3 x 3 view: (49, 49) and (51, 51) at plane distance
    // sqrt(2), (51, 50) at 1, the closest.
    let cell = |x: u32, y: u32| x + 200 * y;
    for c in [cell(49, 49), cell(51, 50), cell(51, 51)] {
        sim.world.set_flags(c, VALUED);
    }
    let mut c = Always::new(Activity::Detect);
    sim.step(&mut c);
    assert_eq!(sim.activities()[0], Activity::Detect);
    assert_eq!(sim.commit_cell[0], cell(51, 50));
    assert_eq!(sim.stats()[0].rocks_detected, 3);
    assert!(sim.targets.contains(0, cell(49, 49)) && sim.targets.contains(0, cell(51, 51)));
    assert!(!sim.targets.contains(0, cell(51, 50)), "not also a target");
    // The flight: the controller keeps choosing Detect, but the iterations are forced
    // evaluate, each at most 3 voxels, until the rock's voxel (51, 50, 0) is reached.
    let goal = [51u16, 50, 0];
    let mut forced = 0;
    while sim.commit_cell[0] != NO_COMMIT {
        let before = sim.positions()[0];
        sim.step(&mut c);
        forced += 1;
        assert_eq!(sim.activities()[0], Activity::Evaluate);
        let step = dist2(before, sim.positions()[0]);
        assert!(step <= 9.0, "{before:?} -> {:?}", sim.positions()[0]);
        assert!(forced < 10);
    }
    assert_eq!(sim.positions()[0], goal);
    // Distance sqrt(1 + 0 + 100) ~ 10.05: four iterations at 3 voxels at the most.
    assert_eq!(forced, 4);
    assert_eq!(sim.stats()[0].iterations_evaluate_committed, forced);
    assert_eq!(
        sim.stats()[0].iterations[Activity::Evaluate as usize],
        forced
    );
    assert_eq!(c.forced, vec![(0, Activity::Evaluate); forced as usize]);
    assert_ne!(sim.world.flags(cell(51, 50)) & EVALUATED, 0);
    assert_eq!(sim.pending[0].len(), 1, "evaluation data kept for delivery");
    // The lander (100, 100, 0) is 70 voxels away: the next iteration sends the data first.
    sim.step(&mut c);
    assert_eq!(sim.rrvg(), 1);
    assert_eq!(sim.stats()[0].auto_communications, 1);
    assert_eq!(sim.activities()[0], Activity::Detect, "and detects again");
}

#[test]
fn activities_reading_keeps_a_detection_a_one_iteration_activity() {
    let mut sim = hand_made("activities", 1);
    place(&mut sim, 0, [50, 50, 10]);
    let rock = 51 + 200 * 50;
    sim.world.set_flags(rock, VALUED);
    let mut c = Always::new(Activity::Detect);
    for _ in 0..3 {
        sim.step(&mut c);
        assert_eq!(sim.activities()[0], Activity::Detect);
    }
    assert_eq!(sim.positions()[0], [50, 50, 10], "no flight");
    assert!(sim.targets.contains(0, rock));
    assert_eq!(sim.stats()[0].rocks_detected, 1);
    assert!(c.forced.is_empty());
}

#[test]
fn commitments_end_with_news_of_the_rock_or_a_recharge() {
    let mut sim = hand_made("algorithm", 2);
    place(&mut sim, 0, [50, 50, 100]);
    place(&mut sim, 1, [60, 60, 100]);
    let rock = 50 + 200 * 50;
    sim.world.set_flags(rock, VALUED);
    let mut c = Always::new(Activity::Move);
    // A fresh sensor sample per detect, as `act` ensures.
    let detect = |sim: &mut Simulation| {
        sim.view_of = u32::MAX;
        sim.detect(0);
    };
    detect(&mut sim);
    assert_eq!(sim.commit_cell[0], rock);
    // Someone else's evaluation data about the rock reaches agent 0: it is taken.
    sim.world.insert_flags(rock, EVALUATED);
    sim.store_pending(1, pending(rock, 1, 1), true);
    sim.communicate(1);
    assert_eq!(sim.commit_cell[0], NO_COMMIT);
    // A new commitment, then energy runs low: the rock is kept as a known target.
    let other = 51 + 200 * 50;
    sim.world.set_flags(other, VALUED);
    detect(&mut sim);
    assert_eq!(sim.commit_cell[0], other);
    sim.energy[0] = 499.0;
    sim.step(&mut c);
    assert_eq!(sim.activities()[0], Activity::Recharge);
    assert_eq!(sim.commit_cell[0], NO_COMMIT);
    assert!(sim.targets.contains(0, other));
}

#[test]
fn full_evaluation_memories_drop_and_count_what_they_cannot_keep() {
    let mut sim = hand_made("activities", 2);
    let cap = sim.p.mem_evals as u32;
    for k in 0..cap {
        sim.store_pending(1, pending(k, 0, 0), true);
    }
    // A full receiver drops the new item, and the loss is counted.
    sim.receive_data(0, 1, &pending(1000, 0, 0));
    assert_eq!(sim.evaluations_lost(), 1);
    assert_eq!(sim.pending[1].len(), cap as usize);
    assert!(sim.pending[1].iter().all(|d| d.cell != 1000));
    // A full evaluator keeps its new data and drops its oldest: counted too.
    sim.store_pending(1, pending(1001, 1, 1), true);
    assert_eq!(sim.evaluations_lost(), 2);
    assert_eq!(sim.pending[1][0].cell, 1);
    assert_eq!(sim.pending[1].last().map(|d| d.cell), Some(1001));
}

/// Evicting an item already forwarded: the flat cells shift with the items and the unsent
/// count follows (the cfg(test) checks in comm.rs compare every change with the items).
#[test]
fn evicting_a_forwarded_item_keeps_the_flat_cells_and_the_unsent_count() {
    let mut sim = hand_made("algorithm", 2);
    place(&mut sim, 0, [50, 50, 40]);
    place(&mut sim, 1, [52, 50, 40]);
    let cap = sim.p.mem_evals as u32;
    for k in 0..cap {
        sim.store_pending(1, pending(k, 0, 1), true);
    }
    sim.relay_data(1);
    assert!(!sim.has_unsent_data(1), "all forwarded to agent 0");
    assert_eq!(sim.pending[0].len(), cap as usize);
    sim.store_pending(1, pending(5000, 0, 1), true);
    assert!(sim.has_unsent_data(1), "the new item is unsent");
    assert_eq!(sim.pending_unsent[1], 1);
    assert!(!sim.holds_pending(1, 0), "the oldest is gone");
    for cell in (1..cap).chain([5000]) {
        assert!(sim.holds_pending(1, cell), "{cell}");
    }
    sim.assert_pending_in_step(0);
    sim.assert_pending_in_step(1);
}

#[test]
fn voxel_capacity_is_respected() {
    for discovery in ["algorithm", "activities"] {
        let mut cfg = config(discovery);
        cfg.world.size_voxels = 8;
        cfg.world.valued_rocks = 10;
        cfg.world.lander_voxels = [4, 4, 0];
        cfg.agents.explorers = 400;
        let (mut sim, mut h) = heuristic_sim(&cfg, "H", 2);
        for _ in 0..200 {
            sim.step(&mut h);
            let mut counts = std::collections::HashMap::new();
            for (k, p) in sim.positions().iter().enumerate() {
                if *p != sim.lander()
                    && matches!(sim.statuses()[k], Status::Active | Status::Returning)
                {
                    *counts.entry(*p).or_insert(0) += 1;
                }
            }
            assert!(counts.values().all(|&c| c <= 4));
        }
    }
}

/// Every integer point of the ball of radius `r`.
fn ball(r: f64) -> Vec<[i32; 3]> {
    let k = r.floor() as i32;
    let mut out = Vec::new();
    for x in -k..=k {
        for y in -k..=k {
            for z in -k..=k {
                if f64::from(x * x + y * y + z * z) <= r * r + 1e-9 {
                    out.push([x, y, z]);
                }
            }
        }
    }
    out
}

fn d2f(a: [f64; 3], s: [i32; 3]) -> f64 {
    (0..3).map(|k| (a[k] - f64::from(s[k])).powi(2)).sum()
}

#[test]
fn lattice_steps_are_the_nearest_points_of_the_ball() {
    let mut rng = rng_for(7, 0, 0, 0);
    for r in [1.0, 2.5, 3.0, 4.0] {
        let all = ball(r);
        if (r - 3.0).abs() < 1e-9 {
            assert_eq!(all.len(), 123, "lattice points of the radius-3 ball");
        }
        for _ in 0..20_000 {
            use rand::RngExt;
            let want = [0; 3].map(|_: u8| rng.random_range(-1.6 * r..1.6 * r));
            // Bounds as near a wall: sometimes cut one axis.
            let mut lo = [-100; 3];
            let mut hi = [100; 3];
            if rng.random_bool(0.3) {
                let a = rng.random_range(0..3usize);
                lo[a] = -rng.random_range(0..2);
                hi[a] = rng.random_range(0..3);
            }
            let s = lattice_step(want, r, lo, hi);
            let ok = |p: &[i32; 3]| (0..3).all(|a| lo[a] <= p[a] && p[a] <= hi[a]);
            assert!(all.contains(&s) && ok(&s), "{s:?} outside");
            let best = all
                .iter()
                .filter(|p| ok(p))
                .map(|&p| d2f(want, p))
                .fold(f64::INFINITY, f64::min);
            assert!(
                (d2f(want, s) - best).abs() < 1e-9,
                "r {r} want {want:?}: {s:?} at {} but {best}",
                d2f(want, s)
            );
        }
    }
}

/// The fastest average progress along `h` of steps from the ball (its support function).
fn lattice_speed(h: [f64; 3]) -> f64 {
    ball(3.0)
        .iter()
        .map(|s| (0..3).map(|k| f64::from(s[k]) * h[k]).sum::<f64>())
        .fold(f64::MIN, f64::max)
}

/// One explorer alone in the middle of a large world: no walls or crowding in reach.
fn lone_explorer(discovery: &str) -> Simulation {
    let mut cfg = config(discovery);
    cfg.agents.explorers = 1;
    cfg.world.size_voxels = 1024;
    cfg.world.valued_rocks = 0;
    cfg.world.lander_voxels = [0, 0, 0];
    cfg.agents.battery_units = 1e9;
    let mut sim = Simulation::new(&cfg, 0, 1, 0, 0, 9);
    place(&mut sim, 0, [512, 512, 512]);
    sim
}

#[test]
fn exploring_flight_follows_its_heading() {
    let mut rng = rng_for(11, 0, 0, 0);
    let mut sim = lone_explorer("algorithm");
    let n = 100;
    let trials = 400;
    let mut ratio_sum = 0.0;
    for trial in 0..trials {
        let h = flight::random_heading(&mut rng);
        place(&mut sim, 0, [512, 512, 512]);
        sim.heading[0] = h;
        let start = sim.positions()[0];
        for k in 1..=n {
            let before = sim.positions()[0];
            sim.explore(0);
            let p = sim.positions()[0];
            assert!(dist2(before, p) <= 9.0 + 1e-9, "step {before:?} -> {p:?}");
            // Distance of the voxel from the line through the start along the heading.
            let d = [0, 1, 2].map(|a| f64::from(p[a]) - f64::from(start[a]));
            let along: f64 = (0..3).map(|a| d[a] * h[a]).sum();
            let off2: f64 = (0..3).map(|a| (d[a] - along * h[a]).powi(2)).sum();
            assert!(
                off2.sqrt() <= 2.0,
                "trial {trial} heading {h:?}: {:.2} voxels off the line after {k} moves",
                off2.sqrt()
            );
            if k == n {
                // Nearly as fast as the lattice allows in that direction, never faster than
                // the 3-voxel limit: displacement ~ N x speed x heading.
                let best = lattice_speed(h) * f64::from(n);
                assert!(
                    along >= 0.85 * best && along <= 3.0 * f64::from(n) + 2.0,
                    "trial {trial} heading {h:?}: {along:.1} along, lattice best {best:.1}"
                );
                ratio_sum += along / best;
            }
        }
    }
    let mean = ratio_sum / f64::from(trials);
    assert!(mean > 0.94, "mean speed {mean:.3} of the lattice's best");
}

#[test]
fn an_axis_heading_moves_three_voxels_a_step() {
    let mut sim = lone_explorer("algorithm");
    sim.heading[0] = [0.0, 1.0, 0.0];
    for _ in 0..50 {
        sim.explore(0);
    }
    assert_eq!(
        sim.positions()[0],
        [512, 662, 512],
        "N x 3 x heading exactly"
    );
}

#[test]
fn goal_flights_go_straight_and_land_on_the_goal() {
    use rand::RngExt;
    let mut rng = rng_for(12, 0, 0, 0);
    let mut sim = lone_explorer("algorithm");
    let mut old_total = 0u32;
    let mut new_total = 0u32;
    for trial in 0..300 {
        let start = [0; 3].map(|_: u8| rng.random_range(300..700u16));
        let goal = [0; 3].map(|_: u8| rng.random_range(300..700u16));
        place(&mut sim, 0, start);
        let len = dist2(start, goal).sqrt();
        let u = [0, 1, 2].map(|a| (f64::from(goal[a]) - f64::from(start[a])) / len);
        let mut k = 0;
        while !sim.fly_to(0, goal) {
            k += 1;
            let p = sim.positions()[0];
            let d = [0, 1, 2].map(|a| f64::from(p[a]) - f64::from(start[a]));
            let along: f64 = (0..3).map(|a| d[a] * u[a]).sum();
            let off2: f64 = (0..3).map(|a| (d[a] - along * u[a]).powi(2)).sum();
            assert!(off2.sqrt() <= 2.0, "trial {trial}: {:.2} off", off2.sqrt());
            assert!(k < 1000);
        }
        assert_eq!(sim.positions()[0], goal);
        let iterations = k + 1;
        // No faster than 3 a step, and within 15% of the lattice's best speed.
        let floor = (len / 3.0).ceil() as u32;
        let bound = (len / (0.85 * lattice_speed(u))).ceil() as u32 + 1;
        assert!(
            (floor..=bound).contains(&iterations),
            "trial {trial}: {iterations} iterations for {len:.1} voxels ({floor}..={bound})"
        );
        new_total += iterations;
        old_total += old_flight_iterations(start, goal);
    }
    // The old rule (round the step, truncate it if that is too long) is markedly slower.
    assert!(
        f64::from(new_total) < 0.9 * f64::from(old_total),
        "{new_total} vs {old_total}"
    );
}

/// Iterations the rule before free-heading flight took: round `goal - here` scaled to 3,
/// truncate it when the rounded step is longer than 3.
fn old_flight_iterations(start: [u16; 3], goal: [u16; 3]) -> u32 {
    let mut p = start.map(i32::from);
    let g = goal.map(i32::from);
    let mut k = 0;
    while p != g {
        let d = [0, 1, 2].map(|a| f64::from(g[a] - p[a]));
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let scale = (3.0 / len).min(1.0);
        let r = d.map(|c| (c * scale).round() as i32);
        let s = if r.iter().map(|c| c * c).sum::<i32>() <= 9 {
            r
        } else {
            d.map(|c| (c * scale).trunc() as i32)
        };
        p = [0, 1, 2].map(|a| p[a] + s[a]);
        k += 1;
    }
    k
}

#[test]
fn exploring_reflects_at_the_walls_and_stays_inside() {
    // By hand: from x = 197 heading +x, the true path reaches 200, mirrored at the wall
    // plane x = 199 to 198; the heading turns to -x and the next move is a full 3.
    let cfg = config("algorithm");
    let (mut sim, _) = heuristic_sim(&cfg, "Q", 4);
    place(&mut sim, 0, [197, 100, 100]);
    sim.heading[0] = [1.0, 0.0, 0.0];
    sim.explore(0);
    assert_eq!(sim.positions()[0], [198, 100, 100]);
    assert!((sim.headings()[0][0] + 1.0).abs() < 1e-12);
    sim.explore(0);
    assert_eq!(sim.positions()[0], [195, 100, 100]);
    // Everyone, for 1200 voxels of flight: inside the world, steps of at most 3.
    for _ in 0..400 {
        for i in 0..sim.agent_count() as u32 {
            let before = sim.positions()[i as usize];
            sim.explore(i);
            let p = sim.positions()[i as usize];
            assert!(p.iter().all(|&c| c < 200), "{p:?}");
            assert!(dist2(before, p) <= 9.0 + 1e-9);
        }
    }
}

/// Upper-tail p-value of Pearson's chi-square statistic of `observed` against `expected`
/// counts, with `lost_dof` degrees of freedom lost besides the total.
fn chi_square_p(observed: &[f64], expected: &[f64], lost_dof: usize) -> f64 {
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    assert_eq!(observed.len(), expected.len());
    assert!(expected.iter().all(|&e| e >= 5.0), "{expected:?}");
    let stat: f64 = observed
        .iter()
        .zip(expected)
        .map(|(o, e)| (o - e) * (o - e) / e)
        .sum();
    let dof = (observed.len() - 1 - lost_dof) as f64;
    1.0 - ChiSquared::new(dof).unwrap().cdf(stat)
}

/// `counts[k]` of a sample against the pmf `pmf(k)`, with the cells of small expectation
/// pooled into their neighbours (the tail into the last kept cell).
fn chi_square_pmf(counts: &[u64], pmf: impl Fn(usize) -> f64) -> f64 {
    let n = counts.iter().sum::<u64>() as f64;
    let (mut obs, mut exp) = (vec![0.0], vec![0.0]);
    for (k, &c) in counts.iter().enumerate() {
        if *exp.last().unwrap() >= 5.0 {
            obs.push(0.0);
            exp.push(0.0);
        }
        *obs.last_mut().unwrap() += c as f64;
        *exp.last_mut().unwrap() += n * pmf(k);
    }
    // Whatever the listed cells miss (the far tail) joins the last one.
    let missing = n - exp.iter().sum::<f64>();
    *exp.last_mut().unwrap() += missing.max(0.0);
    if *exp.last().unwrap() < 5.0 && exp.len() > 1 {
        let (o, e) = (obs.pop().unwrap(), exp.pop().unwrap());
        *obs.last_mut().unwrap() += o;
        *exp.last_mut().unwrap() += e;
    }
    chi_square_p(&obs, &exp, 0)
}

fn binomial_pmf(n: usize, q: f64, k: usize) -> f64 {
    if k > n {
        return 0.0;
    }
    let ln_choose = (1..=k)
        .map(|j| libm::log((n - k + j) as f64 / j as f64))
        .sum::<f64>();
    libm::exp(ln_choose + k as f64 * libm::log(q) + (n - k) as f64 * libm::log(1.0 - q))
}

/// The gaps between misclassifications follow the geometric law of their probability.
#[test]
fn flip_gaps_are_geometric() {
    for q in [0.31, 0.21, 0.11, 0.01, 0.5] {
        for seed in 0..3 {
            let mut rng = rng_for(seed, 0, 0, 7);
            let ln_keep = Some(libm::log1p(-q));
            let mut counts = vec![0u64; 4000];
            for _ in 0..100_000 {
                let g = sensing::flip_gap(&mut rng, ln_keep) as usize;
                counts[g.min(3999)] += 1;
            }
            let p = chi_square_pmf(&counts, |k| (1.0 - q).powi(k as i32) * q);
            assert!(p > 1e-4, "q {q}, seed {seed}: chi-square p {p}");
        }
    }
    // No misclassification at all, and one at every cell.
    let mut rng = rng_for(0, 0, 0, 7);
    assert!(sensing::flip_gap(&mut rng, None) > 1 << 60);
    assert_eq!(sensing::flip_gap(&mut rng, Some(f64::NEG_INFINITY)), 0);
}

/// The sensor seen from outside: one explorer hovering over a hand-made patch of valued and
/// worthless rocks, one already evaluated. Per view the misclassified cells (valued ones not
/// seen, worthless ones seen) must be Binomial(cells, 1 - PODS) for each FOV, two
/// consecutive views of one FOV Binomial(2 cells, 1 - PODS) (the gap carried from view to
/// view must not correlate them), each cell misclassified at the same rate, and the
/// histogram must match the old sampler's (one u32 draw per cell) by a two-sample test.
#[test]
fn sensor_misclassifies_binomially_per_view_and_cell() {
    let mut cfg = Config::uncalibrated();
    cfg.agents.explorers = 1;
    cfg.detection.false_positives = true;
    cfg.detection.pods = [0.69, 0.79, 0.89, 0.9];
    let mut sim = Simulation::new(&cfg, 0, 1, 0, 0, 49);
    let size = sim.p.size as usize;
    place(&mut sim, 0, [100, 100, 40]);
    let patch = |half: usize| -> Vec<usize> {
        let mut cells = Vec::new();
        for y in 100 - half..=100 + half {
            for x in 100 - half..=100 + half {
                cells.push(x + y * size);
            }
        }
        cells
    };
    let mut pattern = rng_for(9, 0, 0, 9);
    for &c in &patch(3) {
        let flags = if rand::RngExt::random_bool(&mut pattern, 0.4) {
            VALUED
        } else {
            0
        };
        sim.world.set_flags(c as u32, flags);
    }
    // Evaluated rocks are not classified: never seen, no trial.
    sim.world
        .set_flags((101 + 100 * size) as u32, VALUED | EVALUATED);
    let flips = |sim: &Simulation, half: usize| -> Vec<bool> {
        patch(half)
            .iter()
            .enumerate()
            .filter(|(_, c)| sim.world.rocks()[**c] & EVALUATED == 0)
            .map(|(k, c)| {
                let seen_valued = sim.view_valued().contains(&(k as u8));
                (sim.world.rocks()[*c] & VALUED != 0) != seen_valued
            })
            .collect()
    };
    let views = 40_000;
    // FOV 49 and 9 interleaved, so each keeps its own gap across the other's views.
    let mut per_view = [vec![0u64; 50], vec![0u64; 50]];
    let mut pairs = vec![0u64; 100];
    let mut per_cell = vec![0u64; 48];
    let mut last49 = None;
    for v in 0..views {
        let fov = if v % 3 == 2 { 1 } else { 3 };
        sim.fov[0] = fov as u8;
        sim.sample_view(0);
        let f = flips(&sim, [0, 1, 2, 3][fov]);
        let k = f.iter().filter(|&&b| b).count();
        per_view[usize::from(fov == 3)][k] += 1;
        if fov == 3 {
            assert_eq!(f.len(), 48);
            for (c, &b) in f.iter().enumerate() {
                per_cell[c] += u64::from(b);
            }
            match last49.take() {
                Some(prev) => pairs[prev + k] += 1,
                None => last49 = Some(k),
            }
        }
    }
    let q49 = 1.0 - 0.9;
    let q9 = 1.0 - 0.79;
    let p = chi_square_pmf(&per_view[1], |k| binomial_pmf(48, q49, k));
    assert!(p > 1e-4, "FOV 49 per view: p {p}, {:?}", &per_view[1][..15]);
    let p = chi_square_pmf(&per_view[0], |k| binomial_pmf(8, q9, k));
    assert!(p > 1e-4, "FOV 9 per view: p {p}, {:?}", &per_view[0][..10]);
    let p = chi_square_pmf(&pairs, |k| binomial_pmf(96, q49, k));
    assert!(p > 1e-4, "FOV 49 view pairs: p {p}, {:?}", &pairs[..20]);
    let n49 = per_view[1].iter().sum::<u64>() as f64;
    let stat: f64 = per_cell
        .iter()
        .map(|&o| (o as f64 - n49 * q49).powi(2) / (n49 * q49 * (1.0 - q49)))
        .sum();
    let p = {
        use statrs::distribution::{ChiSquared, ContinuousCDF};
        1.0 - ChiSquared::new(48.0).unwrap().cdf(stat)
    };
    assert!(p > 1e-4, "per cell: p {p}, {per_cell:?}");

    // The old sampler: one uniform u32 per classified cell, misclassified at or above
    // PODS * 2^32.
    let threshold = (0.9f64 * 4_294_967_296.0).round() as u64;
    let mut rng = rng_for(3, 0, 0, 3);
    let mut old = vec![0u64; 50];
    for _ in 0..per_view[1].iter().sum::<u64>() {
        let k = (0..48)
            .filter(|_| u64::from(rand::Rng::next_u32(&mut rng)) >= threshold)
            .count();
        old[k] += 1;
    }
    // Two-sample chi-square on the cells both samples fill.
    let keep: Vec<usize> = (0..50).filter(|&k| old[k] + per_view[1][k] >= 20).collect();
    let (na, nb) = (
        keep.iter().map(|&k| old[k]).sum::<u64>() as f64,
        keep.iter().map(|&k| per_view[1][k]).sum::<u64>() as f64,
    );
    let stat: f64 = keep
        .iter()
        .map(|&k| {
            let (a, b) = (old[k] as f64, per_view[1][k] as f64);
            let e_a = (a + b) * na / (na + nb);
            let e_b = (a + b) * nb / (na + nb);
            (a - e_a).powi(2) / e_a + (b - e_b).powi(2) / e_b
        })
        .sum();
    let p = {
        use statrs::distribution::{ChiSquared, ContinuousCDF};
        1.0 - ChiSquared::new((keep.len() - 1) as f64).unwrap().cdf(stat)
    };
    assert!(
        p > 1e-4,
        "old vs new sampler: p {p}\nold {old:?}\nnew {:?}",
        per_view[1]
    );
}

/// The sensor cell by cell, as the model reads (docs/model.md): every cell of the k x k
/// patch in row-major order, off-world cells skipped, each classified (not evaluated) cell
/// one trial, misclassified when the gap reaches 0. The reference for `sample_view`'s
/// clipping and patch masks; it draws gaps with the same `flip_gap`, whose law
/// `flip_gaps_are_geometric` tests.
fn naive_view(
    sim: &Simulation,
    i: usize,
    rng: &mut crate::rng::SimRng,
) -> (Vec<u8>, Vec<u32>, u64) {
    let [x, y, _] = sim.pos[i].map(i32::from);
    let fov = sim.fov[i] as usize;
    let half = [0, 1, 2, 3][fov];
    let width = 2 * half + 1;
    let size = i32::from(sim.p.size);
    let ln_keep = sim.p.ln_keep[fov];
    let mut gap = sim.flip_gap[i][fov];
    if gap == sensing::GAP_UNDRAWN {
        gap = sensing::flip_gap(rng, ln_keep);
    }
    let (mut valued, mut cells) = (Vec::new(), Vec::new());
    for (row, yy) in (y - half..=y + half).enumerate() {
        for (col, xx) in (x - half..=x + half).enumerate() {
            if xx < 0 || yy < 0 || xx >= size || yy >= size {
                continue;
            }
            let cell = (xx + yy * size) as u32;
            let f = sim.world.flags(cell);
            if f & EVALUATED != 0 {
                continue;
            }
            let misclassified = gap == 0;
            gap = if misclassified {
                sensing::flip_gap(rng, ln_keep)
            } else {
                gap - 1
            };
            let seen = if f & VALUED != 0 {
                !misclassified
            } else {
                sim.p.false_positives && misclassified
            };
            if seen {
                valued.push((row * width as usize + col) as u8);
                cells.push(cell);
            }
        }
    }
    (valued, cells, gap)
}

/// `sample_view` against the cell-by-cell sensor, bit for bit (views, cells, the gap left
/// for the next view and the random stream after it): corners, edges and the interior,
/// every FOV, PODS 0 (every cell misclassified), 0.5, 0.9 and 1 with and without false
/// positives, and a different PODS per FOV, evaluated rocks about, thousands of consecutive
/// views so that gaps carry across views and FOVs.
#[test]
fn sensor_matches_the_cell_by_cell_reading() {
    use rand::{Rng, RngExt};
    let mut checked = 0;
    let (mut missed, mut false_seen) = (0, 0);
    let cases = [
        ([0.5; 4], true),
        ([0.9; 4], false),
        ([0.9; 4], true),
        ([1.0; 4], true),
        ([0.0; 4], true),
        ([0.0; 4], false),
        ([0.99, 0.79, 0.6, 0.5], false),
    ];
    for (pods, false_positives) in cases {
        let mut cfg = Config::uncalibrated();
        cfg.agents.explorers = 1;
        cfg.detection.pods = pods;
        cfg.detection.false_positives = false_positives;
        let mut sim = Simulation::new(&cfg, 8, 2, 0, 0, 49);
        let size = u32::from(sim.p.size);
        let mut rng = rng_for(21, 0, 0, 0);
        // Evaluate a tenth of the rocks, valued or not.
        for _ in 0..size * size / 10 {
            let cell = rng.random_range(0..size * size);
            sim.world.insert_flags(cell, EVALUATED);
        }
        let spots = [0, 1, 2, 3, 100, 196, 197, 198, 199];
        for view in 0..4000 {
            let p = [
                spots[rng.random_range(0..9)],
                spots[rng.random_range(0..9)],
                40,
            ];
            place(&mut sim, 0, p);
            sim.fov[0] = rng.random_range(0..4u8);
            let mut want_rng = sim.rngs[0].clone();
            let (valued, cells, gap) = naive_view(&sim, 0, &mut want_rng);
            sim.sample_view(0);
            let fov = sim.fov[0] as usize;
            assert_eq!(sim.view_valued(), valued, "view {view} at {p:?}, fov {fov}");
            // The controller may change the FOV between the sample and the detection.
            sim.fov[0] = (sim.fov[0] + 1) % 4;
            let mut seen = Vec::new();
            sim.scan(0, &mut seen);
            let seen_cells: Vec<u32> = seen.iter().map(|t| t.cell).collect();
            assert_eq!(seen_cells, cells);
            assert!(
                seen.iter()
                    .all(|t| t.cell == (t.x + t.y * size as i32) as u32)
            );
            assert!(seen.iter().all(|t| t.detector == 0 && !t.shared));
            assert_eq!(sim.flip_gap[0][fov], gap);
            assert_eq!(sim.rngs[0].clone().next_u64(), want_rng.next_u64());
            // Both kinds of flip happen: valued rocks missed, unvalued ones seen valued.
            let half = [0i32, 1, 2, 3][fov];
            for yy in i32::from(p[1]) - half..=i32::from(p[1]) + half {
                for xx in i32::from(p[0]) - half..=i32::from(p[0]) + half {
                    if (0..size as i32).contains(&xx) && (0..size as i32).contains(&yy) {
                        let c = (xx + yy * size as i32) as u32;
                        let f = sim.world.flags(c);
                        missed += usize::from(f == VALUED && !cells.contains(&c));
                        false_seen += usize::from(f & VALUED == 0 && cells.contains(&c));
                    }
                }
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 28_000);
    assert!(
        missed > 100 && false_seen > 100,
        "{missed} missed, {false_seen} false"
    );
}

/// The chunk table of the sensor: every 7-bit mask lists its set bits, ascending, and
/// counts them.
#[test]
fn chunk_table_lists_the_set_bits() {
    for mask in 0..128usize {
        let entry = super::sensing::chunk_bits_entry(mask);
        let want: Vec<u64> = (0..7).filter(|k| mask >> k & 1 == 1).collect();
        assert_eq!(
            entry >> 56,
            u64::from(mask.count_ones()),
            "count of {mask:#b}"
        );
        for (j, &k) in want.iter().enumerate() {
            assert_eq!(entry >> (8 * j) & 0xff, k, "bit {j} of {mask:#b}");
        }
    }
}

/// `round_to_int` is `f64::round` (halves away from zero) on random values, on every half
/// and integer of the step range and the doubles either side of them, and on the edges.
#[test]
fn round_to_int_is_std_round() {
    use rand::RngExt;
    let mut values = vec![0.0, -0.0, f64::MIN_POSITIVE, -f64::MIN_POSITIVE, 0.5, -0.5];
    for k in -4000..=4000 {
        let half = f64::from(k) / 2.0;
        let mut below = half;
        let mut above = half;
        for _ in 0..3 {
            below = below.next_down();
            above = above.next_up();
            values.extend([below, above]);
        }
        values.push(half);
    }
    let mut rng = rng_for(23, 0, 0, 0);
    values.extend((0..200_000).map(|_| rng.random_range(-3000.0..3000.0)));
    for x in values {
        #[allow(clippy::cast_possible_truncation, reason = "the reference")]
        let want = x.round() as i32;
        assert_eq!(flight::round_to_int(x), want, "{x:e}");
    }
}

/// Ties between lattice points (a `want` of halves and integers, where distances are exact)
/// go to the zero step if it is among the nearest, else to the first of the nearest in x-,
/// then y-, then z-major order: checked against the whole ball.
#[test]
#[allow(clippy::float_cmp, reason = "exact dyadic distances")]
fn lattice_step_ties_follow_the_documented_order() {
    use rand::RngExt;
    let mut rng = rng_for(24, 0, 0, 0);
    let all = ball(3.0);
    let mut ties = 0;
    for _ in 0..20_000 {
        let want = [0; 3].map(|_: u8| f64::from(rng.random_range(-10..=10)) / 2.0);
        let s = lattice_step(want, 3.0, [-100; 3], [100; 3]);
        let best = all
            .iter()
            .map(|&p| d2f(want, p))
            .fold(f64::INFINITY, f64::min);
        let mut nearest: Vec<[i32; 3]> = all
            .iter()
            .copied()
            .filter(|&p| d2f(want, p) == best)
            .collect();
        nearest.sort_unstable();
        ties += usize::from(nearest.len() > 1);
        let expected = if nearest.contains(&[0, 0, 0]) {
            [0, 0, 0]
        } else {
            nearest[0]
        };
        assert_eq!(s, expected, "want {want:?}, nearest {nearest:?}");
    }
    assert!(ties > 5000, "only {ties} ties drawn");
}

/// Equally close rocks: the detector commits to the first in the sensor's row-major scan
/// (lowest y, then lowest x), whichever of the four around it are valued.
#[test]
fn a_detection_breaks_ties_in_scan_order() {
    let cell = |x: u32, y: u32| x + 200 * y;
    // The four rocks at plane distance 1 from (50, 50), in scan order.
    let around = [cell(50, 49), cell(49, 50), cell(51, 50), cell(50, 51)];
    for subset in 1..16u32 {
        let mut sim = hand_made("algorithm", 1);
        place(&mut sim, 0, [50, 50, 10]);
        let valued: Vec<u32> = (0..4)
            .filter(|k| subset >> k & 1 == 1)
            .map(|k| around[k as usize])
            .collect();
        for &c in &valued {
            sim.world.set_flags(c, VALUED);
        }
        sim.step(&mut Always::new(Activity::Detect));
        assert_eq!(sim.commit_cell[0], valued[0], "valued {valued:?}");
        for &c in &valued[1..] {
            assert!(sim.targets.contains(0, c), "{c} a target");
        }
    }
}

/// The recharge rules of section 6.2 on hand-placed explorers, one iteration each, the
/// expected energies worked out by hand: every action costs 0.5; an explorer below 500
/// flies to the lander and receives 100 x the credit earned since its last recharge,
/// limited by what the lander's battery holds; still below 500 after that, it docks for
/// good; one whose energy reaches 0 is depleted where it is.
#[test]
fn recharge_rewards_credit_docks_and_depletes() {
    let mut sim = hand_made("activities", 4);
    place(&mut sim, 0, [100, 100, 1]); // one voxel above the lander
    place(&mut sim, 1, [100, 101, 1]);
    place(&mut sim, 2, [10, 10, 150]); // far from it
    place(&mut sim, 3, [50, 50, 50]);
    sim.energy[0] = 499.0;
    sim.credit_since_recharge[0] = 2.0;
    sim.energy[1] = 450.0;
    sim.credit_since_recharge[1] = 0.3;
    sim.energy[2] = 0.4;
    sim.credit_since_recharge[2] = 7.0;
    sim.step(&mut Always::new(Activity::Move));
    // 0: 499 - 0.5 + 100 x 2 = 698.5, active again.
    assert!(
        (sim.energies()[0] - 698.5).abs() < 1e-9,
        "{}",
        sim.energies()[0]
    );
    assert_eq!(sim.status[0], Status::Active);
    assert!(
        sim.credit_since_recharge[0].abs() < 1e-12,
        "the credit is spent"
    );
    // 1: 450 - 0.5 + 30 = 479.5 < 500: docked for good.
    assert!(
        (sim.energies()[1] - 479.5).abs() < 1e-9,
        "{}",
        sim.energies()[1]
    );
    assert_eq!(sim.status[1], Status::Docked);
    // 2: 0.4 - 0.5 < 0 on its way home: depleted, at 0, far from the lander, its credit
    // never paid.
    assert!(sim.energies()[2].abs() < 1e-12);
    assert_eq!(sim.status[2], Status::Depleted);
    // 3: above the threshold, it explored.
    assert!((sim.energies()[3] - 999.5).abs() < 1e-9);
    assert_eq!(sim.status[3], Status::Active);
    assert!((sim.lander_energy_given() - 230.0).abs() < 1e-9);
    let events: Vec<_> = sim
        .drain_events()
        .map(|e| (e.kind, e.agent, e.energy_reward_units))
        .collect();
    assert!(
        events.contains(&(EventKind::Recharge, 0, 200.0)),
        "{events:?}"
    );
    assert!(
        events.contains(&(EventKind::Recharge, 1, 30.0)),
        "{events:?}"
    );
    assert!(
        events.iter().any(|e| e.0 == EventKind::Docked && e.1 == 1),
        "{events:?}"
    );
    assert!(
        events
            .iter()
            .any(|e| e.0 == EventKind::Depleted && e.1 == 2),
        "{events:?}"
    );
    // Docked and depleted explorers spend nothing afterwards.
    sim.step(&mut Always::new(Activity::Move));
    assert!((sim.energies()[1] - 479.5).abs() < 1e-9);
    assert!(sim.energies()[2].abs() < 1e-12);

    // The lander's battery limits the reward: 50 left, 500 earned.
    let mut sim = hand_made("activities", 1);
    place(&mut sim, 0, [100, 100, 1]);
    sim.energy[0] = 480.0;
    sim.credit_since_recharge[0] = 5.0;
    sim.lander_battery = 50.0;
    sim.step(&mut Always::new(Activity::Move));
    assert!(
        (sim.energies()[0] - 529.5).abs() < 1e-9,
        "{}",
        sim.energies()[0]
    );
    assert!(sim.lander_battery.abs() < 1e-12);
    assert_eq!(sim.status[0], Status::Active);
}

/// `agents.relay_targets`: a target is broadcast by the explorer that detected it to those
/// in range (0 to 1 here); only with `true` does a receiver broadcast it on (1 to 2, out of
/// 0's range).
#[test]
fn received_targets_are_relayed_only_when_asked() {
    for relay in [false, true] {
        let mut sim = hand_made_with("activities", 3, |cfg| cfg.agents.relay_targets = relay);
        assert!(
            (80.0..160.0).contains(&sim.p.range),
            "the placement assumes a range of 80 to 160"
        );
        place(&mut sim, 0, [10, 100, 100]);
        place(&mut sim, 1, [90, 100, 100]);
        place(&mut sim, 2, [170, 100, 100]);
        let (x, y) = (12u32, 30u32);
        let cell = x + y * 200;
        let own = Target {
            cell,
            x: x as i32,
            y: y as i32,
            detector: 0,
            shared: false,
        };
        assert!(sim.targets.learn(0, own, 10, 100));
        sim.communicate(0);
        assert!(sim.targets.contains(1, cell), "1 is 80 voxels from 0");
        assert!(!sim.targets.contains(2, cell), "2 is 160 voxels from 0");
        sim.communicate(1);
        assert_eq!(
            sim.targets.contains(2, cell),
            relay,
            "relay_targets = {relay}: 1 broadcasts the received target on"
        );
    }
}
