//! One run as an explicit sequence of stages per increment, in the order the model fixes
//! (decide, keep inside the area, move, detect, notify), and the Monte Carlo batch over rayon.

use rayon::prelude::*;

use crate::config::{
    BoundaryRule, Config, Detection, DetectionModel, ImmediateCheck, Info, InitialHeading, Launch, Radio, SpeedModel,
    LINK_TAIL_WIDTHS,
};
use crate::geometry::{first_hit, inside_square};
use crate::mission::{RunRecord, Target};
use crate::network::{LinkRule, Links, Network};
use crate::planners::{Planner, PlannerKind, View};
use crate::rng::{key_uniform, Key, Purpose, Rng};
use crate::swarm::Swarm;

/// Tries of the boundary rule's draw before heading for the area's centre.
const MAX_BOUNDARY_DRAWS: usize = 64;

/// Watches a run (for recordings). The default methods do nothing and cost nothing.
pub trait Observer {
    /// After the increment ending at `t` (and once at `t = 0`); `decided` marks increments
    /// that began with a decision.
    fn frame(&mut self, _t: f64, _swarm: &Swarm, _knows: &[bool], _decided: bool) {}
    /// Whether the run should go on to the mission's end after the BS is notified (the
    /// record does not change; only what the observer sees does).
    fn full_mission(&self) -> bool {
        false
    }
    /// Whether the observer needs every increment (frames); otherwise the engine may move
    /// drones that fly straight through a whole decision period in one step.
    fn wants_frames(&self) -> bool {
        true
    }
}

/// The observer that records nothing.
pub struct NoObserver;
impl Observer for NoObserver {
    fn wants_frames(&self) -> bool {
        false
    }
}

/// Launch state: every drone above the BS, with its speed and launch heading. `vmax[i]` is
/// drone `i`'s speed (fixed model) or the top of its uniform speed draw.
fn launch(cfg: &Config, rng: &mut Rng, vmax: &[f64]) -> Swarm {
    let n = cfg.drones;
    let (bx, by) = cfg.bs();
    let mut s = Swarm::at(n, bx, by);
    for i in 0..n {
        s.speed[i] = match cfg.speed_model {
            SpeedModel::Fixed => vmax[i],
            SpeedModel::Uniform | SpeedModel::UniformPerDecision => rng.uniform() * vmax[i],
        };
    }
    match cfg.initial_heading {
        InitialHeading::Uniform => {
            for i in 0..n {
                let th = rng.angle();
                s.set_heading(i, th);
            }
        }
        InitialHeading::Spread => {
            let offset = rng.angle();
            for i in 0..n {
                s.set_heading(i, offset + std::f64::consts::TAU * i as f64 / n as f64);
            }
        }
    }
    if cfg.launch == Launch::Uniform {
        for i in 0..n {
            s.x[i] = rng.uniform() * cfg.area_side;
            s.y[i] = rng.uniform() * cfg.area_side;
        }
    }
    s
}

/// The boundary rule for drone `i` over a step of `dt`: returns whether it turned.
#[inline]
fn keep_inside(cfg: &Config, s: &mut Swarm, i: usize, dt: f64, rng: &mut Rng) -> bool {
    let step = s.speed[i] * dt;
    let side = cfg.area_side;
    if inside_square(s.x[i] + step * s.ux[i], s.y[i] + step * s.uy[i], side) {
        return false;
    }
    match cfg.boundary_rule {
        BoundaryRule::Resample => {
            for _ in 0..MAX_BOUNDARY_DRAWS {
                let th = rng.angle();
                let (sn, cs) = th.sin_cos();
                if inside_square(s.x[i] + step * cs, s.y[i] + step * sn, side) {
                    s.set_heading(i, th);
                    return true;
                }
            }
        }
        BoundaryRule::Reflect => {
            let (mut ux, mut uy) = (s.ux[i], s.uy[i]);
            let nx = s.x[i] + step * ux;
            let ny = s.y[i] + step * uy;
            if !(0.0..=side).contains(&nx) {
                ux = -ux;
            }
            if !(0.0..=side).contains(&ny) {
                uy = -uy;
            }
            if inside_square(s.x[i] + step * ux, s.y[i] + step * uy, side) {
                s.set_heading(i, uy.atan2(ux));
                return true;
            }
        }
    }
    let c = side / 2.0;
    s.set_heading(i, (c - s.y[i]).atan2(c - s.x[i]));
    true
}

