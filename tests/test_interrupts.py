"""Interrupts of the per-mission paths: `Mission.step` with many increments or one long
decision period, and `simulate` with a `PythonPlanner`, stop within a second on Ctrl-C (SIGINT
to a process) and on `engine.interrupt()` from another thread."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest

from swarmscout import Mission, Scenario, engine, simulate
from swarmscout.planners import PythonPlanner

#: One mission of 25 million increments, each with a decision, the target appearing near the
#: end: a minute or more of stepping.
LONG = dict(drones=8, time_step=0.0001, decision_period=0.0001, target_start="fixed", target_start_time=2400.0)
#: One decision period of 19 million increments (several seconds).
LONG_PERIOD = dict(drones=8, time_step=0.0001, decision_period=1900.0, target_start="fixed", target_start_time=2400.0)

#: How long after the stop the call must have returned (s).
WITHIN = 1.0


class Keep(PythonPlanner):
    """Keeps every heading."""

    def decide(self, view):  # noqa: ANN001, ANN201
        return view.heading


def _interrupted_after(call, delay: float = 0.5) -> float:  # noqa: ANN001
    """Seconds from `engine.interrupt()` (from another thread, `delay` s after the start) to
    the KeyboardInterrupt of `call()`."""
    fired: list[float] = []

    def fire() -> None:
        fired.append(time.perf_counter())
        engine.interrupt()

    t = threading.Timer(delay, fire)
    t.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
        return time.perf_counter() - fired[0]
    finally:
        t.cancel()


def test_mission_step_many_increments_stops_on_interrupt() -> None:
    m = Mission(Scenario(**LONG), seed=1)
    took = _interrupted_after(lambda: m.step(increments=10**9))
    assert took < WITHIN, took
    assert 0 < m.time < 2400 and not m.done  # left mid-way, and usable
    t = m.time
    m.step(increments=5)
    assert m.time == pytest.approx(t + 5 * 0.0001)


def test_mission_step_one_long_period_stops_on_interrupt() -> None:
    m = Mission(Scenario(**LONG_PERIOD), seed=1)
    took = _interrupted_after(m.step)
    assert took < WITHIN, took
    assert 0 < m.time < 1900 and not m.at_decision


def test_stepping_by_decisions_and_increments_is_the_run() -> None:
    """Stepping with looks for a stop inside long periods gives the record of `run()`."""
    sc = Scenario(drones=6, time_step=0.5, decision_period=200.0, mission_time=1500.0, comm_range=900.0)
    for run in range(3):
        whole = Mission(sc, seed=5, run=run)
        whole.run()
        stepped = Mission(sc, seed=5, run=run)
        n = 0
        while not stepped.done:
            stepped.step() if n % 2 else stepped.step(increments=7)
            n += 1
        a, b = whole.record(), stepped.record()
        assert a.to_csv(float_format="%.17g") == b.to_csv(float_format="%.17g")


def test_simulate_with_a_python_planner_stops_on_interrupt() -> None:
    # many short runs, and one long run
    took = _interrupted_after(lambda: simulate(Scenario(drones=4, mission_time=300.0), runs=10**6, planner=Keep()))
    assert took < WITHIN, took
    sc = Scenario(**{**LONG, "decision_period": 0.01})
    took = _interrupted_after(lambda: simulate(sc, runs=1, planner=Keep()))
    assert took < WITHIN, took


def test_an_interrupt_before_a_call_does_not_stop_it() -> None:
    engine.interrupt()
    out = simulate(Scenario(drones=4, mission_time=200.0), runs=3, seed=2, planner=Keep())
    assert len(out) == 3
    m = Mission(Scenario(drones=4, mission_time=200.0), seed=2)
    m.step(increments=50)
    assert m.time == pytest.approx(50 * m.scenario.time_step)


SCRIPT = """
import sys, time
from swarmscout import Mission, Scenario, simulate
from swarmscout.planners import PythonPlanner

class Keep(PythonPlanner):
    def decide(self, view):
        return view.heading

what = sys.argv[1]
if what == "mission":
    m = Mission(Scenario(**{long}), seed=1)
    call = lambda: m.step(increments=10**9)
elif what == "period":
    m = Mission(Scenario(**{long_period}), seed=1)
    call = m.step
else:
    call = lambda: simulate(Scenario(**{{**{long}, "decision_period": 0.01}}), runs=1, planner=Keep())
print("ready", flush=True)
try:
    call()
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(130)
print("finished", flush=True)
"""


@pytest.mark.parametrize("what", ["mission", "period", "simulate"])
def test_ctrl_c_stops_within_a_second(what: str) -> None:
    code = textwrap.dedent(SCRIPT).format(long=repr(LONG), long_period=repr(LONG_PERIOD))
    proc = subprocess.Popen([sys.executable, "-c", code, what], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == "ready", proc.stderr.read() if proc.stderr else ""
        time.sleep(1.0)  # well inside the call
        assert proc.poll() is None
        t0 = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        line = proc.stdout.readline().strip()  # the call has returned
        took = time.perf_counter() - t0
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert line == "interrupted" and proc.returncode == 130, (line, out, err)
    assert took < WITHIN, took

