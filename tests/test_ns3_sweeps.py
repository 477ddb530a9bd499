"""Closed-loop ns-3 runs through the sweep backends: a worker (a Dask worker process, a SLURM
job's worker, a Ray worker) runs its own ns-3 processes, the rows are the local backend's, the
processes are gone afterwards and a resumed sweep reuses the finished task files.

Each sweep is small: 6 drones, 2 runs of a 300 s mission (a few seconds of ns-3 each), one run
per task. The ns-3 processes a worker starts are found in /proc by a tag in their environment,
which the workers inherit (the SLURM jobs export it in their set-up), so other processes of the
machine running the same program are not counted.
"""

from __future__ import annotations

import os
import sys
import threading
import time
import uuid
from pathlib import Path
from typing import Any

import pandas as pd
import pytest

from swarmscout import sweep
from swarmscout.ns3.build import replay_binary
from swarmscout.ns3.closed_loop import ClosedLoopEngine

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the SLURM cluster's fixture and options
from test_slurm import OPTIONS, slurm_cluster  # noqa: E402, F401

#: 6 drones over a small area (as in test_ns3_closed_loop): detections and notifications in most runs
SMALL = dict(drones=6, area_side=1500.0, comm_range=500.0, sensing_range=300.0, mission_time=300.0)
TD = 250.0
SPEC = {"sweep": {"name": "loop", "runs": 2, "seed": 4, "target_durations": [TD]},
        "scenario": {**SMALL, "planner": ["coverage"]}}
ENGINE = ClosedLoopEngine(td=TD)
TAG = "SWARMSCOUT_NS3_SWEEP_TEST"


class Ns3Watch:
    """The ns-3 replay processes carrying ``TAG=tag`` in their environment, watched from a thread
    while the block runs: every one seen, pid -> (its program, its ancestors' (pid, name))."""

    def __init__(self, tag: str) -> None:
        self.tag = f"{TAG}={tag}".encode()
        self.seen: dict[int, tuple[str, list[tuple[int, str]]]] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._watch, daemon=True)

    def tagged(self) -> dict[int, str]:
        """The live tagged replay processes: pid -> program."""
        out = {}
        for d in Path("/proc").iterdir():
            if not d.name.isdigit():
                continue
            try:
                cmd = (d / "cmdline").read_bytes().split(b"\0")
                if b"swarmscout-replay" in cmd[0] and self.tag in (d / "environ").read_bytes().split(b"\0"):
                    if (d / "stat").read_text().rsplit(")", 1)[1].split()[0] != "Z":
                        out[int(d.name)] = cmd[0].decode()
            except OSError:
                continue
        return out

    @staticmethod
    def _ancestors(pid: int) -> list[tuple[int, str]]:
        chain = []
        while pid > 1:
            try:
                stat = Path(f"/proc/{pid}/stat").read_text()
            except OSError:
                break
            pid = int(stat.rsplit(")", 1)[1].split()[1])
            if pid > 1:
                try:
                    chain.append((pid, Path(f"/proc/{pid}/comm").read_text().strip()))
                except OSError:
                    break
        return chain

    def _watch(self) -> None:
        while not self._stop.is_set():
            for pid, exe in self.tagged().items():
                if pid not in self.seen:
                    self.seen[pid] = (exe, self._ancestors(pid))
            time.sleep(0.02)

    def __enter__(self) -> "Ns3Watch":
        self._thread.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self._stop.set()
        self._thread.join()

    def gone(self, timeout: float = 20.0) -> bool:
        """Whether every tagged ns-3 process has ended (waiting up to ``timeout`` s)."""
        deadline = time.monotonic() + timeout
        while self.tagged() and time.monotonic() < deadline:
            time.sleep(0.1)
        return not self.tagged()

    def programs(self) -> set[str]:
        return {exe for exe, _ in self.seen.values()}


@pytest.fixture(scope="module")
def reference() -> pd.DataFrame:
    """The local backend's records (and aggregate) of the small closed-loop sweep."""
    res = sweep(SPEC, task_runs=1, engine=ENGINE, progress=False)
    assert res.records["decisions"].min() > 100 and res.records["packets_sent"].sum() > 0
    return res


@pytest.fixture
def tag(monkeypatch: pytest.MonkeyPatch) -> str:
    value = uuid.uuid4().hex
    monkeypatch.setenv(TAG, value)
    return value


