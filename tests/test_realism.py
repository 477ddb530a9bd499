"""Realism options (docs/realism.md): each is off by default, keeps the engine's invariants and
is deterministic. Statistical checks use fixed seeds and 99% Wilson intervals (conftest)."""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pandas as pd
import pytest

from swarmscout import Scenario, engine, simulate
from swarmscout.engine import engine_config
from swarmscout.errors import ScenarioError
from swarmscout.metrics import summarize
from swarmscout.scenario import make_scenario

from .conftest import wilson

PAPER_COLUMNS = ["run", "t_start", "target_x", "target_y", "t_detect", "detector", "immediate", "t_notify", "hops"]

#: Options that turn on every realism feature one at a time (used for determinism and for the
#: recorded-equals-simulated invariant).
OPTIONS = {
    "heterogeneous": dict(
        drone_speeds=[5.0, 5.0, 7.5, 7.5, 3.0, 3.0, 5.0, 9.0],
        drone_sensing_ranges=[500.0, 300.0, 500.0, 300.0, 600.0, 500.0, 400.0, 500.0],
        drone_comm_ranges=[700.0, 700.0, 400.0, 900.0, 700.0, 500.0, 700.0, 700.0],
    ),
    "uniform_speeds": dict(speed_model="uniform", drone_speeds=[5.0, 10.0] * 4),
    "probabilistic_detection": dict(detection_model="probabilistic", detection_p0=0.05, detection_falloff=2.0),
    "false_alarms": dict(false_alarm_rate=2e-4),
    "log_distance": dict(radio="log_distance", shadowing_sigma_db=4.0),
    "probabilistic_radio": dict(radio="probabilistic", link_width=100.0),
    "join_and_battery": dict(drone_join_times=[0.0, 0.0, 0.0, 0.0, 200.0, 200.0, 450.0, 450.0], battery_time=500.0),
    "targets": dict(targets=3),
    "moving_target": dict(target_speed=8.0),
}


def base(**kw) -> Scenario:
    return Scenario(**{"drones": 8, "mission_time": 900.0, "comm_range": 700.0, **kw})


def digest(df: pd.DataFrame) -> str:
    return hashlib.sha256(df[PAPER_COLUMNS].to_csv(float_format="%.17g").encode()).hexdigest()[:16]


# --- the default is the paper's model, bit for bit ----------------------------------------


@pytest.mark.parametrize(
    "kw, expected",
    [
        # digests of the records of the engine before the realism options existed (taken again
        # once, when the engine's maths moved from the C library to the pure-Rust libm)
        (dict(planner="coverage", drones=10, mission_time=1200.0), "e142ce3392b7b1df"),
        (dict(planner="connectivity", drones=10, mission_time=1200.0, comm_range=600.0), "b1a9e2676fd4b4b4"),
        (dict(planner="static", drones=20), "e016c8cfaa5aa00c"),
        (
            dict(planner="coverage", drones=12, mission_time=1500.0, speed_model="uniform", info="component", comm_range=500.0),
            "542b5fb888331aff",
        ),
    ],
)
def test_default_records_are_unchanged(kw, expected):
    df = simulate(Scenario(**kw), runs=60, seed=2024, threads=1)
    assert digest(df) == expected
    assert df["t_false_notify"].isna().all() and (df["target"] == 0).all()


#: The readings of scenarios/paper_best_reading.toml (the connectivity planner's per-drone
#: predictions, re-planned at every increment).
BEST_READING = dict(decision_every="increment", time_step=0.2, detection="increment_end", boundary_resets_timer=True,
                    initial_heading="spread", repulsion_gain=0.25, predict_moves="neighbors", predict_boundary="clip",
                    last_contact_point="neighbor_position", info="component")


@pytest.mark.parametrize(
    "kw, expected",
    [
        # digests of the records (every column) of the engine before the per-drone predictions'
        # route searches stopped at the drone: on a scan (n < 48) and on the grid, BS range
        # = r_c or longer, a hybrid of both planners (the hybrid's taken again once, when the
        # engine's maths moved from the C library to the pure-Rust libm)
        (dict(BEST_READING, planner="connectivity", drones=26), "a665e09082cda5f7"),
        (dict(BEST_READING, planner="connectivity", drones=50, comm_range=500.0), "69f06ef0fa6d0408"),
        (dict(BEST_READING, planner="connectivity", drones=40, comm_range=2000.0), "efa18f8d1ff8708f"),
        (dict(planner="connectivity", drones=30, predict_moves="neighbors", decision_every="increment", bs_range=2000.0),
         "1b2995668da4cb8b"),
        (dict(planner="hybrid", comm_range=600.0, predict_moves="neighbors", predict_boundary="clip",
              next_hop_tie="lowest_index", last_contact_point="link_break", drones=9, mission_time=900.0),
         "0d20fbff6c53233b"),
    ],
)
def test_per_drone_prediction_records_are_unchanged(kw, expected):
    df = simulate(Scenario(**kw), runs=30, seed=7, threads=2)
    assert hashlib.sha256(df.to_csv(float_format="%.17g").encode()).hexdigest()[:16] == expected


