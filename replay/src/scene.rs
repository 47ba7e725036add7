//! What the recording shows, and how it is logged: static world geometry once, then frames
//! in batches through `send_columns` (one arrow chunk per entity per batch), so memory holds
//! one batch of frames, never the file.
//!
//! What it shows (colours, event texts, where things are drawn, a frame's statistics) is
//! `display.rs`'s, shared with the Foxglove writer. The rest is one file on purpose: every
//! entity's columns are fields of the one `Scene` batch that `flush` sends together, so the
//! entities cannot be split apart without passing that state between files (the tests are
//! in `scene/tests.rs`).

use std::collections::HashMap;

use redrock_schemas::proto;
use redrock_schemas::roles::ActivityIterations;
use rerun::{
    AnnotationContext, Boxes3D, LineStrips3D, Points3D, RecordingStream, Rgba32, Scalars,
    SeriesLines, TextDocument, TextLog, TimeColumn, ViewCoordinates,
};

use crate::display::{
    ACTIVITIES, FrameStats, ROCK_STATES, ROLES, delivery_chain, event_text, fov_half_side,
    links_to_draw, read_frame, rock_cell, role_of, voxel_center,
};

/// Frames per `send_columns` batch: bounds memory (about 100 agents x 256 frames x 30 bytes)
/// and keeps chunks near rerun's preferred size.
pub const FRAMES_PER_BATCH: usize = 256;

/// Longest wait for the sink to drain: a viewer that went away must not hang the replay.
pub const SINK_FLUSH_TIMEOUT: std::time::Duration = std::time::Duration::from_mins(2);

/// Batches between waits for the recording sink to drain (about 4 000 frames).
const BATCHES_PER_SINK_FLUSH: u64 = 16;

/// Timeline of iterations within the replayed epoch.
pub const TIMELINE_ITERATION: &str = "iteration";
/// Timeline of generations (evolution runs).
pub const TIMELINE_GENERATION: &str = "generation";
/// Timeline of epochs within a generation (evolution runs).
pub const TIMELINE_EPOCH: &str = "epoch";

/// Entity paths: a public contract, like MCAP topics (users' blueprints name them).
pub mod paths {
    /// 3D world root (Z up).
    pub const WORLD: &str = "world";
    /// World bounds (wireframe box).
    pub const BOUNDS: &str = "world/bounds";
    /// The base plane.
    pub const BASE: &str = "world/base";
    /// The lander.
    pub const LANDER: &str = "world/lander";
    /// Explorers (one instance per agent id).
    pub const AGENTS: &str = "world/agents";
    /// FOV footprints on the base (optional).
    pub const FOV: &str = "world/fov";
    /// Delivery chains (evaluator, relays, deliverer, lander).
    pub const LINKS: &str = "world/links";
    /// Valued rocks, in tiles of 10 x 10 base cells.
    pub const ROCKS: &str = "world/rocks";
    /// Cumulative red rock value gathered.
    pub const RRVG: &str = "stats/rrvg";
    /// Energy statistics (`mean`, `min`).
    pub const ENERGY: &str = "stats/energy";
    /// Share of agents in each activity.
    pub const ACTIVITY: &str = "stats/activity";
    /// Group composition by role so far in the epoch (shares of the active agents).
    pub const ROLES: &str = "stats/roles";
    /// Group composition by role per generation (evolution runs).
    pub const COMPOSITION: &str = "evolution/composition";
    /// Deployed-team RRVG and mean fitness per generation (evolution runs).
    pub const EVOLUTION: &str = "evolution/performance";
    /// Event log.
    pub const EVENTS: &str = "events";
    /// Run description (markdown).
    pub const RUN: &str = "run";
}

/// Side of a rock tile in base cells: a tile holds at most 100 rocks, so a colour change
/// re-logs at most 200 bytes of class ids however clustered the rocks are.
const TILE_CELLS: u32 = 10;

