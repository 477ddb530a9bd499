//! Centralised lawn-mower (boustrophedon) sweep, a baseline: the area is cut into `N` vertical
//! strips of width `L / N`, one per drone. Drone `i` flies from the BS to its strip and sweeps
//! it in vertical lanes, turning at the strip's ends; after the last lane it sweeps back the
//! way it came (and so on until the mission ends).
//!
//! Geometry (computed in `init`, so the plan is known to everyone before take-off):
//! - a strip of width `w` holds `n = ceil(w / 2r')` lanes at its `n` evenly spaced centres, so
//!   lanes are `s = w / n <= 2r'` apart and every point of the strip is within `s / 2` of a
//!   lane (`r' = sqrt(r^2 - (V t_s)^2)`, a hair below `r`: see the margin below);
//! - lanes run between `y = m` and `y = L - m` with `m = sqrt(r^2 - (s/2)^2)`, so the sensing
//!   disc at a lane's end still reaches the strip's corners;
//! - every waypoint stays at least one decision's travel (`V t_s`) inside the area, so the
//!   engine's boundary rule never has to turn a drone;
//! - the first lane is the one nearest the BS (strips left of the BS sweep leftward, the
//!   others rightward); even strips start at the bottom end, odd ones at the top.
//!
//! At each decision a drone heads for its current waypoint. Decisions only come every `t_s`,
//! so a waypoint counts as reached when the drone is within half a decision's travel of it
//! (`speed * t_s / 2`): turning then misses it by at most that much, whereas waiting would
//! overshoot by more (a threshold of one increment's travel would make a drone that arrives
//! between two decisions oscillate around the waypoint for ever).

use super::{Planner, View};
use crate::config::Config;
use crate::math;
use crate::rng::Rng;
use crate::swarm::Swarm;

#[derive(Clone, Debug, Default)]
pub struct Lawnmower {
    /// Waypoints of every drone's plan.
    plans: Vec<Vec<(f64, f64)>>,
    /// Index of each drone's current waypoint.
    index: Vec<usize>,
    /// Direction each drone walks its plan in (+1 forward, -1 back).
    forward: Vec<bool>,
}

