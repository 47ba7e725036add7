//! analyze's integration tests, one binary with a module per file (issue 42: linked once,
//! every test run in parallel in one process; no test changes the process's working
//! directory or environment). Run one module with `cargo test -p redrock-analyze --test
//! integration MODULE::`.

mod claims_golden;
mod exit_codes;
mod learning_golden;
mod power_golden;
mod stats_golden;
