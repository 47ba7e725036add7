//! The collective survey task: one simulated epoch of explorers, a lander and a rock base.
//! See `docs/model.md` for every mechanic and the interpretation behind it.

use rand::{Rng, RngExt};

use crate::config::{Config, CreditMode, FOV_SIZES, fov_index};
use crate::memory::{Target, TargetMemory};
use crate::rng::{SimRng, rng_for, stream};
use crate::spatial::{Grid, Occupancy};
use crate::world::{DELIVERED, EVALUATED, VALUED, World};

/// One activity per explorer per iteration (numbering as the schema's `Activity`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Activity {
    /// MO0.
    Detect = 0,
    /// MO1.
    Evaluate = 1,
    /// MO2.
    Move = 2,
    /// MO3.
    Communicate = 3,
    /// Forced flight to the lander.
    Recharge = 4,
    /// Docked or depleted.
    Idle = 5,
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
    /// Acting on its controller's choices.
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
    /// The detection sensor's view, one entry per FOV voxel in row-major k x k order
    /// (1 where a rock is classified valued, 0 elsewhere and off the base); empty unless
    /// the controller asks for it ([`Controller::wants_view`]).
    pub view: &'a [f32],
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
}

/// Evaluation data awaiting delivery.
#[derive(Debug, Clone)]
struct Pending {
    cell: u32,
    detector: u32,
    evaluator: u32,
    relays: Vec<u32>,
    forwarded: bool,
}

/// Kinds of simulation events.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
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
    /// `pods * 2^32` per FOV index.
    pods_u32: [u64; 4],
    false_positives: bool,
    heading_change: f64,
    relay_targets: bool,
    deliver_on_dock: bool,
    credit: CreditMode,
}

