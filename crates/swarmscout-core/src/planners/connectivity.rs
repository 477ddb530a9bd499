//! Connectivity-based planner (paper Fig. 2): a drone that will lose its route to the BS
//! within one period turns toward the last contact point of the node it should stay with.

use super::{Known, Own, Planner, View};
use crate::config::{LastContactPoint, NextHopTie, PredictBoundary, PredictMoves};
use crate::geometry::{contact_time, dist2};
use crate::math;
use crate::network::{Grid, Network};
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

/// The planner's buffers. One neighbour grid per decision serves every query: it is built on
/// the current positions and rebound ([`crate::network::Grid::rebind`]) to the predicted ones.
#[derive(Clone, Debug, Default)]
pub struct Connectivity {
    /// The grid of the current positions; after [`prepare`](Self::prepare) its hop counts are
    /// those of R+.
    net: Network,
    /// Hop counts of R_next (under one drone's own view only its entry, >= 0 when it has a route).
    next_hops: Vec<i32>,
    nx: Vec<f64>,
    ny: Vec<f64>,
    px: Vec<f64>,
    py: Vec<f64>,
    /// Table I reading: the drones that move in the current drone's predictions (it and its
    /// neighbours); every other entry of `nx, ny, px, py` is the drone's current position.
    moving: Vec<usize>,
    /// One drone's own view: the drone whose R+ is still to be searched, when its rule needs
    /// it (most decisions keep their heading on R_next and never do).
    plus_pending: Option<usize>,
    /// One drone's own view: the drone that [`Planner::keeps_heading_known`] found without a
    /// route in R_next, and the instant (its bits), so that the decision that follows need
    /// not search it again (a decision of that drone at another instant searches).
    no_next_route: Option<(usize, u64)>,
}

/// Drone `i`'s position `dt` ahead flying straight (clipped to the area under the `clip`
/// reading).
#[inline(always)]
fn ahead(s: &Swarm, i: usize, dt: f64, side: f64, clip: bool) -> (f64, f64) {
    ahead_of(Own::of(s, i), dt, side, clip)
}

/// [`ahead`] for one drone as it is.
#[inline(always)]
fn ahead_of(me: Own, dt: f64, side: f64, clip: bool) -> (f64, f64) {
    let x = me.x + me.speed * dt * me.ux;
    let y = me.y + me.speed * dt * me.uy;
    (clipped(x, me.speed, side, clip), clipped(y, me.speed, side, clip))
}

/// A predicted coordinate `p` of a drone of speed `v`, clipped to the area under the `clip`
/// reading. A drone that does not move is not clipped: a flying drone that stands still is in
/// the area, where clipping changes nothing, and a drone's picture under the protocol network
/// holds the drones it knows nothing of standing still beyond every range, where they must stay
/// (clipped, they would all stand at the area's corner, and be relays there).
#[inline(always)]
fn clipped(p: f64, v: f64, side: f64, clip: bool) -> f64 {
    if clip && v != 0.0 {
        p.clamp(0.0, side)
    } else {
        p
    }
}

/// Every drone's position `dt` ahead, into `ox, oy`.
fn predict(s: &Swarm, dt: f64, side: f64, clip: bool, ox: &mut Vec<f64>, oy: &mut Vec<f64>) {
    let n = s.len();
    ox.resize(n, 0.0);
    oy.resize(n, 0.0);
    // one pass per coordinate over equal-length slices (no bounds checks, vectorised); the
    // arithmetic of `ahead`, operation for operation
    for (o, (x, (&v, u))) in ox.iter_mut().zip(s.x.iter().zip(s.speed.iter().zip(&s.ux))) {
        *o = clipped(x + v * dt * u, v, side, clip);
    }
    for (o, (y, (&v, u))) in oy.iter_mut().zip(s.y.iter().zip(s.speed.iter().zip(&s.uy))) {
        *o = clipped(y + v * dt * u, v, side, clip);
    }
}

/// The positions `dt` ahead of the drones of `only`, written into `ox, oy` (which hold the
/// others' positions).
fn predict_some(s: &Swarm, dt: f64, cfg: &crate::config::Config, only: &[usize], ox: &mut [f64], oy: &mut [f64]) {
    let clip = cfg.planners.predict_boundary == PredictBoundary::Clip;
    for &i in only {
        (ox[i], oy[i]) = ahead(s, i, dt, cfg.world.area_side, clip);
    }
}

