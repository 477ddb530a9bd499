//! One mission, steppable: its state, its workspace, and the short [`Mission::step_increment`]
//! that runs the stages of [`crate::pipeline`] in order.
//!
//! A mission is created for `(scenario, seed, run)` (and a target index), and can then be
//! advanced one increment or one decision period at a time, observed, steered from outside
//! (headings instead of its planner's) and run to the end. Batch runs ([`crate::run_batch`])
//! and recordings ([`crate::recorder`]) are loops over it. However it is stepped, the record
//! is the same, bit for bit.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::config::{Config, DetectionModel, NetworkModel, Radio, TargetStart};
use crate::network::protocol::Views;
use crate::pipeline::detect::Keys;
use crate::pipeline::launch::launch;
use crate::pipeline::protocol::Protocol;
use crate::pipeline::roster::Roster;
use crate::pipeline::Workspace;
use crate::planners::{AnyPlanner, Planner, PlannerKind};
use crate::radio::{Disc, RadioReach};
use crate::record::RunRecord;
use crate::rng::{Purpose, Rng};
use crate::schema::{quoted, ConfigError};
use crate::swarm::Swarm;
use crate::target::Target;

/// [`Mission::run_until`] reads its stop flag every this many increments inside a period.
pub const STOP_CHECK_INCREMENTS: u32 = 4096;

/// How a mission is run.
#[derive(Clone, Copy, Debug, Default)]
pub struct Options {
    /// Step every drone in every increment (no coasting), so that [`Mission::swarm`] is
    /// current after every increment (recordings). The record does not change.
    pub every_increment: bool,
    /// Go on to the mission's end after the BS is notified. The record does not change; only
    /// what an observer sees does.
    pub until_end: bool,
}

/// The constants of one mission, derived once from its scenario.
pub(crate) struct Setup {
    /// Increments between two decisions.
    pub k: u32,
    /// The time increment (s).
    pub ti: f64,
    pub mission_time: f64,
    pub n_steps: u64,
    /// No drone closes in on the target faster than this in one increment.
    pub max_step: f64,
    /// The largest speed of any drone (m/s).
    pub max_speed: f64,
    pub probabilistic: bool,
    /// Whether route searches go through the general radio model (otherwise the disc graph).
    pub general: bool,
    pub disc: Disc,
    pub radio: RadioReach,
    pub keys: Keys,
}

impl Setup {
    /// Mission time at the start of increment `step` (s).
    #[inline]
    pub fn time_at(&self, step: u64) -> f64 {
        (step as f64 * self.ti).min(self.mission_time)
    }
}

/// Where the mission stands.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Progress {
    /// Increments done before the current period.
    pub step: u64,
    pub detected: bool,
    pub notified: bool,
    pub false_notified: bool,
    /// Increments to wait before the next route check can possibly succeed.
    pub route_wait: u32,
    pub false_wait: u32,
    /// The next join or leave (increment), or `u64::MAX`.
    pub next_event: u64,
    /// Nothing more can happen (the end of the mission, or notification).
    pub finished: bool,
}

/// The increments between two decision instants.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Period {
    pub start: u64,
    pub len: u64,
    /// Increments of it done so far.
    pub done: u64,
    /// Whether it began with a decision.
    pub decided: bool,
    /// Whether the target can be present during it (and the BS is not notified yet).
    pub watching: bool,
}

/// `$body` with `$links` the radio of mission `$m` in increment `$inc`, over the drones
/// `$active`, as its concrete [`crate::radio::Links`] type: the general model ([`RadioLinks`])
/// or the disc graph, as [`Setup::general`] says. The one place that chooses (a macro, since a
/// closure cannot be generic over the links' type); it reads only `$m`'s `cfg`, `seed`, `run`
/// and `setup`, so `$body` may borrow the workspace mutably.
macro_rules! radio_links {
    ($m:expr, $active:expr, $inc:expr, |$links:ident| $body:expr) => {
        if $m.setup.general {
            let $links = &$crate::radio::RadioLinks {
                cfg: &$m.cfg,
                active: $active,
                seed: $m.seed,
                run: $m.run,
                inc: $inc,
                limits: $m.setup.radio,
            };
            $body
        } else {
            let $links = &$m.setup.disc;
            $body
        }
    };
}
pub(crate) use radio_links;

