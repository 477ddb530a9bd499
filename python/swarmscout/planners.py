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

import ctypes
import os
import sys
from collections.abc import Callable
from typing import Any

import numpy as np

from . import engine
from .errors import ScenarioError, SwarmscoutError
from .scenario import Scenario

__all__ = [
    "HEAP_SLACK",
    "MMAP_THRESHOLD",
    "BatchPlanner",
    "FunctionPlanner",
    "MissionPlanner",
    "PerDronePlanner",
    "PlannerBatch",
    "PlannerError",
    "PlannerView",
    "PythonPlanner",
    "as_planner",
    "batch_heap",
    "is_batch_planner",
    "keep_heap_slack",
    "pairwise_sum",
    "is_engine_planner",
    "mission_planner",
    "planner_named",
    "record_with_planner",
    "rng_for_run",
    "run_batch_planner",
    "run_engine_planner",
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


def as_planner(obj: Any) -> Any:
    """``obj`` as a planner: a [`PythonPlanner`][swarmscout.planners.PythonPlanner], an object with ``decide(view)``, or a
    function ``decide(view) -> headings`` (which then does not react to detection)."""
    if isinstance(obj, (PythonPlanner, BatchPlanner)) or callable(getattr(obj, "decide", None)):
        return obj
    if callable(obj):
        return FunctionPlanner(obj)
    raise PlannerError(
        f"planner: `{obj!r}` is not a planner",
        "pass a swarmscout.planners.PythonPlanner or BatchPlanner, an object with decide(view), or a function decide(view)",
    )


def planner_reacts_to_detection(obj: Any) -> bool:
    """Whether the planner ``obj`` (anything [`as_planner`][swarmscout.planners.as_planner] takes) may react to detection:
    the engine's checks of what a scenario asks of its planner read it."""
    if is_engine_planner(obj) or is_batch_planner(obj):
        return bool(getattr(obj, "reacts_to_detection", False))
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
) -> dict[str, Any]:
    """Runs ``first .. first + count - 1`` of ``scenario`` with a Python planner, one after the
    other on this thread, holding the GIL (what ``simulate(..., planner=obj)`` calls): the
    engine's columns."""
    config = scenario.to_engine()  # the engine runs the Python planner, whatever the name says
    adapter = _EngineAdapter(planner, scenario, config, seed)
    return engine.simulate_py(engine.grouped(config), adapter, seed, first, count, td)


# --- batched planners -------------------------------------------------------------------------