/// Errors of logging.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// rerun refused the data.
    #[error("rerun: {0}")]
    Rerun(#[from] rerun::RecordingStreamError),
    /// rerun could not serialize a column.
    #[error("rerun serialization: {0}")]
    Serialize(#[from] rerun::SerializationError),
    /// The recording sink failed (disk full, viewer gone).
    #[error("rerun sink: {0}")]
    Sink(#[from] rerun::sink::SinkFlushError),
}

struct RockTile {
    path: String,
    cells: Vec<u32>,
    states: Vec<u16>,
    dirty: bool,
}

/// Options of what to draw.
#[derive(Debug, Clone, Copy, Default)]
pub struct SceneOptions {
    /// Draw each agent's field-of-view footprint on the base.
    pub fov_footprint: bool,
    /// Log every N-th frame (1: all).
    pub stride: u32,
}

/// Counts of what was logged, for tests and the closing message.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Logged {
    /// Frames logged.
    pub frames: u64,
    /// Events logged.
    pub events: u64,
    /// Delivery chains drawn.
    pub links: u64,
}

/// The recording of one epoch.
pub struct Scene<'a> {
    rec: &'a RecordingStream,
    options: SceneOptions,
    /// Constant `generation` and `epoch` times of evolution runs' epochs.
    ne_times: Option<(i64, i64)>,
    size_voxels: f32,
    lander: [f32; 3],
    tiles: Vec<RockTile>,
    /// Base cell -> (tile, index in tile).
    rock_index: HashMap<u32, (usize, usize)>,
    /// Latest positions of every agent (from the latest frame read, logged or not).
    positions: Vec<[f32; 3]>,
    /// Activity counts of every agent over the frames read so far (for the role series).
    activity_counts: Vec<ActivityIterations>,
    /// Events not yet logged, with their iteration.
    pending_events: Vec<proto::Event>,
    /// Whether links are currently drawn (so they are cleared once).
    links_shown: bool,
    /// Delivery chains of frames off the stride, drawn at the next logged frame.
    deferred_links: Vec<Vec<[f32; 3]>>,
    batch: Batch,
    logged: Logged,
    first_iteration: u32,
    /// Iteration of the last frame logged.
    last_logged: Option<i64>,
    /// Batches sent so far.
    batches_sent: u64,
    /// Agents whose hover labels are logged (from the summary, else from the first frame).
    labels_logged: usize,
}

#[derive(Default)]
struct Batch {
    iterations: Vec<i64>,
    positions: Vec<[f32; 3]>,
    class_ids: Vec<u16>,
    fov_centers: Vec<[f32; 3]>,
    fov_half_sizes: Vec<[f32; 3]>,
    rrvg: Vec<f64>,
    energy_mean: Vec<f64>,
    energy_min: Vec<f64>,
    activity_share: [Vec<f64>; 6],
    role_share: [Vec<f64>; 4],
    agents_per_frame: Vec<usize>,
    event_iterations: Vec<i64>,
    event_texts: Vec<String>,
    event_levels: Vec<&'static str>,
}

fn rgb(c: [u8; 3]) -> Rgba32 {
    Rgba32::from_rgb(c[0], c[1], c[2])
}

