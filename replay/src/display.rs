//! What the replay shows, whatever draws it: the activity, rock-state and role colours, an
//! event's text, where an agent or a rock is drawn, a delivery's chain, and what the series
//! show of a frame. The rerun scene (`scene.rs`) and the Foxglove writer (`foxglove/`) both
//! draw from here, so the two outputs cannot tell a run differently.

use redrock_schemas::proto;
use redrock_schemas::roles::{ActivityIterations, Role, activity};

/// Activities as the annotation context names and colours them; class id = `Activity` value.
pub const ACTIVITIES: [(&str, [u8; 3]); 6] = [
    ("detect", [66, 135, 245]),
    ("evaluate", [245, 166, 35]),
    ("move", [160, 160, 160]),
    ("communicate", [171, 71, 188]),
    ("recharge", [38, 198, 218]),
    ("idle", [70, 70, 70]),
];

/// Rock states as the rocks' annotation context names and colours them.
pub const ROCK_STATES: [(&str, [u8; 3]); 3] = [
    ("valued rock", [230, 40, 40]),
    ("evaluated", [255, 200, 0]),
    ("delivered", [60, 220, 90]),
];

/// Roles as the composition series name and colour them (the activity colours), in
/// [`Role::index`] order; the inactive have no series.
pub const ROLES: [(&str, [u8; 3]); 4] = [
    ("detectors", ACTIVITIES[activity::DETECT].1),
    ("evaluators", ACTIVITIES[activity::EVALUATE].1),
    ("communicators", ACTIVITIES[activity::COMMUNICATE].1),
    ("unspecialized", ACTIVITIES[activity::MOVE].1),
];

/// Role index (as in [`ROLES`]) of activity counts so far by the > 50% rule of
/// `redrock_schemas::roles`; `None` while the agent has not been active.
fn role_index(c: &ActivityIterations) -> Option<usize> {
    let role = Role::of(c);
    (role != Role::Inactive).then(|| role.index())
}

/// An agent's role in the replayed epoch by the > 50% rule of `docs/model.md`, from its
/// summary (the counts `redrock-analyze roles` reads).
#[must_use]
pub fn role_of(summary: &proto::EpochSummary, agent: usize) -> &'static str {
    Role::of(&redrock_schemas::roles::iterations_of(summary, agent)).name()
}

/// An event as the event logs say it, with its level (`TRACE`, `DEBUG`, `INFO`, `WARN`).
pub(crate) fn event_text(e: &proto::Event) -> (String, &'static str) {
    let rock = format!("rock ({}, {})", e.rock_x_voxels, e.rock_y_voxels);
    match e.kind() {
        proto::EventKind::Detection => {
            (format!("agent {} detected valued {rock}", e.agent), "TRACE")
        }
        proto::EventKind::Evaluation => (
            format!(
                "agent {} evaluated valued {rock} (detected by agent {})",
                e.agent, e.detector
            ),
            "DEBUG",
        ),
        proto::EventKind::Delivery => (
            format!(
                "agent {} delivered {rock}, value {} (evaluator {}, detector {}, relays {:?})",
                e.agent, e.rock_value, e.evaluator, e.detector, e.relays
            ),
            "INFO",
        ),
        proto::EventKind::Recharge => (
            format!(
                "agent {} recharged +{:.1} to {:.1} energy units",
                e.agent, e.energy_reward_units, e.energy_units
            ),
            "DEBUG",
        ),
        proto::EventKind::Docked => (
            format!(
                "agent {} docked for the rest of the run at {:.1} energy units",
                e.agent, e.energy_units
            ),
            "WARN",
        ),
        proto::EventKind::Depleted => (
            format!("agent {} ran out of energy away from the lander", e.agent),
            "WARN",
        ),
        proto::EventKind::Unspecified => (format!("agent {}: unknown event", e.agent), "WARN"),
    }
}

/// The centre of voxel (x, y, z), where both outputs draw what stands in it.
pub(crate) fn voxel_center(x: u32, y: u32, z: u32) -> [f32; 3] {
    [x as f32 + 0.5, y as f32 + 0.5, z as f32 + 0.5]
}

/// Half the side of a square FOV footprint of `fov_voxels` base cells.
pub(crate) fn fov_half_side(fov_voxels: u32) -> f32 {
    (f64::from(fov_voxels).sqrt() as f32) / 2.0
}

/// The base cell (x + y * size) of an event's rock; `None` off the base (validated events
/// never are).
pub(crate) fn rock_cell(e: &proto::Event, size_voxels: u32) -> Option<u32> {
    (e.rock_x_voxels < size_voxels)
        .then(|| {
            e.rock_y_voxels
                .checked_mul(size_voxels)?
                .checked_add(e.rock_x_voxels)
        })
        .flatten()
}

