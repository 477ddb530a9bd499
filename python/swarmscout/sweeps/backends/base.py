"""The executor interface shared by every backend."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, Callable, Iterator, Sequence, TypeVar

T = TypeVar("T")
R = TypeVar("R")


class Executor(ABC):
    """Runs independent tasks somewhere and yields their results as they finish.

    Subclasses implement [`map_tasks`][swarmscout.sweeps.backends.base.Executor.map_tasks]; they are context managers that release what they
    started (a local cluster, a Ray runtime) on exit, and never what they only connected to.
    """

    #: Backend name (``local``, ``dask``, ``ray``).
    name: str = "executor"
    #: Threads the engine should use in each task (None: the engine's default, all cores).
    engine_threads: int | None = None

    @abstractmethod
    def map_tasks(self, fn: Callable[[T], R], tasks: Sequence[T]) -> Iterator[R]:
        """Run ``fn(task)`` for every task; yield each result when it is done (any order).

        If a task fails for good, the remaining tasks are cancelled and the error is raised.
        """

    def describe(self) -> str:
        """One line for messages: where the tasks run."""
        return self.name

    def close(self) -> None:
        """Release resources started by this executor."""

    def __enter__(self) -> "Executor":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
