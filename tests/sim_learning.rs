//! Evolution can learn at all: in a task small enough for a test and with something to
//! learn, both methods improve the deployed team well past the random team (drawn from the
//! random initial population before any selection) and past generation 0's team (the
//! fittest fifth of the random population), on ten seeds. Without this, "no learning" at
//! the paper's scale could not be told from a broken loop.
//!
//! The task: 10 explorers over a 60 x 60 base with half its rocks valued (1800, never used
//! up in 300 iterations), the lander in the middle and in range of the whole world, a sensor
//! that sees the base from every altitude and misreads some unvalued rocks (the first
//! calibration's sensor: the default reach of 25 voxels leaves a 60-voxel world's explorers,
//! who start at random altitudes, blind for most of a 300-iteration test, and the random team
//! at 11), and the `activities` reading of section 8.2, where detecting, evaluating and
//! communicating are separate choices. Evolution is the default's, burst mutation included. A random, saturated network mostly repeats one action; a good one
//! detects, evaluates what it found and sends the data, which selection has to assemble.
//! (Under the `algorithm` reading a detect commits its detector to evaluate, so a network
//! that only detects is already good and random genotypes do nearly as well as evolved
//! ones: nothing to learn in a small world.)
//!
//! The measure is the mean test RRVG of the last three tested generations (every fifth of
//! 40) on the run's test world, against the same world's random team and generation-0
//! test. Broken on purpose (parents drawn from the whole population instead of the elite,
//! in `evolution::breed`), conventional NE's learned teams fell to 0.44 times the random
//! team and CONE's to 1.6 times it and half its generation 0: both failed.

use crate::common;

use redrock_schemas::{Record, RunReader, TopicSet};

const SETTINGS: [&str; 13] = [
    "model.discovery=activities",
    "detection.max_altitude_voxels=4096",
    "detection.false_positives=true",
    "world.size_voxels=60",
    "agents.explorers=10",
    "world.valued_rocks=1800",
    "world.lander_voxels=[30,30,0]",
    "evolution.population=50",
    "evolution.epochs=5",
    "evolution.epoch_iterations=200",
    "simulation.iterations=300",
    "evolution.generations=40",
    "evolution.test_every=5",
];
const SEEDS: u32 = 10;

/// (the random team's test RRVG, generation 0's, the mean of the last three tested
/// generations'), on the run's test world.
fn learning(path: &std::path::Path) -> (f64, f64, f64) {
    let mut random = None;
    let mut tests = Vec::new();
    for m in RunReader::open(path, TopicSet::ALL).unwrap() {
        if let Record::Generation(g) = m.unwrap().record {
            if let Some(r) = g.random_team_rrvg {
                random = Some(f64::from(r));
            }
            if let Some(t) = g.test_rrvg {
                tests.push(f64::from(t));
            }
        }
    }
    assert_eq!(tests.len(), 9, "generations 0, 4, 9, ..., 39 tested");
    let last: f64 = tests[tests.len() - 3..].iter().sum::<f64>() / 3.0;
    (random.expect("the random team"), tests[0], last)
}

#[test]
fn both_methods_learn_well_past_the_random_team() {
    let dir = common::tmp();
    for method in ["conventional", "cone"] {
        let children: Vec<_> = (1..=SEEDS)
            .map(|seed| {
                let out = dir.path().join(format!("{method}-{seed}.mcap"));
                let mut cmd = common::redrock();
                cmd.args(["sim", "run", "--method", method, "--structure", "0"])
                    .args(["--seed", &seed.to_string(), "--record", "summary"]);
                for s in SETTINGS {
                    cmd.args(["--set", s]);
                }
                let child = cmd
                    .arg("--out")
                    .arg(&out)
                    .stdout(std::process::Stdio::null())
                    .spawn()
                    .unwrap();
                (child, out)
            })
            .collect();
        let results: Vec<(f64, f64, f64)> = children
            .into_iter()
            .map(|(mut child, out)| {
                assert!(child.wait().unwrap().success());
                learning(&out)
            })
            .collect();
        let mean = |k: usize| {
            results.iter().map(|r| [r.0, r.1, r.2][k]).sum::<f64>() / results.len() as f64
        };
        let (random, first, learned) = (mean(0), mean(1), mean(2));
        let above_random = results.iter().filter(|r| r.2 > r.0).count();
        let above_first = results.iter().filter(|r| r.2 > r.1).count();
        let summary = format!(
            "{method}: random team {random:.0}, generation 0 {first:.0}, learned {learned:.0}; \
             above the random team in {above_random} of {SEEDS} seeds, above generation 0 in \
             {above_first}: {results:?}"
        );
        // Measured (burst mutation on, the default): conventional 55 -> 105 -> 518, 10 and 10
        // of 10; CONE 25 -> 98 -> 194, 10 and 9 of 10. With it off (issue 40's check):
        // conventional 55 -> 105 -> 550, CONE 25 -> 98 -> 163.
        assert!(
            learned >= 2.0 * random && above_random >= 8,
            "not well past the random team: {summary}"
        );
        assert!(
            learned >= 1.4 * first && above_first >= 7,
            "no learning after the first selection: {summary}"
        );
    }
}
