"""The paper's reproduction: run the sweeps, draw Figures 3-6, check the claims.

Why one sweep per ``N_m`` (see [`swarmscout.paper.grid`][swarmscout.paper.grid]): ``--figure 3`` needs only
``N_m`` in {6, 26}, and a later full run reuses those folders. Each sweep lives in
``OUT/sweeps/N<NN>/`` and resumes like any [`swarmscout.sweep`][swarmscout.sweep] folder; the joined
aggregate table is ``OUT/aggregate.csv``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from ..errors import SwarmscoutError
from ..outputs import check_output, make_output_folder
from ..scenario import check_runs, check_seed
from ..sweeps import get_executor, sweep
from .claims import check_claims
from .figures import FIGURE_FUNCTIONS, write_figure
from .grid import (
    FIG3_DRONES,
    FIG4_TD,
    FIG56_TD,
    FULL_DRONES,
    FULL_RUNS,
    FULL_TD,
    QUICK_DRONES,
    QUICK_RUNS,
    QUICK_TD,
    drones_for,
    parse_figures,
    reproduction_sweep,
)

__all__ = ["ReproduceResult", "reproduce", "run_sweeps"]


def run_sweeps(
    drones: Iterable[int],
    runs: int = FULL_RUNS,
    seed: int = 0,
    out: str | Path | None = None,
    target_durations: Sequence[float] = FULL_TD,
    backend: Any = "local",
    progress: bool = True,
    log: Callable[[str], None] | None = None,
    scenario: dict[str, Any] | None = None,
) -> pd.DataFrame:
    """Run (or resume) the sweep of every ``N_m`` and return the joined aggregate table.

    Columns: ``planner, drones, comm_range`` then [`swarmscout.metrics.summarize`][swarmscout.summarize]'s. With
    ``out``, sweep ``N`` writes ``OUT/sweeps/N<NN>/`` and the table is saved as
    ``OUT/aggregate.csv`` and ``OUT/aggregate.parquet``.
    """
    drones = sorted({int(n) for n in drones})
    executor = get_executor(backend)
    own = executor is not backend
    parts = []
    try:
        for i, n in enumerate(drones):
            folder = Path(out) / "sweeps" / f"N{n:02d}" if out is not None else None
            t0 = time.perf_counter()
            res = sweep(
                reproduction_sweep(n, runs=runs, seed=seed, target_durations=target_durations, scenario=scenario),
                out=folder,
                backend=executor,
                progress=progress,
            )
            agg = res.aggregate.drop(columns=["point"])
            agg.insert(1, "drones", n)
            parts.append(agg)
            if log is not None:
                log(
                    f"[{i + 1}/{len(drones)}] N_m = {n}: {len(res.sweep.points)} points x {runs} runs, "
                    f"{res.tasks_run} tasks run, {res.tasks_skipped} resumed, {time.perf_counter() - t0:.1f} s"
                )
    finally:
        if own:
            executor.close()
    table = pd.concat(parts, ignore_index=True)
    table["comm_range"] = table["comm_range"].astype(float)
    table = table.sort_values(["planner", "comm_range", "drones", "t_d"], kind="stable").reset_index(drop=True)
    if out is not None:
        make_output_folder(out)
        table.to_csv(check_output(Path(out) / "aggregate.csv", "--out"), index=False)
        with open(check_output(Path(out) / "aggregate.parquet", "--out"), "wb") as fh:
            table.to_parquet(fh, index=False)
    return table


@dataclass
class ReproduceResult:
    """What [`reproduce`][swarmscout.paper.reproduce.reproduce] returns: the aggregate table, the files written, the claims."""

    aggregate: pd.DataFrame
    files: dict[str, list[Path]] = field(default_factory=dict)
    claims: list[Any] = field(default_factory=list)
    seconds: float = 0.0
    out: Path | None = None


def reproduce(
    figures: str | Iterable[str] = "all",
    runs: int | None = None,
    quick: bool = False,
    out: str | Path | None = None,
    seed: int = 0,
    backend: Any = "local",
    progress: bool = True,
    drones: Sequence[int] | None = None,
    target_durations: Sequence[float] | None = None,
    log: Callable[[str], None] | None = None,
    scenario: dict[str, Any] | None = None,
) -> ReproduceResult:
    """Run the sweeps the figures need, draw them, write PNG/PDF/CSV and check the claims.

    Args:
        figures: ``"all"`` or figure numbers (``"3"``, ``"3,5"``, ``["4", "6"]``).
        runs: runs per point (default 2000, or [`QUICK_RUNS`][swarmscout.paper.grid.QUICK_RUNS] with ``quick``).
        quick: coarser N_m and t_d grids ([`QUICK_DRONES`][swarmscout.paper.grid.QUICK_DRONES], [`QUICK_TD`][swarmscout.paper.grid.QUICK_TD]).
        out: folder for the sweeps, tables and figures (default ``results/reproduce`` or
            ``results/quick``).
        seed: the seed of every sweep.
        backend: sweep backend (``local``, ``dask`` or an Executor).
        drones, target_durations: override the grids (for tests and custom runs).
        log: called with one line per finished sweep and per written file.
        scenario: other scenario fields for every sweep (a reading other than docs/model.md's
            default, e.g. ``{"speed_model": "uniform"}``); use another ``out`` folder for it.
    """
    t0 = time.perf_counter()
    figs = parse_figures(figures)
    runs = check_runs(runs if runs is not None else (QUICK_RUNS if quick else FULL_RUNS), "--runs")
    seed = check_seed(seed)
    out = Path(out) if out is not None else Path("results/quick" if quick else "results/reproduce")
    grid = list(drones) if drones is not None else list(QUICK_DRONES if quick else FULL_DRONES)
    if any(isinstance(n, bool) or int(n) != n or n < 1 for n in grid) or not grid:
        raise SwarmscoutError(f"drones: `{grid}` is not a list of whole numbers >= 1", "for example [2, 6, 26]")
    tds = list(target_durations) if target_durations is not None else list(QUICK_TD if quick else FULL_TD)
    needed_td = set(FIG4_TD) | {FIG56_TD} if set(figs) - {"3"} else set()
    missing = [t for t in needed_td if not any(math.isclose(t, float(x)) for x in tds)]
    tds = sorted(set(float(t) for t in tds) | set(missing))
    need = drones_for(figs, grid)
    if "3" in figs:
        need = sorted(set(need) | set(FIG3_DRONES))
    agg = run_sweeps(need, runs=runs, seed=seed, out=out, target_durations=tds, backend=backend,
                     progress=progress, log=log, scenario=scenario)
    result = ReproduceResult(aggregate=agg, out=out)
    fig_dir = out / "figures"
    for f in figs:
        fig, data = FIGURE_FUNCTIONS[f](agg, scenario=scenario)
        paths = write_figure(fig, data, fig_dir, f"fig{f}")
        result.files[f] = paths
        if log is not None:
            for p in paths:
                log(f"wrote {p}")
    result.claims = check_claims(agg, scenario=scenario)
    result.seconds = time.perf_counter() - t0
    return result
