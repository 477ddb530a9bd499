"""Tests of the numpy reference model (python/swarmscout/reference.py).

Small, fast scenarios; statistical checks use fixed seeds and Wilson intervals.
"""

from __future__ import annotations

import doctest
import math

import networkx as nx
import numpy as np
import pandas as pd
import pytest

from swarmscout.metrics import summarize, wilson_interval
from swarmscout.paper.analytic import ideal_mobile, reachability_bound, static_border_corrected
from swarmscout.scenario import Scenario
from swarmscout.testing import reference
from swarmscout.testing.reference import _contact_time, _first_entry, hop_counts, reference_simulate, reference_trajectory

L = 4000.0
Z99 = 2.5758293035489004


def fast(**kw: object) -> Scenario:
    """A short mission with a coarse (still t_s-dividing) increment."""
    base: dict[str, object] = {"mission_time": 300.0, "time_step": 0.5}
    base.update(kw)
    return Scenario(**base)


def test_doctests() -> None:
    result = doctest.testmod(reference)
    assert result.attempted > 0
    assert result.failed == 0


@pytest.mark.parametrize(
    "field, value",
    [
        ("boundary_rule", "reflect"),
        ("boundary_resets_timer", True),
        ("predict_moves", "neighbors"),
        ("target_start", "uniform"),
        ("detection", "increment_end"),
        ("immediate_check", "increment_end"),
    ],
)
def test_unsupported_readings_raise(field: str, value: object) -> None:
    with pytest.raises(NotImplementedError, match=field):
        reference_simulate(fast(**{field: value}), runs=1, seed=0)


def test_records_follow_the_contract() -> None:
    rec = reference_simulate(fast(drones=6), runs=5, seed=3, first_run=10)
    assert list(rec.columns) == [
        "run", "t_start", "target_x", "target_y", "t_detect", "detector", "immediate", "t_notify", "hops"
    ]
    assert [str(t) for t in rec.dtypes] == [
        "int64", "float64", "float64", "float64", "float64", "Int64", "bool", "float64", "Int64"
    ]
    assert list(rec["run"]) == [10, 11, 12, 13, 14]
    assert (rec["t_start"] == 0.0).all()
    assert rec["target_x"].between(0, L).all() and rec["target_y"].between(0, L).all()
    # the same (seed, run) gives the same record, whatever the batch
    again = reference_simulate(fast(drones=6), runs=1, seed=3, first_run=12)
    pd.testing.assert_frame_equal(again.reset_index(drop=True), rec.iloc[[2]].reset_index(drop=True))


@pytest.mark.parametrize("planner", ["coverage", "connectivity"])
def test_drones_stay_in_the_area_and_keep_speed(planner: str) -> None:
    s = fast(planner=planner, drones=10, mission_time=700.0, comm_range=500.0)  # long enough to hit walls
    times, pos = reference_trajectory(s, seed=5, run=0)
    assert pos.shape == (len(times), 10, 2)
    assert times[-1] == pytest.approx(700.0)
    assert np.all(pos >= -1e-9) and np.all(pos <= L + 1e-9)
    assert np.any(np.isclose(pos, 0.0, atol=3.0) | np.isclose(pos, L, atol=3.0))  # the boundary rule acted
    steps = np.hypot(*np.moveaxis(np.diff(pos, axis=0), -1, 0))
    dt = np.diff(times)
    np.testing.assert_allclose(steps, np.broadcast_to(s.speed * dt[:, None], steps.shape), rtol=0, atol=1e-9)


def test_uniform_speed_drawn_once_per_drone() -> None:
    s = fast(drones=8, speed_model="uniform", mission_time=100.0)
    times, pos = reference_trajectory(s, seed=1, run=2)
    speeds = np.hypot(*np.moveaxis(np.diff(pos, axis=0), -1, 0)) / np.diff(times)[:, None]
    assert np.all(speeds <= s.speed + 1e-9)
    np.testing.assert_allclose(speeds, np.broadcast_to(speeds[0], speeds.shape), atol=1e-9)
    assert np.ptp(speeds[0]) > 0.1  # different drones, different speeds


def test_last_increment_is_cut_at_the_mission_time() -> None:
    s = Scenario(drones=3, mission_time=10.25, time_step=0.5, decision_period=2.0)
    times, _ = reference_trajectory(s)
    assert times[-1] == pytest.approx(10.25)
    assert np.diff(times)[-1] == pytest.approx(0.25)


