"""Learning environments on the engine's mission (``pip install 'swarmscout[rl]'``).

- [`parallel_env`][swarmscout.env.parallel_env]: a PettingZoo ``ParallelEnv``, one agent per drone (``drone_0``, ...);
- ``gymnasium.make("swarmscout/Search-v0", **fields)`` (registered on import): the team as one
  agent ([`SearchEnv`][swarmscout.env.team.SearchEnv]);
- [`vector_env`][swarmscout.env.vector_env]: a Gymnasium ``VectorEnv`` of many missions stepped in one call into the
  engine, numpy in and out, with autoreset ([`SearchVectorEnv`][swarmscout.env.vector.SearchVectorEnv]).

One step is one decision period t_s. The scenario is a [`Scenario`][swarmscout.Scenario], a dict,
a TOML path or ``None`` (the paper's default), with fields as keyword arguments on top. The
observation, actions, rewards and episode ends are in docs/rl.md and in
[`OWN_FEATURES`][swarmscout.env.OWN_FEATURES] / [`NEIGHBOUR_FEATURES`][swarmscout.env.NEIGHBOUR_FEATURES].

>>> import swarmscout.env
>>> env = swarmscout.env.parallel_env(drones=3, mission_time=60)
>>> obs, infos = env.reset(seed=0)
>>> sorted(obs)
['drone_0', 'drone_1', 'drone_2']
>>> obs["drone_0"].shape          # 11 own features + 4 neighbour slots x 7
(39,)
>>> obs, rewards, terminations, truncations, infos = env.step(env.planner_actions())
"""

from __future__ import annotations

from typing import Any

import gymnasium

from ._common import DEFAULT_REWARDS, NEIGHBOUR_FEATURES, OWN_FEATURES, feature_names
from .parallel import SearchParallelEnv
from .team import SearchEnv
from .vector import SearchVectorEnv

__all__ = [
    "DEFAULT_REWARDS",
    "ENV_ID",
    "NEIGHBOUR_FEATURES",
    "OWN_FEATURES",
    "SearchEnv",
    "SearchParallelEnv",
    "SearchVectorEnv",
    "feature_names",
    "parallel_env",
    "vector_env",
]

#: The Gymnasium id of [`SearchEnv`][swarmscout.env.team.SearchEnv].
ENV_ID = "swarmscout/Search-v0"


def parallel_env(scenario: Any = None, **fields: Any) -> SearchParallelEnv:
    """The PettingZoo environment of ``scenario`` (plus ``fields``). Options among the
    keyword arguments: ``action`` (``"continuous"``: a heading in [-pi, pi] rad; ``"unit"``:
    the heading / pi in [-1, 1], float32; ``"discrete"``: one of ``headings`` = K headings), ``neighbours`` (K nearest neighbour
    slots, default 4), ``rewards`` (a dict overriding [`DEFAULT_REWARDS`][swarmscout.env._common.DEFAULT_REWARDS]),
    ``target_duration`` (t_d, only for ``target_start = "uniform"``), ``render_mode``
    (``"rgb_array"`` or ``"human"``)."""
    return SearchParallelEnv(scenario, **fields)


def vector_env(num_envs: int, scenario: Any = None, **fields: Any) -> SearchVectorEnv:
    """``num_envs`` missions of ``scenario`` as one Gymnasium ``VectorEnv`` stepped by the
    engine in one call per step (options as [`parallel_env`][swarmscout.env.parallel_env], plus ``threads``: 0 uses
    every core)."""
    return SearchVectorEnv(num_envs, scenario, **fields)


if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        entry_point="swarmscout.env.team:SearchEnv",
        vector_entry_point="swarmscout.env.vector:SearchVectorEnv",
        disable_env_checker=False,
    )
