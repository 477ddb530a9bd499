//! Roster: drones that join late or leave (battery), at decision instants. Inactive drones
//! wait outside the area, beyond every link, at speed 0.

use super::Workspace;
use crate::config::Config;
use crate::mission::Mission;
use crate::planners::Planner;
use crate::swarm::Swarm;

/// The increments (at decision instants) of each drone's join and leave, and where inactive
/// drones wait.
pub(crate) struct Roster {
    pub join: Vec<u64>,
    pub leave: Vec<u64>,
    park: (f64, f64),
    launch_speed: Vec<f64>,
    launch_heading: Vec<f64>,
}

impl Roster {
    /// The roster of a launched swarm, or `None` when every drone flies the whole mission.
    /// `reach` is the longest link of the radio.
    pub fn new(cfg: &Config, s: &Swarm, reach: f64) -> Option<Roster> {
        if cfg.team.drone_join_times.is_none() && cfg.team.battery_time.is_none() {
            return None;
        }
        let n = cfg.team.drones;
        let k = cfg.decision_steps() as f64;
        let tk = k * cfg.timing.time_step;
        // the first decision instant at or after t, in increments
        let at_decision = |t: f64| -> u64 { ((t / tk - 1e-9).ceil().max(0.0) * k).min(u64::MAX as f64 / 2.0) as u64 };
        let join: Vec<u64> = (0..n)
            .map(|i| cfg.team.drone_join_times.as_ref().map_or(0, |v| at_decision(v[i])))
            .collect();
        let leave: Vec<u64> = (0..n)
            .map(|i| match cfg.team.battery_time {
                Some(b) => at_decision(join[i] as f64 * cfg.timing.time_step + b).max(join[i] + 1),
                None => u64::MAX,
            })
            .collect();
        // beyond every link and every planner's neighbour range from any point of the area
        let far = reach
            .max(cfg.links.comm_range)
            .max(cfg.sensing.sensing_range)
            .max(cfg.links.bs_range);
        let off = -(cfg.world.area_side + 4.0 * (far + cfg.world.area_side));
        Some(Roster {
            join,
            leave,
            park: (off, off),
            launch_speed: s.speed.clone(),
            launch_heading: s.heading.clone(),
        })
    }

    /// The first join or leave after increment `step`, or `u64::MAX`.
    pub fn next_event(&self, step: u64) -> u64 {
        self.join
            .iter()
            .chain(self.leave.iter())
            .copied()
            .filter(|&e| e > step)
            .min()
            .unwrap_or(u64::MAX)
    }

    pub fn park(&self, s: &mut Swarm, w: &mut Workspace, i: usize) {
        s.x[i] = self.park.0;
        s.y[i] = self.park.1;
        s.speed[i] = 0.0;
        w.active[i] = false;
        w.knows[i] = false;
        w.false_alarm[i] = false;
    }

    /// Apply the joins and leaves of increment `step`; returns whether a drone joined.
    fn apply(&self, step: u64, cfg: &Config, s: &mut Swarm, w: &mut Workspace) -> bool {
        let mut joined = false;
        for i in 0..s.len() {
            if self.leave[i] == step && w.active[i] {
                self.park(s, w, i);
            } else if self.join[i] == step && step < self.leave[i] && !w.active[i] {
                let (bx, by) = cfg.bs();
                s.x[i] = bx;
                s.y[i] = by;
                s.speed[i] = self.launch_speed[i];
                s.set_heading(i, self.launch_heading[i]);
                w.active[i] = true;
                w.timer[i] = 0;
                w.far[i] = 0;
                joined = true;
            }
        }
        joined
    }
}

impl<P: Planner> Mission<P> {
    /// Drones join and leave at this decision instant; a new drone can make a route at once.
    pub(crate) fn update_roster(&mut self) {
        let step = self.progress.step;
        if let Some(ro) = &self.roster {
            if (ro.join.contains(&step) || ro.leave.contains(&step))
                && ro.apply(step, &self.cfg, &mut self.swarm, &mut self.work)
            {
                self.progress.route_wait = 0;
                self.progress.false_wait = 0;
            }
            self.progress.next_event = ro.next_event(step);
        }
    }
}
