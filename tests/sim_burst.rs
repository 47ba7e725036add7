//! Burst mutation (ESP's re-seeding of a stagnating unit), the best evaluated controllers and
//! CONE's repeatability within slots and between agents, checked from the records as an
//! outside reader would: every lifetime epoch's `credit` and `genotypes`, every generation's
//! population in the `/genomes` checkpoints (smoke: one per generation), and `/generations`.
//! The expected values come from those records. Generation 0's population is never recorded
//! (the first checkpoint holds generation 1's), so a best controller set in generation 0 is
//! known only by its fitness: where a check needs its neurons it uses the checkpoint's
//! `best_genes`, which the other tests compare with the records wherever they name them.

use crate::common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::{record, s, sim, tmp};
use redrock_schemas::{Record, RunReader, TopicSet, proto};

const GENES: usize = 58;
const HIDDEN: usize = 10;

/// A smoke run that stagnates quickly and whose populations start converged: initial
/// weights in [-0.05, 0.05] and no per-gene mutation, so that only a burst can spread a
/// population out; a unit bursts after 2 generations without improvement.
const BURSTY: &str = "--preset smoke --set evolution.generations=12 \
    --set evolution.burst_stagnation_generations=2 --set evolution.mutation_probability=0 \
    --set evolution.initial_weight_limit=0.05 --record summary";

/// What a run recorded, by generation.
#[derive(Default)]
struct Run {
    /// Lifetime epochs of each generation, in epoch order.
    lifetimes: BTreeMap<u32, Vec<proto::EpochSummary>>,
    generations: Vec<proto::GenerationSummary>,
    /// Checkpoints by `generation` (the population that generation evaluates).
    checkpoints: BTreeMap<u32, proto::Checkpoint>,
    epochs_per_lifetime: u32,
    /// `evolution.population`: genotypes, or neurons per CONE sub-population.
    population: usize,
}

fn read(path: &Path) -> Run {
    let mut run = Run::default();
    for m in RunReader::open(path, TopicSet::ALL).unwrap() {
        match m.unwrap().record {
            Record::Run(r) => {
                let cfg: toml::Table = toml::from_str(&r.config_toml).unwrap();
                run.epochs_per_lifetime = cfg["evolution"]["epochs"].as_integer().unwrap() as u32;
                run.population = cfg["evolution"]["population"].as_integer().unwrap() as usize;
            }
            Record::Epoch(e) if !e.test && e.epoch < run.epochs_per_lifetime => {
                run.lifetimes.entry(e.generation).or_default().push(e);
            }
            Record::Generation(g) => run.generations.push(g),
            Record::Checkpoint(c) => {
                run.checkpoints.insert(c.generation, c);
            }
            _ => {}
        }
    }
    run
}

/// The population generation `g` evaluated, as neurons (conventional NE: genotype-major;
/// CONE: sub-population-major), if a checkpoint holds it (generation 0's is never written).
fn population(run: &Run, g: u32) -> Option<Vec<[f32; GENES]>> {
    run.checkpoints.get(&g).map(|c| {
        c.genes
            .chunks(GENES)
            .map(|n| n.try_into().unwrap())
            .collect()
    })
}

/// One generation's best controller of each unit, from the records: its fitness and, where
/// the generation's population is recorded, its neurons in slot order.
type Best = (f64, Option<Vec<[f32; GENES]>>);

/// Conventional NE: a genotype's fitness is its mean credit over its lifetime epochs (the
/// agent that ran it in each); the generation's best is the fittest genotype (the first of
/// equals).
fn conventional_bests(run: &Run) -> Vec<Vec<Best>> {
    run.lifetimes
        .iter()
        .map(|(&g, epochs)| {
            let mut sum: BTreeMap<u32, (f64, u32)> = BTreeMap::new();
            for e in epochs {
                for (a, used) in e.genotypes.iter().enumerate() {
                    assert_eq!(used.indices.len(), 1, "one genotype per agent");
                    let s = sum.entry(used.indices[0]).or_default();
                    s.0 += e.credit[a];
                    s.1 += 1;
                }
            }
            let (j, f) = sum
                .iter()
                .map(|(&j, &(s, n))| (j, s / f64::from(n)))
                .fold((0, f64::NEG_INFINITY), |b, x| if x.1 > b.1 { x } else { b });
            let neurons = population(run, g)
                .map(|p| p[j as usize * HIDDEN..(j as usize + 1) * HIDDEN].to_vec());
            vec![(f, neurons)]
        })
        .collect()
}

