//! The plan on disk: the arguments that shape an experiment's grid (`--vary`,
//! `--structures`, `--shard`), a sweep's points and its `sweep.toml`, and the
//! `experiment.toml` each experiment directory holds, written or checked against the
//! request before any run starts.

use std::path::Path;

use crate::experiment::{ExperimentFile, SweepFile, SweepPoint, Varied};
use crate::record::RecordLevel;
use redrock_schemas::exit::UsageError;

/// Splits `KEY=V1,V2,...` into the key and its values; commas inside brackets, braces or
/// quotes belong to a value (`world.lander_voxels=[0,0,0],[100,100,0]`).
///
/// # Errors
/// A malformed argument, named.
pub fn parse_vary(arg: &str) -> Result<Varied, UsageError> {
    let bad = |why: &str| UsageError(format!("--vary {arg}: {why}; expected KEY=V1,V2[,...]"));
    let (key, list) = arg.split_once('=').ok_or_else(|| bad("no '='"))?;
    let key = key.trim();
    if key.is_empty() {
        return Err(bad("no key"));
    }
    let mut values = Vec::new();
    let (mut depth, mut quote, mut current) = (0i32, None::<char>, String::new());
    for ch in list.chars() {
        match (quote, ch) {
            (Some(q), c) if c == q => quote = None,
            (None, '"' | '\'') => quote = Some(ch),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                values.push(std::mem::take(&mut current).trim().to_owned());
                continue;
            }
            _ => {}
        }
        current.push(ch);
    }
    values.push(current.trim().to_owned());
    if depth != 0 || quote.is_some() {
        return Err(bad("unbalanced brackets or quotes"));
    }
    if values.iter().any(String::is_empty) {
        return Err(bad("an empty value"));
    }
    for (k, v) in values.iter().enumerate() {
        if values[..k].contains(v) {
            return Err(bad(&format!("the value {v} is given twice")));
        }
    }
    Ok(Varied {
        key: key.to_owned(),
        values,
    })
}

/// A point's directory name: `name=value` per key, joined by `,`; the name is the key's
/// last part (`valued_rocks`) unless two varied keys share it. Characters a shell or a file
/// system would trip on become `-` or are dropped.
fn point_dir(names: &[String], values: &[&str]) -> String {
    let clean = |v: &str| -> String {
        v.chars()
            .filter_map(|c| match c {
                c if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-' | '+') => Some(c),
                ',' | ' ' | '/' | ':' => Some('-'),
                _ => None,
            })
            .collect()
    };
    names
        .iter()
        .zip(values)
        .map(|(n, v)| format!("{n}={}", clean(v)))
        .collect::<Vec<_>>()
        .join(",")
}

/// The points of `vary` (cartesian product, the first key outermost), with their dirs.
pub(super) fn sweep_points(vary: &[Varied]) -> Result<Vec<SweepPoint>, UsageError> {
    for (k, v) in vary.iter().enumerate() {
        if vary[..k].iter().any(|w| w.key == v.key) {
            return Err(UsageError(format!(
                "--vary {}: the key is varied twice; give all its values in one --vary",
                v.key
            )));
        }
    }
    let short = |key: &str| key.rsplit('.').next().unwrap_or(key).to_owned();
    let names: Vec<String> = vary
        .iter()
        .map(|v| {
            let n = short(&v.key);
            if vary.iter().filter(|w| short(&w.key) == n).count() > 1 {
                v.key.clone()
            } else {
                n
            }
        })
        .collect();
    let mut combos: Vec<Vec<&str>> = vec![Vec::new()];
    for v in vary {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                v.values.iter().map(move |x| {
                    let mut c = c.clone();
                    c.push(x.as_str());
                    c
                })
            })
            .collect();
    }
    let points: Vec<SweepPoint> = combos
        .iter()
        .map(|c| SweepPoint {
            dir: point_dir(&names, c),
            settings: vary
                .iter()
                .zip(c)
                .map(|(v, x)| format!("{}={x}", v.key))
                .collect(),
        })
        .collect();
    for (k, p) in points.iter().enumerate() {
        if let Some(q) = points[..k].iter().find(|q| q.dir == p.dir) {
            return Err(UsageError(format!(
                "--vary: the points {} and {} would share the directory {}",
                q.settings.join(" "),
                p.settings.join(" "),
                p.dir
            )));
        }
    }
    Ok(points)
}

