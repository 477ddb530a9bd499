#!/usr/bin/env python
"""How much each [chosen] reading of docs/model.md moves the results (docs/reproduction.md).

Every reading is one sweep (coverage and connectivity x N_m in {6, 15, 26, 40}, r_c = 1000 m,
t_d in {300, 2400} s, 2000 runs), run through swarmscout.sweep into a resumable folder
OUT/<reading>/. The script writes OUT/sensitivity.csv (every metric with its interval) and
OUT/sensitivity.md (the table of docs/reproduction.md), and prints the table.

    python scripts/sensitivity.py [--runs 2000] [--out results/sensitivity] [--only name,name]

Only one field (or the pair speed_model + speed) changes per reading; everything else is the
default of docs/model.md.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import pandas as pd

from swarmscout import sweep

#: name -> (scenario fields changed, planners affected, what it is)
READINGS: dict[str, tuple[dict, tuple[str, ...], str]] = {
    "default": ({}, ("coverage", "connectivity"), "docs/model.md defaults"),
    "speed_uniform_5": ({"speed_model": "uniform", "speed": 5.0}, ("coverage", "connectivity"),
                        "speed U[0, 5] m/s per drone"),
    "speed_uniform_10": ({"speed_model": "uniform", "speed": 10.0}, ("coverage", "connectivity"),
                         "speed U[0, 10] m/s per drone"),
    "target_start_uniform": ({"target_start": "uniform"}, ("coverage", "connectivity"),
                             "target appears at U[0, T - t_d]"),
    "time_step_0.05": ({"time_step": 0.05}, ("coverage", "connectivity"), "t_i = 0.05 s"),
    "time_step_0.2": ({"time_step": 0.2}, ("coverage", "connectivity"), "t_i = 0.2 s"),
    "time_step_0.5": ({"time_step": 0.5}, ("coverage", "connectivity"), "t_i = 0.5 s"),
    "info_component": ({"info": "component"}, ("coverage", "connectivity"), "info shared in the component"),
    "coverage_neighbors_sensing": ({"coverage_neighbor_range": "sensing"}, ("coverage",),
                                   "coverage neighbours within r = 500 m"),
    "bs_range_500": ({"bs_range": 500.0}, ("coverage", "connectivity"), "r_bs = 500 m"),
    "bs_range_2000": ({"bs_range": 2000.0}, ("coverage", "connectivity"), "r_bs = 2000 m"),
    "decision_every_increment": ({"decision_every": "increment"}, ("coverage", "connectivity"),
                                 "decisions at every t_i"),
}
DRONES = [6, 15, 26, 40]
TD = [300.0, 2400.0]
COMM_RANGE = 1000.0

#: The paper's quantitative statements at r_c = 1000 m, t_d = 2400 s (docs/model.md section 11,
#: claims 4 and 5): (planner, N_m, metric, the paper's value).
PAPER_TARGETS = [
    ("coverage", 15, "p_detect", 1.0),
    ("connectivity", 15, "p_detect", 0.9),
    ("coverage", 40, "p_notify_immediate", 1.0),
    ("connectivity", 15, "p_notify_immediate", 1.0),
    ("connectivity", 6, "p_notify_immediate", 1.0),
]

COLUMNS = [("p_detect", 300.0), ("p_detect", 2400.0), ("p_notify_immediate", 2400.0), ("p_notify", 2400.0),
           ("time_detect", 2400.0), ("time_mission", 2400.0)]


def run(name: str, runs: int, out: Path, seed: int, progress: bool) -> pd.DataFrame:
    fields, planners, _ = READINGS[name]
    data = {
        "sweep": {"name": f"sensitivity-{name}", "runs": runs, "seed": seed, "target_durations": TD},
        "scenario": {"planner": list(planners), "drones": DRONES, "comm_range": COMM_RANGE, **fields},
    }
    res = sweep(data, out=out / name, progress=progress)
    agg = res.aggregate.drop(columns=["point"])
    agg.insert(0, "reading", name)
    return agg


def cell(row: pd.Series, metric: str) -> str:
    v, lo, hi = row[metric], row[f"{metric}_lo"], row[f"{metric}_hi"]
    if not math.isfinite(v):
        return "-"
    if metric.startswith("p_"):
        return f"{v:.3f} [{lo:.3f}, {hi:.3f}]"
    return f"{v:.0f} [{lo:.0f}, {hi:.0f}]"


def distance(agg: pd.DataFrame, reading: str) -> float:
    """Mean |ours - paper| over PAPER_TARGETS (NaN if a point is missing)."""
    errs = []
    for planner, n, metric, target in PAPER_TARGETS:
        # a reading that does not touch this planner leaves it at the default
        source = reading if planner in READINGS[reading][1] else "default"
        sel = agg[(agg["reading"] == source) & (agg["planner"] == planner) & (agg["drones"] == n) & (agg["t_d"] == 2400.0)]
        if sel.empty:
            return math.nan
        errs.append(abs(float(sel[metric].iloc[0]) - target))
    return sum(errs) / len(errs)


def markdown(agg: pd.DataFrame) -> str:
    heads = [f"{m} @ {td:g} s" for m, td in COLUMNS]
    lines = ["| reading | planner | N_m | " + " | ".join(heads) + " |", "| --- " * (3 + len(heads)) + "|"]
    for name in [r for r in READINGS if r in set(agg["reading"])]:
        for planner in ("coverage", "connectivity"):
            for n in DRONES:
                sub = agg[(agg["reading"] == name) & (agg["planner"] == planner) & (agg["drones"] == n)]
                if sub.empty:
                    continue
                cells = []
                for metric, td in COLUMNS:
                    r = sub[sub["t_d"] == td]
                    cells.append(cell(r.iloc[0], metric) if not r.empty else "-")
                lines.append(f"| {name} | {planner} | {n} | " + " | ".join(cells) + " |")
    lines += ["", "Distance to the paper's numbers (mean |ours - paper| over "
              + ", ".join(f"{p} {m} at N={n} (paper {t:g})" for p, n, m, t in PAPER_TARGETS) + "):", "",
              "| reading | what | distance |", "| --- | --- | --- |"]
    for name in [r for r in READINGS if r in set(agg["reading"])]:
        d = distance(agg, name)
        lines.append(f"| {name} | {READINGS[name][2]} | {'-' if not math.isfinite(d) else f'{d:.3f}'} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("results/sensitivity"))
    ap.add_argument("--only", default="", help="comma-separated readings (default: all)")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    names = [n for n in args.only.split(",") if n] or list(READINGS)
    unknown = [n for n in names if n not in READINGS]
    if unknown:
        print(f"error: unknown readings {unknown}; known: {', '.join(READINGS)}", file=sys.stderr)
        return 2
    if "default" not in names:
        names.insert(0, "default")
    parts = []
    for name in names:
        t0 = time.perf_counter()
        parts.append(run(name, args.runs, args.out, args.seed, not args.quiet))
        print(f"{name}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    agg = pd.concat(parts, ignore_index=True)
    args.out.mkdir(parents=True, exist_ok=True)
    agg.to_csv(args.out / "sensitivity.csv", index=False)
    text = markdown(agg)
    (args.out / "sensitivity.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
