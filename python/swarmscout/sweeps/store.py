"""A results folder: the finished tasks of one sweep, and the tables made from them.

Layout::

    OUT/manifest.json       format, fingerprint of the resolved sweep, swarmscout version, status
    OUT/sweep.toml          the resolved sweep (every scenario field written out)
    OUT/sweep.json          the same, plus every point's full scenario
    OUT/tasks/p*_r*-*.parquet   one file per finished task (point, run range), written atomically
    OUT/runs.parquet        the tidy per-run table (written at the end)
    OUT/aggregate.parquet, OUT/aggregate.csv   the aggregate table (written at the end)

A folder whose manifest has another fingerprint or version is refused, never mixed. Only one
sweep may write into a folder at a time (a lock on ``OUT/.lock``, by ``filelock``, which works
wherever Python does). Every task file is verified before use (its metadata against its name
and the sweep, its records against their checksum: [`verify_task_file`][swarmscout.sweeps.tasks.verify_task_file]);
a bad one, and any file in ``tasks/`` that is not a task file, is named with what to do.

Starting is atomic: a new folder is prepared under a temporary name beside it and renamed into
place with its manifest, so a sweep killed in its first milliseconds leaves either nothing or a
folder the next run resumes. A folder that holds only what such a start can leave (the lock, an
empty ``tasks/``, temporary files) counts as empty.
"""

from __future__ import annotations

import json
import os
import shutil
import time
import uuid
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._version import __version__
from ..errors import ResultsError, environment_error
from ..outputs import check_output_folder, check_readable_file
from .tasks import TASK_FORMAT, parse_task_file_name, verify_task_file, write_bytes_atomic, write_table_atomic

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

    from .spec import Sweep

MANIFEST = "manifest.json"
LOCK = ".lock"


def _is_temporary(p: Path) -> bool:
    return p.name.startswith(".") and p.name.endswith(".tmp")


def _start_leftovers_only(root: Path) -> bool:
    """Whether ``root`` holds nothing but what an interrupted start can leave."""
    for p in root.iterdir():
        if p.name == LOCK or _is_temporary(p):
            continue
        if p.name == "tasks" and p.is_dir() and all(_is_temporary(q) for q in p.iterdir()):
            continue
        return False
    return True


