"""Every bundled scenario loads and runs; every planner the engine knows is runnable."""

from __future__ import annotations

from pathlib import Path

import pytest

from swarmscout import engine, load_scenario, simulate
from swarmscout.scenario import PLANNERS, Scenario

SCENARIOS = sorted(p for p in (Path(__file__).parent.parent / "scenarios").glob("*.toml") if not p.name.startswith("sweep"))


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_bundled_scenario_runs(path):
    sc = load_scenario(path)
    df = simulate(sc.model_copy(update={"mission_time": 300.0}), runs=5, seed=0)
    # several targets give one row per (run, target)
    assert len(df) == 5 * sc.targets


def test_engine_and_python_know_the_same_planners():
    assert sorted(engine.planners()) == sorted(PLANNERS)


@pytest.mark.parametrize("planner", PLANNERS)
def test_every_planner_smoke_runs(planner):
    df = simulate(Scenario(planner=planner, drones=4, mission_time=200.0), runs=4, seed=1)
    assert len(df) == 4
