//! PyO3 bindings of swarmscout-core: the `swarmscout._core` module. Conversions, error mapping
//! and GIL release only; the simulation, its checks and its record schema live in
//! swarmscout-core.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use swarmscout_core::lockstep::Outside;
use swarmscout_core::mission::check_request_with;
use swarmscout_core::network::protocol::{Heard, Views};
use swarmscout_core::planners::{Planner, PlannerKind};
use swarmscout_core::record::{columns, ColumnType, Values};
use swarmscout_core::swarm::Swarm;
use swarmscout_core::{
    record_run_until, run_batch_until, run_sequential_until, Config, Frames, Mission, Options, RunRecord, Stopped,
    COLUMNS,
};

mod lockstep;
mod schema;
mod vector;

pub(crate) use schema::parse;
use schema::request;

fn panic_message(panic: Box<dyn std::any::Any + Send>) -> PyErr {
    let what = panic
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "unknown".into());
    PyRuntimeError::new_err(format!("internal engine error (please report): {what}"))
}

/// Run `f` without the GIL, turning a Rust panic into a Python RuntimeError.
fn enter<T: Send>(py: Python<'_>, f: impl FnOnce() -> Result<T, String> + Send) -> PyResult<T> {
    match py.detach(|| catch_unwind(AssertUnwindSafe(f))) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(msg)) => Err(PyValueError::new_err(msg)),
        Err(panic) => Err(panic_message(panic)),
    }
}

/// Bumped by `interrupt()`: every interruptible call running then stops.
static INTERRUPTS: AtomicU64 = AtomicU64::new(0);

/// How often the calling thread looks for Ctrl-C while the engine works.
const POLL: Duration = Duration::from_millis(50);

/// Run `f(stop)` without the GIL on a worker thread while the calling thread polls for Ctrl-C
/// (`Python::check_signals`, every 50 ms) and for [`interrupt`]; either sets `stop`, which the
/// engine reads between runs and inside long runs, and the call then raises the signal's
/// exception (KeyboardInterrupt) within a fraction of a second. A Rust panic becomes a Python
/// RuntimeError.
fn enter_interruptible<T: Send>(
    py: Python<'_>,
    f: impl FnOnce(&AtomicBool) -> Result<Option<T>, String> + Send,
) -> PyResult<T> {
    let epoch = INTERRUPTS.load(Ordering::SeqCst);
    let stop = AtomicBool::new(false);
    let (out, signal) = py.detach(|| {
        std::thread::scope(|scope| {
            let (tx, rx) = mpsc::channel();
            let stop = &stop;
            scope.spawn(move || {
                let _ = tx.send(catch_unwind(AssertUnwindSafe(|| f(stop))));
            });
            let mut signal: Option<PyErr> = None;
            loop {
                match rx.recv_timeout(POLL) {
                    Ok(out) => return (Some(out), signal),
                    Err(mpsc::RecvTimeoutError::Disconnected) => return (None, signal),
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        if signal.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                signal = Some(e);
                            }
                        }
                        if signal.is_some() || INTERRUPTS.load(Ordering::SeqCst) != epoch {
                            stop.store(true, Ordering::SeqCst);
                        }
                    }
                }
            }
        })
    });
    if let Some(e) = signal {
        return Err(e);
    }
    match out {
        Some(Ok(Ok(Some(v)))) => Ok(v),
        Some(Ok(Ok(None))) => Err(PyKeyboardInterrupt::new_err("interrupted")),
        Some(Ok(Err(msg))) => Err(PyValueError::new_err(msg)),
        Some(Err(panic)) => Err(panic_message(panic)),
        None => Err(PyRuntimeError::new_err(
            "internal engine error (please report): the worker thread vanished",
        )),
    }
}

/// How many increments an engine call on the calling thread does between two looks for
/// Ctrl-C and [`interrupt`] (see [`Poll`]).
const POLL_INCREMENTS: u64 = 64;

/// Looks for Ctrl-C (`Python::check_signals`) and for [`interrupt`] at most every [`POLL`],
/// for engine work done on the calling thread with the GIL released, in small steps (a
/// mission stepped from Python: spawning a thread per call would cost more than the call).
struct Poll {
    epoch: u64,
    next: Instant,
}

