//! A sweep directory on disk (`redrock sim experiment --vary`), as analysis reads it: its
//! `sweep.toml` (the varied keys, their values and the points' directories), the runs each
//! point's `experiment.toml` expects, and whether several directories sweep the same
//! points.

use std::path::{Path, PathBuf};

use serde::Deserialize;

/// Errors reading a sweep.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// `sweep.toml` is missing or unreadable.
    #[error("{path}: {why}")]
    Manifest {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// Two sweep directories vary different keys or values.
    #[error("{a} and {b} are not sweeps of the same points (their --vary, preset or seed differ)")]
    Mismatch {
        /// One directory.
        a: PathBuf,
        /// The other.
        b: PathBuf,
    },
}

/// What `sweep.toml` says (the fields analysis needs).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct SweepManifest {
    /// Preset of every point.
    pub preset: String,
    /// Experiment seed of every point.
    pub seed: u64,
    /// The varied keys and values, in `--vary` order.
    pub vary: Vec<Varied>,
    /// The points, in sweep order.
    pub points: Vec<SweepPoint>,
}

/// One varied key.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Varied {
    /// Config key.
    pub key: String,
    /// Its values.
    pub values: Vec<String>,
}

/// One point.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct SweepPoint {
    /// Its directory, relative to the sweep's.
    pub dir: String,
    /// `KEY=VALUE` per varied key.
    pub settings: Vec<String>,
}

/// Only the grid's length of a point's `experiment.toml`: how many runs it should have.
#[derive(Deserialize)]
struct ExperimentGrid {
    // Its seeds are u64 beyond toml::Value's i64: not read.
    grid: Vec<serde::de::IgnoredAny>,
}

/// Reads `DIR/sweep.toml`.
pub fn read_manifest(dir: &Path) -> Result<SweepManifest, SweepError> {
    let path = dir.join("sweep.toml");
    let text = std::fs::read_to_string(&path).map_err(|e| SweepError::Manifest {
        path: path.clone(),
        why: if e.kind() == std::io::ErrorKind::NotFound {
            "not found: not a sweep directory (`sim experiment --vary ... --out DIR` writes it)"
                .to_owned()
        } else {
            e.to_string()
        },
    })?;
    let m: SweepManifest = toml::from_str(&text).map_err(|e| SweepError::Manifest {
        path: path.clone(),
        why: format!("not a readable sweep file: {e}"),
    })?;
    // Every point names one value of every varied key, in order.
    for (k, p) in m.points.iter().enumerate() {
        let keys: Vec<&str> = p
            .settings
            .iter()
            .map(|kv| kv.split_once('=').map_or(kv.as_str(), |(key, _)| key))
            .collect();
        let want: Vec<&str> = m.vary.iter().map(|v| v.key.as_str()).collect();
        if keys != want {
            return Err(SweepError::Manifest {
                path,
                why: format!(
                    "points[{k}].settings names {keys:?}; valid: one KEY=VALUE per varied key, {want:?}"
                ),
            });
        }
    }
    Ok(m)
}

/// The runs a point's experiment should have (its grid), or `None` if its
/// `experiment.toml` cannot be read (the point has not started).
#[must_use]
pub fn expected_runs(point_dir: &Path) -> Option<usize> {
    let text = std::fs::read_to_string(point_dir.join("experiment.toml")).ok()?;
    toml::from_str::<ExperimentGrid>(&text)
        .ok()
        .map(|g| g.grid.len())
}

/// Only each grid entry's method.
#[derive(Deserialize)]
struct GridMethods {
    grid: Vec<GridMethod>,
}

#[derive(Deserialize)]
struct GridMethod {
    method: String,
}

/// The runs of `method` a point's experiment should have, or `None` if its
/// `experiment.toml` cannot be read.
#[must_use]
pub fn expected_runs_of_method(point_dir: &Path, method: &str) -> Option<usize> {
    let text = std::fs::read_to_string(point_dir.join("experiment.toml")).ok()?;
    toml::from_str::<GridMethods>(&text)
        .ok()
        .map(|g| g.grid.iter().filter(|e| e.method == method).count())
}

/// Checks that `dirs` are sweeps of the same points; returns the first's manifest.
pub fn same_points(dirs: &[PathBuf]) -> Result<SweepManifest, SweepError> {
    let mut first: Option<(PathBuf, SweepManifest)> = None;
    for d in dirs {
        let m = read_manifest(d)?;
        match &first {
            None => first = Some((d.clone(), m)),
            Some((a, f))
                if f.vary != m.vary
                    || f.points != m.points
                    || f.preset != m.preset
                    || f.seed != m.seed =>
            {
                return Err(SweepError::Mismatch {
                    a: a.clone(),
                    b: d.clone(),
                });
            }
            Some(_) => {}
        }
    }
    first.map(|(_, m)| m).ok_or_else(|| SweepError::Manifest {
        path: PathBuf::from("sweep.toml"),
        why: "no sweep directory given".to_owned(),
    })
}
