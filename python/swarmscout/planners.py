"""Planners written in Python, run in the Rust engine.

A Python planner decides the drones' headings at their decision times; everything else
(launch, the boundary rule, motion, detection, notification, the records and hence every
metric, sweep and plot) is the engine's, exactly as for the built-in planners. It is slower
(one Python call per decision, runs one after the other on the calling thread).

Write a planner as a class::

    import numpy as np
    from swarmscout.planners import PythonPlanner

    class RandomTurns(PythonPlanner):
        '''Fly straight; at each decision turn to a uniform heading with probability p.'''

        def __init__(self, p: float = 0.0) -> None:
            self.p = p

        def decide(self, view):
            turn = view.due & (view.rng.random(view.n) < self.p)
            return np.where(turn, view.rng.uniform(0, 2 * np.pi, view.n), view.heading)

    df = simulate(Scenario(planner="python", drones=6), runs=100, seed=1, planner=RandomTurns(0.05))

or as a function ``decide(view) -> headings`` (``simulate(..., planner=fn)``), or per drone by
subclassing [`PerDronePlanner`][swarmscout.planners.PerDronePlanner] and writing ``decide_one(view, i) -> heading``.

The interface:

- ``decide(view)`` returns the new heading (rad) of every drone, a float array of length
  ``view.n``; only the entries of due drones (``view.due``) are used, the others keep their
  heading. Returning ``view.heading`` unchanged keeps every heading (bit for bit).
- ``reacts_to_detection`` (class attribute, default ``False``): set it to ``True`` when
  ``decide`` looks at ``view.knows``.
- ``init(view, rng)`` (optional): called at the start of every run, after launch (every drone
  above the BS with its launch heading and speed), before the first decision at ``t = 0``;
  reset per-run state here. The planner object is reused for every run of a call.

Randomness: the planner gets its own numpy Generator, ``np.random.default_rng([seed, run, 7])``
(``view.rng``, also passed to ``init``), created afresh at each run's start, so run ``k`` of a
seed is reproducible and independent of the other runs. The engine's own random stream
(launch headings, boundary turns) is the same as for the built-in planners, and so is the
target of run ``k`` (common random numbers).

The scenario: give it ``planner = "python"`` (so that results are labelled as such); its other
fields apply as for any planner. A scenario with ``planner = "python"`` runs only through
``simulate(..., planner=obj)``; when ``planner=`` is given, it runs whatever the scenario's
``planner`` field says.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from . import engine
from .errors import SwarmscoutError
from .scenario import Scenario

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

__all__ = [
    "FunctionPlanner",
    "PerDronePlanner",
    "PlannerError",
    "PlannerView",
    "PythonPlanner",
    "as_planner",
    "rng_for_run",
    "run_python_planner",
]


class PlannerError(SwarmscoutError, RuntimeError):
    """A Python planner raised an error or returned unusable headings."""


def rng_for_run(seed: int, run: int) -> np.random.Generator:
    """The numpy Generator a Python planner gets in run ``run`` of ``seed``."""
    return np.random.default_rng([int(seed), int(run), 7])


class PlannerView:
    """What a Python planner sees at a decision: one snapshot of the whole swarm.

    Attributes (numpy arrays are read-only, one entry per drone):
    ``t`` mission time (s); ``x``, ``y`` positions (m); ``heading`` (rad); ``speed`` (m/s);
    ``due`` (bool) the drones that decide now; ``knows`` (bool) the drones that know of the
    target; ``n`` the number of drones; ``bs`` the base station position (m);
    ``scenario`` the [`Scenario`][swarmscout.Scenario]; ``run`` the run index; ``rng`` the
    planner's numpy Generator for this run.
    """

    def __init__(
        self,
        scenario: Scenario,
        engine: dict[str, Any],
        t: float,
        x: np.ndarray,
        y: np.ndarray,
        heading: np.ndarray,
        speed: np.ndarray,
        due: np.ndarray,
        knows: np.ndarray,
        run: int,
        rng: np.random.Generator,
    ) -> None:
        self.scenario = scenario
        self.t = float(t)
        self.x, self.y, self.heading, self.speed = x, y, heading, speed
        self.due, self.knows = due, knows
        self.n = int(x.shape[0])
        self.run = run
        self.rng = rng
        side = float(engine["area_side"])
        self.bs = (side / 2.0, side / 2.0)
        # ranges on the ground, as the engine uses them
        self.comm_range = float(engine["comm_range"])
        self.bs_range = float(engine["bs_range"])
        self.sensing_range = float(engine["sensing_range"])
        self._hops: np.ndarray | None = None
        self._dist: np.ndarray | None = None

    def distances(self) -> np.ndarray:
        """The (n, n) matrix of distances between drones (m)."""
        if self._dist is None:
            self._dist = np.hypot(self.x[:, None] - self.x[None, :], self.y[:, None] - self.y[None, :])
        return self._dist

    def neighbours(self, i: int | None = None, range: float | None = None) -> np.ndarray:
        """The drones within ``range`` (default ``comm_range``) of drone ``i`` (an index array,
        ``i`` excluded), or for ``i = None`` the (n, n) boolean adjacency matrix (no self-loops)."""
        r = self.comm_range if range is None else float(range)
        if i is None:
            adj = self.distances() <= r
            np.fill_diagonal(adj, False)
            return adj
        d = np.hypot(self.x - self.x[i], self.y - self.y[i])
        mask = d <= r
        mask[i] = False
        return np.flatnonzero(mask)

    def hops_to_bs(self) -> np.ndarray:
        """Shortest-hop counts to the BS at the current positions (-1: no route), computed by
        the engine's own routing code (links within ``comm_range``, to the BS within ``bs_range``)."""
        if self._hops is None:
            h = engine.hops_to_bs(self.x.tolist(), self.y.tolist(), self.bs, self.comm_range, self.bs_range)
            self._hops = np.asarray(h, dtype=np.int64)
            self._hops.setflags(write=False)
        return self._hops

    def next_hops(self) -> np.ndarray:
        """Each drone's next hop toward the BS at the current positions: a drone index, -1 for
        the BS itself (one hop away), -2 without a route. Ties go to the nearest neighbour,
        then to the lowest index (the engine's default ``next_hop_tie``)."""
        hops = self.hops_to_bs()
        out = np.full(self.n, -2, dtype=np.int64)
        out[hops == 1] = -1
        d = self.distances()
        for i in np.flatnonzero(hops > 1):
            cand = np.flatnonzero((hops == hops[i] - 1) & (d[i] <= self.comm_range))
            if cand.size:
                out[i] = cand[np.argmin(d[i, cand])]  # argmin: first (lowest index) of the nearest
        return out


