"""Executors: the same results on every backend, and nothing lost when things are killed.

The Dask tests run a ``LocalCluster`` of 2 worker processes on the loopback interface
(``-m dask`` selects them); the Ray test starts a local Ray runtime of 2 CPUs (``-m ray``).
The engine is the real one once built (see ``real_or_fake_simulate`` in test_sweep.py).
"""

from __future__ import annotations

import os
import signal
import sys
import textwrap
import threading
import time
from pathlib import Path
from typing import Any, Iterator

import pandas as pd
import pytest

from swarmscout import sweep
from swarmscout.errors import SwarmscoutError
from swarmscout.sweeps import get_executor
from swarmscout.sweeps.backends.local import LocalExecutor

sys.path.insert(0, str(Path(__file__).resolve().parent))  # helpers of test_sweep, also on workers
from test_sweep import CountingEngine, fake_simulate, real_or_fake_simulate, slow_simulate, small_sweep, start_client  # noqa: F401

ROOT = Path(__file__).resolve().parents[1]
TESTS = Path(__file__).resolve().parent


def test_local_executor_yields_every_result() -> None:
    assert sorted(LocalExecutor().map_tasks(lambda x: x * x, [3, 1, 2])) == [1, 4, 9]
    assert sorted(LocalExecutor(workers=3).map_tasks(lambda x: -x, range(10))) == [-x for x in range(9, -1, -1)]


def test_unknown_backend_and_misplaced_options() -> None:
    with pytest.raises(SwarmscoutError, match="unknown backend"):
        get_executor("spark")
    with pytest.raises(SwarmscoutError, match="--scheduler"):
        get_executor("local", scheduler="tcp://127.0.0.1:1")


# --------------------------------------------------------------------------------------------
# Dask


@pytest.fixture(scope="module")
def dask_client() -> Iterator[Any]:
    distributed = pytest.importorskip("distributed")
    import logging

    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


@pytest.fixture(scope="module")
def reference() -> dict[str, pd.DataFrame]:
    res = sweep(small_sweep(runs=12), progress=False, engine=real_or_fake_simulate, task_runs=12)
    return {"records": res.records, "aggregate": res.aggregate}


@pytest.mark.dask
@pytest.mark.parametrize("task_runs", [1, 5, 12])
def test_dask_matches_local(dask_client: Any, reference: dict[str, pd.DataFrame], tmp_path: Path,
                            task_runs: int) -> None:
    from swarmscout.sweeps.backends.dask import DaskExecutor

    out = tmp_path / "out" if task_runs == 5 else None
    res = sweep(small_sweep(runs=12), backend=DaskExecutor(client=dask_client), task_runs=task_runs,
                progress=False, engine=real_or_fake_simulate, out=out)
    pd.testing.assert_frame_equal(res.records, reference["records"], check_exact=True)
    pd.testing.assert_frame_equal(res.aggregate, reference["aggregate"], check_exact=True)
    if out is not None:
        assert len(list((out / "tasks").glob("*.parquet"))) == 4 * 3


@pytest.mark.dask
def test_dask_backend_by_name_starts_and_stops_a_local_cluster(reference: dict[str, pd.DataFrame]) -> None:
    res = sweep(small_sweep(runs=12), backend="dask", workers=2, task_runs=6, progress=False,
                engine=real_or_fake_simulate)
    pd.testing.assert_frame_equal(res.records, reference["records"], check_exact=True)


@pytest.mark.dask
def test_killed_dask_worker(tmp_path: Path, reference: dict[str, pd.DataFrame]) -> None:
    """SIGKILL a worker mid-sweep: its tasks are rerun elsewhere, the results are identical."""
    import logging

    import distributed

    from swarmscout.sweeps.backends.dask import DaskExecutor

    out = tmp_path / "out"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address="127.0.0.1:0", silence_logs=logging.CRITICAL) as cluster, \
            distributed.Client(cluster) as client:
        box: dict[str, Any] = {}

        def run() -> None:
            try:
                box["res"] = sweep(small_sweep(runs=12), backend=DaskExecutor(client=client), task_runs=2,
                                   progress=False, engine=slow_simulate, out=out)
            except BaseException as err:  # noqa: BLE001
                box["err"] = err

        thread = threading.Thread(target=run)
        thread.start()
        deadline = time.time() + 30
        while len(list(out.glob("tasks/*.parquet"))) < 3 and time.time() < deadline:
            time.sleep(0.02)
        pids = client.run(os.getpid)
        victim = sorted(pids.values())[0]
        os.kill(victim, signal.SIGKILL)
        written_at_kill = len(list(out.glob("tasks/*.parquet")))
        thread.join(60)
    assert not thread.is_alive()
    assert "err" not in box, box.get("err")
    assert written_at_kill < 4 * 6
    pd.testing.assert_frame_equal(box["res"].records, reference["records"], check_exact=True)
    pd.testing.assert_frame_equal(box["res"].aggregate, reference["aggregate"], check_exact=True)


# --------------------------------------------------------------------------------------------
# Killed and resumed


SCRIPT = textwrap.dedent(
    """
    import sys
    sys.path[:0] = [{tests!r}, {python!r}]
    from swarmscout import sweep
    sweep({path!r}, out={out!r}, backend={backend!r}, workers=2, task_runs=2, progress=False,
          engine="test_sweep:slow_simulate")
    """
)


