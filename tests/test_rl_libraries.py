"""The reinforcement-learning libraries users bring, run for real on the environments:
Gymnasium's own vector environments, SuperSuit's vector recipe, the flattened team
observation, and a short PPO training with skrl's JAX backend on the native vector env.
Their packages are the `train` extra, installed by `make dev`."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest

import swarmscout
import swarmscout.env as senv
from swarmscout.errors import ScenarioError

SMALL = {"drones": 4, "mission_time": 60.0}


def make_team_env() -> gymnasium.Env:
    """A module-level factory: AsyncVectorEnv pickles the factories to its worker processes."""
    return gymnasium.make(senv.ENV_ID, **SMALL)


def make_flat_team_env() -> gymnasium.Env:
    return gymnasium.make(senv.ENV_ID, observation="flat", **SMALL)


def _planner_rollout(venv: gymnasium.vector.VectorEnv, steps: int) -> list[tuple]:
    """Steps ``venv`` with each mission's planner headings; returns every step's outputs."""
    obs, info = venv.reset(seed=3)
    out = [(obs,)]
    for _ in range(steps):
        obs, rew, term, trunc, info = venv.step(np.asarray(info["planner_headings"]).reshape(venv.action_space.shape))
        out.append((obs, rew, term, trunc))
    return out


def _assert_same(a: list[tuple], b: list[tuple]) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b):
        for u, v in zip(x, y):
            np.testing.assert_array_equal(u, v)


@pytest.mark.parametrize("vector_class", [gymnasium.vector.SyncVectorEnv, gymnasium.vector.AsyncVectorEnv])
def test_gymnasium_vector_envs_match_the_native_vector_env(vector_class):
    """Gymnasium's Sync- and AsyncVectorEnv of the team env (autoreset included: 40 steps of
    at most 30 per episode) give the native vector env's observations, rewards and ends, bit for
    bit; the asynchronous one runs each env in a worker process."""
    n = 3
    # spawned workers, as a user must start them once JAX (skrl's backend, imported by other
    # tests of this run) is loaded: JAX warns that a fork of its threads may deadlock
    extra = {"context": "spawn"} if vector_class is gymnasium.vector.AsyncVectorEnv else {}
    theirs = vector_class([make_team_env] * n, autoreset_mode=gymnasium.vector.AutoresetMode.NEXT_STEP, **extra)
    try:
        got = _planner_rollout(theirs, 40)
    finally:
        theirs.close()
    ours = senv.vector_env(n, threads=1, **SMALL)
    expected = _planner_rollout(ours, 40)
    _assert_same(got, expected)
    ends = sum(int(t[2].sum() + t[3].sum()) for t in expected[1:])
    assert ends >= n  # every mission ended once at least: the autoreset was exercised


@pytest.mark.filterwarnings("default:.*symmetric and normalized space:UserWarning")
def test_flat_observation_is_the_stacked_one_reshaped():
    stacked = senv.vector_env(2, threads=1, **SMALL)
    flat = senv.vector_env(2, threads=1, observation="flat", **SMALL)
    d = stacked.spec_.obs_dim
    assert flat.single_observation_space.shape == (SMALL["drones"] * d,)
    assert flat.observation_space.shape == (2, SMALL["drones"] * d)
    a = _planner_rollout(stacked, 35)
    b = _planner_rollout(flat, 35)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x[0].reshape(2, -1), y[0])
        assert flat.observation_space.contains(y[0])
        for u, v in zip(x[1:], y[1:]):
            np.testing.assert_array_equal(u, v)
    team = make_flat_team_env()
    obs, _ = team.reset(seed=0)
    assert obs.shape == team.observation_space.shape == (SMALL["drones"] * d,)
    assert team.observation_space.contains(obs)
    from gymnasium.utils.env_checker import check_env

    check_env(team.unwrapped, skip_render_check=True)


def test_flat_observation_option_is_checked():
    with pytest.raises(ScenarioError, match=r"observation: `'rows'` is not allowed.*") as err:
        senv.vector_env(2, observation="rows", **SMALL)
    assert "flat" in err.value.hint


def test_gymnasium_flatten_wrapper_agrees_with_the_flat_option():
    """The flat option is what Gymnasium's FlattenObservation makes of the stacked env."""
    wrapped = gymnasium.wrappers.FlattenObservation(make_team_env())
    flat = make_flat_team_env()
    a, _ = wrapped.reset(seed=5)
    b, _ = flat.reset(seed=5)
    np.testing.assert_array_equal(a, b)
    assert wrapped.observation_space == flat.observation_space


