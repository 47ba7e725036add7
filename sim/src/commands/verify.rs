//! `experiment verify DIR [--jobs N]`: the full check of every finished run file of an
//! experiment or a sweep (every chunk's CRC, every message decoded), in parallel.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

use crate::error::{Exit, UsageError};

/// Arguments of `experiment verify`.
#[derive(Debug, clap::Args)]
pub struct VerifyArgs {
    /// Experiment directory (holding `experiment.toml`) or sweep directory (`sweep.toml`).
    dir: PathBuf,
    /// Files checked at once (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    jobs: Option<u32>,
}

/// The experiment directories under `dir`: its sweep's points, or itself.
fn experiments(dir: &Path) -> Result<Vec<PathBuf>, UsageError> {
    let sweep = dir.join("sweep.toml");
    if sweep.is_file() {
        let text = std::fs::read_to_string(&sweep)
            .map_err(|e| UsageError(format!("{}: {e}", sweep.display())))?;
        let s: crate::experiment::SweepFile = toml::from_str(&text).map_err(|e| {
            UsageError(format!(
                "{}: not a readable sweep file: {e}",
                sweep.display()
            ))
        })?;
        Ok(s.points.iter().map(|p| dir.join(&p.dir)).collect())
    } else {
        Ok(vec![dir.to_path_buf()])
    }
}

/// Checks every finished run of the grid(s); exit code 3 when one is corrupt.
pub fn run(args: &VerifyArgs) -> anyhow::Result<ExitCode> {
    let mut files = Vec::new();
    let mut unfinished = 0usize;
    for e in experiments(&args.dir)? {
        let manifest = crate::status::read_manifest(&e)?;
        for r in &manifest.grid {
            let out = e.join(&r.file);
            if out.is_file() {
                files.push(out);
            } else {
                unfinished += 1;
            }
        }
    }
    let bytes_total: u64 = files
        .iter()
        .map(|f| std::fs::metadata(f).map_or(0, |m| m.len()))
        .sum();
    let jobs = super::jobs(args.jobs, std::num::NonZeroUsize::MIN, files.len());
    let bar = super::progress_bar(bytes_total, format!("verifying {} files", files.len()));
    let next = AtomicUsize::new(0);
    let bytes_done = AtomicU64::new(0);
    let messages = AtomicU64::new(0);
    let corrupt: Mutex<Vec<(PathBuf, String)>> = Mutex::new(Vec::new());
    let started = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                while let Some(f) = files.get(next.fetch_add(1, Ordering::Relaxed)) {
                    match redrock_schemas::check_full(f) {
                        Ok(v) => {
                            messages.fetch_add(v.messages, Ordering::Relaxed);
                        }
                        Err(damage) => corrupt
                            .lock()
                            .expect("no poisoning")
                            .push((f.clone(), damage.0)),
                    }
                    let size = std::fs::metadata(f).map_or(0, |m| m.len());
                    bar.set_position(bytes_done.fetch_add(size, Ordering::Relaxed) + size);
                }
            });
        }
    });
    bar.finish_and_clear();
    let seconds = started.elapsed().as_secs_f64();
    let mut corrupt = corrupt.into_inner().expect("no poisoning");
    corrupt.sort();
    for (f, why) in &corrupt {
        redrock_schemas::outln!("corrupt: {}: {why}", f.display())?;
    }
    let mb = bytes_total as f64 / 1e6;
    redrock_schemas::outln!(
        "verified {} finished files ({mb:.1} MB, {} messages) in {seconds:.1} s ({:.0} MB/s, {jobs} jobs): {} corrupt",
        files.len(),
        messages.load(Ordering::Relaxed),
        if seconds > 0.0 { mb / seconds } else { 0.0 },
        corrupt.len()
    )?;
    if unfinished > 0 {
        eprintln!("note: {unfinished} runs of the grid are not finished (not checked)");
    }
    if !corrupt.is_empty() {
        eprintln!(
            "{} corrupt: `sim experiment ... --resume --verify` moves each to NAME.mcap.corrupt and runs it again",
            corrupt.len()
        );
    }
    Ok(if corrupt.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(Exit::Partial)
    })
}
