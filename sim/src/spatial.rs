//! Spatial structures: a uniform grid for range queries (communication is O(agents x
//! neighbours), not O(agents^2)) and voxel occupancy for the 4-per-voxel limit.

/// Uniform grid over the world with cells of the communication range.
#[derive(Debug, Clone)]
pub struct Grid {
    cell_voxels: f64,
    dims: usize,
    cells: Vec<Vec<u32>>,
    /// Grid coordinate of each voxel coordinate (the division by the cell size, done once).
    axis_of: Vec<u16>,
    /// Cell of each agent, or `usize::MAX` when not in the grid.
    agent_cell: Vec<usize>,
}

impl Grid {
    /// A grid for a cubic world of `size_voxels` with query radius `range_voxels`.
    #[must_use]
    pub fn new(size_voxels: u32, range_voxels: f64, agents: usize) -> Self {
        // At most 64 cells per axis: a tiny range must not allocate a cell per voxel.
        let cell = range_voxels.max(f64::from(size_voxels) / 64.0).max(1.0);
        let dims = ((f64::from(size_voxels) / cell).ceil() as usize).max(1);
        #[allow(clippy::cast_possible_truncation, reason = "at most 64 cells per axis")]
        let axis_of = (0..=u16::try_from(size_voxels.saturating_sub(1)).unwrap_or(u16::MAX))
            .map(|v| ((f64::from(v) / cell) as usize).min(dims - 1) as u16)
            .collect();
        Self {
            cell_voxels: cell,
            dims,
            axis_of,
            cells: vec![Vec::new(); dims * dims * dims],
            agent_cell: vec![usize::MAX; agents],
        }
    }

    fn axis(&self, v: u16) -> usize {
        usize::from(self.axis_of[usize::from(v)])
    }

    fn cell_of(&self, p: [u16; 3]) -> usize {
        self.axis(p[0]) + self.dims * (self.axis(p[1]) + self.dims * self.axis(p[2]))
    }

    /// Puts `agent` at `p` (inserting or moving it).
    pub fn place(&mut self, agent: u32, p: [u16; 3]) {
        let new = self.cell_of(p);
        let old = self.agent_cell[agent as usize];
        if old == new {
            return;
        }
        if old != usize::MAX {
            let list = &mut self.cells[old];
            if let Some(k) = list.iter().position(|&a| a == agent) {
                list.swap_remove(k);
            }
        }
        self.cells[new].push(agent);
        self.agent_cell[agent as usize] = new;
    }

    /// Takes `agent` out of the grid.
    pub fn remove(&mut self, agent: u32) {
        let old = self.agent_cell[agent as usize];
        if old != usize::MAX {
            let list = &mut self.cells[old];
            if let Some(k) = list.iter().position(|&a| a == agent) {
                list.swap_remove(k);
            }
            self.agent_cell[agent as usize] = usize::MAX;
        }
    }

    /// Calls `f` for every agent (other than `except`) within `range_voxels` of `p`.
    /// Agents are visited in grid order; callers that need an order-independent result sort.
    pub fn for_each_within(
        &self,
        p: [u16; 3],
        range_voxels: f64,
        positions: &[[u16; 3]],
        except: u32,
        mut f: impl FnMut(u32),
    ) {
        let r2 = range_voxels * range_voxels;
        let reach = (range_voxels / self.cell_voxels).ceil() as isize;
        let c = [
            self.axis(p[0]) as isize,
            self.axis(p[1]) as isize,
            self.axis(p[2]) as isize,
        ];
        let dims = self.dims as isize;
        let lo = |a: isize| (a - reach).max(0);
        let hi = |a: isize| (a + reach).min(dims - 1);
        for z in lo(c[2])..=hi(c[2]) {
            for y in lo(c[1])..=hi(c[1]) {
                for x in lo(c[0])..=hi(c[0]) {
                    let cell = (x + dims * (y + dims * z)) as usize;
                    for &a in &self.cells[cell] {
                        if a == except {
                            continue;
                        }
                        let q = positions[a as usize];
                        let d2 = sq(p[0], q[0]) + sq(p[1], q[1]) + sq(p[2], q[2]);
                        if d2 <= r2 {
                            f(a);
                        }
                    }
                }
            }
        }
    }
}

fn sq(a: u16, b: u16) -> f64 {
    let d = f64::from(a) - f64::from(b);
    d * d
}

