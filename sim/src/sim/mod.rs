//! The collective survey task: one simulated epoch of explorers, a lander and a rock base.
//! See `docs/model.md` for every mechanic and the interpretation behind it.
//!
//! The mechanics live one to a module: [`flight`] (voxel flight that follows a real heading),
//! `sensing` (the detection sensor and the target memory it feeds), `comm` (broadcasts,
//! relays, delivery to the lander) and `discovery`, the one place where the two readings
//! of the section 8.2 red rock discovery algorithm (`model.discovery`) differ.

mod comm;
mod discovery;
pub mod flight;
mod sensing;
#[cfg(test)]
mod tests;

use crate::memory::{CellFilter, Target, TargetMemory};
use crate::rng::{SimRng, rng_for, stream};
use crate::spatial::{Grid, Occupancy};
use crate::world::World;
use redrock_schemas::config::{Config, CreditMode, Discovery, FOV_SIZES, fov_index};
use redrock_schemas::proto;

/// One activity per explorer per iteration, numbered by the schema's `Activity` itself (the
/// recorder writes the number as it is, so the two cannot drift apart). A byte, not the
/// proto's `i32`, because the simulator keeps one per explorer in its hot loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Activity {
    /// MO0.
    Detect = proto::Activity::Detect as u8,
    /// MO1 (also the forced flight of a committed detector under `model.discovery =
    /// "algorithm"`).
    Evaluate = proto::Activity::Evaluate as u8,
    /// MO2.
    Move = proto::Activity::Move as u8,
    /// MO3.
    Communicate = proto::Activity::Communicate as u8,
    /// Forced flight to the lander.
    Recharge = proto::Activity::Recharge as u8,
    /// Docked or depleted.
    Idle = proto::Activity::Idle as u8,
}

impl Activity {
    /// The motor output whose actuator or sensor this activity uses: recharge flights use
    /// the movement actuator (MO2); idle uses none.
    #[must_use]
    pub fn motor_output(self) -> Option<usize> {
        match self {
            Self::Detect => Some(0),
            Self::Evaluate => Some(1),
            Self::Move | Self::Recharge => Some(2),
            Self::Communicate => Some(3),
            Self::Idle => None,
        }
    }
}

/// Activities a controller can choose.
pub const CHOICES: [Activity; 4] = [
    Activity::Detect,
    Activity::Evaluate,
    Activity::Move,
    Activity::Communicate,
];

/// Explorer status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Acting on its controller's choices (or on a detection it committed to).
    Active,
    /// Flying to the lander to recharge.
    Returning,
    /// Retired at the lander.
    Docked,
    /// Out of energy away from the lander.
    Depleted,
}

/// What a controller sees when it chooses.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// Value of the last rock this agent evaluated (0 or 1).
    pub last_evaluation_value: f32,
    /// Current FOV index (0..4 for 1, 9, 25, 49 voxels).
    pub fov_index: usize,
    /// The detection sensor's view, sparse: the positions, in row-major k x k order and
    /// ascending, of the FOV voxels where a rock is classified valued (every other voxel,
    /// and any off the base, reads 0). Empty unless the controller asks for it
    /// ([`Controller::wants_view`]). Sparse because a view holds a few valued cells out of
    /// up to 49, and the network's input layer then adds only their weights.
    pub valued: &'a [u8],
}

/// A controller's decision.
#[derive(Debug, Clone, Copy)]
pub struct Decision {
    /// One of [`CHOICES`].
    pub activity: Activity,
    /// New FOV index, if the controller sets it.
    pub fov_index: Option<usize>,
}

