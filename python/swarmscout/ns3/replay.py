"""Missions replayed in ns-3: the same flights, with 802.11 radios and a routing protocol.

For each run, [`replay_run`][swarmscout.ns3.replay.replay_run] records the mission to its end, writes its mobility as an
ns-2 trace ([`swarmscout.ns3.mobility`][swarmscout.ns3.mobility]) and runs the replay program (``replay.cc``) on
it: the drones and the base station (BS, the last node) with 802.11 ad hoc radios, the chosen
routing protocol (OLSR, AODV or DSDV) and, from the detection instant, a small UDP
notification from the detecting drone to the BS, sent again every ``interval`` s (the
decision period t_s by default) until one arrives (``retry = "interval"``; ``"once"``: one
packet; ``"backoff"``: the interval doubles after each packet, up to 64 t_s). With
``senders = "knowers"`` (the default) every other drone that comes to know of the target (by
sensing it too) starts sending when it does, as the engine lets any knowing drone notify;
``senders = "detector"``: the detecting drone alone.

Only the part of the mission that matters is simulated: from ``warmup`` s (60 by default)
before the detection instant (``window = "route"``: before the first instant the disc graph has
a route from a drone that knows, see docs/ns3.md), so that the routing protocol has converged as it would have in
a mission running since t = 0 (OLSR's hellos are 2 s apart and its topology messages 5 s), to
the target's end ``t_0 + t_d``; the simulation stops at the first delivery. Runs whose target
is not detected within t_d are not simulated (nothing can be delivered).

The channel: ``"disc"`` reaches exactly r_c between drones and r_bs between a drone and the
BS, like the engine's links (a two-range version of ns-3's RangePropagationLossModel, since
one RangePropagationLossModel has one range for every pair); within range every frame
arrives at full power, so only the MAC (contention, collisions) and the routing differ from
the engine. ``"log-distance"``: ns-3's LogDistancePropagationLossModel (exponent 3),
calibrated so that the received power reaches the preamble detection threshold (-82 dBm) at
r_c, with the BS's antenna gain moving its edge to r_bs; distant transmitters then still
interfere. The drones fly at the scenario's altitude (the trace's z) and the BS stands on the
ground: distances between drones are planar, a drone reaches the BS within the 3-D range r_bs,
i.e. within its ground footprint, as in the engine.

``ReplayOutputs`` asks for what network researchers open besides the table: packet
captures (PCAP, one file per node), ns-3's ASCII trace, FlowMonitor's XML statistics, NetAnim's
XML animation, and the replay's own inputs (the trace, the events and the senders file). Only
simulated runs write them.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager, suppress
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Callable, Iterator, Literal

import numpy as np
import pandas as pd

from .. import limits
from ..errors import ResultsError, ScenarioError, SwarmscoutError, environment_error
from ..outputs import check_output, check_output_folder
from ..recording import Recording, record
from ..scenario import RunRequest, Scenario, check_durations, check_runs, check_seed, make_scenario
from .build import Ns3, find_ns3, replay_binary
from .mobility import atomic_write, engine_route, mission_end, waypoints, write_events, write_mobility

__all__ = ["MIN_INTERVAL", "ROUTINGS", "ReplayOptions", "ReplayOutputs", "check_jobs", "check_replay", "check_replayed",
           "check_td", "described",
           "output_folder", "replay_recording", "replay_request", "replay_run", "replay_runs", "write_table"]

ROUTINGS = ("olsr", "aodv", "dsdv")
STANDARDS = ("80211a", "80211b", "80211g", "80211n")
CHANNELS = ("disc", "log-distance")
RETRIES = ("interval", "once", "backoff")
SENDERS = ("detector", "knowers")
#: The shortest retry interval (s): one packet per millisecond and sender. ns-3 counts time in
#: nanoseconds, so a shorter interval would soon be zero ticks (a replay that never ends), and
#: an 802.11 frame with its acknowledgement takes a good part of a millisecond anyway; with it,
#: a replay sends at most (simulated seconds) x 1000 packets per sender.
MIN_INTERVAL = 1e-3

#: Scenario fields the replay does not model, each refused when set to something other than
#: the value that makes it absent: field -> (is it set?, why the replay cannot honour it).
NOT_REPLAYED: dict[str, tuple[Callable[[Any], bool], str]] = {
    "drone_comm_ranges": (lambda v: v is not None,
                          "ns-3's channel gives every drone the one range comm_range"),
    "radio": (lambda v: v != "disc",
              "the replay's links are ns-3's channel (disc or log-distance, the --channel option), "
              "not the engine's radio model; use radio = \"disc\""),
    "targets": (lambda v: v != 1, "the replay follows one target per run"),
    "false_alarm_rate": (lambda v: v != 0, "the replay sends the true target's notification only, "
                         "no false reports"),
}
#: Realism fields the replay models: the flights, joins, departures and sensing are the
#: recording's (its trace and its detection instants), so ns-3 sees them as the engine had them.
#: The protocol network's fields shape what the drones knew when they planned, which is in the
#: recording's flights; ns-3 then runs its own routing over them.
REPLAYED = ("drone_speeds", "drone_join_times", "battery_time", "drone_sensing_ranges", "detection_model",
            "detection_p0", "detection_falloff", "target_speed", "network", "hello_interval", "jitter",
            "neighbor_hold_time", "tc_interval", "tc_hold_time", "tc_senders", "per_hop_delay", "message_loss",
            "notify_retry_interval", "dead_reckoning")
#: Realism fields that only matter with a refused value of another field (the radio's).
ONLY_WITH = {name: "radio" for name in ("tx_power_dbm", "path_loss_ref_db", "path_loss_ref_distance",
                                         "path_loss_exponent", "shadowing_sigma_db", "rx_threshold_dbm", "link_width")}


def check_replayed(scenario: Scenario) -> Scenario:
    """``scenario``, or a [`ScenarioError`][swarmscout.errors.ScenarioError] naming the first field set to what the
    ns-3 replay does not model (``NOT_REPLAYED``): ns-3 would otherwise deliver over links
    the engine never had."""
    for name, (is_set, why) in NOT_REPLAYED.items():
        value = getattr(scenario, name)
        if is_set(value):
            shown = json.dumps(value) if not isinstance(value, str) else value
            raise ScenarioError(f"{name}: `{shown[:80]}` is not modelled by the ns-3 replay ({why})",
                                f"leave {name} at its default ({_default(name)}) to replay in ns-3",
                                fields=[name], value=shown[:80], allowed=str(_default(name)))
    return scenario


def _default(name: str) -> Any:
    default = Scenario.model_fields[name].default
    return "unset" if default is None else json.dumps(default)


def check_td(td: Any, name: str = "td") -> float:
    """The target duration t_d (s) of a replay: a finite number > 0, or a
    [`ScenarioError`][swarmscout.errors.ScenarioError] naming ``name``."""
    try:
        return check_durations([td], name)[0]
    except ScenarioError:
        raise ScenarioError(f"{name}: `{str(td)[:80]}` is not allowed", "t_d is a finite number of seconds > 0",
                            fields=[name], value=str(td)[:80], allowed="a finite number > 0") from None


def check_jobs(jobs: Any, name: str = "jobs") -> int:
    """The number of parallel ns-3 processes: None (every core) or a whole number from 1 to
    the thread limit of [`swarmscout.limits`][swarmscout.limits]."""
    if jobs is None:
        return limits.cores()
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ScenarioError(f"{name}: `{jobs}` is not allowed",
                            f"{name} is a whole number >= 1 (parallel ns-3 processes; leave it out for every core)",
                            fields=[name])
    return limits.check_threads(jobs, name)


@dataclass(frozen=True)
class ReplayOptions:
    """How runs are replayed (see the module's description)."""

    routing: Literal["olsr", "aodv", "dsdv"] = "olsr"
    standard: Literal["80211a", "80211b", "80211g", "80211n"] = "80211a"
    channel: Literal["disc", "log-distance"] = "disc"
    retry: Literal["interval", "once", "backoff"] = "interval"
    #: Retry interval (s); None: the scenario's decision period t_s.
    interval: float | None = None
    senders: Literal["detector", "knowers"] = "knowers"
    #: Routing warm-up before the detection instant (s).
    warmup: float = 60.0
    #: Where the simulated interval starts: ``warmup`` s before the detection (``"detection"``)
    #: or before the first instant the disc graph has a route from a drone that knows
    #: (``"route"``; disc channel and interval retries only).
    window: Literal["detection", "route"] = "detection"
    #: ns-3's RngRun of run k is ``rng_run + k`` (RngSeed is 1).
    rng_run: int = 1

    def check(self) -> "ReplayOptions":
        """These options, or a [`SwarmscoutError`][swarmscout.errors.SwarmscoutError] naming the first one not allowed."""
        for name, allowed in (("routing", ROUTINGS), ("standard", STANDARDS), ("channel", CHANNELS),
                              ("retry", RETRIES), ("senders", SENDERS)):
            v = getattr(self, name)
            if v not in allowed:
                raise SwarmscoutError(f"{name}: `{v}` is not allowed", f"choose one of {', '.join(allowed)}")
        if self.interval is not None and (isinstance(self.interval, bool) or not isinstance(self.interval, (int, float))
                                          or not (math.isfinite(self.interval) and self.interval >= MIN_INTERVAL)):
            raise SwarmscoutError(f"interval: `{str(self.interval)[:80]}` is not allowed",
                                  f"a finite retry interval in seconds, >= {MIN_INTERVAL:g} (one packet per millisecond)")
        if not (math.isfinite(self.warmup) and self.warmup >= 0):
            raise SwarmscoutError(f"warmup: `{self.warmup}` is not allowed", "seconds, >= 0")
        check_seed(self.rng_run)
        if self.window not in ("detection", "route"):
            raise SwarmscoutError(f"window: `{self.window}` is not allowed", "choose detection or route")
        if self.window == "route" and (self.channel != "disc" or self.retry != "interval"):
            raise SwarmscoutError(
                f"window: `route` needs the disc channel and interval retries (not {self.channel}, {self.retry})",
                "with another channel or retry policy use window = detection")
        return self


#: The least an ns-3 replay process costs (s): its start-up, measured at 0.09 s (docs/ns3.md).
NS3_START_S = 0.05
#: Resident memory of one ns-3 replay process (bytes; measured: 44 MB at its peak with 16 nodes, OLSR).
NS3_PROCESS_BYTES = 45e6
#: Bytes of one run's row in the table (about 30 columns, with pandas' overhead).
ROW_BYTES = 1000


def replay_request(parts: list[tuple[Scenario, int]], jobs: int, option: str = "runs") -> limits.Request:
    """The request of replaying ``runs`` runs of each ``(scenario, runs)`` of ``parts`` on ``jobs``
    processes, sized and checked by [`swarmscout.limits`][swarmscout.limits] before any run: its work
    (each run's recording, drone-increments, and an ns-3 process's start-up at the engine's
    best speed: a lower bound) and its memory (the rows, and a recording and an ns-3 process
    per job)."""
    work = memory = 0.0
    total = 0
    for sc, runs in parts:
        frames = limits.mission_increments(sc) + 1
        work += float(runs) * (frames * sc.drones + NS3_START_S * limits.BEST_DRONE_INCREMENTS_PER_S)
        memory = max(memory, min(float(runs), jobs) * (frames * limits.frame_bytes(sc.drones) + NS3_PROCESS_BYTES))
        total += runs
    memory += float(total) * ROW_BYTES
    what = f"{total} ns-3 replay(s)" + (f" over {len(parts)} chunks" if len(parts) > 1 else "")
    return limits.check(limits.Request(what, work, memory, option, jobs,
                                       ", drones, or mission_time / time_step (increments)"))


@contextmanager
def output_folder(out: str | Path, force: bool = False, flag: str = "--out") -> Iterator[Path]:
    """Claim the folder ``out`` for a replay's ``runs.parquet`` (its path is yielded): refused if
    it is a file, if it holds a ``runs.parquet`` already (unless ``force``), or if another
    replay holds it (a lock on ``out/.lock``, by ``filelock``, as a sweep's results folder). A
    folder made here and left empty (the run failed) is removed."""
    from filelock import FileLock, Timeout

    out = Path(out)
    table = out / "runs.parquet"

    def refuse() -> None:
        if out.exists() and not out.is_dir():
            raise ResultsError(f"{flag}: `{out}` is a file, not a folder", f"give a folder path with {flag}")
        check_output_folder(out, flag)
        if table.is_symlink() or (table.exists() and not table.is_file()):
            raise ResultsError(f"{flag}: `{table}` is not a regular file", f"give another {flag} folder")
        if table.exists() and not force:
            raise ResultsError(f"{flag}: `{out}` holds the runs.parquet of an earlier run",
                               f"give another {flag} folder, or --force to replace that table")

    refuse()
    made = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise environment_error(err, f"cannot create the folder `{out}`", path=out) from None
    lock = FileLock(str(out / ".lock"))
    try:
        lock.acquire(timeout=0)
    except Timeout:
        raise ResultsError(f"{flag}: another ns-3 replay is writing into `{out}` right now",
                           f"wait for it to finish, or give another {flag} folder") from None
    try:
        refuse()  # again under the lock: a replay that held it may have written its table meanwhile
        yield table
    finally:
        lock.release()
        if made and not table.exists():
            (out / ".lock").unlink(missing_ok=True)
            with suppress(OSError):
                out.rmdir()


@dataclass(frozen=True)
class ReplayOutputs:
    """Files a replay writes besides its row; each is optional (None: not written).

    With one run the names are the ones given; with several (``for_run``) each run's files
    are named after the run: ``pcap`` gets a folder ``run-K`` per run, the files get ``.run-K``
    before their suffix (``trace.tr``: ``trace.run-K.tr``). Only simulated runs write files.
    """

    #: Folder: one PCAP file per node, ``node-I.pcap`` (the BS is the last node), of the Wi-Fi
    #: frames its radio sends and receives (every frame it hears), with radiotap headers
    #: (``tcpdump -r``, Wireshark).
    pcap: Path | None = None
    #: File: ns-3's ASCII trace of the Wi-Fi PHYs (one line per event: ``t`` transmit, ``r``
    #: receive, time (s), the trace source's path with the node, the frame).
    ascii: Path | None = None
    #: File: FlowMonitor's XML statistics (every IPv4 flow: packets, bytes, delays).
    flowmon: Path | None = None
    #: File: NetAnim's XML animation (every node, its position updates, the packets).
    netanim: Path | None = None
    #: Folder: the replay's inputs, ``run-K.ns2`` (the cropped trace, times from the simulated
    #: interval's start), ``run-K.senders.txt`` (``node start`` lines, the same times) and
    #: ``run-K.events.json`` (the run's events, mission times).
    keep: Path | None = None

    FILES = ("ascii", "flowmon", "netanim")
    FOLDERS = ("pcap", "keep")

    def check(self, flag: str = "") -> "ReplayOutputs":
        """Refuse a path that cannot be written: a file output that is a folder or not a regular
        file, or whose folder is missing; a folder output that is a file; one file for two
        outputs. ``flag`` prefixes the names in messages (``--`` for the command line)."""
        seen: dict[Path, str] = {}
        for name in self.FILES:
            p = getattr(self, name)
            if p is None:
                continue
            p = Path(p)
            if p.is_dir():
                raise SwarmscoutError(f"{flag}{name}: `{p}` is a folder", f"give a file path with {flag}{name}")
            if p.exists() and not p.is_file():
                raise SwarmscoutError(f"{flag}{name}: `{p}` is not a regular file", f"give a file path with {flag}{name}")
            if not p.parent.is_dir():
                raise SwarmscoutError(f"{flag}{name}: the folder `{p.parent}` does not exist", "create it first")
            key = p.resolve()
            if key in seen:
                raise SwarmscoutError(f"{flag}{name}: `{p}` is also the {flag}{seen[key]} file",
                                      "give every output its own file")
            seen[key] = name
        for name in self.FOLDERS:
            p = getattr(self, name)
            if p is not None and Path(p).exists() and not Path(p).is_dir():
                raise SwarmscoutError(f"{flag}{name}: `{p}` is a file, not a folder", f"give a folder path with {flag}{name}")
        return self

    def arguments(self, folder: Path) -> list[str]:
        """The replay program's options that write the outputs into ``folder`` (created)."""
        folder.mkdir()
        args = [f"--{name}={folder / name}" for name in self.FILES if getattr(self, name) is not None]
        if self.pcap is not None:
            (folder / "pcap").mkdir()
            args.append(f"--pcap={folder / 'pcap'}")
        return args

    def install(self, folder: Path) -> None:
        """Move the outputs the replay program wrote into ``folder`` to their names."""
        for name in self.FILES:
            if getattr(self, name) is not None:
                _install(folder / name, Path(getattr(self, name)))
        if self.pcap is not None:
            for f in sorted((folder / "pcap").iterdir()):
                _install(f, Path(self.pcap) / f.name)

    def for_run(self, run: int) -> "ReplayOutputs":
        """The outputs of run ``run`` when several runs are replayed: named after the run."""
        def named(p: Path | None) -> Path | None:
            return None if p is None else Path(p).with_name(f"{Path(p).stem}.run-{run}{Path(p).suffix}")

        return ReplayOutputs(pcap=None if self.pcap is None else Path(self.pcap) / f"run-{run}",
                             ascii=named(self.ascii), flowmon=named(self.flowmon), netanim=named(self.netanim),
                             keep=self.keep)


def _install(src: Path, dst: Path) -> None:
    """Move a file ns-3 wrote to its final name (through a temporary name beside it)."""
    check_output(dst, "--out")
    dst.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{dst.name}.", suffix=".tmp", dir=dst.parent)
    os.close(fd)
    try:
        shutil.move(src, tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, dst)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _senders(rec: Recording, opts: ReplayOptions, start: float, stop: float, interval: float) -> list[tuple[int, float]]:
    """Each sender and its first packet in ``[start, stop)``, on its schedule of one packet
    every ``interval`` s from the instant it knows."""
    first = [(rec.detector, rec.t_detect)]
    if opts.senders == "knowers":
        knows = np.asarray(rec.knowers, bool)
        for i in range(rec.n_drones):
            k = np.flatnonzero(knows[:, i])
            if i != rec.detector and len(k):
                first.append((i, max(float(rec.times[k[0]]), rec.t_detect)))
    out = []
    for i, t in first:
        if t < start:  # the packets before the simulated interval: the same schedule after it
            t += math.ceil((start - t) / interval - 1e-9) * interval
        if t < stop:
            out.append((i, t))
    return out


def replay_recording(
    rec: Recording, td: float, opts: ReplayOptions = ReplayOptions(), *, ns3: Ns3 | None = None,
    binary: Path | None = None, outputs: ReplayOutputs | None = None,
) -> dict[str, Any]:
    """Replay one recorded run in ns-3 for target duration ``td``; one row (a dict). ``outputs``:
    the files to write besides (if the run is simulated)."""
    opts = opts.check()
    outputs = (outputs or ReplayOutputs()).check()
    td = check_td(td)
    sc = check_replayed(rec.scenario_model())
    t0 = rec.target_start
    engine_ok = math.isfinite(rec.t_notify) and rec.t_notify - t0 <= td
    row: dict[str, Any] = dict(
        seed=rec.seed, run=rec.run, t_d=float(td), t_start=t0,
        t_detect=rec.t_detect - t0 if math.isfinite(rec.t_detect) else math.nan,
        detector=rec.detector if rec.detector >= 0 else -1,
        detected=bool(math.isfinite(rec.t_detect) and rec.t_detect - t0 <= td),
        engine_notified=bool(engine_ok),
        engine_immediate=bool(engine_ok and rec.immediate),
        engine_delay=(rec.t_notify - rec.t_detect) if engine_ok else math.nan,
        engine_hops=int(len(engine_route(rec))) if engine_ok else -1,
        simulated=False, sim_start=math.nan, sim_stop=math.nan, ns3_delivered=False, ns3_time=math.nan,
        ns3_delay=math.nan, ns3_hops=-1, ns3_sender=-1, packets_sent=0, packets_received=0, wall_s=0.0,
    )
    if not row["detected"]:
        return row
    stop = min(t0 + td, mission_end(rec))
    start = max(0.0, rec.t_detect - opts.warmup)
    if stop <= rec.t_detect:
        return row
    if opts.window == "route":
        if not engine_ok:  # no route from a knowing drone at any increment end before t_d
            return row
        start = max(start, rec.t_notify - sc.time_step - opts.warmup)
    ns3 = ns3 or find_ns3()
    exe = binary or replay_binary(ns3, netanim=outputs.netanim is not None)
    interval = opts.interval if opts.interval is not None else sc.decision_period
    wp = waypoints(rec).crop(start, stop)
    with tempfile.TemporaryDirectory(prefix="swarmscout-ns3-") as d:
        inputs = Path(d)
        if outputs.keep is not None:
            inputs = Path(outputs.keep)
            inputs.mkdir(parents=True, exist_ok=True)
            write_events(rec, inputs / f"run-{rec.run}.events.json")
        trace = write_mobility(wp, inputs / f"run-{rec.run}.ns2", "ns2")
        senders = atomic_write(inputs / f"run-{rec.run}.senders.txt", "".join(
            f"{i} {float(t - start)!r}\n" for i, t in _senders(rec, opts, start, stop, interval)))
        cmd = [str(exe), f"--trace={trace}", f"--nodes={wp.n_nodes}", f"--senders={senders}",
               f"--routing={opts.routing}", f"--standard={opts.standard}", f"--channel={opts.channel}",
               f"--rc={float(sc.comm_range)!r}", f"--rbs={sc.effective_bs_range!r}", f"--altitude={float(sc.altitude)!r}",
               f"--interval={float(interval)!r}", f"--retry={opts.retry}",
               f"--stop={float(stop - start)!r}", "--seed=1", f"--rngrun={opts.rng_run + rec.run}",
               *outputs.arguments(Path(d) / "out")]
        t = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t
        if proc.returncode == 0:
            outputs.install(Path(d) / "out")
    if proc.returncode != 0:
        raise SwarmscoutError(f"the ns-3 replay of run {rec.run} failed (exit {proc.returncode}): {proc.stderr.strip()[-1000:]}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    row.update(simulated=True, sim_start=start, sim_stop=stop, packets_sent=int(out["sent"]),
               packets_received=int(out["received"]), wall_s=wall)
    if out["delivered"]:
        t_del = start + float(out["time"])
        row.update(ns3_delivered=t_del - t0 <= td, ns3_time=t_del - t0, ns3_delay=t_del - rec.t_detect,
                   ns3_hops=int(out["hops"]), ns3_sender=int(out["from"]))
    return row


def replay_run(scenario: Scenario | dict[str, Any], seed: int, run: int, td: float,
               opts: ReplayOptions = ReplayOptions(), **kw: Any) -> dict[str, Any]:
    """Record run ``run`` of ``scenario`` (to the mission's end) and replay it in ns-3
    (``outputs=ReplayOutputs(...)``: the files to write besides)."""
    sc = scenario if isinstance(scenario, Scenario) else make_scenario(dict(scenario))
    rec = record(sc, seed=seed, run=run, target_duration=td if sc.target_start == "uniform" else None)
    return replay_recording(rec, td, opts, **kw)


def check_replay(scenario: Scenario, runs: Any, seed: Any, td: Any, *, first_run: Any = 0, jobs: Any = None,
                 cli: bool = False) -> tuple[RunRequest, float, int]:
    """Check a replay of ``runs`` runs before any of it starts: the scenario's fields
    ([`check_replayed`][swarmscout.ns3.replay.check_replayed]), the run request (as ``simulate``'s), t_d, the jobs, and
    its size ([`replay_request`][swarmscout.ns3.replay.replay_request]). Returns the request, t_d and the jobs;
    ``cli``: errors name the command line's options (``--td``)."""
    def name(n: str) -> str:
        return f"--{n.replace('_', '-')}" if cli else n

    td = check_td(td, name("td"))
    runs = check_runs(runs, name("runs"))
    req = RunRequest.check(check_replayed(scenario), runs, seed, first_run=first_run, target_durations=[td],
                           run_name=name("first_run"), duration_name=name("td"))
    jobs = check_jobs(jobs, name("jobs"))
    replay_request([(scenario, req.runs)], jobs, name("runs"))
    return req, td, jobs


def replay_runs(
    scenario: Scenario, runs: int, seed: int, td: float, opts: ReplayOptions = ReplayOptions(), *,
    first_run: int = 0, jobs: int | None = None, progress: Callable[[int], None] | None = None,
    outputs: ReplayOutputs | None = None,
) -> pd.DataFrame:
    """Runs ``first_run .. first_run + runs - 1`` replayed in parallel processes (``jobs``,
    default: the machine's cores); one row per run, in run order, the same for any ``jobs``.
    ``outputs``: the files to write besides, named per run when there are several
    (``ReplayOutputs.for_run``)."""
    req, td, jobs = check_replay(scenario, runs, seed, td, first_run=first_run, jobs=jobs)
    runs, seed, first_run = req.runs, req.seed, req.first_run
    opts = opts.check()
    outputs = (outputs or ReplayOutputs()).check()
    ns3 = find_ns3()
    exe = replay_binary(ns3, netanim=outputs.netanim is not None)
    jobs = min(jobs, runs)

    def one(k: int) -> dict[str, Any]:
        run = first_run + k
        out = outputs.for_run(run) if runs > 1 else outputs
        row = replay_run(scenario, seed, run, td, opts, ns3=ns3, binary=exe, outputs=out)
        if progress:
            progress(1)
        return row

    with ThreadPoolExecutor(max_workers=jobs) as pool:
        rows = list(pool.map(one, range(runs)))
    return described(pd.DataFrame(rows), scenario, opts, ns3)


def described(df: pd.DataFrame, scenario: Scenario, opts: Any, ns3: Ns3) -> pd.DataFrame:
    """``df`` (one row per run) with the point's planner, drones and comm_range first, a column
    per option of ``opts`` (a dataclass; an unset interval is the decision period) and the ns-3
    version in its ``attrs``."""
    df.insert(0, "planner", scenario.planner)
    df.insert(1, "drones", scenario.drones)
    df.insert(2, "comm_range", scenario.comm_range)
    for k, v in asdict(opts).items():
        df[k] = v if v is not None else scenario.decision_period
    df.attrs["ns3_version"] = ns3.version
    return df


def write_table(df: pd.DataFrame, path: str | Path, scenario: Scenario, seed: int, ns3_version: str) -> Path:
    """Write the per-run table as Parquet, the scenario, seed and ns-3 version in its metadata
    (to a temporary name, then renamed)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from .._version import __version__

    p = check_output(path, "--out")
    p.parent.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = {"swarmscout.version": __version__, "swarmscout.scenario": json.dumps(scenario.model_dump()),
            "swarmscout.seed": str(seed), "ns3.version": ns3_version}
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **{k.encode(): v.encode() for k, v in meta.items()}})
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    os.close(fd)
    try:
        with open(tmp, "wb") as fh:  # a file object: pyarrow takes only UTF-8 path names
            pq.write_table(table, fh)
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p
