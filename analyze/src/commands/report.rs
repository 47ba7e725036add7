//! `redrock-analyze report DIR_OR_FILES... --out REPORT_DIR`: the paper's tables and claims.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::claims::Options;
use crate::error::{Exit, PartialError};
use crate::runs::read_rows;

/// Arguments of `report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// Run files or directories of them.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Directory for report.md and tables/.
    #[arg(long)]
    out: PathBuf,
    /// C3's equivalence margin (TOST), as a fraction of the specialized heuristic's mean
    /// RRVG.
    #[arg(long, default_value_t = 0.1, value_parser = margin)]
    equivalence_margin: f64,
}

/// Parses an equivalence margin: a fraction in (0, 1).
pub(crate) fn margin(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(m) if m > 0.0 && m < 1.0 => Ok(m),
        _ => Err(format!("{s}: expected a fraction in (0, 1), e.g. 0.1")),
    }
}

/// Writes one report per experiment found in the inputs.
pub fn run(args: &ReportArgs) -> anyhow::Result<ExitCode> {
    let options = Options {
        equivalence_margin: args.equivalence_margin,
    };
    let (rows, problems) = read_rows(&args.inputs, None)?;
    if rows.is_empty() {
        // read_rows has said why for each file.
        return Err(PartialError {
            warnings: Vec::new(),
            message: "no run could be read; no report written".to_owned(),
        }
        .into());
    }
    let written = crate::report::write_reports(&args.out, rows, options)?;
    if written.len() > 1 {
        eprintln!(
            "note: {} experiments (different configs) in the inputs: one report each, never averaged together",
            written.len()
        );
    }
    for md in &written {
        redrock_schemas::outln!("{}", md.display())?;
    }
    Ok(if problems > 0 {
        ExitCode::from(Exit::Partial)
    } else {
        ExitCode::SUCCESS
    })
}
