//! `redrock-sim run --resume RUN.mcap.partial`: continues a killed neuro-evolution run from
//! its last checkpoint ([`crate::resume`]), under the same lock an experiment takes.

use std::num::NonZeroUsize;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// Resumes `partial`; prints the same line as `run`.
pub fn run(partial: &Path, threads: NonZeroUsize) -> anyhow::Result<ExitCode> {
    let started = Instant::now();
    // The same claim an experiment takes: never two writers on one run.
    let out = crate::resume::out_of(partial)?;
    let _lock = match crate::experiment::lock::lock_run(&out) {
        Ok(Some(lock)) => lock,
        Ok(None) => {
            return Err(crate::resume::usage(
                partial,
                "held by another process (an experiment or a resume is writing this run)",
            )
            .into());
        }
        Err(e) => {
            return Err(crate::resume::usage(partial, format!("cannot lock the run: {e}")).into());
        }
    };
    let bar = super::progress_bar(0, format!("resuming {}", partial.display()));
    let outcome = crate::resume::resume(partial, threads, &mut |done, total| {
        bar.set_length(total);
        bar.set_position(done);
    })?;
    bar.finish_and_clear();
    super::print_outcome(&outcome, started)?;
    Ok(ExitCode::SUCCESS)
}
