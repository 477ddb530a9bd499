//! Coverage-based planner (paper Fig. 1): neighbours push each other apart with a force
//! inversely proportional to their distance; a pull along the current heading of magnitude
//! `1/r` keeps a drone from backtracking.

use super::{Known, Own, Planner, View};
use crate::config::{Config, NeighborRange};
use crate::math;
use crate::network::Grid;
use crate::rng::Rng;

#[derive(Clone, Debug, Default)]
pub struct Coverage {
    grid: Grid,
}

/// The pushes of the neighbours on one drone at `(xi, yi)`, added one neighbour at a time (in
/// the order given: the sum's rounding depends on it).
struct Pushes {
    xi: f64,
    yi: f64,
    r2: f64,
    fx: f64,
    fy: f64,
    any: bool,
}

impl Pushes {
    fn on((xi, yi): (f64, f64), range: f64) -> Self {
        Pushes {
            xi,
            yi,
            r2: range * range,
            fx: 0.0,
            fy: 0.0,
            any: false,
        }
    }

    /// The push of a drone at `(xj, yj)`, if it is within range.
    #[inline(always)]
    fn add(&mut self, xj: f64, yj: f64) {
        let dx = self.xi - xj;
        let dy = self.yi - yj;
        let d2 = dx * dx + dy * dy;
        if d2 <= self.r2 {
            self.any = true;
            if d2 > 0.0 {
                // (1/d) * unit(P_i - P_j) = (P_i - P_j) / d^2
                self.fx += dx / d2;
                self.fy += dy / d2;
            }
        }
    }

    /// The resultant `R_v` of a drone heading `(ux, uy)`, or `None` without a neighbour.
    fn resultant(&self, cfg: &Config, (ux, uy): (f64, f64)) -> Option<(f64, f64)> {
        if !self.any {
            return None;
        }
        let g = cfg.planners.repulsion_gain;
        let inv_r = 1.0 / cfg.sensing.sensing_range;
        Some((ux * inv_r + g * self.fx, uy * inv_r + g * self.fy))
    }
}

/// The heading along a resultant, `None` (keep the heading) without one or when it is zero.
fn heading_along(resultant: Option<(f64, f64)>) -> Option<f64> {
    resultant
        .filter(|&(rx, ry)| rx != 0.0 || ry != 0.0)
        .map(|(rx, ry)| math::atan2(ry, rx))
}

/// The neighbour range of the coverage rule.
fn neighbor_range(cfg: &Config) -> f64 {
    match cfg.planners.coverage_neighbor_range {
        NeighborRange::Comm => cfg.links.comm_range,
        NeighborRange::Sensing => cfg.sensing.sensing_range,
    }
}

impl Coverage {
    /// The coverage resultant `R_v` of drone `i` (unnormalised), or `None` when it has no
    /// neighbour within `range`. Shared with planners that blend it with other forces.
    pub fn resultant(&self, view: &View, i: usize, range: f64) -> Option<(f64, f64)> {
        let s = view.swarm;
        let mut pushes = Pushes::on((s.x[i], s.y[i]), range);
        self.grid.for_each_near(&s.x, &s.y, s.x[i], s.y[i], range, |j, xj, yj| {
            if j != i {
                pushes.add(xj, yj);
            }
        });
        pushes.resultant(view.cfg, (s.ux[i], s.uy[i]))
    }

    /// Prepare the neighbour grid for this snapshot; returns the neighbour range used.
    pub fn prepare(&mut self, view: &View) -> f64 {
        let range = neighbor_range(view.cfg);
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
            if let Some(h) = heading_along(self.resultant(view, i, range)) {
                headings[i] = h;
            }
        }
    }

    /// The rule reads the neighbours' positions only, and, while its grid is a plain scan,
    /// adds their pushes in index order: the order of the positions given.
    fn decides_from_positions(&self, _cfg: &Config, n: usize) -> bool {
        Grid::scans(n)
    }

    fn decide_from_positions(&mut self, cfg: &Config, me: Own, known: &Known) -> Option<f64> {
        let mut pushes = Pushes::on((me.x, me.y), neighbor_range(cfg));
        known.for_each(|x, y| pushes.add(x, y));
        heading_along(pushes.resultant(cfg, (me.ux, me.uy)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::swarm::Swarm;

    /// A drone's heading from the positions it knows is the one the rule gives on a picture of
    /// the swarm with those drones where it knows them and the others beyond every range, to
    /// the last bit (the pushes are added in the same order).
    #[test]
    fn the_heading_from_positions_is_the_heading_on_the_picture() {
        let cfg = Config::paper("coverage", 26);
        let mut draws = Rng::stream(9, 0, crate::rng::Purpose::Swarm);
        let mut uniform = move || draws.uniform();
        let far = -1e6;
        let mut planner = Coverage::default();
        let (mut turned, mut kept) = (0, 0);
        for _ in 0..500 {
            let n = 2 + (uniform() * 40.0) as usize;
            assert!(planner.decides_from_positions(&cfg, n));
            let mut s = Swarm::at(n, 0.0, 0.0);
            let i = (uniform() * n as f64) as usize;
            // the positions drone i knows, by index: the others beyond every range
            let (mut xs, mut ys) = (vec![far; n], vec![far; n]);
            for j in 0..n {
                // clustered, some exactly on top of each other, some unknown to drone i
                let (x, y) = (2000.0 + 1500.0 * uniform(), 2000.0 + 1500.0 * uniform());
                let (x, y) = if j > 0 && uniform() < 0.05 {
                    (s.x[j - 1], s.y[j - 1])
                } else {
                    (x, y)
                };
                let known = j == i || uniform() < 0.8;
                (s.x[j], s.y[j]) = if known { (x, y) } else { (far, far) };
                s.set_heading(j, 6.0 * uniform() - 3.0);
                if known && j != i {
                    (xs[j], ys[j]) = (x, y);
                }
            }
            let one = crate::planners::OneDue::new(n, i);
            let view = one.view(&cfg, &s, None);
            let mut headings = s.heading.clone();
            planner.decide(&view, &mut headings, &mut Rng::stream(1, 0, crate::rng::Purpose::Swarm));
            let me = Own::of(&s, i);
            let got = planner
                .decide_from_positions(&cfg, me, &Known::Positions(&xs, &ys))
                .unwrap_or(me.heading);
            assert_eq!(got.to_bits(), headings[i].to_bits(), "drone {i} of {n}");
            if got != s.heading[i] {
                turned += 1;
            } else {
                kept += 1;
            }
        }
        assert!(turned > 100 && kept > 10, "{turned} turned, {kept} kept their heading");
        // from a team the grid buckets, the order of the pushes is the grid's: not from positions
        assert!(!planner.decides_from_positions(&cfg, 200));
    }
}
