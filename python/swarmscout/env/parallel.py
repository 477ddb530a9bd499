"""The PettingZoo environment: one agent per drone, one step per decision period."""

from __future__ import annotations

import operator
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from ..errors import ActionError
from . import _render
from ._common import EnvSpec, Missions, build_spec

RENDER_MODES = ("rgb_array", "human")


def _check_render_mode(render_mode: str | None) -> str | None:
    if render_mode is not None and render_mode not in RENDER_MODES:
        from ..errors import ScenarioError

        raise ScenarioError(f"render_mode: `{render_mode!r}` is not allowed", "None, `rgb_array` or `human`")
    return render_mode


class Episodes:
    """Seeds and runs of one environment's episodes: ``reset(seed=s)`` starts run 0 of seed
    ``s``, each later ``reset()`` the next run of the same seed (as ``simulate(scenario, runs,
    seed=s)`` numbers them); ``options={"run": r}`` starts run ``r``."""

    def __init__(self) -> None:
        self.seed: int | None = None
        self.run = 0
        self.np_random: np.random.Generator | None = None

    def next(self, seed: int | None, options: dict[str, Any] | None) -> tuple[int, int]:
        if seed is not None:
            from ..scenario import check_seed

            self.seed = check_seed(seed)
            self.run = 0
            self.np_random, _ = seeding.np_random(self.seed)
        elif self.seed is None:
            self.np_random, drawn = seeding.np_random(None)
            self.seed = int(drawn) % 2**63
            self.run = 0
        else:
            from ..scenario import check_seed

            self.run = check_seed(self.run + 1, "run")
        if options and "run" in options:
            from ..scenario import check_seed

            self.run = check_seed(options["run"])
        return self.seed, self.run


