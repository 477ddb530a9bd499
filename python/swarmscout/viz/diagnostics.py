"""Diagnostic plots: coverage against Eq. (1), route availability, time CDFs, missed targets.

Each function returns a matplotlib Figure and, given ``path``, also saves it (PNG at 150 dpi).
The per-run records are those of ``swarmscout.simulate`` (see docs/dev/contracts.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from ..errors import SwarmscoutError  # noqa: E402
from ..outputs import check_output  # noqa: E402
from ..paper.analytic import ideal_mobile  # noqa: E402
from ..recording import Recording  # noqa: E402
from ._common import COLORS, coverage_first_time, covered_fraction  # noqa: E402

STYLE = {
    "font.size": 11, "axes.titlesize": 12, "axes.labelsize": 11, "legend.fontsize": 9.5,
    "axes.grid": True, "grid.alpha": 0.3, "axes.spines.top": False, "axes.spines.right": False,
}


def _finish(fig: Figure, path: str | Path | None) -> Figure:
    if path is not None:
        fig.savefig(check_output(path, "-o/--output"), dpi=150)
    return fig


def _as_list(recordings: Recording | Sequence[Recording]) -> list[Recording]:
    recs = [recordings] if isinstance(recordings, Recording) else list(recordings)
    if not recs:
        raise SwarmscoutError("no recording to plot", "give at least one --recording FILE.npz or a scenario")
    return recs


def ideal_coverage(scenario: dict[str, Any], t: np.ndarray) -> np.ndarray:
    """Eq. (1), the ideal mobile network: ``1 - exp(-N (pi r^2 + 2 r E[V] t) / A)``.

    Uses ``swarmscout.paper.analytic.ideal_mobile``, else (should it refuse) the formula inline.
    """
    t = np.asarray(t, dtype=float)
    n, r, side = scenario["drones"], scenario["sensing_range"], scenario["area_side"]
    ev = scenario["speed"] if scenario.get("speed_model", "fixed") == "fixed" else scenario["speed"] / 2.0
    if scenario.get("planner") == "static":
        ev = 0.0
    try:
        out = np.asarray(ideal_mobile(t, n, sensing_range=r, mean_speed=ev, area_side=side), dtype=float)
        if out.shape == t.shape:
            return out
    except (TypeError, ValueError):
        pass
    return 1.0 - np.exp(-n * (math.pi * r * r + 2.0 * r * ev * t) / (side * side))


def coverage_plot(recordings: Recording | Sequence[Recording], *, cells: int = 160,
                  path: str | Path | None = None) -> Figure:
    """Covered fraction of the area over time (each run, their mean) against Eq. (1)."""
    recs = _as_list(recordings)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
        t = np.linspace(0.0, max(float(r.times[-1]) for r in recs), 400)
        curves = np.array([np.where(t <= r.times[-1] + 1e-9, covered_fraction(coverage_first_time(r, cells), t), np.nan)
                           for r in recs])  # a run's curve stops where its recording ends
        for k, c in enumerate(curves):
            ax.plot(t, c, color=COLORS["coverage"], lw=0.8, alpha=0.35, label="runs" if k == 0 else None)
        if len(recs) > 1:
            with np.errstate(all="ignore"):
                mean = np.nanmean(curves, axis=0)  # over the runs still recorded at t
            ax.plot(t, mean, color=COLORS["coverage"], lw=2.2, label=f"mean of {len(recs)} runs (recorded ones)")
        ax.plot(t, ideal_coverage(recs[0].scenario, t), color=COLORS["ideal"], ls="--", lw=1.6,
                label="ideal mobile network, Eq. (1)")
        sc = recs[0].scenario
        ax.set(xlabel="time t (s)", ylabel="covered fraction of the area", ylim=(0, 1.02), xlim=(0, t[-1]),
               title=f"Coverage: {sc.get('planner')} planner, N = {sc.get('drones')}, r = {sc.get('sensing_range'):g} m")
        ax.legend(loc="lower right")
    return _finish(fig, path)


def route_fraction(rec: Recording) -> tuple[np.ndarray, np.ndarray]:
    """(decision times, fraction of drones with a route to the BS at each)."""
    return rec.times[rec.decision_frames], (rec.hops >= 0).mean(axis=1)


def routes_plot(recordings: Recording | Sequence[Recording], *, path: str | Path | None = None) -> Figure:
    """Fraction of drones with a multi-hop route to the BS over time."""
    recs = _as_list(recordings)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
        for k, r in enumerate(recs):
            t, frac = route_fraction(r)
            ax.plot(t, frac, color=COLORS["drone"], lw=0.8 if len(recs) > 1 else 1.6,
                    alpha=0.4 if len(recs) > 1 else 1.0, label="runs" if k == 0 else None)
        if len(recs) > 1 and len({len(r.decision_frames) for r in recs}) == 1:
            t, _ = route_fraction(recs[0])
            mean = np.mean([route_fraction(r)[1] for r in recs], axis=0)
            ax.plot(t, mean, color=COLORS["drone"], lw=2.2, label=f"mean of {len(recs)} runs")
        sc = recs[0].scenario
        ax.set(xlabel="time t (s)", ylabel="fraction of drones with a route to the BS", ylim=(0, 1.02),
               title=f"Connectivity: {sc.get('planner')} planner, N = {sc.get('drones')}, "
                     f"r_c = {sc.get('comm_range'):g} m")
        ax.legend(loc="upper right")
    return _finish(fig, path)


def _records_for(records: pd.DataFrame, td: float | None) -> pd.DataFrame:
    missing = {"t_detect", "t_notify"} - set(records.columns)
    if missing:
        raise SwarmscoutError(f"records lack column(s) {', '.join(sorted(missing))}",
                              "give the per-run records a sweep writes (records.parquet)")
    if "t_d" in records.columns:
        tds = np.unique(records["t_d"].to_numpy(float))
        pick = td if td is not None and np.any(np.isclose(tds, td)) else tds[-1]
        records = records[np.isclose(records["t_d"].to_numpy(float), pick)]
    if records.empty:
        raise SwarmscoutError("the records hold no run", "run a sweep first")
    return records


def cdf_plot(records: pd.DataFrame, *, td: float | None = None, path: str | Path | None = None) -> Figure:
    """Empirical CDFs of the detection and notification times (from the target's start) over all runs.

    The curves end below 1 where some runs never detect or never notify: the value at ``t_d`` is
    P(t_detect <= t_d) and P(t_notify <= t_d) (p_success).
    """
    rec = _records_for(records, td)
    n = len(rec)
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
        horizon = td if td is not None else float(np.nanmax(rec[["t_detect", "t_notify"]].to_numpy(float), initial=1.0))
        for col, color, name in (("t_detect", COLORS["detect"], "detection"), ("t_notify", COLORS["notify"], "notification")):
            v = np.sort(rec[col].to_numpy(float))
            v = v[np.isfinite(v)]
            x = np.r_[0.0, v, max(horizon, v[-1] if len(v) else 0.0)]
            y = np.r_[0.0, np.arange(1, len(v) + 1) / n, len(v) / n]
            ax.step(x, y, where="post", color=color, lw=1.8, label=f"{name} time")
        if td is not None:
            ax.axvline(td, color="0.4", ls=":", lw=1.2, label=f"t_d = {td:g} s")
        ax.set(xlabel="time from the target's appearance (s)", ylabel="fraction of runs", ylim=(0, 1.02),
               xlim=(0, horizon), title=f"Detection and notification times ({n} runs)")
        ax.legend(loc="lower right")
    return _finish(fig, path)


def missed_heatmap(records: pd.DataFrame, *, td: float, area_side: float = 4000.0, bins: int | None = None,
                   path: str | Path | None = None) -> Figure:
    """Where the target was missed: share of runs per cell with no notification by ``t_d``.

    ``bins`` per side defaults to about sqrt(runs / 8) (4 to 24); grey cells hold no run.
    """
    rec = _records_for(records, td)
    bins = bins or int(np.clip(round(math.sqrt(len(rec) / 8.0)), 4, 24))
    missing = {"target_x", "target_y"} - set(rec.columns)
    if missing:
        raise SwarmscoutError(f"records lack column(s) {', '.join(sorted(missing))}")
    x, y = rec["target_x"].to_numpy(float), rec["target_y"].to_numpy(float)
    tn = rec["t_notify"].to_numpy(float)
    missed = ~(tn <= td)  # NaN counts as missed
    edges = np.linspace(0.0, area_side, bins + 1)
    total, _, _ = np.histogram2d(x, y, bins=[edges, edges])
    miss, _, _ = np.histogram2d(x[missed], y[missed], bins=[edges, edges])
    with np.errstate(invalid="ignore", divide="ignore"):
        share = np.where(total > 0, miss / total, np.nan)
    with plt.rc_context({**STYLE, "axes.grid": False}):
        fig, ax = plt.subplots(figsize=(5.8, 4.8), layout="constrained")
        cmap = plt.get_cmap("magma_r").with_extremes(bad="0.85")
        im = ax.imshow(share.T, origin="lower", extent=(0, area_side, 0, area_side), cmap=cmap,
                       vmin=0, vmax=1, interpolation="nearest")
        ax.plot(area_side / 2, area_side / 2, marker="s", color=COLORS["bs"], ms=8, ls="", label="base station")
        fig.colorbar(im, ax=ax, label=f"share of targets not notified by t_d = {td:g} s")
        ax.set(xlabel="target x (m)", ylabel="target y (m)", aspect="equal",
               title=f"Missed targets: {int(missed.sum())} of {len(rec)} runs")
        ax.legend(loc="upper right", fontsize=8)
    return _finish(fig, path)
