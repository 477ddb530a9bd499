"""The learning environments' actions as float32 policies give them: headings within float32
rounding of +-pi taken as +-pi, the normalised ``action="unit"`` (heading / pi in a float32
Box [-1, 1]) through the API checkers without a warning, its exact replay of the planner; and
the rendered frames, titled with who steers."""

from __future__ import annotations

import math
import warnings

import gymnasium
import numpy as np
import pandas as pd
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import swarmscout
import swarmscout.env as senv
from swarmscout.errors import ActionError

SMALL = dict(drones=5, mission_time=120)
PI32 = float(np.float32(math.pi))


def test_float32_pi_is_taken_as_pi_everywhere():
    """+-float32(pi), just outside [-pi, pi] in float64, steers exactly as +-pi, in the
    PettingZoo, team and vector environments."""
    assert PI32 > math.pi
    edge = np.array([PI32, -PI32, PI32, 0.5, -PI32])
    exact = np.clip(edge, -math.pi, math.pi)
    par = [senv.parallel_env(**SMALL) for _ in range(2)]
    team = [gymnasium.make(senv.ENV_ID, **SMALL).unwrapped for _ in range(2)]
    vec = [senv.vector_env(2, threads=1, **SMALL) for _ in range(2)]
    for env in par + team + vec:
        env.reset(seed=3)
    for _ in range(4):
        got = par[0].step({a: np.float32(edge[i]) for i, a in enumerate(par[0].agents)})[0]
        want = par[1].step({a: np.array([exact[i]]) for i, a in enumerate(par[1].agents)})[0]
        assert all(np.array_equal(got[a], want[a]) for a in got)
        assert np.array_equal(team[0].step(edge.astype(np.float32))[0], team[1].step(exact)[0])
        assert np.array_equal(vec[0].step(np.tile(edge, (2, 1)))[0], vec[1].step(np.tile(exact, (2, 1)))[0])
    assert par[0].record().equals(par[1].record())


def test_every_form_of_a_pettingzoo_action_steers_the_same():
    """Float64 and float32 arrays of one heading (read without numpy's shape discovery),
    0-d arrays, numpy scalars and Python floats (converted by numpy) give the same steps, bit
    for bit, float32(pi) included; the step's dicts are new objects each step."""
    edge = np.array([PI32, -0.25, 1.0, 0.5, -PI32], np.float32).astype(np.float64)
    forms = [lambda h: np.array([h]), lambda h: np.array([h], np.float32), lambda h: np.array(h),
             lambda h: np.float64(h), float]
    envs = [senv.parallel_env(**SMALL) for _ in forms]
    for env in envs:
        env.reset(seed=5)
    previous = None
    for k in range(6):
        heads = np.roll(edge, k)
        out = [env.step({a: form(heads[i]) for i, a in enumerate(env.agents)}) for env, form in zip(envs, forms)]
        for got in out[1:]:
            assert all(np.array_equal(got[0][a], out[0][0][a]) for a in got[0])
            assert got[1:4] == out[0][1:4] and got[4] == out[0][4]
        if previous is not None:
            assert all(x is not y for x, y in zip(out[0], previous))
        out[0][1]["drone_0"], out[0][2]["drone_0"] = 99.0, True  # a caller's change stays its own
        previous = out[0]
        assert envs[0].step({a: np.array([0.0]) for a in envs[0].agents})[1]["drone_0"] != 99.0
        assert not envs[0]._false["drone_0"]
        for env in envs[1:]:
            env.step({a: np.array([0.0]) for a in env.agents})
    frames = [env.record() for env in envs]
    assert all(f.equals(frames[0]) for f in frames[1:])


@pytest.mark.parametrize("make", [lambda: senv.parallel_env(**SMALL), lambda: senv.vector_env(2, **SMALL),
                                  lambda: gymnasium.make(senv.ENV_ID, **SMALL).unwrapped])
def test_beyond_float32_pi_is_refused_with_the_exact_range(make):
    env = make()
    env.reset(seed=0)
    beyond = np.nextafter(PI32, 4.0)
    n = SMALL["drones"]
    a = np.zeros((2, n)) if isinstance(env, senv.SearchVectorEnv) else np.zeros(n)
    a.flat[1] = beyond
    if isinstance(env, senv.SearchParallelEnv):
        def step(x):
            return env.step({ag: np.array([x[i]]) for i, ag in enumerate(env.agents)})
    else:
        step = env.step
    with pytest.raises(ActionError) as err:
        step(a)
    text = str(err.value)
    assert repr(float(beyond)) in text  # the value with every digit, not as "pi"
    assert "[-3.141592653589793, 3.141592653589793]" in text and repr(PI32) in text


UNIT = dict(action="unit", **SMALL)


