//! One broken rule of the validation: a type of its own below both the reader and the
//! validation, because the reader's error for a bad `/run` header carries one
//! (`ReadError::BadHeader`) and the validation makes them; neither names the other for it.

/// One broken rule: which message, which field, and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{topic} message {sequence}, field {field}: {problem}")]
pub struct Violation {
    /// Topic of the message.
    pub topic: &'static str,
    /// Its MCAP sequence number.
    pub sequence: u32,
    /// The field (protobuf name; `log_time` for the MCAP envelope).
    pub field: &'static str,
    /// What is wrong, with the valid range.
    pub problem: String,
}
