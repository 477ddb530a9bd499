#!/usr/bin/env python
"""The studies of docs/network.md: the protocol network against the ideal one, and against ns-3.

Every grid runs through ``swarmscout.sweep`` into a resumable folder under OUT (a rerun skips
the finished tasks and extends a grid run with fewer runs), so the study can be stopped and
taken up again; ``report`` then reads the folders, writes OUT/*.csv and the figures, and prints
the tables of docs/network.md.

    python scripts/network_study.py planners [--runs 1000] [--threads 1]   # ideal vs protocol
    python scripts/network_study.py hello    [--runs 1000] [--threads 1]   # hello interval x loss
    python scripts/network_study.py loop  --point coverage:6:1000 [--runs 200] [--first-run 0]
    python scripts/network_study.py replay --point coverage:6:1000 [--runs 200]
    python scripts/network_study.py cost  [--runs 4]                       # closed loop's CPU per run
    python scripts/network_study.py trace --point connectivity:26:1000 [--first-run 0] [--runs 7]
    python scripts/network_study.py report [--img docs/img]

``planners``: coverage, connectivity, detect_then_deliver and hybrid, 6, 15 and 26 drones,
r_c = r_bs = 500 and 1000 m, network ideal and protocol (every protocol field at its default),
t_d = 300 and 2400 s (the target is there from t = 0, so one run gives both), seed 1.
``hello``: the protocol network alone, coverage and connectivity, hello_interval 0.5-5 s x
message_loss 0-0.3 at the points of ``HELLO_POINTS``. ``loop``: the ns-3 closed loop (OLSR) of
one point, network = "protocol", in tasks of 10 runs. ``replay``: the open-loop ns-3 replay
(OLSR, from 60 s before the detection) of the protocol model's own trajectories of that point.
``trace``: runs of one point in closed loop beside the protocol model's own runs of the same
numbers, decision by decision: when their flights part, and how many drones a drone knows
under each between ``TRACE_WINDOW`` s (printed, nothing written).

Runs share their targets across planners and networks (the target of run k depends on the seed
and k only), so the connectivity planner's gain over coverage is measured on pairs of runs:
``paired_gain``.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import os
import re
import sys
import time
from pathlib import Path
from typing import Any, Iterable

import numpy as np
import pandas as pd

from swarmscout.metrics import mean_interval, summarize

PLANNERS = ("coverage", "connectivity", "detect_then_deliver", "hybrid")
DRONES = (6, 15, 26)
RANGES = (500.0, 1000.0)
TDS = (300.0, 2400.0)
SEED = 1
HELLO = (0.5, 1.0, 2.0, 3.0, 5.0)
LOSS = (0.0, 0.1, 0.2, 0.3)
#: (drones, r_c) of the hello-interval x loss grid: where the connectivity planner's gain is
#: largest under the ideal network (6 drones at 500 m) and the paper's point (26 at 1000 m).
HELLO_POINTS = ((6, 500.0), (26, 1000.0))
#: The closed loop's decision-level t_d (s), as the ns-3 study's.
LOOP_TD = 2400.0
#: ``trace``: the decisions over which the drones known are averaged (s).
TRACE_WINDOW = (150.0, 300.0)


# ---------------------------------------------------------------- pure functions (tested)

def capped_time(t_notify: Any, td: float) -> np.ndarray:
    """Time to notification from the target's appearance, capped at ``td``: a run not notified
    within ``td`` (NaN, or later) counts ``td``. Its mean is the restricted mean time to
    notification, defined for every run, so two planners' runs can be paired."""
    t = np.asarray(t_notify, dtype=float)
    with np.errstate(invalid="ignore"):
        return np.where(t <= td, t, td)


def notified(t_notify: Any, td: float) -> np.ndarray:
    """Whether each run was notified within ``td`` (its success)."""
    with np.errstate(invalid="ignore"):
        return np.asarray(t_notify, dtype=float) <= td


def paired_gain(a: Any, b: Any) -> tuple[float, float, float, int]:
    """Mean of the per-run differences ``a - b`` (runs paired by position) with its 95% normal
    interval: ``(mean, lo, hi, n)``. Pairs with a non-finite value are dropped.

    With common random numbers the differences vary far less than either sample, so this
    interval is much narrower than the two separate intervals suggest.

    >>> paired_gain([3.0, 5.0, 7.0], [1.0, 3.0, 5.0])[:3]
    (2.0, 2.0, 2.0)
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"paired samples differ in length: {a.shape} and {b.shape}")
    return mean_interval(a - b)


def pair_by_run(x: pd.DataFrame, y: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The rows of ``x`` and ``y`` for the runs both have, in run order."""
    runs = np.intersect1d(x["run"].to_numpy(), y["run"].to_numpy())
    return (x.set_index("run").loc[runs].reset_index(), y.set_index("run").loc[runs].reset_index())


def gain_row(cov: pd.DataFrame, conn: pd.DataFrame, td: float) -> dict[str, float]:
    """The connectivity planner's gain over coverage on the runs both have, each with its paired
    95% interval: p_success (connectivity minus coverage), the restricted mean time to
    notification from the target's appearance (coverage minus connectivity, s: positive when
    connectivity notifies sooner) and, on the runs both planners notified within ``td``, the
    delay from detection to notification (coverage minus connectivity, s)."""
    cov, conn = pair_by_run(cov, conn)
    out: dict[str, float] = {"pairs": len(cov)}
    both = notified(cov.t_notify, td) & notified(conn.t_notify, td)
    out["pairs_notified"] = int(both.sum())
    for name, (a, b) in {
        "gain_p_success": (notified(conn.t_notify, td), notified(cov.t_notify, td)),
        "gain_time": (capped_time(cov.t_notify, td), capped_time(conn.t_notify, td)),
        "gain_delay": ((cov.t_notify - cov.t_detect)[both], (conn.t_notify - conn.t_detect)[both]),
    }.items():
        m, lo, hi, _ = paired_gain(a, b)
        out[name], out[f"{name}_lo"], out[f"{name}_hi"] = m, lo, hi
    return out


def first_parting(times: Iterable[float], a: Iterable[Any], b: Iterable[Any]) -> float:
    """The first of ``times`` at which the positions ``a`` and ``b`` (one array of drones'
    positions per time) are not the same to the last bit; NaN if they never part."""
    for t, pa, pb in zip(times, a, b):
        if not np.array_equal(np.asarray(pa), np.asarray(pb)):
            return float(t)
    return math.nan


def metrics_row(df: pd.DataFrame, td: float) -> dict[str, float]:
    """p_detect, p_notify, p_success (Wilson intervals) and the mean delay from detection to
    notification of the notified runs (normal interval) of one point's runs."""
    s = summarize(df, [td]).iloc[0]
    keep = [f"{m}{x}" for m in ("p_detect", "p_notify", "p_success", "time_notify") for x in ("", "_lo", "_hi", "_n")]
    row = {k: float(s[k]) for k in keep}
    row["runs"] = int(s["runs"])
    return row


