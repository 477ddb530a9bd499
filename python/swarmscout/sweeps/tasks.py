"""One unit of work: a (point, run range) of a sweep, run by the engine on any worker.

[`run_task`][swarmscout.sweeps.tasks.run_task] is what every backend calls. With a results folder it writes the task's
records as its own Parquet file, atomically (temporary name, then ``os.replace``), so that
whatever kills the process, a task file is either complete or absent.

A task file describes itself: its metadata (key ``swarmscout``, format 2) holds the sweep's
fingerprint, the swarmscout version, the point, the run range, the random-stream key
``(seed, first_run..end_run)`` of its runs, the row count, the resolved scenario, and
``data_sha256``, a checksum of the records ([`data_digest`][swarmscout.sweeps.tasks.data_digest]). [`verify_task_file`][swarmscout.sweeps.tasks.verify_task_file]
checks all of them against the file's name and the sweep before the file is used, so that a
file copied over another's name, truncated, or with a flipped bit is named, never read back.
"""

from __future__ import annotations

import importlib
import json
import os
import re
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from ..errors import EngineError, ResultsError
from ..outputs import check_output

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

    from ..scenario import Scenario

#: The engine of every task that names none, as ``"module:function"`` (for a worker to import);
#: None: [`swarmscout.simulation.simulate`][swarmscout.simulate].
DEFAULT_ENGINE: str | None = None
METADATA_KEY = b"swarmscout"
#: Version of the task file format (2: self-describing, with a checksum of the records).
TASK_FORMAT = 2
#: What to do about a bad task file.
BAD_TASK_HINT = "delete that file (only it): its runs are simulated again on the next resume"
TASK_FILE = re.compile(r"^p(\d+)_r(\d+)-(\d+)\.parquet$")


def task_file_name(point: int, first_run: int, end_run: int) -> str:
    """``p000003_r000000250-000000500.parquet``: point 3, runs 250..499."""
    return f"p{point:06d}_r{first_run:09d}-{end_run:09d}.parquet"


def parse_task_file_name(name: str) -> tuple[int, int, int] | None:
    """(point, first_run, end_run) of a task file name, or None for other files."""
    m = TASK_FILE.match(name)
    return (int(m[1]), int(m[2]), int(m[3])) if m else None


@dataclass(frozen=True)
class TaskSpec:
    """Runs ``first_run <= r < end_run`` of one point; picklable, sent to workers."""

    point: int
    first_run: int
    end_run: int
    seed: int
    scenario: "Scenario"
    params: dict[str, Any]
    target_durations: tuple[float, ...]
    fingerprint: str
    version: str
    out_dir: str | None = None
    engine: Callable[..., Any] | str | None = None
    threads: int | None = None
    #: A planner object (``simulate(..., planner=obj)``), pickled to the workers with the task.
    planner: Any = None

    @property
    def runs(self) -> int:
        return self.end_run - self.first_run

    @property
    def key(self) -> str:
        return task_file_name(self.point, self.first_run, self.end_run)

    def metadata(self) -> dict[str, Any]:
        """What the task's Parquet file records about it (key ``swarmscout``): format, sweep
        fingerprint, version, point, varied values, scenario and random-stream key."""
        return {
            "format": TASK_FORMAT,
            "fingerprint": self.fingerprint,
            "swarmscout_version": self.version,
            "seed": self.seed,
            "point": self.point,
            "params": self.params,
            "first_run": self.first_run,
            "end_run": self.end_run,
            "stream_key": {"seed": self.seed, "runs": [self.first_run, self.end_run]},
            "target_durations": list(self.target_durations),
            "scenario": self.scenario.model_dump(mode="json"),
        }


@dataclass
class TaskOutput:
    """What a task sends back: its identity, row count, and its frame (no folder) or file."""

    point: int
    first_run: int
    end_run: int
    rows: int
    seconds: float
    path: str | None = None
    frame: "pd.DataFrame | None" = None

    @property
    def runs(self) -> int:
        return self.end_run - self.first_run


def resolve_engine(engine: Callable[..., Any] | str | None) -> Callable[..., Any]:
    """The simulate callable for ``engine``: a callable, ``"module:function"`` (imported where
    the task runs), or None for [`DEFAULT_ENGINE`][swarmscout.sweeps.tasks.DEFAULT_ENGINE], by default swarmscout's ``simulate``."""
    if callable(engine):
        return engine
    spec = engine or DEFAULT_ENGINE
    try:
        if spec is None:
            from ..simulation import simulate

            return simulate
        module, _, name = spec.partition(":")
        return getattr(importlib.import_module(module), name or "simulate")
    except (ImportError, AttributeError) as err:
        raise EngineError(
            f"the simulation engine `{spec or 'swarmscout.simulation:simulate'}` cannot be loaded: {err}",
            "build the Rust extension (cd <repo> && maturin develop --release) in the Python "
            "environment of every worker",
        ) from None


def run_task(spec: TaskSpec) -> TaskOutput:
    """Run one task; write its Parquet file when ``spec.out_dir`` is set."""
    simulate = resolve_engine(spec.engine)
    start = time.perf_counter()
    kwargs: dict[str, Any] = {"first_run": spec.first_run, "threads": spec.threads, "progress": False}
    if spec.planner is not None:
        kwargs["planner"] = spec.planner
    uniform = spec.scenario.target_start == "uniform"
    if uniform:
        kwargs["target_durations"] = list(spec.target_durations)
    frame = simulate(spec.scenario, spec.runs, spec.seed, **kwargs)
    expected = spec.runs * (len(spec.target_durations) if uniform else 1)
    if len(frame) != expected:
        raise EngineError(f"task {spec.key}: the engine returned {len(frame)} rows, expected {expected}")
    frame = frame.reset_index(drop=True)
    seconds = time.perf_counter() - start
    out = TaskOutput(spec.point, spec.first_run, spec.end_run, len(frame), seconds)
    if spec.out_dir is None:
        out.frame = frame
    else:
        out.path = str(write_task_file(Path(spec.out_dir), spec, frame))
    return out


