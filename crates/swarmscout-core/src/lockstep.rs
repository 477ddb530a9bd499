//! Missions stepped in lockstep, with the headings of every decision coming from outside the
//! engine for all of them at once (a batched planner written in Python, say).
//!
//! A [`Lockstep`] runs the missions `(run, target)` of `first_run .. first_run + runs` of one
//! scenario, `batch` at a time. Between two calls of [`Lockstep::advance`] every mission it holds
//! stands at a decision instant; those with a drone due are [`Lockstep::pending`], and their
//! headings are set with [`Lockstep::set_headings`]. [`Lockstep::advance`] then runs every mission
//! to its next decision instant (over rayon, one mission per task), keeps the records of the
//! missions that ended and starts the next ones in their place. Each mission is stepped exactly
//! as it would be alone, so its record is that of the same decisions in a lone run, whatever the
//! batch size or the thread count.

use std::sync::Arc;

use rayon::prelude::*;

use crate::batch::pool;
use crate::config::Config;
use crate::mission::{check_request_with, Mission, Options};
use crate::planners::{Planner, View};
use crate::record::RunRecord;
use crate::rng::Rng;
use crate::schema::ConfigError;
use crate::swarm::Swarm;

/// The engine's side of a planner that decides outside the engine: it keeps every heading
/// (the outside's headings are set on the mission), draws nothing from the engine's stream,
/// and keeps the swarm as launched for the outside planner's start of run.
#[derive(Clone, Debug, Default)]
pub struct Outside {
    pub reacts: bool,
    /// The swarm as launched, before any drone waiting to join is parked.
    pub launch: Swarm,
}

impl Planner for Outside {
    fn reacts_to_detection(&self) -> bool {
        self.reacts
    }
    fn init(&mut self, _cfg: &Config, swarm: &mut Swarm, _rng: &mut Rng) {
        self.launch.clone_from(swarm);
    }
    fn decide(&mut self, _view: &View, _headings: &mut [f64], _rng: &mut Rng) {}
}

/// Whether a drone of `m` is due at the decision that starts now (none once it is over).
fn due_now(m: &mut Mission<Outside>) -> bool {
    m.due().is_ok_and(|d| d.iter().any(|&x| x))
}

/// A mission in the lockstep, with where its record goes.
struct Slot {
    job: usize,
    m: Mission<Outside>,
    /// A drone is due at the decision that starts now.
    due: bool,
}

/// Missions of one scenario stepped together, their decisions made outside.
pub struct Lockstep {
    cfg: Arc<Config>,
    seed: u64,
    target_duration: Option<f64>,
    reacts: bool,
    /// Every mission to run, `(run, target)`, in record order.
    jobs: Vec<(u64, u32)>,
    next_job: usize,
    slots: Vec<Option<Slot>>,
    records: Vec<Option<RunRecord>>,
    threads: usize,
    pending: Vec<usize>,
    started: Vec<usize>,
}

/// The state of the pending missions at their decision instant, each array one row of `n`
/// values per mission (row-major), as [`Lockstep::fill`] writes them.
#[derive(Clone, Debug, Default)]
pub struct Decisions {
    /// The slot of each mission in the lockstep (`0 .. batch`): a slot holds one mission at a
    /// time, and the next one when it ends.
    pub slot: Vec<usize>,
    pub t: Vec<f64>,
    pub run: Vec<u64>,
    pub target: Vec<u32>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub heading: Vec<f64>,
    pub speed: Vec<f64>,
    pub due: Vec<bool>,
    pub knows: Vec<bool>,
    pub active: Vec<bool>,
}

impl Decisions {
    fn clear(&mut self) {
        self.slot.clear();
        self.t.clear();
        self.run.clear();
        self.target.clear();
        self.x.clear();
        self.y.clear();
        self.heading.clear();
        self.speed.clear();
        self.due.clear();
        self.knows.clear();
        self.active.clear();
    }

