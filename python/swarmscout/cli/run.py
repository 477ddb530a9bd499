"""`swarmscout run`: Monte Carlo runs of one scenario, the metrics per target duration; and the
options every command that builds a scenario shares."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Optional

import typer

from ..console import err_console, out_console, safe
from ..errors import SwarmscoutError
from ..outputs import check_output
from ..scenario import Scenario, check_durations, load_scenario, make_scenario, parse_assignments

DEFAULT_TD = "300,1200,2400"


def fields_help() -> str:
    """Every scenario field with its default, unit, what it allows and its meaning, as the
    engine declares them (for --help and `fields`)."""
    from ..scenario import field_reference

    lines = []
    for r in field_reference():
        unit = f", {r['unit']}" if r["unit"] and r["unit"] != "count" else ""
        lines.append(f"  {r['name']} (default {r['default']!r}{unit}; {r['allowed']}): {r['doc']} [{r['source']}]")
    return "\n".join(lines)


def parse_td(text: str) -> list[float]:
    parts = [p for p in text.replace(" ", "").split(",") if p]
    return check_durations(parts)


def build_scenario(path: Optional[Path], sets: Optional[list[str]]) -> Scenario:
    overrides = parse_assignments(sets)
    if path is not None:
        return load_scenario(path, **overrides)
    return make_scenario({}, source="--set" if overrides else "defaults", **overrides)


SET_HELP = "Override a scenario field, FIELD=VALUE (repeatable); the names are those of the TOML file: see `swarmscout fields`."


def fields_epilog() -> str:
    """The epilog of `run --help`: every scenario field."""
    # \b keeps click from rewrapping the list
    return "Scenario fields (TOML keys and --set names; lengths m, times s, speeds m/s):\n\n\b\n" + fields_help()


def run(
    scenario: Optional[Path] = typer.Argument(None, help="Scenario TOML file; without it, the paper's default scenario."),
    set_: Optional[list[str]] = typer.Option(None, "--set", help=SET_HELP),
    runs: int = typer.Option(2000, "--runs", help="Monte Carlo runs (the paper uses 2000 per point)."),
    seed: int = typer.Option(0, "--seed", help="Random seed (integer >= 0); run k uses the stream of (seed, k)."),
    td: str = typer.Option(DEFAULT_TD, "--td", help="Target durations t_d in seconds, comma-separated."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of the table."),
    out: Optional[Path] = typer.Option(None, "--out", help="Also write the per-run records (.parquet or .csv)."),
    threads: Optional[int] = typer.Option(None, "--threads", help="Worker threads (default: all cores)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Run Monte Carlo runs of one scenario and print the metrics per target duration."""
    from ..metrics import metrics_to_json, summary_rows
    from ..scenario import check_runs, check_seed

    runs = check_runs(runs)
    seed = check_seed(seed)
    durations = parse_td(td)
    if out is not None and out.suffix.lower() not in (".parquet", ".csv"):
        raise SwarmscoutError(f"--out: `{out}` has an unknown extension", "use a .parquet or .csv file name")
    if out is not None:
        check_output(out, "--out")  # before the runs, not after
    sc = build_scenario(scenario, set_)
    kwargs = dict(threads=threads, progress=not quiet and not as_json, target_durations=durations)
    if out is not None:  # a table to write: pandas
        from ..io import write_records
        from ..simulation import simulate

        records = simulate(sc, runs, seed, **kwargs)
        write_records(records, out, scenario=sc, seed=seed)
    else:  # numpy arrays only: pandas is not imported, and the command starts quicker
        from ..simulation import simulate_arrays

        records = simulate_arrays(sc, runs, seed, **kwargs)
    summary = summary_rows(records, durations)
    if as_json:
        doc = {
            "scenario": sc.model_dump(),
            "runs": runs,
            "seed": seed,
            "metrics": metrics_to_json(summary),
        }
        print(json.dumps(doc, indent=2, allow_nan=False))
        return
    print_summary(summary, title=f"{sc.planner}, {sc.drones} drones, r_c = {sc.comm_range:g} m, {runs} runs, seed {seed}")
    if out is not None:
        err_console().print(safe(f"records written to {out}"))


def _fmt(v: float, lo: float, hi: float, prob: bool) -> str:
    if not math.isfinite(v):
        return "-"
    if prob:
        return f"{v:.3f} [{lo:.3f}, {hi:.3f}]"
    return f"{v:.1f} [{lo:.1f}, {hi:.1f}]"


def print_summary(summary: Any, title: str) -> None:
    from rich.table import Table

    from ..metrics import METRICS, summary_iter

    rows = list(summary_iter(summary))
    units = {m: "" if m.startswith("p_") else " (s)" for m in METRICS}
    table = Table(title=title, title_justify="left")
    table.add_column("metric [95% interval]")
    for row in rows:
        table.add_column(f"t_d = {row['t_d']:g} s", justify="right")
    for m in METRICS:
        cells = [_fmt(r[m], r[f"{m}_lo"], r[f"{m}_hi"], m.startswith("p_")) for r in rows]
        table.add_row(m + units[m], *cells)
    out_console().print(table)