def fmt_p(row: dict[str, Any] | pd.Series, m: str) -> str:
    return f"{row[m]:.3f} [{row[m + '_lo']:.3f}, {row[m + '_hi']:.3f}]"


def fmt_t(row: dict[str, Any] | pd.Series, m: str) -> str:
    if not math.isfinite(row[m]):
        return "-"
    return f"{row[m]:.0f} [{max(row[m + '_lo'], 0.0):.0f}, {row[m + '_hi']:.0f}]"  # a delay's interval cut at 0


# ---------------------------------------------------------------- running the grids

def _sweep(spec: dict[str, Any], out: Path, runs: int, threads: int, **kw: Any) -> Any:
    from swarmscout import sweep

    return sweep(spec, runs=runs, out=out, workers=threads, progress=sys.stderr.isatty(), **kw)


def planners_spec(fields: dict[str, Any] | None = None) -> dict[str, Any]:
    """The four planners at every point, under the ideal network and the protocol model; with
    ``fields`` (the protocol model's, say ``tc_senders``), under that protocol model only."""
    networks = ["ideal", "protocol"] if not fields else ["protocol"]
    return {"sweep": {"name": "network-planners", "seed": SEED, "target_durations": list(TDS)},
            "scenario": {"planner": list(PLANNERS), "drones": list(DRONES), "comm_range": list(RANGES),
                         "network": networks, **(fields or {})}}


def hello_spec(fields: dict[str, Any] | None = None) -> dict[str, Any]:
    return {"sweep": {"name": "network-hello", "seed": SEED, "target_durations": list(TDS)},
            "scenario": {"network": "protocol", "planner": ["coverage", "connectivity"],
                         "hello_interval": list(HELLO), "message_loss": list(LOSS), **(fields or {})},
            "zip": [{"drones": [d for d, _ in HELLO_POINTS], "comm_range": [r for _, r in HELLO_POINTS]}]}


def model_spec(loss: Iterable[float], planner: str, drones: int, rc: float) -> dict[str, Any]:
    """The protocol model at a closed-loop point, over the message losses fitted to ns-3."""
    return {"sweep": {"name": "network-fit", "seed": SEED, "target_durations": [LOOP_TD]},
            "scenario": {"network": "protocol", "planner": planner, "drones": drones, "comm_range": rc,
                         "message_loss": list(loss)}}


def parse_point(text: str) -> tuple[str, int, float]:
    try:
        planner, drones, rc = text.split(":")
        return planner, int(drones), float(rc)
    except ValueError:
        from swarmscout.errors import ScenarioError

        raise ScenarioError(f"--point: `{text}` is not allowed", "write planner:drones:comm_range, e.g. coverage:6:1000") from None


def point_name(planner: str, drones: int, rc: float) -> str:
    return f"{planner}-{drones}-{rc:g}"


def run_loop(out: Path, point: tuple[str, int, float], runs: int, task_runs: int, workers: int = 1) -> None:
    from swarmscout.ns3.closed_loop import ClosedLoopEngine, ClosedLoopOptions

    planner, drones, rc = point
    spec = {"sweep": {"name": "network-loop", "seed": SEED, "target_durations": [LOOP_TD]},
            "scenario": {"network": "protocol", "planner": planner, "drones": drones, "comm_range": rc}}
    engine = ClosedLoopEngine(ClosedLoopOptions(routing="olsr"), td=LOOP_TD)
    # in steps of 20 runs, each finished with its runs.parquet: a stopped study keeps its tables
    for n in [*range(20, runs, 20), runs]:
        _sweep(spec, out / "loop" / point_name(*point), n, workers, task_runs=task_runs, engine=engine)


def run_replay(out: Path, point: tuple[str, int, float], runs: int, first_run: int, jobs: int) -> None:
    """The open-loop replay (OLSR) of the protocol model's trajectories, in chunks of 20 runs
    (one Parquet file each: a rerun skips the chunks written)."""
    from swarmscout import Scenario
    from swarmscout.ns3.replay import ReplayOptions, replay_runs

    planner, drones, rc = point
    folder = out / "replay" / point_name(*point)
    folder.mkdir(parents=True, exist_ok=True)
    sc = Scenario(network="protocol", planner=planner, drones=drones, comm_range=rc)
    for start in range(first_run, first_run + runs, 20):
        path = folder / f"runs-{start:05d}.parquet"
        if path.exists():
            continue
        df = replay_runs(sc, min(20, first_run + runs - start), SEED, LOOP_TD, ReplayOptions(routing="olsr"),
                         first_run=start, jobs=jobs)
        df.to_parquet(path.with_suffix(".tmp"))
        os.replace(path.with_suffix(".tmp"), path)
        print(f"replay {point_name(*point)}: runs {start}.. written", file=sys.stderr)


def run_cost(out: Path, runs: int, drones: int = 6) -> None:
    """CPU time (driver and ns-3, s) of closed-loop runs 0..runs-1 of ``drones`` drones, coverage
    and connectivity, r_c = 1000 and 500 m, one run at a time; appended to OUT/cost.jsonl."""
    from swarmscout.ns3.closed_loop import ClosedLoopOptions, closed_loop_run

    out.mkdir(parents=True, exist_ok=True)
    done = set()
    path = out / "cost.jsonl"
    if path.exists():
        done = {(r["planner"], r.get("drones", 6), r["comm_range"], r["run"])
                for r in map(json.loads, path.read_text().splitlines())}
    with open(path, "a") as fh:
        for planner in ("coverage", "connectivity"):
            for rc in (1000.0, 500.0):
                for run in range(runs):
                    if (planner, drones, rc, run) in done:
                        continue
                    sc = {"drones": drones, "network": "protocol", "planner": planner, "comm_range": rc}
                    t0, w = os.times(), time.perf_counter()
                    row = closed_loop_run(sc, SEED, run, LOOP_TD, ClosedLoopOptions(routing="olsr"))
                    t1 = os.times()
                    cpu = sum(getattr(t1, k) - getattr(t0, k) for k in ("user", "system", "children_user", "children_system"))
                    rec = dict(planner=planner, drones=drones, comm_range=rc, run=run, cpu_s=cpu, wall_s=time.perf_counter() - w,
                               load1=os.getloadavg()[0], t_detect=row["t_detect"], t_notify=row["t_notify"],
                               simulated_s=min(row["t_notify"] if math.isfinite(row["t_notify"]) else LOOP_TD, LOOP_TD))
                    fh.write(json.dumps(rec) + "\n")
                    fh.flush()
                    print(rec, file=sys.stderr)


# ---------------------------------------------------------------- report

#: Message losses tried when fitting the protocol model to the ns-3 closed loop.
FIT_LOSS = (0.0, 0.05, 0.1, 0.2, 0.3)