/// `$body` with `$net` (the mission's search buffers), `$xs, $ys` (every drone's position now)
/// and `$links` (the mission's radio now, see [`radio_links`]).
macro_rules! with_links {
    ($m:expr, |$net:ident, $xs:ident, $ys:ident, $links:ident| $body:expr) => {{
        let m = $m;
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        m.positions(&mut xs, &mut ys);
        let ($xs, $ys) = (&xs[..], &ys[..]);
        let inc = m.progress.step + m.period.map_or(0, |p| p.done);
        let w = &mut m.work;
        radio_links!(m, &w.active, inc, |$links| {
            let $net = &mut w.net;
            $body
        })
    }};
}

/// One run of a scenario, as a value that can be stepped.
pub struct Mission<P: Planner = AnyPlanner> {
    pub(crate) cfg: Arc<Config>,
    pub(crate) planner: P,
    pub(crate) seed: u64,
    pub(crate) run: u64,
    pub(crate) target: Target,
    pub(crate) rec: RunRecord,
    pub(crate) rng: Rng,
    pub(crate) swarm: Swarm,
    pub(crate) work: Workspace,
    pub(crate) setup: Setup,
    pub(crate) progress: Progress,
    pub(crate) roster: Option<Roster>,
    pub(crate) opts: Options,
    /// The current period, between its first and last increment.
    period: Option<Period>,
    /// A decision computed ahead of the next period (whether any drone is due).
    pending: Option<bool>,
    /// Whether the last increment began with a decision.
    last_decided: bool,
    /// The protocol network (`network = "protocol"`), or `None` for the ideal network.
    pub(crate) proto: Option<Box<Protocol>>,
}

/// Checks a request before any run starts: the scenario, what it asks of its built-in planner,
/// the target duration it needs, and the run range. The one check of a run request: every
/// entry point (batches, recordings, missions, environments, and through the bindings Python)
/// calls it, or [`check_request_with`] for a planner from outside the engine.
pub fn check_request(cfg: &Config, first_run: u64, runs: u64, target_duration: Option<f64>) -> Result<(), ConfigError> {
    let planner = built_in_planner(cfg)?;
    check_request_with(
        cfg,
        planner.is_static(),
        planner.reacts_to_detection(),
        first_run,
        runs,
        target_duration,
    )
}

/// [`check_request`] for a planner that is not the scenario's built-in one (a planner written in
/// Python): what it can do is said by `is_static` and `reacts_to_detection`.
pub fn check_request_with(
    cfg: &Config,
    is_static: bool,
    reacts_to_detection: bool,
    first_run: u64,
    runs: u64,
    target_duration: Option<f64>,
) -> Result<(), ConfigError> {
    cfg.validate()?;
    check_planner(cfg, is_static, reacts_to_detection)?;
    check_target_duration(cfg, target_duration)?;
    check_run_range(first_run, runs)
}

/// Runs `first_run .. first_run + runs` must have indices that fit in a `u64`.
fn check_run_range(first_run: u64, runs: u64) -> Result<(), ConfigError> {
    first_run.checked_add(runs).map(|_| ()).ok_or_else(|| {
        ConfigError::custom(
            &["first_run", "runs"],
            first_run,
            format!("first_run: runs {first_run} + {runs} go past {}", u64::MAX),
            format!("first_run + runs at most {}", u64::MAX),
        )
    })
}

/// The scenario's built-in planner, or an error naming the planner field.
fn built_in_planner(cfg: &Config) -> Result<AnyPlanner, ConfigError> {
    let kind = PlannerKind::from_name(&cfg.planner).map_err(|e| {
        ConfigError::custom(
            &["planner"],
            &cfg.planner,
            e,
            format!("one of {}", quoted(PlannerKind::NAMES)),
        )
    })?;
    Ok(kind.build())
}

/// Checks a scenario whose planner is built in: its fields ([`Config::validate`]) and what it
/// asks of its planner ([`check_planner`]).
pub fn check_scenario(cfg: &Config) -> Result<(), ConfigError> {
    cfg.validate()?;
    let planner = built_in_planner(cfg)?;
    check_planner(cfg, planner.is_static(), planner.reacts_to_detection())
}

