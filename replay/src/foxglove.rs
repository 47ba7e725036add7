//! `redrock replay RUN.mcap --foxglove OUT.mcap`: the replayed epoch as an MCAP file of
//! Foxglove's well-known schemas, written by the official `foxglove` crate (its message types
//! and its MCAP writer), so that Foxglove's 3D, Plot and Log panels draw it with no extension.
//!
//! The topics are a contract, like the run files' ([`topics`]); the clock is fixed: iteration
//! `i` of the epoch is at `i` seconds after the Unix epoch ([`NANOS_PER_ITERATION`]), the
//! run files' own rate. Every message of a topic is a whole snapshot of what it draws, because
//! Foxglove's 3D panel clears itself on a seek and then shows the latest message per topic.
//! Colours come from the tables the rerun replay uses ([`crate::scene::ACTIVITIES`],
//! [`crate::scene::ROCK_STATES`]).

use std::cell::Cell;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::marker::PhantomData;
use std::path::Path;
use std::sync::mpsc::{SyncSender, sync_channel};
use std::sync::{Arc, Mutex, PoisonError};

use foxglove::schemas::{
    Color, CubePrimitive, Duration, FrameTransform, KeyValuePair, LinePrimitive, Log,
    PackedElementField, Point3, PointCloud, Pose, Quaternion, SceneEntity, SceneUpdate,
    SpherePrimitive, TextPrimitive, Timestamp, Vector3, line_primitive, log, packed_element_field,
};
use foxglove::{
    Context, Encode, McapCompression, McapWriteOptions, PartialMetadata, RawChannel, Schema,
};
use redrock_schemas::proto;
use redrock_schemas::roles::ActivityIterations;

use crate::catalog::{Catalog, EpochEntry};
use crate::epoch::{EpochRecord, Streamed, read_epoch};
use crate::error::UsageError;
use crate::scene::{
    ACTIVITIES, FrameStats, Logged, ROCK_STATES, SceneOptions, delivery_chain, event_text,
    fov_half_side, links_to_draw, read_frame, rock_cell, role_of, voxel_center,
};

/// Log time of one iteration: one simulated second, as in the run files.
pub const NANOS_PER_ITERATION: u64 = 1_000_000_000;

/// The rock clouds are sent again at most this many times over the replayed iterations (and
/// at the first and last frame): a cloud holds every rock of its state, so sending it at each
/// of 2 500 frames would outweigh the swarm ten times. Between two sends the colours lag by at
/// most the period, 1% of the range (25 iterations of 2 500).
pub const ROCK_SENDS: u32 = 100;

/// Iterations between two sends of the rock clouds over the range `first..end`.
#[must_use]
pub fn rock_period_iterations(first: u32, end: u32) -> u32 {
    end.saturating_sub(first).div_ceil(ROCK_SENDS).max(1)
}

/// Topics of the Foxglove output: a public contract (the committed layout names them).
pub mod topics {
    /// `foxglove.FrameTransform`: `world` -> `lander`, once.
    pub const TF: &str = "/tf";
    /// `foxglove.SceneUpdate`: world bounds, base, lander and its communication range, once.
    pub const WORLD: &str = "/scene/world";
    /// `foxglove.SceneUpdate`: one entity per explorer (`agent-N`), every replayed frame.
    pub const AGENTS: &str = "/scene/agents";
    /// `foxglove.SceneUpdate`: the delivery chains of a frame (entity `links`), shown for one
    /// replayed frame.
    pub const LINKS: &str = "/scene/links";
    /// `foxglove.PointCloud` of the valued rocks in each state (`ROCK_STATES` order):
    /// not evaluated, evaluated (not delivered), delivered.
    pub const ROCKS: [&str; 3] = ["/rocks/unseen", "/rocks/evaluated", "/rocks/delivered"];
    /// `redrock.foxglove.v1.SwarmStats`: RRVG, energy, activity and role shares, rock counts.
    pub const STATS: &str = "/stats";
    /// `foxglove.Log`: the run's events.
    pub const EVENTS: &str = "/events";
}

/// Name of the MCAP metadata record that says what was replayed: `source` (the run file's
/// name), `redrock_version`, `generation`, `epoch`, `test`, `first_iteration`,
/// `end_iteration`, `stride`, `nanos_per_iteration`, `rock_period_iterations`.
pub const METADATA_NAME: &str = "redrock.replay";

