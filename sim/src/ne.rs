//! Conventional neuro-evolution (section 3) and CONE (sections 2 and 5), run end to end and
//! recorded: every epoch's summary, a `/generations` record per generation, `/genomes`
//! checkpoints, frames of chosen generations, and the final test simulation.

use std::path::Path;

use rand::RngExt;
use rand::seq::SliceRandom;
use redrock_schemas::roles::Role;
use redrock_schemas::{RunWriter, WriteError, proto};

use crate::config::{ConeSelection, Config, DeployFrom, EvolutionConfig, fov_index};
use crate::evolution::{
    Operators, breed, crossover, elite, expressed_inputs, flatten, random_neuron, unflatten,
};
use crate::neural::{GENES, HIDDEN, Network, NeuralTeam, Neuron};
use crate::record::{
    EpochId, EpochRecorder, RecordLevel, RunOutcome, exhaustion_proto, summary_proto,
};
use crate::rng::{SimRng, rng_for, stream};
use crate::sim::{AgentStats, Exhaustion, Simulation};

/// Which neuro-evolution method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NeMethod {
    /// One population of whole controllers.
    Conventional,
    /// One sub-population of neurons per agent.
    Cone,
    /// Conventional NE's budget and deployment with fresh random genotypes every
    /// generation: the baseline of what selection adds.
    RandomSearch,
}