impl Poll {
    fn new() -> Self {
        Poll {
            epoch: INTERRUPTS.load(Ordering::SeqCst),
            next: Instant::now() + POLL,
        }
    }

    /// The signal's exception (KeyboardInterrupt) once the call is to stop.
    fn check(&mut self) -> PyResult<()> {
        let now = Instant::now();
        if now < self.next {
            return Ok(());
        }
        self.next = now + POLL;
        Python::attach(|py| stop_requested(py, self.epoch))
    }
}

/// KeyboardInterrupt if [`interrupt`] was called since `epoch`, else the exception of a pending
/// signal (Ctrl-C): the one test of every call that stops on either.
pub(crate) fn stop_requested(py: Python<'_>, epoch: u64) -> PyResult<()> {
    if INTERRUPTS.load(Ordering::SeqCst) != epoch {
        return Err(PyKeyboardInterrupt::new_err("interrupted"));
    }
    py.check_signals()
}

/// Run `f(poll)` on the calling thread without the GIL; `f` calls `poll.check()` often and
/// stops at its error. A Rust panic becomes a Python RuntimeError.
fn enter_polling<T: Send>(py: Python<'_>, f: impl FnOnce(&mut Poll) -> PyResult<T> + Send) -> PyResult<T> {
    match py.detach(|| catch_unwind(AssertUnwindSafe(|| f(&mut Poll::new())))) {
        Ok(out) => out,
        Err(panic) => Err(panic_message(panic)),
    }
}

/// Stop every interruptible engine call running now (in any thread), soon: each raises
/// KeyboardInterrupt. Calls started afterwards are not affected.
#[pyfunction]
fn interrupt() {
    INTERRUPTS.fetch_add(1, Ordering::SeqCst);
}

/// How many times [`interrupt`] was called: a planner extension built outside swarmscout
/// (which has an engine of its own) polls it to stop with swarmscout's calls.
#[pyfunction]
fn interrupts() -> u64 {
    INTERRUPTS.load(Ordering::SeqCst)
}

// The engine's arrays cross to Python as numpy arrays of their own type (float64, int64 or
// bool), shaped where they are tables: the Python package decodes no bytes.

fn f64_array<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

fn i64_array<'py>(py: Python<'py>, v: impl IntoIterator<Item = i64>) -> Bound<'py, PyArray1<i64>> {
    PyArray1::from_iter(py, v)
}

fn bool_array<'py>(py: Python<'py>, v: &[bool]) -> Bound<'py, PyArray1<bool>> {
    PyArray1::from_slice(py, v)
}

/// `v` as a table of `width` columns (a recording's frames by drone, the links' pairs).
fn table<'py, T: numpy::Element + Copy>(py: Python<'py>, v: &[T], width: usize) -> PyResult<Bound<'py, PyAny>> {
    let rows = v.len() / width.max(1);
    Ok(PyArray1::from_slice(py, v).reshape([rows, width])?.into_any())
}

/// The records as column name -> numpy array (int64, float64 or bool), in the order and with
/// the types of the core's `COLUMNS`.
fn records_dict<'py>(py: Python<'py>, recs: &[RunRecord]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (col, values) in columns(recs) {
        match values {
            Values::Int(v) => d.set_item(col.name, PyArray1::from_vec(py, v))?,
            Values::Float(v) => d.set_item(col.name, PyArray1::from_vec(py, v))?,
            Values::Bool(v) => d.set_item(col.name, PyArray1::from_vec(py, v))?,
        }
    }
    Ok(d)
}

