//! Bounded target memory of all explorers, flat struct-of-arrays so the two scans of the
//! hot path (is this rock known? which known rock is farthest?) vectorize.

/// Known targets of every agent: up to `capacity` per agent.
#[derive(Debug, Clone)]
pub struct TargetMemory {
    capacity: usize,
    len: Vec<u32>,
    cell: Vec<u32>,
    x: Vec<i32>,
    y: Vec<i32>,
    detector: Vec<u32>,
    shared: Vec<bool>,
    /// Cached plane distance to the farthest target, as seen from `far_at`; lets a full
    /// memory reject a target farther than all it holds without scanning (most broadcast
    /// targets are: they come from anywhere within the communication range).
    far_dist: Vec<f32>,
    far_at: Vec<[i32; 2]>,
    far_valid: Vec<bool>,
}

/// One known target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Target {
    /// Base cell `x + y * size`.
    pub cell: u32,
    /// Base x.
    pub x: i32,
    /// Base y.
    pub y: i32,
    /// Agent whose detection made it a target.
    pub detector: u32,
    /// Already broadcast (or not to be broadcast).
    pub shared: bool,
}

impl TargetMemory {
    /// Empty memory for `agents` agents of `capacity` targets each.
    #[must_use]
    pub fn new(agents: usize, capacity: usize) -> Self {
        let total = agents * capacity;
        Self {
            capacity,
            len: vec![0; agents],
            cell: vec![0; total],
            x: vec![0; total],
            y: vec![0; total],
            detector: vec![0; total],
            shared: vec![false; total],
            far_dist: vec![0.0; agents],
            far_at: vec![[0, 0]; agents],
            far_valid: vec![false; agents],
        }
    }

    fn range(&self, agent: u32) -> std::ops::Range<usize> {
        let start = agent as usize * self.capacity;
        start..start + self.len[agent as usize] as usize
    }

    /// Number of targets `agent` knows.
    #[must_use]
    pub fn len(&self, agent: u32) -> usize {
        self.len[agent as usize] as usize
    }

    /// True if `agent` knows no target.
    #[must_use]
    pub fn is_empty(&self, agent: u32) -> bool {
        self.len[agent as usize] == 0
    }

    /// Target `k` of `agent`.
    #[must_use]
    pub fn get(&self, agent: u32, k: usize) -> Target {
        let i = agent as usize * self.capacity + k;
        Target {
            cell: self.cell[i],
            x: self.x[i],
            y: self.y[i],
            detector: self.detector[i],
            shared: self.shared[i],
        }
    }

    fn put(&mut self, i: usize, t: Target) {
        self.cell[i] = t.cell;
        self.x[i] = t.x;
        self.y[i] = t.y;
        self.detector[i] = t.detector;
        self.shared[i] = t.shared;
    }

