//! Conventional neuro-evolution (section 3) and CONE (sections 2 and 5), run end to end and
//! recorded: every epoch's summary, a `/generations` record per generation, `/genomes`
//! checkpoints, frames of chosen generations, and the final test simulation.

use std::num::NonZeroUsize;
use std::path::Path;

use rand::RngExt;
use redrock_schemas::{RunWriter, WriteError, proto};

use crate::evolution::{Operators, expressed_inputs};
use crate::neural::{GENES, HIDDEN, Network, Neuron};
use crate::parallel;
use crate::record::{RecordLevel, RunOutcome};
use crate::rng::{rng_for, stream};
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
}

/// Where a resumed run continues.
#[derive(Debug, Clone)]
pub struct ResumePoint {
    /// The population of generation `checkpoint.generation`.
    pub checkpoint: proto::Checkpoint,
}

/// Progress callback payload: (work done, total work) in agent-iterations.
pub type Progress<'a> = &'a mut dyn FnMut(u64, u64);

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
        threads: NonZeroUsize,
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
                threads.get(),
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
}

mod best;
mod credits;
mod population;
mod records;
mod tasks;
#[cfg(test)]
mod tests;

use best::{BestControllers, Candidate};
use credits::Credits;
use population::Generation;
pub use population::{Archive, Population, pearson, spread};
use tasks::{Done, EpochDone, Tail, Task};
