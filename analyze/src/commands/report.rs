//! `redrock-analyze report DIR_OR_FILES... --out REPORT_DIR`: the paper's tables and claims.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use polars::prelude::{ParquetWriter, SerWriter};

use crate::claims::Options;
use crate::cli::{EXIT_PARTIAL, PartialError, UsageError};
use crate::runs::{Row, frame, read_rows};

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

fn write_report(dir: &Path, rows: &[Row], options: Options) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir.join("tables"))
        .map_err(|e| UsageError(format!("--out {}: {e}", dir.display())))?;
    let (md, _) = crate::report::render(rows, options);
    std::fs::write(dir.join("report.md"), md)?;
    let mut df = frame(rows)?;
    let mut csv = std::fs::File::create(dir.join("tables/runs.csv"))?;
    polars::prelude::CsvWriter::new(&mut csv)
        .include_header(true)
        .finish(&mut df)?;
    ParquetWriter::new(std::fs::File::create(dir.join("tables/runs.parquet"))?).finish(&mut df)?;
    std::fs::create_dir_all(dir.join("plots"))?;
    crate::report::plots(&dir.join("plots"), rows)?;
    Ok(())
}

/// Writes one report per experiment found in the inputs.
pub fn run(args: &ReportArgs) -> anyhow::Result<ExitCode> {
    let options = Options {
        equivalence_margin: args.equivalence_margin,
    };
    let (rows, problems) = read_rows(&args.inputs, None)?;
    let mut by_experiment: BTreeMap<String, Vec<Row>> = BTreeMap::new();
    for r in rows {
        by_experiment
            .entry(r.experiment.clone())
            .or_default()
            .push(r);
    }
    if by_experiment.is_empty() {
        // read_rows has said why for each file.
        return Err(PartialError {
            warnings: Vec::new(),
            message: "no run could be read; no report written".to_owned(),
        }
        .into());
    }
    if let [(_, rows)] = &by_experiment.iter().collect::<Vec<_>>()[..] {
        write_report(&args.out, rows, options)?;
        println!("{}", args.out.join("report.md").display());
    } else {
        eprintln!(
            "note: {} experiments (different configs) in the inputs: one report each, never averaged together",
            by_experiment.len()
        );
        for (id, rows) in &by_experiment {
            let dir = args.out.join(format!("experiment-{id}"));
            write_report(&dir, rows, options)?;
            println!("{}", dir.join("report.md").display());
        }
    }
    Ok(if problems > 0 {
        ExitCode::from(EXIT_PARTIAL)
    } else {
        ExitCode::SUCCESS
    })
}