/// The waypoints (lane corners) of drone `i` of `n` over an `side` x `side` area.
pub fn plan(side: f64, n: usize, i: usize, sensing_range: f64, margin: f64) -> Vec<(f64, f64)> {
    let w = side / n as f64;
    let a = w * i as f64;
    let margin = margin.min(side / 2.0);
    let r2 = sensing_range * sensing_range;
    // half-spacing that leaves the lane ends at least `margin` inside
    let half = (r2 - margin * margin).max(r2 / 4.0).sqrt();
    let lanes = ((w / (2.0 * half)) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
    let s = w / lanes as f64;
    let end = (sensing_range * sensing_range - s * s / 4.0)
        .max(0.0)
        .sqrt()
        .clamp(margin, side / 2.0);
    let (y0, y1) = (end, side - end);
    let mut xs: Vec<f64> = (0..lanes)
        .map(|k| (a + (k as f64 + 0.5) * s).clamp(margin, side - margin))
        .collect();
    if a + w / 2.0 < side / 2.0 {
        xs.reverse();
    }
    let mut bottom = i.is_multiple_of(2);
    let mut out = Vec::with_capacity(2 * lanes);
    for x in xs {
        let (first, second) = if bottom { (y0, y1) } else { (y1, y0) };
        out.push((x, first));
        out.push((x, second));
        bottom = !bottom;
    }
    out
}

impl Lawnmower {
    /// Drone `i` at `(x, y)`: advance past the waypoints within `tol`, and return the one to
    /// head for (`None`: every waypoint is within `tol`, keep the heading).
    pub fn waypoint(&mut self, i: usize, x: f64, y: f64, tol: f64) -> Option<(f64, f64)> {
        let plan = &self.plans[i];
        let len = plan.len();
        for _ in 0..=len {
            let (wx, wy) = plan[self.index[i]];
            let (dx, dy) = (wx - x, wy - y);
            if dx * dx + dy * dy > tol * tol {
                return Some((wx, wy));
            }
            if len == 1 {
                return None;
            }
            // walk on; turn back at either end of the plan
            if self.forward[i] && self.index[i] + 1 == len {
                self.forward[i] = false;
            } else if !self.forward[i] && self.index[i] == 0 {
                self.forward[i] = true;
            }
            if self.forward[i] {
                self.index[i] += 1;
            } else {
                self.index[i] -= 1;
            }
        }
        None
    }

    /// Set up the plans of `n` drones (and forget any progress).
    pub fn reset(&mut self, cfg: &Config, n: usize) {
        let margin = cfg.team.speed * cfg.decision_steps() as f64 * cfg.timing.time_step;
        self.plans = (0..n)
            .map(|i| plan(cfg.world.area_side, n, i, cfg.sensing.sensing_range, margin))
            .collect();
        self.index = vec![0; n];
        self.forward = vec![true; n];
    }
}

impl Planner for Lawnmower {
    fn init(&mut self, cfg: &Config, swarm: &mut Swarm, _rng: &mut Rng) {
        self.reset(cfg, swarm.len());
    }

    fn decide(&mut self, view: &View, headings: &mut [f64], _rng: &mut Rng) {
        let s = view.swarm;
        let dt = view.cfg.decision_steps() as f64 * view.cfg.timing.time_step;
        for (i, h) in headings.iter_mut().enumerate() {
            if !view.due[i] {
                continue;
            }
            let tol = 0.5 * s.speed[i] * dt;
            if let Some((wx, wy)) = self.waypoint(i, s.x[i], s.y[i], tol) {
                *h = math::atan2(wy - s.y[i], wx - s.x[i]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::test_config;

    #[test]
    fn plans_stay_inside_and_cover_the_strips() {
        let cfg = test_config();
        let side = cfg.world.area_side;
        let r = cfg.sensing.sensing_range;
        for n in [1usize, 3, 4, 6, 26] {
            let plans: Vec<_> = (0..n).map(|i| plan(side, n, i, r, 10.0)).collect();
            for p in &plans {
                assert!(!p.is_empty() && p.len().is_multiple_of(2));
                for &(x, y) in p {
                    assert!(
                        (10.0..=side - 10.0).contains(&x) && (10.0..=side - 10.0).contains(&y),
                        "{n}: {x} {y}"
                    );
                }
                // lanes are vertical, consecutive lanes joined at the same end
                for k in (0..p.len()).step_by(2) {
                    assert_eq!(p[k].0, p[k + 1].0);
                    if k + 2 < p.len() {
                        assert_eq!(p[k + 1].1, p[k + 2].1);
                    }
                }
            }
            // every point of a grid is within r of some segment of some plan
            let seg_dist = |px: f64, py: f64, a: (f64, f64), b: (f64, f64)| {
                let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                let l2 = dx * dx + dy * dy;
                let t = if l2 > 0.0 {
                    (((px - a.0) * dx + (py - a.1) * dy) / l2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                math::hypot(px - a.0 - t * dx, py - a.1 - t * dy)
            };
            for gx in 0..=40 {
                for gy in 0..=40 {
                    let (px, py) = (gx as f64 * side / 40.0, gy as f64 * side / 40.0);
                    let best = plans
                        .iter()
                        .flat_map(|p| p.windows(2).map(|w| seg_dist(px, py, w[0], w[1])))
                        .fold(f64::INFINITY, f64::min);
                    assert!(
                        best <= r * (1.0 + 1e-9),
                        "{n} drones: ({px}, {py}) is {best} m from every lane"
                    );
                }
            }
        }
    }

    #[test]
    fn first_lane_is_nearest_the_bs() {
        let p = plan(4000.0, 2, 0, 600.0, 10.0);
        // strip [0, 2000] holds 2 lanes at 500 and 1500: the sweep starts at 1500, bottom end
        assert_eq!(p.len(), 4);
        assert_eq!(p[0].0, 1500.0);
        assert_eq!(p[2].0, 500.0);
        assert!(p[0].1 < p[1].1);
        let q = plan(4000.0, 2, 1, 600.0, 10.0);
        assert_eq!(q[0].0, 2500.0);
        assert!(q[0].1 > q[1].1);
    }

    #[test]
    fn waypoints_advance_when_reached_and_ping_pong() {
        let cfg = test_config();
        let mut m = Lawnmower::default();
        m.reset(&cfg, 2);
        let p = m.plans[0].clone();
        // far from the first waypoint: head for it
        assert_eq!(m.waypoint(0, 2000.0, 2000.0, 5.0), Some(p[0]));
        assert_eq!(m.index[0], 0);
        // within the tolerance: skip to the next
        assert_eq!(m.waypoint(0, p[0].0 + 3.0, p[0].1, 5.0), Some(p[1]));
        assert_eq!(m.index[0], 1);
        // just outside the tolerance: keep it
        assert_eq!(m.waypoint(0, p[1].0, p[1].1 - 5.5, 5.0), Some(p[1]));
        // walk to the end, then back
        for k in 1..p.len() - 1 {
            assert_eq!(m.waypoint(0, p[k].0, p[k].1, 5.0), Some(p[k + 1]));
        }
        let last = p.len() - 1;
        assert_eq!(m.waypoint(0, p[last].0, p[last].1, 5.0), Some(p[last - 1]));
        assert!(!m.forward[0]);
        assert_eq!(m.index[0], p.len() - 2);
        // the other drone's progress is its own
        assert_eq!(m.index[1], 0);
        // a reset forgets progress
        m.reset(&cfg, 2);
        assert_eq!((m.index[0], m.forward[0]), (0, true));
    }

    #[test]
    fn a_single_waypoint_within_reach_keeps_the_heading() {
        let mut m = Lawnmower {
            plans: vec![vec![(5.0, 5.0)]],
            index: vec![0],
            forward: vec![true],
        };
        assert_eq!(m.waypoint(0, 5.0, 5.0, 1.0), None);
        assert_eq!(m.waypoint(0, 50.0, 5.0, 1.0), Some((5.0, 5.0)));
    }
}
