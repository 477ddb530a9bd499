//! Path planners. Each planner is one file implementing [`Planner`]; the `planners!` registry
//! below gathers the built-in ones into one enum, so the hot loop has no dynamic dispatch.
//! Adding a planner: one new file, its `mod`/`pub use` lines, and one line in the registry
//! (parameters it reads are scenario fields: one in [`Config`] and one in the Python
//! `Scenario`).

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
use crate::network::protocol::Model;
use crate::rng::Rng;
use crate::swarm::Swarm;

/// What a planner sees at a decision time: one snapshot of the swarm as the deciding drones
/// know it. With the ideal network that is the truth, for every due drone at once; with the
/// protocol network, one due drone's own view (the drones it heard of, as heard).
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
    /// Under `network = "protocol"`, the deciding drone's route: `next_hop[i]` is its next hop
    /// toward the BS (a drone, [`crate::network::protocol::BS_HOP`] or
    /// [`crate::network::protocol::NO_ROUTE`]); `None` with the ideal network, where planners
    /// search the routes over `swarm` themselves.
    pub next_hop: Option<&'a [i64]>,
}

/// One due drone as it is, for [`Planner::decide_from_positions`] and
/// [`Planner::keeps_heading`]: position (m), heading (rad), its unit vector, and speed (m/s).
#[derive(Clone, Copy, Debug)]
pub struct Own {
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub ux: f64,
    pub uy: f64,
    pub speed: f64,
}

impl Own {
    /// Drone `i` of `swarm` as it is.
    #[inline(always)]
    pub fn of(swarm: &Swarm, i: usize) -> Self {
        Own {
            x: swarm.x[i],
            y: swarm.y[i],
            heading: swarm.heading[i],
            ux: swarm.ux[i],
            uy: swarm.uy[i],
            speed: swarm.speed[i],
        }
    }
}

/// For tests: the scratch of a view in which one drone alone is due and none knows of the
/// target.
#[cfg(test)]
pub(crate) struct OneDue {
    due: Vec<bool>,
    knows: Vec<bool>,
}

#[cfg(test)]
impl OneDue {
    pub(crate) fn new(n: usize, i: usize) -> Self {
        let mut due = vec![false; n];
        due[i] = true;
        OneDue {
            due,
            knows: vec![false; n],
        }
    }

    /// The view of `swarm` at t = 0 (`next_hop`: as [`View::next_hop`]).
    pub(crate) fn view<'a>(&'a self, cfg: &'a Config, swarm: &'a Swarm, next_hop: Option<&'a [i64]>) -> View<'a> {
        View {
            cfg,
            t: 0.0,
            swarm,
            due: &self.due,
            knows: &self.knows,
            bs: cfg.bs(),
            next_hop,
        }
    }
}

/// The other drones' positions as one due drone knows them, for
/// [`Planner::decide_from_positions`].
pub enum Known<'a> {
    /// Every drone's position by index, those the drone knows nothing of (and the drone
    /// itself) beyond every range.
    Positions(&'a [f64], &'a [f64]),
    /// Drone `me`'s tables in the protocol model at `t`: the drones it holds a hello or a
    /// topology message of, where it heard them (moved on along the heard heading and speed
    /// when `dead_reckoning`).
    Tables {
        model: &'a Model,
        me: usize,
        t: f64,
        dead_reckoning: bool,
    },
}

