"""`swarmscout study hybrid` (the weighted-combination study the paper announced) and
`swarmscout study readings` (which of the model's readings reproduce the paper's claims)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..console import err_console, out_console, plain, safe
from ..scenario import check_runs, check_seed


def _print_readings(res, out: Path, figs: list[Path]) -> None:
    from ..paper.claims import claims_markdown

    o = out_console()
    o.print(f"{len(res.evaluations)} search evaluations ({res.computed} run now), Pareto front of "
            f"{len(res.front)}; confirmation on seed {res.confirm_seed}:", highlight=False)
    for _, r in res.confirmed.iterrows():
        o.print(f"  {r['label']}: held {r['held']:g} of 18, distance {r['distance']:.3f} "
                f"(search: {r['search_held']:g}, {r['search_distance']:.3f}); {r['scenario']}", highlight=False)
    o.print("best confirmed reading: " + (", ".join(f"{k} = {v}" for k, v in sorted(res.best.items())) or "the default"),
            highlight=False)
    o.print(claims_markdown(res.best_claims), markup=False, highlight=False)
    err = err_console()
    for p in sorted(out.glob("*.csv")) + [out / "best_reading.toml", *figs]:
        err.print(plain(f"wrote {p}"), highlight=False, markup=False)


def hybrid(
    runs: Optional[int] = typer.Option(None, help="Runs per point (default 2000; 200 with --quick)."),
    seed: int = typer.Option(1, help="Seed shared by every point (common random numbers)."),
    quick: bool = typer.Option(False, "--quick", help="A coarse grid with few runs (about a minute)."),
    out: Path = typer.Option(Path("results/hybrid"), help="Results folder (resumable)."),
    backend: str = typer.Option("local", help="Executor backend: local, dask or ray."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bars."),
) -> None:
    """Which planner maximises mission success, and the best hybrid weight w, per N_m, r_c, t_d."""
    from rich.table import Table

    from ..paper.study import COMM_RANGES, DRONES, QUICK, WEIGHTS, run_study, write_figures

    seed = check_seed(seed)
    kw = dict(drones=DRONES, comm_ranges=COMM_RANGES, weights=WEIGHTS)
    if quick:
        kw = {k: QUICK[k] for k in ("drones", "comm_ranges", "weights")}
    n_runs = check_runs(runs if runs is not None else (QUICK["runs"] if quick else 2000))
    res = run_study(runs=n_runs, seed=seed, out=out, backend=backend, progress=not quiet, **kw)
    figs = write_figures(res, out / "figures")
    t = Table(title=f"mission success (notified within t_d), {n_runs} runs per point", title_justify="left")
    for c in ("N_m", "r_c (m)", "t_d (s)", "coverage", "connectivity", "det.-then-deliver",
              "best w", "best hybrid", "hybrid - best paper [95%]", "winner"):
        t.add_column(c, justify="right")
    for _, r in res.table.iterrows():
        t.add_row(str(r.drones), f"{r.comm_range:g}", f"{r.t_d:g}", f"{r.p_coverage:.3f}",
                  f"{r.p_connectivity:.3f}", f"{r.p_detect_then_deliver:.3f}", f"{r.best_w:.2f}",
                  f"{r.p_best_hybrid:.3f}", f"{r.hybrid_gain:+.3f} [{r.hybrid_gain_lo:+.3f}, {r.hybrid_gain_hi:+.3f}]",
                  r.winner)
    out_console().print(t)
    err = err_console()
    err.print(safe(f"tables: {out / 'comparison.csv'}, {out / 'aggregate.csv'}"))
    for p in figs:
        err.print(safe(f"figure: {p}"))


def readings(
    quick: bool = typer.Option(False, "--quick", help="A tiny budget (seconds): every stage runs, the numbers mean little."),
    out: Path = typer.Option(Path("results/readings"), help="Results folder (resumable: rerun to continue)."),
    seed: int = typer.Option(1, help="Seed of every search evaluation (common random numbers)."),
    confirm_seed: Optional[int] = typer.Option(None, help="Seed of the confirmation (default seed + 1000)."),
    trajectories: Optional[int] = typer.Option(None, help="Morris trajectories (each costs factors + 1 evaluations)."),
    trials: Optional[int] = typer.Option(None, help="Optuna trials."),
    runs: Optional[int] = typer.Option(None, help="Runs per point of the search grid."),
    confirm: Optional[int] = typer.Option(None, help="Pareto candidates rerun on the confirmation grid."),
    confirm_runs: Optional[int] = typer.Option(None, help="Runs per point of the confirmation (default 2000)."),
    confirm_grid: Optional[str] = typer.Option(None, help="Confirmation grid: full (the reproduction's, the default), quick or search."),
    confirm_default: bool = typer.Option(True, help="Also confirm the default reading on the fresh seed."),
    backend: str = typer.Option("local", help="Executor backend: local or dask."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No messages on stderr."),
) -> None:
    """Which combination of the model's [chosen] readings reproduces the paper's claims:
    Morris screening (SALib), a multi-objective search (Optuna), confirmation on fresh seeds."""
    from ..errors import SwarmscoutError
    from ..paper.readings import make_plan, run_readings_study, write_figures

    seed = check_seed(seed)
    if confirm_seed is not None:
        confirm_seed = check_seed(confirm_seed)
    if backend not in ("local", "dask"):
        raise SwarmscoutError(f"--backend `{backend}` is not supported by study readings", "use local or dask")
    plan = make_plan(quick, trajectories=trajectories, trials=trials, runs=runs, confirm=confirm,
                     confirm_runs=confirm_runs, confirm_grid=confirm_grid, confirm_default=confirm_default)
    if out.exists() and not out.is_dir():
        raise SwarmscoutError(f"--out: `{out}` is a file", "give a folder path with --out")
    err = err_console()

    def log(msg: str) -> None:
        if not quiet:
            err.print(msg, highlight=False, markup=False)

    res = run_readings_study(out, plan=plan, seed=seed, confirm_seed=confirm_seed, backend=backend, log=log)
    _print_readings(res, out, write_figures(res, out / "figures"))
