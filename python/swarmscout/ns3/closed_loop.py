"""Missions in closed loop with ns-3: the planners decide from what the routing protocol tells them.

[`closed_loop_run`][swarmscout.ns3.closed_loop.closed_loop_run] steps a [`swarmscout.Mission`][swarmscout.Mission]
one time increment at a time while the replay program (``replay.cc``, in its ``--pipe`` mode)
simulates the same increment in ns-3: the drones' motion over it (position and velocity, one
``move`` command per drone whose flight changed; ns-3's ConstantVelocityMobilityModel), 802.11
ad hoc radios, OLSR or AODV, the disc or log-distance channel, as the open-loop replay
([`swarmscout.ns3.replay`][swarmscout.ns3.replay]) has them. At every decision instant each
drone's neighbour set and routing table are read from ns-3 (the ``tables`` answer) and made
the drone's view; with ``network = "protocol"`` they are handed to the planners through the
Mission's external views, so each drone decides from its own table. From the instant a drone
knows of the target it sends the notification, a real UDP packet to the base station (BS),
again every ``interval`` s until one arrives; the first reception at the BS is the run's
notification (handed back to the Mission) and ends the run.

The process is driven over its standard input and output (one command a line, one JSON
answer a line, the protocol's name and version checked at the start); its standard error
goes to a log file, which every error names. A crash, a closed pipe or an answer that is not
the protocol's ends the run with that error; the process is stopped when the run ends
however it ends (an exception, Ctrl-C), and ends by itself if its driver dies.

Results depend only on the scenario, seed, run, the options and ns-3's RngRun
(``rng_run + run``): two closed-loop runs give the same rows.
"""

from __future__ import annotations

import bisect
import json
import math
import os
import shutil
import signal
import subprocess
import tempfile
import threading
import time
from contextlib import suppress
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Literal

import numpy as np
import pandas as pd

from ..errors import ScenarioError, SwarmscoutError
from ..mission import Mission
from ..scenario import Scenario, check_seed, make_scenario
from .build import Ns3, find_ns3, replay_binary
from .mobility import increment_flights, max_speed
from .replay import CHANNELS, MIN_INTERVAL, STANDARDS, check_jobs, check_replayed, check_td, described

__all__ = ["PIPE_PROTOCOL", "PIPE_VERSION", "ROUTINGS", "ClosedLoopEngine", "ClosedLoopOptions", "Ns3Pipe",
           "Ns3PipeError", "closed_loop", "closed_loop_run"]

PIPE_PROTOCOL = "swarmscout-replay-pipe"
PIPE_VERSION = 1
#: The routings whose tables the pipe mode reads.
ROUTINGS = ("olsr", "aodv")
#: ``next_hop`` of a view: no route, or the BS itself.
NO_ROUTE, BS_HOP = -1, -2


class Ns3PipeError(SwarmscoutError):
    """The ns-3 process of a closed-loop run failed: it crashed, closed its pipe or answered
    out of protocol. The message names its log file."""


@dataclass(frozen=True)
class ClosedLoopOptions:
    """How a closed-loop run is simulated in ns-3."""

    routing: Literal["olsr", "aodv"] = "olsr"
    standard: Literal["80211a", "80211b", "80211g", "80211n"] = "80211a"
    channel: Literal["disc", "log-distance"] = "disc"
    #: Notification retry interval (s); None: the scenario's decision period t_s.
    interval: float | None = None
    #: ns-3's RngRun of run k is ``rng_run + k`` (RngSeed is 1).
    rng_run: int = 1

    def check(self, flag: str = "") -> "ClosedLoopOptions":
        """These options, or a [`SwarmscoutError`][swarmscout.errors.SwarmscoutError] naming the first one not
        allowed; ``flag = "--"``: named as the command line's options."""
        def name(n: str) -> str:
            return f"--{CLI_NAMES.get(n, n)}" if flag else n

        for field_, allowed in (("routing", ROUTINGS), ("standard", STANDARDS), ("channel", CHANNELS)):
            v = getattr(self, field_)
            if v not in allowed:
                raise SwarmscoutError(f"{name(field_)}: `{v}` is not allowed" + (
                    " in closed loop (its tables are not read)" if field_ == "routing" and v == "dsdv" else ""),
                    f"choose one of {', '.join(allowed)}")
        i = self.interval
        if i is not None and (isinstance(i, bool) or not isinstance(i, (int, float))
                              or not (math.isfinite(i) and i >= MIN_INTERVAL)):
            raise SwarmscoutError(f"{name('interval')}: `{str(i)[:80]}` is not allowed",
                                  f"a finite retry interval in seconds, >= {MIN_INTERVAL:g}")
        check_seed(self.rng_run, name("rng_run"))
        return self


