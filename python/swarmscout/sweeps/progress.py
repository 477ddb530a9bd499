"""A rich progress bar for a sweep: tasks done / total and runs per second, on stderr."""

from __future__ import annotations

import time
from typing import Any


class SweepProgress:
    """Progress over the tasks of a sweep, wherever they run; a no-op when disabled."""

    def __init__(self, total: int, done: int = 0, enabled: bool = True, label: str = "sweep") -> None:
        self.enabled = enabled
        self.runs = 0
        self.start = time.perf_counter()
        self._bar: Any = None
        if not enabled:
            return
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self._bar = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("tasks"),
            TextColumn("{task.fields[rate]}"),
            TimeElapsedColumn(),
            TimeRemainingColumn(),
            console=Console(stderr=True),
        )
        self._task = self._bar.add_task(label, total=total, completed=done, rate="")

    def __enter__(self) -> "SweepProgress":
        if self._bar is not None:
            self._bar.start()
        return self

    def advance(self, runs: int) -> None:
        """One more task done, with ``runs`` runs."""
        self.runs += runs
        if self._bar is not None:
            elapsed = max(time.perf_counter() - self.start, 1e-9)
            self._bar.update(self._task, advance=1, rate=f"{self.runs / elapsed:,.0f} runs/s")

    def __exit__(self, *exc: Any) -> None:
        if self._bar is not None:
            self._bar.stop()
