"""Monte Carlo runs of a scenario in the Rust engine.

>>> from swarmscout import Scenario, simulate
>>> df = simulate(Scenario(drones=4, mission_time=100), runs=3, seed=1)
>>> list(df.columns)
['run', 't_start', 'target_x', 'target_y', 't_detect', 'detector', 'immediate', 't_notify', 'hops', 'target', 't_false_notify']
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING, Any

from . import engine, limits
from .console import err_console
from .engine import RECORD_COLUMNS
from .errors import ScenarioError
from .planners import (
    is_batch_planner,
    is_engine_planner,
    planner_named,
    planner_reacts_to_detection,
    run_batch_planner,
    run_engine_planner,
    run_python_planner,
)
from .scenario import PYTHON_PLANNER, RunRequest, Scenario, is_outside_planner, make_scenario

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np
    import pandas as pd

__all__ = ["RECORD_COLUMNS", "default_threads", "simulate", "simulate_arrays"]


def default_threads() -> int:
    """Engine threads from ``SWARMSCOUT_THREADS`` (0, the default, means all cores)."""
    env = os.environ.get("SWARMSCOUT_THREADS")
    if env:
        try:
            return max(0, int(env))
        except ValueError:
            raise ScenarioError(f"SWARMSCOUT_THREADS: `{env}` is not a whole number", "0 means all cores") from None
    return 0


#: The most runs of one engine call: the engine's records of a call stay below ~100 MB (the
#: records do not depend on how runs are split into calls).
MAX_CHUNK_RUNS = 1 << 20


def _call(scenario: Scenario, seed: int, first: int, count: int, threads: int, td: float | None) -> dict[str, bytes]:
    return engine.simulate(engine.engine_config(scenario), seed, first, count, threads, td)


def _chunks(first: int, runs: int, size: int) -> list[tuple[int, int]]:
    return [(a, min(size, first + runs - a)) for a in range(first, first + runs, size)]


def simulate(
    scenario: Scenario | dict[str, Any],
    runs: int,
    seed: int = 0,
    *,
    first_run: int = 0,
    threads: int | None = None,
    progress: bool = False,
    target_durations: Sequence[float] | None = None,
    chunk_runs: int | None = None,
    planner: Any = None,
) -> pd.DataFrame:
    """Run ``runs`` Monte Carlo runs (indices ``first_run ..``) and return one record per run.

    Run ``k`` draws all its randomness from a stream derived from ``(seed, k)`` alone, so the
    result does not depend on ``threads`` or ``chunk_runs``. Columns: see ``RECORD_COLUMNS``
    and ``docs/model.md``. With ``target_start = "uniform"`` the target's start depends on
    t_d, so ``target_durations`` is required and there is one row per (run, t_d), with a ``t_d``
    column.

    ``planner``: a planner written in Python (a ``swarmscout.planners.PythonPlanner``, an
    object with ``decide(view)``, a function ``decide(view) -> headings``, or a batched
    ``swarmscout.planners.BatchPlanner``; see ``docs/planners.md``), run instead of the
    scenario's ``planner`` field, which should then be ``"python"``. A per-mission planner's
    runs go one after the other on the calling thread (``threads`` is ignored); a batched
    planner's runs are split into ``threads`` groups of ``batch_size`` missions in lockstep,
    each stepped by a thread of its own that calls the planner for its missions. Either
    gives the same records as a built-in planner would with the same decisions.
    """
    parts: list[pd.DataFrame] = []
    for td, raw in _run(scenario, runs, seed, first_run, threads, progress, target_durations, chunk_runs, planner):
        df = engine.frame(raw)
        if td is not None:
            df["t_d"] = td
        parts.append(df)
    if len(parts) == 1:
        return parts[0]
    import pandas as pd

    return pd.concat(parts, ignore_index=True)


def simulate_arrays(
    scenario: Scenario | dict[str, Any],
    runs: int,
    seed: int = 0,
    *,
    first_run: int = 0,
    threads: int | None = None,
    progress: bool = False,
    target_durations: Sequence[float] | None = None,
) -> dict[str, "np.ndarray"]:
    """The records of [`simulate`][swarmscout.simulate] as numpy arrays by column, without
    pandas: the same values, with -1 where [`simulate`][swarmscout.simulate]'s nullable integers are missing.
    The command line's ``run`` uses it to start quickly."""
    import numpy as np

    parts: list[dict[str, np.ndarray]] = []
    for td, raw in _run(scenario, runs, seed, first_run, threads, progress, target_durations, None, None):
        cols = engine.arrays(raw)
        if td is not None:
            cols["t_d"] = np.full(len(cols["run"]), td)
        parts.append(cols)
    if len(parts) == 1:
        return parts[0]
    return {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}


