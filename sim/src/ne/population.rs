//! The genotypes of a run and one generation's selection: a random initial population,
//! the random team drawn before any selection, the gene spread, checkpoints of the
//! population, and `next_generation` (selection, breeding and the deployed team) for each
//! method.

use rand::RngExt;

use super::NeMethod;
use super::best::perturbed;
use crate::evolution::{breed, crossover, elite, flatten, random_neuron, unflatten};
use crate::neural::{GENES, HIDDEN, Network, Neuron};
use crate::rng::{SimRng, rng_for, stream};
use redrock_schemas::config::{ConeSelection, Config, DeployFrom, EvolutionConfig};
use redrock_schemas::proto;

/// Random search's fittest genotypes seen so far, best first, with their fitness.
pub type Archive = Vec<(f64, Vec<Neuron>)>;

/// The genotypes of a run.
#[derive(Debug, Clone, PartialEq)]
pub enum Population {
    /// `genomes[g]` is controller g's hidden neurons (population x HIDDEN).
    Conventional(Vec<Vec<Neuron>>),
    /// `subpops[i]` holds agent i's neurons; neuron k sits in slot `k / (m / HIDDEN)`.
    Cone(Vec<Vec<Neuron>>),
    /// Random search: this generation's fresh genomes (as conventional) and the archive of
    /// the fittest seen before it.
    RandomSearch(Vec<Vec<Neuron>>, Archive),
}

impl Population {
    /// A random initial population.
    #[must_use]
    pub fn random(method: NeMethod, cfg: &Config, seed: u64) -> Self {
        let mut rng = rng_for(seed, 0, 0, stream::INIT);
        let m = cfg.evolution.population as usize;
        let limit = cfg.evolution.initial_weight_limit;
        match method {
            NeMethod::Conventional => Self::Conventional(random_genomes(m, limit, &mut rng)),
            // The same draw as conventional NE: with the same seed both start from the same
            // population, so their generation 0 and random team are the same.
            NeMethod::RandomSearch => {
                Self::RandomSearch(random_genomes(m, limit, &mut rng), Vec::new())
            }
            // The random ranking of section 5 is the initial order: neuron k's rank is k.
            NeMethod::Cone => Self::Cone(
                (0..cfg.agents.explorers)
                    .map(|_| (0..m).map(|_| random_neuron(&mut rng, limit)).collect())
                    .collect(),
            ),
        }
    }

    /// Units of fitness: a conventional genotype, or a CONE neuron (agent x neuron).
    pub(super) fn slots(&self) -> usize {
        match self {
            Self::Conventional(genomes) | Self::RandomSearch(genomes, _) => genomes.len(),
            Self::Cone(subpops) => subpops.len() * subpops[0].len(),
        }
    }

    /// Units whose controllers' FOV use is counted: the whole population (conventional),
    /// or each sub-population (CONE).
    pub(super) fn units(&self) -> usize {
        match self {
            Self::Conventional(_) | Self::RandomSearch(..) => 1,
            Self::Cone(subpops) => subpops.len(),
        }
    }

    pub(super) fn shape_and_genes(&self) -> (Vec<u32>, Vec<f32>) {
        let (Self::Conventional(groups) | Self::Cone(groups) | Self::RandomSearch(groups, _)) =
            self;
        let inner = groups.first().map_or(0, Vec::len);
        let genes = groups.iter().flat_map(|g| flatten(g)).collect();
        (vec![groups.len() as u32, inner as u32, GENES as u32], genes)
    }

    pub(super) fn from_checkpoint(method: NeMethod, c: &proto::Checkpoint) -> Option<Self> {
        let [outer, inner, genes] = <[u32; 3]>::try_from(c.shape.as_slice()).ok()?;
        if genes as usize != GENES || c.genes.len() != (outer * inner * genes) as usize {
            return None;
        }
        let neurons = unflatten(&c.genes)?;
        let groups: Vec<Vec<Neuron>> = neurons
            .chunks(inner as usize)
            .map(<[Neuron]>::to_vec)
            .collect();
        Some(match method {
            NeMethod::Conventional => Self::Conventional(groups),
            NeMethod::Cone => Self::Cone(groups),
            NeMethod::RandomSearch => {
                let genomes = unflatten(&c.archive_genes)?;
                if genomes.len() != c.archive_fitness.len() * HIDDEN {
                    return None;
                }
                let archive = c
                    .archive_fitness
                    .iter()
                    .zip(genomes.chunks(HIDDEN))
                    .map(|(&f, g)| (f, g.to_vec()))
                    .collect();
                Self::RandomSearch(groups, archive)
            }
        })
    }

