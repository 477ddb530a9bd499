"""Nothing silently wrong, nothing that hangs: limits up front, Ctrl-C, environment errors as
user errors, and the bad inputs a hostile user tries (each exit 2 naming the option)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import swarmscout
from swarmscout import limits
from swarmscout.cli import main
from swarmscout.errors import EnvironmentProblem, RequestTooLarge, ScenarioError, environment_error

CLI = [sys.executable, "-m", "swarmscout.cli"]


def cli(capsys, *args: str) -> tuple[int, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, err


# -- user errors named, exit 2 ------------------------------------------------------------------

USER_ERRORS = [
    (("run", "--runs", "100000000000000000000", "-q"), "runs"),
    (("run", "--runs", "1000000000", "-q"), "runs"),  # 400 GB of records: refused, not an abort
    (("run", "--set", "time_step=1e-9", "-q"), "increments"),
    (("run", "--set", "drones=1000000", "-q"), "drones"),
    (("run", "--threads", "100000", "-q", "--runs", "2"), "threads"),
    (("run", "--set", "target_start=uniform", "--td", "3000", "-q", "--runs", "2"), "mission_time"),
    # a small area: the default sensing range covers it, and the message names the field set
    (("run", "--set", "area_side=1", "-q", "--runs", "2"), "area_side"),
    (("run", "--set", "area_side=0.4", "-q", "--runs", "2"), "area_side"),
    (("animate", "--fps", "0"), "--fps"),
    (("animate", "--dpi", "0"), "--dpi"),
    (("animate", "--trail", "nan"), "--trail"),
    (("animate", "--set", "mission_time=1e9", "-o", "{tmp}/m.gif"), "frames"),
    (("plot", "coverage", "-o", "{tmp}/missing/x.png"), "does not exist"),
    (("plot", "coverage", "--runs", "1000000", "-o", "{tmp}/x.png"), "--runs"),
    (("plot", "missed", "--td", "-5", "--records", "{tmp}/r.parquet", "-o", "{tmp}/x.png"), "--td"),
    (("bench", "--planners", "bogus"), "--planners"),
    (("reproduce", "--figure", ""), "--figure"),
    (("run", "{tmp}"), "is a folder"),
    (("sweep", "{tmp}/sw.toml", "--workers", "-3", "-q"), "--workers"),
    (("sweep", "{tmp}/sw.toml", "--backend", "dask", "--scheduler", "notaurl", "-q"), "notaurl"),
    (("sweep", "{tmp}/sw.toml", "--task-runs", "1000000000", "--runs", "1000000000", "-q"), "--task-runs"),
    (("sweep", "{tmp}/sw.toml", "--runs", "1000000000000", "-q"), "runs"),
    # booleans and text are not read as numbers (pydantic would make `true` one drone)
    (("run", "--set", "drones=true", "-q", "--runs", "2"), "drones: `True` is not allowed: true is a boolean"),
    (("run", "--set", "speed=false", "-q", "--runs", "2"), "speed"),
    (("run", "--set", 'mission_time="100"', "-q", "--runs", "2"), "'100' is text, not a number"),
    (("run", "--set", "drone_speeds=[5, true]", "--set", "drones=2", "-q", "--runs", "2"), "drone_speeds.1"),
    (("run", "--set", "altitude=true", "-q", "--runs", "2"), "altitude"),
    # a target that leaves the area in one increment (1e308 m/s made its position NaN)
    (("run", "--set", "target_speed=1e308", "-q", "--runs", "2"), "target_speed"),
]


@pytest.fixture
def sweep_file(tmp_path: Path) -> Path:
    f = tmp_path / "sw.toml"
    f.write_text("[sweep]\nruns = 4\ntarget_durations = [300]\n[scenario]\ndrones = [3, 4]\nmission_time = 100\n")
    return f


@pytest.mark.parametrize("args,named", USER_ERRORS, ids=[" ".join(a) for a, _ in USER_ERRORS])
def test_user_errors_exit_2_naming_the_option(capsys, tmp_path, sweep_file, args, named):
    args = tuple(a.replace("{tmp}", str(tmp_path)) for a in args)
    t0 = time.perf_counter()
    code, err = cli(capsys, *args)
    assert code == 2, err
    assert named in err, err
    assert "internal error" not in err and "Traceback" not in err
    assert time.perf_counter() - t0 < 30


def test_comm_range_underflow_blames_nothing_unset(capsys):
    # r_c = 1e-300 squares to 0: the ground footprint without altitude is the range itself
    code, err = cli(capsys, "run", "--set", "comm_range=1e-300", "--runs", "3", "-q", "--set", "mission_time=100")
    assert code == 0, err
    assert "bs_range" not in err


def test_sweep_grid_too_large_is_refused_before_it_is_built(tmp_path):
    spec = {"sweep": {"runs": 1, "target_durations": [300]},
            "scenario": {"drones": list(range(1, 1001)), "comm_range": [float(r) for r in range(100, 1100)]}}
    t0 = time.perf_counter()
    with pytest.raises(RequestTooLarge, match="1000000 points"):
        swarmscout.sweep(spec, progress=False)
    assert time.perf_counter() - t0 < 5


def test_limits_can_be_lifted(monkeypatch):
    sc = swarmscout.Scenario(drones=3, mission_time=100)
    monkeypatch.setenv("SWARMSCOUT_MAX_SECONDS", "1e-9")
    with pytest.raises(RequestTooLarge, match="SWARMSCOUT_MAX_SECONDS"):
        swarmscout.simulate(sc, 2)
    monkeypatch.setenv("SWARMSCOUT_LIMITS", "off")
    assert len(swarmscout.simulate(sc, 2)) == 2
    monkeypatch.setenv("SWARMSCOUT_LIMITS", "")
    monkeypatch.setenv("SWARMSCOUT_MAX_SECONDS", "soon")
    with pytest.raises(ScenarioError, match="SWARMSCOUT_MAX_SECONDS"):
        swarmscout.simulate(sc, 2)


def test_python_planner_with_several_targets_is_refused_not_truncated():
    class Reacting(swarmscout.planners.PythonPlanner):
        reacts_to_detection = True

        def decide(self, view):
            return view.heading

    sc = swarmscout.Scenario(drones=4, mission_time=100, targets=3)  # planner field: coverage
    with pytest.raises(ScenarioError, match="targets") as err:
        swarmscout.simulate(sc, 5, planner=Reacting())
    assert err.value.fields == ("targets", "planner")
    # a planner that does not react keeps every target's records
    df = swarmscout.simulate(sc, 5, planner=lambda view: view.heading)
    assert len(df) == 15 and sorted(set(df["target"])) == [0, 1, 2]


def test_csv_never_clobbers_a_file_it_did_not_write(capsys, tmp_path):
    mine = tmp_path / "results.json"
    mine.write_text('{"my": "data"}')
    code, err = cli(capsys, "run", "--runs", "3", "-q", "--set", "mission_time=100", "--out", str(tmp_path / "results.csv"))
    assert code == 0, err
    assert mine.read_text() == '{"my": "data"}'
    side = tmp_path / "results.csv.json"
    assert "swarmscout.version" in json.loads(side.read_text())
    side.write_text("not mine")
    code, err = cli(capsys, "run", "--runs", "3", "-q", "--set", "mission_time=100", "--out", str(tmp_path / "results.csv"))
    assert code == 2 and "results.csv.json" in err
    assert side.read_text() == "not mine"


def test_environment_errors_name_the_path_and_the_fix():
    err = environment_error(OSError(28, "No space left on device", "/data/x.parquet"), "cannot write `/data/x.parquet`")
    assert isinstance(err, EnvironmentProblem)
    assert "/data/x.parquet" in str(err) and "ENOSPC" in str(err) and "free some space" in str(err)
    assert "read-only" in str(environment_error(OSError(30, "Read-only file system", "/ro")))
    assert "out of memory" in str(environment_error(MemoryError()))


def test_full_file_system_is_a_user_error(capsys, tmp_path):
    # the temporary file the records go to first is /dev/full, which refuses every write with
    # ENOSPC, as a full disk does
    for name in ("full.csv", "full.parquet"):
        (tmp_path / f"{name}.tmp").symlink_to("/dev/full")
        code, err = cli(capsys, "run", "--runs", "2", "-q", "--set", "mission_time=100", "--out", str(tmp_path / name))
        assert code == 2, err
        assert "ENOSPC" in err and name in err and "internal error" not in err


def test_read_only_file_system_is_a_user_error(capsys):
    # /proc is read-only for new files whoever we are
    code, err = cli(capsys, "run", "--runs", "2", "-q", "--set", "mission_time=100", "--out", "/proc/swarmscout/r.parquet")
    assert code == 2, err
    assert "/proc" in err and "internal error" not in err


# -- Ctrl-C -------------------------------------------------------------------------------------


def _interrupt(args: list[str], wait: float, tmp_path: Path) -> tuple[int, float, str]:
    proc = subprocess.Popen([*CLI, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    time.sleep(wait)
    assert proc.poll() is None, proc.communicate()
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    return proc.returncode, time.perf_counter() - t0, err


@pytest.mark.slow
def test_ctrl_c_stops_a_long_batch_within_seconds(tmp_path):
    code, took, err = _interrupt(["run", "--runs", "1000000", "-q"], 4.0, tmp_path)
    assert code == 130, err
    assert took < 3, took
    assert "interrupted" in err and "Traceback" not in err


@pytest.mark.slow
def test_ctrl_c_stops_inside_one_long_run(tmp_path):
    # one run of 25 million increments, each with a decision (nothing coasts), the target
    # appearing near the end: a minute or more of one run
    args = ["run", "--runs", "1", "-q", "--set", "time_step=0.0001", "--set", "decision_period=0.0001",
            "--set", "target_start=fixed", "--set", "target_start_time=2400"]
    code, took, err = _interrupt(args, 4.0, tmp_path)
    assert code == 130, err
    assert took < 3, took


@pytest.mark.slow
@pytest.mark.parametrize("threads", ["1", "2"])
def test_ctrl_c_stops_a_batched_python_planner_run(tmp_path, threads):
    args = ["run", "--runs", "1000000", "-q", "--threads", threads,
            "--set", "planner=python:swarmscout.testing.planners:BatchCoverage"]
    code, took, err = _interrupt(args, 6.0, tmp_path)
    assert code == 130, err
    # the stop itself takes well under a second (tests/test_batch_planners.py, from another
    # thread); the rest is the exit of a Python process with pandas loaded
    assert took < 3, took
    assert "interrupted" in err and "Traceback" not in err


@pytest.mark.slow
def test_ctrl_c_stops_a_run_of_the_planner_template(tmp_path):
    code, took, err = _interrupt(["run", "--runs", "5000000", "-q", "--set", "planner=wander"], 6.0, tmp_path)
    assert code == 130, err
    assert took < 3, took
    assert "interrupted" in err and "Traceback" not in err


@pytest.mark.slow
@pytest.mark.parametrize("workers", ["1", "2"])
def test_ctrl_c_keeps_the_finished_tasks_of_a_sweep(tmp_path, workers):
    f = tmp_path / "big.toml"
    f.write_text("[sweep]\nruns = 100000\ntask_runs = 200\ntarget_durations = [300]\n[scenario]\ndrones = [6, 26]\n")
    out = tmp_path / "out"
    code, took, err = _interrupt(["sweep", str(f), "--out", str(out), "--workers", workers], 5.0, tmp_path)
    assert code == 130, err
    assert took < 3, took
    kept = sorted((out / "tasks").glob("p*.parquet"))
    assert kept, err
    assert f"{len(kept)} of 1000 tasks are finished and kept" in err, err
    # the kept tasks are whole and verified on resume (a sweep of the finished part only)
    from swarmscout.sweeps.spec import load_sweep
    from swarmscout.sweeps.store import ResultsFolder

    folder = ResultsFolder(out, load_sweep(f))
    assert sum(len(v) for v in folder.finished().values()) == len(kept)


# -- memory under a limit -------------------------------------------------------------------------


def test_under_a_memory_limit_a_large_request_is_refused_not_aborted(tmp_path):
    # ulimit -v 3 GB: 20 million runs (8 GB of records) must be refused with exit 2
    limit = 3 * 2**30
    code = textwrap.dedent(
        """
        import sys
        from swarmscout.cli import main
        sys.exit(main(["run", "--runs", "20000000", "-q", "--set", "mission_time=10"]))
        """
    )

    # the child caps itself before importing anything: a preexec_fn would make this process fork,
    # which libraries loaded by earlier tests (JAX's threads) warn about
    cap = f"import resource; resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))\n"

    env = {k: v for k, v in os.environ.items() if not k.startswith("SWARMSCOUT_")}
    env["SWARMSCOUT_THREADS"] = "1"
    proc = subprocess.run([sys.executable, "-c", cap + code], capture_output=True, text=True, env=env,
                          timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "in memory" in proc.stderr and "available" in proc.stderr
    # and asked directly for 10^10 runs in one call, the engine refuses the allocation itself
    direct = textwrap.dedent(
        """
        import sys
        from swarmscout import Scenario, engine
        from swarmscout.errors import EngineError
        try:
            engine.simulate(engine.engine_config(Scenario(mission_time=10)), 0, 0, 10**10, 1, None)
        except EngineError as err:
            print(err, file=sys.stderr)
            sys.exit(2)
        """
    )
    proc = subprocess.run([sys.executable, "-c", cap + direct], capture_output=True, text=True, env=env,
                          timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "more than this machine can allocate" in proc.stderr, proc.stderr


def test_a_protocol_mission_is_sized_by_every_drones_tables(monkeypatch, capsys):
    # on the protocol network each drone holds a table of every other: memory and work grow as
    # drones squared, and a request is refused by them before anything is allocated
    monkeypatch.setenv("SWARMSCOUT_MAX_MEMORY", str(8 * 2**30))
    big = dict(drones=20000, mission_time=100)
    assert limits.batch(swarmscout.Scenario(**big), 2).memory < 2**30
    with pytest.raises(RequestTooLarge, match="protocol network"):
        limits.batch(swarmscout.Scenario(**big, network="protocol"), 2)
    t0 = time.perf_counter()
    code, err = cli(capsys, "run", "--set", "network=protocol", "--set", "drones=20000", "--runs", "2", "-q")
    assert code == 2 and "in memory" in err and "Traceback" not in err, err
    assert time.perf_counter() - t0 < 5
    # the tables of 2000 drones (one run of 20 s holds 567 MB; 51 MB on the ideal network)
    tables = limits.protocol_bytes(swarmscout.Scenario(drones=2000, mission_time=20, network="protocol"))
    assert 0.4e9 < tables < 0.6e9
    # and the work: every decision reads the deciding drone's entry of every other drone
    monkeypatch.setenv("SWARMSCOUT_MAX_SECONDS", "1")
    point = dict(drones=500, mission_time=2500)
    limits.batch(swarmscout.Scenario(**point), 10)
    with pytest.raises(RequestTooLarge, match="SWARMSCOUT_MAX_SECONDS"):
        limits.batch(swarmscout.Scenario(**point, network="protocol"), 10)
    # and every message sent: a hello every 0.01 s instead of 2 s is 200 times the hellos
    chatty = swarmscout.Scenario(network="protocol", hello_interval=0.01, tc_interval=0.01)
    assert limits.drone_work(chatty) > 10 * limits.drone_work(swarmscout.Scenario(network="protocol"))


def test_recording_is_sized_before_it_runs():
    sc = swarmscout.Scenario(drones=1000, mission_time=2500, time_step=0.001, decision_period=2)
    t0 = time.perf_counter()
    with pytest.raises(RequestTooLarge, match="frames"):
        swarmscout.record(sc)
    assert time.perf_counter() - t0 < 2
    assert np.isfinite(swarmscout.limits.available_memory())


def test_a_python_planner_that_fails_mid_run_stops_the_run_at_once():
    # 25 million decisions in one run: finishing it without Python after the error would take
    # a minute or more; the failure stops it within a fraction of a second
    calls = []

    def decide(view):
        calls.append(view.t)
        if len(calls) == 5:
            raise RuntimeError("planner bug")
        return view.heading

    sc = swarmscout.Scenario(planner="python", time_step=1e-4, decision_period=1e-4, target_start="fixed",
                             target_start_time=2400)
    t0 = time.perf_counter()
    with pytest.raises(RuntimeError, match="planner bug"):
        swarmscout.simulate(sc, 1, planner=decide)
    assert time.perf_counter() - t0 < 5
    assert len(calls) == 5


def test_per_drone_lists_in_a_sweep():
    spec = {"sweep": {"runs": 3, "target_durations": [50.0]},
            "scenario": {"drones": 3, "mission_time": 50.0, "drone_speeds": [[1.0, 2.0, 3.0], [5.0, 5.0, 5.0]],
                         "drone_comm_ranges": [800.0, 900.0, 1000.0]}}
    res = swarmscout.sweep(spec, progress=False)
    assert len(res.sweep.points) == 2 and res.sweep.varied == ["drone_speeds"]
    assert res.sweep.points[0].scenario.drone_comm_ranges == [800.0, 900.0, 1000.0]
    assert [list(v) for v in res.records.groupby("point")["drone_speeds"].first()] == [[1.0, 2.0, 3.0], [5.0, 5.0, 5.0]]
    # the same as the scenario run alone
    alone = swarmscout.simulate(res.sweep.points[1].scenario, 3)
    assert alone["t_notify"].equals(res.records[res.records["point"] == 1]["t_notify"].reset_index(drop=True))


def test_target_durations_beyond_the_mission_with_a_uniform_start(tmp_path):
    sc = swarmscout.Scenario(drones=3, mission_time=50, target_start="uniform")
    with pytest.raises(ScenarioError, match="mission_time"):
        swarmscout.record(sc, target_duration=100)
    with pytest.raises(ScenarioError, match="mission_time"):
        swarmscout.simulate(sc, 2, target_durations=[10, 100])
    spec = {"sweep": {"runs": 2, "target_durations": [10.0, 100.0]},
            "scenario": {"drones": [3, 4], "mission_time": 50.0, "target_start": "uniform"}}
    with pytest.raises(ScenarioError, match="point 0"):
        swarmscout.sweep(spec, out=tmp_path / "out", progress=False)
    assert not (tmp_path / "out").exists()  # refused before the folder is made


def test_numpy_integers_are_whole_numbers():
    sc = swarmscout.Scenario(drones=3, mission_time=50)
    assert len(swarmscout.simulate(sc, np.int64(2), threads=np.int64(1))) == 2
