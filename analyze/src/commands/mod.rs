//! One module per subcommand.

pub mod calibrate;
pub mod compare;
pub mod cycle;
pub mod report;
pub mod roles;
pub mod sensitivity;
pub mod summary;

use std::io::Write;

use polars::prelude::{CsvWriter, DataFrame, ParquetWriter, SerWriter};

/// Writes `df` as CSV to stdout.
pub fn print_csv(df: &mut DataFrame) -> anyhow::Result<()> {
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    CsvWriter::new(&mut lock).include_header(true).finish(df)?;
    lock.flush()?;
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
