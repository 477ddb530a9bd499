"""Sweeps: a scenario with lists of values, run for every combination, on a choice of backends.

- [`spec`][swarmscout.sweeps.spec]: the sweep file (TOML) and its validated [`Sweep`][swarmscout.sweeps.spec.Sweep], point order.
- [`runner`][swarmscout.sweeps.runner]: [`sweep`][swarmscout.sweep] (also ``swarmscout.sweep``), which plans the
  tasks, resumes a results folder, runs and assembles the per-run and aggregate tables.
- [`tasks`][swarmscout.sweeps.tasks]: one (point, run range) of work and its Parquet file.
- [`store`][swarmscout.sweeps.store]: the resumable results folder.
- ``swarmscout.sweeps.progress``: the progress bar over tasks.
- [`backends`][swarmscout.sweeps.backends]: where tasks run (``local``, ``dask``, ``ray``).
"""

from __future__ import annotations

from .backends import BACKENDS, Executor, get_executor
from .runner import SweepResult, sweep
from .spec import Sweep, SweepPoint, as_sweep, expand, load_sweep, parse_sweep

__all__ = [
    "BACKENDS",
    "Executor",
    "Sweep",
    "SweepPoint",
    "SweepResult",
    "as_sweep",
    "expand",
    "get_executor",
    "load_sweep",
    "parse_sweep",
    "sweep",
]
