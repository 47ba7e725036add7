//! One module per subcommand.

pub mod calibrate;
pub mod compare;
pub mod cycle;
pub mod report;
pub mod roles;
pub mod sensitivity;
pub mod summary;

use std::io::Write;

use polars::prelude::{CsvWriter, DataFrame, SerWriter};

/// Writes `df` as CSV to stdout.
pub fn print_csv(df: &mut DataFrame) -> anyhow::Result<()> {
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    CsvWriter::new(&mut lock).include_header(true).finish(df)?;
    lock.flush()?;
    Ok(())
}
