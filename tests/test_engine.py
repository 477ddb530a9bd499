"""The engine through the Python API: geometry kernels, invariants, determinism."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmscout import Scenario, engine, record, simulate
from swarmscout.engine import RECORD_COLUMNS

PLANNERS = ["coverage", "connectivity", "static"]


# --- geometry -------------------------------------------------------------------------


@given(
    ax=st.floats(-100, 100),
    ay=st.floats(-100, 100),
    dx=st.floats(-80, 80),
    dy=st.floats(-80, 80),
    r=st.floats(1, 30),
)
def test_first_hit_is_on_the_circle_and_first(ax, ay, dx, dy, r):
    s = engine.first_hit((ax, ay), (dx, dy), (0.0, 0.0), r, 0.0)
    ts = np.linspace(0, 1, 4001)
    d = np.hypot(ax + ts * dx, ay + ts * dy)
    inside = np.flatnonzero(d <= r)
    if s is None:
        assert inside.size == 0
        return
    assert 0.0 <= s <= 1.0
    assert math.hypot(ax + s * dx, ay + s * dy) <= r * (1 + 1e-9)
    if inside.size:
        assert s <= ts[inside[0]] + 1e-12
    if math.hypot(ax, ay) > r:  # entered from outside: on the circle
        assert math.hypot(ax + s * dx, ay + s * dy) == pytest.approx(r, rel=1e-9)


def test_contact_time_known_values():
    assert engine.contact_time((0.0, 0.0), (1.0, 0.0), 10.0) == pytest.approx(10.0)
    assert engine.contact_time((5.0, 0.0), (-1.0, 0.0), 10.0) == pytest.approx(15.0)
    # perpendicular: |(6, t)| = 10 at t = 8
    assert engine.contact_time((6.0, 0.0), (0.0, 1.0), 10.0) == pytest.approx(8.0)
    assert math.isinf(engine.contact_time((3.0, 4.0), (0.0, 0.0), 10.0))


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 120),
    rc=st.floats(100, 2500),
    rbs_factor=st.floats(0.5, 2.0),
    seed=st.integers(0, 2**32 - 1),
)
def test_hops_match_networkx(n, rc, rbs_factor, seed):
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, 4000, size=(n, 2))
    bs = (2000.0, 2000.0)
    rbs = rc * rbs_factor
    got = engine.hops_to_bs(list(xy[:, 0]), list(xy[:, 1]), bs, rc, rbs)
    g = nx.Graph()
    g.add_nodes_from(range(-1, n))
    d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    for i in range(n):
        if math.hypot(xy[i, 0] - bs[0], xy[i, 1] - bs[1]) <= rbs:
            g.add_edge(-1, i)
        for j in range(i + 1, n):
            if d[i, j] <= rc:
                g.add_edge(i, j)
    lengths = nx.single_source_shortest_path_length(g, -1)
    expected = [lengths.get(i, -1) for i in range(n)]
    assert got == expected


# --- records and invariants ----------------------------------------------------------------


@pytest.mark.parametrize("planner", PLANNERS)
def test_records_have_the_documented_columns(planner, small):
    df = simulate(small.model_copy(update={"planner": planner}), runs=20, seed=3)
    assert list(df.columns) == RECORD_COLUMNS
    assert df["run"].tolist() == list(range(20))
    assert df["detector"].dtype == "Int64" and df["hops"].dtype == "Int64"
    det = df["t_detect"].notna()
    assert (df.loc[~det, "detector"].isna()).all()
    assert (df.loc[det, "detector"].between(0, small.drones - 1)).all()
    notified = df["t_notify"].notna()
    assert (df.loc[notified, "t_notify"] >= df.loc[notified, "t_detect"]).all()
    assert not (notified & ~det).any()
    assert (df.loc[df["immediate"], "t_notify"] == df.loc[df["immediate"], "t_detect"]).all()
    assert (df.loc[notified, "hops"] >= 1).all()
    assert df["target_x"].between(0, small.area_side).all()


@pytest.mark.parametrize("planner", ["coverage", "connectivity"])
@pytest.mark.parametrize("speed_model", ["fixed", "uniform"])
def test_drones_stay_inside_and_keep_their_speed(planner, speed_model):
    sc = Scenario(planner=planner, drones=12, mission_time=900.0, speed_model=speed_model, comm_range=500)
    for run in range(3):
        rec = record(sc, seed=11, run=run)
        p = rec.positions
        assert p.min() >= 0.0 and p.max() <= sc.area_side
        steps = np.hypot(*np.moveaxis(np.diff(p, axis=0), -1, 0))  # (F-1, N)
        dt = np.diff(rec.times)
        assert np.allclose(dt, sc.time_step)
        speeds = steps / dt[:, None]
        # every drone flies at one constant speed: fixed V, or its own draw in [0, V]
        assert np.allclose(speeds, speeds[0][None, :], atol=1e-7)
        if speed_model == "fixed":
            assert np.allclose(speeds, sc.speed)
        else:
            assert (speeds[0] <= sc.speed + 1e-9).all()


def test_recording_is_the_same_run_as_simulate():
    sc = Scenario(planner="connectivity", drones=8, mission_time=1500.0)
    df = simulate(sc, runs=6, seed=5)
    for run in range(6):
        rec = record(sc, seed=5, run=run)
        row = df.iloc[run]
        assert rec.target == pytest.approx((row.target_x, row.target_y))
        if np.isnan(row.t_detect):
            assert np.isnan(rec.t_detect)
        else:
            assert rec.t_detect == pytest.approx(row.t_detect)
            assert rec.detector == row.detector
            # the detector is within the sensing range of the target at the detection time
            f = np.searchsorted(rec.times, rec.t_detect)
            d = np.hypot(*(rec.positions[f, rec.detector] - np.asarray(rec.target)))
            assert d <= sc.sensing_range + sc.speed * sc.time_step + 1e-9


def test_time_grid_cut_at_mission_end():
    sc = Scenario(drones=2, mission_time=10.05, time_step=0.1, decision_period=2.0)
    rec = record(sc, seed=0, run=0)
    # frame 0 at t = 0, then 101 increments, the last one cut to 0.05 s
    assert len(rec.times) == 102
    assert rec.times[-1] == pytest.approx(10.05)
    assert rec.times[-1] - rec.times[-2] == pytest.approx(0.05)
    assert len(record(sc, seed=0, run=0, until_end=False).times) <= 102


def test_record_takes_its_former_keyword_full_mission():
    sc = Scenario(drones=6, mission_time=600.0, comm_range=6000.0)  # run 1 notifies at t = 25 s
    short = record(sc, seed=1, run=1, until_end=False)
    with pytest.warns(DeprecationWarning, match="until_end"):
        old = record(sc, seed=1, run=1, full_mission=False)
    assert np.array_equal(old.times, short.times) and np.array_equal(old.positions, short.positions)
    assert len(short.times) < len(record(sc, seed=1, run=1).times)


# --- determinism ---------------------------------------------------------------------


@pytest.mark.parametrize("planner", PLANNERS)
def test_bit_identical_for_threads_and_chunks(planner):
    sc = Scenario(planner=planner, drones=10, mission_time=800.0, info="component")
    a = simulate(sc, runs=48, seed=9, threads=1)
    b = simulate(sc, runs=48, seed=9, threads=2)
    c = simulate(sc, runs=48, seed=9, threads=2, chunk_runs=7)
    d = pd.concat(
        [simulate(sc, runs=20, seed=9, first_run=0), simulate(sc, runs=28, seed=9, first_run=20)], ignore_index=True
    )
    for other in (b, c, d):
        pd.testing.assert_frame_equal(a, other, check_exact=True)


def test_seed_changes_results_and_targets_are_shared_across_planners():
    a = simulate(Scenario(planner="coverage", drones=6, mission_time=300), runs=30, seed=1)
    b = simulate(Scenario(planner="coverage", drones=6, mission_time=300), runs=30, seed=2)
    c = simulate(Scenario(planner="connectivity", drones=6, mission_time=300), runs=30, seed=1)
    assert not np.array_equal(a["target_x"], b["target_x"])
    # common random numbers: the same target for every planner with the same seed
    assert np.array_equal(a["target_x"], c["target_x"])


def test_notify_runs_stop_early_but_match_longer_mission():
    # a run stops once notified; a longer mission must not change what happened before
    short = simulate(Scenario(drones=6, mission_time=600), runs=40, seed=4)
    long = simulate(Scenario(drones=6, mission_time=2500), runs=40, seed=4)
    done = short["t_notify"].notna()
    pd.testing.assert_frame_equal(short[done], long[done], check_exact=True)


def test_a_rust_panic_becomes_a_python_exception():
    with pytest.raises(RuntimeError, match="internal engine error"):
        engine._core()._panic_for_tests()
    # the interpreter is still usable afterwards
    assert len(simulate(Scenario(drones=2, mission_time=50), runs=2, seed=0)) == 2


def test_engine_errors_are_swarmscout_errors():
    from swarmscout.errors import ScenarioError, SwarmscoutError
    from swarmscout.simulation import _call

    bad = Scenario(drones=3).model_copy(update={"planner": "nope"})  # bypasses validation on purpose
    with pytest.raises(ScenarioError, match="unknown planner") as err:
        _call(bad, 0, 0, 1, 1, None)
    assert isinstance(err.value, SwarmscoutError) and err.value.field == "planner" and err.value.value == "nope"
