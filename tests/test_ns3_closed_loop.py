"""ns-3 in closed loop: the pipe protocol (motion, tables, UDP delivery), the views the planners
are given, determinism, the sweep machinery, and the ways a run can end badly (a crashed or
foreign ns-3 process, Ctrl-C, a killed driver) without leaving a process behind."""

from __future__ import annotations

import math
import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from swarmscout.cli import main
from swarmscout.ns3.build import replay_binary
from swarmscout.ns3.closed_loop import (
    BS_HOP,
    NO_ROUTE,
    ClosedLoopEngine,
    ClosedLoopOptions,
    Ns3Pipe,
    Ns3PipeError,
    closed_loop,
    closed_loop_run,
)

#: 6 drones over a small area: the target is found within the mission in most runs, over
#: routes of one to three hops
SMALL = dict(drones=6, area_side=1500.0, comm_range=500.0, sensing_range=300.0, mission_time=300.0)
TD = 250.0
#: the same over a larger area with shorter sensing: few detections, routes of several hops
WIDE = {**SMALL, "area_side": 2500.0, "sensing_range": 200.0}
#: planners that decide from the views (the engine's protocol network, its views from ns-3)
PROTOCOL = {**WIDE, "network": "protocol"}


def _pipe(tmp_path: Path, routing: str) -> Ns3Pipe:
    return Ns3Pipe(replay_binary(), ["--nodes=3", f"--routing={routing}", "--rc=1000", "--rbs=1000"],
                   tmp_path / f"{routing}.log")


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists and is not a zombie."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _descendants(pid: int) -> list[int]:
    """The processes below ``pid`` (from /proc)."""
    parents: dict[int, list[int]] = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            parents.setdefault(ppid, []).append(int(d.name))
    out, todo = [], [pid]
    while todo:
        for c in parents.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def _replays(pid: int) -> list[int]:
    """The ns-3 replay processes below ``pid``."""
    out = []
    for c in _descendants(pid):
        try:
            if "swarmscout-replay" in Path(f"/proc/{c}/cmdline").read_bytes().decode(errors="replace"):
                out.append(c)
        except OSError:
            pass
    return out


@pytest.mark.parametrize("routing", ["olsr", "aodv"])
def test_pipe_moves_nodes_reads_tables_and_delivers_a_udp_packet(tmp_path, routing):
    """Drone 1 reaches the BS (node 2) only through drone 0: its table says so, its packet
    arrives after two hops, and once it flies away its route is gone."""
    with _pipe(tmp_path, routing) as p:
        assert p.nodes == 3
        p.send("move 0 0 500 500 0 0", "move 0 1 1300 500 0 0", "move 0 2 0 500 0 0")
        assert p.ask("run 20")["delivered"] is False
        p.send("send 20 1")
        got = p.ask("run 22")
        assert got["delivered"] and got["from"] == 1 and got["hops"] == 2 and got["seq"] == 0
        assert 20 < got["time"] < 21 and got["sent"] == got["received"] == 1
        nodes = p.ask("tables")["nodes"]
        assert [2, 0, 2] in nodes[1]["routes"] and 0 in nodes[1]["neighbors"] and 2 not in nodes[1]["neighbors"]
        assert sorted(nodes[0]["neighbors"]) == [1, 2]
        heard = dict((int(j), t) for j, t in nodes[1]["heard"])
        assert 0 in heard and 0 < heard[0] <= 22
        p.send("move 22 1 9000 500 0 0")
        p.ask("run 60")
        nodes = p.ask("tables")["nodes"]
        assert nodes[1]["routes"] == [] and nodes[1]["neighbors"] == []
        assert all(r[0] != 1 for r in nodes[2]["routes"])
    assert p.proc.returncode == 0


def test_bad_commands_end_the_process_with_its_reason(tmp_path):
    with _pipe(tmp_path, "olsr") as p:
        p.ask("run 5")
        with pytest.raises(Ns3PipeError) as err:
            p.ask("move 1 0 0 0 0 0")  # in the past
    assert "exited (2)" in str(err.value) and "a time before 5" in str(err.value)
    assert str(tmp_path / "olsr.log") in str(err.value)