/// Explorers per voxel, occupied voxels only. A table of at most one entry per explorer
/// stays in cache; a dense byte per voxel (8 MB at 200^3) missed the cache on most lookups
/// and was zeroed for every epoch: a hash map made a NE run 6% faster (BENCHMARKS.md).
///
/// The table is open addressing with linear probing and backward-shift deletion, at most
/// half full. Each slot packs `(voxel + 1) << 8 | count` (0 = empty), so one probe is one
/// word: a move's add and remove take about half the instructions `FxHashMap`'s did
/// (callgrind, 173 M -> 98 M in the NE run of BENCHMARKS.md).
#[derive(Debug, Clone)]
pub struct Occupancy {
    /// World edge.
    size: u64,
    /// The slots; the length is a power of two.
    slots: Vec<u64>,
    /// Occupied slots.
    len: usize,
    /// `64 - log2(slots.len())`: a key's home slot is the top bits of its product with a
    /// Fibonacci constant.
    shift: u32,
}

/// Slots of a new table (grown by doubling when it would pass half full).
const OCCUPANCY_SLOTS: usize = 256;

impl Occupancy {
    /// An empty occupancy map for a cubic world.
    #[must_use]
    pub fn new(size_voxels: u32) -> Self {
        Self {
            size: u64::from(size_voxels),
            slots: vec![0; OCCUPANCY_SLOTS],
            len: 0,
            shift: 64 - OCCUPANCY_SLOTS.trailing_zeros(),
        }
    }

    /// The tag of voxel `p` in a slot (above the count byte; never 0).
    fn tag(&self, p: [u16; 3]) -> u64 {
        let key = u64::from(p[0]) + self.size * (u64::from(p[1]) + self.size * u64::from(p[2]));
        (key + 1) << 8
    }

