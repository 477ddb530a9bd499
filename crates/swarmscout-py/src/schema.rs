//! The scenario's schema and checks, as Python sees them: the field table, the engine's
//! configuration parsed from a dict, and its refusals raised as `swarmscout.errors.ScenarioError`
//! with the fields, the value and what is allowed as attributes.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use swarmscout_core::config::FIELDS;
use swarmscout_core::mission::{check_planner, check_request_with, check_scenario};
use swarmscout_core::planners::PlannerKind;
use swarmscout_core::schema::{ConfigError, Kind};
use swarmscout_core::{check_request as core_check_request, Config};

/// `err` as the Python `swarmscout.errors.ScenarioError` (a `ValueError`), with attributes
/// `field` (the first of `fields`), `fields`, `value`, `allowed` and `hint`.
pub fn config_error(py: Python<'_>, err: ConfigError) -> PyErr {
    let raise = || -> PyResult<PyErr> {
        let cls = py.import("swarmscout.errors")?.getattr("ScenarioError")?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("fields", err.fields.clone())?;
        kwargs.set_item("value", err.value.clone())?;
        kwargs.set_item("allowed", err.allowed.clone())?;
        let exc = cls.call((err.message.clone(), err.hint.clone()), Some(&kwargs))?;
        Ok(PyErr::from_value(exc))
    };
    raise().unwrap_or_else(|_| PyValueError::new_err(err.message.clone()))
}

/// The engine's configuration from the dict the Python bridge builds (its groups of fields),
/// typed by serde (a mistyped or unknown field is an error naming it) and checked.
pub fn parse(config: &Bound<'_, PyAny>) -> PyResult<Config> {
    let cfg = parse_unchecked(config)?;
    cfg.validate().map_err(|e| config_error(config.py(), e))?;
    Ok(cfg)
}

fn parse_unchecked(config: &Bound<'_, PyAny>) -> PyResult<Config> {
    let mut de = pythonize::Depythonizer::from_object(config);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        config_error(
            config.py(),
            swarmscout_core::config::parse_error(&path, &e.inner().to_string()),
        )
    })
}

/// Check a run request (the scenario, its planner, the target duration and the run range)
/// as every engine call does before it starts.
pub fn request(py: Python<'_>, cfg: &Config, first_run: u64, runs: u64, target_duration: Option<f64>) -> PyResult<()> {
    core_check_request(cfg, first_run, runs, target_duration).map_err(|e| config_error(py, e))
}

/// Every scenario field as declared in the engine: a list of dicts with `name`, `group`,
/// `kind` (`number`, `integer`, `bool`, `choice`, `optional_number`, `per_drone`, `text`),
/// `choices` (for `choice`), `unit`, `min`/`min_inclusive`/`max`/`max_inclusive` (None where
/// unbounded), `source` (`paper`, `chosen`, `realism`, `planner`), `doc` and `default`.
#[pyfunction]
pub fn schema(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let defaults = Config::default();
    let mut values = defaults.field_values().into_iter().map(|(_, v)| v.json());
    let out = PyList::empty(py);
    for (i, f) in FIELDS.iter().enumerate() {
        let d = PyDict::new(py);
        d.set_item("name", f.name)?;
        d.set_item("group", f.group)?;
        d.set_item("kind", f.kind.name())?;
        let choices: Option<Vec<&str>> = match f.kind {
            Kind::Choice(names) => Some(names.to_vec()),
            Kind::Text => Some(PlannerKind::NAMES.to_vec()),
            _ => None,
        };
        d.set_item("choices", choices)?;
        d.set_item("unit", f.unit)?;
        let b = f.bounds;
        d.set_item("min", b.min.is_finite().then_some(b.min))?;
        d.set_item("min_inclusive", b.min_inclusive)?;
        d.set_item("max", b.max.is_finite().then_some(b.max))?;
        d.set_item("max_inclusive", b.max_inclusive)?;
        d.set_item("source", f.source.name())?;
        d.set_item("doc", f.doc)?;
        d.set_item("allowed", f.allowed())?;
        let default = if i == 0 {
            serde_json::Value::from(defaults.planner.clone())
        } else {
            values.next().unwrap_or_default()
        };
        d.set_item("default", pythonize::pythonize(py, &default)?)?;
        out.append(d)?;
    }
    Ok(out)
}

/// Check a scenario's engine configuration: every field, the checks across fields, and what it
/// asks of its planner: the built-in one it names, or (`external` given) a planner written in
/// Python, not static, that reacts to detection if `external` is true. Raises
/// `ScenarioError`; returns nothing.
#[pyfunction]
#[pyo3(signature = (config, external=None))]
pub fn check_config(py: Python<'_>, config: &Bound<'_, PyAny>, external: Option<bool>) -> PyResult<()> {
    let cfg = parse(config)?;
    let res = match external {
        Some(reacts) => check_planner(&cfg, false, reacts),
        None => check_scenario(&cfg),
    };
    res.map_err(|e| config_error(py, e))
}

/// Check a run request before it starts: the scenario's configuration and planner (as
/// [`check_config`]), the run range `first_run .. first_run + runs`, and each target duration
/// (None: the target's start does not depend on it). Raises `ScenarioError` naming the field;
/// returns nothing.
#[pyfunction]
#[pyo3(signature = (config, first_run, runs, target_durations, external=None))]
pub fn check_request(
    py: Python<'_>,
    config: &Bound<'_, PyAny>,
    first_run: u64,
    runs: u64,
    target_durations: Vec<Option<f64>>,
    external: Option<bool>,
) -> PyResult<()> {
    let cfg = parse(config)?;
    for td in target_durations {
        let res = match external {
            Some(reacts) => check_request_with(&cfg, false, reacts, first_run, runs, td),
            None => core_check_request(&cfg, first_run, runs, td),
        };
        res.map_err(|e| config_error(py, e))?;
    }
    Ok(())
}