/// Scratch arrays of one run, allocated once.
struct Scratch {
    ox: Vec<f64>,
    oy: Vec<f64>,
    ix: Vec<f64>,
    iy: Vec<f64>,
    hit: Vec<f64>,
    far: Vec<u32>,
    knows: Vec<bool>,
    due: Vec<bool>,
    timer: Vec<u32>,
    headings: Vec<f64>,
    coasting: Vec<bool>,
    active: Vec<usize>,
    // anchor of each drone's straight flight: position and time of the period's start or
    // of its last turn; positions are always anchor + v (t - t_anchor), so that a drone moved
    // once per period and one moved every increment land on the same bits
    ax: Vec<f64>,
    ay: Vec<f64>,
    at: Vec<f64>,
    net: Network,
    // realism options (docs/realism.md)
    /// sensing range of each drone (m)
    sr: Vec<f64>,
    /// speed, or top of the uniform speed draw, of each drone (m/s)
    vmax: Vec<f64>,
    /// whether the drone takes part in the mission now (joined and not left)
    alive: Vec<bool>,
    /// whether the drone holds a false alarm
    fknows: Vec<bool>,
}

impl Scratch {
    fn new(cfg: &Config) -> Self {
        let n = cfg.drones;
        Scratch {
            ox: vec![0.0; n],
            oy: vec![0.0; n],
            ix: vec![0.0; n],
            iy: vec![0.0; n],
            hit: vec![f64::INFINITY; n],
            far: vec![0; n],
            knows: vec![false; n],
            due: vec![false; n],
            timer: vec![0; n],
            headings: vec![0.0; n],
            coasting: vec![false; n],
            active: Vec::with_capacity(n),
            ax: vec![0.0; n],
            ay: vec![0.0; n],
            at: vec![0.0; n],
            net: Network::default(),
            sr: cfg
                .drone_sensing_ranges
                .clone()
                .unwrap_or_else(|| vec![cfg.sensing_range; n]),
            vmax: cfg.drone_speeds.clone().unwrap_or_else(|| vec![cfg.speed; n]),
            alive: vec![true; n],
            fknows: vec![false; n],
        }
    }

    /// Every drone's position at time `t` of the current period, into `ix, iy`.
    fn positions_at(&mut self, s: &Swarm, t: f64) {
        for i in 0..s.len() {
            let d = s.speed[i] * (t - self.at[i]);
            self.ix[i] = self.ax[i] + d * s.ux[i];
            self.iy[i] = self.ay[i] + d * s.uy[i];
        }
    }

    /// Drone `i` flies straight on from where it is at time `t`.
    #[inline]
    fn anchor(&mut self, s: &Swarm, i: usize, t: f64) {
        self.ax[i] = s.x[i];
        self.ay[i] = s.y[i];
        self.at[i] = t;
    }
}

/// The target during one increment: where it is at the increment's start and end.
#[derive(Clone, Copy)]
struct TargetSpan {
    t0: (f64, f64),
    t1: (f64, f64),
    moving: bool,
}

/// Where drone `i` first enters the target's disc during this increment (`s` in `[s_min, 1]`),
/// or infinity. `far[i]` counts increments in which drone `i` provably cannot reach the disc
/// (it is farther than `r` plus the largest possible closing distance `max_step`, the drones'
/// largest speed plus the target's speed, times the increment); those skip the exact test. A
/// moving target is taken to move linearly within an increment (relative motion).
#[inline]
fn sense(w: &mut Scratch, s: &Swarm, i: usize, tg: &TargetSpan, s_min: f64, max_step: f64) -> f64 {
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
            let gap = ((s.x[i] - tx).hypot(s.y[i] - ty) - r) / max_step;
            w.far[i] = ((gap * (1.0 - 1e-9)).floor() - 1.0).clamp(0.0, u32::MAX as f64) as u32;
            f64::INFINITY
        }
    }
}

/// The random parts of one run that are drawn from counter-based keys (docs/realism.md).
struct Keys<'a> {
    cfg: &'a Config,
    seed: u64,
    run: u64,
    target: u32,
}

impl Keys<'_> {
    /// Probabilistic detection: whether the look of drone `i` in increment `inc` at distance
    /// `d` from the target (within its range `r`) succeeds: `p0 exp(-k (d / r)^2)`.
    #[inline]
    fn look(&self, inc: u64, i: usize, d: f64, r: f64) -> bool {
        let q = d / r;
        let p = self.cfg.detection_p0 * (-self.cfg.detection_falloff * q * q).exp();
        key_uniform(self.seed, self.run, Key::Look, inc, i as u64, self.target as u64) < p
    }

    /// Whether drone `i` raises a false alarm in increment `inc` (probability `p`).
    #[inline]
    fn false_alarm(&self, inc: u64, i: usize, p: f64) -> bool {
        key_uniform(self.seed, self.run, Key::FalseAlarm, inc, i as u64, 0) < p
    }
}

/// The links of notification (docs/realism.md): the radio model over the active drones.
struct RadioRule<'a> {
    cfg: &'a Config,
    alive: &'a [bool],
    ranges: Option<&'a [f64]>,
    bs: (f64, f64),
    seed: u64,
    run: u64,
    /// the increment whose link draws are used
    inc: u64,
    reach: f64,
    rmax: f64,
    n: u64,
}

