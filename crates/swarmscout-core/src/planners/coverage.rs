//! Coverage-based planner (paper Fig. 1): neighbours push each other apart with a force
//! inversely proportional to their distance; a pull along the current heading of magnitude
//! `1/r` keeps a drone from backtracking.

use super::{Planner, View};
use crate::config::NeighborRange;
use crate::math;
use crate::network::Grid;
use crate::rng::Rng;

#[derive(Clone, Debug, Default)]
pub struct Coverage {
    grid: Grid,
}

impl Coverage {
    /// The coverage resultant `R_v` of drone `i` (unnormalised), or `None` when it has no
    /// neighbour within `range`. Shared with planners that blend it with other forces.
    pub fn resultant(&self, view: &View, i: usize, range: f64) -> Option<(f64, f64)> {
        let s = view.swarm;
        let cfg = view.cfg;
        let r2 = range * range;
        let (xi, yi) = (s.x[i], s.y[i]);
        let mut any = false;
        let (mut fx, mut fy) = (0.0, 0.0);
        self.grid.for_each_near(&s.x, &s.y, xi, yi, range, |j, xj, yj| {
            if j == i {
                return;
            }
            let dx = xi - xj;
            let dy = yi - yj;
            let d2 = dx * dx + dy * dy;
            if d2 <= r2 {
                any = true;
                if d2 > 0.0 {
                    // (1/d) * unit(P_i - P_j) = (P_i - P_j) / d^2
                    fx += dx / d2;
                    fy += dy / d2;
                }
            }
        });
        if !any {
            return None;
        }
        let g = cfg.planners.repulsion_gain;
        let inv_r = 1.0 / cfg.sensing.sensing_range;
        Some((s.ux[i] * inv_r + g * fx, s.uy[i] * inv_r + g * fy))
    }

    /// Prepare the neighbour grid for this snapshot; returns the neighbour range used.
    pub fn prepare(&mut self, view: &View) -> f64 {
        let range = match view.cfg.planners.coverage_neighbor_range {
            NeighborRange::Comm => view.cfg.links.comm_range,
            NeighborRange::Sensing => view.cfg.sensing.sensing_range,
        };
        self.grid.build(&view.swarm.x, &view.swarm.y, range);
        range
    }
}

impl Planner for Coverage {
    fn decide(&mut self, view: &View, headings: &mut [f64], _rng: &mut Rng) {
        let range = self.prepare(view);
        for i in 0..view.swarm.len() {
            if !view.due[i] {
                continue;
            }
            if let Some((rx, ry)) = self.resultant(view, i, range) {
                if rx != 0.0 || ry != 0.0 {
                    headings[i] = math::atan2(ry, rx);
                }
            }
        }
    }
}
