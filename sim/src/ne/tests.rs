//! Tests of neuro-evolution: selection, mutation, the deployed team and determinism, on
//! populations and runs built here with known answers.

use super::*;

fn smoke(method: NeMethod) -> NeRun {
    let mut config = Config::default();
    config.evolution.generations = 3;
    config.evolution.epochs = 10;
    config.evolution.epoch_iterations = 60;
    config.simulation.iterations = 100;
    NeRun {
        config,
        method,
        structure: 5,
        seed: 9,
        record: RecordLevel::Summary,
        frame_stride: 1,
        frame_generations: None,
    }
}

#[test]
fn every_cone_neuron_is_tested_each_lifetime() {
    let run = smoke(NeMethod::Cone);
    let pop = Population::random(NeMethod::Cone, &run.config, 1);
    let m = run.config.evolution.population as usize;
    let mut seen = vec![0u32; 100 * m];
    for epoch in 0..run.config.evolution.epochs {
        let (_, used) = run.lifetime_team(&pop, 0, epoch);
        for (a, u) in used.iter().enumerate() {
            // One neuron per slot, from that slot's portion.
            for (k, &p) in u.iter().enumerate() {
                assert_eq!(p / run.slot_size(), k, "neuron in its fixed slot");
                seen[a * m + p] += 1;
            }
        }
    }
    assert!(
        seen.iter().all(|&c| c == 1),
        "10 epochs of 10-neuron portions test each neuron exactly once"
    );
}

#[test]
fn conventional_teams_test_every_genotype_equally_for_any_population() {
    for (population, epochs) in [(100, 10), (30, 10), (200, 2), (150, 3)] {
        let mut run = smoke(NeMethod::Conventional);
        run.config.evolution.population = population;
        run.config.evolution.epochs = epochs;
        let pop = Population::random(NeMethod::Conventional, &run.config, 1);
        let mut tests = vec![0u32; population as usize];
        for epoch in 0..epochs {
            let (team, used) = run.lifetime_team(&pop, 0, epoch);
            assert_eq!((team.len(), used.len()), (100, 100));
            for u in used {
                tests[u[0]] += 1;
            }
        }
        // 100 controllers per epoch spread over the population: each genotype is
        // tested floor or ceil of epochs x 100 / population times.
        let share = f64::from(epochs * 100) / f64::from(population);
        let (lo, hi) = (share.floor() as u32, share.ceil() as u32);
        assert!(
            tests.iter().all(|&t| (lo..=hi).contains(&t)),
            "population {population}, {epochs} epochs: {tests:?}"
        );
        assert_eq!(tests.iter().sum::<u32>(), epochs * 100);
    }
}

/// Runs `run` to `out` and returns its last checkpoint.
fn last_checkpoint(run: &NeRun, out: &Path) -> proto::Checkpoint {
    run.execute(out, None, &mut |_, _| {}).unwrap();
    let reader = redrock_schemas::RunReader::open(out, redrock_schemas::TopicSet::ALL).unwrap();
    reader
        .filter_map(|m| match m.unwrap().record {
            redrock_schemas::Record::Checkpoint(c) => Some(c),
            _ => None,
        })
        .last()
        .unwrap()
}

/// Genes as bits, for set membership.
fn bits(genes: &[f32]) -> Vec<u32> {
    genes.iter().map(|g| g.to_bits()).collect()
}

/// A random CONE population and a fitness of `(step j) mod slot` for the neuron at place
/// j of every slot portion (a permutation of 0..slot when `step` is coprime to it).
fn cone_with_portion_fitness(cfg: &Config, seed: u64, step: usize) -> (Population, Vec<f64>) {
    let pop = Population::random(NeMethod::Cone, cfg, seed);
    let Population::Cone(subpops) = &pop else {
        panic!("a CONE population")
    };
    let m = subpops[0].len();
    let slot = m / HIDDEN;
    let fitness = (0..subpops.len() * m)
        .map(|k| ((k % slot * step) % slot) as f64)
        .collect();
    (pop, fitness)
}