    /// How many missions it holds.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

impl Lockstep {
    /// The missions of runs `first_run .. first_run + runs` (every target of each), `batch` at
    /// a time, stepped on `threads` threads (0: all cores). The request is checked as for any
    /// planner that is not built in ([`check_request_with`]); the first missions are started.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        cfg: &Config,
        seed: u64,
        first_run: u64,
        runs: u64,
        target_duration: Option<f64>,
        reacts_to_detection: bool,
        batch: usize,
        threads: usize,
    ) -> Result<Self, ConfigError> {
        check_request_with(cfg, false, reacts_to_detection, first_run, runs, target_duration)?;
        if batch == 0 {
            return Err(ConfigError::custom(
                &["batch_size"],
                0,
                "batch_size: `0` missions at a time cannot run anything",
                "a whole number >= 1",
            ));
        }
        let targets = cfg.target.targets;
        let jobs: Vec<(u64, u32)> = (first_run..first_run + runs)
            .flat_map(|r| (0..targets).map(move |k| (r, k)))
            .collect();
        let width = batch.min(jobs.len());
        let mut ls = Lockstep {
            cfg: Arc::new(cfg.clone()),
            seed,
            target_duration,
            reacts: reacts_to_detection,
            records: vec![None; jobs.len()],
            jobs,
            next_job: 0,
            slots: (0..width).map(|_| None).collect(),
            threads,
            pending: Vec::new(),
            started: Vec::new(),
        };
        ls.refill();
        Ok(ls)
    }

    /// Drones per mission.
    pub fn drones(&self) -> usize {
        self.cfg.team.drones
    }

    /// Whether every mission has ended.
    pub fn is_finished(&self) -> bool {
        self.slots.iter().all(Option::is_none)
    }

    /// How many missions wait for their headings now.
    pub fn pending(&self) -> usize {
        self.pending.len()
    }

    /// How many missions started at the last step (or at creation).
    pub fn started(&self) -> usize {
        self.started.len()
    }

    /// The pending missions' state, into `out` (cleared first).
    pub fn fill(&mut self, out: &mut Decisions) {
        out.clear();
        for &s in &self.pending {
            let slot = self.slots[s].as_mut().expect("a pending mission");
            let (run, target) = self.jobs[slot.job];
            let m = &mut slot.m;
            out.slot.push(s);
            out.t.push(m.time());
            out.run.push(run);
            out.target.push(target);
            let due = m.due().expect("a pending mission stands at a decision");
            out.due.extend_from_slice(due);
            let sw = m.swarm();
            out.x.extend_from_slice(&sw.x);
            out.y.extend_from_slice(&sw.y);
            out.heading.extend_from_slice(&sw.heading);
            out.speed.extend_from_slice(&sw.speed);
            out.knows.extend_from_slice(m.knows());
            out.active.extend_from_slice(m.active());
        }
    }

    /// The launch state of the missions that started at the last step, into `out` (cleared
    /// first): `t = 0`, the swarm as launched, no drone due, nobody knowing.
    pub fn fill_started(&self, out: &mut Decisions) {
        out.clear();
        for &s in &self.started {
            let slot = self.slots[s].as_ref().expect("a started mission");
            let (run, target) = self.jobs[slot.job];
            let l = &slot.m.planner.launch;
            let n = l.len();
            out.slot.push(s);
            out.t.push(0.0);
            out.run.push(run);
            out.target.push(target);
            out.x.extend_from_slice(&l.x);
            out.y.extend_from_slice(&l.y);
            out.heading.extend_from_slice(&l.heading);
            out.speed.extend_from_slice(&l.speed);
            out.due.extend(std::iter::repeat_n(false, n));
            out.knows.extend(std::iter::repeat_n(false, n));
            out.active.extend_from_slice(slot.m.active());
        }
    }

    /// The headings of the pending missions (one row of `n` per mission, in the order of
    /// [`fill`](Self::fill)); only the due drones' are used, and those must be finite (the
    /// caller checks: a non-finite one is an error naming the mission and the drone).
    pub fn set_headings(&mut self, headings: &[f64]) -> Result<(), String> {
        let n = self.drones();
        if headings.len() != n * self.pending.len() {
            return Err(format!(
                "headings: {} values for {} missions of {n} drones",
                headings.len(),
                self.pending.len()
            ));
        }
        let mut h = vec![0.0; n];
        for (row, &s) in headings.chunks_exact(n).zip(&self.pending) {
            let slot = self.slots[s].as_mut().expect("a pending mission");
            let m = &mut slot.m;
            m.due()?;
            let (due, now) = (&m.work.due, &m.swarm.heading);
            for i in 0..n {
                h[i] = if due[i] { row[i] } else { now[i] };
            }
            if let Some(i) = (0..n).find(|&i| !h[i].is_finite()) {
                let (run, _) = self.jobs[slot.job];
                return Err(format!(
                    "headings: `{}` for drone {i} of mission (seed {}, run {run}) is not a finite angle",
                    h[i], self.seed
                ));
            }
            m.set_headings(&h)?;
        }
        Ok(())
    }