@pytest.mark.parametrize("planner", ["coverage", "connectivity", "static"])
def test_record_consistency(planner: str) -> None:
    rec = reference_simulate(fast(planner=planner, drones=6, comm_range=1000.0), runs=60, seed=11)
    detected = rec["t_detect"].notna()
    notified = rec["t_notify"].notna()
    assert (notified <= detected).all()
    assert (rec.loc[notified, "t_notify"] >= rec.loc[notified, "t_detect"]).all()
    imm = rec["immediate"]
    assert (rec.loc[imm, "t_notify"] == rec.loc[imm, "t_detect"]).all()
    assert rec.loc[detected, "detector"].notna().all() and rec.loc[~detected, "detector"].isna().all()
    assert (rec.loc[notified, "hops"] >= 1).all() and rec.loc[~notified, "hops"].isna().all()
    assert rec["t_detect"].dropna().between(0, 300).all()
    # a target within r of the BS is seen at launch, by drone 0, and reported in one hop
    near = np.hypot(rec["target_x"] - 2000, rec["target_y"] - 2000) <= 500
    if planner != "static":
        assert near.any()
        assert (rec.loc[near, "t_detect"] == 0).all() and rec.loc[near, "immediate"].all()
        assert (rec.loc[near, "hops"] == 1).all() and (rec.loc[near, "detector"] == 0).all()
    else:
        assert rec["t_detect"].dropna().eq(0).all()  # static: at t = 0 or never
        assert (notified == imm).all()  # immediate or never


@pytest.mark.parametrize("planner", ["coverage", "connectivity"])
def test_detection_is_the_exact_first_entry(planner: str) -> None:
    s = fast(planner=planner, drones=6)
    rec = reference_simulate(s, runs=12, seed=2)
    checked = 0
    for _, row in rec.iterrows():
        if not (row["t_detect"] > 0):
            continue
        times, pos = reference_trajectory(s, seed=2, run=int(row["run"]))
        target = np.array([row["target_x"], row["target_y"]])
        dist = np.hypot(*np.moveaxis(pos - target, -1, 0))  # (K + 1, N) at increment ends
        k = int(np.searchsorted(times, row["t_detect"]))  # the detection increment ends at times[k]
        assert np.all(dist[:k] > 500.0)  # nobody in range at any earlier increment end
        a = (row["t_detect"] - times[k - 1]) / (times[k] - times[k - 1])
        j = int(row["detector"])
        p = pos[k - 1, j] + a * (pos[k, j] - pos[k - 1, j])
        assert math.hypot(*(p - target)) == pytest.approx(500.0, abs=1e-6)
        checked += 1
    assert checked >= 3


def test_long_comm_range_makes_every_notification_immediate() -> None:
    s = fast(drones=6, comm_range=6000.0)  # longer than the diagonal (5657 m); r_bs = r_c
    rec = reference_simulate(s, runs=80, seed=4)
    detected = rec["t_detect"].notna()
    assert detected.sum() > 20
    assert rec.loc[detected, "immediate"].all()
    assert (rec.loc[detected, "t_notify"] == rec.loc[detected, "t_detect"]).all()
    assert (rec.loc[detected, "hops"] == 1).all()


def test_component_info_only_speeds_notification_up() -> None:
    # The trajectories do not depend on `info`: run by run, sharing can only notify sooner.
    base = fast(planner="coverage", drones=10, comm_range=500.0, mission_time=400.0)
    sensed = reference_simulate(base, runs=40, seed=8)
    shared = reference_simulate(base.model_copy(update={"info": "component"}), runs=40, seed=8)
    pd.testing.assert_series_equal(sensed["t_detect"], shared["t_detect"])
    pd.testing.assert_series_equal(sensed["immediate"], shared["immediate"])
    a = sensed["t_notify"].fillna(np.inf).to_numpy()
    b = shared["t_notify"].fillna(np.inf).to_numpy()
    assert np.all(b <= a)


def test_target_start_fixed_measures_from_appearance() -> None:
    rec = reference_simulate(fast(drones=6, target_start="fixed", target_start_time=100.0), runs=30, seed=6)
    assert (rec["t_start"] == 100.0).all()
    assert rec["t_detect"].dropna().between(0, 200).all()
    assert rec["t_detect"].notna().any()