class PythonPlanner:
    """Base class of planners written in Python (see the module's documentation)."""

    #: Whether ``decide`` depends on who knows of the target (``view.knows``).
    reacts_to_detection: bool = False

    def init(self, view: PlannerView, rng: np.random.Generator) -> None:
        """Called at the start of every run; reset per-run state here. Does nothing by default."""

    def decide(self, view: PlannerView) -> np.ndarray:
        """The new heading (rad) of every drone; entries of drones not due are ignored."""
        raise NotImplementedError("a PythonPlanner must implement decide(view) -> headings")


class PerDronePlanner(PythonPlanner):
    """A planner written per drone: ``decide_one(view, i) -> heading`` for each due drone, in
    index order (all on the same snapshot)."""

    def decide_one(self, view: PlannerView, i: int) -> float:
        """The new heading (rad) of drone ``i``, one of the drones due to decide."""
        raise NotImplementedError("a PerDronePlanner must implement decide_one(view, i) -> heading")

    def decide(self, view: PlannerView) -> np.ndarray:
        """Every drone's heading: [`decide_one`][swarmscout.planners.PerDronePlanner.decide_one] for each drone due, the others unchanged."""
        out = np.array(view.heading, dtype=np.float64)
        for i in np.flatnonzero(view.due):
            out[i] = self.decide_one(view, int(i))
        return out


class FunctionPlanner(PythonPlanner):
    """A planner from a function ``decide(view) -> headings``."""

    def __init__(self, fn: Callable[[PlannerView], Any], reacts_to_detection: bool = False) -> None:
        self.fn = fn
        self.reacts_to_detection = bool(reacts_to_detection)

    def decide(self, view: PlannerView) -> np.ndarray:
        """The wrapped function's headings for ``view``."""
        return self.fn(view)


