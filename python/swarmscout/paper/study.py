"""The study the paper announced: does a weighted blend of coverage and connectivity planning
(or detect-then-deliver) beat both of the paper's schemes, and where?

Two sweeps share one seed, so every planner flies against the same targets (common random
numbers). Each run's success (notified within t_d) can then be compared run by run: the
difference of two planners' success probabilities gets a paired interval, much narrower than
two independent Wilson intervals.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import pandas as pd

from ..metrics import mean_interval, summarize
from ..outputs import check_output, make_output_folder
from ..sweeps import sweep

DRONES: tuple[int, ...] = (6, 10, 15, 26, 40)
COMM_RANGES: tuple[float, ...] = (500.0, 1000.0, 2000.0)
WEIGHTS: tuple[float, ...] = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)
TARGET_DURATIONS: tuple[float, ...] = (300.0, 600.0, 1200.0, 2400.0)
QUICK = dict(drones=(6, 15, 26), comm_ranges=(500.0, 1000.0), weights=(0.25, 0.5, 0.75), runs=200)


@dataclass
class StudyResult:
    records: pd.DataFrame  # one row per (point, run), with a `label` column per planner setting
    aggregate: pd.DataFrame  # summarize per (label, drones, comm_range, t_d)
    table: pd.DataFrame  # per (drones, comm_range, t_d): best settings and paired differences
    out: Path | None


def _label(row: pd.Series) -> str:
    if row["planner"] == "hybrid":
        return f"hybrid w={row['hybrid_weight']:.2f}"
    return str(row["planner"])


def run_study(
    runs: int = 2000,
    seed: int = 1,
    out: str | Path | None = "results/hybrid",
    drones: Sequence[int] = DRONES,
    comm_ranges: Sequence[float] = COMM_RANGES,
    weights: Sequence[float] = WEIGHTS,
    target_durations: Sequence[float] = TARGET_DURATIONS,
    backend: str = "local",
    progress: bool = True,
) -> StudyResult:
    """Run the study's two sweeps (resumable under ``out``) and compare the planners."""
    out_path = Path(out) if out is not None else None
    common = {"drones": list(drones), "comm_range": list(comm_ranges)}
    sweeps = {
        "schemes": {"planner": ["coverage", "connectivity", "detect_then_deliver"], **common},
        "hybrid": {"planner": "hybrid", "hybrid_weight": list(weights), **common},
    }
    parts = []
    for name, scen in sweeps.items():
        spec = {"sweep": {"name": f"study-{name}", "runs": runs, "seed": seed,
                          "target_durations": list(target_durations)}, "scenario": scen}
        res = sweep(spec, out=(out_path / name) if out_path else None, backend=backend, progress=progress)
        rec = res.records.copy()
        if "planner" not in rec:
            rec["planner"] = scen["planner"]
        if "hybrid_weight" not in rec:
            rec["hybrid_weight"] = np.nan
        parts.append(rec)
    records = pd.concat(parts, ignore_index=True)
    records["label"] = records.apply(_label, axis=1)
    aggregate = summarize_labels(records, target_durations)
    table = compare(records, target_durations)
    if out_path:
        make_output_folder(out_path)
        aggregate.to_csv(check_output(out_path / "aggregate.csv", "--out"), index=False)
        table.to_csv(check_output(out_path / "comparison.csv", "--out"), index=False)
    return StudyResult(records, aggregate, table, out_path)


def summarize_labels(records: pd.DataFrame, target_durations: Sequence[float]) -> pd.DataFrame:
    rows = []
    for (label, n, rc), g in records.groupby(["label", "drones", "comm_range"], sort=True):
        s = summarize(g, list(target_durations))
        s.insert(0, "comm_range", rc)
        s.insert(0, "drones", n)
        s.insert(0, "label", label)
        rows.append(s)
    return pd.concat(rows, ignore_index=True)


def paired_difference(a: np.ndarray, b: np.ndarray) -> tuple[float, float, float]:
    """Mean of a - b over paired runs (booleans), with a 95% normal interval."""
    mean, lo, hi, _ = mean_interval(a.astype(float) - b.astype(float))
    return (mean, lo, hi)