/// The state of mission `m` now, as `Mission.observe` and `VecMissions.snapshot` give it:
/// positions, headings, speeds, who knows, who is active, hop counts to the BS (-1: none),
/// the links (pairs, one row each) as numpy arrays, and the target and time as numbers.
fn observation<'py, P: Planner>(py: Python<'py>, m: &mut Mission<P>) -> PyResult<Bound<'py, PyDict>> {
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    m.positions(&mut xs, &mut ys);
    let hops = m.hops_to_bs();
    let links = m.links();
    let s = m.swarm();
    let d = PyDict::new(py);
    d.set_item("x", f64_array(py, &xs))?;
    d.set_item("y", f64_array(py, &ys))?;
    d.set_item("heading", f64_array(py, &s.heading))?;
    d.set_item("speed", f64_array(py, &s.speed))?;
    d.set_item("knows", bool_array(py, m.knows()))?;
    d.set_item("active", bool_array(py, m.active()))?;
    d.set_item("hops", i64_array(py, hops.into_iter().map(i64::from)))?;
    let pairs: Vec<i64> = links
        .into_iter()
        .flat_map(|(i, j)| [i64::from(i), i64::from(j)])
        .collect();
    d.set_item("links", table(py, &pairs, 2)?)?;
    let t = m.target();
    let (tx, ty) = t.at(m.time(), m.config().world.area_side);
    d.set_item("target", (tx, ty))?;
    d.set_item("target_start", t.start)?;
    d.set_item("time", m.time())?;
    d.set_item("detected", m.detected())?;
    d.set_item("notified", m.notified())?;
    Ok(d)
}

/// The record's columns: `[(name, kind, description)]` with kind `int`, `optional_int`
/// (-1 where missing), `float` or `bool`.
#[pyfunction]
fn record_columns() -> Vec<(&'static str, &'static str, &'static str)> {
    COLUMNS
        .iter()
        .map(|c| {
            let kind = match c.kind {
                ColumnType::Int => "int",
                ColumnType::OptionalInt => "optional_int",
                ColumnType::Float => "float",
                ColumnType::Bool => "bool",
            };
            (c.name, kind, c.doc)
        })
        .collect()
}

/// The engine's default scenario (the paper's), as a dict of its groups: the one source of
/// every default.
#[pyfunction]
fn default_config(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    pythonize::pythonize(py, &Config::default()).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// Simulate runs `first_run .. first_run + runs` of the scenario `config` (the dict of
/// `engine.engine_config`). Returns column name -> numpy array.
#[pyfunction]
#[pyo3(signature = (config, seed, first_run, runs, threads=0, target_duration=None))]
fn simulate<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyAny>,
    seed: u64,
    first_run: u64,
    runs: u64,
    threads: usize,
    target_duration: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = parse(config)?;
    request(py, &cfg, first_run, runs, target_duration)?;
    let recs = enter_interruptible(py, move |stop| {
        run_batch_until(&cfg, seed, first_run, runs, threads, target_duration, stop)
    })?;
    records_dict(py, &recs)
}

/// Record one run: frames (positions, headings, who knows) at t = 0 and every increment end,
/// as (frames, drones) arrays.
#[pyfunction]
#[pyo3(signature = (config, seed, run, target_duration=None, until_end=true))]
fn record<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyAny>,
    seed: u64,
    run: u64,
    target_duration: Option<f64>,
    until_end: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = parse(config)?;
    request(py, &cfg, run, 1, target_duration)?;
    let n = cfg.team.drones;
    let (rec, frames) = enter_interruptible(py, move |stop| {
        record_run_until(&cfg, seed, run, target_duration, until_end, stop)
    })?;
    let d = records_dict(py, &[rec])?;
    frames_into(py, &d, &frames, n)?;
    Ok(d)
}

/// The frames of a recording of `n` drones into `d`: `times`, `decided` one per frame, and
/// `x`, `y`, `heading`, `knows` as (frames, drones) arrays.
fn frames_into(py: Python<'_>, d: &Bound<'_, PyDict>, frames: &Frames, n: usize) -> PyResult<()> {
    d.set_item("times", f64_array(py, &frames.times))?;
    d.set_item("x", table(py, &frames.x, n)?)?;
    d.set_item("y", table(py, &frames.y, n)?)?;
    d.set_item("heading", table(py, &frames.heading, n)?)?;
    d.set_item("knows", table(py, &frames.knows, n)?)?;
    d.set_item("decided", bool_array(py, &frames.decided))?;
    Ok(())
}