/// `deploy_from = "elite"`: every deployed controller (conventional) or neuron (CONE)
/// is one of the fittest fifth (`elite_fraction` 0.2) of its population or slot portion.
/// The fitness is a permutation known here, so the fittest are known without the code
/// under test.
#[test]
fn the_elite_team_is_drawn_from_the_fittest_fifth() {
    let cfg = Config::default();
    let e = &cfg.evolution;
    assert_eq!((e.elite_fraction, e.deploy_from), (0.2, DeployFrom::Elite));
    let ops = Operators::new(e);
    let mut mutate = |c: &mut Neuron, rng: &mut SimRng| {
        ops.mutate(c, rng);
    };
    let (mut evo, mut deploy) = (rng_for(5, 0, 0, 1), rng_for(5, 0, 0, 2));

    // Conventional: 100 genomes, fitness (37 g) mod 100 (37 is coprime to 100), so the
    // fittest fifth are those of fitness 80..100.
    let pop = Population::random(NeMethod::Conventional, &cfg, 7);
    let Population::Conventional(genomes) = &pop else {
        panic!("a conventional population")
    };
    let p = genomes.len();
    let fitness: Vec<f64> = (0..p).map(|g| ((g * 37) % p) as f64).collect();
    let fittest: std::collections::HashSet<Vec<u32>> = (0..p)
        .filter(|&g| fitness[g] >= 80.0)
        .map(|g| bits(genomes[g].as_flattened()))
        .collect();
    assert_eq!(fittest.len(), 20);
    let generation = pop.next_generation(
        &fitness,
        e,
        100,
        &[expressed_inputs(&[0; 4], 1)],
        &mut mutate,
        (&mut evo, &mut deploy),
    );
    assert_eq!(generation.team.len(), 100);
    let drawn: std::collections::HashSet<Vec<u32>> =
        generation.team.iter().map(|t| bits(&t.weights)).collect();
    assert!(
        drawn.is_subset(&fittest),
        "a controller from outside the fittest fifth"
    );
    assert!(
        drawn.len() > 10,
        "drawn from the whole elite: {}",
        drawn.len()
    );

    // CONE: each agent's 100 neurons in 10 slot portions of 10; within a portion the
    // fitness is (3 j) mod 10, so its fittest fifth are the two of fitness 8 and 9.
    let (pop, fitness) = cone_with_portion_fitness(&cfg, 7, 3);
    let Population::Cone(subpops) = &pop else {
        panic!("a CONE population")
    };
    let (m, slot) = (subpops[0].len(), subpops[0].len() / HIDDEN);
    let expressed = vec![expressed_inputs(&[0; 4], 1); subpops.len()];
    let generation = pop.next_generation(
        &fitness,
        e,
        100,
        &expressed,
        &mut mutate,
        (&mut evo, &mut deploy),
    );
    for (i, t) in generation.team.iter().enumerate() {
        for k in 0..HIDDEN {
            let neuron = bits(&t.weights[k * GENES..(k + 1) * GENES]);
            let fit: Vec<Vec<u32>> = (0..slot)
                .filter(|&j| fitness[i * m + k * slot + j] >= 8.0)
                .map(|j| bits(&subpops[i][k * slot + j]))
                .collect();
            assert_eq!(fit.len(), 2);
            assert!(
                fit.contains(&neuron),
                "agent {i}, slot {k}: a neuron from outside its portion's fittest fifth"
            );
        }
    }
}

/// `evolution.cone_elitism`: each slot portion's fittest fifth pass unchanged into the
/// next generation's portion; without it no parent survives (the children are crossed
/// and mutated).
#[test]
fn cone_elitism_keeps_each_portions_fittest() {
    for elitism in [true, false] {
        let mut cfg = Config::default();
        cfg.evolution.cone_elitism = elitism;
        let ops = Operators::new(&cfg.evolution);
        // Within each portion fitness (7 j) mod 10 = 0, 7, 4, 1, 8, 5, 2, 9, 6, 3: the
        // fittest two are j = 7 (9) and j = 4 (8).
        let (pop, fitness) = cone_with_portion_fitness(&cfg, 11, 7);
        let Population::Cone(subpops) = &pop else {
            panic!("a CONE population")
        };
        let (m, slot) = (subpops[0].len(), subpops[0].len() / HIDDEN);
        let generation = pop.next_generation(
            &fitness,
            &cfg.evolution,
            100,
            &vec![expressed_inputs(&[0; 4], 1); subpops.len()],
            &mut |c, rng| {
                ops.mutate(c, rng);
            },
            (&mut rng_for(3, 0, 0, 1), &mut rng_for(3, 0, 0, 2)),
        );
        let Population::Cone(next) = &generation.next else {
            panic!("a CONE population")
        };
        let mut kept = 0;
        for (old, new) in subpops.iter().zip(next) {
            assert_eq!(new.len(), m);
            for k in 0..HIDDEN {
                let portion: Vec<Vec<u32>> = new[k * slot..(k + 1) * slot]
                    .iter()
                    .map(|n| bits(n))
                    .collect();
                for j in [7, 4] {
                    kept += usize::from(portion.contains(&bits(&old[k * slot + j])));
                }
            }
        }
        let portions = subpops.len() * HIDDEN;
        if elitism {
            assert_eq!(kept, 2 * portions, "every portion keeps its fittest two");
        } else {
            assert!(kept * 20 < portions, "{kept} parents kept without elitism");
        }
    }
}

