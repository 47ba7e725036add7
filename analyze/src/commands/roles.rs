//! `redrock-analyze roles RUN.mcap`: role time fractions of one epoch.

use std::path::PathBuf;
use std::process::ExitCode;

use polars::prelude::{Column, DataFrame};

use crate::cli::{EXIT_PARTIAL, Format, UsageError};
use crate::ingest::{EpochKey, count_frames, key_of, read_run};
use crate::roles::{AgentRoles, Role, agent_roles, composition, iterations_of};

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

fn table(agents: &[AgentRoles]) -> DataFrame {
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
    .expect("columns of equal length")
}

/// Prints the roles of the selected epoch.
pub fn run(args: &RolesArgs) -> anyhow::Result<ExitCode> {
    // First pass: the summaries, to pick the epoch; second: only that epoch's frame
    // chunks, for the integrity check.
    let data = read_run(&args.file)?;
    let key = match args.epoch {
        Some(epoch) => EpochKey {
            generation: args.generation.unwrap_or(0),
            epoch,
            test: false,
        },
        None => match data.test().or(data.epochs.first()) {
            Some(e) if args.test && !e.test => {
                return Err(UsageError(format!(
                    "{}: no test simulation; epochs: {}",
                    args.file.display(),
                    data.available()
                ))
                .into());
            }
            Some(e) => key_of(e),
            None => {
                return Err(UsageError(format!(
                    "{}: no /epochs record{}",
                    args.file.display(),
                    if data.lost.is_some() {
                        " (the file ends before its first epoch finished)"
                    } else {
                        " (every --record level writes /epochs: summary, events and frames; \
                         this file was not written by a finished redrock-sim epoch)"
                    }
                ))
                .into());
            }
        },
    };
    // A heuristic run's only epoch is its test; --epoch 0 finds it too.
    let key = if data.epoch(key).is_none()
        && !key.test
        && data.epoch(EpochKey { test: true, ..key }).is_some()
    {
        EpochKey { test: true, ..key }
    } else {
        key
    };
    let Some(summary) = data.epoch(key) else {
        return Err(UsageError(format!(
            "{}: no {key} in the file; epochs: {}",
            args.file.display(),
            data.available()
        ))
        .into());
    };
    let iterations = iterations_of(summary);
    let agents: Vec<AgentRoles> = iterations
        .iter()
        .enumerate()
        .map(|(a, it)| agent_roles(a as u32, it))
        .collect();
    let group = composition(&agents);
    let mut code = ExitCode::SUCCESS;
    if let Some(lost) = &data.lost {
        eprintln!(
            "warning: {lost}; analyzed the {} epochs before it",
            data.epochs.len()
        );
        code = ExitCode::from(EXIT_PARTIAL);
    }
    // Frames, when present for this epoch at stride 1, must agree with the summary.
    let level = data.run.record_level();
    if level == redrock_schemas::proto::RecordLevel::Frames {
        // The epoch was found above, so the range exists; the whole clock is a safe fallback.
        let range = data.frames_log_time_nanos(key).unwrap_or(0..u64::MAX);
        let frames = count_frames(&args.file, key, range)?;
        if let Some(lost) = &frames.lost {
            eprintln!(
                "warning: {lost}; the frames of {key} were not cross-checked against its summary"
            );
            code = ExitCode::from(EXIT_PARTIAL);
        }
        // Only a complete stride-1 record of the epoch can be compared with its summary.
        // Epochs without frames (evolution runs record a few generations) have nothing to
        // compare; a stride-1 record with frames missing is itself an integrity error.
        let stride_one = data.run.frame_stride <= 1;
        if stride_one
            && frames.lost.is_none()
            && frames.frames > 0
            && frames.frames != summary.iterations
        {
            eprintln!(
                "error: log integrity: {}: {key} has {} frames at --frame-stride 1, its summary {} iterations",
                args.file.display(),
                frames.frames,
                summary.iterations
            );
            code = ExitCode::from(EXIT_PARTIAL);
        } else if frames.frames == summary.iterations {
            let counts = &frames.iterations;
            let mismatched: Vec<usize> = (0..iterations.len())
                .filter(|&a| counts.get(a) != Some(&iterations[a]))
                .collect();
            if !mismatched.is_empty() {
                eprintln!(
                    "error: log integrity: {}: /frames and /epochs disagree on the activities of {} agents (first: agent {}) in {key}",
                    args.file.display(),
                    mismatched.len(),
                    mismatched[0]
                );
                code = ExitCode::from(EXIT_PARTIAL);
            }
        }
    } else {
        eprintln!(
            "note: {} was recorded with --record {}: no /frames to cross-check the summaries \
             against (--record frames records them)",
            args.file.display(),
            redrock_schemas::record_level_flag(level)
        );
    }
    match args.format {
        Format::Json => {
            let out = serde_json::json!({
                "file": args.file,
                "epoch": {"generation": key.generation, "epoch": key.epoch, "test": key.test},
                "agents": agents,
                "group": {
                    "detectors": group.detectors,
                    "evaluators": group.evaluators,
                    "communicators": group.communicators,
                    "unspecialized": group.unspecialized,
                    "inactive": group.inactive,
                    "caste": group.caste.map(Role::name),
                },
            });
            println!("{}", serde_json::to_string_pretty(&out)?);
        }
        Format::Csv => super::print_csv(&mut table(&agents))?,
        Format::Table => {
            println!("{}: {key}", args.file.display());
            println!(
                "{:>5} {:>7} {:>8} {:>7} {:>11} {:>7}  role",
                "agent", "detect", "evaluate", "move", "communicate", "idle"
            );
            for a in &agents {
                println!(
                    "{:>5} {:>7.3} {:>8.3} {:>7.3} {:>11.3} {:>7.3}  {}",
                    a.agent,
                    a.detect,
                    a.evaluate,
                    a.r#move,
                    a.communicate,
                    a.idle,
                    a.role.name()
                );
            }
            println!(
                "group: detectors {:.2}, evaluators {:.2}, communicators {:.2}, unspecialized {:.2}, inactive {}; caste: {}",
                group.detectors,
                group.evaluators,
                group.communicators,
                group.unspecialized,
                group.inactive,
                group.caste.map_or("none", Role::name)
            );
        }
    }
    Ok(code)
}
