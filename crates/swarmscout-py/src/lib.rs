//! PyO3 bindings of swarmscout-core: the `swarmscout._core` module. Conversions, error mapping
//! and GIL release only; the simulation lives in swarmscout-core.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use swarmscout_core::planners::{Planner, PlannerKind};
use swarmscout_core::swarm::Swarm;
use swarmscout_core::{run_batch, run_one, Config, NoObserver, Observer, RunRecord};

/// Run `f` without the GIL, turning a Rust panic into a Python RuntimeError.
fn enter<T: Send>(py: Python<'_>, f: impl FnOnce() -> Result<T, String> + Send) -> PyResult<T> {
    let out = py.detach(|| catch_unwind(AssertUnwindSafe(f)));
    match out {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(msg)) => Err(PyValueError::new_err(msg)),
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown".into());
            Err(PyRuntimeError::new_err(format!(
                "internal engine error (please report): {what}"
            )))
        }
    }
}

fn f64_bytes<'py>(py: Python<'py>, v: impl Iterator<Item = f64>) -> Bound<'py, PyBytes> {
    let buf: Vec<u8> = v.flat_map(|x| x.to_le_bytes()).collect();
    PyBytes::new(py, &buf)
}

fn i64_bytes<'py>(py: Python<'py>, v: impl Iterator<Item = i64>) -> Bound<'py, PyBytes> {
    let buf: Vec<u8> = v.flat_map(|x| x.to_le_bytes()).collect();
    PyBytes::new(py, &buf)
}

fn records_dict<'py>(py: Python<'py>, recs: &[RunRecord]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("run", i64_bytes(py, recs.iter().map(|r| r.run as i64)))?;
    d.set_item("t_start", f64_bytes(py, recs.iter().map(|r| r.t_start)))?;
    d.set_item("target_x", f64_bytes(py, recs.iter().map(|r| r.target_x)))?;
    d.set_item("target_y", f64_bytes(py, recs.iter().map(|r| r.target_y)))?;
    d.set_item("t_detect", f64_bytes(py, recs.iter().map(|r| r.t_detect)))?;
    d.set_item("detector", i64_bytes(py, recs.iter().map(|r| r.detector)))?;
    let imm: Vec<u8> = recs.iter().map(|r| r.immediate as u8).collect();
    d.set_item("immediate", PyBytes::new(py, &imm))?;
    d.set_item("t_notify", f64_bytes(py, recs.iter().map(|r| r.t_notify)))?;
    d.set_item("hops", i64_bytes(py, recs.iter().map(|r| r.hops)))?;
    d.set_item("target", i64_bytes(py, recs.iter().map(|r| r.target as i64)))?;
    d.set_item("t_false_notify", f64_bytes(py, recs.iter().map(|r| r.t_false_notify)))?;
    Ok(d)
}

/// Simulate runs `first_run .. first_run + runs` of the scenario `config_json` (the dict of
/// `Scenario.to_engine()`, as JSON). Returns column name -> little-endian bytes.
#[pyfunction]
#[pyo3(signature = (config_json, seed, first_run, runs, threads=0, target_duration=None))]
fn simulate<'py>(
    py: Python<'py>,
    config_json: &str,
    seed: u64,
    first_run: u64,
    runs: u64,
    threads: usize,
    target_duration: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let json = config_json.to_owned();
    let recs = enter(py, move || {
        let cfg = Config::from_json(&json)?;
        run_batch(&cfg, seed, first_run, runs, threads, target_duration)
    })?;
    records_dict(py, &recs)
}

/// Collects every frame of one run.
#[derive(Default)]
struct Recorder {
    times: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
    heading: Vec<f64>,
    knows: Vec<u8>,
    decided: Vec<u8>,
    full: bool,
}

impl Observer for Recorder {
    fn frame(&mut self, t: f64, s: &Swarm, knows: &[bool], decided: bool) {
        self.times.push(t);
        self.x.extend_from_slice(&s.x);
        self.y.extend_from_slice(&s.y);
        self.heading.extend_from_slice(&s.heading);
        self.knows.extend(knows.iter().map(|&k| k as u8));
        self.decided.push(decided as u8);
    }
    fn full_mission(&self) -> bool {
        self.full
    }
}

/// Record one run: frames (positions, headings, who knows) at t = 0 and every increment end.
#[pyfunction]
#[pyo3(signature = (config_json, seed, run, target_duration=None, full_mission=true))]
fn record<'py>(
    py: Python<'py>,
    config_json: &str,
    seed: u64,
    run: u64,
    target_duration: Option<f64>,
    full_mission: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let json = config_json.to_owned();
    let (rec, obs) = enter(py, move || {
        let cfg = Config::from_json(&json)?;
        let mut planner = PlannerKind::from_name(&cfg.planner)?.build();
        let mut obs = Recorder {
            full: full_mission,
            ..Recorder::default()
        };
        let rec = run_one(&cfg, &mut planner, seed, run, target_duration, &mut obs);
        Ok((rec, obs))
    })?;
    let d = records_dict(py, &[rec])?;
    d.set_item("times", f64_bytes(py, obs.times.into_iter()))?;
    d.set_item("x", f64_bytes(py, obs.x.into_iter()))?;
    d.set_item("y", f64_bytes(py, obs.y.into_iter()))?;
    d.set_item("heading", f64_bytes(py, obs.heading.into_iter()))?;
    d.set_item("knows", PyBytes::new(py, &obs.knows))?;
    d.set_item("decided", PyBytes::new(py, &obs.decided))?;
    Ok(d)
}

