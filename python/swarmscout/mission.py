"""One mission, one step at a time: observe it, steer it, run it to the end.

A [`Mission`][swarmscout.Mission] is run ``run`` of a scenario with a seed, exactly as [`swarmscout.simulate`][swarmscout.simulate]
runs it, but held in the engine between calls: it advances one decision period
([`Mission.step`][swarmscout.mission.Mission.step]) or a number of time increments (``step(increments=k)``), shows its state
([`Mission.observe`][swarmscout.mission.Mission.observe]), tells what its planner would do next ([`Mission.planned_headings`][swarmscout.mission.Mission.planned_headings])
and takes headings from outside instead ([`Mission.set_headings`][swarmscout.mission.Mission.set_headings]). However it is stepped,
its record is bit for bit the one ``simulate`` gives for the same seed and run.

>>> from swarmscout import Mission, Scenario
>>> m = Mission(Scenario(drones=4, mission_time=60), seed=1)
>>> m.step()                  # one decision period: t_s = 2 s
>>> m.time
2.0
>>> m.observe().positions.shape
(4, 2)
>>> m.run()
>>> m.done
True
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from . import engine, limits
from .errors import ScenarioError
from .scenario import RunRequest, Scenario, make_scenario

__all__ = ["Mission", "Observation"]


@dataclass(frozen=True)
class Observation:
    """The state of a mission at one instant (units: m, rad, m/s, s).

    Drones are in index order; drones that have not joined yet or have left
    (``active`` false) wait outside the area at speed 0.
    """

    #: Mission time (s).
    time: float
    #: Drone positions, shape (n, 2) (m).
    positions: np.ndarray
    #: Headings (rad), shape (n,).
    headings: np.ndarray
    #: Speeds (m/s), shape (n,).
    speeds: np.ndarray
    #: Whether each drone knows of the target.
    knows: np.ndarray
    #: Whether each drone takes part now (joined and not left).
    active: np.ndarray
    #: Shortest-hop count of each drone to the base station over the scenario's radio now;
    #: -1 where it has no route.
    hops: np.ndarray
    #: The links now, shape (E, 2): each pair ``(i, j)``, ``i < j``, of active drones that the
    #: scenario's radio links, in order.
    links: np.ndarray
    #: Target position now (m), and its appearance time (s).
    target: tuple[float, float]
    target_start: float
    #: Whether a drone has detected the target, and whether the base station is notified.
    detected: bool
    notified: bool


class Mission:
    """Run ``run`` of ``scenario`` with ``seed``, steppable.

    ``target``: which target of the run (scenarios with ``targets > 1``). ``target_duration``:
    t_d (s), needed only when ``target_start = "uniform"``. ``until_end``: go on to the
    mission's end after the base station is notified (the record does not change); otherwise
    the mission is [`done`][swarmscout.mission.Mission.done] at notification, as Monte Carlo runs are.
    """

    def __init__(
        self,
        scenario: Scenario | dict[str, Any] | None = None,
        seed: int = 0,
        run: int = 0,
        *,
        target: int = 0,
        target_duration: float | None = None,
        until_end: bool = False,
    ) -> None:
        if scenario is None:
            scenario = Scenario()
        elif not isinstance(scenario, Scenario):
            scenario = make_scenario(dict(scenario))
        if scenario.planner == "python":
            raise ScenarioError(
                "planner: `python` has no planner inside the engine to step",
                "choose a built-in planner and steer it with set_headings(), or run a Python planner "
                "with simulate(..., planner=obj)",
            )
        if isinstance(target, bool) or not isinstance(target, numbers.Integral) or not 0 <= target < scenario.targets:
            raise ScenarioError(
                f"target: `{target}` is not a target of this scenario",
                f"targets are numbered 0 to {scenario.targets - 1}",
            )
        target = int(target)
        req, target_duration = RunRequest.one_run(scenario, seed, run, target_duration)
        self.scenario = scenario
        self.seed = req.seed
        self.run_index = req.first_run
        self._m = engine.EngineMission(
            engine.engine_config(scenario), self.seed, self.run_index, target, target_duration, bool(until_end)
        )

    # --- stepping -------------------------------------------------------------------------

    def step(self, increments: int | None = None) -> None:
        """Advance one decision period (to the next decision instant), or ``increments`` time
        increments t_i. Does nothing once the mission is [`done`][swarmscout.mission.Mission.done]."""
        if increments is None:
            self._m.step_decisions(1)
            return
        if isinstance(increments, bool) or not isinstance(increments, numbers.Integral) or increments < 0:
            raise ScenarioError(f"increments: `{increments}` is not allowed", "a whole number >= 0")
        # a mission has at most T / t_i increments: more only run it to its end
        self._m.step_increments(min(int(increments), limits.mission_increments(self.scenario) + 1))

    def run(self) -> None:
        """Run to the end (the mission's end, or notification without ``until_end``)."""
        self._m.run()

    @property
    def done(self) -> bool:
        """Whether the mission is over."""
        return self._m.done

    @property
    def time(self) -> float:
        """Mission time (s)."""
        return self._m.time

    @property
    def at_decision(self) -> bool:
        """Whether the mission stands at a decision instant (where headings can be set)."""
        return self._m.at_decision

    # --- observing and steering -------------------------------------------------------------

    def observe(self) -> Observation:
        """The state now (see [`Observation`][swarmscout.mission.Observation])."""
        raw = self._m.observe()
        return Observation(
            time=float(raw["time"]),
            positions=np.stack([raw["x"], raw["y"]], axis=-1),
            headings=raw["heading"],
            speeds=raw["speed"],
            knows=raw["knows"],
            active=raw["active"],
            hops=raw["hops"],
            links=raw["links"],
            target=(float(raw["target"][0]), float(raw["target"][1])),
            target_start=float(raw["target_start"]),
            detected=bool(raw["detected"]),
            notified=bool(raw["notified"]),
        )

    def planned_headings(self) -> np.ndarray:
        """The headings (rad, one per drone) the scenario's planner sets at the decision that
        starts now; drones that are not due ([`due`][swarmscout.mission.Mission.due]) keep their heading. Only at a
        decision instant ([`at_decision`][swarmscout.mission.Mission.at_decision])."""
        return self._m.planned_headings()

    def due(self) -> np.ndarray:
        """Which drones decide at the decision that starts now (all of them, unless boundary
        turns reset some timers)."""
        return self._m.due()

    def set_headings(self, headings: Any) -> None:
        """The decision that starts now gives each due drone its heading in ``headings``
        (rad, one per drone) instead of the planner's. The planner still runs, so every random
        draw of the mission stays what it would be: playing back [`planned_headings`][swarmscout.mission.Mission.planned_headings] gives
        the planner's own mission, bit for bit."""
        try:
            h = np.asarray(headings, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            raise ScenarioError(
                f"headings: `{headings!r}` is not a list of angles", "one heading (rad) per drone"
            ) from None
        self._m.set_headings(h.tolist())

    def record(self) -> pd.DataFrame:
        """The run's record so far (final once [`done`][swarmscout.mission.Mission.done]): one row with the columns of
        [`swarmscout.simulate`][swarmscout.simulate]."""
        return engine.frame(self._m.record())

    def __repr__(self) -> str:
        state = "done" if self.done else f"t = {self.time:g} s"
        return (
            f"Mission({self.scenario.planner}, {self.scenario.drones} drones, seed {self.seed}, "
            f"run {self.run_index}, {state})"
        )
