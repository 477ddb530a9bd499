"""A mission's mobility as waypoints, and its events, in the formats network simulators read.

Drones fly straight lines between heading changes (decisions, boundary turns), and a heading
can change only at the start of a time increment, so one waypoint per change reproduces a
trajectory exactly. [`waypoints`][swarmscout.ns3.mobility.waypoints] finds those instants in a [`Recording`][swarmscout.recording.Recording]
(which holds every increment): a waypoint wherever a drone's velocity changes or it jumps
(joining at the base station, leaving for the parking place). Between two waypoints a drone
moves in a straight line at constant speed; two waypoints at the same time are a jump.

Node ``i`` is drone ``i``; the base station (BS) is node ``N`` (the last), fixed at the area's
centre. Drones that have not joined yet or have left wait at speed 0 at the engine's parking
place, outside the area and beyond every radio range (the ``inactive`` intervals of the events
file say when).

Formats ([`write_mobility`][swarmscout.ns3.mobility.write_mobility]):

- ``ns2``: an ns-2 ``setdest`` trace, as read by ns-3's ``Ns2MobilityHelper`` and INET's
  ``Ns2MotionMobility``: initial ``set X_/Y_/Z_`` lines (``Z_`` the drones' altitude, 0 for the
  BS on the ground), then one
  ``$ns_ at T "$node_(i) setdest X Y SPEED"`` line per straight flight, and ``set X_/Y_`` at a
  time for jumps.
- ``bonnmotion``: BonnMotion's scenario ``NAME``: ``NAME.movements.gz``, one line per node of
  ``t x y`` triples (``t x y z`` with an altitude: the drones at it, the BS on the ground;
  gzipped if the file name ends in ``.gz``), and ``NAME.params``, the ``key=value`` lines
  BonnMotion's tools read with it (``write_bonnmotion``).
- ``csv``: ``node,t,x,y``, one row per waypoint.

>>> from swarmscout.recording import synthetic_recording
>>> wp = waypoints(synthetic_recording(n_drones=2, seconds=10))
>>> wp.n_nodes, wp.position(0, 0.0).round(6).tolist()
(3, [500.0, 500.0])
"""

from __future__ import annotations

import gzip
import json
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from ..errors import SwarmscoutError
from ..outputs import check_output
from ..recording import Recording

__all__ = ["FORMATS", "Waypoints", "bonnmotion_name", "engine_route", "events", "events_path", "increment_flights", "max_speed", "waypoints",
           "write_bonnmotion", "write_events", "write_mobility"]

FORMATS = ("ns2", "bonnmotion", "csv")
EVENTS_FORMAT = "swarmscout-events"
EVENTS_VERSION = 1


@dataclass
class Waypoints:
    """Per node, its waypoints: ``times[i]`` (K_i,) and ``points[i]`` (K_i, 2), times not
    decreasing. The last node is the BS. ``end`` is the mission's last time (s); the drones fly
    at ``altitude`` (m, the scenario's; the BS stands on the ground)."""

    times: list[np.ndarray]
    points: list[np.ndarray]
    end: float
    area_side: float
    altitude: float = 0.0

    @property
    def n_nodes(self) -> int:
        return len(self.times)

    def position(self, node: int, t: float) -> np.ndarray:
        """Where ``node`` is at time ``t`` (after any jump at ``t``)."""
        ts, ps = self.times[node], self.points[node]
        k = int(np.searchsorted(ts, t, side="right")) - 1
        if k < 0:
            return ps[0].copy()
        if k >= len(ts) - 1:
            return ps[-1].copy()
        t0, t1 = ts[k], ts[k + 1]
        f = (t - t0) / (t1 - t0)
        return ps[k] + f * (ps[k + 1] - ps[k])

    def crop(self, start: float, stop: float) -> "Waypoints":
        """The waypoints of ``[start, stop]``, with times shifted so that ``start`` is 0."""
        times, points = [], []
        for node in range(self.n_nodes):
            ts, ps = self.times[node], self.points[node]
            inside = (ts > start) & (ts < stop)
            t = np.concatenate([[start], ts[inside], [stop]])
            p = np.concatenate([self.position(node, start)[None], ps[inside], self.position_before(node, stop)[None]])
            times.append(t - start)
            points.append(p)
        return Waypoints(times, points, stop - start, self.area_side, self.altitude)

    def position_before(self, node: int, t: float) -> np.ndarray:
        """Where ``node`` is at time ``t``, before any jump at ``t``."""
        ts = self.times[node]
        k = int(np.searchsorted(ts, t, side="left"))
        if 0 < k < len(ts) and ts[k] == t:
            return self.points[node][k].copy()
        return self.position(node, t)

    def segments(self, node: int) -> Iterator[tuple[float, float, np.ndarray, np.ndarray]]:
        """``(t0, t1, p0, p1)`` of each waypoint pair, jumps (``t0 == t1``) included."""
        ts, ps = self.times[node], self.points[node]
        for k in range(len(ts) - 1):
            yield float(ts[k]), float(ts[k + 1]), ps[k], ps[k + 1]


