"""The Gymnasium environment ``swarmscout/Search-v0``: the whole team as one agent."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from ..errors import ActionError
from . import _render
from ._common import EnvSpec, Missions, build_spec
from .parallel import RENDER_MODES, Episodes, _check_render_mode


class SearchEnv(_render.Rendering, gymnasium.Env):
    """The team as one agent: the action is every drone's heading (``Box(-pi, pi, (N,))``, or
    ``MultiDiscrete([K] * N)`` with ``action="discrete"``), the observation every drone's
    observation stacked (N, D) (flattened to (N * D,) with ``observation="flat"``). One step = one
    decision period. Same options as
    [`swarmscout.env.parallel_env`][swarmscout.env.parallel_env]; see docs/rl.md."""

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 10}

    def __init__(self, scenario: Any = None, *, action: str = "continuous", headings: int = 8, neighbours: int = 4,
                 rewards: dict[str, float] | None = None, target_duration: float | None = None,
                 render_mode: str | None = None, observation: str = "stacked", **fields: Any) -> None:
        self.spec_: EnvSpec = build_spec(scenario, fields, action=action, headings=headings, neighbours=neighbours,
                                         rewards=rewards, target_duration=target_duration, observation=observation)
        self.render_mode = _check_render_mode(render_mode)
        self.observation_space = self.spec_.team_obs_space()
        self.action_space = self.spec_.team_action_space()
        self._m = Missions(self.spec_, 1, autoreset=False, threads=1)
        self._m.track = self.render_mode is not None
        self._episodes = Episodes()
        self._shape = (1, self.spec_.drones)
        self._running = False
        self._history: _render.History | None = None
        self._window: dict[str, Any] = {}

    @property
    def episode(self) -> tuple[int, int]:
        """``(seed, run)`` of the current episode."""
        return self._episodes.seed or 0, self._episodes.run

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        s, r = self._episodes.next(seed, options)
        self._m.reset([s], [r])
        self._running = True
        if self.render_mode is not None:
            self._history = _render.History(self.spec_.scenario.model_dump(), s, r)
            self._remember()
        return self.spec_.team_obs(self._m.obs[0]), self._info()

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        if not self._running:
            raise ActionError("step: the episode is over (or not started)", "call reset() first")
        try:
            a = np.asarray(action)
        except (TypeError, ValueError):
            raise ActionError(f"action: `{action!r}` is not an array", f"one heading per drone, shape {self._shape[1:]}") from None
        self._m.act(a[None], self._shape, lambda i: f"drone {i}")
        term, trunc = bool(self._m.terminated[0]), bool(self._m.truncated[0])
        self._running = not (term or trunc)
        if self.render_mode is not None:
            self._remember(stepped=True)
            if self.render_mode == "human":
                self.render()
        return self.spec_.team_obs(self._m.obs[0]), float(self._m.rewards[0]), term, trunc, self._info()

    def _info(self) -> dict[str, Any]:
        return {"planner_headings": self._m.planned[0].copy()}

    def planner_action(self) -> np.ndarray:
        """The reference policy: the action that gives every drone the heading the scenario's
        built-in planner chooses now (``action="unit"``: the heading / pi, float64;
        ``action="discrete"``: the nearest of the K headings). Played back, the continuous and
        unit ones give exactly ``simulate``'s records."""
        return self.spec_.planner_actions(self._m.planned[0])

