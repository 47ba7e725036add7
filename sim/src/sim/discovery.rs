//! The red rock discovery algorithm of section 8.2, in the two readings of
//! `model.discovery`. Everything the readings disagree on is in this module:
//!
//! - `algorithm` (default): at the top of every active iteration an explorer holding
//!   evaluation data it has not communicated sends it (to the lander if in range, else to
//!   the explorers in range), beside whatever it does next; and a detect that classifies a
//!   rock as valued commits the detector to fly to the closest such rock and evaluate it,
//!   in forced iterations that count as evaluate time.
//! - `activities`: detection, evaluation and communication are independent one-iteration
//!   activities; evaluation data goes out only on a chosen Communicate.
//!
//! The chosen Evaluate (fly to the nearest known target, evaluate it on arrival) and the
//! contact evaluation itself are the same in both.

use super::{EventKind, NO_COMMIT, Pending, Simulation};
use crate::world::{EVALUATED, VALUED};
use redrock_schemas::config::{CreditMode, Discovery};

impl Simulation {
    /// What happens before the iteration's activity: under `algorithm`, the automatic send
    /// of evaluation data not yet communicated (one use of the communication actuator).
    pub(super) fn before_action(&mut self, i: u32) {
        if self.p.discovery != Discovery::Algorithm || !self.has_unsent_data(i) {
            return;
        }
        self.spend(i);
        self.stats[i as usize].auto_communications += 1;
        if self.lander_in_range(i) {
            self.deliver(i);
        } else {
            self.relay_data(i);
        }
    }

    /// Detect (MO0): the rocks seen as valued become known targets; under `algorithm` the
    /// closest of them (in the base plane, ties to the first in scan order) is instead the
    /// rock the detector now flies to and evaluates.
    pub(super) fn detect(&mut self, i: u32) {
        let mut seen = std::mem::take(&mut self.view_targets);
        self.scan(i, &mut seen);
        let [px, py, _] = self.pos[i as usize];
        let (px, py) = (i32::from(px), i32::from(py));
        let closest = if self.p.discovery == Discovery::Algorithm {
            // min_by_key keeps the first of equal keys: scan order breaks ties.
            seen.iter()
                .min_by_key(|t| (t.x - px).pow(2) + (t.y - py).pow(2))
                .map(|t| t.cell)
        } else {
            None
        };
        // Which of the seen rocks were unknown before, to record those that become known
        // (only when events are recorded: the hot path stays as it is).
        let unknown: Vec<u32> = if self.record_events {
            seen.iter()
                .filter(|t| Some(t.cell) != closest && !self.targets.contains(i, t.cell))
                .map(|t| t.cell)
                .collect()
        } else {
            Vec::new()
        };
        let new_targets = seen.iter().filter(|t| Some(t.cell) != closest).copied();
        let added = self.targets.learn_each(i, new_targets, px, py);
        self.stats[i as usize].rocks_detected += added as u32;
        for cell in unknown {
            if self.targets.contains(i, cell) {
                self.detection_event(i, cell);
            }
        }
        if let Some(cell) = closest {
            self.commit_to(i, cell);
        }
        self.view_targets = seen;
    }

    /// Records that `i`'s detect made `cell` a target of its own, when the rock has value
    /// (false positives, three in four detections at the defaults, are left out: what the
    /// analysis times is the way of a valued rock from detection to delivery).
    fn detection_event(&mut self, i: u32, cell: u32) {
        if !self.record_events || self.world.flags(cell) & VALUED == 0 {
            return;
        }
        if let Some(e) = self.event(EventKind::Detection, i) {
            e.cell = cell;
            e.value = 1;
            e.detector = i;
            e.evaluator = i;
        }
    }

    /// Commits `i` to evaluate `cell`. A rock it already knew keeps the detector it came with
    /// (and leaves the target memory); a new one is `i`'s own detection.
    fn commit_to(&mut self, i: u32, cell: u32) {
        let iu = i as usize;
        let detector = match self.targets.position(i, cell) {
            Some(k) => {
                let t = self.targets.get(i, k);
                self.targets.remove(i, k);
                t.detector
            }
            None => {
                self.stats[iu].rocks_detected += 1;
                self.detection_event(i, cell);
                i
            }
        };
        self.commit_cell[iu] = cell;
        self.commit_detector[iu] = detector;
    }

    /// A committed explorer leaves for the lander: the rock stays a known target (to be
    /// broadcast if `i` detected it).
    pub(super) fn abandon_commitment(&mut self, i: u32) {
        let iu = i as usize;
        let cell = std::mem::replace(&mut self.commit_cell[iu], NO_COMMIT);
        if cell != NO_COMMIT {
            let detector = self.commit_detector[iu];
            let shared = detector != i && !self.p.relay_targets;
            self.learn_target(i, cell, detector, shared);
        }
    }

    /// A forced iteration of a committed detector: fly to the rock, evaluate it on arrival.
    pub(super) fn committed_flight(&mut self, i: u32) {
        let iu = i as usize;
        let cell = self.commit_cell[iu];
        if self.fly_to(i, self.cell_voxel(cell)) {
            self.commit_cell[iu] = NO_COMMIT;
            self.contact_evaluate(i, cell, self.commit_detector[iu]);
        }
    }

    /// The chosen Evaluate (MO1): fly up to `max_move` toward the nearest known target and
    /// evaluate it on arrival. With no known target the iteration has no effect.
    pub(super) fn evaluate(&mut self, i: u32) {
        let [px, py, _] = self.pos[i as usize];
        let Some(k) = self.targets.nearest(i, i32::from(px), i32::from(py)) else {
            return;
        };
        let target = self.targets.get(i, k);
        if !self.fly_to(i, self.cell_voxel(target.cell)) {
            return;
        }
        self.targets.remove(i, k);
        self.contact_evaluate(i, target.cell, target.detector);
    }

    /// The contact sensor at `cell` reveals the rock's true value (section 6.2). A valued
    /// rock not evaluated before becomes evaluated for everyone and its data is kept for
    /// delivery; an unvalued one is a false positive; a rock evaluated first by someone else
    /// is left alone.
    fn contact_evaluate(&mut self, i: u32, cell: u32, detector: u32) {
        let iu = i as usize;
        let flags = self.world.flags(cell);
        if flags & EVALUATED != 0 {
            return;
        }
        if flags & VALUED == 0 {
            self.last_eval[iu] = 0.0;
            self.stats[iu].rocks_rejected += 1;
            return;
        }
        self.world.insert_flags(cell, EVALUATED);
        self.exhaustion.evaluated(self.iteration);
        self.last_eval[iu] = 1.0;
        self.stats[iu].rocks_evaluated += 1;
        if self.p.credit == CreditMode::Evaluator {
            self.add_credit(i, 1.0);
        }
        let item = Pending {
            cell,
            detector,
            evaluator: i,
            relays: smallvec::SmallVec::new(),
            forwarded: false,
        };
        self.store_pending(i, item, true);
        if let Some(e) = self.event(EventKind::Evaluation, i) {
            e.cell = cell;
            e.value = 1;
            e.detector = detector;
            e.evaluator = i;
        }
    }
}