def test_the_views_are_ns3s_tables():
    """At every decision each drone's route in its view is the BS entry of its routing table in
    ns-3, and what it heard is the neighbours and topology originators ns-3 holds, at the state
    the drone had when ns-3 delivered its message; the tables lag the true links."""
    trace: list[dict] = []
    row = closed_loop_run(PROTOCOL, seed=1, run=0, td=TD, trace=trace)
    assert row["decisions"] == len(trace) > 100 and row["ns3_views"]
    n = SMALL["drones"]
    multi_hop = lagging = 0
    for step in trace:
        tables, views = step["tables"]["nodes"], step["views"]
        assert step["tables"]["t"] == pytest.approx(step["time"], abs=1e-9)
        for i in range(n):
            bs_routes = [r for r in tables[i]["routes"] if r[0] == n]
            if bs_routes:
                _, nxt, hops = bs_routes[0]
                assert views["next_hop"][i] == (BS_HOP if nxt == n else nxt) and views["hops"][i] == hops
                multi_hop += hops > 1
            else:
                assert views["next_hop"][i] == NO_ROUTE and views["hops"][i] == -1
            heard = [e for e in tables[i]["heard"] if e[0] < n]
            assert [h["id"] for h in views["heard"][i]] == [j for j, _ in heard]
            for h, (_, t) in zip(views["heard"][i], heard):
                assert h["t"] == t <= step["time"]
            if step["time"] > 20:  # OLSR has converged once: a route ns-3 lacks or holds too long
                lagging += (views["hops"][i] > 0) != (step["true_hops"][i] > 0)
        # the Mission holds what it was given
        given = step["mission_views"]
        assert given["next_hop"] == views["next_hop"] and given["hops"] == views["hops"]
        for table, heard in zip(given["neighbours"], views["heard"]):
            assert [row[0] for row in table] == [h["id"] for h in heard]
            assert [row[1:3] for row in table] == [[h["x"], h["y"]] for h in heard]
    assert multi_hop > 0 and lagging > 0


@pytest.mark.parametrize("network", ["ideal", "protocol"])
def test_a_notification_is_a_udp_packet_from_a_knowing_drone(network):
    """The BS's reception in ns-3 is the run's notification; with the protocol network it is
    handed back to the Mission, whose record then holds it."""
    for run in range(5):
        row = closed_loop_run({**SMALL, "network": network}, seed=1, run=run, td=TD)
        if row["notified"] and row["t_detect"] > 0:
            break
    assert row["notified"] and row["packets_sent"] >= 1 and row["packets_received"] >= 1 and row["hops"] >= 1
    assert row["t_notify"] > row["t_detect"] and row["delay"] == pytest.approx(row["t_notify"] - row["t_detect"])
    assert 0 <= row["sender"] < SMALL["drones"]
    if network == "protocol":
        assert row["ns3_views"] and row["engine_t_notify"] == pytest.approx(row["t_notify"])


def _rows(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=["wall_s"], errors="ignore").reset_index(drop=True)


def test_closed_loop_is_deterministic_and_independent_of_jobs():
    a = closed_loop(SMALL, 2, seed=4, td=TD, jobs=1)
    b = closed_loop(SMALL, 2, seed=4, td=TD, jobs=2)
    pd.testing.assert_frame_equal(_rows(a), _rows(b))
    assert list(a["run"]) == [0, 1] and a["notified"].any()
    c = closed_loop(SMALL, 1, seed=4, td=TD, first_run=1, opts=ClosedLoopOptions(rng_run=2))
    # another RngRun: ns-3's draws change, the missions' do not
    assert c["t_detect"].iloc[0] == a["t_detect"].iloc[1] or math.isnan(c["t_detect"].iloc[0])


def test_sweep_runs_closed_loop_tasks_and_resumes(tmp_path):
    from swarmscout.sweeps import sweep

    spec = {"sweep": {"name": "loop", "runs": 2, "seed": 4, "target_durations": [TD]},
            "scenario": {**SMALL, "planner": ["coverage"]}}
    engine = ClosedLoopEngine(td=TD)
    assert pickle.loads(pickle.dumps(engine)) == engine  # sent as is to a process backend's workers
    res = sweep(spec, out=tmp_path / "s", task_runs=1, engine=engine, progress=False)
    assert res.tasks_run == 2 and len(list((tmp_path / "s" / "tasks").glob("p*.parquet"))) == 2
    direct = closed_loop(SMALL, 2, seed=4, td=TD, timing=False)
    cols = [c for c in direct.columns if c in res.records]
    assert {"run", "t_detect", "t_notify", "hops", "packets_sent", "planner"} <= set(cols)
    pd.testing.assert_frame_equal(res.records[cols].reset_index(drop=True), direct[cols], check_dtype=False)
    again = sweep(spec, out=tmp_path / "s", task_runs=1, engine=engine, progress=False)
    assert again.tasks_run == 0 and again.tasks_skipped == 2
    assert {"p_detect", "p_notify"} <= set(res.aggregate.columns)


