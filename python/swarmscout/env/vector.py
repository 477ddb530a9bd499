"""The native vectorised environment: many missions stepped in one call into the engine."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .. import limits
from ..errors import ActionError, ScenarioError
from ..scenario import MAX_SEED, check_seed
from ._common import EnvSpec, Missions, build_spec


class SearchVectorEnv(VectorEnv):
    """``num_envs`` copies of ``swarmscout/Search-v0`` stepped together by the engine (over
    its threads, one mission per task: the results do not depend on the thread count).

    ``reset(seed=s)`` starts mission ``i`` on run 0 of seed ``s + i`` (as a
    ``gymnasium.vector.SyncVectorEnv`` of single environments seeds them); a mission that
    ended restarts at the next step on the next run of its seed (autoreset ``NEXT_STEP``: that
    step ignores its action, returns its first observation, reward 0 and no end). ``infos``
    has ``planner_headings`` (num_envs, N), and for the missions that ended in this step
    ``t_detect`` and ``t_notify`` (s from the target's appearance, NaN if it did not happen),
    each with its ``_`` mask.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int, scenario: Any = None, *, action: str = "continuous", headings: int = 8,
                 neighbours: int = 4, rewards: dict[str, float] | None = None, target_duration: float | None = None,
                 threads: int = 0, observation: str = "stacked", **fields: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ScenarioError(f"num_envs: `{num_envs!r}` is not allowed", "a whole number >= 1")
        threads = limits.check_threads(threads)
        self.spec_: EnvSpec = build_spec(scenario, fields, action=action, headings=headings, neighbours=neighbours,
                                         rewards=rewards, target_duration=target_duration, num_envs=int(num_envs),
                                        observation=observation)
        self.num_envs = int(num_envs)
        self.render_mode = None
        self.single_observation_space = self.spec_.team_obs_space()
        self.single_action_space = self.spec_.team_action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._m = Missions(self.spec_, self.num_envs, autoreset=True, threads=int(threads))
        self._shape = (self.num_envs, self.spec_.drones)
        self._started = False

    def reset(self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        if seed is None:
            self._np_random, drawn = seeding.np_random(None)
            seeds = [(int(drawn) + i) % 2**63 for i in range(self.num_envs)]
        elif isinstance(seed, (list, tuple)):
            if len(seed) != self.num_envs:
                raise ScenarioError(f"seed: {len(seed)} seeds for {self.num_envs} environments", "one seed per environment")
            seeds = [check_seed(s) for s in seed]
        else:
            s0 = check_seed(seed)
            if s0 + self.num_envs - 1 > MAX_SEED:
                raise ScenarioError(f"seed: `{s0}` + {self.num_envs - 1} (one seed per environment) goes past {MAX_SEED}",
                                    f"seed is at most {MAX_SEED - self.num_envs + 1} with {self.num_envs} environments")
            self._np_random, _ = seeding.np_random(s0)
            seeds = [s0 + i for i in range(self.num_envs)]
        self._m.reset(seeds, [0] * self.num_envs)
        self._started = True
        return self.spec_.team_obs(self._m.obs), self._infos(None)

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict]:
        if not self._started:
            raise ActionError("step: the environment is not reset yet", "call reset() first")
        n = self.spec_.drones
        self._m.act(actions, self._shape, lambda i: f"drone {i % n} of environment {i // n}")
        m = self._m
        ended = (m.terminated | m.truncated).astype(bool)
        return (self.spec_.team_obs(m.obs), m.rewards.copy(), m.terminated.astype(bool), m.truncated.astype(bool),
                self._infos(ended))

    def _infos(self, ended: np.ndarray | None) -> dict[str, Any]:
        infos: dict[str, Any] = {"planner_headings": self._m.planned.copy(),
                                 "_planner_headings": np.ones(self.num_envs, bool)}
        if ended is not None and ended.any():
            td = np.full(self.num_envs, np.nan)
            tn = np.full(self.num_envs, np.nan)
            for e in np.flatnonzero(ended):
                rec = self._m.v.record(int(e))
                td[e] = rec["t_detect"][0]
                tn[e] = rec["t_notify"][0]
            infos.update(t_detect=td, _t_detect=ended, t_notify=tn, _t_notify=ended.copy())
        return infos

    def planner_actions(self) -> np.ndarray:
        """The reference policy: the actions (num_envs, N) that give every drone the heading the
        scenario's built-in planner chooses now (``action="unit"``: the heading / pi, float64;
        ``action="discrete"``: the nearest of the K)."""
        return self.spec_.planner_actions(self._m.planned)

    def episodes(self) -> list[tuple[int, int]]:
        """``(seed, run)`` of each mission's current episode."""
        return list(self._m.v.episodes())