def waypoints(rec: Recording) -> Waypoints:
    """The exact waypoints of every drone of ``rec``, and the BS as the last node."""
    t = rec.times
    pos = rec.positions
    if len(t) == 1:  # a static network: recorded once, in place for the whole mission
        t = np.array([t[0], mission_end(rec)])
        pos = np.concatenate([pos, pos])
    side = rec.area_side
    bs = rec.bs
    dt = np.diff(t)
    times: list[np.ndarray] = []
    points: list[np.ndarray] = []
    vmax = max_speed(rec.scenario)
    for i in range(rec.n_drones):
        p = pos[:, i, :]
        start, vel, jump = increment_flights(p[:-1], p[1:], dt, vmax, side, bs)
        head = rec.headings[1:, i] if rec.n_frames > 1 else np.zeros(1)
        change = np.zeros(len(dt), bool)
        change[0] = True
        if len(dt) > 1:
            dv = np.hypot(*(vel[1:] - vel[:-1]).T)
            change[1:] = (head[1:] != head[:-1]) | (dv > 1e-9 * max(vmax, 1.0)) | jump[1:]
        kt: list[float] = []
        kp: list[np.ndarray] = []
        for k in np.flatnonzero(change):
            if jump[k]:
                kt.append(t[k])
                kp.append(p[k])
            kt.append(t[k])
            kp.append(start[k])
        kt.append(t[-1])
        kp.append(p[-1])
        times.append(np.asarray(kt, np.float64))
        points.append(np.asarray(kp, np.float64))
    times.append(np.array([t[0], t[-1]]))
    points.append(np.stack([bs, bs]))
    return Waypoints(times, points, float(t[-1]), side, float(rec.scenario.get("altitude") or 0.0))


def mission_end(rec: Recording) -> float:
    """The mission's last instant (s): its last frame, or its end for a static network."""
    return max(float(rec.times[-1]), float(rec.scenario.get("mission_time", rec.times[-1])) if rec.n_frames == 1 else 0.0)


def max_speed(scenario: dict[str, Any]) -> float:
    """The fastest drone's speed (m/s) of a scenario's fields."""
    v = float(scenario.get("speed", 0.0))
    return max([v, *(float(s) for s in scenario.get("drone_speeds") or [])])