/// The target duration a run needs: required, and at most the mission time, when the target's
/// start is drawn in [0, T - t_d]; otherwise optional; finite and > 0 when given.
fn check_target_duration(cfg: &Config, target_duration: Option<f64>) -> Result<(), ConfigError> {
    let uniform = cfg.target.target_start == TargetStart::Uniform;
    let t = cfg.world.mission_time;
    match target_duration {
        None if uniform => Err(ConfigError::custom(
            &["target_duration", "target_start"],
            "none",
            "target_start: `uniform` draws the start in [0, T - t_d], so the target duration t_d is needed",
            "a target duration in (0, mission_time]",
        )
        .with_hint("give the target durations (CLI: --td; Python: target_durations=[...] or target_duration=t_d)")),
        Some(td) if !(td.is_finite() && td > 0.0) => Err(ConfigError::custom(
            &["target_duration"],
            td,
            format!("target duration: `{td}` s is not allowed; t_d must be a finite number of seconds > 0"),
            "a finite number > 0",
        )),
        Some(td) if uniform && td > t => Err(ConfigError::custom(
            &["target_duration", "mission_time"],
            td,
            format!("target duration: `{td}` s is longer than mission_time `{t}` s, and target_start = `uniform` draws the start in [0, T - t_d]"),
            "a target duration up to mission_time",
        )
        .with_hint("give target durations up to mission_time (CLI: --td), or another target_start")),
        _ => Ok(()),
    }
}

/// What the scenario asks of its planner that the planner cannot do: a planner that places
/// the drones once (`is_static`) has no joins, leaves, moving target or imperfect sensing; one
/// that may react to detection cannot meet several targets in one run.
pub fn check_planner(cfg: &Config, is_static: bool, reacts_to_detection: bool) -> Result<(), ConfigError> {
    let name = &cfg.planner;
    if is_static {
        if cfg.team.drone_join_times.is_some() || cfg.team.battery_time.is_some() {
            return Err(ConfigError::custom(
                &["drone_join_times", "battery_time", "planner"],
                name,
                format!("drone_join_times / battery_time: the `{name}` planner places drones once; they cannot join or leave"),
                "unset with a static planner",
            ));
        }
        if cfg.target.target_speed > 0.0
            || cfg.sensing.detection_model != DetectionModel::Disc
            || cfg.sensing.false_alarm_rate > 0.0
        {
            return Err(ConfigError::custom(
                &["planner", "target_speed", "detection_model", "false_alarm_rate"],
                name,
                format!("planner: `{name}` supports only a stationary target and disc detection without false alarms"),
                "target_speed = 0, detection_model = `disc`, false_alarm_rate = 0",
            ));
        }
    }
    if is_static && cfg.network.network == NetworkModel::Protocol {
        return Err(ConfigError::custom(
            &["network", "planner"],
            name,
            format!("network: the `{name}` planner places drones once and never decides, so no view can matter; use network = `ideal`"),
            "network = `ideal` with a static planner",
        ));
    }
    if cfg.target.targets > 1 && reacts_to_detection {
        return Err(ConfigError::custom(
            &["targets", "planner"],
            cfg.target.targets,
            format!("targets: the `{name}` planner may react to detection, so the targets of a run are not independent; use targets = 1"),
            "targets = 1 with this planner",
        ));
    }
    Ok(())
}

impl Mission<AnyPlanner> {
    /// Mission `run` of the scenario against its target `target`, with the scenario's own
    /// planner; the scenario is checked first.
    pub fn new(
        cfg: Arc<Config>,
        seed: u64,
        run: u64,
        target: u32,
        target_duration: Option<f64>,
        opts: Options,
    ) -> Result<Self, String> {
        check_request(&cfg, run, 1, target_duration)?;
        if target >= cfg.target.targets {
            return Err(format!(
                "target: `{target}` is not a target of this scenario (it has {}; the first is 0)",
                cfg.target.targets
            ));
        }
        let planner = PlannerKind::from_name(&cfg.planner)?.build();
        Ok(Mission::start(cfg, planner, seed, run, target, target_duration, opts))
    }
}

