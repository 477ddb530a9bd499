//! Many missions stepped together, one decision period at a time, each step filling
//! fixed-size observations, rewards and end flags: the engine side of the reinforcement-
//! learning environments (`swarmscout.env` in Python).
//!
//! A [`VecMissions`] holds `num_envs` missions of one scenario. [`VecMissions::step`] takes
//! every drone's heading of every mission (rad, in `[-pi, pi]`), applies them at the decision
//! instant where each mission stands, runs each mission to its next decision instant (over
//! rayon, one mission per task: the results do not depend on the thread count) and writes the
//! observations. With autoreset a mission that ended is replaced, at the next step, by the
//! next run of its seed (its actions are then ignored and its reward is 0).
//!
//! Observations, per drone, `f32`: the features [`OWN`] (the drone's own state) then
//! [`NEIGHBOUR`] for each of the `K` nearest other active drones within the communication
//! range (nearest first, ties by index; missing slots all zero). Under the protocol network
//! (`network = "protocol"`) each agent observes its own tables instead of the truth: its route
//! and hop count are those of its own routing table, and its neighbour slots the drones it heard
//! of, where it believes them (the planners' picture), their route features 0 (a table does
//! not carry the others' routes). Their names, meanings and
//! bounds are declared there, once: the bindings export them with the default [`Rewards`], and
//! the Python environments build their observation spaces from them.

use std::f64::consts::{PI, TAU};
use std::sync::Arc;

use rayon::prelude::*;

use crate::config::Config;
use crate::mission::{check_request, Mission, Options};
use crate::network::protocol::Heard;
use crate::network::Grid;
use crate::planners::{Planner, PlannerKind};

/// One feature of a drone's observation: its name, its meaning (`L` the area side, `T` the
/// mission time, `N` the number of drones, `r_c` the communication range `comm_range`) and its
/// bounds (every value written lies in `[low, high]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Feature {
    pub name: &'static str,
    pub doc: &'static str,
    pub low: f32,
    pub high: f32,
}

const fn feature(name: &'static str, doc: &'static str, low: f32, high: f32) -> Feature {
    Feature { name, doc, low, high }
}

/// The features of a drone's own state, in the order the observations hold them.
pub const OWN: [Feature; 11] = [
    feature("x", "position x / L (area side)", 0.0, 1.0),
    feature("y", "position y / L", 0.0, 1.0),
    feature("cos_heading", "cos of the heading", -1.0, 1.0),
    feature("sin_heading", "sin of the heading", -1.0, 1.0),
    feature("bs_dx", "(x_bs - x) / L: vector to the base station", -1.0, 1.0),
    feature("bs_dy", "(y_bs - y) / L", -1.0, 1.0),
    feature("knows", "1 if the drone knows of the target", 0.0, 1.0),
    feature("route", "1 if the drone has a route to the base station", 0.0, 1.0),
    feature(
        "hops",
        "hop count to the base station / N (0 without a route)",
        0.0,
        1.0,
    ),
    feature("time_left", "(T - t) / T, T the mission time", 0.0, 1.0),
    feature(
        "active",
        "1 if the drone takes part now (joined and not left)",
        0.0,
        1.0,
    ),
];

/// The features of one neighbour slot (the k-th nearest other active drone within r_c), in
/// the order the observations hold them.
pub const NEIGHBOUR: [Feature; 7] = [
    feature(
        "mask",
        "1 if the slot holds a neighbour (all features 0 otherwise)",
        0.0,
        1.0,
    ),
    feature("dx", "(x_j - x) / r_c", -1.0, 1.0),
    feature("dy", "(y_j - y) / r_c", -1.0, 1.0),
    feature("cos_heading", "cos of its heading", -1.0, 1.0),
    feature("sin_heading", "sin of its heading", -1.0, 1.0),
    feature("route", "1 if it has a route to the base station", 0.0, 1.0),
    feature("hops", "its hop count / N (0 without a route)", 0.0, 1.0),
];

/// Features of a drone's own state.
pub const OWN_FEATURES: usize = OWN.len();
/// Features of one neighbour slot.
pub const NEIGHBOUR_FEATURES: usize = NEIGHBOUR.len();

/// The team reward of one decision period (every drone gets the same); its default is the
/// environments' default.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rewards {
    /// When the base station is notified.
    pub notify: f64,
    /// When a drone first detects the target.
    pub detect: f64,
    /// Every period (a cost when negative).
    pub step: f64,
}

impl Default for Rewards {
    fn default() -> Self {
        Rewards {
            notify: 1.0,
            detect: 0.1,
            step: -1e-4,
        }
    }
}

/// How the missions are observed, rewarded and restarted.
#[derive(Clone, Copy, Debug)]
pub struct EnvOptions {
    /// Neighbour slots per drone (K).
    pub neighbours: usize,
    pub rewards: Rewards,
    /// Restart a mission that ended at the next step (otherwise stepping it is an error).
    pub autoreset: bool,
    /// Threads of the pool (0: rayon's global pool).
    pub threads: usize,
}

/// One mission with its seed, run and scratch buffers.
struct Slot {
    m: Option<Mission>,
    seed: u64,
    run: u64,
    /// Whether it ended at the last step (and waits for its restart).
    ended: bool,
    grid: Grid,
    hops: Vec<i32>,
    near: Vec<u128>,
    /// Under the protocol network, what each drone heard of the others (its own table).
    heard: Vec<Vec<Heard>>,
    /// Scratch of [`heard_nearest`]: the heard drones within range, with their sort keys.
    heard_near: Vec<HeardNear>,
    /// The headings given to each step of the current episode (N per step), as the caller
    /// passed them: with the seed and run, the mission's state (see [`VecMissions::state`]).
    log: Vec<f64>,
}

