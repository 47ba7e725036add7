//! `redrock-analyze summary DIR_OR_FILES...`: one row per run. The table's `supply` is the
//! delivered share of the valued rocks, `evald` the evaluated share and `ex90` the
//! iteration by which 90% of them had been evaluated (`-`: never, or an older file).

use std::path::PathBuf;
use std::process::ExitCode;

use super::Format;
use crate::error::Exit;
use crate::runs::{frame, read_rows};

/// Arguments of `summary`.
#[derive(Debug, clap::Args)]
pub struct SummaryArgs {
    /// Run files or directories of them.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Files read in parallel (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    jobs: Option<u32>,
}

/// Prints one row per run.
pub fn run(args: &SummaryArgs) -> anyhow::Result<ExitCode> {
    let (rows, problems) = read_rows(&args.inputs, args.jobs)?;
    match args.format {
        Format::Json => redrock_schemas::outln!("{}", serde_json::to_string_pretty(&rows)?)?,
        Format::Csv => super::print_csv(&mut frame(&rows)?)?,
        Format::Table => {
            redrock_schemas::outln!(
                "{:<40} {:<8} {:<13} {:<5} {:>3} {:>6} {:>6} {:>6} {:>6} {:>6} {:>5} {:>5} {:>5} {:>5}  caste",
                "file",
                "exp",
                "method",
                "group",
                "s",
                "rrvg",
                "valued",
                "supply",
                "evald",
                "ex90",
                "det",
                "eval",
                "comm",
                "unsp"
            )?;
            let f = |v: Option<f64>| v.map_or("-".to_owned(), |x| format!("{x:.2}"));
            for r in &rows {
                let name = std::path::Path::new(&r.file)
                    .file_name()
                    .map_or(r.file.clone(), |n| n.to_string_lossy().into_owned());
                redrock_schemas::outln!(
                    "{:<40} {:<8} {:<13} {:<5} {:>3} {:>6} {:>6} {:>6} {:>6} {:>6} {:>5} {:>5} {:>5} {:>5}  {}",
                    name,
                    r.experiment,
                    r.method,
                    r.group,
                    r.structure,
                    r.rrvg.map_or("-".to_owned(), |v| v.to_string()),
                    r.valued_rocks.map_or("-".to_owned(), |v| v.to_string()),
                    f(r.supply_fraction),
                    f(r.evaluated_fraction),
                    r.iteration_ninety_evaluated
                        .map_or("-".to_owned(), |v| v.to_string()),
                    f(r.detectors),
                    f(r.evaluators),
                    f(r.communicators),
                    f(r.unspecialized),
                    r.caste.as_deref().unwrap_or("-")
                )?;
            }
        }
    }
    Ok(if problems > 0 {
        ExitCode::from(Exit::Partial)
    } else {
        ExitCode::SUCCESS
    })
}
