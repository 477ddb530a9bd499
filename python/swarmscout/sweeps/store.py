"""A results folder: the finished tasks of one sweep, and the tables made from them.

Layout::

    OUT/manifest.json       format, fingerprint of the resolved sweep, swarmscout version, status
    OUT/sweep.toml          the resolved sweep (every scenario field written out)
    OUT/sweep.json          the same, plus every point's full scenario
    OUT/tasks/p*_r*-*.parquet   one file per finished task (point, run range), written atomically
    OUT/runs.parquet        the tidy per-run table (written at the end)
    OUT/aggregate.parquet, OUT/aggregate.csv   the aggregate table (written at the end)

A folder whose manifest has another fingerprint or version is refused, never mixed. Only one
sweep may write into a folder at a time (an advisory lock on ``OUT/.lock``).
"""

from __future__ import annotations

import fcntl
import json
import os
import time
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from .._version import __version__
from ..errors import ResultsError
from .tasks import parse_task_file_name, read_task_metadata, write_bytes_atomic, write_table_atomic

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

    from .spec import Sweep

MANIFEST = "manifest.json"


class ResultsFolder:
    """Opens (creates or resumes) the results folder of ``sweep`` at ``root``."""

    def __init__(self, root: Path, sweep: "Sweep") -> None:
        self.root = Path(root)
        self.sweep = sweep
        self.tasks = self.root / "tasks"
        self.fingerprint = sweep.fingerprint()
        self._lock: IO[str] | None = None

    # -- opening ----------------------------------------------------------------------------
    def open(self, task_runs: int) -> "ResultsFolder":
        """Check the folder belongs to this sweep (or is new), lock it and write the manifest."""
        if self.root.exists() and not self.root.is_dir():
            raise ResultsError(f"results folder `{self.root}` is a file", "give a folder path with --out")
        self.root.mkdir(parents=True, exist_ok=True)
        manifest = self.root / MANIFEST
        if manifest.exists():
            self._check_manifest(manifest)
        elif any(p.name != ".lock" for p in self.root.iterdir()):
            raise ResultsError(
                f"results folder `{self.root}` is not empty and holds no swarmscout manifest",
                "give a new or empty folder with --out; swarmscout never mixes its results with other files",
            )
        self._acquire_lock()
        self.tasks.mkdir(exist_ok=True)
        self.remove_temporaries()
        self.write_manifest(task_runs, complete=False)
        write_bytes_atomic(self.sweep.to_toml().encode(), self.root / "sweep.toml")
        write_bytes_atomic(json.dumps(self.sweep.to_json(), indent=1).encode(), self.root / "sweep.json")
        return self

    def _check_manifest(self, manifest: Path) -> None:
        try:
            data = json.loads(manifest.read_text())
        except (OSError, ValueError) as err:
            raise ResultsError(
                f"results folder `{self.root}`: manifest.json is unreadable ({err})",
                "give a new folder with --out, or delete this one to start over",
            ) from None
        theirs = data.get("fingerprint")
        if theirs != self.fingerprint:
            raise ResultsError(
                f"results folder `{self.root}` holds results of a different sweep "
                f"(`{data.get('name')}`, fingerprint {str(theirs)[:12]}; this sweep is "
                f"`{self.sweep.name}`, {self.fingerprint[:12]}): the scenario fields, seed or "
                "target_durations differ",
                f"give another --out folder; to resume, run exactly the sweep in {self.root / 'sweep.toml'} "
                "(runs and task size may change); or delete the folder to start over",
            )
        if data.get("swarmscout_version") != __version__:
            raise ResultsError(
                f"results folder `{self.root}` was made by swarmscout {data.get('swarmscout_version')}, "
                f"this is {__version__}; results of two versions are never mixed",
                "give another --out folder, or delete this one to start over",
            )

    def _acquire_lock(self) -> None:
        fh = open(self.root / ".lock", "a+")
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            raise ResultsError(
                f"another sweep is writing into `{self.root}` right now",
                "wait for it to finish, or give another --out folder",
            ) from None
        self._lock = fh

    def close(self) -> None:
        """Release the lock."""
        if self._lock is not None:
            fcntl.flock(self._lock, fcntl.LOCK_UN)
            self._lock.close()
            self._lock = None

    # -- contents ---------------------------------------------------------------------------
    def remove_temporaries(self) -> None:
        """Delete temporary files left by writers that were killed mid-write."""
        for folder in (self.root, self.tasks):
            for p in folder.glob(".*.tmp"):
                p.unlink(missing_ok=True)

    def finished(self) -> dict[int, list[tuple[int, int, Path]]]:
        """The finished tasks on disk: point -> [(first_run, end_run, path)], checked."""
        out: dict[int, list[tuple[int, int, Path]]] = {}
        if not self.tasks.is_dir():
            return out
        n = len(self.sweep.points)
        for path in sorted(self.tasks.iterdir()):
            key = parse_task_file_name(path.name)
            if key is None:
                continue
            point, a, b = key
            meta = read_task_metadata(path)
            if meta.get("fingerprint") != self.fingerprint or point >= n or b <= a:
                raise ResultsError(
                    f"task file `{path}` does not belong to this sweep",
                    "remove it, or give another --out folder",
                )
            out.setdefault(point, []).append((a, b, path))
        return out

    def write_manifest(self, task_runs: int, complete: bool, **extra: Any) -> None:
        data = {
            "format": 1,
            "fingerprint": self.fingerprint,
            "swarmscout_version": __version__,
            "name": self.sweep.name,
            "points": len(self.sweep.points),
            "runs": self.sweep.runs,
            "seed": self.sweep.seed,
            "target_durations": list(self.sweep.target_durations),
            "task_runs": task_runs,
            "complete": complete,
            "updated": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "pid": os.getpid(),
            **extra,
        }
        write_bytes_atomic(json.dumps(data, indent=1).encode(), self.root / MANIFEST)

    def write_tables(self, records: "pd.DataFrame", aggregate: "pd.DataFrame") -> None:
        """Write runs.parquet, aggregate.parquet and aggregate.csv atomically."""
        import pyarrow as pa

        meta = {b"swarmscout": json.dumps({"fingerprint": self.fingerprint, "swarmscout_version": __version__}).encode()}
        for df, name in ((records, "runs.parquet"), (aggregate, "aggregate.parquet")):
            table = pa.Table.from_pandas(df, preserve_index=False)
            table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
            write_table_atomic(table, self.root / name)
        write_bytes_atomic(aggregate.to_csv(index=False).encode(), self.root / "aggregate.csv")
