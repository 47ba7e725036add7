//! Synthetic but well-formed run files, for benchmarks and tests of the readers (analysis,
//! replay) without linking the simulator. Agents random-walk, activities and events are
//! drawn from a fixed-seed generator, and every epoch summary agrees with its frames, so
//! integrity checks and the validation step ([`crate::validate`]) pass. Not a model of the task: use `redrock-sim` for science.

use std::path::{Path, PathBuf};

use crate::writer::{RunWriter, WriteError};
use crate::{SCHEMA_VERSION, proto};

/// What to write.
#[derive(Debug, Clone, Copy)]
pub struct SyntheticRun {
    /// Explorers.
    pub agents: u32,
    /// Iterations per epoch.
    pub iterations: u32,
    /// Epochs: 1 writes a heuristic-like run (its one epoch is the test simulation); more
    /// write an evolution-like run of 10 epochs per generation, the last one the test.
    pub epochs: u32,
    /// Record `/frames` and `/events` (else summaries only).
    pub frames: bool,
    /// Generator seed.
    pub seed: u64,
}

impl Default for SyntheticRun {
    fn default() -> Self {
        Self {
            agents: 100,
            iterations: 2500,
            epochs: 1,
            frames: true,
            seed: 1,
        }
    }
}

/// `SplitMix64`: tiny, seedable, good enough for fixtures.
struct Gen(u64);

impl Gen {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: u32) -> u32 {
        (self.next() % u64::from(n.max(1))) as u32
    }
}

const SIZE: u32 = 200;

/// An epoch summary whose every per-agent column holds `n` zeros (the rest default): the
/// shape the validator wants, for tests to fill in.
#[must_use]
pub fn per_agent_summary(n: usize) -> proto::EpochSummary {
    proto::EpochSummary {
        iterations_detect: vec![0; n],
        iterations_evaluate: vec![0; n],
        iterations_move: vec![0; n],
        iterations_communicate: vec![0; n],
        iterations_recharge: vec![0; n],
        iterations_idle: vec![0; n],
        energy_final_units: vec![0.0; n],
        credit: vec![0.0; n],
        rocks_detected: vec![0; n],
        rocks_evaluated: vec![0; n],
        rocks_delivered: vec![0; n],
        rocks_rejected: vec![0; n],
        recharges: vec![0; n],
        fov_final_voxels: vec![0; n],
        auto_communications: vec![0; n],
        iterations_evaluate_committed: vec![0; n],
        ..Default::default()
    }
}

/// A small run (10 agents, `iterations` iterations, frames) at `dir/run.mcap`, and a copy
/// cut at two thirds at `dir/cut.mcap` (a killed run's file as a reader sees it): the
/// fixtures of the readers' exit-code tests. Returns both paths.
///
/// # Errors
/// When either file cannot be written.
pub fn run_and_cut(dir: &Path, iterations: u32) -> Result<(PathBuf, PathBuf), WriteError> {
    let spec = SyntheticRun {
        agents: 10,
        iterations,
        ..SyntheticRun::default()
    };
    let run = write(&dir.join("run.mcap"), &spec)?;
    let cut = dir.join("cut.mcap");
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| WriteError::Io { path, source }
    };
    let bytes = std::fs::read(&run).map_err(io(&run))?;
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).map_err(io(&cut))?;
    Ok((run, cut))
}