#: The command line's names of the options.
CLI_NAMES = {"standard": "wifi-standard", "rng_run": "rng-run"}


class Ns3Pipe:
    """One replay process in ``--pipe`` mode: commands in, JSON answers out, stderr to ``log``.

    A context manager: leaving it (normally, by an exception or Ctrl-C) ends the process and
    waits for it, so none is left behind."""

    def __init__(self, exe: Path, args: list[str], log: Path) -> None:
        self.log = Path(log)
        self._err = open(self.log, "w")
        try:
            # its own process group: ended with whatever it started (kill), and a Ctrl-C in the
            # terminal reaches the driver, which ends it
            self.proc = subprocess.Popen([str(exe), "--pipe", *args], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                         stderr=self._err, text=True, bufsize=1, start_new_session=True)
        except OSError as err:
            self._err.close()
            raise Ns3PipeError(f"cannot start the ns-3 replay `{exe}`: {err.strerror or err}",
                               "rebuild it (scripts/ensure-ns3)") from None
        self._out: list[str] = []
        try:
            hello = self._answer()
            if hello.get("protocol") != PIPE_PROTOCOL or hello.get("version") != PIPE_VERSION:
                raise self._failure(f"answered `{json.dumps(hello)[:200]}`, not {PIPE_PROTOCOL} version {PIPE_VERSION}")
            self.nodes = int(hello["nodes"])
        except BaseException:
            self.kill()
            raise

    @property
    def pid(self) -> int:
        return self.proc.pid

    def _failure(self, what: str) -> Ns3PipeError:
        tail = ""
        with suppress(OSError):
            self._err.flush()
            lines = self.log.read_text(errors="replace").strip().splitlines()
            tail = f"; its last words: {lines[-1][:300]}" if lines else ""
        return Ns3PipeError(f"the ns-3 process (pid {self.proc.pid}) {what}{tail}; its log: {self.log}",
                            "read the log; a crash of ns-3 is worth reporting with the command that made it")

    def _exited(self) -> Ns3PipeError:
        with suppress(subprocess.TimeoutExpired):
            self.proc.wait(timeout=5)
        code = self.proc.poll()
        how = "closed its pipe" if code is None else (f"was killed by signal {-code}" if code < 0 else f"exited ({code})")
        return self._failure(how)

    def send(self, *lines: str) -> None:
        """Write commands (no answer)."""
        self._out.extend(lines)

    def _flush(self) -> None:
        if not self._out:
            return
        text = "\n".join(self._out) + "\n"
        self._out.clear()
        try:
            assert self.proc.stdin is not None
            self.proc.stdin.write(text)
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError, ValueError):
            raise self._exited() from None

    def _answer(self) -> dict[str, Any]:
        assert self.proc.stdout is not None
        try:
            line = self.proc.stdout.readline()
        except (OSError, ValueError):
            line = ""
        if not line:
            raise self._exited()
        try:
            out = json.loads(line)
        except json.JSONDecodeError:
            raise self._failure(f"answered `{line.strip()[:200]}`, which is not JSON") from None
        if not isinstance(out, dict):
            raise self._failure(f"answered `{line.strip()[:200]}`, not an object")
        return dict(out)

    def ask(self, line: str) -> dict[str, Any]:
        """Write the pending commands and ``line``; the answer to ``line``."""
        self.send(line)
        self._flush()
        return self._answer()

    def close(self) -> None:
        """Ask the process to quit, and end it if it does not within a few seconds."""
        if self.proc.poll() is None:
            with suppress(OSError, ValueError):
                assert self.proc.stdin is not None
                self.proc.stdin.write("quit\n")
                self.proc.stdin.close()
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for f in (self.proc.stdin, self.proc.stdout):
            with suppress(OSError, ValueError):
                if f is not None:
                    f.close()
        self._err.close()

    def kill(self) -> None:
        """End the process (and any it started) now."""
        with suppress(OSError):
            os.killpg(self.proc.pid, signal.SIGKILL)
        self.proc.wait()
        self.close()

    def __enter__(self) -> "Ns3Pipe":
        return self

    def __exit__(self, kind: Any, *exc: Any) -> None:
        if kind is None:
            self.close()
        else:
            self.kill()


