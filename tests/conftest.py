"""Shared fixtures. Statistical tests use fixed seeds; tolerances come from intervals."""

from __future__ import annotations

import math
import os
import signal

import pytest
from hypothesis import settings

# Property tests draw the same examples on every run (a failure in CI is reproducible, not the
# luck of a draw); HYPOTHESIS_PROFILE=explore draws new ones each time, to look for more.
settings.register_profile("repeatable", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))

# The Ctrl-C tests send SIGINT to child processes as a terminal would. A run started with SIGINT
# ignored (under nohup, or as a background job of a script) would pass that on to every child,
# where Python then never raises KeyboardInterrupt: give the children a terminal's default.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

#: two-sided 99% normal quantile, for statistical checks (false-failure rate 1% per check,
#: and the seeds are fixed, so a check either always passes or always fails)
Z99 = 2.5758293035489


def wilson(k: int, n: int, z: float = Z99) -> tuple[float, float]:
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return c - h, c + h


@pytest.fixture
def small():
    """A small, fast scenario: few drones, short mission."""
    from swarmscout import Scenario

    return Scenario(drones=5, mission_time=400.0)


def _interrupt_after(call, wait: float = 1.5) -> float:
    """Run ``call()`` while another thread calls ``engine.interrupt()`` after ``wait`` s; the call
    must raise KeyboardInterrupt. Returns the seconds from the interrupt to the raise."""
    import threading
    import time

    from swarmscout import engine

    at: dict[str, float] = {}

    def stop_soon() -> None:
        time.sleep(wait)
        at["t"] = time.perf_counter()
        engine.interrupt()

    threading.Thread(target=stop_soon).start()
    with pytest.raises(KeyboardInterrupt):
        call()
    return time.perf_counter() - at["t"]


@pytest.fixture
def interrupt_after():
    """``interrupt_after(call)``: seconds from ``engine.interrupt()`` (from another thread) to
    the KeyboardInterrupt of ``call()``."""
    return _interrupt_after