#: ``trace``: the protocol models traced beside the closed loop (a column each), by the
#: scenario field that sets them apart.
TRACE_MODELS = {"model": {}, "MPR model": {"tc_senders": "mpr"}}


def run_trace(point: tuple[str, int, float], runs: int, first_run: int) -> None:
    """Each run of ``point`` in closed loop (OLSR) beside the protocol models' runs of the same
    number (``TRACE_MODELS``): the first decision at which the flights part, and the mean
    number of drones a drone knows over the decisions within ``TRACE_WINDOW``, under each."""
    from swarmscout import Mission
    from swarmscout.ns3.closed_loop import closed_loop_run
    from swarmscout.scenario import make_scenario

    planner, drones, rc = point
    fields = {"network": "protocol", "planner": planner, "drones": drones, "comm_range": rc}
    sc = make_scenario(fields, "--point")
    models = {name: make_scenario({**fields, **extra}, "--point") for name, extra in TRACE_MODELS.items()}
    lo, hi = TRACE_WINDOW
    names = list(models)
    cols = [f"flights part from ns-3's at (s): {k}" for k in names]
    cols += [f"drones known, {lo:g}-{hi:g} s: ns-3 closed loop"] + names
    cols += ["t_detect (s): ns-3 closed loop"] + names
    print("| run | " + " | ".join(cols) + " |")
    print("|---" * (len(cols) + 1) + "|")
    for run in range(first_run, first_run + runs):
        trace: list[dict[str, Any]] = []
        row = closed_loop_run(sc, SEED, run, LOOP_TD, trace=trace)
        part, known, detect = [], {"ns-3": [np.mean([len(h) for h in s["views"]["heard"]]) for s in trace
                                             if lo <= s["time"] <= hi]}, []
        for name, msc in models.items():
            m = Mission(msc, SEED, run, target_duration=LOOP_TD if msc.target_start == "uniform" else None,
                        until_end=True)
            parted, last, ks = math.nan, None, []
            for step in trace:
                t = step["time"]
                while not m.done and not (m.at_decision and m.time >= t):
                    m.step()
                if m.done or m.time != t:
                    break
                last = t
                if math.isnan(parted):
                    parted = first_parting([t], [step["positions"]], [m.observe().positions])
                if lo <= t <= hi:
                    ks.append(np.mean([len(h) for h in m.views().neighbours]))
                if t > hi and not math.isnan(parted):
                    break
            while not m.done and math.isnan(float(m.record().iloc[0]["t_detect"])):
                m.step()
            detect.append(f"{float(m.record().iloc[0]['t_detect']):.0f}")
            # the closed loop ends at the notification: the flights are compared up to it
            part.append(f"{parted:g}" if not math.isnan(parted) else f"not before {last:g}" if last is not None else "-")
            known[name] = ks
        mean = [f"{np.mean(v):.1f}" if v else "-" for v in known.values()]
        print(f"| {run} | " + " | ".join(part + mean + [f"{row['t_detect']:.0f}"] + detect) + " |", flush=True)


# ---------------------------------------------------------------- ns-3's published figures

#: A cell ``0.995 [0.972, 0.999]`` or ``29 [12, 46]`` of the agreement table.
_CELL = r"([0-9.]+) \[([0-9.-]+), ([0-9.-]+)\]"


def parse_agreement_table(text: str) -> dict[str, dict[str, dict[str, float]]]:
    """ns-3's figures in the agreement table of docs/network.md: per point (``coverage-6-1000``),
    per half (``all``: its 200 runs, ``odd``: its 100 odd runs), the closed loop's
    ``p_detect``, ``p_notify`` and ``time_notify`` with their 95% intervals (``_lo``, ``_hi``),
    read from the rows against the model with its defaults."""
    row = re.compile(r"^\| (\w+-\d+-\d+) \((all|odd)\) \| (\d+) \| model \(defaults\) \| " + _CELL
                     + r" / [^|]+\| [^|]+\| " + _CELL + r" / [^|]+\| [^|]+\| " + _CELL + " / ", re.M)
    out: dict[str, dict[str, dict[str, float]]] = {}
    for m in row.finditer(text):
        point, half, runs, *cells = m.groups()
        fig: dict[str, float] = {"runs": float(runs)}
        for k, name in enumerate(AGREE):
            v, lo, hi = (float(c) for c in cells[3 * k:3 * k + 3])
            fig.update({name: v, f"{name}_lo": lo, f"{name}_hi": hi})
        out.setdefault(point, {})[half] = fig
    return out


def even_half(all_runs: dict[str, float], odd: dict[str, float]) -> dict[str, float]:
    """The even runs' figures from those of all runs and of the odd ones: the counts (and so
    the proportions and their Wilson intervals) exactly, up to the table's rounding; the mean
    delay from the sums; its interval from the standard deviation that all runs' interval
    implies (half-width / 1.96 x sqrt(notified runs))."""
    from swarmscout.metrics import Z95, wilson_interval

    n_all, n_odd = all_runs["runs"], odd["runs"]
    det = [round(all_runs["p_detect"] * n_all), round(odd["p_detect"] * n_odd)]
    note = [round(all_runs["p_notify"] * det[0]), round(odd["p_notify"] * det[1])]
    out: dict[str, float] = {"runs": n_all - n_odd}
    for name, k, n in (("p_detect", det[0] - det[1], n_all - n_odd), ("p_notify", note[0] - note[1], det[0] - det[1])):
        lo, hi = wilson_interval(k, n)
        out.update({name: k / n if n else math.nan, f"{name}_lo": float(lo), f"{name}_hi": float(hi)})
    k = note[0] - note[1]
    mean = (all_runs["time_notify"] * note[0] - odd["time_notify"] * note[1]) / k if k else math.nan
    sd = (all_runs["time_notify_hi"] - all_runs["time_notify"]) / Z95 * math.sqrt(note[0])
    half = Z95 * sd / math.sqrt(k) if k else math.nan
    out.update({"time_notify": mean, "time_notify_lo": mean - half, "time_notify_hi": mean + half})
    return out


def squared_z(a: dict[str, float], b: dict[str, float]) -> float:
    """The fit's criterion: the sum over ``AGREE`` of the squared differences ``a - b``, each in
    units of its standard error (those without one left out)."""
    from swarmscout.metrics import Z95

    total = 0.0
    for m in AGREE:
        d, lo, hi = difference(a, b, m)
        if math.isfinite(d) and hi > lo:
            total += (d / ((hi - lo) / (2 * Z95))) ** 2
    return total


def _table_half(df: pd.DataFrame, parity: int | None) -> dict[str, float]:
    return metrics_row(df if parity is None else df[df.run % 2 == parity], LOOP_TD)


