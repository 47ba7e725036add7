//! Tests of the simulator's mechanics. Expected values are computed here from first
//! principles (brute-force lattice searches, hand-placed agents and rocks), not by calling
//! the code under test twice.

use super::flight::lattice_step;
use super::*;
use crate::heuristic::Heuristic;
use crate::rng::rng_for;
use crate::world::{EVALUATED, VALUED};

mod flight_tests;
mod sensing_tests;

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
    let sim = Simulation::new(cfg, 5, seed, 0, 0, cfg.heuristic_fov_voxels());
    let h = Heuristic::new(cfg, &g.assign(cfg.agents.explorers));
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
