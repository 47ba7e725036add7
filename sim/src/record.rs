//! Recording simulations into MCAP: maps simulator state to the `redrock.v1` messages and
//! drives a heuristic run end to end.

use std::path::{Path, PathBuf};

use redrock_schemas::{RunWriter, WriteError, proto};

use crate::groups::{AgentType, GroupType};
use crate::heuristic::Heuristic;
use crate::sim::{Activity, Event, EventKind, Simulation};
use redrock_schemas::config::Config;

/// How much of a run is recorded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, clap::ValueEnum)]
pub enum RecordLevel {
    /// `/run`, `/world`, `/epochs`.
    Summary,
    /// Summary plus `/events`.
    Events,
    /// Events plus `/frames`.
    Frames,
}

impl RecordLevel {
    pub(crate) fn proto(self) -> proto::RecordLevel {
        match self {
            Self::Summary => proto::RecordLevel::Summary,
            Self::Events => proto::RecordLevel::Events,
            Self::Frames => proto::RecordLevel::Frames,
        }
    }
}

/// Which epoch of a run a recording belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EpochId {
    /// Generation (0 for heuristic runs).
    pub generation: u32,
    /// Epoch within the generation.
    pub epoch: u32,
    /// The measured simulation (heuristic run or NE test).
    pub test: bool,
}

/// Where an [`EpochRecorder`] writes: the run file itself, or an [`EpochLog`] that an epoch
/// simulated on another thread fills and the run's thread then writes in order.
pub trait Sink {
    /// A `/world` record (at the world's first global iteration).
    fn world(&mut self, world: &proto::World) -> Result<(), WriteError>;
    /// A `/frames` record.
    fn frame(&mut self, global_iteration: u64, frame: &proto::Frame) -> Result<(), WriteError>;
    /// An `/events` record.
    fn event(&mut self, global_iteration: u64, event: &proto::Event) -> Result<(), WriteError>;
    /// An `/epochs` record.
    fn epoch(
        &mut self,
        global_iteration: u64,
        epoch: &proto::EpochSummary,
    ) -> Result<(), WriteError>;
}

impl Sink for RunWriter {
    fn world(&mut self, world: &proto::World) -> Result<(), WriteError> {
        self.write_world(world)
    }
    fn frame(&mut self, global_iteration: u64, frame: &proto::Frame) -> Result<(), WriteError> {
        self.write_frame(global_iteration, frame)
    }
    fn event(&mut self, global_iteration: u64, event: &proto::Event) -> Result<(), WriteError> {
        self.write_event(global_iteration, event)
    }
    fn epoch(
        &mut self,
        global_iteration: u64,
        epoch: &proto::EpochSummary,
    ) -> Result<(), WriteError> {
        self.write_epoch(global_iteration, epoch)
    }
}

/// One epoch's records, kept in the order they were made. Epochs that run in parallel each
/// fill one; the run's thread writes them to the file in epoch order, so the file has the
/// same bytes whatever the number of threads.
#[derive(Debug, Default)]
pub struct EpochLog {
    records: Vec<Logged>,
}

#[derive(Debug)]
enum Logged {
    World(proto::World),
    Frame(u64, proto::Frame),
    Event(u64, proto::Event),
    Epoch(u64, Box<proto::EpochSummary>),
}

impl EpochLog {
    /// Writes the records to `w`, in the order they were made.
    pub fn write_to(&self, w: &mut RunWriter) -> Result<(), WriteError> {
        for r in &self.records {
            match r {
                Logged::World(m) => w.write_world(m)?,
                Logged::Frame(t, m) => w.write_frame(*t, m)?,
                Logged::Event(t, m) => w.write_event(*t, m)?,
                Logged::Epoch(t, m) => w.write_epoch(*t, m)?,
            }
        }
        Ok(())
    }
}

impl Sink for EpochLog {
    fn world(&mut self, world: &proto::World) -> Result<(), WriteError> {
        self.records.push(Logged::World(world.clone()));
        Ok(())
    }
    fn frame(&mut self, global_iteration: u64, frame: &proto::Frame) -> Result<(), WriteError> {
        self.records
            .push(Logged::Frame(global_iteration, frame.clone()));
        Ok(())
    }
    fn event(&mut self, global_iteration: u64, event: &proto::Event) -> Result<(), WriteError> {
        self.records
            .push(Logged::Event(global_iteration, event.clone()));
        Ok(())
    }
    fn epoch(
        &mut self,
        global_iteration: u64,
        epoch: &proto::EpochSummary,
    ) -> Result<(), WriteError> {
        self.records
            .push(Logged::Epoch(global_iteration, Box::new(epoch.clone())));
        Ok(())
    }
}

