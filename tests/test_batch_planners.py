"""Batched Python planners (docs/planners.md): K missions stepped in lockstep in the engine,
Python called once per decision instant for all of them, records equal to the per-mission
API's bit for bit."""

from __future__ import annotations

from functools import cache

import numpy as np
import pandas as pd
import pytest

from swarmscout import Scenario, simulate
from swarmscout.planners import BatchPlanner, PlannerError, rng_for_run
from swarmscout.testing import BatchCoverage, BatchRandomDirection, NumpyCoverage, RandomDirection

SCENARIOS = {
    "paper-8": Scenario(planner="python", drones=8, mission_time=1200.0),
    "uniform-speed-500": Scenario(planner="python", drones=6, mission_time=900.0, comm_range=500.0,
                                  speed_model="uniform_per_decision"),
    "joins-leaves": Scenario(planner="python", drones=7, mission_time=900.0,
                                       drone_join_times=[0.0, 0.0, 0.0, 60.0, 60.0, 120.0, 120.0],
                                       battery_time=600.0),
}


@cache
def per_mission(name: str) -> pd.DataFrame:
    """The per-mission API's records of the coverage twin (computed once per scenario)."""
    return simulate(SCENARIOS[name], runs=30, seed=4, first_run=5, planner=NumpyCoverage())


def batched(planner: BatchPlanner, size: int) -> BatchPlanner:
    planner.batch_size = size
    return planner


@pytest.mark.parametrize("name", list(SCENARIOS))
@pytest.mark.parametrize("size", [1, 7, 64])
@pytest.mark.parametrize("threads", [1, 2, 3])
def test_batched_coverage_equals_the_per_mission_api_bit_for_bit(name, size, threads):
    sc = SCENARIOS[name]
    alone = per_mission(name)
    got = simulate(sc, runs=30, seed=4, first_run=5, threads=threads, planner=batched(BatchCoverage(), size))
    pd.testing.assert_frame_equal(got, alone, check_exact=True)


@pytest.mark.parametrize("size", [1, 7, 64])
def test_batched_random_turns_draw_each_missions_own_stream(size):
    sc = SCENARIOS["paper-8"]
    alone = simulate(sc, runs=20, seed=3, planner=RandomDirection(0.3))
    got = simulate(sc, runs=20, seed=3, threads=2, planner=batched(BatchRandomDirection(0.3), size))
    pd.testing.assert_frame_equal(got, alone, check_exact=True)
    # and the turns do something: the records differ from flying straight
    straight = simulate(sc.model_copy(update={"planner": "random_direction"}), runs=20, seed=3)
    assert not got.equals(straight)


def test_target_durations_and_chunks_give_the_same_records():
    sc = Scenario(planner="python", drones=6, mission_time=900.0, target_start="uniform")
    kw = {"runs": 12, "seed": 2, "target_durations": [300.0, 600.0]}
    alone = simulate(sc, planner=NumpyCoverage(), **kw)
    got = simulate(sc, planner=batched(BatchCoverage(), 5), chunk_runs=7, **kw)
    pd.testing.assert_frame_equal(got, alone, check_exact=True)


class _Probe(BatchPlanner):
    """Checks the batch it gets and keeps what it saw."""

    def __init__(self) -> None:
        self.calls: list[tuple[int, ...]] = []
        self.started: list[tuple[int, int]] = []
        self.draws: dict[int, float] = {}

    def init(self, batch):
        assert (batch.t == 0).all() and not batch.due.any() and not batch.knows.any()
        assert np.allclose(batch.x, batch.bs[0]) and np.allclose(batch.y, batch.bs[1])
        for k in range(batch.k):
            self.started.append((int(batch.slot[k]), int(batch.run[k])))
            self.draws[int(batch.run[k])] = float(batch.rng[k].random())

    def decide(self, batch):
        k, n = batch.k, batch.n
        for name in ("x", "y", "heading", "speed", "due", "knows", "active"):
            a = getattr(batch, name)
            assert a.shape == (k, n) and not a.flags.writeable, name
        assert batch.t.shape == batch.run.shape == batch.slot.shape == (k,)
        assert batch.due.any(axis=1).all()  # only missions with a drone due are in a batch
        d, adj = batch.distances(), batch.neighbours()
        assert d.shape == adj.shape == (k, n, n) and not adj[:, range(n), range(n)].any()
        hops, nh = batch.hops_to_bs(), batch.next_hops()
        assert hops.shape == nh.shape == (k, n)
        assert np.all((nh == -2) == (hops < 0)) and np.all((nh == -1) == (hops == 1))
        for m, i in np.argwhere(hops > 1):
            assert hops[m, nh[m, i]] == hops[m, i] - 1
        self.calls.append((k, *batch.run.tolist()))
        return batch.heading


