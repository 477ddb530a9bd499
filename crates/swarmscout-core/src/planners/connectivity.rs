//! Connectivity-based planner (paper Fig. 2): a drone that will lose its route to the BS
//! within one period turns toward the last contact point of the node it should stay with.

use super::{Planner, View};
use crate::config::{LastContactPoint, NextHopTie, PredictBoundary, PredictMoves};
use crate::geometry::{contact_time, dist2};
use crate::network::Network;
use crate::radio::Disc;
use crate::rng::Rng;
use crate::swarm::Swarm;

/// Tries of the A_s draw before heading straight for the BS.
const MAX_DRAWS: usize = 64;

/// What the connectivity rule asks of one drone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Choice {
    /// Keep the current heading (route in R_next, or isolated).
    Keep,
    /// Take this heading (the random draw toward the BS's coverage disc).
    Heading(f64),
    /// Blend the current heading with a unit pull toward this point (the last contact point).
    Pull(f64, f64),
}

#[derive(Clone, Debug, Default)]
pub struct Connectivity {
    next: Network,
    plus: Network,
    current: Network,
    nx: Vec<f64>,
    ny: Vec<f64>,
    px: Vec<f64>,
    py: Vec<f64>,
}

fn predict(s: &Swarm, dt: f64, side: f64, clip: bool, only: Option<&[bool]>, ox: &mut Vec<f64>, oy: &mut Vec<f64>) {
    ox.clear();
    oy.clear();
    for i in 0..s.len() {
        let moves = only.is_none_or(|m| m[i]);
        let (mut x, mut y) = (s.x[i], s.y[i]);
        if moves {
            x += s.speed[i] * dt * s.ux[i];
            y += s.speed[i] * dt * s.uy[i];
            if clip {
                x = x.clamp(0.0, side);
                y = y.clamp(0.0, side);
            }
        }
        ox.push(x);
        oy.push(y);
    }
}

/// `angle(Theta_c + unit(p - P_i))`; the pull is dropped where `p = P_i`.
pub fn pull_heading(s: &Swarm, i: usize, p: (f64, f64)) -> f64 {
    let dx = p.0 - s.x[i];
    let dy = p.1 - s.y[i];
    let d = (dx * dx + dy * dy).sqrt();
    if d <= 1e-12 {
        return s.heading[i];
    }
    let sx = s.ux[i] + dx / d;
    let sy = s.uy[i] + dy / d;
    if sx.abs() < 1e-12 && sy.abs() < 1e-12 {
        // pull exactly opposite to the heading: follow the pull
        return dy.atan2(dx);
    }
    sy.atan2(sx)
}

impl Connectivity {
    /// Build R_next, R+ and the current neighbour grid for this snapshot (all drones moving).
    pub fn prepare(&mut self, view: &View) {
        let cfg = view.cfg;
        let links = Disc::of(cfg);
        let clip = cfg.predict_boundary == PredictBoundary::Clip;
        let s = view.swarm;
        self.current.grid.build(&s.x, &s.y, cfg.comm_range);
        if cfg.predict_moves == PredictMoves::All {
            predict(
                s,
                cfg.decision_period,
                cfg.area_side,
                clip,
                None,
                &mut self.nx,
                &mut self.ny,
            );
            self.next.hops_to_bs(&self.nx, &self.ny, &links);
            predict(s, cfg.time_step, cfg.area_side, clip, None, &mut self.px, &mut self.py);
            self.plus.hops_to_bs(&self.px, &self.py, &links);
        }
    }

    /// Table I reading: rebuild R_next and R+ for drone `i`, moving only `i` and its current
    /// neighbours.
    fn prepare_for(&mut self, view: &View, i: usize, moving: &mut Vec<bool>) {
        let cfg = view.cfg;
        let s = view.swarm;
        let links = Disc::of(cfg);
        let clip = cfg.predict_boundary == PredictBoundary::Clip;
        moving.clear();
        moving.resize(s.len(), false);
        moving[i] = true;
        let rc2 = cfg.comm_range * cfg.comm_range;
        self.current
            .grid
            .for_each_candidate(s.x[i], s.y[i], cfg.comm_range, |j| {
                if dist2(s.x[i], s.y[i], s.x[j], s.y[j]) <= rc2 {
                    moving[j] = true;
                }
            });
        predict(
            s,
            cfg.decision_period,
            cfg.area_side,
            clip,
            Some(moving),
            &mut self.nx,
            &mut self.ny,
        );
        self.next.hops_to_bs(&self.nx, &self.ny, &links);
        predict(
            s,
            cfg.time_step,
            cfg.area_side,
            clip,
            Some(moving),
            &mut self.px,
            &mut self.py,
        );
        self.plus.hops_to_bs(&self.px, &self.py, &links);
    }