/// Writes `DIR/sweep.toml`, or checks that the one there is this sweep's.
pub(super) fn write_or_check_sweep(dir: &Path, sweep: &SweepFile) -> Result<(), UsageError> {
    let path = dir.join("sweep.toml");
    if dir.join("experiment.toml").exists() {
        return Err(UsageError(format!(
            "{}: this directory holds an experiment, not a sweep; use a new --out for --vary",
            dir.display()
        )));
    }
    match std::fs::read_to_string(&path) {
        Ok(existing) => match toml::from_str::<SweepFile>(&existing) {
            Ok(theirs) if theirs == *sweep => Ok(()),
            Ok(_) => Err(UsageError(format!(
                "{}: this directory holds another sweep (its preset, seed or --vary differ); use a new --out or the same settings",
                path.display()
            ))),
            Err(e) => Err(UsageError(format!(
                "{}: unreadable sweep file: {e}",
                path.display()
            ))),
        },
        Err(_) => write_atomic(
            dir,
            "sweep.toml",
            &toml::to_string(sweep).expect("sweep serializes"),
        ),
    }
}

/// Writes `dir/name` through a temporary file and a rename: shards starting together must
/// not see a half-written file. The temporary name carries host and pid: shards on
/// different nodes can have the same pid.
fn write_atomic(dir: &Path, name: &str, text: &str) -> Result<(), UsageError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| UsageError(format!("--out {}: {e}", dir.display())))?;
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.{host}.{}", std::process::id()));
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, dir.join(name)))
        .map_err(|e| UsageError(format!("--out {}: cannot write {name}: {e}", dir.display())))
}

/// Structures from a list and ranges (`0-9`, `0,4,7-9`), sorted and without repeats.
///
/// # Errors
/// Anything else, named.
pub fn parse_structures(s: &str) -> Result<Vec<u32>, UsageError> {
    let bad = || {
        UsageError(format!(
            "--structures {s}: expected a list of 0..=9 and ranges, e.g. 0-9 or 0,4,7-9"
        ))
    };
    let mut out = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (a, b) = part.split_once('-').unwrap_or((part, part));
        let (a, b): (u32, u32) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        if a > b || b > 9 {
            return Err(bad());
        }
        out.extend(a..=b);
    }
    out.sort_unstable();
    out.dedup();
    if out.is_empty() {
        return Err(bad());
    }
    Ok(out)
}

/// `I/N` (1-based, as Slurm's array index) as the 0-based shard and the count.
///
/// # Errors
/// Anything else, named.
pub fn parse_shard(s: &str) -> Result<(usize, usize), UsageError> {
    let bad = |why: &str| {
        UsageError(format!(
            "--shard {s}: {why}; expected I/N with 1 <= I <= N (Slurm: --array=1-N)"
        ))
    };
    let (i, n) = s.split_once('/').ok_or_else(|| bad("no '/'"))?;
    let i: usize = i.trim().parse().map_err(|_| bad("I is not a number"))?;
    let n: usize = n.trim().parse().map_err(|_| bad("N is not a number"))?;
    if n == 0 || i == 0 || i > n {
        return Err(bad("out of range"));
    }
    Ok((i - 1, n))
}

pub(super) fn level_name(l: RecordLevel) -> String {
    format!("{l:?}").to_lowercase()
}

pub(super) fn write_or_check_manifest(
    dir: &Path,
    manifest: &ExperimentFile,
) -> Result<(), UsageError> {
    if check_manifest(dir, manifest)? {
        return Ok(());
    }
    let text = toml::to_string(manifest).expect("manifest serializes");
    write_atomic(dir, "experiment.toml", &text)
}

/// Whether `dir` already holds this experiment's `experiment.toml` (`false`: none yet); an
/// error when it holds another experiment's, or one that cannot be read.
pub(super) fn check_manifest(dir: &Path, manifest: &ExperimentFile) -> Result<bool, UsageError> {
    let path = dir.join("experiment.toml");
    match std::fs::read_to_string(&path) {
        Ok(existing) => {
            let theirs: Result<ExperimentFile, _> = toml::from_str(&existing);
            match theirs {
                Ok(t) if t == *manifest => Ok(true),
                Ok(t) => {
                    let what = if t.config == manifest.config {
                        "grid or seeds"
                    } else {
                        "config"
                    };
                    Err(UsageError(format!(
                        "{}: this directory holds another experiment (its {what} differs from this command's); use a new --out or the same settings",
                        path.display()
                    )))
                }
                Err(e) => Err(UsageError(format!(
                    "{}: unreadable experiment file: {e}",
                    path.display()
                ))),
            }
        }
        Err(_) => Ok(false),
    }
}

/// The runs of shard `shard` (0-based) of `shards`: every `shards`-th run of the grid from
/// the `shard`-th, so each shard gets a mix of methods and structures and the shards' sizes
/// differ by at most one.
pub(super) fn shard_runs<T>(all: Vec<T>, shard: usize, shards: usize) -> Vec<T> {
    all.into_iter()
        .enumerate()
        .filter(|(k, _)| k % shards == shard)
        .map(|(_, r)| r)
        .collect()
}