def test_the_batch_holds_k_missions_with_the_per_mission_views_fields():
    p = batched(_Probe(), 4)
    sc = Scenario(planner="python", drones=10, mission_time=300.0, comm_range=600.0)
    df = simulate(sc, runs=9, seed=6, first_run=2, threads=2, planner=p)
    assert list(df["run"]) == list(range(2, 11))
    assert max(c[0] for c in p.calls) == 4  # at most batch_size missions per call
    # two threads: runs 2-6 on slots 0-3, runs 7-10 on slots 4-7, each started once
    assert sorted(r for _, r in p.started) == list(range(2, 11))
    assert {s for s, r in p.started if r <= 6} == {0, 1, 2, 3} and {s for s, r in p.started if r > 6} == {4, 5, 6, 7}
    assert p.draws[5] == float(rng_for_run(6, 5).random())  # the per-mission API's Generator
    # one call per decision instant for the whole batch: far fewer calls than mission-decisions
    decisions = sum(c[0] for c in p.calls)
    assert decisions > 2 * len(p.calls)
    # keeping every heading is random_direction without turns, bit for bit
    rust = simulate(sc.model_copy(update={"planner": "random_direction"}), runs=9, seed=6, first_run=2)
    assert df.equals(rust)


class _Bad(BatchPlanner):
    batch_size = 5

    def __init__(self, how: str) -> None:
        self.how = how

    def decide(self, batch):
        out = np.array(batch.heading)
        if self.how == "shape":
            return out[:, :-1]
        if self.how == "raises":
            raise ZeroDivisionError("boom")
        # NaN for the due drones of run 3 once it reaches t = 100 s, and for drone 0 of every
        # mission, which is used only when drone 0 is due
        out[:, 0] = np.where(batch.due[:, 0], out[:, 0], np.nan)
        hit = (batch.run == 3) & (batch.t >= 100.0)
        out[hit] = np.where(batch.due[hit], np.nan, out[hit])
        return out


# on two threads, runs 0-3 and 4-7 go to two groups of missions, either of which may fail first
FIRST = {1: "0, 1, 2, 3, 4", 2: "(0, 1, 2, 3|4, 5, 6, 7)"}
K = {1: 5, 2: 4}


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize(
    "how, match",
    [
        ("shape", r"shape \(K, 3\) for the missions \(seed 9, runs FIRST\)\n.*shape \(K, 4\)"),
        ("raises", r"failed in decide at t = 0 s of the missions \(seed 9, runs FIRST\): ZeroDivisionError: boom"),
        ("nan", r"heading `nan` for drone \d of the mission \(seed 9, run 3\) at t = 1\d\d s"),
    ],
)
def test_a_bad_batch_stops_the_call_at_once_naming_the_mission_and_drone(how, match, threads):
    sc = Scenario(planner="python", drones=4, mission_time=400.0)
    p = _Bad(how)
    match = match.replace("FIRST", FIRST[threads]).replace("K", str(K[threads]))
    with pytest.raises(PlannerError, match=match):
        simulate(sc, runs=8, seed=9, threads=threads, planner=p)


def test_a_bad_batch_size_is_refused():
    sc = Scenario(planner="python", drones=4, mission_time=100.0)
    with pytest.raises(PlannerError, match="batch_size: `0`"):
        simulate(sc, runs=2, planner=batched(BatchCoverage(), 0))


def test_interrupt_from_another_thread_stops_a_batched_simulate_within_a_second(interrupt_after):
    sc = Scenario(planner="python", drones=26)
    took = interrupt_after(lambda: simulate(sc, runs=1_000_000, seed=1, threads=2, planner=BatchCoverage()))
    assert took < 1.0, took
    # and the next call runs as usual
    assert len(simulate(sc, runs=2, seed=1, threads=2, planner=BatchCoverage())) == 2