def increment_flights(p0: np.ndarray, p1: np.ndarray, dt: np.ndarray, vmax: float, side: float,
                      bs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The straight flights of increments that take drones from ``p0`` to ``p1`` (each (K, 2))
    in ``dt`` s (K,): where each starts, its velocity (m/s) and whether it is a jump. A drone
    moved farther than ``vmax`` allows jumped at the increment's start: to the BS ``bs`` (a
    drone joining: it flies on from there) or to the parking place outside the ``side`` x
    ``side`` area (a drone leaving: it waits there at speed 0)."""
    step = np.hypot(*(p1 - p0).T)
    jump = step > vmax * dt * (1 + 1e-9) + 1e-6
    inside = (p1[:, 0] >= 0) & (p1[:, 0] <= side) & (p1[:, 1] >= 0) & (p1[:, 1] <= side)
    start = np.where(jump[:, None], np.where(inside[:, None], bs[None, :], p1), p0)
    return start, (p1 - start) / dt[:, None], jump


# --- writing ------------------------------------------------------------------------------


def _num(v: float) -> str:
    """Shortest text that reads back as the same float."""
    return repr(float(v))


def ns2_lines(wp: Waypoints) -> Iterator[str]:
    """The lines of the ns-2 mobility trace of ``wp`` (``fmt="ns2"``): each node's start, then its moves."""
    n = wp.n_nodes
    yield (f"# swarmscout mobility: {n - 1} drones (nodes 0-{n - 2}) at altitude {_num(wp.altitude)} and the "
           f"base station (node {n - 1}) on the ground; m, s")
    for node in range(n):
        x, y = wp.points[node][0]
        yield f"$node_({node}) set X_ {_num(x)}"
        yield f"$node_({node}) set Y_ {_num(y)}"
        yield f"$node_({node}) set Z_ {_num(wp.altitude if node < n - 1 else 0.0)}"
    for node in range(n):
        segs = list(wp.segments(node))
        if any(t0 == t1 for t0, t1, _, _ in segs):
            # a timed `set X_` also moves the node at once when the trace is read (ns-3's
            # Ns2MobilityHelper): restate the start, so that it holds from t = 0
            x, y = wp.points[node][0]
            yield f'$ns_ at 0.0 "$node_({node}) set X_ {_num(x)}"'
            yield f'$ns_ at 0.0 "$node_({node}) set Y_ {_num(y)}"'
        for t0, t1, p0, p1 in segs:
            if t1 == t0:
                yield f'$ns_ at {_num(t0)} "$node_({node}) set X_ {_num(p1[0])}"'
                yield f'$ns_ at {_num(t0)} "$node_({node}) set Y_ {_num(p1[1])}"'
                continue
            speed = math.hypot(*(p1 - p0)) / (t1 - t0)
            yield f'$ns_ at {_num(t0)} "$node_({node}) setdest {_num(p1[0])} {_num(p1[1])} {_num(speed)}"'


def bonnmotion_lines(wp: Waypoints, altitude: float = 0.0) -> Iterator[str]:
    """One line per node: ``t x y`` (or ``t x y z`` if ``altitude`` > 0: the drones at it, the
    BS, the last node, at 0), times strictly increasing: BonnMotion refuses two positions at one
    time, so the second waypoint of a jump comes one floating-point step after the first."""
    for node in range(wp.n_nodes):
        times = _strictly_increasing(wp.times[node])
        z = "" if altitude <= 0 else f" {_num(altitude if node < wp.n_nodes - 1 else 0.0)}"
        yield " ".join(f"{_num(t)} {_num(x)} {_num(y)}{z}" for t, (x, y) in zip(times, wp.points[node]))


def _strictly_increasing(times: np.ndarray) -> np.ndarray:
    out = np.array(times, np.float64)
    for k in np.flatnonzero(np.diff(out) <= 0) + 1:  # jumps: rare, and at least an increment apart
        out[k] = np.nextafter(out[k - 1], np.inf)
    return out


def bonnmotion_name(path: str | Path) -> Path:
    """The scenario name BonnMotion's tools take (``-f NAME``) for a movements file: ``NAME`` of
    ``NAME.movements.gz`` or ``NAME.movements``; any other file name stands for itself."""
    p = Path(path)
    for suffix in (".movements.gz", ".movements"):
        if p.name.endswith(suffix) and len(p.name) > len(suffix):
            return p.with_name(p.name[: -len(suffix)])
    return p


