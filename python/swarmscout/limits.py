"""The one place that sizes a request before it starts, and refuses what the machine cannot do.

Every entry point that can be asked for a lot (``simulate``, ``record``, a sweep, the plots and
animations that call them, and the engine's thread counts) states its request here first: the
work (drone-increments: increments x drones x runs x targets x target durations) and the memory
it will hold (records x bytes, frames x drones x bytes). A request is refused, before any run,
with [`RequestTooLarge`][swarmscout.errors.RequestTooLarge] when

- its memory exceeds what the machine has available now (the smallest of the memory the
  kernel reports available, the address-space limit ``ulimit -v`` leaves, and the cgroup's
  limit), or
- its work would take more than ``SWARMSCOUT_MAX_SECONDS`` (default 3600 s) even at the
  engine's best speed on every core (an optimistic estimate: a request refused by it would take
  at least that long), or
- it asks for more than ``SWARMSCOUT_MAX_THREADS`` threads (default 64 per core).

The overrides are environment variables, so that they reach the command line, the Python API
and the workers of a sweep alike: ``SWARMSCOUT_MAX_SECONDS=N``, ``SWARMSCOUT_MAX_MEMORY=BYTES``
(``8G``, ``500M`` work too) or ``SWARMSCOUT_LIMITS=off`` (no limit at all, on your own risk).
docs/limits.md describes them.
"""

from __future__ import annotations

import math
import numbers
import os
import re
from dataclasses import dataclass
from typing import Any

from .errors import RequestTooLarge, ScenarioError

__all__ = [
    "RECORD_BYTES",
    "Request",
    "available_memory",
    "check",
    "check_points",
    "check_threads",
    "frame_bytes",
    "max_seconds",
    "max_threads",
    "mission_increments",
]

#: Bytes a record costs at the peak of a batch: the engine's record, its columns on their way
#: to Python, and the DataFrame with its copy when the chunks are joined (measured: about 96 +
#: 88 + 2 x 92 bytes).
RECORD_BYTES = 400
#: Bytes per drone of one mission's state and workspace (positions, headings, speeds, timers,
#: neighbour grid, route searches), held once per thread.
MISSION_DRONE_BYTES = 512
#: Bytes per ordered pair of drones of a mission on the protocol network (`network =
#: "protocol"`): what each drone holds of every other, its last hello (64) and its last
#: topology message's state and index (68). Measured: 2000 drones, 20 s, one run: 567 MB
#: resident, against 51 MB on the ideal network and 531 MB counted here.
PROTOCOL_PAIR_BYTES = 132
#: Bytes per topology message a protocol mission keeps (its sender's state and flags; its
#: neighbour list adds 8 per 64 drones).
PROTOCOL_MESSAGE_BYTES = 72
#: Drone-increments a protocol message (a hello or a topology message) counts for: the engine
#: spends about 1,200 instructions a message at the paper's point (its schedule, its
#: receptions), but the estimate counts every increment of the mission while most runs end at
#: the notification; with 5, the paper's point (2000 runs, 26 drones) is estimated at 1.7 s on
#: 2 cores and takes 2.2 s.
PROTOCOL_MESSAGE_WORK = 5.0
#: Bytes per drone and frame of a recording (x, y, heading as float64, who knows as a byte,
#: kept by the engine and again by the Recording's arrays).
FRAME_DRONE_BYTES = 2 * (3 * 8 + 1)
#: The engine's best speed: drone-increments per second and core. It flies 6-13 ns per
#: drone-increment (docs/performance.md); 1 ns makes the time estimate a lower bound.
BEST_DRONE_INCREMENTS_PER_S = 1e9
#: The default limit of one request's estimated time (s).
DEFAULT_MAX_SECONDS = 3600.0
#: The most threads per core by default.
THREADS_PER_CORE = 64

OVERRIDE_HINT = "set SWARMSCOUT_LIMITS=off to run it anyway (docs/limits.md)"


def _off() -> bool:
    return os.environ.get("SWARMSCOUT_LIMITS", "").strip().lower() in ("off", "0", "no", "false")


def _env_number(name: str, default: float) -> float:
    raw = os.environ.get(name, "").strip()
    if not raw:
        return default
    m = re.fullmatch(r"([0-9.eE+-]+)\s*([kKmMgGtT]?)i?[bB]?", raw)
    scale = {"": 1, "k": 2**10, "m": 2**20, "g": 2**30, "t": 2**40}
    try:
        value = float(m[1]) * scale[m[2].lower()] if m else math.nan
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise ScenarioError(f"{name}: `{raw}` is not a positive number", f"for example {name}={int(default) if math.isfinite(default) else 3600}")
    return value


def cores() -> int:
    """The number of cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def max_seconds() -> float:
    """The limit of a request's estimated time (s): ``SWARMSCOUT_MAX_SECONDS``, default 3600."""
    return math.inf if _off() else _env_number("SWARMSCOUT_MAX_SECONDS", DEFAULT_MAX_SECONDS)


