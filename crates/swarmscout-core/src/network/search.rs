//! Breadth-first searches over the links of any radio model: hop counts from the BS, the
//! shortest route from a set of senders (with a horizon before which no route can appear),
//! and the connected component of a set of drones.
//!
//! For the paper's disc graph ([`Links::UNIFORM_DISC`]) a search takes each drone out of the
//! grid when it first reaches it, so it touches each drone once however dense the swarm; other
//! models test each candidate pair. Both visit candidates so that the results never depend on
//! the grid's bucket order.

use super::Grid;
use crate::geometry::dist2;
use crate::radio::{Disc, Links};

/// Reusable buffers for graph searches over the BS + drones graph.
#[derive(Default, Clone, Debug)]
pub struct Network {
    pub hops: Vec<i32>,
    queue: Vec<u32>,
    /// The second search of [`Network::links_to_bs_scan`].
    other: Vec<u32>,
    pub grid: Grid,
}

/// Visit every drone within `range` of `(x, y)` with `hops < 0`: give it `hop` and queue it,
/// taking it out of the grid (disc graphs).
#[inline(always)]
fn expand_disc(
    grid: &mut Grid,
    xs: &[f64],
    ys: &[f64],
    at: (f64, f64),
    range: f64,
    hops: &mut [i32],
    queue: &mut Vec<u32>,
    hop: i32,
) {
    let (x, y) = at;
    if grid.is_scan() {
        let r2 = range * range;
        for (j, ((h, &xj), &yj)) in hops.iter_mut().zip(xs).zip(ys).enumerate() {
            if *h < 0 && dist2(xj, yj, x, y) <= r2 {
                *h = hop;
                queue.push(j as u32);
            }
        }
    } else {
        grid.near_untaken(x, y, range, |j| {
            if hops[j] < 0 {
                hops[j] = hop;
                queue.push(j as u32);
            }
        });
    }
}

/// Visit every active drone linked to drone `u` with `hops < 0` (any radio model): give it
/// `hop` and queue it, in index order.
#[inline(always)]
fn expand_pairs<L: Links>(
    grid: &Grid,
    xs: &[f64],
    ys: &[f64],
    links: &L,
    u: usize,
    hops: &mut [i32],
    queue: &mut Vec<u32>,
    hop: i32,
) {
    let (ux, uy) = (xs[u], ys[u]);
    let before = queue.len();
    grid.for_each_near(xs, ys, ux, uy, links.reach(), |j, xj, yj| {
        if hops[j] < 0 && links.active(j) && links.link(u, j, dist2(xj, yj, ux, uy)) {
            hops[j] = hop;
            queue.push(j as u32);
        }
    });
    queue[before..].sort_unstable();
}

impl Network {
    fn reset(&mut self, n: usize) {
        self.hops.clear();
        self.hops.resize(n, -1);
        self.queue.clear();
    }

    /// Shortest-hop distances (in hops) from every drone to the BS, -1 where there is no
    /// route. A drone linked to the BS is 1 hop away. Builds the grid at `xs, ys`.
    pub fn hops_to_bs<L: Links>(&mut self, xs: &[f64], ys: &[f64], links: &L) -> &[i32] {
        self.grid.build(xs, ys, links.reach());
        self.search_from_bs::<L, false>(xs, ys, links, 0)
    }

    /// [`hops_to_bs`](Self::hops_to_bs) at positions `xs, ys` of the points the grid was last
    /// built on, each within `slack` of its build position: the grid is rebound, not rebuilt
    /// (see [`Grid::rebind`]). The result is the same.
    pub fn hops_to_bs_near<L: Links>(&mut self, xs: &[f64], ys: &[f64], links: &L, slack: f64) -> &[i32] {
        self.grid.rebind(xs, ys, slack);
        self.search_from_bs::<L, false>(xs, ys, links, 0)
    }

    /// Drone `stop`'s hop count of [`hops_to_bs_near`](Self::hops_to_bs_near) (-1 without a
    /// route), searching only until it is reached. `hops` then holds the exact hop count of
    /// every drone nearer the BS than `stop` (all of those one hop nearer, the candidates of
    /// [`next_hop`](Self::next_hop)`(stop, ..)`), and -1 for the drones it did not reach.
    pub fn hops_to_bs_near_until<L: Links>(
        &mut self,
        xs: &[f64],
        ys: &[f64],
        links: &L,
        slack: f64,
        stop: usize,
    ) -> i32 {
        self.grid.rebind(xs, ys, slack);
        self.search_from_bs::<L, true>(xs, ys, links, stop)[stop]
    }