fn file_name(path: &Path) -> String {
    path.file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
}

/// Frame ids of the transforms.
pub mod frames {
    /// The world (voxel coordinates, Z up); every entity is in it.
    pub const WORLD: &str = "world";
    /// The lander.
    pub const LANDER: &str = "lander";
}

#[allow(missing_docs, clippy::pedantic, clippy::all)]
mod generated {
    include!(concat!(env!("OUT_DIR"), "/redrock.foxglove.v1.rs"));
}
pub use generated::{ActivityShares, RoleShares, SwarmStats};

/// The `FileDescriptorSet` of `redrock.foxglove.v1` (`replay/proto`), embedded as the schema
/// of [`topics::STATS`].
pub const STATS_DESCRIPTOR: &[u8] =
    include_bytes!(concat!(env!("OUT_DIR"), "/foxglove_stats_descriptor.bin"));

/// Schema name of [`SwarmStats`].
pub const STATS_SCHEMA: &str = "redrock.foxglove.v1.SwarmStats";

impl Encode for SwarmStats {
    type Error = prost::EncodeError;

    fn get_schema() -> Option<Schema> {
        Some(Schema::new(STATS_SCHEMA, "protobuf", STATS_DESCRIPTOR))
    }

    fn get_message_encoding() -> String {
        "protobuf".to_owned()
    }

    fn encode(&self, buf: &mut impl prost::bytes::BufMut) -> Result<(), Self::Error> {
        prost::Message::encode(self, buf)
    }

    fn encoded_len(&self) -> Option<usize> {
        Some(prost::Message::encoded_len(self))
    }
}

