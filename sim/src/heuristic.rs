//! The heuristic controller (Table 3): each agent type picks its activity with fixed
//! probabilities.

use rand::Rng;

use crate::groups::AgentType;
use crate::rng::SimRng;
use crate::sim::{CHOICES, Controller, Decision, Observation};
use redrock_schemas::config::{Config, fov_index};

/// Probabilistic controller for a group of typed agents.
#[derive(Debug, Clone)]
pub struct Heuristic {
    /// Cumulative thresholds (scaled to 2^32) for detect, evaluate, move per agent.
    thresholds: Vec<[u64; 3]>,
    fov_index: usize,
}

impl Heuristic {
    /// A controller for `types[i]` of each agent, with the probabilities and FOV of
    /// `config` (`heuristic.fov_voxels` resolved: it may name the neural initial FOV).
    #[must_use]
    pub fn new(config: &Config, types: &[AgentType]) -> Self {
        let cfg = &config.heuristic;
        let scale = |p: [f64; 4]| {
            let mut acc = 0.0;
            [0, 1, 2].map(|k| {
                acc += p[k];
                (acc * 4_294_967_296.0).round() as u64
            })
        };
        let thresholds = types
            .iter()
            .map(|t| match t {
                AgentType::Detector => scale(cfg.detector),
                AgentType::Evaluator => scale(cfg.evaluator),
                AgentType::Communicator => scale(cfg.communicator),
            })
            .collect();
        Self {
            thresholds,
            fov_index: fov_index(config.heuristic_fov_voxels()).unwrap_or(1),
        }
    }
}

impl Controller for Heuristic {
    fn decide(&mut self, agent: u32, _obs: &Observation<'_>, rng: &mut SimRng) -> Decision {
        let draw = u64::from(rng.next_u32());
        let t = &self.thresholds[agent as usize];
        let k = t.iter().position(|&c| draw < c).unwrap_or(3);
        Decision {
            activity: CHOICES[k],
            fov_index: Some(self.fov_index),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::rng_for;
    use crate::sim::Activity;

    #[test]
    fn choice_frequencies_follow_table_3() {
        let config = Config::default();
        let cfg = &config.heuristic;
        let mut h = Heuristic::new(&config, &[AgentType::Detector, AgentType::Communicator]);
        let mut rng = rng_for(1, 0, 0, 0);
        let obs = Observation {
            last_evaluation_value: 0.0,
            fov_index: 1,
            valued: &[],
        };
        for (agent, expect) in [(0u32, cfg.detector), (1, cfg.communicator)] {
            let mut counts = [0u32; 4];
            for _ in 0..100_000 {
                let a = h.decide(agent, &obs, &mut rng).activity;
                counts[a as usize] += 1;
                assert_ne!(a, Activity::Idle);
            }
            for k in 0..4 {
                let f = f64::from(counts[k]) / 100_000.0;
                assert!(
                    (f - expect[k]).abs() < 0.01,
                    "agent {agent} activity {k}: {f}"
                );
            }
        }
    }
}
