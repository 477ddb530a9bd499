"""Runs a [`Sweep`][swarmscout.sweeps.spec.Sweep]: plans tasks, resumes, runs, assembles the tables.

[`sweep`][swarmscout.sweep] (``swarmscout.sweep``) is the entry point; it returns a [`SweepResult`][swarmscout.sweeps.runner.SweepResult].
"""

from __future__ import annotations

import hashlib
import json
import sys
import warnings
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Mapping

from .._version import __version__
from ..console import plain, safe
from ..errors import EngineError, Interrupted, ResultsError, ScenarioError
from ..planners import planner_reacts_to_detection
from ..scenario import RunRequest
from .backends import Executor, get_executor
from .progress import SweepProgress
from .spec import DEFAULT_TASK_RUNS, Sweep, as_sweep
from .store import ResultsFolder
from .tasks import TaskSpec, read_task_frame, run_task

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

__all__ = ["SweepResult", "assemble", "plan_tasks", "results_fingerprint", "run_sweep", "sweep"]


@dataclass
class SweepResult:
    """What [`sweep`][swarmscout.sweeps.runner.SweepResult.sweep] returns.

    ``records``: one row per run (per run and t_d when ``target_start = "uniform"``), columns
    ``point``, the varied fields, then the engine's columns (docs/dev/contracts.md), sorted by
    point and run. ``aggregate``: [`swarmscout.metrics.summarize`][swarmscout.summarize] per point, one row per
    (point, t_d), with ``point`` and the varied fields first.
    """

    sweep: Sweep
    records: "pd.DataFrame"
    aggregate: "pd.DataFrame"
    out: Path | None = None
    tasks_run: int = 0
    tasks_skipped: int = 0


