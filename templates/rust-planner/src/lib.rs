//! The Python extension `swarmscout_wander`: the planner of `planner.rs`, run by the engine of
//! swarmscout-core compiled into this extension, in parallel at engine speed. swarmscout finds
//! it through the entry point `wander` (group `swarmscout.planners`, pyproject.toml) and calls
//! `Wander().simulate_runs(...)` for every run of a scenario whose `planner` is `wander`.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use numpy::PyArray1;
use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use swarmscout_core::planners::Planner;
use swarmscout_core::record::{columns, Values};
use swarmscout_core::{run_batch_with, Config};

mod planner;
pub use planner::Wander;

/// The planner as swarmscout sees it.
#[pyclass(name = "Wander", module = "swarmscout_wander")]
struct PyWander;

#[pymethods]
impl PyWander {
    #[new]
    fn new() -> Self {
        PyWander
    }

    /// Whether the planner reacts to detection (what the scenario's checks read).
    #[getter]
    fn reacts_to_detection(&self) -> bool {
        Wander.reacts_to_detection()
    }

    /// Runs `first_run .. first_run + runs` of the scenario `config` (the engine's
    /// configuration as JSON) on `threads` threads (0: all cores): the records by column.
    #[pyo3(signature = (config, seed, first_run, runs, threads=0, target_duration=None))]
    fn simulate_runs<'py>(
        &self,
        py: Python<'py>,
        config: &str,
        seed: u64,
        first_run: u64,
        runs: u64,
        threads: usize,
        target_duration: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let cfg: Config = serde_json::from_str(config).map_err(|e| PyValueError::new_err(e.to_string()))?;
        // the runs go on a thread of their own without the GIL; this one looks every 20 ms for
        // Ctrl-C and for swarmscout.engine.interrupt(), and stops the runs on either
        let epoch = interrupts(py);
        let stop = AtomicBool::new(false);
        let (out, signal) = py.detach(|| {
            std::thread::scope(|scope| {
                let runs = scope
                    .spawn(|| run_batch_with(&cfg, || Wander, seed, first_run, runs, threads, target_duration, &stop));
                let mut signal: Option<PyErr> = None;
                while !runs.is_finished() {
                    std::thread::sleep(Duration::from_millis(20));
                    if signal.is_none() {
                        signal = Python::attach(|py| match py.check_signals() {
                            Err(e) => Some(e),
                            Ok(()) if interrupts(py) != epoch => Some(PyKeyboardInterrupt::new_err("interrupted")),
                            Ok(()) => None,
                        });
                        if signal.is_some() {
                            stop.store(true, Ordering::SeqCst);
                        }
                    }
                }
                (runs.join(), signal)
            })
        });
        if let Some(e) = signal {
            return Err(e);
        }
        let recs = out
            .map_err(|_| PyValueError::new_err("the planner panicked"))?
            .map_err(PyValueError::new_err)?
            .ok_or_else(|| PyKeyboardInterrupt::new_err("interrupted"))?;
        let d = PyDict::new(py);
        for (col, values) in columns(&recs) {
            match values {
                Values::Int(v) => d.set_item(col.name, PyArray1::from_vec(py, v))?,
                Values::Float(v) => d.set_item(col.name, PyArray1::from_vec(py, v))?,
                Values::Bool(v) => d.set_item(col.name, PyArray1::from_vec(py, v))?,
            }
        }
        Ok(d)
    }
}

/// How many times `swarmscout.engine.interrupt()` was called (0 if swarmscout is not there).
fn interrupts(py: Python<'_>) -> u64 {
    py.import("swarmscout.engine")
        .and_then(|m| m.getattr("interrupts")?.call0()?.extract())
        .unwrap_or(0)
}

#[pymodule]
fn swarmscout_wander(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyWander>()?;
    Ok(())
}
