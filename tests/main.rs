//! The end-to-end tests, one binary (issue 42): each module runs the real binaries at the
//! process boundary and is named for what it tests (`sim_`, `analyze_`, `replay_`: a
//! subcommand of that binary; `redrock_`: the umbrella's own commands; `schemas_`: the log
//! library; `analyze_replay_`: both readers; `architecture`: the workspace itself). The
//! workspace is linked once, and libtest runs every test of every module in parallel in this
//! one process: no test changes the process's working directory, environment or signal
//! handling, so none needs a process of its own. Run one module with
//! `cargo test --test integration MODULE::`.

mod common;

mod analyze;
mod analyze_calibrate;
mod analyze_cycle;
mod analyze_replay_hostile_logs;
mod analyze_sensitivity;
mod architecture;
mod redrock_exit_codes;
mod redrock_help_docs;
mod redrock_quickstart;
mod replay;
mod replay_foxglove;
mod replay_viewer;
mod schemas_fuzz_corpus;
mod sim_bad_input;
mod sim_burst;
mod sim_corrupt_runs;
mod sim_exhaustion;
mod sim_experiment_status;
mod sim_killed_run;
mod sim_learning;
mod sim_model;
mod sim_ne;
mod sim_record;
mod sim_sweep;
mod sim_threads;
mod sim_two_writers;
mod sim_verify_every_byte;