/// A writer whose first error is kept: the foxglove writer only traces the errors of the
/// messages it logs, so a full disk would otherwise go unnoticed until the file is read.
struct Latched<W> {
    inner: W,
    error: Arc<Mutex<Option<String>>>,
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

fn color(rgb: [u8; 3], alpha: f64) -> Color {
    Color {
        r: f64::from(rgb[0]) / 255.0,
        g: f64::from(rgb[1]) / 255.0,
        b: f64::from(rgb[2]) / 255.0,
        a: alpha,
    }
}

fn at(p: [f32; 3]) -> Pose {
    Pose {
        position: Some(Vector3 {
            x: f64::from(p[0]),
            y: f64::from(p[1]),
            z: f64::from(p[2]),
        }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    }
}

fn cube(p: [f32; 3], size: [f64; 3], rgb: [u8; 3], alpha: f64) -> CubePrimitive {
    CubePrimitive {
        pose: Some(at(p)),
        size: Some(Vector3 {
            x: size[0],
            y: size[1],
            z: size[2],
        }),
        color: Some(color(rgb, alpha)),
    }
}

fn time_of(iteration: u32) -> (u64, Timestamp) {
    (
        u64::from(iteration) * NANOS_PER_ITERATION,
        Timestamp::new(iteration, 0),
    )
}

fn entity(id: &str, stamp: Timestamp) -> SceneEntity {
    SceneEntity {
        timestamp: Some(stamp),
        frame_id: frames::WORLD.to_owned(),
        id: id.to_owned(),
        ..SceneEntity::default()
    }
}

/// zstd level of the chunks: the run files' (fast; the frames compress well at any level).
const ZSTD_LEVEL: u32 = 1;
/// Side of the explorers' spheres, in voxels (the rerun replay's radius, 2.2).
const AGENT_SIZE_VOXELS: f64 = 4.4;
/// Height at which rocks are drawn, just above the base.
const ROCK_Z_VOXELS: f32 = 0.2;
/// Bytes per rock in a cloud: x, y, z (float32) and red, green, blue, alpha (uint8), the
/// fields from which Foxglove colours a `foxglove.PointCloud` by itself.
const ROCK_STRIDE_BYTES: u32 = 16;

/// An encoded message on its way to the writing thread: channel index, bytes, log time.
type Encoded = (usize, Vec<u8>, u64);

/// A channel of Foxglove's schema for `T`. Messages are encoded here (prost into a plain
/// buffer: the crate's typed channels grow a small vector per message, which took a third
/// of the time) and written, in the order sent, by the one writing thread, which compresses
/// while this thread reads the run and builds the next frame.
struct Topic<T> {
    index: usize,
    tx: SyncSender<Encoded>,
    /// The last message's size, to size the next buffer.
    capacity: Cell<usize>,
    message: PhantomData<T>,
}

impl<T: Encode + prost::Message> Topic<T> {
    fn log_with_time(&self, msg: &T, log_time_nanos: u64) {
        let mut buf = Vec::with_capacity(self.capacity.get());
        // Into a Vec, which grows as needed, encoding cannot fail.
        let _ = prost::Message::encode(msg, &mut buf);
        self.capacity.set(buf.len());
        // A writing thread that is gone is reported when it is joined.
        let _ = self.tx.send((self.index, buf, log_time_nanos));
    }
}

/// The channels of one output, in one context of its own (no global state).
struct Channels {
    tf: Topic<FrameTransform>,
    world: Topic<SceneUpdate>,
    agents: Topic<SceneUpdate>,
    links: Topic<SceneUpdate>,
    rocks: [Topic<PointCloud>; 3],
    stats: Topic<SwarmStats>,
    events: Topic<Log>,
}

/// Builds the raw channels of a context, in a fixed order.
struct Builder<'c> {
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
    fn new(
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

/// The Foxglove output of one epoch, fed frames and events in file order.
struct Writer<'a> {
    ch: Channels,
    options: SceneOptions,
    summary: Option<&'a proto::EpochSummary>,
    size_voxels: u32,
    lander: [f32; 3],
    /// Valued rock cells, ascending, and each one's state (index in `ROCK_STATES`).
    rock_cells: Vec<u32>,
    rock_states: Vec<u8>,
    /// Rocks in each state.
    rock_counts: [u32; 3],
    rocks_changed: bool,
    /// Iteration of the last rock clouds sent, and the iterations between two sends.
    rocks_sent: Option<u32>,
    rock_period: u32,
    positions: Vec<[f32; 3]>,
    /// The explorers' entities, updated in place at each replayed frame.
    agents: SceneUpdate,
    activity_counts: Vec<ActivityIterations>,
    pending_events: Vec<proto::Event>,
    deferred_links: Vec<Vec<[f32; 3]>>,
    first_iteration: u32,
    /// Iteration of the last frame read in range.
    last_frame: Option<u32>,
    logged: Logged,
}

impl<'a> Writer<'a> {
    fn new(
        ch: Channels,
        catalog: &Catalog,
        entry: &'a EpochEntry,
        first_iteration: u32,
        options: SceneOptions,
        rock_period: u32,
    ) -> Self {
        let world = &entry.world;
        let lander = voxel_center(
            world.lander_x_voxels,
            world.lander_y_voxels,
            world.lander_z_voxels,
        );
        let agents = entry
            .summary
            .as_ref()
            .map_or(0, |s| s.iterations_detect.len());
        let w = Self {
            ch,
            options,
            summary: entry.summary.as_ref(),
            size_voxels: world.size_voxels.max(1),
            lander,
            rock_states: vec![0; world.valued_rock_cells.len()],
            rock_counts: [world.valued_rock_cells.len() as u32, 0, 0],
            rock_cells: world.valued_rock_cells.clone(),
            rocks_changed: false,
            rocks_sent: None,
            rock_period,
            positions: vec![lander; agents],
            agents: SceneUpdate::default(),
            activity_counts: vec![[0; 6]; agents],
            pending_events: Vec::new(),
            deferred_links: Vec::new(),
            first_iteration,
            last_frame: None,
            logged: Logged::default(),
        };
        w.log_world(comm_range_voxels(&catalog.run));
        w
    }

    /// The static world, at the first replayed iteration.
    fn log_world(&self, comm_range_voxels: Option<f64>) {
        let (nanos, stamp) = time_of(self.first_iteration);
        let size = f64::from(self.size_voxels);
        let half = size / 2.0;
        let rotation = Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        };
        self.ch.tf.log_with_time(
            &FrameTransform {
                timestamp: Some(stamp),
                parent_frame_id: frames::WORLD.to_owned(),
                child_frame_id: frames::LANDER.to_owned(),
                translation: Some(Vector3 {
                    x: f64::from(self.lander[0]),
                    y: f64::from(self.lander[1]),
                    z: f64::from(self.lander[2]),
                }),
                rotation: Some(rotation),
            },
            nanos,
        );
        // The 12 edges of the world's bounding box.
        let corner = |i: u8| Point3 {
            x: if i & 1 == 0 { 0.0 } else { size },
            y: if i & 2 == 0 { 0.0 } else { size },
            z: if i & 4 == 0 { 0.0 } else { size },
        };
        let edges: Vec<Point3> = (0u8..8)
            .flat_map(|i| {
                [1u8, 2, 4]
                    .into_iter()
                    .filter(move |bit| i & bit == 0)
                    .flat_map(move |bit| [corner(i), corner(i | bit)])
            })
            .collect();
        let mut bounds = entity("bounds", stamp);
        bounds.lines.push(LinePrimitive {
            r#type: line_primitive::Type::LineList as i32,
            pose: Some(at([0.0; 3])),
            thickness: 1.0,
            scale_invariant: true,
            points: edges,
            color: Some(color([90, 90, 90], 1.0)),
            ..LinePrimitive::default()
        });
        let mut base = entity("base", stamp);
        base.cubes.push(cube(
            [half as f32, half as f32, -0.3],
            [size, size, 0.5],
            [120, 110, 100],
            1.0,
        ));
        let mut lander = entity("lander", stamp);
        lander
            .cubes
            .push(cube(self.lander, [5.0, 5.0, 3.0], [240, 240, 240], 1.0));
        lander.texts.push(TextPrimitive {
            pose: Some(at([self.lander[0], self.lander[1], self.lander[2] + 4.0])),
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color: Some(color([240, 240, 240], 1.0)),
            text: "lander".to_owned(),
        });
        // A legend along the base's front edge: Foxglove has none for entity colours.
        let mut legend = entity("legend", stamp);
        let names = ACTIVITIES
            .iter()
            .chain(&ROCK_STATES)
            .enumerate()
            .map(|(k, (name, rgb))| (k, *name, *rgb));
        for (k, name, rgb) in names {
            let step = size / 9.0;
            legend.texts.push(TextPrimitive {
                pose: Some(at([
                    (step * (k as f64 + 0.5)) as f32,
                    -0.06 * size as f32,
                    0.0,
                ])),
                billboard: true,
                font_size: 13.0,
                scale_invariant: true,
                color: Some(color(rgb, 1.0)),
                text: name.to_owned(),
            });
        }
        let mut entities = vec![bounds, base, lander, legend];
        if let Some(r) = comm_range_voxels {
            let mut range = entity("lander-range", stamp);
            range.metadata.push(KeyValuePair {
                key: "comm_range_voxels".to_owned(),
                value: r.to_string(),
            });
            range.spheres.push(SpherePrimitive {
                pose: Some(at(self.lander)),
                size: Some(Vector3 {
                    x: 2.0 * r,
                    y: 2.0 * r,
                    z: 2.0 * r,
                }),
                color: Some(color(
                    ACTIVITIES[redrock_schemas::roles::activity::COMMUNICATE].1,
                    0.08,
                )),
            });
            entities.push(range);
        }
        self.ch.world.log_with_time(
            &SceneUpdate {
                deletions: Vec::new(),
                entities,
            },
            nanos,
        );
    }

    fn push_event(&mut self, e: proto::Event) {
        self.pending_events.push(e);
    }

    /// Applies the pending events (they precede the frame being taken) and logs them when
    /// `log`; returns the delivery chains to draw.
    fn take_events(&mut self, log: bool) -> Vec<Vec<[f32; 3]>> {
        let mut links = Vec::new();
        for e in std::mem::take(&mut self.pending_events) {
            let state = match e.kind() {
                proto::EventKind::Evaluation => Some(1),
                proto::EventKind::Delivery => {
                    links.push(delivery_chain(&e, &self.positions, self.lander));
                    Some(2)
                }
                _ => None,
            };
            if let Some(state) = state
                && let Some(i) = rock_cell(&e, self.size_voxels)
                    .and_then(|c| self.rock_cells.binary_search(&c).ok())
                && self.rock_states[i] < state
            {
                self.rock_counts[usize::from(self.rock_states[i])] -= 1;
                self.rock_counts[usize::from(state)] += 1;
                self.rock_states[i] = state;
                self.rocks_changed = true;
            }
            if log {
                let (text, level) = event_text(&e);
                let level = match level {
                    "INFO" => log::Level::Info,
                    "WARN" => log::Level::Warning,
                    _ => log::Level::Debug,
                };
                let (nanos, stamp) = time_of(e.iteration);
                self.ch.events.log_with_time(
                    &Log {
                        timestamp: Some(stamp),
                        level: level as i32,
                        message: text,
                        name: e
                            .kind()
                            .as_str_name()
                            .to_lowercase()
                            .replace("event_kind_", ""),
                        ..Log::default()
                    },
                    nanos,
                );
                self.logged.events += 1;
            }
        }
        links
    }

    fn push_frame(&mut self, f: &proto::Frame) {
        let n = read_frame(
            f,
            &mut self.positions,
            &mut self.activity_counts,
            self.lander,
        );
        let in_range = f.iteration >= self.first_iteration;
        let links = self.take_events(in_range);
        if in_range {
            self.last_frame = Some(f.iteration);
        }
        let range = (self.first_iteration, self.options.stride);
        let Some(links) = links_to_draw(range, f.iteration, links, &mut self.deferred_links) else {
            return;
        };
        let (nanos, stamp) = time_of(f.iteration);
        let stats = FrameStats::of(f, n, &self.activity_counts);
        // One entity per explorer, kept between frames and updated in place: the ids,
        // frame ids and metadata keys are not rebuilt 100 times a frame.
        let entities = &mut self.agents.entities;
        entities.truncate(n);
        while entities.len() < n {
            let a = entities.len();
            let mut e = entity(&format!("agent-{a}"), stamp);
            // The activity is the colour (the legend on the base says which); the role is
            // the one thing a click on an explorer adds.
            if let Some(s) = self.summary.filter(|s| a < s.iterations_detect.len()) {
                e.metadata.push(KeyValuePair {
                    key: "role".to_owned(),
                    value: role_of(s, a).to_owned(),
                });
            }
            e.spheres.push(SpherePrimitive {
                pose: None,
                size: Some(Vector3 {
                    x: AGENT_SIZE_VOXELS,
                    y: AGENT_SIZE_VOXELS,
                    z: AGENT_SIZE_VOXELS,
                }),
                color: None,
            });
            entities.push(e);
        }
        for (a, e) in entities.iter_mut().enumerate() {
            let act = stats.activities[a];
            e.timestamp = Some(stamp);
            e.spheres[0].pose = Some(at(self.positions[a]));
            e.spheres[0].color = Some(color(ACTIVITIES[act].1, 1.0));
            e.cubes.clear();
            if self.options.fov_footprint {
                let fov = f.fov_voxels.get(a).copied().unwrap_or(1).max(1);
                let side = 2.0 * f64::from(fov_half_side(fov));
                let p = self.positions[a];
                e.cubes.push(cube(
                    [p[0], p[1], 0.1],
                    [side, side, 0.1],
                    ACTIVITIES[act].1,
                    0.35,
                ));
            }
        }
        self.ch.agents.log_with_time(&self.agents, nanos);
        if !links.is_empty() {
            self.logged.links += links.len() as u64;
            let mut e = entity("links", stamp);
            // Shown until the next replayed frame.
            e.lifetime = Some(Duration::new(
                i32::try_from(self.options.stride.max(1)).unwrap_or(i32::MAX),
                0,
            ));
            e.lines = links
                .into_iter()
                .map(|chain| LinePrimitive {
                    r#type: line_primitive::Type::LineStrip as i32,
                    pose: Some(at([0.0; 3])),
                    thickness: 2.0,
                    scale_invariant: true,
                    points: chain
                        .into_iter()
                        .map(|p| Point3 {
                            x: f64::from(p[0]),
                            y: f64::from(p[1]),
                            z: f64::from(p[2]),
                        })
                        .collect(),
                    color: Some(color([255, 255, 255], 1.0)),
                    ..LinePrimitive::default()
                })
                .collect();
            self.ch.links.log_with_time(
                &SceneUpdate {
                    deletions: Vec::new(),
                    entities: vec![e],
                },
                nanos,
            );
        }
        let due = self
            .rocks_sent
            .is_none_or(|s| f.iteration >= s.saturating_add(self.rock_period));
        if self.rocks_sent.is_none() || (self.rocks_changed && due) {
            self.log_rocks(f.iteration);
        }
        let counts = self.rock_counts;
        let share = |k: usize| stats.activity_share[k];
        let role = |k: usize| stats.role_share[k];
        self.ch.stats.log_with_time(
            &SwarmStats {
                iteration: f.iteration,
                rrvg: f64::from(f.rrvg),
                energy_mean_units: stats.energy_mean_units,
                energy_min_units: stats.energy_min_units,
                activity: Some(ActivityShares {
                    detect: share(0),
                    evaluate: share(1),
                    r#move: share(2),
                    communicate: share(3),
                    recharge: share(4),
                    idle: share(5),
                }),
                roles: Some(RoleShares {
                    detectors: role(0),
                    evaluators: role(1),
                    communicators: role(2),
                    unspecialized: role(3),
                }),
                valued_rocks: self.rock_cells.len() as u32,
                evaluated_rocks: counts[1],
                delivered_rocks: counts[2],
            },
            nanos,
        );
        self.logged.frames += 1;
    }

    /// One cloud per state, each holding every rock in it.
    fn log_rocks(&mut self, iteration: u32) {
        use packed_element_field::NumericType::{Float32, Uint8};
        let (nanos, stamp) = time_of(iteration);
        let field = |name: &str, offset: u32, numeric: packed_element_field::NumericType| {
            PackedElementField {
                name: name.to_owned(),
                offset,
                r#type: numeric as i32,
            }
        };
        let fields = vec![
            field("x", 0, Float32),
            field("y", 4, Float32),
            field("z", 8, Float32),
            field("red", 12, Uint8),
            field("green", 13, Uint8),
            field("blue", 14, Uint8),
            field("alpha", 15, Uint8),
        ];
        for (state, channel) in self.ch.rocks.iter().enumerate() {
            let rgb = ROCK_STATES[state].1;
            let mut data = Vec::new();
            for (&cell, _) in self
                .rock_cells
                .iter()
                .zip(&self.rock_states)
                .filter(|&(_, &s)| usize::from(s) == state)
            {
                let (x, y) = (cell % self.size_voxels, cell / self.size_voxels);
                let c = voxel_center(x, y, 0);
                for v in [c[0], c[1], ROCK_Z_VOXELS] {
                    data.extend_from_slice(&v.to_le_bytes());
                }
                data.extend_from_slice(&[rgb[0], rgb[1], rgb[2], 255]);
            }
            channel.log_with_time(
                &PointCloud {
                    timestamp: Some(stamp),
                    frame_id: frames::WORLD.to_owned(),
                    pose: Some(at([0.0; 3])),
                    point_stride: ROCK_STRIDE_BYTES,
                    fields: fields.clone(),
                    data: data.into(),
                },
                nanos,
            );
        }
        self.rocks_sent = Some(iteration);
        self.rocks_changed = false;
    }

    /// Logs what is still pending: events after the last frame, and the rock clouds as they
    /// end.
    fn finish(mut self) -> Logged {
        // Events after the last frame (a cut file) come later in time than it: the last
        // clouds go at the latest of both, so the file stays in time order.
        let last_event = self.pending_events.iter().map(|e| e.iteration).max();
        let _undrawn_links = self.take_events(true);
        let end = match (self.last_frame, last_event) {
            (Some(f), Some(e)) => Some(f.max(e)),
            (f, e) => f.or(e),
        };
        if let Some(iteration) = end
            && (self.rocks_changed || self.rocks_sent != Some(iteration))
        {
            self.log_rocks(iteration);
        }
        self.logged
    }
}

/// The agents' communication range, from the run's effective configuration
/// (`agents.comm_range_voxels`); `None` when the file does not say.
fn comm_range_voxels(run: &proto::RunInfo) -> Option<f64> {
    let table: toml::Table = run.config_toml.parse().ok()?;
    let range = table.get("agents")?.get("comm_range_voxels")?;
    range
        .as_float()
        .or_else(|| range.as_integer().map(|i| i as f64))
        .filter(|r| r.is_finite() && *r > 0.0)
}

/// The output could not be written (what the system said).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct WriteError(String);

/// Writes epoch `entry` of `catalog` (iterations `first..end`) to `partial` as a Foxglove
/// MCAP file; `out` names it in errors. `progress` is called with each frame's iteration.
///
/// # Errors
/// [`UsageError`] when the file cannot be written (with what the system said); read errors
/// of the input as [`read_epoch`] gives them.
pub fn write_epoch(
    catalog: &Catalog,
    entry: &EpochEntry,
    source: &redrock_schemas::RunSource,
    range: (u32, u32),
    options: SceneOptions,
    (partial, out): (&Path, &Path),
    progress: &mut dyn FnMut(u32),
) -> anyhow::Result<Streamed> {
    let cannot =
        |e: &dyn std::fmt::Display| UsageError(format!("cannot write {}: {e}", out.display()));
    let file = File::create(partial).map_err(|e| cannot(&e))?;
    let written = write_epoch_to(
        catalog,
        entry,
        source,
        range,
        options,
        BufWriter::new(file),
        progress,
    );
    let (streamed, file) = match written {
        Ok(ok) => ok,
        Err(e) => {
            return Err(match e.downcast::<WriteError>() {
                Ok(w) => cannot(&w).into(),
                Err(e) => e,
            });
        }
    };
    file.into_inner()
        .map_err(|e| cannot(&e.into_error()))?
        .sync_all()
        .map_err(|e| cannot(&e))?;
    Ok(streamed)
}

/// [`write_epoch`] into any seekable writer, which is handed back flushed.
///
/// # Errors
/// [`WriteError`] when `sink` fails; read errors of the input as [`read_epoch`] gives them.
pub fn write_epoch_to<W: Write + Seek + Send + 'static>(
    catalog: &Catalog,
    entry: &EpochEntry,
    source: &redrock_schemas::RunSource,
    (first, end): (u32, u32),
    options: SceneOptions,
    sink: W,
    progress: &mut dyn FnMut(u32),
) -> anyhow::Result<(Streamed, W)> {
    let error = Arc::new(Mutex::new(None));
    let latched = Latched {
        inner: sink,
        error: Arc::clone(&error),
    };
    let failed = |e: &dyn std::fmt::Display| WriteError(e.to_string());
    let ctx = Context::new();
    let write_options = McapWriteOptions::new()
        .compression(Some(McapCompression::Zstd))
        // One thread: the bytes must not depend on the machine.
        .compression_threads(0)
        .compression_level(ZSTD_LEVEL)
        .profile("");
    let handle = ctx
        .mcap_writer_with_options(write_options)
        .create(latched)
        .map_err(|e| failed(&e))?;
    // What was replayed, for readers of the file (and the independent check).
    let w = &entry.world;
    let metadata = [
        ("source", file_name(&catalog.path)),
        ("redrock_version", catalog.run.redrock_version.clone()),
        ("generation", w.generation.to_string()),
        ("epoch", w.epoch.to_string()),
        ("test", w.test.to_string()),
        ("first_iteration", first.to_string()),
        ("end_iteration", end.to_string()),
        ("stride", options.stride.max(1).to_string()),
        ("nanos_per_iteration", NANOS_PER_ITERATION.to_string()),
        (
            "rock_period_iterations",
            rock_period_iterations(first, end).to_string(),
        ),
    ];
    handle
        .write_metadata(
            METADATA_NAME,
            metadata
                .into_iter()
                .map(|(k, v)| (k.to_owned(), v))
                .collect(),
        )
        .map_err(|e| failed(&e))?;
    // Messages in flight between the two threads: enough to keep both busy, few enough
    // that memory holds a handful of frames.
    let (tx, rx) = sync_channel::<Encoded>(256);
    let (channels, raws) = Channels::new(&ctx, tx).map_err(|e| failed(&e))?;
    let writing = std::thread::spawn(move || {
        for (index, bytes, log_time) in rx {
            raws[index].log_with_meta(
                &bytes,
                PartialMetadata {
                    log_time: Some(log_time),
                },
            );
        }
    });
    let period = rock_period_iterations(first, end);
    let mut writer = Writer::new(channels, catalog, entry, first, options, period);
    let (lost, integrity) = read_epoch(catalog, entry, source, end, &mut |record| {
        match record {
            EpochRecord::Frame(f) => {
                writer.push_frame(f);
                progress(f.iteration);
            }
            EpochRecord::Event(e) => writer.push_event(e),
        }
        Ok(())
    })?;
    // The writer holds the senders: once it is done, the writing thread drains and ends.
    let logged = writer.finish();
    writing
        .join()
        .map_err(|_| failed(&"the writing thread panicked"))?;
    let mut latched = handle.close().map_err(|e| failed(&e))?;
    latched.flush().map_err(|e| failed(&e))?;
    if let Some(e) = error.lock().unwrap_or_else(PoisonError::into_inner).take() {
        return Err(failed(&e).into());
    }
    Ok((
        Streamed {
            logged,
            lost,
            integrity,
        },
        latched.inner,
    ))
}

#[cfg(test)]
mod tests;