/// Writes `spec` to `path` (via `<path>.partial`, like every redrock writer).
pub fn write(path: &Path, spec: &SyntheticRun) -> Result<PathBuf, WriteError> {
    let mut g = Gen(spec.seed);
    let mut w = RunWriter::create(path)?;
    let evolution = spec.epochs > 1;
    w.write_run(&proto::RunInfo {
        schema_version: Some(SCHEMA_VERSION),
        redrock_version: "synthetic".to_owned(),
        method: if evolution {
            proto::Method::Cone
        } else {
            proto::Method::Heuristic
        } as i32,
        group_type: if evolution { String::new() } else { "Q".into() },
        structure: 5,
        seed: spec.seed,
        config_toml: "[synthetic]\nfixture = true\n".to_owned(),
        record_level: if spec.frames {
            proto::RecordLevel::Frames
        } else {
            proto::RecordLevel::Summary
        } as i32,
        frame_stride: 1,
        agent_count: spec.agents,
        world_size_voxels: SIZE,
        iterations_per_epoch: spec.iterations,
        log_time_nanos_per_iteration: crate::LOG_TIME_NANOS_PER_ITERATION,
        agent_types: Vec::new(),
        frame_generations: 0,
    })?;
    let n = spec.agents as usize;
    let mut global = 0u64;
    for e in 0..spec.epochs {
        let test = e + 1 == spec.epochs;
        let (generation, epoch) = if evolution { (e / 10, e % 10) } else { (0, 0) };
        let mut cells: Vec<u32> = (0..10_000).map(|_| g.below(SIZE * SIZE)).collect();
        cells.sort_unstable();
        cells.dedup();
        w.write_world(&proto::World {
            generation,
            epoch,
            test,
            size_voxels: SIZE,
            lander_x_voxels: SIZE / 2,
            lander_y_voxels: SIZE / 2,
            lander_z_voxels: 0,
            centroids: Vec::new(),
            rock_count: SIZE * SIZE,
            valued_rock_count: cells.len() as u32,
            valued_rocks_omitted: !spec.frames,
            valued_rock_cells: if spec.frames {
                cells.clone()
            } else {
                Vec::new()
            },
            first_global_iteration: global,
        })?;
        let mut pos: Vec<[u32; 3]> = (0..n)
            .map(|_| [g.below(SIZE), g.below(SIZE), g.below(SIZE)])
            .collect();
        let mut counts = vec![[0u32; 6]; n];
        let mut rrvg = 0u32;
        let mut frame = proto::Frame {
            generation,
            epoch,
            test,
            ..Default::default()
        };
        let mut acts = vec![0i32; n];
        for it in 0..spec.iterations {
            for (a, p) in pos.iter_mut().enumerate() {
                for c in p.iter_mut() {
                    *c = (*c + g.below(7) + SIZE - 3) % SIZE;
                }
                let act = g.below(6);
                counts[a][act as usize] += 1;
                acts[a] = act as i32;
            }
            if spec.frames {
                // Two events per iteration: an evaluation and, every other iteration, a
                // delivery through a relay.
                let cell = cells[g.below(cells.len() as u32) as usize];
                let event = |kind: proto::EventKind, agent: u32| proto::Event {
                    generation,
                    epoch,
                    test,
                    iteration: it,
                    kind: kind as i32,
                    agent,
                    rock_x_voxels: cell % SIZE,
                    rock_y_voxels: cell / SIZE,
                    rock_value: 1,
                    detector: agent,
                    evaluator: agent,
                    relays: Vec::new(),
                    energy_units: 0.0,
                    energy_reward_units: 0.0,
                };
                let agent = g.below(spec.agents);
                w.write_event(global, &event(proto::EventKind::Evaluation, agent))?;
                if it % 2 == 0 {
                    rrvg += 1;
                    let mut d = event(proto::EventKind::Delivery, g.below(spec.agents));
                    d.relays = vec![g.below(spec.agents)];
                    d.evaluator = agent;
                    w.write_event(global, &d)?;
                }
                frame.iteration = it;
                frame.rrvg = rrvg;
                frame.x_voxels = pos.iter().map(|p| p[0]).collect();
                frame.y_voxels = pos.iter().map(|p| p[1]).collect();
                frame.z_voxels = pos.iter().map(|p| p[2]).collect();
                frame.activity.clone_from(&acts);
                frame.energy_deciunits = (0..n).map(|_| 5000 + g.below(5000)).collect();
                frame.fov_voxels = (0..n)
                    .map(|_| [1, 9, 25, 49][g.below(4) as usize])
                    .collect();
                w.write_frame(global, &frame)?;
            }
            global += 1;
        }
        let col = |k: usize| counts.iter().map(|c| c[k]).collect::<Vec<u32>>();
        w.write_epoch(
            global - 1,
            &proto::EpochSummary {
                generation,
                epoch,
                test,
                iterations: spec.iterations,
                rrvg,
                iterations_detect: col(0),
                iterations_evaluate: col(1),
                iterations_move: col(2),
                iterations_communicate: col(3),
                iterations_recharge: col(4),
                iterations_idle: col(5),
                energy_final_units: vec![500.0; n],
                credit: vec![1.0; n],
                fov_final_voxels: vec![9; n],
                ..per_agent_summary(n)
            },
        )?;
        if evolution && (epoch == 9 || test) {
            w.write_generation(
                global - 1,
                &proto::GenerationSummary {
                    generation,
                    method: proto::Method::Cone as i32,
                    subpopulation_fitness_mean: vec![1.0; n],
                    subpopulation_fitness_max: vec![1.0; n],
                    deployed_rrvg: rrvg,
                    // Every agent ends at FOV 9 (fov_final_voxels above).
                    deployed_fov_counts: vec![0, spec.agents, 0, 0],
                    deployed_detectors: spec.agents / 4,
                    deployed_evaluators: spec.agents / 4,
                    deployed_communicators: spec.agents / 4,
                    deployed_unspecialized: spec.agents - 3 * (spec.agents / 4),
                    ..Default::default()
                },
            )?;
        }
    }
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reader::RunReader;
    use crate::topic::{Record, TopicSet};

    #[test]
    fn summaries_agree_with_frames() {
        let dir = tempfile::tempdir().unwrap();
        let spec = SyntheticRun {
            agents: 7,
            iterations: 40,
            epochs: 12,
            ..SyntheticRun::default()
        };
        let path = write(&dir.path().join("s.mcap"), &spec).unwrap();
        let mut counts = [[0u32; 6]; 7];
        let mut epochs = 0;
        let mut reader = RunReader::open(&path, TopicSet::ALL)
            .unwrap()
            .validated(crate::validate::Validator::new());
        for m in reader.by_ref() {
            match m.unwrap().record {
                Record::Frame(f) if f.test => {
                    for (a, &act) in f.activity.iter().enumerate() {
                        counts[a][act as usize] += 1;
                    }
                }
                Record::Epoch(e) => {
                    epochs += 1;
                    if e.test {
                        let detect: Vec<u32> = counts.iter().map(|c| c[0]).collect();
                        assert_eq!(e.iterations_detect, detect);
                        let idle: Vec<u32> = counts.iter().map(|c| c[5]).collect();
                        assert_eq!(e.iterations_idle, idle);
                    }
                }
                _ => {}
            }
        }
        assert_eq!(epochs, 12);
        assert!(reader.integrity().is_clean(), "{:#?}", reader.integrity());
    }
}
