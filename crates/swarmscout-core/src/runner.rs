//! One run as an explicit sequence of stages per increment, in the order the model fixes
//! (decide, keep inside the area, move, detect, notify), and the Monte Carlo batch over rayon.

use rayon::prelude::*;

use crate::config::{BoundaryRule, Config, Detection, ImmediateCheck, Info, InitialHeading, SpeedModel};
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
}

/// The observer that records nothing.
pub struct NoObserver;
impl Observer for NoObserver {}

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
    knows: Vec<bool>,
    due: Vec<bool>,
    timer: Vec<u32>,
    headings: Vec<f64>,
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
            knows: vec![false; n],
            due: vec![false; n],
            timer: vec![0; n],
            headings: vec![0.0; n],
            net: Network::default(),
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
                if let Some(h) = w.net.first_reached(&s.x, &s.y, &links, &w.knows) {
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
    let mut detected = false;
    let mut notified = false;
    for step in 0..cfg.n_steps() {
        let t = step as f64 * ti;
        let dt = (cfg.mission_time - t).min(ti);
        let t_end = t + dt;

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
        // 2. boundary rule, 3. move
        for i in 0..n {
            if keep_inside(cfg, &mut s, i, dt, &mut rng) && cfg.boundary_resets_timer {
                w.timer[i] = k;
            }
            w.ox[i] = s.x[i];
            w.oy[i] = s.y[i];
            let step_len = s.speed[i] * dt;
            s.x[i] += step_len * s.ux[i];
            s.y[i] += step_len * s.uy[i];
            w.timer[i] -= 1;
        }
        // 4. detection and 5. notification, while the target is present
        let mut done = false;
        if t_end >= target.start && !notified {
            let s_min = ((target.start - t) / dt).max(0.0);
            if !detected {
                let mut best = f64::INFINITY;
                for i in 0..n {
                    let h = first_hit(w.ox[i], w.oy[i], s.x[i] - w.ox[i], s.y[i] - w.oy[i], tx, ty, r, s_min)
                        .unwrap_or(f64::INFINITY);
                    w.hit[i] = h;
                    best = best.min(h);
                }
                if best.is_finite() {
                    detected = true;
                    let at_end = cfg.detection == Detection::IncrementEnd;
                    let t_star = if at_end { t_end } else { t + best * dt };
                    rec.t_detect = (t_star - target.start).max(0.0);
                    rec.detector = w.hit.iter().position(|&h| h == best).unwrap_or(0) as i64;
                    let check_at_end = at_end || cfg.immediate_check == ImmediateCheck::IncrementEnd;
                    let route = if check_at_end {
                        for i in 0..n {
                            w.knows[i] = w.hit[i].is_finite();
                        }
                        w.net.first_reached(&s.x, &s.y, &links, &w.knows)
                    } else {
                        for i in 0..n {
                            w.knows[i] = w.hit[i] <= best;
                            w.ix[i] = w.ox[i] + best * (s.x[i] - w.ox[i]);
                            w.iy[i] = w.oy[i] + best * (s.y[i] - w.oy[i]);
                        }
                        w.net.first_reached(&w.ix, &w.iy, &links, &w.knows)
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
                    if check_at_end {
                        // the end-of-increment check was the immediate one
                        notified = done;
                        obs.frame(t_end, &s, &w.knows, any_due);
                        if done && !obs.full_mission() {
                            break;
                        }
                        continue;
                    }
                }
            } else {
                for i in 0..n {
                    if !w.knows[i]
                        && first_hit(w.ox[i], w.oy[i], s.x[i] - w.ox[i], s.y[i] - w.oy[i], tx, ty, r, s_min).is_some()
                    {
                        w.knows[i] = true;
                    }
                }
            }
            if detected && !done {
                if cfg.info == Info::Component {
                    w.net.spread(&s.x, &s.y, cfg.comm_range, &mut w.knows);
                }
                if let Some(h) = w.net.first_reached(&s.x, &s.y, &links, &w.knows) {
                    rec.t_notify = t_end - target.start;
                    rec.hops = h as i64;
                    done = true;
                }
            }
        }
        notified |= done;
        obs.frame(t_end, &s, &w.knows, any_due);
        // once the BS is notified no metric can change, whatever the planner does next
        if notified && !obs.full_mission() {
            break;
        }
    }
    rec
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
