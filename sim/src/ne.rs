//! Conventional neuro-evolution (section 3) and CONE (sections 2 and 5), run end to end and
//! recorded: every epoch's summary, a `/generations` record per generation, `/genomes`
//! checkpoints, frames of chosen generations, and the final test simulation.

use std::path::Path;

use rand::RngExt;
use rand::seq::SliceRandom;
use redrock_schemas::roles::Role;
use redrock_schemas::{RunWriter, WriteError, proto};

use crate::evolution::{Operators, expressed_inputs};
use crate::neural::{GENES, HIDDEN, Network, NeuralTeam, Neuron};
use crate::parallel;
use crate::record::{
    EpochId, EpochLog, EpochRecorder, RecordLevel, RunOutcome, exhaustion_proto, summary_proto,
};
use crate::rng::{rng_for, stream};
use crate::sim::{AgentStats, Exhaustion, Simulation};
use redrock_schemas::config::{Burst, Config, DeployFrom, fov_index};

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
    /// Threads the epochs of a generation run on (the bytes are the same for every count).
    pub threads: usize,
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
            && Population::from_checkpoint(self.method, c)
                .is_some_and(|p| BestControllers::from_checkpoint(c, p.best_units()).is_some())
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

    /// Runs one epoch of `team`, its records kept in an [`EpochLog`] for the run's thread to
    /// write: the world of (`world_generation`, `world_epoch`), `iterations` long, its clock
    /// starting at global iteration `clock`, with frames and events if `detail`.
    #[allow(clippy::too_many_arguments)]
    fn epoch(
        &self,
        team: Vec<Network>,
        genotypes: &[Vec<usize>],
        id: EpochId,
        world_generation: u64,
        world_epoch: u64,
        iterations: u32,
        clock: u64,
        detail: bool,
    ) -> Result<EpochDone, WriteError> {
        let fov = self.config.evolution.initial_fov_voxels;
        let mut sim = Simulation::new(
            &self.config,
            self.structure,
            self.seed,
            world_generation,
            world_epoch,
            fov,
        );
        let mut rec = EpochRecorder::new(self.record, self.frame_stride);
        rec.set_detail(detail);
        rec.set_next_global_iteration(clock);
        rec.set_genotypes(genotypes);
        sim.set_record_events(rec.wants_events());
        let mut controller = self.controllers(team);
        let mut log = EpochLog::default();
        rec.begin_epoch(&mut log, &sim, id)?;
        while sim.iteration() < iterations {
            sim.step(&mut controller);
            rec.after_step(&mut log, &mut sim, id)?;
        }
        rec.end_epoch(&mut log, &sim, id)?;
        let summary = summary_proto(&sim, id);
        Ok(EpochDone {
            log,
            stats: sim.stats().to_vec(),
            rrvg: sim.rrvg(),
            fovs: summary.fov_final_voxels,
            used: Vec::new(),
        })
    }

    /// Does one task of a generation's batch (on any thread: it reads only `pop`, the
    /// population of generation `g`, and its own inputs).
    fn work(&self, pop: &Population, g: u32, task: Task) -> Result<Done, WriteError> {
        let e = &self.config.evolution;
        Ok(match task {
            Task::RandomTeam => {
                let mut rng = rng_for(self.seed, 0, 0, stream::RANDOM_TEAM);
                let n = self.config.agents.explorers as usize;
                Done::RandomTeam(self.test_outcome(pop.random_team(n, &mut rng)))
            }
            Task::Lifetime { epoch, clock } => {
                let (team, used) = self.lifetime_team(pop, g, epoch);
                let id = EpochId {
                    generation: g,
                    epoch,
                    test: false,
                };
                let mut done = self.epoch(
                    team,
                    &used,
                    id,
                    u64::from(g),
                    u64::from(epoch),
                    e.epoch_iterations,
                    clock,
                    self.records_frames(g),
                )?;
                done.used = used;
                Done::Lifetime(done)
            }
            Task::Deployed {
                generation,
                team,
                clock,
            } => {
                let id = EpochId {
                    generation,
                    epoch: e.epochs,
                    test: false,
                };
                Done::Deployed(self.epoch(
                    team,
                    &[],
                    id,
                    u64::from(generation),
                    u64::from(e.epochs),
                    e.epoch_iterations,
                    clock,
                    self.records_frames(generation),
                )?)
            }
            Task::Test { team } => Done::Test(self.test_outcome(team)),
            Task::Final { team, clock } => {
                let id = EpochId {
                    generation: e.generations,
                    epoch: 0,
                    test: true,
                };
                Done::Final(self.epoch(
                    team,
                    &[],
                    id,
                    u64::from(e.generations),
                    0,
                    self.config.simulation.iterations,
                    clock,
                    true,
                )?)
            }
        })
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
    ///
    /// Each generation's work is one batch of independent tasks, run on `threads` threads
    /// and written in task order (so the bytes do not depend on the thread count): the
    /// previous generation's deployed epoch and test, then this generation's lifetime
    /// epochs (the random team's test comes first in generation 0, the final test last in
    /// the batch after the last generation). The previous generation's summary and
    /// checkpoint are written as soon as its deployed epoch and test are, before this
    /// generation's epochs, as on one thread.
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
        let (mut w, mut pop, mut best, start, mut clock) = match resume {
            Some((w, point)) => {
                let c = point.checkpoint;
                let pop = Population::from_checkpoint(self.method, &c)
                    .expect("checkpoint validated by the caller");
                let best = BestControllers::from_checkpoint(&c, pop.best_units())
                    .expect("checkpoint validated by the caller");
                (w, pop, best, c.generation, c.next_global_iteration)
            }
            None => {
                let mut w = RunWriter::create(out)?;
                w.write_run(&self.run_info())?;
                let pop = Population::random(self.method, cfg, self.seed);
                let best = BestControllers::new(pop.best_units());
                (w, pop, best, 0, 0)
            }
        };
        let stagnation = (e.burst == Burst::Stagnation).then_some(e.burst_stagnation_generations);
        let total = self.total_work();
        let epoch_work = n as u64 * u64::from(e.epoch_iterations);
        let test_work = n as u64 * u64::from(cfg.simulation.iterations);
        let mut done = self.work_through(start);
        // The random team: before any selection, drawn from the whole initial population and
        // tested on the run's test world (a resumed run recorded it in generation 0).
        let mut random_team = None;
        let mut tail: Option<Tail> = None;
        let mut final_rrvg = 0;
        // g == generations is the last batch: the last generation's tail and the final test.
        for g in start..=e.generations {
            let lifetime = g < e.generations;
            let (gene_spread, slot_gene_spread) = pop.gene_spread();
            let mut credits = Credits::new(pop.slots());
            let mut rrvg_sum = 0u64;
            // Active iterations per FOV of the controllers built from each unit of the
            // population (CONE: a sub-population; otherwise the whole population).
            let units = pop.units();
            let mut fov_use = vec![[0u64; 4]; units];
            // CONE: each agent's best controller of this lifetime (its epoch of most credit).
            let mut epoch_best: Vec<Option<Candidate>> = vec![None; pop.best_units()];
            let mut tasks = Vec::new();
            if g == 0 {
                tasks.push(Task::RandomTeam);
            }
            if let Some(t) = &mut tail {
                tasks.push(Task::Deployed {
                    generation: t.generation,
                    team: t.team.clone(),
                    clock,
                });
                clock += u64::from(e.epoch_iterations);
                t.clock_after = clock;
                if self.tests_generation(t.generation) {
                    tasks.push(Task::Test {
                        team: t.team.clone(),
                    });
                }
            }
            if lifetime {
                for epoch in 0..e.epochs {
                    tasks.push(Task::Lifetime { epoch, clock });
                    clock += u64::from(e.epoch_iterations);
                }
            } else {
                let team = tail.as_ref().map(|t| t.team.clone()).unwrap_or_default();
                tasks.push(Task::Final { team, clock });
                clock += u64::from(cfg.simulation.iterations);
            }
            let mut deployed: Option<EpochDone> = None;
            let pop_ref = &pop;
            let best_ref = &best;
            parallel::ordered(
                self.threads,
                tasks,
                |task| self.work(pop_ref, g, task),
                |result| {
                    match result? {
                        Done::RandomTeam(x) => {
                            random_team = Some(x);
                            done += test_work;
                        }
                        Done::Deployed(d) => {
                            d.log.write_to(&mut w)?;
                            done += epoch_work;
                            let t = tail.as_ref().expect("a deployed epoch has its tail");
                            if self.tests_generation(t.generation) {
                                deployed = Some(d);
                            } else {
                                let t = tail.take().expect("checked above");
                                self.write_generation(
                                    &mut w,
                                    t,
                                    &d,
                                    None,
                                    random_team.take(),
                                    (pop_ref, best_ref),
                                )?;
                            }
                        }
                        Done::Test(x) => {
                            done += test_work;
                            let t = tail.take().expect("a test has its tail");
                            let d = deployed.take().expect("the deployed epoch comes first");
                            self.write_generation(
                                &mut w,
                                t,
                                &d,
                                Some(x),
                                random_team.take(),
                                (pop_ref, best_ref),
                            )?;
                        }
                        Done::Lifetime(d) => {
                            d.log.write_to(&mut w)?;
                            rrvg_sum += u64::from(d.rrvg);
                            for (a, st) in d.stats.iter().enumerate() {
                                let unit = &mut fov_use[a.min(units - 1)];
                                for (k, &it) in st.fov_iterations.iter().enumerate() {
                                    unit[k] += u64::from(it);
                                }
                            }
                            let agent_credits: Vec<f64> =
                                d.stats.iter().map(|s| s.credit).collect();
                            if let Population::Cone(subpops) = pop_ref {
                                for (a, held) in epoch_best.iter_mut().enumerate() {
                                    Candidate::offer(held, agent_credits[a], || {
                                        d.used[a].iter().map(|&k| subpops[a][k]).collect()
                                    });
                                }
                            }
                            credits.accumulate(
                                pop_ref,
                                e.population as usize,
                                &d.used,
                                &agent_credits,
                            );
                            done += epoch_work;
                        }
                        Done::Final(d) => {
                            d.log.write_to(&mut w)?;
                            final_rrvg = d.rrvg;
                        }
                    }
                    progress(done.min(total), total);
                    Ok::<(), WriteError>(())
                },
            )?;
            if !lifetime {
                break;
            }
            let fitness = credits.fitness();
            // The best evaluated controllers and the stagnation rule (ESP), before selection:
            // a burst re-seeds the population selection is about to breed.
            let candidates = match &pop {
                Population::Conventional(genomes) => {
                    let mut held = None;
                    for (f, genome) in fitness.iter().zip(genomes) {
                        Candidate::offer(&mut held, *f, || genome.clone());
                    }
                    vec![held]
                }
                Population::Cone(_) => epoch_best,
                Population::RandomSearch(..) => Vec::new(),
            };
            let observed = best.observe(candidates, stagnation);
            // Selection and the deployed team.
            let mut evo_rng = rng_for(self.seed, u64::from(g), 0, stream::EVOLUTION);
            let mut deploy_rng = rng_for(self.seed, u64::from(g), 0, stream::DEPLOY);
            let initial_fov = fov_index(e.initial_fov_voxels).unwrap_or(1);
            let expressed: Vec<usize> = fov_use
                .iter()
                .map(|u| expressed_inputs(u, initial_fov))
                .collect();
            let Generation {
                mut next,
                mut team,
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
            if e.deploy_from == DeployFrom::BestController && matches!(pop, Population::Cone(_)) {
                team = best
                    .units
                    .iter()
                    .map(|u| Network::from_neurons(&u.best))
                    .collect();
            }
            // A unit that stagnated is re-seeded around its best controller: what breeding
            // made of it is discarded (ESP skips recombination after a burst).
            for (unit, o) in observed.iter().enumerate() {
                if o.burst {
                    let mut rng = rng_for(self.seed, u64::from(g), 0, stream::BURST + unit as u64);
                    next.burst(
                        unit,
                        &best.units[unit].best,
                        e.burst_cauchy_scale,
                        e.weight_limit,
                        &mut rng,
                    );
                }
            }
            // Deployed from the offspring, a unit that burst deploys from its burst
            // population, the next generation it really has (the children breeding made
            // for it were discarded above): drawn as the offspring rule draws, from a
            // stream of its own (epoch 1 of the unit's burst stream).
            if e.deploy_from == DeployFrom::Offspring {
                for (unit, o) in observed.iter().enumerate() {
                    if !o.burst {
                        continue;
                    }
                    let mut rng = rng_for(self.seed, u64::from(g), 1, stream::BURST + unit as u64);
                    match &next {
                        Population::Conventional(genomes) => {
                            for member in &mut team {
                                let pick = rng.random_range(0..genomes.len());
                                *member = Network::from_neurons(&genomes[pick]);
                            }
                        }
                        Population::Cone(subpops) => {
                            let sub = &subpops[unit];
                            let slot = sub.len() / HIDDEN;
                            let neurons: Vec<Neuron> = (0..HIDDEN)
                                .map(|k| sub[k * slot + rng.random_range(0..slot)])
                                .collect();
                            team[unit] = Network::from_neurons(&neurons);
                        }
                        Population::RandomSearch(..) => {}
                    }
                }
            }
            let (within_slots, between_agents) = match &pop {
                Population::Cone(_) => (
                    credits.repeatability_within_slots(self.slot_size()),
                    credits.repeatability_between_agents(e.population as usize),
                ),
                _ => (None, None),
            };
            pop = next;
            tail = Some(Tail {
                generation: g,
                team,
                fitness,
                sub_mean,
                sub_max,
                lifetime_rrvg_mean: rrvg_sum as f64 / f64::from(e.epochs),
                expressed,
                gene_spread,
                slot_gene_spread,
                repeatability: credits.repeatability(),
                repeatability_within_slots: within_slots,
                repeatability_between_agents: between_agents,
                observed,
                clock_after: 0,
            });
        }
        progress(total, total);
        let path = w.finish()?;
        Ok(RunOutcome {
            path,
            rrvg: final_rrvg,
            iterations: cfg.simulation.iterations,
        })
    }

    /// Writes generation `t.generation`'s `/generations` record, from its lifetime (`t`), its
    /// deployed epoch `d`, its test and (generation 0) the random team's, then the
    /// checkpoint of the next generation's population `pop` where one is due.
    fn write_generation(
        &self,
        w: &mut RunWriter,
        t: Tail,
        d: &EpochDone,
        test: Option<Exhaustion>,
        random: Option<Exhaustion>,
        (pop, best): (&Population, &BestControllers),
    ) -> Result<(), WriteError> {
        let e = &self.config.evolution;
        let g = t.generation;
        let (mean, max, min, sd) = stats_of(&t.fitness);
        let roles = role_counts(&d.stats);
        let mut fov_counts = vec![0u32; 4];
        for &f in &d.fovs {
            if let Some(k) = fov_index(f) {
                fov_counts[k] += 1;
            }
        }
        w.write_generation(
            t.clock_after.saturating_sub(1),
            &proto::GenerationSummary {
                generation: g,
                method: self.method.proto() as i32,
                fitness_mean: mean,
                fitness_max: max,
                fitness_min: min,
                fitness_sd: sd,
                subpopulation_fitness_mean: t.sub_mean,
                subpopulation_fitness_max: t.sub_max,
                lifetime_rrvg_mean: t.lifetime_rrvg_mean,
                deployed_rrvg: d.rrvg,
                deployed_fov_counts: fov_counts,
                deployed_detectors: roles[0],
                deployed_evaluators: roles[1],
                deployed_communicators: roles[2],
                deployed_unspecialized: roles[3],
                deployed_inactive: roles[4],
                expressed_input_genes: t.expressed.iter().map(|&x| x as u32).collect(),
                test_rrvg: test.map(|x| x.valued_delivered),
                test_exhaustion: test.map(exhaustion_proto),
                random_team_rrvg: random.map(|x| x.valued_delivered),
                random_team_exhaustion: random.map(exhaustion_proto),
                gene_spread: t.gene_spread,
                slot_gene_spread: t.slot_gene_spread,
                fitness_repeatability: t.repeatability,
                deployed_action_shares: action_shares(&d.stats),
                best_fitness_so_far: t.observed.iter().map(|o| o.best_fitness).collect(),
                stagnant_generations: t.observed.iter().map(|o| o.stagnant).collect(),
                burst: t.observed.iter().map(|o| o.burst).collect(),
                fitness_repeatability_within_slots: t.repeatability_within_slots,
                fitness_repeatability_between_agents: t.repeatability_between_agents,
            },
        )?;
        let last = g + 1 == e.generations;
        if last || (g + 1).is_multiple_of(e.checkpoint_every) {
            self.checkpoint(w, t.clock_after, (pop, best), &t.team, g + 1, last)?;
        }
        Ok(())
    }

    fn checkpoint(
        &self,
        w: &mut RunWriter,
        next_global_iteration: u64,
        (pop, best): (&Population, &BestControllers),
        team: &[Network],
        generation: u32,
        last: bool,
    ) -> Result<(), WriteError> {
        let (shape, genes) = pop.shape_and_genes();
        let (best_genes, best_fitness, phase_best_fitness, stagnant_generations) =
            best.to_checkpoint();
        let (archive_genes, archive_fitness) = pop.archive_genes();
        let team_genes = team
            .iter()
            .flat_map(|t| t.weights.iter().copied())
            .collect();
        w.write_checkpoint(
            next_global_iteration.saturating_sub(1),
            &proto::Checkpoint {
                generation,
                method: self.method.proto() as i32,
                seed: self.seed,
                genes_per_neuron: GENES as u32,
                hidden_neurons: HIDDEN as u32,
                shape,
                genes,
                team_genes,
                next_global_iteration,
                last,
                archive_genes,
                archive_fitness,
                best_genes,
                best_fitness,
                phase_best_fitness,
                stagnant_generations,
            },
        )
    }
}