/// Writes the messages of simulated epochs into a [`Sink`].
pub struct EpochRecorder {
    level: RecordLevel,
    detail_on: bool,
    frame_stride: u32,
    frame: proto::Frame,
    next_global_iteration: u64,
    genotypes: Vec<proto::GenotypeIndices>,
}

impl EpochRecorder {
    /// A recorder at `level`, keeping every `frame_stride`-th iteration's frame.
    #[must_use]
    pub fn new(level: RecordLevel, frame_stride: u32) -> Self {
        Self {
            level,
            detail_on: true,
            frame_stride: frame_stride.max(1),
            frame: proto::Frame::default(),
            next_global_iteration: 0,
            genotypes: Vec::new(),
        }
    }

    /// The genotypes each agent's controller was built from, for the next epoch's summary
    /// (`EpochSummary.genotypes`: lifetime epochs of neuro-evolution; none elsewhere).
    pub fn set_genotypes(&mut self, genotypes: &[Vec<usize>]) {
        self.genotypes = genotypes
            .iter()
            .map(|u| proto::GenotypeIndices {
                indices: u.iter().map(|&i| i as u32).collect(),
            })
            .collect();
    }

    /// Turns detail (frames and events, within the record level) on or off for the next
    /// epochs; epoch summaries are always recorded.
    pub fn set_detail(&mut self, on: bool) {
        self.detail_on = on;
    }

    /// Global iteration the next epoch starts at.
    #[must_use]
    pub fn next_global_iteration(&self) -> u64 {
        self.next_global_iteration
    }

    /// Continues the simulated clock at `global_iteration` (resuming a run).
    pub fn set_next_global_iteration(&mut self, global_iteration: u64) {
        self.next_global_iteration = global_iteration;
    }

    /// Whether the simulation should collect events.
    #[must_use]
    pub fn wants_events(&self) -> bool {
        self.detail_on && self.level >= RecordLevel::Events
    }

    /// Writes `/world` for a new epoch; returns its first global iteration.
    pub fn begin_epoch(
        &mut self,
        w: &mut impl Sink,
        sim: &Simulation,
        id: EpochId,
    ) -> Result<u64, WriteError> {
        let world = &sim.world;
        let valued = world.valued_cells();
        let valued_rock_count = valued.len() as u32;
        let lander = sim.lander();
        let msg = proto::World {
            generation: id.generation,
            epoch: id.epoch,
            test: id.test,
            size_voxels: world.size_voxels,
            lander_x_voxels: u32::from(lander[0]),
            lander_y_voxels: u32::from(lander[1]),
            lander_z_voxels: u32::from(lander[2]),
            centroids: world
                .centroids
                .iter()
                .map(|c| proto::Centroid {
                    x_voxels: c.x_voxels,
                    y_voxels: c.y_voxels,
                    sigma_voxels: c.sigma_voxels,
                })
                .collect(),
            rock_count: world.rocks().len() as u32,
            // 10 000 cells are ~26 KB per world: kept only where frames or events are.
            valued_rock_cells: if self.detail_on { valued } else { Vec::new() },
            first_global_iteration: self.next_global_iteration,
            valued_rocks_omitted: !self.detail_on,
            valued_rock_count,
        };
        w.world(&msg)?;
        Ok(self.next_global_iteration)
    }

    /// Records what happened in the iteration just simulated (events, and the frame if due).
    pub fn after_step(
        &mut self,
        w: &mut impl Sink,
        sim: &mut Simulation,
        id: EpochId,
    ) -> Result<(), WriteError> {
        let iteration = sim.iteration() - 1;
        let global = self.next_global_iteration + u64::from(iteration);
        if self.wants_events() {
            let size = sim.world.size_voxels;
            for e in sim.drain_events() {
                w.event(global, &event_proto(&e, id, size))?;
            }
        }
        if self.detail_on
            && self.level >= RecordLevel::Frames
            && iteration.is_multiple_of(self.frame_stride)
        {
            self.fill_frame(sim, id, iteration);
            w.frame(global, &self.frame)?;
        }
        Ok(())
    }