def write_task_file(tasks_dir: Path, spec: TaskSpec, frame: "pd.DataFrame") -> Path:
    """Write ``frame`` to ``tasks_dir/<key>`` atomically; return the final path."""
    import pyarrow as pa

    table = pa.Table.from_pandas(frame, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    described = {**spec.metadata(), "rows": len(frame), "data_sha256": data_digest(frame)}
    meta[METADATA_KEY] = json.dumps(described, sort_keys=True).encode()
    table = table.replace_schema_metadata(meta)
    final = tasks_dir / spec.key
    write_table_atomic(table, final)
    return final


def write_table_atomic(table: Any, final: Path) -> None:
    """Write a pyarrow table to ``final`` via a unique temporary name and ``os.replace``."""
    import pyarrow.parquet as pq

    check_output(final, "--out")
    tmp = final.with_name(f".{final.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        with open(tmp, "wb") as fh:  # file objects: pyarrow takes only UTF-8 path names
            pq.write_table(table, fh)
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, final)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_bytes_atomic(data: bytes, final: Path) -> None:
    """Write bytes to ``final`` atomically (temporary name + ``os.replace``)."""
    check_output(final, "--out")
    tmp = final.with_name(f".{final.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, final)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def data_digest(frame: "pd.DataFrame") -> str:
    """SHA-256 of a task's records: every column's name, dtype and values (missing values by
    mask), independent of how Parquet stores them."""
    import hashlib

    import numpy as np
    import pandas as pd

    h = hashlib.sha256()
    for name in frame.columns:
        col = frame[name]
        h.update(f"{name}\0{col.dtype}\0".encode())
        if isinstance(col.dtype, pd.api.extensions.ExtensionDtype):
            h.update(col.isna().to_numpy().tobytes())
            h.update(col.to_numpy(dtype="float64", na_value=0.0).tobytes())
        else:
            h.update(np.ascontiguousarray(col.to_numpy()).tobytes())
    return h.hexdigest()


def _bad(path: Path, why: str) -> ResultsError:
    return ResultsError(f"task file `{path}` {why}", BAD_TASK_HINT)


def read_task_metadata(path: Path) -> dict[str, Any]:
    """The ``swarmscout`` metadata of a task file (ResultsError naming the file if it is
    missing or unreadable)."""
    import pyarrow.parquet as pq

    try:
        with open(path, "rb") as fh:
            meta = pq.read_schema(fh).metadata or {}
        data = json.loads(meta[METADATA_KEY])
        if not isinstance(data, dict):
            raise ValueError("the metadata is not a table")
        return data
    except Exception as err:  # noqa: BLE001 - any unreadable file is reported the same way
        raise _bad(path, f"is not a readable swarmscout task ({type(err).__name__}: {err})") from None


def verify_task_file(path: Path, expect: dict[str, Any], read_data: bool = True) -> "pd.DataFrame | None":
    """Check a task file against what it must be: ``expect`` holds the ``format``,
    ``fingerprint``, ``seed``, ``point``, ``first_run``, ``end_run`` (from its name) and
    ``scenario`` (the point's). With ``read_data``, the records are read, their checksum and
    row count checked, and returned. Any mismatch is a ResultsError naming the file, the field
    and what to do."""
    import pyarrow.parquet as pq

    from .spec import without_later_defaults

    meta = read_task_metadata(path)
    for key, want in expect.items():
        have = meta.get(key)
        if key == "scenario" and isinstance(have, dict) and isinstance(want, dict):
            # a file written before a later field existed holds its scenario without it
            have, want = without_later_defaults(have), without_later_defaults(want)
        if have != want:
            shown = "the point's scenario" if key == "scenario" else f"`{want}`"
            got = "another scenario" if key == "scenario" else f"`{have}`"
            raise _bad(path, f"does not match its name and the sweep: its {key} is {got}, expected {shown}")
    if meta.get("stream_key") != {"seed": expect.get("seed"), "runs": [expect.get("first_run"), expect.get("end_run")]}:
        raise _bad(path, f"has the random-stream key `{meta.get('stream_key')}`, not its name's")
    if not read_data:
        return None
    try:
        with open(path, "rb") as fh:
            frame = pq.read_table(fh).to_pandas()
    except Exception as err:  # noqa: BLE001 - a damaged file is reported the same way whatever pyarrow raises
        raise _bad(path, f"is damaged ({type(err).__name__}: {err})") from None
    if len(frame) != meta.get("rows"):
        raise _bad(path, f"holds {len(frame)} records, its metadata says {meta.get('rows')}")
    if data_digest(frame) != meta.get("data_sha256"):
        raise _bad(path, "fails its checksum: its records changed after they were written")
    return frame


def read_task_frame(path: Path) -> "pd.DataFrame":
    """The records of a task file, as the engine returned them (checksum verified)."""
    meta = read_task_metadata(path)
    keys = ("format", "fingerprint", "seed", "point", "first_run", "end_run")
    frame = verify_task_file(path, {k: meta.get(k) for k in keys})
    assert frame is not None
    return frame
