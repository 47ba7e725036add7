//! Where a delivered rock's time goes, from one run's test simulation: the iterations from
//! detection to evaluation and from evaluation to delivery, how many relays carried its
//! data, the agent-iterations spent per delivered rock in each activity, and how much of
//! the base lies within the lander's direct range. This is the decomposition that says which
//! mechanic makes the task easy or hard.
//!
//! Everything comes from the stored log: `/run` (the comm range, from its config),
//! `/world` (base size, lander, valued rocks), `/epochs` (activity counts), `/events`
//! (evaluations and deliveries; the evaluated rocks never delivered, by distance from the
//! lander) and, where recorded, `/frames` (when the rock's detector
//! first detected with the rock in its field of view).

use std::collections::BTreeMap;

use redrock_schemas::{LogMessage, ReadError, Record, RunSource, TopicSet, Validator, proto};
use serde::Serialize;

/// Median and 90th percentile of a sample (nearest rank), with its size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Values.
    pub n: usize,
    /// Median (nearest rank: the ceil(n/2)-th smallest).
    pub median: Option<u32>,
    /// 90th percentile (nearest rank: the ceil(0.9 n)-th smallest).
    pub p90: Option<u32>,
}

impl Spread {
    fn of(mut v: Vec<u32>) -> Self {
        v.sort_unstable();
        let rank = |q: f64| -> Option<u32> {
            if v.is_empty() {
                None
            } else {
                let k = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
                Some(v[k - 1])
            }
        };
        Self {
            n: v.len(),
            median: rank(0.5),
            p90: rank(0.9),
        }
    }
}

/// Width of the distance bins of [`Stranded`], in voxels.
pub const STRANDED_BIN_VOXELS: u32 = 50;

/// Valued rocks evaluated in the test simulation whose data never reached the lander, and
/// how far from the lander they lay (Euclidean distance from the lander to the rock's base
/// voxel).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stranded {
    /// Distinct valued rocks evaluated (each counted at its first evaluation).
    pub evaluated: usize,
    /// Of them, those never delivered.
    pub never_delivered: usize,
    /// Of those, the ones within the lander's communication range.
    pub within_range: usize,
    /// Histogram: `[from, to)` voxels from the lander and the count, in bins of
    /// [`STRANDED_BIN_VOXELS`] up to the farthest.
    pub by_distance: Vec<DistanceBin>,
}

/// One bin of [`Stranded::by_distance`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct DistanceBin {
    /// Lower edge, voxels (inclusive).
    pub from_voxels: u32,
    /// Upper edge, voxels (exclusive).
    pub to_voxels: u32,
    /// Rocks in it.
    pub rocks: usize,
}

/// Agent-iterations per delivered rock, by activity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PerRock {
    /// Detect (MO0).
    pub detect: f64,
    /// Evaluate chosen by the controller (MO1), without committed flights.
    pub evaluate_chosen: f64,
    /// Evaluation flights a detection committed the detector to (`model.discovery =
    /// "algorithm"`).
    pub evaluate_committed: f64,
    /// Communicate chosen (MO3).
    pub communicate: f64,
    /// Sends of evaluation data at the top of an iteration, beside its activity (not
    /// iterations of their own).
    pub auto_communications: f64,
    /// Exploration moves.
    pub moves: f64,
    /// Forced flights to the lander and back to work.
    pub recharge: f64,
    /// Idle (docked, depleted, or nothing to do).
    pub idle: f64,
}

