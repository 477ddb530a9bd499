"""The learning environments (swarmscout.env): the PettingZoo and Gymnasium API checkers,
determinism, the native vector env against single envs, the planner's headings played back
against simulate, the observation's meaning, rewards, bad actions and rendering."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pandas as pd
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test, parallel_seed_test

import swarmscout
import swarmscout.env as senv
from swarmscout import engine
from swarmscout.errors import ActionError, EngineError, ScenarioError

SMALL = dict(drones=5, mission_time=120)


def test_parallel_api():
    parallel_api_test(senv.parallel_env(**SMALL), num_cycles=200)
    parallel_api_test(senv.parallel_env(action="discrete", headings=6, **SMALL), num_cycles=200)


def test_parallel_seed():
    parallel_seed_test(lambda: senv.parallel_env(**SMALL), num_cycles=100)
    parallel_seed_test(lambda: senv.parallel_env(action="discrete", **SMALL), num_cycles=100)


# the action is a heading in [-pi, pi] rad, as documented: the checker's advice to normalise a
# Box to [-1, 1] is a warning, let through; any other warning still fails the test
@pytest.mark.filterwarnings("default:.*symmetric and normalized space:UserWarning")
@pytest.mark.parametrize("action", ["continuous", "discrete"])
def test_gymnasium_check_env(action):
    env = gymnasium.make(senv.ENV_ID, action=action, render_mode="rgb_array", drones=4, mission_time=60)
    check_env(env.unwrapped)
    assert env.observation_space.shape == (4, 39)


def test_registered_vector_entry_point():
    v = gymnasium.make_vec(senv.ENV_ID, num_envs=3, vectorization_mode="vector_entry_point", **SMALL)
    assert isinstance(v, senv.SearchVectorEnv) and v.num_envs == 3


def _random_actions(space, rng, steps):
    return [rng.uniform(-math.pi, math.pi, space.shape) for _ in range(steps)]


def test_vector_env_equals_single_envs():
    """A vector env of N missions gives, bit for bit, what N single envs give, autoresets
    included (missions short enough to end several times)."""
    n_envs, kw = 4, dict(drones=5, mission_time=30, comm_range=600.0)
    vec = senv.vector_env(n_envs, threads=2, **kw)
    sync = gymnasium.vector.SyncVectorEnv([lambda: gymnasium.make(senv.ENV_ID, **kw) for _ in range(n_envs)],
                                          autoreset_mode=gymnasium.vector.AutoresetMode.NEXT_STEP)
    o1, i1 = vec.reset(seed=11)
    o2, i2 = sync.reset(seed=11)
    assert np.array_equal(o1, o2) and np.array_equal(i1["planner_headings"], i2["planner_headings"])
    rng = np.random.default_rng(0)
    ends = 0
    for a in _random_actions(vec.action_space, rng, 60):
        r1, r2 = vec.step(a), sync.step(a)
        for x, y in zip(r1[:4], r2[:4]):
            assert np.array_equal(x, y)
        assert np.array_equal(r1[4]["planner_headings"], r2[4]["planner_headings"])
        ends += int(r1[2].sum() + r1[3].sum())
    assert ends >= n_envs  # every mission ended at least once (15 steps each)
    assert [s for s, _ in vec.episodes()] == [11, 12, 13, 14]


def test_vector_env_any_thread_count():
    kw = dict(drones=8, mission_time=200)
    runs = []
    for threads in (1, 2, 3):
        v = senv.vector_env(7, threads=threads, **kw)
        obs, _ = v.reset(seed=5)
        rng = np.random.default_rng(1)
        out = [obs]
        for a in _random_actions(v.action_space, rng, 40):
            o, r, te, tr, _ = v.step(a)
            out += [o, r, te, tr]
        runs.append(out)
    for other in runs[1:]:
        assert all(np.array_equal(x, y) for x, y in zip(runs[0], other))


def test_reset_seed_fixes_the_episode():
    env = gymnasium.make(senv.ENV_ID, **SMALL).unwrapped
    rng = np.random.default_rng(3)
    acts = _random_actions(env.action_space, rng, 20)
    traj = []
    for _ in range(2):
        traj.append([env.reset(seed=9)[0]] + [env.step(a)[0] for a in acts])
    assert all(np.array_equal(x, y) for x, y in zip(*traj))
    env.reset(seed=10)
    assert env.episode == (10, 0)
    env.reset()
    assert env.episode == (10, 1)


@pytest.mark.parametrize("planner", ["coverage", "connectivity", "detect_then_deliver"])
def test_planner_replay_gives_simulate_records(planner):
    """Playing back the built-in planner's headings gives exactly simulate's records."""
    sc = swarmscout.Scenario(planner=planner, drones=6, mission_time=900)
    runs, seed = 12, 21
    want = swarmscout.simulate(sc, runs=runs, seed=seed)
    env = senv.parallel_env(sc)
    rows = []
    for r in range(runs):
        env.reset(seed=seed) if r == 0 else env.reset()
        assert env.episode == (seed, r)
        while env.agents:
            env.step(env.planner_actions())
        rows.append(env.record())
    got = pd.concat(rows, ignore_index=True)
    pd.testing.assert_frame_equal(got, want.reset_index(drop=True), check_exact=True)
    assert got["t_notify"].notna().any()  # some runs notify, so detection and delivery are replayed


def test_team_env_replay_and_info():
    sc = swarmscout.Scenario(planner="connectivity", drones=10, mission_time=600)
    env = gymnasium.make(senv.ENV_ID, scenario=sc).unwrapped
    obs, info = env.reset(seed=4)
    done = False
    while not done:
        assert np.array_equal(env.planner_action(), info["planner_headings"])
        obs, rew, te, tr, info = env.step(info["planner_headings"])
        done = te or tr
    want = swarmscout.simulate(sc, runs=1, seed=4)
    pd.testing.assert_frame_equal(env.record(), want, check_exact=True)


def test_neighbour_slots_are_the_nearest_within_range():
    """The neighbour features against positions from the engine, recomputed in numpy."""
    k = 3
    env = senv.parallel_env(drones=12, mission_time=400, comm_range=500.0, neighbours=k)
    env.reset(seed=2)
    rng = np.random.default_rng(0)
    checked = 0
    for step in range(60):
        obs = env._m.obs[0]
        snap = env._m.v.snapshot(0)
        p = np.stack([snap["x"], snap["y"]], -1)
        hops = snap["hops"]
        n = len(p)
        for i in range(n):
            d = np.hypot(*(p - p[i]).T)
            d[i] = np.inf
            near = [j for j in np.lexsort((np.arange(n), d)) if d[j] <= 500.0][:k]
            slots = obs[i, 11:].reshape(k, 7)
            assert slots[:, 0].sum() == len(near)
            for s, j in enumerate(near):
                assert np.allclose(slots[s, 1:3], (p[j] - p[i]) / 500.0, atol=1e-6)
                assert slots[s, 5] == (hops[j] >= 0)
            assert np.all(slots[len(near):] == 0)
            assert obs[i, 7] == (hops[i] >= 0) and math.isclose(obs[i, 8], max(hops[i], 0) / n, abs_tol=1e-7)
            checked += len(near)
        env.step({a: rng.uniform(-math.pi, math.pi, 1) for a in env.agents})
        if not env.agents:
            break
    assert checked > 0


def test_rewards_default_and_configured():
    sc = swarmscout.Scenario(drones=6, mission_time=900)
    for rewards, want in [(None, senv.DEFAULT_REWARDS), ({"notify": 5.0, "step": 0.0},
                                                         {**senv.DEFAULT_REWARDS, "notify": 5.0, "step": 0.0})]:
        env = gymnasium.make(senv.ENV_ID, scenario=sc, rewards=rewards).unwrapped
        total, steps, detected = 0.0, 0, False
        for run in range(6):
            _, info = env.reset(seed=1) if run == 0 else env.reset()
            done = False
            while not done:
                _, r, te, tr, info = env.step(info["planner_headings"])
                total += r
                steps += 1
                done = te or tr
            rec = env.record().iloc[0]
            if not math.isnan(rec["t_notify"]):
                assert te and not tr
                detected = True
            else:
                assert tr and not te
        recs = swarmscout.simulate(sc, runs=6, seed=1)
        k_notify = int(recs["t_notify"].notna().sum())
        k_detect = int(recs["t_detect"].notna().sum())
        expect = k_notify * want["notify"] + k_detect * want["detect"] + steps * want["step"]
        assert detected and math.isclose(total, expect, rel_tol=1e-9, abs_tol=1e-9)


def test_bad_actions_are_clear_errors():
    env = senv.parallel_env(**SMALL)
    with pytest.raises(ActionError, match="reset"):
        env.step({a: np.zeros(1) for a in env.possible_agents})
    env.reset(seed=0)
    ok = {a: np.zeros(1) for a in env.agents}
    for bad, match in [
        ({**ok, "drone_2": np.array([np.nan])}, "drone_2.*nan.*pi"),
        ({**ok, "drone_1": np.array([4.0])}, "drone_1.*4.0.*pi"),
        ({**ok, "drone_0": np.zeros(2)}, "shape"),
        ({a: ok[a] for a in list(ok)[1:]}, "no action for drone_0"),
        ({**ok, "drone_9": np.zeros(1)}, "unknown agents drone_9"),
        ({**ok, "drone_3": "north"}, "heading"),
    ]:
        with pytest.raises(ActionError, match=match):
            env.step(bad)
    team = gymnasium.make(senv.ENV_ID, **SMALL).unwrapped
    team.reset(seed=0)
    for bad in [np.zeros(4), np.full(5, np.inf), np.full((5, 2), 0.1), np.r_[0, 0, -3.5, 0, 0]]:
        with pytest.raises(ActionError):
            team.step(bad)
    disc = gymnasium.make(senv.ENV_ID, action="discrete", headings=4, **SMALL).unwrapped
    disc.reset(seed=0)
    for bad in [np.array([0, 1, 2, 3, 4]), np.array([0.5, 0, 0, 0, 0]), np.array([-1, 0, 0, 0, 0])]:
        with pytest.raises(ActionError, match="heading index"):
            disc.step(bad)
    vec = senv.vector_env(3, **SMALL)
    vec.reset(seed=0)
    a = np.zeros((3, 5))
    a[2, 4] = np.nan
    with pytest.raises(ActionError, match="drone 4 of environment 2"):
        vec.step(a)
    with pytest.raises(ActionError, match="shape"):
        vec.step(np.zeros((2, 5)))


def test_episode_end_and_bad_options():
    env = gymnasium.make(senv.ENV_ID, drones=3, mission_time=10).unwrapped
    env.reset(seed=1)  # (run 0 of seed 0 has its target at the launch point: found at once)
    ends = [env.step(np.zeros(3))[2:4] for _ in range(5)]
    assert ends[-1] == (False, True) and all(e == (False, False) for e in ends[:-1])
    with pytest.raises(ActionError, match="over"):
        env.step(np.zeros(3))
    for kw, match in [(dict(action="angles"), "action"), (dict(neighbours=-1), "neighbours"),
                      (dict(headings=1, action="discrete"), "headings"), (dict(rewards={"found": 1.0}), "found"),
                      (dict(drones=0), "drones"), (dict(render_mode="window"), "render_mode")]:
        with pytest.raises(ScenarioError, match=match):
            senv.parallel_env(**kw)
    with pytest.raises(EngineError, match="static"):
        senv.parallel_env(planner="static")


def test_render_rgb_and_headless_human(monkeypatch):
    env = senv.parallel_env(render_mode="rgb_array", drones=4, mission_time=40)
    env.reset(seed=1)
    for _ in range(3):
        env.step(env.planner_actions())
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3 and img.std() > 0
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    human = senv.parallel_env(render_mode="human", drones=4, mission_time=40)
    human.reset(seed=1)
    human.step(human.planner_actions())
    assert human.render() is None


def test_vector_infos_on_episode_end():
    sc = swarmscout.Scenario(drones=6, mission_time=600)
    v = senv.vector_env(4, scenario=sc)
    _, info = v.reset(seed=[3, 3, 3, 3])
    ended_at = [None] * 4
    t_notify = [None] * 4
    for step in range(300):
        _, _, te, tr, info = v.step(info["planner_headings"])
        for e in np.flatnonzero(te | tr):
            if ended_at[e] is None:
                ended_at[e], t_notify[e] = step, info["t_notify"][e]
        if all(x is not None for x in ended_at):
            break
    want = swarmscout.simulate(sc, runs=1, seed=3)["t_notify"].iloc[0]
    assert len(set(ended_at)) == 1  # four copies of one run
    assert all(x == want or (math.isnan(x) and math.isnan(want)) for x in t_notify)


def test_documented_layout_is_the_engines():
    env = senv.vector_env(2, drones=3, neighbours=2)
    assert (senv.OWN_FEATURES, senv.NEIGHBOUR_FEATURES) == engine.observation_features()
    assert senv.DEFAULT_REWARDS == engine.default_rewards()
    assert env._m.v.layout() == (len(senv.OWN_FEATURES), len(senv.NEIGHBOUR_FEATURES))
    features = senv.OWN_FEATURES + senv.NEIGHBOUR_FEATURES * 2
    space = env.single_observation_space
    assert (space.low == np.array([f[2] for f in features], np.float32)).all()
    assert (space.high == np.array([f[3] for f in features], np.float32)).all()
    assert len(senv.feature_names(2)) == env._m.v.obs_dim == env.single_observation_space.shape[1] == 11 + 2 * 7