impl<'a> Scene<'a> {
    /// Logs the static world of `world` and the run description; frames follow.
    pub fn new(
        rec: &'a RecordingStream,
        run: &proto::RunInfo,
        world: &proto::World,
        summary: Option<&proto::EpochSummary>,
        first_iteration: u32,
        options: SceneOptions,
    ) -> Result<Self, SceneError> {
        let size = world.size_voxels.max(1) as f32;
        let lander = voxel_center(
            world.lander_x_voxels,
            world.lander_y_voxels,
            world.lander_z_voxels,
        );
        rec.log_static(paths::WORLD, &ViewCoordinates::RIGHT_HAND_Z_UP())?;
        let half = size / 2.0;
        rec.log_static(
            paths::BOUNDS,
            &Boxes3D::from_centers_and_half_sizes([[half, half, half]], [[half, half, half]])
                .with_colors([Rgba32::from_rgb(90, 90, 90)]),
        )?;
        rec.log_static(
            paths::BASE,
            &Boxes3D::from_centers_and_half_sizes([[half, half, -0.3]], [[half, half, 0.25]])
                .with_colors([Rgba32::from_rgb(120, 110, 100)])
                .with_fill_mode(rerun::components::FillMode::Solid),
        )?;
        rec.log_static(
            paths::LANDER,
            &Boxes3D::from_centers_and_half_sizes([lander], [[2.5, 2.5, 1.5]])
                .with_colors([Rgba32::from_rgb(240, 240, 240)])
                .with_fill_mode(rerun::components::FillMode::Solid)
                .with_labels(["lander"]),
        )?;
        let activities = AnnotationContext::new(
            ACTIVITIES
                .iter()
                .enumerate()
                .map(|(i, (name, c))| (i as u16, *name, rgb(*c))),
        );
        rec.log_static(paths::AGENTS, &activities)?;
        rec.log_static(paths::FOV, &activities)?;
        rec.log_static(
            paths::ROCKS,
            &AnnotationContext::new(
                ROCK_STATES
                    .iter()
                    .enumerate()
                    .map(|(i, (name, c))| (i as u16, *name, rgb(*c))),
            ),
        )?;
        // Per-agent state is sized by what was read (the summary's arrays, else the frames
        // as they come), never by the header's claim alone.
        let agent_count = summary.map_or(0, |s| s.iterations_detect.len());
        let mut labels_logged = 0;
        if let Some(s) = summary {
            Self::log_labels(rec, Some(s), agent_count)?;
            labels_logged = agent_count;
        }
        let (tiles, rock_index) = Self::rock_tiles(world);
        for tile in &tiles {
            let positions: Vec<[f32; 3]> = tile
                .cells
                .iter()
                .map(|&c| {
                    let (x, y) = (c % world.size_voxels.max(1), c / world.size_voxels.max(1));
                    [x as f32 + 0.5, y as f32 + 0.5, 0.2]
                })
                .collect();
            rec.log_static(
                tile.path.as_str(),
                &Points3D::new(positions)
                    .with_radii([0.5_f32])
                    // Class names would otherwise be drawn on every rock.
                    .with_show_labels(false),
            )?;
        }
        // Evolution runs carry their epoch's place in evolution on every row (the test
        // simulation sits after the last generation), so the frames line up with the
        // per-generation series on the `generation` timeline.
        let ne_times = (run.method() != proto::Method::Heuristic)
            .then_some((i64::from(world.generation), i64::from(world.epoch)));
        let series = |path: String, name: &str, color: [u8; 3]| {
            rec.log_static(
                path,
                &SeriesLines::new()
                    .with_names([name])
                    .with_colors([rgb(color)]),
            )
        };
        series(paths::RRVG.to_owned(), "RRVG", [220, 40, 40])?;
        series(
            format!("{}/mean", paths::ENERGY),
            "mean energy",
            [38, 198, 218],
        )?;
        series(
            format!("{}/min", paths::ENERGY),
            "minimum energy",
            [0, 90, 160],
        )?;
        for (name, c) in ACTIVITIES {
            series(format!("{}/{name}", paths::ACTIVITY), name, c)?;
        }
        for (name, c) in ROLES {
            series(format!("{}/{name}", paths::ROLES), name, c)?;
        }
        let mut scene = Self {
            rec,
            options,
            ne_times,
            size_voxels: size,
            lander,
            tiles,
            rock_index,
            positions: vec![lander; agent_count],
            activity_counts: vec![[0; 6]; agent_count],
            labels_logged,
            pending_events: Vec::new(),
            links_shown: false,
            deferred_links: Vec::new(),
            batch: Batch::default(),
            logged: Logged::default(),
            first_iteration,
            last_logged: None,
            batches_sent: 0,
        };
        scene.log_rock_states(i64::from(first_iteration), true)?;
        Ok(scene)
    }

    /// Hover labels of `agents` agents: with their roles from the epoch summary (the > 50%
    /// rule over the epoch), so labels are static and never re-logged per frame.
    fn log_labels(
        rec: &RecordingStream,
        summary: Option<&proto::EpochSummary>,
        agents: usize,
    ) -> Result<(), SceneError> {
        let labels: Vec<String> = (0..agents)
            .map(|a| match summary {
                Some(s) => format!("agent {a} · {}", role_of(s, a)),
                None => format!("agent {a}"),
            })
            .collect();
        rec.log_static(
            paths::AGENTS,
            &Points3D::update_fields()
                .with_labels(labels)
                .with_show_labels(false)
                .with_radii([2.2_f32]),
        )?;
        Ok(())
    }