/// The mission a [`PyMission`] steps: with the scenario's built-in planner, or with the
/// headings of every decision set from outside the engine (a planner written in Python, whose
/// engine side draws nothing from the engine's stream, as in `simulate_py` and the lockstep).
// one per Python Mission object, held for its life: the size of the larger variant is harmless
#[allow(clippy::large_enum_variant)]
enum Held {
    Own(Mission),
    Outside(Mission<Outside>),
}

/// `$e` with `$m` bound to the held mission, whichever its planner.
macro_rules! held {
    ($h:expr, $m:ident => $e:expr) => {
        match $h {
            Held::Own($m) => $e,
            Held::Outside($m) => $e,
        }
    };
}

/// One mission, stepped from Python (`swarmscout.Mission` wraps it), its frames kept when it
/// records (`swarmscout.record` with a Python planner).
#[pyclass(name = "Mission", module = "swarmscout._core")]
struct PyMission {
    m: Held,
    frames: Option<Frames>,
}

/// One increment of `m`, its frame pushed onto `frames` (when recording).
fn increment<P: Planner>(m: &mut Mission<P>, frames: &mut Option<Frames>) -> bool {
    let stepped = m.step_increment();
    if stepped {
        if let Some(f) = frames.as_mut() {
            f.push(m, m.decided_last());
        }
    }
    stepped
}

/// Up to `k` increments of `m` (`periods`: decision periods; frames kept), looking for a stop
/// every [`POLL_INCREMENTS`] increments; how many were done.
fn steps_polling<P: Planner>(
    m: &mut Mission<P>,
    frames: &mut Option<Frames>,
    k: u64,
    periods: bool,
    poll: &mut Poll,
) -> PyResult<u64> {
    let mut done = 0;
    while done < k {
        if periods || done.is_multiple_of(POLL_INCREMENTS) {
            poll.check()?;
        }
        if !periods {
            if !increment(m, frames) {
                break;
            }
        } else if frames.is_none() && m.decision_increments() <= POLL_INCREMENTS {
            if !m.step_decision() {
                break;
            }
        } else {
            // a long period, or frames to keep: its increments one by one, with looks for a stop
            if !increment(m, frames) {
                break;
            }
            let mut i: u64 = 1;
            while !m.at_decision() && increment(m, frames) {
                i += 1;
                if i.is_multiple_of(POLL_INCREMENTS) {
                    poll.check()?;
                }
            }
        }
        done += 1;
    }
    Ok(done)
}

