//! What the checks of a finished run file report: the damage found, in words, or what a full
//! check went through.

/// What a check of a finished run file found wrong, in words.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct Damage(pub String);

/// What a full check went through.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Verified {
    /// File size.
    pub bytes: u64,
    /// Chunks whose CRC was checked and which were decompressed.
    pub chunks: u64,
    /// Messages decoded.
    pub messages: u64,
}