/// Shadowing is clipped to this many standard deviations, which bounds the longest link.
const SHADOWING_CLIP: f64 = 6.0;

impl<'a> RadioRule<'a> {
    fn new(cfg: &'a Config, alive: &'a [bool], seed: u64, run: u64) -> Self {
        let rmax = cfg.max_comm_range();
        let reach = match cfg.radio {
            Radio::Disc => rmax,
            Radio::Probabilistic => rmax + LINK_TAIL_WIDTHS * cfg.link_width,
            Radio::LogDistance => {
                let extra = SHADOWING_CLIP * cfg.shadowing_sigma_db / (10.0 * cfg.path_loss_exponent);
                cfg.log_distance_range() * 10f64.powf(extra) * (1.0 + 1e-12)
            }
        };
        RadioRule {
            cfg,
            alive,
            ranges: cfg.drone_comm_ranges.as_deref(),
            bs: cfg.bs(),
            seed,
            run,
            inc: 0,
            reach,
            rmax,
            n: cfg.drones as u64,
        }
    }

    /// Whether the pair `(a, b)` (`b = n` is the BS) at squared distance `d2`, of disc range
    /// `r`, is linked in this increment.
    #[inline]
    fn pair(&self, a: u64, b: u64, d2: f64, r: f64) -> bool {
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        match self.cfg.radio {
            Radio::Disc => d2 <= r * r,
            Radio::Probabilistic => {
                let d = d2.sqrt();
                let w = self.cfg.link_width;
                if d > r + LINK_TAIL_WIDTHS * w {
                    return false;
                }
                let p = 1.0 / (1.0 + ((d - r) / w).exp());
                key_uniform(self.seed, self.run, Key::Link, self.inc, lo, hi) < p
            }
            Radio::LogDistance => {
                let c = self.cfg;
                let d = d2.sqrt();
                if d > self.reach {
                    return false;
                }
                let pl = c.path_loss_ref_db + 10.0 * c.path_loss_exponent * (d / c.path_loss_ref_distance).log10();
                let shadow = if c.shadowing_sigma_db > 0.0 {
                    let u1 = key_uniform(self.seed, self.run, Key::Link, self.inc, lo, hi);
                    let u2 = key_uniform(self.seed, self.run, Key::Link2, self.inc, lo, hi);
                    let z = (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                    c.shadowing_sigma_db * z.clamp(-SHADOWING_CLIP, SHADOWING_CLIP)
                } else {
                    0.0
                };
                c.tx_power_dbm - pl - shadow >= c.rx_threshold_dbm
            }
        }
    }
}

impl LinkRule for RadioRule<'_> {
    fn bs(&self) -> (f64, f64) {
        self.bs
    }
    fn reach(&self) -> f64 {
        self.reach
    }
    #[inline]
    fn active(&self, i: usize) -> bool {
        self.alive[i]
    }
    #[inline]
    fn link(&self, i: usize, j: usize, d2: f64) -> bool {
        self.pair(i as u64, j as u64, d2, self.pair_range(i, j))
    }
    #[inline]
    fn bs_link(&self, i: usize, d2: f64) -> bool {
        self.pair(i as u64, self.n, d2, self.cfg.bs_range)
    }
    fn horizon_ranges(&self) -> Option<(f64, f64)> {
        (self.cfg.radio == Radio::Disc).then_some((self.rmax, self.cfg.bs_range))
    }
    #[inline]
    fn pair_range(&self, i: usize, j: usize) -> f64 {
        match self.ranges {
            Some(r) => r[i].min(r[j]),
            None => self.cfg.comm_range,
        }
    }
}

/// Drones that join late or leave: the increments (at decision instants) of each drone's
/// join and leave, and where inactive drones wait (outside the area, beyond every link).
struct Roster {
    join: Vec<u64>,
    leave: Vec<u64>,
    park: (f64, f64),
    launch_speed: Vec<f64>,
    launch_heading: Vec<f64>,
}

impl Roster {
    fn new(cfg: &Config, s: &Swarm, reach: f64) -> Option<Roster> {
        if cfg.drone_join_times.is_none() && cfg.battery_time.is_none() {
            return None;
        }
        let n = cfg.drones;
        let k = cfg.decision_steps() as f64;
        let tk = k * cfg.time_step;
        // the first decision instant at or after t, in increments
        let at_decision = |t: f64| -> u64 { ((t / tk - 1e-9).ceil().max(0.0) * k).min(u64::MAX as f64 / 2.0) as u64 };
        let join: Vec<u64> = (0..n)
            .map(|i| cfg.drone_join_times.as_ref().map_or(0, |v| at_decision(v[i])))
            .collect();
        let leave: Vec<u64> = (0..n)
            .map(|i| match cfg.battery_time {
                Some(b) => at_decision(join[i] as f64 * cfg.time_step + b).max(join[i] + 1),
                None => u64::MAX,
            })
            .collect();
        // beyond every link and every planner's neighbour range from any point of the area
        let far = reach.max(cfg.comm_range).max(cfg.sensing_range).max(cfg.bs_range);
        let off = -(cfg.area_side + 4.0 * (far + cfg.area_side));
        Some(Roster {
            join,
            leave,
            park: (off, off),
            launch_speed: s.speed.clone(),
            launch_heading: s.heading.clone(),
        })
    }

