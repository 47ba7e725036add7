//! Bounded target memory of all explorers, flat struct-of-arrays so the two scans of the
//! hot path (is this rock known? which known rock is farthest?) vectorize, and the per-agent
//! cell filter that lets "is this rock known?" answer "no" without a scan.

/// A 256-bit membership filter of cells per agent: every cell an agent holds has its bit
/// set (stale bits are allowed), so a clear bit proves the cell is not held and spares the
/// scan of the agent's memory. Relays ask "does this receiver hold this rock?" for every
/// neighbour and item, and for targets the answer is usually no; the filter changes no
/// answer, only how fast a "no" is found.
#[derive(Debug, Clone)]
pub struct CellFilter {
    bits: Vec<[u64; 4]>,
}

impl CellFilter {
    /// Empty filters for `agents` agents.
    #[must_use]
    pub fn new(agents: usize) -> Self {
        Self {
            bits: vec![[0; 4]; agents],
        }
    }

    /// The bit of `cell`: the top 8 bits of a Fibonacci hash (neighbouring cells spread).
    fn bit(cell: u32) -> (usize, u64) {
        let h = cell.wrapping_mul(0x9E37_79B1) >> 24;
        ((h >> 6) as usize, 1 << (h & 63))
    }

    /// Marks `cell` as held by `agent`.
    pub fn insert(&mut self, agent: u32, cell: u32) {
        let (w, b) = Self::bit(cell);
        self.bits[agent as usize][w] |= b;
    }

    /// False only if `agent` holds no `cell`.
    #[must_use]
    pub fn may_contain(&self, agent: u32, cell: u32) -> bool {
        let (w, b) = Self::bit(cell);
        self.bits[agent as usize][w] & b != 0
    }

