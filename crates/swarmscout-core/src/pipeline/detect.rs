//! Detect: which drones sense the target during an increment (exactly: where a drone's path
//! first enters the target's disc), with probabilistic looks, and false alarms.

use super::Workspace;
use crate::config::{Config, Detection, ImmediateCheck};
use crate::geometry::first_hit;
use crate::math;
use crate::mission::Mission;
use crate::planners::Planner;
use crate::rng::{key_uniform, Key};
use crate::swarm::Swarm;

/// The target during one increment: where it is at the increment's start and end.
#[derive(Clone, Copy)]
pub(crate) struct TargetSpan {
    t0: (f64, f64),
    t1: (f64, f64),
    moving: bool,
}

/// What the detect stage found in one increment.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Sensing {
    /// The first detection of the mission happened in this increment.
    pub first: Option<FirstDetection>,
    /// Drones that newly know of the target (after the first detection).
    pub new_knowers: bool,
}

/// The first detection: when the immediate check looks for a route.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FirstDetection {
    /// Instant of the immediate check (s).
    pub t_check: f64,
    /// Whether the check is at the increment's end (then it is the increment's only check).
    pub at_end: bool,
}

/// Where drone `i` first enters the target's disc during this increment (`s` in `[s_min, 1]`),
/// or infinity. `far[i]` counts increments in which drone `i` provably cannot reach the disc
/// (it is farther than `r` plus the largest possible closing distance `max_step`, the drones'
/// largest speed plus the target's speed, times the increment); those skip the exact test. A
/// moving target is taken to move linearly within an increment (relative motion).
#[inline]
fn sense(w: &mut Workspace, s: &Swarm, i: usize, tg: &TargetSpan, s_min: f64, max_step: f64) -> f64 {
    if w.far[i] > 0 {
        w.far[i] -= 1;
        return f64::INFINITY;
    }
    let r = w.sr[i];
    let (tx, ty) = tg.t1;
    let hit = if tg.moving {
        let (ax, ay) = (w.ox[i] - tg.t0.0, w.oy[i] - tg.t0.1);
        first_hit(ax, ay, (s.x[i] - tx) - ax, (s.y[i] - ty) - ay, 0.0, 0.0, r, s_min)
    } else {
        first_hit(w.ox[i], w.oy[i], s.x[i] - w.ox[i], s.y[i] - w.oy[i], tx, ty, r, s_min)
    };
    match hit {
        Some(h) => h,
        None => {
            let gap = (math::hypot(s.x[i] - tx, s.y[i] - ty) - r) / max_step;
            w.far[i] = ((gap * (1.0 - 1e-9)).floor() - 1.0).clamp(0.0, u32::MAX as f64) as u32;
            f64::INFINITY
        }
    }
}

/// The random parts of detection that are drawn from counter-based keys.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Keys {
    pub seed: u64,
    pub run: u64,
    pub target: u32,
}

impl Keys {
    /// Probabilistic detection: whether the look of drone `i` in increment `inc` at distance
    /// `d` from the target (within its range `r`) succeeds: `p0 exp(-k (d / r)^2)`.
    #[inline]
    fn look(&self, cfg: &Config, inc: u64, i: usize, d: f64, r: f64) -> bool {
        let q = d / r;
        let p = cfg.sensing.detection_p0 * math::exp(-cfg.sensing.detection_falloff * q * q);
        key_uniform(self.seed, self.run, Key::Look, inc, i as u64, self.target as u64) < p
    }

    /// Whether drone `i` raises a false alarm in increment `inc` (probability `p`).
    #[inline]
    fn false_alarm(&self, inc: u64, i: usize, p: f64) -> bool {
        key_uniform(self.seed, self.run, Key::FalseAlarm, inc, i as u64, 0) < p
    }
}