@pytest.mark.parametrize("planner", ["coverage", "connectivity"])
def test_explicit_neutral_options_equal_the_default(planner):
    """The general code paths (per-drone lists, probabilistic looks with p = 1, a disc given as a
    link budget) reproduce the fast paper path bit for bit."""
    sc = base(planner=planner, info="component")
    ref = simulate(sc, runs=40, seed=3)
    n = sc.drones
    neutral = [
        dict(drone_speeds=[sc.speed] * n, drone_sensing_ranges=[sc.sensing_range] * n, drone_comm_ranges=[sc.comm_range] * n),
        dict(detection_model="probabilistic", detection_p0=1.0, detection_falloff=0.0),
        dict(drone_join_times=[0.0] * n),
        dict(target_speed=0.0, targets=1),
    ]
    for kw in neutral:
        got = simulate(sc.model_copy(update=kw), runs=40, seed=3)
        pd.testing.assert_frame_equal(ref, got, check_exact=True, obj=str(kw))


# --- every option: deterministic, and recorded runs equal simulated ones -------------------


@pytest.mark.parametrize("name", OPTIONS)
def test_bit_identical_for_threads(name):
    sc = base(planner="connectivity" if name.endswith("radio") else "coverage", **OPTIONS[name])
    a = simulate(sc, runs=24, seed=11, threads=1)
    b = simulate(sc, runs=24, seed=11, threads=2, chunk_runs=5)
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert not a["t_detect"].isna().all()


@pytest.mark.parametrize("name", [n for n in OPTIONS if n != "targets"])
def test_recorded_run_equals_simulated_run(name):
    """A recording moves every drone every increment (no coasting, no skipped route checks), so
    equality with the Monte Carlo run checks that the coasting bound and route skipping stay
    sound under the option."""
    sc = base(**OPTIONS[name])
    df = simulate(sc, runs=8, seed=5)
    for run in range(8):
        raw = engine.record(engine_config(sc), 5, run, None, False)
        rec = engine.frame(raw).iloc[0]
        row = df.iloc[run]
        for col in ("t_detect", "t_notify", "t_false_notify"):
            assert (np.isnan(rec[col]) and np.isnan(row[col])) or rec[col] == row[col], (name, run, col)
        assert rec["immediate"] == row["immediate"]


# --- 1. heterogeneous teams and speeds -------------------------------------------------------


def test_drones_fly_at_their_own_speeds():
    speeds = [2.0, 4.0, 6.0, 8.0]
    sc = Scenario(drones=4, mission_time=300.0, drone_speeds=speeds)
    rec = engine.record(engine_config(sc), 1, 0, None, True)
    x, y = rec["x"], rec["y"]
    assert x.shape == (len(rec["times"]), 4)
    v = np.hypot(np.diff(x, axis=0), np.diff(y, axis=0)) / sc.time_step
    assert np.allclose(v, np.asarray(speeds)[None, :], rtol=1e-6)


def test_a_faster_drone_gets_farther_than_the_common_bound():
    # one fast drone: a detection farther than V t + r from the BS is possible only through it
    fast = [5.0] * 7 + [20.0]
    sc = Scenario(drones=8, mission_time=300.0, drone_speeds=fast)
    df = simulate(sc, runs=400, seed=8)
    dist = np.hypot(df["target_x"] - 2000.0, df["target_y"] - 2000.0)
    det = df["t_detect"].notna()
    assert (dist[det] <= 20.0 * 300.0 + sc.sensing_range + 1e-6).all()
    beyond = det & (dist > 5.0 * 300.0 + sc.sensing_range)
    assert beyond.sum() > 0
    assert (df.loc[beyond, "detector"] == 7).all()


