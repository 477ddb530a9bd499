"""The paper's Figures 3-6 (docs/model.md section 10) drawn from the aggregate table.

Each ``figureN(agg)`` returns a matplotlib Figure and a tidy table of every plotted value
(columns [`DATA_COLUMNS`][swarmscout.paper.figures.DATA_COLUMNS]); [`write_figure`][swarmscout.paper.figures.write_figure] saves PNG, PDF and CSV.

Reading of the paper. The coverage planner's neighbours are the drones within ``r_c``
(docs/model.md section 5, default ``coverage_neighbor_range = "comm"``), so coverage-based
detection depends on ``r_c`` too, and coverage-based notification certainly does ("the
notification performance of the coverage-based model is limited by the transmission range").
The paper's text names ``r_c = {500, 1000, 2000}`` for Fig. 3 without saying whether the
coverage curves are drawn per ``r_c``; we draw them per ``r_c`` (line style) in every figure, so
nothing is hidden. The static network's detection does not depend on ``r_c`` (one simulated
curve), its notification does (one curve per ``r_c`` in Fig. 5).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from ..errors import SwarmscoutError
from ..outputs import check_output, make_output_folder
from .analytic import ideal_mobile, static_border_corrected, static_eq1
from .grid import FIG3_DRONES, FIG4_TD, FIG56_TD, baseline_params

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = [
    "DATA_COLUMNS",
    "FIGURE_FUNCTIONS",
    "figure3",
    "figure4",
    "figure5",
    "figure6",
    "write_figure",
]

#: Columns of every figure's CSV (long format: one row per plotted value).
DATA_COLUMNS: tuple[str, ...] = (
    "figure", "panel", "curve", "source", "planner", "comm_range", "drones", "t_d",
    "metric", "value", "lo", "hi", "n",
)

# --- style: one colour per planner (and baseline), one line style per r_c -------------------
COLORS = {
    "coverage": "#1f77b4",
    "connectivity": "#d62728",
    "static": "#2ca02c",
    "ideal": "#000000",
    "static_eq1": "#7f7f7f",
    "static_border": "#2ca02c",
}
LINESTYLES = {500.0: ":", 1000.0: "--", 2000.0: "-"}
MARKERS = {"coverage": "o", "connectivity": "s", "static": "^"}
METRIC_LABELS = {
    "p_detect": "Probability of detection",
    "p_notify_immediate": "P(immediate notification)",
    "p_notify_later": "P(later notification)",
    "p_notify": "P(notification)",
    "time_detect": "Time to detect (s)",
    "time_notify": "Time to notify (s)",
    "time_mission": "Mission time (s)",
}
TD_LABEL = r"Target duration $t_d$ (s)"
N_LABEL = r"Number of drones $N_m$"


# ------------------------------------------------------------------------------------------
# Selecting data


def _check_table(agg: pd.DataFrame) -> None:
    missing = [c for c in ("planner", "drones", "comm_range", "t_d") if c not in agg.columns]
    if missing:
        raise SwarmscoutError(
            f"the aggregate table lacks the columns {missing}",
            "pass the table of reproduce.run_sweeps (or OUT/aggregate.csv of `swarmscout reproduce`)",
        )


def _nearest(values: Sequence[float], target: float) -> float:
    arr = np.asarray(sorted(set(float(v) for v in values)))
    return float(arr[np.argmin(np.abs(arr - target))])


def _rows(agg: pd.DataFrame, planner: str, **eq: float) -> pd.DataFrame:
    sel = agg["planner"] == planner
    for k, v in eq.items():
        sel &= np.isclose(agg[k].astype(float), float(v))
    return agg[sel]


def _td_or_fail(agg: pd.DataFrame, td: float, figure: str) -> float:
    tds = sorted(agg["t_d"].astype(float).unique())
    if not any(math.isclose(t, td) for t in tds):
        raise SwarmscoutError(
            f"figure {figure} needs t_d = {td:g} s, which the aggregate table does not hold",
            f"run the sweeps with target durations that include {td:g} s (it has {tds[:5]}...)",
        )
    return td


def _data_row(figure: str, panel: str, curve: str, source: str, planner: str, comm_range: float,
              drones: float, t_d: float, metric: str, value: float, lo: float, hi: float, n: float) -> dict[str, Any]:
    return dict(zip(DATA_COLUMNS, (figure, panel, curve, source, planner, comm_range, drones, t_d,
                                   metric, value, lo, hi, n)))


def _sim_rows(sub: pd.DataFrame, figure: str, panel: str, curve: str, planner: str, metric: str) -> list[dict[str, Any]]:
    out = []
    for _, r in sub.iterrows():
        out.append(_data_row(figure, panel, curve, "simulation", planner, float(r["comm_range"]), float(r["drones"]),
                             float(r["t_d"]), metric, float(r[metric]), float(r[f"{metric}_lo"]),
                             float(r[f"{metric}_hi"]), float(r[f"{metric}_n"])))
    return out


def _rc_label(rc: float) -> str:
    return f"$r_c$ = {rc:g} m"


# ------------------------------------------------------------------------------------------
# Plotting helpers


def _style() -> dict[str, Any]:
    return {
        "font.size": 8,
        "axes.labelsize": 8,
        "axes.titlesize": 8.5,
        "legend.fontsize": 7,
        "xtick.labelsize": 7.5,
        "ytick.labelsize": 7.5,
        "lines.linewidth": 1.3,
        "axes.grid": True,
        "grid.alpha": 0.3,
        "grid.linewidth": 0.5,
        "savefig.dpi": 200,
        "pdf.fonttype": 42,
    }


def _new_figure(panels: int, height: float = 2.35):
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    with plt.rc_context(_style()):
        fig, axes = plt.subplots(panels, 1, figsize=(3.5, height * panels + 0.95), squeeze=False)
    return fig, [ax for row in axes for ax in row]


def _plot_sim(ax, x: np.ndarray, y: np.ndarray, lo: np.ndarray, hi: np.ndarray, planner: str,
              comm_range: float | None, label: str, markevery: int | None = None) -> None:
    color = COLORS[planner]
    ls = LINESTYLES.get(float(comm_range), "-") if comm_range is not None else "-"
    order = np.argsort(x)
    x, y, lo, hi = x[order], y[order], lo[order], hi[order]
    ax.fill_between(x, lo, hi, color=color, alpha=0.15, linewidth=0)
    ax.plot(x, y, color=color, linestyle=ls, label=label, marker=MARKERS[planner], markersize=2.6,
            markevery=markevery if markevery else max(1, len(x) // 10))


def _finish(fig, axes, legend_cols: int = 2) -> None:
    import matplotlib.pyplot as plt

    with plt.rc_context(_style()):
        handles, labels = axes[0].get_legend_handles_labels()
        seen: dict[str, Any] = {}
        for ax in axes:
            for h, lab in zip(*ax.get_legend_handles_labels()):
                seen.setdefault(lab, h)
        handles, labels = list(seen.values()), list(seen.keys())
        rows = math.ceil(len(labels) / legend_cols)
        fig.legend(handles, labels, loc="lower center", ncol=legend_cols, frameon=False,
                   fontsize=7, handlelength=2.6, columnspacing=1.0, borderaxespad=0.2)
        legend_h = 0.135 * rows + 0.08  # inches
        fig.tight_layout(rect=(0, legend_h / fig.get_figheight(), 1, 1), h_pad=0.8)
        for ax in axes:
            for item in [ax.xaxis.label, ax.yaxis.label, ax.title]:
                item.set_fontsize(8)
            ax.tick_params(labelsize=7.5)


def _detect_panel(ax, agg: pd.DataFrame, rows: list[dict[str, Any]], figure: str, panel: str, x_axis: str,
                  fixed: dict[str, float], x_analytic: np.ndarray, base: dict[str, float]) -> None:
    """The p_detect curves of Figs 3-4: coverage and connectivity per r_c, ideal, static."""
    metric = "p_detect"
    for planner in ("coverage", "connectivity"):
        for rc in sorted(agg.loc[agg["planner"] == planner, "comm_range"].unique()):
            sub = _rows(agg, planner, comm_range=rc, **fixed).sort_values(x_axis)
            if sub.empty:
                continue
            curve = f"{planner}, {_rc_label(rc)}"
            _plot_sim(ax, sub[x_axis].to_numpy(float), sub[metric].to_numpy(float), sub[f"{metric}_lo"].to_numpy(float),
                      sub[f"{metric}_hi"].to_numpy(float), planner, rc, curve)
            rows += _sim_rows(sub, figure, panel, curve, planner, metric)
    # ideal mobile network, Eq. (1)
    if x_axis == "t_d":
        n = fixed["drones"]
        y = ideal_mobile(x_analytic, n, base["sensing_range"], base["mean_speed"], base["area_side"])
        ts, ns = x_analytic, np.full_like(x_analytic, n)
    else:
        td = fixed["t_d"]
        y = ideal_mobile(td, x_analytic, base["sensing_range"], base["mean_speed"], base["area_side"])
        ts, ns = np.full_like(x_analytic, td, dtype=float), x_analytic
    ax.plot(x_analytic, y, color=COLORS["ideal"], linewidth=1.0, label="ideal mobile, Eq. (1)")
    rows += [_data_row(figure, panel, "ideal mobile, Eq. (1)", "analytic", "ideal", math.nan, float(a), float(b), metric,
                       float(v), math.nan, math.nan, math.nan) for a, b, v in zip(ns, ts, y)]
    # static network: analytic (Eq. (1) at t = 0 and border-corrected), then simulated
    ns_static = ns if x_axis == "drones" else np.array([fixed["drones"]], dtype=float)
    eq1 = static_eq1(ns_static, base["sensing_range"], base["area_side"])
    border = static_border_corrected(ns_static, base["sensing_range"], base["area_side"])
    if x_axis == "t_d":
        eq1 = np.full_like(x_analytic, float(eq1[0]))
        border = np.full_like(x_analytic, float(border[0]))
    ax.plot(x_analytic, eq1, color=COLORS["static_eq1"], linestyle="-.", linewidth=1.0, label="static, Eq. (1) at t = 0")
    ax.plot(x_analytic, border, color=COLORS["static_border"], linestyle="-.", linewidth=1.0,
            label="static, border-corrected")
    for curve, vals in (("static, Eq. (1) at t = 0", eq1), ("static, border-corrected", border)):
        rows += [_data_row(figure, panel, curve, "analytic", "static", math.nan, float(a), float(b), metric, float(v),
                           math.nan, math.nan, math.nan) for a, b, v in zip(ns, ts, vals)]
    # simulated static: p_detect does not depend on r_c (same placements); draw r_c = 1000 m or the first
    static = agg[agg["planner"] == "static"]
    if not static.empty:
        rc = _nearest(static["comm_range"].unique(), 1000.0)
        sub = _rows(agg, "static", comm_range=rc, **fixed).sort_values(x_axis)
        if not sub.empty:
            x = sub[x_axis].to_numpy(float)
            y = sub[metric].to_numpy(float)
            lo, hi = sub[f"{metric}_lo"].to_numpy(float), sub[f"{metric}_hi"].to_numpy(float)
            ax.errorbar(x, y, yerr=[y - lo, hi - y], color=COLORS["static"], linestyle="none", marker="^",
                        markersize=3, elinewidth=0.7, capsize=1.5, label="static, simulated",
                        errorevery=max(1, len(x) // 10) if x_axis == "t_d" else 1,
                        markevery=max(1, len(x) // 10) if x_axis == "t_d" else 1)
            rows += _sim_rows(sub, figure, panel, "static, simulated", "static", metric)
    ax.set_ylim(0, 1.02)
    ax.set_ylabel(METRIC_LABELS[metric])


# ------------------------------------------------------------------------------------------
# The four figures. Each returns (matplotlib Figure, tidy DataFrame with DATA_COLUMNS).


def figure3(agg: pd.DataFrame, drones: Sequence[int] = FIG3_DRONES, scenario: Any = None) -> tuple["Figure", pd.DataFrame]:
    """Fig. 3: p_detect vs t_d, one panel per N_m (6 and 26).

    ``scenario``: the fields the sweeps were run with (for the analytic curves; default docs/model.md's).
    """
    base = baseline_params(scenario)
    _check_table(agg)
    have = set(int(n) for n in agg["drones"].unique())
    panels = [int(n) for n in drones if int(n) in have]
    if not panels:
        raise SwarmscoutError(
            f"figure 3 needs N_m in {list(drones)}, which the aggregate table does not hold",
            "run the sweeps with drones 6 and 26",
        )
    fig, axes = _new_figure(len(panels))
    rows: list[dict[str, Any]] = []
    tmax = float(agg["t_d"].max())
    t = np.linspace(0.0, tmax, 201)
    for ax, n, letter in zip(axes, panels, "abcdef"):
        panel = f"N_m = {n}"
        _detect_panel(ax, agg, rows, "3", panel, "t_d", {"drones": n}, t, base)
        ax.set_xlim(0, tmax)
        ax.set_xlabel(TD_LABEL)
        ax.set_title(f"({letter}) $N_m$ = {n}")
    _finish(fig, axes)
    return fig, pd.DataFrame(rows, columns=list(DATA_COLUMNS))


def figure4(agg: pd.DataFrame, target_durations: Sequence[float] = FIG4_TD, scenario: Any = None) -> tuple["Figure", pd.DataFrame]:
    """Fig. 4: p_detect vs N_m, one panel per t_d (300 s and 2400 s); ``scenario`` as in [`figure3`][swarmscout.paper.figures.figure3]."""
    base = baseline_params(scenario)
    _check_table(agg)
    for td in target_durations:
        _td_or_fail(agg, td, "4")
    fig, axes = _new_figure(len(target_durations))
    rows: list[dict[str, Any]] = []
    nmin, nmax = int(agg["drones"].min()), int(agg["drones"].max())
    ns = np.arange(1, nmax + 1, dtype=float) if nmin > 1 else np.arange(nmin, nmax + 1, dtype=float)
    ns = ns[ns >= nmin]
    for ax, td, letter in zip(axes, target_durations, "abcdef"):
        panel = f"t_d = {td:g} s"
        _detect_panel(ax, agg, rows, "4", panel, "drones", {"t_d": td}, ns, base)
        ax.set_xlim(0, nmax + 1)
        ax.set_xlabel(N_LABEL)
        ax.set_title(f"({letter}) $t_d$ = {td:g} s")
    _finish(fig, axes)
    return fig, pd.DataFrame(rows, columns=list(DATA_COLUMNS))


def _vs_drones(agg: pd.DataFrame, figure: str, metrics: Sequence[str], td: float, static_in: Sequence[str],
               ylim: tuple[float, float] | None) -> tuple["Figure", pd.DataFrame]:
    _check_table(agg)
    _td_or_fail(agg, td, figure)
    fig, axes = _new_figure(len(metrics))
    rows: list[dict[str, Any]] = []
    nmax = int(agg["drones"].max())
    for ax, metric, letter in zip(axes, metrics, "abcdef"):
        panel = f"({letter}) {metric}"
        planners = ["coverage", "connectivity"] + (["static"] if metric in static_in else [])
        for planner in planners:
            for rc in sorted(agg.loc[agg["planner"] == planner, "comm_range"].unique()):
                sub = _rows(agg, planner, comm_range=rc, t_d=td).sort_values("drones")
                if sub.empty:
                    continue
                curve = f"{planner}, {_rc_label(rc)}"
                _plot_sim(ax, sub["drones"].to_numpy(float), sub[metric].to_numpy(float),
                          sub[f"{metric}_lo"].to_numpy(float), sub[f"{metric}_hi"].to_numpy(float), planner, rc, curve)
                rows += _sim_rows(sub, figure, panel, curve, planner, metric)
        ax.set_xlim(0, nmax + 1)
        if ylim is not None:
            ax.set_ylim(*ylim)
        else:
            ax.set_ylim(bottom=0)
        ax.set_xlabel(N_LABEL)
        ax.set_ylabel(METRIC_LABELS[metric])
        ax.set_title(f"({letter}) {METRIC_LABELS[metric].split(' (')[0]}, $t_d$ = {td:g} s")
    _finish(fig, axes)
    return fig, pd.DataFrame(rows, columns=list(DATA_COLUMNS))


def figure5(agg: pd.DataFrame, target_duration: float = FIG56_TD, scenario: Any = None) -> tuple["Figure", pd.DataFrame]:
    """Fig. 5: (a) p_notify_immediate (b) p_notify_later (c) p_notify vs N_m at t_d = 2400 s.

    The static network (simulated, per r_c) is drawn in (a) and (c); its later notification
    is 0 by construction (docs/model.md section 9).
    """
    return _vs_drones(agg, "5", ("p_notify_immediate", "p_notify_later", "p_notify"), target_duration,
                      static_in=("p_notify_immediate", "p_notify"), ylim=(0, 1.02))


def figure6(agg: pd.DataFrame, target_duration: float = FIG56_TD, scenario: Any = None) -> tuple["Figure", pd.DataFrame]:
    """Fig. 6: (a) time_detect (b) time_notify (c) time_mission vs N_m at t_d = 2400 s (mean, s)."""
    return _vs_drones(agg, "6", ("time_detect", "time_notify", "time_mission"), target_duration,
                      static_in=(), ylim=None)


FIGURE_FUNCTIONS: dict[str, Callable[..., tuple["Figure", pd.DataFrame]]] = {
    "3": figure3,
    "4": figure4,
    "5": figure5,
    "6": figure6,
}


def write_figure(fig: "Figure", data: pd.DataFrame, out: str | Path, name: str) -> list[Path]:
    """Write ``OUT/NAME.png``, ``.pdf`` and ``.csv``; return the paths."""
    import matplotlib.pyplot as plt

    out = Path(out)
    make_output_folder(out)
    paths = [check_output(out / f"{name}.{ext}", "--out") for ext in ("png", "pdf", "csv")]
    fig.savefig(paths[0], dpi=200)
    fig.savefig(paths[1])
    data.to_csv(paths[2], index=False)
    plt.close(fig)
    return paths
