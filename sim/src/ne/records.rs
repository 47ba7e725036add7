//! A generation's records: its `/generations` summary from its lifetime, its deployed epoch
//! and its test, and the `/genomes` checkpoints of the populations that follow.

use redrock_schemas::roles::Role;
use redrock_schemas::{RunWriter, WriteError, proto};

use crate::neural::{GENES, HIDDEN, Network};
use crate::record::exhaustion_proto;
use crate::sim::{AgentStats, Exhaustion};
use redrock_schemas::config::fov_index;

use super::best::BestControllers;
use super::population::stats_of;
use super::tasks::{EpochDone, Tail};
use super::{NeRun, Population};

pub(super) fn role_counts(stats: &[AgentStats]) -> [u32; 5] {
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
    /// Writes generation `t.generation`'s `/generations` record, from its lifetime (`t`), its
    /// deployed epoch `d`, its test and (generation 0) the random team's, then the
    /// checkpoint of the next generation's population `pop` where one is due.
    pub(super) fn write_generation(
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

    pub(super) fn checkpoint(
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
