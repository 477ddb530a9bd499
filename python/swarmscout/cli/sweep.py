"""``swarmscout sweep``: run every point of a sweep file, print a summary of the aggregate."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, Optional

import typer

from ..console import plain, safe
from ..errors import SwarmscoutError

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

    from ..sweeps import Sweep, SweepResult

#: Rows of the aggregate shown on the terminal (the full table is in OUT/aggregate.csv).
MAX_ROWS = 40


def _fmt(value: float, digits: int = 3) -> str:
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}g}"


def summary_table(aggregate: "pd.DataFrame", varied: list[str], max_rows: int = MAX_ROWS) -> object:
    """A rich Table: the varied parameters, t_d, runs, and the main metrics with intervals."""
    from rich.table import Table

    table = Table(show_edge=False, header_style="bold")
    cols = ["point", *varied, "t_d", "runs"]
    for c in cols:
        table.add_column(c, justify="right")
    metrics = [m for m in ("p_detect", "p_success", "time_notify") if m in aggregate]
    for m in metrics:
        table.add_column(m + (" [95% CI]" if f"{m}_lo" in aggregate else ""), justify="right")
    for _, row in aggregate.head(max_rows).iterrows():
        cells = [str(row[c]) if not isinstance(row[c], float) else _fmt(row[c], 6) for c in cols]
        for m in metrics:
            text = _fmt(row[m])
            if f"{m}_lo" in aggregate:
                text += f" [{_fmt(row[f'{m}_lo'])}, {_fmt(row[f'{m}_hi'])}]"
            cells.append(text)
        table.add_row(*cells)
    return table


CLOSED_LOOP_HELP = ("Run every run in closed loop with ns-3, as `swarmscout ns3 --closed-loop` (each worker runs its "
                    "own ns-3 processes); t_d is the sweep's one target duration; takes --routing, --wifi-standard, "
                    "--channel, --interval, --rng-run.")


def closed_loop_engine(spec: "Sweep", closed_loop: bool, loop: dict[str, Any]) -> Any:
    """The engine of ``--closed-loop`` with its options ``loop`` (None without it), or the error
    naming the closed loop's options given without it."""
    if not (closed_loop or loop):
        return None
    from ..ns3.closed_loop import CLI_NAMES, ClosedLoopEngine, ClosedLoopOptions

    if not closed_loop:
        names = ", ".join("--" + CLI_NAMES.get(k, k).replace("_", "-") for k in loop)
        raise SwarmscoutError(f"{names}: options of --closed-loop", "add --closed-loop (runs in closed loop with ns-3)")
    return ClosedLoopEngine.for_sweep(spec, ClosedLoopOptions(**loop), flag="--")


