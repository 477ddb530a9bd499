"""What the three environments share: the scenario and options, the observation's layout and
bounds, the action spaces and their checks, and the engine's missions with their arrays."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from .. import engine, limits
from ..errors import ActionError, ScenarioError
from ..scenario import RunRequest, Scenario, load_scenario, make_scenario

#: The default team reward of one decision period (every drone gets the same), as the engine
#: defines it.
DEFAULT_REWARDS = engine.default_rewards()

#: The features of a drone's own state, in order: (name, unit and meaning, low, high); and
#: those of one neighbour slot (the k-th nearest other active drone within r_c). Both are the
#: engine's, which writes the observations (crates/swarmscout-core/src/vector.rs).
_FEATURES = engine.observation_features()
OWN_FEATURES = _FEATURES[0]
NEIGHBOUR_FEATURES = _FEATURES[1]

ACTIONS = ("continuous", "unit", "discrete")

#: The largest heading magnitude taken as +-pi: ``float32(pi)`` (3.1415927410125732, just above
#: ``math.pi``), what a float32 policy clipped to +-pi gives. A heading in [-pi, pi] is taken
#: as it is; one with ``pi < |a| <= float32(pi)`` as +-pi; anything else is refused.
PI32 = float(np.float32(math.pi))

#: The allowed range of each continuous action, in words (ActionError's hint).
_RANGES = {
    "continuous": f"a heading in [-pi, pi] rad = [{-math.pi!r}, {math.pi!r}]; up to float32 rounding "
                  f"(|a| <= float32(pi) = {PI32!r}) is taken as +-pi",
    "unit": "a number in [-1.0, 1.0], the heading divided by pi (heading = a * pi rad)",
}

#: The team observation's layouts: (N, D), or flattened to (N * D,) for model builders that
#: take a vector (drone i's features at [i * D, (i + 1) * D)).
OBSERVATIONS = ("stacked", "flat")


def feature_names(neighbours: int) -> list[str]:
    """The name of each observation feature of one drone, in order."""
    names = [f[0] for f in OWN_FEATURES]
    for k in range(neighbours):
        names += [f"n{k}_{f[0]}" for f in NEIGHBOUR_FEATURES]
    return names


@dataclass(frozen=True)
class EnvSpec:
    """A resolved environment: its scenario and options."""

    scenario: Scenario
    action: str
    headings: int
    neighbours: int
    rewards: dict[str, float]
    target_duration: float | None
    low: np.ndarray = field(repr=False)
    high: np.ndarray = field(repr=False)
    observation: str = "stacked"

    @property
    def drones(self) -> int:
        return self.scenario.drones

    @property
    def obs_dim(self) -> int:
        return len(OWN_FEATURES) + len(NEIGHBOUR_FEATURES) * self.neighbours

    @property
    def discrete(self) -> bool:
        return self.action == "discrete"

    def heading_table(self) -> np.ndarray:
        """The K headings of the discrete actions (rad): -pi + 2 pi k / K."""
        return -math.pi + 2.0 * math.pi * np.arange(self.headings, dtype=np.float64) / self.headings

    def drone_obs_space(self) -> spaces.Box:
        return spaces.Box(self.low, self.high, dtype=np.float32)

    @property
    def flat(self) -> bool:
        return self.observation == "flat"

    def team_obs_space(self) -> spaces.Box:
        n = self.drones
        reps = n if self.flat else (n, 1)
        return spaces.Box(np.tile(self.low, reps), np.tile(self.high, reps), dtype=np.float32)

    def team_obs(self, obs: np.ndarray) -> np.ndarray:
        """A copy of the (..., N, D) observations in the layout of ``observation``."""
        return obs.reshape(*obs.shape[:-2], -1).copy() if self.flat else obs.copy()

    def drone_action_space(self) -> spaces.Space:
        if self.discrete:
            return spaces.Discrete(self.headings)
        return self._box((1,))

    def team_action_space(self) -> spaces.Space:
        if self.discrete:
            return spaces.MultiDiscrete(np.full(self.drones, self.headings, dtype=np.int64))
        return self._box((self.drones,))

    def _box(self, shape: tuple[int, ...]) -> spaces.Box:
        if self.action == "unit":
            return spaces.Box(-1.0, 1.0, shape=shape, dtype=np.float32)
        return spaces.Box(-math.pi, math.pi, shape=shape, dtype=np.float64)

    def planner_actions(self, planned: np.ndarray) -> np.ndarray:
        """The actions that give the planner's headings ``planned`` (rad, in [-pi, pi]): the
        headings themselves, ``planned / pi`` (float64, replayed exactly) with
        ``action="unit"``, the nearest of the K headings with ``action="discrete"``."""
        if self.discrete:
            step = 2 * np.pi / self.headings
            return np.rint((np.asarray(planned) + np.pi) / step).astype(np.int64) % self.headings
        return planned / math.pi if self.action == "unit" else planned.copy()


def _scenario(scenario: Any, fields: dict[str, Any]) -> Scenario:
    if scenario is None:
        return make_scenario(fields)
    if isinstance(scenario, Scenario):
        return make_scenario(scenario.model_dump(), **fields) if fields else scenario
    if isinstance(scenario, dict):
        return make_scenario({**scenario, **fields})
    if isinstance(scenario, (str, Path)):
        return load_scenario(scenario, **fields)
    raise ScenarioError(
        f"scenario: `{scenario!r}` is not a scenario",
        "a Scenario, a dict of fields, the path of a TOML file, or None (the paper's default)",
    )


def _rewards(rewards: Any) -> dict[str, float]:
    out = dict(DEFAULT_REWARDS)
    if rewards is None:
        return out
    if not isinstance(rewards, dict):
        raise ScenarioError(f"rewards: `{rewards!r}` is not a dict", f"a dict with keys among {sorted(DEFAULT_REWARDS)}")
    for k, v in rewards.items():
        if k not in DEFAULT_REWARDS:
            raise ScenarioError(f"rewards: `{k}` is not a reward", f"the rewards are {sorted(DEFAULT_REWARDS)}")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ScenarioError(f"rewards: {k} = `{v!r}` is not allowed", "a finite number")
        out[k] = float(v)
    return out


def _whole(name: str, v: Any, lo: int, hint: str) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
        raise ScenarioError(f"{name}: `{v!r}` is not allowed", hint)
    return int(v)


def build_spec(scenario: Any, fields: dict[str, Any], *, action: str, headings: int, neighbours: int,
               rewards: Any, target_duration: float | None, num_envs: int = 1, observation: str = "stacked") -> EnvSpec:
    """Check the scenario and the options into an [`EnvSpec`][swarmscout.env._common.EnvSpec], sized for
    ``num_envs`` missions before anything is allocated."""
    sc = _scenario(scenario, fields)
    if action not in ACTIONS:
        raise ScenarioError(f"action: `{action!r}` is not allowed",
                            "`continuous` (a heading in [-pi, pi] rad), `unit` (the heading / pi, in [-1, 1]) or "
                            "`discrete` (one of K headings)")
    if observation not in OBSERVATIONS:
        raise ScenarioError(f"observation: `{observation!r}` is not allowed",
                            "`stacked` (the team's observation as (N, D)) or `flat` (as (N * D,))")
    headings = _whole("headings", headings, 2, "the number K of discrete headings, a whole number >= 2")
    neighbours = _whole("neighbours", neighbours, 0, "neighbour slots per drone, a whole number >= 0")
    if sc.planner == "python":
        raise ScenarioError(
            "planner: `python` has no planner inside the engine",
            "the environments run a built-in planner (whose headings are the reference policy); choose one of them",
        )
    if target_duration is not None and not (
        isinstance(target_duration, (int, float)) and math.isfinite(target_duration) and target_duration > 0
    ):
        raise ScenarioError(f"target_duration: `{target_duration}` is not allowed", "t_d is in seconds, > 0")
    RunRequest.check(sc, 1, 0, run_name="run", duration_name="target_duration",
                     target_durations=None if target_duration is None else [target_duration])
    _size(sc, num_envs, headings, neighbours)
    low = np.array([f[2] for f in OWN_FEATURES] + [f[2] for f in NEIGHBOUR_FEATURES] * neighbours, np.float32)
    high = np.array([f[3] for f in OWN_FEATURES] + [f[3] for f in NEIGHBOUR_FEATURES] * neighbours, np.float32)
    return EnvSpec(sc, action, headings, neighbours, _rewards(rewards), target_duration, low, high, observation)


#: Bytes per drone, mission and observation feature: the observation (float32), the bounds of
#: the observation spaces (low and high, per mission in a vector environment) and the copy a
#: step returns.
OBS_FEATURE_BYTES = 4 * 4
#: Bytes per drone, mission and step of an episode: the heading the engine keeps (float64).
HEADING_LOG_BYTES = 8


def _size(sc: Scenario, num_envs: int, headings: int, neighbours: int) -> None:
    """Refuse environments whose arrays cannot fit in memory (before allocating them)."""
    dim = len(OWN_FEATURES) + len(NEIGHBOUR_FEATURES) * neighbours
    # the engine keeps each step's headings of the episode (the state that copies replay)
    steps = math.ceil(float(sc.mission_time) / float(sc.decision_period))
    per_drone = dim * OBS_FEATURE_BYTES + limits.MISSION_DRONE_BYTES + HEADING_LOG_BYTES * steps
    memory = float(num_envs) * (sc.drones * per_drone + limits.protocol_bytes(sc)) + 8.0 * headings
    what = f"{num_envs} environment(s) of {sc.drones} drones x {dim} features and {headings} headings"
    limits.check(limits.Request(what, 0.0, memory, "num_envs, neighbours, headings", 1, ", or drones"))


class Missions:
    """The engine's missions of one spec, with the arrays each reset and step writes into
    (overwritten by the next call: copy what you keep)."""

    def __init__(self, spec: EnvSpec, num_envs: int, *, autoreset: bool, threads: int = 0) -> None:
        self.spec = spec
        r = spec.rewards
        self.v = engine.vec_missions(engine.engine_config(spec.scenario), num_envs, spec.neighbours,
                                     (r["notify"], r["detect"], r["step"]), autoreset, threads, spec.target_duration)
        n, d = spec.drones, spec.obs_dim
        self.obs = np.zeros((num_envs, n, d), np.float32)
        self.planned = np.zeros((num_envs, n), np.float64)
        self.rewards = np.zeros(num_envs, np.float64)
        self.terminated = np.zeros(num_envs, np.uint8)
        self.truncated = np.zeros(num_envs, np.uint8)
        self._out = (self.obs, self.planned, self.rewards, self.terminated, self.truncated)
        self._table = spec.heading_table()
        #: Per mission, whether the last step's headings were the planner's, every drone's.
        self.by_planner = np.ones(num_envs, bool)

    def reset(self, seeds: list[int], runs: list[int]) -> None:
        self.v.reset(seeds, runs, self._out)

    #: Whether each step notes if its headings were the planner's (``by_planner``, for a
    #: rendered frame's title): the rendering environments set it; the comparison is not made
    #: otherwise.
    track = False

    def step(self, headings: np.ndarray) -> None:
        try:
            self._step(headings)
        except ValueError as err:
            raise ActionError(str(err)) from None

    def _step(self, headings: np.ndarray) -> None:
        if self.track:
            self.by_planner = (headings == self.planned).all(axis=1)
        self.v.step(headings, self._out)

    def act(self, actions: Any, shape: tuple[int, ...], who: Any) -> None:
        """Step every mission with ``actions``, checked by [`headings`][swarmscout.env._common.Missions.headings].

        Headings (``action="continuous"``) of the right shape go to the engine unchecked: it
        refuses any outside [-pi, pi] before it steps, and only then are they checked here,
        to name the drone at fault or to take float32(pi) as pi and step again."""
        if self.spec.action == "continuous":
            try:
                a = np.asarray(actions, dtype=np.float64)
            except (TypeError, ValueError):
                a = None
            if a is not None and a.shape == shape:
                try:
                    self._step(np.ascontiguousarray(a))
                    return
                except ValueError:
                    pass  # the checks below say what is wrong, or take float32(pi) as pi
        self.step(self.headings(actions, shape, who))

    def headings(self, actions: Any, shape: tuple[int, ...], who: Any) -> np.ndarray:
        """The headings (float64, ``shape``) of ``actions``, checked; ``who(i)`` names the
        flat index ``i`` in an error. One reduction checks the range; the element at fault is
        looked for only when it fails."""
        if self.spec.discrete:
            return self._discrete(actions, shape, who)
        unit = self.spec.action == "unit"
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise ActionError(f"action: `{actions!r}` is not an array of {'unit actions' if unit else 'headings'}",
                              f"shape {shape}, each {_RANGES[self.spec.action]}") from None
        if a.shape != shape:
            if a.size == math.prod(shape) and a.ndim == len(shape) + 1 and a.shape[-1] == 1:
                a = a.reshape(shape)
            else:
                raise ActionError(f"action: shape {a.shape} is not {shape}", "one action per drone")
        lim = 1.0 if unit else PI32
        top = float(np.abs(a).max()) if a.size else 0.0
        if not top <= lim:  # NaN is bad too
            bad = ~(np.abs(a) <= lim)
            i = int(np.flatnonzero(bad.reshape(-1))[0])
            what = "a unit action in [-1, 1]" if unit else "a heading in [-pi, pi] rad"
            raise ActionError(f"action of {who(i)}: `{float(a.reshape(-1)[i])!r}` is not {what}",
                              f"each action is {_RANGES[self.spec.action]}")
        if unit:
            # the planner's headings, replayed as planned / pi, are the planner's, exactly
            planned = self.planned.reshape(shape)
            return np.where(a == planned / math.pi, planned, a * math.pi)
        return np.clip(a, -math.pi, math.pi) if top > math.pi else np.ascontiguousarray(a)

    def _discrete(self, actions: Any, shape: tuple[int, ...], who: Any) -> np.ndarray:
        a = np.asarray(actions)
        if a.shape != shape and a.size == math.prod(shape) and a.ndim == len(shape) + 1 and a.shape[-1] == 1:
            a = a.reshape(shape)
        if a.shape != shape:
            raise ActionError(f"action: shape {a.shape} is not {shape}", "one heading index per drone")
        k = self.spec.headings
        if a.dtype.kind not in "iu" or (a.size and (a.min() < 0 or a.max() >= k)):
            flat = a.reshape(-1)
            bad = [i for i in range(flat.size) if not (isinstance(flat[i], (int, np.integer)) and 0 <= flat[i] < k)]
            i = bad[0] if bad else 0
            raise ActionError(f"action of {who(i)}: `{flat[i] if flat.size else a!r}` is not a heading index",
                              f"a whole number in [0, {k - 1}] (K = {k} headings)")
        return self._table[a]
