//! Tests of neuro-evolution: selection, mutation, the deployed team and determinism, on
//! populations and runs built here with known answers.

use super::records::role_counts;
use super::*;
use crate::evolution::{elite, flatten};
use crate::rng::SimRng;
use crate::sim::AgentStats;
use redrock_schemas::config::{ConeSelection, DeployFrom};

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
    run.execute(out, None, std::num::NonZeroUsize::MIN, &mut |_, _| {})
        .unwrap();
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
                DeployFrom::Elite | DeployFrom::BestController => {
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
    let mut credits = Credits::new(100 * m);
    // Agent 0 used neurons 0, 10, ..., 90 in two epochs, earning 2.0 and 4.0 credit.
    let mut used = vec![vec![0usize; HIDDEN]; 100];
    used[0] = (0..HIDDEN).map(|k| k * 10).collect();
    for credit in [2.0, 4.0] {
        let mut agent = vec![0.0; 100];
        agent[0] = credit;
        credits.accumulate(&pop, m, &used, &agent);
    }
    let fitness = credits.fitness();
    for k in 0..HIDDEN {
        let i = k * 10;
        assert_eq!(credits.count[i], 2);
        assert!((fitness[i] - 0.3).abs() < 1e-12, "mean of 0.2 and 0.4");
        // The first test is odd, the second even.
        assert!((credits.odd[i] - 0.2).abs() < 1e-12 && (credits.even[i] - 0.4).abs() < 1e-12);
    }
    // Conventional: the whole credit goes to the controller genotype.
    let conv = Population::random(NeMethod::Conventional, &cfg, 1);
    let mut credits = Credits::new(m);
    let used: Vec<Vec<usize>> = (0..100).map(|a| vec![99 - a]).collect();
    let agent: Vec<f64> = (0..100).map(f64::from).collect();
    credits.accumulate(&conv, m, &used, &agent);
    assert!(credits.sum[99].abs() < 1e-12 && (credits.sum[0] - 99.0).abs() < 1e-12);
    assert!(credits.count.iter().all(|&c| c == 1));
    assert_eq!(
        credits.repeatability(),
        None,
        "one test each: nothing to correlate"
    );
}

/// The repeatability on hand-computed credits: three genotypes tested three times (odd
/// tests 1 and 3, even test 2), one tested once (left out), and Pearson's r of the means by
/// hand.
#[test]
fn repeatability_correlates_odd_and_even_tests() {
    let cfg = Config::default();
    let conv = Population::random(NeMethod::Conventional, &cfg, 1);
    let mut credits = Credits::new(4);
    // Epoch credits per genotype, test by test.
    let tests: [&[f64]; 4] = [&[1.0, 2.0, 3.0], &[4.0, 4.0, 6.0], &[0.0, 9.0, 2.0], &[7.0]];
    for round in 0..3 {
        let (used, agent): (Vec<Vec<usize>>, Vec<f64>) = tests
            .iter()
            .enumerate()
            .filter_map(|(g, t)| t.get(round).map(|&c| (vec![g], c)))
            .unzip();
        credits.accumulate(&conv, 4, &used, &agent);
    }
    // Odd means (tests 1 and 3): 2, 5, 1; even (test 2): 2, 4, 9. By hand: Sxy = -7,
    // Sxx = 26/3, Syy = 26, r = -7 / sqrt(26/3 * 26) = -0.46632 (scipy.stats.pearsonr
    // gives the same).
    let got = credits
        .repeatability()
        .expect("three genotypes tested twice or more");
    assert!((got - -0.466_32).abs() < 1e-5, "{got}");
}