    fn fill_frame(&mut self, sim: &Simulation, id: EpochId, iteration: u32) {
        let f = &mut self.frame;
        f.generation = id.generation;
        f.epoch = id.epoch;
        f.test = id.test;
        f.iteration = iteration;
        f.rrvg = sim.rrvg();
        f.x_voxels.clear();
        f.y_voxels.clear();
        f.z_voxels.clear();
        for p in sim.positions() {
            f.x_voxels.push(u32::from(p[0]));
            f.y_voxels.push(u32::from(p[1]));
            f.z_voxels.push(u32::from(p[2]));
        }
        f.activity.clear();
        f.activity
            .extend(sim.activities().iter().map(|&a| a as i32));
        f.energy_deciunits.clear();
        f.energy_deciunits.extend(
            sim.energies()
                .iter()
                .map(|&e| (e * 10.0).round().max(0.0) as u32),
        );
        f.fov_voxels.clear();
        f.fov_voxels.extend(sim.fov_voxels());
    }

    /// Writes `/epochs` for the finished epoch and advances the simulated clock.
    pub fn end_epoch(
        &mut self,
        w: &mut impl Sink,
        sim: &Simulation,
        id: EpochId,
    ) -> Result<(), WriteError> {
        let iterations = sim.iteration();
        let last = self.next_global_iteration + u64::from(iterations.saturating_sub(1));
        let mut summary = summary_proto(sim, id);
        summary.genotypes = std::mem::take(&mut self.genotypes);
        w.epoch(last, &summary)?;
        self.next_global_iteration += u64::from(iterations);
        Ok(())
    }
}

/// The `/epochs` message of a finished simulation.
#[must_use]
pub fn summary_proto(sim: &Simulation, id: EpochId) -> proto::EpochSummary {
    let stats = sim.stats();
    let col =
        |f: &dyn Fn(&crate::sim::AgentStats) -> u32| stats.iter().map(f).collect::<Vec<u32>>();
    proto::EpochSummary {
        generation: id.generation,
        epoch: id.epoch,
        test: id.test,
        iterations: sim.iteration(),
        rrvg: sim.rrvg(),
        iterations_detect: col(&|s| s.iterations[Activity::Detect as usize]),
        iterations_evaluate: col(&|s| s.iterations[Activity::Evaluate as usize]),
        iterations_move: col(&|s| s.iterations[Activity::Move as usize]),
        iterations_communicate: col(&|s| s.iterations[Activity::Communicate as usize]),
        iterations_recharge: col(&|s| s.iterations[Activity::Recharge as usize]),
        iterations_idle: col(&|s| s.iterations[Activity::Idle as usize]),
        energy_final_units: sim.energies().to_vec(),
        credit: stats.iter().map(|s| s.credit).collect(),
        rocks_detected: col(&|s| s.rocks_detected),
        rocks_evaluated: col(&|s| s.rocks_evaluated),
        rocks_delivered: col(&|s| s.rocks_delivered),
        rocks_rejected: col(&|s| s.rocks_rejected),
        recharges: col(&|s| s.recharges),
        fov_final_voxels: sim.fov_voxels().collect(),
        lander_energy_given_units: sim.lander_energy_given(),
        evaluations_lost: sim.evaluations_lost(),
        auto_communications: col(&|s| s.auto_communications),
        iterations_evaluate_committed: col(&|s| s.iterations_evaluate_committed),
        exhaustion: Some(exhaustion_proto(sim.exhaustion())),
        genotypes: Vec::new(),
    }
}

/// The schema's `Exhaustion` of a simulation.
#[must_use]
pub fn exhaustion_proto(e: crate::sim::Exhaustion) -> proto::Exhaustion {
    proto::Exhaustion {
        valued_rocks: e.valued_rocks,
        valued_evaluated: e.valued_evaluated,
        valued_delivered: e.valued_delivered,
        iteration_half_evaluated: e.iteration_half_evaluated,
        iteration_ninety_evaluated: e.iteration_ninety_evaluated,
    }
}

