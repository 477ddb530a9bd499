//! `_core.VecMissions`: many missions stepped together in one call (the engine side of
//! `swarmscout.env`). Arrays cross as numpy buffers: the actions are read from one, the
//! results written into arrays the caller allocated once.

use pyo3::buffer::{Element, PyBuffer};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use swarmscout_core::vector::{
    EnvOptions, Feature, Rewards, VecMissions, ENGINE_VERSION, NEIGHBOUR, NEIGHBOUR_FEATURES, OWN, OWN_FEATURES,
    STATE_FORMAT,
};

use pyo3::types::{PyBytes, PyDict, PyTuple};

use crate::{enter, observation, parse, records_dict};

/// The observation's features, as the engine writes them: `(own, per neighbour slot)`, each
/// `[(name, description, low, high)]`.
#[pyfunction]
pub fn observation_features() -> ObservationFeatures {
    let rows = |fs: &[Feature]| fs.iter().map(|f| (f.name, f.doc, f.low, f.high)).collect();
    (rows(&OWN), rows(&NEIGHBOUR))
}

type ObservationFeatures = (Vec<FeatureRow>, Vec<FeatureRow>);
type FeatureRow = (&'static str, &'static str, f32, f32);

/// The environments' default team rewards: `{"notify", "detect", "step"}`.
#[pyfunction]
pub fn default_rewards(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let r = Rewards::default();
    let d = PyDict::new(py);
    d.set_item("notify", r.notify)?;
    d.set_item("detect", r.detect)?;
    d.set_item("step", r.step)?;
    Ok(d)
}

/// The missions of a state saved by `VecMissions.state()` (how pickling restores them); a
/// state of another version, or bytes that are not one, raise ValueError with the reason.
#[pyfunction]
pub fn vec_missions_from_state(py: Python<'_>, state: &[u8]) -> PyResult<PyVecMissions> {
    let v = enter(py, || VecMissions::from_state(state).map_err(|e| e.to_string()))?;
    let mut me = PyVecMissions {
        v,
        b: Buffers::default(),
    };
    me.sizes();
    Ok(me)
}

/// `(format version, engine version)` of the states this engine saves and reads.
#[pyfunction]
pub fn state_versions() -> (u32, &'static str) {
    (STATE_FORMAT, ENGINE_VERSION)
}

/// The engine's buffers of one step, copied to the caller's arrays afterwards.
#[derive(Default)]
struct Buffers {
    actions: Vec<f64>,
    obs: Vec<f32>,
    planned: Vec<f64>,
    rewards: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
}

/// Missions of one scenario stepped together, one decision period per step.
#[pyclass(name = "VecMissions", module = "swarmscout._core")]
pub struct PyVecMissions {
    v: VecMissions,
    b: Buffers,
}

fn read<T: Element + Copy + Default>(
    py: Python<'_>,
    name: &str,
    a: &Bound<'_, PyAny>,
    want: usize,
    out: &mut Vec<T>,
) -> PyResult<()> {
    let buf = PyBuffer::<T>::get(a).map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?;
    if buf.item_count() != want {
        return Err(PyValueError::new_err(format!(
            "{name}: {} values where {want} are needed",
            buf.item_count()
        )));
    }
    out.resize(want, T::default());
    buf.copy_to_slice(py, out)
}

fn write<T: Element + Copy>(py: Python<'_>, name: &str, a: &Bound<'_, PyAny>, v: &[T]) -> PyResult<()> {
    let buf = PyBuffer::<T>::get(a).map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?;
    buf.copy_from_slice(py, v)
}

impl PyVecMissions {
    fn mission(&mut self, e: usize) -> PyResult<&mut swarmscout_core::Mission> {
        let ne = self.v.num_envs();
        self.v.mission_mut(e).ok_or_else(|| {
            PyValueError::new_err(format!(
                "mission `{e}`: not started (missions 0 to {}; reset first)",
                ne - 1
            ))
        })
    }

    fn sizes(&mut self) {
        let (ne, n, d) = (self.v.num_envs(), self.v.drones(), self.v.obs_dim());
        self.b.obs.resize(ne * n * d, 0.0);
        self.b.planned.resize(ne * n, 0.0);
        self.b.rewards.resize(ne, 0.0);
        self.b.terminated.resize(ne, false);
        self.b.truncated.resize(ne, false);
    }