/// A delivery's chain as drawn: evaluator, relays, deliverer (those with a known position),
/// then the lander.
pub(crate) fn delivery_chain(
    e: &proto::Event,
    positions: &[[f32; 3]],
    lander: [f32; 3],
) -> Vec<[f32; 3]> {
    std::iter::once(e.evaluator)
        .chain(e.relays.iter().copied())
        .chain(std::iter::once(e.agent))
        .filter_map(|a| positions.get(a as usize).copied())
        .chain(std::iter::once(lander))
        .collect()
}

/// Reads frame `f` into the agents' latest positions (new agents start at `lander`) and
/// their activity counts so far, as both outputs track them; returns the frame's agents.
pub(crate) fn read_frame(
    f: &proto::Frame,
    positions: &mut Vec<[f32; 3]>,
    activity_counts: &mut Vec<ActivityIterations>,
    lander: [f32; 3],
) -> usize {
    let n = f.x_voxels.len().min(f.y_voxels.len()).min(f.z_voxels.len());
    if positions.len() < n {
        positions.resize(n, lander);
    }
    for (a, p) in positions.iter_mut().take(n).enumerate() {
        *p = voxel_center(f.x_voxels[a], f.y_voxels[a], f.z_voxels[a]);
    }
    // The analyzer's count of the same frames (an unknown code is no activity).
    redrock_schemas::roles::count_frame(activity_counts, f);
    n
}

/// The delivery chains to draw at a frame of `iteration` with its own `links`, or `None` if
/// the frame is not drawn: before the range starting at `first` (its links are dropped), or
/// off the `stride` (its links wait in `deferred` for the next drawn frame).
pub(crate) fn links_to_draw(
    (first, stride): (u32, u32),
    iteration: u32,
    mut links: Vec<Vec<[f32; 3]>>,
    deferred: &mut Vec<Vec<[f32; 3]>>,
) -> Option<Vec<Vec<[f32; 3]>>> {
    if iteration < first {
        return None;
    }
    if !(iteration - first).is_multiple_of(stride.max(1)) {
        deferred.append(&mut links);
        return None;
    }
    links.append(deferred);
    Some(links)
}

/// What the series show of one frame, computed once for the rerun and the Foxglove outputs.
pub(crate) struct FrameStats {
    /// Each agent's activity slot (a missing or unknown code is idle).
    pub(crate) activities: Vec<usize>,
    /// Share of the frame's agents in each activity (`ACTIVITIES` order).
    pub(crate) activity_share: [f64; 6],
    /// Share of the active agents in each role so far (`ROLES` order).
    pub(crate) role_share: [f64; 4],
    /// Mean energy of the frame's agents.
    pub(crate) energy_mean_units: f64,
    /// Minimum energy of the frame's agents.
    pub(crate) energy_min_units: f64,
}

impl FrameStats {
    /// The statistics of frame `f` with `n` agents, whose activity counts so far (this frame
    /// included) are `so_far`.
    pub(crate) fn of(f: &proto::Frame, n: usize, so_far: &[ActivityIterations]) -> Self {
        // A missing or unknown code is drawn as idle (a negative one used to read as detect).
        let activities: Vec<usize> = (0..n)
            .map(|a| {
                f.activity
                    .get(a)
                    .and_then(|&code| activity::slot(code))
                    .unwrap_or(activity::IDLE)
            })
            .collect();
        let mut counts = [0u32; 6];
        for &a in &activities {
            counts[a] += 1;
        }
        let mut roles = [0u32; 4];
        for c in so_far {
            if let Some(r) = role_index(c) {
                roles[r] += 1;
            }
        }
        let active: u32 = roles.iter().sum();
        let energies: Vec<f64> = f
            .energy_deciunits
            .iter()
            .map(|&d| f64::from(d) / 10.0)
            .collect();
        Self {
            activities,
            activity_share: counts.map(|c| f64::from(c) / n.max(1) as f64),
            role_share: roles.map(|r| f64::from(r) / f64::from(active.max(1))),
            energy_mean_units: energies.iter().sum::<f64>() / energies.len().max(1) as f64,
            energy_min_units: energies
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min)
                .min(1e12),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn role_series_follow_the_role_order_and_the_activity_palette() {
        for role in &Role::ALL[..4] {
            assert!(ROLES[role.index()].0.starts_with(role.name()), "{role}");
        }
        assert_eq!(role_index(&[0, 0, 0, 0, 0, 9]), None);
        assert_eq!(role_index(&[0, 6, 4, 0, 0, 0]), Some(1));
        assert_eq!(role_index(&[0, 0, 4, 6, 0, 0]), Some(2));
        assert_eq!(ROLES[2].1, [171, 71, 188]);
    }
}
