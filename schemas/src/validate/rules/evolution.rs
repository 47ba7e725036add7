//! The checks of neuro-evolution's records: `/generations` (against the header and the
//! epoch before) and `/genomes` checkpoints.

use super::{Ctx, HIDDEN_SLOTS, check_exhaustion, each_value, finite_nonnegative};
use crate::proto;
use crate::validate::{FOV_VOXELS, Header, MAX_ITERATIONS_PER_EPOCH, NON_VISUAL_INPUTS, Validator};
use crate::violation::Violation;

impl Validator {
    pub(super) fn generation(
        &mut self,
        c: &Ctx,
        h: &Header,
        g: &proto::GenerationSummary,
    ) -> Result<(), Violation> {
        ensure!(
            c,
            g.method == h.method as i32 && h.method != proto::Method::Heuristic,
            "method",
            "code {}; /run says {} (generations are neuro-evolution records)",
            g.method,
            h.method.as_str_name()
        );
        if let Some(last) = self.last_generation {
            ensure!(
                c,
                g.generation > last,
                "generation",
                "{} follows generation {last}",
                g.generation
            );
        }
        if let Some(s) = self.epoch {
            ensure!(
                c,
                s.summarized && s.facts.generation == g.generation,
                "generation",
                "{}; a generation record follows its deployed epoch's summary (the last epoch read is generation {}, {})",
                g.generation,
                s.facts.generation,
                if s.summarized {
                    "finished"
                } else {
                    "unfinished"
                }
            );
        }
        let n = h.agents();
        let subpopulations = if h.method == proto::Method::Cone {
            n
        } else {
            0
        };
        for (field, len) in [
            (
                "subpopulation_fitness_mean",
                g.subpopulation_fitness_mean.len(),
            ),
            (
                "subpopulation_fitness_max",
                g.subpopulation_fitness_max.len(),
            ),
        ] {
            ensure!(
                c,
                len == subpopulations,
                field,
                "{len} values; {} has {subpopulations} sub-populations",
                h.method.as_str_name()
            );
        }
        let fov = &g.deployed_fov_counts;
        ensure!(
            c,
            fov.len() == FOV_VOXELS.len(),
            "deployed_fov_counts",
            "{} values; one per FOV {FOV_VOXELS:?}",
            fov.len()
        );
        let agents = u64::from(h.agent_count);
        let fov_sum: u64 = fov.iter().map(|&x| u64::from(x)).sum();
        ensure!(
            c,
            fov_sum <= agents,
            "deployed_fov_counts",
            "{fov:?} sum to {fov_sum}; the team has {agents} agents"
        );
        let roles = [
            g.deployed_detectors,
            g.deployed_evaluators,
            g.deployed_communicators,
            g.deployed_unspecialized,
            g.deployed_inactive,
        ];
        let role_sum: u64 = roles.iter().map(|&x| u64::from(x)).sum();
        ensure!(
            c,
            role_sum == agents,
            "deployed_detectors..deployed_inactive",
            "{roles:?} sum to {role_sum}; the team has {agents} agents"
        );
        // Schema 1.2: none in an older file; one per sub-population (CONE) or one.
        let expressed = &g.expressed_input_genes;
        let units = if h.method == proto::Method::Cone {
            n
        } else {
            1
        };
        ensure!(
            c,
            expressed.is_empty() || expressed.len() == units,
            "expressed_input_genes",
            "{} values; {} has {units} (or none in a file before schema 1.2)",
            expressed.len(),
            h.method.as_str_name()
        );
        let genes = FOV_VOXELS.map(|f| NON_VISUAL_INPUTS + f);
        if let Some(bad) = expressed.iter().find(|&&x| !genes.contains(&x)) {
            return Err(c.bad(
                "expressed_input_genes",
                format!(
                    "{bad}; valid {genes:?} ({NON_VISUAL_INPUTS} non-visual inputs + a field of \
                     view)"
                ),
            ));
        }
        let rocks = u64::from(h.world_size_voxels).pow(2);
        for (field, rrvg, exhaustion, exhaustion_field) in [
            (
                "test_rrvg",
                g.test_rrvg,
                &g.test_exhaustion,
                "test_exhaustion",
            ),
            (
                "random_team_rrvg",
                g.random_team_rrvg,
                &g.random_team_exhaustion,
                "random_team_exhaustion",
            ),
        ] {
            if let Some(t) = rrvg {
                ensure!(
                    c,
                    u64::from(t) <= rocks,
                    field,
                    "{t}; valid 0..={rocks} (the rocks of the world)"
                );
            }
            if let Some(x) = exhaustion {
                check_exhaustion(c, exhaustion_field, x, MAX_ITERATIONS_PER_EPOCH)?;
                ensure!(
                    c,
                    u64::from(x.valued_rocks) <= rocks,
                    exhaustion_field,
                    "valued_rocks {}; valid 0..={rocks} (the rocks of the world)",
                    x.valued_rocks
                );
                ensure!(
                    c,
                    rrvg == Some(x.valued_delivered),
                    exhaustion_field,
                    "valued_delivered {}; {field} is {rrvg:?}",
                    x.valued_delivered
                );
            }
        }
        ensure!(
            c,
            g.gene_spread.is_empty() || g.gene_spread.len() == units,
            "gene_spread",
            "{} values; {} has {units} (or none in a file before schema 1.3)",
            g.gene_spread.len(),
            h.method.as_str_name()
        );
        let slots = if h.method == proto::Method::Cone {
            HIDDEN_SLOTS
        } else {
            0
        };
        ensure!(
            c,
            g.slot_gene_spread.is_empty() || g.slot_gene_spread.len() == slots,
            "slot_gene_spread",
            "{} values; {} has {slots} (or none in a file before schema 1.3)",
            g.slot_gene_spread.len(),
            h.method.as_str_name()
        );
        each_value(
            c,
            "gene_spread",
            &g.gene_spread,
            finite_nonnegative,
            "finite, >= 0",
        )?;
        each_value(
            c,
            "slot_gene_spread",
            &g.slot_gene_spread,
            finite_nonnegative,
            "finite, >= 0",
        )?;
        for (field, r) in [
            ("fitness_repeatability", g.fitness_repeatability),
            (
                "fitness_repeatability_within_slots",
                g.fitness_repeatability_within_slots,
            ),
            (
                "fitness_repeatability_between_agents",
                g.fitness_repeatability_between_agents,
            ),
        ] {
            if let Some(r) = r {
                ensure!(
                    c,
                    (-1.0 - 1e-9..=1.0 + 1e-9).contains(&r),
                    field,
                    "{r}; a correlation, in -1..=1"
                );
            }
        }
        ensure!(
            c,
            h.method == proto::Method::Cone
                || (g.fitness_repeatability_within_slots.is_none()
                    && g.fitness_repeatability_between_agents.is_none()),
            "fitness_repeatability_within_slots",
            "set in a {} run; only CONE has slots and sub-populations",
            h.method.as_str_name()
        );
        // Schema 1.4: the best controllers and bursts, one value per unit that keeps a best
        // controller (random search keeps none), or none in an older file.
        let best_units = match h.method {
            proto::Method::Cone => n,
            proto::Method::Conventional => 1,
            _ => 0,
        };
        for (field, len) in [
            ("best_fitness_so_far", g.best_fitness_so_far.len()),
            ("stagnant_generations", g.stagnant_generations.len()),
            ("burst", g.burst.len()),
        ] {
            ensure!(
                c,
                len == best_units || len == 0,
                field,
                "{len} values; {} keeps {best_units} best controllers (or none in a file \
                 before schema 1.4)",
                h.method.as_str_name()
            );
        }
        ensure!(
            c,
            g.best_fitness_so_far.len() == g.stagnant_generations.len()
                && g.burst.len() == g.stagnant_generations.len(),
            "best_fitness_so_far",
            "{}, {} and {} values for best_fitness_so_far, stagnant_generations and burst; \
             one per unit each",
            g.best_fitness_so_far.len(),
            g.stagnant_generations.len(),
            g.burst.len()
        );
        each_value(
            c,
            "best_fitness_so_far",
            &g.best_fitness_so_far,
            f64::is_finite,
            "finite",
        )?;
        if let Some(unit) =
            (0..g.burst.len()).find(|&u| g.burst[u] && g.stagnant_generations[u] == 0)
        {
            return Err(c.bad(
                "burst",
                format!(
                    "unit {unit} burst with stagnant_generations 0; a unit bursts only after \
                     generations without improvement"
                ),
            ));
        }
        let shares = &g.deployed_action_shares;
        ensure!(
            c,
            shares.is_empty() || shares.len() == 6,
            "deployed_action_shares",
            "{} values; one per activity (6), or none in a file before schema 1.3",
            shares.len()
        );
        each_value(
            c,
            "deployed_action_shares",
            shares,
            |x| (0.0..=1.0).contains(&x),
            "0..=1",
        )?;
        let share_sum: f64 = shares.iter().sum();
        ensure!(
            c,
            shares.is_empty() || (share_sum - 1.0).abs() < 1e-6,
            "deployed_action_shares",
            "{shares:?} sum to {share_sum}; shares of the team's iterations sum to 1"
        );
        ensure!(
            c,
            finite_nonnegative(g.lifetime_rrvg_mean),
            "lifetime_rrvg_mean",
            "{}; valid: finite, >= 0",
            g.lifetime_rrvg_mean
        );
        self.last_generation = Some(g.generation);
        Ok(())
    }

