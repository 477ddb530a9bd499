"""The scenario is declared once, in the engine: the Python `Scenario`, the field reference, the
readings study and the engine's own checks all read that declaration, and a check gives the
same error, naming the same field, whichever way it is reached."""

from __future__ import annotations

from pathlib import Path

import pytest

import swarmscout
from swarmscout import engine
from swarmscout.cli import main
from swarmscout.errors import ScenarioError
from swarmscout.scenario import Scenario, fields_markdown

ROOT = Path(__file__).resolve().parents[1]


def test_every_engine_field_is_a_scenario_field_with_the_engine_default():
    schema = engine.schema()
    assert [f["name"] for f in schema] == [n for n in Scenario.model_fields if n != "altitude"]
    for f in schema:
        default = Scenario.model_fields[f["name"]].default
        assert default == (None if f["name"] == "bs_range" else f["default"]), f["name"]
        assert f["source"] in ("paper", "chosen", "realism", "planner") and f["doc"], f["name"]
        if f["kind"] == "choice":
            assert f["default"] in f["choices"], f["name"]
    # the JSON schema that editors of scenario files read carries the engine's bounds and units
    props = Scenario.model_json_schema()["properties"]
    assert props["drones"]["minimum"] == 1 and props["drones"]["maximum"] == 1_000_000
    assert props["speed"]["exclusiveMinimum"] == 0 and props["speed"]["unit"] == "m/s"


def test_the_field_reference_page_is_current():
    page = ROOT / "docs" / "fields.md"
    assert page.read_text() == fields_markdown(), "docs/fields.md is stale: swarmscout fields --markdown > docs/fields.md"


def test_the_readings_factors_take_their_levels_from_the_schema():
    from swarmscout.paper.readings import FACTORS

    schema = {f["name"]: f for f in engine.schema()}
    for factor in FACTORS:
        f = schema.get(factor.name)
        if f is not None and f["kind"] == "choice":
            assert set(factor.levels) == set(f["choices"]) and factor.levels[0] == f["default"], factor.name


#: Checks that the engine and Python once did differently: (fields, the field named first).
DISAGREED = [
    ({"drone_speeds": [0.0, 1.0, 1.0], "drones": 3}, "drone_speeds"),
    ({"time_step": 3000.0, "decision_period": 3000.0, "mission_time": 100.0}, "time_step"),
    ({"area_side": 300.0}, "sensing_range"),
    ({"drones": 1_000_001}, "drones"),
    ({"targets": 10_001}, "targets"),
    ({"target_start": "fixed", "target_start_time": 2500.0}, "target_start_time"),
]


def _config(fields: dict) -> dict:
    base = Scenario(drones=3, mission_time=100.0).to_engine()
    return engine.grouped({**base, **fields})


@pytest.mark.parametrize("fields,named", DISAGREED, ids=[n for _, n in DISAGREED])
def test_a_check_names_the_same_field_through_every_entry_point(fields, named):
    messages = []
    # the Python Scenario
    with pytest.raises(ScenarioError) as err:
        swarmscout.make_scenario({"drones": 3, "mission_time": 100.0, **fields})
    assert err.value.field == named
    messages.append(err.value.message)
    # the engine directly: simulate, a mission, a recording, an environment
    cfg = _config(fields)
    calls = [
        lambda: engine.simulate(cfg, 0, 0, 1, 1, None),
        lambda: engine.EngineMission(cfg, 0, 0, 0, None, False),
        lambda: engine.record(cfg, 0, 0, None, True),
        lambda: engine.vec_missions(cfg, 2, 2, (1.0, 0.0, 0.0), True, 1, None),
    ]
    for call in calls:
        with pytest.raises(ScenarioError) as err:
            call()
        assert err.value.field == named and named in err.value.fields
        assert err.value.allowed and err.value.message.startswith(named)
        messages.append(err.value.message)
    # the user-facing entry points, given the fields as a dict
    from swarmscout.env import parallel_env, vector_env

    given = {"drones": 3, "mission_time": 100.0, **fields}
    for call in (
        lambda: swarmscout.simulate(given, runs=1),
        lambda: swarmscout.Mission(given),
        lambda: swarmscout.record(given),
        lambda: vector_env(2, **given),
        lambda: parallel_env(**given),
    ):
        with pytest.raises(ScenarioError) as err:
            call()
        assert err.value.field == named
        messages.append(err.value.message)
    # the engine's message is the one every entry point shows
    assert all(m.endswith(messages[1]) for m in messages), messages


@pytest.mark.parametrize("fields,named", DISAGREED, ids=[n for _, n in DISAGREED])
def test_the_cli_exits_2_naming_the_field(capsys, fields, named):
    sets = [f"{k}={v}".replace("'", '"').replace("True", "true") for k, v in {"mission_time": 100.0, **fields}.items()]
    args = ["run", "-q", "--runs", "1"] + [a for s in sets for a in ("--set", s)]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert named in err and "Traceback" not in err and "internal error" not in err


def test_a_uniform_start_needs_a_duration_within_the_mission_everywhere():
    sc = Scenario(drones=3, mission_time=100.0, target_start="uniform")
    for call in (
        lambda td: swarmscout.simulate(sc, runs=1, target_durations=None if td is None else [td]),
        lambda td: swarmscout.Mission(sc, target_duration=td),
        lambda td: swarmscout.record(sc, target_duration=td),
    ):
        for td in (None, 1e9):
            with pytest.raises(ScenarioError) as err:
                call(td)
            assert err.value.field == "target_duration", err.value
        call(50.0)  # within the mission: accepted


def test_a_mistyped_field_reaching_the_engine_is_named():
    cfg = _config({})
    cfg["team"]["drones"] = "many"
    with pytest.raises(ScenarioError) as err:
        engine.simulate(cfg, 0, 0, 1, 1, None)
    assert err.value.field == "drones" and "from 1 to 1000000" in err.value.message
    cfg = _config({})
    cfg["team"]["dronez"] = 3
    with pytest.raises(ScenarioError, match="dronez"):
        engine.simulate(cfg, 0, 0, 1, 1, None)


def test_the_altitude_rule_stays_python_and_names_the_altitude():
    with pytest.raises(ScenarioError) as err:
        swarmscout.make_scenario({"altitude": 600.0})
    assert err.value.field == "altitude"
    with pytest.raises(ScenarioError) as err:
        swarmscout.make_scenario({"altitude": -1.0})
    assert err.value.field == "altitude"
    sc = Scenario(altitude=300.0)
    assert sc.to_engine()["sensing_range"] == pytest.approx(400.0)
    assert sc.to_engine(ground=False)["sensing_range"] == 500.0
