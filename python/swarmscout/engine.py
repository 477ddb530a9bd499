"""The bridge to the native engine: the only module that imports ``swarmscout._core``.

Every call into the compiled Rust engine goes through the thin wrappers here, with the native
arguments exactly as the extension takes them; when the native interface changes, this module
is the one to edit. The wrappers turn the engine's refusals (``ValueError``) and failures
(``RuntimeError``) of ``simulate``, ``simulate_py`` and ``record`` into :class:`EngineError`;
the geometric helpers (``hops_to_bs``, ``first_hit``, ``contact_time``) and the planner
listings pass the engine's answer (and errors) through unchanged.

:func:`frame` turns the columns the engine returns (raw little-endian bytes) into the per-run
records, one row per run, with the columns :data:`RECORD_COLUMNS`.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pandas as pd

from .errors import EngineError, SwarmscoutError

__all__ = [
    "RECORD_COLUMNS",
    "contact_time",
    "engine_json",
    "first_hit",
    "frame",
    "hops_to_bs",
    "planner_info",
    "planners",
    "record",
    "simulate",
    "simulate_py",
]

RECORD_COLUMNS = [
    "run",
    "t_start",
    "target_x",
    "target_y",
    "t_detect",
    "detector",
    "immediate",
    "t_notify",
    "hops",
    # realism options (docs/realism.md): which target of the run (0 unless `targets` > 1), and
    # the first false notification of the BS from t_start (s; NaN if none)
    "target",
    "t_false_notify",
]


def _core() -> Any:
    """The compiled engine module, or an :class:`EngineError` saying how to build it."""
    try:
        from . import _core as core  # type: ignore[attr-defined]
    except ImportError as err:  # pragma: no cover - only without a build
        raise EngineError(
            "the native engine swarmscout._core is not built",
            "install the package with `pip install .` (or `make dev`) so maturin compiles it",
        ) from err
    return core


def engine_json(scenario: Any) -> str:
    """A :class:`~swarmscout.scenario.Scenario` as the engine's JSON configuration.

    (Typed ``Any``: the engine bridge sits below the scenario module and does not import it.)
    """
    return json.dumps(scenario.to_engine())


def frame(raw: dict[str, bytes]) -> pd.DataFrame:
    """The per-run records (columns :data:`RECORD_COLUMNS`) from the engine's raw columns."""
    df = pd.DataFrame(
        {
            "run": np.frombuffer(raw["run"], dtype="<i8").astype(np.int64),
            "t_start": np.frombuffer(raw["t_start"], dtype="<f8"),
            "target_x": np.frombuffer(raw["target_x"], dtype="<f8"),
            "target_y": np.frombuffer(raw["target_y"], dtype="<f8"),
            "t_detect": np.frombuffer(raw["t_detect"], dtype="<f8"),
            "detector": pd.array(np.frombuffer(raw["detector"], dtype="<i8"), dtype="Int64"),
            "immediate": np.frombuffer(raw["immediate"], dtype=np.uint8).astype(bool),
            "t_notify": np.frombuffer(raw["t_notify"], dtype="<f8"),
            "hops": pd.array(np.frombuffer(raw["hops"], dtype="<i8"), dtype="Int64"),
            "target": np.frombuffer(raw["target"], dtype="<i8").astype(np.int64),
            "t_false_notify": np.frombuffer(raw["t_false_notify"], dtype="<f8"),
        }
    )
    for col in ("detector", "hops"):
        df.loc[df[col] < 0, col] = pd.NA
    return df


def simulate(
    config_json: str, seed: int, first_run: int, runs: int, threads: int, target_duration: float | None
) -> dict[str, bytes]:
    """Runs ``first_run .. first_run + runs - 1`` of a built-in planner: the raw columns."""
    core = _core()
    try:
        return core.simulate(config_json, seed, first_run, runs, threads, target_duration)
    except ValueError as err:
        raise EngineError(f"the engine refused the scenario: {err}") from None
    except RuntimeError as err:
        raise EngineError(str(err)) from None


def simulate_py(
    config_json: str, planner: Any, seed: int, first_run: int, runs: int, target_duration: float | None
) -> dict[str, bytes]:
    """Runs with a Python planner (``planner`` is the object the engine calls back), one after
    the other on this thread; a :class:`SwarmscoutError` raised by the planner passes through."""
    core = _core()
    try:
        return core.simulate_py(config_json, planner, seed, first_run, runs, target_duration)
    except SwarmscoutError:
        raise
    except ValueError as err:
        raise EngineError(f"the engine refused the scenario: {err}") from None
    except RuntimeError as err:
        raise EngineError(str(err)) from None


def record(
    config_json: str, seed: int, run: int, target_duration: float | None, full_mission: bool
) -> dict[str, bytes]:
    """Run ``run`` frame by frame: its record's raw columns plus the frames' columns."""
    core = _core()
    try:
        return core.record(config_json, seed, run, target_duration, full_mission)
    except ValueError as err:
        raise EngineError(f"the engine refused the scenario: {err}") from None


def planners() -> list[str]:
    """The names of the planners built into the engine."""
    return _core().planners()


def planner_info(name: str) -> dict[str, Any]:
    """What the engine says of a built-in planner (e.g. ``reacts_to_detection``)."""
    return _core().planner_info(name)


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
