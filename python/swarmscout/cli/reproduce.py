"""``swarmscout reproduce``: the paper's Figures 3-6 and a summary of its claims."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any, Optional

import typer

from ..console import plain
from ..errors import SwarmscoutError
from ..outputs import check_output
from ..scenario import Scenario, load_scenario, make_scenario, parse_assignments

BACKENDS = ("local", "dask")


def _check_options(backend: str, runs: Optional[int]) -> None:
    if backend not in BACKENDS:
        raise SwarmscoutError(f"--backend `{backend}` is not supported by reproduce", "use local or dask")
    if runs is not None and (isinstance(runs, bool) or runs < 1):
        raise SwarmscoutError(f"--runs: `{runs}` is not allowed", "--runs must be a whole number >= 1, e.g. 2000")


def _check_out(out: Optional[Path]) -> None:
    if out is not None and out.exists() and not out.is_dir():
        raise SwarmscoutError(f"--out: `{out}` is a file", "give a folder path with --out")


#: The fields the reproduction varies itself (a scenario file's values for them are not used).
VARIED = ("planner", "drones", "comm_range")


def reading_of(path: Optional[Path], overrides: dict[str, Any]) -> dict[str, Any]:
    """The reading of the sweeps: the fields of the scenario file (validated, then ``--set`` on
    top) that differ from docs/model.md's defaults, except those the reproduction varies."""
    if overrides:
        make_scenario(overrides, source="--set")  # a bad field or value fails here, before any run
    if path is None or set(overrides) & set(VARIED):
        return dict(overrides)  # the reproduction rejects a --set of a field it varies
    sc = load_scenario(path, **overrides)
    base = Scenario().model_dump()
    return {k: v for k, v in sc.model_dump().items() if k not in VARIED and v != base[k]}


def reproduce_command(
    scenario: Optional[Path] = typer.Argument(
        None, help="Scenario TOML file whose reading every sweep uses (its planner, drones and comm_range are "
        "the reproduction's to vary); without it, docs/model.md's defaults."
    ),
    figure: str = typer.Option("all", "--figure", help="Which figure: 3, 4, 5, 6 or all (several: 3,5)."),
    runs: Optional[int] = typer.Option(
        None, "--runs", help="Monte Carlo runs per point (default 2000 as in the paper; 400 with --quick)."
    ),
    quick: bool = typer.Option(
        False, "--quick", help="Fewer runs and a coarser N_m / t_d grid: about a minute on a 2-core machine."
    ),
    out: Optional[Path] = typer.Option(
        None, "--out", help="Results folder (default results/reproduce, or results/quick); rerun to resume."
    ),
    seed: int = typer.Option(0, "--seed", help="Seed of every sweep (integer >= 0)."),
    backend: str = typer.Option("local", "--backend", help="Where the sweeps run: local or dask."),
    set_: Optional[list[str]] = typer.Option(
        None, "--set", help="Another reading for every sweep, FIELD=VALUE (repeatable), e.g. speed_model=uniform; "
        "use another --out folder for it."
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bars or messages on stderr."),
) -> None:
    """Run the sweeps of the paper's Figures 3-6, write PNG, PDF and CSV per figure, check the claims."""
    from ..paper.grid import parse_figures
    from ..paper.reproduce import reproduce

    _check_options(backend, runs)
    figures = parse_figures(figure)
    overrides = parse_assignments(set_)
    reading = reading_of(scenario, overrides)
    _check_out(out)

    def log(msg: str) -> None:
        if not quiet:
            print(msg, file=sys.stderr)

    if scenario is not None:
        log(f"reading of {scenario}: " + (", ".join(f"{k} = {v}" for k, v in sorted(reading.items())) or "the defaults")
            + f" ({', '.join(VARIED)} are varied by the reproduction)")

    t0 = time.perf_counter()
    res = reproduce(
        figures, runs=runs, quick=quick, out=out, seed=seed, backend=backend, progress=not quiet, log=log,
        scenario=reading or None,
    )
    wall = time.perf_counter() - t0
    _print_result(res, wall)


def _print_result(res: Any, wall: float) -> None:
    """The files written, the claims' verdicts and the wall time, on stdout."""
    from ..paper.claims import claims_frame

    for f, paths in res.files.items():
        for p in paths:
            print(plain(f"fig{f}: {p}"))
    print(plain(f"aggregate: {res.out / 'aggregate.csv'}"))
    frame = claims_frame(res.claims)
    claims_csv = check_output(res.out / "claims.csv", "--out")
    frame.to_csv(claims_csv, index=False)
    print(plain(f"claims: {claims_csv}"))
    print(f"\nThe paper's claims (docs/model.md section 11), {res.aggregate['runs'].max()} runs per point:")
    for c in res.claims:
        print(f"  {c.number}. {c.verdict:>13}: {c.text}")
        for k in c.checks:
            print(f"       - {k.statement}: {k.verdict}. {k.reason}")
    print(f"done in {wall:.1f} s")

