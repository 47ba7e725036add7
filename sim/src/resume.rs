//! Resuming a killed neuro-evolution run from its last checkpoint: the messages up to the
//! checkpoint are copied into a fresh file and evolution continues. Randomness is a
//! function of (seed, generation, ...), so the result is the one an uninterrupted run
//! gives. The `.partial` is replaced only once the copy is complete; on any error it is
//! left as it was. `sim run --resume` and `experiment --resume` both call [`resume`].

use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};

use redrock_schemas::{
    Integrity, ReadError, Record, RunReader, RunWriter, TopicSet, Validator, WriteError, proto,
};

use crate::ne::{NeMethod, NeRun, ResumePoint};
use crate::record::{RecordLevel, RunOutcome};
use redrock_schemas::config::Config;
use redrock_schemas::exit::UsageError;

/// Why a run did not resume.
#[derive(Debug, thiserror::Error)]
pub enum ResumeError {
    /// The file is not a resumable run (exit code 2).
    #[error(transparent)]
    Usage(#[from] UsageError),
    /// Reading the partial file failed.
    #[error(transparent)]
    Read(#[from] ReadError),
    /// Writing the copy failed.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// The complete copy could not replace the partial file.
    #[error("replacing the partial file")]
    Replace(#[source] WriteError),
    /// Continuing the run failed.
    #[error("recording {}", path.display())]
    Record {
        /// The run's file.
        path: PathBuf,
        /// What failed.
        #[source]
        source: WriteError,
    },
}

/// What a partial file says about the run it holds.
struct Found {
    run: proto::RunInfo,
    checkpoint: proto::Checkpoint,
    checkpoint_sequence: u32,
}

/// A usage error about `--resume PATH`.
pub(crate) fn usage(path: &Path, what: impl std::fmt::Display) -> UsageError {
    UsageError(format!("--resume {}: {what}", path.display()))
}

/// A resumed run continues the file it copies: a message that fails the validation step
/// (`redrock_schemas::validate`) would be carried into it, so any is refused.
fn refuse_invalid(partial: &Path, integrity: &Integrity) -> Result<(), UsageError> {
    match integrity.kinds().first() {
        None => Ok(()),
        Some(kind) => Err(usage(
            partial,
            format!(
                "log integrity: {}; the file cannot be resumed consistently: start the run again",
                kind.first
            ),
        )),
    }
}

fn scan(partial: &Path) -> Result<Found, UsageError> {
    let filter = TopicSet {
        genomes: true,
        ..TopicSet::RUN
    };
    let mut reader = RunReader::open(partial, filter)
        .map_err(|e| usage(partial, e))?
        .validated(Validator::new());
    let mut run = None;
    let mut best: Option<(proto::Checkpoint, u32)> = None;
    for msg in reader.by_ref() {
        match msg {
            Ok(m) => match m.record {
                Record::Run(r) => run = Some(r),
                Record::Checkpoint(c) => best = Some((c, m.sequence)),
                _ => {}
            },
            // The tail of a killed run is expected to be cut; what came before counts.
            Err(ReadError::Truncated { .. }) => break,
            Err(e) => return Err(usage(partial, e)),
        }
    }
    refuse_invalid(partial, reader.integrity())?;
    let run = run.ok_or_else(|| usage(partial, "no /run record: not a redrock run"))?;
    if !matches!(
        run.method(),
        proto::Method::Conventional | proto::Method::Cone | proto::Method::RandomSearch
    ) {
        return Err(usage(
            partial,
            format!(
                "is a {} run; only neuro-evolution and random search runs resume (rerun it instead)",
                run.method().as_str_name()
            ),
        ));
    }
    let (checkpoint, checkpoint_sequence) = best.ok_or_else(|| {
        usage(
            partial,
            "no complete /genomes checkpoint to resume from; start the run again",
        )
    })?;
    Ok(Found {
        run,
        checkpoint,
        checkpoint_sequence,
    })
}

/// Rebuilds the run from the file's own `/run` record and checks the checkpoint fits it.
fn rebuild(partial: &Path, found: &Found) -> Result<NeRun, UsageError> {
    let run = &found.run;
    let method = match run.method() {
        proto::Method::Conventional => NeMethod::Conventional,
        proto::Method::Cone => NeMethod::Cone,
        proto::Method::RandomSearch => NeMethod::RandomSearch,
        other => {
            return Err(usage(
                partial,
                format!(
                    "is a {} run; only neuro-evolution and random search runs resume (rerun it instead)",
                    other.as_str_name()
                ),
            ));
        }
    };
    let config = Config::from_recorded_toml(&run.config_toml)
        .map_err(|e| usage(partial, format!("config in /run: {e}")))?;
    config.validate().map_err(|e| usage(partial, e))?;
    let c = &found.checkpoint;
    if c.method != run.method || c.seed != run.seed {
        return Err(usage(
            partial,
            "checkpoint belongs to another method or seed than /run",
        ));
    }
    if c.last {
        return Err(usage(
            partial,
            "evolution already finished; only the test simulation is missing: rerun it",
        ));
    }
    let record = match run.record_level() {
        proto::RecordLevel::Summary => RecordLevel::Summary,
        proto::RecordLevel::Events => RecordLevel::Events,
        _ => RecordLevel::Frames,
    };
    let ne = NeRun {
        config,
        method,
        structure: run.structure,
        seed: run.seed,
        record,
        frame_stride: run.frame_stride.max(1),
        frame_generations: (run.frame_generations > 0).then_some(run.frame_generations),
    };
    let before_1_4 = c.best_fitness.is_empty() && run.method() != proto::Method::RandomSearch;
    if before_1_4 && c.generation > 0 {
        return Err(usage(
            partial,
            "checkpoint was written before schema 1.4: it lacks the best evaluated controllers \
             and the stagnation counters this build continues a run with; finish it with the \
             build that started it, or start the run again",
        ));
    }
    if !ne.checkpoint_fits(c) {
        return Err(usage(
            partial,
            "checkpoint is corrupt (genes do not match the population shape)",
        ));
    }
    Ok(ne)
}

/// The run file a `.partial` becomes.
///
/// # Errors
/// A name that does not end in `.partial`.
pub fn out_of(partial: &Path) -> Result<PathBuf, UsageError> {
    let name = partial.to_string_lossy();
    name.strip_suffix(".partial")
        .map(PathBuf::from)
        .ok_or_else(|| usage(partial, "expected a file ending in .partial (a killed run)"))
}

/// Resumes `partial` with its epochs on `threads` threads, reporting progress; returns the
/// finished run.
///
/// # Errors
/// [`ResumeError::Usage`] when `partial` is not a resumable run (named, with why);
/// otherwise what reading the file or writing the continued run met.
pub fn resume(
    partial: &Path,
    threads: NonZeroUsize,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<RunOutcome, ResumeError> {
    let out = out_of(partial)?;
    let found = scan(partial)?;
    let ne = rebuild(partial, &found)?;
    // The copy gets a new creation time: keep the time spent so far for `status`.
    let earlier_seconds = crate::sidecar::earlier::before_resume(partial, &out);
    let mut resuming = partial.as_os_str().to_owned();
    resuming.push(".resuming");
    let resuming = PathBuf::from(resuming);
    // A resume killed while copying leaves its copy: the caller holds the run (the
    // experiment's lock, or `sim resume`'s), so nobody else is writing it.
    let _ = std::fs::remove_file(&resuming);
    let writer =
        copy_prefix(partial, &out, &resuming, found.checkpoint_sequence).inspect_err(|_| {
            let _ = std::fs::remove_file(&resuming);
        })?;
    let mut writer = writer;
    writer
        .rename_partial(partial)
        .map_err(ResumeError::Replace)?;
    // A status figure only: without it `status` undercounts this run's time, as before.
    let _ = crate::sidecar::earlier::record(&out, earlier_seconds);
    let point = ResumePoint {
        checkpoint: found.checkpoint,
    };
    ne.execute(&out, Some((writer, point)), threads, progress)
        .map_err(|source| ResumeError::Record { path: out, source })
}

/// Copies every message up to and including `last_sequence` into a new file.
fn copy_prefix(
    partial: &Path,
    out: &Path,
    resuming: &Path,
    last_sequence: u32,
) -> Result<RunWriter, ResumeError> {
    let mut writer = RunWriter::create_at(out, resuming, 1 << 20).map_err(|e| usage(partial, e))?;
    let mut reader = RunReader::open(partial, TopicSet::ALL)?.validated(Validator::new());
    while let Some(msg) = reader.next() {
        let msg = match msg {
            Ok(m) => m,
            Err(ReadError::Truncated { .. }) => break,
            Err(e) => return Err(usage(partial, e).into()),
        };
        if msg.sequence > last_sequence {
            break;
        }
        // Every message up to this one passed, or it is not copied.
        refuse_invalid(partial, reader.integrity())?;
        writer.copy(&msg)?;
    }
    Ok(writer)
}
