"""Executors: where the tasks of a sweep run.

``get_executor("local" | "dask" | "slurm" | "ray", ...)`` builds one; all share
[`Executor`][swarmscout.sweeps.backends.base.Executor]. Backends are imported lazily, so ``dask``, ``dask-jobqueue`` and ``ray`` are
only needed when used.
"""

from __future__ import annotations

import numbers
from typing import Any

from ...errors import SwarmscoutError
from .base import Executor

BACKENDS = ("local", "dask", "slurm", "ray")


def get_executor(
    backend: "str | Executor" = "local",
    workers: int | None = None,
    scheduler: str | None = None,
    address: str | None = None,
    **kwargs: Any,
) -> Executor:
    """An executor for ``backend``; an [`Executor`][swarmscout.sweeps.backends.base.Executor] instance is returned as is.

    ``kwargs`` go to the backend's class (for ``slurm``, the options of
    [`SlurmExecutor`][swarmscout.sweeps.backends.slurm.SlurmExecutor]: ``jobs``, ``partition``, ...).
    """
    if isinstance(backend, Executor):
        return backend
    _check_options(backend, workers, scheduler, address, kwargs)
    if backend == "local":
        from .local import LocalExecutor

        return LocalExecutor(workers=workers, processes=bool(kwargs.get("processes", False)))
    if backend == "dask":
        from .dask import DaskExecutor

        return DaskExecutor(workers=workers, scheduler=scheduler, **kwargs)
    if backend == "slurm":
        if workers:
            raise SwarmscoutError("--workers is not an option of the slurm backend",
                                  "give --jobs (batch jobs) and --cores (worker processes per job)")
        from .slurm import SlurmExecutor

        return SlurmExecutor(**kwargs)
    if backend == "ray":
        from .ray import RayExecutor

        return RayExecutor(address=address, workers=workers, **kwargs)
    raise SwarmscoutError(f"unknown backend `{backend}`", "backend must be one of " + ", ".join(BACKENDS))


def _check_options(backend: str, workers: Any, scheduler: str | None, address: str | None, kwargs: dict) -> None:
    """Refuses an option that ``backend`` does not take, naming it and the backend it belongs to."""
    if workers is not None:
        from ...limits import check_threads

        if isinstance(workers, bool) or not isinstance(workers, numbers.Integral) or workers < 1:
            raise SwarmscoutError(f"--workers: `{workers}` is not allowed", "--workers is a whole number >= 1")
        check_threads(workers, "--workers")
    if scheduler and backend != "dask":
        raise SwarmscoutError(f"--scheduler is an option of the dask backend, not of `{backend}`", "add --backend dask")
    if address and backend != "ray":
        raise SwarmscoutError(f"--address is an option of the ray backend, not of `{backend}`", "add --backend ray")
    other = sorted(set(kwargs) - {"processes"}) if backend == "local" else []
    if other:
        raise SwarmscoutError(f"options {', '.join(other)} are not options of the local backend",
                              "they belong to --backend slurm (the local backend takes only processes)")


__all__ = ["BACKENDS", "Executor", "get_executor"]