#[pymethods]
impl PyMission {
    /// `outside`: None for the scenario's built-in planner; otherwise the headings come from
    /// outside at every decision ([`set_headings`](Self::set_headings)), and the value says
    /// whether that planner reacts to detection. `frames`: keep every increment's frame.
    #[new]
    #[pyo3(signature = (config, seed, run, target=0, target_duration=None, until_end=false, outside=None, frames=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        config: &Bound<'_, PyAny>,
        seed: u64,
        run: u64,
        target: u32,
        target_duration: Option<f64>,
        until_end: bool,
        outside: Option<bool>,
        frames: bool,
    ) -> PyResult<Self> {
        let py = config.py();
        let cfg = Arc::new(parse(config)?);
        let opts = Options {
            every_increment: frames,
            until_end,
        };
        let m = match outside {
            None => {
                request(py, &cfg, run, 1, target_duration)?;
                Held::Own(
                    Mission::new(cfg.clone(), seed, run, target, target_duration, opts)
                        .map_err(PyValueError::new_err)?,
                )
            }
            Some(reacts) => {
                check_request_with(&cfg, false, reacts, run, 1, target_duration)
                    .map_err(|e| schema::config_error(py, e))?;
                if target >= cfg.target.targets {
                    return Err(PyValueError::new_err(format!(
                        "target: `{target}` is not a target of this scenario (it has {}; the first is 0)",
                        cfg.target.targets
                    )));
                }
                let planner = Outside {
                    reacts,
                    launch: Swarm::default(),
                };
                Held::Outside(Mission::start(
                    cfg.clone(),
                    planner,
                    seed,
                    run,
                    target,
                    target_duration,
                    opts,
                ))
            }
        };
        let frames = if frames {
            let mut f = Frames::reserve(&cfg).map_err(PyValueError::new_err)?;
            held!(&m, m => f.push(m, false));
            Some(f)
        } else {
            None
        };
        Ok(PyMission { m, frames })
    }

    /// Advance up to `k` increments; returns how many were done. Ctrl-C and `interrupt()`
    /// stop it within a fraction of a second (KeyboardInterrupt, the mission left mid-way).
    fn step_increments(&mut self, py: Python<'_>, k: u64) -> PyResult<u64> {
        let frames = &mut self.frames;
        held!(&mut self.m, m => enter_polling(py, move |poll| steps_polling(m, frames, k, false, poll)))
    }

    /// Advance up to `k` decision periods; returns how many were done. Stops as
    /// [`step_increments`](Self::step_increments) does.
    fn step_decisions(&mut self, py: Python<'_>, k: u64) -> PyResult<u64> {
        let frames = &mut self.frames;
        held!(&mut self.m, m => enter_polling(py, move |poll| steps_polling(m, frames, k, true, poll)))
    }

    /// Run to the end (Ctrl-C stops it, leaving the mission mid-way).
    fn run(&mut self, py: Python<'_>) -> PyResult<()> {
        if self.frames.is_some() {
            return self.step_decisions(py, u64::MAX).map(|_| ());
        }
        held!(&mut self.m, m => enter_interruptible(py, move |stop| Ok(m.run_until(stop).map(|_| ()))))
    }

    #[getter]
    fn done(&self) -> bool {
        held!(&self.m, m => m.is_done())
    }

    #[getter]
    fn time(&self) -> f64 {
        held!(&self.m, m => m.time())
    }

    #[getter]
    fn at_decision(&self) -> bool {
        held!(&self.m, m => m.at_decision())
    }

    /// The state now (see `observation`).
    fn observe<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        held!(&mut self.m, m => observation(py, m))
    }

    /// The headings (rad, every drone) the planner sets at the decision that starts now.
    fn planned_headings<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let h = held!(&mut self.m, m => m.planned_headings().map(|h| f64_array(py, h)));
        h.map_err(PyValueError::new_err)
    }

    /// Which drones decide at the decision that starts now.
    fn due<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let d = held!(&mut self.m, m => m.due().map(|d| bool_array(py, d)));
        d.map_err(PyValueError::new_err)
    }

    /// What a planner deciding outside sees at the decision that starts now: `(t, x, y,
    /// heading, speed, due, knows, active)`, or None when no drone is due (the planner is not
    /// asked then).
    #[allow(clippy::type_complexity)]
    fn decision<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyTuple>>> {
        held!(&mut self.m, m => {
            let due = m.due().map_err(PyValueError::new_err)?;
            if !due.iter().any(|&d| d) {
                return Ok(None);
            }
            let due = bool_array(py, due).into_any();
            let s = m.swarm();
            let items = [
                m.time().into_pyobject(py)?.into_any(),
                f64_array(py, &s.x).into_any(),
                f64_array(py, &s.y).into_any(),
                f64_array(py, &s.heading).into_any(),
                f64_array(py, &s.speed).into_any(),
                due,
                bool_array(py, m.knows()).into_any(),
                bool_array(py, m.active()).into_any(),
            ];
            PyTuple::new(py, items).map(Some)
        })
    }

    /// The swarm as launched, before any drone waiting to join is parked: `(x, y, heading,
    /// speed)` (a mission whose headings come from outside).
    fn launch<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let Held::Outside(m) = &self.m else {
            return Err(PyValueError::new_err(
                "this mission steps its built-in planner: it has no outside planner to start",
            ));
        };
        let l = &m.planner().launch;
        PyTuple::new(
            py,
            [
                f64_array(py, &l.x),
                f64_array(py, &l.y),
                f64_array(py, &l.heading),
                f64_array(py, &l.speed),
            ],
        )
    }

    /// The decision that starts now uses these headings for its due drones.
    fn set_headings(&mut self, headings: Vec<f64>) -> PyResult<()> {
        held!(&mut self.m, m => m.set_headings(&headings)).map_err(PyValueError::new_err)
    }

    /// The run's record so far, as `simulate` returns it.
    fn record<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        records_dict(py, &[held!(&self.m, m => m.record())])
    }

    /// The record and the frames kept so far, as `record` returns them (a mission made with
    /// `frames=True`).
    fn recording<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let Some(frames) = &self.frames else {
            return Err(PyValueError::new_err("this mission keeps no frames (frames=False)"));
        };
        let n = held!(&self.m, m => m.config().team.drones);
        let d = self.record(py)?;
        frames_into(py, &d, frames, n)?;
        Ok(d)
    }

    /// Views from outside from now on (protocol network, before the first step).
    fn use_external_views(&mut self) -> PyResult<()> {
        held!(&mut self.m, m => m.use_external_views()).map_err(PyValueError::new_err)
    }

    /// Every drone's view now: `(tables, next_hop, hops)`, each table a list of rows
    /// `(id, x, y, heading, speed, t, knows)`.
    #[allow(clippy::type_complexity)]
    fn views(&mut self) -> PyResult<(Vec<Vec<HeardRow>>, Vec<i64>, Vec<i64>)> {
        held!(&mut self.m, m => {
            let v = m.views().map_err(PyValueError::new_err)?;
            let tables = v
                .heard
                .iter()
                .map(|t| {
                    t.iter()
                        .map(|h| (h.id, h.x, h.y, h.heading, h.speed, h.t, h.knows))
                        .collect()
                })
                .collect();
            Ok((tables, v.next_hop.clone(), v.hops.clone()))
        })
    }

    /// The views the next decision reads (external views).
    fn set_views(&mut self, tables: Vec<Vec<HeardRow>>, next_hop: Vec<i64>, hops: Vec<i64>) -> PyResult<()> {
        let heard = tables
            .into_iter()
            .map(|t| {
                t.into_iter()
                    .map(|(id, x, y, heading, speed, t, knows)| Heard::new(id, (x, y), heading, speed, t, knows))
                    .collect()
            })
            .collect();
        let views = Views { heard, next_hop, hops };
        held!(&mut self.m, m => m.set_views(views)).map_err(PyValueError::new_err)
    }

    /// These drones know of the target from now on (external views).
    fn learn(&mut self, knows: Vec<bool>) -> PyResult<()> {
        held!(&mut self.m, m => m.learn(&knows)).map_err(PyValueError::new_err)
    }

    /// The BS received the notification at `t` after `hops` hops (external views).
    fn deliver_notification(&mut self, t: f64, hops: i64) -> PyResult<()> {
        held!(&mut self.m, m => m.deliver_notification(t, hops)).map_err(PyValueError::new_err)
    }

    /// Mission time of the next decision instant (s).
    fn next_decision_time(&self) -> f64 {
        held!(&self.m, m => m.next_decision_time())
    }
}

