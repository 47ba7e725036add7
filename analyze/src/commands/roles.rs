//! `redrock-analyze roles RUN.mcap`: role time fractions of one epoch.

use std::path::PathBuf;
use std::process::ExitCode;

use polars::prelude::{Column, DataFrame};

use redrock_schemas::validate::EpochFacts;
use redrock_schemas::{RunSource, proto};

use super::Format;
use crate::error::{Exit, PartialError, UsageError};
use crate::ingest::{EpochKey, RunData, count_frames, key_of, read_run};
use crate::roles::{
    AgentRoles, Composition, Iterations, Role, agent_roles, composition, iterations_of,
};

/// Arguments of `roles`.
#[derive(Debug, clap::Args)]
pub struct RolesArgs {
    /// The run file.
    file: PathBuf,
    /// Epoch to analyze (with `--generation` for NE runs; default generation 0).
    #[arg(long, conflicts_with = "test")]
    epoch: Option<u32>,
    /// Generation of `--epoch`.
    #[arg(long, requires = "epoch")]
    generation: Option<u32>,
    /// The test simulation (the default when the file has one).
    #[arg(long)]
    test: bool,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

fn table(agents: &[AgentRoles]) -> polars::prelude::PolarsResult<DataFrame> {
    let col_f = |name: &str, f: fn(&AgentRoles) -> f64| {
        Column::new(name.into(), agents.iter().map(f).collect::<Vec<_>>())
    };
    DataFrame::new(
        agents.len(),
        vec![
            Column::new(
                "agent".into(),
                agents.iter().map(|a| a.agent).collect::<Vec<_>>(),
            ),
            col_f("detect", |a| a.detect),
            col_f("evaluate", |a| a.evaluate),
            col_f("move", |a| a.r#move),
            col_f("communicate", |a| a.communicate),
            col_f("idle", |a| a.idle),
            Column::new(
                "role".into(),
                agents.iter().map(|a| a.role.name()).collect::<Vec<_>>(),
            ),
            Column::new(
                "specialized".into(),
                agents.iter().map(|a| a.specialized).collect::<Vec<_>>(),
            ),
        ],
    )
}

/// Which epoch [`analyze`] reads.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Selection {
    /// `--epoch`.
    pub epoch: Option<u32>,
    /// `--generation` (with `epoch`; default 0).
    pub generation: Option<u32>,
    /// `--test`.
    pub test: bool,
}

/// Where the activity counts behind the roles come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CountSource {
    /// The epoch's `/epochs` summary (checked against its frames where they exist).
    Summary,
    /// The epoch's frames, the summary being missing (cut short, or left out as invalid).
    Frames {
        /// Iterations `first..end` are covered.
        first: u32,
        /// See `first`.
        end: u32,
        /// Frames counted.
        frames: u32,
        /// One frame every `stride` iterations.
        stride: u32,
    },
}

/// The roles of one epoch, and what reading the file found on the way.
#[derive(Debug, Clone)]
pub struct Roles {
    /// The epoch.
    pub key: EpochKey,
    /// Every agent.
    pub agents: Vec<AgentRoles>,
    /// The group.
    pub group: Composition,
    /// Where the counts come from.
    pub counts: CountSource,
    /// What was lost or inconsistent, one line each: the answer is partial (exit code 3).
    pub warnings: Vec<String>,
    /// Remarks that change nothing (exit code 0).
    pub notes: Vec<String>,
}

fn roles_of(iterations: &[Iterations]) -> Vec<AgentRoles> {
    iterations
        .iter()
        .zip(0u32..)
        .map(|(it, a)| agent_roles(a, it))
        .collect()
}

/// Why epoch `key` has no summary in `data`.
fn why_no_summary(data: &RunData) -> &'static str {
    if data
        .integrity
        .kinds()
        .iter()
        .any(|k| k.first.topic == redrock_schemas::topics::EPOCHS)
    {
        "its summary was left out as invalid, see above"
    } else if data.lost.is_some() {
        "the file ends before the epoch finished"
    } else {
        "the file has none"
    }
}