/// One run's decomposition.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cycle {
    /// The file.
    pub file: String,
    /// heuristic, conventional or cone.
    pub method: String,
    /// Heuristic group type (empty for NE).
    pub group: String,
    /// Degree of structure.
    pub structure: u32,
    /// Test RRVG (from `/epochs`).
    pub rrvg: u32,
    /// Delivery events of the test simulation.
    pub delivered: usize,
    /// Valued rocks on the base.
    pub valued_rocks: u32,
    /// Per delivered rock: iterations from its detection to its evaluation. Exact from
    /// the detection events (schema 1.3: the detect of the rock's detector that made it a
    /// target); in older files an upper bound from the frames (the first detect of the
    /// detector whose field-of-view patch covered the rock: its detection, or an earlier
    /// miss); `None` with neither.
    pub detection_to_evaluation: Option<Spread>,
    /// Where `detection_to_evaluation` comes from: "detection events" (exact), "frames"
    /// (an upper bound), or "none".
    pub detection_source: &'static str,
    /// Delivered rocks whose detection is not in the frames (no detect of their detector
    /// covered them before the evaluation: frames thinned by a stride, or none recorded).
    pub detection_not_found: usize,
    /// Delivered rocks evaluated by an agent other than their detector (a shared target).
    pub evaluated_by_another: usize,
    /// Deliveries whose evaluation event is not in the log (left out as invalid): not in
    /// the two spreads.
    pub deliveries_without_evaluation: usize,
    /// Per delivered rock: iterations from its evaluation to its delivery.
    pub evaluation_to_delivery: Spread,
    /// Delivered by the evaluator itself, no relay.
    pub direct: usize,
    /// Delivered through at least one other agent.
    pub relayed: usize,
    /// Mean agents between evaluator and lander (relays, plus the deliverer when it is not
    /// the evaluator).
    pub mean_hops: f64,
    /// Agent-iterations per delivered rock, by activity.
    pub per_rock: Option<PerRock>,
    /// Share of the base's cells within the lander's communication range.
    pub base_in_range: f64,
    /// Share of the valued rocks within it.
    pub valued_in_range: Option<f64>,
    /// Evaluated rocks whose data never reached the lander.
    pub stranded: Stranded,
}

/// Errors of the decomposition.
#[derive(Debug, thiserror::Error)]
pub enum CycleError {
    /// The file cannot be read.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// Something the decomposition needs is missing.
    #[error("{file}: {what}")]
    Missing {
        /// The file.
        file: String,
        /// What is missing.
        what: String,
        /// What the reader lost on the way (a cut file, messages left out): then the
        /// missing part may be in the lost tail.
        lost: Vec<String>,
    },
}

/// The decomposition and, if the file was cut or a message left out, what was lost.
pub type CycleResult = Result<(Cycle, Vec<String>), CycleError>;

/// Reads the comm range from a run's recorded config.
fn comm_range(config_toml: &str) -> Option<f64> {
    let t: toml::Table = toml::from_str(config_toml).ok()?;
    t.get("agents")?.get("comm_range_voxels")?.as_float()
}

