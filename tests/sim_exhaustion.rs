//! How far a simulation uses up the valued supply, and the baselines of neuro-evolution,
//! checked from the recorded messages as an outside reader would: each simulation's
//! exhaustion (`/epochs`) against the one recomputed from its `/world` and `/events`, an NE
//! run's last tested generation against its recorded test simulation, the random team and
//! the new `/generations` fields against the epochs they summarise.

use crate::common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use common::{record, tmp};
use redrock_schemas::{Record, RunReader, TopicSet, proto};

type Key = (u32, u32, bool);

/// Everything of one file this test reads, by epoch.
#[derive(Default)]
struct Recorded {
    worlds: BTreeMap<Key, proto::World>,
    events: BTreeMap<Key, Vec<proto::Event>>,
    epochs: Vec<proto::EpochSummary>,
    generations: Vec<proto::GenerationSummary>,
}

fn read(path: &Path) -> Recorded {
    let mut r = Recorded::default();
    for m in RunReader::open(path, TopicSet::ALL).unwrap() {
        match m.unwrap().record {
            Record::World(w) => {
                r.worlds.insert((w.generation, w.epoch, w.test), w);
            }
            Record::Event(e) => r
                .events
                .entry((e.generation, e.epoch, e.test))
                .or_default()
                .push(e),
            Record::Epoch(e) => r.epochs.push(e),
            Record::Generation(g) => r.generations.push(g),
            _ => {}
        }
    }
    r
}

/// (supply, distinct evaluated, distinct delivered, iteration of the evaluation that made
/// the count reach half the supply, rounded up, and 90% of it, rounded up), from the events
/// alone: the evaluation events in file order, each rock counted at its first.
#[allow(
    clippy::manual_div_ceil,
    reason = "the ceilings are written out by hand, not with the simulator's div_ceil"
)]
fn from_events(
    world: &proto::World,
    events: &[proto::Event],
) -> (u32, u32, u32, Option<u32>, Option<u32>) {
    let supply = world.valued_rock_cells.len();
    let cell = |e: &proto::Event| e.rock_x_voxels + e.rock_y_voxels * world.size_voxels;
    let mut evaluated = BTreeSet::new();
    let mut firsts = Vec::new();
    let mut delivered = BTreeSet::new();
    for e in events {
        if e.kind == proto::EventKind::Evaluation as i32 && evaluated.insert(cell(e)) {
            firsts.push(e.iteration);
        }
        if e.kind == proto::EventKind::Delivery as i32 {
            delivered.insert(cell(e));
        }
    }
    // ceil(supply / 2) and ceil(0.9 supply), counted by hand in integers.
    let half = supply / 2 + supply % 2;
    let ninety = (9 * supply + 9) / 10;
    let at = |k: usize| (supply > 0 && firsts.len() >= k).then(|| firsts[k - 1]);
    (
        supply as u32,
        evaluated.len() as u32,
        delivered.len() as u32,
        at(half),
        at(ninety),
    )
}

fn fields(x: &proto::Exhaustion) -> (u32, u32, u32, Option<u32>, Option<u32>) {
    (
        x.valued_rocks,
        x.valued_evaluated,
        x.valued_delivered,
        x.iteration_half_evaluated,
        x.iteration_ninety_evaluated,
    )
}

/// Heuristic runs on three seeds, in a world small enough to be used up (a few hundred
/// valued rocks, FOV 49, the lander in the middle) and at the defaults (never half used):
/// each run's exhaustion is the one its events give, and the thresholds are reached where
/// the supply is small.
#[test]
fn each_simulations_exhaustion_is_what_its_events_show() {
    let dir = tmp();
    let mut reached = 0;
    for seed in 1..=3 {
        for (name, sets) in [("small", &common::USED_UP_WORLD[..]), ("defaults", &[][..])] {
            let words =
                format!("--method heuristic --group U --structure 5 --seed {seed} --record events");
            let path = record(dir.path(), &format!("{name}-{seed}"), &words, sets);
            let r = read(&path);
            let [e] = r.epochs.as_slice() else {
                panic!("one simulation")
            };
            let key = (e.generation, e.epoch, e.test);
            let want = from_events(&r.worlds[&key], &r.events[&key]);
            let got = fields(e.exhaustion.as_ref().expect("exhaustion recorded"));
            assert_eq!(got, want, "{name}, seed {seed}");
            assert_eq!(got.2, e.rrvg, "delivered is the RRVG");
            reached += usize::from(got.4.is_some());
        }
    }
    assert_eq!(
        reached, 3,
        "the small worlds are 90% evaluated, the defaults' are not"
    );
}

