//! Positions in; disc graph, neighbour sets and shortest-hop routes to the base station out.
//! No motion. Uses a uniform grid above a few dozen drones, so that the work per node stays
//! flat when the swarm grows at constant density.

use crate::geometry::dist2;

/// Below this many drones, a plain scan beats building the grid.
const BRUTE_FORCE_BELOW: usize = 48;
/// Cap on grid cells per side (memory bound for tiny ranges in huge areas).
const MAX_CELLS_PER_SIDE: usize = 2048;

/// A uniform bucket grid over the points; cells of side >= the query radius.
#[derive(Default, Clone, Debug)]
pub struct Grid {
    cell: f64,
    x0: f64,
    y0: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    items: Vec<u32>,
    cell_of: Vec<u32>,
    fill: Vec<u32>,
    // coordinates in bucket order, so that a query streams through contiguous memory
    px: Vec<f64>,
    py: Vec<f64>,
    // consuming searches: per cell, the end of the points not yet taken, and each point's
    // bucket position
    end: Vec<u32>,
    pos: Vec<u32>,
    brute: bool,
    n: usize,
}

impl Grid {
    /// Bucket the points with cells of side at least `cell`. Below a few dozen points the
    /// queries are a plain scan.
    pub fn build(&mut self, xs: &[f64], ys: &[f64], cell: f64) {
        let n = xs.len();
        self.n = n;
        self.brute = n < BRUTE_FORCE_BELOW;
        if self.brute {
            // a plain scan: no buckets, no copies
            return;
        }
        let (mut xmin, mut xmax, mut ymin, mut ymax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for i in 0..n {
            xmin = xmin.min(xs[i]);
            xmax = xmax.max(xs[i]);
            ymin = ymin.min(ys[i]);
            ymax = ymax.max(ys[i]);
        }
        let extent = (xmax - xmin).max(ymax - ymin).max(1e-9);
        let cell = cell.max(extent / MAX_CELLS_PER_SIDE as f64);
        self.cell = cell;
        self.x0 = xmin;
        self.y0 = ymin;
        self.nx = ((xmax - xmin) / cell) as usize + 1;
        self.ny = ((ymax - ymin) / cell) as usize + 1;
        let cells = self.nx * self.ny;
        self.start.clear();
        self.start.resize(cells + 1, 0);
        self.cell_of.clear();
        for i in 0..n {
            let c = self.cell_index(xs[i], ys[i]);
            self.cell_of.push(c as u32);
            self.start[c + 1] += 1;
        }
        for c in 0..cells {
            self.start[c + 1] += self.start[c];
        }
        self.items.clear();
        self.items.resize(n, 0);
        self.px.clear();
        self.px.resize(n, 0.0);
        self.py.clear();
        self.py.resize(n, 0.0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..cells]);
        for i in 0..n {
            let c = self.cell_of[i] as usize;
            let k = self.fill[c] as usize;
            self.items[k] = i as u32;
            self.px[k] = xs[i];
            self.py[k] = ys[i];
            self.fill[c] += 1;
        }
        self.pos.clear();
        self.pos.resize(n, 0);
        for (k, &i) in self.items.iter().enumerate() {
            self.pos[i as usize] = k as u32;
        }
        self.end.clear();
        self.end.extend_from_slice(&self.start[1..]);
    }

    /// Take point `j` out of later [`near_untaken`](Self::near_untaken) results (a no-op for
    /// a plain scan, where callers keep their own visited marks).
    #[inline]
    pub fn take(&mut self, j: usize) {
        if self.brute {
            return;
        }
        let c = self.cell_of[j] as usize;
        let k = self.pos[j] as usize;
        let e = self.end[c] as usize;
        if k >= e {
            return; // already taken
        }
        self.swap_out(c, k);
    }

