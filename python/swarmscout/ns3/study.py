"""The disc model against ns-3: the paper's coverage and connectivity planners, 6/15/26 drones,
r_c 500/1000 m, t_d 2400 s, each run's notification in the engine and its delivery in ns-3
with OLSR and with AODV (``swarmscout study ns3``).

Runs are done in chunks (``first_run``, ``runs``), one Parquet file per point, routing and
chunk under ``out/runs/``, so a study can be extended (more runs) or resumed; the summary and
the figures are made from every chunk found.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import pandas as pd

from ..scenario import make_scenario
from .replay import ReplayOptions, replay_runs, write_table
from .summary import summarize

__all__ = ["PLANNERS", "DRONES", "COMM_RANGES", "ROUTINGS", "TD", "run_study", "explain", "load_study", "route_availability", "write_figures"]

PLANNERS = ("coverage", "connectivity")
DRONES = (6, 15, 26)
COMM_RANGES = (500.0, 1000.0)
ROUTINGS = ("olsr", "aodv")
TD = 2400.0


def _chunk_path(out: Path, planner: str, n: int, rc: float, routing: str, first: int, runs: int) -> Path:
    return out / "runs" / f"{planner}-{n}-{rc:g}-{routing}-{first}-{runs}.parquet"


def run_study(out: Path, runs: int, seed: int = 1, first_run: int = 0, jobs: int | None = None,
              planners=PLANNERS, drones=DRONES, comm_ranges=COMM_RANGES, routings=ROUTINGS,
              window: str = "route", say: Callable[[str], None] = print) -> pd.DataFrame:
    """Replay runs ``first_run .. first_run + runs - 1`` of every point (skipping chunks already
    written); returns the summary of every chunk under ``out``."""
    for planner in planners:
        for n in drones:
            for rc in comm_ranges:
                sc = make_scenario({"planner": planner, "drones": n, "comm_range": rc}, source="study ns3")
                for routing in routings:
                    path = _chunk_path(out, planner, n, rc, routing, first_run, runs)
                    if path.exists():
                        continue
                    df = replay_runs(sc, runs, seed, TD, ReplayOptions(routing=routing, window=window), first_run=first_run, jobs=jobs)
                    write_table(df, path, sc, seed, df.attrs["ns3_version"])
                    s = summarize(df).iloc[0]
                    say(f"{planner:12s} N={n:2d} r_c={rc:5g} {routing}: p_notify engine {s.p_notify_engine:.3f} "
                        f"ns-3 {s.p_notify_ns3:.3f}, delay engine {s.delay_engine:.1f} s ns-3 {s.delay_ns3:.1f} s, "
                        f"{s.wall_s:.0f} s of ns-3")
    return summarize(load_study(out))


def load_study(out: Path) -> pd.DataFrame:
    """Every run under ``out/runs`` (a run found in two chunks counts once)."""
    files = sorted((out / "runs").glob("*.parquet"))
    if not files:
        return pd.DataFrame()
    df = pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
    return df.drop_duplicates(["planner", "drones", "comm_range", "routing", "seed", "run"]).reset_index(drop=True)


def write_figures(summary: pd.DataFrame, folder: Path) -> list[Path]:
    """p_notify and the mean notification delay against N, per r_c: the engine's disc model
    and ns-3 with each routing protocol, for both planners."""
    import matplotlib
    import numpy as np

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    styles = {"coverage": "--", "connectivity": "-"}
    for what, label in (("p_notify", "p_notify (detected runs notified by t_d)"),
                        ("delay", "mean delay detection -> notification (s)")):
        fig, axes = plt.subplots(1, len(COMM_RANGES), figsize=(11, 4), sharey=True)
        for ax, rc in zip(axes, COMM_RANGES):
            s = summary[summary["comm_range"] == rc]
            for planner in PLANNERS:
                sp = s[s["planner"] == planner]
                eng = sp[sp["routing"] == ROUTINGS[0]].sort_values("drones")
                ax.plot(eng["drones"], eng[f"{what}_engine"], styles[planner], marker="o", ms=10, mfc="none",
                        color="k", zorder=3, label=f"{planner}: disc model")
                for routing, color in zip(ROUTINGS, ("tab:blue", "tab:orange")):
                    r = sp[sp["routing"] == routing].sort_values("drones")
                    mid = r[f"{what}_ns3"]
                    err = np.nan_to_num(np.clip([mid - r[f"{what}_ns3_lo"], r[f"{what}_ns3_hi"] - mid], 0, None))
                    ax.errorbar(r["drones"], mid, yerr=err,
                                fmt=styles[planner], marker="s", color=color, capsize=3,
                                label=f"{planner}: ns-3 {routing.upper()}")
            ax.set_title(f"r_c = {rc:g} m, t_d = {TD:g} s")
            ax.set_xlabel("drones N_m")
            ax.set_xticks(DRONES)
            ax.grid(alpha=0.3)
        axes[0].set_ylabel(label)
        axes[-1].legend(fontsize=7)
        fig.tight_layout()
        p = folder / f"ns3_{what}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


def route_availability(rec, td: float) -> tuple[float, float]:
    """How long a drone that knows has a disc route to the BS: from the engine's notification
    on, without a break (s), and in total within the target's presence (s). Checked at every
    increment end, as the engine checks."""
    import math

    import numpy as np

    from .. import engine

    if not math.isfinite(rec.t_notify):
        return 0.0, 0.0
    sc = rec.scenario_model()
    bs_range = float(sc.to_engine()["bs_range"])
    t0 = rec.target_start
    frames = np.flatnonzero((rec.times >= rec.t_detect) & (rec.times <= t0 + td))
    ok = np.zeros(len(frames), bool)
    for j, k in enumerate(frames):
        p = rec.positions[k]
        hops = np.asarray(engine.hops_to_bs(p[:, 0].tolist(), p[:, 1].tolist(), (float(rec.bs[0]), float(rec.bs[1])),
                                            sc.comm_range, bs_range))
        ok[j] = bool(((hops >= 0) & rec.knowers[k]).any())
    dt = sc.time_step
    start = int(np.searchsorted(rec.times[frames], rec.t_notify - 1e-9))
    run = ok[start:]
    first = (int(np.argmin(run)) if not run.all() else len(run)) * dt
    return first, float(ok.sum()) * dt


def explain(runs: pd.DataFrame, late: float = 10.0) -> pd.DataFrame:
    """For the runs that ns-3 delivered much later than the engine notified (``late`` s more)
    or not at all: how long the engine's route lasted (from its notification on, without a
    break) and in total within t_d. One row per (point, run), shared by the routings."""
    from ..recording import record

    bad = runs[runs["detected"] & runs["engine_notified"]
               & (~runs["ns3_delivered"] | (runs["ns3_delay"] > runs["engine_delay"] + late))]
    rows = []
    for (planner, n, rc, seed, run), g in bad.groupby(["planner", "drones", "comm_range", "seed", "run"]):
        sc = make_scenario({"planner": planner, "drones": int(n), "comm_range": float(rc)}, source="study ns3")
        first, total = route_availability(record(sc, seed=int(seed), run=int(run)), TD)
        rows.append(dict(planner=planner, drones=n, comm_range=rc, run=run, routings=",".join(sorted(g["routing"])),
                         missed=",".join(sorted(g.loc[~g["ns3_delivered"], "routing"])),
                         route_first_s=first, route_total_s=total))
    return pd.DataFrame(rows)