/// Chooses each explorer's activity.
pub trait Controller {
    /// The decision of `agent` this iteration.
    fn decide(&mut self, agent: u32, obs: &Observation<'_>, rng: &mut SimRng) -> Decision;

    /// Whether decisions need the sensor view. The view is sampled once per iteration and
    /// a detect in the same iteration uses that same sample, so seeing costs nothing extra.
    fn wants_view(&self) -> bool {
        false
    }

    /// `agent` performed `activity` this iteration without being asked (a recharge flight,
    /// or the flight and evaluation a detection committed it to).
    fn forced(&mut self, agent: u32, activity: Activity) {
        let _ = (agent, activity);
    }
}

/// Evaluation data awaiting delivery.
#[derive(Debug, Clone)]
struct Pending {
    cell: u32,
    detector: u32,
    evaluator: u32,
    /// Inline up to 6: a chain of relays is short, and one heap allocation per reception
    /// (each receiver extends its own copy) was 5% of a NE run.
    relays: smallvec::SmallVec<[u32; 6]>,
    /// This holder has passed it on to the explorers in range.
    forwarded: bool,
}

/// Kinds of simulation events.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// A valued rock the agent's detect classified as valued became a target it knows, or
    /// the rock the detect committed it to (false positives are not recorded).
    Detection,
    /// A valued rock was evaluated.
    Evaluation,
    /// Evaluation data reached the lander.
    Delivery,
    /// An explorer recharged at the lander.
    Recharge,
    /// An explorer retired at the lander.
    Docked,
    /// An explorer ran out of energy.
    Depleted,
}

/// A simulation event.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// Iteration within the epoch.
    pub iteration: u32,
    /// What happened.
    pub kind: EventKind,
    /// Acting agent.
    pub agent: u32,
    /// Rock base cell (rock events).
    pub cell: u32,
    /// Rock value (rock events).
    pub value: u32,
    /// Detector of the rock (rock events).
    pub detector: u32,
    /// Evaluator of the rock (rock events).
    pub evaluator: u32,
    /// Carriers between evaluator and deliverer (deliveries).
    pub relays: Vec<u32>,
    /// Energy after the event (agent events).
    pub energy_units: f64,
    /// Energy received (recharges).
    pub energy_reward_units: f64,
}

/// Per-agent counters of one epoch.
#[derive(Debug, Clone, Default)]
pub struct AgentStats {
    /// Iterations per activity, indexed by `Activity as usize`.
    pub iterations: [u32; 6],
    /// Evaluate iterations that were forced by a committing detection (a subset of
    /// `iterations[Evaluate]`).
    pub iterations_evaluate_committed: u32,
    /// Active iterations per FOV index (the FOV in use when the iteration began).
    pub fov_iterations: [u32; 4],
    /// Evaluation data sent at the top of an iteration, beside the iteration's activity
    /// (`model.discovery = "algorithm"`).
    pub auto_communications: u32,
    /// Credit earned.
    pub credit: f64,
    /// New targets from own detection.
    pub rocks_detected: u32,
    /// Valued rocks evaluated.
    pub rocks_evaluated: u32,
    /// Valued rocks delivered.
    pub rocks_delivered: u32,
    /// Unvalued rocks evaluated.
    pub rocks_rejected: u32,
    /// Recharges received.
    pub recharges: u32,
    /// Total energy spent on actions.
    pub energy_spent_units: f64,
    /// Total energy received from the lander.
    pub energy_received_units: f64,
}

/// How far one simulation has used up the valued supply: the distinct valued rocks
/// evaluated and delivered, and the iterations at which the evaluated count first reached
/// half and 90% of the supply (the schema's `Exhaustion`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Exhaustion {
    /// Valued rocks on the base.
    pub valued_rocks: u32,
    /// Distinct valued rocks evaluated.
    pub valued_evaluated: u32,
    /// Distinct valued rocks delivered (the RRVG).
    pub valued_delivered: u32,
    /// Iteration of the evaluation that reached `ceil(valued_rocks / 2)`, if any.
    pub iteration_half_evaluated: Option<u32>,
    /// Iteration of the evaluation that reached `ceil(0.9 valued_rocks)`, if any.
    pub iteration_ninety_evaluated: Option<u32>,
}

impl Exhaustion {
    fn new(valued_rocks: u32) -> Self {
        Self {
            valued_rocks,
            ..Self::default()
        }
    }

    /// Counts a valued rock's first evaluation in `iteration`. The thresholds are counts,
    /// `ceil(supply / 2)` and `ceil(9 supply / 10)`, in integers: no float rounding decides
    /// which evaluation crosses them. An empty supply never reaches them.
    fn evaluated(&mut self, iteration: u32) {
        self.valued_evaluated += 1;
        let v = u64::from(self.valued_rocks);
        let done = u64::from(self.valued_evaluated);
        if v > 0 && self.iteration_half_evaluated.is_none() && done >= v.div_ceil(2) {
            self.iteration_half_evaluated = Some(iteration);
        }
        if v > 0 && self.iteration_ninety_evaluated.is_none() && done >= (9 * v).div_ceil(10) {
            self.iteration_ninety_evaluated = Some(iteration);
        }
    }
}

