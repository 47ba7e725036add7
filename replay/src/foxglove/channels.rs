//! The output's channels: one per topic, in a fixed order, each encoding its messages for
//! the one writing thread; and the file writer that keeps its first error.

use std::cell::Cell;
use std::io::{Seek, SeekFrom, Write};
use std::marker::PhantomData;
use std::sync::mpsc::SyncSender;
use std::sync::{Arc, Mutex, PoisonError};

use foxglove::schemas::{FrameTransform, Log, PointCloud, SceneUpdate};
use foxglove::{Context, Encode, RawChannel};

use super::{SwarmStats, topics};

/// A writer whose first error is kept: the foxglove writer only traces the errors of the
/// messages it logs, so a full disk would otherwise go unnoticed until the file is read.
pub(super) struct Latched<W> {
    pub(super) inner: W,
    pub(super) error: Arc<Mutex<Option<String>>>,
}

impl<W> Latched<W> {
    fn keep<T>(&self, r: std::io::Result<T>) -> std::io::Result<T> {
        if let Err(e) = &r {
            let mut slot = self.error.lock().unwrap_or_else(PoisonError::into_inner);
            slot.get_or_insert_with(|| e.to_string());
        }
        r
    }
}

impl<W: Write> Write for Latched<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let r = self.inner.write(buf);
        self.keep(r)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        let r = self.inner.flush();
        self.keep(r)
    }
}

impl<W: Seek> Seek for Latched<W> {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        let r = self.inner.seek(pos);
        self.keep(r)
    }
}

/// An encoded message on its way to the writing thread: channel index, bytes, log time.
pub(super) type Encoded = (usize, Vec<u8>, u64);

/// A channel of Foxglove's schema for `T`. Messages are encoded here (prost into a plain
/// buffer: the crate's typed channels grow a small vector per message, which took a third
/// of the time) and written, in the order sent, by the one writing thread, which compresses
/// while this thread reads the run and builds the next frame.
pub(super) struct Topic<T> {
    index: usize,
    tx: SyncSender<Encoded>,
    /// The last message's size, to size the next buffer.
    capacity: Cell<usize>,
    message: PhantomData<T>,
}

impl<T: Encode + prost::Message> Topic<T> {
    pub(super) fn log_with_time(&self, msg: &T, log_time_nanos: u64) {
        let mut buf = Vec::with_capacity(self.capacity.get());
        // Into a Vec, which grows as needed, encoding cannot fail.
        let _ = prost::Message::encode(msg, &mut buf);
        self.capacity.set(buf.len());
        // A writing thread that is gone is reported when it is joined.
        let _ = self.tx.send((self.index, buf, log_time_nanos));
    }
}

/// The channels of one output, in one context of its own (no global state).
pub(super) struct Channels {
    pub(super) tf: Topic<FrameTransform>,
    pub(super) world: Topic<SceneUpdate>,
    pub(super) agents: Topic<SceneUpdate>,
    pub(super) links: Topic<SceneUpdate>,
    pub(super) rocks: [Topic<PointCloud>; 3],
    pub(super) stats: Topic<SwarmStats>,
    pub(super) events: Topic<Log>,
}

/// Builds the raw channels of a context, in a fixed order.
pub(super) struct Builder<'c> {
    ctx: &'c Arc<Context>,
    tx: SyncSender<Encoded>,
    raws: Vec<Arc<RawChannel>>,
}

impl Builder<'_> {
    fn topic<T: Encode>(&mut self, topic: &str) -> Result<Topic<T>, foxglove::FoxgloveError> {
        self.raws.push(
            self.ctx
                .channel_builder(topic)
                .message_encoding(T::get_message_encoding())
                .schema(T::get_schema())
                .build_raw()?,
        );
        Ok(Topic {
            index: self.raws.len() - 1,
            tx: self.tx.clone(),
            capacity: Cell::new(0),
            message: PhantomData,
        })
    }
}

impl Channels {
    /// The channels, and the raw channels the writing thread logs to (by index).
    pub(super) fn new(
        ctx: &Arc<Context>,
        tx: SyncSender<Encoded>,
    ) -> Result<(Self, Vec<Arc<RawChannel>>), foxglove::FoxgloveError> {
        let mut b = Builder {
            ctx,
            tx,
            raws: Vec::new(),
        };
        let [unseen, evaluated, delivered] = topics::ROCKS;
        let channels = Self {
            tf: b.topic(topics::TF)?,
            world: b.topic(topics::WORLD)?,
            agents: b.topic(topics::AGENTS)?,
            links: b.topic(topics::LINKS)?,
            rocks: [b.topic(unseen)?, b.topic(evaluated)?, b.topic(delivered)?],
            stats: b.topic(topics::STATS)?,
            events: b.topic(topics::EVENTS)?,
        };
        Ok((channels, b.raws))
    }
}