    fn home(&self, tag: u64) -> usize {
        #[allow(
            clippy::cast_possible_truncation,
            reason = "the top bits index the table"
        )]
        let slot = (tag.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> self.shift) as usize;
        slot
    }

    /// The slot holding `tag`, or the empty slot where it would go.
    fn find(&self, tag: u64) -> usize {
        let mask = self.slots.len() - 1;
        let mut k = self.home(tag);
        loop {
            let s = self.slots[k];
            if s == 0 || s & !0xff == tag {
                return k;
            }
            k = (k + 1) & mask;
        }
    }

    /// Explorers in voxel `p`.
    #[must_use]
    pub fn get(&self, p: [u16; 3]) -> u8 {
        (self.slots[self.find(self.tag(p))] & 0xff) as u8
    }

    /// One more explorer in `p` (saturating at 255).
    pub fn add(&mut self, p: [u16; 3]) {
        let tag = self.tag(p);
        let k = self.find(tag);
        let s = self.slots[k];
        if s != 0 {
            if s & 0xff != 0xff {
                self.slots[k] = s + 1;
            }
            return;
        }
        self.slots[k] = tag | 1;
        self.len += 1;
        if 2 * self.len > self.slots.len() {
            self.grow();
        }
    }

    /// One explorer fewer in `p` (none stays none).
    pub fn remove(&mut self, p: [u16; 3]) {
        let mut hole = self.find(self.tag(p));
        let s = self.slots[hole];
        if s == 0 {
            return;
        }
        if s & 0xff > 1 {
            self.slots[hole] = s - 1;
            return;
        }
        // Backward-shift deletion: move up each later entry of the run whose home is not
        // between the hole and it, so every entry stays reachable from its home.
        self.len -= 1;
        let mask = self.slots.len() - 1;
        let mut k = hole;
        loop {
            k = (k + 1) & mask;
            let next = self.slots[k];
            if next == 0 {
                break;
            }
            let next_home = self.home(next & !0xff);
            // Cyclic distances from the home: the entry may fill the hole if the hole is no
            // farther along its probe sequence than where it sits.
            if (k.wrapping_sub(next_home) & mask) >= (k.wrapping_sub(hole) & mask) {
                self.slots[hole] = next;
                hole = k;
            }
        }
        self.slots[hole] = 0;
    }

    fn grow(&mut self) {
        let doubled = vec![0; 2 * self.slots.len()];
        let old = std::mem::replace(&mut self.slots, doubled);
        self.shift -= 1;
        for s in old.into_iter().filter(|&s| s != 0) {
            let k = self.find(s & !0xff);
            self.slots[k] = s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_query_matches_brute_force() {
        let positions: Vec<[u16; 3]> = (0..300u32)
            .map(|i| {
                [
                    (i * 37 % 200) as u16,
                    (i * 91 % 200) as u16,
                    (i * 53 % 200) as u16,
                ]
            })
            .collect();
        let mut grid = Grid::new(200, 40.0, positions.len());
        for (i, p) in positions.iter().enumerate() {
            grid.place(i as u32, *p);
        }
        for probe in [0u32, 17, 150] {
            let p = positions[probe as usize];
            let mut got = Vec::new();
            grid.for_each_within(p, 40.0, &positions, probe, |a| got.push(a));
            got.sort_unstable();
            let want: Vec<u32> = (0..300u32)
                .filter(|&a| a != probe)
                .filter(|&a| {
                    let q = positions[a as usize];
                    sq(p[0], q[0]) + sq(p[1], q[1]) + sq(p[2], q[2]) <= 1600.0
                })
                .collect();
            assert_eq!(got, want);
        }
        grid.remove(5);
        let mut seen = false;
        grid.for_each_within(positions[5], 1000.0, &positions, u32::MAX, |a| {
            seen |= a == 5;
        });
        assert!(!seen);
    }

    /// Random adds and removes against a plain count per voxel: the same counts, saturation
    /// at 255 and no count below zero. The small world drives counts to the cap; the larger
    /// one fills tens of thousands of voxels, so the table grows many times.
    #[test]
    fn occupancy_counts_like_an_array() {
        use rand::RngExt;
        for (size, steps) in [(6u16, 200_000), (40, 400_000)] {
            let mut o = Occupancy::new(u32::from(size));
            let n = usize::from(size);
            let mut want = vec![0u8; n.pow(3)];
            let mut rng = crate::rng::rng_for(3, 0, 0, u64::from(size));
            let at =
                |p: [u16; 3]| usize::from(p[0]) + n * (usize::from(p[1]) + n * usize::from(p[2]));
            for step in 0..steps {
                let p = [0; 3].map(|_: u16| rng.random_range(0..size));
                // Mostly adds in the first half, mostly removes in the second.
                if rng.random_bool(if step < steps / 2 { 0.99 } else { 0.2 }) {
                    o.add(p);
                    want[at(p)] = want[at(p)].saturating_add(1);
                } else {
                    o.remove(p);
                    want[at(p)] = want[at(p)].saturating_sub(1);
                }
                assert_eq!(o.get(p), want[at(p)], "size {size}, step {step}");
            }
            assert!(want.contains(&0) && want.iter().any(|&c| c > 0));
            assert!(size < 10 || want.iter().filter(|&&c| c > 0).count() > 1000);
            for x in 0..size {
                for y in 0..size {
                    for z in 0..size {
                        assert_eq!(o.get([x, y, z]), want[at([x, y, z])], "size {size}");
                    }
                }
            }
            assert_eq!(o.len, want.iter().filter(|&&c| c > 0).count());
        }
    }

    /// Churn on a few hundred random voxels of a 200^3 world, as explorers make it: entries
    /// collide and sit away from their home slots (asserted), so removals shift probe runs.
    /// Checked against a `HashMap` of counts.
    #[test]
    fn occupancy_survives_collisions_and_deletions() {
        use rand::RngExt;
        let mut rng = crate::rng::rng_for(4, 0, 0, 0);
        let pool: Vec<[u16; 3]> = (0..400)
            .map(|_| [0; 3].map(|_: u16| rng.random_range(0..200)))
            .collect();
        let mut o = Occupancy::new(200);
        let mut want: std::collections::HashMap<[u16; 3], u8> = std::collections::HashMap::new();
        let mut most_displaced = 0;
        for step in 0..300_000 {
            let p = pool[rng.random_range(0..pool.len())];
            let c = want.entry(p).or_insert(0);
            if rng.random_bool(if step % 20_000 < 10_000 { 0.6 } else { 0.4 }) {
                o.add(p);
                *c = c.saturating_add(1);
            } else {
                o.remove(p);
                *c = c.saturating_sub(1);
            }
            assert_eq!(o.get(p), *c, "step {step}");
            if step % 1000 == 0 {
                let displaced = (0..o.slots.len())
                    .filter(|&k| o.slots[k] != 0 && o.home(o.slots[k] & !0xff) != k)
                    .count();
                most_displaced = most_displaced.max(displaced);
                assert!(o.slots.len().is_power_of_two() && 2 * o.len <= o.slots.len());
            }
        }
        assert!(
            most_displaced >= 20,
            "too few collisions to test: {most_displaced}"
        );
        for p in &pool {
            assert_eq!(o.get(*p), want[p]);
        }
        assert_eq!(o.len, want.values().filter(|&&c| c > 0).count());
    }
}