/// Precomputed per-epoch constants.
#[derive(Debug, Clone)]
struct Params {
    size: u16,
    max_move: f64,
    cost: f64,
    range: f64,
    range2: f64,
    threshold: f64,
    reward: f64,
    mem_targets: usize,
    mem_evals: usize,
    max_per_voxel: u8,
    /// `ln(1 - q)` per FOV index, `q` the probability that a cell is misclassified (`1 -
    /// pods`); `None` where `q = 0`.
    ln_keep: [Option<f64>; 4],
    false_positives: bool,
    /// `detection.max_altitude_voxels`: above it the sensor sees nothing.
    max_altitude: u32,
    heading_change: f64,
    relay_targets: bool,
    deliver_on_dock: bool,
    credit: CreditMode,
    discovery: Discovery,
}

/// No commitment (see [`Simulation::commit_cell`]).
const NO_COMMIT: u32 = u32::MAX;

/// One epoch of the survey task.
pub struct Simulation {
    p: Params,
    /// The rocks.
    pub world: World,
    lander: [u16; 3],
    lander_battery: f64,
    lander_given: f64,
    pos: Vec<[u16; 3]>,
    /// Sub-voxel remainder of each explorer's flight: its true position is `pos + carry`.
    carry: Vec<[f64; 3]>,
    heading: Vec<[f64; 3]>,
    energy: Vec<f64>,
    status: Vec<Status>,
    fov: Vec<u8>,
    last_eval: Vec<f32>,
    targets: TargetMemory,
    sent_targets: Vec<crate::memory::Target>,
    pending: Vec<Vec<Pending>>,
    /// The cells of `pending[j]`, in order, at `pending_cells[j * mem_evals..][..len]`: the
    /// duplicate check of a reception scans 4 bytes per item here instead of a 56-byte
    /// `Pending` each (at 10 000 explorers that scan was half of all time, in cache misses).
    pending_cells: Vec<u32>,
    /// Which cells `pending[j]` may hold: most receptions of a relay are rejected by one bit
    /// instead of the scan of `pending_cells`.
    pending_filter: CellFilter,
    /// How many items of `pending[j]` are not forwarded yet: the top-of-iteration check
    /// reads this count instead of scanning the items.
    pending_unsent: Vec<u32>,
    /// The rock a detection committed the explorer to evaluate, or [`NO_COMMIT`].
    commit_cell: Vec<u32>,
    /// Whose detection made the committed rock a target.
    commit_detector: Vec<u32>,
    credit_since_recharge: Vec<f64>,
    stats: Vec<AgentStats>,
    activity: Vec<Activity>,
    rngs: Vec<SimRng>,
    schedule_rng: SimRng,
    order: Vec<u32>,
    /// Remainder by `k + 1` at `k`: the shuffle's divisors are the same every iteration.
    shuffle_rem: Vec<crate::rng::FastRem>,
    grid: Grid,
    occupancy: Occupancy,
    rrvg: u32,
    /// How far the valued supply is used up (see [`Exhaustion`]).
    exhaustion: Exhaustion,
    iteration: u32,
    evaluations_lost: u32,
    record_events: bool,
    events: Vec<Event>,
    scratch: Vec<u32>,
    /// An empty evaluation memory with capacity, swapped in for one being delivered so that
    /// delivery does not leave the explorer a memory that must allocate again.
    spare_pending: Vec<Pending>,
    /// Scratch for the evaluation data of one send.
    sent_data: Vec<Pending>,
    /// The last sensor sample: the patch positions seen valued, and whose it is (valid for
    /// the current action only).
    view_valued: Vec<u8>,
    /// Positions seen valued: the first `view_len` of `view_valued` (which is `VIEW_SLOTS`
    /// long, so that the sensor writes a chunk of the patch without a branch per rock).
    view_len: usize,
    /// World (x, y) of the patch's position 0 (it may lie outside the world), and the FOV
    /// index, of the last sample (the controller may change the FOV after sampling).
    view_corner: [i32; 2],
    view_fov: usize,
    /// Scratch for the targets of one detection.
    view_targets: Vec<Target>,
    view_of: u32,
    /// Per explorer and FOV index, the classified cells before the sensor's next
    /// misclassification ([`sensing::flip_gap`]), or [`sensing::GAP_UNDRAWN`].
    flip_gap: Vec<[u64; 4]>,
}