def test_a_link_needs_both_ranges():
    # a pair links within the smaller of its two ranges; the BS link uses bs_range
    n = 6
    sc = Scenario(drones=n, mission_time=600.0, comm_range=3000.0, bs_range=3000.0)
    tiny = sc.model_copy(update={"drone_comm_ranges": [3000.0] * (n - 1) + [1e-3]})
    a = simulate(sc, runs=60, seed=4)
    b = simulate(tiny, runs=60, seed=4)
    # the BS link (bs_range) is untouched: drone 5 still reaches the BS directly
    assert b["t_detect"].equals(a["t_detect"])
    alone = Scenario(drones=2, mission_time=600.0, comm_range=3000.0, bs_range=1.0, drone_comm_ranges=[3000.0, 1e-3])
    df = simulate(alone, runs=100, seed=4)
    # with a 1 m BS range a route needs the other drone within the smaller range (1 mm):
    # only at launch, when both are on the BS
    assert df["t_detect"].notna().sum() > 20
    assert (df["t_notify"].dropna() == 0.0).all()
    # equal lists are the scalar range, bit for bit (the min rule on the general path)
    same = simulate(alone.model_copy(update={"drone_comm_ranges": [3000.0, 3000.0]}), runs=100, seed=4)
    scalar = simulate(alone.model_copy(update={"drone_comm_ranges": None}), runs=100, seed=4)
    pd.testing.assert_frame_equal(same, scalar, check_exact=True)


# --- 2. imperfect sensing ---------------------------------------------------------------------


def test_probabilistic_detection_is_later_and_rarer():
    sc = Scenario(drones=10, mission_time=601.0)
    disc = simulate(sc, runs=600, seed=21)
    prob = simulate(sc.model_copy(update=dict(detection_model="probabilistic", detection_p0=0.002, detection_falloff=3.0)), runs=600, seed=21)
    # the trajectories are the same: the first successful look is never before the first entry
    both = disc["t_detect"].notna() & prob["t_detect"].notna()
    assert (prob.loc[both, "t_detect"] >= disc.loc[both, "t_detect"]).all()
    assert not (prob["t_detect"].notna() & disc["t_detect"].isna()).any()
    t_d = 600.0
    kd, kp = int((disc["t_detect"] <= t_d).sum()), int((prob["t_detect"] <= t_d).sum())
    assert wilson(kp, 600)[1] < wilson(kd, 600)[0], (kp, kd)
    s = summarize(prob, [t_d]).iloc[0]
    assert s["p_detect_hi"] < summarize(disc, [t_d]).iloc[0]["p_detect_lo"]


def test_a_single_pass_detects_with_the_documented_probability():
    """A static drone inside the disc looks once per increment: the detection time is geometric
    with p = p0 exp(-k (d/r)^2) per increment. With drones pre-deployed and not moving, use the
    coverage planner with speed so small that d is constant to 1e-9 r."""
    p0, k = 0.05, 1.5
    sc = Scenario(
        drones=1, mission_time=40.0, speed=1e-7, launch="bs", detection_model="probabilistic",
        detection_p0=p0, detection_falloff=k, sensing_range=3000.0, comm_range=1.0, bs_range=1.0,
    )
    df = simulate(sc, runs=3000, seed=31)
    d = np.hypot(df["target_x"] - 2000.0, df["target_y"] - 2000.0)
    inside = d < sc.sensing_range
    p = p0 * np.exp(-k * (d[inside] / sc.sensing_range) ** 2)
    n_looks = round(sc.mission_time / sc.time_step)
    # P(detected within the mission) per run, summed: the expected count
    expected = float((1.0 - (1.0 - p) ** n_looks).sum())
    got = int(df.loc[inside, "t_detect"].notna().sum())
    sd = math.sqrt(float(((1.0 - (1.0 - p) ** n_looks) * (1.0 - p) ** n_looks).sum()))
    assert abs(got - expected) < 3.0 * sd, (got, expected, sd)
    assert df.loc[~inside, "t_detect"].isna().all()


def test_false_alarms_arrive_at_the_expected_rate():
    # every drone always has a route (ranges beyond the diagonal): the first false alarm is the
    # first false notification, exponential with rate n * lambda, on the increment grid
    n, lam = 5, 1e-3
    sc = Scenario(drones=n, mission_time=2500.0, comm_range=6000.0, false_alarm_rate=lam)
    df = simulate(sc, runs=1000, seed=41)
    t = df["t_false_notify"].to_numpy()
    assert np.isfinite(t).all()
    # the increment-end times: P(T <= t) = 1 - exp(-n lam t) at increment ends
    for t_d in (50.0, 200.0, 500.0):
        k = int((t <= t_d + 1e-9).sum())
        lo, hi = wilson(k, len(t))
        assert lo <= 1.0 - math.exp(-n * lam * t_d) <= hi, (t_d, k)
    s = summarize(df, [200.0]).iloc[0]
    assert s["p_false_notification"] == pytest.approx(float((t <= 200.0).mean()))
    # false alarms do not change what happens to the true target
    clean = simulate(sc.model_copy(update={"false_alarm_rate": 0.0}), runs=1000, seed=41)
    pd.testing.assert_frame_equal(df[PAPER_COLUMNS], clean[PAPER_COLUMNS], check_exact=True)
    assert clean["t_false_notify"].isna().all()