impl<P: Planner> Mission<P> {
    /// Launch mission `run` of a checked scenario ([`check_request`]) with `planner`.
    pub fn start(
        cfg: Arc<Config>,
        mut planner: P,
        seed: u64,
        run: u64,
        k_target: u32,
        target_duration: Option<f64>,
        opts: Options,
    ) -> Self {
        let target = Target::draw_nth(&cfg, seed, run, k_target, target_duration);
        let mut rec = RunRecord::new(run, &target);
        rec.target = k_target;
        let mut rng = Rng::stream(seed, run, Purpose::Swarm);
        let mut work = Workspace::new(&cfg);
        let mut swarm = launch(&cfg, &mut rng, &work.vmax);
        planner.init(&cfg, &mut swarm, &mut rng);
        let radio = RadioReach::of(&cfg);
        let roster = Roster::new(&cfg, &swarm, radio.reach);
        if let Some(ro) = &roster {
            for i in 0..swarm.len() {
                if ro.join[i] > 0 {
                    ro.park(&mut swarm, &mut work, i);
                }
            }
        }
        let setup = Setup {
            k: cfg.decision_steps(),
            ti: cfg.timing.time_step,
            mission_time: cfg.world.mission_time,
            n_steps: cfg.n_steps(),
            // the largest drone speed plus the target's speed; the paper's model: the original
            // fast path, bit for bit
            max_step: if cfg.is_paper_model() {
                cfg.team.speed * cfg.timing.time_step
            } else {
                (cfg.max_speed() + cfg.target.target_speed) * cfg.timing.time_step
            },
            max_speed: cfg.max_speed(),
            probabilistic: cfg.sensing.detection_model == DetectionModel::Probabilistic,
            general: !(cfg.links.radio == Radio::Disc && cfg.links.drone_comm_ranges.is_none()) || roster.is_some(),
            disc: Disc::of(&cfg),
            radio,
            keys: Keys {
                seed,
                run,
                target: k_target,
            },
        };
        let progress = Progress {
            false_notified: cfg.sensing.false_alarm_rate <= 0.0,
            next_event: roster.as_ref().map_or(u64::MAX, |r| r.next_event(0)),
            ..Progress::default()
        };
        let proto = (cfg.network.network == NetworkModel::Protocol).then(|| Box::new(Protocol::new(&cfg, seed, run)));
        Mission {
            cfg,
            planner,
            seed,
            run,
            target,
            rec,
            rng,
            swarm,
            work,
            setup,
            progress,
            roster,
            opts,
            period: None,
            pending: None,
            last_decided: false,
            proto,
        }
    }

    /// Whether the mission cannot be stepped (over, or a static swarm, decided at once).
    fn over(&mut self) -> bool {
        if !self.progress.finished && self.planner.is_static() {
            // nothing moves: the run is decided when the target appears, without increments
            self.settle_static();
            self.progress.finished = true;
        }
        self.progress.finished
    }

    // --- stepping ---------------------------------------------------------------------------

    /// The decision at the start of a period: roster, then the planner's headings.
    fn prepare_decision(&mut self) -> bool {
        self.update_roster();
        self.plan_headings()
    }

    /// A new period: the decision (prepared ahead, or now) is applied, then the period planned.
    fn begin_period(&mut self) -> Period {
        let any_due = match self.pending.take() {
            Some(d) => d,
            None => self.prepare_decision(),
        };
        if any_due {
            self.apply_headings();
        }
        self.plan_period(any_due)
    }

