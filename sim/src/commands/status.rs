//! `redrock-sim experiment status DIR`: how far an experiment is (the computation is
//! [`crate::status`]). Exit code 0 when every run of the grid is finished, 3 when not, 2 when
//! DIR holds no readable experiment.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::error::Exit;
use crate::status::{Status, status, sweep_status, table};

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// A table for people.
    Table,
    /// One JSON object for tools.
    Json,
}

/// Arguments of `experiment status`.
#[derive(Debug, clap::Args)]
pub struct StatusArgs {
    /// Experiment directory: the `--out` of `experiment`, holding `experiment.toml`.
    dir: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

fn warn_about(dir: &Path, s: &Status) {
    if !s.foreign_files.is_empty() {
        eprintln!(
            "warning: {}: {} MCAP file(s) not in this experiment's grid, not counted (e.g. {})",
            dir.display(),
            s.foreign_files.len(),
            s.foreign_files[0]
        );
    }
    for c in s.cells.iter().flat_map(|c| &c.corrupt_runs) {
        eprintln!(
            "warning: {}: corrupt ({}); not counted as done",
            dir.join(&c.file).display(),
            c.why
        );
    }
    for p in s.cells.iter().flat_map(|c| &c.partial_runs) {
        if let Some(why) = &p.unreadable {
            eprintln!("warning: {}.partial: generation unknown: {why}", p.file);
        }
    }
}

/// Prints the status; exit code 0 when complete, 3 when not.
pub fn run(args: &StatusArgs) -> anyhow::Result<ExitCode> {
    let (text, complete) = if args.dir.join("sweep.toml").is_file() {
        let sw = sweep_status(&args.dir)?;
        for p in &sw.points {
            warn_about(Path::new(&p.status.dir), &p.status);
        }
        let text = match args.format {
            Format::Table => {
                let mut t = format!(
                    "sweep {}: {} points, {} runs, {} done, {} partial, {} missing, {} corrupt\n",
                    sw.dir,
                    sw.points.len(),
                    sw.runs,
                    sw.done,
                    sw.partial,
                    sw.missing,
                    sw.corrupt
                );
                for p in &sw.points {
                    let _ = write!(
                        t,
                        "\n== point {}\n{}",
                        p.settings.join(" "),
                        table(&p.status)
                    );
                }
                t
            }
            Format::Json => serde_json::to_string_pretty(&sw).expect("status serializes") + "\n",
        };
        (text, sw.complete)
    } else {
        let s = status(&args.dir)?;
        warn_about(&args.dir, &s);
        let text = match args.format {
            Format::Table => table(&s),
            Format::Json => serde_json::to_string_pretty(&s).expect("status serializes") + "\n",
        };
        (text, s.complete)
    };
    let code = if complete {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(Exit::Partial)
    };
    anyhow::Context::context(
        redrock_schemas::exit::print(&text),
        "writing the status to stdout",
    )?;
    Ok(code)
}