def events_path(mobility: str | Path, fmt: str) -> Path:
    """Where the events of a mobility file go by default: beside it, named after its scenario
    (``NAME.events.json`` for BonnMotion's ``NAME.movements.gz``), else after the file itself
    (``mission.ns2.events.json``)."""
    base = bonnmotion_name(mobility) if fmt == "bonnmotion" else Path(mobility)
    return base.with_name(base.name + ".events.json")


def bonnmotion_params(wp: Waypoints, *, seed: int = 0, altitude: float = 0.0) -> list[str]:
    """The lines of BonnMotion's ``.params`` file of ``wp``: ``key=value``, no blank or comment
    line (BonnMotion's reader takes every line as one). ``randomSeed`` is the run's seed as a
    Java ``long`` (seeds from 2**63 up wrap to negative numbers); with an altitude, ``z`` (the
    area's depth) is the altitude and ``J=3D`` says that the movements carry z."""
    long_seed = int(seed) - 2**64 if int(seed) >= 2**63 else int(seed)
    lines = [
        "model=swarmscout", "ignore=0.0", f"randomSeed={long_seed}",
        f"x={_num(wp.area_side)}", f"y={_num(wp.area_side)}", f"duration={_num(wp.end)}", f"nn={wp.n_nodes}",
    ]
    if altitude > 0:
        lines += [f"z={_num(altitude)}", "J=3D"]
    else:
        lines.append("J=2D")
    return lines


def write_bonnmotion(rec_or_wp: Recording | Waypoints, path: str | Path, *, seed: int | None = None,
                     altitude: float | None = None) -> tuple[Path, Path]:
    """Write BonnMotion's movements to ``path`` and its ``.params`` beside them (``NAME.params``
    for ``NAME.movements.gz``); returns both paths. ``seed`` and ``altitude`` default to the
    recording's (the seed is 0 for bare waypoints, which carry their altitude)."""
    if isinstance(rec_or_wp, Waypoints):
        wp, rec_seed = rec_or_wp, 0
    else:
        wp, rec_seed = waypoints(rec_or_wp), rec_or_wp.seed
    seed = rec_seed if seed is None else seed
    altitude = wp.altitude if altitude is None else float(altitude)
    base = bonnmotion_name(path)
    params = base.with_name(base.name + ".params")
    moves = atomic_write(path, "\n".join(bonnmotion_lines(wp, altitude)) + "\n", gz=str(path).endswith(".gz"))
    return moves, atomic_write(params, "\n".join(bonnmotion_params(wp, seed=seed, altitude=altitude)) + "\n")


def csv_lines(wp: Waypoints) -> Iterator[str]:
    """The lines of the CSV of ``wp`` (``fmt="csv"``): a header, then one ``node,t,x,y`` row a waypoint."""
    yield "node,t,x,y"
    for node in range(wp.n_nodes):
        for t, (x, y) in zip(wp.times[node], wp.points[node]):
            yield f"{node},{_num(t)},{_num(x)},{_num(y)}"