/// Every drone moving (`predict_moves = "all"`): whether drone `me` will be within r_bs of the
/// BS after t_s, flying straight. Its hop count in R_next is then 1 whoever else moves (a
/// search would stop at its first step), so its rule keeps its heading, reading nothing of the
/// others and drawing nothing.
fn within_bs_after(cfg: &crate::config::Config, me: Own) -> bool {
    if cfg.planners.predict_moves != PredictMoves::All {
        return false;
    }
    let clip = cfg.planners.predict_boundary == PredictBoundary::Clip;
    let (x, y) = ahead_of(me, cfg.timing.decision_period, cfg.world.area_side, clip);
    let links = Disc::of(cfg);
    dist2(x, y, links.bs.0, links.bs.1) <= links.bs_range * links.bs_range
}

/// The grid's slack for positions `dt` ahead: no drone moves farther than the largest speed
/// allows (clipping into the area only shortens a move), with a margin far above rounding (a
/// larger slack only widens the grid's cell ranges).
fn slack(cfg: &crate::config::Config, dt: f64) -> f64 {
    cfg.max_speed() * dt * (1.0 + 1e-6) + 1e-6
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
        return math::atan2(dy, dx);
    }
    math::atan2(sy, sx)
}

impl Connectivity {
    /// Build the neighbour grid of this snapshot and, with every drone moving, R_next and R+.
    pub fn prepare(&mut self, view: &View) {
        let s = view.swarm;
        self.plus_pending = None;
        let no_next_route = self.no_next_route.take();
        let all = view.cfg.planners.predict_moves == PredictMoves::All;
        if all && self.own_within_bs(view) {
            return;
        }
        self.net.grid.build(&s.x, &s.y, view.cfg.links.comm_range);
        if all {
            self.predict_routes(view, no_next_route);
        }
    }

    /// One drone's own view (protocol network): when its rule keeps its heading whatever it
    /// knows ([`within_bs_after`]), `next_hops` says so and nothing more is prepared.
    fn own_within_bs(&mut self, view: &View) -> bool {
        let Some(i) = view.next_hop.and_then(|_| view.due.iter().position(|&d| d)) else {
            return false;
        };
        if !within_bs_after(view.cfg, Own::of(view.swarm, i)) {
            return false;
        }
        self.next_hops.clear();
        self.next_hops.resize(view.swarm.len(), -1);
        self.next_hops[i] = 1;
        true
    }

    /// R_next (hop counts in `next_hops`) and R+ (in `net.hops`, positions `px, py`), every
    /// drone moving, on the grid of the current positions (`no_next_route`: the due drone of
    /// an own view already known to have no route in R_next, and the instant).
    fn predict_routes(&mut self, view: &View, no_next_route: Option<(usize, u64)>) {
        let cfg = view.cfg;
        let links = Disc::of(cfg);
        let clip = cfg.planners.predict_boundary == PredictBoundary::Clip;
        let s = view.swarm;
        let (ts, ti, side) = (cfg.timing.decision_period, cfg.timing.time_step, cfg.world.area_side);
        // one drone's own view (protocol network): whether it has a route is all it needs
        // (for a few dozen drones two searches that meet say so; on the grid, a search from
        // the BS that stops at the drone); its R+ waits for the rule to ask
        // ([`plus_own`](Self::plus_own))
        let own = view.next_hop.and_then(|_| view.due.iter().position(|&d| d));
        if let Some(i) = own {
            let h = if no_next_route == Some((i, view.t.to_bits())) {
                -1
            } else {
                predict(s, ts, side, clip, &mut self.nx, &mut self.ny);
                if Grid::scans(s.len()) {
                    // the count is not needed, only whether there is one
                    [-1, 1][self.net.links_to_bs_scan(&self.nx, &self.ny, &links, i) as usize]
                } else {
                    self.net
                        .hops_to_bs_near_until(&self.nx, &self.ny, &links, slack(cfg, ts), i)
                }
            };
            self.next_hops.clear();
            self.next_hops.resize(s.len(), -1);
            self.next_hops[i] = h;
            self.plus_pending = Some(i);
            return;
        }
        predict(s, ts, side, clip, &mut self.nx, &mut self.ny);
        let hops = self.net.hops_to_bs_near(&self.nx, &self.ny, &links, slack(cfg, ts));
        self.next_hops.clear();
        self.next_hops.extend_from_slice(hops);
        predict(s, ti, side, clip, &mut self.px, &mut self.py);
        self.net.hops_to_bs_near(&self.px, &self.py, &links, slack(cfg, ti));
    }