# --- record() and Mission with Python planners ---------------------------------------------------

RECORDED = ("times", "positions", "headings", "decision_frames", "hops", "link_offsets", "links", "target", "route",
            "knowers")
EVENTS = ("seed", "run", "target_start", "target_end", "t_detect", "detector", "t_notify", "immediate")


def same_recording(a, b) -> None:
    """Two recordings equal bit for bit: every array and every event, and the scenario but for
    the name of its planner."""
    for name in RECORDED:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name, strict=True)
    for name in EVENTS:
        va, vb = getattr(a, name), getattr(b, name)
        assert va == vb or (np.isnan(va) and np.isnan(vb)), (name, va, vb)
    assert {**a.scenario, "planner": ""} == {**b.scenario, "planner": ""}


def recorded_row(rec) -> dict:
    """What a recording says of its run, in the units of simulate's row (times from the target's start)."""
    return {"t_detect": rec.t_detect - rec.target_start, "t_notify": rec.t_notify - rec.target_start,
            "detector": rec.detector, "immediate": rec.immediate}


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_record_with_a_batch_planner_is_the_per_mission_recording_and_simulates_row(name):
    from swarmscout import record

    sc = SCENARIOS[name]
    alone = per_mission(name)
    for run in (5, 9):
        rec = record(sc, seed=4, run=run, until_end=False, planner=batched(BatchCoverage(), 7))
        same_recording(rec, record(sc, seed=4, run=run, until_end=False, planner=NumpyCoverage()))
        row = alone[alone["run"] == run].iloc[0]
        got = recorded_row(rec)
        for col in ("t_detect", "t_notify"):
            assert got[col] == row[col] or (np.isnan(got[col]) and np.isnan(row[col])), (col, got[col], row[col])
        assert got["immediate"] == row["immediate"]
        assert got["detector"] == (-1 if pd.isna(row["detector"]) else row["detector"])
        assert (rec.target == (row["target_x"], row["target_y"])).all()


def test_record_with_python_twins_is_the_built_in_recording_bit_for_bit():
    from swarmscout import record
    from swarmscout.testing import Lawnmower

    sc = Scenario(planner="lawnmower", drones=6, mission_time=900.0)
    built_in = record(sc, seed=2, run=3)
    same_recording(record(sc.model_copy(update={"planner": "python"}), seed=2, run=3, planner=Lawnmower()), built_in)
    straight = Scenario(planner="random_direction", drones=6, mission_time=900.0, random_turn_probability=0.0)
    same_recording(record(straight.model_copy(update={"planner": "python"}), seed=2, run=3,
                          planner=batched(BatchRandomDirection(0.0), 3)), record(straight, seed=2, run=3))


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_a_mission_steps_with_a_batch_planner_to_simulates_row(name):
    from swarmscout import Mission

    sc = SCENARIOS[name]
    alone = per_mission(name)
    for run in (5, 8):
        want = alone[alone["run"] == run].reset_index(drop=True)
        m = Mission(sc, seed=4, run=run, planner=BatchCoverage())
        m.run()
        pd.testing.assert_frame_equal(m.record(), want, check_exact=True)
        # stepped by periods and by odd numbers of increments, with looks at the planned headings
        m = Mission(sc, seed=4, run=run, planner=BatchCoverage())
        k = 0
        while not m.done:
            if m.at_decision:
                assert m.planned_headings().shape == (sc.drones,)
            m.step(None if k % 2 else 7)
            k += 1
        pd.testing.assert_frame_equal(m.record(), want, check_exact=True)
        per = Mission(sc, seed=4, run=run, planner=NumpyCoverage())
        per.run()
        pd.testing.assert_frame_equal(per.record(), want, check_exact=True)


def test_a_mission_with_a_python_planner_follows_it_and_set_headings_overrides_it():
    from swarmscout import Mission

    sc = Scenario(planner="python", drones=5, mission_time=300.0)
    m = Mission(sc, seed=1, planner=BatchRandomDirection(1.0))
    m.step()
    planned = m.planned_headings()
    twin = Mission(sc.model_copy(update={"planner": "random_direction"}), seed=1)
    twin.step()
    # the Python planner turns every due drone at random: not the built-in's flying straight
    assert not np.array_equal(planned, twin.planned_headings())
    m.set_headings(np.zeros(5))
    assert (m.planned_headings()[m.due()] == 0.0).all()


