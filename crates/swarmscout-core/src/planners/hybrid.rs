//! Weighted hybrid of the paper's two planners: at each decision a drone turns to the blend
//! `w u_cov + (1 - w) u_conn` of the unit heading the coverage rule would take and the one the
//! connectivity rule would take (`w = hybrid_weight`). `w = 1` runs the coverage planner and
//! `w = 0` the connectivity planner themselves, so both are reproduced bit for bit.

use super::connectivity::{pull_heading, Choice};
use super::{Connectivity, Coverage, Planner, View};
use crate::math;
use crate::rng::Rng;

#[derive(Clone, Debug, Default)]
pub struct Hybrid {
    coverage: Coverage,
    connectivity: Connectivity,
}

/// The blended heading, or `None` (keep the current heading) when the blend vanishes.
fn blend(w: f64, cov: (f64, f64), conn: (f64, f64)) -> Option<f64> {
    let x = w * cov.0 + (1.0 - w) * conn.0;
    let y = w * cov.1 + (1.0 - w) * conn.1;
    if x.abs() < 1e-12 && y.abs() < 1e-12 {
        None
    } else {
        Some(math::atan2(y, x))
    }
}

impl Planner for Hybrid {
    fn decide(&mut self, view: &View, headings: &mut [f64], rng: &mut Rng) {
        let w = view.cfg.planners.hybrid_weight;
        if w >= 1.0 {
            return self.coverage.decide(view, headings, rng);
        }
        if w <= 0.0 {
            return self.connectivity.decide(view, headings, rng);
        }
        let s = view.swarm;
        let range = self.coverage.prepare(view);
        let coverage = &self.coverage;
        // the connectivity rule runs for every due drone in index order, as in the pure
        // planner, so its random draws (the A_s turn) come in the same order
        self.connectivity.for_each_choice(view, rng, |i, choice| {
            let keep = (s.ux[i], s.uy[i]);
            let cov = match coverage.resultant(view, i, range) {
                Some((rx, ry)) if rx != 0.0 || ry != 0.0 => {
                    let n = math::hypot(rx, ry);
                    (rx / n, ry / n)
                }
                _ => keep,
            };
            let conn = match choice {
                Choice::Keep => keep,
                Choice::Heading(th) => (math::cos(th), math::sin(th)),
                Choice::Pull(x, y) => {
                    let th = pull_heading(s, i, (x, y));
                    (math::cos(th), math::sin(th))
                }
            };
            if let Some(th) = blend(w, cov, conn) {
                headings[i] = th;
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blend_is_the_weighted_direction() {
        let th = blend(0.5, (1.0, 0.0), (0.0, 1.0)).unwrap();
        assert!((th - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        let th = blend(0.75, (1.0, 0.0), (0.0, 1.0)).unwrap();
        assert!((th - math::atan(1.0f64 / 3.0)).abs() < 1e-12);
        assert!(blend(0.5, (1.0, 0.0), (-1.0, 0.0)).is_none());
    }

    #[test]
    fn the_end_weights_are_the_papers_planners() {
        use crate::batch::run_batch;
        use crate::config::test_config;
        for (w, pure) in [(1.0, "coverage"), (0.0, "connectivity")] {
            let mut a = test_config();
            a.planner = "hybrid".into();
            a.planners.hybrid_weight = w;
            a.world.mission_time = 600.0;
            let mut b = a.clone();
            b.planner = pure.into();
            let ra = run_batch(&a, 3, 0, 12, 1, None).unwrap();
            let rb = run_batch(&b, 3, 0, 12, 1, None).unwrap();
            for (x, y) in ra.iter().zip(&rb) {
                assert!(x.same_bits(y), "w = {w} differs from {pure} in run {}", x.run);
            }
        }
    }
}