/// One row of a neighbour table: `(id, x, y, heading, speed, t, knows)`.
type HeardRow = (u32, f64, f64, f64, f64, f64, bool);

/// A planner written in Python: the core `Planner` trait, calling back into the adapter
/// object of `swarmscout.planners` (`begin(run, x, y, heading, speed)` at each run's start,
/// `decide(t, x, y, heading, speed, due, knows) -> bytes` at each decision; the arrays go as
/// numpy arrays, the headings come back as little-endian float64 bytes). Runs hold the GIL
/// throughout (they run one after the other on the calling thread), so `Python::attach` only
/// re-enters it. The first Python error is kept, the rest of that run goes on without calling
/// Python, and the error is raised afterwards.
struct PyPlanner {
    adapter: Py<PyAny>,
    reacts: bool,
    run: u64,
    error: Option<PyErr>,
    /// Set with `error`: the run stops soon instead of going on without Python (Ctrl-C
    /// inside the planner's code, say).
    stop: Arc<AtomicBool>,
    /// [`INTERRUPTS`] when the runs started: `interrupt()` from another thread stops them.
    epoch: u64,
}

impl PyPlanner {
    fn fail(&mut self, e: PyErr) {
        self.error = Some(e);
        self.stop.store(true, Ordering::Relaxed);
    }

