//! cargo-fuzz target: see `redrock_fuzz::scene`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| redrock_fuzz::scene(data));
