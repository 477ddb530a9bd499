"""Statistical checks of the engine against the paper's baselines.

Fixed seeds; each tolerance is the 99% Wilson interval of the estimate (see conftest.wilson).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmscout import Scenario, simulate
from swarmscout.paper.analytic import ideal_mobile, reachability_bound, static_border_corrected

from .conftest import wilson


@pytest.fixture(scope="module")
def coverage6():
    return simulate(Scenario(planner="coverage", drones=6), runs=4000, seed=101)


@pytest.fixture(scope="module")
def coverage26():
    return simulate(Scenario(planner="coverage", drones=26), runs=2000, seed=102)


@pytest.mark.parametrize("t_d", [1200.0, 1800.0, 2400.0])
def test_coverage_matches_eq1_for_6_drones_at_long_durations(coverage6, t_d):
    k = int((coverage6["t_detect"] <= t_d).sum())
    lo, hi = wilson(k, len(coverage6))
    expected = float(ideal_mobile(t_d, 6))
    assert lo <= expected <= hi, (k / len(coverage6), expected)


@pytest.mark.parametrize("t_d", [1200.0, 2400.0])
def test_coverage_matches_eq1_for_26_drones_at_long_durations(coverage26, t_d):
    k = int((coverage26["t_detect"] <= t_d).sum())
    lo, hi = wilson(k, len(coverage26))
    expected = float(ideal_mobile(t_d, 26))
    assert lo <= expected <= hi, (k / len(coverage26), expected)


@pytest.mark.parametrize("drones", [6, 26])
def test_static_network_matches_border_corrected_value(drones):
    df = simulate(Scenario(planner="static", drones=drones), runs=4000, seed=103)
    k = int(df["t_detect"].notna().sum())
    lo, hi = wilson(k, len(df))
    expected = static_border_corrected(drones)
    assert lo <= expected <= hi, (k / len(df), expected)
    # detection is at the target's appearance or never; notification only immediate
    assert (df["t_detect"].dropna() == 0).all()
    assert (df["t_notify"].notna() == df["immediate"]).all()


@pytest.mark.parametrize("planner", ["coverage", "connectivity"])
@pytest.mark.parametrize("drones", [6, 26, 50])
def test_no_detection_beyond_the_reachability_bound(planner, drones):
    t_d = 300.0
    sc = Scenario(planner=planner, drones=drones, mission_time=t_d + 1)
    df = simulate(sc, runs=1000, seed=104)
    det = df["t_detect"] <= t_d
    # hard: a detected target lies within V t_d + r of the launch point
    dist = np.hypot(df["target_x"] - 2000.0, df["target_y"] - 2000.0)
    assert (dist[det] <= sc.speed * t_d + sc.sensing_range + 1e-6).all()
    # statistical: the estimate is not significantly above the bound
    lo, _ = wilson(int(det.sum()), len(df))
    assert lo <= reachability_bound(t_d) == pytest.approx(math.pi / 4)


@pytest.mark.parametrize("planner", ["coverage", "connectivity", "static"])
def test_range_beyond_the_diagonal_makes_every_notification_immediate(planner):
    sc = Scenario(planner=planner, drones=8, comm_range=6000.0, mission_time=1500.0)
    df = simulate(sc, runs=1000 if planner == "static" else 300, seed=105)
    det = df["t_detect"].notna()
    assert det.sum() > 100
    assert df.loc[det, "immediate"].all()
    assert (df.loc[det, "t_notify"] == df.loc[det, "t_detect"]).all()
    assert (df.loc[det, "hops"] == 1).all()