def _num(v: float) -> str:
    return repr(float(v))


@dataclass
class _History:
    """Each drone's flights so far, one per increment: start time, start point, velocity,
    heading, speed and whether it knew of the target (for the states of the views)."""

    t: list[float] = field(default_factory=list)
    start: list[np.ndarray] = field(default_factory=list)
    vel: list[np.ndarray] = field(default_factory=list)
    heading: list[np.ndarray] = field(default_factory=list)
    speed: list[np.ndarray] = field(default_factory=list)
    knows: list[np.ndarray] = field(default_factory=list)

    def add(self, t: float, start: np.ndarray, vel: np.ndarray, heading: np.ndarray, knows: np.ndarray) -> None:
        self.t.append(t)
        self.start.append(start)
        self.vel.append(vel)
        self.heading.append(heading.copy())
        self.speed.append(np.hypot(vel[:, 0], vel[:, 1]))
        self.knows.append(knows.copy())

    def state(self, j: int, t: float) -> dict[str, Any]:
        """Drone ``j``'s state at time ``t`` (s): on the flight of the increment holding it."""
        # bisect on the list itself: np.searchsorted would copy the growing list into an array
        # at every call (three quarters of the driver's time at 26 drones)
        k = max(0, bisect.bisect_right(self.t, t) - 1)
        p = self.start[k][j] + self.vel[k][j] * (t - self.t[k])
        return {"id": j, "x": float(p[0]), "y": float(p[1]), "heading": float(self.heading[k][j]),
                "speed": float(self.speed[k][j]), "t": float(t), "knows": bool(self.knows[k][j])}


def _views(tables: dict[str, Any], n: int, history: _History) -> dict[str, Any]:
    """The drones' views from ns-3's tables (``n`` drones, the BS node ``n``): what each heard
    of the others (their states when it last heard them) and its route to the BS."""
    heard: list[list[dict[str, Any]]] = []
    next_hop: list[int] = []
    hops: list[int] = []
    for i in range(n):
        node = tables["nodes"][i]
        heard.append([history.state(int(j), float(t)) for j, t in node["heard"] if int(j) < n])
        route = [r for r in node["routes"] if int(r[0]) == n]
        if not route:
            next_hop.append(NO_ROUTE)
            hops.append(-1)
        else:
            _, nxt, h = (int(v) for v in route[0])
            next_hop.append(BS_HOP if nxt == n else nxt)
            hops.append(h)
    return {"heard": heard, "next_hop": next_hop, "hops": hops}


