//! cargo-fuzz target: see `redrock_fuzz::reader_linear`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| redrock_fuzz::reader_linear(data));