/// The decomposition of `source`'s test simulation.
pub fn cycle(source: &RunSource) -> CycleResult {
    let file = source.path().display().to_string();
    let missing = |what: &str, lost: &[String]| CycleError::Missing {
        file: file.clone(),
        what: what.to_owned(),
        lost: lost.to_vec(),
    };
    let filter = TopicSet {
        run: true,
        world: true,
        epochs: true,
        events: true,
        frames: true,
        ..TopicSet::NONE
    };
    let mut reader = source.open(filter, None)?.validated(Validator::new());
    let (mut run, mut world, mut summary) = (None, None, None);
    let (mut evaluations, mut deliveries) = (Vec::new(), Vec::new());
    // Per (detector, cell), the iteration of the detection that made the rock its target.
    let mut detected: BTreeMap<(u32, u32), u32> = BTreeMap::new();
    let mut detection_events = false;
    // Per agent, its detect iterations in the test simulation: (iteration, x, y, half the
    // patch width). The patch is the k x k base cells centred under the agent, k^2 its FOV.
    let mut detects: BTreeMap<u32, Vec<(u32, u32, u32, u32)>> = BTreeMap::new();
    let mut frames = false;
    let mut prev_fov: Option<(u32, Vec<u32>)> = None;
    let mut warnings = Vec::new();
    for msg in reader.by_ref() {
        match msg {
            Ok(LogMessage { record, .. }) => match record {
                Record::Run(r) => run = Some(r),
                Record::World(w) if w.test => world = Some(w),
                Record::Epoch(e) if e.test => summary = Some(e),
                Record::Event(e) if e.test => match e.kind() {
                    proto::EventKind::Evaluation => evaluations.push(e),
                    proto::EventKind::Delivery => deliveries.push(e),
                    proto::EventKind::Detection => {
                        detection_events = true;
                        let size = world.as_ref().map_or(0, |w: &proto::World| w.size_voxels);
                        detected
                            .entry((e.agent, e.rock_x_voxels + e.rock_y_voxels * size))
                            .or_insert(e.iteration);
                    }
                    _ => {}
                },
                Record::Frame(f) if f.test => {
                    frames = true;
                    // A detect scans the view sampled before the controller chose its next
                    // FOV; a frame holds the FOV after the choice. So the patch of a detect
                    // at iteration t has the previous frame's FOV (this frame's, at the first
                    // iteration or when frames are thinned).
                    let previous = prev_fov
                        .as_ref()
                        .filter(|(t, _)| t + 1 == f.iteration)
                        .map(|(_, v)| v);
                    for (k, act) in f.activity.iter().enumerate() {
                        if *act == proto::Activity::Detect as i32 {
                            let at = |v: &[u32]| v.get(k).copied().unwrap_or(0);
                            let fov = previous.map_or_else(|| at(&f.fov_voxels), |v| at(v));
                            let half = (f64::from(fov).sqrt() as u32).saturating_sub(1) / 2;
                            detects.entry(k as u32).or_default().push((
                                f.iteration,
                                at(&f.x_voxels),
                                at(&f.y_voxels),
                                half,
                            ));
                        }
                    }
                    prev_fov = Some((f.iteration, f.fov_voxels));
                }
                _ => {}
            },
            Err(e) if e.is_damage() => {
                warnings.push(e.to_string());
                break;
            }
            Err(e) => return Err(e.into()),
        }
    }
    warnings.extend(
        reader
            .into_validator()
            .into_integrity()
            .warnings(source.path()),
    );
    let run = run.ok_or_else(|| missing("no /run record", &warnings))?;
    let world = world.ok_or_else(|| missing("no test simulation /world", &warnings))?;
    let summary =
        summary.ok_or_else(|| missing("no test simulation summary in /epochs", &warnings))?;
    if deliveries.is_empty() && summary.rrvg > 0 {
        return Err(missing(
            "no /events for the test simulation (record it with --record events or frames)",
            &warnings,
        ));
    }
    // Evaluation iteration per rock cell (a rock is evaluated with value 1 once).
    let size = world.size_voxels;
    let cell = |e: &proto::Event| e.rock_x_voxels + e.rock_y_voxels * size;
    let evaluated: BTreeMap<u32, &proto::Event> =
        evaluations.iter().map(|e| (cell(e), e)).collect();
    let mut to_delivery = Vec::new();
    let mut to_evaluation = Vec::new();
    let (mut direct, mut relayed, mut hops, mut by_another, mut not_found) = (0, 0, 0usize, 0, 0);
    let mut without_evaluation = 0;
    for d in &deliveries {
        let hop = d.relays.len() + usize::from(d.agent != d.evaluator);
        hops += hop;
        if hop == 0 {
            direct += 1;
        } else {
            relayed += 1;
        }
        let Some(e) = evaluated.get(&cell(d)) else {
            without_evaluation += 1;
            continue;
        };
        to_delivery.push(d.iteration.saturating_sub(e.iteration));
        if e.detector != e.evaluator {
            by_another += 1;
        }
        let covers = |&&(t, x, y, half): &&(u32, u32, u32, u32)| {
            t <= e.iteration
                && x.abs_diff(e.rock_x_voxels) <= half
                && y.abs_diff(e.rock_y_voxels) <= half
        };
        let found = if detection_events {
            detected
                .get(&(e.detector, cell(e)))
                .copied()
                .filter(|&t| t <= e.iteration)
        } else {
            detects
                .get(&e.detector)
                .and_then(|its| its.iter().find(covers))
                .map(|&(t, ..)| t)
        };
        match found {
            Some(t) => to_evaluation.push(e.iteration - t),
            None => not_found += 1,
        }
    }
    let delivered = deliveries.len();
    let sum = |v: &[u32]| v.iter().map(|&x| f64::from(x)).sum::<f64>();
    let per_rock = (delivered > 0).then(|| {
        let n = delivered as f64;
        let committed = sum(&summary.iterations_evaluate_committed);
        PerRock {
            detect: sum(&summary.iterations_detect) / n,
            evaluate_chosen: (sum(&summary.iterations_evaluate) - committed) / n,
            evaluate_committed: committed / n,
            communicate: sum(&summary.iterations_communicate) / n,
            auto_communications: sum(&summary.auto_communications) / n,
            moves: sum(&summary.iterations_move) / n,
            recharge: sum(&summary.iterations_recharge) / n,
            idle: sum(&summary.iterations_idle) / n,
        }
    });
    let range = comm_range(&run.config_toml).ok_or_else(|| {
        missing(
            "no agents.comm_range_voxels in the recorded config",
            &warnings,
        )
    })?;
    let lander = [
        f64::from(world.lander_x_voxels),
        f64::from(world.lander_y_voxels),
        f64::from(world.lander_z_voxels),
    ];
    let within = |x: u32, y: u32| {
        let d = [
            f64::from(x) - lander[0],
            f64::from(y) - lander[1],
            -lander[2],
        ];
        d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= range * range
    };
    let mut in_range = 0u64;
    for y in 0..size {
        for x in 0..size {
            in_range += u64::from(within(x, y));
        }
    }
    let distance = |x: u32, y: u32| {
        let d = [
            f64::from(x) - lander[0],
            f64::from(y) - lander[1],
            -lander[2],
        ];
        (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
    };
    let delivered_cells: std::collections::BTreeSet<u32> = deliveries.iter().map(cell).collect();
    let never: Vec<&proto::Event> = evaluated
        .iter()
        .filter(|(c, _)| !delivered_cells.contains(c))
        .map(|(_, e)| *e)
        .collect();
    let mut by_distance: Vec<DistanceBin> = Vec::new();
    for e in &never {
        let bin =
            (distance(e.rock_x_voxels, e.rock_y_voxels) / f64::from(STRANDED_BIN_VOXELS)) as u32;
        while by_distance.len() <= bin as usize {
            let k = by_distance.len() as u32;
            by_distance.push(DistanceBin {
                from_voxels: k * STRANDED_BIN_VOXELS,
                to_voxels: (k + 1) * STRANDED_BIN_VOXELS,
                rocks: 0,
            });
        }
        by_distance[bin as usize].rocks += 1;
    }
    let stranded = Stranded {
        evaluated: evaluated.len(),
        never_delivered: never.len(),
        within_range: never
            .iter()
            .filter(|e| within(e.rock_x_voxels, e.rock_y_voxels))
            .count(),
        by_distance,
    };
    let valued_in_range = (!world.valued_rocks_omitted && !world.valued_rock_cells.is_empty())
        .then(|| {
            let k = world
                .valued_rock_cells
                .iter()
                .filter(|&&c| within(c % size, c / size))
                .count();
            k as f64 / world.valued_rock_cells.len() as f64
        });
    Ok((
        Cycle {
            file,
            method: crate::runs::method_name(run.method()).to_owned(),
            group: run.group_type.clone(),
            structure: run.structure,
            rrvg: summary.rrvg,
            delivered,
            valued_rocks: world.valued_rock_count,
            detection_to_evaluation: (detection_events || frames)
                .then(|| Spread::of(to_evaluation)),
            detection_source: if detection_events {
                "detection events"
            } else if frames {
                "frames"
            } else {
                "none"
            },
            detection_not_found: if detection_events || frames {
                not_found
            } else {
                0
            },
            evaluated_by_another: by_another,
            deliveries_without_evaluation: without_evaluation,
            evaluation_to_delivery: Spread::of(to_delivery),
            direct,
            relayed,
            mean_hops: if delivered > 0 {
                hops as f64 / delivered as f64
            } else {
                0.0
            },
            per_rock,
            base_in_range: in_range as f64 / f64::from(size).powi(2),
            valued_in_range,
            stranded,
        },
        warnings,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles() {
        // 1..=10: the median is the 5th value, the 90th percentile the 9th.
        let s = Spread::of((1..=10).rev().collect());
        assert_eq!((s.n, s.median, s.p90), (10, Some(5), Some(9)));
        let s = Spread::of(vec![7]);
        assert_eq!((s.median, s.p90), (Some(7), Some(7)));
        assert_eq!(Spread::of(Vec::new()).median, None);
    }
}