class SearchParallelEnv(_render.Rendering, ParallelEnv):
    """A PettingZoo ``ParallelEnv`` on the engine's mission: agents ``drone_0 .. drone_{N-1}``,
    one step = one decision period t_s. See docs/rl.md for the observation, the actions, the
    rewards and when an episode ends."""

    metadata = {"name": "swarmscout_search_v0", "render_modes": list(RENDER_MODES), "render_fps": 10,
                "is_parallelizable": True}

    def __init__(self, scenario: Any = None, *, action: str = "continuous", headings: int = 8, neighbours: int = 4,
                 rewards: dict[str, float] | None = None, target_duration: float | None = None,
                 render_mode: str | None = None, **fields: Any) -> None:
        self.spec: EnvSpec = build_spec(scenario, fields, action=action, headings=headings, neighbours=neighbours,
                                        rewards=rewards, target_duration=target_duration)
        self.render_mode = _check_render_mode(render_mode)
        n = self.spec.drones
        self.possible_agents = [f"drone_{i}" for i in range(n)]
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self._agent_set = frozenset(self.possible_agents)
        self._obs_space = self.spec.drone_obs_space()
        self._act_spaces = {a: self.spec.drone_action_space() for a in self.possible_agents}
        self.observation_spaces = {a: self._obs_space for a in self.possible_agents}
        self.action_spaces = self._act_spaces
        self.state_space = spaces.Box(np.tile(self.spec.low, n), np.tile(self.spec.high, n), dtype=np.float32)
        self._m = Missions(self.spec, 1, autoreset=False, threads=1)
        self._m.track = self.render_mode is not None
        self._episodes = Episodes()
        # what each step builds its dicts from: the agents' actions in order, and the
        # terminations and rewards dicts copied from templates (a copy is cheaper than a new dict)
        self._pick = operator.itemgetter(*self.possible_agents)
        self._false = dict.fromkeys(self.possible_agents, False)
        self._rewards_of: dict[float, dict[str, float]] = {}
        self._obs = np.zeros((n, self.spec.obs_dim), np.float32)
        self._history: _render.History | None = None
        self._window: dict[str, Any] = {}
        self._shape = (1, n)

    def observation_space(self, agent: str) -> spaces.Space:
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Space:
        return self._act_spaces[agent]

    @property
    def episode(self) -> tuple[int, int]:
        """``(seed, run)`` of the current episode."""
        return self._episodes.seed or 0, self._episodes.run

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        s, r = self._episodes.next(seed, options)
        self._m.reset([s], [r])
        self.agents = self.possible_agents[:]
        if self.render_mode is not None:
            self._history = _render.History(self.spec.scenario.model_dump(), s, r)
            self._remember()
        return self._observations(), self._infos()

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:
            raise ActionError("step: the episode is over (or not started)", "call reset() first")
        keys = getattr(actions, "keys", None)
        if keys is None or keys() != self._agent_set:  # agents is every possible agent while it runs
            self._check_agents(actions)
        picked = self._pick(actions)
        n = len(self.possible_agents)
        a = _stack((picked,) if n == 1 else picked, self.spec.discrete)
        if a.shape != (n,) and a.shape != (n, 1):
            raise ActionError(f"actions: shape {a.shape[1:]} per agent is not allowed",
                              "each action is one heading index" if self.spec.discrete else
                              "each action is one heading (rad), shape (1,) or a number")
        self._m.act(a.reshape(self._shape), self._shape, self.possible_agents.__getitem__)
        if self.render_mode is not None:
            self._remember(stepped=True)
        obs, infos = self._observations(), self._infos()
        rew = float(self._m.rewards[0])
        term, trunc = bool(self._m.terminated[0]), bool(self._m.truncated[0])
        rewards = self._rewards(rew)
        if term or trunc:
            terminations = dict.fromkeys(self.agents, term)
            truncations = dict.fromkeys(self.agents, trunc)
            self.agents = []
        else:  # the agents are every possible agent while the episode runs
            terminations, truncations = self._false.copy(), self._false.copy()
        if self.render_mode == "human":
            self.render()
        return obs, rewards, terminations, truncations, infos

    def _check_agents(self, actions: Any) -> None:
        if not hasattr(actions, "keys"):
            raise ActionError(f"actions: `{actions!r}` is not a dict", f"one action per agent of env.agents ({len(self.agents)})")
        missing = [a for a in self.agents if a not in actions]
        extra = [a for a in actions if a not in self._index]
        if missing or extra:
            raise ActionError(f"actions: {'no action for ' + ', '.join(missing) if missing else ''}"
                              f"{'; ' if missing and extra else ''}{'unknown agents ' + ', '.join(map(str, extra)) if extra else ''}",
                              f"one action per agent of env.agents ({len(self.agents)})")

    def _rewards(self, rew: float) -> dict[str, float]:
        """Every agent's reward ``rew``: a copy of the dict made for that value (a mission has
        a few distinct team rewards; 0.0 is not kept, so that -0.0 stays -0.0)."""
        made = self._rewards_of.get(rew)
        if made is None:
            made = dict.fromkeys(self.possible_agents, rew)
            if rew != 0.0 and len(self._rewards_of) < 16:
                self._rewards_of[rew] = made
        return made.copy()

    def _observations(self) -> dict[str, np.ndarray]:
        o = self._m.obs[0].copy()
        return dict(zip(self.possible_agents, o))

    def _infos(self) -> dict[str, dict[str, Any]]:
        return {a: {"planner_heading": h} for a, h in zip(self.possible_agents, self._m.planned[0].tolist())}

    def planner_actions(self) -> dict[str, Any]:
        """The reference policy: each agent's action that gives the heading the scenario's
        built-in planner chooses now (continuous actions; with ``action="unit"`` the heading
        / pi, float64; with ``action="discrete"``, the nearest of the K headings). Played
        back, the continuous and unit ones give exactly the records of ``simulate`` for the
        same seed and run."""
        p = self.spec.planner_actions(self._m.planned[0])
        if self.spec.discrete:
            return {a: int(p[i]) for i, a in enumerate(self.possible_agents)}
        return {a: np.array([p[i]]) for i, a in enumerate(self.possible_agents)}

    def state(self) -> np.ndarray:
        """Every drone's observation, concatenated."""
        return self._m.obs[0].reshape(-1).copy()


_ITEM = np.ndarray.item


def _stack(actions: tuple[Any, ...], discrete: bool) -> np.ndarray:
    if not discrete:
        try:  # arrays of one heading each (what a policy gives), without numpy's shape discovery
            return np.fromiter(map(_ITEM, actions), np.float64, len(actions))
        except (TypeError, ValueError):
            pass  # numbers, or not one heading per agent: as numpy converts them, below
    try:
        return np.asarray(actions) if discrete else np.asarray(actions, dtype=np.float64)
    except (TypeError, ValueError):
        raise ActionError("actions: not one heading per agent", "each action is a heading (rad), shape (1,) or a number") from None