class PlannerBatch:
    """What a [`BatchPlanner`][swarmscout.planners.BatchPlanner] sees at a decision instant: K missions at once.

    Per drone, (K, N) numpy arrays (read-only): ``x``, ``y`` positions (m); ``heading`` (rad);
    ``speed`` (m/s); ``due`` (bool) the drones that decide now; ``knows`` (bool) the drones that
    know of the target; ``active`` (bool) the drones that take part now (joined and not left).
    Per mission, (K,) arrays: ``t`` mission time (s); ``run`` the run index; ``target`` the
    target index within the run; ``slot`` the mission's place in the lockstep (``0 ..
    batch_size - 1`` on one thread, from ``g * batch_size`` for the missions of the g-th thread's
    group; a slot holds one mission at a time, the next one once it ends).
    Also ``k`` the number of missions, ``n`` the number of drones, ``seed``, ``scenario``,
    ``bs``, ``comm_range``, ``bs_range``, ``sensing_range`` (as the engine uses them), and
    ``rng``, the list of the missions' numpy Generators (those of the per-mission API).

    Every mission of a batch has at least one drone due; missions with no drone due at their
    decision instant are not in it.
    """

    def __init__(self, owner: _BatchAdapter, slot: np.ndarray, t: np.ndarray, run: np.ndarray,
                 target: np.ndarray, x: np.ndarray, y: np.ndarray, heading: np.ndarray, speed: np.ndarray,
                 due: np.ndarray, knows: np.ndarray, active: np.ndarray) -> None:
        self._owner = owner
        self.scenario = owner.scenario
        self.seed = owner.seed
        self.slot, self.t, self.run, self.target = _frozen(slot), _frozen(t), _frozen(run), _frozen(target)
        self.x, self.y, self.heading, self.speed = _frozen(x), _frozen(y), _frozen(heading), _frozen(speed)
        self.due, self.knows, self.active = _frozen(due), _frozen(knows), _frozen(active)
        self.k, self.n = (int(s) for s in x.shape)
        self.bs, self.comm_range, self.bs_range, self.sensing_range = owner.ranges
        self._rng: list[np.random.Generator] | None = None
        self._dist: np.ndarray | None = None
        self._hops: np.ndarray | None = None

    @property
    def rng(self) -> list[np.random.Generator]:
        """The missions' numpy Generators, ``rng[k]`` that of mission ``k``: the Generator its
        run gets in the per-mission API ([`rng_for_run`][swarmscout.planners.rng_for_run]), created at the mission's start."""
        if self._rng is None:
            self._rng = [self._owner.rng(int(s), int(r), int(g)) for s, r, g in zip(self.slot, self.run, self.target)]
        return self._rng

    def distances(self) -> np.ndarray:
        """The (K, N, N) distances between the drones of each mission (m)."""
        if self._dist is None:
            self._dist = np.hypot(self.x[:, :, None] - self.x[:, None, :], self.y[:, :, None] - self.y[:, None, :])
        return self._dist

    def neighbours(self, range: float | None = None) -> np.ndarray:
        """The (K, N, N) boolean adjacency of the drones within ``range`` (default
        ``comm_range``) of each other, per mission (no self-loops)."""
        r = self.comm_range if range is None else float(range)
        adj = self.distances() <= r
        idx = np.arange(self.n)
        adj[:, idx, idx] = False
        return adj

    def hops_to_bs(self) -> np.ndarray:
        """The (K, N) shortest-hop counts to the BS (-1: no route), by the engine's own routing
        code (links within ``comm_range``, to the BS within ``bs_range``), as the per-mission
        view's [`PlannerView.hops_to_bs`][swarmscout.planners.PlannerView.hops_to_bs]."""
        if self._hops is None:
            rows = [engine.hops_to_bs(xs.tolist(), ys.tolist(), self.bs, self.comm_range, self.bs_range)
                    for xs, ys in zip(self.x, self.y)]
            self._hops = _frozen(np.asarray(rows, dtype=np.int64).reshape(self.k, self.n))
        return self._hops

    def next_hops(self) -> np.ndarray:
        """The (K, N) next hops toward the BS: a drone index, -1 for the BS itself (one hop
        away), -2 without a route; ties go to the nearest neighbour, then to the lowest index,
        as the per-mission view's [`PlannerView.next_hops`][swarmscout.planners.PlannerView.next_hops]."""
        hops = self.hops_to_bs()
        d = self.distances()
        cand = (hops[:, None, :] == hops[:, :, None] - 1) & (d <= self.comm_range) & (hops[:, :, None] > 1)
        near = np.where(cand, d, np.inf)
        best = np.argmin(near, axis=2)  # the first (lowest index) of the nearest
        out = np.where(cand.any(axis=2), best, -2)
        return np.where(hops == 1, -1, out).astype(np.int64)


def pairwise_sum(a: np.ndarray) -> np.ndarray:
    """``a.sum(axis=0)``, added in the order numpy's own ``sum`` adds along the last axis (its
    pairwise summation over contiguous rows): the bits of
    ``np.ascontiguousarray(np.moveaxis(a, 0, -1)).sum(axis=-1)``, computed with one vector
    operation per group of rows instead of one reduction per element of the result.

    A batched planner that lays its drone pairs out with the summed-over drone first, shape
    (N, K, N), sums them with this at the speed of elementwise numpy, and still gets the bits of
    a per-mission planner that sums its (N, N) arrays with ``.sum(axis=-1)``."""
    a = np.asarray(a)
    n = a.shape[0]
    if n == 0:
        return np.zeros(a.shape[1:], dtype=a.dtype)
    total = _pairwise_rows(a)
    total += 0.0  # numpy starts its sums at +0.0: an all-zero sum is +0.0
    return total


def _pairwise_rows(a: np.ndarray) -> np.ndarray:
    # numpy's pairwise_sum: below 8 terms one after the other; up to 128, eight running sums
    # (terms i, i + 8, i + 16, ...) added as a tree, then the rest one by one; above, two halves
    n = a.shape[0]
    if n < 8:
        res = a[0].copy()
        for i in range(1, n):
            res += a[i]
        return res
    if n <= 128:
        m = n - n % 8
        r = a[0:8] + a[8:16] if m >= 16 else a[0:8].copy()
        for i in range(16, m, 8):
            r += a[i:i + 8]
        res = (r[0] + r[1]) + (r[2] + r[3])
        res += (r[4] + r[5]) + (r[6] + r[7])
        for i in range(m, n):
            res += a[i]
        return res
    half = n // 2
    half -= half % 8
    res = _pairwise_rows(a[:half])
    res += _pairwise_rows(a[half:])
    return res