def sweep_command(
    sweep_file: Path = typer.Argument(..., help="Sweep TOML file: [sweep] settings and a [scenario] with lists."),
    runs: Optional[int] = typer.Option(None, "--runs", help="Runs per point (overrides the file)."),
    seed: Optional[int] = typer.Option(None, "--seed", help="Seed, the same for every point (overrides the file)."),
    out: Optional[Path] = typer.Option(
        None, "--out", help="Results folder (resumable: rerun the same command to continue)."
    ),
    backend: str = typer.Option("local", "--backend", help="Where tasks run: local, dask, slurm (SLURM jobs via dask-jobqueue) or ray."),
    workers: Optional[int] = typer.Option(
        None, "--workers", help="Local threads (local) or local worker processes (dask)."
    ),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Existing Dask scheduler, tcp://HOST:PORT."),
    address: Optional[str] = typer.Option(None, "--address", help="Existing Ray cluster (auto or ray://HOST:PORT)."),
    task_runs: Optional[int] = typer.Option(None, "--task-runs", help="Runs per task (default 250)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar or messages on stderr."),
    jobs: Optional[int] = typer.Option(None, "--jobs", help="slurm: batch jobs of Dask workers (default 1)."),
    cores: Optional[int] = typer.Option(
        None, "--cores", help="slurm: cores per job, one single-threaded worker each (default 1)."
    ),
    memory: Optional[str] = typer.Option(None, "--memory", help="slurm: memory per job, e.g. 4GB (default 2GB)."),
    walltime: Optional[str] = typer.Option(None, "--walltime", help="slurm: time limit per job, HH:MM:SS."),
    partition: Optional[str] = typer.Option(None, "--partition", help="slurm: partition (queue) to submit to."),
    account: Optional[str] = typer.Option(None, "--account", help="slurm: account to charge."),
    job_extra: Optional[list[str]] = typer.Option(
        None, "--job-extra", help="slurm: another #SBATCH option, e.g. --job-extra=--qos=short (repeatable)."
    ),
    setup: Optional[list[str]] = typer.Option(
        None, "--setup", help="slurm: shell line run in each job before the workers, e.g. "
        "'source ~/venv/bin/activate' (repeatable)."
    ),
    python: Optional[str] = typer.Option(None, "--python", help="slurm: the nodes' Python (default: this one)."),
    interface: Optional[str] = typer.Option(None, "--interface", help="slurm: network interface, e.g. ib0."),
    log_directory: Optional[str] = typer.Option(None, "--log-directory", help="slurm: folder for the job logs."),
    closed_loop: bool = typer.Option(False, "--closed-loop", help=CLOSED_LOOP_HELP),
    routing: Optional[str] = typer.Option(None, "--routing", help="closed loop: olsr (default) or aodv."),
    standard: Optional[str] = typer.Option(None, "--wifi-standard", help="closed loop: 80211a (default), 80211b, 80211g, 80211n."),
    channel: Optional[str] = typer.Option(None, "--channel", help="closed loop: disc (default) or log-distance."),
    interval: Optional[float] = typer.Option(None, "--interval", help="closed loop: retry interval (s); default t_s."),
    rng_run: Optional[int] = typer.Option(None, "--rng-run", help="closed loop: ns-3 RngRun of run 0 (run k: this + k; default 1)."),
) -> None:
    """Run every combination of a sweep; write per-run and aggregate tables to --out."""
    from ..sweeps import BACKENDS, sweep
    from ..sweeps.spec import as_sweep

    if backend not in BACKENDS:
        raise SwarmscoutError(f"--backend `{backend}` is unknown", "use " + ", ".join(BACKENDS))
    slurm = {"jobs": jobs, "cores": cores, "memory": memory, "walltime": walltime, "partition": partition,
             "account": account, "job_extra": job_extra, "setup": setup, "python": python,
             "interface": interface, "log_directory": log_directory}
    slurm = {k: v for k, v in slurm.items() if v is not None}
    if slurm and backend != "slurm":
        names = ", ".join("--" + k.replace("_", "-") for k in slurm)
        raise SwarmscoutError(f"{names}: options of the slurm backend, not of `{backend}`", "add --backend slurm")
    spec = as_sweep(sweep_file, runs=runs, seed=seed)
    loop = {"routing": routing, "standard": standard, "channel": channel, "interval": interval, "rng_run": rng_run}
    engine = closed_loop_engine(spec, closed_loop, {k: v for k, v in loop.items() if v is not None})
    res = sweep(
        spec,
        out=out,
        backend=backend,
        task_runs=task_runs,
        workers=workers,
        scheduler=scheduler,
        address=address,
        progress=not quiet,
        backend_options=slurm,
        engine=engine,
    )
    _report(res, out, quiet)


def _report(res: "SweepResult", out: Optional[Path], quiet: bool) -> None:
    """The aggregate's summary on stdout and, unless ``quiet``, what ran on stderr."""
    from rich.console import Console

    console = Console(file=sys.stdout, width=160)
    if len(res.aggregate):
        console.print(summary_table(res.aggregate, res.sweep.varied))
        if len(res.aggregate) > MAX_ROWS:
            console.print(safe(f"... {len(res.aggregate) - MAX_ROWS} more rows" + (f" in {out}/aggregate.csv" if out else "")))
    if not quiet:
        where = f"; tables in {out}/ (runs.parquet, aggregate.parquet, aggregate.csv)" if out else ""
        print(
            plain(f"{len(res.sweep.points)} points x {res.sweep.runs} runs: {res.tasks_run} tasks run, "
                  f"{res.tasks_skipped} resumed{where}"),
            file=sys.stderr,
        )
