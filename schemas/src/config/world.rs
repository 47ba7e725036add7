//! `[world]`: the world and its rocks (section 6).

use serde::{Deserialize, Serialize};

use super::settings::{Setting, Valid, added, entry};
use crate::validate::MAX_WORLD_SIZE_VOXELS;

/// World parameters (section 6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldConfig {
    /// Edge of the cubic world (section 6.1: 200).
    pub size_voxels: u32,
    /// Rocks of value 1 among the `size_voxels^2` base rocks.
    pub valued_rocks: u32,
    /// Gaussian-mixture centroids (section 6.3: 4).
    pub centroids: u32,
    /// Isotropic sigma per degree of structure 0..9; 0 means uniform.
    pub structure_sigmas_voxels: Vec<f64>,
    /// Factor on every sigma of `structure_sigmas_voxels` (1 = the table as written): one
    /// knob for the structure radii, which the paper does not give, so a sweep can scale
    /// them all without restating the table.
    pub structure_sigma_scale: f64,
    /// Lander position (x, y, z).
    pub lander_voxels: [u32; 3],
    /// Explorers that may share one voxel (section 7: 4).
    pub max_agents_per_voxel: u32,
}

impl WorldConfig {
    /// The mixture's sigma at `structure`: the table's entry times `structure_sigma_scale`
    /// (0 stays 0, uniform).
    #[must_use]
    pub fn structure_sigma_voxels(&self, structure: u32) -> f64 {
        self.structure_sigmas_voxels[structure as usize] * self.structure_sigma_scale
    }
}

impl Default for WorldConfig {
    fn default() -> Self {
        // s = 0 uniform; s = 1..9 geometric from 100 down to 6 voxels.
        // libm's pow: the same bits on every machine (the sigmas are recorded in every file).
        let ratio = libm::pow(6.0f64 / 100.0, 1.0 / 8.0);
        let mut sigmas = vec![0.0];
        sigmas.extend((0..9).map(|k| round3(100.0 * ratio.powi(k))));
        // valued_rocks, structure_sigma_scale and lander_voxels are calibrated: first on the
        // paper's Tables 7-8 (docs/calibration.md: 14 142, 0.5, the corner; the values before
        // are in configs/uncalibrated.toml), then with headroom for evolution
        // (docs/calibration-2.md: 7 071, 2; configs/calibrated-1.toml keeps the first point).
        Self {
            size_voxels: 200,
            valued_rocks: 7071,
            centroids: 4,
            structure_sigmas_voxels: sigmas,
            structure_sigma_scale: 2.0,
            lander_voxels: [0, 0, 0],
            max_agents_per_voxel: 4,
        }
    }
}

fn round3(x: f64) -> f64 {
    (x * 1000.0).round() / 1000.0
}

/// The `world` settings, in the order of the fields.
pub(super) const ENTRIES: &[Setting] = &[
    entry(
        "world.size_voxels",
        "Edge of the cubic world (section 6.1: 200)",
        Valid::Int(8, MAX_WORLD_SIZE_VOXELS as u64),
    ),
    entry(
        "world.valued_rocks",
        "Rocks of value 1 among the base's size_voxels^2 rocks (calibrated)",
        Valid::Rule("0..=size_voxels^2 (the base's rock count)"),
    ),
    entry(
        "world.centroids",
        "Gaussian-mixture centroids of the valued rocks (section 6.3: 4)",
        Valid::Int(1, 64),
    ),
    entry(
        "world.structure_sigmas_voxels",
        "Isotropic sigma per degree of structure 0..9; 0 means uniform (section 6.3)",
        Valid::Rule("exactly 10 finite values >= 0 (structures 0..9; 0 = uniform)"),
    ),
    added(
        "world.structure_sigma_scale",
        "Factor on every sigma of structure_sigmas_voxels (calibrated; the paper gives no radii)",
        Valid::Real(0.01, 100.0),
        "1.0",
    ),
    entry(
        "world.lander_voxels",
        "Lander position (x, y, z) (calibrated: the corner)",
        Valid::Rule("each coordinate in 0..size_voxels"),
    ),
    entry(
        "world.max_agents_per_voxel",
        "Explorers that may share one voxel (section 7: 4)",
        Valid::AtLeast(1),
    ),
];
