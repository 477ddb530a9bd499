"""The ``local`` backend: tasks run in this process.

Sequential by default: the engine already spreads one task's runs over every core (rayon), so
extra threads only help when tasks are small. ``workers=N`` runs N tasks at once in threads, or
with ``processes=True`` in N worker processes (for a per-mission Python planner, whose runs hold
the GIL; the tasks and the planner are pickled to them).
"""

from __future__ import annotations

from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, ThreadPoolExecutor, wait
from concurrent.futures import Executor as PoolExecutor
from typing import Callable, Iterator, Sequence, TypeVar

from .base import Executor

T = TypeVar("T")
R = TypeVar("R")


class LocalExecutor(Executor):
    """Local executor: sequential calls, or a pool of ``workers > 1`` threads (or processes)."""

    name = "local"

    def __init__(self, workers: int | None = None, processes: bool = False) -> None:
        self.workers = max(1, int(workers or 1))
        self.processes = bool(processes)

    def describe(self) -> str:
        """One line for messages: in-process, and the threads or processes."""
        if self.workers > 1 and self.processes:
            return f"local ({self.workers} worker processes)"
        return "local (in-process" + (f", {self.workers} threads)" if self.workers > 1 else ")")

    def _pool(self) -> PoolExecutor:
        if self.processes:
            import multiprocessing

            # spawned, not forked: the engine's thread pools do not survive a fork
            return ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"))
        return ThreadPoolExecutor(self.workers, thread_name_prefix="swarmscout")

    def map_tasks(self, fn: Callable[[T], R], tasks: Sequence[T]) -> Iterator[R]:
        """Run ``fn(task)`` for every task, in order or in threads; yield each result when done."""
        if self.workers == 1:
            for task in tasks:
                yield fn(task)
            return
        with self._pool() as pool:
            pending: set[Future[R]] = {pool.submit(fn, t) for t in tasks}
            try:
                while pending:
                    done, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for fut in done:
                        yield fut.result()
            except BaseException:
                # Ctrl-C (or a failed task): the tasks running on the other threads stop too,
                # instead of being waited for
                for fut in pending:
                    fut.cancel()
                from ... import engine

                engine.interrupt()
                raise
            finally:
                for fut in pending:
                    fut.cancel()
