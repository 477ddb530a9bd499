//! Notify: routes to the base station. The immediate check at the first detection, the later
//! checks after it (skipped while a proven horizon says no route can have appeared), and the
//! same for false alarms.

use super::detect::Sensing;
use crate::config::Info;
use crate::geometry::first_hit;
use crate::mission::{radio_links, Mission};
use crate::network::Network;
use crate::planners::Planner;
use crate::radio::Links;

/// Which drones a route check starts from.
#[derive(Clone, Copy)]
enum RouteFrom {
    /// Who knew at the instant of the immediate check.
    Senders,
    /// Who knows of the target (shared over links first under `info = "component"`).
    Knowers,
    /// Who holds a false alarm (likewise).
    FalseAlarms,
}

/// Increments to wait after a route search's horizon (see [`Network::route_or_horizon`]).
#[inline]
fn wait_for(horizon: f64, ti: f64) -> u32 {
    ((horizon / ti) * (1.0 - 1e-9) - 1.0)
        .floor()
        .clamp(0.0, u32::MAX as f64) as u32
}

fn route_check<L: Links>(
    net: &mut Network,
    xs: &[f64],
    ys: &[f64],
    links: &L,
    from: &mut [bool],
    spread: bool,
    max_speed: Option<f64>,
) -> Result<i32, f64> {
    if spread {
        net.spread(xs, ys, links, from);
    }
    net.route_or_horizon(xs, ys, links, from, max_speed)
}

impl<P: Planner> Mission<P> {
    /// A route from `from` to the BS at the positions `w.ix, w.iy` over the links of
    /// increment `inc`, or the horizon before which none can appear (see
    /// [`Network::route_or_horizon`]). Knowledge is shared over links first when `spread`.
    fn check_route(&mut self, inc: u64, from: RouteFrom, spread: bool, max_speed: Option<f64>) -> Result<i32, f64> {
        let w = &mut self.work;
        let marks = match from {
            RouteFrom::Senders => &mut w.senders,
            RouteFrom::Knowers => &mut w.knows,
            RouteFrom::FalseAlarms => &mut w.false_alarm,
        };
        radio_links!(self, &w.active, inc, |links| {
            route_check(&mut w.net, &w.ix, &w.iy, links, marks, spread, max_speed)
        })
    }

    /// Notification checks of increment `inc` (ending at `te`) after the detect stage found
    /// `sensing`; returns whether the BS is notified now.
    #[inline(always)]
    pub(crate) fn notify(&mut self, inc: u64, te: f64, sensing: Sensing) -> bool {
        let mut checked = false;
        if let Some(first) = sensing.first {
            self.work.positions_at(&self.swarm, first.t_check);
            if let Ok(h) = self.check_route(inc, RouteFrom::Senders, false, None) {
                self.rec.immediate = true;
                self.rec.t_notify = self.rec.t_detect;
                self.rec.hops = h as i64;
                return true;
            }
            self.progress.route_wait = 0;
            checked = first.at_end;
        }
        if !self.progress.detected || checked {
            return false;
        }
        if sensing.new_knowers {
            self.progress.route_wait = 0;
        }
        if self.progress.route_wait > 0 {
            // no route can have appeared yet
            self.progress.route_wait -= 1;
            return false;
        }
        self.work.positions_at(&self.swarm, te);
        let spread = self.cfg.notify.info == Info::Component;
        match self.check_route(inc, RouteFrom::Knowers, spread, Some(self.setup.max_speed)) {
            Ok(h) => {
                self.rec.t_notify = te - self.target.start;
                self.rec.hops = h as i64;
                true
            }
            Err(horizon) => {
                // increments that end strictly before the horizon cannot notify
                self.progress.route_wait = wait_for(horizon, self.setup.ti);
                false
            }
        }
    }

    /// False notification: a route from a drone holding a false alarm, in increment `inc`
    /// (ending at `te`); `new_false` says whether a drone raised one in it.
    pub(crate) fn notify_false(&mut self, inc: u64, te: f64, new_false: bool) {
        if new_false {
            self.progress.false_wait = 0;
        }
        if !self.work.false_alarm.iter().any(|&f| f) {
            return;
        }
        if self.progress.false_wait > 0 {
            self.progress.false_wait -= 1;
            return;
        }
        self.work.positions_at(&self.swarm, te);
        let spread = self.cfg.notify.info == Info::Component;
        match self.check_route(inc, RouteFrom::FalseAlarms, spread, Some(self.setup.max_speed)) {
            Ok(_) => {
                self.rec.t_false_notify = te - self.target.start;
                self.progress.false_notified = true;
            }
            Err(horizon) => self.progress.false_wait = wait_for(horizon, self.setup.ti),
        }
    }

    /// A static swarm: nothing moves, so the run is decided when the target appears.
    pub(crate) fn settle_static(&mut self) {
        if self.target.start > self.cfg.world.mission_time {
            return;
        }
        let (s, w) = (&self.swarm, &mut self.work);
        let (tx, ty) = (self.target.x, self.target.y);
        for i in 0..s.len() {
            if first_hit(s.x[i], s.y[i], 0.0, 0.0, tx, ty, w.sr[i], 0.0).is_some() {
                w.knows[i] = true;
            }
        }
        let Some(d) = w.knows.iter().position(|&k| k) else {
            return;
        };
        self.rec.t_detect = 0.0;
        self.rec.detector = d as i64;
        w.ix.copy_from_slice(&s.x);
        w.iy.copy_from_slice(&s.y);
        w.senders.copy_from_slice(&w.knows);
        let inc = (self.target.start / self.cfg.timing.time_step).floor() as u64;
        if let Ok(h) = self.check_route(inc, RouteFrom::Senders, false, None) {
            self.rec.immediate = true;
            self.rec.t_notify = 0.0;
            self.rec.hops = h as i64;
        }
    }
}
