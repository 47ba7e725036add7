//! An experiment on disk: `experiment.toml` (the grid of runs, their seeds and the
//! configuration), a sweep's `sweep.toml` (the varied keys and the points), and the grid in
//! its fixed order. The files are the contract between shards, `--resume`, `status`,
//! `verify` and the analysis.

use serde::{Deserialize, Serialize};

use crate::groups::GROUP_TYPES;
use crate::presets::Preset;
use crate::record::RecordLevel;
use crate::rng::derive_seed;
use crate::spec::{Method, RunSpec, SpecError};
use redrock_schemas::config::Config;

pub mod lock;
pub mod plan;
pub mod runner;

/// One run of the grid, as listed in `experiment.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridRun {
    /// File name inside the experiment directory.
    pub file: String,
    /// Method.
    pub method: Method,
    /// Heuristic group type (empty for NE).
    pub group: String,
    /// Degree of structure.
    pub structure: u32,
    /// Run index within the cell.
    pub run: u32,
    /// Run seed (shared by every method and group of the same structure and run, so they
    /// face the same worlds: common random numbers).
    pub seed: u64,
}

impl GridRun {
    /// The run's spec under `config`, recording at `record` (every frame of the frames it
    /// records, as an experiment does).
    ///
    /// # Errors
    /// The structure or group is out of range for the spec.
    pub fn spec(&self, config: Config, record: RecordLevel) -> Result<RunSpec, SpecError> {
        let group = (self.method == Method::Heuristic).then_some(self.group.as_str());
        RunSpec::new(crate::spec::Request {
            method: self.method,
            group,
            structure: self.structure,
            seed: self.seed,
            config,
            record,
            frame_stride: 1,
            frame_generations: None,
        })
    }
}

/// `experiment.toml`: the grid, the config and the seeds. Shards and `--resume` refuse to
/// mix runs of different experiments in one directory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExperimentFile {
    /// Preset.
    pub preset: Preset,
    /// Experiment seed.
    pub seed: u64,
    /// NE record level.
    pub record: String,
    /// Heuristic record level.
    pub heuristic_record: String,
    /// Structures.
    pub structures: Vec<u32>,
    /// Runs per cell.
    pub runs: u32,
    /// A sweep's point: the `KEY=VALUE` settings (one per `--vary`) this experiment applies
    /// on top of the sweep's config; empty outside a sweep.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub point: Vec<String>,
    /// The effective configuration of every run.
    #[serde(deserialize_with = "recorded_config")]
    pub config: Config,
    /// Every run of the grid, in grid order.
    pub grid: Vec<GridRun>,
}

/// Reads a recorded configuration as it ran: settings added since take the value from
/// before them ([`redrock_schemas::config::text::fill_added_settings`]), the rest today's defaults.
fn recorded_config<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Config, D::Error> {
    let mut table = <toml::Table as serde::Deserialize>::deserialize(d)?;
    redrock_schemas::config::text::fill_added_settings(&mut table);
    table.try_into().map_err(serde::de::Error::custom)
}

/// `DIR/sweep.toml`: what a sweep varies and where each point's experiment is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepFile {
    /// Preset of every point.
    pub preset: Preset,
    /// Experiment seed of every point (so every point faces the same worlds).
    pub seed: u64,
    /// The varied keys with their values, in `--vary` order.
    pub vary: Vec<Varied>,
    /// The points, in sweep order (the first key outermost).
    pub points: Vec<SweepPoint>,
}

/// One `--vary`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Varied {
    /// Config key, e.g. `world.valued_rocks`.
    pub key: String,
    /// Its values, as given.
    pub values: Vec<String>,
}

/// One point of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    /// Its experiment directory, relative to the sweep's.
    pub dir: String,
    /// Its `KEY=VALUE` settings, one per varied key.
    pub settings: Vec<String>,
}

/// The grid in its fixed order: heuristic groups (table order), conventional, CONE, random
/// search; then structures; then runs.
#[must_use]
pub fn grid(methods: &[Method], structures: &[u32], runs: u32, seed: u64) -> Vec<GridRun> {
    let mut cells: Vec<(Method, String)> = Vec::new();
    for m in Method::ALL {
        if !methods.contains(&m) {
            continue;
        }
        match m {
            Method::Heuristic => cells.extend(GROUP_TYPES.iter().map(|g| (m, g.name.to_owned()))),
            _ => cells.push((m, String::new())),
        }
    }
    let mut out = Vec::new();
    for (method, group) in cells {
        for &structure in structures {
            for run in 0..runs {
                let name = match method {
                    Method::Heuristic => format!("heuristic-{group}"),
                    m => m.name().to_owned(),
                };
                out.push(GridRun {
                    file: format!("{name}-s{structure}-r{run:02}.mcap"),
                    method,
                    group: group.clone(),
                    structure,
                    run,
                    seed: derive_seed(seed, u64::from(structure), u64::from(run), 0),
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An `experiment.toml` written before `world.structure_sigma_scale` existed ran with the
    /// table as written (scale 1), not today's calibrated default (0.5); run seeds above
    /// `i64::MAX` survive the reading.
    #[test]
    fn an_old_manifest_reads_as_it_ran() {
        let file = ExperimentFile {
            preset: Preset::Smoke,
            seed: u64::MAX - 1,
            record: "summary".into(),
            heuristic_record: "summary".into(),
            structures: vec![1],
            runs: 1,
            point: Vec::new(),
            config: Config::default(),
            grid: grid(&[Method::Cone], &[1], 1, u64::MAX - 1),
        };
        let text = toml::to_string(&file).unwrap();
        assert!(file.grid[0].seed > i64::MAX as u64, "{}", file.grid[0].seed);
        assert_eq!(toml::from_str::<ExperimentFile>(&text).unwrap(), file);
        let old = text
            .lines()
            .filter(|l| !l.starts_with("structure_sigma_scale"))
            .collect::<Vec<_>>()
            .join("\n");
        assert_ne!(old, text);
        let read: ExperimentFile = toml::from_str(&old).unwrap();
        assert!((read.config.world.structure_sigma_scale - 1.0).abs() < f64::EPSILON);
        assert_eq!(read.grid, file.grid);
    }
}
