//! Spatial structures: a uniform grid for range queries (communication is O(agents x
//! neighbours), not O(agents^2)) and voxel occupancy for the 4-per-voxel limit.

use rustc_hash::FxHashMap;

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

/// Explorers per voxel, occupied voxels only. A hash map of at most one entry per explorer
/// stays in cache; a dense byte per voxel (8 MB at 200^3) missed the cache on most lookups
/// and was zeroed for every epoch: the map made a NE run 6% faster (BENCHMARKS.md).
#[derive(Debug, Clone)]
pub struct Occupancy {
    /// World edge.
    size: u64,
    /// Counts of occupied voxels.
    counts: FxHashMap<u64, u8>,
}

impl Occupancy {
    /// An empty occupancy map for a cubic world.
    #[must_use]
    pub fn new(size_voxels: u32) -> Self {
        Self {
            size: u64::from(size_voxels),
            counts: FxHashMap::default(),
        }
    }

    fn key(&self, p: [u16; 3]) -> u64 {
        u64::from(p[0]) + self.size * (u64::from(p[1]) + self.size * u64::from(p[2]))
    }

    /// Explorers in voxel `p`.
    #[must_use]
    pub fn get(&self, p: [u16; 3]) -> u8 {
        self.counts.get(&self.key(p)).copied().unwrap_or(0)
    }

    /// One more explorer in `p` (saturating at 255).
    pub fn add(&mut self, p: [u16; 3]) {
        let c = self.counts.entry(self.key(p)).or_insert(0);
        *c = c.saturating_add(1);
    }

    /// One explorer fewer in `p` (none stays none).
    pub fn remove(&mut self, p: [u16; 3]) {
        let key = self.key(p);
        if let Some(c) = self.counts.get_mut(&key) {
            *c -= 1;
            if *c == 0 {
                self.counts.remove(&key);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Random placements, moves inside and across cells and removals, against a brute-force
    /// scan of the true positions (in integers) after every seventh change: the same set for
    /// ranges below, at and past the cell size (fractional ones too, and one past the world's
    /// diagonal), in small and large worlds (the largest allowed), on three seeds.
    #[test]
    fn grid_follows_moves_and_removals() {
        use rand::RngExt;
        for (seed, (size, range)) in (0..3u64).flat_map(|seed| {
            [
                (200u32, 100.0),
                (200, 37.5),
                (60, 7.9),
                (200, 400.0),
                (4096, 3000.0),
                (4096, 8000.0),
            ]
            .map(|case| (seed, case))
        }) {
            let mut rng = crate::rng::rng_for(11 + seed, 0, 0, 0);
            let n = 150usize;
            let mut grid = Grid::new(size, range, n);
            // The grid reads positions from here; a removed agent's entry is stale on purpose.
            let mut pos: Vec<Option<[u16; 3]>> = vec![None; n];
            let mut positions = vec![[0u16; 3]; n];
            let r2 = range * range;
            for step in 0..3000 {
                let a = rng.random_range(0..n as u32);
                let edge = (size - 1) as u16;
                if rng.random_bool(0.05) {
                    grid.remove(a);
                    pos[a as usize] = None;
                } else {
                    let p = match pos[a as usize] {
                        // Mostly small moves (the same cell), sometimes a jump.
                        Some(q) if rng.random_bool(0.8) => q.map(|c| {
                            (i32::from(c) + rng.random_range(-3..=3)).clamp(0, i32::from(edge))
                                as u16
                        }),
                        _ => [0; 3].map(|_: u16| {
                            if rng.random_bool(0.1) {
                                [0, edge][rng.random_range(0..2)]
                            } else {
                                rng.random_range(0..=edge)
                            }
                        }),
                    };
                    grid.place(a, p);
                    pos[a as usize] = Some(p);
                    positions[a as usize] = p;
                }
                if step % 7 != 0 {
                    continue;
                }
                let probe = rng.random_range(0..n as u32);
                let Some(p) = pos[probe as usize] else {
                    continue;
                };
                let mut got = Vec::new();
                grid.for_each_within(p, range, &positions, probe, |b| got.push(b));
                got.sort_unstable();
                let want: Vec<u32> = (0..n as u32)
                    .filter(|&b| b != probe)
                    .filter(|&b| {
                        pos[b as usize].is_some_and(|q| {
                            let d2: i64 = (0..3)
                                .map(|k| (i64::from(p[k]) - i64::from(q[k])).pow(2))
                                .sum();
                            d2 as f64 <= r2
                        })
                    })
                    .collect();
                assert_eq!(
                    got, want,
                    "seed {seed}, size {size}, range {range}, step {step}"
                );
            }
        }
    }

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

    /// Random adds and removes against a plain count per voxel of a small world: the same
    /// counts, saturation at 255 and no count below zero.
    #[test]
    fn occupancy_counts_like_an_array() {
        use rand::RngExt;
        let size = 6u16;
        let mut o = Occupancy::new(u32::from(size));
        let mut want = vec![0u8; usize::from(size).pow(3)];
        let mut rng = crate::rng::rng_for(3, 0, 0, 0);
        let at = |p: [u16; 3]| usize::from(p[0] + size * (p[1] + size * p[2]));
        for step in 0..200_000 {
            let p = [0; 3].map(|_: u16| rng.random_range(0..size));
            // Mostly adds early on, so some voxels reach the 255 cap; mostly removes later.
            if rng.random_bool(if step < 100_000 { 0.99 } else { 0.2 }) {
                o.add(p);
                want[at(p)] = want[at(p)].saturating_add(1);
            } else {
                o.remove(p);
                want[at(p)] = want[at(p)].saturating_sub(1);
            }
            assert_eq!(o.get(p), want[at(p)]);
        }
        assert!(want.contains(&0) && want.iter().any(|&c| c > 0));
        for (k, &c) in want.iter().enumerate() {
            let k = k as u16;
            assert_eq!(o.get([k % size, k / size % size, k / size / size]), c);
        }
        assert_eq!(o.counts.len(), want.iter().filter(|&&c| c > 0).count());
    }
}