impl NeMethod {
    fn proto(self) -> proto::Method {
        match self {
            Self::Conventional => proto::Method::Conventional,
            Self::Cone => proto::Method::Cone,
            Self::RandomSearch => proto::Method::RandomSearch,
        }
    }
}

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
    fn slots(&self) -> usize {
        match self {
            Self::Conventional(genomes) | Self::RandomSearch(genomes, _) => genomes.len(),
            Self::Cone(subpops) => subpops.len() * subpops[0].len(),
        }
    }

    /// Units whose controllers' FOV use is counted: the whole population (conventional),
    /// or each sub-population (CONE).
    fn units(&self) -> usize {
        match self {
            Self::Conventional(_) | Self::RandomSearch(..) => 1,
            Self::Cone(subpops) => subpops.len(),
        }
    }

    fn shape_and_genes(&self) -> (Vec<u32>, Vec<f32>) {
        let (Self::Conventional(groups) | Self::Cone(groups) | Self::RandomSearch(groups, _)) =
            self;
        let inner = groups.first().map_or(0, Vec::len);
        let genes = groups.iter().flat_map(|g| flatten(g)).collect();
        (vec![groups.len() as u32, inner as u32, GENES as u32], genes)
    }

    fn from_checkpoint(method: NeMethod, c: &proto::Checkpoint) -> Option<Self> {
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
    fn archive_genes(&self) -> (Vec<f32>, Vec<f64>) {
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
    fn random_team(&self, n: usize, rng: &mut SimRng) -> Vec<Network> {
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
    fn gene_spread(&self) -> (Vec<f64>, Vec<f64>) {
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

/// `m` random conventional genomes of `HIDDEN` neurons.
fn random_genomes(m: usize, limit: f64, rng: &mut SimRng) -> Vec<Vec<Neuron>> {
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

/// Everything that defines one neuro-evolution run.
#[derive(Debug, Clone)]
pub struct NeRun {
    /// Effective configuration.
    pub config: Config,
    /// Method.
    pub method: NeMethod,
    /// Degree of structure 0..9.
    pub structure: u32,
    /// Run seed.
    pub seed: u64,
    /// Recording level.
    pub record: RecordLevel,
    /// Frame stride within a recorded epoch.
    pub frame_stride: u32,
    /// Record frames and events of every N-th generation (and the last); `None`: first and
    /// last only. The test simulation always has them; epoch summaries are always written.
    pub frame_generations: Option<u32>,
}

/// Where a resumed run continues.
#[derive(Debug, Clone)]
pub struct ResumePoint {
    /// The population of generation `checkpoint.generation`.
    pub checkpoint: proto::Checkpoint,
}

/// Progress callback payload: (work done, total work) in agent-iterations.
pub type Progress<'a> = &'a mut dyn FnMut(u64, u64);

fn role_counts(stats: &[AgentStats]) -> [u32; 5] {
    // detectors, evaluators, communicators, unspecialized, inactive: the rule of
    // `redrock_schemas::roles`, the one the analyzer and the replay apply to the same counts.
    let mut c = [0u32; 5];
    for s in stats {
        c[Role::of(&s.iterations).index()] += 1;
    }
    c
}

/// The credits a lifetime gives each unit of fitness (a genotype, or a CONE neuron): their
/// sum and count, and the same split by the unit's own test number, odd (1st, 3rd, ...)
/// and even, for the repeatability.
struct Credits {
    sum: Vec<f64>,
    count: Vec<u32>,
    odd: Vec<f64>,
    even: Vec<f64>,
}

impl Credits {
    fn new(slots: usize) -> Self {
        Self {
            sum: vec![0.0; slots],
            count: vec![0; slots],
            odd: vec![0.0; slots],
            even: vec![0.0; slots],
        }
    }

    fn add(&mut self, unit: usize, credit: f64) {
        if self.count[unit].is_multiple_of(2) {
            self.odd[unit] += credit;
        } else {
            self.even[unit] += credit;
        }
        self.sum[unit] += credit;
        self.count[unit] += 1;
    }

    /// Adds one epoch's credits to the genotypes that earned them. Conventional and random
    /// search: controller genotype `used[a][0]` gets agent a's credit. CONE (fitness
    /// sharing, 4.2): each of the `HIDDEN` neurons of agent a's controller gets credit /
    /// `HIDDEN`.
    fn accumulate(&mut self, pop: &Population, m: usize, used: &[Vec<usize>], credits: &[f64]) {
        for (a, u) in used.iter().enumerate() {
            let credit = credits[a];
            match pop {
                Population::Conventional(_) | Population::RandomSearch(..) => {
                    self.add(u[0], credit);
                }
                Population::Cone(_) => {
                    for &k in u {
                        self.add(a * m + k, credit / HIDDEN as f64);
                    }
                }
            }
        }
    }

    /// Mean credit per unit; -inf for a unit never tested.
    fn fitness(&self) -> Vec<f64> {
        self.sum
            .iter()
            .zip(&self.count)
            .map(|(s, &c)| {
                if c == 0 {
                    f64::NEG_INFINITY
                } else {
                    s / f64::from(c)
                }
            })
            .collect()
    }

    /// Pearson's r between the mean of each unit's odd-numbered and even-numbered tests,
    /// over the units tested at least twice.
    fn repeatability(&self) -> Option<f64> {
        let pairs: Vec<(f64, f64)> = (0..self.count.len())
            .filter(|&u| self.count[u] >= 2)
            .map(|u| {
                let c = self.count[u];
                let odd = f64::from(c.div_ceil(2));
                let even = f64::from(c / 2);
                (self.odd[u] / odd, self.even[u] / even)
            })
            .collect();
        pearson(&pairs)
    }
}

/// Shares of the team's agent-iterations per activity (detect, evaluate, move, communicate,
/// recharge, idle).
fn action_shares(stats: &[AgentStats]) -> Vec<f64> {
    let mut counts = [0u64; 6];
    for s in stats {
        for (c, &it) in counts.iter_mut().zip(&s.iterations) {
            *c += u64::from(it);
        }
    }
    let total: u64 = counts.iter().sum();
    counts
        .iter()
        .map(|&c| {
            if total == 0 {
                0.0
            } else {
                c as f64 / total as f64
            }
        })
        .collect()
}

fn stats_of(values: &[f64]) -> (f64, f64, f64, f64) {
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
struct Generation {
    next: Population,
    team: Vec<Network>,
    sub_mean: Vec<f64>,
    sub_max: Vec<f64>,
}

impl Population {
    /// Selection, breeding and the deployed team of one generation, from the genotypes'
    /// `fitness` (conventional: one per genome; CONE: one per neuron, sub-population by
    /// sub-population). The elite is the fittest `elite_fraction` (of the population, or
    /// of each CONE slot portion); the team is drawn from it, or from the children with
    /// `deploy_from = "offspring"`. `n` is the team size (conventional).
    fn next_generation(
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

impl NeRun {
    fn slot_size(&self) -> usize {
        self.config.evolution.population as usize / HIDDEN
    }

    fn records_frames(&self, generation: u32) -> bool {
        let last = self.config.evolution.generations - 1;
        generation == last
            || match self.frame_generations {
                None => generation == 0,
                Some(n) => generation.is_multiple_of(n.max(1)),
            }
    }

    /// Whether a checkpoint's population has this run's shape.
    #[must_use]
    pub fn checkpoint_fits(&self, c: &proto::Checkpoint) -> bool {
        let m = self.config.evolution.population;
        let expect = match self.method {
            NeMethod::Conventional | NeMethod::RandomSearch => [m, HIDDEN as u32, GENES as u32],
            NeMethod::Cone => [self.config.agents.explorers, m, GENES as u32],
        };
        c.shape == expect
            && Population::from_checkpoint(self.method, c).is_some()
            && c.generation < self.config.evolution.generations
            && (c.team_genes.is_empty()
                || c.team_genes.len() == (self.config.agents.explorers as usize) * HIDDEN * GENES)
    }

    /// The `/run` message.
    #[must_use]
    pub fn run_info(&self) -> proto::RunInfo {
        let cfg = &self.config;
        proto::RunInfo {
            schema_version: Some(redrock_schemas::SCHEMA_VERSION),
            redrock_version: env!("CARGO_PKG_VERSION").to_owned(),
            method: self.method.proto() as i32,
            group_type: String::new(),
            structure: self.structure,
            seed: self.seed,
            config_toml: cfg.to_toml(),
            record_level: self.record.proto() as i32,
            frame_stride: self.frame_stride,
            agent_count: cfg.agents.explorers,
            world_size_voxels: cfg.world.size_voxels,
            iterations_per_epoch: cfg.evolution.epoch_iterations,
            log_time_nanos_per_iteration: redrock_schemas::LOG_TIME_NANOS_PER_ITERATION,
            agent_types: vec![proto::AgentType::Neural as i32; cfg.agents.explorers as usize],
            frame_generations: self.frame_generations.unwrap_or(0),
        }
    }

    /// Whether generation `g` runs a test of its deployed team (`evolution.test_every`):
    /// every N-th, the last, and generation 0 (the first selected team, beside the random
    /// team, so that a curve shows what one round of selection did).
    fn tests_generation(&self, g: u32) -> bool {
        let e = &self.config.evolution;
        e.test_every > 0
            && (g == 0 || (g + 1).is_multiple_of(e.test_every) || g + 1 == e.generations)
    }

    /// Agent-iterations of generations `0..generations`: their epochs, the deployed team's
    /// simulation and the tests of tested generations, and once any generation is done the
    /// random team's test before generation 0 (for progress, ETA and `status`).
    #[must_use]
    pub fn work_through(&self, generations: u32) -> u64 {
        let e = &self.config.evolution;
        let generations = generations.min(e.generations);
        let n = u64::from(self.config.agents.explorers);
        let tests = (0..generations)
            .filter(|&g| self.tests_generation(g))
            .count() as u64
            + u64::from(generations > 0);
        n * (u64::from(generations) * u64::from(e.epochs + 1) * u64::from(e.epoch_iterations)
            + tests * u64::from(self.config.simulation.iterations))
    }

    /// Total agent-iterations of the run (for progress and ETA): every generation and the
    /// final test.
    #[must_use]
    pub fn total_work(&self) -> u64 {
        let e = &self.config.evolution;
        self.work_through(e.generations)
            + u64::from(self.config.agents.explorers) * u64::from(self.config.simulation.iterations)
    }

    /// `team` as the controllers of a simulation, reading the motor outputs as configured.
    fn controllers(&self, team: Vec<Network>) -> NeuralTeam {
        NeuralTeam::new(team).with_outputs(self.config.evolution.motor_outputs)
    }

    /// How `team` does in an unrecorded test simulation on the run's test world (the world
    /// of the final test: generation index `generations`, epoch 0): its RRVG is
    /// `valued_delivered`.
    fn test_outcome(&self, team: Vec<Network>) -> Exhaustion {
        let cfg = &self.config;
        let mut sim = Simulation::new(
            cfg,
            self.structure,
            self.seed,
            u64::from(cfg.evolution.generations),
            0,
            cfg.evolution.initial_fov_voxels,
        );
        sim.run(&mut self.controllers(team), cfg.simulation.iterations);
        sim.exhaustion()
    }

    /// Runs one epoch of `team` and records it; returns per-agent stats and RRVG.
    #[allow(clippy::too_many_arguments)]
    fn epoch(
        &self,
        w: &mut RunWriter,
        rec: &mut EpochRecorder,
        team: Vec<Network>,
        id: EpochId,
        world_generation: u64,
        world_epoch: u64,
        iterations: u32,
    ) -> Result<(Vec<AgentStats>, u32, Vec<u32>), WriteError> {
        let fov = self.config.evolution.initial_fov_voxels;
        let mut sim = Simulation::new(
            &self.config,
            self.structure,
            self.seed,
            world_generation,
            world_epoch,
            fov,
        );
        sim.set_record_events(rec.wants_events());
        let mut controller = self.controllers(team);
        rec.begin_epoch(w, &sim, id)?;
        while sim.iteration() < iterations {
            sim.step(&mut controller);
            rec.after_step(w, &mut sim, id)?;
        }
        rec.end_epoch(w, &sim, id)?;
        let summary = summary_proto(&sim, id);
        Ok((sim.stats().to_vec(), sim.rrvg(), summary.fov_final_voxels))
    }

    /// Controllers of the epoch's team and, for each agent, which genotypes it used.
    fn lifetime_team(
        &self,
        pop: &Population,
        generation: u32,
        epoch: u32,
    ) -> (Vec<Network>, Vec<Vec<usize>>) {
        let n = self.config.agents.explorers as usize;
        match pop {
            Population::Conventional(genomes) | Population::RandomSearch(genomes, _) => {
                // Epoch e's team is genotypes e*n .. (e+1)*n of a sequence of shuffled
                // permutations of the population (a fresh one per cycle): every genotype is
                // tested as often as every other, up to one, whatever the population size
                // (section 3 step 5); with population = explorers, one permutation per epoch.
                let m = genomes.len();
                let first = epoch as usize * n;
                let mut cycle = usize::MAX;
                let mut order: Vec<usize> = Vec::with_capacity(m);
                let mut used: Vec<Vec<usize>> = Vec::with_capacity(n);
                for k in first..first + n {
                    if k / m != cycle {
                        cycle = k / m;
                        order.clear();
                        order.extend(0..m);
                        order.shuffle(&mut rng_for(
                            self.seed,
                            u64::from(generation),
                            cycle as u64,
                            stream::TEAM,
                        ));
                    }
                    used.push(vec![order[k % m]]);
                }
                let team = used
                    .iter()
                    .map(|u| Network::from_neurons(&genomes[u[0]]))
                    .collect();
                (team, used)
            }
            Population::Cone(subpops) => {
                let slot = self.slot_size();
                let cycle = epoch as usize / slot;
                let pos = epoch as usize % slot;
                let mut team = Vec::with_capacity(n);
                let mut used = Vec::with_capacity(n);
                for (i, sub) in subpops.iter().enumerate() {
                    // Each slot's neurons are used in a fresh random order every `slot`
                    // epochs, so every neuron is tested at least once per lifetime.
                    let mut rng = rng_for(
                        self.seed,
                        u64::from(generation),
                        cycle as u64,
                        stream::CONE_SCHEDULE + i as u64,
                    );
                    let picks: Vec<usize> = (0..HIDDEN)
                        .map(|k| {
                            let mut perm: Vec<usize> = (0..slot).collect();
                            perm.shuffle(&mut rng);
                            k * slot + perm[pos]
                        })
                        .collect();
                    let neurons: Vec<Neuron> = picks.iter().map(|&p| sub[p]).collect();
                    team.push(Network::from_neurons(&neurons));
                    used.push(picks);
                }
                (team, used)
            }
        }
    }

    /// Simulates and records to `out` (via `out.partial`), from scratch or from a checkpoint.
    pub fn execute(
        &self,
        out: &Path,
        resume: Option<(RunWriter, ResumePoint)>,
        progress: Progress<'_>,
    ) -> Result<RunOutcome, WriteError> {
        let cfg = &self.config;
        let e = &cfg.evolution;
        let ops = Operators::new(e);
        let n = cfg.agents.explorers as usize;
        let mut rec = EpochRecorder::new(self.record, self.frame_stride);
        let (mut w, mut pop, start, mut deployed) = match resume {
            Some((w, point)) => {
                let c = point.checkpoint;
                let pop = Population::from_checkpoint(self.method, &c)
                    .expect("checkpoint validated by the caller");
                rec.set_next_global_iteration(c.next_global_iteration);
                let team = unflatten(&c.team_genes).unwrap_or_default();
                let deployed: Vec<Network> = team
                    .chunks(HIDDEN)
                    .filter(|c| c.len() == HIDDEN)
                    .map(Network::from_neurons)
                    .collect();
                (w, pop, c.generation, deployed)
            }
            None => {
                let mut w = RunWriter::create(out)?;
                w.write_run(&self.run_info())?;
                (
                    w,
                    Population::random(self.method, cfg, self.seed),
                    0,
                    Vec::new(),
                )
            }
        };
        let total = self.total_work();
        let epoch_work = n as u64 * u64::from(e.epoch_iterations);
        let test_work = n as u64 * u64::from(cfg.simulation.iterations);
        let mut done = self.work_through(start);
        // The random team: before any selection, drawn from the whole initial population and
        // tested on the run's test world (a resumed run recorded it in generation 0).
        let mut random_team = (start == 0).then(|| {
            let mut rng = rng_for(self.seed, 0, 0, stream::RANDOM_TEAM);
            let outcome = self.test_outcome(pop.random_team(n, &mut rng));
            done += test_work;
            progress(done, total);
            outcome
        });
        for g in start..e.generations {
            rec.set_detail(self.records_frames(g));
            let (gene_spread, slot_gene_spread) = pop.gene_spread();
            let mut credits = Credits::new(pop.slots());
            let mut rrvg_sum = 0u64;
            // Active iterations per FOV of the controllers built from each unit of the
            // population (CONE: a sub-population; otherwise the whole population).
            let units = pop.units();
            let mut fov_use = vec![[0u64; 4]; units];
            for epoch in 0..e.epochs {
                let (team, used) = self.lifetime_team(&pop, g, epoch);
                let id = EpochId {
                    generation: g,
                    epoch,
                    test: false,
                };
                let (stats, rrvg, _) = self.epoch(
                    &mut w,
                    &mut rec,
                    team,
                    id,
                    u64::from(g),
                    u64::from(epoch),
                    e.epoch_iterations,
                )?;
                rrvg_sum += u64::from(rrvg);
                for (a, st) in stats.iter().enumerate() {
                    let unit = &mut fov_use[a.min(units - 1)];
                    for (k, &it) in st.fov_iterations.iter().enumerate() {
                        unit[k] += u64::from(it);
                    }
                }
                let agent_credits: Vec<f64> = stats.iter().map(|s| s.credit).collect();
                credits.accumulate(&pop, e.population as usize, &used, &agent_credits);
                done += epoch_work;
                progress(done, total);
            }
            let fitness = credits.fitness();
            // Selection and the deployed team.
            let mut evo_rng = rng_for(self.seed, u64::from(g), 0, stream::EVOLUTION);
            let mut deploy_rng = rng_for(self.seed, u64::from(g), 0, stream::DEPLOY);
            let initial_fov = fov_index(e.initial_fov_voxels).unwrap_or(1);
            let expressed: Vec<usize> = fov_use
                .iter()
                .map(|u| expressed_inputs(u, initial_fov))
                .collect();
            let Generation {
                next,
                team,
                sub_mean,
                sub_max,
            } = pop.next_generation(
                &fitness,
                e,
                n,
                &expressed,
                &mut |c, rng| {
                    ops.mutate(c, rng);
                },
                (&mut evo_rng, &mut deploy_rng),
            );
            pop = next;
            deployed = team;
            rec.set_detail(self.records_frames(g));
            let id = EpochId {
                generation: g,
                epoch: e.epochs,
                test: false,
            };
            let (stats, deployed_rrvg, fovs) = self.epoch(
                &mut w,
                &mut rec,
                deployed.clone(),
                id,
                u64::from(g),
                u64::from(e.epochs),
                e.epoch_iterations,
            )?;
            done += epoch_work;
            let test = self.tests_generation(g).then(|| {
                done += test_work;
                self.test_outcome(deployed.clone())
            });
            progress(done, total);
            let (mean, max, min, sd) = stats_of(&fitness);
            let roles = role_counts(&stats);
            let mut fov_counts = vec![0u32; 4];
            for f in fovs {
                if let Some(k) = fov_index(f) {
                    fov_counts[k] += 1;
                }
            }
            let random = random_team.take();
            let clock = rec.next_global_iteration().saturating_sub(1);
            w.write_generation(
                clock,
                &proto::GenerationSummary {
                    generation: g,
                    method: self.method.proto() as i32,
                    fitness_mean: mean,
                    fitness_max: max,
                    fitness_min: min,
                    fitness_sd: sd,
                    subpopulation_fitness_mean: sub_mean,
                    subpopulation_fitness_max: sub_max,
                    lifetime_rrvg_mean: rrvg_sum as f64 / f64::from(e.epochs),
                    deployed_rrvg,
                    deployed_fov_counts: fov_counts,
                    deployed_detectors: roles[0],
                    deployed_evaluators: roles[1],
                    deployed_communicators: roles[2],
                    deployed_unspecialized: roles[3],
                    deployed_inactive: roles[4],
                    expressed_input_genes: expressed.iter().map(|&x| x as u32).collect(),
                    test_rrvg: test.map(|t| t.valued_delivered),
                    test_exhaustion: test.map(exhaustion_proto),
                    random_team_rrvg: random.map(|t| t.valued_delivered),
                    random_team_exhaustion: random.map(exhaustion_proto),
                    gene_spread,
                    slot_gene_spread,
                    fitness_repeatability: credits.repeatability(),
                    deployed_action_shares: action_shares(&stats),
                },
            )?;
            let last = g + 1 == e.generations;
            if last || (g + 1).is_multiple_of(e.checkpoint_every) {
                self.checkpoint(&mut w, &rec, &pop, &deployed, g + 1, last)?;
            }
        }
        // The result: the final deployed team on a fresh world of the same structure.
        rec.set_detail(true);
        let id = EpochId {
            generation: e.generations,
            epoch: 0,
            test: true,
        };
        let (_, rrvg, _) = self.epoch(
            &mut w,
            &mut rec,
            deployed,
            id,
            u64::from(e.generations),
            0,
            cfg.simulation.iterations,
        )?;
        progress(total, total);
        let path = w.finish()?;
        Ok(RunOutcome {
            path,
            rrvg,
            iterations: cfg.simulation.iterations,
        })
    }

    fn checkpoint(
        &self,
        w: &mut RunWriter,
        rec: &EpochRecorder,
        pop: &Population,
        team: &[Network],
        generation: u32,
        last: bool,
    ) -> Result<(), WriteError> {
        let (shape, genes) = pop.shape_and_genes();
        let (archive_genes, archive_fitness) = pop.archive_genes();
        let team_genes = team
            .iter()
            .flat_map(|t| t.weights.iter().copied())
            .collect();
        let clock = rec.next_global_iteration().saturating_sub(1);
        w.write_checkpoint(
            clock,
            &proto::Checkpoint {
                generation,
                method: self.method.proto() as i32,
                seed: self.seed,
                genes_per_neuron: GENES as u32,
                hidden_neurons: HIDDEN as u32,
                shape,
                genes,
                team_genes,
                next_global_iteration: rec.next_global_iteration(),
                last,
                archive_genes,
                archive_fitness,
            },
        )
    }
}

#[cfg(test)]
mod tests;
