//! The replay command (one file per command, as in the other crates).

pub mod replay;