def run_table(table: Path, fields: dict[str, Any]) -> None:
    """The protocol model with ``fields`` against ns-3's published figures (``table``): at
    every point of the table, runs 0-199 at each message loss of ``FIT_LOSS``; one loss for
    all points, chosen on the even runs (the smallest sum over points and metrics of
    ``squared_z``); the agreement on the odd runs and on all, without loss and with the loss
    chosen."""
    from swarmscout import simulate
    from swarmscout.errors import ScenarioError
    from swarmscout.scenario import make_scenario

    # the fields first: a bad one is refused before any table is read or run made
    make_scenario({"network": "protocol", **fields, "message_loss": 0.0}, "--fields")
    ns3 = parse_agreement_table(table.read_text()) if table.is_file() else {}
    if not ns3 or any(set(halves) != {"all", "odd"} for halves in ns3.values()):
        raise ScenarioError(f"--table: `{table}` has no agreement table with both halves of every point",
                            "docs/network.md, or a copy of it")
    runs: dict[tuple[str, float], pd.DataFrame] = {}
    for point in sorted(ns3):
        planner, drones, rc = point.split("-")
        for loss in FIT_LOSS:
            sc = make_scenario({"network": "protocol", "planner": planner, "drones": int(drones),
                                "comm_range": float(rc), **fields, "message_loss": loss}, "--fields")
            runs[(point, loss)] = simulate(sc, 200, SEED, target_durations=[LOOP_TD])
    fit = {loss: sum(squared_z(even_half(ns3[p]["all"], ns3[p]["odd"]), _table_half(runs[(p, loss)], 0)) for p in ns3)
           for loss in FIT_LOSS}
    chosen = min(fit, key=lambda x: fit[x])
    print("fit on the even runs (sum of squared z over points and metrics): "
          + ", ".join(f"{loss:g}: {v:.1f}" for loss, v in fit.items()) + f"; chosen {chosen:g}\n")
    print("| point | runs | model | p_detect ns-3 / model | agree | p_notify ns-3 / model | agree | delay ns-3 / model (s) | agree |")
    print("|---|---|---|---|---|---|---|---|---|")
    bad = {}
    for name, parity in (("odd", 1), ("all", None)):
        for loss in sorted({0.0, chosen}):
            label = f"message_loss = {loss:g}" + (", fitted" if loss == chosen else "")
            rows = [(p, agreement_cells(ns3[p][name], _table_half(runs[(p, loss)], parity))) for p in sorted(ns3)]
            bad[(name, loss)] = sum(k for _, (_, k) in rows)
            for p, (cells, _) in rows:
                print(f"| {p} ({name}) | {int(ns3[p][name]['runs'])} | {label} | {cells} |")
    print("\ncomparisons outside their interval (of 36): "
          + ", ".join(f"{name} runs, loss {loss:g}: {k}" for (name, loss), k in bad.items()))


def agreement_cells(a: dict[str, float], b: dict[str, float]) -> tuple[str, int]:
    """The table's cells of ``a`` against ``b`` for each metric of ``AGREE``, and how many of
    the differences' intervals leave out 0."""
    cells, outside = [], 0
    for m in AGREE:
        d, lo, hi = difference(a, b, m)
        ok = lo <= 0 <= hi
        outside += not ok
        f = fmt_p if m.startswith("p_") else fmt_t
        cells.append(f"{f(a, m)} / {f(b, m)} | {'yes' if ok else '**no**'} {d:+.3g} [{lo:+.3g}, {hi:+.3g}]")
    return " | ".join(cells), outside


#: The fields each subcommand sets itself, refused in its ``--fields``.
OWN_FIELDS = {"table": ("network", "planner", "drones", "comm_range", "message_loss"),
              "planners": ("network", "planner", "drones", "comm_range"),
              "hello": ("network", "planner", "drones", "comm_range", "hello_interval", "message_loss")}


def parse_fields(items: Iterable[str], what: str = "table") -> dict[str, Any]:
    """``--fields name=value ...``: scenario fields, each value read as TOML (a bare word as a
    string); a field the subcommand ``what`` sets itself (``OWN_FIELDS``) is refused."""
    import tomllib

    from swarmscout.errors import ScenarioError

    out: dict[str, Any] = {}
    for item in items:
        name, eq, value = item.partition("=")
        if not eq or not name:
            raise ScenarioError(f"--fields: `{item}` is not allowed", "write name=value, e.g. tc_senders=mpr")
        if name in OWN_FIELDS.get(what, ()):
            raise ScenarioError(f"--fields: `{name}` is set by `{what}` itself (it runs over it)",
                                f"leave out {', '.join(OWN_FIELDS[what])}")
        try:
            out[name] = tomllib.loads(f"v = {value}")["v"]
        except tomllib.TOMLDecodeError:
            out[name] = value
    return out


def difference(x: dict[str, float], y: dict[str, float], m: str) -> tuple[float, float, float]:
    """``x[m] - y[m]`` with a 95% interval from both estimates' standard errors (each taken from
    its own 95% interval: half-width / 1.96), as for two independent samples."""
    from swarmscout.metrics import Z95

    se = math.hypot((x[f"{m}_hi"] - x[f"{m}_lo"]) / (2 * Z95), (y[f"{m}_hi"] - y[f"{m}_lo"]) / (2 * Z95))
    d = x[m] - y[m]
    return d, d - Z95 * se, d + Z95 * se


def _read(folder: Path) -> pd.DataFrame | None:
    path = folder / "runs.parquet"
    return pd.read_parquet(path) if path.exists() else None


def _point(df: pd.DataFrame, **fields: Any) -> pd.DataFrame:
    keep = np.ones(len(df), bool)
    for k, v in fields.items():
        keep &= np.isclose(df[k].to_numpy(float), v) if isinstance(v, float) else (df[k].to_numpy() == v)
    return df[keep]


