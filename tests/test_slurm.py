"""The slurm backend against a real SLURM: slurmctld and slurmd on this machine.

``scripts/slurm-local start`` (run by the fixture; it installs slurm-wlm and munge with apt
when they are missing) brings up a one-node cluster; its worker jobs are submitted by
dask-jobqueue's ``SLURMCluster`` with ``sbatch``, exactly as on a real cluster. The worker jobs
reach the scheduler on the loopback interface. ``-m slurm`` selects these tests.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
from pathlib import Path
from typing import Any, Iterator

import pandas as pd
import pytest

from swarmscout import sweep

sys.path.insert(0, str(Path(__file__).resolve().parent))  # helpers of test_sweep, also on workers
from test_sweep import load_sweep_text, real_or_fake_simulate, slow_simulate, small_sweep, start_client  # noqa: E402

pytestmark = pytest.mark.slurm

ROOT = Path(__file__).resolve().parents[1]
TESTS = Path(__file__).resolve().parent
SCRIPT = ROOT / "scripts" / "slurm-local"

#: What every worker job here needs: single-core jobs, this test folder importable on the workers
#: (the slow test engine lives in test_sweep), the loopback interface, and a quick exit when the
#: client is gone.
OPTIONS: dict[str, Any] = {
    "cores": 1,
    "memory": "1GB",
    "walltime": "00:10:00",
    "interface": "lo",
    "death_timeout": 5,
    "setup": [f"export PYTHONPATH={TESTS}:{ROOT / 'python'}:$PYTHONPATH"],
    # the jobs' stdout/stderr (else slurm-JOBID.out files in the folder of the submitting process)
    "log_directory": str(Path(tempfile.gettempdir()) / "swarmscout-slurm-test-logs"),
}


def _squeue(*args: str) -> list[str]:
    out = subprocess.run(["squeue", "-h", *args], capture_output=True, text=True, check=True).stdout
    return [line.strip() for line in out.splitlines() if line.strip()]


@pytest.fixture(scope="module")
def slurm_cluster() -> Iterator[str]:
    """A running one-node SLURM cluster; SLURM_CONF points the commands (and the tests) at it."""
    started = subprocess.run(["bash", str(SCRIPT), "start"], capture_output=True, text=True, timeout=600)
    assert started.returncode == 0, started.stderr
    conf = started.stdout.strip().rsplit("=", 1)[-1]
    old = os.environ.get("SLURM_CONF")
    os.environ["SLURM_CONF"] = conf
    try:
        yield conf
    finally:
        leftover = _squeue("-n", "swarmscout", "-o", "%i")
        if leftover:
            subprocess.run(["scancel", *leftover], check=False)
        subprocess.run(["bash", str(SCRIPT), "stop"], capture_output=True, timeout=120, check=False)
        if old is None:
            os.environ.pop("SLURM_CONF", None)
        else:
            os.environ["SLURM_CONF"] = old


@pytest.fixture(scope="module")
def reference() -> dict[str, pd.DataFrame]:
    res = sweep(small_sweep(runs=12), progress=False, engine=real_or_fake_simulate, task_runs=12)
    return {"records": res.records, "aggregate": res.aggregate}


def _equal(res: Any, reference: dict[str, pd.DataFrame]) -> None:
    pd.testing.assert_frame_equal(res.records, reference["records"], check_exact=True)
    pd.testing.assert_frame_equal(res.aggregate, reference["aggregate"], check_exact=True)


def test_slurm_sweep_from_python_matches_local(slurm_cluster: str, reference: dict[str, pd.DataFrame],
                                               tmp_path: Path) -> None:
    options = {**OPTIONS, "jobs": 2, "partition": "debug", "account": "swarmscout", "job_extra": ["--nice=10"],
               "log_directory": str(tmp_path / "logs")}
    res = sweep(small_sweep(runs=12), backend="slurm", backend_options=options, task_runs=5, progress=False,
                engine=real_or_fake_simulate, out=tmp_path / "out")
    _equal(res, reference)
    logs = sorted(p.name for p in (tmp_path / "logs").iterdir())
    assert len([n for n in logs if n.endswith(".err")]) == 2, logs  # two jobs ran, each wrote its log


def test_job_script_carries_the_cluster_options(slurm_cluster: str) -> None:
    from swarmscout.sweeps.backends.slurm import SlurmExecutor

    with SlurmExecutor(jobs=1, partition="debug", account="swarmscout", walltime="00:07:00", memory="1GB",
                       cores=2, job_extra=["--nice=10"], setup=["echo set-up"], interface="lo",
                       death_timeout=5, log_directory=OPTIONS["log_directory"]) as ex:
        script = ex.job_script()
        for line in ("#SBATCH -p debug", "#SBATCH -A swarmscout", "#SBATCH -t 00:07:00", "#SBATCH --cpus-per-task=2",
                     "#SBATCH --nice=10", "echo set-up", "export SWARMSCOUT_THREADS=1", "--nworkers 2"):
            assert line in script, (line, script)
        ex.client.wait_for_workers(2, timeout=60)
        rows = [r.split("|") for r in _squeue("-n", "swarmscout", "-o", "%i|%P|%a|%l|%C|%T")]
        assert [r[1:] for r in rows if r[0] in ex.job_ids()] == [["debug", "swarmscout", "7:00", "2", "RUNNING"]]


def test_slurm_sweep_from_the_cli_matches_local(slurm_cluster: str, tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text(load_sweep_text())
    sweep(path, out=tmp_path / "ref", progress=False)
    cmd = [sys.executable, "-m", "swarmscout.cli", "sweep", str(path), "--out", str(tmp_path / "out"), "-q",
           "--backend", "slurm", "--jobs", "1", "--cores", "2", "--memory", "1GB", "--walltime", "00:05:00",
           "--partition", "debug", "--account", "swarmscout", "--job-extra=--nice=10", "--interface", "lo",
           "--setup", "export SWARMSCOUT_TEST_SETUP=1", "--task-runs", "1", "--log-directory", str(tmp_path / "logs")]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr
    for name in ("runs.parquet", "aggregate.parquet"):
        assert pd.read_parquet(tmp_path / "out" / name).equals(pd.read_parquet(tmp_path / "ref" / name))
    assert (tmp_path / "out" / "aggregate.csv").read_bytes() == (tmp_path / "ref" / "aggregate.csv").read_bytes()


def test_scancel_of_a_worker_job_mid_sweep(slurm_cluster: str, tmp_path: Path,
                                           reference: dict[str, pd.DataFrame]) -> None:
    """scancel one of two worker jobs mid-sweep: its tasks run on the other, the tables are identical."""
    from swarmscout.sweeps.backends.slurm import SlurmExecutor

    out = tmp_path / "out"
    box: dict[str, Any] = {}
    with SlurmExecutor(jobs=2, **OPTIONS) as ex:
        ex.client.wait_for_workers(2, timeout=60)

        def run() -> None:
            try:
                box["res"] = sweep(small_sweep(runs=12), backend=ex, task_runs=2, progress=False,
                                   engine=slow_simulate, out=out)
            except BaseException as err:  # noqa: BLE001
                box["err"] = err

        thread = threading.Thread(target=run)
        thread.start()
        deadline = time.time() + 60
        while len(list(out.glob("tasks/*.parquet"))) < 3 and time.time() < deadline:
            time.sleep(0.02)
        victim = ex.job_ids()[0]
        subprocess.run(["scancel", victim], check=True)
        written_at_cancel = len(list(out.glob("tasks/*.parquet")))
        thread.join(120)
        assert victim not in _squeue("-o", "%i")
    assert not thread.is_alive()
    assert "err" not in box, box.get("err")
    assert 3 <= written_at_cancel < 4 * 6
    _equal(box["res"], reference)


CLIENT = textwrap.dedent(
    """
    import sys
    sys.path[:0] = [{tests!r}, {python!r}]
    from swarmscout import sweep
    sweep({path!r}, out={out!r}, backend="slurm", backend_options={options!r}, task_runs=2, progress=False,
          engine="test_sweep:slow_simulate")
    """
)


def test_resume_after_the_client_is_killed(slurm_cluster: str, tmp_path: Path,
                                           reference: dict[str, pd.DataFrame]) -> None:
    """SIGKILL the client mid-sweep: its jobs end by themselves, the rerun resumes, the tables are identical."""
    out = tmp_path / "out"
    options = {**OPTIONS, "jobs": 2}
    script = CLIENT.format(tests=str(TESTS), python=str(ROOT / "python"), path=None, out=str(out), options=options)
    script = script.replace("sweep(None,", f"sweep({small_sweep(runs=12)!r},")
    proc = start_client(script, out, tmp_path / "stderr.txt", timeout=90)
    try:
        orphans = _squeue("-n", "swarmscout", "-o", "%i")
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the client and its scheduler: the jobs are left behind
        proc.wait()
    assert len(orphans) == 2
    deadline = time.time() + 60  # the orphaned workers exit death_timeout (5 s) after losing the scheduler
    while set(orphans) & set(_squeue("-o", "%i")) and time.time() < deadline:
        time.sleep(0.5)
    assert not set(orphans) & set(_squeue("-o", "%i"))
    # counted once the orphans are gone: a task they had in hand when the client died may still
    # have been written after the kill
    done = len(list(out.glob("tasks/*.parquet")))
    assert 3 <= done < 4 * 6 and not (out / "runs.parquet").exists()
    res = sweep(small_sweep(runs=12), out=out, task_runs=2, progress=False, engine=real_or_fake_simulate,
                backend="slurm", backend_options=options)
    assert res.tasks_skipped == done and res.tasks_run == 4 * 6 - done
    _equal(res, reference)


@pytest.mark.parametrize("setup, timeout, match", [
    (["exit 3"], 300.0, "ended 2 times without workers"),  # jobs that die at once are resubmitted, then it stops
    (["sleep 120"], 4.0, "no Dask worker connected within 4 s"),  # jobs that run but never start a worker
])
def test_jobs_without_workers_fail_clearly(slurm_cluster: str, tmp_path: Path, setup: list[str], timeout: float,
                                           match: str) -> None:
    from swarmscout.errors import SwarmscoutError

    options = {**OPTIONS, "jobs": 1, "setup": setup, "start_timeout": timeout, "resubmit": 1,
               "log_directory": str(tmp_path / "logs")}
    t0 = time.time()
    with pytest.raises(SwarmscoutError, match=match) as err:
        sweep(small_sweep(runs=4), backend="slurm", backend_options=options, task_runs=2, progress=False,
              out=tmp_path / "out")
    assert time.time() - t0 < 90
    assert str(tmp_path / "logs") in str(err.value)
    deadline = time.time() + 30  # the executor cancelled its jobs on the way out
    while _squeue("-n", "swarmscout", "-t", "PENDING,RUNNING", "-o", "%i") and time.time() < deadline:
        time.sleep(0.5)
    assert not _squeue("-n", "swarmscout", "-t", "PENDING,RUNNING", "-o", "%i")


@pytest.mark.parametrize("args, match", [
    (["--jobs", "2"], "--jobs: options of the slurm backend, not of `local`"),
    (["--backend", "dask", "--partition", "debug", "--cores", "2"], "--cores, --partition: options of the slurm"),
    (["--backend", "slurm", "--workers", "2"], "--workers is not an option of the slurm backend"),
    (["--backend", "slurm", "--jobs", "0"], "--jobs `0` is not allowed"),
    (["--backend", "slurm", "--cores", "2", "--memory", "lots"], "SLURM cluster options are not accepted"),
])
def test_misplaced_or_bad_slurm_options_exit_2(slurm_cluster: str, tmp_path: Path, args: list[str], match: str) -> None:
    path = tmp_path / "s.toml"
    path.write_text(load_sweep_text())
    done = subprocess.run([sys.executable, "-m", "swarmscout.cli", "sweep", str(path), "-q", *args],
                          capture_output=True, text=True, timeout=60, env={**os.environ, "NO_COLOR": "1"})
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert match in done.stderr and "Traceback" not in done.stderr, done.stderr


def test_slurm_runs_a_python_planner_named_in_the_sweep(slurm_cluster: str) -> None:
    """A batched Python planner named by its import path, imported by each worker job: the
    records of one process, where the planner is given as an object."""
    from swarmscout.testing import BatchCoverage

    def spec(planner: str) -> dict[str, Any]:
        return {"sweep": {"name": "python-planner", "runs": 8, "seed": 3, "target_durations": [300.0]},
                "scenario": {"planner": planner, "drones": 5, "mission_time": 600.0, "comm_range": [500.0, 1000.0]}}

    one = sweep(spec("python"), planner=BatchCoverage(), progress=False, task_runs=8)
    res = sweep(spec("python:swarmscout.testing.planners:BatchCoverage"), backend="slurm",
                backend_options={**OPTIONS, "jobs": 1}, task_runs=4, progress=False)
    pd.testing.assert_frame_equal(res.records, one.records, check_exact=True)
    pd.testing.assert_frame_equal(res.aggregate, one.aggregate, check_exact=True)
