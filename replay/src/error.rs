//! replay's errors as the exit-code policy sees them. The policy itself (codes, the usage
//! and partial errors, `report`) is `redrock_schemas::exit`, shared by every binary; this
//! adds which of replay's library errors mean bad input. Commands import from here, never
//! from `cli.rs`, so imports run one way: error, commands, cli, main.

use redrock_schemas::ReadError;

pub use redrock_schemas::exit::{Exit, PartialError, UsageError};

use crate::catalog::CatalogError;

/// True when `e` is one of replay's library errors that mean bad input (exit code 2);
/// [`UsageError`] itself is the policy's.
#[must_use]
pub fn is_usage(e: &anyhow::Error) -> bool {
    let unreadable = |e: &ReadError| {
        matches!(
            e,
            ReadError::NotMcap { .. }
                | ReadError::UnsupportedSchema { .. }
                | ReadError::Io { .. }
                | ReadError::BadHeader { .. }
        )
    };
    e.downcast_ref::<CatalogError>().is_some()
        || e.downcast_ref::<ReadError>().is_some_and(unreadable)
}