    /// Every mission to its next decision instant (the pending ones with the headings set, the
    /// others with their drones keeping theirs); the records of those that ended are kept and
    /// the next missions started in their place.
    pub fn advance(&mut self) {
        // one pass over the missions (on the pool, or on this thread with one thread: handing
        // work to a pool costs more than stepping a mission one period)
        let step = |s: &mut Option<Slot>| {
            if let Some(slot) = s {
                slot.m.step_decision();
                slot.due = due_now(&mut slot.m);
            }
        };
        match self.threads {
            1 => self.slots.iter_mut().for_each(step),
            0 => self.slots.par_iter_mut().for_each(step),
            t => {
                let slots = &mut self.slots;
                pool(t).install(|| slots.par_iter_mut().for_each(step));
            }
        }
        for s in self.slots.iter_mut() {
            if s.as_ref().is_some_and(|slot| slot.m.is_done()) {
                let slot = s.take().expect("a mission");
                self.records[slot.job] = Some(slot.m.record());
            }
        }
        self.refill();
    }

    /// Start the next missions in the free slots, then list the missions with a drone due.
    fn refill(&mut self) {
        self.started.clear();
        for (i, s) in self.slots.iter_mut().enumerate() {
            if s.is_some() || self.next_job == self.jobs.len() {
                continue;
            }
            let job = self.next_job;
            self.next_job += 1;
            let (run, target) = self.jobs[job];
            let planner = Outside {
                reacts: self.reacts,
                launch: Swarm::default(),
            };
            let opts = Options::default();
            let mut m = Mission::start(
                self.cfg.clone(),
                planner,
                self.seed,
                run,
                target,
                self.target_duration,
                opts,
            );
            let due = due_now(&mut m);
            *s = Some(Slot { job, m, due });
            self.started.push(i);
        }
        self.pending.clear();
        self.pending
            .extend((0..self.slots.len()).filter(|&i| self.slots[i].as_ref().is_some_and(|s| s.due)));
    }

    /// The seed of the missions.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The records, in run order (each run's targets in order), once every mission has ended.
    pub fn into_records(self) -> Result<Vec<RunRecord>, String> {
        self.records
            .into_iter()
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| "the missions were stopped before their end".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    use crate::run_batch;

    /// Headings copied from a twin of each mission left to its built-in planner (one that
    /// draws nothing from the engine's stream) give that planner's records, for any batch size
    /// and thread count.
    #[test]
    fn planner_headings_give_the_batch_records() {
        for (name, n) in [("coverage", 7), ("lawnmower", 5)] {
            let cfg = Config::paper(name, n);
            let want = run_batch(&cfg, 9, 3, 20, 1, None).unwrap();
            for (batch, threads) in [(1, 1), (7, 2), (64, 2)] {
                let mut ls = Lockstep::new(&cfg, 9, 3, 20, None, false, batch, threads).unwrap();
                let mut twins: HashMap<u64, Mission> = HashMap::new();
                let mut d = Decisions::default();
                while !ls.is_finished() {
                    ls.fill(&mut d);
                    let mut h = Vec::new();
                    for k in 0..d.len() {
                        let m = twins.entry(d.run[k]).or_insert_with(|| {
                            Mission::new(Arc::new(cfg.clone()), 9, d.run[k], 0, None, Options::default()).unwrap()
                        });
                        while m.time() < d.t[k] {
                            m.step_decision();
                        }
                        h.extend_from_slice(m.planned_headings().unwrap());
                    }
                    ls.set_headings(&h).unwrap();
                    ls.advance();
                }
                let got = ls.into_records().unwrap();
                assert_eq!(got.len(), want.len());
                for (g, w) in got.iter().zip(&want) {
                    assert!(g.same_bits(w), "{name}, batch {batch}, threads {threads}");
                }
            }
        }
    }

    #[test]
    fn a_non_finite_heading_names_the_mission_and_the_drone() {
        let cfg = Config::paper("coverage", 4);
        let mut ls = Lockstep::new(&cfg, 5, 10, 3, None, false, 3, 1).unwrap();
        let mut d = Decisions::default();
        ls.fill(&mut d);
        let mut h = d.heading.clone();
        h[4 + 2] = f64::NAN;
        let err = ls.set_headings(&h).unwrap_err();
        assert!(err.contains("drone 2 of mission (seed 5, run 11)"), "{err}");
        assert!(Lockstep::new(&cfg, 5, 10, 3, None, false, 0, 1).is_err());
    }
}
