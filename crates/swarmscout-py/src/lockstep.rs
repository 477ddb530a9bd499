//! `_core.simulate_batch_py`: a batched planner written in Python, called once per decision
//! instant for every mission of the batch that has a drone due (the engine side is
//! `swarmscout_core::lockstep`). The missions' state crosses as (K, N) numpy arrays, the
//! headings come back as one (K, N) float64 array.

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

use swarmscout_core::lockstep::{Decisions, Lockstep};
use swarmscout_core::RunRecord;

use crate::schema::config_error;
use crate::{panic_message, parse, records_dict, stop_requested, INTERRUPTS};

/// The arguments of the adapter's `begin` and `decide`: `(slot, t, run, target, x, y,
/// heading, speed, due, knows, active)`, the per-mission values as (K,) arrays, the others (K, N).
fn batch_args<'py>(py: Python<'py>, d: &Decisions, n: usize, base: usize) -> PyResult<Bound<'py, PyTuple>> {
    let k = d.len();
    let grid_f = |v: &[f64]| PyArray1::from_slice(py, v).reshape([k, n]);
    let grid_b = |v: &[bool]| PyArray1::from_slice(py, v).reshape([k, n]);
    PyTuple::new(
        py,
        [
            PyArray1::from_iter(py, d.slot.iter().map(|&s| (base + s) as u64)).into_any(),
            PyArray1::from_slice(py, &d.t).into_any(),
            PyArray1::from_slice(py, &d.run).into_any(),
            PyArray1::from_slice(py, &d.target).into_any(),
            grid_f(&d.x)?.into_any(),
            grid_f(&d.y)?.into_any(),
            grid_f(&d.heading)?.into_any(),
            grid_f(&d.speed)?.into_any(),
            grid_b(&d.due)?.into_any(),
            grid_b(&d.knows)?.into_any(),
            grid_b(&d.active)?.into_any(),
        ],
    )
}

/// One group of missions in lockstep, its slots numbered from `base` for the planner.
struct Group {
    ls: Lockstep,
    base: usize,
}

/// One round: the adapter's `begin` for the missions just started (when it has one), then its
/// `decide` for the pending missions, whose headings are set.
fn round(py: Python<'_>, g: &mut Group, adapter: &Bound<'_, PyAny>, begin: bool, d: &mut Decisions) -> PyResult<()> {
    let (ls, base) = (&mut g.ls, g.base);
    if ls.is_finished() {
        return Ok(());
    }
    let n = ls.drones();
    if begin && ls.started() > 0 {
        ls.fill_started(d);
        adapter.call_method1("begin", batch_args(py, d, n, base)?)?;
    }
    if ls.pending() == 0 {
        return Ok(());
    }
    ls.fill(d);
    let out = adapter.call_method1("decide", batch_args(py, d, n, base)?)?;
    let h: PyReadonlyArray2<'_, f64> = out.extract()?;
    if h.shape() != [d.len(), n] {
        return Err(PyValueError::new_err(format!(
            "the batch planner's headings have shape {:?}; ({}, {n}) are needed",
            h.shape(),
            d.len()
        )));
    }
    let slice = h.as_slice().map_err(|e| PyValueError::new_err(e.to_string()))?;
    ls.set_headings(slice).map_err(PyValueError::new_err)
}

/// The engine's side of one batched run: `groups` lockstep groups over contiguous ranges of the
/// runs, each stepped by its own thread (the planner's calls hold the GIL, the stepping does not,
/// and numpy releases it in its loops: two groups use two cores).
struct Groups {
    groups: Vec<Group>,
}

