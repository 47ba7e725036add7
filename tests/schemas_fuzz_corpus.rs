//! The committed fuzz corpus (the shared seeds, `fuzz/corpus/seeds/`, and each target's
//! minimized corpus, `fuzz/corpus/<target>/`) and every input a fuzzer found a fault with
//! (`fuzz/regressions/<target>/`), replayed on stable through the very entry points the
//! nightly fuzz targets call (`fuzz/src/lib.rs`, included here): CI runs what the fuzzers
//! ran, without nightly.

#[path = "../fuzz/src/lib.rs"]
mod entries;

use std::path::{Path, PathBuf};

fn inputs(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<PathBuf> = entries
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    v.sort();
    v
}

/// Runs every committed input of `target` through `entry`; names each input that panics.
fn replay(target: &str, entry: fn(&[u8])) {
    replay_corpus(target, target, entry);
}

/// [`replay`], with the minimized corpus of `corpus` (a target that reads the same inputs).
fn replay_corpus(target: &str, corpus_of: &str, entry: fn(&[u8])) {
    let fuzz = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut corpus = inputs(&fuzz.join("corpus").join(corpus_of));
    if corpus_of != target {
        corpus.extend(inputs(&fuzz.join("corpus").join(target)));
    }
    assert!(
        corpus.len() >= 10,
        "fuzz/corpus/{target} holds the minimized corpus ({} inputs)",
        corpus.len()
    );
    let seeds = inputs(&fuzz.join("corpus").join("seeds"));
    assert!(seeds.len() >= 10, "fuzz/corpus/seeds holds the seeds");
    let regressions = inputs(&fuzz.join("regressions").join(target));
    let mut failed = Vec::new();
    for input in seeds.iter().chain(&corpus).chain(&regressions) {
        let data = std::fs::read(input).unwrap();
        if std::panic::catch_unwind(|| entry(&data)).is_err() {
            failed.push(input.display().to_string());
        }
    }
    assert!(
        failed.is_empty(),
        "{target}: inputs that panic: {failed:#?}"
    );
}

#[test]
fn reader_indexed_corpus() {
    replay("reader_indexed", entries::reader_indexed);
}

#[test]
fn reader_linear_corpus() {
    replay("reader_linear", entries::reader_linear);
}

#[test]
fn catalog_corpus() {
    replay("catalog", entries::catalog);
}

#[test]
fn scene_corpus() {
    replay("scene", entries::scene);
}

/// The Foxglove writer reads the scene builder's inputs (the same catalog, selection and
/// epoch pass), so it replays the scene corpus and its own findings.
#[test]
fn foxglove_corpus() {
    replay_corpus("foxglove", "scene", entries::foxglove);
}

#[test]
fn ingest_corpus() {
    replay("ingest", entries::ingest);
}