    /// The archive's genes and fitness (random search; empty otherwise).
    pub(super) fn archive_genes(&self) -> (Vec<f32>, Vec<f64>) {
        match self {
            Self::RandomSearch(_, archive) => (
                archive.iter().flat_map(|(_, g)| flatten(g)).collect(),
                archive.iter().map(|(f, _)| *f).collect(),
            ),
            _ => (Vec::new(), Vec::new()),
        }
    }

    /// A team drawn from the whole population before any selection: a genotype per agent
    /// (with replacement), or a neuron per slot portion of each sub-population (CONE).
    pub(super) fn random_team(&self, n: usize, rng: &mut SimRng) -> Vec<Network> {
        match self {
            Self::Conventional(genomes) | Self::RandomSearch(genomes, _) => (0..n)
                .map(|_| Network::from_neurons(&genomes[rng.random_range(0..genomes.len())]))
                .collect(),
            Self::Cone(subpops) => subpops
                .iter()
                .map(|sub| {
                    let slot = sub.len() / HIDDEN;
                    let neurons: Vec<Neuron> = (0..HIDDEN)
                        .map(|k| sub[k * slot + rng.random_range(0..slot)])
                        .collect();
                    Network::from_neurons(&neurons)
                })
                .collect(),
        }
    }

    /// Gene spread per unit (the population, or each CONE sub-population) and, for CONE,
    /// per slot portion averaged over the sub-populations (see the schema).
    pub(super) fn gene_spread(&self) -> (Vec<f64>, Vec<f64>) {
        match self {
            Self::Conventional(genomes) | Self::RandomSearch(genomes, _) => {
                let genotypes: Vec<Vec<f32>> = genomes.iter().map(|g| flatten(g)).collect();
                (vec![spread(&genotypes)], Vec::new())
            }
            Self::Cone(subpops) => {
                let slot = subpops[0].len() / HIDDEN;
                let mut slots = vec![0.0; HIDDEN];
                let units = subpops
                    .iter()
                    .map(|sub| {
                        let all: Vec<Vec<f32>> = sub.iter().map(|n| n.to_vec()).collect();
                        for (k, s) in slots.iter_mut().enumerate() {
                            *s += spread(&all[k * slot..(k + 1) * slot]);
                        }
                        spread(&all)
                    })
                    .collect();
                let count = subpops.len() as f64;
                (units, slots.into_iter().map(|s| s / count).collect())
            }
        }
    }
}

impl Population {
    /// Units that keep a best evaluated controller: the population (conventional NE), each
    /// sub-population (CONE); random search keeps an archive instead.
    pub(super) fn best_units(&self) -> usize {
        match self {
            Self::Conventional(_) => 1,
            Self::Cone(subpops) => subpops.len(),
            Self::RandomSearch(..) => 0,
        }
    }

    /// ESP's burst of `unit` around its best evaluated controller `center` (HIDDEN neurons in
    /// slot order): every neuron of hidden slot k (conventional NE: neuron k of every
    /// genotype; CONE: every neuron of the sub-population's slot portion k) becomes
    /// `center[k]` plus Cauchy noise of `scale` on every weight, clamped to `limit`.
    pub(super) fn burst(
        &mut self,
        unit: usize,
        center: &[Neuron],
        scale: f64,
        limit: f64,
        rng: &mut SimRng,
    ) {
        match self {
            Self::Conventional(genomes) => {
                for genome in genomes {
                    for (neuron, c) in genome.iter_mut().zip(center) {
                        *neuron = perturbed(c, scale, limit, rng);
                    }
                }
            }
            Self::Cone(subpops) => {
                let sub = &mut subpops[unit];
                let slot = sub.len() / HIDDEN;
                for (j, neuron) in sub.iter_mut().enumerate() {
                    *neuron = perturbed(&center[j / slot], scale, limit, rng);
                }
            }
            Self::RandomSearch(..) => {}
        }
    }
}

