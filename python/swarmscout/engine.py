"""The bridge to the native engine: the only module that imports ``swarmscout._core``.

Every call into the compiled Rust engine goes through the thin wrappers here, with the native
arguments exactly as the extension takes them; when the native interface changes, this module
is the one to edit. The wrappers turn the engine's refusals (``ValueError``) and failures
(``RuntimeError``) of ``simulate``, ``simulate_py`` and ``record`` into [`EngineError`][swarmscout.errors.EngineError];
the geometric helpers (``hops_to_bs``, ``first_hit``, ``contact_time``) and the planner
listings pass the engine's answer (and errors) through unchanged.

[`frame`][swarmscout.engine.frame] turns the columns the engine returns (numpy arrays of the types the engine
declares, [`record_schema`][swarmscout.engine.record_schema]) into the per-run records, one row per run, with the columns
``RECORD_COLUMNS``. Every array crosses from the engine as a numpy array of its own type
and shape (records, frames, observations, planner views): no module decodes bytes.
"""

from __future__ import annotations

from functools import cache
from typing import TYPE_CHECKING, Any

from .errors import EngineError, StateError, SwarmscoutError

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

# also RECORD_COLUMNS, the record's column names, read from the engine on first use
__all__ = [
    "EngineMission",
    "arrays",
    "check_config",
    "check_request",
    "contact_time",
    "default_rewards",
    "defaults",
    "engine_config",
    "first_hit",
    "frame",
    "grouped",
    "groups",
    "hops_to_bs",
    "interrupt",
    "interrupts",
    "observation_features",
    "planner_info",
    "planners",
    "record",
    "record_schema",
    "schema",
    "simulate",
    "simulate_batch_py",
    "simulate_py",
    "restore_vec_missions",
    "state_versions",
    "vec_missions",
    "version",
]


def _core() -> Any:
    """The compiled engine module, or an [`EngineError`][swarmscout.errors.EngineError] saying how to build it."""
    try:
        from . import _core as core  # type: ignore[attr-defined]
    except ImportError as err:  # pragma: no cover - only without a build
        raise EngineError(
            "the native engine swarmscout._core is not built",
            "install the package with `pip install .` (or `make dev`) so maturin compiles it",
        ) from err
    return core


def version() -> str:
    """The engine's version: the Cargo workspace version it was built from."""
    return str(_core().__version__)


def engine_config(scenario: Any) -> dict[str, Any]:
    """A [`Scenario`][swarmscout.Scenario] as the engine's configuration (a dict of its
    groups, which the engine deserialises into its typed configuration).

    (Typed ``Any``: the engine bridge sits below the scenario module and does not import it.)
    """
    return grouped(scenario.to_engine())


def grouped(fields: dict[str, Any]) -> dict[str, Any]:
    """The engine's configuration from flat engine fields (``Scenario.to_engine()``): each
    field in the engine's group (see [`groups`][swarmscout.engine.groups])."""
    where = groups()
    nested: dict[str, Any] = {}
    for name, value in fields.items():
        group = where.get(name)
        if group is None:
            nested[name] = value
        else:
            nested.setdefault(group, {})[name] = value
    return nested


@cache
def record_schema() -> tuple[tuple[str, str, str], ...]:
    """The record's columns as the engine defines them: ``(name, kind, description)``, kind
    ``int``, ``optional_int`` (missing where the engine says -1), ``float`` or ``bool``."""
    return tuple(tuple(c) for c in _core().record_columns())


def __getattr__(name: str) -> Any:
    # RECORD_COLUMNS is read from the engine on first use
    if name == "RECORD_COLUMNS":
        return [c[0] for c in record_schema()]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


_DTYPES = {"int": "int64", "optional_int": "int64", "float": "float64", "bool": "bool"}


def _array(values: Any, kind: str) -> Any:
    import numpy as np

    if kind not in _DTYPES:
        raise EngineError(f"the engine describes a record column of unknown kind `{kind}`")
    return np.asarray(values, dtype=_DTYPES[kind])