    /// The first join or leave after increment `step`, or `u64::MAX`.
    fn next_event(&self, step: u64) -> u64 {
        self.join
            .iter()
            .chain(self.leave.iter())
            .copied()
            .filter(|&e| e > step)
            .min()
            .unwrap_or(u64::MAX)
    }

    fn park(&self, s: &mut Swarm, w: &mut Scratch, i: usize) {
        s.x[i] = self.park.0;
        s.y[i] = self.park.1;
        s.speed[i] = 0.0;
        w.alive[i] = false;
        w.knows[i] = false;
        w.fknows[i] = false;
    }

    /// Apply the joins and leaves of increment `step`; returns whether a drone joined.
    fn apply(&self, step: u64, cfg: &Config, s: &mut Swarm, w: &mut Scratch) -> bool {
        let mut joined = false;
        for i in 0..s.len() {
            if self.leave[i] == step && w.alive[i] {
                self.park(s, w, i);
            } else if self.join[i] == step && step < self.leave[i] && !w.alive[i] {
                let (bx, by) = cfg.bs();
                s.x[i] = bx;
                s.y[i] = by;
                s.speed[i] = self.launch_speed[i];
                s.set_heading(i, self.launch_heading[i]);
                w.alive[i] = true;
                w.timer[i] = 0;
                w.far[i] = 0;
                joined = true;
            }
        }
        joined
    }
}

/// Increments to wait after a route search's horizon (see Network::route_or_horizon).
#[inline]
fn wait_for(horizon: f64, ti: f64) -> u32 {
    ((horizon / ti) * (1.0 - 1e-9) - 1.0)
        .floor()
        .clamp(0.0, u32::MAX as f64) as u32
}

/// Simulate run `run` of `cfg` with `planner` (its first target). Deterministic in `(cfg, seed, run)`.
pub fn run_one<P: Planner, O: Observer>(
    cfg: &Config,
    planner: &mut P,
    seed: u64,
    run: u64,
    target_duration: Option<f64>,
    obs: &mut O,
) -> RunRecord {
    run_target(cfg, planner, seed, run, 0, target_duration, obs)
}

