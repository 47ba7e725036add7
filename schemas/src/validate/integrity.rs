//! What the validation left out of a file: each broken rule, and one entry per kind.

use std::path::Path;

use crate::violation::Violation;

/// Violations of one kind (topic and field): the first one and how many messages had it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ViolationKind {
    /// The first message found with this problem.
    pub first: Violation,
    /// Messages left out for it.
    pub messages: u64,
}

/// What the validation left out of a file, one entry per kind of violation.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Integrity {
    kinds: Vec<ViolationKind>,
}

impl Integrity {
    /// True when no message was left out.
    #[must_use]
    pub fn is_clean(&self) -> bool {
        self.kinds.is_empty()
    }

    /// The kinds of violation, in the order they were first met.
    #[must_use]
    pub fn kinds(&self) -> &[ViolationKind] {
        &self.kinds
    }

    /// Messages left out, of every kind.
    #[must_use]
    pub fn messages_left_out(&self) -> u64 {
        self.kinds.iter().map(|k| k.messages).sum()
    }

    /// Records one left-out message.
    pub fn record(&mut self, v: Violation) {
        self.add(v, 1);
    }

    pub(super) fn add(&mut self, v: Violation, messages: u64) {
        match self
            .kinds
            .iter_mut()
            .find(|k| k.first.topic == v.topic && k.first.field == v.field)
        {
            Some(k) => k.messages = k.messages.saturating_add(messages),
            None => self.kinds.push(ViolationKind { first: v, messages }),
        }
    }

    /// Adds the violations of another pass over the same file.
    pub fn extend(&mut self, other: &Integrity) {
        for k in &other.kinds {
            self.add(k.first.clone(), k.messages);
        }
    }

    /// One warning per kind of violation, naming the file, the first message and field, and
    /// how many messages were left out for it.
    #[must_use]
    pub fn warnings(&self, path: &Path) -> Vec<String> {
        self.kinds
            .iter()
            .map(|k| {
                let topic = k.first.topic;
                let more = match k.messages {
                    1 => format!("that {topic} message was left out"),
                    n => format!(
                        "{n} {topic} messages with a bad {} were left out",
                        k.first.field
                    ),
                };
                format!("log integrity: {}: {}; {more}", path.display(), k.first)
            })
            .collect()
    }
}
