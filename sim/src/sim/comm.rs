//! Communication (Table 6: broadcast within 100 voxels): delivery of evaluation data to the
//! lander, relays through the explorers in range (section 8.2), and target broadcasts.

use super::{EventKind, Pending, Simulation, Status, dist2};
use crate::memory::TargetMemory;
use crate::world::DELIVERED;
use redrock_schemas::config::CreditMode;

impl Simulation {
    /// Whether the lander is within communication range of `i`.
    pub(super) fn lander_in_range(&self, i: u32) -> bool {
        dist2(self.pos[i as usize], self.lander) <= self.p.range2
    }

    /// Hands all of `i`'s evaluation data to the lander.
    pub(super) fn deliver(&mut self, i: u32) {
        if self.pending[i as usize].is_empty() {
            return;
        }
        let spare = std::mem::take(&mut self.spare_pending);
        let mut items = std::mem::replace(&mut self.pending[i as usize], spare);
        self.pending_unsent[i as usize] = 0;
        self.pending_filter.rebuild(i, &[]);
        for item in items.drain(..) {
            if self.world.flags(item.cell) & DELIVERED != 0 {
                continue;
            }
            self.world.insert_flags(item.cell, DELIVERED);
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
                self.events.push(super::Event {
                    iteration: self.iteration,
                    kind: EventKind::Delivery,
                    agent: i,
                    cell: item.cell,
                    value: 1,
                    detector: item.detector,
                    evaluator: item.evaluator,
                    relays: item.relays.to_vec(),
                    energy_units,
                    energy_reward_units: 0.0,
                });
            }
        }
        self.spare_pending = items;
        #[cfg(test)]
        self.assert_pending_in_step(i);
    }

    /// Whether `i` carries evaluation data it has not passed on yet.
    pub(super) fn has_unsent_data(&self, i: u32) -> bool {
        let unsent = self.pending_unsent[i as usize] > 0;
        #[cfg(test)]
        assert_eq!(
            unsent,
            self.pending[i as usize].iter().any(|d| !d.forwarded),
            "pending_unsent out of step with pending"
        );
        unsent
    }

    /// The active explorers within range of `i`, into `self.scratch`'s buffer (returned).
    fn neighbours(&mut self, i: u32) -> Vec<u32> {
        let mut neighbours = std::mem::take(&mut self.scratch);
        neighbours.clear();
        let status = &self.status;
        let here = self.pos[i as usize];
        self.grid
            .for_each_within(here, self.p.range, &self.pos, i, |a| {
                if matches!(status[a as usize], Status::Active | Status::Returning) {
                    neighbours.push(a);
                }
            });
        neighbours
    }

    /// Sends `i`'s evaluation data not yet passed on to `neighbours`, and marks it passed on.
    fn send_data(&mut self, i: u32, neighbours: &[u32]) {
        let iu = i as usize;
        let mut sent = std::mem::take(&mut self.sent_data);
        sent.clear();
        sent.extend(self.pending[iu].iter().filter(|d| !d.forwarded).cloned());
        for d in &mut self.pending[iu] {
            d.forwarded = true;
        }
        self.pending_unsent[iu] = 0;
        #[cfg(test)]
        self.assert_pending_in_step(i);
        for &j in neighbours {
            for item in &sent {
                self.receive_data(i, j, item);
            }
        }
        self.sent_data = sent;
    }

    /// Relays `i`'s unsent evaluation data to the explorers in range (nothing is marked
    /// sent when nobody is in range).
    pub(super) fn relay_data(&mut self, i: u32) {
        let neighbours = self.neighbours(i);
        if !neighbours.is_empty() {
            self.send_data(i, &neighbours);
        }
        self.scratch = neighbours;
    }

    /// The chosen Communicate action (MO3): delivery if the lander is in range, then a
    /// broadcast of evaluation data and own targets not yet sent.
    pub(super) fn communicate(&mut self, i: u32) {
        if self.lander_in_range(i) {
            self.deliver(i);
        }
        let has_targets = self.targets.has_unshared(i);
        let has_data = self.has_unsent_data(i);
        if !has_targets && !has_data {
            return;
        }
        let neighbours = self.neighbours(i);
        if !neighbours.is_empty() {
            if has_data {
                self.send_data(i, &neighbours);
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

    pub(super) fn receive_data(&mut self, from: u32, j: u32, item: &Pending) {
        let ju = j as usize;
        // Evaluation data also tells the receiver the rock is taken. (The vectorized
        // `contains` first: most receivers do not hold the rock as a target.)
        if self.targets.contains(j, item.cell)
            && let Some(k) = self.targets.position(j, item.cell)
        {
            self.targets.remove(j, k);
        }
        if self.commit_cell[ju] == item.cell {
            self.commit_cell[ju] = super::NO_COMMIT;
        }
        if self.holds_pending(j, item.cell) {
            return;
        }
        if self.pending[ju].len() >= self.p.mem_evals {
            // A full receiver drops the new item (as `store_pending` would), before its
            // relay chain is copied.
            self.evaluations_lost += 1;
            return;
        }
        let mut relays = item.relays.clone();
        if from != item.evaluator {
            relays.push(from);
        }
        let received = Pending {
            cell: item.cell,
            detector: item.detector,
            evaluator: item.evaluator,
            relays,
            forwarded: false,
        };
        self.store_pending(j, received, false);
    }

    /// Keeps `item` in `j`'s bounded evaluation memory. When it is full, an evaluator
    /// (`own`) drops its oldest item to keep the new one, and a receiver drops the new one.
    /// Either drop is counted in `evaluations_lost` (a dropped copy may still be held by
    /// others: the count measures memory pressure, not value lost for certain).
    pub(super) fn store_pending(&mut self, j: u32, item: Pending, own: bool) {
        let cap = self.p.mem_evals;
        let base = j as usize * cap;
        let mem = &mut self.pending[j as usize];
        if mem.len() >= cap {
            self.evaluations_lost += 1;
            if !own {
                return;
            }
            let oldest = mem.remove(0);
            self.pending_unsent[j as usize] -= u32::from(!oldest.forwarded);
            self.pending_cells.copy_within(base + 1..base + cap, base);
            self.pending_cells[base + mem.len()] = item.cell;
            self.pending_filter
                .rebuild(j, &self.pending_cells[base..=base + mem.len()]);
        } else {
            self.pending_cells[base + mem.len()] = item.cell;
            self.pending_filter.insert(j, item.cell);
        }
        self.pending_unsent[j as usize] += u32::from(!item.forwarded);
        mem.push(item);
        #[cfg(test)]
        self.assert_pending_in_step(j);
    }

    /// The flat cells and the unsent count of `j` against its items (unit-test builds).
    #[cfg(test)]
    pub(super) fn assert_pending_in_step(&self, j: u32) {
        let items = &self.pending[j as usize];
        let cells: Vec<u32> = items.iter().map(|d| d.cell).collect();
        let base = j as usize * self.p.mem_evals;
        assert_eq!(
            self.pending_cells[base..base + items.len()],
            cells[..],
            "pending_cells of {j}"
        );
        assert!(
            cells.iter().all(|&c| self.pending_filter.may_contain(j, c)),
            "pending_filter of {j} misses a held cell"
        );
        let unsent = items.iter().filter(|d| !d.forwarded).count();
        assert_eq!(
            self.pending_unsent[j as usize] as usize, unsent,
            "unsent of {j}"
        );
    }

    /// Whether `j` holds evaluation data of `cell` (branch-free, so the scan vectorizes).
    #[allow(
        clippy::needless_bitwise_bool,
        reason = "branch-free so the scan vectorizes"
    )]
    pub(super) fn holds_pending(&self, j: u32, cell: u32) -> bool {
        let len = self.pending[j as usize].len();
        let cells = &self.pending_cells[j as usize * self.p.mem_evals..][..len];
        let held = self.pending_filter.may_contain(j, cell)
            && cells.iter().fold(false, |acc, &c| acc | (c == cell));
        #[cfg(test)]
        assert_eq!(
            held,
            self.pending[j as usize].iter().any(|d| d.cell == cell),
            "pending_cells out of step with pending"
        );
        held
    }
}