    fn rock_tiles(world: &proto::World) -> (Vec<RockTile>, HashMap<u32, (usize, usize)>) {
        // u64: a cell and the world size come from the file (validated, but the arithmetic
        // stays safe on its own).
        let size = u64::from(world.size_voxels.max(1));
        let tiles_per_row = size.div_ceil(u64::from(TILE_CELLS));
        let mut by_tile = std::collections::BTreeMap::<u64, Vec<u32>>::new();
        for &cell in &world.valued_rock_cells {
            let (x, y) = (u64::from(cell) % size, u64::from(cell) / size);
            let tile = (y / u64::from(TILE_CELLS)) * tiles_per_row + x / u64::from(TILE_CELLS);
            by_tile.entry(tile).or_default().push(cell);
        }
        let mut index = HashMap::new();
        let tiles = by_tile
            .into_iter()
            .enumerate()
            .map(|(t, (tile, cells))| {
                for (i, &c) in cells.iter().enumerate() {
                    index.insert(c, (t, i));
                }
                RockTile {
                    path: format!(
                        "{}/tile_{:02}_{:02}",
                        paths::ROCKS,
                        tile % tiles_per_row,
                        tile / tiles_per_row
                    ),
                    states: vec![0; cells.len()],
                    cells,
                    dirty: false,
                }
            })
            .collect();
        (tiles, index)
    }

    fn set_times(&self, iteration: i64) {
        self.rec.set_time_sequence(TIMELINE_ITERATION, iteration);
        if let Some((g, e)) = self.ne_times {
            self.rec.set_time_sequence(TIMELINE_GENERATION, g);
            self.rec.set_time_sequence(TIMELINE_EPOCH, e);
        }
    }

    fn log_rock_states(&mut self, iteration: i64, all: bool) -> Result<(), SceneError> {
        if !all && !self.tiles.iter().any(|t| t.dirty) {
            return Ok(());
        }
        self.set_times(iteration);
        for tile in &mut self.tiles {
            if all || tile.dirty {
                self.rec.log(
                    tile.path.as_str(),
                    &Points3D::update_fields().with_class_ids(tile.states.clone()),
                )?;
                tile.dirty = false;
            }
        }
        Ok(())
    }

    fn rock_event(&mut self, e: &proto::Event, state: u16) {
        let cell = rock_cell(e, self.size_voxels as u32);
        if let Some(&(t, i)) = cell.and_then(|c| self.rock_index.get(&c)) {
            let tile = &mut self.tiles[t];
            if tile.states[i] < state {
                tile.states[i] = state;
                tile.dirty = true;
            }
        }
    }

    /// Takes an event; it is logged with the next frame (whose positions draw its links).
    pub fn push_event(&mut self, e: proto::Event) {
        self.pending_events.push(e);
    }

    /// Applies the pending events (they precede the frame being taken); returns the delivery
    /// chains to draw at that frame. `log`: also put them in the event log.
    fn take_events(&mut self, log: bool) -> Vec<Vec<[f32; 3]>> {
        let mut links = Vec::new();
        let events = std::mem::take(&mut self.pending_events);
        for e in events {
            match e.kind() {
                proto::EventKind::Evaluation => self.rock_event(&e, 1),
                proto::EventKind::Delivery => {
                    self.rock_event(&e, 2);
                    links.push(delivery_chain(&e, &self.positions, self.lander));
                }
                _ => {}
            }
            if log {
                let (text, level) = event_text(&e);
                self.batch.event_iterations.push(i64::from(e.iteration));
                self.batch.event_texts.push(text);
                self.batch.event_levels.push(level);
                self.logged.events += 1;
            }
        }
        links
    }