def max_threads() -> int:
    """The most threads a request may ask for: ``SWARMSCOUT_MAX_THREADS``, default 64 per core."""
    return 2**31 - 1 if _off() else int(_env_number("SWARMSCOUT_MAX_THREADS", THREADS_PER_CORE * cores()))


def _meminfo_available() -> float:
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - exotic systems
        return math.inf


def _address_space_left() -> float:
    """What ``ulimit -v`` (RLIMIT_AS) leaves of the address space (inf: no limit)."""
    try:
        import resource

        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    except (ImportError, OSError, ValueError):  # pragma: no cover - not POSIX
        return math.inf
    if soft == resource.RLIM_INFINITY or soft < 0:
        return math.inf
    used = 0.0
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmSize:"):
                    used = float(line.split()[1]) * 1024
    except OSError:
        pass
    return max(0.0, soft - used)


def _cgroup_left() -> float:
    try:
        with open("/proc/self/cgroup") as fh:
            rel = next((line.strip().split("::", 1)[1] for line in fh if line.startswith("0::")), None)
        if rel is None:
            return math.inf
        base = os.path.join("/sys/fs/cgroup", rel.lstrip("/"))
        with open(os.path.join(base, "memory.max")) as fh:
            raw = fh.read().strip()
        if raw == "max":
            return math.inf
        with open(os.path.join(base, "memory.current")) as fh:
            current = float(fh.read().strip())
        return max(0.0, float(raw) - current)
    except (OSError, ValueError, StopIteration, IndexError):
        return math.inf


def available_memory() -> float:
    """Bytes a request may use now: ``SWARMSCOUT_MAX_MEMORY`` if set, else the smallest of the
    memory the kernel reports available, what ``ulimit -v`` leaves and the cgroup's limit."""
    if _off():
        return math.inf
    if os.environ.get("SWARMSCOUT_MAX_MEMORY", "").strip():
        return _env_number("SWARMSCOUT_MAX_MEMORY", math.inf)
    return min(_meminfo_available(), _address_space_left(), _cgroup_left())


def _size(n: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n:.0f} bytes"


def _duration(s: float) -> str:
    for unit, scale in (("years", 3.15e7), ("days", 86400), ("h", 3600), ("min", 60)):
        if s >= scale:
            return f"{s / scale:.3g} {unit}"
    return f"{s:.3g} s"


def mission_increments(scenario: object) -> float:
    """Increments of one whole mission (T / t_i), the most a run can take."""
    return math.ceil(float(scenario.mission_time) / float(scenario.time_step))  # type: ignore[attr-defined]


def _protocol(scenario: object) -> bool:
    return str(getattr(scenario, "network", "ideal")) == "protocol"


def protocol_bytes(scenario: object) -> float:
    """Bytes one mission's protocol network holds at its end (0 on the ideal network): every
    drone's tables of every other, and every topology message sent."""
    if not _protocol(scenario):
        return 0.0
    sc: Any = scenario
    n = int(sc.drones)
    rounds = math.ceil(float(sc.mission_time) / float(sc.tc_interval)) + 1
    held = float(n) * (n + 1) * PROTOCOL_PAIR_BYTES + float(rounds) * n * (PROTOCOL_MESSAGE_BYTES + 8 * math.ceil(n / 64))
    if str(getattr(sc, "tc_senders", "all")) == "mpr":
        # the number of each held hello, and each sender's last hellos with two sets each
        gap = float(sc.hello_interval) * (1.0 - float(sc.jitter))
        slots = 1 << (min(math.floor((float(sc.neighbor_hold_time) + 2.0 * float(sc.time_step)) / gap),
                          math.ceil(float(sc.mission_time) / gap)) + 2).bit_length()
        held += float(n + 1) * (n + 1) * 8 + float(n + 1) * slots * (8 + 16 * math.ceil((n + 1) / 64))
    return held


def drone_work(scenario: object) -> float:
    """Work of one increment of a mission, in drone-increments: a drone each, and on the
    protocol network also what each decision reads, every other drone's entry in the deciding
    drone's tables (a decision every ``decision_period / time_step`` increments), and the
    messages every drone sends (a hello every ``hello_interval``, a topology message every
    ``tc_interval``)."""
    n = float(scenario.drones)  # type: ignore[attr-defined]
    if not _protocol(scenario):
        return n
    sc: Any = scenario
    messages = n * float(sc.time_step) * (1.0 / float(sc.hello_interval) + 1.0 / float(sc.tc_interval))
    return n + n * n / float(sc.steps_per_decision) + PROTOCOL_MESSAGE_WORK * messages


def frame_bytes(drones: int) -> int:
    """Bytes of one frame of a recording."""
    return FRAME_DRONE_BYTES * drones + 16


@dataclass(frozen=True)
class Request:
    """What a request asks for: ``what`` (e.g. ``"2000 runs of 26 drones"``), its work in
    drone-increments, the bytes it holds at its peak, and the option that sets its size (named
    in the refusal)."""

    what: str
    work: float
    memory: float
    option: str
    threads: int = 0
    #: other fields that set the size, named in the hint
    also: str = ""