/// NE runs of each method on one seed: the last generation's test (the final team on the
/// test world, unrecorded) reports the exhaustion the recorded final test shows in its
/// events; generation 0 alone carries the random team, the same team for conventional NE
/// and random search (one initial population); the action shares are those of the
/// deployed epoch's summary; the gene spread has one value per unit and starts at a
/// uniform population's 20 / sqrt(12); random search's stays there while conventional NE's
/// falls and CONE's within a slot collapses; the repeatability exists where genotypes are
/// tested more than once.
#[test]
fn ne_runs_record_their_tests_baselines_and_population() {
    let dir = tmp();
    let mut random_team = BTreeMap::new();
    let mut spread = BTreeMap::new();
    for method in ["conventional", "cone", "random-search"] {
        let words =
            format!("--method {method} --structure 5 --seed 4 --preset smoke --record events");
        let path = record(dir.path(), method, &words, &[]);
        let r = read(&path);
        let test = r.epochs.iter().find(|e| e.test).expect("a test simulation");
        let key = (test.generation, test.epoch, true);
        let want = from_events(&r.worlds[&key], &r.events[&key]);
        assert_eq!(fields(test.exhaustion.as_ref().unwrap()), want, "{method}");
        let last = r.generations.last().unwrap();
        assert_eq!(
            fields(
                last.test_exhaustion
                    .as_ref()
                    .expect("smoke tests every generation")
            ),
            want,
            "{method}: the last generation's test is the final test"
        );
        assert_eq!(last.test_rrvg, Some(test.rrvg));
        let (first, rest) = r.generations.split_first().unwrap();
        let rt = first
            .random_team_exhaustion
            .as_ref()
            .expect("the random team");
        assert_eq!(first.random_team_rrvg, Some(rt.valued_delivered));
        assert_eq!(rt.valued_rocks, want.0, "{method}: on the test world");
        assert!(rest.iter().all(|g| g.random_team_rrvg.is_none()));
        random_team.insert(method, fields(rt));
        for g in &r.generations {
            let deployed = r
                .epochs
                .iter()
                .find(|e| !e.test && e.generation == g.generation && e.epoch == 10)
                .expect("the deployed epoch");
            let counts: Vec<u64> = [
                &deployed.iterations_detect,
                &deployed.iterations_evaluate,
                &deployed.iterations_move,
                &deployed.iterations_communicate,
                &deployed.iterations_recharge,
                &deployed.iterations_idle,
            ]
            .iter()
            .map(|c| c.iter().map(|&x| u64::from(x)).sum())
            .collect();
            let total: u64 = counts.iter().sum();
            for (share, c) in g.deployed_action_shares.iter().zip(&counts) {
                assert!((share - *c as f64 / total as f64).abs() < 1e-12, "{method}");
            }
            let units = if method == "cone" { 100 } else { 1 };
            assert_eq!(g.gene_spread.len(), units);
            assert_eq!(
                g.slot_gene_spread.len(),
                if method == "cone" { 10 } else { 0 }
            );
        }
        let uniform = 20.0 / 12f64.sqrt();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        assert!(
            (mean(&first.gene_spread) - uniform).abs() < 0.15,
            "{method}: {:?}",
            first.gene_spread
        );
        spread.insert(method, mean(&last.gene_spread));
        if method == "cone" {
            // Two parents per slot portion: the spread within a slot collapses.
            let (a, b) = (mean(&first.slot_gene_spread), mean(&last.slot_gene_spread));
            assert!(b < a / 2.0, "slot spread {a} -> {b}");
        }
        // Smoke: 10 epochs, 100 genotypes tested 10 times each; a CONE neuron once.
        assert_eq!(
            last.fitness_repeatability.is_some(),
            method != "cone",
            "{method}: {:?}",
            last.fitness_repeatability
        );
    }
    assert_eq!(random_team["conventional"], random_team["random-search"]);
    let uniform = 20.0 / 12f64.sqrt();
    assert!(
        (spread["random-search"] - uniform).abs() < 0.15,
        "{spread:?}"
    );
    assert!(
        spread["conventional"] < spread["random-search"] - 0.2,
        "selection narrows: {spread:?}"
    );
}
