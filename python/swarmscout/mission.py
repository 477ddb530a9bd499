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
from .errors import EngineError, ScenarioError
from .planners import MissionPlanner, mission_planner
from .scenario import RunRequest, Scenario, make_scenario

__all__ = ["Mission", "NetworkViews", "Observation"]

#: The columns of a neighbour table row (see [`NetworkViews`][swarmscout.mission.NetworkViews]).
VIEW_COLUMNS = ("id", "x", "y", "heading", "speed", "t", "knows")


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


@dataclass(frozen=True)
class NetworkViews:
    """What each drone knows under ``network = "protocol"`` (units: m, rad, m/s, s).

    ``neighbours[i]`` is drone ``i``'s table: an array of shape (k, 7), one row per drone it
    knows of, columns ``id, x, y, heading, speed, t, knows`` (the state that drone had at time
    ``t``, when it sent what ``i`` heard; ``knows`` is 1.0 or 0.0). ``next_hop[i]`` is drone
    ``i``'s next hop toward the base station: a drone index, -2 for the base station itself,
    -1 for no route; ``hops[i]`` its hop count to the base station (1 through the base
    station, -1 without a route).
    """

    neighbours: list[np.ndarray]
    next_hop: np.ndarray
    hops: np.ndarray


class Mission:
    """Run ``run`` of ``scenario`` with ``seed``, steppable.

    ``target``: which target of the run (scenarios with ``targets > 1``). ``target_duration``:
    t_d (s), needed only when ``target_start = "uniform"``. ``until_end``: go on to the
    mission's end after the base station is notified (the record does not change); otherwise
    the mission is [`done`][swarmscout.mission.Mission.done] at notification, as Monte Carlo runs are.

    ``planner``: a planner written in Python, per mission or batched, as
    [`swarmscout.simulate`][swarmscout.simulate] takes it (a scenario's ``planner`` field may
    also name one by import path): it decides at every decision instant, and the mission is the
    run ``simulate(..., planner=obj)`` gives, its [`record`][swarmscout.mission.Mission.record]
    ``simulate``'s row. A batched planner sees a batch of this one mission.

    ``network_views`` (scenarios with ``network = "protocol"``): ``"engine"`` (the default) has
    the engine's protocol model compute every drone's view; ``"external"`` has the caller give
    them (a network simulator in the loop). Then, at each decision instant, before
    [`planned_headings`][swarmscout.mission.Mission.planned_headings] or [`step`][swarmscout.mission.Mission.step]:
    [`set_views`][swarmscout.mission.Mission.set_views] with each drone's neighbour table and route;
    [`learn`][swarmscout.mission.Mission.learn] when a message told drones of the target; and
    [`deliver_notification`][swarmscout.mission.Mission.deliver_notification] when the base
    station received the notification (the engine then never notifies by itself).
    [`next_decision_time`][swarmscout.mission.Mission.next_decision_time] says up to when the next
    ``step()`` runs, and [`views`][swarmscout.mission.Mission.views] reads the views back.

    >>> m = Mission(Scenario(drones=3, network="protocol", mission_time=60), network_views="external")
    >>> m.next_decision_time()
    2.0
    >>> m.set_views(neighbours=[[(1, 2000.0, 2100.0, 0.0, 5.0, 0.0, False)], [], []],
    ...             next_hop=[-2, -1, -1], hops=[1, -1, -1])
    >>> m.step()
    >>> m.views().next_hop.tolist()
    [-2, -1, -1]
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
        network_views: str = "engine",
        planner: Any = None,
    ) -> None:
        if scenario is None:
            scenario = Scenario()
        elif not isinstance(scenario, Scenario):
            scenario = make_scenario(dict(scenario))
        planner = mission_planner(scenario, planner)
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
        if network_views not in ("engine", "external"):
            raise ScenarioError(
                f"network_views: `{network_views}` is not allowed", "`engine` (the default) or `external`"
            )
        if network_views == "external" and scenario.network != "protocol":
            raise ScenarioError(
                f"network_views: `external` needs network = `protocol`; this scenario has network = `{scenario.network}`",
                "set network = `protocol` in the scenario, or leave network_views at `engine`",
            )
        config = engine.engine_config(scenario)
        self._planner = None if planner is None else MissionPlanner(
            planner, scenario, scenario.to_engine(), self.seed, self.run_index, target)
        outside = None if self._planner is None else self._planner.reacts_to_detection
        self._m = engine.EngineMission(
            config, self.seed, self.run_index, target, target_duration, bool(until_end), outside
        )
        if network_views == "external":
            self._m.use_external_views()
        if self._planner is not None:
            self._planner.begin(self._m)

    def _decide(self) -> None:
        """A Python planner's decision at the decision instant the mission stands at (once);
        ``interrupt()`` since the mission was made stops it, as Ctrl-C does."""
        if self._planner is not None:
            self._planner.decide(self._m)

    # --- stepping -------------------------------------------------------------------------

    def step(self, increments: int | None = None) -> None:
        """Advance one decision period (to the next decision instant), or ``increments`` time
        increments t_i. Does nothing once the mission is [`done`][swarmscout.mission.Mission.done]."""
        if increments is None:
            self._decide()
            self._m.step_decisions(1)
            return
        if isinstance(increments, bool) or not isinstance(increments, numbers.Integral) or increments < 0:
            raise ScenarioError(f"increments: `{increments}` is not allowed", "a whole number >= 0")
        # a mission has at most T / t_i increments: more only run it to its end
        k = min(int(increments), limits.mission_increments(self.scenario) + 1)
        if self._planner is None:
            self._m.step_increments(k)
            return
        for _ in range(k):  # the planner decides at every decision instant on the way
            if self._m.done:
                break
            self._decide()
            self._m.step_increments(1)

    def run(self) -> None:
        """Run to the end (the mission's end, or notification without ``until_end``)."""
        if self._planner is None:
            self._m.run()
            return
        self._planner.run(self._m)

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
        self._decide()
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
        self._decide()  # a Python planner still decides first (its random draws stay what they are)
        self._m.set_headings(h.tolist())

    # --- the protocol network's views (network = "protocol") ---------------------------------

    def views(self) -> NetworkViews:
        """Every drone's view now (see [`NetworkViews`][swarmscout.mission.NetworkViews]): the engine's protocol
        model's, or with ``network_views="external"`` the last ones given to
        [`set_views`][swarmscout.mission.Mission.set_views]."""
        tables, next_hop, hops = _engine_call(self._m.views)
        return NetworkViews(
            neighbours=[np.array(t, dtype=np.float64).reshape(-1, len(VIEW_COLUMNS)) for t in tables],
            next_hop=np.asarray(next_hop, dtype=np.int64),
            hops=np.asarray(hops, dtype=np.int64),
        )

    def set_views(self, neighbours: Any, next_hop: Any, hops: Any) -> None:
        """The views the next decision reads (``network_views="external"``): ``neighbours[i]``
        drone ``i``'s table, rows ``(id, x, y, heading, speed, t, knows)`` (an array of shape
        (k, 7) or a list of tuples: the state drone ``id`` had at time ``t`` as ``i`` heard it);
        ``next_hop[i]`` its next hop toward the base station (a drone, -2 for the base
        station, -1 for none) and ``hops[i]`` its hop count (-1 without a route). The coverage
        planner reads the tables; the connectivity planner predicts routes over the positions in
        them; detect-then-deliver heads for ``next_hop``. Call it at a decision instant before
        [`planned_headings`][swarmscout.mission.Mission.planned_headings] or [`step`][swarmscout.mission.Mission.step]; the views hold until replaced."""
        try:
            tables = [
                [(int(r[0]), float(r[1]), float(r[2]), float(r[3]), float(r[4]), float(r[5]), bool(r[6])) for r in t]
                for t in neighbours
            ]
            nh = [int(v) for v in np.asarray(next_hop).reshape(-1)]
            hp = [int(v) for v in np.asarray(hops).reshape(-1)]
        except (TypeError, ValueError, IndexError, OverflowError):
            raise ScenarioError(
                "views: neighbours, next_hop or hops is not of the form asked for",
                "neighbours: per drone a list of rows (id, x, y, heading, speed, t, knows); next_hop, hops: one "
                "whole number per drone",
            ) from None
        _engine_call(self._m.set_views, tables, nh, hp)

    def learn(self, knows: Any) -> None:
        """The drones where ``knows`` is true learnt of the target from a message the network
        simulator delivered (``network_views="external"``): they know from now on."""
        _engine_call(self._m.learn, [bool(k) for k in np.asarray(knows).reshape(-1)])

    def deliver_notification(self, t: float, hops: int) -> None:
        """The base station received the notification at mission time ``t`` (s, between the
        first detection and now) after ``hops`` hops (``network_views="external"``): the
        record takes it, and the mission is [`done`][swarmscout.mission.Mission.done] unless ``until_end``."""
        _engine_call(self._m.deliver_notification, float(t), int(hops))

    def next_decision_time(self) -> float:
        """Mission time (s) of the next decision instant: where the next [`step`][swarmscout.mission.Mission.step] stops (a
        join, leave or boundary turn may cut a period short; the mission's end at the latest)."""
        return float(self._m.next_decision_time())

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


def _engine_call(f: Any, *args: Any) -> Any:
    """``f(*args)`` with the engine's refusals as [`ScenarioError`][swarmscout.errors.ScenarioError]s."""
    try:
        return f(*args)
    except (ValueError, EngineError) as e:
        raise ScenarioError(str(e), "see Mission's documentation of the protocol network's views") from None