    /// One drone's own view: R+ for drone `i` (positions `px, py`, its hop count and those of
    /// the drones nearer the BS in `net.hops`), every drone moving, as
    /// [`predict_routes`](Self::predict_routes) would have found it.
    fn plus_own(&mut self, view: &View, i: usize) {
        let cfg = view.cfg;
        let clip = cfg.planners.predict_boundary == PredictBoundary::Clip;
        let (ti, side) = (cfg.timing.time_step, cfg.world.area_side);
        predict(view.swarm, ti, side, clip, &mut self.px, &mut self.py);
        self.net
            .hops_to_bs_near_until(&self.px, &self.py, &Disc::of(cfg), slack(cfg, ti), i);
    }

    /// Table I reading, before the first drone: every prediction starts at the current
    /// positions, and no drone has an R_next yet.
    fn start_per_drone(&mut self, view: &View) {
        let s = view.swarm;
        for v in [&mut self.nx, &mut self.px] {
            v.clear();
            v.extend_from_slice(&s.x);
        }
        for v in [&mut self.ny, &mut self.py] {
            v.clear();
            v.extend_from_slice(&s.y);
        }
        self.next_hops.clear();
        self.next_hops.resize(s.len(), -1);
        self.moving.clear();
    }

    /// Table I reading: drone `i`'s hop count in R_next (into `next_hops[i]`), moving only `i`
    /// and its current neighbours. Only the moving drones' predictions are written (and those
    /// of the previous drone put back), and the search stops at `i`: the same count as a
    /// search over every drone's prediction.
    fn next_for(&mut self, view: &View, i: usize) {
        let cfg = view.cfg;
        let s = view.swarm;
        for &j in &self.moving {
            (self.nx[j], self.ny[j]) = (s.x[j], s.y[j]);
            (self.px[j], self.py[j]) = (s.x[j], s.y[j]);
        }
        self.moving.clear();
        let ts = cfg.timing.decision_period;
        let links = Disc::of(cfg);
        // within r_bs of the BS after t_s, the drone is one hop away whoever else moves: the
        // search would stop at its first step
        let (x, y) = ahead(
            s,
            i,
            ts,
            cfg.world.area_side,
            cfg.planners.predict_boundary == PredictBoundary::Clip,
        );
        if dist2(x, y, links.bs.0, links.bs.1) <= links.bs_range * links.bs_range {
            self.next_hops[i] = 1;
            return;
        }
        self.moving.push(i);
        let rc2 = cfg.links.comm_range * cfg.links.comm_range;
        let moving = &mut self.moving;
        self.net
            .grid
            .for_each_candidate(s.x[i], s.y[i], cfg.links.comm_range, |j| {
                if j != i && dist2(s.x[i], s.y[i], s.x[j], s.y[j]) <= rc2 {
                    moving.push(j);
                }
            });
        predict_some(s, ts, cfg, &self.moving, &mut self.nx, &mut self.ny);
        self.next_hops[i] = self
            .net
            .hops_to_bs_near_until(&self.nx, &self.ny, &links, slack(cfg, ts), i);
    }

    /// Table I reading, after [`next_for`](Self::next_for)`(i)`: R+ for drone `i` (its hop
    /// count and those of the drones nearer the BS, in `net.hops`; positions `px, py`).
    fn plus_for(&mut self, view: &View, i: usize) {
        let cfg = view.cfg;
        let ti = cfg.timing.time_step;
        predict_some(view.swarm, ti, cfg, &self.moving, &mut self.px, &mut self.py);
        self.net
            .hops_to_bs_near_until(&self.px, &self.py, &Disc::of(cfg), slack(cfg, ti), i);
    }