def atomic_write(path: str | Path, text: str, *, gz: bool = False, option: str = "-o") -> Path:
    """Write ``text`` to a temporary file beside ``path``, then rename it into place, so that
    an interrupted write never leaves a partial file under the final name."""
    p = check_output(path, option)
    if p.parent and not p.parent.exists():
        raise SwarmscoutError(f"-o: the folder `{p.parent}` does not exist", "create it first")
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent or ".")
    try:
        with os.fdopen(fd, "wb") as f:
            data = text.encode()
            f.write(gzip.compress(data, mtime=0) if gz else data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p


def write_mobility(rec_or_wp: Recording | Waypoints, path: str | Path, fmt: str = "ns2") -> Path:
    """Write the mobility of a recording (or of its [`waypoints`][swarmscout.ns3.mobility.waypoints]) in format ``fmt``."""
    if fmt not in FORMATS:
        raise SwarmscoutError(f"--format: `{fmt}` is not a mobility format", f"choose one of {', '.join(FORMATS)}")
    if fmt == "bonnmotion":  # the movements and their .params
        return write_bonnmotion(rec_or_wp, path)[0]
    wp = rec_or_wp if isinstance(rec_or_wp, Waypoints) else waypoints(rec_or_wp)
    lines = {"ns2": ns2_lines, "csv": csv_lines}[fmt](wp)
    return atomic_write(path, "\n".join(lines) + "\n")


# --- events -------------------------------------------------------------------------------


def _t(v: float) -> float | None:
    return None if not math.isfinite(v) else float(v)


def inactive_intervals(rec: Recording) -> list[dict[str, Any]]:
    """Per drone, the intervals during which it is outside the area (not joined, or left)."""
    side = rec.area_side
    p = rec.positions
    out = (p[..., 0] < 0) | (p[..., 0] > side) | (p[..., 1] < 0) | (p[..., 1] > side)
    res = []
    for i in range(rec.n_drones):
        o = out[:, i].astype(np.int8)
        edges = np.flatnonzero(np.diff(np.concatenate([[0], o, [0]])))
        for a, b in zip(edges[::2], edges[1::2]):
            res.append(dict(drone=i, start=float(rec.times[a]), end=float(rec.times[b - 1]),
                            x=float(p[a, i, 0]), y=float(p[a, i, 1])))
    return res


def engine_route(rec: Recording) -> np.ndarray:
    """The drones that carried the engine's notification, from the notifying drone to the BS's
    neighbour (empty if the BS was never notified)."""
    if not math.isfinite(rec.t_notify):
        return np.zeros(0, np.int32)
    if len(rec.route):
        return rec.route
    # notified in the first increment, before any frame shows who knows: the detector's route
    from ..recording import links_and_hops, route_from

    k = min(int(np.searchsorted(rec.times, rec.t_notify - 1e-9)), rec.n_frames - 1)
    sc = rec.scenario_model()
    hops, _, links = links_and_hops(rec.positions[k][None], sc.comm_range, sc.to_engine()["bs_range"], rec.bs)
    return route_from(hops[0], rec.positions[k], links, rec.detector) if rec.detector >= 0 else np.zeros(0, np.int32)


def events(rec: Recording) -> dict[str, Any]:
    """The run's events as a JSON-ready dict (the format of [`write_events`][swarmscout.ns3.mobility.write_events])."""
    n = rec.n_drones
    knows = np.asarray(rec.knowers, bool)
    knowers = []
    for i in range(n):
        k = np.flatnonzero(knows[:, i])
        if len(k):
            knowers.append(dict(drone=i, since=float(rec.times[k[0]])))
    route = [int(r) for r in engine_route(rec)] + [n]
    return {
        "format": EVENTS_FORMAT,
        "version": EVENTS_VERSION,
        "units": {"time": "s", "length": "m"},
        "seed": rec.seed,
        "run": rec.run,
        "nodes": n + 1,
        "base_station": {"node": n, "x": float(rec.bs[0]), "y": float(rec.bs[1])},
        "mission_end": mission_end(rec),
        "target": {"x": float(rec.target[0]), "y": float(rec.target[1]), "start": float(rec.target_start),
                   "end": _t(rec.target_end)},
        "detection": None if not math.isfinite(rec.t_detect) else {"time": float(rec.t_detect), "drone": rec.detector},
        "notification": None if not math.isfinite(rec.t_notify) else {
            "time": float(rec.t_notify), "immediate": bool(rec.immediate), "route": route},
        "knowers": knowers,
        "inactive": inactive_intervals(rec),
        "scenario": rec.scenario,
    }


def write_events(rec: Recording, path: str | Path) -> Path:
    """Write [`events`][swarmscout.ns3.mobility.events] as JSON (atomically)."""
    return atomic_write(path, json.dumps(events(rec), indent=1, allow_nan=False) + "\n")