    /// Whether `agent` knows `cell` (branch-free scan).
    #[must_use]
    #[allow(
        clippy::needless_bitwise_bool,
        reason = "branch-free so the scan vectorizes"
    )]
    pub fn contains(&self, agent: u32, cell: u32) -> bool {
        self.cell[self.range(agent)]
            .iter()
            .fold(false, |acc, &c| acc | (c == cell))
    }

    /// Position of `cell` in `agent`'s memory.
    #[must_use]
    pub fn position(&self, agent: u32, cell: u32) -> Option<usize> {
        self.cell[self.range(agent)].iter().position(|&c| c == cell)
    }

    /// Recomputes the cached farthest distance of a full memory from `(px, py)`.
    fn refresh_far(&mut self, agent: u32, px: i32, py: i32) {
        let a = agent as usize;
        let r = self.range(agent);
        let far = self.x[r.clone()]
            .iter()
            .zip(&self.y[r])
            .map(|(&x, &y)| (x - px) * (x - px) + (y - py) * (y - py))
            .fold(0, i32::max);
        self.far_dist[a] = (far as f32).sqrt();
        self.far_at[a] = [px, py];
        self.far_valid[a] = true;
    }

    /// Adds `t` unless known; when full, the farthest (in the base plane, from `(px, py)`)
    /// of the old targets and the new one is forgotten. Returns true if `t` was added.
    pub fn learn(&mut self, agent: u32, t: Target, px: i32, py: i32) -> bool {
        let a = agent as usize;
        let r = self.range(agent);
        // Altitude adds the same to every distance, so the plane decides. Worlds are at most
        // 4096 voxels wide (config validation), so squared distances fit i32.
        let d2 = |x: i32, y: i32| (x - px) * (x - px) + (y - py) * (y - py);
        let full = r.len() >= self.capacity;
        if full && self.far_valid[a] {
            // Triangle inequality: every known target is within far_dist + moved of here.
            let [fx, fy] = self.far_at[a];
            let moved = (d2(fx, fy) as f32).sqrt();
            let bound = self.far_dist[a] + moved + 1e-3;
            if d2(t.x, t.y) as f32 > bound * bound {
                return false;
            }
        }
        if self.contains(agent, t.cell) {
            return false;
        }
        if !full {
            self.put(r.end, t);
            self.len[a] += 1;
            return true;
        }
        let far = self.x[r.clone()]
            .iter()
            .zip(&self.y[r.clone()])
            .map(|(&x, &y)| d2(x, y))
            .fold(i32::MIN, i32::max);
        if d2(t.x, t.y) >= far {
            self.far_dist[a] = (far as f32).sqrt();
            self.far_at[a] = [px, py];
            self.far_valid[a] = true;
            return false;
        }
        let k = self.x[r.clone()]
            .iter()
            .zip(&self.y[r.clone()])
            .position(|(&x, &y)| d2(x, y) == far)
            .expect("the maximum is in the slice");
        self.put(r.start + k, t);
        self.far_valid[a] = false;
        true
    }

    /// Offers every target of a broadcast to `agent` (at plane position `(px, py)`).
    /// `bbox` = `[min_x, min_y, max_x, max_y]` of the targets: a full memory whose farthest
    /// target is nearer than the whole box rejects the broadcast in O(1), and otherwise the
    /// farthest-target bound is computed once per broadcast, not per target.
    pub fn learn_all(
        &mut self,
        agent: u32,
        targets: &[Target],
        bbox: [i32; 4],
        shared: bool,
        px: i32,
        py: i32,
    ) {
        let a = agent as usize;
        let d2 = |x: i32, y: i32| ((x - px) * (x - px) + (y - py) * (y - py)) as f32;
        if self.len(agent) >= self.capacity && !self.far_valid[a] {
            self.refresh_far(agent, px, py);
        }
        let mut bound2 = f32::INFINITY;
        for (k, t) in targets.iter().enumerate() {
            if !self.far_valid[a] || self.len(agent) < self.capacity {
                bound2 = f32::INFINITY;
            } else if bound2.is_infinite() {
                let [fx, fy] = self.far_at[a];
                let b = self.far_dist[a] + d2(fx, fy).sqrt() + 1e-3;
                bound2 = b * b;
                if k == 0 {
                    // Nearest point of the box to the receiver.
                    let nx = px.clamp(bbox[0], bbox[2]);
                    let ny = py.clamp(bbox[1], bbox[3]);
                    if d2(nx, ny) > bound2 {
                        return;
                    }
                }
            }
            if d2(t.x, t.y) > bound2 {
                continue;
            }
            if self.learn(agent, Target { shared, ..*t }, px, py) {
                // The farthest target changed: recompute the bound.
                bound2 = f32::INFINITY;
            }
        }
    }

    /// `[min_x, min_y, max_x, max_y]` of `targets` (for [`Self::learn_all`]).
    #[must_use]
    pub fn bbox(targets: &[Target]) -> [i32; 4] {
        targets
            .iter()
            .fold([i32::MAX, i32::MAX, i32::MIN, i32::MIN], |b, t| {
                [b[0].min(t.x), b[1].min(t.y), b[2].max(t.x), b[3].max(t.y)]
            })
    }

    /// Index of the target nearest to `(px, py)` in the base plane (ties: lowest index).
    #[must_use]
    pub fn nearest(&self, agent: u32, px: i32, py: i32) -> Option<usize> {
        let r = self.range(agent);
        let d2 = |x: i32, y: i32| (x - px) * (x - px) + (y - py) * (y - py);
        let near = self.x[r.clone()]
            .iter()
            .zip(&self.y[r.clone()])
            .map(|(&x, &y)| d2(x, y))
            .fold(i32::MAX, i32::min);
        self.x[r.clone()]
            .iter()
            .zip(&self.y[r])
            .position(|(&x, &y)| d2(x, y) == near)
    }

    /// Forgets target `k` of `agent` (the last one takes its place).
    pub fn remove(&mut self, agent: u32, k: usize) {
        let r = self.range(agent);
        let last = self.get(agent, r.len() - 1);
        self.put(r.start + k, last);
        self.len[agent as usize] -= 1;
        self.far_valid[agent as usize] = false;
    }

    /// Copies `agent`'s unshared targets into `out` and marks them shared.
    pub fn take_unshared(&mut self, agent: u32, out: &mut Vec<Target>) {
        out.clear();
        for i in self.range(agent) {
            if !self.shared[i] {
                self.shared[i] = true;
                out.push(Target {
                    cell: self.cell[i],
                    x: self.x[i],
                    y: self.y[i],
                    detector: self.detector[i],
                    shared: false,
                });
            }
        }
    }

    /// Whether `agent` has unshared targets.
    #[must_use]
    pub fn has_unshared(&self, agent: u32) -> bool {
        self.shared[self.range(agent)].iter().any(|&s| !s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(cell: u32, x: i32, y: i32) -> Target {
        Target {
            cell,
            x,
            y,
            detector: 0,
            shared: false,
        }
    }

    #[test]
    fn bounded_memory_forgets_the_farthest() {
        let mut m = TargetMemory::new(2, 3);
        assert!(m.learn(1, t(1, 10, 0), 0, 0));
        assert!(m.learn(1, t(2, 20, 0), 0, 0));
        assert!(m.learn(1, t(3, 30, 0), 0, 0));
        assert!(!m.learn(1, t(3, 30, 0), 0, 0), "duplicate");
        assert!(!m.learn(1, t(4, 40, 0), 0, 0), "new one is the farthest");
        assert!(
            !m.learn(1, t(6, 50, 0), 0, 0),
            "rejected by the cached bound"
        );
        assert!(
            !m.learn(1, t(7, 31, 0), 2, 0),
            "bound after moving still rejects 31 > 30 - 2"
        );
        assert!(
            m.learn(1, t(5, 5, 0), 0, 0),
            "replaces the farthest (cell 3)"
        );
        assert!(!m.contains(1, 3));
        assert!(m.contains(1, 5));
        assert_eq!(m.len(1), 3);
        assert!(m.is_empty(0));
        assert_eq!(m.get(1, m.nearest(1, 0, 0).unwrap()).cell, 5);
        let k = m.position(1, 1).unwrap();
        m.remove(1, k);
        assert_eq!(m.len(1), 2);
        assert!(!m.contains(1, 1));
        // A broadcast entirely beyond the (cached) farthest target is rejected whole.
        m.learn(1, t(8, 100, 0), 0, 0);
        assert!(
            !m.learn(1, t(13, 150, 0), 0, 0),
            "caches the farthest (100)"
        );
        let far = [t(9, 110, 0), t(10, 120, 0)];
        m.learn_all(1, &far, TargetMemory::bbox(&far), false, 0, 0);
        assert!(!m.contains(1, 9) && !m.contains(1, 10));
        let mixed = [t(11, 110, 0), t(12, 1, 0)];
        m.learn_all(1, &mixed, TargetMemory::bbox(&mixed), false, 0, 0);
        assert!(m.contains(1, 12) && !m.contains(1, 11));
        let mut out = Vec::new();
        m.take_unshared(1, &mut out);
        assert_eq!(out.len(), 3);
        assert!(!m.has_unshared(1));
    }
}
