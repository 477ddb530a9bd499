"""The ``dask`` backend: tasks run on a ``distributed`` cluster.

Without an address a ``distributed.LocalCluster`` of ``workers`` processes is started on
the loopback interface (and closed at the end). With ``scheduler="tcp://host:8786"`` the tasks
go to an existing cluster, for example one started by ``dask-jobqueue`` on SLURM (see
``docs/scaling.md``); every worker needs swarmscout installed, and the results folder must be on
a file system that the workers share, since each worker writes its own task files.

A task whose worker dies is rescheduled by the scheduler; tasks that raise are retried
``retries`` times. Finished tasks are already on disk, so nothing finished is lost.
"""

from __future__ import annotations

import logging
import os
from typing import Any, Callable, Iterator, Sequence, TypeVar

from ...errors import EngineError, SwarmscoutError
from .base import Executor

T = TypeVar("T")
R = TypeVar("R")


def _import_distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise SwarmscoutError(
            "the dask backend needs `dask[distributed]`, which is not installed",
            "pip install 'dask[distributed]' (and dask-jobqueue for SLURM)",
        ) from None
    return distributed


class DaskExecutor(Executor):
    """Runs tasks with a ``distributed.Client``.

    Args:
        workers: worker processes of the local cluster (default: 2, or the cores if fewer).
        scheduler: address of an existing scheduler; then no cluster is started.
        client: an existing ``distributed.Client`` to use (not closed here).
        retries: retries of a task that raised.
    """

    name = "dask"

    def __init__(
        self,
        workers: int | None = None,
        scheduler: str | None = None,
        client: Any = None,
        retries: int = 3,
    ) -> None:
        distributed = _import_distributed()
        self.retries = retries
        self._cluster = None
        self._own_client = client is None
        if client is not None:
            self.client = client
        elif scheduler:
            try:
                self.client = distributed.Client(scheduler, timeout="30s")
            except (OSError, TimeoutError, ValueError) as err:  # ValueError: a malformed address
                raise SwarmscoutError(
                    f"cannot connect to the Dask scheduler at `{scheduler}`: {err}",
                    "check the address (tcp://HOST:PORT) printed by the scheduler or by cluster.scheduler_address",
                ) from None
        else:
            cores = os.cpu_count() or 1
            n = max(1, int(workers or min(2, cores)))
            self._cluster = distributed.LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address="127.0.0.1:0",
                silence_logs=logging.ERROR,
            )
            self.client = distributed.Client(self._cluster)
            # Share the machine's cores between the worker processes.
            self.engine_threads = max(1, cores // n)

    def describe(self) -> str:
        """One line for messages: where the tasks run."""
        n = len(self.client.scheduler_info().get("workers", {}))
        where = "local cluster" if self._cluster is not None else self.client.scheduler.address
        return f"dask ({where}, {n} workers)"

    def map_tasks(self, fn: Callable[[T], R], tasks: Sequence[T]) -> Iterator[R]:
        """Run ``fn(task)`` for every task; yield each result when it is done (any order)."""
        distributed = _import_distributed()
        futures = [self.client.submit(fn, t, pure=False, retries=self.retries) for t in tasks]
        try:
            for fut in distributed.as_completed(futures):
                yield self._result(distributed, fut)
        finally:
            self.client.cancel([f for f in futures if not f.done()])

    @staticmethod
    def _result(distributed: Any, fut: Any) -> Any:
        """The result of a finished future (released), or a clear error if its workers died."""
        try:
            result = fut.result()
        except distributed.scheduler.KilledWorker as err:
            raise EngineError(
                f"a task was lost with the workers that ran it several times: {err}",
                "the workers may run out of memory; results written so far are kept, "
                "rerun the same command to resume",
            ) from None
        fut.release()
        return result

    def close(self) -> None:
        """Release what this executor started (never a client or cluster it was only given)."""
        if self._own_client:
            self.client.close()
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None
