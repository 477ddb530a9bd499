//! The stages of one mission, one file each, in the order a [`Mission`](crate::Mission) runs
//! them ([`Mission::step_increment`](crate::Mission::step_increment)):
//!
//! | stage | file | when |
//! | --- | --- | --- |
//! | launch | [`launch`] | once, when the mission is created |
//! | roster | [`roster`] | at each decision instant: drones join and leave |
//! | decide | [`decide`] | at each decision instant: the planner (or the outside) sets headings |
//! | plan the period | [`coast`] | after a decision: which drones can coast through the period |
//! | keep inside | [`boundary`] | every increment, per stepped drone: one that would leave the area turns |
//! | move | [`motion`] | every increment, per stepped drone (after keeping it inside): it flies straight on |
//! | detect | [`detect`] | every increment: who senses the target (then, after notify, false alarms) |
//! | notify | [`notify`] | every increment: routes to the base station (then for false alarms) |
//! | protocol | [`protocol`] | `network = "protocol"`: messages every increment, decisions from views, notification along own routes |
//! | coast | [`coast`] | at the end of a period: coasting drones fly it in one move |
//!
//! Each stage is a method on [`Mission`](crate::Mission) that reads and writes the mission's
//! state ([`Workspace`] holds the per-drone arrays). The per-increment stages are inlined into
//! the stepping loop: measured, that keeps the loop as fast as one hand-written function.

pub(crate) mod boundary;
pub(crate) mod coast;
pub(crate) mod decide;
pub(crate) mod detect;
pub(crate) mod launch;
pub(crate) mod motion;
pub(crate) mod notify;
pub(crate) mod protocol;
pub(crate) mod roster;

use crate::config::Config;
use crate::network::Network;
use crate::swarm::Swarm;

/// The per-drone state of a mission beyond the [`Swarm`] (who knows, timers, flight anchors),
/// and the scratch arrays of its stages, allocated once per mission.
pub(crate) struct Workspace {
    /// Positions at the start of the current increment.
    pub ox: Vec<f64>,
    pub oy: Vec<f64>,
    /// Positions at an instant of the current increment (route checks).
    pub ix: Vec<f64>,
    pub iy: Vec<f64>,
    /// Where in the current increment each drone first senses the target (fraction), or inf.
    pub hit: Vec<f64>,
    /// Increments in which each drone provably cannot reach the target's disc.
    pub far: Vec<u32>,
    /// Who knows of the target.
    pub knows: Vec<bool>,
    /// Who knows at the instant of the immediate check.
    pub senders: Vec<bool>,
    /// Who decides at this decision instant.
    pub due: Vec<bool>,
    /// Increments until each drone's next decision.
    pub timer: Vec<u32>,
    /// The headings of the next decision (the planner's, or the outside's).
    pub headings: Vec<f64>,
    /// Drones that fly the current period in one move (see [`coast`]).
    pub coasting: Vec<bool>,
    /// The other drones, stepped every increment.
    pub stepped: Vec<usize>,
    /// Anchor of each drone's straight flight: position and time of the period's start or of
    /// its last turn. Positions are always anchor + v (t - t_anchor), so that a drone moved
    /// once per period and one moved every increment land on the same bits.
    pub ax: Vec<f64>,
    pub ay: Vec<f64>,
    pub at: Vec<f64>,
    pub net: Network,
    /// Sensing range of each drone (m).
    pub sr: Vec<f64>,
    /// Speed, or top of the uniform speed draw, of each drone (m/s).
    pub vmax: Vec<f64>,
    /// Whether the drone takes part in the mission now (joined and not left).
    pub active: Vec<bool>,
    /// Whether the drone holds a false alarm.
    pub false_alarm: Vec<bool>,
}

impl Workspace {
    pub fn new(cfg: &Config) -> Self {
        let n = cfg.team.drones;
        Workspace {
            ox: vec![0.0; n],
            oy: vec![0.0; n],
            ix: vec![0.0; n],
            iy: vec![0.0; n],
            hit: vec![f64::INFINITY; n],
            far: vec![0; n],
            knows: vec![false; n],
            senders: vec![false; n],
            due: vec![false; n],
            timer: vec![0; n],
            headings: vec![0.0; n],
            coasting: vec![false; n],
            stepped: Vec::with_capacity(n),
            ax: vec![0.0; n],
            ay: vec![0.0; n],
            at: vec![0.0; n],
            net: Network::default(),
            sr: cfg
                .sensing
                .drone_sensing_ranges
                .clone()
                .unwrap_or_else(|| vec![cfg.sensing.sensing_range; n]),
            vmax: cfg.team.drone_speeds.clone().unwrap_or_else(|| vec![cfg.team.speed; n]),
            active: vec![true; n],
            false_alarm: vec![false; n],
        }
    }

    /// Every drone's position at time `t` of the current period, into `ix, iy`.
    pub fn positions_at(&mut self, s: &Swarm, t: f64) {
        // every slice cut to the team's size, so that the loop needs no bounds checks
        let n = s.len();
        let (ix, iy) = (&mut self.ix[..n], &mut self.iy[..n]);
        let (ax, ay, at) = (&self.ax[..n], &self.ay[..n], &self.at[..n]);
        let (speed, ux, uy) = (&s.speed[..n], &s.ux[..n], &s.uy[..n]);
        for i in 0..n {
            let d = speed[i] * (t - at[i]);
            ix[i] = ax[i] + d * ux[i];
            iy[i] = ay[i] + d * uy[i];
        }
    }

    /// Drone `i` flies straight on from where it is at time `t`.
    #[inline]
    pub fn anchor(&mut self, s: &Swarm, i: usize, t: f64) {
        self.ax[i] = s.x[i];
        self.ay[i] = s.y[i];
        self.at[i] = t;
    }
}