    /// The last contact point with drone `j`.
    fn lcp(&self, view: &View, i: usize, j: usize) -> (f64, f64) {
        let s = view.swarm;
        if view.cfg.planners.last_contact_point == LastContactPoint::NeighborPosition {
            return (s.x[j], s.y[j]);
        }
        let (vix, viy) = s.velocity(i);
        let (vjx, vjy) = s.velocity(j);
        let tc = contact_time(
            s.x[j] - s.x[i],
            s.y[j] - s.y[i],
            vjx - vix,
            vjy - viy,
            view.cfg.links.comm_range,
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
        let rc = view.cfg.links.comm_range;
        let (vix, viy) = s.velocity(i);
        let mut best: Option<(f64, usize)> = None;
        let mut consider = |j: usize| {
            let (vjx, vjy) = s.velocity(j);
            let tc = contact_time(s.x[j] - s.x[i], s.y[j] - s.y[i], vjx - vix, vjy - viy, rc);
            let better = match best {
                None => true,
                Some((bt, bj)) => tc > bt || (tc == bt && j < bj),
            };
            if better {
                best = Some((tc, j));
            }
        };
        let near = |j: usize| j != i && dist2(s.x[i], s.y[i], s.x[j], s.y[j]) <= rc * rc;
        if self.net.grid.is_scan() {
            // the grid's own order, with the distance tested in the loop (most drones are not
            // neighbours, and the rest of the test is not made for them)
            for j in (0..s.len()).filter(|&j| near(j)) {
                consider(j);
            }
        } else {
            self.net.grid.for_each_candidate(s.x[i], s.y[i], rc, |j| {
                if near(j) {
                    consider(j);
                }
            });
        }
        best.map(|(_, j)| j)
    }

    /// The connectivity rule for drone `i`, after [`prepare`](Self::prepare) (and, under the
    /// Table I reading, [`next_for`](Self::next_for)`(i)`; R+ is then found only when needed).
    fn choose(&mut self, view: &View, i: usize, rng: &mut Rng, per_drone: bool) -> Choice {
        let cfg = view.cfg;
        let s = view.swarm;
        if self.next_hops[i] >= 0 {
            return Choice::Keep;
        }
        let (bx, by) = view.bs;
        let rb2 = cfg.links.bs_range * cfg.links.bs_range;
        if dist2(s.x[i], s.y[i], bx, by) <= rb2 {
            let reach = s.speed[i] * cfg.timing.decision_period;
            for _ in 0..MAX_DRAWS {
                let th = rng.angle();
                let (sn, cs) = math::sin_cos(th);
                if dist2(s.x[i] + reach * cs, s.y[i] + reach * sn, bx, by) <= rb2 {
                    return Choice::Heading(th);
                }
            }
            return Choice::Heading(math::atan2(by - s.y[i], bx - s.x[i]));
        }
        if per_drone {
            self.plus_for(view, i);
        }
        if let Some(j) = self.plus_pending.take() {
            self.plus_own(view, j);
        }
        if self.net.hops[i] >= 0 {
            let nearest = cfg.planners.next_hop_tie == NextHopTie::Nearest;
            return match self.net.next_hop(i, &self.px, &self.py, cfg.links.comm_range, nearest) {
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
        let per_drone = view.cfg.planners.predict_moves == PredictMoves::Neighbors;
        self.prepare(view);
        if per_drone {
            self.start_per_drone(view);
        }
        for i in 0..view.swarm.len() {
            if !view.due[i] {
                continue;
            }
            if per_drone {
                self.next_for(view, i);
            }
            apply(i, self.choose(view, i, rng, per_drone));
        }
    }
}

impl Planner for Connectivity {
    fn keeps_heading(&self, cfg: &crate::config::Config, me: Own) -> bool {
        within_bs_after(cfg, me)
    }

    /// Every drone moving, a few dozen drones: whether drone `i` has a route in R_next over the
    /// drones it knows (each predicted from where it heard it, as on its picture; the drones it
    /// knows nothing of are parked beyond every range there and take no part), found without a
    /// picture by two searches that meet, from the BS and from the drone. With a route the rule
    /// keeps its heading and draws nothing; without one the decision that follows reuses the
    /// answer.
    fn keeps_heading_known(&mut self, cfg: &crate::config::Config, me: Own, known: &Known) -> bool {
        self.no_next_route = None;
        let Known::Tables {
            model,
            me: i,
            t,
            dead_reckoning,
        } = *known
        else {
            return false;
        };
        if cfg.planners.predict_moves != PredictMoves::All || !Grid::scans(cfg.team.drones) {
            return false;
        }
        let hit = self.route_next_known(cfg, me, i, model, t, dead_reckoning);
        if !hit {
            self.no_next_route = Some((i, t.to_bits()));
        }
        hit
    }

    fn decide(&mut self, view: &View, headings: &mut [f64], rng: &mut Rng) {
        let s = view.swarm;
        self.for_each_choice(view, rng, |i, c| match c {
            Choice::Keep => {}
            Choice::Heading(th) => headings[i] = th,
            Choice::Pull(x, y) => headings[i] = pull_heading(s, i, (x, y)),
        });
    }
}

impl Connectivity {
    /// [`Planner::keeps_heading_known`]'s search: whether drone `i` (`me`) has a route in
    /// R_next over the drones it knows from `model`'s tables at `t`.
    fn route_next_known(
        &mut self,
        cfg: &crate::config::Config,
        me: Own,
        i: usize,
        model: &crate::network::protocol::Model,
        t: f64,
        dead_reckoning: bool,
    ) -> bool {
        let (ts, side) = (cfg.timing.decision_period, cfg.world.area_side);
        let clip = cfg.planners.predict_boundary == PredictBoundary::Clip;
        // the drone first, then those it knows, each as `predict` moves it on its picture; a
        // neighbour there linked to the BS (the drone itself is not, or it would have been
        // kept by its own state) is a route of two hops, and the rule keeps its heading
        let links = Disc::of(cfg);
        let (rc2, rb2) = (links.comm_range * links.comm_range, links.bs_range * links.bs_range);
        let (nx, ny, n) = (&mut self.nx, &mut self.ny, cfg.team.drones);
        nx.resize(n, 0.0);
        ny.resize(n, 0.0);
        let (mx, my) = ahead_of(me, ts, side, clip);
        (nx[0], ny[0]) = (mx, my);
        let mut k = 1;
        let two_hops = model.any_known(i, t, dead_reckoning, |h, x, y| {
            let (px, py) = (
                clipped(x + h.speed * ts * h.ux, h.speed, side, clip),
                clipped(y + h.speed * ts * h.uy, h.speed, side, clip),
            );
            (nx[k], ny[k]) = (px, py);
            k += 1;
            dist2(px, py, links.bs.0, links.bs.1) <= rb2 && dist2(px, py, mx, my) <= rc2
        });
        if two_hops {
            return true;
        }
        self.net.links_to_bs_scan(&self.nx[..k], &self.ny[..k], &links, 0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::rng::Purpose;

    /// A drone the rule says keeps its heading from its own state alone keeps it, and draws
    /// nothing, whatever its picture of the others, with or without the shortcut (every route
    /// searched); drones just beyond the BS's reach after the period are among those that turn.
    #[test]
    fn a_drone_kept_by_its_own_state_keeps_its_heading_on_any_picture() {
        let cfg = Config::paper("connectivity", 26);
        let (bx, by) = cfg.bs();
        let (rb, reach) = (cfg.links.bs_range, cfg.max_speed() * cfg.timing.decision_period);
        let mut draws = Rng::stream(7, 0, Purpose::Swarm);
        let mut uniform = move || draws.uniform();
        let mut planner = Connectivity::default();
        let (mut kept, mut turned, mut near) = (0, 0, 0);
        for _ in 0..3000 {
            let n = 2 + (uniform() * 8.0) as usize;
            let mut s = Swarm::at(n, bx, by);
            for j in 0..n {
                // around the BS out to twice its range; some drones isolated, some in chains
                let (r, a) = (2.0 * rb * uniform().sqrt(), 6.3 * uniform());
                let (sn, cs) = math::sin_cos(a);
                (s.x[j], s.y[j]) = ((bx + r * cs).max(0.0), (by + r * sn).max(0.0));
                s.set_heading(j, 6.0 * uniform() - 3.0);
                s.speed[j] = cfg.max_speed() * (0.5 + 0.5 * uniform());
            }
            let i = (uniform() * n as f64) as usize;
            if uniform() < 0.5 {
                // on the rim of the BS's reach: in or out of it after the period by a few metres
                let (r, a) = (rb + 2.0 * reach * (uniform() - 0.5), 6.3 * uniform());
                let (sn, cs) = math::sin_cos(a);
                (s.x[i], s.y[i]) = ((bx + r * cs).max(0.0), (by + r * sn).max(0.0));
            }
            let me = Own::of(&s, i);
            let keeps = planner.keeps_heading(&cfg, me);
            let (one, next_hop) = (crate::planners::OneDue::new(n, i), vec![-1; n]);
            let view = one.view(&cfg, &s, Some(&next_hop));
            let mut headings = s.heading.clone();
            let mut rng = Rng::stream(3, 0, Purpose::Swarm);
            let untouched = rng.clone();
            planner.decide(&view, &mut headings, &mut rng);
            // the same decision with every route searched (no view of its own: no shortcut)
            let whole = View { next_hop: None, ..view };
            let mut searched = s.heading.clone();
            let mut rng_searched = untouched.clone();
            planner.decide(&whole, &mut searched, &mut rng_searched);
            let (ax, ay) = ahead(&s, i, cfg.timing.decision_period, cfg.world.area_side, false);
            let beyond = dist2(ax, ay, bx, by).sqrt() - rb;
            if keeps {
                for (h, r) in [(&headings, &mut rng), (&searched, &mut rng_searched)] {
                    assert_eq!(h[i].to_bits(), s.heading[i].to_bits(), "drone {i} of {n}");
                    assert_eq!(r.uniform().to_bits(), untouched.clone().uniform().to_bits());
                }
                kept += 1;
            } else if headings[i] != s.heading[i] {
                turned += 1;
                near += usize::from(beyond > 0.0 && beyond < reach);
            }
        }
        assert!(
            kept > 300 && turned > 300 && near > 30,
            "{kept} kept, {turned} turned, {near} near the BS's reach"
        );
    }

    /// The first drones of the two small pictures below, on the paper's point with r_c = r_bs =
    /// 1000 m (the BS at (2000, 2000)): 0 by the area's corner, 1 on the other edge, linked to
    /// the BS through 2 and 3 (3 within its range); 0 and 1 are 1273 m apart, each 900 m from
    /// the corner; 4 is 0's neighbour, linked to no one else. Each at 0.5 m/s.
    const CORNER: [(f64, f64, f64); 5] = [
        (900.0, 10.0, 0.0),
        (10.0, 900.0, 1.5),
        (700.0, 1500.0, 0.7),
        (1400.0, 1900.0, 0.3),
        (1500.0, 300.0, 2.0),
    ];

    /// `n` drones, the first of them at `CORNER`'s places, the others at (0, 0) standing still.
    fn corner(n: usize) -> (Config, Swarm) {
        let mut cfg = Config::paper("connectivity", n);
        (cfg.links.comm_range, cfg.links.bs_range) = (1000.0, 1000.0);
        assert_eq!(cfg.bs(), (2000.0, 2000.0));
        let mut s = Swarm::at(n, 0.0, 0.0);
        for (j, &(x, y, th)) in CORNER.iter().enumerate().take(n) {
            (s.x[j], s.y[j]) = (x, y);
            s.set_heading(j, th);
            s.speed[j] = 0.5;
        }
        (cfg, s)
    }

    /// Under the clip reading, the drones an own view knows nothing of (standing still beyond
    /// every range) are no relays: drone 0 by the area's corner, which would have a route
    /// through a drone standing at the corner, turns toward its one neighbour as it does under
    /// the straight reading (no drone of this picture is clipped otherwise), and as it does
    /// without the absent drone.
    #[test]
    fn a_drone_known_to_no_one_is_no_relay_under_the_clip_reading() {
        // the corner's five, and 5 absent, parked far off
        let (mut cfg, mut s) = corner(6);
        (s.x[5], s.y[5], s.speed[5]) = (-50_000.0, -50_000.0, 0.0);
        let decide = |cfg: &Config, s: &Swarm| {
            let n = s.len();
            let (one, next_hop) = (crate::planners::OneDue::new(n, 0), vec![-1; n]);
            let mut headings = s.heading.clone();
            Connectivity::default().decide(
                &one.view(cfg, s, Some(&next_hop)),
                &mut headings,
                &mut Rng::stream(3, 0, Purpose::Swarm),
            );
            headings[0]
        };
        let straight = decide(&cfg, &s);
        assert_ne!(straight, s.heading[0], "drone 0 has no route and should turn");
        cfg.planners.predict_boundary = PredictBoundary::Clip;
        assert_eq!(decide(&cfg, &s).to_bits(), straight.to_bits());
        let mut five = cfg.clone();
        five.team.drones = 5;
        let mut without = s.clone();
        for v in [
            &mut without.x,
            &mut without.y,
            &mut without.heading,
            &mut without.ux,
            &mut without.uy,
            &mut without.speed,
        ] {
            v.truncate(5);
        }
        assert_eq!(decide(&five, &without).to_bits(), straight.to_bits());
    }

    /// The answer "no route in R_next" that the shortcut leaves for the decision after it
    /// holds for that drone at that instant only: drone 2, linked to the BS through drone 3,
    /// keeps its heading (as a planner without the answer decides) when the answer was left
    /// at another instant, and turns, as told, when it was left at this one.
    #[test]
    fn the_shortcuts_answer_holds_for_its_drone_at_its_instant_only() {
        let (cfg, s) = corner(4);
        assert!(!Connectivity::default().keeps_heading(&cfg, Own::of(&s, 2)));
        let (one, next_hop) = (crate::planners::OneDue::new(4, 2), vec![-1; 4]);
        let view = one.view(&cfg, &s, Some(&next_hop));
        let decide = |left: Option<(usize, u64)>| {
            let mut planner = Connectivity {
                no_next_route: left,
                ..Connectivity::default()
            };
            let mut headings = s.heading.clone();
            planner.decide(&view, &mut headings, &mut Rng::stream(3, 0, Purpose::Swarm));
            assert_eq!(planner.no_next_route, None, "the answer is taken by the decision");
            headings[2]
        };
        let fresh = decide(None);
        assert_eq!(
            fresh.to_bits(),
            s.heading[2].to_bits(),
            "drone 2 has a route and keeps its heading"
        );
        for other in [(2, 1.0f64.to_bits()), (1, view.t.to_bits())] {
            assert_eq!(
                decide(Some(other)).to_bits(),
                fresh.to_bits(),
                "answer left for {other:?}"
            );
        }
        assert_ne!(decide(Some((2, view.t.to_bits()))), fresh);
    }

    /// The rule without the shortcut from a drone's tables: every decision that its own state
    /// does not settle is made on its picture.
    struct OnPictures(Connectivity);

    impl Planner for OnPictures {
        fn decide(&mut self, view: &View, headings: &mut [f64], rng: &mut Rng) {
            self.0.decide(view, headings, rng)
        }
        fn keeps_heading(&self, cfg: &Config, me: Own) -> bool {
            self.0.keeps_heading(cfg, me)
        }
    }

    #[test]
    fn the_shortcut_from_a_drones_tables_changes_no_record() {
        use crate::config::NetworkModel;
        use std::sync::atomic::AtomicBool;
        // the paper's point at both ranges, loss with dead reckoning, a small team
        for (n, rc, loss, dr) in [
            (26, 1000.0, 0.0, false),
            (26, 500.0, 0.0, false),
            (15, 1000.0, 0.2, true),
            (8, 700.0, 0.1, false),
        ] {
            let mut cfg = Config::paper("connectivity", n);
            cfg.network.network = NetworkModel::Protocol;
            (cfg.links.comm_range, cfg.links.bs_range) = (rc, rc);
            (cfg.network.message_loss, cfg.network.dead_reckoning) = (loss, dr);
            cfg.world.mission_time = 1200.0;
            let with = crate::run_batch(&cfg, 5, 0, 24, 1, None).unwrap();
            let stop = AtomicBool::new(false);
            let without = crate::run_batch_with(&cfg, || OnPictures(Connectivity::default()), 5, 0, 24, 1, None, &stop)
                .unwrap()
                .unwrap();
            assert_eq!(
                format!("{with:?}"),
                format!("{without:?}"),
                "{n} drones, r_c = {rc}, loss {loss}"
            );
        }
    }
}