def plan_tasks(runs: int, task_runs: int, done: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """Run ranges ``[a, b)`` covering ``[0, runs)`` minus the ``done`` ranges.

    Ranges follow the grid of multiples of ``task_runs``, so a resumed sweep plans the same
    tasks as the interrupted one; what is done with another task size is simply not redone.
    """
    gaps: list[tuple[int, int]] = []
    cursor = 0
    for a, b in sorted(done):
        if a > cursor:
            gaps.append((cursor, min(a, runs)))
        cursor = max(cursor, b)
        if cursor >= runs:
            break
    if cursor < runs:
        gaps.append((cursor, runs))
    out = []
    for a, b in gaps:
        if a >= b:
            continue
        start = a
        while start < b:
            end = min(b, (start // task_runs + 1) * task_runs)
            out.append((start, end))
            start = end
    return out


def results_fingerprint(sw: "Sweep", engine: Any) -> str:
    """The fingerprint of ``sw``'s results folder: the sweep's own, or, for an engine that
    declares what its results depend on beyond the sweep (a ``results_identity()`` method, as the
    ns-3 closed loop's options), a SHA-256 of both, so that no folder mixes two engines' rows."""
    identity = getattr(engine, "results_identity", None)
    if identity is None:
        return sw.fingerprint()
    blob = json.dumps({"sweep": sw.fingerprint(), "engine": identity()}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()


def _specs(
    sw: "Sweep", task_runs: int, done: dict[int, list[tuple[int, int, Path]]], out: Path | None, engine: Any,
    planner: Any = None, fp: str = "",
) -> list[TaskSpec]:
    fp = fp or sw.fingerprint()
    specs = []
    for p in sw.points:
        ranges = plan_tasks(sw.runs, task_runs, [(a, b) for a, b, _ in done.get(p.index, [])])
        for a, b in ranges:
            specs.append(
                TaskSpec(
                    point=p.index, first_run=a, end_run=b, seed=sw.seed, scenario=p.scenario,
                    params=p.params, target_durations=sw.target_durations, fingerprint=fp,
                    version=__version__, out_dir=str(out / "tasks") if out else None,
                    engine=engine, planner=planner,
                )
            )
    return specs


def _point_frame(sw: "Sweep", point: int, parts: list[tuple[int, int, Any]]) -> "pd.DataFrame":
    """The records of one point from its task parts (frames or files), in run order."""
    import pandas as pd

    parts = sorted((a, b, src) for a, b, src in parts if a < sw.runs)
    cursor = 0
    for a, b, _ in parts:
        if a != cursor:
            kind = "overlap" if a < cursor else "gap"
            raise ResultsError(
                f"point {point}: the task files {kind} at run {min(a, cursor)}",
                "tasks of two different task sizes were written concurrently; delete the point's files "
                "(tasks/p%06d_*) and resume" % point,
            )
        cursor = b
    if cursor < sw.runs:
        raise EngineError(f"point {point}: runs {cursor}..{sw.runs - 1} are missing after the sweep")
    frames = [src if isinstance(src, pd.DataFrame) else read_task_frame(src) for _, _, src in parts]
    frame = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    frame = frame[frame["run"] < sw.runs]
    frame = frame.sort_values("run", kind="stable").reset_index(drop=True)
    return frame


def _with_params(sw: "Sweep", point: int, frame: "pd.DataFrame") -> "pd.DataFrame":
    frame = frame.copy()
    params = sw.points[point].params
    frame.insert(0, "point", point)
    frame["point"] = frame["point"].astype("int64")
    for i, (k, v) in enumerate(params.items(), start=1):
        # a per-drone list is one value per row, not a column to spread over the rows
        frame.insert(i, k, [list(v)] * len(frame) if isinstance(v, (list, tuple)) else v)
    return frame


def _summarize() -> Callable[..., "pd.DataFrame"] | None:
    try:
        from ..metrics import summarize
    except ImportError as err:
        warnings.warn(f"swarmscout.metrics is not available ({err}); no aggregate table", stacklevel=3)
        return None
    return summarize


def assemble(sw: "Sweep", parts: dict[int, list[tuple[int, int, Any]]]) -> tuple["pd.DataFrame", "pd.DataFrame"]:
    """(records, aggregate) from every point's task parts."""
    import pandas as pd

    summarize = _summarize()
    records, aggregates = [], []
    for p in sw.points:
        frame = _point_frame(sw, p.index, parts.get(p.index, []))
        records.append(_with_params(sw, p.index, frame))
        if summarize is not None:
            aggregates.append(_with_params(sw, p.index, summarize(frame, list(sw.target_durations))))
    rec = pd.concat(records, ignore_index=True)
    agg = pd.concat(aggregates, ignore_index=True) if aggregates else pd.DataFrame()
    return rec, agg


def run_sweep(
    sw: "Sweep",
    out: Path | None,
    backend: "str | Executor",
    task_runs: int,
    workers: int | None = None,
    scheduler: str | None = None,
    address: str | None = None,
    progress: bool = True,
    engine: Callable[..., Any] | str | None = None,
    backend_options: Mapping[str, Any] | None = None,
    planner: Any = None,
) -> "SweepResult":
    """Run (or resume) ``sw``; see [`sweep`][swarmscout.sweep]."""
    check_sweep_request(sw, task_runs, backend, out, planner)
    fp = results_fingerprint(sw, engine)
    folder = ResultsFolder(out, sw, fp).open(task_runs) if out is not None else None
    finished = 0
    try:
        done = folder.finished() if folder is not None else {}
        parts: dict[int, list[tuple[int, int, Any]]] = {
            p: [(a, b, path) for a, b, path in items] for p, items in done.items()
        }
        skipped = sum(len(v) for v in done.values())
        specs = _specs(sw, task_runs, done, out, engine, planner, fp)
        if specs:
            own = not isinstance(backend, Executor)
            executor = get_executor(backend, workers=workers, scheduler=scheduler, address=address,
                                    **dict(backend_options or {}))
            try:
                specs = [replace(s, threads=executor.engine_threads) for s in specs]
                if progress:
                    print(
                        f"{plain(sw.name)}: {len(sw.points)} points x {sw.runs} runs, {len(specs)} tasks to run"
                        + (f", {skipped} already done" if skipped else "")
                        + f", on {executor.describe()}",
                        file=sys.stderr,
                    )
                with SweepProgress(len(specs) + skipped, skipped, enabled=progress, label=safe(sw.name)) as bar:
                    for res in executor.map_tasks(run_task, specs):
                        src = res.frame if res.frame is not None else Path(res.path or "")
                        parts.setdefault(res.point, []).append((res.first_run, res.end_run, src))
                        finished += 1
                        bar.advance(res.runs)
            except KeyboardInterrupt:
                if out is not None:  # what is on disk: a task may finish while the others stop
                    on_disk = sum(1 for p in (out / "tasks").glob("p*.parquet"))
                    kept = (f"{on_disk} of {len(specs) + skipped} tasks are finished and kept in {out}; "
                            "rerun the same command to resume")
                else:
                    kept = f"{finished} of {len(specs)} tasks had finished; without --out nothing is kept"
                raise Interrupted(f"sweep `{sw.name}`: {kept}") from None
            finally:
                if own:
                    executor.close()
        records, aggregate = assemble(sw, parts)
        if folder is not None:
            folder.write_tables(records, aggregate)
            folder.write_manifest(task_runs, complete=True)
            folder.remove_temporaries()
        return SweepResult(sw, records, aggregate, out, tasks_run=len(specs), tasks_skipped=skipped)
    finally:
        if folder is not None:
            folder.close()


def check_sweep_request(sw: "Sweep", task_runs: int, backend: Any, out: Path | None, planner: Any = None) -> None:
    """The sweep's size against the machine ([`swarmscout.limits`][swarmscout.limits]): one task's runs, the
    tables assembled at the end, and (run here, on the local backend) the whole work."""
    from .. import limits

    n = len(sw.points)
    passes = len(sw.target_durations)
    external = None if planner is None else planner_reacts_to_detection(planner)
    for p in sw.points:
        try:
            req = RunRequest.check(p.scenario, sw.runs, sw.seed, target_durations=sw.target_durations,
                                   duration_name="sweep.target_durations", external=external)
        except ScenarioError as err:
            raise ScenarioError(f"point {p.index} ({p.params}): {err.message}", err.hint, fields=err.fields,
                                value=err.value, allowed=err.allowed) from None
        limits.batch(p.scenario, min(task_runs, sw.runs), len(req.target_durations), option="--task-runs")
    records = sum(sw.runs * p.scenario.targets * (passes if p.scenario.target_start == "uniform" else 1) for p in sw.points)
    work = sum(
        sw.runs * p.scenario.targets * (passes if p.scenario.target_start == "uniform" else 1)
        * limits.drone_work(p.scenario) * limits.mission_increments(p.scenario)
        for p in sw.points
    )
    local = backend == "local" or getattr(backend, "name", None) == "local"
    limits.check(
        limits.Request(
            f"{n} points x {sw.runs} runs ({records:.3g} records)",
            work if local else 0.0,
            records * (limits.RECORD_BYTES + 16 * (1 + len(sw.varied))),
            "--runs",
        )
    )


def sweep(
    sweep_or_path: "Sweep | Mapping[str, Any] | str | Path",
    runs: int | None = None,
    seed: int | None = None,
    out: str | Path | None = None,
    backend: "str | Executor" = "local",
    task_runs: int | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    address: str | None = None,
    progress: bool = True,
    engine: Callable[..., Any] | str | None = None,
    backend_options: Mapping[str, Any] | None = None,
    planner: Any = None,
) -> SweepResult:
    """Run every point of a sweep and return the per-run and aggregate tables.

    Args:
        sweep_or_path: a [`Sweep`][swarmscout.sweeps.spec.Sweep], a TOML-shaped dict or the path of a sweep file.
        runs: overrides the sweep's ``runs`` (runs per point).
        seed: overrides the sweep's ``seed``.
        out: results folder; finished tasks are kept there and a rerun resumes (see docs/scaling.md).
        backend: ``"local"`` (default), ``"dask"``, ``"slurm"``, ``"ray"`` or an
            [`Executor`][swarmscout.sweeps.backends.Executor].
        task_runs: runs per task (default: the sweep's ``task_runs``, else 250). Results do not
            depend on it.
        workers: local threads (``local``) or local worker processes (``dask`` without a scheduler).
        scheduler: address of an existing Dask scheduler (``dask``).
        address: address of an existing Ray cluster (``ray``).
        progress: show a progress bar on stderr.
        engine: the simulate function or ``"module:function"`` (default
            ``swarmscout.simulation:simulate``); for tests and alternative engines.
        backend_options: keyword arguments of the backend's executor, e.g. for ``"slurm"``
            ``{"jobs": 4, "cores": 8, "memory": "16GB", "walltime": "02:00:00", "partition":
            "compute", "account": "myproject", "setup": ["source ~/venv/bin/activate"]}``
            (see [`SlurmExecutor`][swarmscout.sweeps.backends.slurm.SlurmExecutor]).
        planner: a planner written in Python, run at every point instead of its ``planner``
            field (which should then be ``"python"``), as ``simulate(..., planner=obj)`` runs
            it; it is pickled to the workers, so its class must be importable there. A planner
            named in the sweep file (``planner = "python:package.module:Name"``, or a registered
            one) needs no argument.
    """
    sw = as_sweep(sweep_or_path, runs=runs, seed=seed)
    size = task_runs if task_runs is not None else (sw.task_runs or DEFAULT_TASK_RUNS)
    if isinstance(size, bool) or not isinstance(size, int) or size < 1:
        raise ScenarioError(f"task_runs: `{task_runs}` is not allowed", "task_runs must be a whole number >= 1")
    return run_sweep(
        sw,
        out=Path(out) if out is not None else None,
        backend=backend,
        task_runs=size,
        workers=workers,
        scheduler=scheduler,
        address=address,
        progress=progress,
        engine=engine,
        backend_options=backend_options,
        planner=planner,
    )
