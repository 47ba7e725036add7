//! The best evaluated controller of each unit of a population and ESP's stagnation rule
//! (Gomez and Miikkulainen 1997, the operator section 4.1 cites for its "burst" mutation).
//!
//! A unit is what selection works on as one evolving whole: conventional NE's population
//! (one unit), or one CONE sub-population (one unit per agent). Random search has none. Each
//! unit keeps the best controller it has evaluated, as it was evaluated (conventional NE: a
//! genotype by its mean lifetime credit; CONE: the 10 neurons agent i used together in the
//! lifetime epoch in which it earned the most), and ESP's "phase best": the best since the
//! unit's last burst. When the phase best has not improved for
//! `evolution.burst_stagnation_generations` generations, the unit bursts: its next
//! population is the best controller plus Cauchy noise on every weight (no recombination),
//! and the phase starts again.

use redrock_schemas::proto;

use crate::evolution::{cauchy_quantile, flatten, unflatten};
use crate::neural::{GENES, HIDDEN, Neuron};
use crate::rng::SimRng;
use rand::RngExt;

/// One unit's best evaluated controller and its stagnation state.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Unit {
    /// Fitness of `best` (-inf before any evaluation).
    pub(super) best_fitness: f64,
    /// The best evaluated controller's hidden neurons in slot order (empty before any).
    pub(super) best: Vec<Neuron>,
    /// Best fitness since the last burst (-inf right after one, and before any evaluation).
    pub(super) phase_best: f64,
    /// Generations since `phase_best` last improved.
    pub(super) stagnant: u32,
}

impl Unit {
    fn new() -> Self {
        Self {
            best_fitness: f64::NEG_INFINITY,
            best: Vec::new(),
            phase_best: f64::NEG_INFINITY,
            stagnant: 0,
        }
    }
}

/// A unit's best controller of one generation: its fitness and its neurons in slot order.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Candidate {
    pub(super) fitness: f64,
    pub(super) neurons: Vec<Neuron>,
}

impl Candidate {
    /// Keeps `fitness`/`neurons` if it beats what is held (the first of equals stays).
    pub(super) fn offer(
        held: &mut Option<Self>,
        fitness: f64,
        neurons: impl FnOnce() -> Vec<Neuron>,
    ) {
        if fitness.is_finite() && held.as_ref().is_none_or(|h| fitness > h.fitness) {
            *held = Some(Self {
                fitness,
                neurons: neurons(),
            });
        }
    }
}

/// What one generation did to one unit, for its `/generations` record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Observed {
    pub(super) best_fitness: f64,
    pub(super) stagnant: u32,
    pub(super) burst: bool,
}

/// The best controllers of every unit of a run.
#[derive(Debug, Clone, PartialEq, Default)]
pub(super) struct BestControllers {
    pub(super) units: Vec<Unit>,
}

impl BestControllers {
    /// `units` units, nothing evaluated yet.
    pub(super) fn new(units: usize) -> Self {
        Self {
            units: (0..units).map(|_| Unit::new()).collect(),
        }
    }

    /// Folds one generation's best controller of each unit in (`None`: the unit evaluated
    /// nothing) and applies the stagnation rule: with `stagnation_generations` (burst on), a
    /// unit whose phase best has not improved for that many generations bursts, and its
    /// phase starts again.
    pub(super) fn observe(
        &mut self,
        candidates: Vec<Option<Candidate>>,
        stagnation_generations: Option<u32>,
    ) -> Vec<Observed> {
        debug_assert_eq!(candidates.len(), self.units.len());
        self.units
            .iter_mut()
            .zip(candidates)
            .map(|(u, c)| {
                match c {
                    Some(c) => {
                        let improved = c.fitness > u.phase_best;
                        if c.fitness > u.best_fitness {
                            u.best_fitness = c.fitness;
                            u.best = c.neurons;
                        }
                        if improved {
                            u.phase_best = c.fitness;
                            u.stagnant = 0;
                        } else {
                            u.stagnant += 1;
                        }
                    }
                    None => u.stagnant += 1,
                }
                let observed = Observed {
                    best_fitness: u.best_fitness,
                    stagnant: u.stagnant,
                    burst: stagnation_generations.is_some_and(|n| u.stagnant >= n)
                        && !u.best.is_empty(),
                };
                if observed.burst {
                    u.phase_best = f64::NEG_INFINITY;
                    u.stagnant = 0;
                }
                observed
            })
            .collect()
    }

