"""Monte Carlo runs of a scenario in the Rust engine.

>>> from swarmscout import Scenario
>>> from swarmscout.simulate import simulate
>>> df = simulate(Scenario(drones=4, mission_time=100), runs=3, seed=1)
>>> list(df.columns)
['run', 't_start', 'target_x', 'target_y', 't_detect', 'detector', 'immediate', 't_notify', 'hops', 'target', 't_false_notify']
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import pandas as pd

from .errors import EngineError, ScenarioError
from .scenario import Scenario, make_scenario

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

#: Largest seed the engine accepts (seeds are unsigned 64-bit integers).
MAX_SEED = 2**64 - 1


def _core() -> Any:
    try:
        from . import _core as core  # type: ignore[attr-defined]
    except ImportError as err:  # pragma: no cover - only without a build
        raise EngineError(
            "the native engine swarmscout._core is not built",
            "install the package with `pip install .` (or `make dev`) so maturin compiles it",
        ) from err
    return core


def check_seed(seed: Any) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) <= MAX_SEED:
        raise ScenarioError(f"seed: `{seed}` is not allowed", f"a seed is an integer from 0 to {MAX_SEED}")
    return int(seed)


def check_runs(runs: Any, name: str = "runs") -> int:
    if isinstance(runs, bool) or not isinstance(runs, (int, np.integer)) or int(runs) < 1:
        raise ScenarioError(f"{name}: `{runs}` is not allowed", f"{name} must be a whole number >= 1")
    return int(runs)


def check_durations(target_durations: Iterable[Any]) -> list[float]:
    out = []
    for td in target_durations:
        try:
            v = float(td)
        except (TypeError, ValueError):
            raise ScenarioError(f"target duration: `{td}` is not a number", "t_d is in seconds, > 0") from None
        if not np.isfinite(v) or v <= 0:
            raise ScenarioError(f"target duration: `{td}` is not allowed", "t_d must be a finite number of seconds > 0")
        out.append(v)
    if not out:
        raise ScenarioError("target durations: the list is empty", "give at least one t_d, e.g. --td 300,1200,2400")
    return out


def engine_json(scenario: Scenario) -> str:
    return json.dumps(scenario.to_engine())


def default_threads() -> int:
    env = os.environ.get("SWARMSCOUT_THREADS")
    if env:
        try:
            return max(0, int(env))
        except ValueError:
            raise ScenarioError(f"SWARMSCOUT_THREADS: `{env}` is not a whole number", "0 means all cores") from None
    return 0


def _frame(raw: dict[str, bytes]) -> pd.DataFrame:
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


def _call(scenario: Scenario, seed: int, first: int, count: int, threads: int, td: float | None) -> pd.DataFrame:
    core = _core()
    try:
        raw = core.simulate(engine_json(scenario), seed, first, count, threads, td)
    except ValueError as err:
        raise EngineError(f"the engine refused the scenario: {err}") from None
    except RuntimeError as err:
        raise EngineError(str(err)) from None
    return _frame(raw)


# --- planners written in Python (swarmscout.planners): simulate(..., planner=obj) -----------


def _call_py(scenario: Scenario, planner: Any, seed: int, first: int, count: int, td: float | None) -> pd.DataFrame:
    """Runs with a Python planner: one after the other on this thread, holding the GIL."""
    from .planners import SwarmscoutError, _EngineAdapter

    core = _core()
    engine = scenario.to_engine()
    # the engine runs the Python planner instead of the named one; the name only has to pass
    # the engine's validation
    engine["planner"] = "coverage"
    adapter = _EngineAdapter(planner, scenario, engine, seed)
    try:
        raw = core.simulate_py(json.dumps(engine), adapter, seed, first, count, td)
    except SwarmscoutError:
        raise
    except ValueError as err:
        raise EngineError(f"the engine refused the scenario: {err}") from None
    except RuntimeError as err:
        raise EngineError(str(err)) from None
    return _frame(raw)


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
    object with ``decide(view)``, or a function ``decide(view) -> headings``; see
    ``docs/planners.md``), run instead of the scenario's ``planner`` field, which should then
    be ``"python"``. Such runs go one after the other on the calling thread (``threads`` is
    ignored) and give the same records as a built-in planner would with the same decisions.
    """
    if not isinstance(scenario, Scenario):
        scenario = make_scenario(dict(scenario))
    if planner is None and scenario.planner == "python":
        raise ScenarioError(
            "planner: `python` names a planner written in Python, and none was given",
            "pass it as simulate(scenario, ..., planner=obj) (docs/planners.md)",
        )
    runs = check_runs(runs)
    seed = check_seed(seed)
    first_run = check_seed(first_run) if first_run else 0
    threads = default_threads() if threads is None else int(threads)
    if threads < 0:
        raise ScenarioError(f"threads: `{threads}` is not allowed", "0 means all cores; otherwise >= 1")
    if chunk_runs is None:
        chunk_runs = max(64, min(4096, runs // 50 + 1)) if progress else runs
    chunks = _chunks(first_run, runs, max(1, int(chunk_runs)))

    durations: list[float | None]
    if scenario.target_start == "uniform":
        if target_durations is None:
            raise ScenarioError(
                "target_start: `uniform` draws the start in [0, T - t_d], so the target durations are needed",
                "pass target_durations=[...] (CLI: --td)",
            )
        durations = list(check_durations(target_durations))
    else:
        durations = [None]

    parts: list[pd.DataFrame] = []
    with _progress(progress, runs * len(durations), scenario) as advance:
        for td in durations:
            for a, count in chunks:
                if planner is not None:  # a planner written in Python
                    df = _call_py(scenario, planner, seed, a, count, td)
                else:
                    df = _call(scenario, seed, a, count, threads, td)
                if td is not None:
                    df["t_d"] = td
                parts.append(df)
                advance(count)
    out = pd.concat(parts, ignore_index=True) if len(parts) > 1 else parts[0]
    return out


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

        from .console import err_console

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


def record(
    scenario: Scenario | dict[str, Any],
    seed: int = 0,
    run: int = 0,
    target_duration: float | None = None,
    full_mission: bool = True,
):
    """Record run ``run`` of ``scenario`` frame by frame (see :class:`swarmscout.recording.Recording`).

    The run is the same as run ``run`` of :func:`simulate` with the same seed. With
    ``full_mission`` (the default) the recording goes on to the mission's end after the BS is
    notified; otherwise it stops there, as Monte Carlo runs do.
    """
    from .recording import Recording

    if not isinstance(scenario, Scenario):
        scenario = make_scenario(dict(scenario))
    seed = check_seed(seed)
    run = check_seed(run)
    if scenario.target_start == "uniform" and target_duration is None:
        raise ScenarioError("target_start: `uniform` needs target_duration to record a run")
    core = _core()
    try:
        raw = core.record(engine_json(scenario), seed, run, target_duration, full_mission)
    except ValueError as err:
        raise EngineError(f"the engine refused the scenario: {err}") from None
    rec = _frame(raw).iloc[0]
    times = np.frombuffer(raw["times"], dtype="<f8").copy()
    n = scenario.drones
    f = len(times)
    pos = np.stack(
        [np.frombuffer(raw["x"], dtype="<f8").reshape(f, n), np.frombuffer(raw["y"], dtype="<f8").reshape(f, n)],
        axis=-1,
    )
    headings = np.frombuffer(raw["heading"], dtype="<f8").reshape(f, n).copy()
    knowers = np.frombuffer(raw["knows"], dtype=np.uint8).reshape(f, n).astype(bool)
    decided = np.frombuffer(raw["decided"], dtype=np.uint8).astype(bool)
    # a decision happens at the start of the increment that ends at frame k, i.e. at frame k-1
    decision_frames = np.flatnonzero(decided) - 1
    decision_frames = decision_frames[decision_frames >= 0]
    t0 = float(rec["t_start"])
    t_detect = float(rec["t_detect"]) + t0 if np.isfinite(rec["t_detect"]) else float("nan")
    t_notify = float(rec["t_notify"]) + t0 if np.isfinite(rec["t_notify"]) else float("nan")
    detector = -1 if pd.isna(rec["detector"]) else int(rec["detector"])
    return Recording.from_positions(
        scenario,
        times,
        pos,
        headings,
        decision_frames=decision_frames,
        seed=seed,
        run=run,
        target=(float(rec["target_x"]), float(rec["target_y"])),
        target_start=t0,
        target_end=(t0 + target_duration) if target_duration else float("inf"),
        t_detect=t_detect,
        detector=detector,
        t_notify=t_notify,
        immediate=bool(rec["immediate"]),
        knowers=knowers,
    )
