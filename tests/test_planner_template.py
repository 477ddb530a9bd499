"""The planner crate template (templates/rust-planner): a planner compiled outside swarmscout,
with its own Python extension, registered under the name `wander` through the entry point group
`swarmscout.planners` (scripts/ensure-planner-template builds and installs it; `make test` runs
it first). It is the built-in `random_direction` planner written again outside the engine, so
its records must equal that planner's, bit for bit, in scenarios, sweeps and the CLI."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from typer.testing import CliRunner

from swarmscout import Scenario, simulate
from swarmscout.cli import app
from swarmscout.planners import PlannerError, is_engine_planner, planner_named
from swarmscout.scenario import registered_planners
from swarmscout.sweeps import sweep


def test_the_template_registers_its_planner_by_name():
    assert "wander" in registered_planners()
    p = planner_named("wander")
    assert is_engine_planner(p) and p.reacts_to_detection is False


@pytest.mark.parametrize("p", [0.0, 0.3])
def test_a_scenario_naming_it_runs_it_at_engine_speed_like_the_built_in(p):
    extra = {"drones": 8, "mission_time": 900.0, "random_turn_probability": p}
    got = simulate(Scenario(planner="wander", **extra), runs=60, seed=3, threads=2)
    want = simulate(Scenario(planner="random_direction", **extra), runs=60, seed=3, threads=2)
    pd.testing.assert_frame_equal(got, want, check_exact=True)


def test_a_small_sweep_of_it_equals_the_same_planner_compiled_in(tmp_path):
    def spec(planner: str) -> dict:
        return {"sweep": {"name": planner, "runs": 40, "seed": 5, "target_durations": [300.0, 900.0]},
                "scenario": {"planner": planner, "drones": 6, "mission_time": 900.0,
                             "random_turn_probability": [0.1, 0.5]}}

    got = sweep(spec("wander"), out=tmp_path / "wander", task_runs=15, progress=False)
    want = sweep(spec("random_direction"), progress=False)
    cols = [c for c in want.records.columns if c != "planner"]
    pd.testing.assert_frame_equal(got.records[cols], want.records[cols], check_exact=True)


def test_the_cli_runs_it_by_name():
    res = CliRunner().invoke(app, ["run", "--set", "planner=wander", "--set", "drones=6", "--runs", "30",
                                   "--td", "600", "--json"])
    assert res.exit_code == 0, res.output
    want = CliRunner().invoke(app, ["run", "--set", "planner=random_direction", "--set", "drones=6", "--runs", "30",
                                    "--td", "600", "--json"])
    strip = lambda out: {k: v for k, v in json.loads(out).items() if k not in ("scenario", "planner")}  # noqa: E731
    assert strip(res.stdout) == strip(want.stdout)


def test_an_unknown_name_is_an_error_naming_it():
    with pytest.raises(Exception, match="planner"):
        Scenario(planner="no_such_planner")
    with pytest.raises(PlannerError, match="`python:no_such_module:X` cannot be loaded"):
        simulate(Scenario(planner="python:no_such_module:X", drones=3), runs=1)


def test_interrupt_from_another_thread_stops_its_runs_within_a_second(interrupt_after):
    sc = Scenario(planner="wander", drones=26)
    took = interrupt_after(lambda: simulate(sc, runs=5_000_000, seed=1, threads=2))
    assert took < 1.0, took