def test_false_alarms_start_with_the_target():
    sc = Scenario(drones=4, mission_time=800.0, comm_range=6000.0, false_alarm_rate=5e-3, target_start="fixed", target_start_time=300.0)
    df = simulate(sc, runs=200, seed=42)
    assert (df["t_false_notify"] >= 0).all()
    assert df["t_false_notify"].notna().mean() > 0.9


# --- 3. radio beyond the disc ----------------------------------------------------------------


def test_log_distance_radius_formula():
    sc = Scenario(radio="log_distance")  # 20 dBm, PL0 40 dB at 1 m, n = 3, threshold -110 dBm
    assert sc.log_distance_range == pytest.approx(1000.0, rel=1e-12)
    sc = Scenario(radio="log_distance", tx_power_dbm=10, path_loss_ref_db=30, path_loss_ref_distance=2.0, path_loss_exponent=2.5, rx_threshold_dbm=-95)
    assert sc.log_distance_range == pytest.approx(2.0 * 10 ** (75 / 25), rel=1e-12)


@pytest.mark.parametrize("planner", ["coverage", "connectivity"])
def test_log_distance_without_shadowing_is_the_disc_of_its_radius(planner):
    r = 650.0
    thr = 20.0 - 40.0 - 30.0 * math.log10(r)
    ld = Scenario(planner=planner, drones=10, mission_time=1200.0, comm_range=r, radio="log_distance", rx_threshold_dbm=thr, info="component")
    assert ld.log_distance_range == pytest.approx(r, rel=1e-12)
    disc = ld.model_copy(update={"radio": "disc"})
    a = simulate(ld, runs=80, seed=51)
    b = simulate(disc, runs=80, seed=51)
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert a["t_notify"].notna().sum() > 20 and (~a["immediate"] & a["t_notify"].notna()).sum() > 5


def test_shadowing_and_random_links_change_notification_not_detection():
    sc = Scenario(planner="coverage", drones=10, mission_time=1200.0, comm_range=600.0)
    ref = simulate(sc, runs=200, seed=52)
    for kw in (dict(radio="log_distance", rx_threshold_dbm=20 - 40 - 30 * math.log10(600.0), shadowing_sigma_db=6.0), dict(radio="probabilistic", link_width=100.0)):
        got = simulate(sc.model_copy(update=kw), runs=200, seed=52)
        # the planner never reacts to links, so detection is untouched
        assert got["t_detect"].equals(ref["t_detect"]) or np.allclose(got["t_detect"], ref["t_detect"], equal_nan=True)
        assert not got["t_notify"].equals(ref["t_notify"])
        notified = got["t_notify"].notna()
        assert (got.loc[notified, "t_notify"] >= got.loc[notified, "t_detect"]).all()


def test_probabilistic_radio_tends_to_the_disc_as_the_width_shrinks():
    sc = Scenario(planner="coverage", drones=10, mission_time=1200.0, comm_range=600.0)
    ref = simulate(sc, runs=100, seed=53)
    sharp = simulate(sc.model_copy(update=dict(radio="probabilistic", link_width=1e-6)), runs=100, seed=53)
    pd.testing.assert_frame_equal(ref, sharp, check_exact=True)


# --- 4. drones that join late or leave ---------------------------------------------------------


@pytest.mark.parametrize("info", ["sensed", "component"])
def test_drones_that_never_join_are_absent(info):
    """Four drones that join after the mission neither sense, relay nor count as neighbours:
    the run is the run of the four others alone, bit for bit. (Exact only where nothing draws
    from the swarm stream after launch, which the 8-drone team enters 4 headings later: the
    coverage planner with the `reflect` boundary rule.)"""
    four = Scenario(planner="coverage", drones=4, mission_time=1200.0, comm_range=600.0, boundary_rule="reflect", info=info)
    eight = four.model_copy(update={"drones": 8, "drone_join_times": [0.0] * 4 + [1e6] * 4})
    a = simulate(four, runs=60, seed=61)
    b = simulate(eight, runs=60, seed=61)
    pd.testing.assert_frame_equal(a, b, check_exact=True)