def _run(
    scenario: Scenario | dict[str, Any],
    runs: int,
    seed: int,
    first_run: int,
    threads: int | None,
    progress: bool,
    target_durations: Sequence[float] | None,
    chunk_runs: int | None,
    planner: Any,
) -> Iterator[tuple[float | None, Any]]:
    """Checks the arguments, then yields ``(t_d, part)`` chunk by chunk: the engine's raw
    columns. A ``planner`` field naming a planner outside the engine is loaded here."""
    if not isinstance(scenario, Scenario):
        scenario = make_scenario(dict(scenario))
    if planner is None and scenario.planner != PYTHON_PLANNER and is_outside_planner(scenario.planner):
        planner = planner_named(scenario.planner)  # imported here, on the worker that runs it
    if planner is None and scenario.planner == PYTHON_PLANNER:
        raise ScenarioError(
            "planner: `python` names a planner written in Python, and none was given",
            "pass it as simulate(scenario, ..., planner=obj) (docs/planners.md)",
        )
    threads = limits.check_threads(default_threads() if threads is None else threads)
    req = RunRequest.check(
        scenario, runs, seed, first_run=first_run, target_durations=target_durations, threads=threads,
        external=None if planner is None else planner_reacts_to_detection(planner),
    )
    runs, seed, first_run, durations = req.runs, req.seed, req.first_run, req.target_durations
    limits.run_request(req)
    if chunk_runs is None:
        chunk_runs = max(64, min(4096, runs // 50 + 1)) if progress else MAX_CHUNK_RUNS
    chunks = _chunks(first_run, runs, max(1, min(int(chunk_runs), MAX_CHUNK_RUNS)))

    # a bar over a single chunk would only flash: shown from two chunks on
    with _progress(progress and len(chunks) * len(durations) > 1, runs * len(durations), scenario) as advance:
        for td in durations:
            for a, count in chunks:
                if is_engine_planner(planner):  # compiled outside swarmscout, at engine speed
                    yield td, run_engine_planner(scenario, planner, seed, a, count, td, threads)
                elif is_batch_planner(planner):  # batched, missions in lockstep over `threads`
                    yield td, run_batch_planner(scenario, planner, seed, a, count, td, threads)
                elif planner is not None:  # a planner written in Python, per mission
                    yield td, run_python_planner(scenario, planner, seed, a, count, td)
                else:
                    yield td, _call(scenario, seed, a, count, threads, td)
                advance(count)


class _progress:
    """A rich progress bar over runs (or nothing), usable as a context manager."""

    def __init__(self, enabled: bool, total: int, scenario: Scenario) -> None:
        self.enabled = enabled
        self.total = total
        self.label = f"{scenario.planner}, {scenario.drones} drones"
        self._bar: Any = None

    def __enter__(self):  # noqa: ANN204
        if not self.enabled:
            return lambda n: None
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

        self._bar = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("runs"),
            TimeRemainingColumn(),
            console=err_console(),
            transient=True,
        )
        self._bar.start()
        task = self._bar.add_task(self.label, total=self.total)
        return lambda n: self._bar.advance(task, n)

    def __exit__(self, *exc: object) -> None:
        if self._bar is not None:
            self._bar.stop()

