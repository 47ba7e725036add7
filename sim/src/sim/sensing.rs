//! The detection sensor (section 7.2, Table 2) and the target memory it feeds.

use rand::Rng;

use super::Simulation;
use crate::memory::Target;
use crate::world::{EVALUATED, VALUED};

impl Simulation {
    /// Samples `i`'s detection sensor: every not-yet-evaluated rock in the k x k patch is
    /// classified (valued with probability PODS; see `detection.false_positives`).
    pub(super) fn sample_view(&mut self, i: u32) {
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

    /// The rocks `i`'s sensor classifies as valued this iteration (sampling it if the
    /// controller did not), in row-major scan order.
    pub(super) fn scan(&mut self, i: u32) -> Vec<u32> {
        if self.view_of != i {
            self.sample_view(i);
        }
        std::mem::take(&mut self.view_cells)
    }

    /// Adds a target to `i`'s memory (see [`crate::memory::TargetMemory::learn`]).
    pub(super) fn learn_target(&mut self, i: u32, cell: u32, detector: u32, shared: bool) -> bool {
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

    /// The voxel of a base cell's rock.
    pub(super) fn cell_voxel(&self, cell: u32) -> [u16; 3] {
        let size = u32::from(self.p.size);
        [(cell % size) as u16, (cell / size) as u16, 0]
    }
}