def test_hop_counts_match_networkx() -> None:
    rng = np.random.default_rng(0)
    bs = np.array([2000.0, 2000.0])
    for _ in range(5):
        pts = rng.uniform(0, L, size=(30, 2))
        hops = hop_counts(pts, bs, 900.0, 700.0)
        g = nx.Graph()
        g.add_nodes_from(range(31))
        for i in range(30):
            if np.hypot(*(pts[i] - bs)) <= 700.0:
                g.add_edge(i, 30)
            for j in range(i + 1, 30):
                if np.hypot(*(pts[i] - pts[j])) <= 900.0:
                    g.add_edge(i, j)
        lengths = nx.single_source_shortest_path_length(g, 30)
        expected = [lengths.get(i, math.inf) for i in range(30)]
        assert hops.tolist() == expected


def test_first_entry_and_contact_time() -> None:
    target = np.array([0.0, 0.0])
    p0 = np.array([[-10.0, 0.0], [-10.0, 3.0], [-10.0, 6.0], [1.0, 0.0], [-10.0, 0.0]])
    p1 = np.array([[10.0, 0.0], [10.0, 3.0], [10.0, 6.0], [2.0, 0.0], [-8.0, 0.0]])
    s = _first_entry(p0, p1, target, 5.0)
    assert s[0] == pytest.approx(5 / 20)  # enters at x = -5
    assert s[1] == pytest.approx((10 - 4) / 20)  # at x = -4 (3-4-5)
    assert math.isinf(s[2])  # passes at distance 6
    assert s[3] == 0.0  # already inside
    assert math.isinf(s[4])  # stops short
    # link expiration: co-located, receding at 1 m/s, range 10 -> 10 s; parallel -> inf
    assert _contact_time(np.zeros(2), np.array([1.0, 0.0]), 10.0) == pytest.approx(10.0)
    assert _contact_time(np.array([6.0, 0.0]), np.array([-1.0, 0.0]), 10.0) == pytest.approx(16.0)
    assert math.isinf(_contact_time(np.array([3.0, 0.0]), np.zeros(2), 10.0))


def test_static_p_detect_matches_border_corrected() -> None:
    for n, runs in ((6, 3000), (26, 3000)):
        rec = reference_simulate(fast(planner="static", drones=n), runs=runs, seed=21)
        k = int(rec["t_detect"].notna().sum())
        lo, hi = wilson_interval(k, runs, z=Z99)
        expected = float(static_border_corrected(n))
        assert float(lo) <= expected <= float(hi), (n, k / runs, expected)


def test_coverage_p_detect_against_eq1() -> None:
    """6 drones, t_d = 600 s: coverage close to Eq. (1) (0.758), bounded by reachability.

    Eq. (1) treats the swept area as fresh; the centre launch and the border make the real
    curve sit at or slightly below it (see the final report for the long-run numbers).
    The check: Eq. (1) lies within the 99% Wilson interval of the simulated p_detect, and the
    estimate stays below the reachability bound at 300 s.
    """
    # bs_range beyond the diagonal: the BS exerts no force on coverage drones, so the motion
    # (and p_detect) is that of r_bs = r_c, but each run stops at its detection (faster)
    s = fast(planner="coverage", drones=6, mission_time=600.0, comm_range=1000.0, bs_range=6000.0)
    runs = 400
    rec = reference_simulate(s, runs=runs, seed=12345)
    summary = summarize(rec, [300.0, 600.0]).set_index("t_d")
    k600 = int(round(summary.loc[600.0, "p_detect"] * runs))
    lo, hi = wilson_interval(k600, runs, z=Z99)
    eq1 = float(ideal_mobile(600.0, 6))
    assert float(lo) <= eq1 <= float(hi), (k600 / runs, eq1)
    # at 300 s the drones cannot yet reach the corners: p_detect below the bound (pi / 4)
    k300 = int(round(summary.loc[300.0, "p_detect"] * runs))
    lo300, _ = wilson_interval(k300, runs, z=Z99)
    assert float(lo300) <= float(reachability_bound(300.0))


def test_coverage_planner_by_hand() -> None:
    s = Scenario(planner="coverage", comm_range=1000.0)
    w = reference._World.of(s)
    pos = np.array([[1000.0, 1000.0], [1000.0, 1400.0], [3000.0, 3000.0], [3000.0, 3000.0]])
    theta = np.array([0.0, 1.0, 2.0, 3.0])
    new = reference._coverage_headings(s, w, pos, theta)
    # drone 0: (1/r) (1, 0) + (1/400) (0, -1); drone 1: (1/r) Theta_1 + (1/400) (0, 1)
    assert new[0] == pytest.approx(math.atan2(-1 / 400, 1 / 500))
    f1 = np.array([math.cos(1.0), math.sin(1.0)]) / 500 + np.array([0.0, 1 / 400])
    assert new[1] == pytest.approx(math.atan2(f1[1], f1[0]))
    # drones 2 and 3 are co-located: no repulsion, so only the attraction: headings kept
    assert new[2] == pytest.approx(2.0) and new[3] == pytest.approx(3.0)