    /// One increment of `period`: keep inside -> move -> detect -> notify (then false alarms
    /// and their notification). Inlined into the stepping loops, like the stages it calls.
    /// Returns the period if it goes on.
    #[inline(always)]
    fn tick(&mut self, mut period: Period) -> Option<Period> {
        let inc = period.start + period.done;
        let ts = self.setup.time_at(inc);
        let te = self.setup.time_at(inc + 1);
        let dt = te - ts;
        self.advance(ts, te, dt);
        if self.proto.is_some() {
            self.exchange(inc, te);
        }
        if te >= self.target.start {
            if !self.progress.notified {
                let sensing = self.detect(inc, ts, te, dt);
                self.progress.notified = if self.proto.is_some() {
                    self.notify_protocol(inc, te, sensing)
                } else {
                    self.notify(inc, te, sensing)
                };
            }
            if !self.progress.false_notified {
                let new_false = self.false_alarms(inc, ts, te);
                self.notify_false(inc, te, new_false);
            }
        }
        period.done += 1;
        self.last_decided = period.decided && period.done == 1;
        // once the BS is notified no metric can change, whatever the planner does next
        let stop = self.progress.notified && self.progress.false_notified && !self.opts.until_end;
        if !stop && period.done < period.len {
            return Some(period);
        }
        self.coast(&period, period.done);
        self.progress.step += period.done;
        self.progress.finished = stop || self.progress.step >= self.setup.n_steps;
        None
    }

    /// Advance one time increment (starting a period with its decision when one is due).
    /// Returns `false`, doing nothing, once the mission is over.
    pub fn step_increment(&mut self) -> bool {
        if self.over() {
            return false;
        }
        let period = match self.period.take() {
            Some(p) => p,
            None => self.begin_period(),
        };
        self.period = self.tick(period);
        true
    }

    /// Advance to the next decision instant (the end of the current period). Returns `false`,
    /// doing nothing, once the mission is over.
    pub fn step_decision(&mut self) -> bool {
        if self.over() {
            return false;
        }
        let mut period = match self.period.take() {
            Some(p) => p,
            None => self.begin_period(),
        };
        while let Some(p) = self.tick(period) {
            period = p;
        }
        true
    }

    /// Run to the end and return the record.
    pub fn run(&mut self) -> RunRecord {
        while self.step_decision() {}
        self.rec
    }

    /// Run to the end, unless `stop` is set: it is read before every period and every
    /// [`STOP_CHECK_INCREMENTS`] increments inside one, so that even a run with a tiny time step
    /// stops soon. Returns `None` when stopped (the mission is then left mid-way). Stepping is
    /// that of [`Mission::run`], so the record is the same, bit for bit.
    pub fn run_until(&mut self, stop: &AtomicBool) -> Option<RunRecord> {
        loop {
            if stop.load(Ordering::Relaxed) {
                return None;
            }
            if self.over() {
                return Some(self.rec);
            }
            let mut period = match self.period.take() {
                Some(p) => p,
                None => self.begin_period(),
            };
            let mut ticks: u32 = 0;
            while let Some(p) = self.tick(period) {
                period = p;
                ticks = ticks.wrapping_add(1);
                if ticks.is_multiple_of(STOP_CHECK_INCREMENTS) && stop.load(Ordering::Relaxed) {
                    self.period = Some(period);
                    return None;
                }
            }
        }
    }

    // --- steering ---------------------------------------------------------------------------

    /// The most increments one decision period can last.
    pub fn decision_increments(&self) -> u64 {
        u64::from(self.setup.k)
    }

    /// Whether the mission stands at a decision instant (not inside a period).
    pub fn at_decision(&self) -> bool {
        self.period.is_none()
    }

    fn check_decision_instant(&mut self) -> Result<(), String> {
        if self.over() {
            return Err("the mission is over: no decision is left".into());
        }
        if self.period.is_some() {
            return Err(format!(
                "the mission is between two decisions (t = {} s); step to the next decision first",
                self.time()
            ));
        }
        Ok(())
    }

    /// The headings the planner sets at the decision that starts now (every drone; drones
    /// that are not due keep theirs). The decision is computed once: stepping on applies it.
    pub fn planned_headings(&mut self) -> Result<&[f64], String> {
        self.check_decision_instant()?;
        if self.pending.is_none() {
            let any_due = self.prepare_decision();
            if !any_due {
                self.work.headings.copy_from_slice(&self.swarm.heading);
            }
            self.pending = Some(any_due);
        }
        Ok(&self.work.headings)
    }

    /// Which drones decide at the decision that starts now.
    pub fn due(&mut self) -> Result<&[bool], String> {
        self.planned_headings()?;
        Ok(&self.work.due)
    }

