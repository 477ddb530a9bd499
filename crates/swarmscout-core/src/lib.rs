//! swarmscout-core: drones that search a square area for a target and notify a base station
//! over multi-hop radio links (Balkan J. of Electrical & Computer Engineering 7(3), 2019).
//!
//! Pure Rust, no Python: the bindings live in `swarmscout-py`. One module per stage:
//! [`geometry`], [`swarm`], [`planners`], [`network`], [`mission`], [`rng`], [`runner`].

pub mod config;
pub mod geometry;
pub mod mission;
pub mod network;
pub mod planners;
pub mod rng;
pub mod runner;
pub mod swarm;

pub use config::Config;
pub use mission::RunRecord;
pub use runner::{run_batch, run_one, NoObserver, Observer};