    /// Ctrl-C or `interrupt()` since the runs started (looked for at every call into Python,
    /// so that a long run stops at its next decision).
    fn interrupted(&self, py: Python<'_>) -> PyResult<()> {
        stop_requested(py, self.epoch)
    }
}

impl Planner for PyPlanner {
    fn reacts_to_detection(&self) -> bool {
        self.reacts
    }

    fn init(&mut self, _cfg: &Config, s: &mut Swarm, _rng: &mut swarmscout_core::rng::Rng) {
        if self.error.is_some() {
            return;
        }
        let run = self.run;
        let res = Python::attach(|py| -> PyResult<()> {
            self.interrupted(py)?;
            self.adapter.bind(py).call_method1(
                "begin",
                (
                    run,
                    f64_array(py, &s.x),
                    f64_array(py, &s.y),
                    f64_array(py, &s.heading),
                    f64_array(py, &s.speed),
                ),
            )?;
            Ok(())
        });
        if let Err(e) = res {
            self.fail(e);
        }
    }

    fn decide(
        &mut self,
        view: &swarmscout_core::planners::View,
        headings: &mut [f64],
        _rng: &mut swarmscout_core::rng::Rng,
    ) {
        if self.error.is_some() {
            return;
        }
        let s = view.swarm;
        let n = s.len();
        let res = Python::attach(|py| -> PyResult<Vec<u8>> {
            self.interrupted(py)?;
            let out = self.adapter.bind(py).call_method1(
                "decide",
                (
                    view.t,
                    f64_array(py, &s.x),
                    f64_array(py, &s.y),
                    f64_array(py, &s.heading),
                    f64_array(py, &s.speed),
                    bool_array(py, view.due),
                    bool_array(py, view.knows),
                ),
            )?;
            out.extract::<Vec<u8>>()
        });
        let bytes = match res {
            Ok(b) => b,
            Err(e) => {
                self.fail(e);
                return;
            }
        };
        if bytes.len() != 8 * n {
            self.fail(PyValueError::new_err(format!(
                "the Python planner returned {} bytes of headings for {n} drones (want {})",
                bytes.len(),
                8 * n
            )));
            return;
        }
        for (i, chunk) in bytes.chunks_exact(8).enumerate() {
            let mut b = [0u8; 8];
            b.copy_from_slice(chunk);
            let h = f64::from_le_bytes(b);
            if view.due[i] {
                if !h.is_finite() {
                    self.fail(PyValueError::new_err(format!(
                        "the Python planner returned heading `{h}` for drone {i} at t = {} s (headings must be finite)",
                        view.t
                    )));
                    return;
                }
                headings[i] = h;
            }
        }
    }
}

/// Simulate runs `first_run .. first_run + runs` of `config` with a planner written in
/// Python (`planner`: the adapter of `swarmscout.planners`), one after the other on the calling
/// thread, holding the GIL. The engine's own random stream is the same as for built-in
/// planners; the `planner` field of the configuration is not used. Returns what `simulate` does.
#[pyfunction]
#[pyo3(signature = (config, planner, seed, first_run, runs, target_duration=None))]
fn simulate_py<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyAny>,
    planner: Bound<'py, PyAny>,
    seed: u64,
    first_run: u64,
    runs: u64,
    target_duration: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = parse(config)?;
    let reacts = planner.getattr("reacts_to_detection")?.is_truthy()?;
    let stop = Arc::new(AtomicBool::new(false));
    let mut p = PyPlanner {
        adapter: planner.unbind(),
        reacts,
        run: first_run,
        error: None,
        stop: stop.clone(),
        epoch: INTERRUPTS.load(Ordering::SeqCst),
    };
    let out = catch_unwind(AssertUnwindSafe(|| {
        run_sequential_until(
            &cfg,
            &mut p,
            seed,
            first_run,
            runs,
            target_duration,
            |p, run| p.run = run,
            |p| match p.error.take() {
                Some(e) => Err(e),
                // let Ctrl-C and interrupt() through between runs
                None => p.interrupted(py),
            },
            &stop,
        )
    }));
    match out {
        Ok(Ok(recs)) => records_dict(py, &recs),
        Ok(Err(Stopped::Invalid(msg))) => Err(PyValueError::new_err(msg)),
        Ok(Err(Stopped::By(e))) => Err(e),
        Err(panic) => Err(panic_message(panic)),
    }
}

