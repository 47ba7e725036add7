//! One row per run: what analysis reads from each run file (method, group, structure,
//! seed, test RRVG and supply, the test team's composition, the per-generation curves),
//! read in parallel from files and directories. `summary` prints these rows; `report`,
//! `compare`, `sensitivity`, `calibrate` and the quickstart build on them.

use std::collections::BTreeSet;
use std::path::PathBuf;

use polars::prelude::{Column, DataFrame};
use redrock_schemas::{RunSource, proto};
use serde::Serialize;

use crate::error::UsageError;
use crate::ingest::{collect_inputs, read_run};
use crate::roles::{agent_roles, composition, iterations_of};

/// One run's row.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Row {
    /// File.
    pub file: String,
    /// Experiment: a short hash of the run's config, so mixed folders can be told apart.
    pub experiment: String,
    /// heuristic, conventional or cone.
    pub method: String,
    /// Heuristic group type.
    pub group: String,
    /// Degree of structure.
    pub structure: u32,
    /// Run seed.
    pub seed: u64,
    /// RRVG of the test simulation (heuristic: the run).
    pub rrvg: Option<u32>,
    /// Valued rocks on the test simulation's base (from its `/world`): the most RRVG it
    /// could reach.
    pub valued_rocks: Option<u32>,
    /// `rrvg / valued_rocks`: the share of the valued supply the team gathered (near 1, the
    /// task saturates and methods cannot be told apart).
    pub supply_fraction: Option<f64>,
    /// Distinct valued rocks the test simulation evaluated (delivered or not). Files before
    /// schema 1.3: the sum of the agents' `rocks_evaluated`, which counts each valued rock
    /// once, at its first evaluation, the same number.
    pub evaluated: Option<u32>,
    /// `evaluated / valued_rocks`: the share of the supply used up. Near 1, the rest of a
    /// gap between it and `supply_fraction` is data stranded away from the lander, not
    /// rocks left to find.
    pub evaluated_fraction: Option<f64>,
    /// The test simulation's iteration at which half the supply had been evaluated (empty:
    /// never, or a file before schema 1.3).
    pub iteration_half_evaluated: Option<u32>,
    /// The iteration at which 90% of the supply had been evaluated.
    pub iteration_ninety_evaluated: Option<u32>,
    /// NE runs (schema 1.3): the random team's RRVG on the run's test world: a team drawn
    /// from the whole random initial population before any selection.
    pub random_team_rrvg: Option<u32>,
    /// Its share of the supply evaluated.
    pub random_team_evaluated_fraction: Option<f64>,
    /// Composition of the test simulation.
    pub detectors: Option<f64>,
    /// Share of evaluators.
    pub evaluators: Option<f64>,
    /// Share of communicators.
    pub communicators: Option<f64>,
    /// Share of unspecialized agents.
    pub unspecialized: Option<f64>,
    /// Caste, if any.
    pub caste: Option<String>,
    /// Heuristic runs: whether one hand-made agent type is a strict majority of the group
    /// (the > 50% rule, from the agent types in `/run`).
    pub specialized_group: Option<bool>,
    /// Whether the file is complete.
    pub complete: bool,
    /// The run's effective configuration (TOML), for the report's configuration section.
    #[serde(skip)]
    pub config_toml: String,
    /// NE runs: the deployed team's RRVG per generation (for the evolution plots).
    #[serde(skip)]
    pub deployed_rrvg: Vec<f64>,
    /// NE runs: mean fitness per generation.
    #[serde(skip)]
    pub fitness_mean: Vec<f64>,
    /// NE runs: the deployed team's RRVG on the run's test world per generation (NaN where
    /// that generation was not tested; `evolution.test_every`).
    #[serde(skip)]
    pub test_rrvg: Vec<f64>,
    /// NE runs: deployed team's shares of detectors, evaluators, communicators and
    /// unspecialized agents (of the active ones) per generation.
    #[serde(skip)]
    pub deployed_roles: Vec<[f64; 4]>,
    /// NE runs: deployed team's shares at FOV 1, 9, 25, 49 per generation.
    #[serde(skip)]
    pub deployed_fov: Vec<[f64; 4]>,
    /// NE runs: the tested team's evaluated share of the test world's supply per generation
    /// (NaN where not tested, or a file before schema 1.3).
    #[serde(skip)]
    pub test_evaluated_fraction: Vec<f64>,
    /// NE runs: the iteration of the test simulation at which 90% of the supply had been
    /// evaluated, per generation (NaN where not tested or never reached).
    #[serde(skip)]
    pub test_ninety_iteration: Vec<f64>,
    /// NE runs: the gene spread per generation, the mean over units (NaN before 1.3).
    #[serde(skip)]
    pub gene_spread: Vec<f64>,
    /// CONE runs: the within-slot gene spread per generation, the mean over slots.
    #[serde(skip)]
    pub slot_gene_spread: Vec<f64>,
    /// NE runs: the fitness repeatability per generation (NaN where undefined).
    #[serde(skip)]
    pub repeatability: Vec<f64>,
    /// CONE runs: the fitness repeatability within slots per generation (NaN where
    /// undefined or before schema 1.4).
    #[serde(skip)]
    pub repeatability_within_slots: Vec<f64>,
    /// CONE runs: the fitness repeatability between agents per generation.
    #[serde(skip)]
    pub repeatability_between_agents: Vec<f64>,
    /// NE runs: the share of the units (conventional NE: the population; CONE: the
    /// sub-populations) that burst after each generation (NaN before schema 1.4 and for
    /// random search, which has no units).
    #[serde(skip)]
    pub burst_share: Vec<f64>,
    /// NE runs: burst events in the whole run (a unit bursting after a generation counts
    /// once); `None` before schema 1.4 and for random search.
    pub bursts: Option<u32>,
    /// NE runs: the deployed team's action shares per generation (detect, evaluate, move,
    /// communicate, recharge, idle; empty before 1.3).
    #[serde(skip)]
    pub deployed_actions: Vec<[f64; 6]>,
}

