//! Decide: at a decision instant every due drone takes a new heading, from one snapshot of
//! the whole swarm. The headings are the planner's, unless the outside set its own.

use crate::config::SpeedModel;
use crate::mission::Mission;
use crate::planners::{Planner, View};

impl<P: Planner> Mission<P> {
    /// Which drones are due, and the planner's headings for them (into `w.headings`).
    /// Returns whether any drone is due.
    pub(crate) fn plan_headings(&mut self) -> bool {
        let n = self.swarm.len();
        let w = &mut self.work;
        let mut any_due = false;
        for i in 0..n {
            w.due[i] = w.timer[i] == 0;
            any_due |= w.due[i];
        }
        if any_due {
            w.headings.copy_from_slice(&self.swarm.heading);
            let t = self.setup.time_at(self.progress.step);
            if self.proto.is_some() {
                self.decide_from_views(t);
                return true;
            }
            let view = View {
                cfg: &self.cfg,
                t,
                swarm: &self.swarm,
                due: &w.due,
                knows: &w.knows,
                bs: self.cfg.bs(),
                next_hop: None,
            };
            self.planner.decide(&view, &mut w.headings, &mut self.rng);
        }
        any_due
    }

    /// Every due drone takes its heading in `w.headings`, restarts its timer and (under the
    /// `uniform_per_decision` speed model) draws a new speed.
    pub(crate) fn apply_headings(&mut self) {
        let (s, w) = (&mut self.swarm, &mut self.work);
        for i in 0..s.len() {
            if w.due[i] {
                if w.headings[i] != s.heading[i] {
                    s.set_heading(i, w.headings[i]);
                }
                w.timer[i] = self.setup.k;
                if self.cfg.team.speed_model == SpeedModel::UniformPerDecision {
                    s.speed[i] = self.rng.uniform() * w.vmax[i];
                    if !w.active[i] {
                        s.speed[i] = 0.0;
                    }
                }
            }
        }
    }
}