    /// The decision that starts now uses `headings` (rad, one per drone; only due drones
    /// take theirs) instead of the planner's. The planner still runs, so that every random
    /// draw is what it would be: headings equal to [`planned_headings`](Self::planned_headings)
    /// give the planner's mission, bit for bit.
    pub fn set_headings(&mut self, headings: &[f64]) -> Result<(), String> {
        let n = self.swarm.len();
        if headings.len() != n {
            return Err(format!("headings: {} values for {n} drones", headings.len()));
        }
        if let Some(i) = headings.iter().position(|h| !h.is_finite()) {
            return Err(format!(
                "headings: `{}` for drone {i} is not a finite angle",
                headings[i]
            ));
        }
        self.planned_headings()?;
        for i in 0..n {
            if self.work.due[i] {
                self.work.headings[i] = headings[i];
            }
        }
        Ok(())
    }

    // --- observing --------------------------------------------------------------------------

    /// Mission time (s).
    pub fn time(&self) -> f64 {
        self.setup
            .time_at(self.progress.step + self.period.map_or(0, |p| p.done))
    }

    /// Whether the mission is over (its end, or the BS notified without `until_end`).
    pub fn is_done(&self) -> bool {
        self.progress.finished
    }

    /// The run's record so far (final once the mission is over).
    pub fn record(&self) -> RunRecord {
        self.rec
    }

    /// The mission's planner (an outside planner's engine side, say).
    pub fn planner(&self) -> &P {
        &self.planner
    }

    pub fn config(&self) -> &Config {
        &self.cfg
    }

    pub fn target(&self) -> &Target {
        &self.target
    }

    /// The swarm as the engine holds it: current for every drone at a decision instant, or
    /// after every increment with [`Options::every_increment`]; mid-period, coasting drones
    /// are where their period started (use [`positions`](Self::positions)).
    pub fn swarm(&self) -> &Swarm {
        &self.swarm
    }

    /// Every drone's position now (m), into `xs, ys`.
    pub fn positions(&self, xs: &mut Vec<f64>, ys: &mut Vec<f64>) {
        xs.clear();
        ys.clear();
        xs.extend_from_slice(&self.swarm.x);
        ys.extend_from_slice(&self.swarm.y);
        if self.period.is_some() {
            let t = self.time();
            let (s, w) = (&self.swarm, &self.work);
            for i in 0..s.len() {
                if w.coasting[i] {
                    let d = s.speed[i] * (t - w.at[i]);
                    xs[i] = w.ax[i] + d * s.ux[i];
                    ys[i] = w.ay[i] + d * s.uy[i];
                }
            }
        }
    }

    /// Who knows of the target.
    pub fn knows(&self) -> &[bool] {
        &self.work.knows
    }

    /// Who takes part now (joined and not left).
    pub fn active(&self) -> &[bool] {
        &self.work.active
    }

    /// Whether the last increment began with a decision.
    pub fn decided_last(&self) -> bool {
        self.last_decided
    }

    pub fn detected(&self) -> bool {
        self.progress.detected
    }

    pub fn notified(&self) -> bool {
        self.progress.notified
    }

    /// Each drone's shortest-hop count to the BS now over the mission's radio (-1: no route).
    pub fn hops_to_bs(&mut self) -> Vec<i32> {
        with_links!(self, |net, xs, ys, links| net.hops_to_bs(xs, ys, links).to_vec())
    }

    /// The links now: every pair `(i, j)`, `i < j`, of active drones that the mission's radio
    /// links (random links: the draws of the increment that starts now).
    pub fn links(&mut self) -> Vec<(u32, u32)> {
        with_links!(self, |net, xs, ys, links| net.links(xs, ys, links))
    }

    // --- protocol network: views from outside -----------------------------------------------

    fn protocol(&mut self) -> Result<&mut Protocol, String> {
        self.proto.as_deref_mut().ok_or_else(|| {
            "network: this mission's scenario has network = `ideal`; views exist only with network = `protocol`"
                .to_string()
        })
    }

    fn external(&mut self) -> Result<&mut Protocol, String> {
        let p = self.protocol()?;
        if p.model.is_some() {
            return Err("views: this mission computes its own views; call use_external_views() first".into());
        }
        Ok(p)
    }

