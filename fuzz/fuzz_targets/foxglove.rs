//! cargo-fuzz target: see `redrock_fuzz::foxglove`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| redrock_fuzz::foxglove(data));