    /// Move bucket slot `k` of cell `c` behind the cell's untaken points.
    #[inline]
    fn swap_out(&mut self, c: usize, k: usize) {
        let last = self.end[c] as usize - 1;
        if k != last {
            self.items.swap(k, last);
            self.px.swap(k, last);
            self.py.swap(k, last);
            self.pos[self.items[k] as usize] = k as u32;
            self.pos[self.items[last] as usize] = last as u32;
        }
        self.end[c] -= 1;
    }

    /// Whether queries are a plain scan (few points, no buckets).
    #[inline]
    pub fn is_scan(&self) -> bool {
        self.brute
    }

    /// Call `f(j)` for every point within `range` of `(x, y)` that has not been taken, and take
    /// it: a breadth-first search then touches each point once, however dense the swarm (the
    /// visited points no longer sit in the cells it scans). Not for a plain scan
    /// ([`is_scan`](Self::is_scan)), where callers test their own visited marks first.
    #[inline]
    pub fn near_untaken(&mut self, x: f64, y: f64, range: f64, mut f: impl FnMut(usize)) {
        debug_assert!(!self.brute);
        let r2 = range * range;
        let Some((cx0, cy0, cx1, cy1)) = self.cell_range(x, y, range) else {
            return;
        };
        for cy in cy0..=cy1 {
            let row = cy * self.nx;
            for c in row + cx0..=row + cx1 {
                let mut k = self.start[c] as usize;
                while k < self.end[c] as usize {
                    if dist2(self.px[k], self.py[k], x, y) <= r2 {
                        let j = self.items[k] as usize;
                        self.swap_out(c, k);
                        f(j);
                    } else {
                        k += 1;
                    }
                }
            }
        }
    }

    /// Cell coordinates, truncated toward zero: callers clamp them into the grid, so values
    /// below zero (left of every point) and their rounding do not matter.
    #[inline]
    fn cell_coords(&self, x: f64, y: f64) -> (isize, isize) {
        (
            ((x - self.x0) / self.cell) as isize,
            ((y - self.y0) / self.cell) as isize,
        )
    }

    #[inline]
    fn cell_index(&self, x: f64, y: f64) -> usize {
        let (cx, cy) = self.cell_coords(x, y);
        let cx = cx.clamp(0, self.nx as isize - 1) as usize;
        let cy = cy.clamp(0, self.ny as isize - 1) as usize;
        cy * self.nx + cx
    }

    /// The range of cells a query of `radius` around `(x, y)` must visit, or `None`.
    #[inline]
    fn cell_range(&self, x: f64, y: f64, radius: f64) -> Option<(usize, usize, usize, usize)> {
        if self.n == 0 {
            return None;
        }
        let (cx0, cy0) = self.cell_coords(x - radius, y - radius);
        let (cx1, cy1) = self.cell_coords(x + radius, y + radius);
        let cx0 = cx0.max(0);
        let cy0 = cy0.max(0);
        let cx1 = cx1.min(self.nx as isize - 1);
        let cy1 = cy1.min(self.ny as isize - 1);
        if cx0 > cx1 || cy0 > cy1 {
            return None;
        }
        Some((cx0 as usize, cy0 as usize, cx1 as usize, cy1 as usize))
    }

    /// Call `f(j)` for every point that may lie within `radius` of `(x, y)` (a superset:
    /// callers test the distance).
    #[inline]
    pub fn for_each_candidate(&self, x: f64, y: f64, radius: f64, mut f: impl FnMut(usize)) {
        if self.brute {
            for j in 0..self.n {
                f(j);
            }
            return;
        }
        let Some((cx0, cy0, cx1, cy1)) = self.cell_range(x, y, radius) else {
            return;
        };
        for cy in cy0..=cy1 {
            let row = cy * self.nx;
            for k in self.start[row + cx0] as usize..self.start[row + cx1 + 1] as usize {
                f(self.items[k] as usize);
            }
        }
    }

