"""The planners beyond the paper (docs/planners.md): hybrid, detect-then-deliver, random
direction, lawn-mower, and planners written in Python."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from swarmscout import Scenario, ScenarioError, engine, make_scenario, simulate
from swarmscout.metrics import mean_interval, summarize, wilson_interval
from swarmscout.planners import PlannerError, PythonPlanner, rng_for_run
from swarmscout.testing import Lawnmower, NumpyCoverage, RandomDirection

NEW = ["hybrid", "detect_then_deliver", "random_direction", "lawnmower"]
DOCS = Path(__file__).parent.parent / "docs" / "planners.md"


def same_records(a: pd.DataFrame, b: pd.DataFrame) -> bool:
    """Bit-identical records (NaN equal to NaN)."""
    return a.equals(b)


# --- hybrid ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "extra",
    [
        {},
        {"info": "component", "speed_model": "uniform"},
        {"predict_moves": "neighbors", "comm_range": 500.0, "boundary_rule": "reflect"},
    ],
    ids=["default", "component-uniform", "neighbors-500-reflect"],
)
@pytest.mark.parametrize("w, pure", [(1.0, "coverage"), (0.0, "connectivity")])
def test_hybrid_end_weights_are_the_papers_planners_bit_for_bit(w, pure, extra):
    base = Scenario(drones=8, mission_time=1500.0, **extra)
    a = simulate(base.model_copy(update={"planner": "hybrid", "hybrid_weight": w}), runs=16, seed=5, threads=1)
    b = simulate(base.model_copy(update={"planner": pure}), runs=16, seed=5, threads=1)
    assert same_records(a, b)


def test_hybrid_in_between_differs_from_both():
    base = Scenario(drones=8, mission_time=1500.0)
    h = simulate(base.model_copy(update={"planner": "hybrid", "hybrid_weight": 0.5}), runs=16, seed=5)
    for pure in ("coverage", "connectivity"):
        p = simulate(base.model_copy(update={"planner": pure}), runs=16, seed=5)
        assert not np.array_equal(h["t_detect"].to_numpy(), p["t_detect"].to_numpy(), equal_nan=True)


@pytest.mark.parametrize("field, value", [("hybrid_weight", 1.5), ("hybrid_weight", -0.1), ("random_turn_probability", 2.0)])
def test_new_fields_are_range_checked(field, value):
    with pytest.raises(ScenarioError, match=field):
        make_scenario({field: value})
    # the engine checks again
    cfg = Scenario().to_engine()
    cfg[field] = value
    with pytest.raises(ValueError, match=field):
        engine._core().simulate(engine.grouped(cfg), 0, 0, 1)


def test_engine_defaults_of_the_new_fields_match_the_scenario():
    cfg = Scenario(planner="hybrid", drones=5, mission_time=300.0).to_engine()
    with_fields = engine.simulate(engine.grouped(cfg), 2, 0, 4, 0, None)
    for f in ("hybrid_weight", "random_turn_probability"):
        cfg.pop(f)
    without = engine.simulate(engine.grouped(cfg), 2, 0, 4, 0, None)
    assert engine.frame(without).equals(engine.frame(with_fields))


# --- every new planner ---------------------------------------------------------------------------


@pytest.mark.parametrize("planner", NEW)
def test_new_planner_smoke_runs_and_keeps_drones_inside(planner):
    sc = Scenario(planner=planner, drones=7, mission_time=800.0, random_turn_probability=0.05)
    df = simulate(sc, runs=6, seed=2)
    assert len(df) == 6 and df["t_detect"].notna().any()
    raw = engine.record(engine.engine_config(sc), 2, 1, None, True)
    x, y = raw["x"], raw["y"]
    assert x.shape == (len(raw["times"]), 7)
    assert np.all((x >= 0) & (x <= sc.area_side) & (y >= 0) & (y <= sc.area_side))


def test_reacting_is_declared():
    assert engine.planner_info("detect_then_deliver")["reacts_to_detection"] is True
    for p in ("coverage", "connectivity", "hybrid", "random_direction", "lawnmower"):
        assert engine.planner_info(p)["reacts_to_detection"] is False


# --- detect-then-deliver ------------------------------------------------------------------------


def test_detect_then_deliver_notifies_sooner_than_coverage():
    """Paired on common random numbers: 6 drones, r_c 1000 m, t_d 2400 s, 400 runs (seed 11).
    Until the first detection it flies as coverage does, so t_detect is the same run for run."""
    td = 2400.0
    base = Scenario(drones=6, comm_range=1000.0, mission_time=td)
    cov = simulate(base.model_copy(update={"planner": "coverage"}), runs=400, seed=11)
    dtd = simulate(base.model_copy(update={"planner": "detect_then_deliver"}), runs=400, seed=11)
    assert np.array_equal(cov["t_detect"].to_numpy(), dtd["t_detect"].to_numpy(), equal_nan=True)
    censored = lambda df: np.minimum(np.nan_to_num(df["t_notify"].to_numpy(), nan=td), td)
    mean, lo, hi, _ = mean_interval(censored(dtd) - censored(cov))
    assert hi < 0.0, f"detect_then_deliver - coverage notification time: {mean:.1f} [{lo:.1f}, {hi:.1f}] s"
    s_cov = summarize(cov, [td]).iloc[0]
    s_dtd = summarize(dtd, [td]).iloc[0]
    assert s_dtd["p_success_lo"] > s_cov["p_success_hi"], (s_dtd["p_success"], s_cov["p_success"])


# --- random direction ------------------------------------------------------------------------


def test_random_direction_without_turns_flies_straight_between_boundary_turns():
    sc = Scenario(planner="random_direction", drones=5, mission_time=1500.0)
    raw = engine.record(engine.engine_config(sc), 4, 0, None, True)
    h, x, y = raw["heading"], raw["x"], raw["y"]
    turned = np.argwhere(h[1:] != h[:-1])
    assert len(turned) > 0  # they do reach the border in 1500 s
    step = sc.speed * sc.time_step
    for k, i in turned:
        # a turn in the increment ending at frame k+1 happens where the drone was at frame k
        edge = min(x[k, i], y[k, i], sc.area_side - x[k, i], sc.area_side - y[k, i])
        assert edge <= step * (1 + 1e-9)


def test_random_turns_change_the_trajectories():
    base = Scenario(planner="random_direction", drones=6, mission_time=1500.0)
    a = simulate(base, runs=10, seed=3)
    b = simulate(base.model_copy(update={"random_turn_probability": 0.2}), runs=10, seed=3)
    assert not np.array_equal(a["t_detect"].to_numpy(), b["t_detect"].to_numpy(), equal_nan=True)


# --- lawn-mower ----------------------------------------------------------------------------


@pytest.mark.parametrize("drones", [6, 26])
def test_lawnmower_covers_the_area(drones):
    td = 2400.0
    sc = Scenario(planner="lawnmower", drones=drones, mission_time=td)
    s = summarize(simulate(sc, runs=300, seed=9), [td]).iloc[0]
    assert s["p_detect_lo"] > 0.98, (s["p_detect"], s["p_detect_lo"])


# --- planners written in Python -----------------------------------------------------------------


def _overlap(k1: int, k2: int, n: int) -> bool:
    lo1, hi1 = (float(v) for v in wilson_interval(k1, n))
    lo2, hi2 = (float(v) for v in wilson_interval(k2, n))
    return lo1 <= hi2 and lo2 <= hi1


def test_python_lawnmower_is_bit_identical_to_the_rust_one():
    for drones, extra in [(6, {}), (3, {"speed_model": "uniform", "sensing_range": 300.0})]:
        sc = Scenario(planner="python", drones=drones, mission_time=2500.0, **extra)
        py = simulate(sc, runs=12, seed=21, planner=Lawnmower())
        rust = simulate(sc.model_copy(update={"planner": "lawnmower"}), runs=12, seed=21)
        assert same_records(py, rust)


def test_python_random_direction_matches_its_rust_twin():
    sc = Scenario(planner="python", drones=6, mission_time=1500.0)
    # p = 0: bit for bit (neither draws)
    py = simulate(sc, runs=20, seed=8, planner=RandomDirection(0.0))
    rust = simulate(sc.model_copy(update={"planner": "random_direction"}), runs=20, seed=8)
    assert same_records(py, rust)
    # p > 0: different streams, the same distribution
    n = 300
    sc2 = sc.model_copy(update={"random_turn_probability": 0.05})
    py = simulate(sc2, runs=n, seed=8, planner=RandomDirection(0.05))
    rust = simulate(sc2.model_copy(update={"planner": "random_direction"}), runs=n, seed=8)
    assert not same_records(py, rust)
    for td in (300.0, 600.0, 1200.0):
        k_py = int((py["t_detect"] <= td).sum())
        k_rust = int((rust["t_detect"] <= td).sum())
        assert _overlap(k_py, k_rust, n), (td, k_py, k_rust)


def _worked_example() -> str:
    text = DOCS.read_text()
    section = text.split("### Worked example", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.DOTALL).group(1)


def test_the_worked_example_of_the_docs_runs_and_matches_coverage():
    ns: dict = {}
    exec(compile(_worked_example(), str(DOCS), "exec"), ns)  # noqa: S102
    records, scenario = ns["records"], ns["scenario"]
    rust = simulate(scenario.model_copy(update={"planner": "coverage"}), runs=len(records), seed=1)
    n = len(records)
    for td in (300.0, 600.0, 1200.0):
        assert _overlap(int((records["t_detect"] <= td).sum()), int((rust["t_detect"] <= td).sum()), n)
        assert _overlap(int((records["t_notify"] <= td).sum()), int((rust["t_notify"] <= td).sum()), n)
    # the arithmetic differs only by rounding: most runs agree to 1e-9 s
    agree = np.isclose(records["t_detect"], rust["t_detect"], rtol=0, atol=1e-9, equal_nan=True)
    assert agree.mean() >= 0.5
    # the batched twin of the docs gives the records of its per-mission form, bit for bit
    assert same_records(records, simulate(scenario, runs=n, seed=1, planner=NumpyCoverage()))


class _Recorder(PythonPlanner):
    reacts_to_detection = True

    def __init__(self) -> None:
        self.calls: list[tuple[int, float, int, int]] = []
        self.draws: dict[int, float] = {}

    def init(self, view, rng):
        assert view.t == 0.0 and not view.due.any()
        assert np.allclose(view.x, view.bs[0]) and np.allclose(view.y, view.bs[1])
        self.draws[view.run] = float(rng.random())

    def decide(self, view):
        assert view.rng is not None and view.x.flags.writeable is False
        self.calls.append((view.run, view.t, int(view.due.sum()), int(view.knows.sum())))
        return view.heading


def test_python_planner_interface():
    p = _Recorder()
    sc = Scenario(planner="python", drones=4, mission_time=400.0)
    df = simulate(sc, runs=3, seed=6, first_run=2, planner=p)
    assert list(df["run"]) == [2, 3, 4]
    runs = [c[0] for c in p.calls]
    assert sorted(set(runs)) == [2, 3, 4] and runs == sorted(runs)
    first = [c for c in p.calls if c[0] == 2]
    assert first[0][1] == 0.0 and first[0][2] == 4  # every drone decides at t = 0
    assert np.allclose(np.diff([c[1] for c in first]), sc.decision_period)
    # the per-run Generator is default_rng([seed, run, 7])
    assert p.draws[3] == float(rng_for_run(6, 3).random())
    # keeping every heading is the random_direction planner without turns, bit for bit
    rust = simulate(sc.model_copy(update={"planner": "random_direction"}), runs=3, seed=6, first_run=2)
    assert same_records(df, rust)


def test_python_planner_as_a_function_and_neighbour_helpers():
    seen = []

    def decide(view):
        adj = view.neighbours()
        assert adj.shape == (view.n, view.n) and not adj.diagonal().any()
        for i in range(view.n):
            assert set(view.neighbours(i)) == set(np.flatnonzero(adj[i]))
        hops = view.hops_to_bs()
        nh = view.next_hops()
        assert np.all((nh == -2) == (hops < 0)) and np.all((nh == -1) == (hops == 1))
        for i in np.flatnonzero(hops > 1):
            assert hops[nh[i]] == hops[i] - 1
        seen.append(view.t)
        return view.heading + 0.0

    sc = Scenario(planner="python", drones=10, mission_time=300.0, comm_range=600.0)
    simulate(sc, runs=2, seed=1, planner=decide)
    assert seen


@pytest.mark.parametrize(
    "bad, match",
    [
        (lambda view: np.zeros(view.n + 1), "shape"),
        (lambda view: np.full(view.n, np.nan), "heading `nan`"),
        (lambda view: 1 / 0, "ZeroDivisionError"),
    ],
    ids=["shape", "nan", "raises"],
)
def test_python_planner_errors_are_clear(bad, match):
    sc = Scenario(planner="python", drones=3, mission_time=100.0)
    with pytest.raises(PlannerError, match=match):
        simulate(sc, runs=2, seed=0, planner=bad)


def test_python_scenario_needs_a_planner_object():
    with pytest.raises(ScenarioError, match="python"):
        simulate(Scenario(planner="python", drones=3, mission_time=100.0), runs=1)
    with pytest.raises(PlannerError):
        simulate(Scenario(planner="python", drones=3, mission_time=100.0), runs=1, planner=42)


def test_detect_then_deliver_with_shared_knowledge_runs():
    base = Scenario(drones=8, mission_time=1500.0, info="component")
    cov = simulate(base.model_copy(update={"planner": "coverage"}), runs=20, seed=4)
    dtd = simulate(base.model_copy(update={"planner": "detect_then_deliver"}), runs=20, seed=4)
    assert np.array_equal(cov["t_detect"].to_numpy(), dtd["t_detect"].to_numpy(), equal_nan=True)
    assert dtd["t_notify"].notna().sum() >= cov["t_notify"].notna().sum()
