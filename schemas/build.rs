//! Compiles the protobuf schema with protox (no system `protoc`) and prost-build, and keeps
//! the `FileDescriptorSet` so every MCAP channel can embed its schema.

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let proto = "proto/redrock/v1/redrock.proto";
    println!("cargo:rerun-if-changed={proto}");
    let fds = protox::compile([proto], ["proto"])?;
    let out = PathBuf::from(std::env::var("OUT_DIR")?);
    // The embedded copy drops source comments: every channel carries it twice (data and
    // summary sections), and decoders need only the types.
    let mut embedded = fds.clone();
    for file in &mut embedded.file {
        file.source_code_info = None;
    }
    let bytes = prost::Message::encode_to_vec(&embedded);
    std::fs::write(out.join("redrock_descriptor.bin"), bytes)?;
    prost_build::Config::new().compile_fds(fds)?;
    Ok(())
}
