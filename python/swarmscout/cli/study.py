"""`swarmscout study hybrid`: the weighted-combination study the paper announced."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..console import err_console, out_console
from ..scenario import check_runs, check_seed


def register(app: typer.Typer) -> None:
    study_app = typer.Typer(help="Studies beyond the paper.", no_args_is_help=True)
    app.add_typer(study_app, name="study")

    @study_app.command("hybrid")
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
        err.print(f"tables: {out / 'comparison.csv'}, {out / 'aggregate.csv'}")
        for p in figs:
            err.print(f"figure: {p}")
