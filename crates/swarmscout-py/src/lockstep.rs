//! `_core.simulate_batch_py`: a batched planner written in Python, called once per decision
//! instant for every mission of the batch that has a drone due (the engine side is
//! `swarmscout_core::lockstep`). The missions' state crosses as (K, N) numpy arrays, the
//! headings come back as one (K, N) float64 array.

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use swarmscout_core::lockstep::{Decisions, Lockstep};

use crate::schema::config_error;
use crate::{panic_message, parse, records_dict};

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

/// Simulate runs `first_run .. first_run + runs` of `config` with a batched planner written in
/// Python (`planner`: the batch adapter of `swarmscout.planners`), `batch` missions at a time in
/// lockstep. The planner's calls hold the GIL; between them the engine steps the missions on
/// this thread without it (`threads` is accepted for the records' sake only: measured on two
/// shared cores, stepping a batch on a second thread or a pool while the planner decides for
/// another made the runs slower, not faster; the planner's numpy work dominates). Returns what
/// `simulate` does; the records are those of each mission run alone with the same decisions.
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
    let _ = threads;
    let cfg = parse(config)?;
    let reacts = planner.getattr("reacts_to_detection")?.is_truthy()?;
    let begin = planner.getattr("has_init")?.is_truthy()?;
    let ls = Lockstep::new(&cfg, seed, first_run, runs, target_duration, reacts, batch, 1)
        .map_err(|e| config_error(py, e))?;
    let mut g = Group { ls, base: 0 };
    let mut d = Decisions::default();
    while !g.ls.is_finished() {
        round(py, &mut g, &planner, begin, &mut d)?;
        let ls = &mut g.ls;
        py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| ls.advance())))
            .map_err(panic_message)?;
        // let Ctrl-C through between two decision instants
        py.check_signals()?;
    }
    let recs = g.ls.into_records().map_err(PyValueError::new_err)?;
    records_dict(py, &recs)
}