def planners_tables(df: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per (t_d, r_c, N, network, planner): the metrics; per (t_d, r_c, N, network): the gain."""
    rows, gains = [], []
    for td in TDS:
        for rc in RANGES:
            for n in DRONES:
                for net in ("ideal", "protocol"):
                    runs = {p: _point(df, comm_range=rc, drones=n, network=net, planner=p) for p in PLANNERS}
                    for p, d in runs.items():
                        rows.append(dict(t_d=td, comm_range=rc, drones=n, network=net, planner=p, **metrics_row(d, td)))
                    gains.append(dict(t_d=td, comm_range=rc, drones=n, network=net,
                                      **gain_row(runs["coverage"], runs["connectivity"], td)))
    return pd.DataFrame(rows), pd.DataFrame(gains)


def hello_table(df: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for td in TDS:
        for n, rc in HELLO_POINTS:
            for h in HELLO:
                for loss in LOSS:
                    at = dict(drones=n, comm_range=rc, hello_interval=h, message_loss=loss)
                    cov = _point(df, planner="coverage", **at)
                    conn = _point(df, planner="connectivity", **at)
                    rows.append(dict(t_d=td, **at, **gain_row(cov, conn, td),
                                     p_notify_cov=metrics_row(cov, td)["p_notify"],
                                     p_notify_conn=metrics_row(conn, td)["p_notify"],
                                     delay_cov=metrics_row(cov, td)["time_notify"],
                                     delay_conn=metrics_row(conn, td)["time_notify"]))
    return pd.DataFrame(rows)


def replay_frame(df: pd.DataFrame) -> pd.DataFrame:
    """The open-loop replay's rows as records (``t_detect``, ``t_notify``: ns-3's delivery)."""
    return pd.DataFrame({"run": df["run"].to_numpy(), "t_detect": df["t_detect"].to_numpy(float),
                         "t_notify": np.where(df["ns3_delivered"].to_numpy(bool), df["ns3_time"].to_numpy(float), np.nan),
                         "immediate": np.zeros(len(df), bool)})


AGREE = ("p_detect", "p_notify", "time_notify")


def agreement(a: pd.DataFrame, b: pd.DataFrame, td: float) -> dict[str, Any]:
    """Metrics of two sets of runs of one point and, per metric of ``AGREE``, their difference
    ``a - b`` with its interval and whether that interval holds 0."""
    ma, mb = metrics_row(a, td), metrics_row(b, td)
    out: dict[str, Any] = {"runs": len(a)}
    for m in AGREE:
        d, lo, hi = difference(ma, mb, m)
        out.update({f"{m}_a": fmt_p(ma, m) if m.startswith("p_") else fmt_t(ma, m),
                    f"{m}_b": fmt_p(mb, m) if m.startswith("p_") else fmt_t(mb, m),
                    f"{m}_diff": d, f"{m}_diff_lo": lo, f"{m}_diff_hi": hi,
                    f"{m}_agree": bool(lo <= 0 <= hi) if math.isfinite(d) else None})
    return out


def fit_loss(ns3: pd.DataFrame, model: dict[float, pd.DataFrame], td: float) -> float:
    """The message loss whose protocol-model runs are nearest ns-3's on the given runs: the
    smallest sum over ``AGREE`` of the squared difference in units of its standard error."""
    from swarmscout.metrics import Z95

    def score(d: pd.DataFrame) -> float:
        total = 0.0
        for m in AGREE:
            diff, lo, hi = difference(metrics_row(d, td), metrics_row(ns3, td), m)
            if math.isfinite(diff) and hi > lo:
                total += (diff / ((hi - lo) / (2 * Z95))) ** 2
        return total

    return min(model, key=lambda loss: score(model[loss]))


def loop_report(out: Path) -> pd.DataFrame:
    """Per closed-loop point: ns-3 against the protocol model (default fields, and message_loss
    fitted on the even runs) and against the open-loop replay, on the odd runs and all runs."""
    rows = []
    for folder in sorted((out / "loop").glob("*")):
        ns3 = _read(folder)
        if ns3 is None:
            continue
        planner, drones, rc = folder.name.split("-")
        drones, rc = int(drones), float(rc)
        runs = ns3["run"].to_numpy()
        fit_folder = out / "fit" / folder.name
        model_all = _read(fit_folder)
        if model_all is None:
            continue
        model = {loss: _point(model_all, message_loss=loss) for loss in FIT_LOSS}
        model = {k: v[v["run"].isin(runs)] for k, v in model.items()}
        even = ns3[ns3.run % 2 == 0]
        fitted = fit_loss(even, {k: v[v.run % 2 == 0] for k, v in model.items()}, LOOP_TD)
        replay = None
        parts = sorted((out / "replay" / folder.name).glob("runs-*.parquet"))
        if parts:
            replay = replay_frame(pd.concat([pd.read_parquet(p) for p in parts], ignore_index=True))
        for half, sel in (("odd", lambda d: d[d.run % 2 == 1]), ("all", lambda d: d)):
            versus = {"model (defaults)": model[0.0], f"model (message_loss = {fitted:g}, fitted)": model[fitted]}
            if replay is not None:
                versus["open-loop replay"] = replay[replay.run.isin(runs)]
            for name, other in versus.items():
                a, b = pair_by_run(sel(ns3), sel(other))
                rows.append(dict(point=folder.name, planner=planner, drones=drones, comm_range=rc, runs_of=half,
                                 against=name, fitted_loss=fitted, **agreement(a, b, LOOP_TD)))
    return pd.DataFrame(rows)


NETWORKS = ("ideal", "protocol model", "ns-3 closed loop")


def _closed_loops(out: Path) -> dict[tuple[int, float], dict[str, pd.DataFrame]]:
    """The closed loop's runs under OUT/loop, by (drones, r_c) and planner."""
    loops: dict[tuple[int, float], dict[str, pd.DataFrame]] = {}
    for folder in sorted((out / "loop").glob("*")):
        ns3 = _read(folder)
        if ns3 is None:
            continue
        # the closed loop flies t_d = LOOP_TD with the target there from t = 0: its success
        # within a shorter t_d is its notification by then, as in the grid's runs
        ns3 = ns3.drop(columns="t_d", errors="ignore")
        planner, drones, rc = folder.name.rsplit("-", 2)
        loops.setdefault((int(drones), float(rc)), {})[planner] = ns3
    return loops


def _closed_loop_diffs(ns3: pd.DataFrame, nets: dict[str, pd.DataFrame], **at: Any) -> list[dict[str, Any]]:
    """The closed loop's p_success minus each engine network's, paired by run, at both t_d."""
    rows = []
    for td in TDS:
        for net in NETWORKS[:2]:
            a, b = pair_by_run(ns3, nets[net])
            m, lo, hi, k = paired_gain(notified(a.t_notify, td).astype(float), notified(b.t_notify, td).astype(float))
            rows.append(dict(t_d=td, **at, against=net, pairs=k, diff=m, diff_lo=lo, diff_hi=hi))
    return rows