/// CONE: sub-population i's controller in an epoch is agent i's, its fitness agent i's credit
/// there; the generation's best is the epoch of most credit (the first of equals).
fn cone_bests(run: &Run, agents: usize, m: usize) -> Vec<Vec<Best>> {
    run.lifetimes
        .iter()
        .map(|(&g, epochs)| {
            let pop = population(run, g);
            (0..agents)
                .map(|a| {
                    let (e, f) = epochs
                        .iter()
                        .enumerate()
                        .map(|(k, e)| (k, e.credit[a]))
                        .fold((0, f64::NEG_INFINITY), |b, x| if x.1 > b.1 { x } else { b });
                    let neurons = pop.as_ref().map(|p| {
                        epochs[e].genotypes[a]
                            .indices
                            .iter()
                            .map(|&k| p[a * m + k as usize])
                            .collect()
                    });
                    (f, neurons)
                })
                .collect()
        })
        .collect()
}

/// The stagnation rule of docs/model.md (ESP's, one generation later) applied to the
/// generation bests: (best so far, generations without improving the best since the last
/// burst, burst) per generation and unit.
fn expected_rule(bests: &[Vec<Best>], n: u32) -> Vec<Vec<(f64, u32, bool)>> {
    let units = bests[0].len();
    let mut best = vec![f64::NEG_INFINITY; units];
    let mut phase = vec![f64::NEG_INFINITY; units];
    let mut stagnant = vec![0u32; units];
    bests
        .iter()
        .map(|per_unit| {
            (0..units)
                .map(|u| {
                    let f = per_unit[u].0;
                    best[u] = best[u].max(f);
                    if f > phase[u] {
                        phase[u] = f;
                        stagnant[u] = 0;
                    } else {
                        stagnant[u] += 1;
                    }
                    let burst = stagnant[u] >= n;
                    let row = (best[u], stagnant[u], burst);
                    if burst {
                        phase[u] = f64::NEG_INFINITY;
                        stagnant[u] = 0;
                    }
                    row
                })
                .collect()
        })
        .collect()
}