impl Groups {
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        cfg: &swarmscout_core::Config,
        seed: u64,
        first_run: u64,
        runs: u64,
        target_duration: Option<f64>,
        reacts: bool,
        batch: usize,
        threads: usize,
    ) -> PyResult<Self> {
        let threads = match threads {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            t => t,
        };
        let count = (threads as u64).clamp(1, runs.max(1));
        let mut groups = Vec::new();
        let mut start = first_run;
        for g in 0..count {
            // contiguous ranges, the first ones one run longer: records in run order by concatenation
            let len = runs / count + u64::from(g < runs % count);
            let ls = Lockstep::new(cfg, seed, start, len, target_duration, reacts, batch, 1)
                .map_err(|e| config_error(py, e))?;
            groups.push(Group {
                ls,
                base: g as usize * batch,
            });
            start += len;
        }
        Ok(Groups { groups })
    }

    /// Every group to its end: the first on this thread, which also looks for Ctrl-C and
    /// [`interrupt`](crate::interrupt) after each of its rounds, the others each on a thread of
    /// its own. A failure (the planner's error, Ctrl-C, `interrupt()`) stops every group after
    /// its current round; the first one is raised.
    fn run(self, py: Python<'_>, adapter: &Bound<'_, PyAny>, begin: bool) -> PyResult<Vec<RunRecord>> {
        let epoch = INTERRUPTS.load(Ordering::SeqCst);
        let stop = AtomicBool::new(false);
        let failure: Mutex<Option<PyErr>> = Mutex::new(None);
        let fail = |e: PyErr| {
            stop.store(true, Ordering::SeqCst);
            failure.lock().expect("the failure slot").get_or_insert(e);
        };
        // one group to its end (or to a stop), the GIL let go while it steps
        let drive = |py: Python<'_>, g: &mut Group, adapter: &Bound<'_, PyAny>, poll: bool| {
            let mut d = Decisions::default();
            while !g.ls.is_finished() && !stop.load(Ordering::SeqCst) {
                if let Err(e) = round(py, g, adapter, begin, &mut d) {
                    return fail(e);
                }
                let ls = &mut g.ls;
                if let Err(p) = py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| ls.advance()))) {
                    return fail(panic_message(p));
                }
                if poll {
                    watch(py, epoch, &fail);
                }
            }
        };
        let mut groups = self.groups;
        let mut first = groups.remove(0);
        let shared = adapter.clone().unbind();
        let others: Vec<_> = std::thread::scope(|scope| {
            let handles: Vec<_> = groups
                .into_iter()
                .map(|mut g| {
                    let (shared, drive) = (&shared, &drive);
                    // the thread holds its Python thread state throughout (attaching afresh at
                    // every round would create and destroy one each time)
                    scope.spawn(move || {
                        Python::attach(|py| drive(py, &mut g, shared.bind(py), false));
                        g
                    })
                })
                .collect();
            drive(py, &mut first, adapter, true);
            // the others may need the GIL to end: wait for them without it, still watching
            while !handles.iter().all(|h| h.is_finished()) {
                py.detach(|| std::thread::sleep(POLL_OTHERS));
                watch(py, epoch, &fail);
            }
            handles.into_iter().map(|h| h.join()).collect()
        });
        if let Some(e) = failure.lock().expect("the failure slot").take() {
            return Err(e);
        }
        let mut recs = first.ls.into_records().map_err(PyValueError::new_err)?;
        for g in others {
            let g = g.map_err(panic_message)?;
            recs.extend(g.ls.into_records().map_err(PyValueError::new_err)?);
        }
        Ok(recs)
    }
}

/// How often this thread looks for Ctrl-C while it waits for the other groups.
const POLL_OTHERS: std::time::Duration = std::time::Duration::from_millis(20);

/// Ctrl-C (the signal's exception) or an [`interrupt`](crate::interrupt) since `epoch`, as a failure.
fn watch(py: Python<'_>, epoch: u64, fail: &impl Fn(PyErr)) {
    if let Err(e) = stop_requested(py, epoch) {
        fail(e);
    }
}

/// Simulate runs `first_run .. first_run + runs` of `config` with a batched planner written in
/// Python (`planner`: the batch adapter of `swarmscout.planners`), `batch` missions at a time in
/// lockstep per thread: the runs are split into `threads` contiguous groups (0: one per core),
/// each stepped by its own thread (the first by this one), which calls the planner for its own
/// missions (slots numbered from `group * batch`). The calls hold the GIL; the stepping runs
/// without it. Ctrl-C and `interrupt()` stop the call after the current decision instant.
/// Returns what `simulate` does; the records are those of each mission run alone with the same
/// decisions, whatever `batch` and `threads`.
#[pyfunction]
#[pyo3(signature = (config, planner, seed, first_run, runs, target_duration=None, batch=64, threads=0))]
pub fn simulate_batch_py<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyAny>,
    planner: Bound<'py, PyAny>,
    seed: u64,
    first_run: u64,
    runs: u64,
    target_duration: Option<f64>,
    batch: usize,
    threads: usize,
) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
    let cfg = parse(config)?;
    let reacts = planner.getattr("reacts_to_detection")?.is_truthy()?;
    let begin = planner.getattr("has_init")?.is_truthy()?;
    let groups = Groups::new(py, &cfg, seed, first_run, runs, target_duration, reacts, batch, threads)?;
    let recs = groups.run(py, &planner, begin)?;
    records_dict(py, &recs)
}