    /// Whether drone `from` has a route to the BS over the drones at `xs, ys`, by a plain scan
    /// of them (for a few dozen drones; each step looks at every drone): two searches, one
    /// outward from the drones linked to the BS and one outward from `from`, a step of each in
    /// turn, until one finds a drone the other has reached (a route) or either has no drone
    /// left to look from (none: it has found its whole component), so that the smaller side
    /// ends it. Disc graphs only (their links are symmetric, so a search may run either way).
    /// `hops` then holds which search reached each drone (0 the BS's, 1 the drone's, -1
    /// neither), not hop counts.
    pub fn links_to_bs_scan(&mut self, xs: &[f64], ys: &[f64], links: &Disc, from: usize) -> bool {
        let (bx, by) = links.bs();
        self.reset(xs.len());
        self.other.clear();
        for (j, (&x, &y)) in xs.iter().zip(ys).enumerate() {
            if links.bs_link(j, dist2(x, y, bx, by)) {
                if j == from {
                    return true;
                }
                self.hops[j] = 0;
                self.queue.push(j as u32);
            }
        }
        self.hops[from] = 1;
        self.other.push(from as u32);
        let r2 = links.reach() * links.reach();
        let mut heads = [0, 0];
        loop {
            for side in 0..2 {
                let queue = if side == 0 { &mut self.queue } else { &mut self.other };
                let Some(&u) = queue.get(heads[side]) else {
                    return false;
                };
                heads[side] += 1;
                let (ux, uy) = (xs[u as usize], ys[u as usize]);
                for (j, ((h, &xj), &yj)) in self.hops.iter_mut().zip(xs).zip(ys).enumerate() {
                    if dist2(xj, yj, ux, uy) <= r2 {
                        if *h < 0 {
                            *h = side as i32;
                            queue.push(j as u32);
                        } else if *h != side as i32 {
                            return true;
                        }
                    }
                }
            }
        }
    }

    /// Hop counts from the BS; with `UNTIL`, the search ends as soon as drone `stop` has its
    /// count (a breadth-first search gives every drone its count when it first reaches it).
    /// A constant, so that the full search has no test in its loop (measured: 20% slower with one).
    fn search_from_bs<L: Links, const UNTIL: bool>(
        &mut self,
        xs: &[f64],
        ys: &[f64],
        links: &L,
        stop: usize,
    ) -> &[i32] {
        self.reset(xs.len());
        let reached = |hops: &[i32]| UNTIL && hops[stop] >= 0;
        let (bx, by) = links.bs();
        if L::UNIFORM_DISC {
            let rbs = links.horizon_ranges().map_or(0.0, |r| r.1);
            expand_disc(
                &mut self.grid,
                xs,
                ys,
                (bx, by),
                rbs,
                &mut self.hops,
                &mut self.queue,
                1,
            );
            // the order of the queue within a level (here the grid's bucket order) changes no
            // hop count, so it is not sorted (sorting cost up to a fifth of a search)
        } else {
            for i in 0..xs.len() {
                if links.active(i) && links.bs_link(i, dist2(xs[i], ys[i], bx, by)) {
                    self.hops[i] = 1;
                    self.queue.push(i as u32);
                }
            }
        }
        let mut head = 0;
        while head < self.queue.len() && !reached(&self.hops) {
            let u = self.queue[head] as usize;
            head += 1;
            let hu = self.hops[u];
            if L::UNIFORM_DISC {
                let at = (xs[u], ys[u]);
                expand_disc(
                    &mut self.grid,
                    xs,
                    ys,
                    at,
                    links.reach(),
                    &mut self.hops,
                    &mut self.queue,
                    hu + 1,
                );
            } else {
                expand_pairs(&self.grid, xs, ys, links, u, &mut self.hops, &mut self.queue, hu + 1);
            }
        }
        &self.hops
    }