/// The median of |x|.
fn median_abs(mut v: Vec<f64>) -> f64 {
    for x in &mut v {
        *x = x.abs();
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Burst mutation from the records, for conventional NE and CONE: every unit's recorded best
/// so far, stagnation count and burst are ESP's rule applied to the generation bests
/// recomputed from the epochs; bursts happen; the best controller a checkpoint carries is the
/// one the records name; at a burst the unit's next population is that controller plus
/// Cauchy noise of scale 0.3 on every weight (the median absolute deviation of a Cauchy
/// draw is its scale) and a converged unit's gene spread rises; where nothing burst, a population without
/// mutation stays inside its parents' converged range.
#[test]
fn stagnating_units_burst_around_their_best_controller() {
    let dir = tmp();
    // CONE with 50 neurons per sub-population: 5 per slot, so a slot's size and the slot
    // count differ (with 100 both are 10).
    for (method, seed, extra) in [
        ("conventional", "5", ""),
        ("conventional", "11", ""),
        ("cone", "6", "--set evolution.population=50"),
        ("cone", "12", ""),
    ] {
        let path = record(
            dir.path(),
            &format!("{method}-{seed}"),
            &format!("--method {method} --structure 5 --seed {seed} {BURSTY} {extra}"),
            &[],
        );
        let run = read(&path);
        let agents = 100;
        let m = run.population;
        let bests = if method == "cone" {
            cone_bests(&run, agents, m)
        } else {
            conventional_bests(&run)
        };
        let want = expected_rule(&bests, 2);
        assert_eq!(run.generations.len(), 12);
        let mut bursts = 0;
        for (g, rec) in run.generations.iter().enumerate() {
            let got: Vec<(f64, u32, bool)> = (0..rec.burst.len())
                .map(|u| {
                    (
                        rec.best_fitness_so_far[u],
                        rec.stagnant_generations[u],
                        rec.burst[u],
                    )
                })
                .collect();
            assert_eq!(got.len(), want[g].len(), "{method} generation {g}");
            for (u, (a, b)) in got.iter().zip(&want[g]).enumerate() {
                assert!(
                    (a.0 - b.0).abs() <= 1e-9 * b.0.abs().max(1.0) && a.1 == b.1 && a.2 == b.2,
                    "{method} generation {g} unit {u}: recorded {a:?}, from the epochs {b:?}"
                );
            }
            bursts += got.iter().filter(|x| x.2).count();
        }
        assert!(bursts > 0, "{method}: no unit burst");

        // The best controllers a checkpoint carries, where the records hold their neurons.
        // A generation whose best beats every earlier one (the first of equals stays) sets
        // the best controller the next checkpoint carries.
        let mut named = 0;
        let mut so_far = vec![f64::NEG_INFINITY; bests[0].len()];
        for (g, per_unit) in bests.iter().enumerate() {
            let c = run.checkpoints.get(&(g as u32 + 1));
            for (u, (f, neurons)) in per_unit.iter().enumerate() {
                let sets = *f > so_far[u];
                so_far[u] = so_far[u].max(*f);
                let (Some(c), Some(n), true) = (c, neurons, sets) else {
                    continue;
                };
                let carried = &c.best_genes[u * HIDDEN * GENES..(u + 1) * HIDDEN * GENES];
                let flat: Vec<f32> = n.iter().flatten().copied().collect();
                assert_eq!(carried, flat.as_slice(), "{method} generation {g} unit {u}");
                named += 1;
            }
        }
        assert!(
            named > 0,
            "{method}: no best controller checked against the records"
        );

        let mut risen = 0;
        let mut bred = 0;
        for (g, rec) in run.generations.iter().enumerate().take(11) {
            let g = g as u32;
            let (Some(before), Some(after)) = (population(&run, g), population(&run, g + 1)) else {
                continue;
            };
            let next = &run.generations[g as usize + 1];
            let center_of = |u: usize| -> Vec<[f32; GENES]> {
                let c = &run.checkpoints[&(g + 1)];
                c.best_genes[u * HIDDEN * GENES..(u + 1) * HIDDEN * GENES]
                    .chunks(GENES)
                    .map(|n| n.try_into().unwrap())
                    .collect()
            };
            for (u, &burst) in rec.burst.iter().enumerate() {
                // The unit's neurons, each with its hidden slot.
                let of_unit = |p: &[[f32; GENES]]| -> Vec<(usize, [f32; GENES])> {
                    if method == "cone" {
                        (0..m).map(|j| (j / (m / HIDDEN), p[u * m + j])).collect()
                    } else {
                        p.iter()
                            .enumerate()
                            .map(|(i, n)| (i % HIDDEN, *n))
                            .collect()
                    }
                };
                let (b, a) = (of_unit(&before), of_unit(&after));
                if burst {
                    let center = center_of(u);
                    let dev: Vec<f64> = a
                        .iter()
                        .flat_map(|(k, n)| {
                            let c = center[*k];
                            n.iter().zip(c).map(|(x, y)| f64::from(*x) - f64::from(y))
                        })
                        .collect();
                    let med = median_abs(dev);
                    assert!(
                        (med - 0.3).abs() < 0.04,
                        "{method} generation {g} unit {u}: median |noise| {med}"
                    );
                    // A population still converged (its spread that of the initial
                    // [-0.05, 0.05], no burst before) spreads out at the burst.
                    if rec.gene_spread[u] < 0.05 {
                        assert!(
                            next.gene_spread[u] > rec.gene_spread[u] + 0.1,
                            "{method} generation {g} unit {u}: spread {} -> {}",
                            rec.gene_spread[u],
                            next.gene_spread[u]
                        );
                        risen += 1;
                    }
                } else {
                    // Crossover alone (no mutation): every gene of slot k comes from a
                    // parent's slot k, so it lies within that slot's range before.
                    let mut range = vec![[(f32::INFINITY, f32::NEG_INFINITY); GENES]; HIDDEN];
                    for (k, o) in &b {
                        for (r, &v) in range[*k].iter_mut().zip(o) {
                            *r = (r.0.min(v), r.1.max(v));
                        }
                    }
                    for (k, n) in &a {
                        for (p, &x) in n.iter().enumerate() {
                            let (lo, hi) = range[*k][p];
                            assert!(
                                (lo..=hi).contains(&x),
                                "{method} generation {g} unit {u}: gene {p} of slot {k} is {x}, \
                                 outside its parents' {lo}..={hi} without a burst"
                            );
                        }
                    }
                    bred += 1;
                }
            }
        }
        assert!(
            risen > 0,
            "{method}: no burst between two recorded populations"
        );
        assert!(
            bred > 0,
            "{method}: no unit bred between two recorded populations"
        );
    }
}

/// At a burst the unit's next population is centred on its best controller, the one the
/// records name: a population spread over the whole weight range (initial weights in
/// [-10, 10], no per-gene mutation) would put any other centre (another slot's neuron,
/// another unit's, the population's mean) several units away, where the median absolute
/// deviation from the named controller is the noise's scale, 0.3. Every weight stays within
/// the weight limit, and the Cauchy tail reaches it (clamped weights occur). Checked at every
/// burst whose best controller was set in a recorded generation (1 or later).
#[test]
fn burst_populations_are_centred_on_the_best_controller_the_records_name() {
    let dir = tmp();
    for (method, seed) in [("conventional", "3"), ("cone", "4")] {
        let path = record(
            dir.path(),
            method,
            &format!(
                "--method {method} --structure 5 --seed {seed} --preset smoke \
                 --set evolution.generations=16 --set evolution.burst_stagnation_generations=2 \
                 --set evolution.mutation_probability=0 --record summary"
            ),
            &[],
        );
        let run = read(&path);
        let m = run.population;
        let bests = if method == "cone" {
            cone_bests(&run, 100, m)
        } else {
            conventional_bests(&run)
        };
        // Per unit, the best so far and the neurons the records give it (None: set in
        // generation 0).
        let units = bests[0].len();
        let mut best: Vec<(f64, Option<Vec<[f32; GENES]>>)> =
            vec![(f64::NEG_INFINITY, None); units];
        let (mut checked, mut clamped) = (0, 0);
        for (g, rec) in run.generations.iter().enumerate() {
            for u in 0..units {
                if bests[g][u].0 > best[u].0 {
                    best[u] = bests[g][u].clone();
                }
            }
            let Some(after) = population(&run, g as u32 + 1) else {
                continue;
            };
            for (u, &burst) in rec.burst.iter().enumerate() {
                let (true, Some(center)) = (burst, &best[u].1) else {
                    continue;
                };
                let genes: Vec<(usize, &[f32; GENES])> = if method == "cone" {
                    (0..m)
                        .map(|j| (j / (m / HIDDEN), &after[u * m + j]))
                        .collect()
                } else {
                    after
                        .iter()
                        .enumerate()
                        .map(|(i, n)| (i % HIDDEN, n))
                        .collect()
                };
                let dev: Vec<f64> = genes
                    .iter()
                    .flat_map(|(k, n)| {
                        n.iter()
                            .zip(center[*k])
                            .map(|(x, c)| f64::from(*x) - f64::from(c))
                    })
                    .collect();
                let med = median_abs(dev);
                assert!(
                    (med - 0.3).abs() < 0.04,
                    "{method} generation {g} unit {u}: median |gene - best| {med}, not the \
                     noise's 0.3 around the best controller"
                );
                for (_, n) in &genes {
                    assert!(
                        n.iter().all(|w| (-10.0..=10.0).contains(w)),
                        "{method}: clamped"
                    );
                    // Clamping puts a weight exactly on the limit.
                    clamped += n
                        .iter()
                        .filter(|w| w.abs().to_bits() == 10.0_f32.to_bits())
                        .count();
                }
                checked += 1;
            }
        }
        assert!(
            checked > 0,
            "{method}: no burst around a controller the records name"
        );
        assert!(
            clamped > 0,
            "{method}: no weight reached the limit in {checked} bursts"
        );
    }
}

/// Killed around a burst, a run resumes to the uninterrupted bytes: the partial file cut
/// after the chunk of each checkpoint (a checkpoint ends its chunk) resumes from the
/// generation before a burst, the burst's and the one after. `--threads 3` writes the same
/// bytes as one thread.
#[test]
fn runs_resume_and_thread_around_a_burst_to_the_same_bytes() {
    let dir = tmp();
    for (method, seed) in [("conventional", "5"), ("cone", "6")] {
        let words = format!("--method {method} --structure 5 --seed {seed} {BURSTY}");
        let whole = record(dir.path(), &format!("{method}-whole"), &words, &[]);
        let bytes = std::fs::read(&whole).unwrap();
        let threaded = record(
            dir.path(),
            &format!("{method}-threads"),
            &words,
            &["--threads", "3"],
        );
        assert!(
            std::fs::read(&threaded).unwrap() == bytes,
            "{method}: 3 threads differ from one"
        );
        let run = read(&whole);
        let burst_after = run
            .generations
            .iter()
            .position(|g| g.burst.iter().any(|&b| b) && g.generation >= 1)
            .expect("a burst after generation 1") as u32;
        // The checkpoints of generations burst_after (its population), +1 (the burst
        // population) and +2.
        let wanted: Vec<u32> = (burst_after..=burst_after + 2).collect();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let mut resumed = Vec::new();
        for (k, chunk) in summary.chunk_indexes.iter().enumerate() {
            let cut = (chunk.chunk_start_offset + chunk.chunk_length) as usize;
            let partial = dir.path().join(format!("{method}-cut{k}.mcap.partial"));
            std::fs::write(&partial, &bytes[..cut]).unwrap();
            let last = RunReader::open(&partial, TopicSet::ALL).ok().and_then(|r| {
                r.filter_map(|m| match m.ok()?.record {
                    Record::Checkpoint(c) => Some(c.generation),
                    _ => None,
                })
                .last()
            });
            let Some(generation) = last.filter(|g| wanted.contains(g)) else {
                std::fs::remove_file(&partial).unwrap();
                continue;
            };
            if resumed.contains(&generation) {
                continue;
            }
            let o = sim(&["run", "--resume", s(&partial)]);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let done: PathBuf = partial.with_extension("");
            assert!(
                std::fs::read(&done).unwrap() == bytes,
                "{method}: resumed from generation {generation}'s checkpoint, the file differs"
            );
            resumed.push(generation);
        }
        resumed.sort_unstable();
        assert_eq!(
            resumed, wanted,
            "{method}: resumed before, at and after the burst"
        );
    }
}

/// With `deploy_from = "offspring"` the team deployed after a generation comes from the
/// next generation's population; for a unit that burst that is the burst population, not
/// the children breeding made and the burst discarded. Checked from the checkpoints: the
/// one of generation g + 1 holds the population g + 1 evaluates and the team deployed
/// after g. Every deployed neuron (CONE: agent u's neuron k, from sub-population u's slot
/// k; conventional NE: every genotype of the team) must be found in that population.
#[test]
fn offspring_deployment_after_a_burst_draws_from_the_burst_population() {
    let dir = tmp();
    for (method, seed) in [("conventional", "5"), ("cone", "12")] {
        let path = record(
            dir.path(),
            &format!("{method}-offspring"),
            &format!(
                "--method {method} --structure 5 --seed {seed} {BURSTY} \
                 --set evolution.deploy_from=offspring"
            ),
            &[],
        );
        let run = read(&path);
        let key = |n: &[f32]| n.iter().map(|g| g.to_bits()).collect::<Vec<u32>>();
        let (mut burst_checked, mut other_checked) = (0, 0);
        for rec in &run.generations {
            let Some(c) = run.checkpoints.get(&(rec.generation + 1)) else {
                continue;
            };
            assert_eq!(c.team_genes.len(), 100 * HIDDEN * GENES, "{method}");
            let team: Vec<&[f32]> = c.team_genes.chunks(GENES * HIDDEN).collect();
            for (u, &burst) in rec.burst.iter().enumerate() {
                let found = if method == "cone" {
                    let m = run.population;
                    let slot = m / HIDDEN;
                    let sub = &c.genes[u * m * GENES..(u + 1) * m * GENES];
                    (0..HIDDEN).all(|k| {
                        let want = key(&team[u][k * GENES..(k + 1) * GENES]);
                        sub[k * slot * GENES..(k + 1) * slot * GENES]
                            .chunks(GENES)
                            .any(|n| key(n) == want)
                    })
                } else {
                    let genomes: std::collections::HashSet<Vec<u32>> =
                        c.genes.chunks(GENES * HIDDEN).map(key).collect();
                    team.iter().all(|t| genomes.contains(&key(t)))
                };
                assert!(
                    found,
                    "{method} generation {} unit {u} (burst {burst}): a deployed neuron is \
                     not in the next population",
                    rec.generation
                );
                if burst {
                    burst_checked += 1;
                } else {
                    other_checked += 1;
                }
            }
        }
        assert!(
            burst_checked > 0 && other_checked > 0,
            "{method}: {burst_checked} bursts"
        );
    }
}

/// Pearson's r, as scipy's `pearsonr` defines it.
fn pearson(pairs: &[(f64, f64)]) -> f64 {
    let n = pairs.len() as f64;
    let mx = pairs.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pairs.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pairs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pairs.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let syy: f64 = pairs.iter().map(|p| (p.1 - my).powi(2)).sum();
    sxy / (sxx * syy).sqrt()
}

/// CONE's three repeatabilities recomputed from the epochs: each neuron's tests in epoch
/// order (its agent's credit / 10, the fitness sharing of section 4.2), the means of its odd
/// and even tests; over all neurons; within slots (each portion's mean off both halves);
/// between agents (a sub-population's mean halves). With 20 epochs every neuron is tested
/// twice. And `deploy_from = "best_controller"` deploys each agent's best controller: the
/// last checkpoint's team is the best controllers it carries, which are what the epochs name.
#[test]
fn cone_repeatability_kinds_and_the_best_controller_team_from_the_records() {
    let dir = tmp();
    let path = record(
        dir.path(),
        "cone",
        "--method cone --structure 3 --seed 8 --preset smoke --set evolution.epochs=20 \
         --set evolution.generations=4 --set evolution.deploy_from=best_controller \
         --record summary",
        &[],
    );
    let run = read(&path);
    let (agents, m, slot) = (100usize, 100usize, 10usize);
    for rec in &run.generations {
        let mut tests: BTreeMap<(usize, u32), Vec<f64>> = BTreeMap::new();
        for e in &run.lifetimes[&rec.generation] {
            for (a, used) in e.genotypes.iter().enumerate() {
                for &k in &used.indices {
                    tests
                        .entry((a, k))
                        .or_default()
                        .push(e.credit[a] / HIDDEN as f64);
                }
            }
        }
        assert_eq!(tests.len(), agents * m, "every neuron tested");
        let halves: BTreeMap<(usize, u32), (f64, f64)> = tests
            .iter()
            .map(|(&key, t)| {
                assert_eq!(t.len(), 2, "20 epochs: every neuron twice");
                (key, (t[0], t[1]))
            })
            .collect();
        let all: Vec<(f64, f64)> = halves.values().copied().collect();
        let mut within = Vec::new();
        for a in 0..agents {
            for portion in 0..m / slot {
                let members: Vec<(f64, f64)> = (portion * slot..(portion + 1) * slot)
                    .map(|k| halves[&(a, k as u32)])
                    .collect();
                let mo = members.iter().map(|p| p.0).sum::<f64>() / slot as f64;
                let me = members.iter().map(|p| p.1).sum::<f64>() / slot as f64;
                within.extend(members.iter().map(|p| (p.0 - mo, p.1 - me)));
            }
        }
        let between: Vec<(f64, f64)> = (0..agents)
            .map(|a| {
                let h: Vec<(f64, f64)> = (0..m).map(|k| halves[&(a, k as u32)]).collect();
                (
                    h.iter().map(|p| p.0).sum::<f64>() / m as f64,
                    h.iter().map(|p| p.1).sum::<f64>() / m as f64,
                )
            })
            .collect();
        for (what, recorded, expected) in [
            ("over neurons", rec.fitness_repeatability, pearson(&all)),
            (
                "within slots",
                rec.fitness_repeatability_within_slots,
                pearson(&within),
            ),
            (
                "between agents",
                rec.fitness_repeatability_between_agents,
                pearson(&between),
            ),
        ] {
            let r = recorded.unwrap_or_else(|| panic!("{what}: not recorded"));
            assert!(
                (r - expected).abs() < 1e-9,
                "generation {}: repeatability {what} {r}, from the epochs {expected}",
                rec.generation
            );
        }
    }
    // The team deployed after the last generation is each agent's best controller.
    let c = run.checkpoints.values().last().unwrap();
    assert!(c.last);
    assert_eq!(
        c.team_genes, c.best_genes,
        "the team is the best controllers"
    );
    let bests = cone_bests(&run, agents, m);
    let recorded_best = &run.generations.last().unwrap().best_fitness_so_far;
    let mut named = 0;
    for a in 0..agents {
        let (f, neurons) =
            bests
                .iter()
                .map(|g| g[a].clone())
                .fold(
                    (f64::NEG_INFINITY, None),
                    |b, x| if x.0 > b.0 { x } else { b },
                );
        assert!((recorded_best[a] - f).abs() < 1e-12, "agent {a}");
        if let Some(n) = neurons {
            let flat: Vec<f32> = n.iter().flatten().copied().collect();
            assert_eq!(
                &c.team_genes[a * HIDDEN * GENES..(a + 1) * HIDDEN * GENES],
                flat.as_slice(),
                "agent {a}: the deployed controller is the one its best epoch ran"
            );
            named += 1;
        }
    }
    assert!(named > 0, "no agent's best epoch in a recorded generation");
}
