//! cargo-fuzz target: see `redrock_fuzz::ingest`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| redrock_fuzz::ingest(data));