    /// The shortest route from any active drone with `from[i]` to the BS, in hops: a
    /// multi-source search outward from those drones, which stops at the first drone linked to
    /// the BS (cheap when the senders are isolated). Builds the grid.
    ///
    /// Without a route, and when `max_speed` (the largest speed of any drone, m/s) is given and
    /// the links are a disc graph, returns `Err(h)`: for `h` seconds no route can appear from
    /// these senders, whatever the drones do. A route needs either a drone reachable from the
    /// senders to come within range of the BS, or a new link between a reachable drone and an
    /// unreachable one; both take at least their distance gap divided by the speed (twice the
    /// speed for a pair). Otherwise `Err(0)`.
    pub fn route_or_horizon<L: Links>(
        &mut self,
        xs: &[f64],
        ys: &[f64],
        links: &L,
        from: &[bool],
        max_speed: Option<f64>,
    ) -> Result<i32, f64> {
        self.grid.build(xs, ys, links.reach());
        self.reset(xs.len());
        for (i, &f) in from.iter().enumerate() {
            if f && links.active(i) {
                self.hops[i] = 0;
                self.queue.push(i as u32);
                if L::UNIFORM_DISC {
                    self.grid.take(i);
                }
            }
        }
        let (bx, by) = links.bs();
        let mut head = 0;
        while head < self.queue.len() {
            let u = self.queue[head] as usize;
            head += 1;
            let (ux, uy) = (xs[u], ys[u]);
            if links.bs_link(u, dist2(ux, uy, bx, by)) {
                return Ok(self.hops[u] + 1);
            }
            let hu = self.hops[u];
            if L::UNIFORM_DISC {
                expand_disc(
                    &mut self.grid,
                    xs,
                    ys,
                    (ux, uy),
                    links.reach(),
                    &mut self.hops,
                    &mut self.queue,
                    hu + 1,
                );
            } else {
                expand_pairs(&self.grid, xs, ys, links, u, &mut self.hops, &mut self.queue, hu + 1);
            }
        }
        let (Some(v), Some((rmax, rbs))) = (max_speed, links.horizon_ranges()) else {
            return Err(0.0);
        };
        Err(self.horizon(xs, ys, links, v, rmax, rbs))
    }

    /// After a failed [`route_or_horizon`](Self::route_or_horizon) (the reachable set is the
    /// queue, everyone else has `hops < 0`): how long no route can appear (s).
    fn horizon<L: Links>(&self, xs: &[f64], ys: &[f64], links: &L, v: f64, rmax: f64, rbs: f64) -> f64 {
        if v <= 0.0 {
            return f64::INFINITY;
        }
        let (bx, by) = links.bs();
        // a pair the grid does not show within 2 rmax is farther than its own range by more
        // than rmax
        let look = 2.0 * rmax;
        let mut gap = look - rmax;
        let mut bs_gap = f64::INFINITY;
        for &u in &self.queue {
            let u = u as usize;
            let (ux, uy) = (xs[u], ys[u]);
            bs_gap = bs_gap.min(dist2(ux, uy, bx, by).sqrt() - rbs);
            let hops = &self.hops;
            self.grid.for_each_near(xs, ys, ux, uy, look, |j, xj, yj| {
                if hops[j] < 0 && links.active(j) {
                    gap = gap.min(dist2(xj, yj, ux, uy).sqrt() - links.pair_range(u, j));
                }
            });
        }
        (bs_gap / v).min(gap / (2.0 * v)).max(0.0)
    }

    /// Flood from the active drones with `mark[i]` over drone-drone links, setting `mark` on
    /// every drone connected to one of them (store-carry-forward sharing). Builds the grid.
    pub fn spread<L: Links>(&mut self, xs: &[f64], ys: &[f64], links: &L, mark: &mut [bool]) {
        let reach = links.reach();
        self.grid.build(xs, ys, reach);
        self.queue.clear();
        for (i, &m) in mark.iter().enumerate() {
            if m && links.active(i) {
                self.queue.push(i as u32);
                if L::UNIFORM_DISC {
                    self.grid.take(i);
                }
            }
        }
        let mut head = 0;
        while head < self.queue.len() {
            let u = self.queue[head] as usize;
            head += 1;
            let (ux, uy) = (xs[u], ys[u]);
            let queue = &mut self.queue;
            if L::UNIFORM_DISC && self.grid.is_scan() {
                let r2 = reach * reach;
                for j in 0..mark.len() {
                    if !mark[j] && dist2(xs[j], ys[j], ux, uy) <= r2 {
                        mark[j] = true;
                        queue.push(j as u32);
                    }
                }
            } else if L::UNIFORM_DISC {
                self.grid.near_untaken(ux, uy, reach, |j| {
                    if !mark[j] {
                        mark[j] = true;
                        queue.push(j as u32);
                    }
                });
            } else {
                let before = queue.len();
                self.grid.for_each_near(xs, ys, ux, uy, reach, |j, xj, yj| {
                    if !mark[j] && links.active(j) && links.link(u, j, dist2(xj, yj, ux, uy)) {
                        mark[j] = true;
                        queue.push(j as u32);
                    }
                });
                queue[before..].sort_unstable();
            }
        }
    }

