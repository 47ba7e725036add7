//! Role time fractions, roles and castes (definitions in `docs/model.md`, sections 1.2, 9.2
//! of the paper), computed from `/epochs` summaries.

use redrock_schemas::proto;
use redrock_schemas::roles::activity;
pub use redrock_schemas::roles::{ActivityIterations as Iterations, Role};
use serde::Serialize;

// serde's `serialize_with` fixes the signature: the field by reference.
#[allow(clippy::ref_option, clippy::trivially_copy_pass_by_ref)]
fn serialize_caste<S: serde::Serializer>(caste: &Option<Role>, s: S) -> Result<S::Ok, S::Error> {
    match caste {
        Some(role) => s.serialize_str(role.name()),
        None => s.serialize_none(),
    }
}

#[allow(clippy::trivially_copy_pass_by_ref)]
fn serialize_role<S: serde::Serializer>(role: &Role, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(role.name())
}

/// One agent's time fractions. Detect, evaluate, move (recharge flights included) and
/// communicate are shares of its lifetime (active iterations) and sum to 1; idle is the
/// share of all iterations it was inactive.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AgentRoles {
    /// Agent id.
    pub agent: u32,
    /// Detect share of lifetime.
    pub detect: f64,
    /// Evaluate share of lifetime.
    pub evaluate: f64,
    /// Move share of lifetime (exploration and recharge flights).
    pub r#move: f64,
    /// Communicate share of lifetime.
    pub communicate: f64,
    /// Inactive share of all iterations.
    pub idle: f64,
    /// Role by the > 50% rule.
    #[serde(serialize_with = "serialize_role")]
    pub role: Role,
    /// Whether the role is a specialization.
    pub specialized: bool,
}

/// A group's composition: shares of the active agents in each role, and the caste.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Composition {
    /// Share of detectors.
    pub detectors: f64,
    /// Share of evaluators.
    pub evaluators: f64,
    /// Share of communicators.
    pub communicators: f64,
    /// Share of unspecialized agents.
    pub unspecialized: f64,
    /// Agents never active (not in the shares).
    pub inactive: u32,
    /// The role more than 50% of the active agents hold, if any.
    #[serde(serialize_with = "serialize_caste")]
    pub caste: Option<Role>,
}

/// Per-agent iteration counts of an epoch summary.
#[must_use]
pub fn iterations_of(e: &proto::EpochSummary) -> Vec<Iterations> {
    redrock_schemas::roles::all_iterations_of(e)
}

/// Fractions and role of one agent.
#[must_use]
pub fn agent_roles(agent: u32, it: &Iterations) -> AgentRoles {
    // u64: a sum of six u32 counts cannot overflow it (and is exact in f64 below 2^53).
    #[allow(clippy::cast_precision_loss)]
    let lifetime = redrock_schemas::roles::lifetime(it) as f64;
    let total = lifetime + f64::from(it[activity::IDLE]);
    #[allow(clippy::cast_precision_loss)]
    let share = |x: u64| {
        if lifetime == 0.0 {
            0.0
        } else {
            x as f64 / lifetime
        }
    };
    let count = |i: usize| u64::from(it[i]);
    // The one copy of the > 50% rule (exactly 50% is not a majority).
    let role = Role::of(it);
    AgentRoles {
        agent,
        detect: share(count(activity::DETECT)),
        evaluate: share(count(activity::EVALUATE)),
        r#move: share(count(activity::MOVE) + count(activity::RECHARGE)),
        communicate: share(count(activity::COMMUNICATE)),
        idle: if total == 0.0 {
            0.0
        } else {
            f64::from(it[activity::IDLE]) / total
        },
        role,
        specialized: role.specialized(),
    }
}

/// Group composition and caste of a set of agents.
#[must_use]
pub fn composition(agents: &[AgentRoles]) -> Composition {
    // Counts as usize: as many agents as a file holds, with no overflow.
    let count = |r: Role| agents.iter().filter(|a| a.role == r).count();
    let inactive = count(Role::Inactive);
    let active = agents.len() - inactive;
    let share = |r: Role| {
        if active == 0 {
            0.0
        } else {
            count(r) as f64 / active as f64
        }
    };
    let caste = Role::SPECIALIZED
        .into_iter()
        .find(|&r| count(r) > active / 2);
    Composition {
        detectors: share(Role::Detector),
        evaluators: share(Role::Evaluator),
        communicators: share(Role::Communicator),
        unspecialized: share(Role::Unspecialized),
        inactive: u32::try_from(inactive).unwrap_or(u32::MAX),
        caste,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exactly_half_is_not_a_majority() {
        let a = agent_roles(0, &[50, 30, 10, 10, 0, 0]);
        assert_eq!(a.role, Role::Unspecialized);
        let b = agent_roles(1, &[51, 29, 10, 10, 0, 900]);
        assert_eq!(b.role, Role::Detector);
        assert!((b.idle - 0.9).abs() < 1e-12, "idle over all iterations");
        assert!((b.detect - 0.51).abs() < 1e-12, "fractions over lifetime");
        let sum = b.detect + b.evaluate + b.r#move + b.communicate;
        assert!((sum - 1.0).abs() < 1e-12);
    }

    #[test]
    fn recharge_counts_as_move_and_move_is_no_role() {
        let a = agent_roles(0, &[10, 10, 20, 10, 50, 0]);
        assert!((a.r#move - 0.7).abs() < 1e-12);
        assert_eq!(a.role, Role::Unspecialized);
        assert_eq!(agent_roles(1, &[0, 0, 0, 0, 0, 100]).role, Role::Inactive);
        assert_eq!(
            agent_roles(2, &[0, 0, 0, 61, 0, 39]).role,
            Role::Communicator
        );
    }

    #[test]
    fn caste_needs_a_strict_majority_of_active_agents() {
        let det = agent_roles(0, &[60, 0, 40, 0, 0, 0]);
        let ev = agent_roles(1, &[0, 60, 40, 0, 0, 0]);
        let none = agent_roles(2, &[0, 0, 0, 0, 0, 10]);
        let c = composition(&[det, det, ev, ev]);
        assert_eq!(c.caste, None, "2 of 4 is not a majority");
        let c = composition(&[det, det, ev, none]);
        assert_eq!(c.caste, Some(Role::Detector), "2 of 3 active");
        assert_eq!(c.inactive, 1);
        assert!((c.detectors - 2.0 / 3.0).abs() < 1e-12);
    }
}