/// Probabilistic detection: the look of drone `i` at the first instant `h` (fraction of the
/// increment) it is within its sensing range of the target.
#[inline]
#[allow(clippy::too_many_arguments)]
fn look(cfg: &Config, keys: &Keys, w: &Workspace, s: &Swarm, i: usize, tg: &TargetSpan, h: f64, inc: u64) -> bool {
    let px = w.ox[i] + h * (s.x[i] - w.ox[i]);
    let py = w.oy[i] + h * (s.y[i] - w.oy[i]);
    let qx = tg.t0.0 + h * (tg.t1.0 - tg.t0.0);
    let qy = tg.t0.1 + h * (tg.t1.1 - tg.t0.1);
    let r = w.sr[i];
    let d = math::hypot(px - qx, py - qy).min(r);
    keys.look(cfg, inc, i, d, r)
}

impl<P: Planner> Mission<P> {
    /// The target over the increment `[ts, te]`.
    fn target_span(&self, ts: f64, te: f64) -> TargetSpan {
        let t = &self.target;
        if t.moves() {
            TargetSpan {
                t0: t.at(ts, self.cfg.world.area_side),
                t1: t.at(te, self.cfg.world.area_side),
                moving: true,
            }
        } else {
            TargetSpan {
                t0: (t.x, t.y),
                t1: (t.x, t.y),
                moving: false,
            }
        }
    }

    /// Sensing in increment `inc` (`[ts, te]`, of length `dt`), while the target is present:
    /// the first detection (with the detection record and who knows at the immediate check),
    /// or the drones that newly know.
    #[inline(always)]
    pub(crate) fn detect(&mut self, inc: u64, ts: f64, te: f64, dt: f64) -> Sensing {
        let s_min = ((self.target.start - ts) / dt).max(0.0);
        let tg = self.target_span(ts, te);
        let (cfg, s, w, c) = (&*self.cfg, &self.swarm, &mut self.work, &self.setup);
        let mut out = Sensing::default();
        if self.progress.detected {
            for a in 0..w.stepped.len() {
                let i = w.stepped[a];
                if !w.knows[i] {
                    let h = sense(w, s, i, &tg, s_min, c.max_step);
                    if h.is_finite() && (!c.probabilistic || look(cfg, &c.keys, w, s, i, &tg, h, inc)) {
                        w.knows[i] = true;
                        out.new_knowers = true;
                    }
                }
            }
            return out;
        }
        let mut best = f64::INFINITY;
        for a in 0..w.stepped.len() {
            let i = w.stepped[a];
            let mut h = sense(w, s, i, &tg, s_min, c.max_step);
            if c.probabilistic && h.is_finite() && !look(cfg, &c.keys, w, s, i, &tg, h, inc) {
                h = f64::INFINITY;
            }
            w.hit[i] = h;
            best = best.min(h);
        }
        if best.is_finite() {
            self.progress.detected = true;
            let at_end = cfg.sensing.detection == Detection::IncrementEnd;
            let t_star = if at_end { te } else { ts + best * dt };
            self.rec.t_detect = (t_star - self.target.start).max(0.0);
            self.rec.detector = w.hit.iter().position(|&h| h == best).unwrap_or(0) as i64;
            // the end-of-increment check is the immediate one; otherwise it is at the
            // detection instant, and drones that sense later in the increment know at its end
            let check_at_end = at_end || cfg.notify.immediate_check == ImmediateCheck::IncrementEnd;
            for i in 0..s.len() {
                w.senders[i] = if check_at_end {
                    w.hit[i].is_finite()
                } else {
                    w.hit[i] <= best
                };
                w.knows[i] = w.hit[i].is_finite();
            }
            out.first = Some(FirstDetection {
                t_check: if check_at_end { te } else { t_star },
                at_end: check_at_end,
            });
        }
        out
    }

    /// False alarms in increment `inc` while the target is present; returns whether a drone
    /// raised a new one.
    pub(crate) fn false_alarms(&mut self, inc: u64, ts: f64, te: f64) -> bool {
        let p = -math::exp_m1(-self.cfg.sensing.false_alarm_rate * (te - ts.max(self.target.start)));
        let w = &mut self.work;
        let mut new_false = false;
        for i in 0..self.swarm.len() {
            if w.active[i] && !w.false_alarm[i] && self.setup.keys.false_alarm(inc, i, p) {
                w.false_alarm[i] = true;
                new_false = true;
            }
        }
        new_false
    }
}