/// Hop counts to the BS over the disc graph (-1: no route); exposed for tests.
#[pyfunction]
fn hops_to_bs(xs: Vec<f64>, ys: Vec<f64>, bs: (f64, f64), comm_range: f64, bs_range: f64) -> PyResult<Vec<i32>> {
    if xs.len() != ys.len() {
        return Err(PyValueError::new_err("xs and ys differ in length"));
    }
    let mut net = swarmscout_core::network::Network::default();
    let links = swarmscout_core::radio::Disc {
        bs,
        comm_range,
        bs_range,
    };
    Ok(net.hops_to_bs(&xs, &ys, &links).to_vec())
}

/// First parameter s in [s_min, 1] at which a + s d is within r of c (None: never).
#[pyfunction]
fn first_hit(a: (f64, f64), d: (f64, f64), c: (f64, f64), r: f64, s_min: f64) -> Option<f64> {
    swarmscout_core::geometry::first_hit(a.0, a.1, d.0, d.1, c.0, c.1, r, s_min)
}

/// Link expiration time for relative position dp and relative velocity dv.
#[pyfunction]
fn contact_time(dp: (f64, f64), dv: (f64, f64), range: f64) -> f64 {
    swarmscout_core::geometry::contact_time(dp.0, dp.1, dv.0, dv.1, range)
}

/// The angle of (x, y) as the engine computes it (the pure-Rust libm, the same bits on every
/// machine): a Python planner that must match a built-in one bit for bit uses this.
#[pyfunction]
fn atan2(y: f64, x: f64) -> f64 {
    swarmscout_core::math::atan2(y, x)
}

/// Panics inside the engine on purpose, to test that a panic becomes a Python exception.
#[pyfunction]
fn _panic_for_tests(py: Python<'_>) -> PyResult<()> {
    enter(py, || -> Result<(), String> { panic!("deliberate test panic") })
}

/// What the engine knows of a built-in planner: `{"reacts_to_detection": bool, "static": bool}`.
#[pyfunction]
fn planner_info<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyDict>> {
    let p = PlannerKind::from_name(name).map_err(PyValueError::new_err)?.build();
    let d = PyDict::new(py);
    d.set_item("reacts_to_detection", p.reacts_to_detection())?;
    d.set_item("static", p.is_static())?;
    Ok(d)
}

/// Names of the planners built into the engine.
#[pyfunction]
fn planners() -> Vec<&'static str> {
    PlannerKind::NAMES.to_vec()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(record, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_py, m)?)?;
    m.add_function(wrap_pyfunction!(lockstep::simulate_batch_py, m)?)?;
    m.add_function(wrap_pyfunction!(record_columns, m)?)?;
    m.add_function(wrap_pyfunction!(default_config, m)?)?;
    m.add_function(wrap_pyfunction!(planner_info, m)?)?;
    m.add_function(wrap_pyfunction!(planners, m)?)?;
    m.add_function(wrap_pyfunction!(schema::schema, m)?)?;
    m.add_function(wrap_pyfunction!(schema::check_config, m)?)?;
    m.add_function(wrap_pyfunction!(schema::check_request, m)?)?;
    m.add_function(wrap_pyfunction!(interrupt, m)?)?;
    m.add_function(wrap_pyfunction!(interrupts, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    m.add_function(wrap_pyfunction!(hops_to_bs, m)?)?;
    m.add_function(wrap_pyfunction!(first_hit, m)?)?;
    m.add_function(wrap_pyfunction!(contact_time, m)?)?;
    m.add_function(wrap_pyfunction!(atan2, m)?)?;
    m.add_class::<PyMission>()?;
    m.add_class::<vector::PyVecMissions>()?;
    m.add_function(wrap_pyfunction!(vector::observation_features, m)?)?;
    m.add_function(wrap_pyfunction!(vector::default_rewards, m)?)?;
    m.add_function(wrap_pyfunction!(vector::vec_missions_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(vector::state_versions, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
