"""Every bundled scenario loads and runs; every planner the engine knows is runnable."""

from __future__ import annotations

from pathlib import Path

import pytest

from swarmscout import engine, load_scenario, simulate
from swarmscout.errors import ScenarioError
from swarmscout.scenario import PLANNERS, Scenario, make_scenario

SCENARIOS = sorted(p for p in (Path(__file__).parent.parent / "scenarios").glob("*.toml") if not p.name.startswith("sweep"))


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_bundled_scenario_runs(path):
    sc = load_scenario(path)
    df = simulate(sc.model_copy(update={"mission_time": 300.0}), runs=5, seed=0)
    # several targets give one row per (run, target)
    assert len(df) == 5 * sc.targets


def test_the_planner_field_describes_every_planner_the_engine_knows():
    # the list comes from the engine; the description (what `swarmscout fields` prints) is
    # written by hand and must keep up
    assert list(PLANNERS) == engine.planners()
    description = Scenario.model_fields["planner"].description
    for name in PLANNERS:
        assert f"`{name}`" in description, name


@pytest.mark.parametrize("planner", PLANNERS)
def test_every_planner_smoke_runs(planner):
    df = simulate(Scenario(planner=planner, drones=4, mission_time=200.0), runs=4, seed=1)
    assert len(df) == 4


def test_the_defaults_and_groups_are_the_engines() -> None:
    """Scenario's defaults are read from the engine, and each engine field sits in the engine's
    group: the default scenario is exactly the engine's default configuration."""
    assert Scenario().to_engine() == engine.defaults()
    grouped = engine.engine_config(Scenario())
    assert set(grouped) == {"planner", *set(engine.groups().values())}
    assert engine._core().default_config() == grouped


@pytest.mark.parametrize("field, value", [("drones", True), ("drones", "4"), ("speed", "5"), ("mission_time", False),
                                          ("bs_range", True), ("drone_speeds", [5.0, "5"]), ("altitude", "1")])
def test_booleans_and_text_are_not_numbers(field, value):
    kw = {"drones": 2} if field == "drone_speeds" else {}
    with pytest.raises(ScenarioError) as e:
        make_scenario(kw, **{field: value})
    assert field in e.value.fields[0] and "not a number" in str(e.value)


def test_numbers_of_any_python_or_numpy_type_are_numbers():
    import numpy as np

    a = Scenario(drones=np.int64(5), speed=np.float32(4.0), comm_range=800, mission_time=np.float64(900))
    b = Scenario(drones=5, speed=4.0, comm_range=800.0, mission_time=900.0)
    assert a == b and a.drones == 5 and isinstance(a.drones, int)
