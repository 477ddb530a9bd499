//! Path planners. Each planner is one file implementing [`Planner`]; [`PlannerKind`] gathers
//! the built-in ones into one enum, so the hot loop has no dynamic dispatch. Adding a planner:
//! one new file, one variant below, one name in [`PlannerKind::NAMES`].

mod connectivity;
mod coverage;
mod detect_then_deliver;
mod hybrid;
mod lawnmower;
mod random_direction;
mod static_net;

pub use connectivity::{pull_heading, Choice, Connectivity};
pub use coverage::Coverage;
pub use detect_then_deliver::DetectThenDeliver;
pub use hybrid::Hybrid;
pub use lawnmower::Lawnmower;
pub use random_direction::RandomDirection;
pub use static_net::StaticNet;

use crate::config::Config;
use crate::rng::Rng;
use crate::swarm::Swarm;

/// What a planner sees at a decision time: one snapshot of the whole swarm.
pub struct View<'a> {
    pub cfg: &'a Config,
    /// Mission time (s).
    pub t: f64,
    pub swarm: &'a Swarm,
    /// Drones that decide now (all of them, unless timers were reset by boundary turns).
    pub due: &'a [bool],
    /// Drones that know of the target (only meaningful to planners that react to detection).
    pub knows: &'a [bool],
    /// Base station position.
    pub bs: (f64, f64),
}

/// A distributed path planner: every drone runs it at its decision times.
pub trait Planner {
    /// Whether decisions depend on who knows of the target. The engine may assume that the
    /// trajectories do not depend on the target only for planners that return `false`.
    fn reacts_to_detection(&self) -> bool {
        false
    }
    /// Whether the drones never move (the run is decided at the target's appearance).
    fn is_static(&self) -> bool {
        false
    }
    /// Called once at the start of every run, after the engine has placed the drones at the
    /// BS with their launch headings and speeds; may change them and must reset any state.
    fn init(&mut self, _cfg: &Config, _swarm: &mut Swarm, _rng: &mut Rng) {}
    /// Write the new heading (rad) of every due drone into `headings` (prefilled with the
    /// current headings). Draw randomness only from `rng`.
    fn decide(&mut self, view: &View, headings: &mut [f64], rng: &mut Rng);
}

/// A planner borrowed for one run (batches reuse one planner per thread).
impl<P: Planner + ?Sized> Planner for &mut P {
    fn reacts_to_detection(&self) -> bool {
        (**self).reacts_to_detection()
    }
    fn is_static(&self) -> bool {
        (**self).is_static()
    }
    fn init(&mut self, cfg: &Config, swarm: &mut Swarm, rng: &mut Rng) {
        (**self).init(cfg, swarm, rng)
    }
    fn decide(&mut self, view: &View, headings: &mut [f64], rng: &mut Rng) {
        (**self).decide(view, headings, rng)
    }
}

/// The built-in planners.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlannerKind {
    Coverage,
    Connectivity,
    Static,
    Hybrid,
    DetectThenDeliver,
    RandomDirection,
    Lawnmower,
}

impl PlannerKind {
    pub const NAMES: [&'static str; 7] = [
        "coverage",
        "connectivity",
        "static",
        "hybrid",
        "detect_then_deliver",
        "random_direction",
        "lawnmower",
    ];

    pub fn from_name(name: &str) -> Result<Self, String> {
        match name {
            "coverage" => Ok(Self::Coverage),
            "connectivity" => Ok(Self::Connectivity),
            "static" => Ok(Self::Static),
            "hybrid" => Ok(Self::Hybrid),
            "detect_then_deliver" => Ok(Self::DetectThenDeliver),
            "random_direction" => Ok(Self::RandomDirection),
            "lawnmower" => Ok(Self::Lawnmower),
            other => Err(format!(
                "planner: unknown planner `{other}`; known: {}",
                Self::NAMES.join(", ")
            )),
        }
    }

    pub fn build(self) -> AnyPlanner {
        match self {
            Self::Coverage => AnyPlanner::Coverage(Coverage::default()),
            Self::Connectivity => AnyPlanner::Connectivity(Connectivity::default()),
            Self::Static => AnyPlanner::Static(StaticNet),
            Self::Hybrid => AnyPlanner::Hybrid(Hybrid::default()),
            Self::DetectThenDeliver => AnyPlanner::DetectThenDeliver(DetectThenDeliver::default()),
            Self::RandomDirection => AnyPlanner::RandomDirection(RandomDirection),
            Self::Lawnmower => AnyPlanner::Lawnmower(Lawnmower::default()),
        }
    }
}

/// Static dispatch over the built-in planners.
// built once per worker thread (rayon map_init), so the size of the largest variant is harmless
#[allow(clippy::large_enum_variant)]
pub enum AnyPlanner {
    Coverage(Coverage),
    Connectivity(Connectivity),
    Static(StaticNet),
    Hybrid(Hybrid),
    DetectThenDeliver(DetectThenDeliver),
    RandomDirection(RandomDirection),
    Lawnmower(Lawnmower),
}

macro_rules! dispatch {
    ($self:ident, $p:ident => $e:expr) => {
        match $self {
            AnyPlanner::Coverage($p) => $e,
            AnyPlanner::Connectivity($p) => $e,
            AnyPlanner::Static($p) => $e,
            AnyPlanner::Hybrid($p) => $e,
            AnyPlanner::DetectThenDeliver($p) => $e,
            AnyPlanner::RandomDirection($p) => $e,
            AnyPlanner::Lawnmower($p) => $e,
        }
    };
}

impl Planner for AnyPlanner {
    fn reacts_to_detection(&self) -> bool {
        dispatch!(self, p => p.reacts_to_detection())
    }
    fn is_static(&self) -> bool {
        dispatch!(self, p => p.is_static())
    }
    fn init(&mut self, cfg: &Config, swarm: &mut Swarm, rng: &mut Rng) {
        dispatch!(self, p => p.init(cfg, swarm, rng))
    }
    fn decide(&mut self, view: &View, headings: &mut [f64], rng: &mut Rng) {
        dispatch!(self, p => p.decide(view, headings, rng))
    }
}
