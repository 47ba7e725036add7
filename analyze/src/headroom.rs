//! The headroom condition of `docs/calibration-2.md`: whether generation 0 leaves evolution
//! something to learn at a point.
//!
//! At a point (the task mechanics and a reading of the neural controller), the evaluated
//! share of generation 0 is the share of the valued supply that the test simulation of
//! generation 0's deployed team evaluates, averaged over the runs, for conventional NE and
//! CONE at structures 1, 5 and 9. The point meets the condition when all six are below one
//! half. It uses no paper data. Heuristic points are matched with headroom points by their
//! task mechanics: the configuration sections every controller reads.

use crate::runs::Row;

/// A generation-0 evaluated share at or above this fails the condition.
pub const HEADROOM_SHARE: f64 = 0.5;
/// The methods whose generation 0 is measured.
pub const METHODS: [&str; 2] = ["conventional", "cone"];
/// The medium slice's structures.
pub const STRUCTURES: [u32; 3] = [1, 5, 9];
/// The readings of the neural controller, in the pre-registered order of preference:
/// (`evolution.motor_outputs`, `evolution.initial_weight_limit`).
pub const READINGS: [(&str, f64); 4] = [
    ("raw", 10.0),
    ("raw", 1.0),
    ("normalized", 10.0),
    ("normalized", 1.0),
];
/// The configuration sections that make up the task mechanics: what a heuristic and a
/// neural team both read. `evolution`, `credit` and `heuristic` are one controller's own.
pub const MECHANICS_SECTIONS: [&str; 5] = ["model", "world", "agents", "detection", "simulation"];

/// One (method, structure) cell of a headroom point.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// `conventional` or `cone`.
    pub method: &'static str,
    /// Degree of structure.
    pub structure: u32,
    /// Runs with a tested generation 0.
    pub runs: usize,
    /// Mean evaluated share of generation 0's deployed team in its test simulation.
    pub share: f64,
    /// Mean evaluated share of the random team (drawn before any selection), over the runs
    /// that recorded it; reported, never used.
    pub random_team: Option<f64>,
}

/// Whether a point meets the condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// All six cells measured and below [`HEADROOM_SHARE`].
    Meets,
    /// Some cell at or above it.
    Fails,
    /// No cell fails, but some are not measured.
    Unknown,
}

impl Verdict {
    /// The word the tables use.
    #[must_use]
    pub fn word(self) -> &'static str {
        match self {
            Self::Meets => "meets",
            Self::Fails => "fails",
            Self::Unknown => "not measured",
        }
    }
}

/// The condition at one point.
#[derive(Debug, Clone, PartialEq)]
pub struct Headroom {
    /// The cells measured, by method then structure.
    pub cells: Vec<Cell>,
    /// The verdict.
    pub verdict: Verdict,
}

impl Headroom {
    /// The largest generation-0 share of the cells measured.
    #[must_use]
    pub fn max_share(&self) -> Option<f64> {
        self.cells.iter().map(|c| c.share).reduce(f64::max)
    }
}

/// Generation 0's tested evaluated share of an NE run, if it was tested and recorded it.
fn generation0_share(r: &Row) -> Option<f64> {
    r.test_evaluated_fraction
        .first()
        .copied()
        .filter(|v| v.is_finite())
}