/// One task of a generation's batch.
enum Task {
    /// The random team's test, before any selection (generation 0's batch).
    RandomTeam,
    /// A lifetime epoch of the batch's generation, its clock starting at `clock`.
    Lifetime { epoch: u32, clock: u64 },
    /// The deployed team's recorded epoch of the generation before.
    Deployed {
        generation: u32,
        team: Vec<Network>,
        clock: u64,
    },
    /// The deployed team's unrecorded test on the run's test world.
    Test { team: Vec<Network> },
    /// The final test simulation, recorded.
    Final { team: Vec<Network>, clock: u64 },
}

/// What a task gives back.
enum Done {
    RandomTeam(Exhaustion),
    Lifetime(EpochDone),
    Deployed(EpochDone),
    Test(Exhaustion),
    Final(EpochDone),
}

/// A simulated epoch: its records and what the generation's summary takes from it.
struct EpochDone {
    log: EpochLog,
    stats: Vec<AgentStats>,
    rrvg: u32,
    fovs: Vec<u32>,
    /// For each agent, the genotypes its controller was built from (lifetime epochs).
    used: Vec<Vec<usize>>,
}

/// A generation after its selection, until its deployed epoch and test are written.
struct Tail {
    generation: u32,
    team: Vec<Network>,
    fitness: Vec<f64>,
    sub_mean: Vec<f64>,
    sub_max: Vec<f64>,
    lifetime_rrvg_mean: f64,
    expressed: Vec<usize>,
    gene_spread: Vec<f64>,
    slot_gene_spread: Vec<f64>,
    repeatability: Option<f64>,
    repeatability_within_slots: Option<f64>,
    repeatability_between_agents: Option<f64>,
    /// Each unit's best controller and stagnation after this generation.
    observed: Vec<Observed>,
    /// The global iteration after the deployed epoch.
    clock_after: u64,
}

mod best;
mod credits;
mod population;
#[cfg(test)]
mod tests;

use best::{BestControllers, Candidate, Observed};
use credits::Credits;
pub use population::{Archive, Population, pearson, spread};
use population::{Generation, stats_of};
