"""Mobility export and the ns-3 replay: the exported trace read back by ns-3, OLSR on a static
network, an unreachable sender, repeatability, and the bad requests."""

from __future__ import annotations

import json
import math
import subprocess

import numpy as np
import pandas as pd
import pytest

from swarmscout.cli import main
from swarmscout.ns3.build import find_ns3, replay_binary
from swarmscout.ns3.mobility import Waypoints, events, waypoints, write_events, write_mobility
from swarmscout.ns3.replay import ReplayOptions, replay_recording, replay_run, replay_runs
from swarmscout.recording import record

#: a mission with joins and leaves, reflections at the border and random speeds
ROSTER = dict(drones=5, mission_time=700.0, drone_join_times=[0.0, 0.0, 100.0, 230.0, 0.0], battery_time=400.0,
              boundary_rule="reflect", speed_model="uniform_per_decision", area_side=2000.0)


def _jump_times(wp: Waypoints, node: int) -> set[float]:
    t = wp.times[node]
    return set(t[1:][np.diff(t) == 0].tolist())


@pytest.mark.parametrize("scenario", [dict(drones=6, mission_time=900.0), ROSTER], ids=["coverage", "roster"])
def test_waypoints_reproduce_every_frame(scenario):
    rec = record(scenario, seed=2, run=1)
    wp = waypoints(rec)
    assert wp.n_nodes == rec.n_drones + 1
    for i in range(rec.n_drones):
        jumps = _jump_times(wp, i)
        for k in range(rec.n_frames):
            t = rec.times[k]
            p = wp.position_before(i, t) if t in jumps else wp.position(i, t)
            assert np.abs(p - rec.positions[k, i]).max() < 1e-6, (i, t)
        # one waypoint per straight flight, far fewer than frames
        assert len(wp.times[i]) < rec.n_frames / 3
    assert np.all(wp.points[-1] == rec.bs)


def test_ns2_trace_read_back_by_ns3_gives_the_engines_positions(tmp_path):
    """Ns2MobilityHelper on the exported trace: every drone within 1 mm at 100 sampled times."""
    rec = record(ROSTER, seed=5, run=0)
    wp = waypoints(rec)
    trace = write_mobility(rec, tmp_path / "m.ns2", "ns2")
    jumps = set().union(*(_jump_times(wp, i) for i in range(rec.n_drones)))
    rng = np.random.default_rng(7)
    frames = [k for k in rng.permutation(rec.n_frames) if rec.times[k] not in jumps][:100]
    assert len(frames) == 100
    (tmp_path / "t.txt").write_text("".join(f"{float(rec.times[k])!r}\n" for k in sorted(frames)))
    out = subprocess.run([str(replay_binary()), f"--trace={trace}", f"--nodes={wp.n_nodes}",
                          f"--sample={tmp_path / 't.txt'}"], capture_output=True, text=True, check=True).stdout
    got = np.array([[float(v) for v in line.split()] for line in out.splitlines()])
    assert len(got) == 100 * wp.n_nodes
    worst = 0.0
    for t, node, x, y, _ in got:
        node = int(node)
        k = int(np.argmin(np.abs(rec.times - t)))
        want = rec.positions[k, node] if node < rec.n_drones else rec.bs
        worst = max(worst, float(np.hypot(x - want[0], y - want[1])))
    assert worst < 1e-3, worst
    # joins and leaves happened, so the trace's jumps were exercised
    assert jumps


def _static_run_with_route(min_hops: int):
    """The first run of a static network whose target is seen at t = 0 with a route of at
    least ``min_hops`` links to the base station (so the route lasts the whole mission)."""
    sc = dict(planner="static", drones=12, comm_range=900.0, mission_time=120.0, sensing_range=500.0)
    for run in range(200):
        rec = record(sc, seed=3, run=run)
        if rec.immediate and len(events(rec)["notification"]["route"]) - 1 >= min_hops:
            return sc, rec
    raise AssertionError("no static run with a multi-hop route")


def test_olsr_on_a_static_network_delivers_once_converged():
    """The route exists from t = 0, but OLSR knows it only after hellos (2 s) and topology
    control (5 s): not at once, and within two hello and two TC intervals plus one retry."""
    sc, rec = _static_run_with_route(min_hops=2)
    row = replay_recording(rec, 100.0, ReplayOptions(routing="olsr"))
    assert row["engine_immediate"] and row["engine_delay"] == 0
    assert row["ns3_delivered"]
    assert 0.5 < row["ns3_delay"] <= 2 * 2.0 + 2 * 5.0 + 2.0, row
    assert row["packets_sent"] >= 2  # the first notification found no route yet
    assert row["ns3_hops"] == row["engine_hops"]  # OLSR's shortest hop count is the disc graph's
    # AODV discovers the route on demand, within the first notification's lifetime
    aodv = replay_recording(rec, 100.0, ReplayOptions(routing="aodv"))
    assert aodv["ns3_delivered"] and aodv["ns3_delay"] < 1.0 and aodv["ns3_hops"] == row["engine_hops"]


