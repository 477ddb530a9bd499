"""The BonnMotion export read back as BonnMotion reads a scenario NAME: ``NAME.params`` (one
``key=value`` a line, nothing else) and ``NAME.movements.gz`` (gzipped, one line per node of
``t x y`` or, with ``J=3D``, ``t x y z`` groups, and never two positions at one time), checked
against the recording: the same nodes, area, duration and positions."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pytest

from swarmscout.cli import main
from swarmscout.ns3.mobility import bonnmotion_name, bonnmotion_params, events, events_path, waypoints
from swarmscout.recording import record

#: joins (jumps from the parking place to the BS) and leaves (jumps back), border reflections
ROSTER = dict(drones=5, mission_time=700.0, drone_join_times=[0.0, 0.0, 100.0, 230.0, 0.0], battery_time=400.0,
              boundary_rule="reflect", area_side=2000.0)


def read_params(path: Path) -> dict[str, str]:
    """BonnMotion's reader: every line is KEY=VALUE (a blank or comment line would stop it)."""
    out = {}
    for line in path.read_text().split("\n")[:-1]:
        key, sep, value = line.partition("=")
        assert sep and key and value and "=" not in value, f"not a key=value line: {line!r}"
        out[key] = value
    return out


def read_movements(path: Path, dims: int) -> list[np.ndarray]:
    """Per node, its waypoints as rows of (t, x, y[, z]); BonnMotion refuses a second position
    at the same time, so times must increase strictly."""
    nodes = []
    for line in gzip.decompress(path.read_bytes()).decode().splitlines():
        if line.startswith("#"):
            continue
        wp = np.array(line.split(), float).reshape(-1, 1 + dims)
        assert np.all(np.diff(wp[:, 0]) > 0), "two waypoints at one time"
        nodes.append(wp)
    return nodes


@pytest.mark.parametrize("altitude", [0.0, 100.0], ids=["2d", "3d"])
def test_export_reads_back_as_the_recorded_run(tmp_path: Path, capsys, altitude: float) -> None:
    out = tmp_path / "mission.movements.gz"
    sets = [f"drones={ROSTER['drones']}", f"mission_time={ROSTER['mission_time']}",
            f"drone_join_times={json.dumps(ROSTER['drone_join_times'])}", f"battery_time={ROSTER['battery_time']}",
            f"boundary_rule={ROSTER['boundary_rule']}", f"area_side={ROSTER['area_side']}", f"altitude={altitude}"]
    code = main(["export", *[a for s in sets for a in ("--set", s)], "--seed", "2", "--run", "1",
                 "--format", "bonnmotion", "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mission.events.json", "mission.movements.gz", "mission.params"]
    assert "params: " in err and "mission.params" in err and "mission.events.json" in err
    rec = record(dict(ROSTER, altitude=altitude), seed=2, run=1)
    ev = json.loads((tmp_path / "mission.events.json").read_text())
    assert ev == json.loads(json.dumps(events(rec)))

    params = read_params(tmp_path / "mission.params")
    dims = 3 if altitude else 2
    assert params["model"] == "swarmscout" and float(params["ignore"]) == 0.0
    assert int(params["randomSeed"]) == 2
    assert float(params["x"]) == float(params["y"]) == rec.area_side  # the area
    assert float(params["duration"]) == ev["mission_end"] == rec.times[-1]  # the duration
    assert params["J"] == f"{dims}D" and ("z" in params) == bool(altitude)
    if altitude:
        assert float(params["z"]) == altitude

    nodes = read_movements(out, dims)
    assert int(params["nn"]) == len(nodes) == rec.n_drones + 1 == ev["nodes"]  # the nodes: drones, then the BS
    jumps = 0
    for i, wp in enumerate(nodes):
        assert wp[0, 0] == 0.0 and wp[-1, 0] == float(params["duration"])
        if i < rec.n_drones:  # the positions: the drone's own at every recorded frame
            at = np.stack([np.interp(rec.times, wp[:, 0], wp[:, c]) for c in (1, 2)], 1)
            np.testing.assert_allclose(at, rec.positions[:, i], rtol=0, atol=1e-6)
            jumps += int((np.hypot(*np.diff(wp[:, 1:3], axis=0).T) > 100 * np.diff(wp[:, 0])).sum())
        else:
            assert np.all(wp[:, 1:3] == rec.bs)
        if altitude:
            assert np.all(wp[:, 3] == (altitude if i < rec.n_drones else 0.0))  # drones fly, the BS is on the ground
    assert jumps >= 4  # the joins and leaves were exercised (each a one-ulp step)


def test_names_and_seed() -> None:
    assert bonnmotion_name("out/m.movements.gz") == Path("out/m")
    assert bonnmotion_name("m.movements") == Path("m")
    assert bonnmotion_name("m.bonnmotion") == Path("m.bonnmotion")
    assert events_path("out/m.movements.gz", "bonnmotion") == Path("out/m.events.json")
    assert events_path("m.bonnmotion", "bonnmotion") == Path("m.bonnmotion.events.json")
    assert events_path("m.movements.gz", "ns2") == Path("m.movements.gz.events.json")  # other formats: the file's name
    wp = waypoints(record(dict(drones=2, mission_time=50.0), seed=0, run=0))
    lines = bonnmotion_params(wp, seed=2**64 - 1)
    assert "randomSeed=-1" in lines  # the same 64 bits as a Java long
    assert "randomSeed=9223372036854775807" in bonnmotion_params(wp, seed=2**63 - 1)
    assert all(line.count("=") == 1 for line in lines)
