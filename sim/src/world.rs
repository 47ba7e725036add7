//! World generation: the base of `size^2` rocks, a fixed number of them valued, drawn without
//! replacement with probability proportional to a 2D Gaussian mixture over the base.

use rand::RngExt;

use crate::config::WorldConfig;
use crate::rng::SimRng;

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
    pub rocks: Vec<u8>,
}

/// libm's `exp(x)`, with the call skipped below -746, where libm returns exactly 0 after
/// a slow underflow path (cells far from a centroid at high structure): the same bits,
/// faster.
#[must_use]
pub fn exp_or_zero(x: f64) -> f64 {
    if x < -746.0 { 0.0 } else { libm::exp(x) }
}

impl World {
    /// Generates the world for `structure` (0..=9) from `rng`.
    #[must_use]
    pub fn generate(cfg: &WorldConfig, structure: u32, rng: &mut SimRng) -> Self {
        let size = cfg.size_voxels;
        let n = size as usize;
        let sigma = cfg.structure_sigmas_voxels[structure as usize];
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
        for y in 0..n {
            for x in 0..n {
                let w = if sigma > 0.0 {
                    let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
                    centroids
                        .iter()
                        .map(|c| {
                            let (dx, dy) = (cx - c.x_voxels, cy - c.y_voxels);
                            exp_or_zero(-(dx * dx + dy * dy) * inv_two_var)
                        })
                        .sum::<f64>()
                } else {
                    1.0
                };
                // u in (0, 1]; a zero weight (far underflow) never wins over positive ones.
                let u = 1.0 - rng.random::<f64>();
                let key = if w > 0.0 {
                    libm::log(u) / w
                } else {
                    f64::NEG_INFINITY
                };
                keys.push((key, (x + y * n) as u32));
            }
        }
        let mut rocks = vec![0u8; cells];
        if k > 0 {
            keys.select_nth_unstable_by(k - 1, |a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
            for &(_, cell) in &keys[..k] {
                rocks[cell as usize] = VALUED;
            }
        }
        Self {
            size_voxels: size,
            centroids,
            rocks,
        }
    }

    /// Base cells of valued rocks, ascending.
    #[must_use]
    pub fn valued_cells(&self) -> Vec<u32> {
        (0..self.rocks.len() as u32)
            .filter(|&c| self.rocks[c as usize] & VALUED != 0)
            .collect()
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
        let cfg = WorldConfig::default();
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

    #[test]
    fn same_seed_same_world_other_seed_other_world() {
        let cfg = WorldConfig::default();
        let a = World::generate(&cfg, 4, &mut rng_for(1, 0, 0, 0));
        let b = World::generate(&cfg, 4, &mut rng_for(1, 0, 0, 0));
        let c = World::generate(&cfg, 4, &mut rng_for(2, 0, 0, 0));
        assert_eq!(a.rocks, b.rocks);
        assert_ne!(a.rocks, c.rocks);
    }
}
