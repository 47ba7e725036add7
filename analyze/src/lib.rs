//! Analysis of stored redrock logs, only from the logs (never the simulator): role time
//! fractions, roles and castes (`roles`), one row per run (`summary`, a polars `DataFrame`),
//! the statistics of section 10 and the report (t-tests, rank tests, normality tests,
//! Hedges' g, Holm's correction; checked against scipy, statsmodels and pingouin), the
//! paper's claims tested with verdicts a reviewer can defend (`claims`), and experiments
//! compared side by side (`compare`), and a `--vary` sweep's points with the verdicts that
//! change along each varied key (`sensitivity`), and whether evolution beats the random
//! team and random search (`baselines`), and the calibration's objective (`calibrate`) and
//! headroom condition (`headroom`).
//!
//! ```
//! use redrock_analyze::stats;
//!
//! // Table 8 (specialized heuristic) vs Table 9 (conventional NE), per-structure means.
//! let specialized = [2846.0, 2923.0, 3178.0, 3197.0, 3313.0, 3218.0, 3507.0, 3636.0, 3412.0, 3313.0];
//! let conventional = [2874.0, 3338.0, 3218.0, 3040.0, 3988.0, 3956.0, 3633.0, 3466.0, 3525.0, 2971.0];
//! let t = stats::student_t(&specialized, &conventional).unwrap();
//! assert!((t.statistic - -1.013).abs() < 1e-3 && (t.p_value - 0.324).abs() < 1e-3);
//! ```

pub mod baselines;
pub mod calibrate;
pub mod claims;
pub mod cli;
pub mod commands;
pub mod compare;
pub mod config_diff;
pub mod cycle;
pub mod error;
pub mod headroom;
pub mod ingest;
pub mod plots;
pub mod report;
pub mod roles;
pub mod runs;
pub mod sensitivity;
pub mod stats;
pub mod sweep;
