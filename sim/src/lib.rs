//! The redrock simulator: the collective survey task of *Collective Specialization for
//! Evolutionary Design of a Multi-Robot System* (100 aerial explorers, a lander, a
//! 200^3 voxel world with red rocks on its base), the heuristic castes of its Tables 3-5,
//! and a recorder that writes every run to MCAP through `redrock-schemas`.
//!
//! ```
//! use redrock_schemas::config::Config;
//! use redrock_sim::{groups, heuristic::Heuristic, sim::Simulation};
//!
//! let cfg = Config::default();
//! let q = groups::group_type("Q").unwrap();
//! let mut controller = Heuristic::new(&cfg, &q.assign(cfg.agents.explorers));
//! let mut sim = Simulation::new(&cfg, 7, 1, 0, 0, cfg.heuristic_fov_voxels());
//! sim.run(&mut controller, 200);
//! assert_eq!(sim.iteration(), 200);
//! ```

pub mod cli;
pub mod commands;
pub mod error;
pub mod evolution;
pub mod experiment;
pub mod groups;
pub mod heuristic;
pub mod memory;
pub mod ne;
pub mod neural;
pub mod parallel;
pub mod presets;
pub mod record;
pub mod resume;
pub mod rng;
pub mod sidecar;
pub mod sim;
pub mod spatial;
pub mod spec;
pub mod status;
pub mod world;
