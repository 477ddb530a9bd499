"""The grid of the paper's reproduction: planners, r_c, N_m and t_d values, and its sweeps.

One family of sweeps serves all four figures (docs/model.md section 10): for every number of
drones ``N_m`` a sweep over ``planner`` (coverage, connectivity, static) x ``comm_range``
(500, 1000, 2000 m), with the target durations of the Fig. 3 axis (50 .. 2500 s, step 50; they
include the 300 s and 2400 s of Figs 4-6). The records of a run give the metrics for every
``t_d`` at once (docs/model.md section 7), so the t_d axis costs nothing extra.

>>> sorted(reproduction_sweep(6, runs=10)["scenario"])
['comm_range', 'drones', 'planner']
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from ..errors import SwarmscoutError
from ..scenario import Scenario, make_scenario

__all__ = [
    "COMM_RANGES",
    "FIG3_DRONES",
    "FIG4_TD",
    "FIG56_TD",
    "FIGURES",
    "FULL_DRONES",
    "FULL_RUNS",
    "FULL_TD",
    "PLANNERS",
    "QUICK_DRONES",
    "QUICK_RUNS",
    "QUICK_TD",
    "baseline_params",
    "drones_for",
    "parse_figures",
    "reproduction_sweep",
]

#: Planners drawn in the figures, in legend order.
PLANNERS: tuple[str, ...] = ("coverage", "connectivity", "static")
#: The paper's transmission ranges r_c (m).
COMM_RANGES: tuple[float, ...] = (500.0, 1000.0, 2000.0)
#: N_m grid of the full reproduction (docs/model.md section 10: every N_m from 2 to 50) [chosen].
FULL_DRONES: tuple[int, ...] = tuple(range(2, 51))
#: N_m grid of ``--quick``: keeps the values the paper names (6, 15, 26, 40).
QUICK_DRONES: tuple[int, ...] = (2, 6, 10, 15, 20, 26, 33, 40, 50)
#: t_d axis of Fig. 3 (s); includes the 300 s and 2400 s of Figs 4-6.
FULL_TD: tuple[float, ...] = tuple(float(t) for t in range(50, 2501, 50))
QUICK_TD: tuple[float, ...] = tuple(float(t) for t in range(100, 2501, 100))
#: Runs per point: the paper's 2000, and ``--quick``'s.
FULL_RUNS = 2000
QUICK_RUNS = 400
#: The fixed values of the figures (docs/model.md section 10).
FIG3_DRONES: tuple[int, ...] = (6, 26)
FIG4_TD: tuple[float, ...] = (300.0, 2400.0)
FIG56_TD = 2400.0
FIGURES: tuple[str, ...] = ("3", "4", "5", "6")


def reproduction_sweep(
    drones: int,
    runs: int = FULL_RUNS,
    seed: int = 0,
    target_durations: Sequence[float] = FULL_TD,
    comm_ranges: Sequence[float] = COMM_RANGES,
    planners: Sequence[str] = PLANNERS,
    scenario: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The TOML-shaped sweep of one ``N_m``: planner x comm_range; ``scenario`` sets other fields
    (default: none, every other field at docs/model.md's default)."""
    fixed = dict(scenario or {})
    clash = sorted(set(fixed) & {"planner", "drones", "comm_range"})
    if clash:
        raise SwarmscoutError(f"reproduce varies {', '.join(clash)} itself", "set other scenario fields only")
    return {
        "sweep": {
            "name": f"reproduce-N{drones:02d}",
            "runs": int(runs),
            "seed": int(seed),
            "target_durations": [float(t) for t in target_durations],
        },
        "scenario": {
            "planner": list(planners),
            "drones": int(drones),
            "comm_range": [float(r) for r in comm_ranges],
            **fixed,
        },
    }


def baseline_params(scenario: Any = None) -> dict[str, float]:
    """The analytic curves' parameters (m, m/s) of a scenario (or of docs/model.md's defaults).

    ``scenario``: a [`Scenario`][swarmscout.Scenario], a dict of fields, or None.
    Eq. (1) uses the mean speed E[V] (V, or V_m / 2 for uniform speeds); the reachability bound
    the maximum speed.
    """
    sc = scenario if isinstance(scenario, Scenario) else make_scenario(dict(scenario or {}), source="baseline")
    return {"sensing_range": float(sc.sensing_range), "mean_speed": float(sc.mean_speed),
            "area_side": float(sc.area_side), "speed": float(sc.speed)}


def parse_figures(figure: str | Iterable[str]) -> list[str]:
    """``"all"``, ``"3"``, ``"3,5"`` (or a list) -> the figure numbers, checked."""
    items = [figure] if isinstance(figure, str) else list(figure)
    parts = [p.strip() for item in items for p in str(item).split(",") if p.strip()]
    if not parts:
        raise SwarmscoutError(f"--figure `{figure if isinstance(figure, str) else ','.join(map(str, items))}` names no figure",
                              "use 3, 4, 5, 6 or all (several: --figure 3,5)")
    if "all" in parts:
        return list(FIGURES)
    bad = [p for p in parts if p not in FIGURES]
    if bad:
        raise SwarmscoutError(f"--figure `{','.join(bad)}` is not a figure of the paper",
                              "use 3, 4, 5, 6 or all (several: --figure 3,5)")
    return sorted(set(parts), key=FIGURES.index)


def drones_for(figures: Sequence[str], grid: Sequence[int]) -> list[int]:
    """The N_m values the figures need: Fig. 3 only 6 and 26, the others the whole grid."""
    need: set[int] = set()
    for f in figures:
        need |= set(FIG3_DRONES) if f == "3" else set(int(n) for n in grid)
    return sorted(need)