    /// Takes a frame. Frames before the selected range only update state; frames off the
    /// stride update positions and events but are not logged.
    pub fn push_frame(&mut self, f: &proto::Frame) -> Result<(), SceneError> {
        let n = read_frame(
            f,
            &mut self.positions,
            &mut self.activity_counts,
            self.lander,
        );
        if self.labels_logged < n {
            // No summary (an unfinished epoch): label the agents the frames show.
            Self::log_labels(self.rec, None, n)?;
            self.labels_logged = n;
        }
        let links = self.take_events(f.iteration >= self.first_iteration);
        let range = (self.first_iteration, self.options.stride);
        // Off the stride, links and rock colours wait for the next logged frame.
        let Some(links) = links_to_draw(range, f.iteration, links, &mut self.deferred_links) else {
            return Ok(());
        };
        let it = i64::from(f.iteration);
        self.log_rock_states(it, false)?;
        if !links.is_empty() || self.links_shown {
            self.set_times(it);
            self.logged.links += links.len() as u64;
            self.links_shown = !links.is_empty();
            self.rec.log(
                paths::LINKS,
                &LineStrips3D::new(links).with_colors([Rgba32::from_rgb(255, 255, 255)]),
            )?;
        }
        self.last_logged = Some(it);
        let b = &mut self.batch;
        b.iterations.push(it);
        b.agents_per_frame.push(n);
        b.positions.extend_from_slice(&self.positions[..n]);
        let stats = FrameStats::of(f, n, &self.activity_counts);
        b.class_ids
            .extend(stats.activities.iter().map(|&a| a as u16));
        if self.options.fov_footprint {
            for a in 0..n {
                let fov = f.fov_voxels.get(a).copied().unwrap_or(1).max(1);
                let half = fov_half_side(fov);
                let p = self.positions[a];
                b.fov_centers.push([p[0], p[1], 0.1]);
                b.fov_half_sizes.push([half, half, 0.05]);
            }
        }
        b.rrvg.push(f64::from(f.rrvg));
        b.energy_mean.push(stats.energy_mean_units);
        b.energy_min.push(stats.energy_min_units);
        for (k, share) in stats.activity_share.iter().enumerate() {
            b.activity_share[k].push(*share);
        }
        for (k, share) in stats.role_share.iter().enumerate() {
            b.role_share[k].push(*share);
        }
        self.logged.frames += 1;
        if self.batch.iterations.len() >= FRAMES_PER_BATCH {
            self.flush()?;
            self.batches_sent += 1;
            if self.batches_sent.is_multiple_of(BATCHES_PER_SINK_FLUSH) {
                // Wait for the sink: its queue holds up to 1024 chunks, which a fast
                // producer fills; draining it now and then keeps memory flat.
                self.rec.flush_with_timeout(SINK_FLUSH_TIMEOUT)?;
            }
        }
        Ok(())
    }

    fn time_columns(&self, iterations: &[i64]) -> Vec<TimeColumn> {
        let mut cols = vec![TimeColumn::new_sequence(
            TIMELINE_ITERATION,
            iterations.iter().copied(),
        )];
        if let Some((g, e)) = self.ne_times {
            cols.push(TimeColumn::new_sequence(
                TIMELINE_GENERATION,
                std::iter::repeat_n(g, iterations.len()),
            ));
            cols.push(TimeColumn::new_sequence(
                TIMELINE_EPOCH,
                std::iter::repeat_n(e, iterations.len()),
            ));
        }
        cols
    }

    fn scalars(
        &self,
        path: String,
        iterations: &[i64],
        values: Vec<f64>,
    ) -> Result<(), SceneError> {
        self.rec.send_columns(
            path,
            self.time_columns(iterations),
            Scalars::update_fields()
                .with_scalars(values)
                .columns_of_unit_batches()?,
        )?;
        Ok(())
    }

    /// Sends the buffered frames and events.
    pub fn flush(&mut self) -> Result<(), SceneError> {
        let b = std::mem::take(&mut self.batch);
        if !b.iterations.is_empty() {
            let lengths = b.agents_per_frame.clone();
            self.rec.send_columns(
                paths::AGENTS,
                self.time_columns(&b.iterations),
                Points3D::update_fields()
                    .with_positions(b.positions)
                    .with_class_ids(b.class_ids)
                    .columns(lengths.iter().copied())?,
            )?;
            if self.options.fov_footprint {
                self.rec.send_columns(
                    paths::FOV,
                    self.time_columns(&b.iterations),
                    Boxes3D::update_fields()
                        .with_centers(b.fov_centers)
                        .with_half_sizes(b.fov_half_sizes)
                        .columns(lengths.iter().copied())?,
                )?;
            }
            self.scalars(paths::RRVG.to_owned(), &b.iterations, b.rrvg)?;
            self.scalars(
                format!("{}/mean", paths::ENERGY),
                &b.iterations,
                b.energy_mean,
            )?;
            self.scalars(
                format!("{}/min", paths::ENERGY),
                &b.iterations,
                b.energy_min,
            )?;
            for (k, values) in b.activity_share.into_iter().enumerate() {
                let path = format!("{}/{}", paths::ACTIVITY, ACTIVITIES[k].0);
                self.scalars(path, &b.iterations, values)?;
            }
            for (k, values) in b.role_share.into_iter().enumerate() {
                let path = format!("{}/{}", paths::ROLES, ROLES[k].0);
                self.scalars(path, &b.iterations, values)?;
            }
        }
        if !b.event_iterations.is_empty() {
            self.rec.send_columns(
                paths::EVENTS,
                self.time_columns(&b.event_iterations),
                TextLog::update_fields()
                    .with_many_text(b.event_texts)
                    .with_many_level(b.event_levels)
                    .columns_of_unit_batches()?,
            )?;
        }
        Ok(())
    }

