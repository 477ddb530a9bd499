"""swarmscout.Mission: however a mission is stepped or steered, its record is simulate's."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import swarmscout
from swarmscout import EngineError, Mission, Scenario, ScenarioError, simulate
from swarmscout.engine import RECORD_COLUMNS, hops_to_bs

SEED = 7
RUNS = 4

SCENARIOS = {
    "coverage": Scenario(planner="coverage", drones=12, mission_time=900),
    "connectivity": Scenario(planner="connectivity", drones=12, mission_time=900),
    "realism": Scenario(
        planner="connectivity",
        drones=10,
        mission_time=700,
        speed_model="uniform_per_decision",
        info="component",
        radio="probabilistic",
        detection_model="probabilistic",
        detection_p0=0.7,
        false_alarm_rate=1e-4,
        drone_join_times=[20.0 * i for i in range(10)],
        battery_time=400.0,
    ),
}


def same(a: pd.DataFrame, b: pd.DataFrame) -> bool:
    """Bit-identical records (NaN equals NaN), compared through their exact text."""
    fmt = {"index": False, "float_format": "%.17g"}
    return a.reset_index(drop=True).to_csv(**fmt) == b.reset_index(drop=True).to_csv(**fmt)


@pytest.fixture(scope="module", params=sorted(SCENARIOS))
def case(request: pytest.FixtureRequest) -> tuple[Scenario, pd.DataFrame]:
    sc = SCENARIOS[request.param]
    return sc, simulate(sc, runs=RUNS, seed=SEED)


def test_mission_is_exported_and_callable() -> None:
    assert swarmscout.Mission is Mission
    assert callable(swarmscout.Mission)


def test_run_to_the_end_gives_simulates_record(case: tuple[Scenario, pd.DataFrame]) -> None:
    sc, expected = case
    for run in range(RUNS):
        m = Mission(sc, seed=SEED, run=run)
        m.run()
        assert m.done
        got = m.record()
        assert list(got.columns) == RECORD_COLUMNS
        assert same(got, expected.iloc[[run]]), run


def test_by_decision_and_by_increment_give_the_same_record(case: tuple[Scenario, pd.DataFrame]) -> None:
    sc, expected = case
    for run in range(2):
        by_decision = Mission(sc, seed=SEED, run=run)
        while not by_decision.done:
            by_decision.step()
        by_increment = Mission(sc, seed=SEED, run=run)
        while not by_increment.done:
            by_increment.step(increments=1)
        assert same(by_decision.record(), expected.iloc[[run]])
        assert same(by_increment.record(), expected.iloc[[run]])


def test_playing_back_the_planners_headings_gives_its_record(case: tuple[Scenario, pd.DataFrame]) -> None:
    sc, expected = case
    for run in range(RUNS):
        m = Mission(sc, seed=SEED, run=run)
        while not m.done:
            m.set_headings(m.planned_headings())
            m.step()
        assert same(m.record(), expected.iloc[[run]]), run


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(steps=st.lists(st.one_of(st.none(), st.integers(0, 45)), min_size=1, max_size=30), run=st.integers(0, RUNS - 1))
def test_any_mix_of_steps_gives_the_same_record(steps: list[int | None], run: int) -> None:
    sc = SCENARIOS["connectivity"]
    m = Mission(sc, seed=SEED, run=run)
    for k in steps:
        m.step() if k is None else m.step(increments=k)
    m.run()
    assert same(m.record(), simulate(sc, runs=1, seed=SEED, first_run=run))


def test_observe_describes_the_swarm_now() -> None:
    sc = Scenario(planner="coverage", drones=5, mission_time=300)
    m = Mission(sc, seed=1)
    o = m.observe()
    assert o.time == 0.0 and m.at_decision
    assert o.positions.shape == (5, 2) and np.all(o.positions == sc.area_side / 2)  # launch above the BS
    assert o.headings.shape == o.speeds.shape == o.knows.shape == o.hops.shape == (5,)
    assert o.knows.dtype == bool and not o.knows.any() and o.active.all()
    assert np.all(o.speeds == sc.speed) and np.all(o.hops == 1)
    m.step(increments=7)
    o = m.observe()
    assert o.time == pytest.approx(0.7) and not m.at_decision
    # every drone flew straight from the BS for 0.7 s at its launch heading
    d = np.hypot(*(o.positions - sc.area_side / 2).T)
    np.testing.assert_allclose(d, sc.speed * 0.7, rtol=1e-12)
    bs = (sc.area_side / 2, sc.area_side / 2)
    ref = hops_to_bs(list(o.positions[:, 0]), list(o.positions[:, 1]), bs, sc.comm_range, sc.comm_range)
    assert list(o.hops) == ref
    # the links are the pairs within r_c (same test as the engine: squared distances), and
    # every drone with a route has a neighbour one hop closer (or is 1 hop from the BS)
    i, j = np.triu_indices(5, k=1)
    d = o.positions[i] - o.positions[j]
    within = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] <= sc.comm_range**2
    assert o.links.tolist() == np.stack([i[within], j[within]], axis=1).tolist()


def test_observed_links_carry_the_routes() -> None:
    sc = Scenario(planner="connectivity", drones=30, mission_time=600, comm_range=600)
    m = Mission(sc, seed=4, until_end=True)
    for _ in range(40):
        m.step(increments=17)
        o = m.observe()
        neighbours: dict[int, set[int]] = {k: set() for k in range(sc.drones)}
        for a, b in o.links:
            neighbours[int(a)].add(int(b))
            neighbours[int(b)].add(int(a))
        for k in range(sc.drones):
            if o.hops[k] > 1:
                assert any(o.hops[v] == o.hops[k] - 1 for v in neighbours[k])


def test_outside_headings_steer_the_due_drones() -> None:
    sc = Scenario(planner="connectivity", drones=3, mission_time=100)
    m = Mission(sc, seed=2)
    assert m.due().all()
    m.set_headings([0.0, np.pi / 2, np.pi])
    m.step()
    o = m.observe()
    c = sc.area_side / 2
    step = sc.speed * sc.decision_period
    np.testing.assert_allclose(o.positions, [[c + step, c], [c, c + step], [c - step, c]], atol=1e-9)
    np.testing.assert_allclose(o.headings, [0.0, np.pi / 2, np.pi])


def test_until_end_goes_on_after_notification_with_the_same_record() -> None:
    sc = Scenario(planner="coverage", drones=26, mission_time=600)
    m = Mission(sc, seed=3, until_end=True)
    m.run()
    assert m.time == pytest.approx(600.0)
    early = Mission(sc, seed=3)
    early.run()
    assert early.record()["t_notify"].notna().all() and early.time < 600
    assert same(m.record(), early.record())


def test_bad_requests_say_what_is_wrong() -> None:
    with pytest.raises(ScenarioError, match="python"):
        Mission(Scenario(planner="python"))
    with pytest.raises(ScenarioError, match="target: `2`"):
        Mission(Scenario(), target=2)
    with pytest.raises(ScenarioError, match="target_duration"):
        Mission(Scenario(target_start="uniform"))
    with pytest.raises(ScenarioError, match="seed"):
        Mission(Scenario(), seed=-1)
    m = Mission(Scenario(drones=4, mission_time=50), until_end=True)
    with pytest.raises(EngineError, match="3 values for 4 drones"):
        m.set_headings([0.0, 0.0, 0.0])
    with pytest.raises(EngineError, match="finite"):
        m.set_headings([0.0, float("nan"), 0.0, 0.0])
    with pytest.raises(ScenarioError, match="headings"):
        m.set_headings(["north"] * 4)
    with pytest.raises(ScenarioError, match="increments"):
        m.step(increments=-1)
    m.step(increments=3)
    with pytest.raises(EngineError, match="between two decisions"):
        m.planned_headings()
    m.run()
    with pytest.raises(EngineError, match="over"):
        m.set_headings([0.0] * 4)
    assert "done" in repr(m)