/// Simulate run `run` of `cfg` against its target `k` (`targets` > 1: every target of a run
/// meets the same swarm, since the planner does not react to detection).
pub fn run_target<P: Planner, O: Observer>(
    cfg: &Config,
    planner: &mut P,
    seed: u64,
    run: u64,
    k_target: u32,
    target_duration: Option<f64>,
    obs: &mut O,
) -> RunRecord {
    let target = Target::draw_nth(cfg, seed, run, k_target, target_duration);
    let mut rec = RunRecord::new(run, &target);
    rec.target = k_target;
    let mut rng = Rng::stream(seed, run, Purpose::Swarm);
    let mut w = Scratch::new(cfg);
    let mut s = launch(cfg, &mut rng, &w.vmax);
    planner.init(cfg, &mut s, &mut rng);
    let n = s.len();
    let links = Links {
        bs: cfg.bs(),
        comm_range: cfg.comm_range,
        bs_range: cfg.bs_range,
    };
    // the paper's model: the original fast path, bit for bit
    let paper = cfg.is_paper_model();
    let probe = RadioRule::new(cfg, &w.alive, seed, run);
    let reach = probe.reach;
    let general_links = !(cfg.radio == Radio::Disc && cfg.drone_comm_ranges.is_none());
    let keys = Keys {
        cfg,
        seed,
        run,
        target: k_target,
    };
    let roster = Roster::new(cfg, &s, reach);
    if let Some(ro) = &roster {
        for i in 0..n {
            if ro.join[i] > 0 {
                ro.park(&mut s, &mut w, i);
            }
        }
    }
    // whether the search over links must go through the general rule
    let general = general_links || roster.is_some();
    let (tx, ty) = (target.x, target.y);
    obs.frame(0.0, &s, &w.knows, false);

    if planner.is_static() {
        // Nothing moves: the run is decided when the target appears.
        if target.start <= cfg.mission_time {
            for i in 0..n {
                if first_hit(s.x[i], s.y[i], 0.0, 0.0, tx, ty, w.sr[i], 0.0).is_some() {
                    w.knows[i] = true;
                }
            }
            if let Some(d) = w.knows.iter().position(|&k| k) {
                rec.t_detect = 0.0;
                rec.detector = d as i64;
                let h = if general {
                    let mut rule = RadioRule::new(cfg, &w.alive, seed, run);
                    rule.inc = (target.start / cfg.time_step).floor() as u64;
                    w.net.route_or_horizon_by(&s.x, &s.y, &rule, &w.knows, None).ok()
                } else {
                    w.net.route_from(&s.x, &s.y, &links, &w.knows)
                };
                if let Some(h) = h {
                    rec.immediate = true;
                    rec.t_notify = 0.0;
                    rec.hops = h as i64;
                }
            }
        }
        return rec;
    }

    let k = cfg.decision_steps();
    let ti = cfg.time_step;
    let n_steps = cfg.n_steps();
    let time_at = |step: u64| (step as f64 * ti).min(cfg.mission_time);
    // no drone closes in on the target faster than this in one increment, whatever its
    // speed model: the largest drone speed plus the target's speed
    let max_step = if paper {
        cfg.speed * ti
    } else {
        (cfg.max_speed() + cfg.target_speed) * ti
    };
    let max_speed = cfg.max_speed();
    let probabilistic = cfg.detection_model == DetectionModel::Probabilistic;
    let false_alarms = cfg.false_alarm_rate > 0.0;
    let every_increment = obs.wants_frames();
    let mut detected = false;
    let mut notified = false;
    let mut false_notified = !false_alarms;
    // increments to wait before the next route check can possibly succeed
    let mut route_wait: u32 = 0;
    let mut false_wait: u32 = 0;
    let mut step: u64 = 0;
    let mut next_event = roster.as_ref().map_or(u64::MAX, |r| r.next_event(0));
    while step < n_steps {
        let t = time_at(step);

        // 0. drones join and leave, at decision instants
        if let Some(ro) = &roster {
            // a new drone can make a route at once
            if (ro.join.contains(&step) || ro.leave.contains(&step)) && ro.apply(step, cfg, &mut s, &mut w) {
                route_wait = 0;
                false_wait = 0;
            }
            next_event = ro.next_event(step);
        }

        // 1. decisions, all due drones from one snapshot
        let mut any_due = false;
        for i in 0..n {
            w.due[i] = w.timer[i] == 0;
            any_due |= w.due[i];
        }
        if any_due {
            w.headings.copy_from_slice(&s.heading);
            let view = View {
                cfg,
                t,
                swarm: &s,
                due: &w.due,
                knows: &w.knows,
                bs: links.bs,
            };
            planner.decide(&view, &mut w.headings, &mut rng);
            for i in 0..n {
                if w.due[i] {
                    if w.headings[i] != s.heading[i] {
                        s.set_heading(i, w.headings[i]);
                    }
                    w.timer[i] = k;
                    if cfg.speed_model == SpeedModel::UniformPerDecision {
                        s.speed[i] = rng.uniform() * w.vmax[i];
                        if !w.alive[i] {
                            s.speed[i] = 0.0;
                        }
                    }
                }
            }
        }

        // The period: no decision can fall inside it (a boundary turn only ever delays one),
        // nor a join or leave.
        let mut period = (w.timer.iter().copied().min().unwrap_or(1).max(1) as u64).min(n_steps - step);
        if next_event != u64::MAX {
            period = period.min(next_event - step);
        }
        let t_end_period = time_at(step + period);
        let watching = t_end_period >= target.start && !notified;
        let appears_inside = watching && target.start > t;
        // A drone that flies straight and stays inside, and cannot reach the target's disc,
        // needs no per-increment work: it is "coasting", moved once at the end of the period.
        // Inactive drones (not joined yet, or left) coast at speed 0 where they wait.
        w.active.clear();
        for i in 0..n {
            let stepped = w.alive[i]
                && (every_increment
                    || period == 1
                    || appears_inside
                    || !stays_inside(cfg, &s, i, t_end_period - t)
                    || (watching && (w.far[i] as u64) < period && !w.knows[i]));
            w.coasting[i] = !stepped;
            w.hit[i] = f64::INFINITY;
            w.anchor(&s, i, t);
            if stepped {
                w.active.push(i);
            }
        }

        let mut done = false;
        let mut steps_done = period;
        for m in 0..period {
            let inc = step + m;
            let ts = time_at(inc);
            let te = time_at(inc + 1);
            let dt = te - ts;
            // 2. boundary rule, 3. move (decided drones were handled above)
            for a in 0..w.active.len() {
                let i = w.active[a];
                if keep_inside(cfg, &mut s, i, dt, &mut rng) {
                    w.anchor(&s, i, ts);
                    if cfg.boundary_resets_timer {
                        w.timer[i] = k;
                    }
                }
                w.ox[i] = s.x[i];
                w.oy[i] = s.y[i];
                let d = s.speed[i] * (te - w.at[i]);
                s.x[i] = w.ax[i] + d * s.ux[i];
                s.y[i] = w.ay[i] + d * s.uy[i];
                w.timer[i] -= 1;
            }
            // 4. detection and 5. notification, while the target is present
            if te >= target.start && !notified {
                let s_min = ((target.start - ts) / dt).max(0.0);
                let tg = if target.moves() {
                    TargetSpan {
                        t0: target.at(ts, cfg.area_side),
                        t1: target.at(te, cfg.area_side),
                        moving: true,
                    }
                } else {
                    TargetSpan {
                        t0: (tx, ty),
                        t1: (tx, ty),
                        moving: false,
                    }
                };
                let mut new_knowers = false;
                let mut checked = false;
                if !detected {
                    let mut best = f64::INFINITY;
                    for a in 0..w.active.len() {
                        let i = w.active[a];
                        let mut h = sense(&mut w, &s, i, &tg, s_min, max_step);
                        if probabilistic && h.is_finite() && !look(&keys, &w, &s, i, &tg, h, inc) {
                            h = f64::INFINITY;
                        }
                        w.hit[i] = h;
                        best = best.min(h);
                    }
                    if best.is_finite() {
                        detected = true;
                        let at_end = cfg.detection == Detection::IncrementEnd;
                        let t_star = if at_end { te } else { ts + best * dt };
                        rec.t_detect = (t_star - target.start).max(0.0);
                        rec.detector = w.hit.iter().position(|&h| h == best).unwrap_or(0) as i64;
                        checked = at_end || cfg.immediate_check == ImmediateCheck::IncrementEnd;
                        if checked {
                            // the end-of-increment check is the immediate one
                            for i in 0..n {
                                w.knows[i] = w.hit[i].is_finite();
                            }
                            w.positions_at(&s, te);
                        } else {
                            for i in 0..n {
                                w.knows[i] = w.hit[i] <= best;
                            }
                            w.positions_at(&s, t_star);
                        }
                        let route = if general {
                            let mut rule = RadioRule::new(cfg, &w.alive, seed, run);
                            rule.inc = inc;
                            w.net.route_or_horizon_by(&w.ix, &w.iy, &rule, &w.knows, None).ok()
                        } else {
                            w.net.route_from(&w.ix, &w.iy, &links, &w.knows)
                        };
                        if let Some(h) = route {
                            rec.immediate = true;
                            rec.t_notify = rec.t_detect;
                            rec.hops = h as i64;
                            done = true;
                        }
                        // drones that sensed later in the detection increment know at its end
                        for i in 0..n {
                            w.knows[i] |= w.hit[i].is_finite();
                        }
                        route_wait = 0;
                    }
                } else {
                    for a in 0..w.active.len() {
                        let i = w.active[a];
                        if !w.knows[i] {
                            let h = sense(&mut w, &s, i, &tg, s_min, max_step);
                            if h.is_finite() && (!probabilistic || look(&keys, &w, &s, i, &tg, h, inc)) {
                                w.knows[i] = true;
                                new_knowers = true;
                            }
                        }
                    }
                }
                if detected && !done && !checked {
                    if new_knowers {
                        route_wait = 0;
                    }
                    if route_wait > 0 {
                        // no route can have appeared yet (see Network::route_or_horizon)
                        route_wait -= 1;
                    } else {
                        w.positions_at(&s, te);
                        let found = if general {
                            let mut rule = RadioRule::new(cfg, &w.alive, seed, run);
                            rule.inc = inc;
                            if cfg.info == Info::Component {
                                w.net.spread_by(&w.ix, &w.iy, &rule, &mut w.knows);
                            }
                            w.net
                                .route_or_horizon_by(&w.ix, &w.iy, &rule, &w.knows, Some(max_speed))
                        } else {
                            if cfg.info == Info::Component {
                                w.net.spread(&w.ix, &w.iy, cfg.comm_range, &mut w.knows);
                            }
                            w.net.route_or_horizon(&w.ix, &w.iy, &links, &w.knows, Some(max_speed))
                        };
                        match found {
                            Ok(h) => {
                                rec.t_notify = te - target.start;
                                rec.hops = h as i64;
                                done = true;
                            }
                            Err(horizon) => {
                                // increments that end strictly before the horizon cannot notify
                                route_wait = wait_for(horizon, ti);
                            }
                        }
                    }
                }
            }
            // false alarms while the target is present, and false notifications
            if !false_notified && te >= target.start {
                let p = -(-cfg.false_alarm_rate * (te - ts.max(target.start))).exp_m1();
                let mut new_false = false;
                for i in 0..n {
                    if w.alive[i] && !w.fknows[i] && keys.false_alarm(inc, i, p) {
                        w.fknows[i] = true;
                        new_false = true;
                    }
                }
                if new_false {
                    false_wait = 0;
                }
                if w.fknows.iter().any(|&f| f) {
                    if false_wait > 0 {
                        false_wait -= 1;
                    } else {
                        w.positions_at(&s, te);
                        let mut rule = RadioRule::new(cfg, &w.alive, seed, run);
                        rule.inc = inc;
                        if cfg.info == Info::Component {
                            w.net.spread_by(&w.ix, &w.iy, &rule, &mut w.fknows);
                        }
                        match w
                            .net
                            .route_or_horizon_by(&w.ix, &w.iy, &rule, &w.fknows, Some(max_speed))
                        {
                            Ok(_) => {
                                rec.t_false_notify = te - target.start;
                                false_notified = true;
                            }
                            Err(horizon) => false_wait = wait_for(horizon, ti),
                        }
                    }
                }
            }
            notified |= done;
            if every_increment {
                obs.frame(te, &s, &w.knows, any_due && m == 0);
            }
            // once the BS is notified no metric can change, whatever the planner does next
            if notified && false_notified && !obs.full_mission() {
                steps_done = m + 1;
                break;
            }
        }
        // coasting drones fly the whole period in one move
        let t_last = time_at(step + steps_done);
        for i in 0..n {
            if w.coasting[i] {
                let d = s.speed[i] * (t_last - w.at[i]);
                s.x[i] = w.ax[i] + d * s.ux[i];
                s.y[i] = w.ay[i] + d * s.uy[i];
                w.timer[i] -= steps_done as u32;
                if watching {
                    w.far[i] = w.far[i].saturating_sub(steps_done as u32);
                }
            }
        }
        step += steps_done;
        if notified && false_notified && !obs.full_mission() {
            break;
        }
    }
    rec
}

