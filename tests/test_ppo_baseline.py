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


def test_policy_starts_as_the_cmaes_policy_and_is_rotation_equivariant(ex):
    """With its MLP at zero the policy's mean heading is the CMA-ES policy's; rotating every
    observed vector rotates the mean (the scalars it weighs do not change)."""
    import jax.numpy as jnp

    env, obs = _midway()
    per = ex.PerDrone(env)
    models = ex.make_models(per.single_observation_space, per.single_action_space, None, np.asarray(THETA), 8, -0.5)
    policy = models["policy"]
    got = ex.policy_headings(policy, obs)
    want = ex.learn_planner.headings(np.tile(np.asarray(THETA), (obs.shape[0], 1)), obs)
    assert np.allclose(np.cos(got), np.cos(want), atol=1e-4) and np.allclose(np.sin(got), np.sin(want), atol=1e-4)

    # a random MLP (not zero), then a rotation of every vector by 0.7 rad
    rng = np.random.default_rng(1)
    import jax

    policy.state_dict = policy.state_dict.replace(params=jax.tree_util.tree_map(
        lambda p: jnp.asarray(rng.normal(0, 0.5, p.shape), p.dtype), policy.state_dict.params))
    flat = obs.reshape(-1, obs.shape[-1]).astype(np.float32)
    c, s = np.cos(0.7), np.sin(0.7)

    def rot(v):
        return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], -1)

    turned = flat.copy()
    turned[:, 2:4], turned[:, 4:6] = rot(flat[:, 2:4]), rot(flat[:, 4:6])
    nb = turned[:, 11:].reshape(len(flat), -1, 7)
    nb[..., 1:3], nb[..., 3:5] = rot(nb[..., 1:3]), rot(nb[..., 3:5])
    turned[:, 11:] = nb.reshape(len(flat), -1)
    v0 = np.asarray(policy.act({"observations": jnp.asarray(flat)}, role="policy")[1]["mean_actions"])
    v1 = np.asarray(policy.act({"observations": jnp.asarray(turned)}, role="policy")[1]["mean_actions"])
    assert np.abs(v0).max() > 0.1
    assert np.allclose(v1, rot(v0), atol=1e-4)


def test_short_training_run_and_evaluation(ex, tmp_path):
    policy, seconds, outcomes = ex.train(4, 120.0, 40, 8, 0, tmp_path, np.asarray(THETA), hidden=8, rollouts=20,
                                         log=lambda *_: None)
    assert outcomes["ended"] > 0 and 0 <= outcomes["notified"] <= outcomes["ended"]
    ev = ex.evaluate(policy, 4, 120.0, 20, seed=5)
    assert ev["runs"] == 20 and ev["lo"] <= ev["p_success"] <= ev["hi"]
    # the same seed gives the same policy: the training is deterministic
    again, *_ = ex.train(4, 120.0, 40, 8, 0, tmp_path, np.asarray(THETA), hidden=8, rollouts=20, log=lambda *_: None)
    _, obs = _midway(drones=4)
    assert np.array_equal(ex.policy_headings(policy, obs), ex.policy_headings(again, obs))