def loop_planners(out: Path, planners: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """Every planner with a closed loop, on its closed-loop runs: its metrics under the ideal
    network and the protocol model (the ``planners`` grid's runs of those numbers: the same
    targets) and under the ns-3 closed loop, at both t_d, and the closed loop's p_success
    minus each engine network's, paired by run; and, where coverage and connectivity both ran
    in closed loop, connectivity's gain over coverage under each network, on the runs all six
    have."""
    rows, gains, diffs = [], [], []
    for (n, rc), by_planner in sorted(_closed_loops(out).items()):
        nets: dict[str, dict[str, pd.DataFrame]] = {}
        for planner, ns3 in by_planner.items():
            runs = ns3["run"].to_numpy()
            grid = {net: _point(planners, planner=planner, drones=n, comm_range=rc, network=net)
                    for net in ("ideal", "protocol")}
            nets[planner] = {"ideal": grid["ideal"][grid["ideal"].run.isin(runs)],
                             "protocol model": grid["protocol"][grid["protocol"].run.isin(runs)],
                             "ns-3 closed loop": ns3}
            rows += [dict(t_d=td, drones=n, comm_range=rc, planner=planner, network=net, **metrics_row(d, td))
                     for td in TDS for net, d in nets[planner].items()]
            diffs += _closed_loop_diffs(ns3, nets[planner], drones=n, comm_range=rc, planner=planner)
        if "coverage" in nets and "connectivity" in nets:
            both = functools.reduce(np.intersect1d, (d.run.to_numpy() for p in ("coverage", "connectivity")
                                                     for d in nets[p].values()))
            for td in TDS:
                for net in NETWORKS:
                    cov, conn = (nets[p][net][nets[p][net].run.isin(both)] for p in ("coverage", "connectivity"))
                    gains.append(dict(t_d=td, drones=n, comm_range=rc, network=net, **gain_row(cov, conn, td)))
    return pd.DataFrame(rows), pd.DataFrame(gains), pd.DataFrame(diffs)


GAIN_PANELS = (("gain_delay", "delay from detection (both notified):\ncoverage - connectivity (s)"),
               ("gain_time", "restricted mean time to notify:\ncoverage - connectivity (s)"),
               ("gain_p_success", "p_success:\nconnectivity - coverage"))


def _errorbar(ax: Any, x: np.ndarray, g: pd.DataFrame, m: str, **kw: Any) -> None:
    ax.errorbar(x, g[m], yerr=[g[m] - g[m + "_lo"], g[m + "_hi"] - g[m]], capsize=3, **kw)


def gain_figure(path: Path, gains: pd.DataFrame) -> Path:
    """The connectivity planner's gain against N_m, per r_c and network, at both t_d."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(GAIN_PANELS), 2, figsize=(10, 10), sharex=True)
    for col, td in enumerate(TDS):
        for row, (m, label) in enumerate(GAIN_PANELS):
            ax = axes[row, col]
            for rc, colour in zip(RANGES, ("tab:blue", "tab:orange")):
                for net, style, dx in (("ideal", "-", -0.3), ("protocol", "--", 0.3)):
                    g = gains[(gains.t_d == td) & (gains.comm_range == rc) & (gains.network == net)].sort_values("drones")
                    _errorbar(ax, g.drones.to_numpy(float) + dx, g, m, fmt="o" + style, color=colour,
                              label=f"r_c = {rc:g} m, {net}")
            ax.axhline(0, color="grey", lw=0.8)
            ax.set(title=f"t_d = {td:g} s", ylabel=label, xticks=DRONES)
    return _finish(fig, axes, path, "drones N_m",
                   "Connectivity planner's gain over coverage, paired 95% intervals (1000 runs per point)")


def hello_figure(path: Path, hello: pd.DataFrame, td: float = 2400.0) -> Path:
    """The gain against the hello interval, one line per message loss, at each hello point."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(GAIN_PANELS), len(HELLO_POINTS), figsize=(5 * len(HELLO_POINTS), 10), sharex=True,
                             squeeze=False)
    for col, (n, rc) in enumerate(HELLO_POINTS):
        for row, (m, label) in enumerate(GAIN_PANELS):
            ax = axes[row, col]
            for k, loss in enumerate(LOSS):
                g = hello[(hello.t_d == td) & (hello.drones == n) & (hello.comm_range == rc)
                          & np.isclose(hello.message_loss, loss)].sort_values("hello_interval")
                _errorbar(ax, g.hello_interval.to_numpy(float) * (1 + 0.03 * (k - 1.5)), g, m, fmt="o-",
                          label=f"message_loss = {loss:g}")
            ax.axhline(0, color="grey", lw=0.8)
            ax.set_xscale("log")
            ax.set_xticks(HELLO, [f"{h:g}" for h in HELLO])
            ax.minorticks_off()
            ax.set(title=f"{n} drones, r_c = {rc:g} m, t_d = {td:g} s", ylabel=label)
    return _finish(fig, axes, path, "hello_interval (s)",
                   "Protocol network: connectivity's gain vs hello interval and loss (paired 95% intervals)")


def loop_figure(path: Path, metrics: pd.DataFrame) -> Path:
    """p_success of each planner with a closed loop, at both t_d, under the three networks, on
    the closed loop's runs: one panel per planner and t_d, the points along x."""
    import matplotlib.pyplot as plt

    planners = [p for p in PLANNERS if p in set(metrics.planner)]
    points = sorted({(int(n), float(rc)) for n, rc in zip(metrics.drones, metrics.comm_range)})
    fig, axes = plt.subplots(len(TDS), len(planners), figsize=(4 * len(planners), 7), sharey="row", squeeze=False)
    for row, td in enumerate(TDS):
        for col, planner in enumerate(planners):
            ax = axes[row, col]
            for k, (net, colour) in enumerate(zip(NETWORKS, ("tab:grey", "tab:blue", "tab:red"))):
                g = metrics[(metrics.t_d == td) & (metrics.planner == planner) & (metrics.network == net)]
                at = {(int(r.drones), float(r.comm_range)): r for r in g.itertuples()}
                xs = [i + 0.2 * (k - 1) for i, pt in enumerate(points) if pt in at]
                rs = [at[pt] for pt in points if pt in at]
                ax.errorbar(xs, [r.p_success for r in rs],
                            yerr=[[r.p_success - r.p_success_lo for r in rs], [r.p_success_hi - r.p_success for r in rs]],
                            fmt="o", capsize=2, color=colour, label=net)
            ax.set_xticks(range(len(points)), [f"{n}\n{rc:g} m" for n, rc in points], fontsize=8)
            ax.set(title=f"{planner}, t_d = {td:g} s", ylabel="p_success" if col == 0 else None)
    return _finish(fig, axes, path, "drones, r_c",
                   "p_success under the ideal network, the protocol model and ns-3 in closed loop (95% Wilson)")


