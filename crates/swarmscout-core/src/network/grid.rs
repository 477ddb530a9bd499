//! A uniform bucket grid over drone positions: neighbour queries whose cost per drone stays
//! flat when the swarm grows at constant density. Below a few dozen drones a plain scan wins.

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
    // after `rebind`: how far the points may have moved from where their buckets were filled
    slack: f64,
}

impl Grid {
    /// Whether the grid of `n` points is a plain scan: its queries visit the points in index
    /// order.
    pub fn scans(n: usize) -> bool {
        n < BRUTE_FORCE_BELOW
    }

    /// Bucket the points with cells of side at least `cell`. Below a few dozen points the
    /// queries are a plain scan.
    pub fn build(&mut self, xs: &[f64], ys: &[f64], cell: f64) {
        let n = xs.len();
        self.n = n;
        self.slack = 0.0;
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

    /// Use these buckets, filled for the positions the grid was [`build`](Self::build)t on, for
    /// positions `xs, ys` of the same points, each within `slack` of its build position (for
    /// example the swarm predicted a short time ahead): queries widen their cell range by
    /// `slack` and test the new positions, so they find exactly what a grid built on `xs, ys`
    /// would, without a new bucket sort. Every point is untaken again.
    pub fn rebind(&mut self, xs: &[f64], ys: &[f64], slack: f64) {
        debug_assert_eq!(xs.len(), self.n);
        self.slack = slack;
        if self.brute {
            return;
        }
        for (k, &i) in self.items.iter().enumerate() {
            self.px[k] = xs[i as usize];
            self.py[k] = ys[i as usize];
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
        let radius = radius + self.slack;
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