@pytest.mark.parametrize("how, match", [
    ("shape", r"shape \(1, 3\) for the missions \(seed 9, runs 3\)\n.*shape \(1, 4\)"),
    ("raises", r"failed in decide at t = 0 s of the missions \(seed 9, runs 3\): ZeroDivisionError: boom"),
    ("nan", r"heading `nan` for drone \d of the mission \(seed 9, run 3\) at t = 1\d\d s"),
])
def test_a_bad_batch_stops_record_and_mission_naming_the_mission_and_drone(how, match):
    from swarmscout import Mission, record

    sc = Scenario(planner="python", drones=4, mission_time=400.0)
    with pytest.raises(PlannerError, match=match):
        record(sc, seed=9, run=3, planner=_Bad(how))
    m = Mission(sc, seed=9, run=3, planner=_Bad(how))
    with pytest.raises(PlannerError, match=match):
        m.run()


def test_a_python_scenario_without_a_planner_is_refused_by_mission_and_record():
    from swarmscout import Mission, record
    from swarmscout.errors import ScenarioError

    sc = Scenario(planner="python", drones=4, mission_time=100.0)
    with pytest.raises(ScenarioError, match=r"planner: `python`.*\n.*planner=obj"):
        Mission(sc)
    with pytest.raises(ScenarioError, match=r"planner: `python`.*\n.*planner=obj"):
        record(sc)


def test_interrupt_from_another_thread_stops_a_mission_with_a_batch_planner_within_a_second(interrupt_after):
    from swarmscout import Mission

    sc = Scenario(planner="python", drones=26, mission_time=1e6)
    m = Mission(sc, seed=1, until_end=True, planner=BatchCoverage())
    took = interrupt_after(m.run)
    assert took < 1.0, took
    assert 0 < m.time < 1e6


@pytest.mark.parametrize("n", [0, 1, 2, 7, 8, 9, 15, 16, 17, 26, 64, 127, 128, 129, 136, 300])
def test_pairwise_sum_has_the_bits_of_numpys_sum_over_contiguous_rows(n):
    from swarmscout.planners import pairwise_sum

    rng = np.random.default_rng(n)
    a = rng.standard_normal((n, 4, 9)) * 10.0 ** rng.integers(-8, 8, (n, 4, 9))
    a[:, 0] = -0.0  # an all-zero sum is +0.0, as numpy's
    a[: n // 2, 1] = 0.0
    want = np.ascontiguousarray(np.moveaxis(a, 0, -1)).sum(axis=-1)
    got = pairwise_sum(a)
    assert got.shape == want.shape
    assert (got.view(np.int64) == want.view(np.int64)).all()


def test_the_coverage_twin_keeps_its_headings_for_colocated_and_lone_drones():
    from swarmscout.testing.planners import coverage_headings

    x = np.array([[0.0, 0.0, 500.0, 5000.0], [0.0, 1e-200, 3000.0, 9000.0]])
    y = np.zeros_like(x)
    h = np.full_like(x, -0.0)
    got = coverage_headings(x, y, h, 1000.0, 200.0, 1.0)
    assert np.isfinite(got).all()
    assert got[0, 3] == h[0, 3] and got[1, 2] == h[1, 2] and got[1, 3] == h[1, 3]  # alone: kept
    # drones 0 and 1 of the first mission share a place: no push between them, drone 2 pushes both
    assert got[0, 0] == got[0, 1] == np.arctan2(0.0, np.cos(-0.0) / 200.0 - 1.0 / 500.0)
    # one mission at a time gives the same bits
    for k in range(2):
        assert (coverage_headings(x[k], y[k], h[k], 1000.0, 200.0, 1.0).view(np.int64) == got[k].view(np.int64)).all()


def test_the_coverage_twin_keeps_its_records():
    """The twin's records at 26 drones, as they were before its arithmetic was laid out (N, K, N)
    and summed by pairwise_sum (the digest of the (K, N, N) form with .sum(axis=-1))."""
    import hashlib

    rec = simulate(Scenario(planner="python", drones=26, comm_range=1000.0), runs=60, seed=7, planner=BatchCoverage())
    h = hashlib.sha256()
    for c in sorted(rec.columns):
        h.update(c.encode())
        h.update(np.ascontiguousarray(rec[c].to_numpy()).tobytes())
    assert h.hexdigest() == "7c5188e645110c333ffde595f68440d3cc8369c3384e83ad4dbe8cefae4b7d25"


HEAP_PROBE = r"""
import resource, sys
import swarmscout.planners as sp
from swarmscout import Scenario, simulate
from swarmscout.testing import BatchCoverage
if sys.argv[1] == "off":
    sp.keep_heap_slack = lambda pad=0: False  # glibc's own behaviour
sc = Scenario(planner="python", drones=26)
simulate(sc, runs=2, seed=1, planner=BatchCoverage(), threads=1)
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
simulate(sc, runs=100, seed=2, planner=BatchCoverage(), threads=1)
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before, sp.keep_heap_slack(sp.HEAP_SLACK))
"""


def _heap_probe(mode: str, **env: str) -> tuple[int, str]:
    import os
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", HEAP_PROBE, mode], capture_output=True, text=True, check=True,
                         env={**os.environ, **env})
    faults, asked = out.stdout.split()
    return int(faults), asked