def test_battery_ends_the_search():
    sc = Scenario(drones=8, mission_time=1500.0, comm_range=600.0)
    full = simulate(sc, runs=200, seed=62)
    short = simulate(sc.model_copy(update={"battery_time": 300.0}), runs=200, seed=62)
    assert (short["t_detect"].dropna() <= 300.0).all() and (short["t_notify"].dropna() <= 300.0).all()
    # what happened before the drones left is unchanged
    early = full["t_notify"] <= 300.0
    pd.testing.assert_frame_equal(full[early], short[early], check_exact=True)
    assert full["t_notify"].notna().sum() > short["t_notify"].notna().sum()


def test_late_joiners_launch_at_their_time():
    sc = Scenario(drones=6, mission_time=1500.0, drone_join_times=[500.0] * 6)
    df = simulate(sc, runs=200, seed=63)
    assert (df["t_detect"].dropna() >= 500.0).all()
    # relative to their launch, they do what an on-time team does (the targets are the same)
    on_time = simulate(sc.model_copy(update={"drone_join_times": None, "mission_time": 1000.0}), runs=200, seed=63)
    assert np.allclose(df["t_detect"] - 500.0, on_time["t_detect"], equal_nan=True, atol=1e-6)


# --- 5. several targets, a moving target --------------------------------------------------------


def test_several_targets_one_row_each():
    sc = Scenario(drones=8, mission_time=900.0, comm_range=700.0)
    one = simulate(sc, runs=30, seed=71)
    three = simulate(sc.model_copy(update={"targets": 3}), runs=30, seed=71)
    assert len(three) == 90
    assert three["target"].tolist() == [0, 1, 2] * 30 and three["run"].tolist() == sorted(list(range(30)) * 3)
    pd.testing.assert_frame_equal(three[three["target"] == 0].reset_index(drop=True), one, check_exact=True)
    # different targets of a run are at different places
    assert three.groupby("run")["target_x"].nunique().eq(3).all()


def test_moving_target_notification_follows_detection():
    sc = Scenario(drones=10, mission_time=1500.0, comm_range=700.0, target_speed=10.0)
    df = simulate(sc, runs=300, seed=72)
    notified = df["t_notify"].notna()
    assert notified.sum() > 100
    assert (df.loc[notified, "t_notify"] >= df.loc[notified, "t_detect"]).all()
    assert (df.loc[df["immediate"], "t_notify"] == df.loc[df["immediate"], "t_detect"]).all()
    # the start positions are the stationary targets' (common random numbers)
    still = simulate(sc.model_copy(update={"target_speed": 0.0}), runs=300, seed=72)
    assert np.array_equal(df["target_x"], still["target_x"])
    assert not df["t_detect"].equals(still["t_detect"])


# --- validation -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(drones=3, drone_speeds=[5.0, 5.0]), "drone_speeds"),
        (dict(drones=2, drone_comm_ranges=[5.0, -1.0]), "drone_comm_ranges"),
        (dict(drones=2, drone_join_times=[0.0, -1.0]), "drone_join_times"),
        (dict(drones=2, radio="log_distance", drone_comm_ranges=[500.0, 500.0]), "drone_comm_ranges"),
        (dict(radio="log_distance", rx_threshold_dbm=-400.0), "radio"),
        (dict(detection_p0=0.0), "detection_p0"),
        (dict(false_alarm_rate=-1.0), "false_alarm_rate"),
        (dict(battery_time=0.0), "battery_time"),
        (dict(planner="static", target_speed=1.0), "static"),
        (dict(targets=0), "targets"),
        (dict(planner="detect_then_deliver", targets=2), "targets"),
        (dict(radio="radar"), "radio"),
    ],
)
def test_bad_options_are_refused(kw, match):
    with pytest.raises(ScenarioError, match=match):
        make_scenario(kw)


def test_the_engine_refuses_what_python_refuses():
    from swarmscout.errors import ScenarioError
    from swarmscout.simulation import _call

    bad = Scenario(drones=2).model_copy(update={"drone_speeds": [5.0]})  # bypasses validation
    with pytest.raises(ScenarioError, match="drone_speeds") as err:
        _call(bad, 0, 0, 1, 1, None)
    assert err.value.fields == ("drone_speeds", "drones")