def test_supersuit_vector_recipe():
    """SuperSuit's standard recipe on the PettingZoo env: 8 copies of it as one Gymnasium
    vector env of 8 x N agents, stepped through two episodes' worth of steps (autoreset)."""
    import supersuit as ss

    env = senv.parallel_env(**SMALL)
    venv = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(env), 8, num_cpus=0, base_class="gymnasium")
    agents = 8 * SMALL["drones"]
    try:
        obs, infos = venv.reset(seed=0)
        assert obs.shape == (agents, env.spec.obs_dim)
        rng = np.random.default_rng(0)
        ended = 0
        for _ in range(70):
            obs, rew, term, trunc, infos = venv.step(rng.uniform(-math.pi, math.pi, (agents, 1)))
            assert obs.shape == (agents, env.spec.obs_dim) and np.isfinite(rew).all()
            ended += int(np.sum(term | trunc))
        assert ended >= agents  # every copy's episode ended at least once, and went on
    finally:
        venv.close()


@pytest.fixture(scope="module")
def skrl_ppo(tmp_path_factory):
    """A short PPO training with skrl's JAX backend on the native vector env (flat
    observations): 24 missions x 128 steps = 3072 env-steps, two PPO updates."""
    from skrl import config
    from skrl.agents.jax.ppo import PPO, PPO_CFG
    from skrl.envs.wrappers.jax import wrap_env
    from skrl.memories.jax import RandomMemory
    from skrl.trainers.jax import SequentialTrainer
    from skrl.utils import set_seed
    from skrl.utils.model_instantiators.jax import deterministic_model, gaussian_model

    config.jax.backend = "numpy"
    set_seed(0)
    venv = senv.vector_env(24, drones=4, mission_time=120.0, threads=1, observation="flat", action="unit")
    env = wrap_env(venv, wrapper="gymnasium", verbose=False)
    assert env.num_envs == 24 and env.observation_space.shape == (4 * venv.spec_.obs_dim,)
    net = [{"name": "net", "input": "OBSERVATIONS", "layers": [32, 32], "activations": "tanh"}]
    models = {
        "policy": gaussian_model(observation_space=env.observation_space, action_space=env.action_space,
                                 device=env.device, clip_actions=True, network=net, output="ACTIONS"),
        "value": deterministic_model(observation_space=env.observation_space, action_space=env.action_space,
                                     device=env.device, network=net, output="ONE"),
    }
    for m in models.values():
        m.init_state_dict(role="")
    # no TensorBoard log or checkpoints (skrl writes them into ./runs by default)
    cfg = PPO_CFG(rollouts=64, learning_epochs=2, mini_batches=4, learning_rate=3e-4,
                  experiment={"directory": str(tmp_path_factory.mktemp("skrl")), "write_interval": 0,
                              "checkpoint_interval": 0})
    memory = RandomMemory(memory_size=64, num_envs=env.num_envs, device=env.device)
    agent = PPO(models=models, memory=memory, observation_space=env.observation_space,
                action_space=env.action_space, device=env.device, cfg=cfg)
    rewards: list[float] = []
    step = venv.step

    def counting_step(actions):
        out = step(actions)
        rewards.append(float(np.sum(out[1])))
        return out

    venv.step = counting_step
    trainer = SequentialTrainer(env=env, agents=agent, cfg={"timesteps": 128, "headless": True,
                                                          "disable_progressbar": True,
                                                          "close_environment_at_exit": False})
    trainer.train()
    venv.step = step
    return agent, venv, rewards


def test_skrl_jax_ppo_trains_on_the_vector_env(skrl_ppo):
    agent, venv, rewards = skrl_ppo
    assert len(rewards) == 128
    assert all(math.isfinite(r) for r in rewards)
    assert sum(rewards) > 0  # the missions reached notifications (reward 1 each) while training


def test_skrl_policy_is_evaluated_like_simulate(skrl_ppo):
    """The trained policy, played (its mean action) on fresh missions, gives p_success as
    `simulate` counts it: a notification by T; and the planner's headings played back through
    the same loop give simulate's own p_success."""
    import jax.numpy as jnp

    agent, venv, _ = skrl_ppo
    policy = agent.models["policy"]

    def learned(obs, info):
        _, out = policy.act({"observations": jnp.asarray(obs)}, role="policy")
        return np.clip(np.asarray(out["mean_actions"]), -1.0, 1.0)  # the Gaussian's mean, float32

    def planner(obs, info):
        return info["planner_headings"] / math.pi

    runs, seed = 24, 10_000

    def p_success(act) -> float:
        ev = senv.vector_env(runs, drones=4, mission_time=120.0, threads=1, observation="flat", action="unit")
        obs, info = ev.reset(seed=seed)
        notified, done = np.zeros(runs, bool), np.zeros(runs, bool)
        while not done.all():
            obs, _, term, trunc, info = ev.step(act(obs, info))
            notified |= term & ~done
            done |= term | trunc
        return float(notified.mean())

    p = p_success(learned)
    assert 0.0 <= p <= 1.0
    # the same loop with the planner's headings gives simulate's p_success: mission i is run 0
    # of seed `seed + i`
    sc = swarmscout.Scenario(drones=4, mission_time=120.0)
    notified = [bool(np.isfinite(swarmscout.simulate(sc, runs=1, seed=seed + i)["t_notify"].iloc[0])) for i in range(runs)]
    assert p_success(planner) == float(np.mean(notified))