/// One epoch of the survey task.
pub struct Simulation {
    p: Params,
    /// The rocks.
    pub world: World,
    lander: [u16; 3],
    lander_battery: f64,
    lander_given: f64,
    pos: Vec<[u16; 3]>,
    heading: Vec<[f64; 3]>,
    energy: Vec<f64>,
    status: Vec<Status>,
    fov: Vec<u8>,
    last_eval: Vec<f32>,
    targets: TargetMemory,
    sent_targets: Vec<Target>,
    pending: Vec<Vec<Pending>>,
    credit_since_recharge: Vec<f64>,
    stats: Vec<AgentStats>,
    activity: Vec<Activity>,
    rngs: Vec<SimRng>,
    schedule_rng: SimRng,
    order: Vec<u32>,
    grid: Grid,
    occupancy: Occupancy,
    rrvg: u32,
    iteration: u32,
    evaluations_lost: u32,
    record_events: bool,
    events: Vec<Event>,
    scratch: Vec<u32>,
    /// The last sensor sample: view per FOV voxel, cells seen valued, and whose it is
    /// (valid for the current action only).
    view: Vec<f32>,
    view_cells: Vec<u32>,
    view_of: u32,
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
        let a = &cfg.agents;
        let n = a.explorers as usize;
        let size = cfg.world.size_voxels;
        let world = World::generate(
            &cfg.world,
            structure,
            &mut rng_for(seed, generation, epoch, stream::WORLD),
        );
        let pods_u32 = cfg
            .detection
            .pods
            .map(|p| (p * 4_294_967_296.0).round() as u64);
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
            pods_u32,
            false_positives: cfg.detection.false_positives,
            heading_change: a.heading_change_probability,
            relay_targets: a.relay_targets,
            deliver_on_dock: a.deliver_on_dock,
            credit: cfg.credit.mode,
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
            heading.push(random_heading(rng));
        }
        let fov = fov_index(initial_fov).unwrap_or(1) as u8;
        Self {
            world,
            lander,
            lander_battery: a.lander_battery_units,
            lander_given: 0.0,
            pos,
            heading,
            energy: vec![a.battery_units; n],
            status: vec![Status::Active; n],
            fov: vec![fov; n],
            last_eval: vec![0.0; n],
            targets: TargetMemory::new(n, p.mem_targets),
            sent_targets: Vec::new(),
            pending: vec![Vec::new(); n],
            credit_since_recharge: vec![0.0; n],
            stats: vec![AgentStats::default(); n],
            activity: vec![Activity::Idle; n],
            rngs,
            schedule_rng: rng_for(seed, generation, epoch, stream::SCHEDULE),
            order: (0..n as u32).collect(),
            grid,
            occupancy,
            rrvg: 0,
            iteration: 0,
            evaluations_lost: 0,
            record_events: false,
            events: Vec::new(),
            scratch: Vec::new(),
            view: Vec::with_capacity(49),
            view_cells: Vec::with_capacity(49),
            view_of: u32::MAX,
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
        let n = self.order.len();
        // Fisher-Yates shuffle of the update order.
        for i in (1..n).rev() {
            let j = (self.schedule_rng.next_u64() % (i as u64 + 1)) as usize;
            self.order.swap(i, j);
        }
        for k in 0..n {
            let i = self.order[k];
            self.act(i, controller);
        }
        self.iteration += 1;
    }

    fn act(&mut self, i: u32, controller: &mut impl Controller) {
        let iu = i as usize;
        let activity = match self.status[iu] {
            Status::Docked | Status::Depleted => Activity::Idle,
            Status::Returning => Activity::Recharge,
            Status::Active if self.energy[iu] < self.p.threshold => {
                self.status[iu] = Status::Returning;
                Activity::Recharge
            }
            Status::Active => {
                let view_len = if controller.wants_view() {
                    self.sample_view(i);
                    self.view.len()
                } else {
                    self.view_of = u32::MAX;
                    0
                };
                let obs = Observation {
                    last_evaluation_value: self.last_eval[iu],
                    fov_index: self.fov[iu] as usize,
                    view: &self.view[..view_len],
                };
                let d = controller.decide(i, &obs, &mut self.rngs[iu]);
                if let Some(f) = d.fov_index {
                    self.fov[iu] = f.min(3) as u8;
                }
                d.activity
            }
        };
        self.activity[iu] = activity;
        self.stats[iu].iterations[activity as usize] += 1;
        if activity == Activity::Idle {
            return;
        }
        self.energy[iu] -= self.p.cost;
        self.stats[iu].energy_spent_units += self.p.cost;
        match activity {
            Activity::Detect => self.detect(i),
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

    fn retire(&mut self, i: u32, status: Status) {
        let iu = i as usize;
        self.status[iu] = status;
        let p = self.pos[iu];
        if p != self.lander {
            self.occupancy.remove(p);
        }
        self.grid.remove(i);
    }

    /// Moves `i` toward `goal` by at most `max_move`, stopping short of full voxels.
    /// Returns true on reaching `goal`.
    fn move_toward(&mut self, i: u32, goal: [u16; 3]) -> bool {
        let iu = i as usize;
        let from = self.pos[iu];
        if from == goal {
            return true;
        }
        let d = [0, 1, 2].map(|k| f64::from(goal[k]) - f64::from(from[k]));
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let scale = (self.p.max_move / len).min(1.0);
        let step = step_vector(d, scale, self.p.max_move);
        self.try_move(i, from, step).is_some_and(|to| to == goal)
    }

    /// Tries the full step, then shorter ones along it, into a voxel with room.
    fn try_move(&mut self, i: u32, from: [u16; 3], step: [i32; 3]) -> Option<[u16; 3]> {
        let iu = i as usize;
        let max = i32::from(self.p.size) - 1;
        let longest = step.iter().map(|s| s.abs()).max().unwrap_or(0);
        if longest == 0 {
            return None;
        }
        for k in (1..=longest).rev() {
            let to = [0, 1, 2].map(|a| {
                let s = step[a] * k / longest;
                (i32::from(from[a]) + s).clamp(0, max) as u16
            });
            if to == from {
                continue;
            }
            if to == self.lander || self.occupancy.get(to) < self.p.max_per_voxel {
                if from != self.lander {
                    self.occupancy.remove(from);
                }
                if to != self.lander {
                    self.occupancy.add(to);
                }
                self.pos[iu] = to;
                self.grid.place(i, to);
                return Some(to);
            }
        }
        None
    }

    /// Samples `i`'s detection sensor: every not-yet-evaluated rock in the k x k patch is
    /// classified (valued with probability PODS; see `detection.false_positives`).
    fn sample_view(&mut self, i: u32) {
        let iu = i as usize;
        let [x, y, _] = self.pos[iu];
        let fov = self.fov[iu] as usize;
        let half = [0i32, 1, 2, 3][fov];
        let size = i32::from(self.p.size);
        let pods = self.p.pods_u32[fov];
        self.view.clear();
        self.view_cells.clear();
        for yy in i32::from(y) - half..=i32::from(y) + half {
            for xx in i32::from(x) - half..=i32::from(x) + half {
                if xx < 0 || yy < 0 || xx >= size || yy >= size {
                    self.view.push(0.0);
                    continue;
                }
                let cell = (xx + yy * size) as u32;
                let flags = self.world.rocks[cell as usize];
                let seen_valued = flags & EVALUATED == 0 && {
                    let draw = u64::from(self.rngs[iu].next_u32());
                    if flags & VALUED != 0 {
                        draw < pods
                    } else {
                        self.p.false_positives && draw >= pods
                    }
                };
                self.view.push(if seen_valued { 1.0 } else { 0.0 });
                if seen_valued {
                    self.view_cells.push(cell);
                }
            }
        }
        self.view_of = i;
    }

    fn detect(&mut self, i: u32) {
        if self.view_of != i {
            self.sample_view(i);
        }
        let cells = std::mem::take(&mut self.view_cells);
        for &cell in &cells {
            if self.learn_target(i, cell, i, false) {
                self.stats[i as usize].rocks_detected += 1;
            }
        }
        self.view_cells = cells;
    }

    /// Adds a target to `i`'s memory (see [`TargetMemory::learn`]).
    fn learn_target(&mut self, i: u32, cell: u32, detector: u32, shared: bool) -> bool {
        let size = u32::from(self.p.size);
        let t = Target {
            cell,
            x: (cell % size) as i32,
            y: (cell / size) as i32,
            detector,
            shared,
        };
        let [px, py, _] = self.pos[i as usize];
        self.targets.learn(i, t, i32::from(px), i32::from(py))
    }

    fn cell_voxel(&self, cell: u32) -> [u16; 3] {
        let size = u32::from(self.p.size);
        [(cell % size) as u16, (cell / size) as u16, 0]
    }

    fn evaluate(&mut self, i: u32) {
        let iu = i as usize;
        let [px, py, _] = self.pos[iu];
        let Some(k) = self.targets.nearest(i, i32::from(px), i32::from(py)) else {
            return;
        };
        let target = self.targets.get(i, k);
        if !self.move_toward(i, self.cell_voxel(target.cell)) {
            return;
        }
        self.targets.remove(i, k);
        let flags = self.world.rocks[target.cell as usize];
        if flags & EVALUATED != 0 {
            // Someone else evaluated it first; the contact sensor tells.
            return;
        }
        if flags & VALUED == 0 {
            self.last_eval[iu] = 0.0;
            self.stats[iu].rocks_rejected += 1;
            return;
        }
        self.world.rocks[target.cell as usize] |= EVALUATED;
        self.last_eval[iu] = 1.0;
        self.stats[iu].rocks_evaluated += 1;
        if self.p.credit == CreditMode::Evaluator {
            self.add_credit(i, 1.0);
        }
        if self.pending[iu].len() >= self.p.mem_evals {
            self.pending[iu].remove(0);
            self.evaluations_lost += 1;
        }
        self.pending[iu].push(Pending {
            cell: target.cell,
            detector: target.detector,
            evaluator: i,
            relays: Vec::new(),
            forwarded: false,
        });
        if let Some(e) = self.event(EventKind::Evaluation, i) {
            e.cell = target.cell;
            e.value = 1;
            e.detector = target.detector;
            e.evaluator = i;
        }
    }

    fn add_credit(&mut self, i: u32, amount: f64) {
        self.stats[i as usize].credit += amount;
        self.credit_since_recharge[i as usize] += amount;
    }

    fn explore(&mut self, i: u32) {
        let iu = i as usize;
        if self.p.heading_change > 0.0 && self.rngs[iu].random_bool(self.p.heading_change) {
            self.heading[iu] = random_heading(&mut self.rngs[iu]);
        }
        let from = self.pos[iu];
        let max = f64::from(self.p.size) - 1.0;
        let h = self.heading[iu];
        let mut step = step_vector(h, self.p.max_move, self.p.max_move);
        // Reflect at the walls: flip the heading component and the overshoot.
        for a in 0..3 {
            let to = f64::from(from[a]) + f64::from(step[a]);
            if to < 0.0 || to > max {
                self.heading[iu][a] = -self.heading[iu][a];
                step[a] = -step[a];
            }
        }
        self.try_move(i, from, step);
    }

    fn fly_home(&mut self, i: u32) {
        let iu = i as usize;
        if !self.move_toward(i, self.lander) {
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

    /// Hands all of `i`'s evaluation data to the lander.
    fn deliver(&mut self, i: u32) {
        let items = std::mem::take(&mut self.pending[i as usize]);
        for item in items {
            let flags = &mut self.world.rocks[item.cell as usize];
            if *flags & DELIVERED != 0 {
                continue;
            }
            *flags |= DELIVERED;
            self.rrvg += 1;
            self.stats[i as usize].rocks_delivered += 1;
            match self.p.credit {
                CreditMode::Chain => {
                    for a in [item.detector, item.evaluator, i] {
                        self.add_credit(a, 1.0 / 3.0);
                    }
                }
                CreditMode::Group => {
                    for a in 0..self.pos.len() as u32 {
                        self.add_credit(a, 1.0);
                    }
                }
                CreditMode::Evaluator => {}
            }
            if self.record_events {
                let energy_units = self.energy[i as usize];
                self.events.push(Event {
                    iteration: self.iteration,
                    kind: EventKind::Delivery,
                    agent: i,
                    cell: item.cell,
                    value: 1,
                    detector: item.detector,
                    evaluator: item.evaluator,
                    relays: item.relays,
                    energy_units,
                    energy_reward_units: 0.0,
                });
            }
        }
    }

    fn communicate(&mut self, i: u32) {
        let iu = i as usize;
        let here = self.pos[iu];
        if dist2(here, self.lander) <= self.p.range2 {
            self.deliver(i);
        }
        let has_targets = self.targets.has_unshared(i);
        let has_data = self.pending[iu].iter().any(|d| !d.forwarded);
        if !has_targets && !has_data {
            return;
        }
        let mut neighbours = std::mem::take(&mut self.scratch);
        neighbours.clear();
        let status = &self.status;
        self.grid
            .for_each_within(here, self.p.range, &self.pos, i, |a| {
                if matches!(status[a as usize], Status::Active | Status::Returning) {
                    neighbours.push(a);
                }
            });
        if !neighbours.is_empty() {
            if has_data {
                let sent: Vec<Pending> = self.pending[iu]
                    .iter()
                    .filter(|d| !d.forwarded)
                    .cloned()
                    .collect();
                for d in &mut self.pending[iu] {
                    d.forwarded = true;
                }
                for &j in &neighbours {
                    for item in &sent {
                        self.receive_data(i, j, item);
                    }
                }
            }
            if has_targets {
                let mut sent = std::mem::take(&mut self.sent_targets);
                self.targets.take_unshared(i, &mut sent);
                let shared = !self.p.relay_targets;
                let bbox = TargetMemory::bbox(&sent);
                for &j in &neighbours {
                    let [px, py, _] = self.pos[j as usize];
                    self.targets
                        .learn_all(j, &sent, bbox, shared, i32::from(px), i32::from(py));
                }
                self.sent_targets = sent;
            }
        }
        self.scratch = neighbours;
    }

    fn receive_data(&mut self, from: u32, j: u32, item: &Pending) {
        let ju = j as usize;
        // Evaluation data also tells the receiver the rock is taken.
        if let Some(k) = self.targets.position(j, item.cell) {
            self.targets.remove(j, k);
        }
        let mem = &mut self.pending[ju];
        if mem.iter().any(|d| d.cell == item.cell) || mem.len() >= self.p.mem_evals {
            return;
        }
        let mut relays = item.relays.clone();
        if from != item.evaluator {
            relays.push(from);
        }
        mem.push(Pending {
            cell: item.cell,
            detector: item.detector,
            evaluator: item.evaluator,
            relays,
            forwarded: false,
        });
    }

    /// Runs until `iterations` have been simulated.
    pub fn run(&mut self, controller: &mut impl Controller, iterations: u32) {
        while self.iteration < iterations {
            self.step(controller);
        }
    }
}

fn random_heading(rng: &mut SimRng) -> [f64; 3] {
    loop {
        let v = [0; 3].map(|_: u8| rng.random::<f64>() * 2.0 - 1.0);
        let n2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        if n2 > 1e-6 && n2 <= 1.0 {
            let n = n2.sqrt();
            return v.map(|c| c / n);
        }
    }
}

/// Integer step along `d * scale`, rounded, shortened to truncation if rounding exceeds
/// the maximum Euclidean length.
fn step_vector(d: [f64; 3], scale: f64, max_len: f64) -> [i32; 3] {
    let rounded = d.map(|c| (c * scale).round() as i32);
    let len2 = |s: [i32; 3]| f64::from(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    if len2(rounded) <= max_len * max_len + 1e-9 {
        rounded
    } else {
        d.map(|c| (c * scale).trunc() as i32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn activities_index_the_schema_counts() {
        use redrock_schemas::roles::activity;
        // AgentStats::iterations is read by `redrock_schemas::roles` in this order.
        assert_eq!(Activity::Detect as usize, activity::DETECT);
        assert_eq!(Activity::Evaluate as usize, activity::EVALUATE);
        assert_eq!(Activity::Move as usize, activity::MOVE);
        assert_eq!(Activity::Communicate as usize, activity::COMMUNICATE);
        assert_eq!(Activity::Recharge as usize, activity::RECHARGE);
        assert_eq!(Activity::Idle as usize, activity::IDLE);
    }
    use crate::heuristic::Heuristic;

    fn heuristic_sim(cfg: &Config, group: &str, seed: u64) -> (Simulation, Heuristic) {
        let g = crate::groups::group_type(group).unwrap();
        let sim = Simulation::new(cfg, 5, seed, 0, 0, cfg.heuristic.fov_voxels);
        let h = Heuristic::new(&cfg.heuristic, &g.assign(cfg.agents.explorers));
        (sim, h)
    }

    #[test]
    fn energy_ledger_adds_up() {
        for mode in ["chain", "evaluator", "group"] {
            let mut cfg = Config::default();
            cfg.set(&format!("credit.mode={mode}")).unwrap();
            let (mut sim, mut h) = heuristic_sim(&cfg, "Q", 3);
            sim.run(&mut h, 2500);
            let mut received = 0.0;
            for (k, s) in sim.stats().iter().enumerate() {
                let active: u32 = s.iterations[..5].iter().sum();
                // Every non-idle iteration costs exactly the action cost.
                assert!((s.energy_spent_units - f64::from(active) * 0.5).abs() < 1e-9);
                let expect = 1000.0 - s.energy_spent_units + s.energy_received_units;
                assert!(
                    (sim.energies()[k] - expect).abs() < 1e-6,
                    "{mode} agent {k}"
                );
                assert_eq!(s.iterations.iter().sum::<u32>(), 2500);
                received += s.energy_received_units;
            }
            assert!((received - sim.lander_energy_given()).abs() < 1e-6);
            assert!(sim.lander_energy_given() <= 100_000.0 + 1e-9);
        }
    }

    #[test]
    fn credit_modes_distribute_as_defined() {
        let total = |mode: &str| {
            let mut cfg = Config::default();
            cfg.set(&format!("credit.mode={mode}")).unwrap();
            let (mut sim, mut h) = heuristic_sim(&cfg, "Q", 11);
            sim.run(&mut h, 1500);
            let credit: f64 = sim.stats().iter().map(|s| s.credit).sum();
            let evaluated: u32 = sim.stats().iter().map(|s| s.rocks_evaluated).sum();
            (credit, sim.rrvg(), evaluated)
        };
        let (c, rrvg, _) = total("chain");
        assert!(rrvg > 0);
        assert!(
            (c - f64::from(rrvg)).abs() < 1e-6,
            "chain: credit {c} = rrvg {rrvg}"
        );
        let (c, _, evaluated) = total("evaluator");
        assert!((c - f64::from(evaluated)).abs() < 1e-9);
        let (c, rrvg, _) = total("group");
        assert!((c - 100.0 * f64::from(rrvg)).abs() < 1e-6);
    }

    #[test]
    fn delivery_by_relay_and_directly() {
        let mut cfg = Config::default();
        cfg.agents.explorers = 3;
        let mut sim = Simulation::new(&cfg, 0, 1, 0, 0, 9);
        sim.set_record_events(true);
        // Agent 0 far from the lander with data; agent 1 between; agent 2 idle far away.
        let place = |sim: &mut Simulation, i: u32, p: [u16; 3]| {
            let old = sim.pos[i as usize];
            sim.occupancy.remove(old);
            sim.occupancy.add(p);
            sim.pos[i as usize] = p;
            sim.grid.place(i, p);
        };
        place(&mut sim, 0, [199, 199, 100]);
        place(&mut sim, 1, [150, 150, 50]);
        place(&mut sim, 2, [0, 0, 199]);
        let cell = 7 + 3 * 200;
        sim.world.rocks[cell as usize] = VALUED | EVALUATED;
        sim.pending[0].push(Pending {
            cell,
            detector: 2,
            evaluator: 0,
            relays: Vec::new(),
            forwarded: false,
        });
        sim.communicate(0);
        assert_eq!(sim.rrvg(), 0, "lander out of range of agent 0");
        assert_eq!(
            sim.pending[1].len(),
            1,
            "agent 1 in range received the data"
        );
        assert!(sim.pending[2].is_empty(), "agent 2 out of range");
        sim.communicate(1);
        assert_eq!(sim.rrvg(), 1, "agent 1 is within 100 of the lander");
        let deliveries: Vec<_> = sim
            .drain_events()
            .filter(|e| e.kind == EventKind::Delivery)
            .collect();
        assert_eq!(deliveries.len(), 1);
        assert_eq!(
            (
                deliveries[0].agent,
                deliveries[0].evaluator,
                deliveries[0].detector
            ),
            (1, 0, 2)
        );
        assert!(deliveries[0].relays.is_empty());
        // Chain credit: detector 2, evaluator 0, deliverer 1 each a third.
        for a in 0..3 {
            assert!((sim.stats()[a].credit - 1.0 / 3.0).abs() < 1e-12);
        }
        // Delivering again (agent 0 later reaching the lander) adds nothing.
        place(&mut sim, 0, [100, 100, 50]);
        sim.communicate(0);
        assert_eq!(sim.rrvg(), 1);
    }

    #[test]
    fn voxel_capacity_is_respected() {
        let mut cfg = Config::default();
        cfg.world.size_voxels = 8;
        cfg.world.valued_rocks = 10;
        cfg.world.lander_voxels = [4, 4, 0];
        cfg.agents.explorers = 400;
        let (mut sim, mut h) = heuristic_sim(&cfg, "H", 2);
        for _ in 0..200 {
            sim.step(&mut h);
            let mut counts = std::collections::HashMap::new();
            for (k, p) in sim.positions().iter().enumerate() {
                if *p != sim.lander()
                    && matches!(sim.statuses()[k], Status::Active | Status::Returning)
                {
                    *counts.entry(*p).or_insert(0) += 1;
                }
            }
            assert!(counts.values().all(|&c| c <= 4));
        }
    }

    #[test]
    fn step_vectors_stay_within_max_move() {
        for d in [
            [1.0, 1.0, 1.0],
            [3.0, 0.2, 0.1],
            [-0.5, 0.7, -0.5],
            [0.0, 0.0, 1.0],
        ] {
            let n = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            let s = step_vector(d, 3.0 / n.sqrt(), 3.0);
            let len2 = s.iter().map(|c| c * c).sum::<i32>();
            assert!(len2 <= 9 && len2 > 0, "{d:?} -> {s:?}");
        }
    }
}
