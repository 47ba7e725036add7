//! sim's integration tests, one binary with a module per file (issue 42: linked once,
//! every test run in parallel in one process; no test changes the process's working
//! directory or environment). Run one module with `cargo test -p redrock-sim --test
//! integration MODULE::`.

mod determinism;
mod exit_codes;
mod golden_outputs;