def headings(raw: bytes) -> Any:
    """The headings (rad) in the byte layout the engine takes from a planner (little-endian
    float64, one per drone), as a numpy array."""
    import numpy as np

    return np.frombuffer(raw, "<f8")


def arrays(raw: dict[str, Any]) -> dict[str, Any]:
    """The per-run records as numpy arrays by column name, without pandas (``optional_int``
    columns keep the engine's -1 for missing)."""
    return {name: _array(raw[name], kind) for name, kind, _ in record_schema()}


def frame(raw: dict[str, Any]) -> pd.DataFrame:
    """The per-run records (columns ``RECORD_COLUMNS``) from the engine's columns."""
    import pandas as pd

    columns = {}
    for name, kind, _ in record_schema():
        values = _array(raw[name], kind)
        columns[name] = pd.arrays.IntegerArray(values, values < 0) if kind == "optional_int" else values
    return pd.DataFrame(columns)


def simulate(
    config: dict[str, Any], seed: int, first_run: int, runs: int, threads: int, target_duration: float | None
) -> dict[str, Any]:
    """Runs ``first_run .. first_run + runs - 1`` of a built-in planner: the columns (arrays)."""
    return _runs(_core().simulate, config, seed, first_run, runs, threads, target_duration)


def simulate_py(
    config: dict[str, Any], planner: Any, seed: int, first_run: int, runs: int, target_duration: float | None
) -> dict[str, Any]:
    """Runs with a Python planner (``planner`` is the object the engine calls back), one after
    the other on this thread; a [`SwarmscoutError`][swarmscout.errors.SwarmscoutError] raised by the planner passes through."""
    return _runs(_core().simulate_py, config, planner, seed, first_run, runs, target_duration)


def simulate_batch_py(
    config: dict[str, Any], planner: Any, seed: int, first_run: int, runs: int, target_duration: float | None,
    batch: int, threads: int,
) -> dict[str, Any]:
    """Runs with a batched Python planner (``planner`` is the object the engine calls back),
    ``batch`` missions in lockstep; a [`SwarmscoutError`][swarmscout.errors.SwarmscoutError] raised by the planner passes through."""
    return _runs(_core().simulate_batch_py, config, planner, seed, first_run, runs, target_duration, batch, threads)


def _runs(call: Any, *args: Any) -> dict[str, Any]:
    """``call(*args)`` of a run call, its refusals and failures as [`EngineError`][swarmscout.errors.EngineError] (a
    [`SwarmscoutError`][swarmscout.errors.SwarmscoutError], raised by a Python planner say, passes through)."""
    try:
        return call(*args)
    except SwarmscoutError:
        raise
    except ValueError as err:
        raise EngineError(f"the engine refused the scenario: {err}") from None
    except RuntimeError as err:
        raise EngineError(str(err)) from None


def record(
    config: dict[str, Any], seed: int, run: int, target_duration: float | None, until_end: bool
) -> dict[str, Any]:
    """Run ``run`` frame by frame: its record's columns plus the frames' (``times``, ``decided``
    one per frame; ``x``, ``y``, ``heading``, ``knows`` of shape (frames, drones))."""
    core = _core()
    try:
        return core.record(config, seed, run, target_duration, until_end)
    except SwarmscoutError:
        raise
    except ValueError as err:
        raise EngineError(f"the engine refused the scenario: {err}") from None


def interrupt() -> None:
    """Stop every engine call running now, in any thread (each raises KeyboardInterrupt soon).
    Ctrl-C stops a call on the main thread by itself; this is for calls on other threads."""
    _core().interrupt()


def interrupts() -> int:
    """How many times [`interrupt`][swarmscout.engine.interrupt] was called in this process: a planner extension
    built outside swarmscout polls it during its runs, to stop when swarmscout's calls do."""
    return int(_core().interrupts())


@cache
def _schema() -> tuple[dict[str, Any], ...]:
    return tuple(_core().schema())


