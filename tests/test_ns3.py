"""Mobility export and the ns-3 replay: the exported trace read back by ns-3, OLSR on a static
network, an unreachable sender, repeatability, and the bad requests."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd
import pytest

from swarmscout.cli import main
from swarmscout.ns3.build import find_ns3, replay_binary
from swarmscout.ns3.mobility import Waypoints, events, waypoints, write_events, write_mobility
from swarmscout.ns3.replay import ReplayOptions, ReplayOutputs, replay_recording, replay_run, replay_runs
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

# --- outputs for network researchers' tools, each read back by its real reader -------------

#: a moving mission whose run 0 is detected, simulated and delivered (checked in the test)
MOVING = dict(planner="connectivity", drones=5, comm_range=800.0, mission_time=900.0, area_side=2000.0)


def _ascii_lines(path):
    """ns-3's ASCII trace: (event, time, node, line) per line."""
    out = []
    for line in path.read_text().splitlines():
        ev, rest = line.split(" ", 1)
        fields = rest.split()
        t = float(fields[0])
        node = int(re.search(r"/NodeList/(\d+)/", line).group(1))
        out.append((ev, t, node, line))
    return out


def test_replay_outputs_are_read_back_by_their_readers(tmp_path):
    """pcap (tcpdump -r), ASCII trace (parsed), FlowMonitor XML and NetAnim XML (xml.etree), and
    the kept inputs (run again by hand, they give the same outcome)."""
    rec = record(MOVING, seed=4, run=0)
    outs = ReplayOutputs(pcap=tmp_path / "pcap", ascii=tmp_path / "run.tr", flowmon=tmp_path / "flows.xml",
                         netanim=tmp_path / "anim.xml", keep=tmp_path / "keep")
    row = replay_recording(rec, 800.0, ReplayOptions(routing="aodv"), outputs=outs)
    assert row["simulated"] and row["ns3_delivered"], row
    # writing the outputs changes nothing in the simulation
    plain = replay_recording(rec, 800.0, ReplayOptions(routing="aodv"))
    assert {k: v for k, v in plain.items() if k != "wall_s"} == {k: v for k, v in row.items() if k != "wall_s"}
    n = rec.n_drones + 1
    bs_ip = f"10.0.0.{n}"
    sender_ip = f"10.0.0.{row['ns3_sender'] + 1}"
    t_rel = row["ns3_time"] + rec.target_start - row["sim_start"]  # delivery, from the simulated start

    # pcap: one file per node, all read by tcpdump; the BS's shows the delivered notification
    assert sorted(p.name for p in (tmp_path / "pcap").iterdir()) == sorted(f"node-{i}.pcap" for i in range(n))
    for i in range(n):
        proc = subprocess.run(["tcpdump", "-r", str(tmp_path / "pcap" / f"node-{i}.pcap"), "-nn", "-tt"],
                              capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
        assert "IEEE802_11_RADIO" in proc.stderr and proc.stdout.strip(), i
    bs = subprocess.run(["tcpdump", "-r", str(tmp_path / "pcap" / f"node-{n - 1}.pcap"), "-nn", "-tt",
                         f"udp dst port 9 and dst host {bs_ip}"], capture_output=True, text=True, check=True).stdout
    got = [float(line.split()[0]) for line in bs.splitlines()]
    assert got and f"{sender_ip}." in bs.splitlines()[0] and f"> {bs_ip}.9:" in bs.splitlines()[0]
    assert min(got) <= t_rel + 1e-3  # the delivered frame is in the capture

    # ASCII trace: every line an event of a node within the simulated interval; the BS receives
    # a notification (UDP to port 9) at the delivery instant
    lines = _ascii_lines(tmp_path / "run.tr")
    assert lines and {ev for ev, *_ in lines} <= {"t", "r"}
    assert all(0 <= t <= row["sim_stop"] - row["sim_start"] and 0 <= node < n for _, t, node, _ in lines)
    rx = [t for ev, t, node, line in lines if ev == "r" and node == n - 1
          and re.search(r"UdpHeader \(length: \d+ \d+ > 9\)", line) and f"> {bs_ip})" in line]
    assert rx and abs(min(rx) - t_rel) < 1e-3 * max(t_rel, 1.0), (rx[:3], t_rel)

    # FlowMonitor: the flows to the BS's port 9 received what the BS counted, and the first
    # packet arrived at the delivery instant
    root = ET.parse(tmp_path / "flows.xml").getroot()
    classes = {f.get("flowId"): f for f in root.find("Ipv4FlowClassifier")}
    stats = {f.get("flowId"): f for f in root.find("FlowStats")}
    to_bs = [fid for fid, c in classes.items() if c.get("destinationAddress") == bs_ip and c.get("destinationPort") == "9"]
    assert to_bs
    assert sum(int(stats[f].get("rxPackets")) for f in to_bs) == row["packets_received"] >= 1
    assert 1 <= sum(int(stats[f].get("txPackets")) for f in to_bs) <= row["packets_sent"]
    first_rx = min(float(stats[f].get("timeFirstRxPacket").strip("+ns")) * 1e-9
                   for f in to_bs if int(stats[f].get("rxPackets")))
    assert abs(first_rx - t_rel) < 1e-3 * max(t_rel, 1.0)
    assert any(classes[f].get("sourceAddress") == sender_ip for f in to_bs)

    # NetAnim: every node, and every drone's motion as position updates on the mission's path
    anim = ET.parse(tmp_path / "anim.xml").getroot()
    assert sorted(int(e.get("id")) for e in anim.iter("node")) == list(range(n))
    wp = waypoints(rec)
    moves: dict[int, list[tuple[float, float, float]]] = {}
    for e in anim.iter("nu"):
        if e.get("p") == "p":
            moves.setdefault(int(e.get("id")), []).append((float(e.get("t")), float(e.get("x")), float(e.get("y"))))
    assert set(moves) == set(range(n))
    for node, ups in moves.items():
        for t, x, y in ups:
            want = wp.position(node, row["sim_start"] + t)
            assert math.hypot(x - want[0], y - want[1]) < 0.5, (node, t)
        if node < n - 1:
            assert len({(x, y) for _, x, y in ups}) > 2, node  # the drone moves
    descr = {int(e.get("id")): e.get("descr") for e in anim.iter("nu") if e.get("p") == "d"}
    assert descr[n - 1] == "base station" and descr[0] == "drone 0"

    # the kept inputs: the replay program run on them gives the same outcome
    keep = tmp_path / "keep"
    assert sorted(p.name for p in keep.iterdir()) == ["run-0.events.json", "run-0.ns2", "run-0.senders.txt"]
    assert json.loads((keep / "run-0.events.json").read_text()) == json.loads(json.dumps(events(rec)))
    sc = rec.scenario_model()
    again = json.loads(subprocess.run(
        [str(replay_binary()), f"--trace={keep / 'run-0.ns2'}", f"--nodes={n}", f"--senders={keep / 'run-0.senders.txt'}",
         "--routing=aodv", f"--rc={sc.comm_range!r}", f"--rbs={sc.effective_bs_range!r}", f"--interval={sc.decision_period!r}",
         f"--stop={row['sim_stop'] - row['sim_start']!r}", "--seed=1", "--rngrun=1"],
        capture_output=True, text=True, check=True).stdout)
    assert again["delivered"] and abs(again["time"] - t_rel) < 1e-9
    assert (again["sent"], again["received"]) == (row["packets_sent"], row["packets_received"])


def test_cli_outputs_are_named_per_run(tmp_path, capsys):
    """With several runs each simulated run writes its own files (and only those); the table
    fits in 100 columns."""
    args = ["ns3", *sum((["--set", f"{k}={v}"] for k, v in MOVING.items()), []), "--seed", "4", "--runs", "3",
            "--first-run", "1", "--td", "430", "--routing", "aodv", "--out", str(tmp_path / "o"), "--quiet", "--jobs", "2",
            "--pcap", str(tmp_path / "pcap"), "--ascii", str(tmp_path / "run.tr"), "--flowmon", str(tmp_path / "f.xml"),
            "--keep", str(tmp_path / "keep")]
    code = main(args)
    cap = capsys.readouterr()
    assert code == 0, cap.err
    assert max(len(line) for line in cap.out.splitlines()) <= 100
    df = pd.read_parquet(tmp_path / "o" / "runs.parquet")
    sim = [int(r) for r in df.loc[df["simulated"], "run"]]
    assert sim == [2, 3]  # run 1 detects the target after t_d = 430 s: not simulated, no files
    for r in range(1, 4):
        present = r in sim
        assert (tmp_path / f"run.run-{r}.tr").is_file() == present
        assert (tmp_path / f"f.run-{r}.xml").is_file() == present
        assert (tmp_path / "keep" / f"run-{r}.ns2").is_file() == present
        assert ((tmp_path / "pcap" / f"run-{r}" / "node-5.pcap").is_file()) == present
    assert not (tmp_path / "run.tr").exists()
    # no temporary file is left behind
    assert not [p for p in tmp_path.rglob("*.tmp")]


@pytest.mark.parametrize("make, args, words", [
    (lambda d: (d / "x").mkdir(), ["--ascii", "{d}/x"], ["--ascii", "is a folder"]),
    (lambda d: (d / "x").write_text(""), ["--pcap", "{d}/x"], ["--pcap", "is a file, not a folder"]),
    (lambda d: (d / "x").write_text(""), ["--keep", "{d}/x"], ["--keep", "is a file, not a folder"]),
    (lambda d: None, ["--flowmon", "{d}/missing/f.xml"], ["--flowmon", "does not exist"]),
    (lambda d: None, ["--flowmon", "{d}/a.xml", "--netanim", "{d}/a.xml"], ["--netanim", "also the --flowmon file"]),
    (lambda d: os.mkfifo(d / "x"), ["--netanim", "{d}/x"], ["--netanim", "not a regular file"]),
    (lambda d: (d / "o").write_text(""), [], ["--out", "is a file"]),
])
def test_bad_output_paths_exit_2_and_write_nothing(tmp_path, capsys, make, args, words):
    make(tmp_path)
    before = sorted(tmp_path.rglob("*"))
    code = main(["ns3", "--set", "drones=3", "--runs", "1", "--out", str(tmp_path / "o"),
                 *[a.format(d=tmp_path) for a in args]])
    err = capsys.readouterr().err
    assert code == 2, err
    assert all(w in err for w in words), err
    assert "Traceback" not in err
    assert sorted(tmp_path.rglob("*")) == before


# --- altitude ---------------------------------------------------------------------------------


def test_ns2_trace_carries_the_altitude_and_ns3_places_the_drones_there(tmp_path, capsys):
    sc = dict(drones=3, mission_time=300.0, altitude=100.0)
    assert main(["export", *sum((["--set", f"{k}={v}"] for k, v in sc.items()), []), "-o", str(tmp_path / "m.ns2")]) == 0
    text = (tmp_path / "m.ns2").read_text()
    assert re.findall(r"\$node_\((\d)\) set Z_ (\S+)", text) == [("0", "100.0"), ("1", "100.0"), ("2", "100.0"),
                                                                 ("3", "0.0")]
    (tmp_path / "t.txt").write_text("0.5\n150.0\n299.0\n")
    out = subprocess.run([str(replay_binary()), f"--trace={tmp_path / 'm.ns2'}", "--nodes=4",
                          f"--sample={tmp_path / 't.txt'}"], capture_output=True, text=True, check=True).stdout
    z = {(float(t), int(node)): float(zz) for t, node, _, _, zz in (line.split() for line in out.splitlines())}
    assert len(z) == 12 and all(v == (0.0 if node == 3 else 100.0) for (_, node), v in z.items())
    # the engine reaches the grounded BS within the range's ground footprint
    rec = record(sc, seed=0, run=0)
    assert rec.scenario_model().to_engine()["bs_range"] == pytest.approx(math.sqrt(1000.0**2 - 100.0**2))


@pytest.mark.parametrize("channel", ["disc", "log-distance"])
def test_a_drone_reaches_the_grounded_bs_within_the_3d_range(tmp_path, channel):
    """Drones at 300 m: 900 m away on the ground is 949 m in 3-D (within r_bs = 1000 m, and
    within the footprint 954 m), 960 m away is 1005 m (beyond, though its planar distance is not)."""
    h = 300.0
    bs = np.array([1000.0, 1000.0])
    for planar, reached in ((900.0, True), (960.0, False)):
        wp = Waypoints(times=[np.array([0.0, 20.0])] * 2,
                       points=[np.array([[1000.0 + planar, 1000.0]] * 2), np.stack([bs, bs])],
                       end=20.0, area_side=2000.0, altitude=h)
        trace = write_mobility(wp, tmp_path / "m.ns2", "ns2")
        (tmp_path / "s.txt").write_text("0 1.0\n")
        out = json.loads(subprocess.run(
            [str(replay_binary()), f"--trace={trace}", "--nodes=2", f"--senders={tmp_path / 's.txt'}", "--routing=aodv",
             f"--channel={channel}", "--rc=1000", "--rbs=1000", f"--altitude={h}", "--interval=2", "--stop=15"],
            capture_output=True, text=True, check=True).stdout)
        assert out["delivered"] == reached, (planar, out)
        engine_foot = math.sqrt(1000.0**2 - h**2)
        assert (planar <= engine_foot) == reached


# --- the study: its grid from a sweep file, its table within 100 columns ------------------------


def test_default_study_sweep_is_the_documented_grid():
    from swarmscout.ns3.study import COMM_RANGES, DRONES, PLANNERS, ROUTINGS, TD, load_study_sweep

    st = load_study_sweep()
    sw = st.sweep
    assert (sw.runs, sw.seed, sw.target_durations) == (200, 1, (TD,))
    assert [(p.scenario.planner, p.scenario.drones, p.scenario.comm_range) for p in sw.points] == [
        (pl, n, rc) for pl in PLANNERS for n in DRONES for rc in COMM_RANGES]
    assert st.routings == ROUTINGS and st.options.window == "route"
    assert all(p.scenario.effective_bs_range == p.scenario.comm_range for p in sw.points)  # r_bs = r_c
    assert load_study_sweep(runs=5, seed=3).sweep.runs == 5


def _fake_summary(points):
    """A summary like the study's, one row per (point, routing), with wide numbers."""
    rows = []
    for i, params in enumerate(points):
        for routing in ("olsr", "aodv"):
            rows.append(dict(point=i, **params, routing=routing, channel="disc", t_d=2400.0, runs=2000, detected=1999,
                             p_notify_engine=0.9995, p_notify_ns3=0.123, delay_engine=1234.5, delay_ns3=np.nan))
    return pd.DataFrame(rows)


def test_study_table_fits_100_columns():
    from swarmscout.ns3.study import COMM_RANGES, DRONES, PLANNERS, table_text

    grid = [dict(planner=pl, drones=n, comm_range=rc) for pl in PLANNERS for n in DRONES for rc in COMM_RANGES]
    text = table_text(_fake_summary(grid))
    lines = text.splitlines()
    assert max(len(line) for line in lines) <= 100, text
    assert sum("connectivity" in line for line in lines) == 12 and "1999/2000" in text and "1234.5" in text
    # many varied fields do not fit: the points are numbered and listed below the table
    wide = [dict(planner=pl, drones=n, comm_range=rc, sensing_range=250.0, speed=5.0, altitude=100.0,
                 boundary_rule="reflect", speed_model="uniform_per_decision")
            for pl in PLANNERS for n in DRONES for rc in COMM_RANGES]
    varied = list(wide[0])
    text = table_text(_fake_summary(wide), varied)
    assert max(len(line) for line in text.splitlines()) <= 100, text
    assert "point 11: planner = connectivity, drones = 26, comm_range = 1000" in " ".join(text.split())


def test_study_takes_its_grid_from_a_sweep_file(tmp_path, capsys):
    sweep = tmp_path / "s.toml"
    sweep.write_text("""
[sweep]
runs = 2
seed = 4
target_durations = [800]

[scenario]
planner = "connectivity"
drones = 5
comm_range = 800
mission_time = 900
area_side = 2000
altitude = [0, 100]

[ns3]
routing = "aodv"
""")
    out = tmp_path / "study"
    code = main(["study", "ns3", str(sweep), "--out", str(out), "--jobs", "2"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    assert max(len(line) for line in cap.out.splitlines()) <= 100
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary["altitude"]) == [0.0, 100.0] and set(summary["routing"]) == {"aodv"}
    assert list(summary["runs"]) == [2, 2]
    assert {"p_notify_engine_lo", "p_notify_ns3_hi", "delay_ns3_lo", "extra_delay_ns3"} <= set(summary)
    assert len(list((out / "runs").glob("*.parquet"))) == 2
    runs = pd.read_parquet(sorted((out / "runs").glob("p1-*.parquet"))[0])
    assert set(runs["altitude"]) == {100.0} and list(runs["run"]) == [0, 1]
    # the same rows as replaying the point directly (altitude 0: run 0)
    direct = replay_run(dict(planner="connectivity", drones=5, comm_range=800.0, mission_time=900.0, area_side=2000.0),
                        4, 0, 800.0, ReplayOptions(routing="aodv"))
    first = pd.read_parquet(sorted((out / "runs").glob("p0-*.parquet"))[0]).iloc[0]
    assert _nan_equal(direct, first)
    # resumed: nothing is replayed again; another grid in the same folder is refused
    assert main(["study", "ns3", str(sweep), "--out", str(out)]) == 0
    capsys.readouterr()
    sweep.write_text(sweep.read_text().replace("altitude = [0, 100]", "altitude = [0, 50]"))
    assert main(["study", "ns3", str(sweep), "--out", str(out)]) == 2
    assert "another grid" in capsys.readouterr().err


@pytest.mark.parametrize("table, words", [
    ('[ns3]\nrouting = "batman"', ["ns3.routing", "batman", "olsr, aodv, dsdv"]),
    ('[ns3]\nrouting = ["olsr", "olsr"]', ["ns3.routing", "distinct"]),
    ("[ns3]\nhellos = 3", ["ns3.hellos", "unknown", "routing, window"]),
    ('[ns3]\nchannel = "friis"', ["ns3.channel", "friis", "disc, log-distance"]),
    ("[ns3]\nwarmup = -1", ["ns3.warmup", "-1"]),
    ('[scenario]\ndrones = "many"', ["drones", "many"]),
])
def test_bad_study_sweep_files_exit_2(tmp_path, capsys, table, words):
    sweep = tmp_path / "s.toml"
    body = "[sweep]\nruns = 1\ntarget_durations = [100]\n\n"
    sweep.write_text(body + (table if table.startswith("[scenario]") else "[scenario]\ndrones = 3\n\n" + table) + "\n")
    code = main(["study", "ns3", str(sweep), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2, err
    assert all(w in err for w in words), err
    assert "Traceback" not in err and not (tmp_path / "o").exists()
