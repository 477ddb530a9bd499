//! swarmscout-core: drones that search a square area for a target and notify a base station
//! over multi-hop radio links (Balkan J. of Electrical & Computer Engineering 7(3), 2019).
//!
//! Pure Rust, no Python: the bindings live in `swarmscout-py`. The layout follows the
//! pipeline (see docs/architecture.md):
//!
//! - [`config`]: the scenario as the engine uses it; [`geometry`], [`rng`], [`math`]: the basics;
//! - [`swarm`]: drone state; [`target`]: the target; [`record`]: the per-run record and its
//!   columns;
//! - [`planners`]: one file per path planner; [`radio`]: which drones can talk;
//!   [`network`]: neighbour grids and route searches;
//! - [`mission`]: one steppable run, whose stages are the files of [`pipeline`];
//! - [`batch`]: Monte Carlo runs in parallel; [`recorder`]: a run frame by frame;
//! - [`vector`]: many missions stepped together with observations (learning environments);
//!   [`lockstep`]: many missions stepped together, decided outside (batched Python planners).

pub mod batch;
pub mod config;
pub mod geometry;
pub mod lockstep;
pub mod math;
pub mod mission;
pub mod network;
mod pipeline;
pub mod planners;
pub mod radio;
pub mod record;
pub mod recorder;
pub mod rng;
pub mod schema;
pub mod swarm;
pub mod target;
pub mod vector;

pub use batch::{run_batch, run_batch_until, run_batch_with, run_sequential_until, Stopped};
pub use config::Config;
pub use mission::{check_request, Mission, Options};
pub use record::{RunRecord, COLUMNS};
pub use recorder::{record_run, record_run_until, Frames};
pub use schema::ConfigError;