def _finish(fig: Any, axes: Any, path: Path, xlabel: str, title: str) -> Path:
    """Label the bottom row, add the legend and the title, write the figure to ``path``."""
    import matplotlib.pyplot as plt

    for ax in axes[-1]:
        ax.set_xlabel(xlabel)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def print_planners(metrics: pd.DataFrame, gains: pd.DataFrame) -> None:
    for td in TDS:
        print(f"\n### t_d = {td:g} s\n")
        print("| r_c (m) | N | planner | p_success ideal | p_success protocol | p_notify ideal | p_notify protocol "
              "| delay ideal (s) | delay protocol (s) |")
        print("|---|---|---|---|---|---|---|---|---|")
        for rc in RANGES:
            for n in DRONES:
                for p in PLANNERS:
                    r = {net: metrics[(metrics.t_d == td) & (metrics.comm_range == rc) & (metrics.drones == n)
                                      & (metrics.planner == p) & (metrics.network == net)].iloc[0] for net in ("ideal", "protocol")}
                    print(f"| {rc:g} | {n} | {p} | {fmt_p(r['ideal'], 'p_success')} | {fmt_p(r['protocol'], 'p_success')} "
                          f"| {fmt_p(r['ideal'], 'p_notify')} | {fmt_p(r['protocol'], 'p_notify')} "
                          f"| {fmt_t(r['ideal'], 'time_notify')} | {fmt_t(r['protocol'], 'time_notify')} |")
    print("\n### connectivity's gain over coverage (paired)\n")
    print("| t_d (s) | r_c (m) | N | p_success, ideal | protocol | time to notify (s), ideal | protocol "
          "| delay (s), ideal | protocol |")
    print("|---|---|---|---|---|---|---|---|---|")
    for td, rc, n in gains[["t_d", "comm_range", "drones"]].drop_duplicates().itertuples(index=False):
        r = {net: gains[(gains.t_d == td) & (gains.comm_range == rc) & (gains.drones == n) & (gains.network == net)].iloc[0]
             for net in ("ideal", "protocol")}
        print(f"| {td:g} | {rc:g} | {int(n)} | {_signed(r['ideal'], 'gain_p_success', 3)} | {_signed(r['protocol'], 'gain_p_success', 3)} "
              f"| {_signed(r['ideal'], 'gain_time', 0)} | {_signed(r['protocol'], 'gain_time', 0)} "
              f"| {_signed(r['ideal'], 'gain_delay', 0)} | {_signed(r['protocol'], 'gain_delay', 0)} |")


def print_hello(hello: pd.DataFrame) -> None:
    print("\n### hello interval x message loss (protocol network, t_d = 2400 s)\n")
    print("| N | r_c (m) | hello (s) | loss | gain in delay (s) | gain in time to notify (s) | gain in p_success |")
    print("|---|---|---|---|---|---|---|")
    for _, r in hello[hello.t_d == 2400.0].iterrows():
        print(f"| {int(r.drones)} | {r.comm_range:g} | {r.hello_interval:g} | {r.message_loss:g} "
              f"| {_signed(r, 'gain_delay', 0)} | {_signed(r, 'gain_time', 0)} | {_signed(r, 'gain_p_success', 3)} |")


def print_loop(loop: pd.DataFrame) -> None:
    print("\n### ns-3 closed loop (a) against (b)\n")
    print("| point | runs | against (b) | p_detect a / b | agree | p_notify a / b | agree | delay a / b (s) | agree |")
    print("|---|---|---|---|---|---|---|---|---|")
    for _, r in loop.iterrows():
        cells = " | ".join(f"{r[m + '_a']} / {r[m + '_b']} | {_agree(r, m)}" for m in AGREE)
        print(f"| {r.point} ({r.runs_of}) | {r.runs} | {r.against} | {cells} |")