impl Known<'_> {
    /// Calls `f(x, y)` for the drones known, in index order (the parked ones of
    /// [`Known::Positions`] included: they are no one's neighbours).
    #[inline(always)]
    pub fn for_each(&self, mut f: impl FnMut(f64, f64)) {
        match *self {
            Known::Positions(xs, ys) => xs.iter().zip(ys).for_each(|(&x, &y)| f(x, y)),
            Known::Tables {
                model,
                me,
                t,
                dead_reckoning,
            } => model.for_each_known(me, t, dead_reckoning, f),
        }
    }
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
    /// Whether, for a team of `n`, [`decide`](Planner::decide) reads nothing of the other
    /// drones but their positions and draws nothing, so that under the protocol network one
    /// drone's decision can be made from the positions it knows
    /// ([`decide_from_positions`](Planner::decide_from_positions)) without a picture of the
    /// whole swarm.
    fn decides_from_positions(&self, _cfg: &Config, _n: usize) -> bool {
        false
    }
    /// The new heading of drone `me`, the only one due, from the positions it knows of the
    /// others (`known`, in index order); `None` keeps its heading. The heading
    /// [`decide`](Planner::decide) gives on a picture of the swarm holding these positions.
    /// Called only when
    /// [`decides_from_positions`](Planner::decides_from_positions) is true.
    fn decide_from_positions(&mut self, _cfg: &Config, _me: Own, _known: &Known) -> Option<f64> {
        None
    }
    /// Under the protocol network, whether drone `me`, the only one due, keeps its heading
    /// whatever it knows of the others (so that its decision needs no picture of the swarm):
    /// [`decide`](Planner::decide) on any view of the swarm with `me` as it is leaves its
    /// heading as it is, and draws nothing.
    fn keeps_heading(&self, _cfg: &Config, _me: Own) -> bool {
        false
    }
    /// Under the protocol network, after [`keeps_heading`](Planner::keeps_heading) said no and
    /// before a picture of the swarm is made: whether drone `me`, the only one due, keeps its
    /// heading on the picture that what it knows (`known`: its tables, which name it) would
    /// make, drawing nothing. `false` when it does not, or cannot tell; [`decide`](Planner::decide) then
    /// follows for the same drone on that picture, and may use what this found.
    fn keeps_heading_known(&mut self, _cfg: &Config, _me: Own, _known: &Known) -> bool {
        false
    }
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
    fn decides_from_positions(&self, cfg: &Config, n: usize) -> bool {
        (**self).decides_from_positions(cfg, n)
    }
    fn decide_from_positions(&mut self, cfg: &Config, me: Own, known: &Known) -> Option<f64> {
        (**self).decide_from_positions(cfg, me, known)
    }
    fn keeps_heading(&self, cfg: &Config, me: Own) -> bool {
        (**self).keeps_heading(cfg, me)
    }
    fn keeps_heading_known(&mut self, cfg: &Config, me: Own, known: &Known) -> bool {
        (**self).keeps_heading_known(cfg, me, known)
    }
}

/// The registry of built-in planners: each line gives a planner's variant, its name in
/// scenarios and its type, and defines [`PlannerKind`] (names, parsing, construction) and
/// [`AnyPlanner`] (static dispatch, so the hot loop has no dynamic dispatch).
macro_rules! planners {
    ($($variant:ident => $name:literal, $ty:ty;)+) => {
        /// The built-in planners.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum PlannerKind {
            $($variant,)+
        }

        impl PlannerKind {
            pub const NAMES: &'static [&'static str] = &[$($name),+];

            pub fn from_name(name: &str) -> Result<Self, String> {
                match name {
                    $($name => Ok(Self::$variant),)+
                    other => Err(format!(
                        "planner: unknown planner `{other}`; known: {}",
                        Self::NAMES.join(", ")
                    )),
                }
            }

            pub fn build(self) -> AnyPlanner {
                match self {
                    $(Self::$variant => AnyPlanner::$variant(<$ty>::default()),)+
                }
            }
        }

        /// Static dispatch over the built-in planners.
        // built once per worker thread (rayon map_init), so the size of the largest variant is harmless
        #[allow(clippy::large_enum_variant)]
        pub enum AnyPlanner {
            $($variant($ty),)+
        }

        macro_rules! dispatch {
            ($self_:ident, $p:ident => $e:expr) => {
                match $self_ {
                    $(AnyPlanner::$variant($p) => $e,)+
                }
            };
        }
    };
}

planners! {
    Coverage => "coverage", Coverage;
    Connectivity => "connectivity", Connectivity;
    Static => "static", StaticNet;
    Hybrid => "hybrid", Hybrid;
    DetectThenDeliver => "detect_then_deliver", DetectThenDeliver;
    RandomDirection => "random_direction", RandomDirection;
    Lawnmower => "lawnmower", Lawnmower;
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
    fn decides_from_positions(&self, cfg: &Config, n: usize) -> bool {
        dispatch!(self, p => p.decides_from_positions(cfg, n))
    }
    fn decide_from_positions(&mut self, cfg: &Config, me: Own, known: &Known) -> Option<f64> {
        dispatch!(self, p => p.decide_from_positions(cfg, me, known))
    }
    fn keeps_heading(&self, cfg: &Config, me: Own) -> bool {
        dispatch!(self, p => p.keeps_heading(cfg, me))
    }
    fn keeps_heading_known(&mut self, cfg: &Config, me: Own, known: &Known) -> bool {
        dispatch!(self, p => p.keeps_heading_known(cfg, me, known))
    }
}