def schema() -> list[dict[str, Any]]:
    """Every scenario field as the engine declares it, in order: dicts with ``name``,
    ``group``, ``kind`` (``number``, ``integer``, ``bool``, ``choice``, ``optional_number``,
    ``per_drone``, ``text``), ``choices``, ``unit``, ``min``, ``min_inclusive``, ``max``,
    ``max_inclusive``, ``source`` (``paper``, ``chosen``, ``realism``, ``planner``), ``doc``,
    ``allowed`` (in words) and ``default``: the one declaration of the scenario."""
    return [dict(f) for f in _schema()]


def defaults() -> dict[str, Any]:
    """The engine's default scenario (the paper's), flat: the one source of every field's
    default."""
    return {f["name"]: f["default"] for f in _schema()}


@cache
def groups() -> dict[str, str]:
    """The engine's configuration groups: field name -> group (``world``, ``team``, ...);
    top-level fields (the planner) are not listed."""
    return {f["name"]: f["group"] for f in _schema() if f["group"]}


def check_config(config: dict[str, Any], external: bool | None = None) -> None:
    """Check an engine configuration ([`grouped`][swarmscout.engine.grouped] fields) as every engine call does: each
    field, the checks across fields and what it asks of its planner: the built-in one it
    names, or (``external`` not None) a planner written in Python, which reacts to detection if
    ``external`` is true. Raises [`ScenarioError`][swarmscout.errors.ScenarioError] naming the field."""
    _core().check_config(config, external)


def check_request(
    config: dict[str, Any], first_run: int, runs: int, target_durations: list[float | None],
    external: bool | None = None,
) -> None:
    """Check a run request (the configuration and its planner, as [`check_config`][swarmscout.engine.check_config]; runs
    ``first_run .. first_run + runs - 1``; each target duration) before it starts, as the
    engine does. Raises [`ScenarioError`][swarmscout.errors.ScenarioError] naming the field."""
    _core().check_request(config, first_run, runs, list(target_durations), external)


@cache
def _planner_names() -> tuple[str, ...]:
    return tuple(_core().planners())


def planners() -> list[str]:
    """The names of the planners built into the engine."""
    return list(_planner_names())


@cache
def _planner_info(name: str) -> tuple[tuple[str, Any], ...]:
    return tuple(_core().planner_info(name).items())


def planner_info(name: str) -> dict[str, Any]:
    """What the engine says of a built-in planner: ``reacts_to_detection`` and ``static``."""
    return dict(_planner_info(name))


def hops_to_bs(
    xs: list[float], ys: list[float], bs: tuple[float, float], comm_range: float, bs_range: float
) -> list[int]:
    """Shortest-hop counts to the BS (-1: no route), by the engine's routing code."""
    return _core().hops_to_bs(xs, ys, bs, comm_range, bs_range)


def first_hit(
    a: tuple[float, float], d: tuple[float, float], c: tuple[float, float], r: float, s_min: float
) -> float | None:
    """The first ``s`` in ``[s_min, 1]`` at which ``a + s d`` is within ``r`` of ``c`` (None: never)."""
    return _core().first_hit(a, d, c, r, s_min)


def contact_time(dp: tuple[float, float], dv: tuple[float, float], range: float) -> float:
    """The link expiration time for relative position ``dp`` and relative velocity ``dv``."""
    return _core().contact_time(dp, dv, range)


def atan2(y: float, x: float) -> float:
    """The angle of the point (``x``, ``y``) in (-pi, pi], with the engine's own arctangent: the
    same bits on every machine, where ``math.atan2`` is the C library's and may differ in the
    last bit between CPUs and C libraries. A Python planner that must give a built-in planner's
    records bit for bit computes its headings with it."""
    return _core().atan2(float(y), float(x))


