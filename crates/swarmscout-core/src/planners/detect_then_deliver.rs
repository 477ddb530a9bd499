//! Detect-then-deliver: coverage-based planning (paper Fig. 1) until the drone knows of the
//! target, then it seeks a route to the BS: it heads for its next hop in the current routing
//! table (shortest-hop routes at the current positions), or for the BS when it has no route.
//! It reacts to detection: its trajectories depend on who knows. Under the protocol network
//! the next hop is the drone's own route table's.
//!
//! With `info = "component"` the drone also counts as knowing when it is connected, now, to
//! a drone that knows (the engine spreads knowledge only when it checks for a route).

use super::{Coverage, Planner, View};
use crate::config::{Info, NextHopTie};
use crate::math;
use crate::network::Network;
use crate::radio::Disc;
use crate::rng::Rng;

#[derive(Clone, Debug, Default)]
pub struct DetectThenDeliver {
    coverage: Coverage,
    net: Network,
    knows: Vec<bool>,
}

impl Planner for DetectThenDeliver {
    fn reacts_to_detection(&self) -> bool {
        true
    }

    fn decide(&mut self, view: &View, headings: &mut [f64], rng: &mut Rng) {
        let s = view.swarm;
        let cfg = view.cfg;
        self.knows.clear();
        self.knows.extend_from_slice(view.knows);
        if !self.knows.iter().any(|&k| k) {
            return self.coverage.decide(view, headings, rng);
        }
        if cfg.notify.info == Info::Component {
            self.net.spread(&s.x, &s.y, &Disc::of(cfg), &mut self.knows);
        }
        let range = self.coverage.prepare(view);
        let links = Disc::of(cfg);
        self.net.hops_to_bs(&s.x, &s.y, &links);
        let nearest = cfg.planners.next_hop_tie == NextHopTie::Nearest;
        let (bx, by) = view.bs;
        for i in 0..s.len() {
            if !view.due[i] {
                continue;
            }
            if self.knows[i] {
                // the drone's own route table under the protocol network; the routes over
                // the snapshot otherwise
                let hop = match view.next_hop {
                    Some(table) => usize::try_from(table[i]).ok(),
                    None => self
                        .net
                        .next_hop(i, &s.x, &s.y, cfg.links.comm_range, nearest)
                        .flatten(),
                };
                let (gx, gy) = match hop {
                    Some(j) => (s.x[j], s.y[j]),
                    None => (bx, by),
                };
                let (dx, dy) = (gx - s.x[i], gy - s.y[i]);
                if dx != 0.0 || dy != 0.0 {
                    headings[i] = math::atan2(dy, dx);
                }
            } else if let Some((rx, ry)) = self.coverage.resultant(view, i, range) {
                if rx != 0.0 || ry != 0.0 {
                    headings[i] = math::atan2(ry, rx);
                }
            }
        }
    }
}
