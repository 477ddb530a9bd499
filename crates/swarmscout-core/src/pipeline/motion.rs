//! Move: every stepped drone flies straight on for one increment.

use crate::mission::Mission;
use crate::planners::Planner;

impl<P: Planner> Mission<P> {
    /// Advance every stepped drone to the end `te` of the increment (remembering where it
    /// started, for detection), counting down its decision timer.
    pub(crate) fn advance(&mut self, te: f64) {
        let (s, w) = (&mut self.s, &mut self.w);
        for a in 0..w.active.len() {
            let i = w.active[a];
            w.ox[i] = s.x[i];
            w.oy[i] = s.y[i];
            let d = s.speed[i] * (te - w.at[i]);
            s.x[i] = w.ax[i] + d * s.ux[i];
            s.y[i] = w.ay[i] + d * s.uy[i];
            w.timer[i] -= 1;
        }
    }
}