class ResultsFolder:
    """Opens (creates or resumes) the results folder of ``sweep`` at ``root``."""

    def __init__(self, root: Path, sweep: "Sweep", fingerprint: str | None = None) -> None:
        self.root = Path(root)
        self.sweep = sweep
        self.tasks = self.root / "tasks"
        #: the sweep's, or with an engine of its own what [`results_fingerprint`][swarmscout.sweeps.runner.results_fingerprint] gives
        self.fingerprint = fingerprint or sweep.fingerprint()
        self._lock: Any = None

    # -- opening ----------------------------------------------------------------------------
    def open(self, task_runs: int) -> "ResultsFolder":
        """Check the folder belongs to this sweep (or is new), lock it and write the manifest."""
        if self.root.exists() and not self.root.is_dir():
            raise ResultsError(f"results folder `{self.root}` is a file", "give a folder path with --out")
        check_output_folder(self.root, "--out")
        if not self.root.exists():
            self._create(task_runs)
        manifest = self.root / MANIFEST
        if manifest.exists():
            self._check_manifest(manifest)
        elif not _start_leftovers_only(self.root):
            raise ResultsError(
                f"results folder `{self.root}` is not empty and holds no swarmscout manifest",
                "give a new or empty folder with --out; swarmscout never mixes its results with other files",
            )
        self._acquire_lock()
        self.tasks.mkdir(exist_ok=True)
        self.remove_temporaries()
        self.write_manifest(task_runs, complete=False)
        self._write_sweep_files(self.root)
        return self

    def _write_sweep_files(self, where: Path) -> None:
        write_bytes_atomic(self.sweep.to_toml().encode(), where / "sweep.toml")
        write_bytes_atomic(json.dumps(self.sweep.to_json(), indent=1).encode(), where / "sweep.json")

    def _create(self, task_runs: int) -> None:
        """Make the new folder atomically: prepared beside it, then renamed into place."""
        try:
            self._stage_and_rename(task_runs)
        except OSError as err:
            raise environment_error(err, f"cannot create the results folder `{self.root}`", path=self.root) from None

    def _stage_and_rename(self, task_runs: int) -> None:
        self.root.parent.mkdir(parents=True, exist_ok=True)
        stage = self.root.with_name(f".{self.root.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
        try:
            stage.mkdir()
            (stage / "tasks").mkdir()
            self._write_sweep_files(stage)
            self.write_manifest(task_runs, complete=False, where=stage)
            try:
                os.rename(stage, self.root)
            except OSError:
                if not self.root.is_dir():  # not a concurrent start that won the race
                    raise
        finally:
            shutil.rmtree(stage, ignore_errors=True)

    def _check_manifest(self, manifest: Path) -> None:
        check_readable_file(manifest, f"results folder `{self.root}`: manifest.json")  # a FIFO would hang
        try:
            data = json.loads(manifest.read_text())
            if not isinstance(data, dict):
                raise ValueError("not a JSON object")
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
                f"`{self.sweep.name}`, {self.fingerprint[:12]}): the scenario fields, seed, "
                "target_durations or the engine (the ns-3 closed loop and its options) differ",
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
        from filelock import FileLock, Timeout

        lock = FileLock(str(self.root / LOCK))
        try:
            lock.acquire(timeout=0)
        except Timeout:
            raise ResultsError(
                f"another sweep is writing into `{self.root}` right now",
                "wait for it to finish, or give another --out folder",
            ) from None
        self._lock = lock

    def close(self) -> None:
        """Release the lock."""
        if self._lock is not None:
            self._lock.release()
            self._lock = None

    # -- contents ---------------------------------------------------------------------------
    def remove_temporaries(self) -> None:
        """Delete temporary files left by writers that were killed mid-write."""
        for folder in (self.root, self.tasks):
            for p in folder.glob(".*.tmp"):
                if p.is_dir():
                    shutil.rmtree(p, ignore_errors=True)
                else:
                    p.unlink(missing_ok=True)

    def finished(self) -> dict[int, list[tuple[int, int, Path]]]:
        """The finished tasks on disk: point -> [(first_run, end_run, path)], each verified
        (metadata against its name and the sweep, records against their checksum)."""
        out: dict[int, list[tuple[int, int, Path]]] = {}
        if not self.tasks.is_dir():
            return out
        n = len(self.sweep.points)
        for path in sorted(self.tasks.iterdir()):
            if _is_temporary(path):
                continue
            key = parse_task_file_name(path.name)
            if key is None or not path.is_file():
                raise ResultsError(
                    f"`{path}` is not a task file of swarmscout, and tasks/ holds only those",
                    "move it out of the results folder (task files are named like p000000_r000000000-000000250.parquet)",
                )
            point, a, b = key
            if point >= n or b <= a:
                raise ResultsError(
                    f"task file `{path}` names point {point}, runs {a}..{b - 1}: not a task of this sweep "
                    f"({n} points)",
                    "delete that file (only it), or give another --out folder",
                )
            expect = {
                "format": TASK_FORMAT,
                "fingerprint": self.fingerprint,
                "seed": self.sweep.seed,
                "point": point,
                "first_run": a,
                "end_run": b,
                "scenario": self.sweep.points[point].scenario.model_dump(mode="json"),
            }
            verify_task_file(path, expect)
            out.setdefault(point, []).append((a, b, path))
        return out

    def write_manifest(self, task_runs: int, complete: bool, where: Path | None = None, **extra: Any) -> None:
        """Write the folder's manifest (the sweep, its fingerprint, ``complete``, ``extra``) atomically, in ``where`` or the root."""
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
        write_bytes_atomic(json.dumps(data, indent=1).encode(), (where or self.root) / MANIFEST)

    def write_tables(self, records: "pd.DataFrame", aggregate: "pd.DataFrame") -> None:
        """Write runs.parquet, aggregate.parquet and aggregate.csv atomically."""
        import pyarrow as pa

        meta = {b"swarmscout": json.dumps({"fingerprint": self.fingerprint, "swarmscout_version": __version__}).encode()}
        for df, name in ((records, "runs.parquet"), (aggregate, "aggregate.parquet")):
            table = pa.Table.from_pandas(df, preserve_index=False)
            table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
            write_table_atomic(table, self.root / name)
        write_bytes_atomic(aggregate.to_csv(index=False).encode(), self.root / "aggregate.csv")
