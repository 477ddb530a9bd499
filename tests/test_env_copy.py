"""Copying and pickling the learning environments mid-episode: the copy, stepped with the same
actions, returns bit for bit what the original returns (observations, rewards, ends, infos
and records), through episode ends and restarts; the engine's saved state is versioned and a
state of another version, or damaged bytes, is a clear error."""

from __future__ import annotations

import copy
import math
import pickle
import struct
from collections.abc import Callable
from typing import Any

import cloudpickle
import gymnasium
import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import swarmscout.env as senv
from swarmscout import engine
from swarmscout.errors import StateError

# 20 decision periods per episode: a trajectory of 45 steps ends and restarts episodes
SMALL = dict(drones=5, mission_time=40)
ACTIONS = ["continuous", "unit", "discrete"]
COPIES: dict[str, Callable[[Any], Any]] = {
    "deepcopy": copy.deepcopy,
    "pickle": lambda env: pickle.loads(pickle.dumps(env)),
    "cloudpickle": lambda env: cloudpickle.loads(cloudpickle.dumps(env)),
}


def same(a: Any, b: Any) -> bool:
    """Equal bit for bit: arrays of the same dtype, shape and bytes, floats of the same bits
    (NaN equals NaN), containers element by element."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    if isinstance(a, float):
        return isinstance(b, float) and struct.pack("<d", a) == struct.pack("<d", b)
    if isinstance(a, pd.DataFrame):
        try:
            pd.testing.assert_frame_equal(a, b, check_exact=True)
        except AssertionError:
            return False
        return True
    return type(a) is type(b) and a == b


def actions_for(action: str, planned: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Actions (the shape of ``planned``) mixing the planner's, random ones and the float32
    edges +-float32(pi) or +-1: what a float32 policy gives."""
    if action == "discrete":
        return rng.integers(0, 8, planned.shape)
    if action == "unit":
        a = rng.uniform(-1, 1, planned.shape).astype(np.float32)
        a.flat[0] = np.float32(1.0)
        return np.where(rng.random(planned.shape) < 0.5, planned / math.pi, a)
    a = rng.uniform(-math.pi, math.pi, planned.shape).astype(np.float32).astype(np.float64)
    a.flat[-1] = -np.float32(math.pi)
    return np.where(rng.random(planned.shape) < 0.5, planned, a)


class Parallel:
    """Drives the PettingZoo env, restarting an episode that ended."""

    def make(self, action: str) -> Any:
        return senv.parallel_env(action=action, **SMALL)

    def reset(self, env: Any) -> Any:
        return env.reset(seed=3)

    def planned(self, env: Any) -> np.ndarray:
        return env._m.planned[0].copy()

    def step(self, env: Any, a: np.ndarray) -> Any:
        if not env.agents:
            return "restart", env.reset(), env.record()
        acts = {ag: (int(a[i]) if a.dtype.kind == "i" else np.array([a[i]])) for i, ag in enumerate(env.possible_agents)}
        return "step", env.step(acts), env.record()


class Team(Parallel):
    """Drives ``swarmscout/Search-v0`` (through gymnasium.make's wrappers)."""

    def make(self, action: str) -> Any:
        return gymnasium.make(senv.ENV_ID, action=action, **SMALL)

    def step(self, env: Any, a: np.ndarray) -> Any:
        if not env.unwrapped._running:
            return "restart", env.reset(), env.unwrapped.record()
        return "step", env.step(a), env.unwrapped.record()

    def planned(self, env: Any) -> np.ndarray:
        return env.unwrapped._m.planned[0].copy()


class Vector(Parallel):
    """Drives the native vector env (which restarts its missions itself)."""

    def make(self, action: str) -> Any:
        return senv.vector_env(3, action=action, threads=1, **SMALL)

    def planned(self, env: Any) -> np.ndarray:
        return env._m.planned.copy()

    def step(self, env: Any, a: np.ndarray) -> Any:
        out = env.step(a)
        restarted = any(run > 0 for _, run in env.episodes())
        return "restart" if restarted else "step", out, [env._m.v.record(e) for e in range(env.num_envs)], env.episodes()


DRIVERS = {"parallel": Parallel(), "team": Team(), "vector": Vector()}


def run_copy(kind: str, action: str, how: str, cut: int, steps: int = 45) -> None:
    d = DRIVERS[kind]
    env = d.make(action)
    rng = np.random.default_rng(cut)
    assert same(d.reset(env), d.reset(d.make(action)))
    for _ in range(cut):
        d.step(env, actions_for(action, d.planned(env), rng))
    twin = COPIES[how](env)
    restarts = 0
    for k in range(steps):
        a = actions_for(action, d.planned(env), rng)
        got, want = d.step(twin, a), d.step(env, a)
        assert same(got, want), f"{kind}/{action}/{how}: step {k} after a copy at step {cut}"
        restarts += got[0] == "restart"
    # 20 steps per episode: the trajectory after the copy restarts an episode
    assert restarts > 0


