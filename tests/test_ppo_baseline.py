"""The PPO baseline (examples/ppo_baseline.py): its per-drone view of the vector env, its policy
started at the CMA-ES policy, and a short training run with skrl's JAX backend."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import swarmscout.env as senv

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ppo_baseline.py"
# the CMA-ES policy learned for 26 drones and t_d = 300 s (docs/rl.md)
THETA = [3.612, 1.233, 1.458, 0.712, 0.026, -0.781, 0.060, -0.286, -0.692, -2.116, -0.788, -0.923, -0.112, -0.292,
         0.017, -1.311, 0.485, -0.846, -0.935, 0.255, -0.274, -0.396, 0.743, 0.139]


@pytest.fixture(scope="module")
def ex():
    spec = importlib.util.spec_from_file_location("ppo_baseline", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _midway(drones=6, missions=3, steps=20):
    env = senv.vector_env(missions, drones=drones, mission_time=300)
    obs, _ = env.reset(seed=7)
    for _ in range(steps):
        obs, *_ = env.step(env.planner_actions())
    return env, obs


def test_per_drone_view_steers_each_drone_by_its_direction(ex):
    per = ex.PerDrone(senv.vector_env(2, drones=3, mission_time=100))
    ref = senv.vector_env(2, drones=3, mission_time=100)
    assert per.num_envs == 6 and per.single_observation_space.shape == (ref.spec_.obs_dim,)
    obs, _ = per.reset(seed=3)
    want, _ = ref.reset(seed=3)
    assert np.array_equal(obs, want.reshape(6, -1))
    rng = np.random.default_rng(0)
    for _ in range(60):
        heading = rng.uniform(-np.pi, np.pi, (2, 3))
        scale = rng.uniform(0.1, 5.0, (2, 3, 1))
        vec = (scale * np.stack([np.cos(heading), np.sin(heading)], -1)).astype(np.float32)
        o, r, te, tr, _ = per.step(vec.reshape(6, 2))
        wo, wr, wte, wtr, _ = ref.step(np.arctan2(vec[..., 1].astype(np.float64), vec[..., 0].astype(np.float64)))
        assert np.array_equal(o, wo.reshape(6, -1))
        assert np.array_equal(r, np.repeat(wr, 3)) and np.array_equal(te, np.repeat(wte, 3))
        assert np.array_equal(tr, np.repeat(wtr, 3))


def _rot(v, angle=0.7):
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], -1)


def test_policy_starts_as_the_cmaes_policy_or_the_reference(ex):
    """With its MLP at zero the policy's mean heading is the CMA-ES policy's, or with the
    reference start the planner's own heading."""
    env, obs = _midway()
    per = ex.PerDrone(env)
    policy = ex.make_models(per.single_observation_space, per.single_action_space, None,
                            ex.start_theta(np.asarray(THETA), False), 8, -0.5)["policy"]
    v = ex.policy_actions(policy, obs.reshape(-1, obs.shape[-1]))
    got = np.arctan2(v[:, 1], v[:, 0]).reshape(obs.shape[:2])
    want = ex.learn_planner.headings(np.tile(np.asarray(THETA), (obs.shape[0], 1)), obs)
    assert np.allclose(np.cos(got), np.cos(want), atol=1e-4) and np.allclose(np.sin(got), np.sin(want), atol=1e-4)

    per = ex.per_drone_env(3, 6, 300.0, "detect_then_deliver")
    assert per.single_observation_space.shape == (env.spec_.obs_dim + 2,)
    policy = ex.make_models(per.single_observation_space, per.single_action_space, None, ex.start_theta(None, True),
                            8, -0.5)["policy"]
    o, info = per.reset(seed=7)
    for _ in range(8):
        v = ex.policy_actions(policy, o)
        planned = info["planner_headings"].reshape(-1)
        assert np.allclose(np.arctan2(v[:, 1], v[:, 0]), planned, atol=1e-5)
        o, _, _, _, info = per.step(v)


def test_policy_is_rotation_equivariant(ex):
    """Rotating every vector a drone observes rotates the policy's mean (the scalars it weighs
    do not change), with a random (not zero) MLP and the reference heading."""
    import jax
    import jax.numpy as jnp

    per = ex.per_drone_env(3, 6, 300.0, "detect_then_deliver")
    o, _ = per.reset(seed=7)
    for _ in range(20):
        o, *_ = per.step(np.ones((per.num_envs, 2), np.float32))
    policy = ex.make_models(per.single_observation_space, per.single_action_space, None,
                            ex.start_theta(np.asarray(THETA), False), 8, -0.5)["policy"]
    rng = np.random.default_rng(1)
    policy.state_dict = policy.state_dict.replace(params=jax.tree_util.tree_map(
        lambda p: jnp.asarray(rng.normal(0, 0.5, p.shape), p.dtype), policy.state_dict.params))
    turned = o.copy()
    for i in (2, 4, o.shape[1] - 2):
        turned[:, i:i + 2] = _rot(o[:, i:i + 2])
    k = (o.shape[1] - 13) // 7
    nb = turned[:, 11:11 + 7 * k].reshape(len(o), k, 7)
    nb[..., 1:3], nb[..., 3:5] = _rot(nb[..., 1:3]), _rot(nb[..., 3:5])
    turned[:, 11:11 + 7 * k] = nb.reshape(len(o), -1)
    v0, v1 = ex.policy_actions(policy, o), ex.policy_actions(policy, turned)
    assert np.abs(v0).max() > 0.1 and (o[:, 11::7][:, :k] > 0).any()  # some drones have neighbours
    assert np.allclose(v1, _rot(v0), atol=1e-4)


def test_short_training_run_and_evaluation(ex, tmp_path):
    policy, seconds, outcomes = ex.train(4, 120.0, 20, 8, 0, tmp_path, ex.start_theta(None, True),
                                         "detect_then_deliver", hidden=8, rollouts=10, log=lambda *_: None)
    assert outcomes["ended"] > 0 and 0 <= outcomes["notified"] <= outcomes["ended"]
    ev = ex.evaluate(policy, 4, 120.0, 20, seed=5, reference="detect_then_deliver")
    assert ev["runs"] == 20 and ev["lo"] <= ev["p_success"] <= ev["hi"]
