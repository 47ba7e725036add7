//! The calibration objective of `docs/calibration.md`: how far a heuristic sweep point's
//! Table 8 means are from the paper's, and the items reported beside it (Table 7 matches,
//! C1's verdict, the sd ratio, the supply fractions).
//!
//! The objective is the root mean square of `ln(ours / paper)` over the Table 8 cells
//! present (2 result sets x 10 structures). It is computed from the heuristic runs only:
//! the neuro-evolution results are held out, and a point's NE runs (if any) are ignored.

use std::collections::BTreeMap;

use crate::claims::{self, Options, PAPER_BEST_GROUPS, ResultSets};
use crate::stats;

/// The two heuristic result sets of Table 8, as the report names them.
pub const TABLE8_SETS: [&str; 2] = ["specialized", "non-specialized"];

/// The paper's series name of each of [`TABLE8_SETS`] in `paper-results.csv`.
const PAPER_SERIES: [&str; 2] = ["heuristic_specialized", "heuristic_nonspecialized"];

/// An objective at or below this is a **good** fit (our means within about 10% of the
/// paper's, typically): the pre-registered bound.
pub const GOOD_FIT: f64 = 0.10;
/// At or below this, **fair**; above, **poor**.
pub const FAIR_FIT: f64 = 0.25;

/// The paper's Table 8 (mean, sd) per (set index, structure).
pub type PaperTable8 = BTreeMap<(usize, u32), (f64, f64)>;

/// Table 8 from the paper's figures (`report::PAPER_RESULTS`).
#[must_use]
pub fn paper_table8() -> PaperTable8 {
    let mut out = BTreeMap::new();
    for line in crate::report::PAPER_RESULTS
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if f.len() < 5 || f[0] != "table8" {
            continue;
        }
        let (Ok(s), Some(k), Ok(mean), Ok(sd)) = (
            f[1].parse::<u32>(),
            PAPER_SERIES.iter().position(|p| *p == f[2]),
            f[3].parse::<f64>(),
            f[4].parse::<f64>(),
        ) else {
            continue;
        };
        out.insert((k, s), (mean, sd));
    }
    out
}

/// One Table 8 cell, ours against the paper's.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// Index into [`TABLE8_SETS`].
    pub set: usize,
    /// Degree of structure.
    pub structure: u32,
    /// Runs of the set at the structure.
    pub runs: usize,
    /// Our mean RRVG.
    pub mean: f64,
    /// Our sd over the runs (NaN with one run).
    pub sd: f64,
    /// The paper's mean.
    pub paper_mean: f64,
    /// The paper's sd.
    pub paper_sd: f64,
}

impl Cell {
    /// `ln(ours / paper)`; minus infinity when we gathered nothing.
    #[must_use]
    pub fn log_ratio(&self) -> f64 {
        (self.mean / self.paper_mean).ln()
    }
}

/// How good a fit an objective is (the pre-registered bounds).
#[must_use]
pub fn fit_word(objective: f64) -> &'static str {
    if objective <= GOOD_FIT {
        "good"
    } else if objective <= FAIR_FIT {
        "fair"
    } else {
        "poor"
    }
}

