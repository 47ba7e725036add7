//! The one table of the MCAP topics: each row gives a topic's name, its schema name, its
//! message type, its [`Record`] variant and its [`TopicSet`] field. Everything that lists
//! the topics is generated from it: the `topics` and `schema_names` constants, [`Topic`],
//! [`Record`] with [`Record::topic`] and [`decode`], and [`TopicSet`]. The writer creates
//! one channel per [`Topic::ALL`], in that order (which fixes the channel ids every file
//! records).

use crate::proto;

macro_rules! topic_table {
    ($(
        $(#[doc = $doc:literal])*
        $topic:ident, $field:ident, $name_const:ident = $name:literal,
        $schema_const:ident = $schema:literal, $record:ident($message:ident);
    )*) => {
        /// Topic names: a public contract, users' scripts read them by name.
        pub mod topics {
            $($(#[doc = $doc])* pub const $name_const: &str = $name;)*
        }

        /// Fully qualified protobuf message names, as MCAP schema names.
        pub mod schema_names {
            $(#[doc = concat!("`", $name, "`.")] pub const $schema_const: &str = $schema;)*
        }

        /// One topic of a run file.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Topic {
            $($(#[doc = $doc])* $topic,)*
        }

        impl Topic {
            /// Every topic, in the order the writer creates their channels.
            pub const ALL: [Topic; [$(Topic::$topic),*].len()] = [$(Topic::$topic),*];

            /// The topic's name, e.g. `/frames`.
            #[must_use]
            pub const fn name(self) -> &'static str {
                match self {
                    $(Topic::$topic => $name,)*
                }
            }

            /// Its MCAP schema name, e.g. `redrock.v1.Frame`.
            #[must_use]
            pub const fn schema_name(self) -> &'static str {
                match self {
                    $(Topic::$topic => $schema,)*
                }
            }

            /// The topic of this name, if it is one of redrock's.
            #[must_use]
            pub fn from_name(name: &str) -> Option<Topic> {
                match name {
                    $($name => Some(Topic::$topic),)*
                    _ => None,
                }
            }
        }

        /// A decoded message.
        #[derive(Debug, Clone, PartialEq)]
        #[allow(
            clippy::large_enum_variant,
            reason = "an epoch summary (23 per-agent columns) is the largest; moving 416 \
                      instead of 168 bytes per frame is noise beside decoding it, and a box \
                      would allocate"
        )]
        pub enum Record {
            $(#[doc = concat!("`", $name, "`.")] $record(proto::$message),)*
        }

        impl Record {
            /// The topic the message belongs to.
            #[must_use]
            pub fn topic(&self) -> Topic {
                match self {
                    $(Record::$record(_) => Topic::$topic,)*
                }
            }
        }

        /// Decodes one message of `topic`.
        ///
        /// # Errors
        /// Bytes that are not a message of the topic's type.
        pub(crate) fn decode(topic: Topic, data: &[u8]) -> Result<Record, prost::DecodeError> {
            use prost::Message as _;
            Ok(match topic {
                $(Topic::$topic => Record::$record(proto::$message::decode(data)?),)*
            })
        }

        /// Which topics to decode. Messages of other topics are skipped without decoding.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        #[allow(clippy::struct_excessive_bools)]
        pub struct TopicSet {
            $(#[doc = concat!("`", $name, "`.")] pub $field: bool,)*
        }

        impl TopicSet {
            /// No topic: a start for `TopicSet { frames: true, ..TopicSet::NONE }`.
            pub const NONE: Self = Self { $($field: false,)* };
            /// Every topic.
            pub const ALL: Self = Self { $($field: true,)* };

            /// Whether `topic` is in the set.
            #[must_use]
            pub const fn wants(self, topic: Topic) -> bool {
                match topic {
                    $(Topic::$topic => self.$field,)*
                }
            }
        }
    };
}

topic_table! {
    /// Run description ([`crate::proto::RunInfo`]), once, first.
    Run, run, RUN = "/run", RUN_INFO = "redrock.v1.RunInfo", Run(RunInfo);
    /// World of each simulated epoch ([`crate::proto::World`]).
    World, world, WORLD = "/world", WORLD = "redrock.v1.World", World(World);
    /// Per-iteration agent state ([`crate::proto::Frame`]).
    Frames, frames, FRAMES = "/frames", FRAME = "redrock.v1.Frame", Frame(Frame);
    /// Per-epoch per-agent summaries ([`crate::proto::EpochSummary`]).
    Epochs, epochs, EPOCHS = "/epochs", EPOCH_SUMMARY = "redrock.v1.EpochSummary",
        Epoch(EpochSummary);
    /// Rock and agent events ([`crate::proto::Event`]).
    Events, events, EVENTS = "/events", EVENT = "redrock.v1.Event", Event(Event);
    /// Per-generation records of neuro-evolution runs ([`crate::proto::GenerationSummary`]).
    Generations, generations, GENERATIONS = "/generations",
        GENERATION = "redrock.v1.GenerationSummary", Generation(GenerationSummary);
    /// Genotype checkpoints of neuro-evolution runs ([`crate::proto::Checkpoint`]).
    Genomes, genomes, GENOMES = "/genomes", CHECKPOINT = "redrock.v1.Checkpoint",
        Checkpoint(Checkpoint);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Names round-trip, every schema name is a message of the compiled descriptor set, and
    /// the sets hold what they say.
    #[test]
    fn the_table_is_consistent_with_the_schema() {
        let descriptor = String::from_utf8_lossy(crate::FILE_DESCRIPTOR_SET);
        for t in Topic::ALL {
            assert_eq!(Topic::from_name(t.name()), Some(t));
            let short = t.schema_name().trim_start_matches("redrock.v1.");
            assert!(descriptor.contains(short), "{short} in the descriptor set");
            assert!(TopicSet::ALL.wants(t) && !TopicSet::NONE.wants(t));
        }
        assert_eq!(Topic::ALL.len(), 7);
        assert_eq!(Topic::from_name("/nothing"), None);
        assert_eq!(
            Record::Frame(proto::Frame::default()).topic(),
            Topic::Frames
        );
    }
}