def test_unit_action_spaces():
    env = senv.parallel_env(**UNIT)
    box = env.action_space("drone_0")
    assert isinstance(box, gymnasium.spaces.Box) and box.dtype == np.float32 and box.shape == (1,)
    assert box.low.tolist() == [-1.0] and box.high.tolist() == [1.0]
    team = gymnasium.make(senv.ENV_ID, **UNIT).unwrapped
    assert team.action_space == gymnasium.spaces.Box(-1.0, 1.0, (5,), np.float32)
    vec = senv.vector_env(3, **UNIT)
    assert vec.single_action_space == team.action_space and vec.action_space.shape == (3, 5)


def test_unit_actions_pass_the_checkers_without_a_warning():
    """Gymnasium's check_env and PettingZoo's parallel_api_test, every warning an error (the
    continuous headings' Box draws the "not normalised" advice; the unit Box does not)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gymnasium.make(senv.ENV_ID, render_mode="rgb_array", action="unit", drones=4,
                                 mission_time=60).unwrapped)
        parallel_api_test(senv.parallel_env(**UNIT), num_cycles=200)
    with pytest.warns(UserWarning, match="normalized"):
        check_env(gymnasium.make(senv.ENV_ID, drones=4, mission_time=60).unwrapped)


def test_unit_action_is_heading_over_pi():
    unit = gymnasium.make(senv.ENV_ID, **UNIT).unwrapped
    rad = gymnasium.make(senv.ENV_ID, **SMALL).unwrapped
    unit.reset(seed=2)
    rad.reset(seed=2)
    rng = np.random.default_rng(0)
    for _ in range(10):
        u = rng.uniform(-1, 1, 5).astype(np.float32)
        u[0] = np.float32(-1.0)
        assert np.array_equal(unit.step(u)[0], rad.step(u.astype(np.float64) * math.pi)[0])
    for bad in [np.full(5, 1.0001), np.r_[0, 0, np.nan, 0, 0], np.full(5, -2.0)]:
        with pytest.raises(ActionError, match=r"unit action in \[-1, 1\]"):
            unit.step(bad)


@pytest.mark.parametrize("planner", ["coverage", "detect_then_deliver"])
def test_unit_replay_of_the_planner_gives_simulate_records(planner):
    """heading / pi played back in the unit mode gives exactly simulate's records (PettingZoo
    env) and the same steps as the headings themselves (vector env)."""
    sc = swarmscout.Scenario(planner=planner, drones=6, mission_time=600)
    runs, seed = 6, 11
    want = swarmscout.simulate(sc, runs=runs, seed=seed)
    env = senv.parallel_env(sc, action="unit")
    rows = []
    for r in range(runs):
        env.reset(seed=seed) if r == 0 else env.reset()
        while env.agents:
            acts = env.planner_actions()
            assert all(abs(float(v[0])) <= 1.0 for v in acts.values())
            env.step(acts)
        rows.append(env.record())
    pd.testing.assert_frame_equal(pd.concat(rows, ignore_index=True), want.reset_index(drop=True), check_exact=True)
    vu, vr = senv.vector_env(3, sc, action="unit", threads=1), senv.vector_env(3, sc, threads=1)
    vu.reset(seed=4)
    vr.reset(seed=4)
    for _ in range(50):
        a = vr.planner_actions()
        assert np.array_equal(vu.planner_actions(), a / math.pi)
        got, exp = vu.step(vu.planner_actions()), vr.step(a)
        assert all(np.array_equal(g, e) for g, e in zip(got[:4], exp[:4]))


def test_rendered_frames_change_and_name_who_steers():
    env = senv.parallel_env(render_mode="rgb_array", drones=26, mission_time=200)
    env.reset(seed=1)
    frames = []
    for _ in range(3):
        env.step(env.planner_actions())
        frames.append(env.render())
    for f in frames:
        assert f.dtype == np.uint8 and f.ndim == 3 and f.shape[2] == 3
    assert frames[0].shape == frames[1].shape and not np.array_equal(frames[0], frames[1])
    title = env._frames.scene.ax.get_title()
    assert title.startswith("steered by the coverage planner") and "26 drones" in title
    env.step({a: np.array([0.25]) for a in env.agents})  # not the planner's headings
    after = env.render()
    assert env._frames.scene.ax.get_title().startswith("steered by the agents")
    assert not np.array_equal(after, frames[-1])
    env.reset()
    env.render()
    assert "no step yet" in env._frames.scene.ax.get_title()
    env.close()
    team = gymnasium.make(senv.ENV_ID, render_mode="rgb_array", planner="connectivity", action="unit",
                          drones=4, mission_time=60).unwrapped
    team.reset(seed=0)
    team.step(team.planner_action())
    team.render()
    assert team._frames.scene.ax.get_title().startswith("steered by the connectivity planner")
