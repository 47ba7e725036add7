//! One module per subcommand.

pub mod calibrate;
pub mod compare;
pub mod cycle;
pub mod report;
pub mod roles;
pub mod sensitivity;
pub mod summary;

use polars::prelude::{CsvWriter, DataFrame, ParquetWriter, SerWriter};

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Aligned text.
    Table,
    /// CSV with a header (written by polars).
    Csv,
    /// JSON.
    Json,
}

/// Writes `df` as CSV to stdout (a reader that stops early is not an error).
pub fn print_csv(df: &mut DataFrame) -> anyhow::Result<()> {
    let mut csv = Vec::new();
    CsvWriter::new(&mut csv).include_header(true).finish(df)?;
    redrock_schemas::exit::print(&String::from_utf8(csv)?)?;
    Ok(())
}

/// Writes `df` as `DIR/NAME.csv` and `DIR/NAME.parquet` (the tables of `sensitivity` and
/// `calibrate`).
pub fn write_table(dir: &std::path::Path, name: &str, df: &mut DataFrame) -> anyhow::Result<()> {
    CsvWriter::new(std::fs::File::create(dir.join(format!("{name}.csv")))?)
        .include_header(true)
        .finish(df)?;
    ParquetWriter::new(std::fs::File::create(dir.join(format!("{name}.parquet")))?).finish(df)?;
    Ok(())
}