@pytest.mark.parametrize("how", list(COPIES))
@pytest.mark.parametrize("action", ACTIONS)
@pytest.mark.parametrize("kind", list(DRIVERS))
def test_a_copy_steps_on_as_the_original(kind: str, action: str, how: str) -> None:
    """Copied at step 7, every environment in every action mode runs 45 more steps (two
    episode ends and restarts) exactly as the original."""
    run_copy(kind, action, how, cut=7)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cut=st.integers(0, 40), kind=st.sampled_from(list(DRIVERS)), action=st.sampled_from(ACTIONS))
def test_a_copy_at_any_step_steps_on_as_the_original(cut: int, kind: str, action: str) -> None:
    """Copied at any step, even right at an episode's end or before a restart."""
    run_copy(kind, action, "pickle", cut, steps=25)


def test_the_copied_trajectory_crosses_an_autoreset() -> None:
    """The vector env's missions end and restart within the compared steps (so the copy
    carries the state of a mission waiting for its restart, and the restart itself)."""
    env = senv.vector_env(2, threads=1, **SMALL)
    env.reset(seed=1)
    for _ in range(19):
        env.step(env.planner_actions())
    twin = copy.deepcopy(env)
    seen_end = seen_restart = False
    for _ in range(25):
        a = env.planner_actions()
        want, got = env.step(a), twin.step(a)
        assert same(got, want)
        seen_restart |= seen_end
        seen_end |= bool((want[2] | want[3]).any())
    assert seen_end and seen_restart
    assert env.episodes() == twin.episodes() and any(r >= 1 for _, r in env.episodes())


def test_a_copy_before_reset_and_of_an_ended_episode() -> None:
    fresh = senv.parallel_env(**SMALL)
    twin = pickle.loads(pickle.dumps(fresh))
    assert same(twin.reset(seed=5), fresh.reset(seed=5))
    team = gymnasium.make(senv.ENV_ID, **SMALL).unwrapped
    team.reset(seed=2)
    done = False
    while not done:
        done = any(team.step(team.planner_action())[2:4])
    twin = copy.deepcopy(team)
    assert same(twin.record(), team.record())
    assert same(twin.reset(), team.reset())


def test_a_rendering_env_copies_its_frames() -> None:
    env = senv.parallel_env(render_mode="rgb_array", **SMALL)
    env.reset(seed=4)
    for _ in range(3):
        env.step(env.planner_actions())
    env.render()
    twin = cloudpickle.loads(cloudpickle.dumps(env))
    for _ in range(2):
        a = env.planner_actions()
        env.step(a)
        twin.step(a)
    assert same(twin.render(), env.render())


def state_of(env: Any) -> bytes:
    return env._m.v.state()


def test_the_state_is_versioned_and_checked() -> None:
    env = senv.vector_env(2, threads=1, **SMALL)
    env.reset(seed=0)
    env.step(env.planner_actions())
    state = state_of(env)
    fmt, version = engine.state_versions()
    # 2 since the scenario gained `tc_senders`: a state of the layout before is refused
    assert fmt == 2 and version == engine.version()
    before = state[:8] + struct.pack("<I", 1) + state[12:]
    with pytest.raises(StateError, match=rf"format version 1 by engine {version}.*format version 2"):
        engine.restore_vec_missions(before)
    assert state[:8] == b"SWSCVEC\0" and struct.unpack("<I", state[8:12])[0] == fmt
    other = state[:8] + struct.pack("<I", fmt + 1) + state[12:]
    with pytest.raises(StateError, match=rf"format version {fmt + 1} by engine {version}.*format version {fmt}"):
        engine.restore_vec_missions(other)
    n = struct.unpack("<H", state[12:14])[0]
    assert state[14:14 + n].decode() == version
    newer = state[:14] + b"9" * n + state[14 + n:]
    with pytest.raises(StateError, match=rf"engine {'9' * n}; this engine {version}"):
        engine.restore_vec_missions(newer)
    for bad in [b"", b"not a state", state[:20], state[:-3], state + b"\0", state[:8] + b"\xff" * 40]:
        with pytest.raises(StateError, match="state: "):
            engine.restore_vec_missions(bad)
    with pytest.raises(StateError, match="not an environment state"):
        engine.restore_vec_missions("SWSCVEC")
    # the engine's state survives as bytes: the restored missions save the same state again
    assert engine.restore_vec_missions(state).state() == state


@settings(max_examples=60, deadline=None)
@given(at=st.integers(0, 10_000), byte=st.integers(0, 255), cut=st.integers(0, 10_000))
def test_damaged_state_bytes_are_an_error_or_a_state_never_a_crash(at: int, byte: int, cut: int) -> None:
    env = senv.vector_env(2, threads=1, **SMALL)
    env.reset(seed=0)
    for _ in range(3):
        env.step(env.planner_actions())
    state = bytearray(state_of(env))
    state[at % len(state)] = byte
    for data in (bytes(state), bytes(state[: cut % len(state)])):
        try:
            engine.restore_vec_missions(data)
        except StateError as err:
            assert str(err).startswith("state: ")