@pytest.mark.parametrize("backend", ["local", pytest.param("dask", marks=pytest.mark.dask)])
def test_killed_and_resumed_sweep(tmp_path: Path, reference: dict[str, pd.DataFrame], backend: str) -> None:
    """SIGKILL the process running a sweep, resume it: the tables equal an uninterrupted run."""
    from test_sweep import load_sweep_text  # the same sweep as small_sweep, as a file

    path = tmp_path / "s.toml"
    path.write_text(load_sweep_text().replace("runs = 4", "runs = 12").replace("[100, 200]", "[50, 200]")
                    .replace('name = "cli"', 'name = "small"').replace("seed = 1", "seed = 7"))
    out = tmp_path / "out"
    script = SCRIPT.format(tests=str(TESTS), python=str(ROOT / "python"), path=str(path), out=str(out),
                           backend=backend)
    proc = start_client(script, out, tmp_path / "stderr.txt", timeout=40)
    os.killpg(proc.pid, signal.SIGKILL)  # the sweep process and the workers it started
    proc.wait()
    done = len(list(out.glob("tasks/*.parquet")))
    assert 3 <= done < 4 * 6 and not (out / "runs.parquet").exists()
    res = sweep(path, out=out, task_runs=2, progress=False, engine=real_or_fake_simulate)
    assert res.tasks_skipped == done and res.tasks_run == 4 * 6 - done
    pd.testing.assert_frame_equal(res.records, reference["records"], check_exact=True)
    pd.testing.assert_frame_equal(res.aggregate, reference["aggregate"], check_exact=True)
    ref_folder = tmp_path / "ref"
    sweep(path, out=ref_folder, task_runs=12, progress=False, engine=real_or_fake_simulate)
    for name in ("runs.parquet", "aggregate.parquet"):
        assert pd.read_parquet(out / name).equals(pd.read_parquet(ref_folder / name))
    assert (out / "aggregate.csv").read_bytes() == (ref_folder / "aggregate.csv").read_bytes()


# --------------------------------------------------------------------------------------------
# Ray (installed by `make test` with the ray extra)


@pytest.mark.ray
def test_ray_matches_local(reference: dict[str, pd.DataFrame]) -> None:
    res = sweep(small_sweep(runs=12), backend="ray", workers=2, task_runs=5, progress=False)
    pd.testing.assert_frame_equal(res.records, reference["records"], check_exact=True)


def test_ray_missing_is_explained(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(SwarmscoutError, match="pip install"):
        get_executor("ray")


# --- planners written in Python, in sweeps --------------------------------------------------

#: A batched Python planner named by its import path in the sweep file: each worker imports it.
NAMED = "python:swarmscout.testing.planners:BatchCoverage"


def python_sweep(planner: str = NAMED) -> dict[str, Any]:
    return {"sweep": {"name": "python-planner", "runs": 12, "seed": 3, "target_durations": [300.0, 900.0]},
            "scenario": {"planner": planner, "drones": 6, "mission_time": 900.0, "comm_range": [500.0, 1000.0]}}


@pytest.fixture(scope="module")
def python_reference() -> dict[str, pd.DataFrame]:
    """The records in one process, the planner given as an object."""
    from swarmscout.testing import BatchCoverage

    res = sweep(python_sweep("python"), planner=BatchCoverage(), progress=False, task_runs=12)
    return {"records": res.records.drop(columns="planner", errors="ignore"), "aggregate": res.aggregate.drop(columns="planner", errors="ignore")}


def _same_as_one_process(res: Any, ref: dict[str, pd.DataFrame]) -> None:
    pd.testing.assert_frame_equal(res.records.drop(columns="planner", errors="ignore"), ref["records"], check_exact=True)
    pd.testing.assert_frame_equal(res.aggregate.drop(columns="planner", errors="ignore"), ref["aggregate"], check_exact=True)


def test_local_threads_run_a_python_planner_named_in_the_sweep(python_reference: dict[str, pd.DataFrame]) -> None:
    res = sweep(python_sweep(), workers=2, task_runs=5, progress=False)
    _same_as_one_process(res, python_reference)


def test_local_processes_run_a_python_planner_object(python_reference: dict[str, pd.DataFrame]) -> None:
    from swarmscout.testing import NumpyCoverage

    # the per-mission twin gives the batched one's records, in worker processes
    res = sweep(python_sweep("python"), planner=NumpyCoverage(), workers=2, task_runs=5, progress=False,
                backend_options={"processes": True})
    _same_as_one_process(res, python_reference)


@pytest.mark.dask
def test_dask_runs_a_python_planner_named_in_the_sweep(dask_client: Any,
                                                      python_reference: dict[str, pd.DataFrame]) -> None:
    from swarmscout.sweeps.backends.dask import DaskExecutor

    res = sweep(python_sweep(), backend=DaskExecutor(client=dask_client), task_runs=5, progress=False)
    _same_as_one_process(res, python_reference)


@pytest.mark.ray
def test_ray_runs_a_python_planner_object(python_reference: dict[str, pd.DataFrame]) -> None:
    from swarmscout.testing import BatchCoverage

    res = sweep(python_sweep("python"), planner=BatchCoverage(), backend="ray", workers=2, task_runs=5,
                progress=False)
    _same_as_one_process(res, python_reference)