/// The condition from a point's runs (rows of other methods and structures are ignored).
#[must_use]
pub fn headroom(rows: &[Row]) -> Headroom {
    let mut cells = Vec::new();
    for method in METHODS {
        for structure in STRUCTURES {
            let here: Vec<&Row> = rows
                .iter()
                .filter(|r| r.method == method && r.structure == structure)
                .collect();
            let shares: Vec<f64> = here.iter().filter_map(|r| generation0_share(r)).collect();
            if shares.is_empty() {
                continue;
            }
            let random: Vec<f64> = here
                .iter()
                .filter_map(|r| r.random_team_evaluated_fraction)
                .collect();
            cells.push(Cell {
                method,
                structure,
                runs: shares.len(),
                share: mean(&shares),
                random_team: (!random.is_empty()).then(|| mean(&random)),
            });
        }
    }
    let verdict = if cells.iter().any(|c| c.share >= HEADROOM_SHARE) {
        Verdict::Fails
    } else if cells.len() == METHODS.len() * STRUCTURES.len() {
        Verdict::Meets
    } else {
        Verdict::Unknown
    };
    Headroom { cells, verdict }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// The task mechanics of a recorded configuration (a run's `config_toml`): its
/// [`MECHANICS_SECTIONS`], `None` if it does not parse. Two points have the same mechanics
/// when these are equal.
#[must_use]
pub fn mechanics(config_toml: &str) -> Option<toml::Table> {
    let table: toml::Table = toml::from_str(config_toml).ok()?;
    Some(
        table
            .into_iter()
            .filter(|(k, _)| MECHANICS_SECTIONS.contains(&k.as_str()))
            .collect(),
    )
}

/// The reading of the neural controller of a recorded configuration: (motor outputs,
/// initial weight limit), `None` if either is missing.
#[must_use]
pub fn reading(config_toml: &str) -> Option<(String, f64)> {
    let table: toml::Table = toml::from_str(config_toml).ok()?;
    let evolution = table.get("evolution")?.as_table()?;
    let outputs = evolution.get("motor_outputs")?.as_str()?.to_owned();
    let limit = evolution.get("initial_weight_limit")?;
    let limit = limit
        .as_float()
        .or_else(|| limit.as_integer().map(|i| i as f64))?;
    Some((outputs, limit))
}

/// A reading's place in the order of preference of [`READINGS`] (`None`: not one of them).
#[must_use]
pub fn preference(reading: &(String, f64)) -> Option<usize> {
    READINGS
        .iter()
        .position(|(o, l)| *o == reading.0 && (*l - reading.1).abs() < 1e-9)
}

/// The first reading, in the order of preference, with which a point meets the condition,
/// among `(reading, verdict)` pairs measured at its mechanics.
#[must_use]
pub fn first_meeting(measured: &[((String, f64), Verdict)]) -> Option<(String, f64)> {
    let mut meeting: Vec<_> = measured
        .iter()
        .filter(|(_, v)| *v == Verdict::Meets)
        .filter_map(|(r, _)| preference(r).map(|k| (k, r.clone())))
        .collect();
    meeting.sort_by_key(|(k, _)| *k);
    meeting.into_iter().next().map(|(_, r)| r)
}

/// The pre-registered choice among ranked candidates (`docs/calibration-2.md`): the lowest
/// objective, except that points within [`TIE_OBJECTIVE`] of it are ordered by Table 7
/// matches (more first), then by the objective. `candidates` are (objective, Table 7
/// matches); returns the index chosen, `None` without a finite objective.
#[must_use]
pub fn choose(candidates: &[(f64, usize)]) -> Option<usize> {
    let best = candidates
        .iter()
        .map(|c| c.0)
        .filter(|o| o.is_finite())
        .reduce(f64::min)?;
    candidates
        .iter()
        .enumerate()
        .filter(|(_, c)| c.0.is_finite() && c.0 <= best + TIE_OBJECTIVE)
        .max_by(|(_, a), (_, b)| a.1.cmp(&b.1).then(b.0.total_cmp(&a.0)))
        .map(|(k, _)| k)
}

/// Objectives this close are a tie (`docs/calibration-2.md`).
pub const TIE_OBJECTIVE: f64 = 0.005;

/// A reading of the neural controller: (motor outputs, initial weight limit).
pub type Reading = (String, f64);

/// Headroom points grouped by their mechanics, for matching: each group's mechanics and the
/// readings measured there, with their verdicts.
#[derive(Debug, Default)]
pub struct ByMechanics {
    groups: Vec<(toml::Table, Vec<(Reading, Verdict)>)>,
}

impl ByMechanics {
    /// Adds a measured point.
    pub fn add(&mut self, mechanics: toml::Table, reading: (String, f64), verdict: Verdict) {
        if let Some((_, v)) = self.groups.iter_mut().find(|(m, _)| *m == mechanics) {
            v.push((reading, verdict));
        } else {
            self.groups.push((mechanics, vec![(reading, verdict)]));
        }
    }

    /// The readings measured at `mechanics`, with their verdicts.
    #[must_use]
    pub fn at(&self, mechanics: &toml::Table) -> &[((String, f64), Verdict)] {
        self.groups
            .iter()
            .find(|(m, _)| m == mechanics)
            .map_or(&[], |(_, v)| v.as_slice())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run whose generation 0 was tested at `share` (generation 1 untested).
    fn row(method: &str, structure: u32, share: f64, random: Option<f64>) -> Row {
        Row {
            method: method.to_owned(),
            structure,
            test_evaluated_fraction: vec![share, f64::NAN],
            random_team_evaluated_fraction: random,
            ..Row::default()
        }
    }

    fn full(shares: [f64; 6]) -> Vec<Row> {
        let mut rows = Vec::new();
        for (k, (m, s)) in METHODS
            .iter()
            .flat_map(|m| STRUCTURES.iter().map(move |s| (*m, *s)))
            .enumerate()
        {
            // Two runs per cell whose mean is the share.
            rows.push(row(m, s, shares[k] - 0.01, Some(0.2)));
            rows.push(row(m, s, shares[k] + 0.01, None));
        }
        rows
    }

    #[test]
    fn meets_only_when_all_six_are_below_one_half() {
        let h = headroom(&full([0.3, 0.4, 0.45, 0.2, 0.1, 0.49]));
        assert_eq!(h.verdict, Verdict::Meets);
        assert_eq!(h.cells.len(), 6);
        assert!((h.cells[0].share - 0.3).abs() < 1e-12);
        assert_eq!(h.cells[0].runs, 2);
        assert_eq!(h.cells[0].random_team, Some(0.2));
        assert!((h.max_share().unwrap() - 0.49).abs() < 1e-12);
        let h = headroom(&full([0.3, 0.4, 0.45, 0.2, 0.1, 0.5]));
        assert_eq!(h.verdict, Verdict::Fails, "0.5 is not below one half");
    }

    #[test]
    fn a_missing_cell_is_unknown_unless_another_fails() {
        let mut rows = full([0.3; 6]);
        rows.retain(|r| !(r.method == "cone" && r.structure == 9));
        assert_eq!(headroom(&rows).verdict, Verdict::Unknown);
        rows.push(row("conventional", 5, 0.95, None));
        rows.push(row("conventional", 5, 0.95, None));
        assert_eq!(headroom(&rows).verdict, Verdict::Fails);
        // Untested generation 0 (NaN) and other methods or structures do not count.
        let mut rows = full([0.3; 6]);
        rows.push(row("random-search", 5, 0.99, None));
        rows.push(row("conventional", 4, 0.99, None));
        rows.push(row("conventional", 1, f64::NAN, None));
        let h = headroom(&rows);
        assert_eq!(h.verdict, Verdict::Meets);
        assert_eq!(h.cells[0].runs, 2);
    }

    #[test]
    fn the_first_meeting_reading_in_the_order_of_preference() {
        let r = |o: &str, l: f64| (o.to_owned(), l);
        let measured = vec![
            (r("normalized", 1.0), Verdict::Meets),
            (r("raw", 10.0), Verdict::Fails),
            (r("normalized", 10.0), Verdict::Meets),
            (r("raw", 1.0), Verdict::Unknown),
        ];
        assert_eq!(first_meeting(&measured), Some(r("normalized", 10.0)));
        assert_eq!(first_meeting(&measured[1..2]), None);
        assert_eq!(preference(&r("raw", 3.0)), None);
    }

    #[test]
    fn ties_within_the_margin_go_to_table7_matches() {
        // 0.200 and 0.204 tie: the one with more Table 7 matches wins.
        assert_eq!(choose(&[(0.200, 2), (0.204, 4), (0.30, 9)]), Some(1));
        // 0.206 does not tie with 0.200.
        assert_eq!(choose(&[(0.200, 2), (0.206, 4)]), Some(0));
        // Equal matches: the lower objective.
        assert_eq!(choose(&[(0.203, 3), (0.200, 3)]), Some(1));
        assert_eq!(choose(&[(f64::INFINITY, 3)]), None);
        assert_eq!(choose(&[]), None);
    }

    #[test]
    fn mechanics_leave_out_one_controllers_sections() {
        let a = "[world]\nvalued_rocks = 10\n[evolution]\nmotor_outputs = \"raw\"\ninitial_weight_limit = 10.0\n[heuristic]\nfov_voxels = 1\n";
        let b = "[heuristic]\nfov_voxels = 9\n[evolution]\nmotor_outputs = \"normalized\"\ninitial_weight_limit = 1\n[world]\nvalued_rocks = 10\n";
        let c = "[world]\nvalued_rocks = 11\n";
        assert_eq!(mechanics(a), mechanics(b));
        assert_ne!(mechanics(a), mechanics(c));
        assert_eq!(reading(a), Some(("raw".to_owned(), 10.0)));
        assert_eq!(reading(b), Some(("normalized".to_owned(), 1.0)));
        assert_eq!(reading(c), None);
        assert_eq!(mechanics("not toml ["), None);
    }
}
