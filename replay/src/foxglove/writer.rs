//! The Foxglove output of one epoch, fed frames and events in file order: the explorers'
//! entities, the rock clouds, the delivery chains, the series and the event log.

use foxglove::schemas::{
    Duration, FrameTransform, KeyValuePair, LinePrimitive, Log, PackedElementField, Point3,
    PointCloud, Quaternion, SceneUpdate, SpherePrimitive, TextPrimitive, Vector3, line_primitive,
    log, packed_element_field,
};
use redrock_schemas::proto;
use redrock_schemas::roles::ActivityIterations;

use crate::catalog::{Catalog, EpochEntry};
use crate::display::{
    ACTIVITIES, FrameStats, ROCK_STATES, delivery_chain, event_text, fov_half_side, links_to_draw,
    read_frame, rock_cell, role_of, voxel_center,
};
use crate::scene::{Logged, SceneOptions};

use super::channels::Channels;
use super::geometry::{
    AGENT_SIZE_VOXELS, ROCK_STRIDE_BYTES, ROCK_Z_VOXELS, at, color, cube, entity, time_of,
};
use super::{ActivityShares, RoleShares, SwarmStats, frames};

/// The Foxglove output of one epoch, fed frames and events in file order.
pub(super) struct Writer<'a> {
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
    pub(super) fn new(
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

    pub(super) fn push_event(&mut self, e: proto::Event) {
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

    pub(super) fn push_frame(&mut self, f: &proto::Frame) {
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
    pub(super) fn finish(mut self) -> Logged {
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
pub(super) fn comm_range_voxels(run: &proto::RunInfo) -> Option<f64> {
    let table: toml::Table = run.config_toml.parse().ok()?;
    let range = table.get("agents")?.get("comm_range_voxels")?;
    range
        .as_float()
        .or_else(|| range.as_integer().map(|i| i as f64))
        .filter(|r| r.is_finite() && *r > 0.0)
}
