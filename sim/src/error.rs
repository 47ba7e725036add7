//! sim's errors as the exit-code policy sees them. The policy itself (codes, the usage and
//! partial errors, `report`) is `redrock_schemas::exit`, shared by every binary; this adds
//! which of sim's library errors mean bad input. Commands import from here, never from
//! `cli.rs`, so imports run one way: error, commands, cli, main.

pub use redrock_schemas::exit::{Exit, PartialError, UsageError};

use crate::resume::ResumeError;
use crate::spec::SpecError;

impl From<SpecError> for UsageError {
    fn from(e: SpecError) -> Self {
        Self(e.0)
    }
}

/// True when `e` is one of sim's library errors that mean bad input (exit code 2);
/// [`UsageError`] itself is the policy's.
#[must_use]
pub fn is_usage(e: &anyhow::Error) -> bool {
    e.downcast_ref::<SpecError>().is_some()
        || matches!(e.downcast_ref::<ResumeError>(), Some(ResumeError::Usage(_)))
}
