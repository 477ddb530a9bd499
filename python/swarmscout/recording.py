"""A recording of one simulated run: the contract between the engine and the viewers.

A [`Recording`][swarmscout.recording.Recording] holds every drone's position and heading at every frame (frame 0 is
``t = 0``, then the end of every increment), the links and hop counts to the base station
(BS) at every decision time, and the run's events (detection, notification, the route that
carried it). It is written by [`record`][swarmscout.record] (``swarmscout.record``) and read by ``swarmscout.viz``.

>>> rec = synthetic_recording(n_drones=3, seconds=10)
>>> rec.n_drones, rec.n_frames
(3, 21)
"""

from __future__ import annotations

import json
import math
import struct
import warnings
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from . import engine, limits
from .errors import SwarmscoutError, environment_error
from .outputs import check_output
from .planners import mission_planner, record_with_planner
from .scenario import RunRequest, Scenario, check_seed, make_scenario

_ARRAYS = (
    "times", "positions", "headings", "decision_frames", "hops", "link_offsets", "links",
    "target", "route", "knowers",
)
_SCALARS = ("seed", "run", "target_start", "target_end", "t_detect", "detector", "t_notify", "immediate")
FORMAT_VERSION = 1


class RecordingError(SwarmscoutError, ValueError):
    """A recording file (``.npz``) cannot be read: it is not one, or what it holds is
    inconsistent, out of range or not finite. The message names the file, the entry, the value
    and what is allowed."""


