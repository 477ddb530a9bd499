"""The disc model against ns-3 (``swarmscout study ns3``): each run's notification in the engine
and its delivery in ns-3, over the points of a sweep file, with each routing protocol.

The grid is a sweep file (as in ``swarmscout.sweeps.spec``: ``[sweep]``, ``[scenario]`` with lists,
``[[zip]]``) with an ``[ns3]`` table of replay options (``ReplayOptions``:
``routing`` a protocol or a list of them, each point replayed with each; ``window``, ``standard``,
``channel``, ``retry``, ``interval``, ``senders``, ``warmup``). The default, ``study.toml``
beside this module, is the study of docs/ns3.md: the paper's coverage and connectivity
planners, 6/15/26 drones, r_c 500/1000 m, t_d 2400 s, OLSR and AODV, 200 runs.

Runs are done in chunks (``first_run``, ``runs``), one Parquet file per point, t_d, routing and
chunk under ``out/runs/``, so a study can be extended (more runs) or resumed; ``out/study.json``
holds the grid, and a folder of another grid is refused. The summary and the figures are made
from every chunk found.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Callable

import pandas as pd

from ..errors import ScenarioError, SwarmscoutError
from ..outputs import check_output, check_output_folder, make_output_folder
from ..scenario import make_scenario, read_toml
from ..sweeps.spec import Sweep, parse_sweep
from ..sweeps.tasks import write_bytes_atomic
from .replay import ROUTINGS as ALL_ROUTINGS
from .replay import ReplayOptions, check_jobs, check_replay, replay_request, replay_runs, write_table
from .summary import summarize

__all__ = ["DEFAULT_SWEEP", "Ns3Study", "PLANNERS", "DRONES", "COMM_RANGES", "ROUTINGS", "TD", "run_study", "explain",
           "load_study", "load_study_sweep", "route_availability", "table_text", "write_figures"]

#: The default grid (the study of docs/ns3.md).
DEFAULT_SWEEP = Path(__file__).with_name("study.toml")
PLANNERS = ("coverage", "connectivity")
DRONES = (6, 15, 26)
COMM_RANGES = (500.0, 1000.0)
ROUTINGS = ("olsr", "aodv")
TD = 2400.0
#: Keys of the ``[ns3]`` table: the replay options a study may set.
NS3_KEYS = ("routing", "window", "standard", "channel", "retry", "interval", "senders", "warmup")
#: The point columns every replayed run has (``replay_runs`` adds them).
BASE_COLUMNS = ("planner", "drones", "comm_range")


@dataclass(frozen=True)
class Ns3Study:
    """A study's grid: the sweep's points and target durations, the routings, the other options."""

    sweep: Sweep
    routings: tuple[str, ...]
    options: ReplayOptions

    @property
    def extra(self) -> list[str]:
        """Varied fields besides the point columns every run has."""
        return [f for f in self.sweep.varied if f not in BASE_COLUMNS]

    def fingerprint(self) -> str:
        """What determines the rows: the sweep's points, seed and t_d, the routings and options."""
        opts = {k: v for k, v in asdict(self.options).items() if k not in ("routing", "rng_run")}
        blob = json.dumps({"sweep": self.sweep.fingerprint(), "routings": list(self.routings), "options": opts},
                          sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()


def load_study_sweep(path: str | Path | None = None, runs: int | None = None, seed: int | None = None) -> Ns3Study:
    """Read a study's sweep file (default: ``DEFAULT_SWEEP``); ``runs``/``seed`` override it."""
    p = Path(path) if path is not None else DEFAULT_SWEEP
    source = str(p) if path is not None else "the default ns-3 study"
    data = dict(read_toml(p))
    table = data.pop("ns3", {})
    if not isinstance(table, dict):
        raise ScenarioError(f"invalid sweep ({source}): `ns3` must be a table", "write an [ns3] table")
    for k, v in table.items():
        if k not in NS3_KEYS:
            raise ScenarioError(f"invalid sweep ({source}): ns3.{k}: unknown option (value `{v}`)",
                                "[ns3] takes " + ", ".join(NS3_KEYS))
    routing = table.get("routing", list(ROUTINGS))
    routings = tuple(routing) if isinstance(routing, list) else (routing,)
    if not routings or len(set(routings)) != len(routings) or any(r not in ALL_ROUTINGS for r in routings):
        raise ScenarioError(f"invalid sweep ({source}): ns3.routing: `{routing}` is not allowed",
                            "one of " + ", ".join(ALL_ROUTINGS) + ", or a list of distinct ones")
    settings = data.get("sweep", {})
    if isinstance(settings, dict):
        settings = dict(settings)
        if runs is not None:
            settings["runs"] = runs
        if seed is not None:
            settings["seed"] = seed
        data["sweep"] = settings
    sweep = parse_sweep(data, source=source)
    other = {k: v for k, v in table.items() if k != "routing"}
    try:
        opts = ReplayOptions(routing=routings[0], **other).check()  # type: ignore[arg-type]
    except SwarmscoutError as err:
        raise ScenarioError(f"invalid sweep ({source}): ns3.{err.message}", err.hint) from None
    except TypeError as err:
        raise ScenarioError(f"invalid sweep ({source}): ns3: {err}") from None
    return Ns3Study(sweep=sweep, routings=routings, options=opts)


def _read_parquet(path: Path) -> pd.DataFrame:
    with open(path, "rb") as fh:  # a file object: pyarrow takes only UTF-8 path names
        return pd.read_parquet(fh)


def _label(params: dict[str, Any]) -> str:
    text = "-".join(f"{v:g}" if isinstance(v, float) else str(v) for v in params.values())
    return "".join(c if c.isalnum() or c in "-._" else "_" for c in text)[:80]


def _chunk_path(out: Path, index: int, params: dict[str, Any], td: float, routing: str, first: int, runs: int) -> Path:
    return out / "runs" / f"p{index}-{_label(params)}-td{td:g}-{routing}-{first}-{runs}.parquet"


def _claim_folder(out: Path, study: Ns3Study) -> None:
    """Write ``out/study.json``, or check that the folder holds this grid's results."""
    meta = out / "study.json"
    want = {"format": 1, "fingerprint": study.fingerprint(), "sweep": study.sweep.to_dict(),
            "ns3": {"routing": list(study.routings), **asdict(study.options)}}
    if out.exists() and not out.is_dir():
        raise SwarmscoutError(f"--out: `{out}` is a file, not a folder", "give a folder path with --out")
    check_output_folder(out)
    check_output(meta, "--out")
    if meta.is_file():
        have = json.loads(meta.read_text())
        if have.get("fingerprint") != want["fingerprint"]:
            theirs = (have.get("sweep") or {}).get("sweep", {}).get("seed") if isinstance(have, dict) else None
            if theirs is not None and theirs != study.sweep.seed:
                raise SwarmscoutError(f"--seed: `{out}` holds a study of seed {theirs}, not {study.sweep.seed}",
                                      f"give another --out folder for seed {study.sweep.seed}, or --seed {theirs} "
                                      "to extend that study")
            raise SwarmscoutError(f"--out: `{out}` holds a study of another grid or other options",
                                  "give another --out folder, or the sweep file that folder was made with")
        return
    if any((out / "runs").glob("*.parquet")):
        raise SwarmscoutError(f"--out: `{out}` holds runs without study.json (an older layout)",
                              "give another --out folder")
    make_output_folder(out)
    write_bytes_atomic((json.dumps(want, indent=1, default=str) + "\n").encode(), check_output(meta, "--out"))


def run_study(out: Path, runs: int | None = None, seed: int | None = None, first_run: int = 0, jobs: int | None = None,
              study: Ns3Study | None = None, say: Callable[[str], None] = print) -> pd.DataFrame:
    """Replay runs ``first_run .. first_run + runs - 1`` of every point of ``study`` (default:
    ``load_study_sweep``'s), at each t_d and with each routing (skipping chunks already
    written); ``runs``/``seed`` override the sweep's. Returns the summary of every chunk under ``out``."""
    study = study or load_study_sweep()
    if runs is not None or seed is not None:
        study = replace(study, sweep=study.sweep.with_settings(runs, seed))
    sw = study.sweep
    jobs = check_jobs(jobs)
    for point in sw.points:  # every chunk's request, before the folder is claimed
        for td in sw.target_durations:
            check_replay(point.scenario, sw.runs, sw.seed, td, first_run=first_run, jobs=jobs)
    replay_request([(p.scenario, sw.runs * len(sw.target_durations) * len(study.routings)) for p in sw.points], jobs)
    _claim_folder(out, study)
    for point in sw.points:
        sc = point.scenario
        for td in sw.target_durations:
            for routing in study.routings:
                path = _chunk_path(out, point.index, point.params, td, routing, first_run, sw.runs)
                if path.exists():
                    continue
                df = replay_runs(sc, sw.runs, sw.seed, td, replace(study.options, routing=routing),  # type: ignore[arg-type]
                                 first_run=first_run, jobs=jobs)
                df.insert(0, "point", point.index)
                for f in study.extra:
                    df.insert(df.columns.get_loc("comm_range") + 1, f, _column_value(point.params[f]))
                write_table(df, path, sc, sw.seed, df.attrs["ns3_version"])
                s = summarize(df).iloc[0]
                label = ", ".join(f"{k}={v}" for k, v in point.params.items())
                say(f"{label} t_d={td:g} {routing}: p_notify engine {s.p_notify_engine:.3f} "
                    f"ns-3 {s.p_notify_ns3:.3f}, delay engine {s.delay_engine:.1f} s ns-3 {s.delay_ns3:.1f} s, "
                    f"{s.wall_s:.0f} s of ns-3")
    return summarize(load_study(out), extra=["point", *study.extra])


def _column_value(v: Any) -> Any:
    """A point's value as a table cell (a per-drone list as its JSON text)."""
    return json.dumps(v) if isinstance(v, (list, tuple)) else v


def load_study(out: Path) -> pd.DataFrame:
    """Every run under ``out/runs`` (a run found in two chunks counts once)."""
    files = sorted((out / "runs").glob("*.parquet"))
    if not files:
        return pd.DataFrame()
    df = pd.concat([_read_parquet(f) for f in files], ignore_index=True)
    keys = ["point" if "point" in df else "planner", "drones", "comm_range", "t_d", "routing", "seed", "run"]
    return df.drop_duplicates(keys).reset_index(drop=True)


def write_figures(summary: pd.DataFrame, folder: Path) -> list[Path]:
    """p_notify and the mean notification delay against N, one panel per r_c: the engine's disc
    model and ns-3 with each routing protocol, for each planner. Only for a grid over planner,
    drones and comm_range at one t_d (otherwise no figure: the table says it all)."""
    if summary.empty or summary["t_d"].nunique() != 1 or (
            summary.groupby(["planner", "drones", "comm_range", "routing"]).size() > 1).any():
        return []
    import matplotlib
    import numpy as np

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    make_output_folder(folder)
    paths = []
    ranges = sorted(summary["comm_range"].unique())
    routings = list(dict.fromkeys(summary["routing"]))
    styles = ["-", "--", ":", "-."]
    colors = ["tab:blue", "tab:orange", "tab:green"]
    td = float(summary["t_d"].iloc[0])
    for what, label in (("p_notify", "p_notify (detected runs notified by t_d)"),
                        ("delay", "mean delay detection -> notification (s)")):
        fig, axes = plt.subplots(1, len(ranges), figsize=(5.5 * len(ranges), 4), sharey=True, squeeze=False)
        for ax, rc in zip(axes[0], ranges):
            s = summary[summary["comm_range"] == rc]
            for k, planner in enumerate(sorted(s["planner"].unique(), reverse=True)):
                style = styles[k % len(styles)]
                sp = s[s["planner"] == planner]
                eng = sp[sp["routing"] == routings[0]].sort_values("drones")
                ax.plot(eng["drones"], eng[f"{what}_engine"], style, marker="o", ms=10, mfc="none",
                        color="k", zorder=3, label=f"{planner}: disc model")
                for j, routing in enumerate(routings):
                    r = sp[sp["routing"] == routing].sort_values("drones")
                    mid = r[f"{what}_ns3"]
                    err = np.nan_to_num(np.clip([mid - r[f"{what}_ns3_lo"], r[f"{what}_ns3_hi"] - mid], 0, None))
                    ax.errorbar(r["drones"], mid, yerr=err, fmt=style, marker="s", color=colors[j % len(colors)],
                                capsize=3, label=f"{planner}: ns-3 {routing.upper()}")
            ax.set_title(f"r_c = {rc:g} m, t_d = {td:g} s")
            ax.set_xlabel("drones N_m")
            ax.set_xticks(sorted(s["drones"].unique()))
            ax.grid(alpha=0.3)
        axes[0][0].set_ylabel(label)
        axes[0][-1].legend(fontsize=7)
        fig.tight_layout()
        p = check_output(folder / f"ns3_{what}.png", "--out")
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


#: Terminal names of the usual varied fields (the full names are in summary.csv).
SHORT = {"drones": "N", "comm_range": "r_c (m)", "bs_range": "r_bs (m)", "altitude": "h (m)",
         "sensing_range": "r_s (m)", "speed": "v (m/s)", "t_d": "t_d (s)"}
#: The terminal table's width (its columns are chosen to fit; the full table is summary.csv).
TABLE_WIDTH = 100


def table_text(summary: pd.DataFrame, varied: list[str] | None = None, width: int = TABLE_WIDTH) -> str:
    """The summary as a text table at most ``width`` columns wide: the point (its varied fields,
    or, when they do not fit, its number and a legend below), t_d when there are several, the
    routing, the detected runs, p_notify and the mean delay, disc model and ns-3."""
    import textwrap

    from rich import box
    from rich.console import Console
    from rich.table import Table

    if summary.empty:
        return "no runs yet\n"
    fields = [k for k in (varied if varied is not None else ["planner", "drones", "comm_range"]) if k in summary]
    rest = (["t_d"] if summary["t_d"].nunique() > 1 else []) + ["routing"]

    def cell(v: Any) -> str:
        return f"{v:g}" if isinstance(v, float) else str(v)

    def render(cols: list[str], w: int) -> str:
        table = Table(box=box.SIMPLE_HEAD, show_edge=False, pad_edge=False, collapse_padding=True, header_style="bold")
        for c in cols:
            table.add_column(SHORT.get(c, c), justify="right" if pd.api.types.is_numeric_dtype(summary[c]) else "left", no_wrap=True)
        for c in ("det./runs", "p disc", "p ns-3", "delay disc (s)", "delay ns-3 (s)"):
            table.add_column(c, justify="right", no_wrap=True)
        for _, r in summary.iterrows():
            table.add_row(*[cell(r[c]) for c in cols], f"{r.detected}/{r.runs}", _num(r.p_notify_engine, 3),
                          _num(r.p_notify_ns3, 3), _num(r.delay_engine, 1), _num(r.delay_ns3, 1))
        console = Console(width=w, no_color=True, highlight=False, force_terminal=False)
        with console.capture() as cap:
            console.print(table)
        return "\n".join(line.rstrip() for line in cap.get().splitlines()) + "\n"

    text = render(fields + rest, 10_000)
    if max(len(line) for line in text.splitlines()) <= width or "point" not in summary:
        return text
    legend = []
    for point, g in summary.groupby("point", sort=True):
        r = g.iloc[0]
        legend += textwrap.wrap(f"point {point}: " + ", ".join(f"{f} = {cell(r[f])}" for f in fields), width,
                                subsequent_indent="  ")
    return render(["point", *rest], width) + "\n".join(legend) + "\n"


def _num(v: float, digits: int) -> str:
    return "-" if pd.isna(v) else f"{v:.{digits}f}"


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
    break) and in total within t_d. One row per (point, run), shared by the routings. For the
    default grid (points that differ from the default scenario only in planner, drones and
    comm_range)."""
    from ..recording import record

    bad = runs[runs["detected"] & runs["engine_notified"]
               & (~runs["ns3_delivered"] | (runs["ns3_delay"] > runs["engine_delay"] + late))]
    rows = []
    for (planner, n, rc, seed, run), g in bad.groupby(["planner", "drones", "comm_range", "seed", "run"]):
        sc = make_scenario({"planner": planner, "drones": int(n), "comm_range": float(rc)}, source="study ns3")
        first, total = route_availability(record(sc, seed=int(seed), run=int(run)), float(g["t_d"].iloc[0]) if "t_d" in g else TD)
        rows.append(dict(planner=planner, drones=n, comm_range=rc, run=run, routings=",".join(sorted(g["routing"])),
                         missed=",".join(sorted(g.loc[~g["ns3_delivered"], "routing"])),
                         route_first_s=first, route_total_s=total))
    return pd.DataFrame(rows)