@pytest.mark.skipif(not __import__("sys").platform.startswith("linux"), reason="glibc's malloc")
def test_the_batch_temporaries_stay_in_the_heap():
    """glibc returns a freed heap top to the kernel from 128 KiB on, and a batch's numpy
    temporaries are MBs: without the pad, every call faults its pages in again."""
    off, _ = _heap_probe("off")
    on, asked = _heap_probe("on")
    assert asked == "True"
    assert on * 5 < off, (on, off)
    # a pad the user chose is theirs: left alone
    _, asked = _heap_probe("on", MALLOC_TOP_PAD_="131072")
    assert asked == "False"


THREADS_PROBE = r"""
import resource, sys
import swarmscout.planners as sp
from swarmscout import Scenario, simulate
from swarmscout.testing import BatchCoverage
if sys.argv[1] == "frozen":
    # the pad alone: glibc's mmap threshold stays where setting the pad froze it
    sp._user_set = lambda env, tunable: env == "MALLOC_MMAP_THRESHOLD_"
sc = Scenario(planner="python", drones=26)
built = sc.model_copy(update={"planner": "coverage"})
simulate(built, runs=50, seed=1, threads=1)
simulate(sc, runs=20, seed=1, planner=BatchCoverage(), threads=1)
simulate(built, runs=50, seed=1, threads=2)
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
simulate(sc, runs=1000, seed=2, planner=BatchCoverage(), threads=2)
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


@pytest.mark.skipif(not __import__("sys").platform.startswith("linux"), reason="glibc's malloc")
def test_a_second_thread_keeps_its_temporaries_in_the_heap_too():
    """Setting the pad freezes glibc's adaptive mmap threshold; a thread whose heap top is
    small then gets every (N, K, N) array by a mapping of its own, unmapped when freed, and
    faults it in again (about 550 faults a run, once the runs of a built-in planner on two
    threads came first). With the threshold raised with the pad, the arrays stay in the heaps."""
    import os
    import subprocess
    import sys

    def faults(mode: str, **env: str) -> int:
        out = subprocess.run([sys.executable, "-c", THREADS_PROBE, mode], capture_output=True, text=True,
                             check=True, env={**os.environ, **env})
        return int(out.stdout)

    frozen, raised = faults("frozen"), faults("raised")
    assert raised * 20 < frozen, (raised, frozen)
    # a threshold the user chose is theirs: left alone (here glibc's default, with its faults)
    assert raised * 20 < faults("raised", MALLOC_MMAP_THRESHOLD_="131072")


@pytest.mark.parametrize("pad", [-1, 2**31, 1.5, "64M", True])
def test_a_bad_heap_pad_is_refused(pad):
    from swarmscout.errors import SwarmscoutError
    from swarmscout.planners import keep_heap_slack

    with pytest.raises(SwarmscoutError, match="pad: .* is not a size in bytes"):
        keep_heap_slack(pad)