def check(req: Request) -> Request:
    """Refuse ``req`` if it cannot fit the memory available now or would take longer than
    [`max_seconds`][swarmscout.limits.max_seconds]; returns it otherwise."""
    if _off():
        return req
    mem = available_memory()
    if req.memory > mem:
        raise RequestTooLarge(
            f"{req.option}: {req.what} would hold about {_size(req.memory)} in memory, and "
            f"{_size(mem)} is available",
            f"ask for less ({req.option}{req.also}), or stream it in parts (a sweep with --out); "
            f"SWARMSCOUT_MAX_MEMORY=BYTES sets the limit, {OVERRIDE_HINT}",
        )
    used = cores() if req.threads <= 0 else min(req.threads, cores())
    seconds = req.work / (BEST_DRONE_INCREMENTS_PER_S * used)
    limit = max_seconds()
    if seconds > limit:
        raise RequestTooLarge(
            f"{req.option}: {req.what} would take at least {_duration(seconds)} on {used} core(s) "
            f"({req.work:.3g} drone-increments), more than the limit of {_duration(limit)}",
            f"ask for less ({req.option}{req.also}), or raise the limit with SWARMSCOUT_MAX_SECONDS=N; {OVERRIDE_HINT}",
        )
    return req


def check_threads(threads: int, option: str = "threads") -> int:
    """``threads`` if it is 0 (all cores) or from 1 to [`max_threads`][swarmscout.limits.max_threads]."""
    if isinstance(threads, bool) or not isinstance(threads, numbers.Integral) or threads < 0:
        raise ScenarioError(f"{option}: `{threads}` is not allowed", f"{option} is a whole number >= 1 (0: all cores)")
    threads = int(threads)
    limit = max_threads()
    if threads > limit:
        raise RequestTooLarge(
            f"{option}: `{threads}` threads is more than {limit} ({THREADS_PER_CORE} per core on {cores()} cores)",
            f"use at most {limit}; SWARMSCOUT_MAX_THREADS=N raises the limit, {OVERRIDE_HINT}",
        )
    return threads


#: The most points a sweep may have by default.
DEFAULT_MAX_POINTS = 100_000


def check_points(points: int, where: str) -> int:
    """A sweep's number of points, refused above ``SWARMSCOUT_MAX_POINTS`` (default 100,000)
    before the points are built."""
    limit = math.inf if _off() else _env_number("SWARMSCOUT_MAX_POINTS", DEFAULT_MAX_POINTS)
    if points > limit:
        raise RequestTooLarge(
            f"{where} make {points} points, more than the limit of {limit:.0f}",
            f"vary fewer values, or split the sweep; SWARMSCOUT_MAX_POINTS=N raises the limit, {OVERRIDE_HINT}",
        )
    return points


def batch(scenario: object, runs: int, passes: int = 1, *, threads: int = 0, option: str = "runs") -> Request:
    """The request of ``runs`` Monte Carlo runs of ``scenario`` (``passes``: target durations
    run separately), checked."""
    drones = int(scenario.drones)  # type: ignore[attr-defined]
    targets = int(getattr(scenario, "targets", 1))
    records = float(runs) * targets * passes
    work = records * drone_work(scenario) * mission_increments(scenario)
    what = f"{runs} runs x {targets} target(s) x {passes} t_d pass(es) of {drones} drones x {mission_increments(scenario):.4g} increments"
    if _protocol(scenario):
        what += " on the protocol network (every drone's tables of every other)"
    also = ", drones, targets, or mission_time / time_step (increments)"
    missions = min(float(runs), float(threads if threads > 0 else cores()))
    memory = records * RECORD_BYTES + missions * (drones * MISSION_DRONE_BYTES + protocol_bytes(scenario))
    return check(Request(what, work, memory, option, threads, also))


def run_request(req: object, *, option: str = "runs") -> Request:
    """The request of a checked [`RunRequest`][swarmscout.scenario.RunRequest] (its runs of its
    scenario, one pass per target duration, on its threads), checked; a planner written in
    Python runs on one thread."""
    threads = 1 if getattr(req, "external", None) is not None else int(req.threads)  # type: ignore[attr-defined]
    return batch(req.scenario, req.runs, len(req.target_durations), threads=threads, option=option)  # type: ignore[attr-defined]


def recording(scenario: object, recordings: int = 1, *, option: str = "the recording") -> Request:
    """The request of ``recordings`` frame-by-frame recordings of ``scenario``, checked."""
    drones = int(scenario.drones)  # type: ignore[attr-defined]
    frames = mission_increments(scenario) + 1
    work = float(recordings) * frames * drones
    memory = float(recordings) * frames * frame_bytes(drones)
    what = f"{recordings} recording(s) of {frames:.4g} frames x {drones} drones"
    return check(Request(what, work, memory, option, 1, ", drones, or mission_time / time_step (frames)"))