/// What one step writes for one mission.
struct Out<'a> {
    obs: &'a mut [f32],
    planned: &'a mut [f64],
    reward: &'a mut f64,
    terminated: &'a mut bool,
    truncated: &'a mut bool,
}

/// `h` in `[-pi, pi]`, the form of a heading the environments take as an action.
#[inline]
pub fn wrap_angle(h: f64) -> f64 {
    if (-PI..=PI).contains(&h) {
        h
    } else if h > PI && h <= 3.0 * PI {
        h - TAU
    } else if (-3.0 * PI..-PI).contains(&h) {
        h + TAU
    } else {
        (h + PI).rem_euclid(TAU) - PI
    }
}

/// Missions of one scenario stepped together.
pub struct VecMissions {
    cfg: Arc<Config>,
    kind: PlannerKind,
    target_duration: Option<f64>,
    opts: EnvOptions,
    slots: Vec<Slot>,
    pool: Option<rayon::ThreadPool>,
}

impl VecMissions {
    /// `num_envs` missions of `cfg` (checked here); none started until [`reset`](Self::reset).
    pub fn new(cfg: Config, num_envs: usize, target_duration: Option<f64>, opts: EnvOptions) -> Result<Self, String> {
        check_request(&cfg, 0, 1, target_duration)?;
        let kind = PlannerKind::from_name(&cfg.planner)?;
        if kind.build().is_static() {
            return Err(format!(
                "planner: `{}` places the drones once and never moves them, so there is nothing to steer; choose a planner that moves",
                cfg.planner
            ));
        }
        if num_envs == 0 {
            return Err("num_envs: `0` must be at least 1".into());
        }
        let pool = match opts.threads {
            0 => None,
            t => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .map_err(|e| format!("threads: {e}"))?,
            ),
        };
        let slots = (0..num_envs)
            .map(|_| Slot {
                m: None,
                seed: 0,
                run: 0,
                ended: false,
                grid: Grid::default(),
                hops: Vec::new(),
                near: Vec::new(),
                heard: Vec::new(),
                heard_near: Vec::new(),
                log: Vec::new(),
            })
            .collect();
        Ok(VecMissions {
            cfg: Arc::new(cfg),
            kind,
            target_duration,
            opts,
            slots,
            pool,
        })
    }

    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    pub fn drones(&self) -> usize {
        self.cfg.team.drones
    }

    /// Features per drone.
    pub fn obs_dim(&self) -> usize {
        OWN_FEATURES + NEIGHBOUR_FEATURES * self.opts.neighbours
    }

    /// `(seed, run)` of each mission's current episode.
    pub fn episodes(&self) -> Vec<(u64, u64)> {
        self.slots.iter().map(|s| (s.seed, s.run)).collect()
    }

    /// Mission `e` as it stands (`None` before the first reset), to observe it in full.
    pub fn mission_mut(&mut self, e: usize) -> Option<&mut Mission> {
        self.slots.get_mut(e).and_then(|s| s.m.as_mut())
    }

    /// Run `f` on the pool.
    fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match &self.pool {
            Some(p) => p.install(f),
            None => f(),
        }
    }

    /// Start mission `i` on run `runs[i]` of seed `seeds[i]` (every mission), writing the
    /// first observations (`obs`: num_envs x N x obs_dim) and the planner's headings
    /// (`planned`: num_envs x N, wrapped into [-pi, pi]).
    pub fn reset(&mut self, seeds: &[u64], runs: &[u64], obs: &mut [f32], planned: &mut [f64]) -> Result<(), String> {
        let (ne, n, d) = (self.num_envs(), self.drones(), self.obs_dim());
        if seeds.len() != ne || runs.len() != ne {
            return Err(format!(
                "reset: {} seeds and {} runs for {ne} missions",
                seeds.len(),
                runs.len()
            ));
        }
        check_len("obs", obs.len(), ne * n * d)?;
        check_len("planned", planned.len(), ne * n)?;
        for slot in &mut self.slots {
            slot.log.clear();
        }
        let (cfg, kind, td, opts) = (&self.cfg, self.kind, self.target_duration, self.opts);
        let mut slots = std::mem::take(&mut self.slots);
        self.install(|| {
            slots
                .par_iter_mut()
                .zip(obs.par_chunks_mut(n * d))
                .zip(planned.par_chunks_mut(n))
                .enumerate()
                .for_each(|(i, ((slot, o), p))| {
                    slot.seed = seeds[i];
                    slot.run = runs[i];
                    slot.start(cfg, kind, td);
                    slot.observe(&opts, o, p);
                })
        });
        self.slots = slots;
        Ok(())
    }

    /// One decision period of every mission with `actions` (num_envs x N headings, rad, in
    /// [-pi, pi]; a heading equal to the planner's, wrapped, is its exact value). Writes the
    /// observations, the planner's next headings, the team reward and whether each mission
    /// ended by notification (`terminated`) or at the mission's end (`truncated`).
    pub fn step(
        &mut self,
        actions: &[f64],
        obs: &mut [f32],
        planned: &mut [f64],
        rewards: &mut [f64],
        terminated: &mut [bool],
        truncated: &mut [bool],
    ) -> Result<(), String> {
        let (ne, n, d) = (self.num_envs(), self.drones(), self.obs_dim());
        check_len("actions", actions.len(), ne * n)?;
        check_len("obs", obs.len(), ne * n * d)?;
        check_len("planned", planned.len(), ne * n)?;
        for (name, len) in [
            ("rewards", rewards.len()),
            ("terminated", terminated.len()),
            ("truncated", truncated.len()),
        ] {
            check_len(name, len, ne)?;
        }
        self.check_actions(actions)?;
        self.log_actions(actions);
        let (cfg, kind, td, opts) = (&self.cfg, self.kind, self.target_duration, self.opts);
        let mut slots = std::mem::take(&mut self.slots);
        self.install(|| {
            slots
                .par_iter_mut()
                .zip(actions.par_chunks(n))
                .zip(obs.par_chunks_mut(n * d))
                .zip(planned.par_chunks_mut(n))
                .zip(rewards.par_iter_mut())
                .zip(terminated.par_iter_mut())
                .zip(truncated.par_iter_mut())
                .for_each(|((((((slot, a), obs), planned), reward), terminated), truncated)| {
                    let out = Out {
                        obs,
                        planned,
                        reward,
                        terminated,
                        truncated,
                    };
                    slot.step(cfg, kind, td, &opts, a, out);
                })
        });
        self.slots = slots;
        Ok(())
    }

    /// Every mission is started, none ended without autoreset, every heading finite and in
    /// [-pi, pi].
    fn check_actions(&self, actions: &[f64]) -> Result<(), String> {
        let n = self.drones();
        for (e, slot) in self.slots.iter().enumerate() {
            if slot.m.is_none() {
                return Err("step: the environment is not reset yet; call reset() first".into());
            }
            if slot.ended {
                if self.opts.autoreset {
                    continue;
                }
                return Err(format!("step: the episode of mission {e} is over; call reset() first"));
            }
            for (i, &h) in actions[e * n..(e + 1) * n].iter().enumerate() {
                if !(h.is_finite() && (-PI..=PI).contains(&h)) {
                    return Err(format!(
                        "action: heading `{h}` of drone {i} (mission {e}) is not an angle in [-pi, pi] rad"
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The first bytes of every saved [`VecMissions`] state.
pub const STATE_MAGIC: &[u8; 8] = b"SWSCVEC\0";
/// The version of the saved state's byte format; a state of another version is refused. (2:
/// the scenario gained `tc_senders`, which shifts the fields after it.)
pub const STATE_FORMAT: u32 = 2;
/// The engine version that saves and reads states (replaying a mission on another engine
/// version could give other results, so its states are refused too).
pub const ENGINE_VERSION: &str = env!("CARGO_PKG_VERSION");

/// A saved state that cannot be read.
#[derive(Clone, Debug, PartialEq)]
pub enum StateError {
    /// Saved by another format or engine version.
    Version { format: u32, engine: String },
    /// Not a state, damaged or truncated (what is wrong, in words).
    Corrupt(String),
}

impl std::fmt::Display for StateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StateError::Version { format, engine } => write!(
                f,
                "state: saved in format version {format} by engine {engine}; this engine {ENGINE_VERSION} reads format version {STATE_FORMAT} saved by engine {ENGINE_VERSION} only"
            ),
            StateError::Corrupt(what) => write!(f, "state: not a readable environment state ({what})"),
        }
    }
}

/// One mission of a saved state.
#[derive(serde::Serialize, serde::Deserialize)]
struct SavedSlot {
    started: bool,
    seed: u64,
    run: u64,
    ended: bool,
    log: Vec<f64>,
}

/// Everything a state holds after its header: the scenario, the options and every mission.
#[derive(serde::Serialize, serde::Deserialize)]
struct Saved {
    cfg: Config,
    target_duration: Option<f64>,
    neighbours: u64,
    rewards: (f64, f64, f64),
    autoreset: bool,
    threads: u64,
    slots: Vec<SavedSlot>,
}

fn corrupt(what: impl std::fmt::Display) -> StateError {
    StateError::Corrupt(what.to_string())
}

impl VecMissions {
    /// Remember each running mission's headings of this step (a mission that restarts now
    /// begins a new episode, whose headings are not used).
    fn log_actions(&mut self, actions: &[f64]) {
        let n = self.drones();
        for (slot, a) in self.slots.iter_mut().zip(actions.chunks(n)) {
            if slot.ended {
                slot.log.clear();
            } else {
                slot.log.extend_from_slice(a);
            }
        }
    }

    /// The state of every mission as bytes: [`STATE_MAGIC`], [`STATE_FORMAT`] (u32, little
    /// endian), the engine version (u16 length, UTF-8), then (postcard) the scenario, the
    /// options and, per mission, its seed, run and the headings of each step of its episode
    /// so far. [`from_state`](Self::from_state) replays them: the simulation is deterministic,
    /// so the missions it gives are bit for bit these.
    pub fn state(&self) -> Vec<u8> {
        let saved = Saved {
            cfg: (*self.cfg).clone(),
            target_duration: self.target_duration,
            neighbours: self.opts.neighbours as u64,
            rewards: (
                self.opts.rewards.notify,
                self.opts.rewards.detect,
                self.opts.rewards.step,
            ),
            autoreset: self.opts.autoreset,
            threads: self.opts.threads as u64,
            slots: self
                .slots
                .iter()
                .map(|s| SavedSlot {
                    started: s.m.is_some(),
                    seed: s.seed,
                    run: s.run,
                    ended: s.ended,
                    log: s.log.clone(),
                })
                .collect(),
        };
        let mut out = STATE_MAGIC.to_vec();
        out.extend_from_slice(&STATE_FORMAT.to_le_bytes());
        out.extend_from_slice(&(ENGINE_VERSION.len() as u16).to_le_bytes());
        out.extend_from_slice(ENGINE_VERSION.as_bytes());
        postcard::to_extend(&saved, out).unwrap_or_default()
    }

    /// The missions of a [`state`](Self::state), replayed to where they stood. Refuses a
    /// state of another format or engine version, and bytes that are not a whole, consistent
    /// state, with a [`StateError`] (never a panic).
    pub fn from_state(bytes: &[u8]) -> Result<Self, StateError> {
        let saved = read_state(bytes)?;
        saved
            .cfg
            .validate()
            .map_err(|e| corrupt(format!("its scenario: {e}")))?;
        let opts = EnvOptions {
            neighbours: usize::try_from(saved.neighbours).map_err(corrupt)?,
            rewards: Rewards {
                notify: saved.rewards.0,
                detect: saved.rewards.1,
                step: saved.rewards.2,
            },
            autoreset: saved.autoreset,
            // the results do not depend on the thread count: at most this machine's cores
            threads: usize::try_from(saved.threads)
                .map_err(corrupt)?
                .min(std::thread::available_parallelism().map_or(1, std::num::NonZero::get)),
        };
        if opts.neighbours > 1 << 16 {
            return Err(corrupt("its neighbour slots are out of range"));
        }
        let mut v = VecMissions::new(saved.cfg, saved.slots.len(), saved.target_duration, opts).map_err(corrupt)?;
        let n = v.drones();
        for (i, s) in saved.slots.iter().enumerate() {
            let bad = |what: &str| corrupt(format!("mission {i}: {what}"));
            if s.log.len() % n.max(1) != 0 {
                return Err(bad("a step without one heading per drone"));
            }
            if !s.log.iter().all(|h| h.is_finite() && (-PI..=PI).contains(h)) {
                return Err(bad("a heading outside [-pi, pi]"));
            }
            if !s.started && (s.ended || !s.log.is_empty()) {
                return Err(bad("steps of a mission never started"));
            }
        }
        let mut slots = std::mem::take(&mut v.slots);
        let replayed = v.install(|| {
            slots
                .par_iter_mut()
                .zip(&saved.slots)
                .enumerate()
                .try_for_each(|(i, (slot, s))| v.replay(slot, s).map_err(|e| corrupt(format!("mission {i}: {e}"))))
        });
        v.slots = slots;
        replayed.map(|()| v)
    }

    /// Mission `slot` as `s` saved it: started on its seed and run, then stepped with each
    /// step's headings.
    fn replay(&self, slot: &mut Slot, s: &SavedSlot) -> Result<(), &'static str> {
        let (n, d) = (self.drones(), self.obs_dim());
        slot.seed = s.seed;
        slot.run = s.run;
        if !s.started {
            return Ok(());
        }
        slot.start(&self.cfg, self.kind, self.target_duration);
        let (mut obs, mut planned) = (vec![0f32; n * d], vec![0f64; n]);
        let (mut reward, mut terminated, mut truncated) = (0.0, false, false);
        for a in s.log.chunks(n) {
            if slot.ended {
                return Err("steps after its episode ended");
            }
            let out = Out {
                obs: &mut obs,
                planned: &mut planned,
                reward: &mut reward,
                terminated: &mut terminated,
                truncated: &mut truncated,
            };
            slot.step(&self.cfg, self.kind, self.target_duration, &self.opts, a, out);
        }
        if slot.ended != s.ended {
            return Err("its end does not match its steps");
        }
        slot.log.clone_from(&s.log);
        Ok(())
    }
}

/// The saved part of a state after its header, checked: [`STATE_MAGIC`], then the format and
/// engine versions (which must be this engine's), then one whole [`Saved`].
fn read_state(bytes: &[u8]) -> Result<Saved, StateError> {
    let rest = bytes
        .strip_prefix(STATE_MAGIC.as_slice())
        .ok_or_else(|| corrupt("it does not begin with the environment state's marker"))?;
    let truncated = || corrupt("the header is truncated");
    let format = rest
        .get(..4)
        .and_then(|b| b.try_into().ok())
        .map(u32::from_le_bytes)
        .ok_or_else(truncated)?;
    let len = rest
        .get(4..6)
        .and_then(|b| b.try_into().ok())
        .map(u16::from_le_bytes)
        .ok_or_else(truncated)? as usize;
    let engine = rest.get(6..6 + len).ok_or_else(truncated)?;
    let engine = String::from_utf8_lossy(engine).into_owned();
    if format != STATE_FORMAT || engine != ENGINE_VERSION {
        return Err(StateError::Version { format, engine });
    }
    match postcard::take_from_bytes(&rest[6 + len..]) {
        Ok((saved, [])) => Ok(saved),
        Ok((_, extra)) => Err(corrupt(format!("{} bytes after its end", extra.len()))),
        Err(e) => Err(corrupt(format!("damaged or truncated: {e}"))),
    }
}

fn check_len(name: &str, got: usize, want: usize) -> Result<(), String> {
    if got != want {
        return Err(format!("{name}: {got} values where {want} are needed"));
    }
    Ok(())
}

impl Slot {
    fn start(&mut self, cfg: &Arc<Config>, kind: PlannerKind, td: Option<f64>) {
        let opts = Options::default();
        self.m = Some(Mission::start(
            cfg.clone(),
            kind.build(),
            self.seed,
            self.run,
            0,
            td,
            opts,
        ));
        self.ended = false;
    }

    fn step(
        &mut self,
        cfg: &Arc<Config>,
        kind: PlannerKind,
        td: Option<f64>,
        opts: &EnvOptions,
        a: &[f64],
        o: Out<'_>,
    ) {
        *o.terminated = false;
        *o.truncated = false;
        if self.ended {
            // autoreset: the next run of this seed; the actions are not used
            self.run += 1;
            self.start(cfg, kind, td);
            *o.reward = 0.0;
            self.observe(opts, o.obs, o.planned);
            return;
        }
        let Some(m) = self.m.as_mut() else { return };
        let was_detected = m.detected();
        // the mission stands at a decision instant and is not over (checked and kept so)
        if let Ok(planned) = m.planned_headings() {
            let mut h: Vec<f64> = a.to_vec();
            for (hi, &p) in h.iter_mut().zip(planned) {
                if wrap_angle(p) == *hi {
                    *hi = p;
                }
            }
            let _ = m.set_headings(&h);
        }
        m.step_decision();
        let r = &opts.rewards;
        let mut reward = r.step;
        if m.detected() && !was_detected {
            reward += r.detect;
        }
        if m.notified() {
            reward += r.notify;
            *o.terminated = true;
        } else if m.is_done() {
            *o.truncated = true;
        }
        *o.reward = reward;
        self.observe(opts, o.obs, o.planned);
        if *o.terminated {
            self.finish();
        }
        self.ended = *o.terminated || *o.truncated;
    }

    /// The agents' episode ends at the true notification, but with false alarms the mission
    /// goes on until one reaches the BS as well (its record's `t_false_notify`): the planner
    /// flies it there, so that the record is the one `simulate` writes for the same headings.
    /// The observations stay those of the notification instant.
    fn finish(&mut self) {
        if let Some(m) = self.m.as_mut() {
            while m.step_decision() {}
        }
    }

    /// The observations now (the features of [`OWN`], then of [`NEIGHBOUR`] per slot), and the
    /// planner's headings for the decision that starts now (the current headings once the
    /// mission is over).
    fn observe(&mut self, opts: &EnvOptions, obs: &mut [f32], planned: &mut [f64]) {
        let Some(m) = self.m.as_mut() else { return };
        let own_views = m.proto.is_some();
        if own_views {
            own_tables(m, &mut self.heard, &mut self.hops);
        } else {
            self.hops = m.hops_to_bs();
        }
        if m.is_done() {
            for (p, &h) in planned.iter_mut().zip(&m.swarm.heading) {
                *p = wrap_angle(h);
            }
        } else if let Ok(h) = m.planned_headings() {
            for (p, &h) in planned.iter_mut().zip(h) {
                *p = wrap_angle(h);
            }
        }
        let (cfg, s) = (&m.cfg, &m.swarm);
        let n = s.len();
        let d = OWN_FEATURES + NEIGHBOUR_FEATURES * opts.neighbours;
        let side = cfg.world.area_side;
        let (bx, by) = cfg.bs();
        let rc = cfg.links.comm_range;
        let big_t = cfg.world.mission_time;
        let left = ((big_t - m.time()) / big_t).clamp(0.0, 1.0) as f32;
        let inv_n = 1.0 / n as f64;
        let hop_of = |h: i32| {
            if h >= 0 {
                (h as f64 * inv_n).min(1.0) as f32
            } else {
                0.0
            }
        };
        let active = &m.work.active;
        let knows = &m.work.knows;
        let hops = &self.hops;
        if opts.neighbours > 0 && !own_views {
            self.grid.build(&s.x, &s.y, rc);
        }
        for i in 0..n {
            let row = &mut obs[i * d..(i + 1) * d];
            let (x, y) = (s.x[i], s.y[i]);
            row[0] = (x / side).clamp(0.0, 1.0) as f32;
            row[1] = (y / side).clamp(0.0, 1.0) as f32;
            row[2] = s.ux[i] as f32;
            row[3] = s.uy[i] as f32;
            row[4] = ((bx - x) / side).clamp(-1.0, 1.0) as f32;
            row[5] = ((by - y) / side).clamp(-1.0, 1.0) as f32;
            row[6] = knows[i] as u8 as f32;
            row[7] = (hops[i] >= 0) as u8 as f32;
            row[8] = hop_of(hops[i]);
            row[9] = left;
            row[10] = active[i] as u8 as f32;
            let slots = &mut row[OWN_FEATURES..];
            slots.fill(0.0);
            if opts.neighbours == 0 || !active[i] {
                continue;
            }
            if own_views {
                let (heard, near) = (&self.heard[i], &mut self.heard_near);
                heard_nearest(cfg, m.time(), heard, (x, y), opts.neighbours, near, slots);
                continue;
            }
            nearest(&self.grid, &s.x, &s.y, active, i, rc, opts.neighbours, &mut self.near);
            for (k, &key) in self.near.iter().enumerate() {
                let j = (key & 0xffff_ffff) as usize;
                let f = &mut slots[k * NEIGHBOUR_FEATURES..(k + 1) * NEIGHBOUR_FEATURES];
                f[0] = 1.0;
                f[1] = ((s.x[j] - x) / rc).clamp(-1.0, 1.0) as f32;
                f[2] = ((s.y[j] - y) / rc).clamp(-1.0, 1.0) as f32;
                f[3] = s.ux[j] as f32;
                f[4] = s.uy[j] as f32;
                f[5] = (hops[j] >= 0) as u8 as f32;
                f[6] = hop_of(hops[j]);
            }
        }
    }
}

/// Under the protocol network, each drone's own view now, read without being kept (so the
/// mission goes on as if nobody looked): what it heard of the others into `heard`, its hop
/// count to the BS over its own route into `hops` (-1: none). The views are those the planner
/// reads at the decision that starts now: the engine's model at this instant, or the views
/// last given from outside.
fn own_tables<P: Planner>(m: &mut Mission<P>, heard: &mut Vec<Vec<Heard>>, hops: &mut Vec<i32>) {
    let t = m.time();
    let n = m.swarm.len();
    let Some(p) = m.proto.as_deref_mut() else { return };
    heard.resize(n, Vec::new());
    hops.resize(n, -1);
    for i in 0..n {
        match p.model.as_mut() {
            Some(model) => {
                model.heard(i, t, &mut heard[i]);
                hops[i] = model.route(i, t).1 as i32;
            }
            None => {
                heard[i].clone_from(&p.views.heard[i]);
                hops[i] = p.views.hops[i] as i32;
            }
        }
    }
}

/// A heard drone within range, as [`heard_nearest`] sorts them: the bits of its squared
/// distance, its index, its believed position and its heading's unit vector.
type HeardNear = (u64, u32, f64, f64, f64, f64);

/// The neighbour slots of a drone at `(x, y)` from its own table `heard` at `t`: the `k`
/// drones it heard of nearest to it, as it believes them (the heard position, moved on along the
/// heard heading and speed with `dead_reckoning`, as the planners see them), within the
/// communication range; nearest first, ties by index. A drone's table carries no route of
/// the others, so their route and hops features stay 0.
fn heard_nearest(
    cfg: &Config,
    t: f64,
    heard: &[Heard],
    (x, y): (f64, f64),
    k: usize,
    near: &mut Vec<HeardNear>,
    slots: &mut [f32],
) {
    let rc = cfg.links.comm_range;
    near.clear();
    for h in heard {
        let (sn, cs) = crate::math::sin_cos(h.heading);
        let d = if cfg.network.dead_reckoning {
            h.speed * (t - h.t)
        } else {
            0.0
        };
        let (hx, hy) = (h.x + d * cs, h.y + d * sn);
        let d2 = (hx - x) * (hx - x) + (hy - y) * (hy - y);
        if d2 <= rc * rc {
            near.push((d2.to_bits(), h.id, hx, hy, cs, sn));
        }
    }
    near.sort_unstable_by_key(|e| (e.0, e.1));
    for (f, &(_, _, hx, hy, cs, sn)) in slots.chunks_exact_mut(NEIGHBOUR_FEATURES).zip(near.iter().take(k)) {
        f[0] = 1.0;
        f[1] = ((hx - x) / rc).clamp(-1.0, 1.0) as f32;
        f[2] = ((hy - y) / rc).clamp(-1.0, 1.0) as f32;
        f[3] = cs as f32;
        f[4] = sn as f32;
    }
}

/// The `k` nearest active drones other than `i` within `rc` of it, nearest first (ties by
/// index), into `near` as keys `(squared distance bits << 32) | index`: distances are finite and
/// >= 0, so their bits order as the distances do, and one integer comparison orders the pairs.
fn nearest(grid: &Grid, xs: &[f64], ys: &[f64], active: &[bool], i: usize, rc: f64, k: usize, near: &mut Vec<u128>) {
    near.clear();
    let (x, y) = (xs[i], ys[i]);
    let r2 = rc * rc;
    let mut worst = u128::MAX;
    grid.for_each_near(xs, ys, x, y, rc, |j, xj, yj| {
        let d2 = (xj - x) * (xj - x) + (yj - y) * (yj - y);
        if d2 > r2 || j == i || !active[j] {
            return;
        }
        let key = (u128::from(d2.to_bits()) << 32) | j as u128;
        if key >= worst {
            return;
        }
        let mut at = near.len();
        while at > 0 && near[at - 1] > key {
            at -= 1;
        }
        if near.len() == k {
            near.pop();
        }
        near.insert(at, key);
        if near.len() == k {
            worst = near[k - 1];
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math;

    fn opts(threads: usize) -> EnvOptions {
        EnvOptions {
            neighbours: 3,
            rewards: Rewards::default(),
            autoreset: false,
            threads,
        }
    }

    #[test]
    fn wrap_keeps_the_direction() {
        for k in -2000..2000 {
            let h = k as f64 * 0.01;
            let w = wrap_angle(h);
            assert!((-PI..=PI).contains(&w), "{h} -> {w}");
            assert!((math::sin(w) - math::sin(h)).abs() < 1e-12 && (math::cos(w) - math::cos(h)).abs() < 1e-12);
        }
        assert_eq!(wrap_angle(1.0).to_bits(), 1.0f64.to_bits());
    }

    /// Playing back the planner's headings gives the record of the mission left to its planner
    /// (with autoreset: each mission's first episode is read in the step where it ends).
    #[test]
    fn planner_headings_replay_the_mission() {
        replay_the_mission(Config::paper("connectivity", 8));
    }

    /// With false alarms the mission goes on after the true notification, to the false one:
    /// the record is still the planner's mission's, `t_false_notify` included.
    #[test]
    fn planner_headings_replay_the_mission_with_false_alarms() {
        let mut cfg = Config::paper("connectivity", 8);
        cfg.sensing.false_alarm_rate = 1e-3;
        replay_the_mission(cfg);
    }

    fn replay_the_mission(cfg: Config) {
        let ne = 5;
        let mut v = VecMissions::new(
            cfg.clone(),
            ne,
            None,
            EnvOptions {
                autoreset: true,
                ..opts(2)
            },
        )
        .unwrap();
        let (n, d) = (v.drones(), v.obs_dim());
        let (mut obs, mut planned) = (vec![0f32; ne * n * d], vec![0f64; ne * n]);
        let (mut r, mut te, mut tr) = (vec![0.0; ne], vec![false; ne], vec![false; ne]);
        let seeds: Vec<u64> = (0..ne as u64).map(|i| 40 + i).collect();
        v.reset(&seeds, &[3; 5], &mut obs, &mut planned).unwrap();
        let mut got = vec![None; ne];
        while got.iter().any(Option::is_none) {
            let actions = planned.clone();
            v.step(&actions, &mut obs, &mut planned, &mut r, &mut te, &mut tr)
                .unwrap();
            assert!(obs.iter().all(|x| x.is_finite()));
            for e in 0..ne {
                if (te[e] || tr[e]) && got[e].is_none() {
                    got[e] = Some(v.mission_mut(e).unwrap().record());
                }
            }
        }
        let cfg = Arc::new(cfg);
        for e in 0..ne {
            let mut m = Mission::new(cfg.clone(), seeds[e], 3, 0, None, Options::default()).unwrap();
            assert!(got[e].unwrap().same_bits(&m.run()), "mission {e}");
        }
    }

    /// The features of an observation with `k` neighbour slots, in order.
    fn features(k: usize) -> Vec<Feature> {
        OWN.iter()
            .chain(NEIGHBOUR.iter().cycle().take(k * NEIGHBOUR_FEATURES))
            .copied()
            .collect()
    }

    /// Every value observed lies within its feature's bounds (drones that join and leave,
    /// neighbour slots filled and empty).
    #[test]
    fn observations_lie_within_the_features_bounds() {
        let mut cfg = Config::paper("connectivity", 10);
        cfg.team.drone_join_times = Some((0..10).map(|i| if i < 5 { 0.0 } else { 100.0 }).collect());
        cfg.team.battery_time = Some(400.0);
        cfg.world.mission_time = 600.0;
        let ne = 3;
        let mut v = VecMissions::new(
            cfg,
            ne,
            None,
            EnvOptions {
                autoreset: true,
                ..opts(1)
            },
        )
        .unwrap();
        let (n, d) = (v.drones(), v.obs_dim());
        let (mut obs, mut planned) = (vec![0f32; ne * n * d], vec![0f64; ne * n]);
        let (mut r, mut te, mut tr) = (vec![0.0; ne], vec![false; ne], vec![false; ne]);
        v.reset(&[1, 2, 3], &[0; 3], &mut obs, &mut planned).unwrap();
        let features = features(3);
        assert_eq!(features.len(), d);
        for _ in 0..400 {
            for row in obs.chunks(d) {
                for (f, &x) in features.iter().zip(row) {
                    assert!(f.low <= x && x <= f.high, "{}: {x}", f.name);
                }
            }
            let actions = planned.clone();
            v.step(&actions, &mut obs, &mut planned, &mut r, &mut te, &mut tr)
                .unwrap();
        }
    }

    /// Under the protocol network each agent observes its own tables: at the start nobody has
    /// heard a hello, so no agent has a neighbour or a route, though the true graph links them
    /// (the ideal network's observations); the tables fill as the hellos come, in bounds.
    #[test]
    fn protocol_agents_observe_their_own_tables() {
        use crate::config::NetworkModel;
        let (n, ne) = (8, 1);
        let mut ideal = Config::paper("coverage", n);
        ideal.world.mission_time = 300.0;
        let mut protocol = ideal.clone();
        protocol.network.network = NetworkModel::Protocol;
        let seen = |cfg: Config, steps: usize| {
            let mut v = VecMissions::new(cfg, ne, None, opts(1)).unwrap();
            let d = v.obs_dim();
            let (mut obs, mut planned) = (vec![0f32; ne * n * d], vec![0f64; ne * n]);
            let (mut r, mut te, mut tr) = (vec![0.0; ne], vec![false; ne], vec![false; ne]);
            v.reset(&[7], &[0], &mut obs, &mut planned).unwrap();
            let mut all = vec![obs.clone()];
            for _ in 0..steps {
                let actions = planned.clone();
                v.step(&actions, &mut obs, &mut planned, &mut r, &mut te, &mut tr)
                    .unwrap();
                all.push(obs.clone());
            }
            (d, all)
        };
        // (agents with a route, neighbour slots filled) of one observation
        let count = |d: usize, obs: &[f32]| {
            obs.chunks(d).fold((0, 0), |(r, k), row| {
                let slots = row[OWN_FEATURES..].chunks(NEIGHBOUR_FEATURES);
                (r + (row[7] == 1.0) as usize, k + slots.filter(|f| f[0] == 1.0).count())
            })
        };
        let (d, truth) = seen(ideal, 0);
        let (r, k) = count(d, &truth[0]);
        assert!(r == n && k > 0, "{r} {k}");
        let (_, own) = seen(protocol, 30);
        assert_eq!(count(d, &own[0]), (0, 0));
        let later = own
            .iter()
            .map(|o| count(d, o))
            .fold((0, 0), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        assert!(later.0 > 0 && later.1 > 0, "{later:?}");
        let features = features(3);
        for row in own.iter().flat_map(|o| o.chunks(d)) {
            for (f, &x) in features.iter().zip(row) {
                assert!(f.low <= x && x <= f.high, "{}: {x}", f.name);
            }
            for f in row[OWN_FEATURES..].chunks(NEIGHBOUR_FEATURES) {
                assert!(f[5] == 0.0 && f[6] == 0.0, "a table carries no route of the others");
            }
        }
    }

    #[test]
    fn bad_actions_are_refused_before_any_step() {
        let mut v = VecMissions::new(Config::paper("coverage", 4), 2, None, opts(0)).unwrap();
        let (mut obs, mut planned) = (vec![0f32; 2 * 4 * v.obs_dim()], vec![0f64; 8]);
        let (mut r, mut te, mut tr) = (vec![0.0; 2], vec![false; 2], vec![false; 2]);
        let mut a = vec![0.0; 8];
        assert!(v
            .step(&a, &mut obs, &mut planned, &mut r, &mut te, &mut tr)
            .unwrap_err()
            .contains("reset"));
        v.reset(&[1, 2], &[0, 0], &mut obs, &mut planned).unwrap();
        a[6] = f64::NAN;
        let err = v
            .step(&a, &mut obs, &mut planned, &mut r, &mut te, &mut tr)
            .unwrap_err();
        assert!(err.contains("drone 2 (mission 1)"), "{err}");
        a[6] = 3.5;
        assert!(v.step(&a, &mut obs, &mut planned, &mut r, &mut te, &mut tr).is_err());
        assert!(VecMissions::new(Config::paper("static", 4), 1, None, opts(0)).is_err());
    }

    /// A saved state, restored, steps on exactly as the original (through an autoreset); a
    /// state of another version, truncated or damaged is refused, never a panic.
    #[test]
    fn a_restored_state_steps_on_bit_for_bit() {
        let (ne, n) = (3, 5);
        let mut cfg = Config::paper("connectivity", n);
        cfg.world.mission_time = 60.0;
        let restarting = EnvOptions {
            autoreset: true,
            ..opts(1)
        };
        let mut v = VecMissions::new(cfg, ne, None, restarting).unwrap();
        let mut obs = vec![0f32; ne * n * v.obs_dim()];
        let mut planned = vec![0f64; ne * n];
        let (mut r, mut te, mut tr) = (vec![0.0; ne], vec![false; ne], vec![false; ne]);
        v.reset(&[7, 8, 9], &[0; 3], &mut obs, &mut planned).unwrap();
        let mut ends = 0;
        let mut step = 0usize;
        let turn = |step: usize, p: &[f64]| -> Vec<f64> {
            p.iter()
                .enumerate()
                .map(|(i, &h)| {
                    if (i + step).is_multiple_of(3) {
                        wrap_angle(h + 0.3)
                    } else {
                        h
                    }
                })
                .collect()
        };
        while ends < 2 {
            let a = turn(step, &planned);
            v.step(&a, &mut obs, &mut planned, &mut r, &mut te, &mut tr).unwrap();
            ends += te.iter().chain(&tr).filter(|&&b| b).count();
            step += 1;
        }
        let state = v.state();
        let mut w = VecMissions::from_state(&state).unwrap();
        assert_eq!(w.state(), state);
        let (mut obs2, mut planned2) = (obs.clone(), planned.clone());
        let (mut r2, mut te2, mut tr2) = (r.clone(), te.clone(), tr.clone());
        for k in 0..70 {
            let a = turn(step + k, &planned);
            v.step(&a, &mut obs, &mut planned, &mut r, &mut te, &mut tr).unwrap();
            w.step(&a, &mut obs2, &mut planned2, &mut r2, &mut te2, &mut tr2)
                .unwrap();
            assert!(
                obs.iter().zip(&obs2).all(|(a, b)| a.to_bits() == b.to_bits()),
                "step {k}"
            );
            assert!(planned.iter().zip(&planned2).all(|(a, b)| a.to_bits() == b.to_bits()));
            assert!(r.iter().zip(&r2).all(|(a, b)| a.to_bits() == b.to_bits()));
            assert_eq!((&te, &tr), (&te2, &tr2));
            assert_eq!(v.episodes(), w.episodes());
            for e in 0..ne {
                let (a, b) = (v.mission_mut(e).unwrap().record(), w.mission_mut(e).unwrap().record());
                assert!(a.same_bits(&b), "mission {e} at step {k}");
            }
        }
        // another format (here the one before the scenario gained `tc_senders`) is refused
        let mut other = state.clone();
        other[8] = 1;
        let err = VecMissions::from_state(&other).err().unwrap();
        assert!(matches!(err, StateError::Version { format: 1, .. }), "{err}");
        assert!(
            err.to_string().contains("format version 1") && err.to_string().contains("format version 2"),
            "{err}"
        );
        for cut in (0..state.len()).step_by(17) {
            assert!(VecMissions::from_state(&state[..cut]).is_err(), "cut at {cut}");
        }
        for at in (0..state.len()).step_by(29) {
            let mut bad = state.clone();
            bad[at] ^= 0x5a;
            let _ = VecMissions::from_state(&bad);
        }
    }
}