/// Reads the roles of the selected epoch: from its summary, cross-checked against its frames
/// where they were recorded; from its frames alone where the summary is missing.
pub fn analyze(source: &RunSource, selection: Selection) -> anyhow::Result<Roles> {
    // First pass: the summaries, to pick the epoch; second: only that epoch's frame
    // chunks, for the integrity check (or for the counts, without a summary).
    let path = source.path();
    let data = read_run(source)?;
    let mut warnings = data.integrity.warnings(path);
    if let Some(lost) = &data.lost {
        warnings.push(format!(
            "{lost}; analyzed the {} epochs before it",
            data.epochs.len()
        ));
    }
    let failed = |message: String, warnings: &[String]| -> anyhow::Error {
        if data.is_whole() {
            UsageError(message).into()
        } else {
            PartialError {
                warnings: warnings.to_vec(),
                message,
            }
            .into()
        }
    };
    let frames_recorded = data.header.record_level == proto::RecordLevel::Frames;
    // Epochs whose roles the frames can give, the summary being missing.
    let has_frames = |w: &&EpochFacts| frames_recorded && w.detail;
    let key = match selection.epoch {
        Some(epoch) => EpochKey {
            generation: selection.generation.unwrap_or(0),
            epoch,
            test: false,
        },
        None => {
            let test = data.test().map(key_of).or_else(|| {
                data.worlds
                    .iter()
                    .filter(has_frames)
                    .find(|w| w.test)
                    .map(EpochKey::from)
            });
            let first = data
                .epochs
                .first()
                .map(key_of)
                .or_else(|| data.worlds.iter().find(has_frames).map(EpochKey::from));
            match (test, first) {
                (None, Some(_)) if selection.test => {
                    return Err(failed(
                        format!(
                            "{}: no test simulation; epochs: {}",
                            path.display(),
                            data.available()
                        ),
                        &warnings,
                    ));
                }
                (Some(k), _) | (None, Some(k)) => k,
                (None, None) => {
                    return Err(failed(
                        format!(
                            "{}: no /epochs record{}",
                            path.display(),
                            if data.lost.is_some() {
                                " (the file ends before its first epoch finished)"
                            } else if !data.integrity.is_clean() {
                                " that passed validation (see above)"
                            } else {
                                " (every --record level writes /epochs: summary, events and frames; \
                                 this file was not written by a finished redrock-sim epoch)"
                            }
                        ),
                        &warnings,
                    ));
                }
            }
        }
    };
    // A heuristic run's only epoch is its test; --epoch 0 finds it too.
    let present = |k: EpochKey| data.epoch(k).is_some() || data.world(k).is_some();
    let key = if !present(key) && !key.test && present(EpochKey { test: true, ..key }) {
        EpochKey { test: true, ..key }
    } else {
        key
    };
    let mut notes = Vec::new();
    let (agents, counts) = if let Some(summary) = data.epoch(key) {
        let iterations = iterations_of(summary);
        if frames_recorded {
            cross_check(source, &data, key, summary, &iterations, &mut warnings)?;
        } else {
            notes.push(format!(
                "{} was recorded with --record {}: no /frames to cross-check the summaries \
                 against (--record frames records them)",
                path.display(),
                redrock_schemas::record_level_flag(data.header.record_level)
            ));
        }
        (roles_of(&iterations), CountSource::Summary)
    } else if let Some(world) = data.world(key).filter(has_frames) {
        // Partial data gives a partial answer: the roles over the frames that are there.
        let why = why_no_summary(&data);
        let range = data.world_log_time_nanos(key).unwrap_or(0..u64::MAX);
        let frames = count_frames(source, &data, key, range)?;
        warnings.extend(frames.integrity.warnings(path));
        if let Some(lost) = &frames.lost {
            warnings.push(format!("{lost}; counted the frames of {key} before it"));
        }
        let (Some(first), Some(last)) = (frames.first_iteration, frames.last_iteration) else {
            let none = if frames.integrity.is_clean() {
                "no frames yet"
            } else {
                "no frames that passed validation"
            };
            return Err(PartialError {
                warnings,
                message: format!(
                    "{}: {key} has no /epochs summary ({why}) and {none}; nothing to analyze",
                    path.display()
                ),
            }
            .into());
        };
        let stride = data.header.frame_stride;
        let end = last.saturating_add(1);
        warnings.push(format!(
            "{}: {key} has no /epochs summary ({why}); its roles are computed from its {} \
             frames, iterations {first}..{end}{} of the epoch{}",
            path.display(),
            frames.frames,
            if stride > 1 {
                format!(" (one frame every {stride} iterations: --frame-stride {stride})")
            } else {
                String::new()
            },
            world
                .iterations
                .map_or(String::new(), |n| format!(" (of 0..{n})")),
        ));
        (
            roles_of(&frames.iterations),
            CountSource::Frames {
                first,
                end,
                frames: frames.frames,
                stride,
            },
        )
    } else {
        return Err(failed(
            format!(
                "{}: no {key} in the file; epochs: {}",
                path.display(),
                data.available()
            ),
            &warnings,
        ));
    };
    let group = composition(&agents);
    Ok(Roles {
        key,
        agents,
        group,
        counts,
        warnings,
        notes,
    })
}

