//! One generation's batch of independent tasks (the random team's test, the lifetime epochs,
//! the previous generation's deployed epoch and test, the final test) and how each runs:
//! `NeRun::work` simulates one, on whichever thread the batch gives it.

use rand::seq::SliceRandom;
use redrock_schemas::WriteError;

use crate::neural::{HIDDEN, Network, NeuralTeam, Neuron};
use crate::record::{EpochId, EpochLog, EpochRecorder, summary_proto};
use crate::rng::{rng_for, stream};
use crate::sim::{AgentStats, Exhaustion, Simulation};

use super::best::Observed;
use super::{NeRun, Population};

/// One task of a generation's batch.
pub(super) enum Task {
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
pub(super) enum Done {
    RandomTeam(Exhaustion),
    Lifetime(EpochDone),
    Deployed(EpochDone),
    Test(Exhaustion),
    Final(EpochDone),
}

/// A simulated epoch: its records and what the generation's summary takes from it.
pub(super) struct EpochDone {
    pub(super) log: EpochLog,
    pub(super) stats: Vec<AgentStats>,
    pub(super) rrvg: u32,
    pub(super) fovs: Vec<u32>,
    /// For each agent, the genotypes its controller was built from (lifetime epochs).
    pub(super) used: Vec<Vec<usize>>,
}

/// A generation after its selection, until its deployed epoch and test are written.
pub(super) struct Tail {
    pub(super) generation: u32,
    pub(super) team: Vec<Network>,
    pub(super) fitness: Vec<f64>,
    pub(super) sub_mean: Vec<f64>,
    pub(super) sub_max: Vec<f64>,
    pub(super) lifetime_rrvg_mean: f64,
    pub(super) expressed: Vec<usize>,
    pub(super) gene_spread: Vec<f64>,
    pub(super) slot_gene_spread: Vec<f64>,
    pub(super) repeatability: Option<f64>,
    pub(super) repeatability_within_slots: Option<f64>,
    pub(super) repeatability_between_agents: Option<f64>,
    /// Each unit's best controller and stagnation after this generation.
    pub(super) observed: Vec<Observed>,
    /// The global iteration after the deployed epoch.
    pub(super) clock_after: u64,
}

impl NeRun {
    /// `team` as the controllers of a simulation, reading the motor outputs as configured.
    pub(super) fn controllers(&self, team: Vec<Network>) -> NeuralTeam {
        NeuralTeam::new(team).with_outputs(self.config.evolution.motor_outputs)
    }

    /// How `team` does in an unrecorded test simulation on the run's test world (the world
    /// of the final test: generation index `generations`, epoch 0): its RRVG is
    /// `valued_delivered`.
    pub(super) fn test_outcome(&self, team: Vec<Network>) -> Exhaustion {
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
    pub(super) fn epoch(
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
    pub(super) fn work(&self, pop: &Population, g: u32, task: Task) -> Result<Done, WriteError> {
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
    pub(super) fn lifetime_team(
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
}
