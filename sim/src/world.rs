//! World generation: the base of `size^2` rocks, a fixed number of them valued, drawn without
//! replacement with probability proportional to a 2D Gaussian mixture over the base.

use rand::RngExt;

use crate::rng::SimRng;
use redrock_schemas::config::WorldConfig;

/// Rock flag: value 1.
pub const VALUED: u8 = 1;
/// Rock flag: evaluated (a valued rock cannot be evaluated again).
pub const EVALUATED: u8 = 2;
/// Rock flag: its evaluation data reached the lander.
pub const DELIVERED: u8 = 4;

/// One Gaussian-mixture component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Centroid {
    /// Centre x.
    pub x_voxels: f64,
    /// Centre y.
    pub y_voxels: f64,
    /// Isotropic sigma; 0 = uniform.
    pub sigma_voxels: f64,
}

/// The rocks of one simulated world.
#[derive(Debug, Clone)]
pub struct World {
    /// Edge length.
    pub size_voxels: u32,
    /// Mixture components.
    pub centroids: Vec<Centroid>,
    /// Flags per base cell `x + y * size`.
    rocks: Vec<u8>,
    /// Words per base row in the bit sets: one bit per cell, plus a word of padding so that
    /// any run of up to 64 cells is read from two consecutive words.
    row_words: usize,
    /// Bit set of the rocks not evaluated (the ones a detection sensor classifies).
    unevaluated: Vec<u64>,
    /// Bit set of the valued rocks not evaluated.
    valued_unevaluated: Vec<u64>,
}

/// libm's `exp(x)`, with the call skipped below -746, where libm returns exactly 0 after
/// a slow underflow path (cells far from a centroid at high structure): the same bits,
/// faster.
#[must_use]
pub fn exp_or_zero(x: f64) -> f64 {
    if x < -746.0 { 0.0 } else { libm::exp(x) }
}

/// Efraimidis-Spirakis key `ln(u) / w` of a cell of weight `w`, `u` uniform on (0, 1]; a
/// zero weight (far underflow) never wins over positive ones.
fn sampling_key(rng: &mut SimRng, w: f64) -> f64 {
    let u = 1.0 - rng.random::<f64>();
    if w > 0.0 {
        libm::log(u) / w
    } else {
        f64::NEG_INFINITY
    }
}

