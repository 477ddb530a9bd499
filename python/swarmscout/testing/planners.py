"""Python twins of built-in planners: test oracles, and starting points for users.

The tests run each twin through ``simulate(..., planner=...)`` and compare its records with the
built-in planner's: [`Lawnmower`][swarmscout.testing.planners.Lawnmower] bit for bit, [`RandomDirection`][swarmscout.testing.planners.RandomDirection] bit for bit at
``p = 0`` and in distribution otherwise. [`NumpyCoverage`][swarmscout.testing.planners.NumpyCoverage] (per mission) and
[`BatchCoverage`][swarmscout.testing.planners.BatchCoverage] (batched) are the paper's coverage planner in numpy, the same arithmetic
in both forms (so their records are equal bit for bit), and equal to the built-in ``coverage``
up to rounding; [`BatchRandomDirection`][swarmscout.testing.planners.BatchRandomDirection] is [`RandomDirection`][swarmscout.testing.planners.RandomDirection] batched, drawing from
each mission's own Generator as the per-mission form does.
"""

from __future__ import annotations

import math

import numpy as np

from .. import engine
from ..planners import BatchPlanner, PerDronePlanner, PlannerBatch, PlannerError, PlannerView, PythonPlanner, pairwise_sum

__all__ = ["BatchCoverage", "BatchRandomDirection", "Lawnmower", "NumpyCoverage", "RandomDirection"]


def coverage_headings(x: np.ndarray, y: np.ndarray, heading: np.ndarray, comm_range: float, sensing_range: float,
                      gain: float) -> np.ndarray:
    """The coverage rule (paper Fig. 1) in numpy, over the last axis's drones, for one mission
    (arrays of shape (N,)) or many (shape (K, N)): the same arithmetic either way.

    The pairs are laid out with the pushing drone first, ``a[j, ..., i]`` for the push of drone
    ``j`` on drone ``i``, so every step is one elementwise operation over all the pairs and the
    pushes are summed over ``j`` by [`pairwise_sum`][swarmscout.planners.pairwise_sum] (the bits
    of a ``.sum(axis=-1)`` over ``j`` last)."""
    n = x.shape[-1]
    xj = np.ascontiguousarray(np.moveaxis(x, -1, 0))[..., None]  # xj[j, ..., 0] = x_j
    yj = np.ascontiguousarray(np.moveaxis(y, -1, 0))[..., None]
    dx = x - xj  # dx[j, ..., i] = x_i - x_j
    dy = y - yj
    d2 = dx * dx
    d2 += dy * dy
    near = d2 <= comm_range * comm_range  # within comm_range (i itself too)
    push = d2 > 0  # pairs at distance 0 have no direction
    push &= near
    idx = np.arange(n)
    near[idx, ..., idx] = False
    other = np.logical_or.reduce(near, axis=0)  # another drone within comm_range
    w = push.astype(np.float64)
    with np.errstate(invalid="ignore"):
        np.divide(w, d2, out=w)  # 1/d2 for the pairs that push, 0 for the others (NaN: 0/0)
    np.fmax(w, 0.0, out=w)  # NaN to 0
    dx *= w
    dy *= w
    fx = pairwise_sum(dx)  # sum of (1/d) unit(P_i - P_j)
    fy = pairwise_sum(dy)
    rx = np.cos(heading) / sensing_range + gain * fx  # + pull 1/r along the heading
    ry = np.sin(heading) / sensing_range + gain * fy
    turn = other & ((rx != 0) | (ry != 0))  # isolated drones keep their heading
    return np.where(turn, np.arctan2(ry, rx), heading)


class NumpyCoverage(PythonPlanner):
    """The paper's coverage-based planner (Fig. 1), vectorised over the drones with numpy, one
    mission per call (the per-mission form of [`BatchCoverage`][swarmscout.testing.planners.BatchCoverage])."""

    def decide(self, view: PlannerView) -> np.ndarray:
        return coverage_headings(view.x, view.y, view.heading, view.comm_range, view.sensing_range,
                                 view.scenario.repulsion_gain)


class BatchCoverage(BatchPlanner):
    """The paper's coverage-based planner (Fig. 1) over a batch of missions: the arithmetic of
    [`NumpyCoverage`][swarmscout.testing.planners.NumpyCoverage] with the missions as a leading axis (the worked example of
    docs/planners.md)."""

    def decide(self, batch: PlannerBatch) -> np.ndarray:
        return coverage_headings(batch.x, batch.y, batch.heading, batch.comm_range, batch.sensing_range,
                                 batch.scenario.repulsion_gain)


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


class BatchRandomDirection(BatchPlanner):
    """[`RandomDirection`][swarmscout.testing.planners.RandomDirection] batched: each mission draws from its own Generator
    (``batch.rng[k]``) exactly what the per-mission form draws, so the records are equal."""

    def __init__(self, p: float = 0.0) -> None:
        self.p = RandomDirection(p).p

    def decide(self, batch: PlannerBatch) -> np.ndarray:
        out = np.array(batch.heading)
        if self.p <= 0.0:
            return out
        for k, rng in enumerate(batch.rng):
            turn = batch.due[k] & (rng.random(batch.n) < self.p)
            out[k] = np.where(turn, rng.uniform(0.0, 2.0 * np.pi, batch.n), batch.heading[k])
        return out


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