#[test]
fn spread_is_the_mean_population_sd_per_position() {
    // Two positions: values (0, 2) and (1, 1, ...): sds 1 and 0, mean 0.5.
    let g = vec![vec![0.0f32, 1.0], vec![2.0, 1.0]];
    assert!((spread(&g) - 0.5).abs() < 1e-12);
    assert!(spread(&g[..1]).abs() < 1e-12, "one genotype has no spread");
    // Uniform on [-10, 10] has sd 20 / sqrt(12) = 5.77: a random population's spread.
    let cfg = Config::default();
    let Population::Conventional(genomes) = Population::random(NeMethod::Conventional, &cfg, 3)
    else {
        unreachable!()
    };
    let flat: Vec<Vec<f32>> = genomes.iter().map(|g| flatten(g)).collect();
    let s = spread(&flat);
    assert!((s - 20.0 / 12f64.sqrt()).abs() < 0.1, "{s}");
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

/// `evolution.cone_selection = "subpopulation"`: the fittest fifth of the whole
/// sub-population breeds every slot's children, and the deployed controller takes ten
/// distinct neurons of that fifth. The fitness puts the fittest 20 in slots 8 and 9, so
/// under `slot` selection slot 0's children come from slot 0 and under `subpopulation`
/// from slots 8 and 9 only. Mutation is off, so every gene of a child is a gene of a
/// parent at the same position.
#[test]
fn cone_subpopulation_selection_breeds_from_the_whole_subpopulations_fittest() {
    for scope in [ConeSelection::Slot, ConeSelection::Subpopulation] {
        let mut cfg = Config::default();
        cfg.evolution.cone_selection = scope;
        let pop = Population::random(NeMethod::Cone, &cfg, 5);
        let Population::Cone(subpops) = &pop else {
            panic!("a CONE population")
        };
        let m = subpops[0].len();
        let slot = m / HIDDEN;
        // Neuron j of each sub-population has fitness j: the fittest 20 are 80..100.
        let fitness: Vec<f64> = (0..subpops.len() * m).map(|k| (k % m) as f64).collect();
        let generation = pop.next_generation(
            &fitness,
            &cfg.evolution,
            100,
            &vec![expressed_inputs(&[0; 4], 1); subpops.len()],
            &mut |_, _| {},
            (&mut rng_for(3, 0, 0, 1), &mut rng_for(3, 0, 0, 2)),
        );
        let Population::Cone(next) = &generation.next else {
            panic!("a CONE population")
        };
        for (i, (old, new)) in subpops.iter().zip(next).enumerate() {
            assert_eq!(new.len(), m);
            let parents: Vec<usize> = match scope {
                ConeSelection::Slot => (0..slot).collect(),
                ConeSelection::Subpopulation => (80..100).collect(),
            };
            // Every gene of slot 0's children comes from one of its possible parents.
            for child in &new[..slot] {
                for (g, &gene) in child.iter().enumerate() {
                    assert!(
                        parents
                            .iter()
                            .any(|&p| old[p][g].to_bits() == gene.to_bits()),
                        "{scope:?}, sub-population {i}: gene {g} from outside the parents"
                    );
                }
            }
            let team = &generation.team[i].weights;
            let neurons: std::collections::HashSet<Vec<u32>> =
                team.chunks(GENES).map(bits).collect();
            if scope == ConeSelection::Subpopulation {
                assert_eq!(neurons.len(), HIDDEN, "ten distinct neurons");
                for n in &neurons {
                    assert!(
                        (80..100).any(|p| &bits(&old[p]) == n),
                        "a deployed neuron from outside the sub-population's fittest fifth"
                    );
                }
            }
        }
    }
}

/// Random search keeps the fittest fifth of everything seen: a first generation of fitness
/// j (archive 80..100), then fresh genotypes of fitness j / 2 (all below the archive but
/// 98 and 99: 49.0 and 49.5 are below 80, so none enters) and a third of j + 100 (the 20
/// best of them replace it). The team is drawn from the archive; each new population is
/// fresh, with a random population's spread.
#[test]
fn random_search_deploys_the_fittest_seen_so_far() {
    let cfg = Config::default();
    let e = &cfg.evolution;
    let pop = Population::random(NeMethod::RandomSearch, &cfg, 7);
    let Population::RandomSearch(first, archive) = &pop else {
        panic!("a random-search population")
    };
    assert!(archive.is_empty());
    let Population::Conventional(conventional) =
        Population::random(NeMethod::Conventional, &cfg, 7)
    else {
        panic!("a conventional population")
    };
    assert_eq!(
        first, &conventional,
        "the same initial draw as conventional NE"
    );
    let m = first.len();
    let mut rngs = (rng_for(3, 0, 0, 1), rng_for(3, 0, 0, 2));
    let mut step = |pop: &Population, f: &dyn Fn(usize) -> f64| {
        let fitness: Vec<f64> = (0..m).map(f).collect();
        pop.next_generation(
            &fitness,
            e,
            100,
            &[14],
            &mut |_, _| {},
            (&mut rngs.0, &mut rngs.1),
        )
    };
    let g0 = step(&pop, &|j| j as f64);
    let Population::RandomSearch(second, archive) = &g0.next else {
        panic!("a random-search population")
    };
    let expect: Vec<Vec<u32>> = (80..100)
        .rev()
        .map(|j| bits(first[j].as_flattened()))
        .collect();
    let kept: Vec<Vec<u32>> = archive
        .iter()
        .map(|(_, g)| bits(g.as_flattened()))
        .collect();
    assert_eq!(kept, expect, "the fittest fifth, best first");
    let team: std::collections::HashSet<Vec<u32>> =
        g0.team.iter().map(|t| bits(&t.weights)).collect();
    assert!(team.iter().all(|t| expect.contains(t)));
    assert_ne!(second, first, "fresh genotypes");
    let flat: Vec<Vec<f32>> = second.iter().map(|g| flatten(g)).collect();
    assert!((spread(&flat) - 20.0 / 12f64.sqrt()).abs() < 0.1);

    let g1 = step(&g0.next, &|j| j as f64 / 2.0);
    let Population::RandomSearch(third, archive) = &g1.next else {
        panic!("a random-search population")
    };
    let kept: Vec<Vec<u32>> = archive
        .iter()
        .map(|(_, g)| bits(g.as_flattened()))
        .collect();
    assert_eq!(kept, expect, "nothing fitter came");
    let g2 = step(&g1.next, &|j| j as f64 + 100.0);
    let Population::RandomSearch(_, archive) = &g2.next else {
        panic!("a random-search population")
    };
    let newest: Vec<Vec<u32>> = (80..100)
        .rev()
        .map(|j| bits(third[j].as_flattened()))
        .collect();
    let kept: Vec<Vec<u32>> = archive
        .iter()
        .map(|(_, g)| bits(g.as_flattened()))
        .collect();
    assert_eq!(kept, newest, "the fitter newcomers replace the archive");
}

/// The random team is drawn from the whole random population: conventional and random
/// search draw the same team from the same seed, CONE one neuron per slot portion.
#[test]
fn the_random_team_comes_from_the_whole_population() {
    let cfg = Config::default();
    let conv = Population::random(NeMethod::Conventional, &cfg, 4);
    let search = Population::random(NeMethod::RandomSearch, &cfg, 4);
    let a = conv.random_team(100, &mut rng_for(4, 0, 0, stream::RANDOM_TEAM));
    let b = search.random_team(100, &mut rng_for(4, 0, 0, stream::RANDOM_TEAM));
    assert_eq!(a, b);
    let distinct: std::collections::HashSet<Vec<u32>> =
        a.iter().map(|t| bits(&t.weights)).collect();
    assert!(
        distinct.len() > 50,
        "drawn from all 100 genotypes: {}",
        distinct.len()
    );
    let collective = Population::random(NeMethod::Cone, &cfg, 4);
    let Population::Cone(subpops) = &collective else {
        panic!("a CONE population")
    };
    let team = collective.random_team(100, &mut rng_for(4, 0, 0, stream::RANDOM_TEAM));
    for (sub, t) in subpops.iter().zip(&team) {
        for k in 0..HIDDEN {
            let n = bits(&t.weights[k * GENES..(k + 1) * GENES]);
            assert!(
                (k * 10..(k + 1) * 10).any(|j| bits(&sub[j]) == n),
                "slot {k}"
            );
        }
    }
}

/// A random-search checkpoint holds the archive (resuming to the same bytes is tested with
/// the killed runs in `tests/sim_killed_run.rs`).
#[test]
fn random_search_checkpoints_carry_the_archive() {
    let dir = tempfile::tempdir().unwrap();
    let run = smoke(NeMethod::RandomSearch);
    let c = last_checkpoint(&run, &dir.path().join("run.mcap"));
    let keep = elite(&[0.0; 100], run.config.evolution.elite_fraction).len();
    assert_eq!(c.archive_fitness.len(), keep);
    assert_eq!(c.archive_genes.len(), keep * HIDDEN * GENES);
    let back = Population::from_checkpoint(NeMethod::RandomSearch, &c).unwrap();
    let (genes, fitness) = back.archive_genes();
    assert_eq!(
        (genes, fitness),
        (c.archive_genes.clone(), c.archive_fitness.clone())
    );
    assert!(
        c.archive_fitness.windows(2).all(|w| w[0] >= w[1]),
        "best first"
    );
}