def _same_rows(res: Any, reference: Any) -> None:
    pd.testing.assert_frame_equal(res.records, reference.records, check_exact=True)
    pd.testing.assert_frame_equal(res.aggregate, reference.aggregate, check_exact=True)


def _resumes(tmp_path: Path, backend: Any, reference: Any, **kw: Any) -> None:
    """A sweep into a folder, one task file removed, the same sweep again: only that task runs."""
    out = tmp_path / "out"
    first = sweep(SPEC, out=out, task_runs=1, engine=ENGINE, progress=False, backend=backend, **kw)
    assert first.tasks_run == 2
    _same_rows(first, reference)
    files = sorted((out / "tasks").glob("p*.parquet"))
    assert len(files) == 2
    kept = files[0].stat().st_mtime_ns
    files[1].unlink()
    again = sweep(SPEC, out=out, task_runs=1, engine=ENGINE, progress=False, backend=backend, **kw)
    assert (again.tasks_run, again.tasks_skipped) == (1, 1)
    assert files[0].stat().st_mtime_ns == kept  # reused, not rewritten
    _same_rows(again, reference)
    pd.testing.assert_frame_equal(pd.read_parquet(out / "runs.parquet"), reference.records, check_exact=True)


@pytest.mark.dask
def test_dask_workers_run_their_own_ns3_and_give_the_local_rows(tag: str, reference: Any, tmp_path: Path) -> None:
    from swarmscout.sweeps.backends.dask import DaskExecutor

    with Ns3Watch(tag) as watch:
        ex = DaskExecutor(workers=2)
        try:
            workers = set(ex.client.run(os.getpid).values())
            _resumes(tmp_path, ex, reference)
        finally:
            ex.close()
    assert len(watch.seen) == 3  # one process per run: 2, then 1 for the resumed task
    # each a child of a worker process (not of this one), running the program of the build cache
    assert all(chain[0][0] in workers for _, chain in watch.seen.values()), (workers, watch.seen)
    assert watch.programs() == {str(replay_binary())}
    assert watch.gone()


@pytest.mark.dask
def test_a_killed_dask_worker_takes_its_ns3_with_it(tag: str, reference: Any, tmp_path: Path) -> None:
    """SIGKILL the worker whose ns-3 process runs: that process ends with it, the task runs again
    on a worker, and the rows are the local backend's."""
    import signal

    from swarmscout.sweeps.backends.dask import DaskExecutor

    box: dict[str, Any] = {}
    with Ns3Watch(tag) as watch:
        ex = DaskExecutor(workers=2)
        try:
            thread = threading.Thread(target=lambda: box.update(res=sweep(
                SPEC, out=tmp_path / "out", task_runs=1, engine=ENGINE, progress=False, backend=ex)))
            thread.start()
            deadline = time.monotonic() + 120
            while not watch.seen and time.monotonic() < deadline:
                time.sleep(0.01)
            victim_ns3, (_, chain) = next(iter(watch.seen.items()))
            os.kill(chain[0][0], signal.SIGKILL)  # its worker
            thread.join(300)
        finally:
            ex.close()
    assert not thread.is_alive() and "res" in box
    _same_rows(box["res"], reference)
    assert victim_ns3 not in watch.tagged() and len(watch.seen) >= 3  # its run ran again
    assert watch.gone()


@pytest.mark.slurm
@pytest.mark.usefixtures("slurm_cluster")
def test_slurm_jobs_run_their_own_ns3_and_give_the_local_rows(tag: str, reference: Any, tmp_path: Path) -> None:
    """The worker job runs the replay program from the build cache as its environment finds it
    (HOME, or SWARMSCOUT_CACHE), the program the client built."""
    from swarmscout.sweeps.backends.slurm import SlurmExecutor

    # a worker importing swarmscout on a loaded machine may take more than the 5 s of OPTIONS
    options = {**OPTIONS, "jobs": 1, "cores": 2, "death_timeout": 60, "log_directory": str(tmp_path / "logs"),
               "setup": [*OPTIONS["setup"], f"export {TAG}={tag}"]}
    with Ns3Watch(tag) as watch, SlurmExecutor(**options) as ex:
        _resumes(tmp_path, ex, reference)
    assert len(watch.seen) == 3
    for _, chain in watch.seen.values():
        names = [name for _, name in chain]
        assert "slurmstepd" in names and os.getpid() not in [pid for pid, _ in chain], chain
    assert watch.programs() == {str(replay_binary())}
    assert watch.gone()