    /// The last contact point with drone `j`.
    fn lcp(&self, view: &View, i: usize, j: usize) -> (f64, f64) {
        let s = view.swarm;
        if view.cfg.last_contact_point == LastContactPoint::NeighborPosition {
            return (s.x[j], s.y[j]);
        }
        let (vix, viy) = s.velocity(i);
        let (vjx, vjy) = s.velocity(j);
        let tc = contact_time(
            s.x[j] - s.x[i],
            s.y[j] - s.y[i],
            vjx - vix,
            vjy - viy,
            view.cfg.comm_range,
        );
        if tc.is_finite() {
            (s.x[j] + vjx * tc, s.y[j] + vjy * tc)
        } else {
            (s.x[j], s.y[j])
        }
    }

    /// `max_contact_id`: the current neighbour with the longest contact time (ties: lowest index).
    fn max_contact(&self, view: &View, i: usize) -> Option<usize> {
        let s = view.swarm;
        let rc = view.cfg.comm_range;
        let (vix, viy) = s.velocity(i);
        let mut best: Option<(f64, usize)> = None;
        self.current.grid.for_each_candidate(s.x[i], s.y[i], rc, |j| {
            if j == i || dist2(s.x[i], s.y[i], s.x[j], s.y[j]) > rc * rc {
                return;
            }
            let (vjx, vjy) = s.velocity(j);
            let tc = contact_time(s.x[j] - s.x[i], s.y[j] - s.y[i], vjx - vix, vjy - viy, rc);
            let better = match best {
                None => true,
                Some((bt, bj)) => tc > bt || (tc == bt && j < bj),
            };
            if better {
                best = Some((tc, j));
            }
        });
        best.map(|(_, j)| j)
    }

    /// The connectivity rule for drone `i` (after [`prepare`](Self::prepare)).
    pub fn choose(&self, view: &View, i: usize, rng: &mut Rng) -> Choice {
        let cfg = view.cfg;
        let s = view.swarm;
        if self.next.hops[i] >= 0 {
            return Choice::Keep;
        }
        let (bx, by) = view.bs;
        let rb2 = cfg.bs_range * cfg.bs_range;
        if dist2(s.x[i], s.y[i], bx, by) <= rb2 {
            let reach = s.speed[i] * cfg.decision_period;
            for _ in 0..MAX_DRAWS {
                let th = rng.angle();
                let (sn, cs) = th.sin_cos();
                if dist2(s.x[i] + reach * cs, s.y[i] + reach * sn, bx, by) <= rb2 {
                    return Choice::Heading(th);
                }
            }
            return Choice::Heading((by - s.y[i]).atan2(bx - s.x[i]));
        }
        if self.plus.hops[i] >= 0 {
            let nearest = cfg.next_hop_tie == NextHopTie::Nearest;
            return match self.plus.next_hop(i, &self.px, &self.py, cfg.comm_range, nearest) {
                Some(None) => Choice::Pull(bx, by),
                Some(Some(j)) => {
                    let p = self.lcp(view, i, j);
                    Choice::Pull(p.0, p.1)
                }
                None => Choice::Keep,
            };
        }
        match self.max_contact(view, i) {
            Some(j) => {
                let p = self.lcp(view, i, j);
                Choice::Pull(p.0, p.1)
            }
            None => Choice::Keep,
        }
    }

    /// Run the rule for every due drone, calling `apply(i, choice)`.
    pub fn for_each_choice(&mut self, view: &View, rng: &mut Rng, mut apply: impl FnMut(usize, Choice)) {
        let per_drone = view.cfg.predict_moves == PredictMoves::Neighbors;
        self.prepare(view);
        let mut moving = Vec::new();
        for i in 0..view.swarm.len() {
            if !view.due[i] {
                continue;
            }
            if per_drone {
                self.prepare_for(view, i, &mut moving);
            }
            apply(i, self.choose(view, i, rng));
        }
    }
}

impl Planner for Connectivity {
    fn decide(&mut self, view: &View, headings: &mut [f64], rng: &mut Rng) {
        let s = view.swarm;
        self.for_each_choice(view, rng, |i, c| match c {
            Choice::Keep => {}
            Choice::Heading(th) => headings[i] = th,
            Choice::Pull(x, y) => headings[i] = pull_heading(s, i, (x, y)),
        });
    }
}
