//! Compiles the one redrock message of the Foxglove output (`proto/redrock/foxglove/v1`) with
//! protox (no system `protoc`) and prost-build, and keeps its `FileDescriptorSet` for the MCAP
//! schema record, as `redrock-schemas` does for the run files.

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let proto = "proto/redrock/foxglove/v1/stats.proto";
    println!("cargo:rerun-if-changed={proto}");
    let fds = protox::compile([proto], ["proto"])?;
    let out = PathBuf::from(std::env::var("OUT_DIR")?);
    let mut embedded = fds.clone();
    for file in &mut embedded.file {
        file.source_code_info = None;
    }
    std::fs::write(
        out.join("foxglove_stats_descriptor.bin"),
        prost::Message::encode_to_vec(&embedded),
    )?;
    prost_build::Config::new().compile_fds(fds)?;
    Ok(())
}