/// A point's fit and the items reported beside it.
#[derive(Debug, Clone)]
pub struct Fit {
    /// The cells present, by set then structure.
    pub cells: Vec<Cell>,
    /// Table 8 cells with no run here, as (set index, structure).
    pub missing: Vec<(usize, u32)>,
    /// RMS of `ln(ours / paper)` over the cells present (infinite when a mean is 0,
    /// `None` without cells).
    pub objective: Option<f64>,
    /// Our best group type per structure (highest mean test RRVG of those run).
    pub best_groups: BTreeMap<u32, String>,
    /// Structures where it is the paper's (Table 7).
    pub table7_matches: usize,
    /// C1's verdict word and deciding p, by the report's test.
    pub c1: (&'static str, Option<f64>),
    /// Geometric mean over the cells of our sd / the paper's sd (cells with a finite,
    /// positive sd of ours), `None` if there is none.
    pub sd_ratio: Option<f64>,
    /// Mean supply fraction of each of [`TABLE8_SETS`] over its runs, where every run's
    /// supply is known.
    pub supply: [Option<f64>; 2],
    /// Mean evaluated fraction of each of [`TABLE8_SETS`], where every run's is known.
    pub evaluated: [Option<f64>; 2],
}

impl Fit {
    /// Whether all 20 cells are present.
    #[must_use]
    pub fn complete(&self) -> bool {
        self.missing.is_empty() && !self.cells.is_empty()
    }
}

/// The best group per structure: highest mean, ties to the alphabetically first (the
/// report's Table 7 rule).
#[must_use]
pub fn best_groups(sets: &ResultSets) -> BTreeMap<u32, String> {
    sets.groups
        .iter()
        .filter_map(|(s, groups)| claims::best_group(groups).map(|g| (*s, g)))
        .collect()
}

/// The fit of one point's result sets to the paper's Table 8.
#[must_use]
pub fn fit(sets: &ResultSets, paper: &PaperTable8, options: Options) -> Fit {
    let ours = [&sets.specialized, &sets.non_specialized];
    let mut cells = Vec::new();
    let mut missing = Vec::new();
    for (&(set, structure), &(paper_mean, paper_sd)) in paper {
        match ours[set].get(&structure).filter(|v| !v.is_empty()) {
            Some(v) => cells.push(Cell {
                set,
                structure,
                runs: v.len(),
                mean: stats::mean(v),
                sd: if v.len() > 1 {
                    stats::variance(v).sqrt()
                } else {
                    f64::NAN
                },
                paper_mean,
                paper_sd,
            }),
            None => missing.push((set, structure)),
        }
    }
    let objective = (!cells.is_empty()).then(|| {
        let squares: Vec<f64> = cells.iter().map(|c| c.log_ratio().powi(2)).collect();
        stats::mean(&squares).sqrt()
    });
    let logs: Vec<f64> = cells
        .iter()
        .filter(|c| c.sd.is_finite() && c.sd > 0.0 && c.paper_sd > 0.0)
        .map(|c| (c.sd / c.paper_sd).ln())
        .collect();
    let sd_ratio = (!logs.is_empty()).then(|| stats::mean(&logs).exp());
    let best = best_groups(sets);
    let table7_matches = best
        .iter()
        .filter(|(s, g)| PAPER_BEST_GROUPS.get(**s as usize) == Some(&g.as_str()))
        .count();
    let c1 = claims::evaluate(sets, options)
        .into_iter()
        .find(|c| c.id == "C1")
        .map_or(("not enough data", None), |c| (c.verdict.word(), c.p_value));
    let supply_of = |rrvg: &BTreeMap<u32, Vec<f64>>, supply: &BTreeMap<u32, Vec<f64>>| {
        let fractions: Vec<f64> = supply.values().flatten().copied().collect();
        let runs: usize = rrvg.values().map(Vec::len).sum();
        (runs > 0 && fractions.len() == runs).then(|| stats::mean(&fractions))
    };
    Fit {
        cells,
        missing,
        objective,
        best_groups: best,
        table7_matches,
        c1,
        sd_ratio,
        supply: [
            supply_of(&sets.specialized, &sets.supply.specialized),
            supply_of(&sets.non_specialized, &sets.supply.non_specialized),
        ],
        evaluated: [
            supply_of(&sets.specialized, &sets.evaluated.specialized),
            supply_of(&sets.non_specialized, &sets.evaluated.non_specialized),
        ],
    }
}

/// The order of the ranking: complete points with a finite objective first (lowest
/// first), then points with missing cells, and last the points whose objective is
/// infinite (a mean of 0 somewhere: "ranked last", docs/calibration.md) or undefined; ties
/// by `label`.
#[must_use]
pub fn ranking_order(a: (&Fit, &str), b: (&Fit, &str)) -> std::cmp::Ordering {
    let key = |f: &Fit| {
        let finite = f.objective.filter(|o| o.is_finite());
        let tier = match (finite, f.complete()) {
            (Some(_), true) => 0,
            (Some(_), false) => 1,
            (None, _) => 2,
        };
        (tier, finite.unwrap_or(f64::INFINITY))
    };
    let (ka, kb) = (key(a.0), key(b.0));
    ka.0.cmp(&kb.0)
        .then(ka.1.total_cmp(&kb.1))
        .then(a.1.cmp(b.1))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ten structures of one set, each at `factor` times the paper's mean, with runs that
    /// spread by `half_spread` around it.
    fn set_at(
        paper: &PaperTable8,
        set: usize,
        factor: f64,
        half_spread: f64,
    ) -> BTreeMap<u32, Vec<f64>> {
        (0..10u32)
            .map(|s| {
                let m = paper[&(set, s)].0 * factor;
                (s, vec![m - half_spread, m + half_spread])
            })
            .collect()
    }

    /// The paper's figures as typed from its Table 8 (not read through the code under test).
    #[test]
    fn paper_table8_is_the_papers() {
        let p = paper_table8();
        assert_eq!(p.len(), 20);
        assert_eq!(p[&(0, 0)], (2846.0, 855.0));
        assert_eq!(p[&(0, 7)], (3636.0, 322.0));
        assert_eq!(p[&(1, 2)], (2723.0, 628.0));
        assert_eq!(p[&(1, 9)], (2397.0, 713.0));
    }

    /// Specialized at e^0.1 x the paper, non-specialized at e^-0.2 x: by hand,
    /// sqrt((10 x 0.01 + 10 x 0.04) / 20) = sqrt(0.025) = 0.158114.
    #[test]
    fn objective_by_hand() {
        let paper = paper_table8();
        let sets = ResultSets {
            specialized: set_at(&paper, 0, 0.1f64.exp(), 0.0),
            non_specialized: set_at(&paper, 1, (-0.2f64).exp(), 0.0),
            ..ResultSets::default()
        };
        let f = fit(&sets, &paper, Options::default());
        assert!(f.complete());
        assert_eq!(f.cells.len(), 20);
        let o = f.objective.unwrap();
        assert!((o - 0.158_113_883).abs() < 1e-8, "{o}");
        assert_eq!(fit_word(o), "fair");
        // Equal runs: the sd is 0, so no cell enters the sd ratio.
        assert_eq!(f.sd_ratio, None);
    }

    /// A missing structure is named, the objective covers the rest; an empty set counts as
    /// missing. Specialized at 2x the paper at structures 0-4 only: ln 2 = 0.693147.
    #[test]
    fn missing_cells_are_named_and_left_out() {
        let paper = paper_table8();
        let mut spec = set_at(&paper, 0, 2.0, 0.0);
        spec.retain(|s, _| *s < 5);
        spec.insert(6, Vec::new());
        let sets = ResultSets {
            specialized: spec,
            ..ResultSets::default()
        };
        let f = fit(&sets, &paper, Options::default());
        assert!(!f.complete());
        assert_eq!(f.cells.len(), 5);
        assert_eq!(f.missing.len(), 15);
        assert!(f.missing.contains(&(0, 6)) && f.missing.contains(&(1, 0)));
        assert!((f.objective.unwrap() - std::f64::consts::LN_2).abs() < 1e-12);
    }

    /// Our sd over the paper's: runs m -+ d have sd d sqrt 2. With d = paper sd / sqrt 2 at
    /// every cell the ratio is 1; with d doubled at every cell, 2.
    #[test]
    fn sd_ratio_by_hand() {
        let paper = paper_table8();
        let with = |scale: f64| {
            let per = |set: usize| -> BTreeMap<u32, Vec<f64>> {
                (0..10u32)
                    .map(|s| {
                        let (m, sd) = paper[&(set, s)];
                        let d = scale * sd / 2f64.sqrt();
                        (s, vec![m - d, m + d])
                    })
                    .collect()
            };
            ResultSets {
                specialized: per(0),
                non_specialized: per(1),
                ..ResultSets::default()
            }
        };
        let one = fit(&with(1.0), &paper, Options::default());
        assert!((one.sd_ratio.unwrap() - 1.0).abs() < 1e-9);
        assert!(one.objective.unwrap() < 1e-12);
        assert_eq!(fit_word(one.objective.unwrap()), "good");
        let two = fit(&with(2.0), &paper, Options::default());
        assert!((two.sd_ratio.unwrap() - 2.0).abs() < 1e-9);
    }

    /// Table 7: our best group per structure against the paper's P, U, R, R, O, R, P, Q, R, Q.
    #[test]
    fn table7_matches_count_the_papers_groups() {
        let paper = paper_table8();
        let mut sets = ResultSets {
            specialized: set_at(&paper, 0, 1.0, 10.0),
            non_specialized: set_at(&paper, 1, 1.0, 10.0),
            ..ResultSets::default()
        };
        // Structure 0: P best (the paper's); 1: A best (the paper's is U); 2: R and B tie,
        // B wins the tie (alphabetical), so no match.
        let groups = |best: &str, best_mean: f64, other: &str, other_mean: f64| {
            BTreeMap::from([
                (best.to_owned(), vec![best_mean]),
                (other.to_owned(), vec![other_mean]),
            ])
        };
        sets.groups.insert(0, groups("P", 3000.0, "A", 2000.0));
        sets.groups.insert(1, groups("A", 3000.0, "U", 2000.0));
        sets.groups.insert(2, groups("R", 3000.0, "B", 3000.0));
        let f = fit(&sets, &paper, Options::default());
        assert_eq!(f.table7_matches, 1);
        assert_eq!(f.best_groups[&2], "B");
    }

    /// The pre-registered order (docs/calibration.md): a point with a mean of 0 somewhere
    /// (infinite objective) is "ranked last", after incomplete points too; an incomplete
    /// point after every complete one with a finite objective, whatever its own.
    #[test]
    fn ranking_puts_complete_and_finite_first() {
        let paper = paper_table8();
        let at = |factor: f64| ResultSets {
            specialized: set_at(&paper, 0, factor, 0.0),
            non_specialized: set_at(&paper, 1, factor, 0.0),
            ..ResultSets::default()
        };
        let close = fit(&at(1.05), &paper, Options::default());
        let far = fit(&at(3.0), &paper, Options::default());
        let zero = fit(&at(0.0), &paper, Options::default());
        assert!(zero.objective.unwrap().is_infinite());
        let mut cut = at(1.0);
        cut.specialized.remove(&3);
        let cut = fit(&cut, &paper, Options::default());
        let mut all = [(&zero, "d"), (&cut, "a"), (&far, "c"), (&close, "b")];
        all.sort_by(|a, b| ranking_order(*a, *b));
        let order: Vec<&str> = all.iter().map(|x| x.1).collect();
        assert_eq!(order, ["b", "c", "a", "d"]);
    }
}
