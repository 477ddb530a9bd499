//! Coasting, the engine's one shortcut: a drone that flies straight through a whole period,
//! stays inside the area and provably cannot reach the target's disc needs no work per
//! increment. It is moved once, at the period's end, to anchor + v (t - t_anchor): the same
//! bits as stepping it every increment. Inactive drones (not joined yet, or left) coast at
//! speed 0 where they wait. A mission that must show every increment (a recording) steps
//! every drone.

use crate::config::Config;
use crate::mission::{Mission, Period};
use crate::planners::Planner;
use crate::swarm::Swarm;

/// Whether drone `i`, flying straight on, stays inside the area for `duration` seconds.
#[inline(always)]
fn stays_inside(cfg: &Config, s: &Swarm, i: usize, duration: f64) -> bool {
    let d = s.speed[i] * duration;
    let side = cfg.world.area_side;
    // a margin well above rounding, so that coasting never lands a hair outside
    let m = 1e-9 * side;
    let x = s.x[i] + d * s.ux[i];
    let y = s.y[i] + d * s.uy[i];
    x >= m && x <= side - m && y >= m && y <= side - m
}

impl<P: Planner> Mission<P> {
    /// The period that starts now, after a decision: it ends at the next decision, join or
    /// leave (a boundary turn only ever delays a decision). Splits the drones into stepped
    /// and coasting ones and anchors every drone's flight here.
    pub(crate) fn plan_period(&mut self, decided: bool) -> Period {
        let step = self.progress.step;
        let t = self.setup.time_at(step);
        let w = &mut self.work;
        let s = &self.swarm;
        let mut len = (w.timer.iter().copied().min().unwrap_or(1).max(1) as u64).min(self.setup.n_steps - step);
        if self.progress.next_event != u64::MAX {
            len = len.min(self.progress.next_event - step);
        }
        let t_end = self.setup.time_at(step + len);
        let watching = t_end >= self.target.start && !self.progress.notified;
        let appears_inside = watching && self.target.start > t;
        w.stepped.clear();
        for i in 0..s.len() {
            let stepped = w.active[i]
                && (self.opts.every_increment
                    || len == 1
                    || appears_inside
                    || !stays_inside(&self.cfg, s, i, t_end - t)
                    || (watching && (w.far[i] as u64) < len && !w.knows[i]));
            w.coasting[i] = !stepped;
            w.hit[i] = f64::INFINITY;
            w.anchor(s, i, t);
            if stepped {
                w.stepped.push(i);
            }
        }
        Period {
            start: step,
            len,
            done: 0,
            decided,
            watching,
        }
    }

    /// The period ends after `steps` increments: coasting drones fly them in one move.
    pub(crate) fn coast(&mut self, period: &Period, steps: u64) {
        let t_last = self.setup.time_at(period.start + steps);
        let (s, w) = (&mut self.swarm, &mut self.work);
        let n = s.len();
        // slices of one length, so that the loop needs no bounds checks
        let (x, y, speed, ux, uy) = (&mut s.x[..n], &mut s.y[..n], &s.speed[..n], &s.ux[..n], &s.uy[..n]);
        let (ax, ay, at) = (&w.ax[..n], &w.ay[..n], &w.at[..n]);
        let (coasting, timer, far) = (&w.coasting[..n], &mut w.timer[..n], &mut w.far[..n]);
        for i in 0..n {
            if coasting[i] {
                let d = speed[i] * (t_last - at[i]);
                x[i] = ax[i] + d * ux[i];
                y[i] = ay[i] + d * uy[i];
                timer[i] -= steps as u32;
                if period.watching {
                    far[i] = far[i].saturating_sub(steps as u32);
                }
            }
        }
    }
}