def test_a_killed_ns3_ends_the_run_naming_its_log(tmp_path):
    pids = []

    def kill(pipe):
        pids.append(pipe.pid)
        os.kill(pipe.pid, signal.SIGKILL)

    with pytest.raises(Ns3PipeError) as err:
        closed_loop_run(SMALL, 1, 0, TD, log_dir=tmp_path, started=kill)
    msg = str(err.value)
    assert "killed by signal 9" in msg and str(tmp_path / "ns3-run-0.log") in msg
    assert (tmp_path / "ns3-run-0.log").is_file() and not _alive(pids[0])


@pytest.mark.parametrize("script, words", [
    ("echo hello; sleep 30", ["answered `hello`, which is not JSON"]),
    ('echo \'{"protocol": "other", "version": 1}\'; sleep 30', ["not swarmscout-replay-pipe version 1"]),
    ("echo broken >&2; exit 3", ["exited (3)", "broken"]),
])
def test_a_process_out_of_protocol_is_refused_and_stopped(tmp_path, script, words):
    exe = tmp_path / "fake"
    exe.write_text(f"#!/bin/sh\n{script}\n")
    exe.chmod(0o755)
    before = set(_descendants(os.getpid()))  # earlier tests may keep helpers of their own alive
    t = time.monotonic()
    with pytest.raises(Ns3PipeError) as err:
        closed_loop_run(SMALL, 1, 0, TD, binary=exe, log_dir=tmp_path)
    for w in words:
        assert w in str(err.value)
    assert str(tmp_path / "ns3-run-0.log") in str(err.value)
    assert time.monotonic() - t < 20 and _replays(os.getpid()) == []
    assert set(_descendants(os.getpid())) - before == set()


def _cli(tmp_path: Path, *extra: str) -> subprocess.Popen:
    args = [sys.executable, "-m", "swarmscout.cli", "ns3", "--closed-loop", "--set", "drones=6", "--set", "mission_time=2500",
            "--runs", "4", "--jobs", "2", "--out", str(tmp_path / "out"), "--quiet", *extra]
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_replays(proc: subprocess.Popen) -> list[int]:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        found = _replays(proc.pid)
        if found:
            time.sleep(0.5)  # into the mission
            return _replays(proc.pid) or found
        time.sleep(0.05)
    raise AssertionError(f"no ns-3 process started: {proc.communicate()}")


def test_ctrl_c_stops_the_ns3_children(tmp_path):
    proc = _cli(tmp_path)
    children = _wait_for_replays(proc)
    proc.send_signal(signal.SIGINT)  # to the driver alone: it must stop its children itself
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0 and "Traceback" not in err
    deadline = time.monotonic() + 10
    while any(_alive(c) for c in children) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(c) for c in children)
    assert not (tmp_path / "out" / "runs.parquet").exists()


def test_a_killed_driver_takes_its_ns3_children_with_it(tmp_path):
    proc = _cli(tmp_path)
    children = _wait_for_replays(proc)
    proc.kill()
    proc.communicate()
    deadline = time.monotonic() + 10
    while any(_alive(c) for c in children) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(c) for c in children)


def test_cli_closed_loop_writes_its_table(tmp_path, capsys):
    code = main(["ns3", "--closed-loop", *sum((["--set", f"{k}={v}"] for k, v in SMALL.items()), []), "--runs", "2",
                 "--td", str(TD), "--routing", "aodv", "--out", str(tmp_path), "--quiet"])
    out, err = capsys.readouterr()
    assert code == 0, err
    df = pd.read_parquet(tmp_path / "runs.parquet")
    assert list(df["run"]) == [0, 1] and set(df["routing"]) == {"aodv"}
    assert "closed loop with ns-3: 2 runs" in out and "p_notify" in out


@pytest.mark.parametrize("args, words", [
    (["--routing", "dsdv"], ["--routing", "dsdv", "olsr, aodv"]),
    (["--channel", "friis"], ["--channel", "friis", "disc, log-distance"]),
    (["--interval", "0"], ["--interval", "0"]),
    (["--pcap", "x"], ["--pcap", "not an option of --closed-loop"]),
    (["--window", "route"], ["--window", "not an option of --closed-loop"]),
    (["--set", "radio=probabilistic"], ["radio", "not modelled by the ns-3 replay"]),
])
def test_bad_closed_loop_requests_exit_2_and_leave_nothing(tmp_path, capsys, args, words):
    code = main(["ns3", "--closed-loop", *args, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2, err
    for w in words:
        assert w in err
    assert "Traceback" not in err and list(tmp_path.iterdir()) == []


def test_views_of_a_run_start_empty():
    """At t = 0 no protocol message has been heard: every drone's view is empty."""
    trace: list[dict] = []
    closed_loop_run(SMALL, 1, 0, 1.0, trace=trace)
    first = trace[0]["views"]
    assert first["heard"] == [[]] * 6 and first["next_hop"] == [NO_ROUTE] * 6
    assert np.all(np.array(first["hops"]) == -1)