    /// From now on the views are given from outside ([`set_views`](Self::set_views)) instead
    /// of the engine's protocol model, and only [`deliver_notification`](Self::deliver_notification)
    /// notifies the BS. Only before the first step, with `network = "protocol"`.
    pub fn use_external_views(&mut self) -> Result<(), String> {
        if self.progress.step > 0 || self.period.is_some() || self.pending.is_some() {
            return Err("views: use_external_views() must come before the mission's first step".into());
        }
        let n = self.swarm.len();
        let p = self.protocol()?;
        p.model = None;
        p.views = Views::empty(n);
        Ok(())
    }

    /// Whether the views are given from outside.
    pub fn external_views(&self) -> bool {
        self.proto.as_ref().is_some_and(|p| p.model.is_none())
    }

    /// Every drone's view now: the engine's (computed now), or the last one given from outside.
    pub fn views(&mut self) -> Result<&Views, String> {
        let t = self.time();
        let p = self.protocol()?;
        if let Some(m) = p.model.as_mut() {
            m.views(t, &mut p.views);
        }
        Ok(&p.views)
    }

    /// The views the next decision reads (external views only; before that decision's headings
    /// are asked for or applied).
    pub fn set_views(&mut self, views: Views) -> Result<(), String> {
        let n = self.swarm.len();
        if self.pending.is_some() {
            return Err(
                "views: the decision that starts now was already made (planned_headings/due); set the views before it"
                    .into(),
            );
        }
        views.check(n)?;
        self.external()?.views = views;
        Ok(())
    }

    /// The drones in `knows` learnt of the target from outside (a message the network
    /// simulator delivered): they know from now on. Drones not taking part are ignored.
    pub fn learn(&mut self, knows: &[bool]) -> Result<(), String> {
        let n = self.swarm.len();
        if knows.len() != n {
            return Err(format!("knows: {} values for {n} drones", knows.len()));
        }
        self.external()?;
        for i in 0..n {
            if knows[i] && self.work.active[i] && !self.work.knows[i] {
                self.work.knows[i] = true;
            }
        }
        Ok(())
    }

    /// The BS received the notification at mission time `t` (s) after `hops` hops (external
    /// views): the record takes it, and the mission is over unless it runs to its end. `t`
    /// lies between the first detection and now.
    pub fn deliver_notification(&mut self, t: f64, hops: i64) -> Result<(), String> {
        self.external()?;
        if !self.progress.detected {
            return Err("deliver_notification: no drone has detected the target yet".into());
        }
        if self.progress.notified {
            return Err("deliver_notification: the BS is already notified".into());
        }
        let t_detect = self.target.start + self.rec.t_detect;
        let now = self.time();
        if !(t.is_finite() && t >= t_detect - 1e-9 && t <= now + 1e-9) {
            return Err(format!(
                "deliver_notification: t = `{t}` s is not between the detection ({t_detect} s) and now ({now} s)"
            ));
        }
        if hops < 1 {
            return Err(format!(
                "deliver_notification: hops = `{hops}`; a delivery takes at least 1 hop"
            ));
        }
        self.rec.t_notify = t - self.target.start;
        self.rec.hops = hops;
        self.rec.immediate = self.rec.t_notify == self.rec.t_detect;
        self.progress.notified = true;
        if !self.opts.until_end && self.period.is_none() {
            self.progress.finished = true;
        }
        Ok(())
    }

    /// Mission time of the next decision instant (s): the end of the period under way, or, at
    /// a decision instant, of the period that starts now (if no join, leave or boundary turn
    /// cuts it short); the mission's end at the latest.
    pub fn next_decision_time(&self) -> f64 {
        let end = match self.period {
            Some(p) => p.start + p.len,
            None => {
                let step = self.progress.step;
                let wait = self.work.timer.iter().copied().min().unwrap_or(1).max(1) as u64;
                (step
                    + if self.pending.is_some() || self.work.timer.contains(&0) {
                        self.setup.k as u64
                    } else {
                        wait
                    })
                .min(self.progress.next_event.max(step + 1))
            }
        };
        self.setup.time_at(end.min(self.setup.n_steps))
    }
}
