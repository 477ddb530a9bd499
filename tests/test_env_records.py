"""The environments' records equal `simulate`'s under every realism option, false alarms
included: the planner's headings played back give `env.record()` == simulate's row, for the
single and the vector environment."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pandas as pd
import pytest

import swarmscout
import swarmscout.env as senv
from swarmscout import engine

SEED, RUNS, DRONES = 11, 10, 8

#: Every realism field of the schema at a value other than its default, grouped so that the
#: fields of one choice (the radio) go together; the last case turns most of them on at once.
CASES = {
    "heterogeneous": dict(
        drone_speeds=[5.0, 5.0, 7.5, 7.5, 3.0, 3.0, 5.0, 9.0],
        drone_sensing_ranges=[500.0, 300.0, 500.0, 300.0, 600.0, 500.0, 400.0, 500.0],
        drone_comm_ranges=[700.0, 700.0, 400.0, 900.0, 700.0, 500.0, 700.0, 700.0],
    ),
    "probabilistic_detection": dict(detection_model="probabilistic", detection_p0=0.6, detection_falloff=2.0),
    "false_alarms": dict(false_alarm_rate=1e-3),
    "log_distance": dict(radio="log_distance", tx_power_dbm=22.0, path_loss_ref_db=41.0, path_loss_ref_distance=1.5,
                         path_loss_exponent=2.9, shadowing_sigma_db=3.0, rx_threshold_dbm=-108.0),
    "probabilistic_radio": dict(radio="probabilistic", link_width=80.0),
    "join_and_battery": dict(drone_join_times=[0.0, 0.0, 0.0, 0.0, 200.0, 200.0, 450.0, 450.0], battery_time=900.0),
    "moving_targets": dict(targets=2, target_speed=3.0),
    "protocol_network": dict(network="protocol", hello_interval=1.0, jitter=0.1, neighbor_hold_time=4.0,
                             tc_interval=3.0, tc_hold_time=10.0, per_hop_delay=0.01, message_loss=0.2,
                             notify_retry_interval=0.5, dead_reckoning=True),
    "protocol_network_mprs": dict(network="protocol", tc_senders="mpr", message_loss=0.1, info="component"),
    "all": dict(
        drone_speeds=[5.0, 5.0, 7.5, 7.5, 3.0, 3.0, 5.0, 9.0],
        drone_join_times=[0.0] * 6 + [100.0, 100.0], battery_time=1500.0,
        detection_model="probabilistic", detection_p0=0.8, detection_falloff=1.0,
        false_alarm_rate=1e-3, radio="probabilistic", link_width=80.0, target_speed=2.0,
    ),
}


def test_every_realism_field_is_covered() -> None:
    realism = {f["name"]: f["default"] for f in engine.schema() if f["source"] == "realism"}
    changed = {k for case in CASES.values() for k, v in case.items() if v != realism.get(k, v)}
    assert set(realism) <= changed, sorted(set(realism) - changed)


def _scenario(name: str) -> swarmscout.Scenario:
    return swarmscout.Scenario(drones=DRONES, comm_range=700.0, **CASES[name])


def _replayed(env, runs: int) -> pd.DataFrame:  # noqa: ANN001
    rows = []
    for r in range(runs):
        env.reset(seed=SEED) if r == 0 else env.reset()
        while env.agents:
            env.step(env.planner_actions())
        rows.append(env.record())
    return pd.concat(rows, ignore_index=True)


@pytest.mark.parametrize("name", sorted(CASES))
def test_env_records_are_simulates_rows(name: str) -> None:
    sc = _scenario(name)
    want = swarmscout.simulate(sc, runs=RUNS, seed=SEED).reset_index(drop=True)
    if sc.targets > 1:  # simulate writes one row per target; an environment flies target 0's mission
        want = want[want["target"] == 0]
    got = _replayed(senv.parallel_env(sc), RUNS)
    pd.testing.assert_frame_equal(got, want.reset_index(drop=True), check_exact=True)


def test_false_alarms_after_the_notification_are_in_the_record() -> None:
    """The case that differed: the true notification before the false one (the episode ends
    at the first, the run of simulate at the second)."""
    sc = _scenario("false_alarms")
    want = swarmscout.simulate(sc, runs=RUNS, seed=SEED)
    later = want["t_false_notify"] > want["t_notify"]
    assert later.sum() >= 2, want[["t_notify", "t_false_notify"]]
    env = gymnasium.make(senv.ENV_ID, scenario=sc).unwrapped
    for run in np.flatnonzero(later.to_numpy()):
        obs, info = env.reset(seed=SEED, options={"run": int(run)})
        steps, terminated = 0, False
        while True:
            obs, reward, terminated, truncated, info = env.step(info["planner_headings"])
            steps += 1
            if terminated or truncated:
                break
        assert terminated and reward >= 1.0  # ended by the true notification, rewarded for it
        rec = env.record()
        assert math.isfinite(rec["t_false_notify"].iloc[0])
        pd.testing.assert_frame_equal(rec, want.iloc[[run]].reset_index(drop=True), check_exact=True)


def test_vector_env_ends_each_episode_once_under_false_alarms() -> None:
    """The vector env ends each mission at its true notification, once, and restarts it at the
    next step (not again at the false notification): each ended episode is simulate's run."""
    sc = _scenario("false_alarms")
    n_envs, per_env = 3, 3
    want = {s: swarmscout.simulate(sc, runs=per_env, seed=s) for s in range(SEED, SEED + n_envs)}
    v = senv.vector_env(n_envs, scenario=sc, threads=2)
    _, info = v.reset(seed=SEED)
    ended: dict[int, list[int]] = {e: [] for e in range(n_envs)}
    while min(len(x) for x in ended.values()) < per_env:
        eps = v.episodes()
        _, _, te, tr, info = v.step(info["planner_headings"])
        for e in np.flatnonzero(te | tr):
            seed, run = eps[e]
            ended[e].append(run)
            row = swarmscout.simulate(sc, runs=1, seed=int(seed), first_run=int(run)).iloc[0]
            assert bool(te[e]) == bool(np.isfinite(row["t_notify"]))
            assert np.array_equal(info["t_notify"][e], row["t_notify"], equal_nan=True)
    for e, runs in ended.items():
        assert runs == list(range(len(runs))), (e, runs)
    # some of these episodes had their false alarm after the true notification
    assert sum(int((w["t_false_notify"] > w["t_notify"]).sum()) for w in want.values()) >= 1
