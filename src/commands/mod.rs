//! Commands of the umbrella binary that span crates.

pub mod quickstart;