class BatchPlanner:
    """Base class of batched planners written in Python: ``decide(batch)`` gets K missions at
    once (a [`PlannerBatch`][swarmscout.planners.PlannerBatch]) and returns their (K, N) headings (rad), of which only the due
    drones' are used. The engine steps ``batch_size`` missions in lockstep and calls Python once
    per decision instant for all of them; each mission's record is the one it has when run alone
    with the same decisions."""

    #: Whether ``decide`` depends on who knows of the target (``batch.knows``).
    reacts_to_detection: bool = False
    #: Missions stepped together (set it on the class or on an instance). The default suits
    #: planners over the drone pairs of tens of drones: at 26 drones the coverage twin ran 1.06
    #: to 1.35 times faster at 256 than at 64, more missions sharing each call's fixed costs.
    batch_size: int = 256

    def init(self, batch: PlannerBatch) -> None:
        """Called for the missions that start (``t = 0``, the swarm as launched, no drone due),
        before their first decision; reset per-mission state (keyed by ``batch.slot``) here."""

    def decide(self, batch: PlannerBatch) -> np.ndarray:
        """The new heading (rad) of every drone of every mission, shape (K, N)."""
        raise NotImplementedError("a BatchPlanner must implement decide(batch) -> (K, N) headings")


def is_batch_planner(obj: Any) -> bool:
    """Whether ``obj`` is a batched planner (a [`BatchPlanner`][swarmscout.planners.BatchPlanner])."""
    return isinstance(obj, BatchPlanner)


class _BatchAdapter:
    """The object the engine calls back for a batched planner (crates/swarmscout-py, lockstep)."""

    def __init__(self, planner: BatchPlanner, scenario: Scenario, config: dict[str, Any], seed: int) -> None:
        self.planner = planner
        self.name = type(planner).__name__
        self.reacts_to_detection = bool(getattr(planner, "reacts_to_detection", False))
        self.has_init = type(planner).init is not BatchPlanner.init
        self.scenario = scenario
        self.seed = int(seed)
        side = float(config["area_side"])
        self.ranges = ((side / 2.0, side / 2.0), float(config["comm_range"]), float(config["bs_range"]),
                       float(config["sensing_range"]))
        self._rngs: dict[int, tuple[int, int, np.random.Generator]] = {}

    def rng(self, slot: int, run: int, target: int) -> np.random.Generator:
        """The Generator of the mission in ``slot``: created afresh when a new mission is there."""
        held = self._rngs.get(slot)
        if held is None or held[:2] != (run, target):
            held = (run, target, rng_for_run(self.seed, run))
            self._rngs[slot] = held
        return held[2]

    def _missions(self, batch: PlannerBatch) -> str:
        runs = ", ".join(str(int(r)) for r in batch.run[:8]) + (", ..." if batch.k > 8 else "")
        return f"the missions (seed {self.seed}, runs {runs})"

    def _fail(self, what: str, batch: PlannerBatch, err: BaseException) -> PlannerError:
        return PlannerError(
            f"the batch planner `{self.name}` failed in {what} of {self._missions(batch)}: {type(err).__name__}: {err}"
        )

    def begin(self, *arrays: np.ndarray) -> None:
        batch = PlannerBatch(self, *arrays)
        try:
            self.planner.init(batch)
        except Exception as err:
            raise self._fail("init", batch, err) from err

    def decide(self, *arrays: np.ndarray) -> np.ndarray:
        batch = PlannerBatch(self, *arrays)
        try:
            out = self.planner.decide(batch)
            arr = np.asarray(out, dtype=np.float64)
        except Exception as err:
            raise self._fail(f"decide at t = {batch.t.min():g} s", batch, err) from err
        if arr.shape != (batch.k, batch.n):
            raise PlannerError(
                f"the batch planner `{self.name}` returned headings of shape {arr.shape} for {self._missions(batch)}",
                f"decide(batch) must return one heading per drone and mission, shape ({batch.k}, {batch.n})",
            )
        bad = batch.due & ~np.isfinite(arr)
        if bad.any():
            k, i = (int(v) for v in np.argwhere(bad)[0])
            raise PlannerError(
                f"the batch planner `{self.name}` returned heading `{arr[k, i]}` for drone {i} of the mission "
                f"(seed {self.seed}, run {int(batch.run[k])}) at t = {batch.t[k]:g} s",
                "headings must be finite numbers (rad)",
            )
        return np.ascontiguousarray(arr)