/// The method as the tables spell it.
#[must_use]
pub fn method_name(m: proto::Method) -> &'static str {
    match m {
        proto::Method::Heuristic => "heuristic",
        proto::Method::Conventional => "conventional",
        proto::Method::Cone => "cone",
        proto::Method::RandomSearch => "random-search",
        proto::Method::Unspecified => "unknown",
    }
}

/// Shares of `counts` in their sum (0 when the sum is 0), summed in u64: counts read from a
/// file may be anything up to `u32::MAX` each.
fn shares<const N: usize>(counts: [u32; N]) -> [f64; N] {
    let total: u64 = counts.iter().map(|&x| u64::from(x)).sum();
    counts.map(|x| {
        if total == 0 {
            0.0
        } else {
            f64::from(x) / total as f64
        }
    })
}

fn role_shares(g: &proto::GenerationSummary) -> [f64; 4] {
    shares([
        g.deployed_detectors,
        g.deployed_evaluators,
        g.deployed_communicators,
        g.deployed_unspecialized,
    ])
}

fn fov_shares(g: &proto::GenerationSummary) -> [f64; 4] {
    shares(std::array::from_fn(|k| {
        g.deployed_fov_counts.get(k).copied().unwrap_or(0)
    }))
}

fn specialized_group(run: &proto::RunInfo) -> Option<bool> {
    if run.method() != proto::Method::Heuristic || run.agent_types.is_empty() {
        return None;
    }
    let n = run.agent_types.len();
    let count = |t: proto::AgentType| run.agent_types.iter().filter(|&&x| x == t as i32).count();
    Some(
        [
            proto::AgentType::Detector,
            proto::AgentType::Evaluator,
            proto::AgentType::Communicator,
        ]
        .into_iter()
        .any(|t| 2 * count(t) > n),
    )
}

/// FNV-1a, hex: a stable short id of a config text.
fn config_id(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{:08x}", h >> 32)
}