/// Probabilistic detection: the look of drone `i` at the first instant `h` (fraction of the
/// increment) it is within its sensing range of the target.
#[inline]
fn look(keys: &Keys, w: &Scratch, s: &Swarm, i: usize, tg: &TargetSpan, h: f64, inc: u64) -> bool {
    let px = w.ox[i] + h * (s.x[i] - w.ox[i]);
    let py = w.oy[i] + h * (s.y[i] - w.oy[i]);
    let qx = tg.t0.0 + h * (tg.t1.0 - tg.t0.0);
    let qy = tg.t0.1 + h * (tg.t1.1 - tg.t0.1);
    let r = w.sr[i];
    let d = (px - qx).hypot(py - qy).min(r);
    keys.look(inc, i, d, r)
}

/// Whether drone `i`, flying straight on, stays inside the area for `duration` seconds.
#[inline]
fn stays_inside(cfg: &Config, s: &Swarm, i: usize, duration: f64) -> bool {
    let d = s.speed[i] * duration;
    let side = cfg.area_side;
    // a margin well above rounding, so that coasting never lands a hair outside
    let m = 1e-9 * side;
    let x = s.x[i] + d * s.ux[i];
    let y = s.y[i] + d * s.uy[i];
    x >= m && x <= side - m && y >= m && y <= side - m
}