impl World {
    /// Generates the world for `structure` (0..=9) from `rng`.
    #[must_use]
    pub fn generate(cfg: &WorldConfig, structure: u32, rng: &mut SimRng) -> Self {
        let size = cfg.size_voxels;
        let n = size as usize;
        let sigma = cfg.structure_sigma_voxels(structure);
        let centroids: Vec<Centroid> = (0..cfg.centroids)
            .map(|_| Centroid {
                x_voxels: rng.random::<f64>() * f64::from(size),
                y_voxels: rng.random::<f64>() * f64::from(size),
                sigma_voxels: sigma,
            })
            .collect();
        let cells = n * n;
        let k = (cfg.valued_rocks as usize).min(cells);
        // Weighted sampling without replacement (Efraimidis-Spirakis): keep the k largest
        // keys ln(u)/w. Uniform structure is the case of equal weights. `exp` and `ln` come
        // from the pure-Rust libm, so every machine draws the same world.
        let mut keys: Vec<(f64, u32)> = Vec::with_capacity(cells);
        let inv_two_var = if sigma > 0.0 {
            1.0 / (2.0 * sigma * sigma)
        } else {
            0.0
        };
        // A Gaussian is separable: exp(-(dx^2 + dy^2) c) = exp(-dx^2 c) exp(-dy^2 c), so
        // 2 n exps per centroid instead of n^2 (world generation was 8% of a NE run). The
        // product differs from the exp of the sum by rounding only (a few ulps; a test
        // bounds it and checks that the drawn worlds are the same).
        let factors = |coordinate: fn(&Centroid) -> f64| -> Vec<Vec<f64>> {
            centroids
                .iter()
                .map(|c| {
                    (0..n)
                        .map(|i| {
                            let d = i as f64 + 0.5 - coordinate(c);
                            exp_or_zero(-(d * d) * inv_two_var)
                        })
                        .collect()
                })
                .collect()
        };
        let (fx, fy) = if sigma > 0.0 {
            (factors(|c| c.x_voxels), factors(|c| c.y_voxels))
        } else {
            (Vec::new(), Vec::new())
        };
        for y in 0..n {
            for x in 0..n {
                let w = if sigma > 0.0 {
                    fx.iter()
                        .zip(&fy)
                        .map(|(fx, fy)| fx[x] * fy[y])
                        .sum::<f64>()
                } else {
                    1.0
                };
                keys.push((sampling_key(rng, w), (x + y * n) as u32));
            }
        }
        let mut world = Self::blank(size, centroids);
        if k > 0 {
            keys.select_nth_unstable_by(k - 1, |a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
            for &(_, cell) in &keys[..k] {
                world.rocks[cell as usize] = VALUED;
                let (x, y) = (cell as usize % n, cell as usize / n);
                world.valued_unevaluated[y * world.row_words + x / 64] |= 1 << (x % 64);
            }
        }
        world
    }

    /// A world of worthless rocks, none evaluated (the bit sets without a pass over cells).
    fn blank(size_voxels: u32, centroids: Vec<Centroid>) -> Self {
        let n = size_voxels as usize;
        let row_words = n.div_ceil(64) + 1;
        let row: Vec<u64> = (0..row_words)
            .map(|w| match n.saturating_sub(64 * w) {
                0 => 0,
                left if left >= 64 => u64::MAX,
                left => u64::MAX >> (64 - left),
            })
            .collect();
        Self {
            size_voxels,
            centroids,
            rocks: vec![0; n * n],
            row_words,
            unevaluated: row.repeat(n),
            valued_unevaluated: vec![0; row_words * n],
        }
    }

    /// A world of the given rock flags (`size^2` of them, row-major).
    ///
    /// # Panics
    /// If `rocks` does not hold `size^2` flags.
    #[must_use]
    pub fn from_flags(size_voxels: u32, centroids: Vec<Centroid>, rocks: Vec<u8>) -> Self {
        let n = size_voxels as usize;
        assert_eq!(
            rocks.len(),
            n * n,
            "a world of edge {n} has {} rocks",
            n * n
        );
        let row_words = n.div_ceil(64) + 1;
        let mut unevaluated = vec![0; row_words * n];
        let mut valued_unevaluated = vec![0; row_words * n];
        // 64 cells at a time: one word of each set from a chunk of the row.
        for (y, row) in rocks.chunks_exact(n).enumerate() {
            for (w, chunk) in row.chunks(64).enumerate() {
                let (mut unev, mut valued) = (0u64, 0u64);
                for (bit, &flags) in chunk.iter().enumerate() {
                    unev |= u64::from(flags & EVALUATED == 0) << bit;
                    valued |= u64::from(flags & (VALUED | EVALUATED) == VALUED) << bit;
                }
                unevaluated[y * row_words + w] = unev;
                valued_unevaluated[y * row_words + w] = valued;
            }
        }
        Self {
            size_voxels,
            centroids,
            rocks,
            row_words,
            unevaluated,
            valued_unevaluated,
        }
    }

    /// The flags of every base cell, row-major.
    #[must_use]
    pub fn rocks(&self) -> &[u8] {
        &self.rocks
    }

    /// The flags of `cell`.
    #[must_use]
    pub fn flags(&self, cell: u32) -> u8 {
        self.rocks[cell as usize]
    }

    /// Sets the flags of `cell` (and its bits in the sets the sensor reads).
    pub fn set_flags(&mut self, cell: u32, flags: u8) {
        self.rocks[cell as usize] = flags;
        let n = self.size_voxels as usize;
        let (x, y) = (cell as usize % n, cell as usize / n);
        let (word, bit) = (y * self.row_words + x / 64, x % 64);
        let set = |words: &mut [u64], on: bool| {
            words[word] = (words[word] & !(1 << bit)) | (u64::from(on) << bit);
        };
        set(&mut self.unevaluated, flags & EVALUATED == 0);
        set(
            &mut self.valued_unevaluated,
            flags & (VALUED | EVALUATED) == VALUED,
        );
    }

    /// Adds `flags` to those of `cell`.
    pub fn insert_flags(&mut self, cell: u32, flags: u8) {
        self.set_flags(cell, self.flags(cell) | flags);
    }

    /// Cells `x0..=x1` of row `y` (at most 64) as two bit masks, bit `k` for cell `x0 + k`:
    /// the rocks not evaluated, and the valued rocks not evaluated.
    #[must_use]
    #[inline]
    pub fn row_bits(&self, y: u32, x0: u32, x1: u32) -> (u64, u64) {
        debug_assert!(x0 <= x1 && x1 < self.size_voxels && x1 - x0 < 64);
        let start = y as usize * self.row_words + x0 as usize / 64;
        let shift = x0 % 64;
        let mask = u64::MAX >> (63 - (x1 - x0));
        let read = |words: &[u64]| {
            let two = u128::from(words[start]) | (u128::from(words[start + 1]) << 64);
            ((two >> shift) as u64) & mask
        };
        (read(&self.unevaluated), read(&self.valued_unevaluated))
    }

    /// Base cells of valued rocks, ascending.
    #[must_use]
    pub fn valued_cells(&self) -> Vec<u32> {
        (0..self.rocks.len() as u32)
            .filter(|&c| self.rocks[c as usize] & VALUED != 0)
            .collect()
    }

    /// Number of valued rocks on the base (the supply).
    #[must_use]
    pub fn valued_count(&self) -> u32 {
        self.rocks.iter().filter(|&&f| f & VALUED != 0).count() as u32
    }

    /// (x, y) of a base cell.
    #[must_use]
    pub fn cell_xy(&self, cell: u32) -> (u32, u32) {
        (cell % self.size_voxels, cell / self.size_voxels)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::rng_for;

    /// Mean distance from each valued rock to its nearest centroid.
    fn mean_nearest_centroid_distance(w: &World) -> f64 {
        let cells = w.valued_cells();
        let total: f64 = cells
            .iter()
            .map(|&c| {
                let (x, y) = w.cell_xy(c);
                w.centroids
                    .iter()
                    .map(|k| {
                        ((f64::from(x) + 0.5 - k.x_voxels).powi(2)
                            + (f64::from(y) + 0.5 - k.y_voxels).powi(2))
                        .sqrt()
                    })
                    .fold(f64::INFINITY, f64::min)
            })
            .sum();
        total / cells.len() as f64
    }

    /// Share of valued rocks in each of the 4x4 quadrants of the base; max/min ratio.
    fn block_spread(w: &World) -> f64 {
        let mut blocks = [0u32; 16];
        let b = w.size_voxels / 4;
        for c in w.valued_cells() {
            let (x, y) = w.cell_xy(c);
            blocks[((x / b).min(3) + 4 * (y / b).min(3)) as usize] += 1;
        }
        let max = f64::from(*blocks.iter().max().unwrap());
        let min = f64::from(*blocks.iter().min().unwrap()).max(1.0);
        max / min
    }

    #[test]
    fn structure_zero_is_even_and_nine_is_clustered() {
        let cfg = redrock_schemas::config::Config::uncalibrated().world;
        let uniform = World::generate(&cfg, 0, &mut rng_for(7, 0, 0, 0));
        let clustered = World::generate(&cfg, 9, &mut rng_for(7, 0, 0, 0));
        assert_eq!(uniform.valued_cells().len(), 10_000);
        assert_eq!(clustered.valued_cells().len(), 10_000);
        // Uniform: each 50x50 block holds 625 +- a few sd (binomial sd ~ 22).
        assert!(
            block_spread(&uniform) < 1.4,
            "uniform spread {}",
            block_spread(&uniform)
        );
        // s = 9 (sigma 6): rocks sit within a few sigma of a centroid; with 10 000 rocks
        // and 4 clusters of ~1/4 of the base each, the clusters saturate to radius ~28.
        let d9 = mean_nearest_centroid_distance(&clustered);
        let d0 = mean_nearest_centroid_distance(&uniform);
        assert!(d9 < 30.0, "s=9 mean distance {d9}");
        assert!(d0 > 2.0 * d9, "s=0 {d0} vs s=9 {d9}");
        // Monotone in structure on the same centroids.
        let d5 =
            mean_nearest_centroid_distance(&World::generate(&cfg, 5, &mut rng_for(7, 0, 0, 0)));
        assert!(d0 > d5 && d5 > d9, "{d0} {d5} {d9}");
    }

    /// The bit sets must say what the flags say, for every run of cells, after random flag
    /// changes (a world whose edge is not a multiple of 64, so runs cross words and the last
    /// word of a row is partial).
    #[test]
    fn row_bits_follow_the_flags() {
        let size = 131u32;
        let mut rng = rng_for(5, 0, 0, 0);
        let flags: Vec<u8> = (0..size * size).map(|_| rng.random_range(0..8u8)).collect();
        let mut w = World::from_flags(size, Vec::new(), flags);
        for round in 0..2000 {
            let cell = rng.random_range(0..size * size);
            if round % 2 == 0 {
                w.set_flags(cell, rng.random_range(0..8u8));
            } else {
                w.insert_flags(cell, EVALUATED);
            }
            let y = rng.random_range(0..size);
            let x0 = rng.random_range(0..size);
            let x1 = rng.random_range(x0..size.min(x0 + 64));
            let (unevaluated, valued) = w.row_bits(y, x0, x1);
            for x in x0..=x1 {
                let f = w.flags(x + y * size);
                let k = x - x0;
                assert_eq!(unevaluated >> k & 1 == 1, f & EVALUATED == 0, "{x} {y}");
                assert_eq!(valued >> k & 1 == 1, f & (VALUED | EVALUATED) == VALUED);
            }
            assert_eq!(unevaluated >> (x1 - x0) >> 1, 0, "nothing beyond x1");
            assert_eq!(valued >> (x1 - x0) >> 1, 0);
        }
        // Every run of up to 64 cells of every row, for edges around word sizes.
        for size in [8u32, 63, 64, 65, 128, 131] {
            let mut rng = rng_for(6, 0, 0, u64::from(size));
            let flags: Vec<u8> = (0..size * size).map(|_| rng.random_range(0..8u8)).collect();
            let w = World::from_flags(size, Vec::new(), flags);
            for y in 0..size {
                for x0 in 0..size {
                    for x1 in x0..size.min(x0 + 64) {
                        let (unevaluated, valued) = w.row_bits(y, x0, x1);
                        let (mut want_u, mut want_v) = (0u64, 0u64);
                        for x in x0..=x1 {
                            let f = w.flags(x + y * size);
                            want_u |= u64::from(f & EVALUATED == 0) << (x - x0);
                            want_v |= u64::from(f & (VALUED | EVALUATED) == VALUED) << (x - x0);
                        }
                        assert_eq!(
                            (unevaluated, valued),
                            (want_u, want_v),
                            "{size}: {x0}..={x1}, {y}"
                        );
                    }
                }
            }
        }
        // A generated world's sets (built without a pass over its flags) say the same,
        // on a world whose edge is not a multiple of 64 either.
        let cfg = WorldConfig {
            size_voxels: 131,
            valued_rocks: 4000,
            ..redrock_schemas::config::Config::uncalibrated().world
        };
        let g = World::generate(&cfg, 5, &mut rng_for(1, 0, 0, 0));
        let mut valued_seen = 0;
        for y in 0..131 {
            for x0 in (0..131).step_by(40) {
                let x1 = (x0 + 39).min(130);
                let (unevaluated, valued) = g.row_bits(y, x0, x1);
                assert_eq!(u64::from(unevaluated.count_ones()), u64::from(x1 - x0 + 1));
                for x in x0..=x1 {
                    let is_valued = g.flags(x + y * 131) == VALUED;
                    assert_eq!(valued >> (x - x0) & 1 == 1, is_valued, "{x} {y}");
                    valued_seen += u32::from(is_valued);
                }
            }
        }
        assert_eq!(valued_seen, 4000);
    }

    /// The separable weights are the exp of the summed exponent to within rounding (the
    /// exponent itself carries a relative rounding error, i.e. an absolute one of up to
    /// |exponent| x 2^-53, which exp turns into a relative error of the same size: 1.6e-13
    /// at the largest exponents of a 200-voxel world), and the worlds drawn with them are
    /// the worlds the direct weights draw: 65 worlds over the clustered structures, the
    /// whole draw redone with `exp` of the sum.
    /// The scale multiplies the table's sigma and nothing else: the same stream draws the
    /// same centroid positions, and a scale of 0.5 makes the valued rocks crowd closer to
    /// them (mean distance to the nearest centroid, measured on the drawn world).
    #[test]
    fn sigma_scale_scales_the_mixture() {
        // Few valued rocks: with 10 000 a cluster saturates to a disc, whatever its sigma.
        let base = WorldConfig {
            valued_rocks: 1000,
            ..redrock_schemas::config::Config::uncalibrated().world
        };
        let half = WorldConfig {
            structure_sigma_scale: 0.5,
            ..base.clone()
        };
        let a = World::generate(&base, 5, &mut rng_for(7, 3, 1, 0));
        let b = World::generate(&half, 5, &mut rng_for(7, 3, 1, 0));
        for (ca, cb) in a.centroids.iter().zip(&b.centroids) {
            assert_eq!((ca.x_voxels, ca.y_voxels), (cb.x_voxels, cb.y_voxels));
            assert!(
                (ca.sigma_voxels - 24.495).abs() < 1e-9,
                "{}",
                ca.sigma_voxels
            );
            assert!(
                (cb.sigma_voxels - 12.2475).abs() < 1e-9,
                "{}",
                cb.sigma_voxels
            );
        }
        let spread = |w: &World| {
            let n = base.size_voxels as usize;
            let mut sum = 0.0;
            let mut count = 0.0;
            for i in w.valued_cells() {
                let (x, y) = (f64::from(i) % n as f64, (f64::from(i) / n as f64).floor());
                sum += w
                    .centroids
                    .iter()
                    .map(|c| libm::hypot(x - c.x_voxels, y - c.y_voxels))
                    .fold(f64::INFINITY, f64::min);
                count += 1.0;
            }
            sum / count
        };
        assert!(
            spread(&b) < 0.8 * spread(&a),
            "{} vs {}",
            spread(&b),
            spread(&a)
        );
    }

    #[test]
    fn separable_weights_draw_the_direct_worlds() {
        let cfg = redrock_schemas::config::Config::uncalibrated().world;
        let n = cfg.size_voxels as usize;
        let mut worst_relative = 0.0f64;
        for structure in 1..=9u32 {
            let sigma = cfg.structure_sigmas_voxels[structure as usize];
            let inv_two_var = 1.0 / (2.0 * sigma * sigma);
            for seed in 0..(if structure >= 7 { 10 } else { 5 }) {
                let world = World::generate(&cfg, structure, &mut rng_for(seed, 3, 1, 0));
                // The direct draw, from the same stream.
                let mut rng = rng_for(seed, 3, 1, 0);
                let centroids: Vec<(f64, f64)> = (0..cfg.centroids)
                    .map(|_| {
                        let x = rng.random::<f64>() * f64::from(cfg.size_voxels);
                        (x, rng.random::<f64>() * f64::from(cfg.size_voxels))
                    })
                    .collect();
                let mut keys = Vec::with_capacity(n * n);
                for y in 0..n {
                    for x in 0..n {
                        let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
                        let w: f64 = centroids
                            .iter()
                            .map(|&(px, py)| {
                                let (dx, dy) = (cx - px, cy - py);
                                exp_or_zero(-(dx * dx + dy * dy) * inv_two_var)
                            })
                            .sum();
                        let sep: f64 = centroids
                            .iter()
                            .map(|&(px, py)| {
                                let (dx, dy) = (cx - px, cy - py);
                                exp_or_zero(-(dx * dx) * inv_two_var)
                                    * exp_or_zero(-(dy * dy) * inv_two_var)
                            })
                            .sum();
                        if w > 1e-300 {
                            worst_relative = worst_relative.max((w - sep).abs() / w);
                        }
                        keys.push((sampling_key(&mut rng, w), (x + y * n) as u32));
                    }
                }
                let k = cfg.valued_rocks as usize;
                keys.select_nth_unstable_by(k, |a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
                // Equal by margin, not by luck: the k-th and (k+1)-th keys lie farther apart
                // than the weights' rounding (relative 2e-13) could move either.
                let kth = keys[..k]
                    .iter()
                    .map(|&(key, _)| key)
                    .fold(f64::INFINITY, f64::min);
                let next = keys[k].0;
                assert!(
                    kth - next > 4e-13 * kth.abs(),
                    "s {structure}, seed {seed}: {kth} {next}"
                );
                let mut direct: Vec<u32> = keys[..k].iter().map(|&(_, c)| c).collect();
                direct.sort_unstable();
                assert_eq!(
                    world.valued_cells(),
                    direct,
                    "structure {structure} seed {seed}"
                );
            }
        }
        assert!(
            worst_relative < 2e-13,
            "separable weights {worst_relative:e} from the direct"
        );
    }

    #[test]
    fn same_seed_same_world_other_seed_other_world() {
        let cfg = redrock_schemas::config::Config::uncalibrated().world;
        let a = World::generate(&cfg, 4, &mut rng_for(1, 0, 0, 0));
        let b = World::generate(&cfg, 4, &mut rng_for(1, 0, 0, 0));
        let c = World::generate(&cfg, 4, &mut rng_for(2, 0, 0, 0));
        assert_eq!(a.rocks(), b.rocks());
        assert_ne!(a.rocks(), c.rocks());
    }
}
