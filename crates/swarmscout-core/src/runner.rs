//! One run as an explicit sequence of stages per increment, in the order the model fixes
//! (decide, keep inside the area, move, detect, notify), and the Monte Carlo batch over rayon.

use rayon::prelude::*;

use crate::config::{BoundaryRule, Config, Detection, ImmediateCheck, Info, InitialHeading, Launch, SpeedModel};
use crate::geometry::{first_hit, inside_square};
use crate::mission::{RunRecord, Target};
use crate::network::{Links, Network};
use crate::planners::{Planner, PlannerKind, View};
use crate::rng::{Purpose, Rng};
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

/// Launch state: every drone above the BS, with its speed and launch heading.
fn launch(cfg: &Config, rng: &mut Rng) -> Swarm {
    let n = cfg.drones;
    let (bx, by) = cfg.bs();
    let mut s = Swarm::at(n, bx, by);
    for i in 0..n {
        s.speed[i] = match cfg.speed_model {
            SpeedModel::Fixed => cfg.speed,
            SpeedModel::Uniform | SpeedModel::UniformPerDecision => rng.uniform() * cfg.speed,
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
}

impl Scratch {
    fn new(n: usize) -> Self {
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

/// Where drone `i` first enters the target's disc during this increment (`s` in `[s_min, 1]`),
/// or infinity. `far[i]` counts increments in which drone `i` provably cannot reach the disc
/// (it is farther than `r` plus its largest possible travel); those skip the exact test.
#[inline]
fn sense(w: &mut Scratch, s: &Swarm, i: usize, target: (f64, f64), r: f64, s_min: f64, max_step: f64) -> f64 {
    if w.far[i] > 0 {
        w.far[i] -= 1;
        return f64::INFINITY;
    }
    let (tx, ty) = target;
    match first_hit(w.ox[i], w.oy[i], s.x[i] - w.ox[i], s.y[i] - w.oy[i], tx, ty, r, s_min) {
        Some(h) => h,
        None => {
            let gap = ((s.x[i] - tx).hypot(s.y[i] - ty) - r) / max_step;
            w.far[i] = ((gap * (1.0 - 1e-9)).floor() - 1.0).clamp(0.0, u32::MAX as f64) as u32;
            f64::INFINITY
        }
    }
}

/// Simulate run `run` of `cfg` with `planner`. Deterministic in `(cfg, seed, run)`.
pub fn run_one<P: Planner, O: Observer>(
    cfg: &Config,
    planner: &mut P,
    seed: u64,
    run: u64,
    target_duration: Option<f64>,
    obs: &mut O,
) -> RunRecord {
    let target = Target::draw(cfg, seed, run, target_duration);
    let mut rec = RunRecord::new(run, &target);
    let mut rng = Rng::stream(seed, run, Purpose::Swarm);
    let mut s = launch(cfg, &mut rng);
    planner.init(cfg, &mut s, &mut rng);
    let n = s.len();
    let mut w = Scratch::new(n);
    let links = Links { bs: cfg.bs(), comm_range: cfg.comm_range, bs_range: cfg.bs_range };
    let r = cfg.sensing_range;
    let (tx, ty) = (target.x, target.y);
    obs.frame(0.0, &s, &w.knows, false);

    if planner.is_static() {
        // Nothing moves: the run is decided when the target appears.
        if target.start <= cfg.mission_time {
            for i in 0..n {
                if first_hit(s.x[i], s.y[i], 0.0, 0.0, tx, ty, r, 0.0).is_some() {
                    w.knows[i] = true;
                }
            }
            if let Some(d) = w.knows.iter().position(|&k| k) {
                rec.t_detect = 0.0;
                rec.detector = d as i64;
                if let Some(h) = w.net.route_from(&s.x, &s.y, &links, &w.knows) {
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
    // no drone moves farther than this in one increment, whatever its speed model
    let max_step = cfg.speed * ti;
    let every_increment = obs.wants_frames();
    let mut detected = false;
    let mut notified = false;
    // increments to wait before the next route check can possibly succeed
    let mut route_wait: u32 = 0;
    let mut step: u64 = 0;
    while step < n_steps {
        let t = time_at(step);

        // 1. decisions, all due drones from one snapshot
        let mut any_due = false;
        for i in 0..n {
            w.due[i] = w.timer[i] == 0;
            any_due |= w.due[i];
        }
        if any_due {
            w.headings.copy_from_slice(&s.heading);
            let view = View { cfg, t, swarm: &s, due: &w.due, knows: &w.knows, bs: links.bs };
            planner.decide(&view, &mut w.headings, &mut rng);
            for i in 0..n {
                if w.due[i] {
                    if w.headings[i] != s.heading[i] {
                        s.set_heading(i, w.headings[i]);
                    }
                    w.timer[i] = k;
                    if cfg.speed_model == SpeedModel::UniformPerDecision {
                        s.speed[i] = rng.uniform() * cfg.speed;
                    }
                }
            }
        }

        // The period: no decision can fall inside it (a boundary turn only ever delays one).
        let period = (w.timer.iter().copied().min().unwrap_or(1).max(1) as u64).min(n_steps - step);
        let t_end_period = time_at(step + period);
        let watching = t_end_period >= target.start && !notified;
        let appears_inside = watching && target.start > t;
        // A drone that flies straight and stays inside, and cannot reach the target's disc,
        // needs no per-increment work: it is "coasting", moved once at the end of the period.
        w.active.clear();
        for i in 0..n {
            let stepped = every_increment
                || period == 1
                || appears_inside
                || !stays_inside(cfg, &s, i, t_end_period - t)
                || (watching && (w.far[i] as u64) < period && !w.knows[i]);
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
            let ts = time_at(step + m);
            let te = time_at(step + m + 1);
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
                let mut new_knowers = false;
                let mut checked = false;
                if !detected {
                    let mut best = f64::INFINITY;
                    for a in 0..w.active.len() {
                        let i = w.active[a];
                        let h = sense(&mut w, &s, i, (tx, ty), r, s_min, max_step);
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
                        if let Some(h) = w.net.route_from(&w.ix, &w.iy, &links, &w.knows) {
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
                        if !w.knows[i] && sense(&mut w, &s, i, (tx, ty), r, s_min, max_step).is_finite() {
                            w.knows[i] = true;
                            new_knowers = true;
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
                        if cfg.info == Info::Component {
                            w.net.spread(&w.ix, &w.iy, cfg.comm_range, &mut w.knows);
                        }
                        match w.net.route_or_horizon(&w.ix, &w.iy, &links, &w.knows, Some(cfg.speed)) {
                            Ok(h) => {
                                rec.t_notify = te - target.start;
                                rec.hops = h as i64;
                                done = true;
                            }
                            Err(horizon) => {
                                // increments that end strictly before the horizon cannot notify
                                route_wait = ((horizon / ti) * (1.0 - 1e-9) - 1.0).floor().clamp(0.0, u32::MAX as f64) as u32;
                            }
                        }
                    }
                }
            }
            notified |= done;
            if every_increment {
                obs.frame(te, &s, &w.knows, any_due && m == 0);
            }
            // once the BS is notified no metric can change, whatever the planner does next
            if notified && !obs.full_mission() {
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
        if notified && !obs.full_mission() {
            break;
        }
    }
    rec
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
                    .unwrap_or_else(|_| rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a 1-thread pool")),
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
    let work = || {
        (first_run..first_run + runs)
            .into_par_iter()
            .map_init(|| kind.build(), |p, run| run_one(cfg, p, seed, run, target_duration, &mut NoObserver))
            .collect::<Vec<_>>()
    };
    Ok(if threads == 0 { work() } else { pool(threads).install(work) })
}