fn event_proto(e: &Event, id: EpochId, size_voxels: u32) -> proto::Event {
    let kind = match e.kind {
        EventKind::Detection => proto::EventKind::Detection,
        EventKind::Evaluation => proto::EventKind::Evaluation,
        EventKind::Delivery => proto::EventKind::Delivery,
        EventKind::Recharge => proto::EventKind::Recharge,
        EventKind::Docked => proto::EventKind::Docked,
        EventKind::Depleted => proto::EventKind::Depleted,
    };
    let rock = matches!(
        e.kind,
        EventKind::Detection | EventKind::Evaluation | EventKind::Delivery
    );
    proto::Event {
        generation: id.generation,
        epoch: id.epoch,
        test: id.test,
        iteration: e.iteration,
        kind: kind as i32,
        agent: e.agent,
        rock_x_voxels: if rock { e.cell % size_voxels } else { 0 },
        rock_y_voxels: if rock { e.cell / size_voxels } else { 0 },
        rock_value: e.value,
        detector: e.detector,
        evaluator: e.evaluator,
        relays: e.relays.clone(),
        energy_units: e.energy_units,
        energy_reward_units: e.energy_reward_units,
    }
}

/// Everything that defines one heuristic run.
#[derive(Debug, Clone)]
pub struct HeuristicRun {
    /// Effective configuration (iterations in `simulation.iterations`).
    pub config: Config,
    /// Group type.
    pub group: &'static GroupType,
    /// Degree of structure 0..9.
    pub structure: u32,
    /// Run seed.
    pub seed: u64,
    /// Recording level.
    pub record: RecordLevel,
    /// Frame stride.
    pub frame_stride: u32,
}

/// Result of a finished run.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// Final file.
    pub path: PathBuf,
    /// Red rock value gathered.
    pub rrvg: u32,
    /// Iterations simulated.
    pub iterations: u32,
}

fn agent_type_proto(t: AgentType) -> i32 {
    (match t {
        AgentType::Detector => proto::AgentType::Detector,
        AgentType::Evaluator => proto::AgentType::Evaluator,
        AgentType::Communicator => proto::AgentType::Communicator,
    }) as i32
}

impl HeuristicRun {
    /// The `/run` message.
    #[must_use]
    pub fn run_info(&self, types: &[AgentType]) -> proto::RunInfo {
        proto::RunInfo {
            schema_version: Some(redrock_schemas::SCHEMA_VERSION),
            redrock_version: env!("CARGO_PKG_VERSION").to_owned(),
            method: proto::Method::Heuristic as i32,
            group_type: self.group.name.to_owned(),
            structure: self.structure,
            seed: self.seed,
            config_toml: self.config.to_toml(),
            record_level: self.record.proto() as i32,
            frame_stride: self.frame_stride,
            agent_count: self.config.agents.explorers,
            world_size_voxels: self.config.world.size_voxels,
            iterations_per_epoch: self.config.simulation.iterations,
            log_time_nanos_per_iteration: redrock_schemas::LOG_TIME_NANOS_PER_ITERATION,
            agent_types: types.iter().map(|&t| agent_type_proto(t)).collect(),
            frame_generations: 0,
        }
    }

    /// Simulates and records to `out` (via `out.partial`). `progress` is called with the
    /// iteration count as the run proceeds.
    pub fn execute(
        &self,
        out: &Path,
        mut progress: impl FnMut(u32),
    ) -> Result<RunOutcome, WriteError> {
        let cfg = &self.config;
        let types = self.group.assign(cfg.agents.explorers);
        let mut controller = Heuristic::new(cfg, &types);
        let mut sim = Simulation::new(
            cfg,
            self.structure,
            self.seed,
            0,
            0,
            cfg.heuristic_fov_voxels(),
        );
        let mut writer = RunWriter::create(out)?;
        writer.write_run(&self.run_info(&types))?;
        let mut rec = EpochRecorder::new(self.record, self.frame_stride);
        sim.set_record_events(rec.wants_events());
        let id = EpochId {
            generation: 0,
            epoch: 0,
            test: true,
        };
        rec.begin_epoch(&mut writer, &sim, id)?;
        let iterations = cfg.simulation.iterations;
        while sim.iteration() < iterations {
            sim.step(&mut controller);
            rec.after_step(&mut writer, &mut sim, id)?;
            if sim.iteration().is_multiple_of(64) {
                progress(sim.iteration());
            }
        }
        rec.end_epoch(&mut writer, &sim, id)?;
        let rrvg = sim.rrvg();
        let path = writer.finish()?;
        progress(iterations);
        Ok(RunOutcome {
            path,
            rrvg,
            iterations,
        })
    }
}