class _Hook:
    """The Mission's external views (``network = "protocol"``): ns-3's views are set before
    each decision and the BS's reception handed back. Under the ideal network the planners keep
    the engine's knowledge and only the row takes ns-3's delivery."""

    def __init__(self, m: Mission) -> None:
        self.m = m
        self.on = m.scenario.network == "protocol"

    def views(self, views: dict[str, Any]) -> None:
        if self.on:
            rows = [[(h["id"], h["x"], h["y"], h["heading"], h["speed"], h["t"], h["knows"]) for h in table]
                    for table in views["heard"]]
            self.m.set_views(neighbours=rows, next_hop=views["next_hop"], hops=views["hops"])

    def given(self) -> dict[str, Any]:
        """The views the Mission holds now."""
        v = self.m.views()
        return {"neighbours": [t.tolist() for t in v.neighbours], "next_hop": v.next_hop.tolist(),
                "hops": v.hops.tolist()}

    def delivered(self, t: float, hops: int) -> None:
        if self.on:
            self.m.deliver_notification(t, hops)


def check_closed_loop(scenario: Scenario | dict[str, Any]) -> Scenario:
    """The scenario of a closed-loop run, or a [`ScenarioError`][swarmscout.errors.ScenarioError] naming the
    first field the replay does not model."""
    sc = check_replayed(scenario if isinstance(scenario, Scenario) else make_scenario(dict(scenario)))
    if sc.network == "protocol" and sc.info == "component":
        raise ScenarioError("info: `component` is not modelled in closed loop with ns-3 (its packets do not "
                            "carry the knowledge of the target from drone to drone)",
                            "use info = \"sensed\" with network = \"protocol\" in closed loop",
                            fields=["info", "network"], value="component", allowed="sensed")
    return sc


def closed_loop_run(
    scenario: Scenario | dict[str, Any], seed: int, run: int, td: float,
    opts: ClosedLoopOptions = ClosedLoopOptions(), *, ns3: Ns3 | None = None, binary: Path | None = None,
    log_dir: Path | None = None, trace: list[dict[str, Any]] | None = None,
    started: Callable[[Ns3Pipe], None] | None = None, cancel: threading.Event | None = None,
) -> dict[str, Any]:
    """Run ``run`` of ``scenario`` in closed loop with ns-3 (see the module), the target
    followed for ``td`` s; one row (a dict): the Mission's record with the BS's reception in
    ns-3 as its notification, and the packet counts.

    ``log_dir``: where ns-3's log is kept (default: a temporary folder, removed when the run
    succeeds, kept when it fails). ``trace``: a list that receives, at each decision, the
    tables ns-3 answered, the views made from them, the true hop counts and the drones'
    positions. ``started``: called with the process
    once it runs (for tests). ``cancel``: when set, the run stops at its next decision instant
    (raising ``KeyboardInterrupt``) and its ns-3 process with it."""
    opts = opts.check()
    sc = check_closed_loop(scenario)
    td = check_td(td)
    exe = binary or replay_binary(ns3 or find_ns3())
    interval = opts.interval if opts.interval is not None else sc.decision_period
    m = Mission(sc, seed, run, target_duration=td if sc.target_start == "uniform" else None, until_end=True,
                network_views="external" if sc.network == "protocol" else "engine")
    hook = _Hook(m)
    n = sc.drones
    bs = np.array([sc.area_side / 2.0, sc.area_side / 2.0])
    vmax = max_speed(sc.model_dump())
    own_log = log_dir is None
    folder = Path(tempfile.mkdtemp(prefix="swarmscout-ns3-loop-")) if own_log else Path(log_dir)  # type: ignore[arg-type]
    folder.mkdir(parents=True, exist_ok=True)
    log = folder / f"ns3-run-{m.run_index}.log"
    args = [f"--nodes={n + 1}", f"--routing={opts.routing}", f"--standard={opts.standard}", f"--channel={opts.channel}",
            f"--rc={float(sc.comm_range)!r}", f"--rbs={sc.effective_bs_range!r}", f"--altitude={float(sc.altitude)!r}",
            f"--interval={float(interval)!r}", "--retry=interval", "--seed=1", f"--rngrun={opts.rng_run + m.run_index}"]
    loop = _Loop(m, hook, bs, vmax, trace)
    wall = time.perf_counter()
    try:
        with Ns3Pipe(exe, args, log) as pipe:
            if started:
                started(pipe)
            loop.run(pipe, td, cancel)
    except Ns3PipeError:
        raise  # its log is kept, and named
    except BaseException:
        if own_log:
            shutil.rmtree(folder, ignore_errors=True)
        raise
    wall = time.perf_counter() - wall
    if own_log:
        shutil.rmtree(folder, ignore_errors=True)
    row = loop.row(td)
    row["wall_s"] = wall
    return row


