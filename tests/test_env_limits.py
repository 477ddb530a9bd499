"""The environments and Mission refuse, with a clear error, what simulate refuses: thread
counts, sizes, seeds and runs past the last, t_d > T; and take numpy integers like seeds."""

from __future__ import annotations

import time

import numpy as np
import pytest

import swarmscout as ss
from swarmscout import env as E
from swarmscout.errors import RequestTooLarge, ScenarioError, SwarmscoutError


def test_vector_env_threads_are_limited_like_simulate() -> None:
    t0 = time.monotonic()
    with pytest.raises(RequestTooLarge, match="threads"):
        E.SearchVectorEnv(4, drones=3, threads=10**6)
    assert time.monotonic() - t0 < 5


@pytest.mark.parametrize("kwargs", [dict(num_envs=10**12), dict(num_envs=2, neighbours=10**12),
                                    dict(num_envs=2, headings=10**12, action="discrete")])
def test_vector_env_sizes_are_refused_before_allocating(kwargs: dict) -> None:
    n = kwargs.pop("num_envs")
    with pytest.raises(RequestTooLarge, match="in memory"):
        E.SearchVectorEnv(n, drones=3, **kwargs)


def test_parallel_env_neighbours_refused_before_allocating() -> None:
    with pytest.raises(RequestTooLarge, match="neighbours"):
        E.parallel_env(drones=3, neighbours=10**12)


def test_vector_seed_past_the_last_is_refused() -> None:
    v = E.SearchVectorEnv(2, drones=3)
    with pytest.raises(ScenarioError, match="goes past"):
        v.reset(seed=ss.scenario.MAX_SEED)
    v.reset(seed=ss.scenario.MAX_SEED - 1)
    assert [s for s, _ in v.episodes()] == [ss.scenario.MAX_SEED - 1, ss.scenario.MAX_SEED]


@pytest.mark.parametrize("make", [lambda: E.parallel_env(drones=3), lambda: E.SearchEnv(drones=3)])
def test_next_run_past_the_last_is_refused(make) -> None:
    e = make()
    e.reset(seed=1, options={"run": ss.scenario.MAX_SEED})
    with pytest.raises(ScenarioError, match="run"):
        e.reset()


def test_mission_run_past_the_last_is_refused() -> None:
    with pytest.raises(ScenarioError):
        ss.Mission(ss.Scenario(drones=3), seed=1, run=ss.scenario.MAX_SEED)


def test_mission_huge_increments_run_to_the_end() -> None:
    sc = ss.Scenario(drones=3, mission_time=60)
    m = ss.Mission(sc, seed=1)
    m.step(increments=2**80)
    assert m.done
    ref = ss.Mission(sc, seed=1)
    ref.run()
    assert m.record().equals(ref.record())


def test_mission_takes_numpy_integers_not_bools() -> None:
    sc = ss.Scenario(drones=3, mission_time=60)
    a, b = ss.Mission(sc, seed=1, target=np.int64(0)), ss.Mission(sc, seed=1)
    a.step(increments=np.int32(7))
    b.step(increments=7)
    assert a.time == b.time > 0
    with pytest.raises(ScenarioError, match="increments"):
        a.step(increments=np.bool_(True))
    with pytest.raises(ScenarioError, match="increments"):
        a.step(increments=True)
    with pytest.raises(ScenarioError, match="target"):
        ss.Mission(sc, seed=1, target=True)


@pytest.mark.parametrize("make", [lambda **k: E.parallel_env(**k), lambda **k: E.SearchEnv(**k),
                                  lambda **k: E.SearchVectorEnv(2, **k), lambda **k: ss.Mission(ss.Scenario(
                                      **{x: k[x] for x in ("drones", "mission_time", "target_start")}),
                                      target_duration=k["target_duration"])])
def test_td_longer_than_the_mission_is_refused_like_simulate(make) -> None:
    k = dict(drones=3, mission_time=60, target_start="uniform", target_duration=100)
    with pytest.raises(ScenarioError, match="longer than mission_time") as simulate_err:
        ss.simulate(ss.Scenario(drones=3, mission_time=60, target_start="uniform"), runs=1, target_durations=[100])
    with pytest.raises(ScenarioError) as err:
        make(**k)
    assert str(err.value) == str(simulate_err.value)
    assert isinstance(err.value, SwarmscoutError)
