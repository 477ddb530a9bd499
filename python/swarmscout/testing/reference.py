"""A plain numpy implementation of the reference model (docs/model.md sections 2-8).

This is the test oracle and the speed baseline of the Rust engine: written to be read
next to docs/model.md, not to be fast. It vectorises over drones within one increment and
loops over increments. Its random streams are its own (numpy's PCG64 seeded by
``SeedSequence([seed, run])``): it matches the engine in distribution, not run by run.

Lengths are in metres, times in seconds, speeds in metres per second, angles in radians.

Details docs/model.md leaves open, as read here:

- ``speed_model = uniform_per_decision``: speeds are redrawn at every decision time after
  t = 0, before the planner decides (so its predictions use the new speeds).
- ``info = component``: knowledge spreads over drone links at increment ends, after the
  route check of that increment end.
- Connectivity planner: a resultant ``Theta_c + unit(LCP - P)`` of exactly zero keeps the
  heading; after 64 failed draws into A_s a drone at the BS's own position keeps its heading.
- Static network and simultaneous first entries: the detector is the lowest index.
- ``hops`` is the smallest hop count among the knowers that have a route.

>>> from swarmscout.scenario import Scenario
>>> rec = reference_simulate(Scenario(drones=6, mission_time=300.0, time_step=0.5), runs=3, seed=1)
>>> list(rec.columns)
['run', 't_start', 'target_x', 'target_y', 't_detect', 'detector', 'immediate', 't_notify', 'hops']
>>> len(rec)
3
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from ..scenario import Scenario

__all__ = ["hop_counts", "reference_simulate", "reference_trajectory"]

#: Failed uniform draws after which a drone heads for the centre (boundary) or the BS (A_s).
MAX_DRAWS = 64

#: The readings this module implements, per field; anything else raises NotImplementedError.
_SUPPORTED: dict[str, tuple[object, ...]] = {
    "planner": ("coverage", "connectivity", "static"),
    "speed_model": ("fixed", "uniform", "uniform_per_decision"),
    "initial_heading": ("uniform", "spread"),
    "boundary_rule": ("resample",),
    "boundary_resets_timer": (False,),
    "decision_every": ("period", "increment"),
    "coverage_neighbor_range": ("comm", "sensing"),
    "predict_moves": ("all",),
    "predict_boundary": ("straight", "clip"),
    "next_hop_tie": ("nearest", "lowest_index"),
    "last_contact_point": ("link_break", "neighbor_position"),
    "info": ("sensed", "component"),
    "target_start": ("zero", "fixed"),
    "detection": ("exact",),
    "immediate_check": ("instant",),
}

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


def _check_supported(scenario: Scenario) -> None:
    """Raise NotImplementedError naming the first field whose reading is not implemented here."""
    for field, allowed in _SUPPORTED.items():
        value = getattr(scenario, field)
        if value not in allowed:
            raise NotImplementedError(
                f"reference: {field} = {value!r} is not implemented (supported: {', '.join(map(repr, allowed))})"
            )


@dataclass(frozen=True)
class _World:
    """The numbers of one scenario, resolved (ground ranges with altitude)."""

    side: float  # L (m)
    drones: int  # N
    sensing: float  # r on the ground (m)
    comm: float  # r_c (m)
    bs_range: float  # r_bs on the ground (m)
    t_s: float  # decision period (s)
    t_i: float  # increment (s)
    steps_per_decision: int
    mission: float  # T (s)

    @property
    def centre(self) -> FloatArray:
        return np.array([self.side / 2.0, self.side / 2.0])

    @staticmethod
    def of(s: Scenario) -> "_World":
        engine = s.to_engine()
        return _World(
            side=s.area_side,
            drones=s.drones,
            sensing=float(engine["sensing_range"]),
            comm=s.comm_range,
            bs_range=float(engine["bs_range"]),
            t_s=s.decision_period,
            t_i=s.time_step,
            steps_per_decision=s.steps_per_decision,
            mission=s.mission_time,
        )


# ------------------------------------------------------------------------------------------
# geometry and graphs


def _unit(theta: FloatArray) -> FloatArray:
    """Unit heading vectors, shape (N, 2)."""
    out = np.empty(np.shape(theta) + (2,))
    out[..., 0] = np.cos(theta)
    out[..., 1] = np.sin(theta)
    return out


def _inside(points: FloatArray, side: float) -> BoolArray:
    """Whether points (..., 2) lie in the closed square [0, side]^2."""
    return np.all((points >= 0.0) & (points <= side), axis=-1)


def _distances(points: FloatArray) -> FloatArray:
    """Pairwise distances (N, N) (m)."""
    diff = points[:, None, :] - points[None, :, :]
    return np.hypot(diff[..., 0], diff[..., 1])


def hop_counts(points: FloatArray, bs: FloatArray, comm_range: float, bs_range: float) -> FloatArray:
    """Shortest-hop distance of every drone to the BS over the disc graph (hops; inf if none).

    Drones are linked at distance <= ``comm_range``, a drone and the BS at <= ``bs_range``.
    A drone linked to the BS directly is 1 hop away.

    >>> pts = np.array([[0.0, 0.0], [900.0, 0.0], [1800.0, 0.0], [5000.0, 0.0]])
    >>> hop_counts(pts, np.array([-500.0, 0.0]), 1000.0, 1000.0).tolist()
    [1.0, 2.0, 3.0, inf]
    """
    linked = _distances(points) <= comm_range
    np.fill_diagonal(linked, False)
    hops = np.full(len(points), np.inf)
    frontier = np.hypot(*(points - bs).T) <= bs_range
    reached = frontier.copy()
    level = 1
    while frontier.any():
        hops[frontier] = level
        frontier = linked[frontier].any(axis=0) & ~reached
        reached |= frontier
        level += 1
    return hops


def _components_of(points: FloatArray, comm_range: float, seeds: BoolArray) -> BoolArray:
    """The drones connected (drone links only) to any of ``seeds``, seeds included."""
    linked = _distances(points) <= comm_range
    reached = seeds.copy()
    frontier = seeds.copy()
    while frontier.any():
        frontier = linked[frontier].any(axis=0) & ~reached
        reached |= frontier
    return reached


def _first_entry(p0: FloatArray, p1: FloatArray, target: FloatArray, r: float) -> FloatArray:
    """Fraction s in [0, 1] of the segment p0 -> p1 where each drone first is within r of the target.

    inf where the segment never comes within r. Exact: the smaller root of
    ``|p0 + s (p1 - p0) - target|^2 = r^2``.
    """
    d0 = p0 - target
    seg = p1 - p0
    a = np.einsum("ij,ij->i", seg, seg)
    c = np.einsum("ij,ij->i", d0, d0) - r * r
    never = np.full(len(p0), np.inf)
    # quick exit: a segment starting at distance > r + its length cannot reach the disc
    reachable = c <= a + 2.0 * r * np.sqrt(a)  # |d0|^2 <= (r + |seg|)^2
    if not reachable.any():
        return never
    b = np.einsum("ij,ij->i", d0, seg)
    disc = b * b - a * c
    hit = reachable & (a > 0) & (disc >= 0)
    s = never
    s[hit] = (-b[hit] - np.sqrt(disc[hit])) / a[hit]
    s[(s < 0.0) | (s > 1.0)] = np.inf
    s[c <= 0.0] = 0.0
    return s


# ------------------------------------------------------------------------------------------
# planners (docs/model.md sections 5 and 6): new headings from one snapshot


def _coverage_headings(s: Scenario, w: _World, pos: FloatArray, theta: FloatArray) -> FloatArray:
    """Coverage planner, section 5: unit attraction 1/r along the heading, 1/d repulsion."""
    reach = w.comm if s.coverage_neighbor_range == "comm" else w.sensing
    d = _distances(pos)
    neighbour = d <= reach
    np.fill_diagonal(neighbour, False)
    push = neighbour & (d > 0)  # co-located pairs have no direction: skipped
    away = pos[:, None, :] - pos[None, :, :]  # P_i - P_j, length d_ij
    with np.errstate(invalid="ignore", divide="ignore"):
        force = np.where(push[..., None], away / (d * d)[..., None], 0.0)  # (1 / d) * unit
    resultant = _unit(theta) / w.sensing + s.repulsion_gain * force.sum(axis=1)
    new = np.arctan2(resultant[:, 1], resultant[:, 0])
    return np.where(neighbour.any(axis=1), new, theta)


def _contact_time(dp: FloatArray, dv: FloatArray, comm: float) -> float:
    """Link-expiration time (s) for relative position dp and velocity dv; inf when dv = 0."""
    vv = float(dv @ dv)
    if vv == 0.0:
        return math.inf
    pv = float(dp @ dv)
    disc = pv * pv + vv * (comm * comm - float(dp @ dp))
    return (-pv + math.sqrt(max(disc, 0.0))) / vv


def _draw_into_bs_disc(
    w: _World, p: FloatArray, speed: float, current: float, rng: np.random.Generator
) -> float:
    """Section 6 step 3: a uniform heading with P + V t_s Theta inside A_s; else toward the BS."""
    bs = w.centre
    for _ in range(MAX_DRAWS):
        th = rng.uniform(0.0, 2.0 * math.pi)
        q = p + speed * w.t_s * np.array([math.cos(th), math.sin(th)])
        if math.hypot(*(q - bs)) <= w.bs_range:
            return th
    to_bs = bs - p
    return math.atan2(to_bs[1], to_bs[0]) if np.any(to_bs != 0.0) else current


def _connectivity_headings(
    s: Scenario, w: _World, pos: FloatArray, theta: FloatArray, speed: FloatArray, rng: np.random.Generator
) -> FloatArray:
    """Connectivity planner, section 6, every drone from the same snapshot."""
    vel = speed[:, None] * _unit(theta)
    bs = w.centre
    p_plus = pos + vel * w.t_i  # R+
    p_next = pos + vel * w.t_s  # R_next
    if s.predict_boundary == "clip":
        p_plus = np.clip(p_plus, 0.0, w.side)
        p_next = np.clip(p_next, 0.0, w.side)
    hops_next = hop_counts(p_next, bs, w.comm, w.bs_range)
    hops_plus = hop_counts(p_plus, bs, w.comm, w.bs_range)
    d_plus = _distances(p_plus)
    d_now = _distances(pos)
    near_bs_now = np.hypot(*(pos - bs).T) <= w.bs_range
    new = theta.copy()
    for i in range(w.drones):
        if np.isfinite(hops_next[i]):  # step 2: connected at t + t_s
            continue
        if near_bs_now[i]:  # step 3: the BS is a neighbour now
            new[i] = _draw_into_bs_disc(w, pos[i], float(speed[i]), float(theta[i]), rng)
            continue
        lcp = _stay_with(s, w, i, pos, vel, hops_plus, d_plus, d_now)
        if lcp is None:  # isolated: keep the heading
            continue
        pull = lcp - pos[i]
        norm = math.hypot(pull[0], pull[1])
        if norm == 0.0:  # LCP = P_i: the pull has no direction
            continue
        total = np.array([math.cos(theta[i]), math.sin(theta[i])]) + pull / norm
        if np.all(total == 0.0):
            continue
        new[i] = math.atan2(total[1], total[0])
    return new


def _stay_with(
    s: Scenario,
    w: _World,
    i: int,
    pos: FloatArray,
    vel: FloatArray,
    hops_plus: FloatArray,
    d_plus: FloatArray,
    d_now: FloatArray,
) -> FloatArray | None:
    """Section 6 step 4: the last contact point LCP_ij of the node drone i stays with, or None."""
    if np.isfinite(hops_plus[i]):  # next hop in R+
        h = hops_plus[i]
        if h == 1:
            return w.centre  # the BS itself (reached within t_i)
        candidates = np.flatnonzero((hops_plus == h - 1) & (d_plus[i] <= w.comm))
        if s.next_hop_tie == "nearest":
            j = int(candidates[np.argmin(d_plus[i, candidates])])
        else:
            j = int(candidates[0])
    else:
        neighbours = np.flatnonzero(d_now[i] <= w.comm)
        neighbours = neighbours[neighbours != i]
        if neighbours.size == 0:
            return None
        t_c = [_contact_time(pos[j] - pos[i], vel[j] - vel[i], w.comm) for j in neighbours]
        j = int(neighbours[int(np.argmax(t_c))])  # first maximum: ties go to the lowest index
    if s.last_contact_point == "neighbor_position":
        return pos[j]
    t_c = _contact_time(pos[j] - pos[i], vel[j] - vel[i], w.comm)
    return pos[j] if math.isinf(t_c) else pos[j] + vel[j] * t_c


def _boundary_rule(
    w: _World, pos: FloatArray, theta: FloatArray, heading: FloatArray, speed: FloatArray, rng: np.random.Generator
) -> tuple[FloatArray, FloatArray]:
    """Section 4: resample a uniform heading until the next step stays in A; else head to the centre.

    ``heading`` holds the unit vectors of ``theta``; returns both, updated (copies if changed).
    """
    step = speed * w.t_i
    out = np.flatnonzero(~_inside(pos + step[:, None] * heading, w.side))
    if out.size == 0:
        return theta, heading
    theta = theta.copy()
    for i in out:
        for _ in range(MAX_DRAWS):
            th = rng.uniform(0.0, 2.0 * math.pi)
            if _inside(pos[i] + step[i] * np.array([math.cos(th), math.sin(th)]), w.side):
                theta[i] = th
                break
        else:
            to_c = w.centre - pos[i]
            theta[i] = math.atan2(to_c[1], to_c[0])
    return theta, _unit(theta)


# ------------------------------------------------------------------------------------------
# motion: the trajectories do not depend on the target


@dataclass
class _Increment:
    t: float  # start time (s)
    dt: float  # length (s), t_i except the last
    start: FloatArray  # positions at t (N, 2)
    end: FloatArray  # positions at t + dt (N, 2)


def _launch(s: Scenario, rng: np.random.Generator) -> tuple[FloatArray, FloatArray]:
    """Initial headings and speeds (drawn in that order)."""
    n = s.drones
    if s.initial_heading == "uniform":
        theta = rng.uniform(0.0, 2.0 * math.pi, size=n)
    else:
        theta = (rng.uniform(0.0, 2.0 * math.pi) + 2.0 * math.pi * np.arange(n) / n) % (2.0 * math.pi)
    return theta, _draw_speeds(s, rng)


def _draw_speeds(s: Scenario, rng: np.random.Generator) -> FloatArray:
    if s.speed_model == "fixed":
        return np.full(s.drones, s.speed)
    return rng.uniform(0.0, s.speed, size=s.drones)


def _motion(s: Scenario, rng: np.random.Generator) -> Iterator[_Increment]:
    """The increments of one mobile run: decide -> boundary rule -> move (sections 2, 4-6)."""
    w = _World.of(s)
    pos = np.tile(w.centre, (w.drones, 1))
    theta, speed = _launch(s, rng)
    heading = _unit(theta)
    increments = max(1, math.ceil(w.mission / w.t_i - 1e-9))
    for k in range(increments):
        t = k * w.t_i
        dt = min(w.t_i, w.mission - t)
        if dt <= 0.0:
            break
        if s.decision_every == "increment" or k % w.steps_per_decision == 0:
            if s.speed_model == "uniform_per_decision" and k > 0:
                speed = _draw_speeds(s, rng)
            if s.planner == "coverage":
                theta = _coverage_headings(s, w, pos, theta)
            else:
                theta = _connectivity_headings(s, w, pos, theta, speed, rng)
            heading = _unit(theta)
        theta, heading = _boundary_rule(w, pos, theta, heading, speed, rng)
        end = pos + (speed * dt)[:, None] * heading
        yield _Increment(t, dt, pos, end)
        pos = end


def reference_trajectory(scenario: Scenario, seed: int = 0, run: int = 0) -> tuple[FloatArray, FloatArray]:
    """Times (K+1,) (s) and drone positions (K+1, N, 2) (m) of one run at every increment end.

    Uses the same random stream as [`reference_simulate`][swarmscout.testing.reference.reference_simulate] (the target is drawn first).
    """
    _check_supported(scenario)
    rng = _rng(seed, run)
    w = _World.of(scenario)
    rng.uniform(0.0, w.side, size=2)  # the target
    if scenario.planner == "static":
        pos = rng.uniform(0.0, w.side, size=(w.drones, 2))
        return np.array([0.0, w.mission]), np.stack([pos, pos])
    times, frames = [0.0], [np.tile(w.centre, (w.drones, 1))]
    for inc in _motion(scenario, rng):
        times.append(inc.t + inc.dt)
        frames.append(inc.end)
    return np.array(times), np.stack(frames)


# ------------------------------------------------------------------------------------------
# detection and notification (section 7)


def _rng(seed: int, run: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([seed, run]))


def _empty_record(run: int, t0: float, target: FloatArray) -> dict[str, object]:
    return {
        "run": run,
        "t_start": t0,
        "target_x": float(target[0]),
        "target_y": float(target[1]),
        "t_detect": math.nan,
        "detector": pd.NA,
        "immediate": False,
        "t_notify": math.nan,
        "hops": pd.NA,
    }


def _static_run(s: Scenario, w: _World, rng: np.random.Generator, rec: dict[str, object], target: FloatArray) -> None:
    """Static network: drones uniform in A; detection at t_0 or never; immediate or never."""
    pos = rng.uniform(0.0, w.side, size=(w.drones, 2))
    sensed = np.hypot(*(pos - target).T) <= w.sensing
    if not sensed.any():
        return
    rec["t_detect"] = 0.0
    rec["detector"] = int(np.flatnonzero(sensed)[0])
    hops = hop_counts(pos, w.centre, w.comm, w.bs_range)[sensed]
    if np.isfinite(hops).any():
        rec["immediate"] = True
        rec["t_notify"] = 0.0
        rec["hops"] = int(hops.min())


def _mobile_run(s: Scenario, w: _World, rng: np.random.Generator, rec: dict[str, object], target: FloatArray, t0: float) -> None:
    """Coverage or connectivity run until the BS is notified or the mission ends."""
    sensed_at = np.full(w.drones, np.inf)  # absolute sensing time of each drone (s)
    told = np.zeros(w.drones, dtype=bool)  # info = component: drones told by a knower
    detected = False
    for inc in _motion(s, rng):
        t_end = inc.t + inc.dt
        if t_end < t0:
            continue  # the target is not there yet
        # detection: exact first entry of the sensing disc, from the target's appearance
        if inc.t >= t0:
            t_from, start = inc.t, inc.start
        else:  # the target appears within this increment
            t_from = t0
            start = inc.start + ((t0 - inc.t) / inc.dt) * (inc.end - inc.start)
        frac = _first_entry(start, inc.end, target, w.sensing)
        hit = np.isfinite(frac)
        if hit.any():
            t_hit = np.full(w.drones, np.inf)
            t_hit[hit] = t_from + frac[hit] * (t_end - t_from)
            sensed_at = np.minimum(sensed_at, t_hit)
        if not detected and hit.any():
            detected = True
            t_star = float(sensed_at.min())
            rec["t_detect"] = t_star - t0
            rec["detector"] = int(np.argmin(sensed_at))
            # immediate: a route at the detection instant, positions interpolated
            alpha = (t_star - inc.t) / inc.dt
            here = inc.start + alpha * (inc.end - inc.start)
            hops = hop_counts(here, w.centre, w.comm, w.bs_range)[sensed_at == t_star]
            if np.isfinite(hops).any():
                rec["immediate"] = True
                rec["t_notify"] = t_star - t0
                rec["hops"] = int(hops.min())
                return
        if not detected:
            continue
        # later: checked at the increment's end (the detection increment's end included)
        knows = np.isfinite(sensed_at) | told
        hops = hop_counts(inc.end, w.centre, w.comm, w.bs_range)[knows]
        if np.isfinite(hops).any():
            rec["t_notify"] = t_end - t0
            rec["hops"] = int(hops.min())
            return
        if s.info == "component":
            told |= _components_of(inc.end, w.comm, knows)


def reference_simulate(scenario: Scenario, runs: int, seed: int, *, first_run: int = 0) -> pd.DataFrame:
    """Simulate ``runs`` missions; one record per run with the columns of docs/dev/contracts.md.

    Run ``k`` uses ``numpy.random.default_rng(SeedSequence([seed, k]))``; its target is drawn
    first, uniform in the square. Times are in s from the target's appearance ``t_start``.

    Raises:
        NotImplementedError: naming the field, for a reading this module does not implement.
    """
    _check_supported(scenario)
    w = _World.of(scenario)
    t0 = scenario.target_start_time if scenario.target_start == "fixed" else 0.0
    rows = []
    for run in range(first_run, first_run + runs):
        rng = _rng(seed, run)
        target = rng.uniform(0.0, w.side, size=2)
        rec = _empty_record(run, t0, target)
        if scenario.planner == "static":
            _static_run(scenario, w, rng, rec, target)
        else:
            _mobile_run(scenario, w, rng, rec, target, t0)
        rows.append(rec)
    return _records_frame(rows)


def _records_frame(rows: list[dict[str, object]]) -> pd.DataFrame:
    """The records as a DataFrame with the contract's dtypes."""
    columns = ["run", "t_start", "target_x", "target_y", "t_detect", "detector", "immediate", "t_notify", "hops"]
    df = pd.DataFrame(rows, columns=columns)
    return df.astype(
        {
            "run": "int64",
            "t_start": "float64",
            "target_x": "float64",
            "target_y": "float64",
            "t_detect": "float64",
            "detector": "Int64",
            "immediate": "bool",
            "t_notify": "float64",
            "hops": "Int64",
        }
    )