/// Frames, when present for the epoch at stride 1, must agree with its summary.
fn cross_check(
    source: &RunSource,
    data: &RunData,
    key: EpochKey,
    summary: &proto::EpochSummary,
    iterations: &[Iterations],
    warnings: &mut Vec<String>,
) -> anyhow::Result<()> {
    let path = source.path();
    // The epoch was found, so the range exists; the whole clock is a safe fallback.
    let range = data.frames_log_time_nanos(key).unwrap_or(0..u64::MAX);
    let frames = count_frames(source, data, key, range)?;
    warnings.extend(frames.integrity.warnings(path));
    if let Some(lost) = &frames.lost {
        warnings.push(format!(
            "{lost}; the frames of {key} were not cross-checked against its summary"
        ));
    }
    // Only a complete stride-1 record of the epoch can be compared with its summary.
    // Epochs without frames (evolution runs record a few generations) have nothing to
    // compare; a stride-1 record with frames missing is itself an integrity error.
    let stride_one = data.header.frame_stride <= 1;
    if stride_one
        && frames.lost.is_none()
        && frames.frames > 0
        && frames.frames != summary.iterations
    {
        warnings.push(format!(
            "log integrity: {}: {key} has {} frames at --frame-stride 1, its summary {} iterations",
            path.display(),
            frames.frames,
            summary.iterations
        ));
    } else if frames.frames == summary.iterations {
        let counts = &frames.iterations;
        let mismatched: Vec<usize> = (0..iterations.len())
            .filter(|&a| counts.get(a) != Some(&iterations[a]))
            .collect();
        if let Some(first) = mismatched.first() {
            warnings.push(format!(
                "log integrity: {}: /frames and /epochs disagree on the activities of {} agents (first: agent {first}) in {key}",
                path.display(),
                mismatched.len(),
            ));
        }
    }
    Ok(())
}

/// Prints the roles of the selected epoch.
pub fn run(args: &RolesArgs) -> anyhow::Result<ExitCode> {
    let selection = Selection {
        epoch: args.epoch,
        generation: args.generation,
        test: args.test,
    };
    let r = analyze(&RunSource::from(&args.file), selection)?;
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    for n in &r.notes {
        eprintln!("note: {n}");
    }
    let code = if r.warnings.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(Exit::Partial)
    };
    match args.format {
        Format::Json => {
            let out = serde_json::json!({
                "file": args.file,
                "epoch": {"generation": r.key.generation, "epoch": r.key.epoch, "test": r.key.test},
                "counts": match r.counts {
                    CountSource::Summary => serde_json::json!({"source": "summary"}),
                    CountSource::Frames { first, end, frames, stride } => serde_json::json!({
                        "source": "frames",
                        "iterations": [first, end],
                        "frames": frames,
                        "frame_stride": stride,
                    }),
                },
                "agents": r.agents,
                "group": {
                    "detectors": r.group.detectors,
                    "evaluators": r.group.evaluators,
                    "communicators": r.group.communicators,
                    "unspecialized": r.group.unspecialized,
                    "inactive": r.group.inactive,
                    "caste": r.group.caste.map(Role::name),
                },
            });
            redrock_schemas::outln!("{}", serde_json::to_string_pretty(&out)?)?;
        }
        Format::Csv => super::print_csv(&mut table(&r.agents)?)?,
        Format::Table => {
            match r.counts {
                CountSource::Summary => {
                    redrock_schemas::outln!("{}: {}", args.file.display(), r.key)
                }
                CountSource::Frames { first, end, .. } => redrock_schemas::outln!(
                    "{}: {}, from its frames of iterations {first}..{end} (no summary)",
                    args.file.display(),
                    r.key
                ),
            }?;
            redrock_schemas::outln!(
                "{:>5} {:>7} {:>8} {:>7} {:>11} {:>7}  role",
                "agent",
                "detect",
                "evaluate",
                "move",
                "communicate",
                "idle"
            )?;
            for a in &r.agents {
                redrock_schemas::outln!(
                    "{:>5} {:>7.3} {:>8.3} {:>7.3} {:>11.3} {:>7.3}  {}",
                    a.agent,
                    a.detect,
                    a.evaluate,
                    a.r#move,
                    a.communicate,
                    a.idle,
                    a.role.name()
                )?;
            }
            redrock_schemas::outln!(
                "group: detectors {:.2}, evaluators {:.2}, communicators {:.2}, unspecialized {:.2}, inactive {}; caste: {}",
                r.group.detectors,
                r.group.evaluators,
                r.group.communicators,
                r.group.unspecialized,
                r.group.inactive,
                r.group.caste.map_or("none", Role::name)
            )?;
        }
    }
    Ok(code)
}