def test_connectivity_planner_by_hand() -> None:
    s = Scenario(planner="connectivity", comm_range=1000.0, drones=4)
    w = reference._World.of(s)
    pos = np.array([[2000.0, 2995.0], [500.0, 500.0], [3500.0, 500.0], [3500.0, 1200.0]])
    theta = np.array([math.pi / 2, math.pi, 0.0, math.pi / 2])
    speed = np.full(4, 5.0)
    rng = np.random.default_rng(0)
    new = reference._connectivity_headings(s, w, pos, theta, speed, rng)
    # drone 0: BS neighbour now (995 m), not at t + t_s (1005 m): a heading back into A_s
    q = pos[0] + 5.0 * 2.0 * np.array([math.cos(new[0]), math.sin(new[0])])
    assert math.hypot(*(q - 2000.0)) <= 1000.0
    # drone 1: isolated, keeps its heading
    assert new[1] == math.pi
    # drone 2: no route; its only neighbour is drone 3; link expires at t_c = 52.88 s
    dp, dv = pos[3] - pos[2], np.array([0.0, 5.0]) - np.array([5.0, 0.0])
    t_c = (-(dp @ dv) + math.sqrt((dp @ dv) ** 2 + (dv @ dv) * (1000.0**2 - dp @ dp))) / (dv @ dv)
    assert t_c == pytest.approx(52.8818, abs=1e-3)
    lcp = pos[3] + np.array([0.0, 5.0]) * t_c
    pull = (lcp - pos[2]) / np.linalg.norm(lcp - pos[2])
    total = np.array([1.0, 0.0]) + pull
    assert new[2] == pytest.approx(math.atan2(total[1], total[0]))
    # drone 3 symmetrically pulls toward drone 2's last contact point
    lcp3 = pos[2] + np.array([5.0, 0.0]) * t_c
    pull3 = (lcp3 - pos[3]) / np.linalg.norm(lcp3 - pos[3])
    total3 = np.array([0.0, 1.0]) + pull3
    assert new[3] == pytest.approx(math.atan2(total3[1], total3[0]))
    # with a route at t + t_s (a relay at the BS), headings are kept
    relay = np.vstack([pos, [[2000.0, 2500.0]]])
    s5 = Scenario(planner="connectivity", comm_range=1000.0, drones=5)
    kept = reference._connectivity_headings(
        s5, reference._World.of(s5), relay, np.append(theta, 0.0), np.full(5, 5.0), rng
    )
    assert kept[0] == math.pi / 2


def test_connectivity_next_hop_in_r_plus() -> None:
    # relay R (drone 0) is in BS range now and at t + t_i, not at t + t_s; X (drone 1) reaches
    # the BS through R in R+ only, so X stays with R: LCP = P_R + v_R t_c
    s = Scenario(planner="connectivity", comm_range=1000.0, drones=2)
    w = reference._World.of(s)
    pos = np.array([[2000.0, 2999.0], [2000.0, 3990.0]])
    theta = np.array([math.pi / 2, 0.0])
    vel = 5.0 * np.array([[0.0, 1.0], [1.0, 0.0]])
    new = reference._connectivity_headings(s, w, pos, theta, np.full(2, 5.0), np.random.default_rng(1))
    t_c = _contact_time(pos[0] - pos[1], vel[0] - vel[1], 1000.0)
    lcp = pos[0] + vel[0] * t_c
    total = np.array([1.0, 0.0]) + (lcp - pos[1]) / np.linalg.norm(lcp - pos[1])
    assert new[1] == pytest.approx(math.atan2(total[1], total[0]))
    # the neighbour-position reading pulls toward R's current position instead
    s2 = s.model_copy(update={"last_contact_point": "neighbor_position"})
    new2 = reference._connectivity_headings(s2, w, pos, theta, np.full(2, 5.0), np.random.default_rng(1))
    total2 = np.array([1.0, 0.0]) + (pos[0] - pos[1]) / np.linalg.norm(pos[0] - pos[1])
    assert new2[1] == pytest.approx(math.atan2(total2[1], total2[0]))