#[test]
fn deployed_teams_come_from_the_elite_or_the_offspring() {
    let dir = tempfile::tempdir().unwrap();
    for method in [NeMethod::Conventional, NeMethod::Cone] {
        for deploy_from in [DeployFrom::Elite, DeployFrom::Offspring] {
            let mut run = smoke(method);
            run.config.evolution.generations = 1;
            run.config.evolution.deploy_from = deploy_from;
            let c = last_checkpoint(&run, &dir.path().join("run.mcap"));
            // The checkpoint holds the next generation (the offspring) and the team
            // deployed after breeding: count the team's neurons found among them.
            let offspring: std::collections::HashSet<Vec<u32>> = c
                .genes
                .chunks(GENES)
                .map(|n| n.iter().map(|g| g.to_bits()).collect())
                .collect();
            let team: Vec<Vec<u32>> = c
                .team_genes
                .chunks(GENES)
                .map(|n| n.iter().map(|g| g.to_bits()).collect())
                .collect();
            assert_eq!(team.len(), 100 * HIDDEN);
            let found = team.iter().filter(|n| offspring.contains(*n)).count();
            match deploy_from {
                DeployFrom::Offspring => assert_eq!(found, team.len(), "{method:?}"),
                // Parents reappear unchanged only as the rare child that crossover and
                // mutation left equal to one of them.
                DeployFrom::Elite => {
                    assert!(
                        found * 5 < team.len(),
                        "{method:?}: {found} of {}",
                        team.len()
                    );
                }
            }
        }
    }
}

#[test]
fn fitness_sharing_gives_each_neuron_credit_over_slots() {
    let cfg = Config::default();
    let pop = Population::random(NeMethod::Cone, &cfg, 1);
    let m = 100;
    let mut sum = vec![0.0; 100 * m];
    let mut count = vec![0; 100 * m];
    // Agent 0 used neurons 0, 10, ..., 90 in two epochs, earning 2.0 and 4.0 credit.
    let mut used = vec![vec![0usize; HIDDEN]; 100];
    used[0] = (0..HIDDEN).map(|k| k * 10).collect();
    for credit in [2.0, 4.0] {
        let mut credits = vec![0.0; 100];
        credits[0] = credit;
        accumulate_fitness(&pop, m, &used, &credits, &mut sum, &mut count);
    }
    for k in 0..HIDDEN {
        let i = k * 10;
        assert_eq!(count[i], 2);
        assert!(
            (sum[i] / f64::from(count[i]) - 0.3).abs() < 1e-12,
            "mean of 0.2 and 0.4"
        );
    }
    // Conventional: the whole credit goes to the controller genotype.
    let conv = Population::random(NeMethod::Conventional, &cfg, 1);
    let mut sum = vec![0.0; m];
    let mut count = vec![0; m];
    let used: Vec<Vec<usize>> = (0..100).map(|a| vec![99 - a]).collect();
    let credits: Vec<f64> = (0..100).map(f64::from).collect();
    accumulate_fitness(&conv, m, &used, &credits, &mut sum, &mut count);
    assert!((sum[99] - 0.0).abs() < 1e-12 && (sum[0] - 99.0).abs() < 1e-12);
    assert!(count.iter().all(|&c| c == 1));
}

#[test]
fn role_counts_follow_the_majority_rule() {
    let s = AgentStats {
        iterations: [51, 49, 0, 0, 0, 10],
        ..AgentStats::default()
    };
    let t = AgentStats {
        iterations: [50, 50, 0, 0, 0, 0],
        ..AgentStats::default()
    };
    let idle = AgentStats {
        iterations: [0, 0, 0, 0, 0, 100],
        ..AgentStats::default()
    };
    // Exactly 50% is not a majority.
    assert_eq!(role_counts(&[s, t, idle]), [1, 0, 0, 1, 1]);
}
