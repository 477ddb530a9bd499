"""Benchmarks: engine runs per second, the ratio to the numpy reference, cost scaling.

Wall-clock figures; each point is repeated and reported as the median with the spread
(min-max). Measured in one process, on the same scenarios, so that ratios are fair.
"""

from __future__ import annotations

import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from typing import Any, Sequence

from .outputs import check_output
from .planners import BatchPlanner, PythonPlanner
from .scenario import Scenario
from .simulation import simulate
from .testing.planners import BatchCoverage, NumpyCoverage
from .testing.reference import reference_simulate


@dataclass
class Rate:
    """Runs per second of one configuration over repeats."""

    planner: str
    drones: int
    runs: int
    rates: list[float] = field(default_factory=list)

    @property
    def median(self) -> float:
        return statistics.median(self.rates) if self.rates else float("nan")

    @property
    def low(self) -> float:
        return min(self.rates) if self.rates else float("nan")

    @property
    def high(self) -> float:
        return max(self.rates) if self.rates else float("nan")

    def row(self) -> dict[str, Any]:
        return {"planner": self.planner, "drones": self.drones, "runs": self.runs, "median": self.median,
                "min": self.low, "max": self.high, "rates": self.rates}


def paper_point(planner: str, drones: int, **extra: Any) -> Scenario:
    """The paper's scenario (r_c = 1000 m, t_i = 0.1 s, T = 2500 s) for a planner and team size."""
    return Scenario(planner=planner, drones=drones, comm_range=1000.0, **extra)


def engine_rate(scenario: Scenario, runs: int, repeats: int = 3, threads: int | None = None, seed: int = 1) -> Rate:
    """Runs per second of the engine on ``scenario`` (all cores unless ``threads``)."""
    simulate(scenario, runs=min(runs, 20), seed=seed + 999, threads=threads)  # warm up
    out = Rate(scenario.planner, scenario.drones, runs)
    for k in range(repeats):
        t0 = time.perf_counter()
        simulate(scenario, runs=runs, seed=seed + k, threads=threads)
        out.rates.append(runs / (time.perf_counter() - t0))
    return out


class _KeepPerMission(PythonPlanner):
    """Keeps every heading (the built-in ``random_direction`` without turns, bit for bit) and
    counts its calls: what is left of a call is the plumbing."""

    calls = 0

    def decide(self, view):  # noqa: ANN001, ANN201
        self.calls += 1
        return view.heading


class _KeepBatched(BatchPlanner):
    """``_KeepPerMission`` batched."""

    calls = 0

    def decide(self, batch):  # noqa: ANN001, ANN201
        self.calls += 1
        return batch.heading


def plumbing_overhead(scenario: Scenario, planner: Any, runs: int, threads: int, seed: int = 5) -> dict[str, float]:
    """Per-call cost of the plumbing between the engine and a Python planner: ``planner`` keeps
    every heading, so its missions are those of the built-in ``random_direction`` without turns
    (the same records); the extra wall time over that planner, per call of ``decide``."""
    builtin = scenario.model_copy(update={"planner": "random_direction"})
    simulate(builtin, runs=min(runs, 20), seed=seed, threads=threads)
    t0 = time.perf_counter()
    simulate(builtin, runs=runs, seed=seed, threads=threads)
    base = time.perf_counter() - t0
    planner.calls = 0
    t0 = time.perf_counter()
    simulate(scenario, runs=runs, seed=seed, threads=threads, planner=planner)
    wall = time.perf_counter() - t0
    calls = max(1, planner.calls)
    return {"calls": calls, "us_per_call": (wall - base) / calls * 1e6, "us_per_run": (wall - base) / runs * 1e6}


def paired_rates(cases: Sequence[tuple[Scenario, Any, int]], repeats: int, threads: int | None,
                 seed: int = 1) -> tuple[list[Rate], list[float]]:
    """Runs per second of each case ``(scenario, planner or None, runs)`` on ``threads`` threads
    (all cores: ``None``),
    the cases taking turns within every repeat (paired rounds: a change of the machine's load
    falls on all of them alike); with the 1-minute load average at the start of each round."""
    for sc, planner, runs in cases:  # warm up
        simulate(sc, runs=min(runs, 20), seed=seed + 999, threads=threads, planner=planner)
    out = [Rate(sc.planner, sc.drones, runs) for sc, _, runs in cases]
    loads = []
    for k in range(repeats):
        loads.append(os.getloadavg()[0])
        for (sc, planner, runs), rate in zip(cases, out):
            t0 = time.perf_counter()
            simulate(sc, runs=runs, seed=seed + k, threads=threads, planner=planner)
            rate.rates.append(runs / (time.perf_counter() - t0))
    return out, loads