def compare(records: pd.DataFrame, target_durations: Sequence[float]) -> pd.DataFrame:
    """Per (drones, comm_range, t_d): each scheme's success probability, the best hybrid weight,
    and the paired difference of the best hybrid and of detect-then-deliver against the better
    of the paper's two schemes."""
    rows = []
    for (n, rc), g in records.groupby(["drones", "comm_range"], sort=True):
        by = {lab: sub.sort_values("run") for lab, sub in g.groupby("label")}
        for td in target_durations:
            succ = {lab: (sub["t_notify"] <= td).to_numpy() for lab, sub in by.items()}
            tmis = {lab: sub.loc[sub["t_notify"] <= td, "t_notify"].mean() for lab, sub in by.items()}
            p = {lab: v.mean() for lab, v in succ.items()}
            hybrids = {lab: v for lab, v in p.items() if lab.startswith("hybrid")}
            best_h = max(hybrids, key=lambda k: (hybrids[k], -abs(float(k.split("=")[1]) - 0.5))) if hybrids else None
            paper_best = "coverage" if p.get("coverage", 0) >= p.get("connectivity", 0) else "connectivity"
            row: dict[str, Any] = {"drones": n, "comm_range": rc, "t_d": td}
            for lab in ("coverage", "connectivity", "detect_then_deliver"):
                row[f"p_{lab}"] = p.get(lab, math.nan)
                row[f"time_{lab}"] = tmis.get(lab, math.nan)
            row["paper_best"] = paper_best
            if best_h:
                row["best_w"] = float(best_h.split("=")[1])
                row["p_best_hybrid"] = p[best_h]
                row["time_best_hybrid"] = tmis[best_h]
                d, lo, hi = paired_difference(succ[best_h], succ[paper_best])
                row.update(hybrid_gain=d, hybrid_gain_lo=lo, hybrid_gain_hi=hi)
            if "detect_then_deliver" in succ:
                d, lo, hi = paired_difference(succ["detect_then_deliver"], succ[paper_best])
                row.update(dtd_gain=d, dtd_gain_lo=lo, dtd_gain_hi=hi)
            top = max(p.values())
            leaders = sorted(lab for lab, v in p.items() if v == top)
            row["winner"] = leaders[0] if len(leaders) == 1 else f"tie ({len(leaders)} settings at {top:.3f})"
            rows.append(row)
    return pd.DataFrame(rows)


def figure_weights(aggregate: pd.DataFrame, t_d: float, metric: str = "p_success"):
    """p_success (or another metric) against the weight w, one panel per r_c, a line per N_m;
    w = 0 is connectivity-based and w = 1 coverage-based; detect-then-deliver as a marker."""
    import matplotlib.pyplot as plt

    a = aggregate[aggregate["t_d"] == t_d].copy()
    ranges = sorted(a["comm_range"].unique())
    fig, axes = plt.subplots(1, len(ranges), figsize=(3.3 * len(ranges), 3.0), sharey=True, squeeze=False)
    colours = plt.cm.viridis(np.linspace(0, 0.9, a["drones"].nunique()))
    for ax, rc in zip(axes[0], ranges):
        for col, n in zip(colours, sorted(a["drones"].unique())):
            g = a[(a["comm_range"] == rc) & (a["drones"] == n)]
            w = g["label"].map(lambda s: 1.0 if s == "coverage" else 0.0 if s == "connectivity"
                               else float(s.split("=")[1]) if s.startswith("hybrid") else math.nan)
            line = g.assign(w=w).dropna(subset=["w"]).sort_values("w")
            ax.plot(line["w"], line[metric], "-o", ms=3, color=col, label=f"N_m = {n}")
            ax.fill_between(line["w"], line[f"{metric}_lo"], line[f"{metric}_hi"], color=col, alpha=0.15, lw=0)
            dtd = g[g["label"] == "detect_then_deliver"]
            if len(dtd):
                ax.plot([1.05], dtd[metric], marker="*", ms=8, color=col, clip_on=False)
        ax.set_title(f"r_c = {rc:g} m", fontsize=9)
        ax.set_xlabel("hybrid weight w (0 = connectivity, 1 = coverage)", fontsize=8)
        ax.set_xlim(-0.03, 1.1)
        ax.grid(alpha=0.3)
    unit = "" if metric.startswith("p_") else " (s)"
    axes[0][0].set_ylabel(f"{metric}{unit}, t_d = {t_d:g} s")
    axes[0][-1].legend(fontsize=7, loc="best")
    fig.suptitle("lines: hybrid planner; bands: 95% intervals; stars at the right: detect-then-deliver", fontsize=8)
    fig.tight_layout()
    return fig


def write_figures(result: StudyResult, out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    import matplotlib.pyplot as plt

    for td in sorted(result.aggregate["t_d"].unique()):
        for metric in ("p_success", "time_mission"):
            fig = figure_weights(result.aggregate, td, metric)
            p = out / f"hybrid_{metric}_td{td:g}.png"
            fig.savefig(check_output(p, "--out"), dpi=150)
            plt.close(fig)
            paths.append(p)
    return paths