def test_a_sender_beyond_every_range_is_never_delivered(tmp_path):
    """Drone 0 sends for 200 s from 30 km away: every packet is sent, none arrives."""
    bs = np.array([1000.0, 1000.0])
    wp = Waypoints(times=[np.array([0.0, 200.0])] * 3,
                   points=[np.array([[31000.0, 1000.0]] * 2), np.array([[1500.0, 1000.0]] * 2), np.stack([bs, bs])],
                   end=200.0, area_side=2000.0)
    trace = write_mobility(wp, tmp_path / "far.ns2", "ns2")
    (tmp_path / "s.txt").write_text("0 1.0\n1 150.0\n")
    for routing in ("olsr", "aodv", "dsdv"):
        out = json.loads(subprocess.run(
            [str(replay_binary()), f"--trace={trace}", "--nodes=3", f"--senders={tmp_path / 's.txt'}",
             f"--routing={routing}", "--rc=1000", "--rbs=1000", "--interval=2", "--stop=140"],
            capture_output=True, text=True, check=True).stdout)
        assert out == {"delivered": False, "time": None, "hops": -1, "from": -1, "sent": 70, "received": 0}, routing


def test_replay_is_repeatable_and_independent_of_jobs():
    sc = __import__("swarmscout").Scenario(planner="connectivity", drones=6, comm_range=800.0, mission_time=900.0, area_side=2000.0)
    one = replay_runs(sc, 3, 4, 800.0, ReplayOptions(routing="aodv"), jobs=1).drop(columns="wall_s")
    two = replay_runs(sc, 3, 4, 800.0, ReplayOptions(routing="aodv"), jobs=2).drop(columns="wall_s")
    pd.testing.assert_frame_equal(one, two)
    assert one["simulated"].any()
    again = replay_run(sc, 4, 1, 800.0, ReplayOptions(routing="aodv"))
    assert _nan_equal(again, one.iloc[1])


def _nan_equal(row: dict, series: pd.Series) -> bool:
    for k, v in row.items():
        if k == "wall_s":
            continue
        w = series[k]
        if isinstance(v, float) and math.isnan(v):
            if not (isinstance(w, float) and math.isnan(w)):
                return False
        elif v != w:
            return False
    return True


def test_cli_ns3_writes_a_table_with_metadata(tmp_path, capsys):
    code = main(["ns3", "--set", "drones=4", "--set", "mission_time=600", "--runs", "2", "--td", "500",
                 "--routing", "dsdv", "--out", str(tmp_path), "--quiet"])
    assert code == 0, capsys.readouterr().err
    import pyarrow.parquet as pq

    meta = pq.read_schema(tmp_path / "runs.parquet").metadata
    assert meta[b"ns3.version"] == find_ns3().version.encode() == b"3.44"
    assert json.loads(meta[b"swarmscout.scenario"])["drones"] == 4
    df = pd.read_parquet(tmp_path / "runs.parquet")
    assert list(df["run"]) == [0, 1] and set(df["routing"]) == {"dsdv"}
    for col in ("ns3_delivered", "ns3_time", "ns3_hops", "packets_sent", "packets_received",
                "engine_notified", "engine_immediate", "engine_delay"):
        assert col in df


@pytest.mark.parametrize("fmt", ["ns2", "bonnmotion", "csv"])
def test_cli_export_formats_and_events(tmp_path, capsys, fmt):
    out = tmp_path / f"m.{fmt}"
    code = main(["export", "--set", "drones=3", "--set", "mission_time=300", "--seed", "1", "--run", "2",
                 "--format", fmt, "-o", str(out)])
    assert code == 0, capsys.readouterr().err
    rec = record(dict(drones=3, mission_time=300.0), seed=1, run=2)
    wp = waypoints(rec)
    text = out.read_text()
    if fmt == "csv":
        df = pd.read_csv(out)
        assert sorted(df["node"].unique()) == [0, 1, 2, 3]
        np.testing.assert_array_equal(df[df.node == 1][["x", "y"]].to_numpy(), wp.points[1])
    elif fmt == "bonnmotion":
        lines = text.splitlines()
        assert len(lines) == 4
        np.testing.assert_array_equal(np.array(lines[0].split(), float).reshape(-1, 3)[:, 1:], wp.points[0])
    else:
        assert text.count("setdest") == sum(len(t) - 1 for t in wp.times[:3]) + 1
    ev = json.loads((tmp_path / f"m.{fmt}.events.json").read_text())
    assert ev["format"] == "swarmscout-events" and ev["nodes"] == 4 and ev["base_station"]["node"] == 3
    assert ev == json.loads(json.dumps(events(rec)))


def test_export_of_a_saved_recording(tmp_path, capsys):
    rec = record(dict(drones=3, mission_time=200.0), seed=0, run=4)
    rec.save(tmp_path / "r.npz")
    assert main(["export", "--recording", str(tmp_path / "r.npz"), "--run", "4", "-o", str(tmp_path / "a.csv"),
                 "--format", "csv"]) == 0
    write_events(rec, tmp_path / "b.json")
    assert json.loads((tmp_path / "b.json").read_text()) == json.loads((tmp_path / "a.csv.events.json").read_text())
    # a run the recording does not hold
    code = main(["export", "--recording", str(tmp_path / "r.npz"), "--run", "3", "-o", str(tmp_path / "c.csv")])
    err = capsys.readouterr().err
    assert code == 2 and "holds run 4" in err and "--run 4" in err
    assert not (tmp_path / "c.csv").exists()