    /// Like [`for_each_candidate`](Self::for_each_candidate), with each candidate's position:
    /// `f(j, x_j, y_j)`, read from the grid's own bucket-ordered copy (cache-friendly) or, for
    /// a plain scan, from `xs, ys` (the positions the grid was built on).
    #[inline(always)]
    pub fn for_each_near(
        &self,
        xs: &[f64],
        ys: &[f64],
        x: f64,
        y: f64,
        radius: f64,
        mut f: impl FnMut(usize, f64, f64),
    ) {
        if self.brute {
            let n = self.n.min(xs.len()).min(ys.len());
            for (j, (&xj, &yj)) in xs[..n].iter().zip(&ys[..n]).enumerate() {
                f(j, xj, yj);
            }
            return;
        }
        let Some((cx0, cy0, cx1, cy1)) = self.cell_range(x, y, radius) else {
            return;
        };
        for cy in cy0..=cy1 {
            let row = cy * self.nx;
            // the cells of one row are contiguous in bucket order
            let lo = self.start[row + cx0] as usize;
            let hi = self.start[row + cx1 + 1] as usize;
            for k in lo..hi {
                f(self.items[k] as usize, self.px[k], self.py[k]);
            }
        }
    }
}

/// Visit every drone within `range` of `(x, y)` with `hops < 0`: give it `hop` and queue it.
#[inline(always)]
fn expand(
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

/// Reusable buffers for graph searches over the BS + drones disc graph.
#[derive(Default, Clone, Debug)]
pub struct Network {
    pub hops: Vec<i32>,
    queue: Vec<u32>,
    pub grid: Grid,
}

/// The disc graph's parameters.
#[derive(Clone, Copy, Debug)]
pub struct Links {
    pub bs: (f64, f64),
    pub comm_range: f64,
    pub bs_range: f64,
}

/// Which links exist, for the general searches ([`Network::route_or_horizon_by`]). A rule must
/// be symmetric (`link(i, j, d2) == link(j, i, d2)`) and never link beyond [`reach`](Self::reach).
pub trait LinkRule {
    /// Base station position.
    fn bs(&self) -> (f64, f64);
    /// No drone-drone link is longer than this (m).
    fn reach(&self) -> f64;
    /// Whether drone `i` takes part (senders, relays and receivers).
    fn active(&self, i: usize) -> bool;
    /// Whether drones `i` and `j` at squared distance `d2` are linked.
    fn link(&self, i: usize, j: usize, d2: f64) -> bool;
    /// Whether drone `i` at squared distance `d2` from the BS is linked to it.
    fn bs_link(&self, i: usize, d2: f64) -> bool;
    /// For a rule that is a disc graph (a pair links iff `d <= pair_range(i, j)`, a drone and
    /// the BS iff `d <= rbs`): `Some((largest pair range, rbs))`; `None` for random links, for
    /// which no route horizon can be proven.
    fn horizon_ranges(&self) -> Option<(f64, f64)>;
    /// The pair's range for a disc-graph rule (m).
    fn pair_range(&self, i: usize, j: usize) -> f64;
}

impl Network {
    /// Shortest-hop distances (in hops) from every drone to the BS, -1 where there is no
    /// route. A drone within `bs_range` of the BS is 1 hop away. Builds the grid at `xs, ys`.
    pub fn hops_to_bs(&mut self, xs: &[f64], ys: &[f64], links: &Links) -> &[i32] {
        self.grid.build(xs, ys, links.comm_range);
        self.search(xs, ys, links, None);
        &self.hops
    }

    /// Like [`hops_to_bs`](Self::hops_to_bs) but stops at the first drone with `target[i]`;
    /// returns its hop count (the shortest route of any such drone), or `None`.
    pub fn first_reached(&mut self, xs: &[f64], ys: &[f64], links: &Links, target: &[bool]) -> Option<i32> {
        self.grid.build(xs, ys, links.comm_range);
        self.search(xs, ys, links, Some(target))
    }

    fn search(&mut self, xs: &[f64], ys: &[f64], links: &Links, target: Option<&[bool]>) -> Option<i32> {
        let n = xs.len();
        self.hops.clear();
        self.hops.resize(n, -1);
        self.queue.clear();
        let (bx, by) = links.bs;
        expand(
            &mut self.grid,
            xs,
            ys,
            (bx, by),
            links.bs_range,
            &mut self.hops,
            &mut self.queue,
            1,
        );
        // Seeds in index order, so that results never depend on the grid's bucket order.
        self.queue.sort_unstable();
        let mut head = 0;
        while head < self.queue.len() {
            let u = self.queue[head] as usize;
            head += 1;
            if let Some(t) = target {
                if t[u] {
                    return Some(self.hops[u]);
                }
            }
            let hu = self.hops[u];
            let (ux, uy) = (xs[u], ys[u]);
            let before = self.queue.len();
            expand(
                &mut self.grid,
                xs,
                ys,
                (ux, uy),
                links.comm_range,
                &mut self.hops,
                &mut self.queue,
                hu + 1,
            );
            self.queue[before..].sort_unstable();
        }
        None
    }

    /// The shortest route from any drone with `from[i]` to the BS, in hops, or `None`: a
    /// multi-source search outward from those drones, which stops at the first drone within
    /// `bs_range` of the BS. Cheap when the senders are isolated. Builds the grid.
    pub fn route_from(&mut self, xs: &[f64], ys: &[f64], links: &Links, from: &[bool]) -> Option<i32> {
        self.route_or_horizon(xs, ys, links, from, None).ok()
    }

    /// Like [`route_from`](Self::route_from); when there is no route and `max_speed` (the
    /// largest speed of any drone, m/s) is given, returns `Err(h)`: for `h` seconds no route
    /// can appear from these senders, whatever the drones do. A route needs either a drone
    /// reachable from the senders to come within `bs_range` of the BS, or a new link between a
    /// reachable drone and an unreachable one; both take at least their distance gap divided by
    /// the speed (twice the speed for a pair). `Err(0)` without `max_speed`.
    pub fn route_or_horizon(
        &mut self,
        xs: &[f64],
        ys: &[f64],
        links: &Links,
        from: &[bool],
        max_speed: Option<f64>,
    ) -> Result<i32, f64> {
        let n = xs.len();
        self.grid.build(xs, ys, links.comm_range);
        self.hops.clear();
        self.hops.resize(n, -1);
        self.queue.clear();
        for (i, &f) in from.iter().enumerate() {
            if f {
                self.hops[i] = 0;
                self.queue.push(i as u32);
                self.grid.take(i);
            }
        }
        let rb2 = links.bs_range * links.bs_range;
        let (bx, by) = links.bs;
        let mut head = 0;
        while head < self.queue.len() {
            let u = self.queue[head] as usize;
            head += 1;
            let (ux, uy) = (xs[u], ys[u]);
            if dist2(ux, uy, bx, by) <= rb2 {
                return Ok(self.hops[u] + 1);
            }
            let hu = self.hops[u];
            expand(
                &mut self.grid,
                xs,
                ys,
                (ux, uy),
                links.comm_range,
                &mut self.hops,
                &mut self.queue,
                hu + 1,
            );
        }
        let Some(v) = max_speed else { return Err(0.0) };
        if v <= 0.0 {
            return Err(f64::INFINITY);
        }
        // the reachable set is the queue; everyone else has hops < 0
        let look = 2.0 * links.comm_range;
        let mut gap = look - links.comm_range; // pairs the grid does not show are farther than `look`
        let mut bs_gap = f64::INFINITY;
        for &u in &self.queue {
            let u = u as usize;
            let (ux, uy) = (xs[u], ys[u]);
            bs_gap = bs_gap.min(dist2(ux, uy, bx, by).sqrt() - links.bs_range);
            let hops = &self.hops;
            self.grid.for_each_near(xs, ys, ux, uy, look, |j, xj, yj| {
                if hops[j] < 0 {
                    gap = gap.min(dist2(xj, yj, ux, uy).sqrt() - links.comm_range);
                }
            });
        }
        Err((bs_gap / v).min(gap / (2.0 * v)).max(0.0))
    }

    /// Flood from the drones with `mark[i]` over drone-drone links, setting `mark` on every
    /// drone connected to one of them (store-carry-forward sharing). Builds the grid.
    pub fn spread(&mut self, xs: &[f64], ys: &[f64], comm_range: f64, mark: &mut [bool]) {
        self.grid.build(xs, ys, comm_range);
        self.queue.clear();
        for (i, &m) in mark.iter().enumerate() {
            if m {
                self.queue.push(i as u32);
                self.grid.take(i);
            }
        }
        let mut head = 0;
        while head < self.queue.len() {
            let u = self.queue[head] as usize;
            head += 1;
            let (ux, uy) = (xs[u], ys[u]);
            let queue = &mut self.queue;
            if self.grid.is_scan() {
                let rc2 = comm_range * comm_range;
                for j in 0..mark.len() {
                    if !mark[j] && dist2(xs[j], ys[j], ux, uy) <= rc2 {
                        mark[j] = true;
                        queue.push(j as u32);
                    }
                }
            } else {
                self.grid.near_untaken(ux, uy, comm_range, |j| {
                    if !mark[j] {
                        mark[j] = true;
                        queue.push(j as u32);
                    }
                });
            }
        }
    }

    /// [`route_or_horizon`](Self::route_or_horizon) over any [`LinkRule`] (inactive drones,
    /// per-drone ranges, random links). The horizon is returned only when the rule is
    /// [`deterministic`](LinkRule::horizon_ranges) and `max_speed` is given; else `Err(0)`.
    pub fn route_or_horizon_by<L: LinkRule>(
        &mut self,
        xs: &[f64],
        ys: &[f64],
        rule: &L,
        from: &[bool],
        max_speed: Option<f64>,
    ) -> Result<i32, f64> {
        let n = xs.len();
        let reach = rule.reach();
        self.grid.build(xs, ys, reach);
        self.hops.clear();
        self.hops.resize(n, -1);
        self.queue.clear();
        for (i, &f) in from.iter().enumerate() {
            if f && rule.active(i) {
                self.hops[i] = 0;
                self.queue.push(i as u32);
            }
        }
        let (bx, by) = rule.bs();
        let mut head = 0;
        while head < self.queue.len() {
            let u = self.queue[head] as usize;
            head += 1;
            let (ux, uy) = (xs[u], ys[u]);
            if rule.bs_link(u, dist2(ux, uy, bx, by)) {
                return Ok(self.hops[u] + 1);
            }
            let hu = self.hops[u];
            let hops = &mut self.hops;
            let queue = &mut self.queue;
            // candidates in index order, so that a random rule's result never depends on the grid
            let before = queue.len();
            self.grid.for_each_near(xs, ys, ux, uy, reach, |j, xj, yj| {
                if hops[j] < 0 && rule.active(j) && rule.link(u, j, dist2(xj, yj, ux, uy)) {
                    hops[j] = hu + 1;
                    queue.push(j as u32);
                }
            });
            queue[before..].sort_unstable();
        }
        let (Some(v), Some((rmax, rbs))) = (max_speed, rule.horizon_ranges()) else {
            return Err(0.0);
        };
        if v <= 0.0 {
            return Err(f64::INFINITY);
        }
        // as in route_or_horizon, with the pair's range at most `rmax`: a pair the grid does
        // not show within 2 rmax is farther than its own range by more than rmax
        let look = 2.0 * rmax;
        let mut gap = look - rmax;
        let mut bs_gap = f64::INFINITY;
        for &u in &self.queue {
            let u = u as usize;
            let (ux, uy) = (xs[u], ys[u]);
            bs_gap = bs_gap.min(dist2(ux, uy, bx, by).sqrt() - rbs);
            let hops = &self.hops;
            self.grid.for_each_near(xs, ys, ux, uy, look, |j, xj, yj| {
                if hops[j] < 0 && rule.active(j) {
                    gap = gap.min(dist2(xj, yj, ux, uy).sqrt() - rule.pair_range(u, j));
                }
            });
        }
        Err((bs_gap / v).min(gap / (2.0 * v)).max(0.0))
    }

    /// [`spread`](Self::spread) over any [`LinkRule`].
    pub fn spread_by<L: LinkRule>(&mut self, xs: &[f64], ys: &[f64], rule: &L, mark: &mut [bool]) {
        let reach = rule.reach();
        self.grid.build(xs, ys, reach);
        self.queue.clear();
        for (i, &m) in mark.iter().enumerate() {
            if m && rule.active(i) {
                self.queue.push(i as u32);
            }
        }
        let mut head = 0;
        while head < self.queue.len() {
            let u = self.queue[head] as usize;
            head += 1;
            let (ux, uy) = (xs[u], ys[u]);
            let queue = &mut self.queue;
            let before = queue.len();
            self.grid.for_each_near(xs, ys, ux, uy, reach, |j, xj, yj| {
                if !mark[j] && rule.active(j) && rule.link(u, j, dist2(xj, yj, ux, uy)) {
                    mark[j] = true;
                    queue.push(j as u32);
                }
            });
            queue[before..].sort_unstable();
        }
    }

    /// The next hop of drone `i` after [`hops_to_bs`](Self::hops_to_bs) on the same positions:
    /// `None` without a route, `Some(None)` for the BS itself, `Some(Some(j))` for drone `j`,
    /// the neighbour one hop closer (ties: nearest, or lowest index).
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
    use crate::rng::{Purpose, Rng};

    fn brute_hops(xs: &[f64], ys: &[f64], l: &Links) -> Vec<i32> {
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
    fn route_from_senders_equals_search_from_the_bs() {
        for (n, rc) in [(12usize, 900.0), (80, 450.0), (400, 250.0)] {
            for trial in 0..20u64 {
                let mut rng = Rng::stream(9, trial * 1000 + n as u64, Purpose::Swarm);
                let xs: Vec<f64> = (0..n).map(|_| rng.uniform() * 4000.0).collect();
                let ys: Vec<f64> = (0..n).map(|_| rng.uniform() * 4000.0).collect();
                let from: Vec<bool> = (0..n).map(|_| rng.uniform() < 0.1).collect();
                let l = Links {
                    bs: (2000.0, 2000.0),
                    comm_range: rc,
                    bs_range: rc,
                };
                let mut net = Network::default();
                let a = net.route_from(&xs, &ys, &l, &from);
                let b = net.first_reached(&xs, &ys, &l, &from);
                assert_eq!(a, b, "n={n} trial={trial}");
            }
        }
    }

    #[test]
    fn grid_bfs_matches_brute_force() {
        for (n, rc) in [(10usize, 900.0), (60, 500.0), (300, 300.0), (1000, 150.0)] {
            let mut rng = Rng::stream(5, n as u64, Purpose::Swarm);
            let xs: Vec<f64> = (0..n).map(|_| rng.uniform() * 4000.0).collect();
            let ys: Vec<f64> = (0..n).map(|_| rng.uniform() * 4000.0).collect();
            let l = Links {
                bs: (2000.0, 2000.0),
                comm_range: rc,
                bs_range: rc * 1.5,
            };
            let mut net = Network::default();
            let got = net.hops_to_bs(&xs, &ys, &l).to_vec();
            assert_eq!(got, brute_hops(&xs, &ys, &l), "n={n}");
        }
    }
}