class _Loop:
    """One closed-loop run's state: the Mission, its views' hook, the flights so far, the
    drones sending, ns-3's last answer."""

    def __init__(self, m: Mission, hook: _Hook, bs: np.ndarray, vmax: float, trace: list[dict[str, Any]] | None) -> None:
        self.m, self.hook, self.bs, self.vmax, self.trace = m, hook, bs, vmax, trace
        self.n = m.scenario.drones
        self.history = _History()
        self.sending = np.zeros(self.n, bool)
        self.last_v = np.full((self.n, 2), np.nan)
        self.delivery: dict[str, Any] = {}
        self.reply: dict[str, Any] = {}
        self.decisions = 0
        self.obs = m.observe()

    def run(self, pipe: Ns3Pipe, td: float, cancel: threading.Event | None) -> None:
        m = self.m
        t_end = self.obs.target_start + td
        pipe.send(f"move 0 {self.n} {_num(self.bs[0])} {_num(self.bs[1])} 0 0")
        while not m.done and m.time < t_end:
            if cancel is not None and cancel.is_set():
                raise KeyboardInterrupt
            if m.at_decision:
                self.decide(pipe)
            # one decision period (to the next decision instant): the Mission first, then ns-3
            while True:
                self.increment(pipe)
                if m.done or m.at_decision or m.time >= t_end:
                    break
            self.reply = pipe.ask(f"run {_num(m.time)}")
            if self.reply.get("delivered"):
                self.delivery = self.reply
                self.hook.delivered(float(self.reply["time"]), int(self.reply["hops"]))
                break

    def decide(self, pipe: Ns3Pipe) -> None:
        """At a decision instant: the views from ns-3's tables, to the planners."""
        tables = pipe.ask("tables")
        views = _views(tables, self.n, self.history)
        self.hook.views(views)
        self.decisions += 1
        if self.trace is not None:
            step = {"time": self.m.time, "tables": tables, "views": views, "true_hops": self.obs.hops.tolist(),
                    "positions": self.obs.positions.tolist()}
            if self.hook.on:
                step["mission_views"] = self.hook.given()
            self.trace.append(step)

    def increment(self, pipe: Ns3Pipe) -> None:
        """One increment of the Mission, and its flights and new senders to ns-3."""
        m, obs, n = self.m, self.obs, self.n
        t0, p0 = m.time, obs.positions
        m.step(increments=1)
        new = m.observe()
        t1 = new.time
        start, flown, jump = increment_flights(p0, new.positions, np.full(n, t1 - t0), self.vmax,
                                               m.scenario.area_side, self.bs)
        # the engine's own velocity (constant over a straight flight, so one move per flight);
        # after a jump the flight from where it landed
        heading = np.stack([np.cos(new.headings), np.sin(new.headings)], axis=1)
        vel = np.where(jump[:, None], flown, new.speeds[:, None] * heading)
        self.history.add(t0, start, vel, new.headings, obs.knows)
        moved = np.any(vel != self.last_v, axis=1) | np.any(start != p0, axis=1)
        for i in np.flatnonzero(moved):
            pipe.send(f"move {_num(t0)} {i} {_num(start[i, 0])} {_num(start[i, 1])} {_num(vel[i, 0])} {_num(vel[i, 1])}")
        self.last_v = vel
        # the drones that came to know in this increment send from its end on
        for i in np.flatnonzero(new.knows & ~self.sending):
            pipe.send(f"send {_num(t1)} {i}")
            self.sending[i] = True
        self.obs = new

    def row(self, td: float) -> dict[str, Any]:
        """The run's row (see [`closed_loop`][swarmscout.ns3.closed_loop.closed_loop])."""
        m, d, reply = self.m, self.delivery, self.reply
        rec = m.record().iloc[0].to_dict()
        t0 = float(self.obs.target_start)
        ok = bool(d) and float(d["time"]) - t0 <= td
        t_detect = float(rec["t_detect"])
        return dict(seed=m.seed, run=m.run_index, t_d=float(td), t_start=t0, t_detect=t_detect,
                    detected=bool(math.isfinite(t_detect) and t_detect <= td), notified=ok,
                    # immediate: the detecting drone's first packet arrived (no retry)
                    immediate=bool(ok and d["seq"] == 0 and d["from"] == rec["detector"]),
                    t_notify=float(d["time"]) - t0 if ok else math.nan,
                    delay=float(d["time"]) - t0 - t_detect if ok else math.nan,
                    hops=int(d["hops"]) if ok else -1, sender=int(d["from"]) if ok else -1,
                    packets_sent=int(reply.get("sent", 0)), packets_received=int(reply.get("received", 0)),
                    decisions=self.decisions, ns3_views=self.hook.on, engine_t_notify=float(rec["t_notify"]))