    /// Copy the results into `out = (obs, planned, rewards, terminated, truncated)`.
    fn copy_out(&self, py: Python<'_>, out: &Bound<'_, PyAny>) -> PyResult<()> {
        let arrays: Vec<Bound<'_, PyAny>> = out.extract()?;
        let [o, p, r, te, tr] = &arrays[..] else {
            return Err(PyValueError::new_err(
                "out: five arrays (obs, planned, rewards, terminated, truncated)",
            ));
        };
        write(py, "obs", o, &self.b.obs)?;
        write(py, "planned", p, &self.b.planned)?;
        write(py, "rewards", r, &self.b.rewards)?;
        let u8s = |v: &[bool]| v.iter().map(|&b| b as u8).collect::<Vec<u8>>();
        write(py, "terminated", te, &u8s(&self.b.terminated))?;
        write(py, "truncated", tr, &u8s(&self.b.truncated))
    }
}

#[pymethods]
impl PyVecMissions {
    #[new]
    #[pyo3(signature = (config, num_envs, neighbours, reward_notify, reward_detect, reward_step, autoreset, threads=0, target_duration=None))]
    fn new(
        config: &Bound<'_, PyAny>,
        num_envs: usize,
        neighbours: usize,
        reward_notify: f64,
        reward_detect: f64,
        reward_step: f64,
        autoreset: bool,
        threads: usize,
        target_duration: Option<f64>,
    ) -> PyResult<Self> {
        let cfg = parse(config)?;
        let opts = EnvOptions {
            neighbours,
            rewards: Rewards {
                notify: reward_notify,
                detect: reward_detect,
                step: reward_step,
            },
            autoreset,
            threads,
        };
        let v = VecMissions::new(cfg, num_envs, target_duration, opts).map_err(PyValueError::new_err)?;
        let mut me = PyVecMissions {
            v,
            b: Buffers::default(),
        };
        me.sizes();
        Ok(me)
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.v.num_envs()
    }

    #[getter]
    fn drones(&self) -> usize {
        self.v.drones()
    }

    #[getter]
    fn obs_dim(&self) -> usize {
        self.v.obs_dim()
    }

    /// `(own features, features per neighbour slot)`.
    #[staticmethod]
    fn layout() -> (usize, usize) {
        (OWN_FEATURES, NEIGHBOUR_FEATURES)
    }

    /// Every mission's state as bytes, versioned (the engine's format: see
    /// `swarmscout_core::vector::VecMissions::state`).
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.v.state())
    }

    /// Pickling and copying: the missions are rebuilt from their state by
    /// `swarmscout.engine.restore_vec_missions` (which names a refused state's versions).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let restore = py.import("swarmscout.engine")?.getattr("restore_vec_missions")?;
        let args = PyTuple::new(py, [self.state(py)])?;
        PyTuple::new(py, [restore, args.into_any()])
    }

    /// `(seed, run)` of each mission's current episode.
    fn episodes(&self) -> Vec<(u64, u64)> {
        self.v.episodes()
    }

    /// Mission `e` in full, as `_core.Mission.observe` gives it.
    fn snapshot<'py>(&mut self, py: Python<'py>, e: usize) -> PyResult<Bound<'py, PyDict>> {
        observation(py, self.mission(e)?)
    }

    /// The record of mission `e`'s episode so far (final once it ended), as `simulate`
    /// returns records.
    fn record<'py>(&mut self, py: Python<'py>, e: usize) -> PyResult<Bound<'py, PyDict>> {
        let rec = self.mission(e)?.record();
        records_dict(py, &[rec])
    }

    /// Start every mission (`seeds`, `runs`: one each); results into `out`.
    fn reset(&mut self, py: Python<'_>, seeds: Vec<u64>, runs: Vec<u64>, out: &Bound<'_, PyAny>) -> PyResult<()> {
        let (v, b) = (&mut self.v, &mut self.b);
        enter(py, move || v.reset(&seeds, &runs, &mut b.obs, &mut b.planned))?;
        self.b.rewards.fill(0.0);
        self.b.terminated.fill(false);
        self.b.truncated.fill(false);
        self.copy_out(py, out)
    }

    /// One decision period of every mission with `actions` (float64, num_envs x drones);
    /// results into `out = (obs, planned, rewards, terminated, truncated)`.
    fn step(&mut self, py: Python<'_>, actions: &Bound<'_, PyAny>, out: &Bound<'_, PyAny>) -> PyResult<()> {
        let want = self.v.num_envs() * self.v.drones();
        read(py, "actions", actions, want, &mut self.b.actions)?;
        let (v, b) = (&mut self.v, &mut self.b);
        enter(py, move || {
            v.step(
                &b.actions,
                &mut b.obs,
                &mut b.planned,
                &mut b.rewards,
                &mut b.terminated,
                &mut b.truncated,
            )
        })?;
        self.copy_out(py, out)
    }
}