class EngineMission:
    """The engine's steppable mission (``swarmscout._core.Mission``: ``step_increments(k)``,
    ``step_decisions(k)``, ``run()``, ``observe()``, ``planned_headings()``, ``due()``,
    ``set_headings(h)``, ``record()``, and ``done``, ``time``, ``at_decision``; with ``outside``
    set, the headings of every decision come from outside: ``launch()``, ``decision()``; with
    ``frames``, ``recording()`` gives what [`record`][swarmscout.engine.record] does), with its
    refusals as [`EngineError`][swarmscout.errors.EngineError]; [`swarmscout.Mission`][swarmscout.Mission] is the user-facing wrapper."""

    def __init__(
        self, config: dict[str, Any], seed: int, run: int, target: int, target_duration: float | None, until_end: bool,
        outside: bool | None = None, frames: bool = False,
    ) -> None:
        try:
            self._m = _core().Mission(config, seed, run, target, target_duration, until_end, outside, frames)
        except SwarmscoutError:
            raise
        except ValueError as err:
            raise EngineError(f"the engine refused the mission: {err}") from None

    def __getattr__(self, name: str) -> Any:
        attr = getattr(self._m, name)
        if not callable(attr):
            return attr

        def call(*args: Any) -> Any:
            try:
                return attr(*args)
            except (ValueError, RuntimeError) as err:
                raise EngineError(str(err)) from None

        return call


@cache
def observation_features() -> tuple[tuple[tuple[str, str, float, float], ...], tuple[tuple[str, str, float, float], ...]]:
    """The observation of the learning environments as the engine writes it: ``(own, per
    neighbour slot)``, each feature ``(name, description, low, high)``."""
    own, neighbour = _core().observation_features()
    return tuple(tuple(f) for f in own), tuple(tuple(f) for f in neighbour)


def default_rewards() -> dict[str, float]:
    """The learning environments' default team rewards (``notify``, ``detect``, ``step``), as
    the engine defines them."""
    return dict(_core().default_rewards())


def vec_missions(config: dict[str, Any], num_envs: int, neighbours: int, rewards: tuple[float, float, float],
                 autoreset: bool, threads: int, target_duration: float | None) -> Any:
    """The engine's missions stepped together (``swarmscout._core.VecMissions``, the engine
    side of [`swarmscout.env`][swarmscout.env]): ``reset(seeds, runs, out)``, ``step(actions, out)`` with
    ``out = (obs, planned, rewards, terminated, truncated)`` numpy arrays it writes into,
    ``snapshot(i)``, and ``state()`` (the versioned bytes that pickling and copying use; see
    [`restore_vec_missions`][swarmscout.engine.restore_vec_missions]). A refused configuration is an [`EngineError`][swarmscout.errors.EngineError]; ``reset`` and
    ``step`` raise ``ValueError``, which their caller reports (it checks the actions first)."""
    notify, detect, step = rewards
    try:
        return _core().VecMissions(config, num_envs, neighbours, notify, detect, step, autoreset, threads, target_duration)
    except SwarmscoutError:
        raise
    except ValueError as err:
        raise EngineError(f"the engine refused the environment: {err}") from None


def state_versions() -> tuple[int, str]:
    """``(format version, engine version)`` of the environment states this engine saves and
    reads (``VecMissions.state()``, which pickling and copying the environments use)."""
    fmt, eng = _core().state_versions()
    return int(fmt), str(eng)


def restore_vec_missions(state: bytes) -> Any:
    """The ``VecMissions`` of a state saved by ``VecMissions.state()`` (pickling and copying
    call this), replayed by the engine to where they stood. A state of another format or
    engine version, or bytes that are not a whole state, raise a
    [`StateError`][swarmscout.errors.StateError] naming the versions or the damage."""
    if not isinstance(state, (bytes, bytearray, memoryview)):
        raise StateError(f"state: `{type(state).__name__}` is not an environment state",
                         "the bytes of VecMissions.state() (as pickle stores them)")
    try:
        return _core().vec_missions_from_state(bytes(state))
    except ValueError as err:
        fmt, eng = state_versions()
        raise StateError(str(err), f"restore states saved by swarmscout {eng} (state format version {fmt}); "
                         "save the environment again with this version") from None
