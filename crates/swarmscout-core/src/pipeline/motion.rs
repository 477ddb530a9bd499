//! Move: every stepped drone keeps inside the area (the boundary rule of
//! [`super::boundary`]), then flies straight on for one increment.

use super::boundary::keep_inside;
use crate::mission::Mission;
use crate::planners::Planner;

impl<P: Planner> Mission<P> {
    /// The increment `[ts, te]` (of length `dt`) for every stepped drone: keep inside (a turn
    /// starts a new straight flight and, with `boundary_resets_timer`, a new period), then
    /// advance to `te`, remembering where it started (for detection) and counting down its
    /// decision timer.
    #[inline(always)]
    pub(crate) fn advance(&mut self, ts: f64, te: f64, dt: f64) {
        let cfg = &*self.cfg;
        let (s, w) = (&mut self.swarm, &mut self.work);
        for a in 0..w.stepped.len() {
            let i = w.stepped[a];
            if keep_inside(cfg, s, i, dt, &mut self.rng) {
                w.anchor(s, i, ts);
                if cfg.motion.boundary_resets_timer {
                    w.timer[i] = self.setup.k;
                }
            }
            w.ox[i] = s.x[i];
            w.oy[i] = s.y[i];
            let d = s.speed[i] * (te - w.at[i]);
            s.x[i] = w.ax[i] + d * s.ux[i];
            s.y[i] = w.ay[i] + d * s.uy[i];
            w.timer[i] -= 1;
        }
    }
}