    pub(super) fn checkpoint(
        &mut self,
        c: &Ctx,
        h: &Header,
        k: &proto::Checkpoint,
    ) -> Result<(), Violation> {
        ensure!(
            c,
            k.method == h.method as i32,
            "method",
            "code {}; /run says {}",
            k.method,
            h.method.as_str_name()
        );
        ensure!(
            c,
            k.seed == h.seed,
            "seed",
            "{}; /run says {}",
            k.seed,
            h.seed
        );
        ensure!(
            c,
            k.shape.len() == 3,
            "shape",
            "{:?}; three dimensions (see the schema)",
            k.shape
        );
        let product = k
            .shape
            .iter()
            .try_fold(1usize, |p, &d| p.checked_mul(d as usize));
        ensure!(
            c,
            product == Some(k.genes.len()),
            "shape",
            "{:?} does not hold the {} genes",
            k.shape,
            k.genes.len()
        );
        if h.method == proto::Method::Cone {
            ensure!(
                c,
                k.shape[0] == h.agent_count,
                "shape",
                "{:?}; CONE has one sub-population per agent ({})",
                k.shape,
                h.agent_count
            );
        }
        let team = h
            .agents()
            .checked_mul(k.hidden_neurons as usize)
            .and_then(|x| x.checked_mul(k.genes_per_neuron as usize));
        ensure!(
            c,
            k.team_genes.is_empty() || Some(k.team_genes.len()) == team,
            "team_genes",
            "{} genes; agents x hidden_neurons x genes_per_neuron is {}",
            k.team_genes.len(),
            team.map_or_else(|| "past 64 bits".to_owned(), |t| t.to_string())
        );
        let per_genotype = (k.hidden_neurons as usize).checked_mul(k.genes_per_neuron as usize);
        ensure!(
            c,
            per_genotype
                .and_then(|p| p.checked_mul(k.archive_fitness.len()))
                .is_some_and(|want| want == k.archive_genes.len()),
            "archive_genes",
            "{} genes for {} archived genotypes; hidden_neurons x genes_per_neuron each",
            k.archive_genes.len(),
            k.archive_fitness.len()
        );
        ensure!(
            c,
            k.archive_fitness.is_empty() || h.method == proto::Method::RandomSearch,
            "archive_fitness",
            "{} values; only random search keeps an archive",
            k.archive_fitness.len()
        );
        if let Some(i) = k.archive_fitness.iter().position(|f| f.is_nan()) {
            return Err(c.bad("archive_fitness", format!("value {i} is NaN")));
        }
        let units = k.best_fitness.len();
        let best_units = match h.method {
            proto::Method::Cone => h.agents(),
            proto::Method::Conventional => 1,
            _ => 0,
        };
        ensure!(
            c,
            units == 0 || units == best_units,
            "best_fitness",
            "{units} values; {} keeps {best_units} best controllers (or none in a file before \
             schema 1.4)",
            h.method.as_str_name()
        );
        ensure!(
            c,
            per_genotype
                .and_then(|p| p.checked_mul(units))
                .is_some_and(|want| want == k.best_genes.len()),
            "best_genes",
            "{} genes for {units} best controllers; hidden_neurons x genes_per_neuron each",
            k.best_genes.len()
        );
        for (field, len) in [
            ("phase_best_fitness", k.phase_best_fitness.len()),
            ("stagnant_generations", k.stagnant_generations.len()),
        ] {
            ensure!(
                c,
                len == units,
                field,
                "{len} values; one per best controller ({units})"
            );
        }
        if let Some(i) = k.best_fitness.iter().position(|f| !f.is_finite()) {
            return Err(c.bad(
                "best_fitness",
                format!("value {i} is {}; finite", k.best_fitness[i]),
            ));
        }
        // -inf: no controller evaluated since the last burst.
        if let Some(i) = k
            .phase_best_fitness
            .iter()
            .position(|f| f.is_nan() || *f == f64::INFINITY)
        {
            return Err(c.bad(
                "phase_best_fitness",
                format!(
                    "value {i} is {}; finite, or -inf right after a burst",
                    k.phase_best_fitness[i]
                ),
            ));
        }
        for (field, genes) in [
            ("genes", &k.genes),
            ("team_genes", &k.team_genes),
            ("archive_genes", &k.archive_genes),
            ("best_genes", &k.best_genes),
        ] {
            if let Some(i) = genes.iter().position(|g| !g.is_finite()) {
                return Err(c.bad(field, format!("gene {i} is {}; genes are finite", genes[i])));
            }
        }
        if let Some(s) = self.epoch
            && s.summarized
        {
            ensure!(
                c,
                k.next_global_iteration == self.clock_end,
                "next_global_iteration",
                "{}; the epochs before end at global iteration {}",
                k.next_global_iteration,
                self.clock_end
            );
        }
        Ok(())
    }
}