@pytest.mark.parametrize("args, words", [
    (["export", "--format", "gpx"], ["--format", "gpx", "ns2, bonnmotion, csv"]),
    (["export", "--run", "-2"], ["--run", "-2"]),
    (["export", "--recording", "missing.npz"], ["missing.npz", "does not exist"]),
    (["ns3", "--routing", "batman"], ["routing", "batman", "olsr, aodv, dsdv"]),
    (["ns3", "--channel", "friis"], ["channel", "friis", "disc, log-distance"]),
    (["ns3", "--window", "route", "--channel", "log-distance"], ["window", "route", "disc channel"]),
])
def test_bad_requests_exit_2_and_leave_nothing(tmp_path, capsys, args, words):
    target = tmp_path / "out"
    extra = ["-o", str(target)] if args[0] == "export" else ["--out", str(target)]
    code = main([*args, *extra])
    err = capsys.readouterr().err
    assert code == 2, err
    for w in words:
        assert w in err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_missing_ns3_names_the_fix(monkeypatch, tmp_path, capsys):
    from importlib import metadata

    real = metadata.distribution

    def no_ns3(name):
        if name == "ns3":
            raise metadata.PackageNotFoundError(name)
        return real(name)

    monkeypatch.setattr(metadata, "distribution", no_ns3)
    code = main(["ns3", "--set", "drones=3", "--runs", "1", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "ns-3 is not installed" in err and "swarmscout[ns3]" in err
    assert not (tmp_path / "o").exists()


def test_summary_counts_detected_runs_only():
    from swarmscout.metrics import mean_interval, wilson_interval
    from swarmscout.ns3.summary import summarize

    nan = math.nan
    df = pd.DataFrame(dict(
        planner="coverage", drones=6, comm_range=500.0, routing="olsr", channel="disc", t_d=100.0,
        detected=[True, True, True, False], engine_notified=[True, True, False, False],
        engine_immediate=[True, False, False, False], engine_delay=[0.0, 30.0, nan, nan],
        ns3_delivered=[True, False, False, False], ns3_delay=[0.5, nan, nan, nan],
        packets_sent=[1, 50, 50, 0], wall_s=[0.1, 1.0, 1.0, 0.0]))
    s = summarize(df).iloc[0]
    assert (s.runs, s.detected) == (4, 3)
    assert s.p_notify_engine == pytest.approx(2 / 3) and s.p_notify_ns3 == pytest.approx(1 / 3)
    # the intervals are swarmscout.metrics' (Wilson for fractions, normal for mean delays)
    assert (s.p_notify_ns3_lo, s.p_notify_ns3_hi) == tuple(float(x) for x in wilson_interval(1, 3))
    assert (s.p_notify_engine_lo, s.p_notify_engine_hi) == tuple(float(x) for x in wilson_interval(2, 3))
    assert (s.delay_engine, s.delay_engine_lo, s.delay_engine_hi) == (15.0, 0.0, mean_interval([0.0, 30.0])[2])
    assert s.delay_engine_lo == 0.0 and mean_interval([0.0, 30.0])[1] < 0  # cut at 0: a delay is >= 0
    assert s.delay_ns3 == 0.5 and s.extra_delay_ns3 == 0.5
    assert math.isnan(s.delay_ns3_lo) and math.isnan(s.delay_ns3_hi)  # one delivery: no interval
    assert (s.engine_only, s.ns3_only) == (1, 0) and s.p_immediate_engine == pytest.approx(1 / 3)


def test_summary_intervals_reach_exactly_0_and_1():
    from swarmscout.ns3.summary import summarize

    df = pd.DataFrame(dict(
        planner="coverage", drones=6, comm_range=500.0, routing="olsr", channel="disc", t_d=100.0,
        detected=[True] * 5 + [False], engine_notified=[True] * 5 + [False], engine_immediate=False,
        engine_delay=[1.0, 2.0, 3.0, 4.0, 5.0, math.nan], ns3_delivered=False, ns3_delay=math.nan,
        packets_sent=1, wall_s=0.1))
    s = summarize(df).iloc[0]
    assert (s.p_notify_engine, s.p_notify_engine_hi) == (1.0, 1.0) and 0.5 < s.p_notify_engine_lo < 1.0
    assert (s.p_notify_ns3, s.p_notify_ns3_lo) == (0.0, 0.0) and 0.0 < s.p_notify_ns3_hi < 0.5
    assert math.isnan(s.delay_ns3) and math.isnan(s.delay_ns3_lo)
    empty = summarize(df.assign(detected=False)).iloc[0]
    assert empty.detected == 0 and all(math.isnan(empty[c]) for c in ("p_notify_engine", "p_notify_engine_lo",
                                                                       "p_notify_engine_hi", "delay_engine"))