//! The 27 heuristic group types of Tables 4 and 5, their shares, and largest-remainder
//! rounding of shares to whole agents.

use std::fmt;

/// Hand-made agent types of the heuristic method (Table 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AgentType {
    /// Prefers detect (0.6).
    Detector,
    /// Prefers evaluate (0.6).
    Evaluator,
    /// Prefers communicate (0.6).
    Communicator,
}

/// A group type: a name and exact detector / evaluator shares as fractions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GroupType {
    /// Table letter(s): A..U, V..ZA.
    pub name: &'static str,
    /// Detector share as (numerator, denominator).
    pub detectors: (u32, u32),
    /// Evaluator share as (numerator, denominator).
    pub evaluators: (u32, u32),
    /// Whether the paper lists it as specialized (Table 4) or not (Table 5).
    pub paper_specialized: bool,
}

const fn g(name: &'static str, d: (u32, u32), e: (u32, u32), paper_specialized: bool) -> GroupType {
    GroupType {
        name,
        detectors: d,
        evaluators: e,
        paper_specialized,
    }
}

/// All 27 group types in table order. Table 4 lists A..U (rows DP = 0..1 in fifths, columns
/// EP in fifths); the paper calls M and N non-specialized. Table 5 lists V..ZA.
pub const GROUP_TYPES: [GroupType; 27] = [
    g("A", (0, 5), (0, 5), true),
    g("B", (0, 5), (1, 5), true),
    g("C", (0, 5), (2, 5), true),
    g("D", (0, 5), (3, 5), true),
    g("E", (0, 5), (4, 5), true),
    g("F", (0, 5), (5, 5), true),
    g("G", (1, 5), (0, 5), true),
    g("H", (1, 5), (1, 5), true),
    g("I", (1, 5), (2, 5), true),
    g("J", (1, 5), (3, 5), true),
    g("K", (1, 5), (4, 5), true),
    g("L", (2, 5), (0, 5), true),
    g("M", (2, 5), (1, 5), false),
    g("N", (2, 5), (2, 5), false),
    g("O", (2, 5), (3, 5), true),
    g("P", (3, 5), (0, 5), true),
    g("Q", (3, 5), (1, 5), true),
    g("R", (3, 5), (2, 5), true),
    g("S", (4, 5), (0, 5), true),
    g("T", (4, 5), (1, 5), true),
    g("U", (5, 5), (0, 5), true),
    g("V", (1, 3), (1, 3), false),
    g("W", (0, 2), (1, 2), false),
    g("X", (1, 3), (1, 2), false),
    g("Y", (1, 2), (0, 3), false),
    g("Z", (1, 2), (1, 3), false),
    g("ZA", (1, 2), (1, 2), false),
];

/// Looks a group type up by name (case-insensitive).
#[must_use]
pub fn group_type(name: &str) -> Option<&'static GroupType> {
    GROUP_TYPES
        .iter()
        .find(|g| g.name.eq_ignore_ascii_case(name))
}

/// Names of all group types, for error messages.
#[must_use]
pub fn group_names() -> String {
    GROUP_TYPES
        .iter()
        .map(|g| g.name)
        .collect::<Vec<_>>()
        .join(", ")
}

impl GroupType {
    /// Shares (detector, evaluator, communicator) as exact fractions over a common denominator.
    fn shares(&self) -> ([u64; 3], u64) {
        let (dn, dd) = (u64::from(self.detectors.0), u64::from(self.detectors.1));
        let (en, ed) = (u64::from(self.evaluators.0), u64::from(self.evaluators.1));
        let den = dd * ed;
        let d = dn * ed;
        let e = en * dd;
        ([d, e, den - d - e], den)
    }

    /// Shares as floats (detector, evaluator, communicator).
    #[must_use]
    pub fn share_fractions(&self) -> [f64; 3] {
        let (s, den) = self.shares();
        s.map(|x| x as f64 / den as f64)
    }

    /// Agent counts (detectors, evaluators, communicators) for `n` agents by largest remainder;
    /// ties go to the earlier type (detector, then evaluator, then communicator).
    #[must_use]
    pub fn counts(&self, n: u32) -> [u32; 3] {
        let (s, den) = self.shares();
        let n = u64::from(n);
        let mut counts = s.map(|x| x * n / den);
        let remainders = s.map(|x| x * n % den);
        let assigned: u64 = counts.iter().sum();
        let mut order = [0usize, 1, 2];
        // Stable sort keeps table order among equal remainders.
        order.sort_by(|&a, &b| remainders[b].cmp(&remainders[a]));
        for &k in order.iter().take((n - assigned) as usize) {
            counts[k] += 1;
        }
        counts.map(|c| c as u32)
    }

    /// Agent type of every agent: detectors first, then evaluators, then communicators.
    #[must_use]
    pub fn assign(&self, n: u32) -> Vec<AgentType> {
        let [d, e, c] = self.counts(n);
        let mut types = Vec::with_capacity(n as usize);
        types.extend(std::iter::repeat_n(AgentType::Detector, d as usize));
        types.extend(std::iter::repeat_n(AgentType::Evaluator, e as usize));
        types.extend(std::iter::repeat_n(AgentType::Communicator, c as usize));
        types
    }

    /// Specialized by the >50% rule of section 1.2 (strict majority of one type), at `n` agents.
    #[must_use]
    pub fn specialized_by_rule(&self, n: u32) -> bool {
        self.counts(n).iter().any(|&c| 2 * c > n)
    }
}

impl fmt::Display for AgentType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Detector => "detector",
            Self::Evaluator => "evaluator",
            Self::Communicator => "communicator",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn there_are_27_unique_types_and_counts_sum() {
        let mut names: Vec<_> = GROUP_TYPES.iter().map(|g| g.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 27);
        for g in &GROUP_TYPES {
            for n in [1, 7, 100, 101, 10_000] {
                assert_eq!(g.counts(n).iter().sum::<u32>(), n, "{} at {n}", g.name);
            }
        }
    }

    #[test]
    fn exact_shares_for_100_agents() {
        let c = |name| group_type(name).unwrap().counts(100);
        assert_eq!(c("Q"), [60, 20, 20]);
        assert_eq!(c("A"), [0, 0, 100]);
        assert_eq!(c("U"), [100, 0, 0]);
        assert_eq!(c("I"), [20, 40, 40]);
        // Thirds: largest remainder, ties to the earlier type.
        assert_eq!(c("V"), [34, 33, 33]);
        assert_eq!(c("X"), [33, 50, 17]);
        assert_eq!(c("Z"), [50, 33, 17]);
        assert_eq!(c("W"), [0, 50, 50]);
        assert_eq!(c("Y"), [50, 0, 50]);
        assert_eq!(c("ZA"), [50, 50, 0]);
        assert_eq!(group_type("za").unwrap().name, "ZA");
        assert!(group_type("ZB").is_none());
    }

    #[test]
    fn rule_classification_differs_from_paper_only_for_i() {
        let differ: Vec<_> = GROUP_TYPES
            .iter()
            .filter(|g| g.specialized_by_rule(100) != g.paper_specialized)
            .map(|g| g.name)
            .collect();
        // H (20/20/60) has a communicator majority; I (20/40/40) has no majority.
        assert_eq!(differ, vec!["I"]);
        // Exactly 50% is not a majority.
        assert!(!group_type("W").unwrap().specialized_by_rule(100));
    }
}