def check_batch_size(value: Any) -> int:
    """A batched planner's ``batch_size``, checked: a whole number >= 1."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise PlannerError(f"batch_size: `{value!r}` is not a whole number >= 1", "missions stepped together, e.g. 256")
    return int(value)


#: Freed heap kept by the C library at least, once a batched planner has run (see
#: ``keep_heap_slack``).
HEAP_SLACK = 64 << 20
#: The size from which glibc's malloc gives a block its own mapping instead of heap memory, as
#: ``keep_heap_slack`` sets it: the most glibc allows on 64-bit systems (half of a thread
#: heap's 64 MiB), 512 KiB on 32-bit ones.
MMAP_THRESHOLD = (32 << 20) if ctypes.sizeof(ctypes.c_void_p) == 8 else (512 << 10)
#: The pad asked for so far: None before the first look, 0 when it is not ours to set (not
#: glibc, or the user's own pad), -1 before the first request.
_heap_slack: int | None = None

_M_TOP_PAD, _M_MMAP_THRESHOLD = -2, -3


def _user_set(env: str, tunable: str) -> bool:
    """Whether the user chose a malloc setting, by its environment variable or glibc tunable."""
    return env in os.environ or tunable in os.environ.get("GLIBC_TUNABLES", "")


def keep_heap_slack(pad: int = HEAP_SLACK) -> bool:
    """Asks glibc's malloc to keep ``pad`` bytes of freed memory at the top of each heap
    instead of giving it back to the kernel (``mallopt(M_TOP_PAD)``; only ever raised within a
    process), and to serve blocks below [`MMAP_THRESHOLD`][swarmscout.planners.MMAP_THRESHOLD]
    from its heaps; returns whether a pad of at least ``pad`` is in effect.

    A batched planner's numpy temporaries ((N, K, N) arrays: a few MB per decision instant)
    are freed at the end of each call, and glibc returns the top of its heap to the kernel as
    soon as 128 KiB of it is free; the next call then faults every page in again. For the
    batched coverage twin that was 40% of its time (1.4 s of system time in 3.7 s, 450,000
    page faults, for 400 runs of 26 drones). The pad keeps at most ``pad`` bytes that were in
    use anyway.

    Setting the pad also stops glibc from adapting its mmap threshold (the size from which a
    block gets a mapping of its own, unmapped when freed), leaving it where it stood, 128 KiB in
    a young process. A thread whose heap had little room at its top then got every array by a
    fresh mapping: after a two-thread run of a built-in planner, a two-thread batched run of
    2000 runs took 1.1 million page faults and ran at half speed. So the threshold is raised
    with the pad.

    Nothing changes where the C library is not glibc. A pad the user has set
    (``MALLOC_TOP_PAD_``, or ``glibc.malloc.top_pad`` in ``GLIBC_TUNABLES``) is left as it is,
    and so is the threshold (``MALLOC_MMAP_THRESHOLD_``, ``glibc.malloc.mmap_threshold``)."""
    global _heap_slack
    if isinstance(pad, bool) or not isinstance(pad, (int, np.integer)) or not 0 <= pad < 2**31:
        raise SwarmscoutError(f"pad: `{pad!r}` is not a size in bytes", "a whole number from 0 to 2**31 - 1")
    if _heap_slack is None:
        chosen = _user_set("MALLOC_TOP_PAD_", "malloc.top_pad")
        _heap_slack = -1 if sys.platform.startswith("linux") and not chosen else 0
    if _heap_slack == 0:
        return False
    if pad > _heap_slack:
        try:
            libc = ctypes.CDLL(None)
            if not hasattr(libc, "gnu_get_libc_version"):
                _heap_slack = 0
                return False
            libc.mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
            libc.mallopt.restype = ctypes.c_int
            if libc.mallopt(_M_TOP_PAD, int(pad)) != 1:
                return _heap_slack >= pad
            if _heap_slack < 0 and not _user_set("MALLOC_MMAP_THRESHOLD_", "malloc.mmap_threshold"):
                libc.mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)
        except (OSError, AttributeError):
            _heap_slack = 0
            return False
        _heap_slack = int(pad)
    return _heap_slack >= pad


def batch_heap(batch: int, drones: int) -> int:
    """The heap pad for a batched planner over ``batch`` missions of ``drones`` drones: room for
    16 float64 arrays of shape (N, K, N) (what a planner over the drone pairs holds at once), and
    at least [`HEAP_SLACK`][swarmscout.planners.HEAP_SLACK]."""
    return max(HEAP_SLACK, min(16 * 8 * batch * drones * drones, 2**31 - 1))


def run_batch_planner(
    scenario: Scenario, planner: BatchPlanner, seed: int, first: int, count: int, td: float | None, threads: int
) -> dict[str, Any]:
    """Runs ``first .. first + count - 1`` of ``scenario`` with a batched Python planner: the
    runs split into ``threads`` contiguous groups (0: one per core) of ``planner.batch_size``
    missions in lockstep, each stepped by a thread of its own which calls the planner for its
    missions (the records do not depend on either; what ``simulate(..., planner=obj)`` calls):
    the engine's columns. The C library is first asked to keep the batch's temporaries in the
    heap ([`keep_heap_slack`][swarmscout.planners.keep_heap_slack])."""
    config = scenario.to_engine()
    adapter = _BatchAdapter(planner, scenario, config, seed)
    batch = check_batch_size(getattr(planner, "batch_size", BatchPlanner.batch_size))
    keep_heap_slack(batch_heap(batch, scenario.drones))
    return engine.simulate_batch_py(engine.grouped(config), adapter, seed, first, count, td, batch, threads)


# --- one mission stepped with a planner written in Python ------------------------------------


class MissionPlanner:
    """A planner written in Python deciding for one steppable engine mission whose headings come
    from outside (what [`swarmscout.Mission`][swarmscout.Mission] and [`swarmscout.record`][swarmscout.record] use with
    ``planner=obj``): started with the swarm as launched, then asked once at every decision
    instant with a drone due, its headings set on the mission. A per-mission planner sees the
    view [`simulate`][swarmscout.simulate] gives it; a batched one a batch of this one mission
    (slot 0). Either way the mission is the one ``simulate(..., planner=obj)`` runs, bit for bit,
    and a planner that fails raises [`PlannerError`][swarmscout.planners.PlannerError] as there."""

    def __init__(self, planner: Any, scenario: Scenario, config: dict[str, Any], seed: int, run: int,
                 target: int) -> None:
        self.batched = is_batch_planner(planner)
        self.adapter: Any = (_BatchAdapter(planner, scenario, config, seed) if self.batched
                             else _EngineAdapter(planner, scenario, config, seed))
        self.reacts_to_detection = self.adapter.reacts_to_detection
        self.run_index, self.target = int(run), int(target)
        self._decided_at: float | None = None
        self._epoch = engine.interrupts()  # interrupt() from now on stops the mission, as Ctrl-C does

    def _mission(self, *arrays: np.ndarray) -> tuple[np.ndarray, ...]:
        """``slot, t, run, target`` and the per-drone ``arrays`` as a batch of this one mission."""
        t = arrays[0]
        head = (np.zeros(1, np.uint64), np.array([t], np.float64), np.array([self.run_index], np.uint64),
                np.array([self.target], np.uint32))
        return head + tuple(np.ascontiguousarray(a).reshape(1, -1) for a in arrays[1:])

    def begin(self, m: Any) -> None:
        """The planner's start of run, before the first decision of ``m`` (an engine mission
        made with ``outside``)."""
        x, y, heading, speed = m.launch()
        if not self.batched:
            self.adapter.begin(self.run_index, x, y, heading, speed)
        elif self.adapter.has_init:
            none = np.zeros(len(x), bool)
            self.adapter.begin(*self._mission(0.0, x, y, heading, speed, none, none, m.observe()["active"]))

    def decide(self, m: Any) -> None:
        """The planner's headings for the decision that starts now, set on ``m`` (once per
        decision instant; nothing between two, once the mission is over, or with no drone due)."""
        if engine.interrupts() != self._epoch:
            raise KeyboardInterrupt("interrupted")
        if m.done or not m.at_decision or self._decided_at == m.time:
            return
        self._decided_at = m.time
        state = m.decision()
        if state is None:
            return
        t, x, y, heading, speed, due, knows, active = state
        if self.batched:
            out = np.where(due, self.adapter.decide(*self._mission(t, x, y, heading, speed, due, knows, active))[0],
                           heading)
        else:
            out = engine.headings(self.adapter.decide(t, x, y, heading, speed, due, knows))
        m.set_headings(out.tolist())

    def run(self, m: Any) -> None:
        """``m`` to its end, the planner deciding at every decision instant on the way."""
        while not m.done:
            self.decide(m)
            m.step_decisions(1)


def mission_planner(scenario: Scenario, planner: Any) -> Any:
    """The planner written in Python that flies a steppable mission of ``scenario``: ``planner``,
    or the one the scenario's ``planner`` field names outside the engine; None for the
    scenario's built-in planner. Raises [`ScenarioError`][swarmscout.errors.ScenarioError] when
    there is none to step."""
    from .scenario import PYTHON_PLANNER, is_outside_planner

    if planner is None and scenario.planner != PYTHON_PLANNER and is_outside_planner(scenario.planner):
        planner = planner_named(scenario.planner)
    if planner is None and scenario.planner == PYTHON_PLANNER:
        raise ScenarioError(
            "planner: `python` has no planner inside the engine to step",
            "give the Python planner with planner=obj (Mission, record), or choose a built-in planner",
        )
    if is_engine_planner(planner):
        raise ScenarioError(
            f"planner: `{scenario.planner}` is compiled outside swarmscout and runs only in its own engine",
            "run it with simulate() or sweep(); missions and recordings step built-in planners and planners "
            "written in Python",
        )
    return planner


def record_with_planner(scenario: Scenario, planner: Any, seed: int, run: int, td: float | None,
                        until_end: bool) -> dict[str, Any]:
    """Run ``run`` of ``scenario`` frame by frame with a planner written in Python (what
    ``swarmscout.record(..., planner=obj)`` calls): what [`engine.record`][swarmscout.engine.record] gives."""
    config = scenario.to_engine()
    driver = MissionPlanner(planner, scenario, config, seed, run, 0)
    m = engine.EngineMission(engine.grouped(config), seed, run, 0, td, until_end, driver.reacts_to_detection, True)
    driver.begin(m)
    driver.run(m)
    return m.recording()


# --- planners named in scenarios --------------------------------------------------------------


def is_engine_planner(obj: Any) -> bool:
    """Whether ``obj`` is a planner compiled outside swarmscout, run by its own engine at engine
    speed: an object with ``simulate_runs(config_json, seed, first_run, runs, threads,
    target_duration) -> columns`` (what the planner crate template's extension registers)."""
    return callable(getattr(obj, "simulate_runs", None))


def planner_named(name: str) -> Any:
    """The planner that a scenario's ``planner`` field names outside the engine: an import path
    ``python:package.module:Name``, or a planner an installed package registers (entry point
    group ``swarmscout.planners``). A class is instantiated without arguments. Raises
    [`PlannerError`][swarmscout.planners.PlannerError] naming the planner when it cannot be loaded."""
    from importlib import import_module

    from .scenario import PYTHON_PATH_PREFIX, registered_planners

    try:
        if name.startswith(PYTHON_PATH_PREFIX):
            module, _, attr = name[len(PYTHON_PATH_PREFIX):].partition(":")
            obj: Any = import_module(module)
            for part in attr.split("."):
                obj = getattr(obj, part)
        else:
            entry = registered_planners().get(name)
            if entry is None:
                raise LookupError("no installed package registers it (entry point group `swarmscout.planners`)")
            obj = entry.load()
        if isinstance(obj, type):
            obj = obj()
    except Exception as err:
        raise PlannerError(
            f"planner: `{name}` cannot be loaded: {type(err).__name__}: {err}",
            "install the package that holds it in the Python environment where the runs happen (every worker's)",
        ) from None
    if not (is_engine_planner(obj) or is_batch_planner(obj)):
        obj = as_planner(obj)
    return obj


def run_engine_planner(
    scenario: Scenario, planner: Any, seed: int, first: int, count: int, td: float | None, threads: int
) -> dict[str, Any]:
    """Runs ``first .. first + count - 1`` of ``scenario`` with a planner compiled outside
    swarmscout ([`is_engine_planner`][swarmscout.planners.is_engine_planner]), in parallel on ``threads`` threads by its own
    engine: the engine's columns."""
    import json

    config = json.dumps(engine.grouped(scenario.to_engine()))
    try:
        return planner.simulate_runs(config, seed, first, count, threads, td)
    except ValueError as err:
        raise engine.EngineError(f"the planner `{scenario.planner}` refused the runs: {err}") from None