def python_planner_rates(drones: int = 26, runs: int = 400, repeats: int = 3, threads: Sequence[int] = (1, 2),
                         batch_size: int = BatchPlanner.batch_size, progress: Any = None) -> list[dict[str, Any]]:
    """Side by side on the paper's point with ``drones`` drones: the built-in coverage planner,
    its numpy twin per mission (one call per mission and decision) and batched (one call per
    decision instant for ``batch_size`` missions), on each thread count, in paired rounds; with
    the per-call plumbing overhead of each Python form and the load average during the rounds.
    The per-mission form runs a tenth of ``runs``."""
    say = progress or (lambda msg: None)
    sc = paper_point("python", drones)
    rows: list[dict[str, Any]] = []
    batched = BatchCoverage()
    batched.batch_size = batch_size
    keep = _KeepBatched()
    keep.batch_size = batch_size
    for t in threads:
        say(f"python planners, {drones} drones, {t} thread(s)")
        cases = [(sc.model_copy(update={"planner": "coverage"}), None, runs), (sc, NumpyCoverage(), max(1, runs // 10)),
                 (sc, batched, runs)]
        (built, per, bat), loads = paired_rates(cases, repeats, t)
        forms = [("coverage", "built in", built, None),
                 ("NumpyCoverage", "per mission", per, plumbing_overhead(sc, _KeepPerMission(), max(1, runs // 10), t)),
                 ("BatchCoverage", f"batched ({batch_size})", bat, plumbing_overhead(sc, keep, runs, t))]
        for name, form, rate, over in forms:
            rows.append({"planner": name, "form": form, "threads": t, "drones": drones, "runs": rate.runs,
                         "median": rate.median, "min": rate.low, "max": rate.high,
                         "slowdown": built.median / rate.median, "overhead": over,
                         "load": [min(loads), max(loads)]})
    return rows


def network_rates(planners: Sequence[str], drones: int = 26, runs: int = 2000, repeats: int = 3,
                  progress: Any = None) -> list[dict[str, Any]]:
    """The protocol network against the ideal one at the paper's point, side by side: runs per
    second of each (all cores), in paired rounds (the ideal network, then the protocol one, in
    every repeat), and the protocol's cost as a multiple of the ideal's: the median of the
    rounds' costs, with their range (a change of the machine's speed between rounds falls on
    both networks of a round alike)."""
    say = progress or (lambda msg: None)
    rows = []
    for planner in planners:
        say(f"network ideal and protocol, {planner} {drones} drones ({runs} runs x {repeats})")
        cases = [(paper_point(planner, drones), None, runs), (paper_point(planner, drones, network="protocol"), None, runs)]
        (ideal, prot), loads = paired_rates(cases, repeats, threads=None)
        costs = [i / p for i, p in zip(ideal.rates, prot.rates)]
        rows.append({"planner": planner, "drones": drones, "runs": runs, "ideal": ideal.median,
                     "protocol": prot.median, "protocol_min": prot.low, "protocol_max": prot.high,
                     "cost": statistics.median(costs), "cost_min": min(costs), "cost_max": max(costs),
                     "costs": costs, "load": [min(loads), max(loads)]})
    return rows


def reference_rate(scenario: Scenario, budget_s: float = 20.0, max_runs: int = 40, seed: int = 1) -> Rate:
    """Runs per second of the numpy reference, over as many runs as fit in ``budget_s`` (at least one)."""
    out = Rate(scenario.planner, scenario.drones, 0)
    spent = 0.0
    k = 0
    while k < max_runs and (k == 0 or spent < budget_s):
        t0 = time.perf_counter()
        reference_simulate(scenario, runs=1, seed=seed + k)
        dt = time.perf_counter() - t0
        spent += dt
        out.rates.append(1.0 / dt)
        k += 1
    out.runs = k
    return out


def reference_rate_overall(rate: Rate) -> float:
    """Overall runs per second of the reference (total runs / total time)."""
    return rate.runs / sum(1.0 / r for r in rate.rates) if rate.rates else float("nan")


@dataclass
class ScalePoint:
    drones: int
    area_side: float
    ns_per_drone_increment: float
    runs: int
    increments: float


def scaling_point(planner: str, drones: int, mission_time: float = 200.0, runs: int | None = None) -> ScalePoint:
    """Cost per drone per increment at the paper's density (26 drones in 4000 m x 4000 m).

    The area grows with the team (side 4000 sqrt(N / 26) m), the drones start spread uniformly
    over it (at the BS, thousands of drones would sit in one spot), and the target appears
    only in the last increment so that every run flies the whole mission. One thread.
    """
    side = 4000.0 * math.sqrt(drones / 26.0)
    sc = Scenario(
        planner=planner, drones=drones, area_side=side, mission_time=mission_time, launch="uniform",
        target_start="fixed", target_start_time=mission_time - 0.05,
    )
    runs = runs or max(2, min(200, 20000 // drones))
    simulate(sc, runs=1, seed=7, threads=1)
    t0 = time.perf_counter()
    simulate(sc, runs=runs, seed=8, threads=1)
    wall = time.perf_counter() - t0
    increments = runs * sc.mission_time / sc.time_step
    return ScalePoint(drones, side, wall / (increments * drones) * 1e9, runs, increments)


def growth(planner: str = "coverage", drones: int = 26, runs: Sequence[int] = (250, 500, 1000, 2000, 4000),
           missions: Sequence[float] = (500.0, 1000.0, 2500.0, 5000.0, 10000.0)) -> dict[str, list[dict[str, float]]]:
    """Wall time against the number of runs (paper point) and against the mission time (runs
    that never notify: the target appears in the last increment, so each run flies it all)."""
    out: dict[str, list[dict[str, float]]] = {"runs": [], "mission": []}
    sc = paper_point(planner, drones)
    simulate(sc, runs=50, seed=1)
    for r in runs:
        t0 = time.perf_counter()
        simulate(sc, runs=r, seed=2)
        out["runs"].append({"runs": r, "seconds": time.perf_counter() - t0})
    for T in missions:
        m = Scenario(planner=planner, drones=drones, mission_time=T, target_start="fixed", target_start_time=T - 0.05)
        t0 = time.perf_counter()
        simulate(m, runs=200, seed=3)
        out["mission"].append({"mission_time": T, "seconds": time.perf_counter() - t0})
    return out


def plot(result: dict[str, Any], path: str) -> None:
    """Three panels: cost per drone-increment against team size, wall time against runs and
    against mission time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(10, 3.2))
    colours = {"coverage": "#1f77b4", "connectivity": "#d62728"}
    for planner in sorted({r["planner"] for r in result.get("scaling", [])}):
        pts = [r for r in result["scaling"] if r["planner"] == planner]
        axes[0].plot([p["drones"] for p in pts], [p["ns_per_drone_increment"] for p in pts], "-o",
                     color=colours.get(planner), label=planner)
    axes[0].set_xscale("log")
    axes[0].set_ylim(bottom=0)
    axes[0].set_xlabel("drones (area grown at constant density)")
    axes[0].set_ylabel("ns per drone per increment (1 thread)")
    axes[0].legend(fontsize=8)
    g = result.get("growth") or {}
    if g.get("runs"):
        axes[1].plot([p["runs"] for p in g["runs"]], [p["seconds"] for p in g["runs"]], "-o", color="#1f77b4")
        axes[1].set_xlabel("runs (coverage, 26 drones, paper point)")
        axes[1].set_ylabel("wall time (s), 2 cores")
    if g.get("mission"):
        axes[2].plot([p["mission_time"] for p in g["mission"]], [p["seconds"] for p in g["mission"]], "-o", color="#1f77b4")
        axes[2].set_xlabel("mission time (s), runs fly it all (200 runs)")
        axes[2].set_ylabel("wall time (s), 2 cores")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(check_output(path, "--plot"), dpi=150)
    plt.close(fig)


def quick_reproduce_seconds() -> float | None:
    """Wall time of `swarmscout reproduce --quick` in a fresh process, or None if unavailable."""
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, "-m", "swarmscout.cli", "reproduce", "--quick", "--quiet", "--out", tmp],
            capture_output=True, text=True,
        )
        if proc.returncode != 0:
            return None
        return time.perf_counter() - t0


def machine() -> dict[str, Any]:
    info: dict[str, Any] = {"python": platform.python_version(), "platform": platform.platform(), "cores": os.cpu_count()}
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    info["cpu"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return info


def run_bench(
    drones: tuple[int, ...] = (6, 26, 100, 1000),
    planners: tuple[str, ...] = ("coverage", "connectivity"),
    runs: int = 2000,
    repeats: int = 3,
    reference_budget: float = 15.0,
    scaling: tuple[int, ...] = (10, 100, 1000, 10000),
    reproduce: bool = True,
    progress: Any = None,
    with_growth: bool = False,
    python_drones: int = 26,
    python_runs: int = 400,
    network_drones: int = 26,
) -> dict[str, Any]:
    """Everything `swarmscout bench` prints, as a dict (``python_drones = 0``: no Python planners;
    ``network_drones = 0``: no ideal-against-protocol network table)."""
    say = progress or (lambda msg: None)
    rows = []
    for planner in planners:
        for n in drones:
            sc = paper_point(planner, n)
            r = runs if n <= 100 else max(50, runs // 10)
            say(f"engine {planner} {n} drones ({r} runs x {repeats})")
            e = engine_rate(sc, r, repeats)
            say(f"reference {planner} {n} drones")
            ref = reference_rate(sc, budget_s=reference_budget) if reference_budget > 0 else None
            ref_rate = reference_rate_overall(ref) if ref else float("nan")
            rows.append({**e.row(), "reference": ref_rate, "reference_runs": ref.runs if ref else 0,
                         "speedup": e.median / ref_rate if ref else float("nan")})
    scale = []
    for planner in planners:
        for n in scaling:
            say(f"scaling {planner} {n} drones")
            scale.append({"planner": planner, **asdict(scaling_point(planner, n))})
    python = (python_planner_rates(python_drones, python_runs, repeats, progress=progress)
              if python_drones > 0 else [])
    network = network_rates(planners, network_drones, runs, repeats, progress) if network_drones > 0 else []
    grow = growth() if with_growth else None
    quick = None
    if reproduce:
        say("reproduce --quick")
        quick = quick_reproduce_seconds()
    return {"machine": machine(), "rates": rows, "python_planners": python, "network": network, "scaling": scale,
            "growth": grow, "reproduce_quick_s": quick}