/// A planner written in Python: the core `Planner` trait, calling back into the adapter
/// object of `swarmscout.planners` (`begin(run, x, y, heading, speed)` at each run's start,
/// `decide(t, x, y, heading, speed, due, knows) -> bytes` at each decision; arrays travel as
/// little-endian bytes). Runs hold the GIL throughout (they run one after the other on the
/// calling thread), so `Python::attach` only re-enters it. The first Python error is kept,
/// the rest of that run goes on without calling Python, and the error is raised afterwards.
struct PyPlanner {
    adapter: Py<PyAny>,
    reacts: bool,
    run: u64,
    error: Option<PyErr>,
}

fn bool_bytes<'py>(py: Python<'py>, v: &[bool]) -> Bound<'py, PyBytes> {
    let buf: Vec<u8> = v.iter().map(|&b| b as u8).collect();
    PyBytes::new(py, &buf)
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
            self.adapter.bind(py).call_method1(
                "begin",
                (
                    run,
                    f64_bytes(py, s.x.iter().copied()),
                    f64_bytes(py, s.y.iter().copied()),
                    f64_bytes(py, s.heading.iter().copied()),
                    f64_bytes(py, s.speed.iter().copied()),
                ),
            )?;
            Ok(())
        });
        if let Err(e) = res {
            self.error = Some(e);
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
            let out = self.adapter.bind(py).call_method1(
                "decide",
                (
                    view.t,
                    f64_bytes(py, s.x.iter().copied()),
                    f64_bytes(py, s.y.iter().copied()),
                    f64_bytes(py, s.heading.iter().copied()),
                    f64_bytes(py, s.speed.iter().copied()),
                    bool_bytes(py, view.due),
                    bool_bytes(py, view.knows),
                ),
            )?;
            out.extract::<Vec<u8>>()
        });
        let bytes = match res {
            Ok(b) => b,
            Err(e) => {
                self.error = Some(e);
                return;
            }
        };
        if bytes.len() != 8 * n {
            self.error = Some(PyValueError::new_err(format!(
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
                    self.error = Some(PyValueError::new_err(format!(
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

/// Simulate runs `first_run .. first_run + runs` of `config_json` with a planner written in
/// Python (`planner`: the adapter of `swarmscout.planners`), one after the other on the calling
/// thread, holding the GIL. The engine's own random stream is the same as for built-in
/// planners; the `planner` field of the configuration is not used. Returns what `simulate` does.
#[pyfunction]
#[pyo3(signature = (config_json, planner, seed, first_run, runs, target_duration=None))]
fn simulate_py<'py>(
    py: Python<'py>,
    config_json: &str,
    planner: Bound<'py, PyAny>,
    seed: u64,
    first_run: u64,
    runs: u64,
    target_duration: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let cfg = Config::from_json(config_json).map_err(PyValueError::new_err)?;
    if cfg.target_start == swarmscout_core::config::TargetStart::Uniform && target_duration.is_none() {
        return Err(PyValueError::new_err("target_start: `uniform` needs a target duration"));
    }
    if let Some(td) = target_duration {
        if !(td.is_finite() && td > 0.0) {
            return Err(PyValueError::new_err(format!(
                "target duration: `{td}` must be a finite number > 0"
            )));
        }
    }
    let end = first_run
        .checked_add(runs)
        .ok_or_else(|| PyValueError::new_err("runs: first_run + runs overflows"))?;
    let reacts = planner.getattr("reacts_to_detection")?.is_truthy()?;
    let mut p = PyPlanner {
        adapter: planner.unbind(),
        reacts,
        run: first_run,
        error: None,
    };
    let mut recs = Vec::with_capacity(runs as usize);
    for run in first_run..end {
        p.run = run;
        let out = catch_unwind(AssertUnwindSafe(|| {
            run_one(&cfg, &mut p, seed, run, target_duration, &mut NoObserver)
        }));
        match out {
            Ok(rec) => recs.push(rec),
            Err(_) => {
                return Err(PyRuntimeError::new_err(
                    "internal engine error (please report): a panic in a Python-planned run",
                ))
            }
        }
        if let Some(e) = p.error.take() {
            return Err(e);
        }
        // let Ctrl-C through between runs
        py.check_signals()?;
    }
    records_dict(py, &recs)
}

/// Hop counts to the BS over the disc graph (-1: no route); exposed for tests.
#[pyfunction]
fn hops_to_bs(xs: Vec<f64>, ys: Vec<f64>, bs: (f64, f64), comm_range: f64, bs_range: f64) -> PyResult<Vec<i32>> {
    if xs.len() != ys.len() {
        return Err(PyValueError::new_err("xs and ys differ in length"));
    }
    let mut net = swarmscout_core::network::Network::default();
    let links = swarmscout_core::network::Links {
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
    m.add_function(wrap_pyfunction!(planner_info, m)?)?;
    m.add_function(wrap_pyfunction!(planners, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    m.add_function(wrap_pyfunction!(hops_to_bs, m)?)?;
    m.add_function(wrap_pyfunction!(first_hit, m)?)?;
    m.add_function(wrap_pyfunction!(contact_time, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