@pytest.mark.ray
def test_ray_workers_run_their_own_ns3_and_give_the_local_rows(tag: str, reference: Any) -> None:
    with Ns3Watch(tag) as watch:
        res = sweep(SPEC, task_runs=1, engine=ENGINE, progress=False, backend="ray", workers=2)
    _same_rows(res, reference)
    assert len(watch.seen) == 2
    assert all(os.getpid() != chain[0][0] for _, chain in watch.seen.values())
    assert watch.gone()


SWEEP_FILE = f"""
[sweep]
name = "loop"
runs = 2
seed = 4
target_durations = [{TD}]

[scenario]
planner = ["coverage"]
{chr(10).join(f"{k} = {v}" for k, v in SMALL.items())}
"""


@pytest.mark.dask
def test_cli_sweeps_in_closed_loop_on_dask_and_resumes(tmp_path: Path, reference: Any, capsys: Any) -> None:
    from swarmscout.cli import main

    path = tmp_path / "loop.toml"
    path.write_text(SWEEP_FILE)
    args = ["sweep", str(path), "--closed-loop", "--backend", "dask", "--workers", "2", "--task-runs", "1",
            "--out", str(tmp_path / "out"), "-q"]
    assert main(args) == 0, capsys.readouterr().err
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "out" / "runs.parquet"), reference.records, check_exact=True)
    assert "p_detect" in capsys.readouterr().out
    assert main([*args[:-1]]) == 0  # again, not quiet: every task is reused
    assert "0 tasks run, 2 resumed" in capsys.readouterr().err


@pytest.mark.parametrize("extra, scenario, words", [
    (["--routing", "aodv"], "", ["--routing: options of --closed-loop", "add --closed-loop"]),
    (["--closed-loop", "--wifi-standard", "80211z"], "", ["--wifi-standard", "80211z", "80211a"]),
    (["--closed-loop", "--routing", "dsdv"], "", ["--routing", "dsdv", "olsr, aodv"]),
    (["--closed-loop"], "target_durations = [100.0, 200.0]\n", ["sweep.target_durations", "one t_d"]),
    (["--closed-loop"], "false_alarm_rate = [0.0, 0.001]\n",
     ["point 1", "false_alarm_rate: `0.001` is not modelled by the ns-3 replay"]),
])
def test_bad_closed_loop_sweeps_exit_2(tmp_path: Path, capsys: Any, extra: list[str], scenario: str,
                                       words: list[str]) -> None:
    from swarmscout.cli import main

    text = SWEEP_FILE
    if scenario.startswith("target"):
        text = text.replace(f"target_durations = [{TD}]\n", scenario)
    else:
        text += scenario  # [scenario] is the file's last table
    path = tmp_path / "loop.toml"
    path.write_text(text)
    code = main(["sweep", str(path), *extra, "--out", str(tmp_path / "out"), "-q"])
    err = capsys.readouterr().err
    assert code == 2, err
    for w in words:
        assert w in err, err
    assert "Traceback" not in err and not (tmp_path / "out").exists()


def test_a_results_folder_never_mixes_engines_or_options(tmp_path: Path) -> None:
    """A folder of the engine's own runs is refused to a closed-loop sweep (before any ns-3 run),
    and the closed loop's options are part of the folder's fingerprint."""
    from swarmscout.errors import ResultsError
    from swarmscout.ns3.closed_loop import ClosedLoopOptions
    from swarmscout.sweeps import as_sweep
    from swarmscout.sweeps.runner import results_fingerprint

    sweep(SPEC, out=tmp_path / "out", task_runs=1, progress=False)
    with pytest.raises(ResultsError, match="different sweep") as err:
        sweep(SPEC, out=tmp_path / "out", task_runs=1, engine=ENGINE, progress=False)
    assert "closed loop" in str(err.value)
    sw = as_sweep(SPEC)
    prints = {results_fingerprint(sw, e) for e in (None, ENGINE, ClosedLoopEngine(ClosedLoopOptions(routing="aodv"), td=TD),
                                                   ClosedLoopEngine(td=TD + 1), ClosedLoopEngine(ClosedLoopOptions(rng_run=2), td=TD))}
    assert len(prints) == 5 and results_fingerprint(sw, None) == sw.fingerprint()
    assert results_fingerprint(sw, ClosedLoopEngine(td=TD)) == results_fingerprint(sw, ENGINE)
