//! The role rule of `docs/model.md`: an agent holds a role when it spent strictly more than
//! half of its lifetime (its active iterations) on that activity. It lives here, beside the
//! summaries it reads, so the simulator (deployed-team composition), the analyzer and the
//! replay apply one copy of it.

use crate::proto;

/// Iterations per activity of one agent, in the order of the `iterations_*` fields of
/// [`proto::EpochSummary`] and of the simulator's activities.
pub type ActivityIterations = [u32; 6];

/// Index of each activity in [`ActivityIterations`].
pub mod activity {
    /// Detecting rocks (MO0).
    pub const DETECT: usize = 0;
    /// Evaluating rocks (MO1).
    pub const EVALUATE: usize = 1;
    /// Exploring (MO2).
    pub const MOVE: usize = 2;
    /// Relaying or delivering (MO3).
    pub const COMMUNICATE: usize = 3;
    /// Forced flight to the lander.
    pub const RECHARGE: usize = 4;
    /// Inactive (energy depleted or not yet deployed); not part of the lifetime.
    pub const IDLE: usize = 5;

    /// The index of a `/frames` activity code; `None` for a code outside the enum.
    #[must_use]
    pub fn slot(code: i32) -> Option<usize> {
        usize::try_from(code).ok().filter(|&k| k <= IDLE)
    }
}

/// An agent's role by the > 50% rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Role {
    /// More than 50% of its lifetime detecting.
    Detector,
    /// More than 50% evaluating.
    Evaluator,
    /// More than 50% communicating.
    Communicator,
    /// Active, but no activity above 50% (moving and recharging make no role).
    Unspecialized,
    /// Never active: no lifetime, so no role.
    Inactive,
}

impl Role {
    /// The specialized roles, in the order the composition tables list them.
    pub const SPECIALIZED: [Role; 3] = [Role::Detector, Role::Evaluator, Role::Communicator];

    /// Every role, in [`Role::index`] order (the order of the composition counts in
    /// `/generations` and the replay's series).
    pub const ALL: [Role; 5] = [
        Role::Detector,
        Role::Evaluator,
        Role::Communicator,
        Role::Unspecialized,
        Role::Inactive,
    ];

    /// The role's position in [`Role::ALL`], for tables indexed by role.
    ///
    /// ```
    /// use redrock_schemas::roles::Role;
    /// assert!(Role::ALL.iter().enumerate().all(|(i, r)| r.index() == i));
    /// ```
    #[must_use]
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The role of an agent with these activity counts.
    ///
    /// ```
    /// use redrock_schemas::roles::Role;
    /// assert_eq!(Role::of(&[51, 0, 49, 0, 0, 900]), Role::Detector);
    /// // Exactly half is not a majority.
    /// assert_eq!(Role::of(&[50, 0, 50, 0, 0, 0]), Role::Unspecialized);
    /// assert_eq!(Role::of(&[0, 0, 0, 0, 0, 10]), Role::Inactive);
    /// ```
    #[must_use]
    pub fn of(iterations: &ActivityIterations) -> Role {
        let lifetime = lifetime(iterations);
        let majority = |i: usize| 2 * u64::from(iterations[i]) > lifetime;
        if lifetime == 0 {
            Role::Inactive
        } else if majority(activity::DETECT) {
            Role::Detector
        } else if majority(activity::EVALUATE) {
            Role::Evaluator
        } else if majority(activity::COMMUNICATE) {
            Role::Communicator
        } else {
            Role::Unspecialized
        }
    }

    /// Whether the role is a specialization.
    #[must_use]
    pub fn specialized(self) -> bool {
        matches!(self, Role::Detector | Role::Evaluator | Role::Communicator)
    }

    /// Lower-case name, as the tables, JSON and the replay's hover labels spell it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Role::Detector => "detector",
            Role::Evaluator => "evaluator",
            Role::Communicator => "communicator",
            Role::Unspecialized => "unspecialized",
            Role::Inactive => "inactive",
        }
    }
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Active iterations: everything but idle.
#[must_use]
pub fn lifetime(iterations: &ActivityIterations) -> u64 {
    iterations[..activity::IDLE]
        .iter()
        .map(|&x| u64::from(x))
        .sum()
}

/// Agent `agent`'s activity counts in an epoch summary (0 where a field is short).
#[must_use]
pub fn iterations_of(summary: &proto::EpochSummary, agent: usize) -> ActivityIterations {
    let get = |v: &[u32]| v.get(agent).copied().unwrap_or(0);
    [
        get(&summary.iterations_detect),
        get(&summary.iterations_evaluate),
        get(&summary.iterations_move),
        get(&summary.iterations_communicate),
        get(&summary.iterations_recharge),
        get(&summary.iterations_idle),
    ]
}

/// Adds one frame's activities to per-agent counts, growing `counts` to the frame's agents.
/// A code outside the `Activity` enum is not counted (it is no activity of the model).
pub fn count_frame(counts: &mut Vec<ActivityIterations>, frame: &proto::Frame) {
    if counts.len() < frame.activity.len() {
        counts.resize(frame.activity.len(), [0; 6]);
    }
    for (row, &code) in counts.iter_mut().zip(&frame.activity) {
        if let Some(slot) = activity::slot(code) {
            row[slot] = row[slot].saturating_add(1);
        }
    }
}

/// Every agent's activity counts in an epoch summary.
#[must_use]
pub fn all_iterations_of(summary: &proto::EpochSummary) -> Vec<ActivityIterations> {
    (0..summary.iterations_detect.len())
        .map(|a| iterations_of(summary, a))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_majority_wins_and_half_is_not_one() {
        assert_eq!(Role::of(&[0, 6, 4, 0, 0, 0]), Role::Evaluator);
        assert_eq!(Role::of(&[0, 0, 1, 2, 0, 0]), Role::Communicator);
        assert_eq!(Role::of(&[0, 5, 0, 5, 0, 0]), Role::Unspecialized);
        // Recharge is lifetime but no role; idle is not lifetime.
        assert_eq!(Role::of(&[3, 0, 0, 0, 3, 100]), Role::Unspecialized);
        assert_eq!(Role::of(&[4, 0, 0, 0, 3, 100]), Role::Detector);
    }

    #[test]
    fn huge_counts_do_not_overflow() {
        assert_eq!(Role::of(&[u32::MAX, 0, 0, 0, 0, 0]), Role::Detector);
        assert_eq!(
            Role::of(&[u32::MAX, u32::MAX, 0, 0, 0, 0]),
            Role::Unspecialized
        );
    }

    #[test]
    fn frames_count_known_codes_only() {
        let mut counts = vec![[0; 6]];
        let f = proto::Frame {
            activity: vec![3, 5, -1, 6],
            ..Default::default()
        };
        count_frame(&mut counts, &f);
        count_frame(&mut counts, &f);
        assert_eq!(counts.len(), 4);
        assert_eq!(counts[0], [0, 0, 0, 2, 0, 0]);
        assert_eq!(counts[1], [0, 0, 0, 0, 0, 2]);
        assert_eq!(counts[2], [0; 6], "a negative code is no activity");
        assert_eq!(counts[3], [0; 6], "nor is one past idle");
    }

    #[test]
    fn short_fields_read_as_zero() {
        let s = proto::EpochSummary {
            iterations_detect: vec![7, 1],
            iterations_idle: vec![3],
            ..Default::default()
        };
        assert_eq!(iterations_of(&s, 0), [7, 0, 0, 0, 0, 3]);
        assert_eq!(all_iterations_of(&s).len(), 2);
        assert_eq!(Role::of(&iterations_of(&s, 1)), Role::Detector);
    }
}