/// `m` random conventional genomes of `HIDDEN` neurons.
pub(super) fn random_genomes(m: usize, limit: f64, rng: &mut SimRng) -> Vec<Vec<Neuron>> {
    (0..m)
        .map(|_| (0..HIDDEN).map(|_| random_neuron(rng, limit)).collect())
        .collect()
}

/// Mean over gene positions of the population standard deviation across `genotypes` (all of
/// one length); 0 for fewer than two.
#[must_use]
pub fn spread(genotypes: &[Vec<f32>]) -> f64 {
    let Some(first) = genotypes.first() else {
        return 0.0;
    };
    if genotypes.len() < 2 || first.is_empty() {
        return 0.0;
    }
    let n = genotypes.len() as f64;
    let positions = first.len();
    let mut total = 0.0;
    for p in 0..positions {
        let mean = genotypes.iter().map(|g| f64::from(g[p])).sum::<f64>() / n;
        let var = genotypes
            .iter()
            .map(|g| (f64::from(g[p]) - mean).powi(2))
            .sum::<f64>()
            / n;
        total += var.sqrt();
    }
    total / positions as f64
}

/// Pearson's r between paired values; `None` for fewer than 3 pairs or a constant side.
#[must_use]
pub fn pearson(pairs: &[(f64, f64)]) -> Option<f64> {
    if pairs.len() < 3 {
        return None;
    }
    let n = pairs.len() as f64;
    let mx = pairs.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pairs.iter().map(|p| p.1).sum::<f64>() / n;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for &(x, y) in pairs {
        sxy += (x - mx) * (y - my);
        sxx += (x - mx) * (x - mx);
        syy += (y - my) * (y - my);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

pub(super) fn stats_of(values: &[f64]) -> (f64, f64, f64, f64) {
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if finite.is_empty() {
        return (0.0, 0.0, 0.0, 0.0);
    }
    let n = finite.len() as f64;
    let mean = finite.iter().sum::<f64>() / n;
    let var = finite.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
    let max = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = finite.iter().copied().fold(f64::INFINITY, f64::min);
    (mean, max, min, var.sqrt())
}

/// What one generation's selection gives: the next population, the team deployed after
/// breeding, and (CONE) each sub-population's mean and max neuron fitness.
pub(super) struct Generation {
    pub(super) next: Population,
    pub(super) team: Vec<Network>,
    pub(super) sub_mean: Vec<f64>,
    pub(super) sub_max: Vec<f64>,
}

impl Population {
    /// Selection, breeding and the deployed team of one generation, from the genotypes'
    /// `fitness` (conventional: one per genome; CONE: one per neuron, sub-population by
    /// sub-population). The elite is the fittest `elite_fraction` (of the population, or
    /// of each CONE slot portion); the team is drawn from it, or from the children with
    /// `deploy_from = "offspring"`. `n` is the team size (conventional).
    pub(super) fn next_generation(
        &self,
        fitness: &[f64],
        e: &EvolutionConfig,
        n: usize,
        expressed: &[usize],
        mutate: &mut dyn FnMut(&mut Neuron, &mut SimRng),
        (evo_rng, deploy_rng): (&mut SimRng, &mut SimRng),
    ) -> Generation {
        let offspring = e.deploy_from == DeployFrom::Offspring;
        let per_pair = e.children_per_pair as usize;
        let mut sub_mean = Vec::new();
        let mut sub_max = Vec::new();
        let (next, team) = match self {
            Population::RandomSearch(genomes, archive) => {
                // The archive: the fittest `elite` count of all genotypes seen so far, best
                // first; on ties the older (archive) genotype, then the lower index.
                let keep = elite(fitness, e.elite_fraction).len();
                let mut candidates: Vec<(f64, &Vec<Neuron>)> =
                    archive.iter().map(|(f, g)| (*f, g)).collect();
                candidates.extend(fitness.iter().copied().zip(genomes));
                let mut order: Vec<usize> = (0..candidates.len()).collect();
                order.sort_by(|&a, &b| candidates[b].0.total_cmp(&candidates[a].0).then(a.cmp(&b)));
                let archive: Archive = order
                    .iter()
                    .take(keep)
                    .map(|&i| (candidates[i].0, candidates[i].1.clone()))
                    .collect();
                let team: Vec<Network> = (0..n)
                    .map(|_| {
                        Network::from_neurons(&archive[deploy_rng.random_range(0..archive.len())].1)
                    })
                    .collect();
                // Fresh random genotypes, drawn as generation 0's were.
                let fresh = random_genomes(genomes.len(), e.initial_weight_limit, evo_rng);
                (Population::RandomSearch(fresh, archive), team)
            }
            Population::Conventional(genomes) => {
                let best = elite(fitness, e.elite_fraction);
                let next = breed(
                    genomes,
                    &best,
                    per_pair,
                    genomes.len(),
                    false,
                    evo_rng,
                    |a, b, rng| {
                        a.iter()
                            .zip(b)
                            .map(|(x, y)| {
                                let mut c = crossover(x, y, expressed[0], rng);
                                mutate(&mut c, rng);
                                c
                            })
                            .collect()
                    },
                );
                let team: Vec<Network> = (0..n)
                    .map(|_| {
                        let g = if offspring {
                            &next[deploy_rng.random_range(0..next.len())]
                        } else {
                            &genomes[best[deploy_rng.random_range(0..best.len())]]
                        };
                        Network::from_neurons(g)
                    })
                    .collect();
                (Population::Conventional(next), team)
            }
            Population::Cone(subpops) => {
                let m = e.population as usize;
                let slot = e.population as usize / HIDDEN;
                let mut next_subs = Vec::with_capacity(subpops.len());
                let mut team = Vec::with_capacity(subpops.len());
                for (i, sub) in subpops.iter().enumerate() {
                    let f = &fitness[i * m..(i + 1) * m];
                    let (mean, max, _, _) = stats_of(f);
                    sub_mean.push(mean);
                    sub_max.push(max);
                    let mut next_sub = Vec::with_capacity(m);
                    let mut neurons = Vec::with_capacity(HIDDEN);
                    if e.cone_selection == ConeSelection::Subpopulation {
                        // The fittest share of the whole sub-population breeds every child;
                        // children fill the slot portions in order of birth.
                        let best = elite(f, e.elite_fraction);
                        next_sub = breed(
                            sub,
                            &best,
                            per_pair,
                            m,
                            e.cone_elitism,
                            evo_rng,
                            |a, b, rng| {
                                let mut c = crossover(a, b, expressed[i], rng);
                                mutate(&mut c, rng);
                                c
                            },
                        );
                        neurons = if offspring {
                            (0..HIDDEN)
                                .map(|k| next_sub[k * slot + deploy_rng.random_range(0..slot)])
                                .collect()
                        } else {
                            // HIDDEN distinct elite neurons where the elite has that many.
                            let mut pool = best.clone();
                            (0..HIDDEN)
                                .map(|_| {
                                    if pool.is_empty() {
                                        pool.clone_from(&best);
                                    }
                                    let j = deploy_rng.random_range(0..pool.len());
                                    sub[pool.swap_remove(j)]
                                })
                                .collect()
                        };
                        next_subs.push(next_sub);
                        team.push(Network::from_neurons(&neurons));
                        continue;
                    }
                    // Selection inside each slot portion, so slots keep their function.
                    for k in 0..HIDDEN {
                        let portion = &sub[k * slot..(k + 1) * slot];
                        let best = elite(&f[k * slot..(k + 1) * slot], e.elite_fraction);
                        let children = breed(
                            portion,
                            &best,
                            per_pair,
                            slot,
                            e.cone_elitism,
                            evo_rng,
                            |a, b, rng| {
                                let mut c = crossover(a, b, expressed[i], rng);
                                mutate(&mut c, rng);
                                c
                            },
                        );
                        neurons.push(if offspring {
                            children[deploy_rng.random_range(0..children.len())]
                        } else {
                            portion[best[deploy_rng.random_range(0..best.len())]]
                        });
                        next_sub.extend(children);
                    }
                    next_subs.push(next_sub);
                    team.push(Network::from_neurons(&neurons));
                }
                (Population::Cone(next_subs), team)
            }
        };
        Generation {
            next,
            team,
            sub_mean,
            sub_max,
        }
    }
}