    /// Sets `agent`'s filter to exactly `cells` (after a removal, to drop stale bits).
    pub fn rebuild(&mut self, agent: u32, cells: &[u32]) {
        let mut bits = [0u64; 4];
        for &c in cells {
            let (w, b) = Self::bit(c);
            bits[w] |= b;
        }
        self.bits[agent as usize] = bits;
    }
}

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
    /// Scratch for [`Self::learn_each`]: squared plane distances of one agent's targets.
    dist2: Vec<i32>,
    /// Which cells each agent may hold (a clear bit: not held).
    filter: CellFilter,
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
            dist2: Vec::with_capacity(capacity),
            filter: CellFilter::new(agents),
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
        #[allow(
            clippy::cast_possible_truncation,
            reason = "agent indices are u32 throughout the simulator"
        )]
        self.filter.insert((i / self.capacity) as u32, t.cell);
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
        self.filter.may_contain(agent, cell)
            && self.cell[self.range(agent)]
                .iter()
                .fold(false, |acc, &c| acc | (c == cell))
    }

    /// Drops the bits of cells `agent` no longer holds.
    fn refilter(&mut self, agent: u32) {
        let r = self.range(agent);
        self.filter.rebuild(agent, &self.cell[r]);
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
        self.refilter(agent);
        self.far_valid[a] = false;
        true
    }

    /// Offers `targets`, in order, to `agent` at plane position `(px, py)`: the same
    /// outcome as [`Self::learn`] on each in turn (same targets kept, in the same slots), in
    /// one pass. The receiver does not move during the pass, so once the memory is full the
    /// squared distances of what it holds are computed once, and an offer is rejected with
    /// one comparison against the farthest; only an accepted offer rescans. Returns how many
    /// were added.
    pub fn learn_each(
        &mut self,
        agent: u32,
        targets: impl IntoIterator<Item = Target>,
        px: i32,
        py: i32,
    ) -> usize {
        let a = agent as usize;
        let start = a * self.capacity;
        let d2 = |x: i32, y: i32| (x - px) * (x - px) + (y - py) * (y - py);
        let mut dist2 = std::mem::take(&mut self.dist2);
        // The farthest squared distance, once the memory is full and `dist2` holds it.
        let mut far: Option<i32> = None;
        let mut added = 0;
        let mut evicted = false;
        for t in targets {
            let len = self.len[a] as usize;
            if len < self.capacity {
                if !self.contains(agent, t.cell) {
                    self.put(start + len, t);
                    self.len[a] += 1;
                    added += 1;
                }
                continue;
            }
            let f = *far.get_or_insert_with(|| {
                dist2.clear();
                dist2.extend(
                    self.x[start..start + len]
                        .iter()
                        .zip(&self.y[start..start + len])
                        .map(|(&x, &y)| d2(x, y)),
                );
                dist2.iter().copied().fold(i32::MIN, i32::max)
            });
            let dt = d2(t.x, t.y);
            // Not nearer than the farthest: `learn` forgets the new one (a known target is
            // at most as far, so it is rejected either way).
            if dt >= f || self.contains(agent, t.cell) {
                continue;
            }
            let k = dist2
                .iter()
                .position(|&d| d == f)
                .expect("the maximum is in the slice");
            self.put(start + k, t);
            evicted = true;
            dist2[k] = dt;
            far = Some(dist2.iter().copied().fold(i32::MIN, i32::max));
            added += 1;
        }
        if let Some(f) = far {
            // What `refresh_far` would compute here.
            self.far_dist[a] = (f.max(0) as f32).sqrt();
            self.far_at[a] = [px, py];
            self.far_valid[a] = true;
        }
        self.dist2 = dist2;
        if evicted {
            self.refilter(agent);
        }
        added
    }

    /// Offers every target of a broadcast to `agent` (at plane position `(px, py)`), as
    /// [`Self::learn_each`] does, marked `shared`. `bbox` = `[min_x, min_y, max_x, max_y]` of
    /// the targets: a full memory whose farthest target is nearer than the whole box rejects
    /// the broadcast in O(1) (most do: they come from anywhere within the communication
    /// range).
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
        if targets.is_empty() {
            return;
        }
        if self.len(agent) >= self.capacity {
            if !self.far_valid[a] {
                self.refresh_far(agent, px, py);
            }
            let d2 = |x: i32, y: i32| ((x - px) * (x - px) + (y - py) * (y - py)) as f32;
            let [fx, fy] = self.far_at[a];
            let bound = self.far_dist[a] + d2(fx, fy).sqrt() + 1e-3;
            // Nearest point of the box to the receiver.
            let nx = px.clamp(bbox[0], bbox[2]);
            let ny = py.clamp(bbox[1], bbox[3]);
            if d2(nx, ny) > bound * bound {
                return;
            }
        }
        self.learn_each(
            agent,
            targets.iter().map(|t| Target { shared, ..*t }),
            px,
            py,
        );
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
        self.refilter(agent);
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

    fn slots(m: &TargetMemory, agent: u32) -> Vec<Target> {
        (0..m.len(agent)).map(|k| m.get(agent, k)).collect()
    }

    /// `contains` (the cell filter, then the scan) answers as a plain scan of the slots
    /// does, for held cells and others, through random learning (one at a time and in
    /// batches, with evictions) and forgetting: a filter that missed a held cell would say
    /// "not held".
    #[test]
    fn contains_agrees_with_a_scan_of_the_slots_through_learning_and_forgetting() {
        use rand::RngExt;
        let mut rng = crate::rng::rng_for(12, 0, 0, 0);
        let (mut held, mut not_held) = (0, 0);
        for case in 0..500 {
            let capacity = rng.random_range(1..=32usize);
            // Small worlds repeat cells (and collide in the filter's 256 bits); large ones do not.
            let side = if case % 2 == 0 { 8 } else { 4096 };
            let mut m = TargetMemory::new(3, capacity);
            for step in 0..200 {
                let agent = rng.random_range(0..3u32);
                let (x, y) = (rng.random_range(0..side), rng.random_range(0..side));
                let (px, py) = (rng.random_range(0..side), rng.random_range(0..side));
                let target = t((x + side * y) as u32, x, y);
                match step % 4 {
                    0 | 1 => {
                        m.learn(agent, target, px, py);
                    }
                    2 => {
                        m.learn_each(agent, [target, t(target.cell ^ 1, x ^ 1, y)], px, py);
                    }
                    _ => {
                        if !m.is_empty(agent) {
                            let k = rng.random_range(0..m.len(agent));
                            m.remove(agent, k);
                        }
                    }
                }
                for a in 0..3 {
                    let cells: Vec<u32> = slots(&m, a).iter().map(|s| s.cell).collect();
                    for &c in &cells {
                        assert!(m.contains(a, c), "case {case}: {c} held by {a}");
                        held += 1;
                    }
                    for _ in 0..4 {
                        let q = rng.random_range(0..(side * side) as u32);
                        assert_eq!(m.contains(a, q), cells.contains(&q), "case {case}: {q}");
                        not_held += usize::from(!cells.contains(&q));
                    }
                }
            }
        }
        assert!(held > 100_000 && not_held > 100_000, "{held} {not_held}");
    }

    /// `learn_each` and `learn_all` must keep what `learn`, one offer at a time, keeps, in
    /// the same slots: random memories (empty to full, capacity 1 to 8) on a small grid so
    /// that distances tie and offers repeat known cells, and on a 4096-voxel one (the
    /// largest world, where the cached bound's f32 slack is thinnest); receivers that move
    /// between passes; after every pass a few single offers made to both memories, so that
    /// the cached farthest distance each path leaves behind is used, and must not change
    /// what `learn` decides.
    #[test]
    fn batch_learning_keeps_what_one_at_a_time_keeps() {
        use rand::RngExt;
        let mut rng = crate::rng::rng_for(11, 0, 0, 0);
        let mut rejected = 0;
        let mut replaced = 0;
        for case in 0..4000 {
            let capacity = rng.random_range(1..=8usize);
            let side = if case % 4 == 3 { 4096 } else { 6 };
            let mut one = TargetMemory::new(2, capacity);
            let offer = |rng: &mut crate::rng::SimRng| {
                let (x, y) = (rng.random_range(0..side), rng.random_range(0..side));
                Target {
                    cell: (x + side * y) as u32,
                    x,
                    y,
                    detector: rng.random_range(0..3),
                    shared: false,
                }
            };
            let mut batch = one.clone();
            for _pass in 0..4 {
                let n = rng.random_range(0..10);
                let targets: Vec<Target> = (0..n).map(|_| offer(&mut rng)).collect();
                let (px, py) = (rng.random_range(0..side), rng.random_range(0..side));
                let mut added = 0;
                for t in &targets {
                    let full = one.len(1) == capacity;
                    let before = slots(&one, 1);
                    if one.learn(
                        1,
                        Target {
                            shared: case % 2 == 0,
                            ..*t
                        },
                        px,
                        py,
                    ) {
                        added += 1;
                        replaced += usize::from(full);
                    } else {
                        rejected += 1;
                        assert_eq!(slots(&one, 1), before);
                    }
                }
                if case % 2 == 0 {
                    batch.learn_all(1, &targets, TargetMemory::bbox(&targets), true, px, py);
                } else {
                    assert_eq!(batch.learn_each(1, targets.iter().copied(), px, py), added);
                }
                assert_eq!(slots(&batch, 1), slots(&one, 1), "case {case}");
                assert!(batch.is_empty(0));
                let (qx, qy) = (rng.random_range(0..side), rng.random_range(0..side));
                for _ in 0..3 {
                    let t = offer(&mut rng);
                    assert_eq!(batch.learn(1, t, qx, qy), one.learn(1, t, qx, qy));
                    assert_eq!(slots(&batch, 1), slots(&one, 1), "case {case}, single");
                }
            }
        }
        assert!(
            rejected > 10_000 && replaced > 1_000,
            "{rejected} {replaced}"
        );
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