fn dist2(a: [u16; 3], b: [u16; 3]) -> f64 {
    let d = |i: usize| f64::from(a[i]) - f64::from(b[i]);
    d(0) * d(0) + d(1) * d(1) + d(2) * d(2)
}

impl Simulation {
    /// Sets up epoch (`generation`, `epoch`) of run `seed` on a world of `structure`.
    /// `initial_fov` is each agent's FOV in voxels (1, 9, 25 or 49).
    #[must_use]
    pub fn new(
        cfg: &Config,
        structure: u32,
        seed: u64,
        generation: u64,
        epoch: u64,
        initial_fov: u32,
    ) -> Self {
        use rand::RngExt;
        let a = &cfg.agents;
        let n = a.explorers as usize;
        let size = cfg.world.size_voxels;
        let world = World::generate(
            &cfg.world,
            structure,
            &mut rng_for(seed, generation, epoch, stream::WORLD),
        );
        let ln_keep = cfg.detection.pods.map(|pods| {
            let q = 1.0 - pods;
            (q > 0.0).then(|| libm::log1p(-q))
        });
        let p = Params {
            size: size as u16,
            max_move: a.max_move_voxels,
            cost: a.action_cost_units,
            range: a.comm_range_voxels,
            range2: a.comm_range_voxels * a.comm_range_voxels,
            threshold: a.recharge_threshold_units,
            reward: a.energy_reward_per_value,
            mem_targets: a.memory_targets as usize,
            mem_evals: a.memory_evaluations as usize,
            max_per_voxel: cfg.world.max_agents_per_voxel.min(255) as u8,
            ln_keep,
            false_positives: cfg.detection.false_positives,
            max_altitude: cfg.detection.max_altitude_voxels,
            heading_change: a.heading_change_probability,
            relay_targets: a.relay_targets,
            deliver_on_dock: a.deliver_on_dock,
            credit: cfg.credit.mode,
            discovery: cfg.model.discovery,
        };
        let lander = cfg.world.lander_voxels.map(|c| c as u16);
        let mut rngs: Vec<SimRng> = (0..n as u64)
            .map(|i| rng_for(seed, generation, epoch, i))
            .collect();
        let mut occupancy = Occupancy::new(size);
        let mut grid = Grid::new(size, a.comm_range_voxels, n);
        let mut pos = Vec::with_capacity(n);
        let mut heading = Vec::with_capacity(n);
        for (i, rng) in rngs.iter_mut().enumerate() {
            // Uniform random voxel with room (section 7); the capacity check retries.
            let q = loop {
                let q = [0; 3].map(|_: u16| rng.random_range(0..size) as u16);
                if q == lander || occupancy.get(q) < p.max_per_voxel {
                    break q;
                }
            };
            if q != lander {
                occupancy.add(q);
            }
            grid.place(i as u32, q);
            pos.push(q);
            heading.push(flight::random_heading(rng));
        }
        let fov = fov_index(initial_fov).unwrap_or(1) as u8;
        let valued_rocks = world.valued_count();
        Self {
            world,
            lander,
            lander_battery: a.lander_battery_units,
            lander_given: 0.0,
            pos,
            carry: vec![[0.0; 3]; n],
            heading,
            energy: vec![a.battery_units; n],
            status: vec![Status::Active; n],
            fov: vec![fov; n],
            last_eval: vec![0.0; n],
            targets: TargetMemory::new(n, p.mem_targets),
            sent_targets: Vec::new(),
            pending: vec![Vec::new(); n],
            pending_cells: vec![0; n * p.mem_evals],
            pending_filter: CellFilter::new(n),
            pending_unsent: vec![0; n],
            commit_cell: vec![NO_COMMIT; n],
            commit_detector: vec![0; n],
            credit_since_recharge: vec![0.0; n],
            stats: vec![AgentStats::default(); n],
            activity: vec![Activity::Idle; n],
            rngs,
            schedule_rng: rng_for(seed, generation, epoch, stream::SCHEDULE),
            order: (0..n as u32).collect(),
            shuffle_rem: (1..=n as u32).map(crate::rng::FastRem::new).collect(),
            grid,
            occupancy,
            rrvg: 0,
            exhaustion: Exhaustion::new(valued_rocks),
            iteration: 0,
            evaluations_lost: 0,
            record_events: false,
            events: Vec::new(),
            scratch: Vec::new(),
            sent_data: Vec::new(),
            spare_pending: Vec::new(),
            view_valued: vec![0; sensing::VIEW_SLOTS],
            view_len: 0,
            view_corner: [0, 0],
            view_fov: 0,
            view_targets: Vec::with_capacity(49),
            view_of: u32::MAX,
            flip_gap: vec![[sensing::GAP_UNDRAWN; 4]; n],
            p,
        }
    }