    /// Every linked pair `(i, j)`, `i < j`, of active drones at positions `xs, ys`, in order.
    /// Builds the grid.
    pub fn links<L: Links>(&mut self, xs: &[f64], ys: &[f64], links: &L) -> Vec<(u32, u32)> {
        let reach = links.reach();
        self.grid.build(xs, ys, reach);
        let mut out = Vec::new();
        for i in 0..xs.len() {
            if !links.active(i) {
                continue;
            }
            let (x, y) = (xs[i], ys[i]);
            self.grid.for_each_near(xs, ys, x, y, reach, |j, xj, yj| {
                if j > i && links.active(j) && links.link(i, j, dist2(xj, yj, x, y)) {
                    out.push((i as u32, j as u32));
                }
            });
        }
        out.sort_unstable();
        out
    }

    /// The next hop of drone `i` after [`hops_to_bs`](Self::hops_to_bs) on the same positions
    /// (disc graph of range `comm_range`): `None` without a route, `Some(None)` for the BS
    /// itself, `Some(Some(j))` for drone `j`, the neighbour one hop closer (ties: nearest, or
    /// lowest index).
    pub fn next_hop(&self, i: usize, xs: &[f64], ys: &[f64], comm_range: f64, nearest: bool) -> Option<Option<usize>> {
        let h = self.hops[i];
        if h < 0 {
            return None;
        }
        if h == 1 {
            return Some(None);
        }
        let rc2 = comm_range * comm_range;
        let mut best: Option<(f64, usize)> = None;
        self.grid.for_each_near(xs, ys, xs[i], ys[i], comm_range, |j, xj, yj| {
            if self.hops[j] == h - 1 {
                let d = dist2(xs[i], ys[i], xj, yj);
                if d <= rc2 {
                    let key = if nearest { d } else { 0.0 };
                    let better = match best {
                        None => true,
                        Some((bd, bj)) => key < bd || (key == bd && j < bj),
                    };
                    if better {
                        best = Some((key, j));
                    }
                }
            }
        });
        best.map(|(_, j)| Some(j))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math;
    use crate::radio::Disc;
    use crate::rng::{Purpose, Rng};

    /// `n` drones uniform over the 4000 m square (and the stream, for more draws).
    fn scatter(seed: u64, stream: u64, n: usize) -> (Vec<f64>, Vec<f64>, Rng) {
        let mut rng = Rng::stream(seed, stream, Purpose::Swarm);
        let xs: Vec<f64> = (0..n).map(|_| rng.uniform() * 4000.0).collect();
        let ys: Vec<f64> = (0..n).map(|_| rng.uniform() * 4000.0).collect();
        (xs, ys, rng)
    }

    /// The disc links around a BS at the square's centre.
    fn centred(comm_range: f64, bs_range: f64) -> Disc {
        Disc {
            bs: (2000.0, 2000.0),
            comm_range,
            bs_range,
        }
    }

    fn brute_hops(xs: &[f64], ys: &[f64], l: &Disc) -> Vec<i32> {
        let n = xs.len();
        let mut h = vec![-1; n];
        let mut frontier: Vec<usize> = (0..n)
            .filter(|&j| dist2(xs[j], ys[j], l.bs.0, l.bs.1) <= l.bs_range * l.bs_range)
            .collect();
        for &j in &frontier {
            h[j] = 1;
        }
        let mut d = 1;
        while !frontier.is_empty() {
            d += 1;
            let mut next = vec![];
            for &u in &frontier {
                for v in 0..n {
                    if h[v] < 0 && dist2(xs[u], ys[u], xs[v], ys[v]) <= l.comm_range * l.comm_range {
                        h[v] = d;
                        next.push(v);
                    }
                }
            }
            frontier = next;
        }
        h
    }

    #[test]
    fn route_from_senders_equals_the_search_from_the_bs() {
        for (n, rc) in [(12usize, 900.0), (80, 450.0), (400, 250.0)] {
            for trial in 0..20u64 {
                let (xs, ys, mut rng) = scatter(9, trial * 1000 + n as u64, n);
                let from: Vec<bool> = (0..n).map(|_| rng.uniform() < 0.1).collect();
                let l = centred(rc, rc);
                let mut net = Network::default();
                let a = net.route_or_horizon(&xs, &ys, &l, &from, None).ok();
                let hops = net.hops_to_bs(&xs, &ys, &l).to_vec();
                let b = (0..n).filter(|&i| from[i] && hops[i] >= 0).map(|i| hops[i]).min();
                assert_eq!(a, b, "n={n} trial={trial}");
            }
        }
    }

    #[test]
    fn grid_bfs_matches_brute_force() {
        for (n, rc) in [(10usize, 900.0), (60, 500.0), (300, 300.0), (1000, 150.0)] {
            let (xs, ys, _) = scatter(5, n as u64, n);
            let l = centred(rc, rc * 1.5);
            let mut net = Network::default();
            let got = net.hops_to_bs(&xs, &ys, &l).to_vec();
            assert_eq!(got, brute_hops(&xs, &ys, &l), "n={n}");
        }
    }

    #[test]
    fn a_search_that_stops_at_a_drone_gives_its_route() {
        // its hop count, and the same next hop as the whole search, on a scan (n < 48) and
        // on the grid, for every drone, reachable or not
        for (n, rc) in [(20usize, 900.0), (47, 700.0), (48, 700.0), (300, 300.0)] {
            let (xs, ys, _) = scatter(13, n as u64, n);
            let l = centred(rc, rc * 1.2);
            let mut whole = Network::default();
            let hops = whole.hops_to_bs(&xs, &ys, &l).to_vec();
            assert!(
                hops.iter().any(|&h| h > 2) && hops.contains(&-1),
                "n={n}: no long route or no isolated drone"
            );
            let mut until = Network::default();
            until.grid.build(&xs, &ys, rc);
            for i in 0..n {
                assert_eq!(
                    until.hops_to_bs_near_until(&xs, &ys, &l, 0.0, i),
                    hops[i],
                    "n={n} i={i}"
                );
                for nearest in [true, false] {
                    assert_eq!(
                        until.next_hop(i, &xs, &ys, rc, nearest),
                        whole.next_hop(i, &xs, &ys, rc, nearest),
                        "n={n} i={i}"
                    );
                }
            }
        }
    }

    #[test]
    fn two_searches_that_meet_find_whether_a_drone_has_a_route() {
        // for every drone, reachable or not, in teams with long routes, isolated drones and
        // drones by the BS, and with no drone by the BS at all
        for (n, rc, rbs) in [
            (20usize, 900.0, 1080.0),
            (47, 700.0, 840.0),
            (40, 600.0, 720.0),
            (30, 600.0, 1.0),
        ] {
            let (xs, ys, _) = scatter(17, n as u64, n);
            let l = centred(rc, rbs);
            let hops = Network::default().hops_to_bs(&xs, &ys, &l).to_vec();
            if rbs > 1.0 {
                assert!(
                    hops.iter().any(|&h| h > 3) && hops.contains(&-1) && hops.contains(&1),
                    "n={n}: no long route, isolated drone or drone by the BS"
                );
            }
            let mut net = Network::default();
            for i in 0..n {
                assert_eq!(net.links_to_bs_scan(&xs, &ys, &l, i), hops[i] >= 0, "n={n} i={i}");
            }
        }
    }

    #[test]
    fn a_rebound_grid_finds_what_a_fresh_one_finds() {
        for (n, rc, step) in [(20usize, 900.0, 30.0), (300, 400.0, 10.0), (2000, 150.0, 60.0)] {
            let (xs, ys, mut rng) = scatter(11, n as u64, n);
            let l = centred(rc, rc);
            let mut rebound = Network::default();
            rebound.grid.build(&xs, &ys, rc);
            for _ in 0..3 {
                // every point moved by at most `step`
                let (mut mx, mut my) = (xs.clone(), ys.clone());
                for i in 0..n {
                    let th = rng.angle();
                    let d = rng.uniform() * step;
                    mx[i] += d * math::cos(th);
                    my[i] += d * math::sin(th);
                }
                let fresh = Network::default().hops_to_bs(&mx, &my, &l).to_vec();
                assert_eq!(rebound.hops_to_bs_near(&mx, &my, &l, step).to_vec(), fresh, "n={n}");
                for i in (0..n).step_by(7) {
                    let mut a = Network::default();
                    a.hops_to_bs(&mx, &my, &l);
                    assert_eq!(
                        rebound.next_hop(i, &mx, &my, rc, true),
                        a.next_hop(i, &mx, &my, rc, true),
                        "n={n} i={i}"
                    );
                }
            }
        }
    }
}