@dataclass
class Recording:
    """One run, frame by frame. Times are absolute mission times (s), lengths in metres.

    Shapes: F frames, N drones, D decision times, E links in total.

    - ``scenario``: the resolved scenario fields (``Scenario.model_dump()``).
    - ``times`` (F,): frame times; ``positions`` (F, N, 2); ``headings`` (F, N) in rad.
    - ``decision_frames`` (D,) int64: the frame index of each decision time.
    - ``hops`` (D, N) int32: hop count of each drone to the BS (1 = linked to the BS
      directly, -1 = no route).
    - ``link_offsets`` (D+1,) int64, ``links`` (E, 2) int32: the drone pairs ``i < j``
      linked at decision ``d`` are ``links[link_offsets[d]:link_offsets[d+1]]``.
    - ``target`` (2,); ``target_start``, ``target_end`` (``inf``: lasts to the end).
    - ``t_detect`` (NaN if none), ``detector`` (-1 if none), ``t_notify`` (NaN if none),
      ``immediate``; ``route`` (int32): the drones from the notifying drone to the BS's
      neighbour (empty if none).
    - ``knowers`` (F, N) bool: who knows of the target at each frame.
    """

    scenario: dict[str, Any]
    seed: int
    run: int
    times: np.ndarray
    positions: np.ndarray
    headings: np.ndarray
    decision_frames: np.ndarray
    hops: np.ndarray
    link_offsets: np.ndarray
    links: np.ndarray
    target: np.ndarray
    target_start: float = 0.0
    target_end: float = math.inf
    t_detect: float = math.nan
    detector: int = -1
    t_notify: float = math.nan
    immediate: bool = False
    route: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int32))
    knowers: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.times = np.asarray(self.times, np.float64)
        self.positions = np.asarray(self.positions, np.float64)
        self.headings = np.asarray(self.headings, np.float64)
        self.decision_frames = np.asarray(self.decision_frames, np.int64)
        self.hops = np.asarray(self.hops, np.int32)
        self.link_offsets = np.asarray(self.link_offsets, np.int64)
        self.links = np.asarray(self.links, np.int32).reshape(-1, 2)
        self.target = np.asarray(self.target, np.float64).reshape(2)
        self.route = np.asarray(self.route, np.int32).reshape(-1)
        if self.knowers is None:
            self.knowers = np.zeros(self.positions.shape[:2], bool)
        self.knowers = np.asarray(self.knowers, bool)
        self.validate()

    # --- shape --------------------------------------------------------------------
    @property
    def n_drones(self) -> int:
        return int(self.positions.shape[1])

    @property
    def n_frames(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_decisions(self) -> int:
        return int(self.decision_frames.shape[0])

    @property
    def area_side(self) -> float:
        return float(self.scenario.get("area_side", 4000.0))

    @property
    def bs(self) -> np.ndarray:
        """The base station's position, the area's centre (m)."""
        return np.array([self.area_side / 2.0, self.area_side / 2.0])

    def validate(self) -> None:
        """Raise [`SwarmscoutError`][swarmscout.errors.SwarmscoutError] if the arrays do not fit together."""
        f, n = self.n_frames, self.n_drones
        d = self.n_decisions
        checks = [
            (self.times.shape == (f,), "times must be (F,)"),
            (self.positions.shape == (f, n, 2), "positions must be (F, N, 2)"),
            (self.headings.shape == (f, n), "headings must be (F, N)"),
            (self.hops.shape == (d, n), "hops must be (D, N)"),
            (self.link_offsets.shape == (d + 1,), "link_offsets must be (D+1,)"),
            (self.knowers.shape == (f, n), "knowers must be (F, N)"),
            (d == 0 or (self.decision_frames.min() >= 0 and self.decision_frames.max() < f),
             "decision_frames must index frames"),
            (d == 0 or int(self.link_offsets[-1]) == len(self.links), "link_offsets[-1] must be len(links)"),
        ]
        for ok, what in checks:
            if not ok:
                raise SwarmscoutError(f"inconsistent recording: {what}")

    # --- access -------------------------------------------------------------------
    def links_at(self, d: int) -> np.ndarray:
        """The (E_d, 2) drone pairs linked at decision ``d``."""
        return self.links[self.link_offsets[d] : self.link_offsets[d + 1]]

    def frame_at(self, t: float) -> int:
        """Index of the last frame at or before time ``t`` (clamped to the recording)."""
        i = int(np.searchsorted(self.times, t + 1e-9, side="right")) - 1
        return min(max(i, 0), self.n_frames - 1)

    def decision_at_frame(self, frame: int) -> int:
        """Index of the last decision at or before ``frame`` (0 if none yet)."""
        i = int(np.searchsorted(self.decision_frames, frame, side="right")) - 1
        return max(i, 0)

    def scenario_model(self) -> Scenario:
        """The recorded scenario as a validated [`Scenario`][swarmscout.Scenario]."""
        return make_scenario(self.scenario, source="recording")

    # --- files --------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write a compressed ``.npz`` (the scenario stored as JSON inside)."""
        p = Path(path)
        if p.suffix != ".npz":
            raise SwarmscoutError(f"recording file `{p}` must end in .npz", "for example mission.npz")
        check_output(p, "--save-recording")
        meta = {k: _jsonable(getattr(self, k)) for k in _SCALARS}
        meta["format_version"] = FORMAT_VERSION
        arrays = {k: getattr(self, k) for k in _ARRAYS}
        try:
            np.savez_compressed(
                p, scenario_json=np.array(json.dumps(self.scenario)), meta_json=np.array(json.dumps(meta)), **arrays
            )
        except OSError as err:
            raise environment_error(err, f"cannot write the recording `{p}`", path=p) from None
        return p

    @classmethod
    def load(cls, path: str | Path) -> "Recording":
        """Read a recording written by [`save`][swarmscout.recording.Recording.save].

        Everything in the file is checked before it is used: the arrays' sizes (declared in the
        file, before any is read), dtypes, shapes, finiteness and ranges, the references between
        them (drone and frame indices, hop counts of at most the number of drones), the
        metadata's keys and types, and the scenario (through [`Scenario`][swarmscout.Scenario]).
        A file that fails raises [`RecordingError`][swarmscout.recording.RecordingError] naming it.
        """
        p = Path(path)
        if not p.is_file():
            raise RecordingError(f"recording file `{p}` does not exist or is not a regular file",
                                 "write one with --save-recording FILE.npz")
        try:
            # opened here, so that it is closed whatever numpy makes of it
            with open(p, "rb") as fh:
                z = np.load(fh, allow_pickle=False)
                if not isinstance(z, np.lib.npyio.NpzFile):
                    raise ValueError("it holds a single array, not an .npz archive of them")
                _check_members(p, z)
                scenario = json.loads(str(z["scenario_json"][()]))
                meta = json.loads(str(z["meta_json"][()]))
                arrays = {k: z[k] for k in _ARRAYS}
        except SwarmscoutError:
            raise
        except _READ_ERRORS as err:
            raise RecordingError(f"`{p}` is not a swarmscout recording: {_short(err)}",
                                 "give a .npz written by --save-recording (Recording.save)") from None
        scenario = _checked_scenario(p, scenario)
        arrays = _checked_arrays(p, arrays)
        _check_extent(p, scenario, arrays)
        return cls(scenario=scenario, **arrays, **_checked_meta(p, meta, arrays))

    # --- building -----------------------------------------------------------------
    @classmethod
    def from_positions(
        cls, scenario: Scenario | dict[str, Any], times: np.ndarray, positions: np.ndarray,
        headings: np.ndarray | None = None, *, decision_frames: np.ndarray | None = None,
        seed: int = 0, run: int = 0, **events: Any,
    ) -> "Recording":
        """Build a recording from trajectories, computing links and hops (BFS) at decisions.

        Drones are linked at distance <= ``comm_range``, a drone and the BS at <= the BS
        range's ground footprint (``scenario.effective_bs_range`` when altitude is 0).
        ``decision_frames`` defaults to the frames at multiples of ``decision_period`` (every
        frame with ``decision_every = "increment"``). ``events`` are the remaining fields
        (target, t_detect, detector, t_notify, immediate, route, knowers, ...).
        """
        sc = scenario if isinstance(scenario, Scenario) else make_scenario(scenario, source="recording")
        times = np.asarray(times, np.float64)
        positions = np.asarray(positions, np.float64)
        if headings is None:
            headings = _headings_from(positions)
        if decision_frames is None:
            decision_frames = default_decision_frames(sc, times)
        engine = sc.to_engine()
        hops, offsets, links = links_and_hops(
            positions[np.asarray(decision_frames, np.int64)], sc.comm_range, engine["bs_range"],
            np.array([sc.area_side / 2.0] * 2),
        )
        events.setdefault("target", np.array([sc.area_side / 2.0] * 2))
        if "route" not in events and events.get("knowers") is not None and math.isfinite(events.get("t_notify", math.nan)):
            events["route"] = _notify_route(sc, times, positions, np.asarray(events["knowers"], bool), events)
        return cls(
            scenario=sc.model_dump(), seed=seed, run=run, times=times, positions=positions,
            headings=headings, decision_frames=decision_frames, hops=hops, link_offsets=offsets,
            links=links, **events,
        )


#: What reading a file that is not an .npz recording can raise (numpy, zipfile, zlib, json).
_READ_ERRORS = (OSError, ValueError, KeyError, EOFError, TypeError, AttributeError, IndexError, RecursionError,
                NotImplementedError, zipfile.BadZipFile, zlib.error, struct.error)
#: The dtype kinds each array may have in a file, and the dtype it is read as.
_FLOATS, _INTS = "fiu", "iu"
_DTYPES = {
    "times": (_FLOATS, np.float64), "positions": (_FLOATS, np.float64), "headings": (_FLOATS, np.float64),
    "target": (_FLOATS, np.float64), "decision_frames": (_INTS, np.int64), "hops": (_INTS, np.int32),
    "link_offsets": (_INTS, np.int64), "links": (_INTS, np.int32), "route": (_INTS, np.int32),
    "knowers": ("b", np.bool_),
}
#: The number of dimensions of each array.
_NDIM = {"times": 1, "positions": 3, "headings": 2, "target": 1, "decision_frames": 1, "hops": 2,
         "link_offsets": 1, "links": 2, "route": 1, "knowers": 2}
#: The metadata a recording holds: key -> kind (``int``, ``time`` (a number, ``"inf"`` or None
#: for NaN), ``bool``).
_META = {"seed": "int", "run": "int", "target_start": "time", "target_end": "time", "t_detect": "time",
         "detector": "int", "t_notify": "time", "immediate": "bool"}


def _short(v: Any, most: int = 80) -> str:
    """``v`` as shown in an error: at most ``most`` characters."""
    text = str(v)
    return text if len(text) <= most else text[: most - 3] + "..."


def _bad(p: Path, what: str, allowed: str) -> RecordingError:
    return RecordingError(f"recording `{p}`: {what}", allowed)


def _check_members(p: Path, z: Any) -> None:
    """The archive's entries, and the size of each array as its header declares it, before any
    is read: a small compressed file can declare arrays of any size."""
    names = set(z.files)
    want = {*_ARRAYS, "scenario_json", "meta_json"}
    if names != want:
        missing, extra = sorted(want - names), sorted(names - want)
        raise _bad(p, (f"missing {', '.join(missing)}" if missing else "")
                   + ("; " if missing and extra else "") + (f"unexpected {_short(', '.join(extra))}" if extra else ""),
                   "a recording holds exactly " + ", ".join(sorted(want)))
    total = 0
    for name in sorted(want):
        with z.zip.open(f"{name}.npy") as fp:
            version = np.lib.format.read_magic(fp)
            read = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
            shape, _, dtype = read(fp)
        total += math.prod(shape) * dtype.itemsize
    # held twice at the peak: as read, and as converted to the Recording's dtypes
    limits.check(limits.Request(f"its arrays of {total:.4g} bytes", 0.0, 2.0 * total, f"recording `{p}`"))


def _checked_scenario(p: Path, scenario: Any) -> dict[str, Any]:
    if not isinstance(scenario, dict):
        raise _bad(p, f"scenario_json: `{_short(scenario)}` is not a table of fields", "the scenario's fields as a JSON object")
    try:
        make_scenario(scenario, source=f"recording `{p}`")
    except SwarmscoutError as err:
        raise RecordingError(err.message, err.hint) from None  # the message names the file
    return scenario


def _checked_arrays(p: Path, raw: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The arrays as the Recording's dtypes, once their dtypes, shapes and values fit together."""
    out = {name: _converted(p, name, raw[name]) for name in _ARRAYS}
    f, n = (out["positions"].shape[0], out["positions"].shape[1])
    d = out["decision_frames"].shape[0]
    shapes = {"times": (f,), "positions": (f, n, 2), "headings": (f, n), "hops": (d, n), "link_offsets": (d + 1,),
              "knowers": (f, n), "target": (2,)}
    for name, want in shapes.items():
        if out[name].shape != want:
            raise _bad(p, f"{name} has shape {out[name].shape}, and the positions are {out['positions'].shape}",
                       f"{name} has shape {want} (F frames, N drones, D decisions)")
    if f < 1 or n < 1:
        raise _bad(p, f"it has {f} frame(s) of {n} drone(s)", "a recording has at least one frame and one drone")
    if out["links"].shape[1:] != (2,):
        raise _bad(p, f"links has shape {out['links'].shape}", "links is (E, 2): pairs of drones")
    _check_references(p, out, f, n)
    return out


def _converted(p: Path, name: str, a: np.ndarray) -> np.ndarray:
    """Array ``name`` as the Recording's dtype, once its dtype kind, dimensions and values allow it."""
    kinds, dtype = _DTYPES[name]
    if a.dtype.kind not in kinds:
        allowed = {"fiu": "numbers", "iu": "integers", "b": "booleans"}[kinds]
        raise _bad(p, f"{name} has dtype {_short(a.dtype)}", f"{name} holds {allowed}")
    if a.ndim != _NDIM[name]:
        raise _bad(p, f"{name} has shape {_short(a.shape)}", f"{name} has {_NDIM[name]} dimension(s)")
    if dtype is np.bool_:
        return a.astype(np.bool_)
    if dtype is np.float64:
        with np.errstate(all="ignore"):
            conv = a.astype(np.float64)
        if not np.isfinite(conv).all():
            raise _bad(p, f"{name} holds `{_short(conv[~np.isfinite(conv)][0])}`", f"{name} holds finite numbers")
        return conv
    info = np.iinfo(dtype)
    if a.size and (int(a.min()) < info.min or int(a.max()) > info.max):
        raise _bad(p, f"{name} holds `{_short(a.max() if int(a.max()) > info.max else a.min())}`",
                   f"{name} holds {dtype.__name__} values")
    return a.astype(dtype)


def _check_references(p: Path, out: dict[str, np.ndarray], f: int, n: int) -> None:
    """Times and indices in order and in range: frames below F, drones below N, hop counts to N."""
    times, frames, offsets = out["times"], out["decision_frames"], out["link_offsets"]
    if len(times) > 1 and (np.diff(times) <= 0).any():
        raise _bad(p, "times does not increase from frame to frame", "frame times from 0 on, each after the one before")
    if times[0] < 0:
        raise _bad(p, f"times starts at `{times[0]}`", "frame times from 0 on, each after the one before")
    _ordered(p, "decision_frames", frames, "frame indices, never decreasing")
    _within(p, "decision_frames", frames, 0, f - 1, "frame indices")
    if offsets[0] != 0 or offsets[-1] != len(out["links"]):
        raise _bad(p, f"link_offsets runs from {offsets[0]} to {offsets[-1]}, and there are {len(out['links'])} links",
                   "link_offsets runs from 0 to the number of links")
    _ordered(p, "link_offsets", offsets, "offsets into links, never decreasing")
    _within(p, "links", out["links"], 0, n - 1, "drone indices")
    if len(out["links"]) and not (out["links"][:, 0] < out["links"][:, 1]).all():
        raise _bad(p, "links holds a pair (i, j) with i >= j", "each link is a pair of drones i < j")
    hops = out["hops"]
    wrong = ~((hops == -1) | ((hops >= 1) & (hops <= n)))
    if wrong.any():
        raise _bad(p, f"hops holds `{hops[wrong][0]}`", f"hop counts are -1 (no route) or 1 to the number of drones ({n})")
    if len(out["route"]) > n:
        raise _bad(p, f"route has {len(out['route'])} drones", f"a route has at most the number of drones ({n})")
    _within(p, "route", out["route"], 0, n - 1, "drone indices")


def _check_extent(p: Path, scenario: dict[str, Any], arrays: dict[str, np.ndarray]) -> None:
    """The drones of the scenario, and positions near its area (the viewers scale them to it)."""
    sc = make_scenario(scenario, source=f"recording `{p}`")
    n = arrays["positions"].shape[1]
    if sc.drones != n:
        raise _bad(p, f"its scenario has {sc.drones} drones and its positions {n}", "one drone per column of positions")
    side = sc.area_side
    for name in ("positions", "target"):
        a = arrays[name]
        if (a < -side).any() or (a > 2 * side).any():
            v = a.min() if (a < -side).any() else a.max()
            raise _bad(p, f"{name} holds `{v}`, far outside the area of side {side:g} m",
                       f"{name} lie within the area (from {-side:g} to {2 * side:g} m at most)")


def _ordered(p: Path, name: str, a: np.ndarray, allowed: str) -> None:
    if len(a) > 1 and (np.diff(a) < 0).any():
        raise _bad(p, f"{name} decreases", f"{name} holds {allowed}")


def _within(p: Path, name: str, a: np.ndarray, lo: int, hi: int, what: str) -> None:
    if a.size and (a.min() < lo or a.max() > hi):
        v = a.min() if a.min() < lo else a.max()
        raise _bad(p, f"{name} holds `{v}`", f"{name} holds {what} from {lo} to {hi}")


def _checked_meta(p: Path, meta: Any, arrays: dict[str, np.ndarray]) -> dict[str, Any]:
    """The metadata's values, once each key is known and each value of its kind and range."""
    if not isinstance(meta, dict):
        raise _bad(p, f"meta_json: `{_short(meta)}` is not a table", "the metadata as a JSON object")
    meta = dict(meta)
    version = meta.pop("format_version", FORMAT_VERSION)
    if isinstance(version, bool) or version != FORMAT_VERSION:
        raise _bad(p, f"format_version `{_short(version)}`", f"this swarmscout reads format_version {FORMAT_VERSION}")
    extra, missing = sorted(set(meta) - set(_META)), [k for k in _META if k not in meta]
    if extra or missing:
        what = f"unknown key(s) {_short(', '.join(map(str, extra)))}" if extra else f"no {', '.join(missing)}"
        raise _bad(p, f"meta_json: {what}", "its keys are " + ", ".join(_META))
    n = int(arrays["positions"].shape[1])
    out = {key: _meta_value(p, key, value, n) for key, value in meta.items()}
    if out.get("target_end", math.inf) < out.get("target_start", 0.0):
        raise _bad(p, f"target_end {out['target_end']} is before target_start {out.get('target_start', 0.0)}",
                   "the target ends after it appears")
    return out


def _meta_value(p: Path, key: str, value: Any, n: int) -> Any:
    """Metadata ``key``'s value, of its kind and in its range (``n``: the number of drones)."""
    kind = _META[key]
    if kind == "bool":
        if not isinstance(value, bool):
            raise _bad(p, f"{key} is `{_short(value)}`", f"{key} is true or false")
        return value
    if key in ("seed", "run"):
        try:
            return check_seed(value, key)
        except SwarmscoutError as err:
            raise _bad(p, f"{key} is `{_short(value)}`", err.hint or "") from None
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int) or not -1 <= value < n:
            raise _bad(p, f"{key} is `{_short(value)}`", f"{key} is -1 (none) or a drone index below {n}")
        return value
    t = math.inf if value == "inf" else math.nan if value is None else value
    if isinstance(t, bool) or not isinstance(t, (int, float)) or (math.isinf(t) and key != "target_end"):
        raise _bad(p, f"{key} is `{_short(value)}`",
                   f"{key} is a number of seconds" + (', or "inf"' if key == "target_end" else ", or null (none)"))
    if math.isnan(t) and key in ("target_start", "target_end"):
        raise _bad(p, f"{key} is null", f"{key} is a number of seconds")
    return float(t)


def _notify_route(sc: Scenario, times: np.ndarray, positions: np.ndarray, knowers: np.ndarray,
                  events: dict[str, Any]) -> np.ndarray:
    """The route at the notification frame: from the knowing drone nearest (in hops) to the BS."""
    k = min(int(np.searchsorted(times, float(events["t_notify"]) - 1e-9)), len(times) - 1)
    p = positions[k]
    hops, _, links = links_and_hops(p[None], sc.comm_range, sc.to_engine()["bs_range"], np.array([sc.area_side / 2.0] * 2))
    ok = np.flatnonzero((hops[0] >= 0) & knowers[k])
    if not len(ok):
        return np.zeros(0, np.int32)
    det = int(events.get("detector", -1))
    start = det if det in ok else int(ok[np.argmin(hops[0][ok])])
    return route_from(hops[0], p, links, start)


def _jsonable(v: Any) -> Any:
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return None if math.isnan(v) else "inf" if math.isinf(v) else float(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def _headings_from(positions: np.ndarray) -> np.ndarray:
    d = np.diff(positions, axis=0)
    h = np.arctan2(d[..., 1], d[..., 0])
    return np.concatenate([h[:1], h], axis=0) if len(h) else np.zeros(positions.shape[:2])


def default_decision_frames(sc: Scenario, times: np.ndarray) -> np.ndarray:
    """Frames whose time is a multiple of the decision period (all with per-increment decisions)."""
    if sc.decision_every == "increment":
        return np.arange(len(times), dtype=np.int64)
    k = times / sc.decision_period
    return np.flatnonzero(np.abs(k - np.round(k)) < 1e-6).astype(np.int64)


def links_and_hops(
    snapshots: np.ndarray, comm_range: float, bs_range: float, bs: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Links (i < j within comm_range) and hop counts to the BS for each snapshot.

    ``snapshots`` is (D, N, 2). Returns ``hops`` (D, N), ``link_offsets`` (D+1,), ``links`` (E, 2).
    The hop counts are the engine's own routing (its disc graph); links use the same test,
    squared distance within the squared range.
    """
    d_count, n = snapshots.shape[:2]
    hops = np.full((d_count, n), -1, np.int32)
    offsets = np.zeros(d_count + 1, np.int64)
    all_links: list[np.ndarray] = []
    iu, ju = np.triu_indices(n, k=1)
    for d in range(d_count):
        p = snapshots[d]
        delta = p[iu] - p[ju]
        mask = delta[:, 0] * delta[:, 0] + delta[:, 1] * delta[:, 1] <= comm_range * comm_range
        all_links.append(np.stack([iu[mask], ju[mask]], axis=1).astype(np.int32))
        offsets[d + 1] = offsets[d] + int(mask.sum())
        hops[d] = engine.hops_to_bs(p[:, 0].tolist(), p[:, 1].tolist(), (float(bs[0]), float(bs[1])), comm_range, bs_range)
    links = np.concatenate(all_links) if all_links else np.zeros((0, 2), np.int32)
    return hops, offsets, links


def route_from(hops: np.ndarray, positions: np.ndarray, links: np.ndarray, start: int) -> np.ndarray:
    """Shortest-hop route from drone ``start`` down to a BS neighbour (next hop: nearest)."""
    if hops[start] < 0:
        return np.zeros(0, np.int32)
    route = [start]
    while hops[route[-1]] > 1:
        i = route[-1]
        nb = np.concatenate([links[links[:, 0] == i, 1], links[links[:, 1] == i, 0]])
        nb = nb[hops[nb] == hops[i] - 1]
        route.append(int(nb[np.argmin(np.hypot(*(positions[nb] - positions[i]).T))]))
    return np.asarray(route, np.int32)


def synthetic_recording(n_drones: int = 5, seconds: float = 60.0, seed: int = 0) -> Recording:
    """A small made-up run for tests and docs (no engine needed).

    Drones leave the centre of a 1000 m area on straight lines (turning a little at each
    decision, reflecting at the border); the target sits near one drone's path, so the run
    has a detection and, when a route exists, a notification with its route.
    """
    rng = np.random.default_rng(seed)
    sc = make_scenario(dict(
        drones=n_drones, area_side=1000.0, mission_time=float(seconds), speed=10.0, sensing_range=100.0,
        comm_range=300.0, decision_period=2.0, time_step=0.5,
    ), source="synthetic")
    dt, side, steps = sc.time_step, sc.area_side, int(math.ceil(seconds / sc.time_step))
    times = np.minimum(np.arange(steps + 1) * dt, seconds)
    pos = np.empty((steps + 1, n_drones, 2))
    head = np.empty((steps + 1, n_drones))
    pos[0], head[0] = side / 2.0, rng.uniform(0, 2 * np.pi, n_drones)
    for k in range(1, steps + 1):
        h = head[k - 1] + (rng.normal(0, 0.3, n_drones) if k % sc.steps_per_decision == 0 else 0.0)
        p = pos[k - 1] + sc.speed * (times[k] - times[k - 1]) * np.stack([np.cos(h), np.sin(h)], 1)
        for axis in (0, 1):  # specular reflection at the border
            out = (p[:, axis] < 0) | (p[:, axis] > side)
            p[:, axis] = np.where(p[:, axis] < 0, -p[:, axis], np.where(p[:, axis] > side, 2 * side - p[:, axis], p[:, axis]))
            h = np.where(out, np.pi - h if axis == 0 else -h, h)
        pos[k], head[k] = p, np.mod(h, 2 * np.pi)
    every, _, _ = links_and_hops(pos, sc.comm_range, sc.effective_bs_range, np.array([side / 2] * 2))
    best: dict[str, Any] = {}
    for _ in range(20):  # a target near a drone's path, preferring one that gets notified
        k0, i0 = int(rng.integers(steps // 3, steps)), int(rng.integers(n_drones))
        target = np.clip(pos[k0, i0] + rng.uniform(-0.7, 0.7, 2) * sc.sensing_range, 0, side)
        near = np.hypot(*(pos - target).transpose(2, 0, 1)) <= sc.sensing_range
        knowers = np.logical_or.accumulate(near, axis=0)
        kd = int(np.argmax(near.any(axis=1)))
        ok = np.flatnonzero(((every >= 0) & knowers).any(axis=1) & (np.arange(steps + 1) >= kd))
        best = dict(target=target, t_detect=times[kd], detector=int(np.argmax(near[kd])), knowers=knowers)
        if len(ok):
            kn = int(ok[0])
            notifier = int(np.flatnonzero((every[kn] >= 0) & knowers[kn])[0])
            _, off, lk = links_and_hops(pos[kn : kn + 1], sc.comm_range, sc.effective_bs_range, np.array([side / 2] * 2))
            best.update(t_notify=times[kn], immediate=kn == kd, route=route_from(every[kn], pos[kn], lk, notifier))
            break
    return Recording.from_positions(sc, times, pos, head, seed=seed, run=0, target_start=0.0, **best)

__all__ = ["Recording", "RecordingError", "default_decision_frames", "links_and_hops", "synthetic_recording"]


def record(
    scenario: Scenario | dict[str, Any],
    seed: int = 0,
    run: int = 0,
    target_duration: float | None = None,
    until_end: bool = True,
    *,
    full_mission: bool | None = None,
    planner: Any = None,
) -> Recording:
    """Record run ``run`` of ``scenario`` frame by frame (a [`Recording`][swarmscout.recording.Recording]).

    The run is the same as run ``run`` of [`simulate`][swarmscout.simulate] with the same seed. With
    ``until_end`` (the default) the recording goes on to the mission's end after the BS is
    notified; otherwise it stops there, as Monte Carlo runs do (the flag of
    [`swarmscout.Mission`][swarmscout.Mission], by the same name). ``full_mission`` is its former name,
    still accepted (with a DeprecationWarning).

    ``planner``: a planner written in Python (per mission or batched, as
    [`simulate`][swarmscout.simulate] takes it; a scenario's ``planner`` field may also name one
    by import path). The run is stepped as a [`swarmscout.Mission`][swarmscout.Mission] with it,
    so the recording is the one of the same run with either kind of planner making the same
    decisions, and its record is ``simulate``'s row for that run.
    """
    if full_mission is not None:
        warnings.warn("record(full_mission=...) is now record(until_end=...)", DeprecationWarning, stacklevel=2)
        until_end = full_mission
    if not isinstance(scenario, Scenario):
        scenario = make_scenario(dict(scenario))
    req, target_duration = RunRequest.one_run(scenario, seed, run, target_duration)
    seed, run = req.seed, req.first_run
    limits.recording(scenario)
    planner = mission_planner(scenario, planner)
    if planner is not None:
        raw = record_with_planner(scenario, planner, seed, run, target_duration, until_end)
    else:
        raw = engine.record(engine.engine_config(scenario), seed, run, target_duration, until_end)
    rec = engine.frame(raw).iloc[0]
    times = raw["times"]
    pos = np.stack([raw["x"], raw["y"]], axis=-1)
    headings = raw["heading"]
    knowers = raw["knows"]
    decided = raw["decided"]
    # a decision happens at the start of the increment that ends at frame k, i.e. at frame k-1
    decision_frames = np.flatnonzero(decided) - 1
    decision_frames = decision_frames[decision_frames >= 0]
    t0 = float(rec["t_start"])
    t_detect = float(rec["t_detect"]) + t0 if np.isfinite(rec["t_detect"]) else float("nan")
    t_notify = float(rec["t_notify"]) + t0 if np.isfinite(rec["t_notify"]) else float("nan")
    detector = -1 if pd.isna(rec["detector"]) else int(rec["detector"])
    return Recording.from_positions(
        scenario,
        times,
        pos,
        headings,
        decision_frames=decision_frames,
        seed=seed,
        run=run,
        target=(float(rec["target_x"]), float(rec["target_y"])),
        target_start=t0,
        target_end=(t0 + target_duration) if target_duration else float("inf"),
        t_detect=t_detect,
        detector=detector,
        t_notify=t_notify,
        immediate=bool(rec["immediate"]),
        knowers=knowers,
    )
