"""Python twins of built-in planners: test oracles, and starting points for users.

The tests run each twin through ``simulate(..., planner=...)`` and compare its records with the
built-in planner's: [`Lawnmower`][swarmscout.testing.planners.Lawnmower] bit for bit, [`RandomDirection`][swarmscout.testing.planners.RandomDirection] bit for bit at
``p = 0`` and in distribution otherwise.
"""

from __future__ import annotations

import math

import numpy as np

from .. import engine
from ..planners import PerDronePlanner, PlannerError, PlannerView, PythonPlanner

__all__ = ["Lawnmower", "RandomDirection"]


class RandomDirection(PythonPlanner):
    """Python twin of the built-in ``random_direction`` planner (vectorised): fly straight; at
    each decision a due drone turns to a uniform heading with probability ``p``. With
    ``p = 0`` it is bit-identical to the built-in planner (neither draws); with ``p > 0`` the
    two draw from different streams and agree in distribution only."""

    def __init__(self, p: float = 0.0) -> None:
        if not (isinstance(p, (int, float)) and 0.0 <= p <= 1.0):
            raise PlannerError(f"p: `{p}` is not a probability", "0 <= p <= 1")
        self.p = float(p)

    def decide(self, view: PlannerView) -> np.ndarray:
        if self.p <= 0.0:
            return view.heading
        turn = view.due & (view.rng.random(view.n) < self.p)
        return np.where(turn, view.rng.uniform(0.0, 2.0 * np.pi, view.n), view.heading)


class Lawnmower(PerDronePlanner):
    """Python twin of the built-in ``lawnmower`` planner, with the same arithmetic (scalar
    ``math`` functions, as in the Rust engine), hence bit-identical records. Per-run state (the
    waypoint index of each drone) is reset in ``init``."""

    def init(self, view: PlannerView, rng: np.random.Generator) -> None:
        sc = view.scenario
        dt = sc.steps_per_decision * sc.time_step if sc.decision_every == "period" else sc.time_step
        margin = sc.speed * (sc.steps_per_decision if sc.decision_every == "period" else 1) * sc.time_step
        self.dt = dt
        self.plans = [_lawnmower_plan(sc.area_side, view.n, i, view.sensing_range, margin) for i in range(view.n)]
        self.index = [0] * view.n
        self.forward = [True] * view.n

    def waypoint(self, i: int, x: float, y: float, tol: float) -> tuple[float, float] | None:
        plan = self.plans[i]
        for _ in range(len(plan) + 1):
            wx, wy = plan[self.index[i]]
            dx, dy = wx - x, wy - y
            if dx * dx + dy * dy > tol * tol:
                return wx, wy
            if len(plan) == 1:
                return None
            if self.forward[i] and self.index[i] + 1 == len(plan):
                self.forward[i] = False
            elif not self.forward[i] and self.index[i] == 0:
                self.forward[i] = True
            self.index[i] += 1 if self.forward[i] else -1
        return None

    def decide_one(self, view: PlannerView, i: int) -> float:
        x, y = float(view.x[i]), float(view.y[i])
        wp = self.waypoint(i, x, y, 0.5 * float(view.speed[i]) * self.dt)
        if wp is None:
            return float(view.heading[i])
        return engine.atan2(wp[1] - y, wp[0] - x)


def _lawnmower_plan(side: float, n: int, i: int, r: float, margin: float) -> list[tuple[float, float]]:
    """The waypoints of drone ``i`` of ``n`` (see crates/swarmscout-core/src/planners/lawnmower.rs)."""
    w = side / n
    a = w * i
    margin = min(margin, side / 2.0)
    r2 = r * r
    half = math.sqrt(max(r2 - margin * margin, r2 / 4.0))
    lanes = int(max(math.ceil((w / (2.0 * half)) * (1.0 - 1e-12)), 1.0))
    s = w / lanes
    end = min(max(math.sqrt(max(r2 - s * s / 4.0, 0.0)), margin), side / 2.0)
    y0, y1 = end, side - end
    xs = [min(max(a + (k + 0.5) * s, margin), side - margin) for k in range(lanes)]
    if a + w / 2.0 < side / 2.0:
        xs.reverse()
    bottom = i % 2 == 0
    out: list[tuple[float, float]] = []
    for x in xs:
        first, second = (y0, y1) if bottom else (y1, y0)
        out += [(x, first), (x, second)]
        bottom = not bottom
    return out