/// A thread pool per thread count, built once.
fn pool(threads: usize) -> std::sync::Arc<rayon::ThreadPool> {
    use std::collections::HashMap;
    use std::sync::{Arc, Mutex, OnceLock};
    static POOLS: OnceLock<Mutex<HashMap<usize, Arc<rayon::ThreadPool>>>> = OnceLock::new();
    let map = POOLS.get_or_init(|| Mutex::new(HashMap::new()));
    let mut map = map.lock().unwrap_or_else(|e| e.into_inner());
    map.entry(threads)
        .or_insert_with(|| {
            Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap_or_else(|_| {
                        rayon::ThreadPoolBuilder::new()
                            .num_threads(1)
                            .build()
                            .expect("a 1-thread pool")
                    }),
            )
        })
        .clone()
}

/// Runs `first_run .. first_run + runs` of `cfg` in parallel on `threads` threads (0: all
/// cores). The records are in run order and bit-identical for any thread count or split.
pub fn run_batch(
    cfg: &Config,
    seed: u64,
    first_run: u64,
    runs: u64,
    threads: usize,
    target_duration: Option<f64>,
) -> Result<Vec<RunRecord>, String> {
    cfg.validate()?;
    let kind = PlannerKind::from_name(&cfg.planner)?;
    if cfg.target_start == crate::config::TargetStart::Uniform && target_duration.is_none() {
        return Err("target_start: `uniform` needs a target duration".into());
    }
    if let Some(td) = target_duration {
        if !(td.is_finite() && td > 0.0) {
            return Err(format!("target duration: `{td}` must be a finite number > 0"));
        }
    }
    first_run.checked_add(runs).ok_or("runs: first_run + runs overflows")?;
    let targets = cfg.targets;
    let work = || {
        if targets == 1 {
            (first_run..first_run + runs)
                .into_par_iter()
                .map_init(
                    || kind.build(),
                    |p, run| run_one(cfg, p, seed, run, target_duration, &mut NoObserver),
                )
                .collect::<Vec<_>>()
        } else {
            (first_run..first_run + runs)
                .into_par_iter()
                .map_init(
                    || kind.build(),
                    |p, run| {
                        (0..targets)
                            .map(|k| run_target(cfg, p, seed, run, k, target_duration, &mut NoObserver))
                            .collect::<Vec<_>>()
                    },
                )
                .flatten_iter()
                .collect::<Vec<_>>()
        }
    };
    Ok(if threads == 0 {
        work()
    } else {
        pool(threads).install(work)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::test_config;

    #[test]
    fn a_link_needs_the_smaller_of_both_ranges() {
        let mut cfg = test_config();
        cfg.drones = 3;
        cfg.drone_comm_ranges = Some(vec![100.0, 300.0, 300.0]);
        let alive = vec![true, true, false];
        let rule = RadioRule::new(&cfg, &alive, 1, 2);
        assert!(rule.link(0, 1, 99.0 * 99.0) && rule.link(1, 0, 100.0 * 100.0));
        assert!(!rule.link(0, 1, 150.0 * 150.0));
        assert!(rule.link(1, 2, 250.0 * 250.0));
        assert!(!rule.active(2));
        assert_eq!(rule.horizon_ranges(), Some((300.0, cfg.bs_range)));
    }

    #[test]
    fn general_search_equals_the_disc_search_and_random_links_are_symmetric() {
        use crate::rng::{Purpose, Rng};
        let mut cfg = test_config();
        for (n, rc) in [(12usize, 900.0), (80, 450.0)] {
            cfg.drones = n;
            cfg.comm_range = rc;
            cfg.bs_range = rc;
            let alive = vec![true; n];
            for trial in 0..10u64 {
                let mut rng = Rng::stream(3, trial, Purpose::Swarm);
                let xs: Vec<f64> = (0..n).map(|_| rng.uniform() * 4000.0).collect();
                let ys: Vec<f64> = (0..n).map(|_| rng.uniform() * 4000.0).collect();
                let from: Vec<bool> = (0..n).map(|_| rng.uniform() < 0.1).collect();
                let links = Links {
                    bs: cfg.bs(),
                    comm_range: rc,
                    bs_range: rc,
                };
                let mut net = Network::default();
                cfg.radio = Radio::Disc;
                let a = net.route_or_horizon(&xs, &ys, &links, &from, Some(5.0));
                let rule = RadioRule::new(&cfg, &alive, 1, trial);
                let b = net.route_or_horizon_by(&xs, &ys, &rule, &from, Some(5.0));
                match (a, b) {
                    (Ok(x), Ok(y)) => assert_eq!(x, y),
                    (Err(x), Err(y)) => {
                        assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "{x} {y}")
                    }
                    other => panic!("{other:?}"),
                }
                cfg.radio = Radio::Probabilistic;
                let rule = RadioRule::new(&cfg, &alive, 1, trial);
                for i in 0..n {
                    for j in 0..n {
                        let d2 = (xs[i] - xs[j]).powi(2) + (ys[i] - ys[j]).powi(2);
                        assert_eq!(rule.link(i, j, d2), rule.link(j, i, d2));
                    }
                }
                // random links prove no horizon: a failed search never allows skipping
                if let Err(h) = net.route_or_horizon_by(&xs, &ys, &rule, &from, Some(5.0)) {
                    assert_eq!(h, 0.0);
                }
                assert_eq!(rule.horizon_ranges(), None);
            }
        }
    }

    #[test]
    fn probabilistic_link_rate_follows_the_logistic() {
        let mut cfg = test_config();
        cfg.radio = Radio::Probabilistic;
        cfg.comm_range = 500.0;
        cfg.link_width = 50.0;
        let alive = vec![true; 2];
        for (d, p) in [
            (500.0f64, 0.5f64),
            (550.0, 1.0 / (1.0 + 1f64.exp())),
            (400.0, 1.0 / (1.0 + (-2f64).exp())),
        ] {
            let m = 40_000u64;
            let mut k = 0u64;
            for inc in 0..m {
                let mut rule = RadioRule::new(&cfg, &alive, 9, 0);
                rule.inc = inc;
                k += rule.link(0, 1, d * d) as u64;
            }
            let sd = (p * (1.0 - p) / m as f64).sqrt();
            assert!(
                (k as f64 / m as f64 - p).abs() < 4.0 * sd,
                "d={d}: {} vs {p}",
                k as f64 / m as f64
            );
        }
    }

    #[test]
    fn log_distance_without_shadowing_is_its_disc() {
        let mut cfg = test_config();
        cfg.radio = Radio::LogDistance;
        let r = cfg.log_distance_range();
        assert!((r - 1000.0).abs() < 1e-9);
        let alive = vec![true; 2];
        let rule = RadioRule::new(&cfg, &alive, 0, 0);
        assert!(rule.link(0, 1, (r * (1.0 - 1e-9)).powi(2)));
        assert!(!rule.link(0, 1, (r * (1.0 + 1e-9)).powi(2)));
    }
}