def print_loop_planners(metrics: pd.DataFrame, gains: pd.DataFrame, diffs: pd.DataFrame) -> None:
    short, long = TDS
    print("\n### the planners under the three networks, on the closed loop's runs\n")
    print(f"| r_c (m) | N | planner | runs | p_success, t_d = {short:g} s: ideal | protocol model | ns-3 closed loop "
          f"| p_success, t_d = {long:g} s: ideal | protocol model | ns-3 closed loop "
          f"| delay (s), t_d = {long:g} s: ideal | protocol model | ns-3 closed loop |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (rc, n, planner), g in metrics.groupby(["comm_range", "drones", "planner"], sort=False):
        r = {(row.t_d, row.network): row._asdict() for row in g.itertuples()}
        cells = [fmt_p(r[td, net], "p_success") for td in TDS for net in NETWORKS]
        cells += [fmt_t(r[long, net], "time_notify") for net in NETWORKS]
        print(f"| {rc:g} | {n} | {planner} | {r[long, NETWORKS[-1]]['runs']} | {' | '.join(cells)} |")
    print("\n### the ns-3 closed loop's p_success minus the engine's (paired by run)\n")
    print(f"| r_c (m) | N | planner | pairs | t_d = {short:g} s: - ideal | - protocol model "
          f"| t_d = {long:g} s: - ideal | - protocol model |")
    print("|---|---|---|---|---|---|---|---|")
    for (rc, n, planner), g in diffs.groupby(["comm_range", "drones", "planner"], sort=False):
        r = {(row.t_d, row.against): row._asdict() for row in g.itertuples()}
        cells = [_signed_diff(r[td, net]) for td in TDS for net in NETWORKS[:2]]
        print(f"| {rc:g} | {n} | {planner} | {r[long, NETWORKS[0]]['pairs']} | {' | '.join(cells)} |")
    if gains.empty:
        # no point of the closed loop has both coverage and connectivity (yet)
        return
    print("\n### connectivity's gain over coverage under the three networks (paired, closed loop's runs)\n")
    print("| t_d (s) | r_c (m) | N | pairs | p_success: ideal | protocol model | ns-3 closed loop "
          "| delay (s), both notified: ideal | protocol model | ns-3 closed loop |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (td, rc, n), g in gains.groupby(["t_d", "comm_range", "drones"], sort=False):
        r = {row.network: row._asdict() for row in g.itertuples()}
        cells = " | ".join(_signed(r[net], "gain_p_success", 3) for net in NETWORKS)
        # within the short t_d a notification is almost always immediate: no delay to compare
        delays = " | ".join(_signed(r[net], "gain_delay", 0) if td == long else "-" for net in NETWORKS)
        print(f"| {td:g} | {rc:g} | {n} | {r[NETWORKS[-1]]['pairs']} | {cells} | {delays} |")


#: CPU s per simulated s of a 26-drone closed-loop run (coverage, r_c = 1000 m, docs/ns3.md's
#: measurement), for the points where none is measured here.
CPU_PER_SIM_S_26 = 0.08


def cost_estimate(out: Path, planners: pd.DataFrame, runs: int = 200) -> pd.DataFrame:
    """What ``runs`` closed-loop runs of each ns-3 study point cost: the mission time a run
    simulates (to its notification or t_d, from the protocol model's runs 0..runs-1 of that
    point) times the CPU per simulated second measured in OUT/cost.jsonl at that point
    (26 drones: ``CPU_PER_SIM_S_26``)."""
    path = out / "cost.jsonl"
    measured = pd.DataFrame([json.loads(x) for x in path.read_text().splitlines()]) if path.exists() else pd.DataFrame()
    if len(measured) and "drones" in measured:
        measured["drones"] = measured["drones"].fillna(6).astype(int)
    rows = []
    for planner in ("coverage", "connectivity"):
        for n in DRONES:
            for rc in RANGES:
                d = _point(planners, planner=planner, drones=n, comm_range=rc, network="protocol")
                sim = capped_time(d[d.run < runs].t_notify, LOOP_TD).mean()
                m = measured[(measured.planner == planner) & (measured.drones == n) & (measured.comm_range == rc)] \
                    if len(measured) else measured
                rate = m.cpu_s.sum() / m.simulated_s.sum() if len(m) else (CPU_PER_SIM_S_26 if n == 26 else math.nan)
                rows.append(dict(planner=planner, drones=n, comm_range=rc, simulated_s_per_run=sim, measured_runs=len(m),
                                 cpu_per_sim_s=rate, cpu_h=runs * sim * rate / 3600))
    return pd.DataFrame(rows)


def print_cost(cost: pd.DataFrame) -> None:
    print("\n### closed loop: CPU of 200 runs per point\n")
    print("| planner | N | r_c (m) | simulated s per run | CPU s per simulated s (runs measured) | CPU-hours, 200 runs |")
    print("|---|---|---|---|---|---|")
    for r in cost.itertuples():
        print(f"| {r.planner} | {r.drones} | {r.comm_range:g} | {r.simulated_s_per_run:.0f} | {r.cpu_per_sim_s:.4f} "
              f"({r.measured_runs}) | {r.cpu_h:.2f} |")
    print(f"| all | | | | | {cost.cpu_h.sum():.1f} |")


def report(out: Path, img: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    df = _read(out / "planners")
    if df is None:
        raise SystemExit(f"{out / 'planners'} has no runs.parquet yet: run `planners` first")
    img.mkdir(parents=True, exist_ok=True)
    metrics, gains = planners_tables(df)
    metrics.to_csv(out / "planners_metrics.csv", index=False)
    gains.to_csv(out / "planners_gain.csv", index=False)
    print(f"wrote {gain_figure(img / 'network_gain.png', gains)}")
    print_planners(metrics, gains)
    cost = cost_estimate(out, df)
    cost.to_csv(out / "loop_cost.csv", index=False)
    print_cost(cost)
    hello_df = _read(out / "hello")
    if hello_df is not None:
        hello = hello_table(hello_df)
        hello.to_csv(out / "hello_gain.csv", index=False)
        print(f"wrote {hello_figure(img / 'network_hello.png', hello)}")
        print_hello(hello)
    loop = loop_report(out)
    if len(loop):
        loop.to_csv(out / "loop_agreement.csv", index=False)
        print_loop(loop)
    loop_metrics, loop_gains, loop_diffs = loop_planners(out, df)
    if len(loop_metrics):
        loop_metrics.to_csv(out / "loop_planners.csv", index=False)
        loop_gains.to_csv(out / "loop_gain.csv", index=False)
        loop_diffs.to_csv(out / "loop_planners_diff.csv", index=False)
        print(f"wrote {loop_figure(img / 'network_loop.png', loop_metrics)}")
        print_loop_planners(loop_metrics, loop_gains, loop_diffs)


def _signed_diff(r: dict[str, Any]) -> str:
    """A paired difference with its interval, in bold where the interval leaves out 0."""
    text = f"{r['diff']:+.3f} [{r['diff_lo']:+.3f}, {r['diff_hi']:+.3f}]"
    return f"**{text}**" if r["diff_lo"] > 0 or r["diff_hi"] < 0 else text


def _signed(r: Any, m: str, digits: int) -> str:
    return f"{r[m]:+.{digits}f} [{r[m + '_lo']:+.{digits}f}, {r[m + '_hi']:+.{digits}f}]"


def _agree(r: Any, m: str) -> str:
    if r[m + "_agree"] is None or (isinstance(r[m + "_agree"], float) and math.isnan(r[m + "_agree"])):
        return "-"
    d = f"{r[m + '_diff']:+.3g} [{r[m + '_diff_lo']:+.3g}, {r[m + '_diff_hi']:+.3g}]"
    return ("yes " if r[m + "_agree"] else "**no** ") + d


def _index(text: str) -> int:
    """A whole number >= 0, for argparse (which then exits 2 naming the option)."""
    try:
        n = int(text)
    except ValueError:
        n = -1
    if n < 0:
        raise argparse.ArgumentTypeError(f"`{text}` is not a whole number >= 0")
    return n


def _count(text: str) -> int:
    """A whole number >= 1, for argparse (which then exits 2 naming the option)."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"`{text}` is not a whole number >= 1")
    return n


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=("planners", "hello", "loop", "fit", "replay", "cost", "trace", "table", "report"))
    ap.add_argument("--runs", type=_count, default=None,
                    help="runs per point (1000; loop, fit, replay: 200; cost: 4; trace: 7)")
    ap.add_argument("--first-run", type=_index, default=0, help="replay, trace: the first run")
    ap.add_argument("--threads", type=_count, default=1,
                    help="threads of the engine's sweeps; loop: closed-loop tasks at a time, each with its ns-3 (1)")
    ap.add_argument("--jobs", type=_count, default=1, help="replay: ns-3 processes at a time (1)")
    ap.add_argument("--task-runs", type=_count, default=10, help="loop: runs per task file (10)")
    ap.add_argument("--drones", type=int, default=6, help="cost: the team's size (6)")
    ap.add_argument("--point", default="coverage:6:1000", help="loop, fit, replay, trace: planner:drones:comm_range")
    ap.add_argument("--fields", nargs="*", default=[],
                    help="table, planners, hello: the protocol model's scenario fields, name=value ... "
                         "(planners: then the protocol model only; give another --out)")
    ap.add_argument("--table", type=Path, default=Path("docs/network.md"),
                    help="table: where ns-3's figures are (docs/network.md's agreement table)")
    ap.add_argument("--out", type=Path, default=Path("results/network-study"))
    ap.add_argument("--img", type=Path, default=Path("docs/img"))
    a = ap.parse_args(argv)
    from swarmscout.errors import SwarmscoutError

    try:
        _run(a)
    except SwarmscoutError as err:
        # a bad point or field: what is wrong and what is allowed, exit 2, no traceback
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None


def _run(a: argparse.Namespace) -> None:
    if a.what == "planners":
        _sweep(planners_spec(parse_fields(a.fields, "planners")), a.out / "planners", a.runs or 1000, a.threads)
    elif a.what == "hello":
        _sweep(hello_spec(parse_fields(a.fields, "hello")), a.out / "hello", a.runs or 1000, a.threads)
    elif a.what == "loop":
        run_loop(a.out, parse_point(a.point), a.runs or 200, a.task_runs, a.threads)
    elif a.what == "fit":
        point = parse_point(a.point)
        _sweep(model_spec(FIT_LOSS, *point), a.out / "fit" / point_name(*point), a.runs or 200, a.threads)
    elif a.what == "replay":
        run_replay(a.out, parse_point(a.point), a.runs or 200, a.first_run, a.jobs)
    elif a.what == "cost":
        run_cost(a.out, a.runs or 4, a.drones)
    elif a.what == "trace":
        run_trace(parse_point(a.point), a.runs or 7, a.first_run)
    elif a.what == "table":
        run_table(a.table, parse_fields(a.fields, "table"))
    else:
        report(a.out, a.img)


if __name__ == "__main__":
    main()