def as_planner(obj: Any) -> PythonPlanner:
    """``obj`` as a planner: a [`PythonPlanner`][swarmscout.planners.PythonPlanner], an object with ``decide(view)``, or a
    function ``decide(view) -> headings`` (which then does not react to detection)."""
    if isinstance(obj, PythonPlanner) or callable(getattr(obj, "decide", None)):
        return obj
    if callable(obj):
        return FunctionPlanner(obj)
    raise PlannerError(
        f"planner: `{obj!r}` is not a planner",
        "pass a swarmscout.planners.PythonPlanner, an object with decide(view), or a function decide(view)",
    )


def planner_reacts_to_detection(obj: Any) -> bool:
    """Whether the planner ``obj`` (anything [`as_planner`][swarmscout.planners.as_planner] takes) may react to detection:
    the engine's checks of what a scenario asks of its planner read it."""
    return bool(getattr(as_planner(obj), "reacts_to_detection", False))


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


class _EngineAdapter:
    """The object the engine calls back (crates/swarmscout-py, ``PyPlanner``)."""

    def __init__(self, planner: Any, scenario: Scenario, engine: dict[str, Any], seed: int) -> None:
        self.planner = as_planner(planner)
        self.reacts_to_detection = bool(getattr(self.planner, "reacts_to_detection", False))
        self.scenario = scenario
        self.engine = engine
        self.seed = int(seed)
        self.run = 0
        self.rng = rng_for_run(seed, 0)

    def _view(self, t: float, x: np.ndarray, y: np.ndarray, h: np.ndarray, v: np.ndarray, due: np.ndarray,
              knows: np.ndarray) -> PlannerView:
        return PlannerView(
            self.scenario,
            self.engine,
            t,
            _frozen(x),
            _frozen(y),
            _frozen(h),
            _frozen(v),
            _frozen(due),
            _frozen(knows),
            self.run,
            self.rng,
        )

    def _fail(self, what: str, err: BaseException) -> PlannerError:
        name = type(self.planner).__name__
        return PlannerError(f"the Python planner `{name}` failed in {what} of run {self.run}: {type(err).__name__}: {err}")

    def begin(self, run: int, x: np.ndarray, y: np.ndarray, heading: np.ndarray, speed: np.ndarray) -> None:
        self.run = int(run)
        self.rng = rng_for_run(self.seed, run)
        init = getattr(self.planner, "init", None)
        if init is None:
            return
        none = np.zeros(len(x), dtype=bool)
        view = self._view(0.0, x, y, heading, speed, none, none)
        try:
            init(view, self.rng)
        except Exception as err:
            raise self._fail("init", err) from err

    def decide(self, t: float, x: np.ndarray, y: np.ndarray, heading: np.ndarray, speed: np.ndarray, due: np.ndarray,
               knows: np.ndarray) -> bytes:
        view = self._view(t, x, y, heading, speed, due, knows)
        try:
            out = self.planner.decide(view)
        except Exception as err:
            raise self._fail(f"decide at t = {t:g} s", err) from err
        try:
            arr = np.asarray(out, dtype=np.float64)
        except (TypeError, ValueError) as err:
            raise self._fail(f"decide at t = {t:g} s", err) from err
        if arr.shape != (view.n,):
            raise PlannerError(
                f"the Python planner returned headings of shape {arr.shape} at t = {t:g} s of run {self.run}; "
                f"decide(view) must return one heading per drone, shape ({view.n},)"
            )
        bad = view.due & ~np.isfinite(arr)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise PlannerError(
                f"the Python planner returned heading `{arr[i]}` for drone {i} at t = {t:g} s of run {self.run}",
                "headings must be finite numbers (rad)",
            )
        return np.where(view.due, arr, view.heading).astype("<f8").tobytes()


def run_python_planner(
    scenario: Scenario, planner: Any, seed: int, first: int, count: int, td: float | None
) -> pd.DataFrame:
    """Runs ``first .. first + count - 1`` of ``scenario`` with a Python planner, one after the
    other on this thread, holding the GIL (what ``simulate(..., planner=obj)`` calls)."""
    config = scenario.to_engine()  # the engine runs the Python planner, whatever the name says
    adapter = _EngineAdapter(planner, scenario, config, seed)
    return engine.frame(engine.simulate_py(engine.grouped(config), adapter, seed, first, count, td))
