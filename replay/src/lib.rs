//! Replay of recorded redrock runs as rerun recordings: the 3D swarm (explorers coloured by
//! activity, valued rocks changing colour when evaluated and delivered, delivery chains),
//! time series of RRVG, energy and activity shares, the event log, and for evolution runs
//! the deployed team's composition per generation. Reads only through the typed reader of
//! `redrock-schemas`; writes with the `rerun` SDK (version [`export::RERUN_VERSION`]).
//!
//! Entity paths and timelines are a contract, like the MCAP topics:
//!
//! ```
//! use redrock_replay::display::ACTIVITIES;
//! use redrock_replay::scene::{paths, TIMELINE_ITERATION};
//!
//! assert_eq!(paths::AGENTS, "world/agents");
//! assert_eq!(TIMELINE_ITERATION, "iteration");
//! // Class ids of agents are the `Activity` values of the log schema.
//! assert_eq!(ACTIVITIES[redrock_schemas::proto::Activity::Communicate as usize].0, "communicate");
//! ```

pub mod blueprint;
pub mod catalog;
pub mod cli;
pub mod commands;
pub mod display;
pub mod epoch;
pub mod error;
pub mod export;
pub mod foxglove;
pub mod scene;