    /// Logs what is still pending and returns the counts.
    pub fn finish(mut self) -> Result<Logged, SceneError> {
        // Events after the last frame (none in files written by redrock-sim, whose events
        // precede their iteration's frame) still reach the log and the rock colours.
        let _undrawn_links = self.take_events(true);
        if let Some(it) = self.last_logged {
            self.log_rock_states(it, false)?;
        }
        self.flush()?;
        Ok(self.logged)
    }
}

/// A per-generation series: name, colour, and how to read it from a generation record.
type GenerationSeries<T> = (&'static str, [u8; 3], fn(&proto::GenerationSummary) -> T);

/// Logs the per-generation records of an evolution run on the `generation` timeline: the
/// deployed team's composition by role (how castes form) and its RRVG and mean fitness.
pub fn log_generations(
    rec: &RecordingStream,
    generations: &[proto::GenerationSummary],
) -> Result<(), SceneError> {
    if generations.is_empty() {
        return Ok(());
    }
    let times: Vec<i64> = generations
        .iter()
        .map(|g| i64::from(g.generation))
        .collect();
    let column = |values: Vec<f64>| -> Result<_, SceneError> {
        Ok(Scalars::update_fields()
            .with_scalars(values)
            .columns_of_unit_batches()?)
    };
    // Getters in `ROLES` order (`Role::index`): the names and colours are `ROLES`'.
    let getters: [fn(&proto::GenerationSummary) -> u32; 4] = [
        |g| g.deployed_detectors,
        |g| g.deployed_evaluators,
        |g| g.deployed_communicators,
        |g| g.deployed_unspecialized,
    ];
    for ((name, color), get) in ROLES.into_iter().zip(getters) {
        let path = format!("{}/{name}", paths::COMPOSITION);
        rec.log_static(
            path.as_str(),
            &SeriesLines::new()
                .with_names([name])
                .with_colors([rgb(color)]),
        )?;
        let values = generations.iter().map(|g| f64::from(get(g))).collect();
        rec.send_columns(
            path.as_str(),
            [TimeColumn::new_sequence(
                TIMELINE_GENERATION,
                times.iter().copied(),
            )],
            column(values)?,
        )?;
    }
    let perf: [GenerationSeries<f64>; 2] = [
        ("deployed RRVG", [220, 40, 40], |g| {
            f64::from(g.deployed_rrvg)
        }),
        ("mean fitness", [40, 160, 40], |g| g.fitness_mean),
    ];
    for (name, color, get) in perf {
        let path = format!("{}/{}", paths::EVOLUTION, name.replace(' ', "_"));
        rec.log_static(
            path.as_str(),
            &SeriesLines::new()
                .with_names([name])
                .with_colors([rgb(color)]),
        )?;
        rec.send_columns(
            path.as_str(),
            [TimeColumn::new_sequence(
                TIMELINE_GENERATION,
                times.iter().copied(),
            )],
            column(generations.iter().map(get).collect())?,
        )?;
    }
    Ok(())
}

/// Logs the run description as a markdown document.
pub fn log_description(rec: &RecordingStream, markdown: String) -> Result<(), SceneError> {
    rec.log_static(
        paths::RUN,
        &TextDocument::new(markdown).with_media_type(rerun::MediaType::markdown()),
    )?;
    Ok(())
}

#[cfg(test)]
mod tests;
