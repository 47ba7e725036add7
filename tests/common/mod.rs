//! Helpers shared by the end-to-end tests: run the real `redrock` binary.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The umbrella binary built by cargo for these tests.
pub fn redrock() -> Command {
    Command::new(env!("CARGO_BIN_EXE_redrock"))
}

/// Runs `redrock sim <args>` and returns its output.
pub fn sim(args: &[&str]) -> Output {
    redrock()
        .arg("sim")
        .args(args)
        .output()
        .expect("redrock runs")
}

/// `run` arguments for a short heuristic run writing `out`.
pub fn run_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec![
        "run",
        "--method",
        "heuristic",
        "--group",
        "Q",
        "--structure",
        "7",
        "--seed",
        "1",
        "--out",
        out,
    ];
    v.extend_from_slice(extra);
    v
}

/// Path as &str.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 temp path")
}

/// A fresh temp dir.
pub fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("temp dir")
}

/// Every file in `dir`.
pub fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}