    /// The state as a checkpoint carries it: best genes, best fitness, phase best,
    /// stagnant generations.
    pub(super) fn to_checkpoint(&self) -> (Vec<f32>, Vec<f64>, Vec<f64>, Vec<u32>) {
        (
            self.units.iter().flat_map(|u| flatten(&u.best)).collect(),
            self.units.iter().map(|u| u.best_fitness).collect(),
            self.units.iter().map(|u| u.phase_best).collect(),
            self.units.iter().map(|u| u.stagnant).collect(),
        )
    }

    /// The state of `units` units from a checkpoint; `None` if it does not hold it (a
    /// checkpoint of schema 1.4 or later past generation 0 always does).
    pub(super) fn from_checkpoint(c: &proto::Checkpoint, units: usize) -> Option<Self> {
        if units == 0 {
            return Some(Self::default());
        }
        let n = c.best_fitness.len();
        if n != units
            || c.phase_best_fitness.len() != n
            || c.stagnant_generations.len() != n
            || c.best_genes.len() != n * HIDDEN * GENES
        {
            return None;
        }
        let neurons = unflatten(&c.best_genes)?;
        Some(Self {
            units: neurons
                .chunks(HIDDEN)
                .enumerate()
                .map(|(i, best)| Unit {
                    best_fitness: c.best_fitness[i],
                    best: best.to_vec(),
                    phase_best: c.phase_best_fitness[i],
                    stagnant: c.stagnant_generations[i],
                })
                .collect(),
        })
    }
}

/// ESP's `perturb` (its `deltify` applies it to every neuron of a sub-population): `center`
/// plus Cauchy noise of `scale` on every weight, clamped to `[-limit, limit]`.
pub(super) fn perturbed(center: &Neuron, scale: f64, limit: f64, rng: &mut SimRng) -> Neuron {
    std::array::from_fn(|k| {
        let noise = cauchy_quantile(rng.random::<f64>(), scale);
        (f64::from(center[k]) + noise).clamp(-limit, limit) as f32
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A candidate whose every weight is its fitness, so where it went can be read off.
    fn candidate(f: f64) -> Candidate {
        Candidate {
            fitness: f,
            neurons: vec![[f as f32; GENES]; HIDDEN],
        }
    }

    /// The rule, by hand: with N = 3 a unit whose generation bests are 5, 4, 5, 5 bursts
    /// after the fourth (three generations no better than 5); its phase then starts again,
    /// so the next generation's best, 1, improves it although it is below the best so far,
    /// which stays 5 with its controller.
    #[test]
    fn a_unit_bursts_after_n_generations_without_improvement() {
        let mut b = BestControllers::new(1);
        let mut seen = Vec::new();
        for f in [5.0, 4.0, 5.0, 5.0, 1.0, 0.5, 0.5, 0.5] {
            let o = b.observe(vec![Some(candidate(f))], Some(3))[0];
            seen.push((o.stagnant, o.burst, o.best_fitness));
        }
        assert_eq!(
            seen,
            vec![
                (0, false, 5.0),
                (1, false, 5.0),
                (2, false, 5.0),
                (3, true, 5.0),
                (0, false, 5.0),
                (1, false, 5.0),
                (2, false, 5.0),
                (3, true, 5.0),
            ]
        );
        // The kept controller is the evaluated one, copied: its weights are exactly 5.
        assert!(
            b.units[0]
                .best
                .iter()
                .flatten()
                .all(|&w| w.to_bits() == 5.0_f32.to_bits())
        );
        // Off: the counter runs on and nothing bursts.
        let mut b = BestControllers::new(1);
        for f in [5.0, 4.0, 4.0, 4.0, 4.0] {
            assert!(!b.observe(vec![Some(candidate(f))], None)[0].burst);
        }
        assert_eq!(b.units[0].stagnant, 4);
    }

    #[test]
    fn the_state_round_trips_through_a_checkpoint() {
        let mut b = BestControllers::new(3);
        b.observe(
            vec![Some(candidate(2.0)), None, Some(candidate(-1.0))],
            Some(1),
        );
        b.observe(
            vec![
                Some(candidate(1.0)),
                Some(candidate(3.0)),
                Some(candidate(-1.0)),
            ],
            Some(1),
        );
        let (best_genes, best_fitness, phase_best_fitness, stagnant_generations) =
            b.to_checkpoint();
        let c = proto::Checkpoint {
            best_genes,
            best_fitness,
            phase_best_fitness,
            stagnant_generations,
            ..Default::default()
        };
        assert_eq!(BestControllers::from_checkpoint(&c, 3), Some(b.clone()));
        assert_eq!(BestControllers::from_checkpoint(&c, 2), None);
        assert!(b.units[0].phase_best == f64::NEG_INFINITY, "unit 0 burst");
    }
}