#: Columns that describe the point and the options, not the run.
DESCRIPTION = ("planner", "drones", "comm_range", *ClosedLoopOptions.__dataclass_fields__)
#: Columns of a closed-loop row that are not results (they differ from one execution to the next).
TIMING = ("wall_s",)


@dataclass(frozen=True)
class ClosedLoopEngine:
    """A sweep engine (``sweep(..., engine=ClosedLoopEngine(...))``): each task's runs in closed
    loop with ns-3, one process per run, rows in run order (picklable: a worker runs its own
    ns-3 processes)."""

    options: ClosedLoopOptions = ClosedLoopOptions()
    td: float = 2400.0

    def __call__(self, scenario: Scenario, runs: int, seed: int, *, first_run: int = 0, threads: int | None = None,
                 progress: bool = False, target_durations: list[float] | None = None) -> pd.DataFrame:
        df = closed_loop(scenario, runs, seed, self.td, self.options, first_run=first_run, jobs=threads or 1,
                         timing=False)
        # a task's records are numbers (the sweep adds the point's fields)
        return df.drop(columns=[c for c in df.columns if df[c].dtype == object or c in DESCRIPTION])

    def results_identity(self) -> dict[str, Any]:
        """What a sweep's results depend on beyond the sweep (its results folder's fingerprint
        takes it in): the closed loop, its pipe protocol, options and t_d."""
        return {"engine": "ns-3 closed loop", "pipe": [PIPE_PROTOCOL, PIPE_VERSION], "options": asdict(self.options),
                "td": float(self.td)}

    @classmethod
    def for_sweep(cls, sw: Any, opts: ClosedLoopOptions = ClosedLoopOptions(), flag: str = "") -> "ClosedLoopEngine":
        """The engine that runs the sweep ``sw`` (a [`Sweep`][swarmscout.sweeps.spec.Sweep]) in closed loop:
        t_d is its one target duration, and every point is checked here, before any task
        starts on a worker (the fields the closed loop models, the runs, t_d against the
        mission), with ns-3 and the options; the replay program is built if the cache lacks it.
        ``flag = "--"``: errors name the command line's options."""
        if len(sw.target_durations) != 1:
            raise ScenarioError(
                f"sweep.target_durations: `{list(sw.target_durations)}`: a closed-loop run follows the target for "
                "one t_d", "give one target duration in the sweep's [sweep] table, e.g. target_durations = [2400]",
                fields=["target_durations"], value=str(list(sw.target_durations))[:80], allowed="one value")
        td = sw.target_durations[0]
        opts = opts.check(flag)
        from .replay import check_replay

        for p in sw.points:
            try:
                check_replay(check_closed_loop(p.scenario), sw.runs, sw.seed, td)
            except ScenarioError as err:
                raise ScenarioError(f"point {p.index} ({p.params}): {err.message}", err.hint, fields=err.fields,
                                    value=err.value, allowed=err.allowed) from None
        # built here, once, into the build cache the workers read (a shared home or
        # SWARMSCOUT_CACHE), rather than by every worker at its first task
        replay_binary(find_ns3())
        return cls(opts, td=td)


