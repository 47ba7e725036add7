//! Log schemas of redrock: the protobuf messages every tool reads and writes, the MCAP topic
//! contract, and a typed writer and streaming reader built on the `mcap` crate.
//!
//! A run is one MCAP file. Each channel embeds the compiled `FileDescriptorSet` of
//! `proto/redrock/v1/redrock.proto` (schema encoding `protobuf`), so any MCAP tool can decode
//! it without this crate.
//!
//! ```
//! use redrock_schemas::{topics, RunWriter, RunReader, TopicSet, Record, proto};
//!
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("run.mcap");
//! let mut writer = RunWriter::create(&path).unwrap();
//! writer.write_run(&proto::RunInfo {
//!     schema_version: Some(redrock_schemas::SCHEMA_VERSION),
//!     ..Default::default()
//! }).unwrap();
//! writer.finish().unwrap();
//!
//! let mut reader = RunReader::open(&path, TopicSet::ALL).unwrap();
//! let first = reader.next().unwrap().unwrap();
//! assert!(matches!(first.record, Record::Run(_)));
//! assert_eq!(first.topic(), topics::RUN);
//! ```

pub mod config;
pub mod exit;
mod fast;
mod reader;
pub mod roles;
pub mod synthetic;
mod topic;
pub mod validate;
mod violation;
mod writer;

pub use reader::{
    Damage, LogMessage, MAX_EXPANSION, MIN_BYTES_ALLOWED, MIN_RECORD_LIMIT,
    RECORD_BYTES_PER_FILE_BYTE, RECORD_LENGTH_LIMIT, ReadError, RunReader, RunSource, Verified,
    check_crcs, check_full, check_structure, last_message, read_run_info, record_limit,
};
pub use topic::{Record, Topic, TopicSet, schema_names, topics};
pub use validate::{Integrity, Scan, ValidatedReader, Validator};
pub use writer::{RunWriter, WriteError, partial_path};

/// Generated protobuf types of `redrock.v1`.
#[allow(missing_docs, clippy::all, clippy::pedantic)]
pub mod proto {
    include!(concat!(env!("OUT_DIR"), "/redrock.v1.rs"));
}

/// The compiled `FileDescriptorSet` of the schema, embedded in every channel.
pub const FILE_DESCRIPTOR_SET: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/redrock_descriptor.bin"));

/// Schema version written into `/run`. Readers refuse files of another major version.
pub const SCHEMA_VERSION: proto::SchemaVersion = proto::SchemaVersion { major: 1, minor: 4 };

/// MCAP profile string in the file header.
pub const MCAP_PROFILE: &str = "redrock";

/// Simulated clock: nanoseconds of `log_time` per simulated iteration (one simulated second).
pub const LOG_TIME_NANOS_PER_ITERATION: u64 = 1_000_000_000;

/// A record level as `redrock-sim --record` spells it, for messages that say which level
/// would have recorded a missing channel.
#[must_use]
pub fn record_level_flag(level: proto::RecordLevel) -> &'static str {
    match level {
        proto::RecordLevel::Summary => "summary",
        proto::RecordLevel::Events => "events",
        proto::RecordLevel::Frames => "frames",
        proto::RecordLevel::Unspecified => "unspecified",
    }
}

/// Name of the attachment holding the effective configuration.
pub const CONFIG_ATTACHMENT: &str = "config.toml";
/// Name of the MCAP metadata record holding run facts (schema version, method, seed, config).
pub const RUN_METADATA: &str = "redrock.run";