    /// Collect events (for `/events`); off by default to keep the hot path lean.
    pub fn set_record_events(&mut self, on: bool) {
        self.record_events = on;
    }

    /// Events since the last call.
    pub fn drain_events(&mut self) -> std::vec::Drain<'_, Event> {
        self.events.drain(..)
    }

    /// Number of explorers.
    #[must_use]
    pub fn agent_count(&self) -> usize {
        self.pos.len()
    }
    /// Iterations simulated so far.
    #[must_use]
    pub fn iteration(&self) -> u32 {
        self.iteration
    }
    /// Red rock value delivered so far.
    #[must_use]
    pub fn rrvg(&self) -> u32 {
        self.rrvg
    }
    /// How far the valued supply is used up so far.
    #[must_use]
    pub fn exhaustion(&self) -> Exhaustion {
        Exhaustion {
            valued_delivered: self.rrvg,
            ..self.exhaustion
        }
    }
    /// Explorer positions.
    #[must_use]
    pub fn positions(&self) -> &[[u16; 3]] {
        &self.pos
    }
    /// Explorer energies.
    #[must_use]
    pub fn energies(&self) -> &[f64] {
        &self.energy
    }
    /// Activities of the last iteration.
    #[must_use]
    pub fn activities(&self) -> &[Activity] {
        &self.activity
    }
    /// FOV in voxels per explorer.
    pub fn fov_voxels(&self) -> impl Iterator<Item = u32> + '_ {
        self.fov.iter().map(|&f| FOV_SIZES[f as usize])
    }
    /// Explorer statuses.
    #[must_use]
    pub fn statuses(&self) -> &[Status] {
        &self.status
    }
    /// Per-agent counters.
    #[must_use]
    pub fn stats(&self) -> &[AgentStats] {
        &self.stats
    }
    /// Lander position.
    #[must_use]
    pub fn lander(&self) -> [u16; 3] {
        self.lander
    }
    /// Energy the lander gave in recharges.
    #[must_use]
    pub fn lander_energy_given(&self) -> f64 {
        self.lander_given
    }
    /// Evaluation data dropped for lack of memory.
    #[must_use]
    pub fn evaluations_lost(&self) -> u32 {
        self.evaluations_lost
    }
    /// Explorer headings (unit vectors) for exploring flight.
    #[must_use]
    pub fn headings(&self) -> &[[f64; 3]] {
        &self.heading
    }

    fn event(&mut self, kind: EventKind, agent: u32) -> Option<&mut Event> {
        if !self.record_events {
            return None;
        }
        self.events.push(Event {
            iteration: self.iteration,
            kind,
            agent,
            cell: 0,
            value: 0,
            detector: 0,
            evaluator: 0,
            relays: Vec::new(),
            energy_units: self.energy[agent as usize],
            energy_reward_units: 0.0,
        });
        self.events.last_mut()
    }

    /// Advances one iteration: every active explorer acts once, in a random order.
    pub fn step(&mut self, controller: &mut impl Controller) {
        use rand::Rng;
        let n = self.order.len();
        // Fisher-Yates shuffle of the update order.
        for i in (1..n).rev() {
            let j = self.shuffle_rem[i].of(self.schedule_rng.next_u64()) as usize;
            self.order.swap(i, j);
        }
        for k in 0..n {
            let i = self.order[k];
            self.act(i, controller);
        }
        self.iteration += 1;
    }

    /// Pays one sensor or actuator use.
    fn spend(&mut self, i: u32) {
        let iu = i as usize;
        self.energy[iu] -= self.p.cost;
        self.stats[iu].energy_spent_units += self.p.cost;
    }

    fn act(&mut self, i: u32, controller: &mut impl Controller) {
        let iu = i as usize;
        if matches!(self.status[iu], Status::Docked | Status::Depleted) {
            self.activity[iu] = Activity::Idle;
            self.stats[iu].iterations[Activity::Idle as usize] += 1;
            return;
        }
        // Under the literal reading, carried evaluation data goes out before the action.
        self.before_action(i);
        let fov_now = self.fov[iu] as usize;
        let (activity, forced) = if self.status[iu] == Status::Returning {
            (Activity::Recharge, true)
        } else if self.energy[iu] < self.p.threshold {
            self.start_return(i);
            (Activity::Recharge, true)
        } else if self.commit_cell[iu] != NO_COMMIT {
            (Activity::Evaluate, true)
        } else {
            let view_len = if controller.wants_view() {
                self.sample_view(i);
                self.view_len
            } else {
                self.view_of = u32::MAX;
                0
            };
            let obs = Observation {
                last_evaluation_value: self.last_eval[iu],
                fov_index: fov_now,
                valued: &self.view_valued[..view_len],
            };
            let d = controller.decide(i, &obs, &mut self.rngs[iu]);
            if let Some(f) = d.fov_index {
                self.fov[iu] = f.min(3) as u8;
            }
            (d.activity, false)
        };
        if forced {
            controller.forced(i, activity);
        }
        self.activity[iu] = activity;
        let stats = &mut self.stats[iu];
        stats.iterations[activity as usize] += 1;
        stats.fov_iterations[fov_now] += 1;
        self.spend(i);
        match activity {
            Activity::Detect => self.detect(i),
            Activity::Evaluate if forced => {
                self.stats[iu].iterations_evaluate_committed += 1;
                self.committed_flight(i);
            }
            Activity::Evaluate => self.evaluate(i),
            Activity::Move => self.explore(i),
            Activity::Communicate => self.communicate(i),
            Activity::Recharge => self.fly_home(i),
            Activity::Idle => {}
        }
        // A sensor sample is valid for the action it was taken for only.
        self.view_of = u32::MAX;
        if self.energy[iu] <= 0.0 && matches!(self.status[iu], Status::Active | Status::Returning) {
            self.energy[iu] = 0.0;
            self.retire(i, Status::Depleted);
            self.event(EventKind::Depleted, i);
        }
    }

    /// Energy fell below the threshold: the explorer heads for the lander (section 6.2),
    /// abandoning any rock it was committed to (it stays a known target).
    fn start_return(&mut self, i: u32) {
        self.status[i as usize] = Status::Returning;
        self.abandon_commitment(i);
    }

    fn retire(&mut self, i: u32, status: Status) {
        let iu = i as usize;
        self.status[iu] = status;
        self.commit_cell[iu] = NO_COMMIT;
        let p = self.pos[iu];
        if p != self.lander {
            self.occupancy.remove(p);
        }
        self.grid.remove(i);
    }

    fn add_credit(&mut self, i: u32, amount: f64) {
        self.stats[i as usize].credit += amount;
        self.credit_since_recharge[i as usize] += amount;
    }

    /// The recharge flight; on arrival the energy reward of section 6.2.
    fn fly_home(&mut self, i: u32) {
        let iu = i as usize;
        if !self.fly_to(i, self.lander) {
            return;
        }
        if self.p.deliver_on_dock {
            self.deliver(i);
        }
        let reward = (self.credit_since_recharge[iu] * self.p.reward)
            .min(self.lander_battery)
            .max(0.0);
        self.credit_since_recharge[iu] = 0.0;
        self.lander_battery -= reward;
        self.lander_given += reward;
        self.energy[iu] += reward;
        self.stats[iu].energy_received_units += reward;
        self.stats[iu].recharges += 1;
        if let Some(e) = self.event(EventKind::Recharge, i) {
            e.energy_reward_units = reward;
        }
        if self.energy[iu] < self.p.threshold {
            self.retire(i, Status::Docked);
            self.event(EventKind::Docked, i);
        } else {
            self.status[iu] = Status::Active;
        }
    }

    /// Runs until `iterations` have been simulated.
    pub fn run(&mut self, controller: &mut impl Controller, iterations: u32) {
        while self.iteration < iterations {
            self.step(controller);
        }
    }
}
