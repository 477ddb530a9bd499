"""`swarmscout bench`: runs per second, the ratio to the numpy reference, scaling."""

from __future__ import annotations

import json
import math
from typing import Any, Optional

import typer

from ..console import err_console, out_console, safe
from ..errors import SwarmscoutError


def _ints(text: str, name: str) -> tuple[int, ...]:
    try:
        vals = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise SwarmscoutError(f"{name}: `{text}` is not a comma-separated list of whole numbers") from None
    if not vals or min(vals) < 1:
        raise SwarmscoutError(f"{name}: `{text}` must list whole numbers >= 1")
    return vals


def _check_planners(text: Optional[str], plist: tuple[str, ...], reference_budget: float) -> None:
    from ..engine import planners as engine_planners

    known = engine_planners()
    bad = [p for p in plist if p not in known]
    if bad or not plist:
        raise SwarmscoutError(f"--planners: `{text}` {'names no planner' if not plist else 'has unknown ' + ', '.join(bad)}",
                              "use built-in planners, comma-separated: " + ", ".join(known))
    if not (math.isfinite(reference_budget) and reference_budget >= 0):
        raise SwarmscoutError(f"--reference-budget: `{reference_budget}` is not allowed", "a finite number of seconds >= 0")


def _check_counts(runs: int, repeats: int, python_drones: int, python_runs: int, network_drones: int = 0) -> None:
    if runs < 1 or repeats < 1:
        raise SwarmscoutError(f"runs `{runs}` and repeats `{repeats}` must be >= 1")
    if python_drones < 0 or python_runs < 1:
        raise SwarmscoutError(f"--python-drones `{python_drones}` must be >= 0 and --python-runs `{python_runs}` >= 1")
    if network_drones < 0:
        raise SwarmscoutError(f"--network-drones: `{network_drones}` must be >= 0")


def _python_table(rows: list[dict]) -> "object":
    from rich.table import Table

    n = rows[0]["drones"]
    t = Table(title=f"planners written in Python, side by side ({n} drones, paper point): median (min to max)",
              title_justify="left")
    for col in ("planner", "form", "threads", "runs", "runs/s", "x slower than built in", "plumbing per call",
                "load average"):
        t.add_column(col, justify="right")
    for r in rows:
        over = r["overhead"]
        t.add_row(r["planner"], r["form"], str(r["threads"]), str(r["runs"]),
                  f"{r['median']:.0f} ({r['min']:.0f} to {r['max']:.0f})", f"{r['slowdown']:.2f}",
                  f"{over['us_per_call']:.0f} us ({over['us_per_run']:.0f} us/run)" if over else "-",
                  f"{r['load'][0]:.1f} to {r['load'][1]:.1f}")
    return t


def _network_table(rows: list[dict]) -> "object":
    from rich.table import Table

    t = Table(title="ideal and protocol network side by side (paper point, all cores, paired rounds): runs per second",
              title_justify="left")
    for col in ("planner", "drones", "runs", "ideal runs/s", "protocol runs/s", "protocol cost (x ideal)", "load"):
        t.add_column(col, justify="right")
    for r in rows:
        t.add_row(r["planner"], str(r["drones"]), str(r["runs"]), f"{r['ideal']:.0f}",
                  f"{r['protocol']:.0f} ({r['protocol_min']:.0f} to {r['protocol_max']:.0f})",
                  f"{r['cost']:.2f} ({r['cost_min']:.2f} to {r['cost_max']:.2f})",
                  f"{r['load'][0]:.1f} to {r['load'][1]:.1f}")
    return t


def _rates_table(rates: list[dict]) -> Any:
    from rich.table import Table

    t = Table(title="runs per second (wall, all cores): median (min to max)", title_justify="left")
    for col in ("planner", "drones", "runs", "engine runs/s", "reference runs/s", "speed-up"):
        t.add_column(col, justify="right")
    for r in rates:
        t.add_row(r["planner"], str(r["drones"]), str(r["runs"]),
                  f"{r['median']:.0f} ({r['min']:.0f} to {r['max']:.0f})",
                  f"{r['reference']:.2f} ({r['reference_runs']} runs)" if r["reference_runs"] else "-",
                  f"{r['speedup']:.0f}x" if r["reference_runs"] else "-")
    return t


def bench(
    drones: str = typer.Option("6,26,100,1000", help="Team sizes for runs per second (paper's area, r_c = 1000 m)."),
    runs: int = typer.Option(2000, help="Runs per measurement (a tenth above 100 drones)."),
    repeats: int = typer.Option(3, help="Repeats per point; the median and the min-max are shown."),
    reference_budget: float = typer.Option(15.0, help="Seconds of numpy-reference runs per point (0: skip)."),
    scaling: str = typer.Option("10,100,1000,10000", help="Team sizes for the cost-per-drone scaling (constant density)."),
    reproduce: bool = typer.Option(True, help="Also time `swarmscout reproduce --quick`."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
    planners: Optional[str] = typer.Option("coverage,connectivity", help="Planners to measure."),
    plot: Optional[str] = typer.Option(None, help="Also measure growth with runs and mission time, and plot to this PNG."),
    python_drones: int = typer.Option(26, help="Team size of the Python planners' side-by-side table (0: skip it)."),
    python_runs: int = typer.Option(400, help="Runs per measurement of the Python planners (a tenth per mission)."),
    network_drones: int = typer.Option(26, help="Team size of the ideal-against-protocol network table (0: skip it)."),
) -> None:
    """Measure the engine: runs/s per planner and team size, against the numpy reference."""
    from rich.table import Table

    from ..bench import run_bench

    _check_counts(runs, repeats, python_drones, python_runs, network_drones)
    if plot:  # before the (long) measurements, not after
        from ..outputs import check_output

        check_output(plot, "--plot")
    plist = tuple(p.strip() for p in (planners or "").split(",") if p.strip())
    _check_planners(planners, plist, reference_budget)
    err = err_console()
    res = run_bench(
        drones=_ints(drones, "--drones"), planners=plist, runs=runs, repeats=repeats,
        reference_budget=reference_budget, scaling=_ints(scaling, "--scaling") if scaling else (),
        reproduce=reproduce, progress=lambda m: err.print(f"[dim]{m}[/]"), with_growth=plot is not None,
        python_drones=python_drones, python_runs=python_runs, network_drones=network_drones,
    )
    if plot:
        from ..bench import plot as draw

        draw(res, plot)
        err.print(safe(f"plot written to {plot}"))
    if as_json:
        print(json.dumps(res, indent=2, default=lambda x: None if isinstance(x, float) and math.isnan(x) else x))
        return
    out = out_console()
    m = res["machine"]
    out.print(f"machine: {m.get('cpu', '?')}, {m['cores']} cores, Python {m['python']}")
    out.print(_rates_table(res["rates"]))
    if res["python_planners"]:
        out.print(_python_table(res["python_planners"]))
    if res["network"]:
        out.print(_network_table(res["network"]))
    if res["scaling"]:
        s = Table(title="cost per drone per increment, constant density, 1 thread", title_justify="left")
        for col in ("planner", "drones", "area side (m)", "ns / drone / increment"):
            s.add_column(col, justify="right")
        for r in res["scaling"]:
            s.add_row(r["planner"], str(r["drones"]), f"{r['area_side']:.0f}", f"{r['ns_per_drone_increment']:.1f}")
        out.print(s)
    q = res["reproduce_quick_s"]
    out.print(f"reproduce --quick: {q:.1f} s" if q else "reproduce --quick: not available")