fn mean_or_nan(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

fn action_shares(g: &proto::GenerationSummary) -> Option<[f64; 6]> {
    <[f64; 6]>::try_from(g.deployed_action_shares.as_slice()).ok()
}

/// The exhaustion of a test simulation: from its 1.3 record, or (older files) the evaluated
/// count from the agents' `rocks_evaluated`, without the iterations.
fn test_exhaustion(e: &proto::EpochSummary) -> (u32, Option<u32>, Option<u32>) {
    match &e.exhaustion {
        Some(x) => (
            x.valued_evaluated,
            x.iteration_half_evaluated,
            x.iteration_ninety_evaluated,
        ),
        None => {
            let sum: u64 = e.rocks_evaluated.iter().map(|&x| u64::from(x)).sum();
            (u32::try_from(sum).unwrap_or(u32::MAX), None, None)
        }
    }
}

/// `rrvg / valued`, where both are known and the supply is not empty.
#[must_use]
pub fn supply_fraction(rrvg: Option<u32>, valued: Option<u32>) -> Option<f64> {
    match (rrvg, valued) {
        (Some(r), Some(v)) if v > 0 => Some(f64::from(r) / f64::from(v)),
        _ => None,
    }
}

/// A run's row and the warnings about it, or why it could not be read.
pub type RowResult = Result<(Row, Vec<String>), String>;

/// One run's row, and what was lost reading it (one line each).
pub fn row(source: &RunSource) -> RowResult {
    let path = source.path();
    let data = read_run(source).map_err(|e| e.to_string())?;
    let test = data.test();
    let valued_rocks = test
        .and_then(|e| data.world(crate::ingest::key_of(e)))
        .map(|w| w.valued_rocks);
    let comp = test.map(|e| {
        let agents: Vec<_> = iterations_of(e)
            .iter()
            .zip(0u32..)
            .map(|(it, a)| agent_roles(a, it))
            .collect();
        composition(&agents)
    });
    let complete = data.is_whole() && !path.to_string_lossy().ends_with(".partial");
    let exhaustion = test.map(test_exhaustion);
    let random = data.generations.first().and_then(|g| {
        g.random_team_rrvg
            .map(|r| (r, g.random_team_exhaustion.as_ref()))
    });
    let gens = &data.generations;
    let per_generation = |f: &dyn Fn(&proto::GenerationSummary) -> Option<f64>| -> Vec<f64> {
        gens.iter().map(|g| f(g).unwrap_or(f64::NAN)).collect()
    };
    let share = |x: &proto::Exhaustion| {
        (x.valued_rocks > 0).then(|| f64::from(x.valued_evaluated) / f64::from(x.valued_rocks))
    };
    let mut warnings = data.integrity.warnings(path);
    match (&data.lost, test) {
        (Some(lost), _) => warnings.push(lost.clone()),
        (None, None) => warnings.push(format!(
            "{}: no test simulation{}",
            path.display(),
            if data.integrity.is_clean() {
                " (unfinished run)"
            } else {
                " that passed validation"
            }
        )),
        (None, Some(_)) if !complete && warnings.is_empty() => {
            warnings.push(format!("{}: a .partial file", path.display()));
        }
        _ => {}
    }
    Ok((
        Row {
            file: path.display().to_string(),
            experiment: config_id(&data.run.config_toml),
            method: method_name(data.run.method()).to_owned(),
            group: data.run.group_type.clone(),
            structure: data.run.structure,
            seed: data.run.seed,
            rrvg: test.map(|e| e.rrvg),
            valued_rocks,
            supply_fraction: supply_fraction(test.map(|e| e.rrvg), valued_rocks),
            evaluated: exhaustion.map(|x| x.0),
            evaluated_fraction: supply_fraction(exhaustion.map(|x| x.0), valued_rocks),
            iteration_half_evaluated: exhaustion.and_then(|x| x.1),
            iteration_ninety_evaluated: exhaustion.and_then(|x| x.2),
            random_team_rrvg: random.map(|r| r.0),
            random_team_evaluated_fraction: random.and_then(|r| r.1).and_then(share),
            detectors: comp.map(|c| c.detectors),
            evaluators: comp.map(|c| c.evaluators),
            communicators: comp.map(|c| c.communicators),
            unspecialized: comp.map(|c| c.unspecialized),
            caste: comp
                .and_then(|c| c.caste)
                .map(|r| format!("{r:?}").to_lowercase()),
            specialized_group: specialized_group(&data.run),
            complete,
            config_toml: data.run.config_toml.clone(),
            deployed_rrvg: data
                .generations
                .iter()
                .map(|g| f64::from(g.deployed_rrvg))
                .collect(),
            fitness_mean: data.generations.iter().map(|g| g.fitness_mean).collect(),
            test_rrvg: data
                .generations
                .iter()
                .map(|g| g.test_rrvg.map_or(f64::NAN, f64::from))
                .collect(),
            deployed_roles: data.generations.iter().map(role_shares).collect(),
            deployed_fov: data.generations.iter().map(fov_shares).collect(),
            test_evaluated_fraction: per_generation(&|g| {
                g.test_exhaustion.as_ref().and_then(share)
            }),
            test_ninety_iteration: per_generation(&|g| {
                g.test_exhaustion
                    .as_ref()
                    .and_then(|x| x.iteration_ninety_evaluated)
                    .map(f64::from)
            }),
            gene_spread: per_generation(&|g| Some(mean_or_nan(&g.gene_spread))),
            slot_gene_spread: per_generation(&|g| Some(mean_or_nan(&g.slot_gene_spread))),
            repeatability: per_generation(&|g| g.fitness_repeatability),
            repeatability_within_slots: per_generation(&|g| g.fitness_repeatability_within_slots),
            repeatability_between_agents: per_generation(&|g| {
                g.fitness_repeatability_between_agents
            }),
            burst_share: per_generation(&|g| {
                (!g.burst.is_empty())
                    .then(|| g.burst.iter().filter(|&&b| b).count() as f64 / g.burst.len() as f64)
            }),
            bursts: gens.iter().any(|g| !g.burst.is_empty()).then(|| {
                gens.iter()
                    .map(|g| g.burst.iter().filter(|&&b| b).count() as u32)
                    .sum()
            }),
            deployed_actions: gens.iter().filter_map(action_shares).collect(),
        },
        warnings,
    ))
}

/// Rows as a polars `DataFrame` (long format, one row per run).
pub fn frame(rows: &[Row]) -> polars::prelude::PolarsResult<DataFrame> {
    let s = |name: &str, f: fn(&Row) -> String| {
        Column::new(name.into(), rows.iter().map(f).collect::<Vec<_>>())
    };
    let o = |name: &str, f: fn(&Row) -> Option<f64>| {
        Column::new(name.into(), rows.iter().map(f).collect::<Vec<_>>())
    };
    DataFrame::new(
        rows.len(),
        vec![
            s("file", |r| r.file.clone()),
            s("experiment", |r| r.experiment.clone()),
            s("method", |r| r.method.clone()),
            s("group", |r| r.group.clone()),
            Column::new(
                "structure".into(),
                rows.iter().map(|r| r.structure).collect::<Vec<_>>(),
            ),
            Column::new(
                "seed".into(),
                rows.iter().map(|r| r.seed).collect::<Vec<_>>(),
            ),
            Column::new(
                "rrvg".into(),
                rows.iter().map(|r| r.rrvg).collect::<Vec<_>>(),
            ),
            Column::new(
                "valued_rocks".into(),
                rows.iter().map(|r| r.valued_rocks).collect::<Vec<_>>(),
            ),
            o("supply_fraction", |r| r.supply_fraction),
            Column::new(
                "evaluated".into(),
                rows.iter().map(|r| r.evaluated).collect::<Vec<_>>(),
            ),
            o("evaluated_fraction", |r| r.evaluated_fraction),
            Column::new(
                "iteration_half_evaluated".into(),
                rows.iter()
                    .map(|r| r.iteration_half_evaluated)
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "iteration_ninety_evaluated".into(),
                rows.iter()
                    .map(|r| r.iteration_ninety_evaluated)
                    .collect::<Vec<_>>(),
            ),
            Column::new(
                "random_team_rrvg".into(),
                rows.iter().map(|r| r.random_team_rrvg).collect::<Vec<_>>(),
            ),
            o("random_team_evaluated_fraction", |r| {
                r.random_team_evaluated_fraction
            }),
            o("detectors", |r| r.detectors),
            o("evaluators", |r| r.evaluators),
            o("communicators", |r| r.communicators),
            o("unspecialized", |r| r.unspecialized),
            Column::new(
                "caste".into(),
                rows.iter().map(|r| r.caste.clone()).collect::<Vec<_>>(),
            ),
            Column::new(
                "complete".into(),
                rows.iter().map(|r| r.complete).collect::<Vec<_>>(),
            ),
            Column::new(
                "bursts".into(),
                rows.iter().map(|r| r.bursts).collect::<Vec<_>>(),
            ),
        ],
    )
}

/// Reads every run of `inputs` in parallel, in input order; prints a warning for each
/// incomplete or unreadable file and returns the rows and how many files had problems.
pub fn read_rows(inputs: &[PathBuf], jobs: Option<u32>) -> anyhow::Result<(Vec<Row>, usize)> {
    for p in inputs {
        if !p.exists() {
            return Err(UsageError(format!("{}: no such file or directory", p.display())).into());
        }
    }
    let files = collect_inputs(inputs)?;
    if files.is_empty() {
        return Err(UsageError("no .mcap files in the given inputs".to_owned()).into());
    }
    let jobs = jobs
        .map_or_else(
            || std::thread::available_parallelism().map_or(1, std::num::NonZero::get),
            |j| j as usize,
        )
        .min(files.len());
    // Files are independent: read them in parallel from a shared queue (file sizes differ
    // by 100x between heuristic and NE runs, so fixed slices would leave a core idle), and
    // keep the input order.
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut results: Vec<Option<RowResult>> = vec![None; files.len()];
    let done: Vec<Vec<(usize, RowResult)>> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..jobs)
            .map(|_| {
                scope.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(f) = files.get(i) else { break };
                        mine.push((i, row(&RunSource::from(f))));
                    }
                    mine
                })
            })
            .collect();
        workers
            .into_iter()
            .map(|w| {
                // A reader never panics on input; should it still, the files it held are
                // reported as unread rather than the panic re-raised.
                w.join().unwrap_or_default()
            })
            .collect()
    });
    for (i, r) in done.into_iter().flatten() {
        results[i] = Some(r);
    }
    let mut rows = Vec::new();
    let mut problems = 0usize;
    for (r, file) in results.into_iter().zip(&files) {
        match r {
            Some(Ok((row, warnings))) => {
                for w in &warnings {
                    eprintln!("warning: {w}");
                }
                if !warnings.is_empty() {
                    problems += 1;
                }
                rows.push(row);
            }
            Some(Err(e)) => {
                eprintln!("warning: skipped: {e}");
                problems += 1;
            }
            None => {
                eprintln!(
                    "warning: skipped: {}: its reader stopped unexpectedly",
                    file.display()
                );
                problems += 1;
            }
        }
    }
    let experiments: BTreeSet<&str> = rows.iter().map(|r| r.experiment.as_str()).collect();
    if experiments.len() > 1 {
        eprintln!(
            "note: these runs come from {} different configs (column `experiment`: {}); compare within one",
            experiments.len(),
            experiments.iter().copied().collect::<Vec<_>>().join(", ")
        );
    }
    if problems > 0 {
        eprintln!(
            "warning: {problems} of {} files were incomplete or unreadable (see above)",
            files.len()
        );
    }
    Ok((rows, problems))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(
        clippy::float_cmp,
        reason = "the expected shares are exact binary fractions"
    )]
    fn shares_of_counts_near_u32_max_do_not_overflow() {
        // Summed in u32 these overflowed (a panic in debug builds, re-raised by the join).
        assert_eq!(shares([u32::MAX, u32::MAX, 0, 0]), [0.5, 0.5, 0.0, 0.0]);
        assert_eq!(shares([0u32; 4]), [0.0; 4]);
        assert_eq!(shares([1, 3]), [0.25, 0.75]);
    }

    /// The > 50% rule on the agent types a run records, for group types whose shares
    /// (Tables 4 and 5) sit on either side of it: Q (3/5 detectors) and A (all
    /// communicators) have a caste; I (1/5, 2/5, 2/5), W (0, 1/2, 1/2) and ZA (1/2, 1/2, 0)
    /// have none, since exactly half is not a majority. The paper lists I as specialized.
    #[test]
    fn specialized_group_is_a_strict_majority_of_one_type() {
        let run = |d: usize, e: usize, c: usize| {
            let t = |x: proto::AgentType, n: usize| std::iter::repeat_n(x as i32, n);
            proto::RunInfo {
                method: proto::Method::Heuristic as i32,
                agent_types: t(proto::AgentType::Detector, d)
                    .chain(t(proto::AgentType::Evaluator, e))
                    .chain(t(proto::AgentType::Communicator, c))
                    .collect(),
                ..proto::RunInfo::default()
            }
        };
        assert_eq!(specialized_group(&run(60, 20, 20)), Some(true), "Q");
        assert_eq!(specialized_group(&run(0, 0, 100)), Some(true), "A");
        assert_eq!(specialized_group(&run(51, 49, 0)), Some(true), "51 of 100");
        assert_eq!(specialized_group(&run(20, 40, 40)), Some(false), "I");
        assert_eq!(specialized_group(&run(0, 50, 50)), Some(false), "W");
        assert_eq!(specialized_group(&run(50, 50, 0)), Some(false), "ZA");
        // Not a heuristic run, or no types recorded: no answer.
        let ne = proto::RunInfo {
            method: proto::Method::Cone as i32,
            ..run(60, 20, 20)
        };
        assert_eq!(specialized_group(&ne), None);
        assert_eq!(specialized_group(&run(0, 0, 0)), None);
    }
}