def closed_loop(
    scenario: Scenario | dict[str, Any], runs: int, seed: int, td: float = 2400.0,
    opts: ClosedLoopOptions = ClosedLoopOptions(), *, first_run: int = 0, jobs: int | None = None,
    progress: Callable[[int], None] | None = None, timing: bool = True, **options: Any,
) -> pd.DataFrame:
    """Runs ``first_run .. first_run + runs - 1`` in closed loop with ns-3, ``jobs`` ns-3
    processes at a time (default: every core); one row per run, in run order, the same for any
    ``jobs``. ``timing``: keep each run's wall time (column ``wall_s``). The options are
    ``opts``, or given by name (``closed_loop(sc, 20, 0, routing="aodv", channel="log-distance")``).

    A row: ``seed, run, t_d, t_start`` and, measured from the target's appearance ``t_start``,
    ``t_detect`` (the Mission's), ``t_notify`` (the BS's first reception in ns-3, NaN if none
    by t_d), ``delay``, ``hops`` (of the delivered packet), ``sender`` (its drone),
    ``immediate`` (the detecting drone's first packet arrived), ``packets_sent`` and
    ``packets_received``, ``decisions`` (views read from ns-3), ``ns3_views`` (whether the
    planners were given them: false when the scenario's network is the ideal one) and
    ``engine_t_notify`` (the Mission's own notification, under the ideal network)."""
    if options:
        opts = ClosedLoopOptions(**{**asdict(opts), **options})
    from concurrent.futures import ThreadPoolExecutor

    from .replay import check_replay

    sc = check_closed_loop(scenario)
    req, td, jobs = check_replay(sc, runs, seed, td, first_run=first_run, jobs=check_jobs(jobs))
    opts = opts.check()
    ns3 = find_ns3()
    exe = replay_binary(ns3)

    cancel = threading.Event()

    def one(k: int) -> dict[str, Any]:
        row = closed_loop_run(sc, req.seed, req.first_run + k, td, opts, ns3=ns3, binary=exe, cancel=cancel)
        if progress:
            progress(1)
        return row

    pool = ThreadPoolExecutor(max_workers=min(jobs, req.runs))
    futures = [pool.submit(one, k) for k in range(req.runs)]
    try:
        rows = [f.result() for f in futures]
    except BaseException:  # Ctrl-C or a failed run: the other runs stop too, their ns-3 processes with them
        cancel.set()
        for f in futures:
            f.cancel()
        raise
    finally:
        pool.shutdown(wait=True)
    df = pd.DataFrame(rows)
    if not timing:
        df = df.drop(columns=list(TIMING))
    return described(df, sc, opts, ns3)



def summary_text(df: pd.DataFrame, td: float) -> str:
    """The closed-loop runs' p_detect, p_notify (of the detected runs) and p_success with their
    95% intervals, and the mean notification delay, as text lines."""
    from ..metrics import summarize

    row = summarize(df, [td]).iloc[0]
    lines = [f"closed loop with ns-3: {int(row['runs'])} runs, t_d = {td:g} s"]
    for m in ("p_detect", "p_notify", "p_success"):
        lines.append(f"  {m:<10} {row[m]:.3f}  [{row[m + '_lo']:.3f}, {row[m + '_hi']:.3f}]  (n = {int(row[m + '_n'])})")
    delay = df["delay"].to_numpy(float)
    delay = delay[np.isfinite(delay)]
    lines.append(f"  delay      {delay.mean():.2f} s (mean over {len(delay)} notified runs)" if len(delay)
                 else "  delay      none notified")
    return "\n".join(lines) + "\n"
